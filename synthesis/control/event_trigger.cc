#include "etsdre/synthesis/control/event_trigger.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace etsdre {

double EventTrigger::Eta(const TriggerInputs& in) {
  const Eigen::VectorXd& e = *in.e;
  p_.noalias() = (*in.P11) * e;
  if (in.zd->size() > 0) p_.noalias() += (*in.P12) * (*in.zd);
  double disturbance = 0;
  if (in.B2a->cols() > 0) {
    b2p_.noalias() = in.B2a->transpose() * p_;
    disturbance = b2p_.squaredNorm() / (in.gamma * in.gamma);
  }
  ru_.noalias() = (*in.R) * (*in.u_candidate);
  qe_.noalias() = (*in.Qa) * e;
  const double state_cost = e.dot(qe_);
  const double input_cost = in.u_candidate->dot(ru_);
  decrease_ = in.discount * (state_cost + input_cost - disturbance);
  du_ = *in.u_held - *in.u_candidate;
  b1du_.noalias() = (*in.B1a) * du_;
  const double cross = 2.0 * p_.dot(b1du_);
  return (in.sigma - 1.0) * decrease_ + in.discount * cross;
}

const char* ToString(TriggerRule r) {
  switch (r) {
    case TriggerRule::kStatic:
      return "static";
    case TriggerRule::kMixed:
      return "mixed";
    case TriggerRule::kDynamic:
      return "dynamic";
    case TriggerRule::kPredictive:
      return "predictive";
  }
  return "?";
}

bool ParseTriggerRule(const std::string& word, TriggerRule* r) {
  for (TriggerRule k :
       {TriggerRule::kStatic, TriggerRule::kMixed, TriggerRule::kDynamic, TriggerRule::kPredictive})
    if (word == ToString(k)) {
      *r = k;
      return true;
    }
  return false;
}

double TriggerRuleOptions::MinTheta(double rate, double T) { return std::expm1(rate * T) / rate; }

bool TriggerRuleOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(floor >= 0) || !std::isfinite(floor))
    return fail("trigger_floor: expected a finite number >= 0");
  if (!(rate > 0) || !std::isfinite(rate))
    return fail("trigger_rate: expected a positive finite number [1/s]");
  if (!(theta > 0) || !std::isfinite(theta))
    return fail("trigger_theta: expected a positive finite number");
  if (!(nu0 >= 0) || !std::isfinite(nu0)) return fail("trigger_nu0: expected a finite number >= 0");
  if (!(sampling_time >= 0) || !std::isfinite(sampling_time))
    return fail("trigger_rule sampling_time: expected a finite time >= 0 [s]");
  return true;
}

void MatrixExponential(const Eigen::MatrixXd& A, double h, Eigen::MatrixXd* out,
                       Eigen::MatrixXd* term, Eigen::MatrixXd* tmp) {
  const double norm = (A.cwiseAbs().colwise().sum().maxCoeff()) * std::abs(h);  // ||A h||_1
  int s = 0;
  if (norm > 0.5) s = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const double scale = h / std::ldexp(1.0, s);
  out->setIdentity();
  term->setIdentity();
  for (int k = 1; k <= 16; ++k) {
    tmp->noalias() = (*term) * A;
    *term = (scale / k) * (*tmp);
    *out += *term;
  }
  for (int i = 0; i < s; ++i) {
    tmp->noalias() = (*out) * (*out);
    out->swap(*tmp);
  }
}

TriggerRuleEvaluator::TriggerRuleEvaluator(int na, int nd, int m, int q,
                                           const TriggerRuleOptions& options)
    : options_(options), eta_(na, m, q), nu_(options.nu0), na_(na), nd_(nd), m_(m), llt_(na) {
  std::string err;
  if (!options_.IsValid(&err)) throw std::invalid_argument("controller: " + err);
  const int N = na + nd + m;
  M_.setZero(N, N);
  phi_.setZero(N, N);
  term_.setZero(N, N);
  tmp_.setZero(N, N);
  y_.setZero(N);
  y1_.setZero(na + nd);
  p1_.setZero(na);
  w_.setZero(na);
  // Factored once (of I) so that info() is set: LLT(na) leaves it uninitialized, and copying or
  // moving the evaluator would read that enum (UBSan: invalid load of ComputationInfo). Decide
  // factors P11 before every use.
  llt_.compute(Eigen::MatrixXd::Identity(na, na));
}

double TriggerRuleEvaluator::ErrorLyapunov(const Eigen::VectorXd& p, double discount) {
  if (llt_.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  w_ = p;
  llt_.solveInPlace(w_);
  return discount * p.dot(w_);
}

double TriggerRuleEvaluator::PredictedLyapunov(const TriggerInputs& in, const Eigen::VectorXd& u,
                                               double discount) {
  y_.head(na_) = *in.e;
  y_.segment(na_, nd_) = *in.zd;
  y_.tail(m_) = u;
  y1_.noalias() = phi_.topRows(na_ + nd_) * y_;
  p1_.noalias() = (*in.P11) * y1_.head(na_);
  if (nd_ > 0) p1_.noalias() += (*in.P12) * y1_.tail(nd_);
  return ErrorLyapunov(p1_, discount);
}

void TriggerRuleEvaluator::Predict(const TriggerInputs& in, double T, TriggerRecord* rec) {
  // M = [[A_p, A_p H_d - H_d F_d, B1a], [0, F_d, 0], [0, 0, 0]] (physical), Phi = exp(M T).
  M_.topLeftCorner(na_, na_) = *in.Aa;
  M_.topLeftCorner(na_, na_).diagonal().array() += in.alpha;
  if (nd_ > 0) {
    M_.block(0, na_, na_, nd_) = *in.Aad;
    M_.block(na_, na_, nd_, nd_) = *in.Ad;
    M_.block(na_, na_, nd_, nd_).diagonal().array() += in.alpha;
  }
  M_.block(0, na_ + nd_, na_, m_) = *in.B1a;
  MatrixExponential(M_, T, &phi_, &term_, &tmp_);
  const double next_discount = in.discount * std::exp(-2.0 * in.alpha * T);
  rec->v_held = PredictedLyapunov(in, *in.u_held, next_discount);
  rec->v_candidate = PredictedLyapunov(in, *in.u_candidate, next_discount);
}

TriggerRecord TriggerRuleEvaluator::Decide(const TriggerInputs& in, bool first, bool force) {
  TriggerRecord rec;
  const TriggerRule rule = options_.rule;
  if (rule == TriggerRule::kStatic) {  // the paper's rule, exactly as (11)-(12)
    rec.eta = first ? 0.0 : eta_.Eta(in);
    rec.decrease = first ? 0.0 : eta_.last_decrease();
    rec.transmit = force || rec.eta >= 0;
    return rec;
  }
  // The interval since the last sample: nu advances over it (exactly), and it is the
  // prediction horizon when options().sampling_time is 0 (uniform sampling).
  const double dt = first ? 0.0 : in.t - t_prev_;
  if (rule == TriggerRule::kDynamic) {
    if (first) {
      nu_ = options_.nu0;
    } else {
      const double l = options_.rate;
      nu_ = std::max(0.0, std::exp(-l * dt) * nu_ - std::expm1(-l * dt) / l * slack_);
    }
  }
  const double eta = eta_.Eta(in);
  rec.eta = first ? 0.0 : eta;
  rec.decrease = eta_.last_decrease();
  llt_.compute(*in.P11);
  rec.v = ErrorLyapunov(eta_.last_p(), in.discount);
  const double horizon = options_.sampling_time > 0 ? options_.sampling_time : dt;
  bool fire = true;
  switch (rule) {
    case TriggerRule::kStatic:
      break;
    case TriggerRule::kMixed:
      fire = eta >= options_.floor * in.discount;
      break;
    case TriggerRule::kDynamic:
      rec.nu = nu_;
      fire = options_.theta * eta > nu_;
      break;
    case TriggerRule::kPredictive:
      if (horizon > 0) {
        Predict(in, horizon, &rec);
        // NaN (P11 not positive definite) compares false: transmit.
        rec.v_threshold =
            rec.v + in.sigma * (rec.v_candidate - rec.v) + options_.floor * horizon * in.discount;
        fire = !(rec.v_held <= rec.v_threshold);
      }
      break;
  }
  rec.transmit = force || fire;
  // s^+ of the command applied over the coming interval (E = 0 after a transmission).
  slack_ = rec.transmit ? (1.0 - in.sigma) * rec.decrease : -eta;
  t_prev_ = in.t;
  return rec;
}

}  // namespace etsdre
