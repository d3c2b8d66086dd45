// The `roa:` section is validated strictly; autonomous scenarios load (plant/roa only) and
// BuildLoop refuses them; every shipped ROA scenario builds and gives the expected c*.
#include <gtest/gtest.h>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/roa/roa_analysis.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

void ExpectError(const std::string& roa, const std::string& expected) {
  const std::string text = "model: {name: vanderpol_reversed}\nroa: " + roa + "\n";
  try {
    const Scenario s = LoadScenarioText(text, "r.yaml");
    BuildRoaProblem(s);
    ADD_FAILURE() << "no error for " << roa;
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("r.yaml: key '", 0), 0u) << e.what();
  }
}

TEST(roa_scenario, StrictValidation) {
  ExpectError("{candidat: quadratic}", "key 'roa.candidat': unknown key");
  ExpectError("{candidate: sdre}", "key 'roa.candidate': expected one of");
  ExpectError("{candidate: quadratic}", "key 'roa.P': is required");
  ExpectError("{candidate: quadratic, P: [[1, 0], [0, -1]]}",
              "key 'roa.P': expected a positive definite");
  ExpectError("{candidate: quadratic, P: [[1, 0]]}", "key 'roa.P': expected a 2x2 matrix");
  ExpectError("{candidate: polynomial, terms: [{coefficient: 1, exponents: [1, 0]}]}",
              "key 'roa.terms'");
  ExpectError("{candidate: polynomial, terms: [{coefficient: 1, exponents: [2]}]}",
              "key 'roa.terms[0].exponents': expected a list of 2");
  ExpectError("{level_set: {r_min: -1}}", "key 'roa.level_set.r_min': expected a positive number");
  ExpectError("{level_set: {starts: 2.5}}", "key 'roa.level_set.starts': expected an integer");
  ExpectError("{level_set: {domain: {lower: [1, -1], upper: [2, 2]}}}",
              "key 'roa.level_set.domain'");
  ExpectError("{level_set: {nlopt: maybe}}", "key 'roa.level_set.nlopt': expected true or false");
  ExpectError("{validation: {confidence: 1.5}}",
              "key 'roa.validation.confidence': expected a number in (0, 1)");
  ExpectError("{validation: {final_samples: 0}}", "key 'roa.validation.final_samples'");
  ExpectError("{validation: {sample: 10}}", "key 'roa.validation.sample': unknown key");
  ExpectError("{fit: {degree: 7}}", "key 'roa.fit.degree': expected an integer in [1, 6]");
  ExpectError("{fit: {target: hjb}}", "key 'roa.fit.target': expected one of");
  ExpectError("{fit: {sampling: grid}}", "key 'roa.fit.sampling': expected one of");
  ExpectError("{fit: {zubov_scale: 0}}", "key 'roa.fit.zubov_scale': expected a positive number");
  ExpectError("{fit: {outside_level: -1}}", "key 'roa.fit.outside_level': expected a number >= 0");
  ExpectError("{fit: {inside_level: -1}}", "key 'roa.fit.inside_level': expected a number >= 0");
  ExpectError("{fit: {rounds: -1}}", "key 'roa.fit.rounds'");
  ExpectError("{fit: {boundary_band: 1}}",
              "key 'roa.fit.boundary_band': expected a number in (0, 1)");
  ExpectError("{fit: {trig_coordinates: [x3]}}",
              "key 'roa.fit.trig_coordinates[0]': unknown coordinate 'x3'");
  ExpectError("{fit: {trig_coordinates: [x1, 0]}}",
              "key 'roa.fit.trig_coordinates[1]': expected each coordinate once");
  ExpectError("{fit: {trig_coordinates: x1}}",
              "key 'roa.fit.trig_coordinates': expected a list of coordinates");
  ExpectError("{fit: {threads: 0}}", "key 'roa.fit.threads'");
  ExpectError("{fit: {linear_solver: lu}}", "key 'roa.fit.linear_solver': expected one of");
  ExpectError("{slices: [[x1, x3]]}", "key 'roa.slices[0]': unknown coordinate 'x3'");
  ExpectError("{slices: [[x1, x1]]}", "key 'roa.slices[0]': expected two different");
  ExpectError("{certificate: {split: random}}", "key 'roa.certificate.split': expected one of");
  ExpectError("{certificate: {relative_gap: 0}}",
              "key 'roa.certificate.relative_gap': expected a number in (0, 1)");
  ExpectError("[1, 2]", "key 'roa': expected a mapping");
}

TEST(roa_scenario, AutonomousScenarioLoadsButBuildLoopRefusesIt) {
  const Scenario s = LoadScenarioText("model: {name: cubic_1d}\nroa: {}\n", "a.yaml");
  EXPECT_TRUE(s.resolved["roa"]);
  EXPECT_FALSE(s.resolved["controller"]);
  try {
    BuildLoop(s);
    ADD_FAILURE() << "BuildLoop accepted an autonomous model";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("a.yaml: key 'model': model 'cubic_1d' has no inputs"),
              std::string::npos)
        << e.what();
  }
  try {
    LoadScenarioText("model: {name: cubic_1d}\ncontroller: {Q: 1}\n", "b.yaml");
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_NE(
        std::string(e.what()).find("b.yaml: key 'controller': model 'cubic_1d' has no inputs"),
        std::string::npos)
        << e.what();
  }
}

TEST(roa_scenario, ShippedRoaScenariosGiveTheExpectedLevels) {
  struct Case {
    const char* file;
    const char* kind;
    double c_star;
    double tol;
  };
  for (const Case& c :
       {Case{"scenarios/roa/cubic.yaml", "quadratic", 1.0, 1e-7},
        Case{"scenarios/roa/vanderpol-reversed.yaml", "lyapunov_equation", 2.3044775666, 1e-6},
        Case{"scenarios/roa/vanderpol-reversed-fitted.yaml", "fitted", NAN, 0}}) {
    SCOPED_TRACE(c.file);
    const Scenario s =
        LoadScenario(testing::SourcePath(c.file),
                     {"roa.validation.samples_at_c_star=200",
                      "roa.validation.samples_per_level=100", "roa.validation.final_samples=200"});
    RoaProblem p = BuildRoaProblem(s);
    EXPECT_EQ(p.V->kind(), c.kind);
    const RoaReport r = RunRoa(p);
    ASSERT_EQ(r.level.status, LevelSetStatus::kOk) << r.level.message;
    if (!std::isnan(c.c_star)) {
      EXPECT_NEAR(r.level.c_star, c.c_star, c.tol * c.c_star);
    }
    EXPECT_TRUE(r.validation.c_star_passed);
    EXPECT_TRUE(r.boundary.computed);
    // The interval certificate comes within its relative gap of the optimized c*.
    ASSERT_TRUE(r.certificate.ran) << r.certificate.reason;
    EXPECT_LE(r.certificate.certified_c, r.level.c_star);
    EXPECT_GE(r.certificate.certified_c, r.level.c_star * (1 - 1e-3 * (1 + 1e-9)));
    if (p.fit) {
      EXPECT_TRUE(p.fit->success);
      EXPECT_LE(p.fit_held_out.decrease_violated, p.fit_held_out.states / 50);
      EXPECT_GT(r.certified_area, 6.5);  // larger than the quadratic V's certified area (6.48)
    }
  }
}

// roa.fit.rounds: the fit alternated with its level keeps the round with the largest {V < c*},
// and the interval certificate proves that fit's level (a smaller configuration of the shipped
// scenarios/roa/vanderpol-reversed-fitted-rounds.yaml).
TEST(roa_scenario, FitRoundsKeepTheLargestLevelAndItIsCertified) {
  const Scenario s = LoadScenario(
      testing::SourcePath("scenarios/roa/vanderpol-reversed-fitted-rounds.yaml"),
      {"roa.fit.degree=2", "roa.fit.samples=150", "roa.fit.held_out=50", "roa.fit.rounds=1",
       "roa.fit.boundary_samples=100", "roa.level_set.starts=8", "roa.validation.enabled=false"});
  RoaProblem p = BuildRoaProblem(s);
  ASSERT_TRUE(p.fit);
  ASSERT_EQ(p.fit_round_reports.size(), 2u);
  int kept = 0;
  double best = 0;
  for (const FitRoundReport& r : p.fit_round_reports) {
    kept += r.kept;
    best = std::max(best, r.optimized_area);
  }
  EXPECT_EQ(kept, 1);
  EXPECT_EQ(p.fit_round_reports[0].states_added, 125);
  // Here the refit with states near {V = c*} and the minimizer roughly doubles {V < c*}.
  EXPECT_GT(p.fit_round_reports[1].optimized_area, 1.5 * p.fit_round_reports[0].optimized_area);
  p.spec.validate = false;
  const RoaReport r = RunRoa(p);
  ASSERT_EQ(r.level.status, LevelSetStatus::kOk) << r.level.message;
  ASSERT_TRUE(r.certificate.ran) << r.certificate.reason;
  EXPECT_GE(r.certificate.certified_c, r.level.c_star * (1 - 1e-3 * (1 + 1e-9)));
  // The kept round's area is the largest, and its certified set is nearly that large.
  for (const FitRoundReport& rr : p.fit_round_reports) {
    if (rr.kept) {
      EXPECT_EQ(rr.optimized_area, best);
    }
  }
  EXPECT_NEAR(r.optimized_area, best, 1e-9 * best);
  EXPECT_GT(r.certified_area, 0.98 * best);
  // 45 % of the true region (13.72, inside the limit cycle): the quadratic V certifies 47 %.
  EXPECT_GT(r.certified_area, 0.45 * r.boundary_area);
  for (const FitRoundReport& rr : p.fit_round_reports)
    std::printf("round: c* %.5f, area %.4f, kept %d\n", rr.c_star, rr.optimized_area, rr.kept);
}

// The 2-D benchmark set: quadratic V certified within 0.1 % of the optimized c*.
TEST(roa_scenario, BenchmarkQuadraticLevelsAreCertifiedWithinTheGap) {
  for (const char* file : {"scenarios/roa/vanderpol-reversed-mu3.yaml",
                           "scenarios/roa/power-two-machine.yaml", "scenarios/roa/parrilo.yaml"}) {
    SCOPED_TRACE(file);
    RoaProblem p = BuildRoaProblem(LoadScenario(
        testing::SourcePath(file), {"roa.validation.enabled=false", "roa.true_region_grid=0"}));
    const RoaReport r = RunRoa(p);
    ASSERT_EQ(r.level.status, LevelSetStatus::kOk) << r.level.message;
    ASSERT_TRUE(r.certificate.ran) << r.certificate.reason;
    EXPECT_LE(r.certificate.certified_c, r.level.c_star);
    EXPECT_GE(r.certificate.certified_c, r.level.c_star * (1 - 1e-3 * (1 + 1e-9)));
  }
}

// The SDRE loop has no interval extension: the certificate says so instead of running.
TEST(roa_scenario, CertificateDoesNotRunOnTheSdreLoop) {
  RoaProblem p = BuildRoaProblem(LoadScenario(testing::SourcePath("scenarios/rov-roa.yaml"), {}));
  const RoaCertificate c = CertifyProblem(p, 1.0);
  EXPECT_FALSE(c.ran);
  EXPECT_NE(c.reason.find("Riccati"), std::string::npos) << c.reason;
}

}  // namespace
}  // namespace etsdre
