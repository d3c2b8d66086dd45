// The tuner on small problems: the cost measured with the scenario's weights (checked through
// the (Q, R, gamma) -> (cQ, cR, sqrt(c) gamma) invariance of the loop), optima found that a
// brute-force grid establishes independently, a non-dominated front that does not depend on
// the thread count, and front scenarios that reproduce their points exactly when rerun.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/tuning/objectives.h"
#include "etsdre/synthesis/tuning/pareto.h"
#include "etsdre/synthesis/tuning/tuner.h"
#include "etsdre/verify/montecarlo/monte_carlo.h"

namespace etsdre {
namespace {

// The paper's ROV with a shorter horizon and one step (75 samples, a few ms per run).
const char* kRov = R"(name: rov-small
model: {name: rov, factorization: paper}
plant: {initial_state: [0.5, 0, -1, 0], initial_input: [0]}
reference:
  - {state: z, type: steps, initial: -1.5, steps: [{t: 6, by: -1}]}
controller: {Q: 10, R: 10, alpha: 1.0e-4, gamma: auto, gamma_margin: 1.0, sigma: 0.35,
             trigger: TRIGGER, saturation: augment, on_infeasible: raise_gamma}
simulation: {sampling_time: 0.2, t_final: 15, output_dt: 0.05}
)";

Scenario Rov(const std::string& trigger, const std::string& tune) {
  std::string text = kRov;
  text.replace(text.find("TRIGGER"), 7, trigger);
  return LoadScenarioText(text + tune, "rov-small.yaml");
}

TEST(tuning, CostUsesTheScenarioWeightsWhateverTheDesignWeights) {
  const Scenario s = Rov("event", "");
  const BuiltLoop b = BuildLoop(s);
  const TuneSpec spec;
  const Evaluator ev(spec, b);
  Design d = DesignFromLoop(b, true);
  const Evaluation base = ev.Evaluate(d);
  ASSERT_EQ(base.status, "ok");
  EXPECT_EQ(base.cost, base.cost_design);  // scenario weights: J as the run reports it
  // (Q, R, gamma) -> (c Q, c R, sqrt(c) gamma) is the same loop (P -> c P; K, the trigger's
  // sign and the transmissions unchanged): the same J with the scenario's weights, although the
  // run's own J is c times larger. (gamma is scaled exactly here: gamma: auto would resolve
  // gamma* by bisection to 1e-3 and blur the identity.)
  LoopSpec L;
  ASSERT_TRUE(ev.MakeSpec(d, &L));
  const Evaluation fixed = ev.EvaluateSpec(L);
  for (double c : {0.05, 7.3}) {
    LoopSpec Lc;
    Design dc = d;
    dc.q *= c;
    dc.r *= c;
    ASSERT_TRUE(ev.MakeSpec(dc, &Lc));
    Lc.controller.gamma = std::sqrt(c) * L.controller.gamma;
    const Evaluation e = ev.EvaluateSpec(Lc);
    EXPECT_EQ(e.transmissions, fixed.transmissions) << c;
    EXPECT_NEAR(e.cost, fixed.cost, 1e-7 * fixed.cost) << c;
    EXPECT_NEAR(e.cost_design, c * fixed.cost_design, 1e-7 * c * fixed.cost_design) << c;
  }
  // A different ratio Q/R, reached in two ways: J with the scenario's weights agrees while
  // neither design's weights are the scenario's.
  Design d1 = d, d2 = d;
  d1.q = 40, d1.r = 10;
  d2.q = 10, d2.r = 2.5;
  LoopSpec L1, L2;
  ASSERT_TRUE(ev.MakeSpec(d1, &L1));
  ASSERT_TRUE(ev.MakeSpec(d2, &L2));
  L2.controller.gamma = L1.controller.gamma / 2;
  const Evaluation e1 = ev.EvaluateSpec(L1), e2 = ev.EvaluateSpec(L2);
  EXPECT_EQ(e1.transmissions, e2.transmissions);
  EXPECT_NEAR(e1.cost, e2.cost, 1e-7 * e1.cost);
  EXPECT_GT(std::abs(e1.cost_design - e1.cost), 1e-3 * e1.cost);
}

TEST(tuning, FindsTheBruteForceOptimumOfTheSmoothPeriodicProblem) {
  // Periodic trigger: J(Q) with R fixed is smooth up to the 1e-3 steps of gamma* (bisection
  // tolerance) that gamma: auto inherits; a 121-point grid in log Q refined by golden section
  // gives the optimum independently of the tuner.
  const Scenario s =
      Rov("periodic",
          "tune: {parameters: {Q: {min: 0.3, max: 3000}}, front: {points: 1},"
          " search: {explore: 16, local: cobyla, local_evaluations: 60, rounds: 2, threads: 2},"
          " reference_sigmas: []}\n");
  const TuneSpec spec = ParseTuneSpec(s.resolved["tune"], s.source);
  const BuiltLoop b = BuildLoop(s);
  const Evaluator ev(spec, b);
  Design d = DesignFromLoop(b, true);
  auto J = [&](double logq) {
    d.q = std::exp(logq);
    return ev.Evaluate(d).cost;
  };
  const double lo = std::log(0.3), hi = std::log(3000.0);
  int best = 0;
  std::vector<double> grid(121);
  for (int i = 0; i <= 120; ++i) {
    grid[i] = J(lo + (hi - lo) * i / 120);
    if (grid[i] < grid[best]) best = i;
  }
  ASSERT_GT(best, 0);
  ASSERT_LT(best, 120);  // an interior optimum
  double a = lo + (hi - lo) * (best - 1) / 120, c = lo + (hi - lo) * (best + 1) / 120;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 40; ++it) {
    const double x1 = c - g * (c - a), x2 = a + g * (c - a);
    if (J(x1) < J(x2)) {
      c = x2;
    } else {
      a = x1;
    }
  }
  const double J_star = J((a + c) / 2), q_star = std::exp((a + c) / 2);

  const TuneResult r = Tune(s, spec);
  ASSERT_EQ(r.front.size(), 1u);
  const TunePoint& p = r.front[0];
  EXPECT_LE(p.eval.cost, J_star * (1 + 2e-3)) << "J* = " << J_star << " at Q = " << q_star;
  // The optimum is flat (J within 0.2 % over a factor 1.3 in Q): the location is loose.
  EXPECT_NEAR(std::log(p.design.q), std::log(q_star), 0.3) << "Q* = " << q_star;
  EXPECT_EQ(p.eval.transmissions, p.eval.samples);
}

TEST(tuning, EpsilonConstraintBeatsAGridOverSigmaAndGamma) {
  // Event trigger, sigma and gamma/gamma* free: for a transmission budget, the tuner's design
  // must be at least as good as the best design of a 12 x 12 grid that meets the budget. The
  // budget is the lower quartile of the grid's feasible rates (a binding constraint).
  auto scenario = [](double budget) {
    return Rov(
        "event",
        "tune: {parameters: {sigma: {min: 0.05, max: 1}, gamma_ratio: {min: 1.1, max: 10}},"
        " front: {points: 1, min_rate: 0.01, max_rate: " +
            std::to_string(budget) +
            "},"
            " search: {explore: 48, local: cobyla, local_evaluations: 50, rounds: 2, threads: 2},"
            " reference_sigmas: []}\n");
  };
  const Scenario s0 = scenario(1);
  const TuneSpec spec0 = ParseTuneSpec(s0.resolved["tune"], s0.source);
  const BuiltLoop b = BuildLoop(s0);
  const Evaluator ev(spec0, b);
  const DesignSpace space(spec0, s0, b);
  std::vector<Evaluation> grid;
  std::vector<double> rates;
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 12; ++j) {
      grid.push_back(ev.Evaluate(space.Decode({(i + 0.5) / 12, (j + 0.5) / 12})));
      if (grid.back().feasible()) rates.push_back(grid.back().rate);
    }
  ASSERT_GE(rates.size(), 8u);
  std::sort(rates.begin(), rates.end());
  const double budget = std::stod(std::to_string(rates[rates.size() / 4]));
  double grid_best = INFINITY;
  for (const Evaluation& e : grid)
    if (e.feasible() && e.rate <= budget) grid_best = std::min(grid_best, e.cost);
  const Scenario s = scenario(budget);
  const TuneResult r = Tune(s, ParseTuneSpec(s.resolved["tune"], s.source));
  ASSERT_EQ(r.front.size(), 1u);
  EXPECT_LE(r.front[0].eval.rate, budget);
  EXPECT_LE(r.front[0].eval.cost, grid_best) << "budget " << budget;
}

TEST(tuning, FrontIsNonDominatedThreadIndependentAndReproducible) {
  const std::string tune =
      "tune: {parameters: {sigma: {min: 0.05, max: 1}, gamma_ratio: {min: 1.1, max: 10},"
      " Q: {min: 1, max: 300}, factorization: free}, front: {points: 5, min_rate: 0.1},"
      " search: {explore: 24, local: cobyla, local_evaluations: 12, rounds: 1, threads: THREADS},"
      " reference_sigmas: [0.35]}\n";
  auto run = [&](int threads) {
    std::string t = tune;
    t.replace(t.find("THREADS"), 7, std::to_string(threads));
    const Scenario s = Rov("event", t);
    return Tune(s, ParseTuneSpec(s.resolved["tune"], s.source));
  };
  const TuneResult r1 = run(1), r2 = run(2);
  ASSERT_FALSE(r1.front.empty());
  ASSERT_EQ(r1.front.size(), r2.front.size());
  EXPECT_EQ(r1.evaluations, r2.evaluations);
  for (size_t i = 0; i < r1.front.size(); ++i) {
    EXPECT_EQ(r1.front[i].yaml, r2.front[i].yaml);
    EXPECT_EQ(r1.front[i].eval.cost, r2.front[i].eval.cost);
    EXPECT_EQ(r1.front[i].eval.transmissions, r2.front[i].eval.transmissions);
  }
  for (const TunePoint& a : r1.front)
    for (const TunePoint& b : r1.front)
      EXPECT_FALSE(Dominates({a.eval.rate, a.eval.objective}, {b.eval.rate, b.eval.objective}))
          << a.label << " dominates " << b.label;
  // Each front scenario, run the way `etsdre simulate` runs it, reproduces its point exactly.
  const Scenario s0 = Rov("event", "");
  const BuiltLoop b0 = BuildLoop(s0);
  const Evaluator ev(TuneSpec{}, b0);
  for (const TunePoint& p : r1.front) {
    const Scenario s = LoadScenarioText(p.yaml, p.label + ".yaml");
    EXPECT_FALSE(s.resolved["tune"]);
    const BuiltLoop b = BuildLoop(s);
    const RunResult run = RunClosedLoop(b.spec);
    EXPECT_EQ(run.cost, p.eval.cost_design) << p.label;
    EXPECT_EQ(run.transmissions, p.eval.transmissions) << p.label;
    EXPECT_EQ(run.mse, p.eval.mse) << p.label;
    EXPECT_EQ(ev.Score(b.spec, run).cost, p.eval.cost) << p.label;
    EXPECT_TRUE(p.eval.feasible());
  }
}

// The categorical and integer knobs: every word of a searched list decodes from its bin and
// encodes back to it; packet_length decodes to integers; a design's knobs reach the loop.
TEST(tuning, HoldAndRuleKnobsDecodeEncodeAndReachTheLoop) {
  const std::string tune =
      "tune: {parameters: {hold: [zoh, generator, packet], trigger_rule: [static, mixed],"
      " packet_length: {min: 2, max: 20}, disturbance_observer_gain: {min: 0.3, max: 1}}}\n";
  const Scenario s = LoadScenarioText(
      std::string(kRov).replace(std::string(kRov).find("TRIGGER"), 7, "event") + tune,
      "rov-small.yaml");
  const TuneSpec spec = ParseTuneSpec(s.resolved["tune"], s.source);
  const BuiltLoop b = BuildLoop(s);
  const DesignSpace space(spec, s, b);
  ASSERT_EQ(space.dimension(), 4);
  EXPECT_EQ(space.names(), (std::vector<std::string>{"disturbance_observer_gain", "packet_length",
                                                     "hold", "trigger_rule"}));
  EXPECT_EQ(DesignSpace::Bin(0.0, 3), 0);
  EXPECT_EQ(DesignSpace::Bin(1.0, 3), 2);
  EXPECT_EQ(DesignSpace::Bin(0.5, 3), 1);
  for (const std::string h : {"zoh", "generator", "packet"})
    for (const std::string r : {"static", "mixed"})
      for (double n : {2.0, 7.0, 20.0}) {
        Design d = space.base();
        d.hold = h;
        d.trigger_rule = r;
        d.packet_length = n;
        const Design back = space.Decode(space.Encode(d));
        EXPECT_EQ(back.hold, h);
        EXPECT_EQ(back.trigger_rule, r);
        EXPECT_EQ(back.packet_length, n);
      }
  for (double z = 0; z <= 1; z += 0.05) {
    const double n = space.Decode({0.5, z, 0.5, 0.5}).packet_length;
    EXPECT_EQ(n, std::round(n));
    EXPECT_GE(n, 2);
    EXPECT_LE(n, 20);
  }
  const Evaluator ev(spec, b);
  Design d = space.base();
  d.hold = "packet";
  d.packet_length = 7;
  d.trigger_rule = "mixed";
  d.trigger_floor = 1e-3;
  LoopSpec L;
  ASSERT_TRUE(ev.MakeSpec(d, &L));
  EXPECT_EQ(L.controller.hold, HoldKind::kPacket);
  EXPECT_EQ(L.controller.packet_length, 7);
  EXPECT_EQ(L.controller.trigger_rule.rule, TriggerRule::kMixed);
  EXPECT_EQ(L.controller.trigger_rule.floor, 1e-3);
  const Evaluation e = ev.EvaluateSpec(L);
  EXPECT_EQ(e.message_size, 7);  // m = 1 input, 7 commands per packet
  EXPECT_EQ(e.payload(), 7L * e.transmissions);
  // The written scenario carries the knobs: simulate reruns the same design.
  const Scenario sd = LoadScenarioText(DesignScenarioYaml(s, ev, d, "k"), "k.yaml");
  EXPECT_EQ(sd.spec.controller.hold, "packet");
  EXPECT_EQ(sd.spec.controller.packet_length, 7);
  EXPECT_EQ(sd.spec.controller.trigger_rule, "mixed");
  EXPECT_EQ(RunClosedLoop(BuildLoop(sd).spec).transmissions, e.transmissions);
}

// An offset-free design gets the paper-form periodic SDRE as a second baseline; integral action
// with a model-based hold is refused before any simulation.
TEST(tuning, OffsetFreeDesignsAddThePaperFormBaselineAndRefuseIntegralWithAPacket) {
  std::string base = std::string(kRov).replace(std::string(kRov).find("TRIGGER"), 7, "event");
  const std::string cut = "on_infeasible: raise_gamma}";
  const std::string tune =
      "tune: {parameters: {sigma: {min: 0.2, max: 0.6}}, front: {points: 1},"
      " search: {explore: 2, local_evaluations: 2, rounds: 1}, reference_sigmas: [0.35]}\n";
  std::string of = base;
  of.replace(of.find(cut), cut.size(),
             "on_infeasible: raise_gamma, offset_free: disturbance_model}");
  const Scenario s = LoadScenarioText(of + tune, "of.yaml");
  const TuneResult r = Tune(s, ParseTuneSpec(s.resolved["tune"], s.source));
  ASSERT_EQ(r.references.size(), 3u);
  EXPECT_EQ(r.references[2].label, "periodic-paper-form");
  const Scenario paper = LoadScenarioText(r.references[2].yaml, "p.yaml");
  EXPECT_EQ(paper.spec.controller.offset_free, "none");
  EXPECT_EQ(paper.spec.controller.trigger, "periodic");
  EXPECT_NE(r.references[2].eval.cost, r.references[0].eval.cost);
  EXPECT_EQ(r.references[2].eval.transmissions, r.references[0].eval.transmissions);
  // The paper-form scenario gets no extra baseline.
  const Scenario sp = LoadScenarioText(base + tune, "p.yaml");
  EXPECT_EQ(Tune(sp, ParseTuneSpec(sp.resolved["tune"], sp.source)).references.size(), 2u);
  std::string in = base;
  in.replace(in.find(cut), cut.size(), "on_infeasible: raise_gamma, offset_free: integral}");
  const Scenario si =
      LoadScenarioText(in + "tune: {parameters: {hold: [zoh, packet]}}\n", "i.yaml");
  try {
    Tune(si, ParseTuneSpec(si.resolved["tune"], si.source));
    FAIL() << "integral with a packet hold accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("i.yaml: key 'tune.parameters.hold'"), std::string::npos)
        << e.what();
  }
}

// The robust option: a design is scored on the nominal plant and on seeded parameter draws,
// aggregated by max (worst case) or mean; each plant's own score, computed on its own loop,
// must be what enters the aggregate.
TEST(tuning, RobustAggregateOverPlantDraws) {
  const Scenario s = Rov("event", "");
  const BuiltLoop b = BuildLoop(s);
  TuneSpec draws;
  draws.robust_plants = 2;
  draws.robust_spread = 0.1;
  draws.robust_seed = 5;
  const std::vector<std::shared_ptr<const Model>> extra = RobustPlants(b, draws);
  TuneSpec spec;
  const Design d = DesignFromLoop(b, true);
  std::vector<Evaluation> single;
  single.push_back(Evaluator(spec, b).Evaluate(d));
  for (const auto& p : extra)
    single.push_back(Evaluator(spec, BuildLoopWithPlant(s, b, p)).Evaluate(d));
  double max_cost = 0, mean_cost = 0, max_rate = 0;
  for (const Evaluation& e : single) {
    ASSERT_EQ(e.status, "ok");
    max_cost = std::max(max_cost, e.cost);
    mean_cost += e.cost / single.size();
    max_rate = std::max(max_rate, e.rate);
  }
  EXPECT_NE(single[1].cost, single[0].cost);  // the draws really are other plants
  spec.robust_aggregate = "max";
  const Evaluation worst = Evaluator(spec, b, extra).Evaluate(d);
  EXPECT_DOUBLE_EQ(worst.cost, max_cost);
  EXPECT_DOUBLE_EQ(worst.rate, max_rate);
  EXPECT_EQ(worst.transmissions, single[0].transmissions);  // reported for the nominal plant
  spec.robust_aggregate = "mean";
  const Evaluation mean = Evaluator(spec, b, extra).Evaluate(d);
  EXPECT_NEAR(mean.cost, mean_cost, 1e-12 * mean_cost);
}

// tune.robust.common_factor: W and B0 drawn with one factor keep the nominal ratio W / B0 in
// every draw (independent draws do not), the other parameters are Monte Carlo's draws, and a
// name that is not the model's is an error naming the key.
TEST(tuning, RobustCommonFactorKeepsTheRatio) {
  const BuiltLoop b = BuildLoop(Rov("event", ""));
  const ParameterSet& nom = b.plant->parameters();
  const double ratio = nom.Get("W") / nom.Get("B0");
  TuneSpec spec;
  spec.robust_plants = 4;
  spec.robust_seed = 11;
  const auto independent = RobustPlants(b, spec);
  spec.robust_common_factor = {{"W", "B0"}};
  const auto coupled = RobustPlants(b, spec);
  ASSERT_EQ(coupled.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const ParameterSet& p = coupled[i]->parameters();
    EXPECT_NEAR(p.Get("W") / p.Get("B0"), ratio, 1e-14 * ratio);
    EXPECT_GT(
        std::abs(independent[i]->parameters().Get("W") / independent[i]->parameters().Get("B0") -
                 ratio),
        1e-6);
    EXPECT_EQ(p.Get("W"), independent[i]->parameters().Get("W"));  // the group's lead draw
    EXPECT_EQ(p.Get("m"), independent[i]->parameters().Get("m"));
  }
  spec.robust_common_factor = {{"W", "hull"}};
  try {
    RobustPlants(b, spec, "f.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("f.yaml: key 'tune.robust.common_factor': 'hull'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace etsdre
