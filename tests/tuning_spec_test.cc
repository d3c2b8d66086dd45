// The tune: section: defaults, ranges, and strict errors naming file, key and expectation.
#include <gtest/gtest.h>

#include <algorithm>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/tuning/tune_spec.h"

namespace etsdre {
namespace {

TuneSpec Parse(const std::string& yaml) { return ParseTuneSpec(YAML::Load(yaml), "t.yaml"); }

void ExpectError(const std::string& yaml, const std::string& message) {
  try {
    Parse(yaml);
    FAIL() << "no error for " << yaml;
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(tuning_spec, DefaultsFixEverything) {
  const TuneSpec s = ParseTuneSpec(YAML::Node(), "t.yaml");
  EXPECT_EQ(s.Dimension(2), 0);
  EXPECT_EQ(s.objective, "cost");
  EXPECT_EQ(s.points, 15);
  EXPECT_EQ(s.method, "nlopt");
}

TEST(tuning_spec, RangesAndScales) {
  const TuneSpec s = Parse(R"(
objective: mse
parameters:
  sigma: {min: 0.1, max: 0.9}
  gamma_ratio: {min: 1.1, max: 10}
  Q: {min: 1, max: 100, scale: linear}
  R: 3
  factorization: free
front: {points: 5, min_rate: 0.1, max_rate: 0.8}
search: {method: ipopt, seed: 9, threads: 1}
robust: {plants: 4, spread: 0.3, aggregate: mean}
)");
  EXPECT_EQ(s.objective, "mse");
  EXPECT_TRUE(s.sigma.free);
  EXPECT_FALSE(s.sigma.log);
  EXPECT_TRUE(s.gamma_ratio.log);
  EXPECT_FALSE(s.Q.log);
  EXPECT_FALSE(s.R.free);
  EXPECT_EQ(s.R.value, 3);
  EXPECT_EQ(s.Dimension(3), 3 + 2);  // three scalars plus a 3-simplex
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.robust_plants, 4);
  EXPECT_EQ(s.robust_aggregate, "mean");
  EXPECT_TRUE(s.robust_common_factor.empty());
}

// tune.robust.common_factor: groups as lists of names or as montecarlo's "A,B" strings, and back
// through the key tables (the tuned scenario's tune: section) unchanged.
TEST(tuning_spec, RobustCommonFactorGroups) {
  const TuneSpec s = Parse("robust: {plants: 3, common_factor: [[W, B0], \"m,I_yy\"]}");
  const std::vector<std::vector<std::string>> want = {{"W", "B0"}, {"m", "I_yy"}};
  EXPECT_EQ(s.robust_common_factor, want);
  const YAML::Node y = TuneSectionsToYaml(s);
  EXPECT_EQ(Parse(YAML::Dump(y)).robust_common_factor, want);
  ExpectError("robust: {common_factor: W}", "key 'tune.robust.common_factor': expected a list");
  ExpectError("robust: {common_factor: [[W, B0], [B0]]}",
              "key 'tune.robust.common_factor[1]': parameter 'B0' is already in a group");
  ExpectError("robust: {common_factor: [\"W,\"]}", "key 'tune.robust.common_factor[0]'");
}

TEST(tuning_spec, HoldRuleAndObserverKnobs) {
  const TuneSpec s = Parse(R"(
parameters:
  hold: [zoh, packet]
  trigger_rule: mixed
  disturbance_observer_gain: {min: 0.3, max: 1}
  trigger_floor: {min: 0, max: 0.01}
  trigger_rate: {min: 0.1, max: 10}
  packet_length: {min: 2, max: 20}
)");
  EXPECT_EQ(s.holds, (std::vector<std::string>{"zoh", "packet"}));
  EXPECT_EQ(s.trigger_rules, (std::vector<std::string>{"mixed"}));  // one word fixes it
  EXPECT_FALSE(s.observer_gain.log);
  EXPECT_TRUE(s.trigger_rate.log);
  EXPECT_FALSE(s.packet_length.log);
  // four ranges and one searched categorical (the single rule is fixed, not searched)
  EXPECT_EQ(s.Dimension(1), 5);
  const std::vector<std::string> keys = TuneKeys();
  for (const char* k : {"tune.parameters.hold", "tune.parameters.trigger_rule",
                        "tune.parameters.packet_length", "tune.parameters.trigger_floor"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << k;
}

TEST(tuning_spec, StrictErrors) {
  ExpectError("parameters: {hold: [zoh, pulse]}",
              "key 'tune.parameters.hold[1]': expected zoh | generator | packet or a list of "
              "them, got 'pulse'");
  ExpectError("parameters: {hold: [zoh, zoh]}", "key 'tune.parameters.hold[1]': 'zoh' listed");
  ExpectError("parameters: {trigger_rule: []}",
              "key 'tune.parameters.trigger_rule': expected static | mixed | dynamic | "
              "predictive or a non-empty list");
  ExpectError("parameters: {disturbance_observer_gain: {min: 0.5, max: 1.5}}",
              "key 'tune.parameters.disturbance_observer_gain.max': expected a gain in (0, 1]");
  ExpectError("parameters: {packet_length: 0}",
              "key 'tune.parameters.packet_length': expected an integer >= 1");
  ExpectError("parameters: {trigger_rate: {min: 0, max: 1}}",
              "key 'tune.parameters.trigger_rate.min': expected a rate > 0");
  ExpectError("parameters: {sigmaa: 0.3}", "t.yaml: key 'tune.parameters.sigmaa': unknown key");
  ExpectError("parameters: {sigma: {min: 0.1, max: 1.5}}",
              "key 'tune.parameters.sigma.max': expected a number in (0, 1]");
  ExpectError("parameters: {sigma: {min: 0.5, max: 0.2}}",
              "key 'tune.parameters.sigma.max': expected max > min");
  ExpectError("parameters: {gamma_ratio: {min: 0.5, max: 3}}",
              "key 'tune.parameters.gamma_ratio.min': expected a ratio");
  ExpectError("parameters: {Q: {min: 1}}",
              "key 'tune.parameters.Q': expected a number (fixed) or a mapping");
  ExpectError("parameters: {Q: {min: 1, max: 2, scale: cubic}}",
              "key 'tune.parameters.Q.scale': expected one of log, linear");
  ExpectError("parameters: {factorization: yes}",
              "key 'tune.parameters.factorization': expected one of free, fixed");
  ExpectError("objective: speed", "key 'tune.objective': expected one of cost, mse, got 'speed'");
  ExpectError("front: {points: 2.5}", "key 'tune.front.points': expected an integer");
  ExpectError("front: {min_rate: 0.5, max_rate: 0.2}",
              "key 'tune.front.max_rate': expected max_rate >= min_rate");
  ExpectError("search: {local: lbfgs}", "key 'tune.search.local': expected one of cobyla");
  ExpectError("constraints: {tracked_at_end: maybe}",
              "key 'tune.constraints.tracked_at_end': expected true or false");
  ExpectError("robust: {spread: 1.5}", "key 'tune.robust.spread'");
  ExpectError("reference_sigmas: [0.5, 2]", "key 'tune.reference_sigmas[1]'");
  ExpectError("[1, 2]", "key 'tune': expected a mapping");
}

TEST(tuning_spec, ScenarioKeepsTheSectionForTheTuner) {
  const Scenario s = LoadScenarioText(
      "model: {name: pendulum}\nplant: {initial_state: [0.1, 0]}\ntune: {parameters: {sigma: {min: "
      "0.1, max: 1}}}\n",
      "c.yaml");
  ASSERT_TRUE(s.resolved["tune"]);
  EXPECT_TRUE(ParseTuneSpec(s.resolved["tune"], s.source).sigma.free);
}

}  // namespace
}  // namespace etsdre
