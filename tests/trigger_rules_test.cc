// The trigger rules (controller.trigger_rule, event_trigger.h): each inequality against a hand
// computation, the predictive rule's prediction against an independent integration of the
// frozen flow, and each rule's guarantee along closed-loop runs on the ROV and the pendulum.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "etsdre/synthesis/control/event_trigger.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::RandomMatrix;
using etsdre::testing::RandomSpd;
using etsdre::testing::SourcePath;

// The matrices and vectors a rule reads, and the inputs pointing at them.
struct Problem {
  Eigen::MatrixXd P11, P12, B1a, B2a, Qa, R, Aa, Aad, Ad;
  Eigen::VectorXd e, zd, uc, uh;
  TriggerInputs in;
  void Wire() {
    in.e = &e;
    in.zd = &zd;
    in.P11 = &P11;
    in.P12 = &P12;
    in.B1a = &B1a;
    in.B2a = &B2a;
    in.Qa = &Qa;
    in.R = &R;
    in.u_candidate = &uc;
    in.u_held = &uh;
    in.Aa = &Aa;
    in.Aad = &Aad;
    in.Ad = &Ad;
  }
};

// A random tracking-form instance (na = 3, nd = 2, m = 1, q = 1) with its inputs wired.
struct Case : Problem {
  explicit Case(std::uint64_t seed, double alpha = 0.01, double t = 1.5) {
    const Eigen::MatrixXd P = RandomSpd(5, seed);
    P11 = P.topLeftCorner(3, 3);
    P12 = P.topRightCorner(3, 2);
    B1a = RandomMatrix(3, 1, seed + 1);
    B2a = RandomMatrix(3, 1, seed + 2);
    Qa = RandomSpd(3, seed + 3);
    R = Eigen::MatrixXd::Constant(1, 1, 2.0);
    Aa = RandomMatrix(3, 3, seed + 4);
    Aad = RandomMatrix(3, 2, seed + 5);
    Ad = RandomMatrix(2, 2, seed + 6) * 0.3;
    e = RandomMatrix(3, 1, seed + 7);
    zd = RandomMatrix(2, 1, seed + 8);
    uc = -(R.inverse() * B1a.transpose() * (P11 * e + P12 * zd));
    uh = uc + RandomMatrix(1, 1, seed + 9);
    in.sigma = 0.35;
    in.gamma = 3.0;
    in.alpha = alpha;
    in.t = t;
    in.discount = std::exp(-2 * alpha * t);
    Wire();
  }
  // D and C of (11)-(12) written out (discounted).
  double D() const {
    const Eigen::VectorXd p = P11 * e + P12 * zd;
    return in.discount * (e.dot(Qa * e) + uc.dot(R * uc) -
                          (B2a.transpose() * p).squaredNorm() / (in.gamma * in.gamma));
  }
  double C() const { return in.discount * 2 * (P11 * e + P12 * zd).dot(B1a * (uh - uc)); }
  double Eta() const { return C() - (1 - in.sigma) * D(); }
};

TriggerRuleOptions Rule(TriggerRule r, double floor = 0, double rate = 1, double theta = 1) {
  TriggerRuleOptions o;
  o.rule = r;
  o.floor = floor;
  o.rate = rate;
  o.theta = theta;
  return o;
}

TEST(trigger_rules, MatrixExponentialAgreesWithEigendecomposition) {
  // A = V diag(d) V^-1 with real d: exp(A h) = V diag(e^{d h}) V^-1, also with a large norm.
  for (double h : {1e-3, 0.2, 7.0}) {
    const Eigen::MatrixXd V = RandomMatrix(6, 6, 11) + 3 * Eigen::MatrixXd::Identity(6, 6);
    Eigen::VectorXd d(6);
    d << -3, -1, -0.2, 0, 0.5, 1.2;
    const Eigen::MatrixXd A = V * d.asDiagonal() * V.inverse();
    const Eigen::MatrixXd ref = V * (d * h).array().exp().matrix().asDiagonal() * V.inverse();
    Eigen::MatrixXd out(6, 6), term(6, 6), tmp(6, 6);
    MatrixExponential(A, h, &out, &term, &tmp);
    EXPECT_LT((out - ref).norm(), 1e-12 * ref.norm()) << h;
  }
}

TEST(trigger_rules, MixedIsEtaAgainstTheDiscountedFloor) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    Case c(seed);
    const double eta = c.Eta();
    // A floor just above and just below eta e^{2 alpha t}: the decision flips there.
    const double eps_at = eta / c.in.discount;
    for (double eps : {0.0, std::abs(eps_at) * 0.5, std::abs(eps_at) * 2}) {
      if (eps < 0) continue;
      TriggerRuleEvaluator ev(3, 2, 1, 1, Rule(TriggerRule::kMixed, eps));
      const TriggerRecord r = ev.Decide(c.in, false, false);
      EXPECT_NEAR(r.eta, eta, 1e-12 * (1 + std::abs(eta)));
      EXPECT_NEAR(r.decrease, c.D(), 1e-12 * (1 + std::abs(c.D())));
      EXPECT_EQ(r.transmit, eta >= eps * c.in.discount) << seed << " eps " << eps;
    }
    // eps = 0 is the static rule.
    TriggerRuleEvaluator st(3, 2, 1, 1, Rule(TriggerRule::kStatic));
    TriggerRuleEvaluator mx(3, 2, 1, 1, Rule(TriggerRule::kMixed, 0));
    EXPECT_EQ(st.Decide(c.in, false, false).transmit, mx.Decide(c.in, false, false).transmit);
  }
}

// nu_{i+1} = max(0, e^{-lambda dt} nu_i + (1 - e^{-lambda dt}) / lambda s_i^+), transmit iff
// theta eta_i > nu_i, over a sequence of samples whose held command is moved by hand.
TEST(trigger_rules, DynamicFollowsTheFilterRecursionByHand) {
  const double lambda = 0.7, theta = 2.0, dt = 0.2;
  TriggerRuleEvaluator ev(3, 2, 1, 1, Rule(TriggerRule::kDynamic, 0, lambda, theta));
  double nu = 0;  // nu0
  int transmitted = 0, skipped = 0;
  for (int i = 0; i < 40; ++i) {
    Case c(100 + i, 0.01, i * dt);
    c.uh = c.uc + 0.05 * std::sin(1.3 * i) * Eigen::VectorXd::Ones(1);  // small and large E
    const bool first = i == 0;
    const TriggerRecord r = ev.Decide(c.in, first, first);
    const double eta = c.Eta();
    EXPECT_NEAR(r.nu, nu, 1e-12 * (1 + nu)) << i;
    EXPECT_GE(r.nu, 0.0);
    const bool fire = first || theta * eta > nu;
    EXPECT_EQ(r.transmit, fire) << i;
    (fire ? transmitted : skipped)++;
    const double slack = fire ? (1 - c.in.sigma) * c.D() : -eta;
    nu = std::max(0.0, std::exp(-lambda * dt) * nu + (1 - std::exp(-lambda * dt)) / lambda * slack);
  }
  EXPECT_GT(transmitted, 1);
  EXPECT_GT(skipped, 1);
}

// The predictive rule's V_h and V_c against an independent classical RK4 integration of the
// frozen physical flow e' = (Aa + alpha I) e + Aad z + B1a u, z' = (Ad + alpha I) z, and V_e
// written as (e - e_bar)^T P11 (e - e_bar), e_bar = -P11^-1 P12 z.
TEST(trigger_rules, PredictiveMatchesAnIntegratedFrozenFlow) {
  const double T = 0.2;
  for (std::uint64_t seed : {5u, 6u, 7u}) {
    Case c(seed);
    TriggerRuleOptions o = Rule(TriggerRule::kPredictive, 0.01);
    o.sampling_time = T;
    TriggerRuleEvaluator ev(3, 2, 1, 1, o);
    const TriggerRecord r = ev.Decide(c.in, false, false);
    const Eigen::MatrixXd Ap = c.Aa + c.in.alpha * Eigen::MatrixXd::Identity(3, 3);
    const Eigen::MatrixXd Fd = c.Ad + c.in.alpha * Eigen::MatrixXd::Identity(2, 2);
    const auto Ve = [&](const Eigen::VectorXd& e, const Eigen::VectorXd& z, double disc) {
      const Eigen::VectorXd eb = -c.P11.llt().solve(c.P12 * z);
      return disc * (e - eb).dot(c.P11 * (e - eb));
    };
    const auto Predict = [&](const Eigen::VectorXd& u) {
      Eigen::VectorXd y(5);
      y << c.e, c.zd;
      const auto f = [&](const Eigen::VectorXd& s) {
        Eigen::VectorXd d(5);
        d.head(3) = Ap * s.head(3) + c.Aad * s.tail(2) + c.B1a * u;
        d.tail(2) = Fd * s.tail(2);
        return d;
      };
      const int steps = 2000;
      const double h = T / steps;
      for (int k = 0; k < steps; ++k) {
        const Eigen::VectorXd k1 = f(y), k2 = f(y + h / 2 * k1), k3 = f(y + h / 2 * k2),
                              k4 = f(y + h * k3);
        y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      return Ve(y.head(3), y.tail(2), c.in.discount * std::exp(-2 * c.in.alpha * T));
    };
    const double v0 = Ve(c.e, c.zd, c.in.discount);
    const double vh = Predict(c.uh), vc = Predict(c.uc);
    EXPECT_NEAR(r.v, v0, 1e-12 * v0);
    EXPECT_NEAR(r.v_held, vh, 1e-10 * vh);
    EXPECT_NEAR(r.v_candidate, vc, 1e-10 * vc);
    EXPECT_EQ(r.transmit, vh > v0 + c.in.sigma * (vc - v0) + 0.01 * T * c.in.discount);
  }
}

// The held command equal to the candidate never transmits under predictive when the candidate
// decreases V_e (sigma < 1); a held command twice as strong as needed in the right direction
// (E along the candidate) has a cross term of the favourable sign, yet overshoots: eta misses it,
// the predictive rule sees it.
TEST(trigger_rules, PredictiveSeesAHeldCommandTooStrongInTheRightDirection) {
  // Scalar plant e' = u, no reference, P11 = 1 (V_e = e^2), candidate u_c = -e / 0.1.
  Problem c;
  const Eigen::MatrixXd one = Eigen::MatrixXd::Ones(1, 1);
  c.P11 = one;
  c.P12.resize(1, 0);
  c.B1a = one;
  c.B2a.resize(1, 0);
  c.Qa = 10 * one;
  c.R = 0.1 * one;
  c.Aa = Eigen::MatrixXd::Zero(1, 1);
  c.Aad.resize(1, 0);
  c.Ad.resize(0, 0);
  c.e = Eigen::VectorXd::Ones(1);
  c.zd.resize(0);
  c.uc = -10 * c.e;
  c.uh = -60 * c.e;
  c.in.sigma = 0.35;
  c.in.gamma = 1e6;
  c.in.discount = 1;
  c.Wire();
  const TriggerInputs& in = c.in;
  // eta = 2 e (u_h - u_c) - (1 - sigma)(Q e^2 + R u_c^2) = -100 - 0.65 * 20 < 0: static skips.
  TriggerRuleEvaluator st(1, 0, 1, 0, Rule(TriggerRule::kStatic));
  const TriggerRecord rs = st.Decide(in, false, false);
  EXPECT_NEAR(rs.eta, -100 - 0.65 * 20, 1e-12);
  EXPECT_FALSE(rs.transmit);
  // Over T = 0.05: e_h = 1 - 60 * 0.05 = -2 (V 4 > 1), e_c = 1 - 0.5 = 0.5 (V 0.25).
  TriggerRuleOptions o = Rule(TriggerRule::kPredictive);
  o.sampling_time = 0.05;
  TriggerRuleEvaluator pr(1, 0, 1, 0, o);
  const TriggerRecord rp = pr.Decide(in, false, false);
  EXPECT_NEAR(rp.v, 1.0, 1e-14);
  EXPECT_NEAR(rp.v_held, 4.0, 1e-12);
  EXPECT_NEAR(rp.v_candidate, 0.25, 1e-12);
  EXPECT_TRUE(rp.transmit);
  c.uh = c.uc;
  EXPECT_FALSE(pr.Decide(in, false, false).transmit);
}

// ------------------------------------------------------------------ along closed-loop runs

RunResult RunScenario(const std::string& file, const std::vector<std::string>& sets) {
  const Scenario s = LoadScenario(SourcePath(file), sets);
  BuiltLoop b = BuildLoop(s);
  return RunClosedLoop(b.spec);
}

struct RunCase {
  std::string file;
  double alpha;  // controller.alpha of the file
  double T;      // simulation.sampling_time of the file
};
const std::vector<RunCase>& Runs() {
  static const std::vector<RunCase> r = {{"scenarios/rov-offset-free.yaml", 1e-4, 0.2},
                                         {"scenarios/rov-paper.yaml", 1e-4, 0.2},
                                         {"scenarios/pendulum.yaml", 1e-3, 0.05}};
  return r;
}

double Discount(const RunCase& c, double t) { return std::exp(-2 * c.alpha * t); }

int Settled(const RunResult& r) {
  int n = 0;
  for (size_t i = 0; i < r.sample_time.size(); ++i) {
    const double t = r.sample_time[i];
    if ((t >= 10 && t < 15 - 1e-9) || (t >= 25 && t < 30 - 1e-9) || (t >= 40 && t < 45 - 1e-9))
      n += r.transmitted[i];
  }
  return n;
}

TEST(trigger_rules, StaticSkipsOnlyWhereEtaIsNegative) {
  for (const RunCase& c : Runs()) {
    const RunResult r = RunScenario(c.file, {});
    ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
    EXPECT_TRUE(r.trigger_records.empty());  // static records nothing beyond eta
    for (size_t i = 1; i < r.eta.size(); ++i) EXPECT_EQ(r.transmitted[i] != 0, r.eta[i] >= 0);
  }
}

// mixed: a skipped sample has eta < eps e^{-2 alpha t}, i.e. Vdot_i = eta_i - sigma D_i <
// -sigma D_i + eps e^{-2 alpha t}: V decreases at every skipped sample with sigma D_i > eps
// e^{-2 alpha t}. On the offset-free ROV the floor saves settled transmissions of the static rule.
TEST(trigger_rules, MixedSkipsOnlyBelowTheFloorAndDecreasesVAboveIt) {
  const double eps = 1e-3, sigma = 0.35;
  for (const RunCase& c : Runs()) {
    const RunResult r =
        RunScenario(c.file, {"controller.trigger_rule=mixed", "controller.trigger_floor=1e-3"});
    ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
    ASSERT_EQ(r.trigger_records.size(), r.eta.size());
    int skipped_decreasing = 0;
    for (size_t i = 1; i < r.eta.size(); ++i) {
      const TriggerRecord& tr = r.trigger_records[i];
      const double floor = eps * Discount(c, r.sample_time[i]);
      ASSERT_EQ(r.transmitted[i] != 0, tr.eta >= floor) << c.file << " " << i;
      if (!r.transmitted[i] && sigma * tr.decrease > floor) {
        EXPECT_LT(tr.eta - sigma * tr.decrease, 0.0);  // Vdot_i < 0
        ++skipped_decreasing;
      }
    }
    EXPECT_GT(skipped_decreasing, 0) << c.file;
  }
  const RunResult st = RunScenario("scenarios/rov-offset-free.yaml", {});
  const RunResult mx =
      RunScenario("scenarios/rov-offset-free.yaml",
                  {"controller.trigger_rule=mixed", "controller.trigger_floor=1e-3"});
  EXPECT_LT(Settled(mx), Settled(st));
  EXPECT_LE(mx.transmissions, st.transmissions);
  std::printf("offset-free ROV settled transmissions: static %d, mixed (eps 1e-3) %d\n",
              Settled(st), Settled(mx));
}

// dynamic: nu_i >= 0 at every sample; nu follows its recursion from the recorded eta, D and
// decisions; and W = V + nu with V advanced by T Vdot_i^+ (Remark 4) decreases by at least
// sigma T D_i: W_{i+1} - W_i = T Vdot_i^+ + nu_{i+1} - nu_i <= -sigma T D_i.
TEST(trigger_rules, DynamicKeepsNuNonNegativeAndWDecreasing) {
  const double sigma_of[] = {0.35, 0.35, 0.5};
  for (int k = 0; k < 3; ++k) {
    const RunCase& c = Runs()[k];
    const double lambda = 1.0, theta = 2.0, sigma = sigma_of[k];
    const RunResult r =
        RunScenario(c.file, {"controller.trigger_rule=dynamic", "controller.trigger_rate=1",
                             "controller.trigger_theta=2"});
    ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
    const auto& tr = r.trigger_records;
    ASSERT_EQ(tr.size(), r.eta.size());
    int skipped = 0, w_checked = 0;
    for (size_t i = 0; i + 1 < tr.size(); ++i) {
      EXPECT_GE(tr[i].nu, 0.0) << i;
      const bool tx = r.transmitted[i] != 0;
      if (i > 0) {
        EXPECT_EQ(tx, theta * tr[i].eta > tr[i].nu) << c.file << " " << i;
      }
      skipped += !tx;
      const double s_plus = tx ? (1 - sigma) * tr[i].decrease : -tr[i].eta;
      const double dt = r.sample_time[i + 1] - r.sample_time[i];
      EXPECT_NEAR(dt, c.T, 1e-12);
      const double c_dt = (1 - std::exp(-lambda * dt)) / lambda;
      const double nu_next = std::exp(-lambda * dt) * tr[i].nu + c_dt * s_plus;
      if (!tx) {
        EXPECT_GE(nu_next, 0.0) << "theta >= theta_T keeps nu >= 0 without the max";
      }
      EXPECT_NEAR(tr[i + 1].nu, std::max(0.0, nu_next), 1e-9 * (1 + std::abs(nu_next)));
      if (tr[i].decrease >= 0 && nu_next >= 0) {
        const double vdot_plus = -sigma * tr[i].decrease - s_plus;
        EXPECT_LE(dt * vdot_plus + tr[i + 1].nu - tr[i].nu,
                  -sigma * dt * tr[i].decrease + 1e-12 * (1 + tr[i].nu))
            << c.file << " " << i;
        ++w_checked;
      }
    }
    EXPECT_GT(skipped, 10) << c.file;
    EXPECT_GT(w_checked, static_cast<int>(tr.size()) / 2) << c.file;
  }
}

// predictive: at every sample the command applied keeps the predicted V_e(t_i + T) within
// V_e,i + sigma (V_c - V_e,i) + eps T e^{-2 alpha t} (skipped: the held plan; transmitted: the
// candidate, where the bound holds whenever V_c <= V_e,i); the candidate decreases V_e at most
// samples.
TEST(trigger_rules, PredictiveKeepsThePredictedDecreaseAtEverySample) {
  const double sigma_of[] = {0.35, 0.35, 0.5};
  for (int k = 0; k < 3; ++k) {
    const RunCase& c = Runs()[k];
    const double eps = 1e-3, sigma = sigma_of[k];
    const RunResult r = RunScenario(
        c.file, {"controller.trigger_rule=predictive", "controller.trigger_floor=1e-3"});
    ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
    const auto& tr = r.trigger_records;
    int skipped = 0, candidate_decreases = 0;
    for (size_t i = 1; i < tr.size(); ++i) {
      const double bound = tr[i].v + sigma * (tr[i].v_candidate - tr[i].v) +
                           eps * c.T * Discount(c, r.sample_time[i]);
      const bool tx = r.transmitted[i] != 0;
      EXPECT_EQ(tx, tr[i].v_held > bound) << c.file << " " << i;
      // The threshold the rule records (eta.png's lower panel) is the one recomputed here.
      EXPECT_NEAR(tr[i].v_threshold, bound, 1e-12 * std::abs(bound)) << c.file << " " << i;
      const double applied = tx ? tr[i].v_candidate : tr[i].v_held;
      if (tr[i].v_candidate <= tr[i].v) {
        ++candidate_decreases;
        EXPECT_LE(applied, bound + 1e-12 * tr[i].v) << c.file << " " << i;
      }
      skipped += !tx;
    }
    EXPECT_GT(skipped, 10) << c.file;
    // Without the disturbance model (rov-paper) the buoyancy offset leaves V_e's minimum e_bar
    // off the loop's rest point, and the candidate increases V_e at some settled samples.
    const double at_least = k == 1 ? 0.7 : 0.9;
    EXPECT_GT(candidate_decreases, at_least * (tr.size() - 1)) << c.file;
    std::printf("%s: candidate decreases V_e at %d of %zu samples, %d skipped\n", c.file.c_str(),
                candidate_decreases, tr.size() - 1, skipped);
  }
}

TEST(trigger_rules, ScenarioKeysAreValidated) {
  const auto message = [](const std::vector<std::string>& sets) {
    try {
      LoadScenario(SourcePath("scenarios/rov-paper.yaml"), sets);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({"controller.trigger_rule=girard"}).find("controller.trigger_rule"),
            std::string::npos);
  EXPECT_NE(message({"controller.trigger_floor=-1"}).find("controller.trigger_floor"),
            std::string::npos);
  // theta below (e^{lambda T} - 1) / lambda = (e^{0.2} - 1) / 1 = 0.2214 for T = 0.2.
  const std::string m =
      message({"controller.trigger_rule=dynamic", "controller.trigger_theta=0.2"});
  EXPECT_NE(m.find("controller.trigger_theta"), std::string::npos) << m;
  EXPECT_NE(m.find("0.221403"), std::string::npos) << m;
  EXPECT_TRUE(
      message({"controller.trigger_rule=dynamic", "controller.trigger_theta=0.23"}).empty());
}

}  // namespace
}  // namespace etsdre
