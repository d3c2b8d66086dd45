#include "etsdre/synthesis/control/event_trigger.h"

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

}  // namespace etsdre
