#include "etsdre/synthesis/control/sdre_controller.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace etsdre {

const char* ToString(TriggerMode m) { return m == TriggerMode::kEvent ? "event" : "periodic"; }

const char* ToString(InfeasiblePolicy p) {
  switch (p) {
    case InfeasiblePolicy::kFail:
      return "fail";
    case InfeasiblePolicy::kHold:
      return "hold";
    case InfeasiblePolicy::kRaiseGamma:
      return "raise_gamma";
  }
  return "?";
}

const char* ToString(SampleAction a) {
  switch (a) {
    case SampleAction::kSolved:
      return "solved";
    case SampleAction::kHeld:
      return "held";
    case SampleAction::kRaisedGamma:
      return "raised_gamma";
    case SampleAction::kFailed:
      return "failed";
  }
  return "?";
}

const char* ToString(OffsetFree o) {
  switch (o) {
    case OffsetFree::kNone:
      return "none";
    case OffsetFree::kDisturbanceModel:
      return "disturbance_model";
    case OffsetFree::kIntegral:
      return "integral";
  }
  return "?";
}

const char* ToString(AntiWindup a) { return a == AntiWindup::kNone ? "none" : "conditional"; }

const char* ToString(RateLimit r) { return r == RateLimit::kNone ? "none" : "stops"; }

void ClipRateToStops(const VecRef& u, const std::vector<InputBound>& bounds, double T,
                     Eigen::VectorXd& c) {
  for (Eigen::Index j = 0; j < c.size(); ++j)
    c(j) = std::clamp(c(j), (bounds[j].lower - u(j)) / T, (bounds[j].upper - u(j)) / T);
}

const char* ToString(HoldKind h) {
  switch (h) {
    case HoldKind::kZoh:
      return "zoh";
    case HoldKind::kGenerator:
      return "generator";
    case HoldKind::kPacket:
      return "packet";
  }
  return "?";
}

bool ParseHoldKind(const std::string& word, HoldKind* h) {
  for (HoldKind k : {HoldKind::kZoh, HoldKind::kGenerator, HoldKind::kPacket})
    if (word == ToString(k)) {
      *h = k;
      return true;
    }
  return false;
}

const char* ToString(HoldModel h) {
  return h == HoldModel::kNonlinear ? "nonlinear" : "frozen_linear";
}

const char* ToString(PacketLaw p) {
  return p == PacketLaw::kFrozenGain ? "frozen_gain" : "resolved";
}

const char* ToString(PacketPlan p) { return p == PacketPlan::kSdre ? "sdre" : "stops"; }

bool ControllerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(sigma > 0 && sigma <= 1)) return fail("sigma: expected a number in (0, 1]");
  if (!(gamma > 0)) return fail("gamma: expected a positive number (or inf)");
  if (!(gamma_margin > 0) || !std::isfinite(gamma_margin))
    return fail("gamma_margin: expected a positive finite number");
  if (packet_length < 1) return fail("packet_length: expected an integer >= 1");
  // The generator's and the packet's design-model copies carry no integrator states.
  if (hold != HoldKind::kZoh && offset_free == OffsetFree::kIntegral)
    return fail(
        "hold: generator and packet need offset_free none or disturbance_model (the "
        "actuator's model copy has no integrator states)");
  if (packet_plan == PacketPlan::kStops) {
    if (hold == HoldKind::kGenerator)
      return fail("packet_plan: stops needs hold zoh or packet (the generator plans itself)");
    if (plan_horizon < 1 || (hold == HoldKind::kPacket && plan_horizon < packet_length))
      return fail("plan_horizon: expected an integer >= 1 and >= packet_length");
  }
  if (rate_limit == RateLimit::kStops &&
      (!(rate_limit_interval > 0) || !std::isfinite(rate_limit_interval)))
    return fail("rate_limit: stops needs a positive sampling time (rate_limit_interval)");
  if (!(integral_weight > 0) || !std::isfinite(integral_weight))
    return fail("integral_weight: expected a positive finite number");
  std::string sub;
  if (!disturbance_estimator.IsValid(&sub)) return fail(sub);
  if (!trigger_rule.IsValid(&sub)) return fail(sub);
  if (!riccati.IsValid(&sub)) return fail("riccati options: " + sub);
  if (!gamma_star.IsValid(&sub)) return fail("gamma* options: " + sub);
  return true;
}

SdreHinfController::SdreHinfController(TrackingForm& form, const Eigen::MatrixXd& Qa,
                                       const Eigen::MatrixXd& R, const ControllerOptions& options)
    : form_(form),
      Qa_(Qa),
      R_(R),
      options_(options),
      solver_(form.na(), form.nd(), form.m(), form.q(), options.riccati),
      trigger_(form.na(), form.nd(), form.m(), form.q(), options.trigger_rule) {
  std::string err;
  if (!options_.IsValid(&err)) throw std::invalid_argument("controller: " + err);
  const int na = form.na(), np = form.np(), nd = form.nd(), m = form.m();
  if (form.integral_states() && Qa.rows() == np && Qa.cols() == np) {
    Qa_.setZero(na, na);
    Qa_.topLeftCorner(np, np) = Qa;
    Qa_.bottomRightCorner(na - np, na - np).diagonal().setConstant(options_.integral_weight);
  }
  if (Qa_.rows() != na || Qa_.cols() != na)
    throw std::invalid_argument(
        "controller: Q must be " + std::to_string(np) + "x" + std::to_string(np) +
        (na != np ? " or " + std::to_string(na) + "x" + std::to_string(na) : std::string()));
  if (R.rows() != m || R.cols() != m)
    throw std::invalid_argument("controller: R must be " + std::to_string(m) + "x" +
                                std::to_string(m));
  Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("controller: R must be positive definite");
  Rinv_ = llt.solve(Eigen::MatrixXd::Identity(m, m));
  if ((options_.offset_free == OffsetFree::kDisturbanceModel) != form.disturbance_states())
    throw std::invalid_argument(
        "controller: offset_free: disturbance_model needs a tracking form with disturbance "
        "states, and only then");
  if ((options_.offset_free == OffsetFree::kIntegral) != form.integral_states())
    throw std::invalid_argument(
        "controller: offset_free: integral needs a tracking form with integral states, and only "
        "then");
  if (options_.rate_limit == RateLimit::kStops && !form.augmented())
    throw std::invalid_argument(
        "controller: rate_limit: stops needs input augmentation (saturation: augment)");
  d_hat_.setZero(form.disturbance_states() ? form.q() : 0);
  q_.setZero(form.ni());
  e_tracked_.setZero(form.ni());
  frozen_.assign(form.ni(), 0);
  bounds_ = form.model().input_bounds();
  xi_.setZero(na);
  e_.setZero(na);
  candidate_.setZero(m);
  tmp_m_.setZero(m);
  zd_buffer_.setZero(nd);
  P11_.setZero(na, na);
  P12_.setZero(na, nd);
  K1_.setZero(m, na);
  K2_.setZero(m, nd);
}

bool SdreHinfController::Solve(double gamma) {
  const GameRiccatiSummary& s =
      solver_.Solve(form_.Aa(), form_.Aad(), form_.Ad(), form_.B1a(), form_.B2a(), Qa_, R_, gamma);
  if (!s.ok()) return false;
  P11_ = solver_.P11();
  P12_ = solver_.P12();
  // K = R^-1 B1a^T [P11, P12]; tmp via K1_ = (B1a^T P11), then scale by R^-1.
  K1_.noalias() = form_.B1a().transpose() * P11_;
  K2_.noalias() = form_.B1a().transpose() * P12_;
  if (R_.rows() == 1) {
    K1_ *= Rinv_(0, 0);
    K2_ *= Rinv_(0, 0);
  } else {
    K1_ = (Rinv_ * K1_).eval();
    K2_ = (Rinv_ * K2_).eval();
  }
  have_admissible_ = true;
  return true;
}

double SdreHinfController::GammaStarHere(double hint, double relative_tolerance) {
  GammaStarOptions go = options_.gamma_star;
  go.relative_tolerance = std::max(go.relative_tolerance, relative_tolerance);
  const GammaStarResult r = FindGammaStar(form_.Aa(), form_.Aad(), form_.Ad(), form_.B1a(),
                                          form_.B2a(), Qa_, R_, go, options_.riccati, hint);
  return r.found ? r.gamma_star : std::numeric_limits<double>::quiet_NaN();
}

void SdreHinfController::IntegrateSampledError(double t, bool first) {
  if (first) {
    q_.setZero();
  } else {
    const double h = t - t_previous_;
    for (int k = 0; k < q_.size(); ++k)
      if (!frozen_[k]) q_(k) += h * e_tracked_(k);
  }
  t_previous_ = t;
}

void SdreHinfController::DecideFreeze(const VecRef& u, const VecRef& held_next) {
  const int np = form_.np();
  for (int k = 0; k < q_.size(); ++k) {
    e_tracked_(k) = e_(form_.tracked()[k]);
    bool freeze = false;
    if (options_.anti_windup == AntiWindup::kConditional) {
      for (int j = 0; j < form_.m(); ++j) {
        const double s = form_.augmented() ? u(j) : held_next(j);
        const double push = -K1_(j, np + k) * e_tracked_(k);  // change of the command's j
        freeze =
            freeze || (s >= bounds_[j].upper && push > 0) || (s <= bounds_[j].lower && push < 0);
      }
    }
    frozen_[k] = freeze ? 1 : 0;
  }
}

SampleDecision SdreHinfController::Sample(double t, const VecRef& x, const VecRef& u,
                                          const VecRef& zd, const VecRef& held, bool first) {
  SampleDecision d;
  form_.Evaluate(x, u);
  const int n = static_cast<int>(x.size());
  xi_.head(n) = x;
  if (form_.augmented()) xi_.segment(n, form_.m()) = u;
  const bool with_q = form_.integral_states();
  if (with_q) {
    IntegrateSampledError(t, first);
    xi_.tail(q_.size()) = q_;  // H_d's integrator rows are zero: e_I = [e; q]
  }
  e_ = xi_;
  const bool with_d = form_.disturbance_states();
  if (with_d) {
    // z = [z_d; d_hat]: H_d's d_hat columns are zero.
    zd_buffer_.head(form_.nr()) = zd;
    zd_buffer_.tail(form_.q()) = d_hat_;
    e_.noalias() -= form_.Hd() * zd_buffer_;
  } else if (zd.size() > 0) {
    e_.noalias() -= form_.Hd() * zd;
  }

  d.gamma = options_.gamma;
  // After a sample where the nominal gamma was not admissible the warm start is from another
  // gamma (raised) or stale (held): solve cold, straight by Schur, instead of letting Newton
  // iterate towards a solution that may not exist.
  if (nominal_infeasible_) solver_.ResetWarmStart();
  const bool solved = Solve(options_.gamma);
  nominal_infeasible_ = !solved;
  d.status = solver_.summary().status;
  if (!solved) {
    d.infeasible = true;
    switch (options_.on_infeasible) {
      case InfeasiblePolicy::kFail:
        d.admissible = false;
        d.action = SampleAction::kFailed;
        return d;
      case InfeasiblePolicy::kHold:
        if (!have_admissible_) {
          d.admissible = false;
          d.action = SampleAction::kFailed;
          return d;
        }
        d.action = SampleAction::kHeld;
        break;
      case InfeasiblePolicy::kRaiseGamma: {
        // gamma* is needed only to within a fraction of the margin that is added to it.
        const double gs = GammaStarHere(gamma_star_hint_, options_.gamma_margin / 10);
        if (!std::isfinite(gs) || !Solve((1.0 + options_.gamma_margin) * gs)) {
          d.admissible = false;
          d.action = SampleAction::kFailed;
          return d;
        }
        gamma_star_hint_ = gs;
        d.gamma_star = gs;
        d.gamma = (1.0 + options_.gamma_margin) * gs;
        d.action = SampleAction::kRaisedGamma;
        break;
      }
    }
  }
  if (options_.compute_gamma_star && std::isnan(d.gamma_star)) {
    d.gamma_star = GammaStarHere(gamma_star_hint_);
    if (std::isfinite(d.gamma_star)) gamma_star_hint_ = d.gamma_star;
  }

  // (7): u~_c = -K [e; z_d].
  candidate_.noalias() = -K1_ * e_;
  if (with_d)
    candidate_.noalias() -= K2_ * zd_buffer_;
  else if (zd.size() > 0)
    candidate_.noalias() -= K2_ * zd;

  if (options_.rate_limit == RateLimit::kStops)
    ClipRateToStops(u, bounds_, options_.rate_limit_interval, candidate_);

  TriggerInputs in;
  in.sigma = options_.sigma;
  in.gamma = d.gamma;
  in.discount = std::exp(-2.0 * form_.alpha() * t);
  in.e = &e_;
  in.P11 = &P11_;
  in.P12 = &P12_;
  in.B1a = &form_.B1a();
  in.B2a = &form_.B2a();
  in.Qa = &Qa_;
  in.R = &R_;
  in.u_candidate = &candidate_;
  tmp_m_ = held;
  in.u_held = &tmp_m_;
  if (!with_d) zd_buffer_ = zd;
  in.zd = &zd_buffer_;
  in.Aa = &form_.Aa();
  in.Aad = &form_.Aad();
  in.Ad = &form_.Ad();
  in.alpha = form_.alpha();
  in.t = t;
  d.rule = trigger_.Decide(in, first, first || options_.trigger == TriggerMode::kPeriodic);
  d.eta = d.rule.eta;
  d.transmit = d.rule.transmit;
  if (with_q) {
    if (d.transmit)
      DecideFreeze(u, candidate_);
    else
      DecideFreeze(u, held);
  }
  return d;
}

}  // namespace etsdre
