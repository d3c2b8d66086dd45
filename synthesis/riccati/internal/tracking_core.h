// etsdre/synthesis/riccati/internal/tracking_core.h — the implementation interface behind
// TrackingRiccatiSolver (tracking_riccati.h): one TrackingCore per compile-time plant size na
// (and the dynamic one), chosen at construction in tracking_riccati.cc. Not part of the public
// API (not installed; tests and benchmarks may include it).
#pragma once

#include <Eigen/Core>
#include <memory>

#include "etsdre/synthesis/riccati/game_riccati.h"

namespace etsdre::internal {

/// The arguments of one TrackingRiccatiSolver::Solve.
struct TrackingInputs {
  const Eigen::Ref<const Eigen::MatrixXd>&Aa, &Aad, &Ad, &B1a, &B2a, &Qa, &R;
  double gamma;
};

/// What TrackingRiccatiSolver forwards to: Solve and the results of the last one, as MatrixXd
/// for every core.
class TrackingCoreBase {
 public:
  virtual ~TrackingCoreBase() = default;
  virtual std::unique_ptr<TrackingCoreBase> Clone() const = 0;
  virtual void Solve(const TrackingInputs& in) = 0;
  virtual void ResetWarmStart() = 0;
  virtual int refactorizations() const = 0;
  /// Whether this core runs on compile-time sizes.
  virtual bool fixed_size() const = 0;

  GameRiccatiOptions options;
  GameRiccatiSummary summary;
  bool warm = false;
  Eigen::MatrixXd P11, P12, P22, P, G11;
};

/// TrackingCore for (na, nd, m, q): fixed-size when options.fixed_size_kernels allows it.
std::unique_ptr<TrackingCoreBase> MakeTrackingCore(int na, int nd, int m, int q,
                                                   const GameRiccatiOptions& o);

}  // namespace etsdre::internal
