// Scenario loading is strict: every documented bad input is an error naming the file, the
// key and the expectation; defaults are filled; --set overrides work on dotted keys.
#include "etsdre/synthesis/scenario/scenario.h"

#include <gtest/gtest.h>

namespace etsdre {
namespace {

const char* kBase = R"(
name: t
model: {name: rov, factorization: paper}
plant: {initial_state: [0.5, 0, -1, 0], initial_input: [0]}
reference:
  - {state: z, type: steps, initial: -1.5, steps: [{t: 15, by: -1}]}
controller: {Q: 10, R: 10, gamma: 12, sigma: 0.35}
simulation: {t_final: 5}
)";

// Expects a ScenarioError whose message contains every fragment.
void ExpectError(const std::vector<std::string>& sets, const std::vector<std::string>& fragments,
                 const std::string& text = kBase) {
  try {
    LoadScenarioText(text, "case.yaml", sets);
    FAIL() << "no error for " << (sets.empty() ? text : sets.back());
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("case.yaml"), std::string::npos) << m;
    for (const auto& f : fragments)
      EXPECT_NE(m.find(f), std::string::npos) << "'" << f << "' not in: " << m;
  }
}

TEST(Scenario, DefaultsAreFilled) {
  const Scenario s = LoadScenarioText(kBase, "case.yaml");
  const YAML::Node& r = s.resolved;
  EXPECT_EQ(r["controller"]["trigger"].as<std::string>(), "event");
  EXPECT_EQ(r["controller"]["saturation"].as<std::string>(),
            "augment");  // the ROV's fin is bounded
  EXPECT_DOUBLE_EQ(r["controller"]["alpha"].as<double>(), 1e-4);
  EXPECT_DOUBLE_EQ(r["simulation"]["sampling_time"].as<double>(), 0.2);
  EXPECT_EQ(r["controller"]["Q"].size(), 5u);  // 4 states + the fin angle
  EXPECT_DOUBLE_EQ(r["controller"]["Q"][2][2].as<double>(), 10.0);
  EXPECT_DOUBLE_EQ(r["model"]["parameters"]["W"].as<double>(), 299.0);
  // The resolved scenario reloads to itself.
  const Scenario again = LoadScenarioText(ScenarioToYaml(s), "again.yaml");
  EXPECT_EQ(ScenarioToYaml(again), ScenarioToYaml(s));
}

TEST(Scenario, OverridesOnDottedKeys) {
  const Scenario s = LoadScenarioText(
      kBase, "case.yaml",
      {"controller.sigma=0.9", "plant.initial_state=[0, 0, -2, 0]", "model.parameters.W=300"});
  EXPECT_DOUBLE_EQ(s.resolved["controller"]["sigma"].as<double>(), 0.9);
  EXPECT_DOUBLE_EQ(s.resolved["plant"]["initial_state"][2].as<double>(), -2.0);
  EXPECT_DOUBLE_EQ(s.resolved["model"]["parameters"]["W"].as<double>(), 300.0);
  BuiltLoop b = BuildLoop(s);
  EXPECT_DOUBLE_EQ(b.design->parameters().Get("W"), 300.0);
  EXPECT_DOUBLE_EQ(b.plant->parameters().Get("W"), 300.0);
  EXPECT_DOUBLE_EQ(b.gamma, 12.0);
}

TEST(Scenario, EveryBadInputNamesKeyAndExpectation) {
  ExpectError({"controller.sigmaa=0.5"}, {"controller.sigmaa", "unknown key"});
  ExpectError({"controller.sigma=1.5"}, {"controller.sigma", "(0, 1]"});
  ExpectError({"controller.sigma=abc"}, {"controller.sigma", "expected"});
  ExpectError({"controller.R=-1"}, {"controller.R", "positive"});
  ExpectError({"controller.R=[[1, 2], [3, 4]]"}, {"controller.R", "1x1"});
  ExpectError({"controller.Q=[[1, 0], [0, 1]]"}, {"controller.Q", "5x5"});
  ExpectError({"controller.Q={zz: 1}"}, {"controller.Q", "unknown state 'zz'"});
  ExpectError({"controller.trigger=sometimes"}, {"controller.trigger", "event, periodic"});
  ExpectError({"controller.gamma=-3"}, {"controller.gamma", "positive"});
  ExpectError({"controller.on_infeasible=ignore"},
              {"controller.on_infeasible", "fail, hold, raise_gamma"});
  ExpectError({"plant.initial_state=[1, 2]"}, {"plant.initial_state", "4 numbers"});
  ExpectError({"plant.initial_state=[1, 2, .nan, 0]"}, {"plant.initial_state[2]", "finite"});
  ExpectError({"plant.initial_input=[0, 0]"}, {"plant.initial_input", "1 numbers"});
  ExpectError({"model.name=submarine"}, {"model.name", "submarine"});
  ExpectError({"model.factorization=magic"}, {"model.factorization", "magic", "paper"});
  ExpectError({"model.parameters.Wx=3"}, {"model.parameters", "Wx"});
  ExpectError({"model.parameters.W=heavy"}, {"model.parameters", "W", "number"});
  ExpectError({"simulation.sampling_time=0"}, {"simulation.sampling_time", "positive"});
  ExpectError({"simulation.sampling_time=10"}, {"simulation.sampling_time", "t_final"});
  ExpectError({"reference=[{state: depth}]"}, {"reference[0].state", "unknown state 'depth'"});
  ExpectError({"reference=[{state: z, type: ramp}]"}, {"reference[0].type", "steps"});
  ExpectError({"reference=[{state: z, steps: [{t: 3}]}]"}, {"reference[0].steps[0]", "'by'"});
  ExpectError({"reference=[{state: z, steps: [{t: 3, by: 1}, {t: 1, by: 1}]}]"},
              {"steps[1].t", "increasing"});
  ExpectError({"tune=3"}, {"tune", "mapping"});
  ExpectError({"controller.sigma=0.5"}, {"model", "required"}, "plant: {initial_state: [0]}\n");
  ExpectError({}, {"not valid YAML"}, "model: [unclosed\n");
  ExpectError({"controller..sigma=1"}, {"empty component"});
  ExpectError({"controller.sigma"}, {"key=value"});
}

TEST(Scenario, UnreadableFile) {
  EXPECT_THROW(LoadScenario("/nonexistent/x.yaml"), ScenarioError);
  try {
    LoadScenario("/nonexistent/x.yaml");
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace etsdre
