// An ROV-sized trigger instance (na = 5, nd = 4, m = 1, q = 2) with its TriggerInputs wired to
// the admissible P of RovLikeProblem(12, gamma): shared by the allocation test and the benchmark.
#pragma once

#include <Eigen/Core>

#include "etsdre/synthesis/control/event_trigger.h"
#include "etsdre/synthesis/riccati/tracking_riccati.h"
#include "riccati_test_problems.h"

namespace etsdre::testing {

struct TriggerProblem {
  TrackingProblem t;
  Eigen::MatrixXd P11, P12;
  Eigen::VectorXd e, zd, uc, uh;
  TriggerInputs in;
  bool ok = false;  ///< the Riccati solve was admissible
  explicit TriggerProblem(double gamma = 40.0) : t(RovLikeProblem(12, gamma)) {
    TrackingRiccatiSolver solver(5, 4, 1, 2, {});
    ok = solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, gamma).ok();
    P11 = solver.P11();
    P12 = solver.P12();
    e = Eigen::VectorXd::LinSpaced(5, -0.3, 0.4);
    zd = Eigen::VectorXd::LinSpaced(4, 0.1, -0.2);
    uc = -(t.B1a.transpose() * (P11 * e + P12 * zd)) / t.R(0, 0);
    uh = uc;
    in.sigma = 0.35;
    in.gamma = gamma;
    in.e = &e;
    in.zd = &zd;
    in.P11 = &P11;
    in.P12 = &P12;
    in.B1a = &t.B1a;
    in.B2a = &t.B2a;
    in.Qa = &t.Qa;
    in.R = &t.R;
    in.u_candidate = &uc;
    in.u_held = &uh;
    in.Aa = &t.Aa;
    in.Aad = &t.Aad;
    in.Ad = &t.Ad;
    in.alpha = 1e-4;
  }
  TriggerProblem(const TriggerProblem&) = delete;  // `in` points into this object
  TriggerProblem& operator=(const TriggerProblem&) = delete;
};

}  // namespace etsdre::testing
