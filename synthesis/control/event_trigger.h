// etsdre/synthesis/control/event_trigger.h — the Lyapunov-based event trigger, paper (10)-(12),
// and the family of sampled trigger rules built on it (docs/triggers.md).
//
// With X = e^{-alpha t} [e; z_d], K = R^-1 B1^T P, the candidate U_c = -K X and the input the
// actuator applies at this sample if nothing is sent, U_h (the `held` command: the last
// transmitted command under a zero-order hold, the plan's value under a model-based hold):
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
// the physical command u~, so U_h(t) = e^{-alpha t} u~_held, not U(t_k).
//
// The rules (TriggerRule; all decided at the samples t_i = iT, Remark 4). Write, at sample i,
// D_i = X^T (Qt + K^T R K - gamma^-2 P B2 B2^T P) X (the decrease term, last_decrease()),
// C_i = 2 X^T P E, so eta_i = C_i - (1 - sigma) D_i and the frozen Vdot_i = -D_i + C_i
// (w the worst case gamma^-2 B2^T P X). The slack s_i = -eta_i gives Vdot_i = -sigma D_i - s_i.
//   static:     transmit iff eta_i >= 0. Skipped samples: Vdot_i < -sigma D_i.
//   mixed:      transmit iff eta_i >= eps e^{-2 alpha t_i}  (absolute floor eps >= 0, after
//               Donkers and Heemels 2012). Skipped samples: Vdot_i < -sigma D_i + eps e^{-2 alpha
//               t}, so Vdot_i < 0 wherever D_i > eps e^{-2 alpha t_i} / sigma. With the error
//               Lyapunov function V_e below and D_i = e^{-2 alpha t} eps_e^T Dm eps_e (a rest
//               point with Qa e_bar = 0, the offset-free design), V_e decreases outside the
//               level set {V_e <= eps e^{-2 alpha t} / (sigma kappa)}, kappa = lambda_min of
//               P11^{-1/2} Dm P11^{-1/2}, Dm = Qa + P11 (B1a R^-1 B1a^T - gamma^-2 B2a B2a^T) P11.
//               eps = 0 is static.
//   dynamic:    an internal variable nu >= 0 (after Girard 2015), derived for the sampled loop.
//               Over [t_i, t_i + T) Remark 4 holds Vdot at its sample value Vdot_i^+ =
//               -sigma D_i - s_i^+ (s_i^+ the slack of the command actually applied: -eta_i when
//               skipped, (1 - sigma) D_i when transmitted, since then E = 0); nu obeys
//               nudot = -lambda nu + s_i^+ exactly, i.e.
//                   nu_{i+1} = max(0, e^{-lambda T} nu_i + c s_i^+),  c = (1 - e^{-lambda T}) /
//                   lambda
//               (T the actual spacing t_{i+1} - t_i).
//               Transmit iff theta eta_i > nu_i (i.e. nu_i + theta s_i < 0); with
//               theta >= theta_T = (e^{lambda T} - 1) / lambda a skipped sample keeps
//               nu_{i+1} >= e^{-lambda T} nu_i - c nu_i / theta >= 0 without the max. Guarantee
//               (W = V + nu, V advanced by T Vdot_i^+): W_{i+1} - W_i = -sigma T D_i -
//               lambda int_0^T nu <= -sigma T D_i, and nu_i >= 0 at every sample. nu = 0 and
//               theta -> inf give static; nu lets a skipped sample spend decrease banked earlier.
//   predictive: looks at V of the held plan rather than at eta (eta is linear in E, so it cannot
//               see a held command too strong in the right direction). With p = P11 e + P12 z,
//               V_e = e^{-2 alpha t} p^T P11^-1 p = e^{-2 alpha t} (e - e_bar)^T P11 (e - e_bar),
//               e_bar = -P11^-1 P12 z, which is V(X) minus a function of z alone (so its change
//               over an interval is V's change when the command cannot move z). The frozen
//               tracking-form flow over the next interval (physical coordinates: A_p, A_p H_d -
//               H_d F_d, F_d, B1a) is solved exactly, Phi = exp(M T), for the held command
//               (constant over the interval: exact for a zero-order hold, the plan's value at
//               the sample for a model-based hold) and for the candidate, giving V_h and V_c at
//               t_i + T. Transmit iff
//                   V_h > V_e,i + sigma (V_c - V_e,i) + eps T e^{-2 alpha t_i}.
//               Guarantee at the samples (frozen model, w = 0): whatever was decided,
//               V_e(t_i + T | applied) - V_e,i <= sigma (V_c - V_e,i) + eps T e^{-2 alpha t_i}
//               whenever the candidate does not increase V_e (V_c <= V_e,i); the held plan is
//               kept only while it achieves at least the fraction sigma of the candidate's
//               decrease over the interval (minus the floor).
// Every rule transmits on the first sample and always in periodic mode. Evaluation allocates
// nothing (workspace sized at construction).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <limits>
#include <string>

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
  const Eigen::VectorXd* u_held = nullptr;       ///< the command the actuator applies if not sent
  // Read by the predictive rule only: the frozen tracking-form blocks (tracking_form.h) and
  // its discount alpha (Aa = A_p - alpha I, Ad = F_d - alpha I).
  const Eigen::MatrixXd* Aa = nullptr;
  const Eigen::MatrixXd* Aad = nullptr;
  const Eigen::MatrixXd* Ad = nullptr;
  double alpha = 0;
  double t = 0;  ///< the sample time (dynamic: nu advances over the spacing of the samples)
};

/// Evaluates eta of (11) without allocating (workspace sized at construction).
class EventTrigger {
 public:
  EventTrigger(int na, int m, int q) : p_(na), qe_(na), b2p_(q), du_(m), b1du_(na), ru_(m) {}
  /// eta (discounted: the value of (11) in the paper's X coordinates).
  double Eta(const TriggerInputs& in);
  /// The last evaluation's decrease term X^T (Qt + K^T R K - gamma^-2 P B2 B2^T P) X.
  double last_decrease() const { return decrease_; }
  /// The last evaluation's p = P11 e + P12 z_d (undiscounted).
  const Eigen::VectorXd& last_p() const { return p_; }

 private:
  Eigen::VectorXd p_, qe_, b2p_, du_, b1du_, ru_;
  double decrease_ = 0;
};

/// Which inequality decides a transmission at a sample (header comment, docs/triggers.md).
enum class TriggerRule {
  kStatic,      ///< "static": eta >= 0, the paper's (10)-(12)
  kMixed,       ///< "mixed": eta >= eps e^{-2 alpha t}, an absolute floor
  kDynamic,     ///< "dynamic": theta eta > nu, nu an internal filter variable
  kPredictive,  ///< "predictive": V_e of the held plan at the next sample against the candidate's
};
const char* ToString(TriggerRule r);
/// Parses a ToString word; false when unknown.
bool ParseTriggerRule(const std::string& word, TriggerRule* r);

struct TriggerRuleOptions {
  TriggerRule rule = TriggerRule::kStatic;
  /// eps >= 0 of mixed and predictive (the units of the cost rate e^T Qa e + u~^T R u~).
  double floor = 0;
  /// lambda > 0 [1/s] of dynamic.
  double rate = 1;
  /// theta > 0 of dynamic; the guarantee needs theta >= (e^{lambda T} - 1) / lambda.
  double theta = 1;
  /// nu_0 >= 0 of dynamic.
  double nu0 = 0;
  /// Prediction horizon T [s] of predictive; 0: the spacing of the last two samples (the
  /// sampling time T of Remark 4; nothing is predicted on the first sample, which transmits).
  double sampling_time = 0;
  /// theta_T = (e^{lambda T} - 1) / lambda for the sampling time T: the smallest theta with
  /// nu >= 0 by construction (dynamic).
  static double MinTheta(double rate, double T);
  bool IsValid(std::string* error) const;
};

/// What a rule computed at one sample: what its guarantee is stated in (NaN where the rule
/// does not compute it).
struct TriggerRecord {
  double eta = 0;       ///< (11), discounted (0 on the first sample, as the paper's runs show)
  double decrease = 0;  ///< D_i, discounted
  double nu = 0;        ///< dynamic: nu_i, before this sample's update (0 otherwise)
  double v = std::numeric_limits<double>::quiet_NaN();            ///< V_e,i
  double v_held = std::numeric_limits<double>::quiet_NaN();       ///< predictive: V_h
  double v_candidate = std::numeric_limits<double>::quiet_NaN();  ///< predictive: V_c
  /// predictive: the bound V_h is compared with, V_e,i + sigma (V_c - V_e,i) + eps T e^{-2 alpha t}
  double v_threshold = std::numeric_limits<double>::quiet_NaN();
  bool transmit = false;
};

/// The configured rule with its state (nu) and workspace; one per controller.
class TriggerRuleEvaluator {
 public:
  /// na design states, nd exosystem states, m inputs, q disturbance channels. Throws
  /// std::invalid_argument for invalid options.
  TriggerRuleEvaluator(int na, int nd, int m, int q, const TriggerRuleOptions& options);
  /// Decides at one sample. `force` (first sample, periodic mode) transmits whatever the rule
  /// says; the rule's state still advances. Allocates nothing.
  TriggerRecord Decide(const TriggerInputs& in, bool first, bool force);
  const TriggerRuleOptions& options() const { return options_; }
  /// nu for the next sample (dynamic).
  double nu() const { return nu_; }

 private:
  /// e^{-2 alpha t} p^T P11^-1 p for p of the current Cholesky factor; NaN if P11 is not PD.
  double ErrorLyapunov(const Eigen::VectorXd& p, double discount);
  /// V_e at t + T from the state [e; z; u] propagated by phi_.
  double PredictedLyapunov(const TriggerInputs& in, const Eigen::VectorXd& u, double discount);
  void Predict(const TriggerInputs& in, double horizon, TriggerRecord* rec);

  TriggerRuleOptions options_;
  EventTrigger eta_;
  double nu_ = 0;
  double slack_ = 0;   // s^+ of the last sample
  double t_prev_ = 0;  // time of the last sample
  int na_, nd_, m_;
  // Predictive workspace.
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd M_, phi_, term_, tmp_;
  Eigen::VectorXd y_, y1_, p1_, w_;
};

/// exp(A h) by scaling and squaring (||A h|| / 2^s <= 1/2) of a degree-16 Taylor polynomial
/// (truncation below 1e-19 before squaring), into `out`; term and tmp are workspace of A's
/// size. Allocates nothing when the sizes match.
void MatrixExponential(const Eigen::MatrixXd& A, double h, Eigen::MatrixXd* out,
                       Eigen::MatrixXd* term, Eigen::MatrixXd* tmp);

}  // namespace etsdre
