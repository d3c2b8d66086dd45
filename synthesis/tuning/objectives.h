// etsdre/synthesis/tuning/objectives.h — what the tuner measures: a candidate design (sigma,
// gamma, alpha, Q, R, SDC weights, T) mapped from the unit cube, applied to a loop, simulated
// on one or several plants, and scored as (cost, transmission rate, constraint violation).
//
//   DesignSpace space(spec, base);          // base: BuildLoop of the scenario
//   Design d = space.Decode(z);             // z in [0, 1]^dimension
//   Evaluator ev(spec, base, plants);       // plants: nominal plus optional draws
//   Evaluation e = ev.Evaluate(d);          // e.cost, e.rate, e.violation (0: feasible)
//
// The cost J is always measured with the *scenario's* weights Q0, R0 (the design's Q, R are
// knobs, and J with the design's own weights would reward small weights). J is linear in the
// weights for a given trajectory, and the design input is piecewise constant between samples,
// so from one run with design weights (q Qhat, r Rhat):
//     J0 = (q0 / q) (J - I_R) + I_R0,   I_W = sum_i u_i^T W u_i int_{t_i}^{t_{i+1}} e^{-2 alpha t}
//     dt,
// exact up to the integrator's accuracy (and bitwise J when the weights are the scenario's).
// The discount is the design's alpha (docs/tuning.md: free alpha is best used with mse).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "etsdre/synthesis/tuning/tune_spec.h"

namespace etsdre {

/// One candidate controller design. gamma_ratio NaN keeps the scenario's gamma as it is.
struct Design {
  double sigma = 0.35;
  double gamma_ratio = 2.0;  ///< gamma / gamma*(X0)
  double alpha = 1e-4;
  double q = 10, r = 10;  ///< scalar weights (multipliers of the scenario's Q, R shapes)
  double sampling_time = 0.2;
  std::vector<double> weights;  ///< SDC mixing weights, on the simplex
  bool periodic = false;        ///< trigger: periodic (reference designs only)
  double observer_gain = 0.5;   ///< disturbance_observer_gain (offset_free: disturbance_model)
  double trigger_floor = 0;     ///< eps of the mixed and predictive rules
  double trigger_rate = 1;      ///< lambda of the dynamic rule
  double packet_length = 10;    ///< commands per packet (hold: packet), an integer
  std::string hold = "zoh";     ///< zoh | generator | packet
  std::string trigger_rule = "static";  ///< static | mixed | dynamic | predictive
};

/// Maps z in [0, 1]^d to a Design: linear or log per range, stick-breaking for the simplex.
class DesignSpace {
 public:
  DesignSpace(const TuneSpec& spec, const Scenario& scenario, const BuiltLoop& base);
  int dimension() const { return static_cast<int>(names_.size()); }
  /// Coordinate names (sigma, gamma_ratio, alpha, Q, R, sampling_time, w_<factorization>...).
  const std::vector<std::string>& names() const { return names_; }
  /// Values rounded to 10 significant digits (what the written scenario holds).
  Design Decode(const std::vector<double>& z) const;
  /// Inverse of Decode (clamped to the box): the warm start of a known design.
  std::vector<double> Encode(const Design& d) const;
  /// The scenario's own design (its fixed values; free values clamped into their ranges).
  const Design& base() const { return base_; }
  /// Bins of a categorical coordinate: index min(K - 1, floor(z K)) of K words; Encode puts a
  /// word at its bin's centre (k + 1/2) / K.
  static int Bin(double z, int K);
  const std::vector<std::string>& factorization_names() const { return fnames_; }

 private:
  struct Coord {
    const TuneRange* range;
    double Design::*field;
    bool integer;
  };
  struct Choice {
    const std::vector<std::string>* words;
    std::string Design::*field;
  };
  TuneSpec spec_;
  std::vector<Coord> coords_;
  std::vector<Choice> choices_;
  std::vector<std::string> names_, fnames_;
  Design base_;
};

/// Objective values of one design (aggregated over the plants).
struct Evaluation {
  double objective = 0;    ///< cost or mse (TuneSpec::objective)
  double cost = 0;         ///< J with the scenario's weights
  double cost_design = 0;  ///< J as the run reports it (design weights; what simulate prints)
  double mse = 0;
  double rate = 1;  ///< transmissions / samples of the scenario's periodic baseline
  /// Smooth surrogate of `rate`: (1 + sum_{i>0} logistic(eta_i / tau)) / baseline samples,
  /// tau = mean |eta| / 4 of the run (the Ipopt path's constraint).
  double smooth_rate = 1;
  int transmissions = 0, samples = 0;  ///< nominal plant
  int message_size = 0;                ///< numbers per message (the hold's payload; nominal plant)
  int infeasible = 0;                  ///< infeasible SDRE samples (max over plants)
  double violation = 0;                ///< 0 when every constraint holds, grows with the violation
  double gamma = 0;                    ///< gamma used (nominal plant)
  std::string status = "ok";           ///< nominal plant's run status, or why the design failed
  bool feasible() const { return violation == 0; }
  /// Numbers transmitted in all (nominal plant), as RunResult::payload().
  long payload() const { return static_cast<long>(transmissions) * message_size; }
};

/// Simulates designs. Thread-safe: Evaluate only reads shared state.
class Evaluator {
 public:
  /// Every design runs on the scenario's plant and on each of `extra_plants` (robustness:
  /// seeded parameter draws); the results are aggregated by TuneSpec::robust_aggregate.
  Evaluator(const TuneSpec& spec, const BuiltLoop& base,
            std::vector<std::shared_ptr<const Model>> extra_plants = {});
  Evaluation Evaluate(const Design& d) const;
  /// Runs a prepared loop: on L.plant, then on each extra plant; aggregates.
  Evaluation EvaluateSpec(LoopSpec L) const;
  /// The loop of a design (gamma resolved like BuildLoop does for gamma: auto).
  /// Returns false when no admissible gamma exists at X0 or the design's controller options
  /// are inconsistent (then `why`, if given, says which).
  bool MakeSpec(const Design& d, LoopSpec* spec, std::string* why = nullptr) const;
  /// Scores one run of `spec` (cost with the scenario's weights, constraints).
  Evaluation Score(const LoopSpec& spec, const RunResult& r) const;
  int baseline_samples() const { return baseline_samples_; }
  double q0() const { return q0_; }
  const std::vector<std::string>& factorization_names() const { return fnames_; }
  double r0() const { return r0_; }

 private:
  TuneSpec spec_;
  const BuiltLoop& base_;
  std::vector<std::shared_ptr<const Model>> plants_;
  Eigen::MatrixXd Qa0_, R0_;
  double q0_ = 1, r0_ = 1;
  std::vector<std::string> fnames_;
  int baseline_samples_ = 1;
};

/// The design a built scenario loop uses (gamma_ratio NaN for a fixed numeric gamma unless
/// `need_ratio`, then gamma / gamma*(X0)).
Design DesignFromLoop(const BuiltLoop& b, bool need_ratio);

/// I_W = sum_i u_i^T W u_i int e^{-2 alpha t} dt over the hold intervals of the run's design
/// input (the command held after each sample's decision).
double HeldInputIntegral(const RunResult& r, const Eigen::MatrixXd& W, double alpha, double T,
                         double t_final);

/// Round to `digits` significant digits (the written YAML then reads back the same double).
double RoundSignificant(double v, int digits = 10);

}  // namespace etsdre
