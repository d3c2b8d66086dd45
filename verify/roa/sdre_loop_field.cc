#include "etsdre/verify/roa/sdre_loop_field.h"

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

namespace etsdre {

SdreLoopField::SdreLoopField(const LoopSpec& spec, double t_ref) : spec_(spec) {
  if (!spec.plant || !spec.design) throw std::invalid_argument("SdreLoopField: models not set");
  const Model& d = *spec.design;
  n_ = d.num_states();
  m_ = d.num_inputs();
  if (m_ == 0) throw std::invalid_argument("SdreLoopField: the model has no inputs");
  if (spec.reference.Fd().size() > 0 && spec.reference.Fd().cwiseAbs().maxCoeff() != 0)
    throw std::invalid_argument(
        "the region of attraction of a loop needs a constant reference (steps only): the "
        "reference has oscillating components");
  if (spec.controller.rate_limit != RateLimit::kNone)
    throw std::invalid_argument(
        "the region of attraction is of the continuous-time law (7): controller.rate_limit: "
        "stops (a clamp over the sampling interval) is not supported there; use rate_limit: "
        "none");
  form_ = std::make_unique<TrackingForm>(d, spec.reference, spec.sdc_weights, spec.augment_input,
                                         spec.alpha);
  ctrl_ = std::make_unique<SdreHinfController>(*form_, spec.Qa, spec.R, spec.controller);
  na_ = form_->na();
  zd_ = spec.reference.StateAt(t_ref);
  xd_ = zd_.size() > 0 ? Eigen::VectorXd(form_->Hd() * zd_) : Eigen::VectorXd::Zero(na_);
  e_eq_ = Eigen::VectorXd::Zero(na_);
  names_ = d.state_names();
  if (spec.augment_input)
    for (const auto& u : d.input_names()) names_.push_back(u);
  for (auto& s : names_) s = "e_" + s;
  bounds_ = spec.plant->input_bounds();
  held_ = Eigen::VectorXd::Zero(m_);
  f_.resize(n_);
  u_sat_.resize(m_);
  b1_.resize(n_, m_);
  const int q = spec.plant->num_disturbances();
  b2_.resize(n_, q);
  w_ = spec.disturbance.size() == q ? spec.disturbance : Eigen::VectorXd::Zero(q);
}

SdreLoopField::~SdreLoopField() = default;

Eigen::VectorXd SdreLoopField::DesignState(const VecRef& e) const { return e + e_eq_ + xd_; }

bool SdreLoopField::Control(const VecRef& e, Eigen::VectorXd* xi) const {
  *xi = DesignState(e);
  if (!xi->allFinite()) return false;
  const Eigen::VectorXd x = xi->head(n_);
  const Eigen::VectorXd u = spec_.augment_input ? Eigen::VectorXd(xi->tail(m_)) : held_;
  const SampleDecision dec = ctrl_->Sample(0.0, x, u, zd_, held_, /*first=*/true);
  return dec.admissible && ctrl_->candidate().allFinite();
}

bool SdreLoopField::Eval(const VecRef& e, VecOut g) const {
  Eigen::VectorXd xi;
  if (!Control(e, &xi)) return false;
  const Eigen::VectorXd x = xi.head(n_);
  const Eigen::VectorXd& cmd = ctrl_->candidate();
  for (int j = 0; j < m_; ++j)
    u_sat_(j) = Saturate(spec_.augment_input ? xi(n_ + j) : cmd(j), bounds_[j]);
  spec_.plant->Drift(x, f_);
  spec_.plant->InputMatrix(x, b1_);
  g.head(n_) = f_ + b1_ * u_sat_;
  if (w_.size() > 0 && spec_.disturbance.size() > 0) {
    spec_.plant->DisturbanceMatrix(x, b2_);
    g.head(n_) += b2_ * w_;
  }
  if (spec_.augment_input) g.tail(m_) = cmd;
  return g.allFinite();
}

bool SdreLoopField::P11At(const VecRef& e, Eigen::MatrixXd* P) const {
  Eigen::VectorXd xi;
  if (!Control(e, &xi)) return false;
  *P = ctrl_->P11();
  return P->allFinite();
}

bool SdreLoopField::FindEquilibrium(double tolerance, int max_iterations) {
  Eigen::VectorXd e = Eigen::VectorXd::Zero(na_), g(na_), step(na_);
  Eigen::MatrixXd J(na_, na_);
  for (int it = 0; it < max_iterations; ++it) {
    if (!Eval(e, g)) return false;
    if (g.norm() <= tolerance * (1.0 + e.norm())) {
      e_eq_ += e;
      return true;
    }
    if (!Jacobian(e, J)) return false;
    step = J.partialPivLu().solve(-g);
    // Damped: halve until the residual decreases.
    double s = 1.0;
    Eigen::VectorXd gt(na_);
    const double g0 = g.norm();
    for (int k = 0; k < 30; ++k, s *= 0.5)
      if (Eval(e + s * step, gt) && gt.norm() < g0) break;
    e += s * step;
  }
  return false;
}

std::unique_ptr<StateDependentLyapunov> SdreCandidate(const SdreLoopField& field) {
  auto p = [&field](const VecRef& e, Eigen::MatrixXd* P) { return field.P11At(e, P); };
  return std::make_unique<StateDependentLyapunov>(field.dim(), p, "sdre");
}

std::unique_ptr<PolynomialLyapunov> FrozenSdreCandidate(const SdreLoopField& field) {
  Eigen::MatrixXd P;
  if (!field.P11At(Eigen::VectorXd::Zero(field.dim()), &P))
    throw std::runtime_error(
        "the game Riccati equation (8) has no admissible solution at the loop's equilibrium");
  return PolynomialLyapunov::Quadratic(P, "sdre_frozen");
}

}  // namespace etsdre
