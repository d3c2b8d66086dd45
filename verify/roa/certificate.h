// etsdre/verify/roa/certificate.h — a rigorous certificate that a sublevel set of V lies in the
// region of attraction, by interval branch-and-bound (verify/roa/interval.h, interval_field.h).
//
// Claim for a level c, domain box D and the box B = [-r, r]^n (r = the ball radius):
//   (a) V > c on the boundary of D;
//   (b) Vdot(x) = grad V(x) . g(x) < 0 for every x in ({V <= c} ∩ D) \ B;
//   (c) Vdot(x) < 0 for every x in B \ {0}.
// Then the connected component Omega_c of {V <= c} containing 0 is compact and inside the
// interior of D (by (a)), forward invariant (Vdot <= 0 on it, and a trajectory cannot leave
// the component without V exceeding c), and Vdot < 0 on Omega_c \ {0}: by LaSalle every
// trajectory from Omega_c converges to 0. Omega_c lies in the region of attraction.
//
// (b) and (a): boxes of D are discarded when [V](X) > c, proven when [Vdot](X) < 0 (and every
// face of X on the boundary of D has [V] > c), refuted when the centre m has V(m) <= c and
// Vdot(m) >= 0 (rigorously, m != 0), and split otherwise: at the largest width ("width") or
// at the largest |[d Vdot/dx_j](X)| width_j ("smear", Ratz's rule). [Vdot](X) is the
// intersection of the natural extension sum_k [dV/dx_k](X) [g_k](X) and the mean-value form
// Vdot(m) + sum_j [d Vdot/dx_j](X) (X_j - m_j), d Vdot/dx_j = sum_k H_kj g_k + dV/dx_k J_kj.
// Every box also checks the mean-value theorem against its enclosures (V(v) - V(m) in
// [grad V](X) (v - m) for a vertex v, the same for g with [Dg] and grad V with [Hess V]): a
// wrong derivative enclosure is reported as "inconsistent" instead of proving anything.
// (c): g(0) = 0 and grad V(0) = 0 exactly, so g(x) = Jbar x and grad V(x) = Hbar x with Jbar,
// Hbar averages of Dg and Hess V along [0, x], inside the interval matrices [Dg](B), [HV](B).
// Hence Vdot(x) = x^T Hbar Jbar x, and (c) holds when every symmetric matrix in
// S = sym([HV](B) [Dg](B)) is negative definite: shown by the congruence T^T S T (T the
// eigenvectors of mid S, nonsingular by Gershgorin on T^T T) and Gershgorin's discs. The radius
// r starts at half the distance from 0 to the boundary of D and halves until this succeeds.
//
// The level search: the optimizer's c* (verify/roa/level_set.h) is an upper bound of what can
// be certified when its minimizer has Vdot >= 0. Attempt c = c* (1 - relative_gap) first; a
// refuted or inconclusive attempt lowers the upper end (to V at the counterexample when there
// is one) and the search bisects between the largest certified level and the upper end until
// (upper - certified) / upper <= relative_gap.
//
//   CertificateOptions o;  o.relative_gap = 1e-3;
//   RoaCertificate cert = CertifyRegion(*gi, vi, c_star, domain, o);
//   // cert.certified_c, cert.relative_gap, cert.boxes, cert.max_depth, cert.seconds
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "etsdre/verify/roa/interval_field.h"

namespace etsdre {

struct CertificateOptions {
  bool enabled = true;
  /// The bisection over c stops when (upper - certified) / upper <= relative_gap.
  double relative_gap = 1e-3;
  /// Boxes per root of a level attempt (D is first split into 64 roots, processed in
  /// parallel); a root that needs more makes the attempt "inconclusive".
  int max_boxes = 200000;
  /// Bisections of one box.
  int max_depth = 60;
  /// "smear" (|d Vdot/dx_j| width_j) or "width".
  std::string split = "smear";
  /// Worker threads (0: all cores).
  int threads = 0;
  /// Radius of the box around 0 proven from the linearization (0: automatic).
  double ball_radius = 0;
  /// Level attempts of the bisection.
  int max_levels = 24;
  /// "whole_set": (b) on all of {V <= c} ∩ D; "component": only on the box-component of the
  /// origin (below).
  std::string region = "whole_set";
  bool IsValid(std::string* error) const;
};

enum class CertificateVerdict {
  kCertified,     ///< "certified": (a), (b) proven at this level
  kRefuted,       ///< "refuted": a point with V <= c and Vdot >= 0, or V <= c on the boundary
  kInconclusive,  ///< "inconclusive": the box budget or the depth ran out
  kInconsistent,  ///< "inconsistent": an enclosure contradicts the mean-value theorem
};
const char* ToString(CertificateVerdict v);

/// region: component — the leaves of an attempt and the origin's box-component.
struct ComponentReport {
  long leaves = 0;             ///< leaves not proven V > c (they cover {V <= c} ∩ D)
  long component_boxes = 0;    ///< of them in the box-component of the origin
  long bad_outside = 0;        ///< undecided leaves (Vdot >= 0 found, depth) outside it
  int refinement_rounds = 0;   ///< rounds that split undecided leaves of the component
  std::vector<Box> component;  ///< certified: the boxes of the component (their union K)
};

struct LevelAttempt {
  double c = 0;
  CertificateVerdict verdict = CertificateVerdict::kInconclusive;
  long boxes = 0;
  int max_depth = 0;
  double seconds = 0;
  std::vector<double> counterexample;  ///< refuted: the point
  std::string reason;
  ComponentReport component;  ///< region: component
};

struct BallProof {
  bool proven = false;
  double radius = 0;
  std::string reason;
};

struct RoaCertificate {
  bool ran = false;
  std::string reason;  ///< why it did not run, or what limited it
  BallProof ball;
  /// Largest level proven (0: none).
  double certified_c = 0;
  /// The optimizer's c* (upper bound) and the smallest level found not certifiable.
  double c_upper = std::numeric_limits<double>::quiet_NaN();
  double c_refuted = std::numeric_limits<double>::quiet_NaN();
  /// (c_upper - certified_c) / c_upper.
  double relative_gap = std::numeric_limits<double>::quiet_NaN();
  long boxes = 0;
  int max_depth = 0;
  double seconds = 0;
  std::vector<LevelAttempt> attempts;
  /// region: component — the boxes of the certified level's component (empty otherwise).
  std::vector<Box> component;
};

/// A uniform-grid index of closed boxes inside `domain`: every box is registered in the cells
/// its closed extent meets (cell index monotone in the coordinate), so two boxes that share a
/// point share a cell, and a point inside a box finds it in the point's cell.
class BoxIndex {
 public:
  /// `boxes` is borrowed; G^n cells, G the largest power of 2 with G^n <= min(4 boxes, 2^20).
  BoxIndex(const Box& domain, const std::vector<Box>& boxes);
  /// Indices of the boxes that share at least one point with X (closed boxes; each once).
  std::vector<int> Touching(const Box& X) const;
  /// Whether x lies in one of the boxes.
  bool Contains(const std::vector<double>& x) const;

 private:
  int Cell(int axis, double v) const;
  std::vector<int> Cells(const Box& X) const;
  const std::vector<Box>& boxes_;
  Box domain_;
  int n_, G_;
  std::vector<long> first_;  ///< per cell, its first entry (compressed rows)
  std::vector<int> entries_;
};

/// Progress of a level attempt: (c, boxes so far).
using CertificateProgress = std::function<void(double, long)>;

/// region: component — a sampled estimate of the level at which the point x joins the origin's
/// component of {V <= c} (e.g. a grid flood): a counterexample box whose centre joins at a
/// level <= c ends the attempt as refuted instead of being split further. Only the search uses
/// it; a certified level never depends on it.
using JoinLevel = std::function<double(const std::vector<double>&)>;

/// (c) on [-radius, radius]^n.
BallProof ProveBall(const IntervalField& g, const IntervalCandidate& V, double radius);

/// (a) and (b) at level c over `domain`, excluding [-ball_radius, ball_radius]^n.
LevelAttempt CertifyLevel(const IntervalField& g, const IntervalCandidate& V, double c,
                          const Box& domain, double ball_radius, const CertificateOptions& o,
                          const CertificateProgress& progress = {}, const JoinLevel& join = {});

/// The ball proof (automatic radius unless o.ball_radius > 0) and the bisection over c below
/// c_upper. @throws std::invalid_argument for invalid options or dimensions.
RoaCertificate CertifyRegion(const IntervalField& g, const IntervalCandidate& V, double c_upper,
                             const Box& domain, const CertificateOptions& o,
                             const CertificateProgress& progress = {}, const JoinLevel& join = {});

}  // namespace etsdre
