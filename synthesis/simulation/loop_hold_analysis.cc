#include "etsdre/synthesis/simulation/loop_hold_analysis.h"

#include <stdexcept>

#include "etsdre/synthesis/control/tracking_form.h"

namespace etsdre {
namespace {

LoopHoldAnalysis Fail(LoopHoldAnalysis r, HoldStatus s, const std::string& what,
                      const std::string& message) {
  r.status = s;
  r.message = what + ": " + message;
  return r;
}

}  // namespace

LoopHoldAnalysis AnalyzeLoopHold(const LoopSpec& loop, double set_point,
                                 const LoopHoldOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) throw std::invalid_argument("hold analysis: " + err);
  if (!loop.design) throw std::invalid_argument("hold analysis: no design model");
  if (!loop.augment_input)
    throw std::invalid_argument(
        "hold analysis: needs input augmentation (the actuator holds the rate command u~; "
        "simulation.saturation: augment)");
  const std::vector<int> tracked = loop.reference.TrackedStates();
  if (tracked.size() != 1)
    throw std::invalid_argument(
        "hold analysis: needs exactly one tracked state, the reference has " +
        std::to_string(tracked.size()));
  if (loop.reference.size() != 1)
    throw std::invalid_argument(
        "hold analysis: needs a set-point reference (one steps component), the exosystem has " +
        std::to_string(loop.reference.size()) + " states");
  const Model& model = *loop.design;
  const int n = model.num_states(), m = model.num_inputs();

  LoopHoldAnalysis r;
  r.tracked_state = tracked[0];
  r.set_point = set_point;
  r.gamma_scenario = loop.controller.gamma;
  // The exosystem at the set-point: its one state (a steps component's level).
  const Eigen::VectorXd zd = Eigen::VectorXd::Constant(1, set_point);

  r.trim = FindTrim(model, {r.tracked_state}, Eigen::VectorXd::Constant(1, set_point),
                    Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(m));
  if (!r.trim.ok()) return Fail(r, r.trim.status, "trim", r.trim.message);
  TrackingForm form(model, loop.reference, loop.sdc_weights, loop.augment_input, loop.alpha);
  r.gain = SdreGainAt(form, loop.Qa, loop.R, loop.controller.gamma, r.trim.x, r.trim.u, zd,
                      loop.controller.gamma_margin);
  if (!r.gain.ok()) return Fail(r, r.gain.status, "gain at the trim", r.gain.message);
  AugmentedLinearization(r.trim, &r.A, &r.B);
  HoldBoundOptions bo = options.bound;
  bo.sampling_time = loop.simulation.sampling_time;
  r.frozen = FindHoldBound(r.A, r.B, r.gain.K, bo);
  if (!r.frozen.ok()) return Fail(r, r.frozen.status, "bound (frozen gain)", r.frozen.message);
  if (!options.law_at_equilibrium) return r;

  TrimOptions to;
  to.tolerance = 1e-11;  // the u~ rows carry the Riccati solve's rounding
  r.equilibrium = FindSdreEquilibrium(form, loop.Qa, loop.R, r.gain.gamma, zd, r.trim.x, r.trim.u,
                                      Eigen::VectorXd(), to);
  if (!r.equilibrium.ok())
    return Fail(r, r.equilibrium.status, "SDRE equilibrium", r.equilibrium.message);
  r.law = SdreLawLinearization(form, loop.Qa, loop.R, r.gain.gamma, r.equilibrium.x,
                               r.equilibrium.u, zd);
  if (!r.law.ok()) return Fail(r, r.law.status, "law linearization", r.law.message);
  AugmentedLinearization(r.equilibrium, &r.A_eq, &r.B_eq);
  r.law_bound = FindHoldBound(r.A_eq, r.B_eq, r.law.K, bo);
  if (!r.law_bound.ok())
    return Fail(r, r.law_bound.status, "bound (law linearization)", r.law_bound.message);
  return r;
}

}  // namespace etsdre
