// Monte Carlo (verify/montecarlo): runs depend on (seed, index) only, never on the thread
// count; the reference BLAS and LAPACK are the ones mapped; common-factor parameter groups.
#include "etsdre/verify/montecarlo/monte_carlo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <string>

#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/simulation.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::SourcePath;

Scenario Paper(const std::vector<std::string>& sets = {}) {
  return LoadScenario(SourcePath("scenarios/rov-paper.yaml"), sets);
}

// The paper scenario's Monte Carlo run with one and with two worker threads.
struct ThreadCountRuns {
  BuiltLoop loop;
  std::vector<MonteCarloRun> one, two;
};
ThreadCountRuns RunWithOneAndTwoThreads(int runs, std::uint64_t seed) {
  ThreadCountRuns r{BuildLoop(Paper({"simulation.output_dt=0"})), {}, {}};
  MonteCarloOptions o;
  o.runs = runs;
  o.seed = seed;
  o.output_dt = 0;
  o.threads = 1;
  r.one = RunMonteCarlo(r.loop, o);
  o.threads = 2;
  r.two = RunMonteCarlo(r.loop, o);
  return r;
}

// Monte Carlo: runs depend on (seed, index) only, never on the thread count.
TEST(monte_carlo, DeterministicAcrossThreadCounts) {
  const ThreadCountRuns t = RunWithOneAndTwoThreads(6, 42);
  const auto& one = t.one;
  const auto& two = t.two;
  const BuiltLoop& b = t.loop;
  ASSERT_EQ(one.size(), two.size());
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].seed, two[i].seed);
    EXPECT_EQ(one[i].result.cost, two[i].result.cost);
    EXPECT_EQ(one[i].result.transmissions, two[i].result.transmissions);
    EXPECT_EQ(one[i].parameters.values(), two[i].parameters.values());
  }
  // Draws respect the spread, keep zeros and the fixed forward speed.
  for (const auto& run : one)
    for (const auto& [name, v] : run.parameters.values()) {
      const double p = b.plant->parameters().Get(name);
      if (name == "v" || p == 0) {
        EXPECT_EQ(v, p) << name;
      } else {
        EXPECT_GE(v / p, 0.5) << name;
        EXPECT_LE(v / p, 1.5) << name;
      }
    }
}

// What the determinism below rests on: the process maps the generic BLAS and LAPACK only, never
// ATLAS (which Debian's Ceres target drags in; cmake/EtsdreReferenceBlas.cmake drops it) or
// another optimized library whose kernels depend on the alignment of their operands.
TEST(monte_carlo, RunsOnTheReferenceBlasAndLapack) {
  std::ifstream maps("/proc/self/maps");
  if (!maps) GTEST_SKIP() << "no /proc/self/maps on this system";
  const std::regex linalg(R"((blas|lapack|atlas|mkl|blis|flexiblas)[^/]*\.so)");
  const std::regex optimized(R"(atlas|f77blas|openblas|mkl|blis|flexiblas)");
  std::set<std::string> libs;
  for (std::string line; std::getline(maps, line);) {
    const size_t slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    if (std::regex_search(path, linalg)) libs.insert(path);
  }
  EXPECT_FALSE(libs.empty()) << "no BLAS/LAPACK mapped: is this test linked against LAPACK?";
  for (const std::string& path : libs)
    EXPECT_FALSE(std::regex_search(path, optimized))
        << path << " is mapped: results may then depend on heap alignment and thread count. "
        << "Run scripts/setup.sh (it selects the reference libblas.so.3/liblapack.so.3 with "
        << "update-alternatives) and reconfigure.";
}

// The same with draws whose vehicles sink and meet infeasible SDRE samples at almost every
// step (raise_gamma bisections, Schur solves in LAPACK): the first 54 runs of the paper's
// Fig. 6 study. With ATLAS's BLAS (linked directly through Ceres's exported target, and selected
// by update-alternatives) run 53 changed with the thread count on some machines.
TEST(monte_carlo, DeterministicAcrossThreadCountsWithInfeasibleRuns) {
  const ThreadCountRuns t = RunWithOneAndTwoThreads(54, 2019);
  const auto& one = t.one;
  const auto& two = t.two;
  EXPECT_FALSE(one[53].result.infeasible.empty());
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].result.mse, two[i].result.mse) << "run " << i;
    EXPECT_EQ(one[i].result.infeasible.size(), two[i].result.infeasible.size()) << "run " << i;
  }
}

TEST(monte_carlo, CommonFactorGroups) {
  const ParameterSet nominal{{"a", 2.0}, {"b", 3.0}, {"c", 5.0}};
  const ParameterSet p = DrawParameters(nominal, {}, 0.5, 7, {{"a", "c"}});
  EXPECT_NEAR(p.Get("a") / 2.0, p.Get("c") / 5.0, 1e-15);
  const ParameterSet q = DrawParameters(nominal, {}, 0.5, 7);
  EXPECT_EQ(p.Get("a"), q.Get("a"));  // the lead's own draw
  EXPECT_EQ(p.Get("b"), q.Get("b"));  // the others are untouched
  EXPECT_THROW(DrawParameters(nominal, {}, 0.5, 7, {{"a", "zz"}}), std::invalid_argument);
}

// The nominal ROV rests at its trim with the fin at -6.661 deg (the force balance of hold_analysis,
// docs/simulation.md), well inside the 45 deg limit: it can hold.
TEST(monte_carlo, CanHoldNominalRovAtItsTrim) {
  const BuiltLoop b = BuildLoop(Paper({"simulation.output_dt=0"}));
  Eigen::VectorXd trim;
  const HoldVerdict v = CanHold(*b.plant, b.spec.reference, b.spec.simulation.t_final, b.spec.x0,
                                b.spec.u0, b.spec.disturbance, &trim);
  EXPECT_EQ(v, HoldVerdict::kCanHold);
  ASSERT_EQ(trim.size(), 1);
  EXPECT_NEAR(trim(0) * 180 / 3.141592653589793, -6.661, 5e-3);
}

// The trim fin angle grows with the net buoyancy; when it needs more than the 45 deg limit the
// plant cannot hold, and the sign of the needed fin follows the sign of W - B0.
TEST(monte_carlo, CannotHoldWhenTheNetBuoyancyExceedsTheFins) {
  const BuiltLoop b = BuildLoop(Paper({"simulation.output_dt=0"}));
  const double limit = b.plant->input_bounds()[0].upper;
  for (double net : {-150.0, 150.0}) {
    ParameterSet p = b.plant->parameters();
    p.Set("W", p.Get("B0") + net);
    std::unique_ptr<const Model> plant(b.plant->WithParameters(p));
    Eigen::VectorXd trim;
    EXPECT_EQ(CanHold(*plant, b.spec.reference, b.spec.simulation.t_final, b.spec.x0, b.spec.u0,
                      b.spec.disturbance, &trim),
              HoldVerdict::kCannotHold)
        << "W - B0 = " << net;
    ASSERT_EQ(trim.size(), 1);
    EXPECT_GT(std::abs(trim(0)), limit);
  }
  // A small net buoyancy of either sign is held.
  for (double net : {-3.0, 3.0}) {
    ParameterSet p = b.plant->parameters();
    p.Set("W", p.Get("B0") + net);
    std::unique_ptr<const Model> plant(b.plant->WithParameters(p));
    EXPECT_EQ(CanHold(*plant, b.spec.reference, b.spec.simulation.t_final, b.spec.x0, b.spec.u0,
                      b.spec.disturbance),
              HoldVerdict::kCanHold)
        << "W - B0 = " << net;
  }
}

// A sine reference has no set-points.
TEST(monte_carlo, CanHoldNotApplicableToASineReference) {
  const BuiltLoop b = BuildLoop(LoadScenario(SourcePath("scenarios/vanderpol-sine.yaml")));
  EXPECT_EQ(CanHold(*b.plant, b.spec.reference, b.spec.simulation.t_final, b.spec.x0, b.spec.u0,
                    b.spec.disturbance),
            HoldVerdict::kNotApplicable);
}

// Independent +-50 % draws: the verdicts partition the runs, and no plant the fins cannot hold
// tracks (the verdict is a physical bound: no law can hold such a vehicle at depth).
TEST(monte_carlo, NoPlantTheInputsCannotHoldTracks) {
  const BuiltLoop b = BuildLoop(Paper({"simulation.output_dt=0"}));
  MonteCarloOptions o;
  o.runs = 12;
  o.seed = 1;
  o.output_dt = 0;
  const std::vector<MonteCarloRun> runs = RunMonteCarlo(b, o);
  const MonteCarloSummary s = Summarize(runs);
  EXPECT_EQ(s.can_hold + s.cannot_hold + s.hold_unknown, s.runs);
  EXPECT_GT(s.cannot_hold, 0);
  EXPECT_GT(s.can_hold, 0);
  EXPECT_EQ(s.cannot_hold_tracked, 0);
  for (const MonteCarloRun& r : runs) {
    if (r.can_hold == HoldVerdict::kCannotHold) {
      EXPECT_FALSE(r.result.tracked_at_end) << r.index;
    }
  }
}

// scenarios/rov-robust.yaml and rov-robust-packet.yaml, the designs for the uncertain plant
// (zero-order hold and packets): coupled draws (W, B0 one factor, seed 1, +-50 %, run i as
// `etsdre montecarlo --seed 1 --common-factor W,B0` draws it) that rov-offset-free.yaml does not
// track and both robust designs do. Run 6 is the slower pitch axis of docs/simulation.md (I_yy
// +38 %, M_qdot +34 %; offset-free: max |z - beta| 0.17 m over the last 5 s, rov-robust: 0.010 m),
// run 131 the lighter one (I_yy -45 %, M_vv -39 %, Z_wabsw -37 %: 2.4 m against 0.009 m), run 188
// the weaker fins (M_vv -49 %, Z_vv -45 %: 0.60 m against 0.032 m).
TEST(monte_carlo, RobustDesignTracksDrawsTheOffsetFreeDesignMisses) {
  const BuiltLoop offset_free =
      BuildLoop(LoadScenario(SourcePath("scenarios/rov-offset-free.yaml")));
  const BuiltLoop robust = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust.yaml")));
  const BuiltLoop packet = BuildLoop(LoadScenario(SourcePath("scenarios/rov-robust-packet.yaml")));
  const Model& nominal = *robust.plant;
  struct Draw {
    int run;
    double I_yy, M_vv;  // the draw's values, to 1e-3 relative (the test's record of the plant)
  };
  for (const Draw& d :
       {Draw{6, 4.7551, -3.3747}, Draw{131, 1.8867, -3.7259}, Draw{188, 4.1140, -3.1659}}) {
    const ParameterSet p =
        DrawParameters(nominal.parameters(), nominal.fixed_parameters(), 0.5,
                       SplitMix64(1 + static_cast<std::uint64_t>(d.run)), {{"W", "B0"}});
    EXPECT_NEAR(p.Get("I_yy"), d.I_yy, 1e-3 * std::abs(d.I_yy)) << d.run;
    EXPECT_NEAR(p.Get("M_vv"), d.M_vv, 1e-3 * std::abs(d.M_vv)) << d.run;
    EXPECT_NEAR(p.Get("W") / p.Get("B0"),
                nominal.parameters().Get("W") / nominal.parameters().Get("B0"), 1e-12);
    const std::shared_ptr<const Model> plant(nominal.WithParameters(p));
    for (const BuiltLoop* b : {&offset_free, &robust, &packet}) {
      LoopSpec spec = b->spec;
      spec.plant = plant.get();
      spec.simulation.record_trajectory = true;  // as the CLI's Monte Carlo (rows every 0.1 s)
      spec.simulation.output_dt = 0.1;
      const RunResult r = RunClosedLoop(spec);
      ASSERT_EQ(r.status, RunStatus::kOk) << d.run;
      EXPECT_EQ(r.tracked_at_end, b != &offset_free)
          << "run " << d.run << (b == &offset_free ? " offset-free" : " robust");
    }
  }
}

// Independent seed-1 draws of `etsdre montecarlo FILE --runs 200 --spread 0.5 --seed 1` that a
// robust design misses under rate_limit: none (docs/simulation.md, "The rate command at the
// stops"): rov-robust-packet.yaml run 6 (W - B0 = +33.9 N, trim fin 38.5 deg, 6.5 deg from the
// stop). With rate_limit: none the fin position integrates the rate commands past the stop (max
// |u| beyond 10 times the 45 deg the plant sees) and the design sees S(u) = sat(u)/u < 1 (more
// than 100 infeasible samples). rov-robust.yaml run 26 (W - B0 = -55.4 N, trim fin -35.3 deg),
// which the zoh design tracks with either setting, checks the clamp's guarantee there. With
// rate_limit: stops (both shipped robust designs) the position stays between the stops at every
// trajectory row (the clamp's guarantee), no sample is infeasible and the depth tracks.
TEST(monte_carlo, RateLimitAtTheStopsTracksTheWoundUpIndependentDraw) {
  struct Case {
    const char* file;
    int run;
    double I_yy, net_buoyancy;  // the draw's values (the test's record of the plant)
    bool none_misses;           // rate_limit: none winds u up and misses the draw
    size_t min_infeasible;      // infeasible samples under rate_limit: none, at least
    double min_wound;           // max |u| / stop under rate_limit: none, at least
  };
  for (const Case& k : {Case{"scenarios/rov-robust-packet.yaml", 6, 4.7551, 33.853, true, 100, 10},
                        Case{"scenarios/rov-robust.yaml", 26, 2.3599, -55.440, false, 0, 0}}) {
    const char* file = k.file;
    const BuiltLoop loop = BuildLoop(LoadScenario(SourcePath(file)));
    ASSERT_EQ(loop.spec.controller.rate_limit, RateLimit::kStops) << file;
    const Model& nominal = *loop.plant;
    const ParameterSet p = DrawParameters(nominal.parameters(), nominal.fixed_parameters(), 0.5,
                                          SplitMix64(1 + static_cast<std::uint64_t>(k.run)), {});
    EXPECT_NEAR(p.Get("I_yy"), k.I_yy, 1e-3 * k.I_yy);
    EXPECT_NEAR(p.Get("W") - p.Get("B0"), k.net_buoyancy, 1e-2);
    const std::shared_ptr<const Model> plant(nominal.WithParameters(p));
    const double limit = plant->input_bounds()[0].upper;
    for (RateLimit rl : {RateLimit::kNone, RateLimit::kStops}) {
      LoopSpec spec = loop.spec;
      spec.plant = plant.get();
      spec.controller.rate_limit = rl;
      spec.simulation.record_trajectory = true;
      spec.simulation.output_dt = 0.1;
      const RunResult r = RunClosedLoop(spec);
      ASSERT_EQ(r.status, RunStatus::kOk) << file;
      const auto col = std::find(r.columns.begin(), r.columns.end(), "actuator_fin_angle");
      ASSERT_NE(col, r.columns.end());
      double max_u = 0;
      for (const std::vector<double>& row : r.rows)
        max_u = std::max(max_u, std::abs(row[col - r.columns.begin()]));
      const std::string what = std::string(file) + (rl == RateLimit::kNone ? " none" : " stops");
      if (rl == RateLimit::kNone) {
        if (!k.none_misses) continue;
        EXPECT_GT(max_u, k.min_wound * limit) << what;
        EXPECT_GE(r.infeasible.size(), k.min_infeasible) << what;
        EXPECT_FALSE(r.tracked_at_end) << what;
      } else {
        // u' = clip_i(c) is integrated with the plant by Dormand-Prince: exact up to the
        // rounding of its steps (the nominal rov-robust-packet run ends 2.6e-12 rad past the stop).
        EXPECT_LE(max_u, limit * (1 + 1e-9)) << what;
        EXPECT_TRUE(r.infeasible.empty()) << what;
        EXPECT_TRUE(r.tracked_at_end) << what << ": " << r.max_tracking_error_window;
      }
    }
  }
}

}  // namespace
}  // namespace etsdre
