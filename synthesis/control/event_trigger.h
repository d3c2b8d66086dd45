// etsdre/synthesis/control/event_trigger.h — the Lyapunov-based event trigger, paper (10)-(12).
//
// With X = e^{-alpha t} [e; z_d], K = R^-1 B1^T P, the candidate U_c = -K X and the input the
// actuator currently applies U_h (the last transmitted command, held):
//
//     eta = X^T Psi11 X + 2 X^T P E,     E = B1 (U_h - U_c),                   (11)
//     Psi11 = (sigma - 1) (Qt + K^T R K - gamma^-2 P B2 B2^T P),               (12)
//
// and the controller transmits U_c when eta >= 0 (Theorem 1, sampled as in Remark 4). eta < 0
// is exactly Vdot <= -sigma X^T (Qt + K^T R K - gamma^-2 P B2 B2^T P) X, inequality (15), for
// V = X^T P X with P frozen at the sample.
//
// In the tracking form B1, B2 and Qt live in the first block only, so with p = P11 e + P12 z_d
// (the first block of P [e; z_d]) the trigger needs only P11 and P12:
//     X^T Qt X = e^T Qa e,   X^T K^T R K X = U_c^T R U_c,   |B2^T P X|^2 = |B2a^T p|^2,
//     X^T P E = p^T B1a (U_h - U_c),
// all multiplied by e^{-2 alpha t}. Choice recorded in docs/paper-notes.md: the actuator holds
// the physical command u~ (zero-order hold), so U_h(t) = e^{-alpha t} u~_held, not U(t_k).
#pragma once

#include <Eigen/Core>

namespace etsdre {

/// Quantities the trigger reads; all undiscounted (physical) except where noted.
struct TriggerInputs {
  double sigma = 1;
  double gamma = 1;
  double discount = 1;  ///< e^{-2 alpha t}
  const Eigen::VectorXd* e = nullptr;
  const Eigen::VectorXd* zd = nullptr;
  const Eigen::MatrixXd* P11 = nullptr;
  const Eigen::MatrixXd* P12 = nullptr;
  const Eigen::MatrixXd* B1a = nullptr;
  const Eigen::MatrixXd* B2a = nullptr;  ///< may have 0 columns
  const Eigen::MatrixXd* Qa = nullptr;
  const Eigen::MatrixXd* R = nullptr;
  const Eigen::VectorXd* u_candidate = nullptr;  ///< u~_c = -K [e; z_d]
  const Eigen::VectorXd* u_held = nullptr;       ///< the command the actuator holds
};

/// Evaluates eta of (11) without allocating (workspace sized at construction).
class EventTrigger {
 public:
  EventTrigger(int na, int m, int q) : p_(na), qe_(na), b2p_(q), du_(m), b1du_(na), ru_(m) {}
  /// eta (discounted: the value of (11) in the paper's X coordinates).
  double Eta(const TriggerInputs& in);
  /// The last evaluation's decrease term X^T (Qt + K^T R K - gamma^-2 P B2 B2^T P) X.
  double last_decrease() const { return decrease_; }

 private:
  Eigen::VectorXd p_, qe_, b2p_, du_, b1du_, ru_;
  double decrease_ = 0;
};

}  // namespace etsdre
