// Scenario loading is strict: every documented bad input is an error naming the file, the
// key and the expectation; defaults are filled; --set overrides work on dotted keys.
#include "etsdre/synthesis/scenario/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/tuning/tune_spec.h"
#include "etsdre/verify/roa/roa_analysis.h"
#include "test_utilities.h"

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

TEST(scenario, DefaultsAreFilled) {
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

TEST(scenario, OverridesOnDottedKeys) {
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

TEST(scenario, EveryBadInputNamesKeyAndExpectation) {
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
  ExpectError({"controller.alpha=0"}, {"controller.alpha", "expected a number > 0 with a steps"});
}

TEST(scenario, HostileTextIsRefusedBeforeAnyWork) {
  // --set paths: a trailing dot (getline would drop it), spaces, brackets, a duplicate in the
  // value.
  ExpectError({"controller.sigma.=1"}, {"--set 'controller.sigma.=1'", "empty component"});
  ExpectError({"a.b.=1"}, {"empty component in key 'a.b.'"});
  ExpectError({".a=1"}, {"empty component"});
  ExpectError({"controller. sigma=1"}, {"character other than"});
  ExpectError({"reference[0].state=z"}, {"character other than"});
  ExpectError({"controller.Q={z: 1, z: 2}"}, {"--set", "duplicate key"});
  ExpectError({"controller.Q={z: &x 1, theta: *x}"}, {"--set", "key 'theta': aliases"});
  // The scenario text itself: duplicate keys in a used and in a kept section, an alias bomb.
  std::string twice = kBase;
  twice.replace(twice.find("sigma: 0.35"), 11, "sigma: 0.35, sigma: 0.2");
  ExpectError({}, {"key 'controller.sigma': duplicate key (first given at line 7) (line 7)"},
              twice);
  ExpectError({}, {"key 'controller': duplicate key (first given at line 7) (line 9)"},
              std::string(kBase) + "controller: {sigma: 0.2}\n");
  ExpectError({}, {"key 'roa.level_set.starts': duplicate key"},
              std::string(kBase) + "roa: {level_set: {starts: 3, starts: 4}}\n");
  ExpectError({}, {"key 'montecarlo.b[0]'", "aliases"},
              std::string(kBase) + "montecarlo: {a: &a [1, 2], b: [*a, *a]}\n");
}

TEST(scenario, UnreadableFile) {
  EXPECT_THROW(LoadScenario("/nonexistent/x.yaml"), ScenarioError);
  try {
    LoadScenario("/nonexistent/x.yaml");
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.yaml"), std::string::npos);
  }
}

// Every shipped scenario file (scenarios/*.yaml, scenarios/roa/*.yaml).
std::vector<std::string> ShippedScenarios() {
  std::vector<std::string> files;
  for (const char* dir : {"scenarios", "scenarios/roa"})
    for (const auto& e : std::filesystem::directory_iterator(testing::SourcePath(dir)))
      if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

std::string Emit(const YAML::Node& n) {
  YAML::Emitter e;
  e << n;
  return e.c_str();
}

// parse -> emit -> parse gives an equal spec, and the emitted text is a fixed point.
TEST(scenario, KeyTableRoundTripsEveryShippedScenario) {
  const std::vector<std::string> files = ShippedScenarios();
  ASSERT_GE(files.size(), 8u);
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const Scenario s = LoadScenario(f);
    EXPECT_EQ(Emit(s.resolved), Emit(SpecToYaml(s.spec)));
    const std::string text = ScenarioToYaml(s.spec);
    EXPECT_EQ(text, ScenarioToYaml(s));
    const Scenario again = LoadScenarioText(text, f, {}, s.base_dir);
    EXPECT_TRUE(again.spec == s.spec);
    EXPECT_EQ(ScenarioToYaml(again.spec), text);
  }
}

// The roa: section's table: parse -> RoaSpecToYaml -> parse gives the same spec.
TEST(scenario, RoaKeyTableRoundTripsEveryShippedScenario) {
  for (const std::string& f : ShippedScenarios()) {
    const Scenario s = LoadScenario(f);
    if (!s.spec.roa.IsMap()) continue;
    SCOPED_TRACE(f);
    // A fitted candidate is fitted by BuildRoaProblem: small fits without rounds here (the round
    // trip does not depend on these sizes; every key the file sets keeps its place in the
    // written section).
    const YAML::Node kind = s.spec.roa["candidate"];
    const bool fitted = kind && kind.as<std::string>() == "fitted";
    const RoaProblem p = BuildRoaProblem(
        fitted ? LoadScenario(
                     f, {"roa.fit.samples=40", "roa.fit.held_out=10", "roa.fit.max_iterations=5",
                         "roa.fit.rounds=0", "roa.level_set.starts=4", "roa.level_set.nlopt=false"})
               : s);
    const int n = static_cast<int>(p.names.size());
    const YAML::Node once = RoaSpecToYaml(p.spec, p.names);
    const RoaSpec again = ParseRoaSpec(once, n, p.names, p.loop, f);
    EXPECT_EQ(Emit(RoaSpecToYaml(again, p.names)), Emit(once));
  }
}

// The tune: section's tables: the written sections read back to the same values.
TEST(scenario, TuneKeyTableRoundTrips) {
  for (const std::string& f : ShippedScenarios()) {
    const Scenario s = LoadScenario(f);
    if (!s.spec.tune.IsMap()) continue;
    SCOPED_TRACE(f);
    const TuneSpec spec = ParseTuneSpec(s.spec.tune, f);
    YAML::Node tune = YAML::Clone(s.spec.tune);
    const YAML::Node written = TuneSectionsToYaml(spec);
    for (const auto& kv : written) tune[kv.first.as<std::string>()] = kv.second;
    EXPECT_EQ(Emit(TuneSectionsToYaml(ParseTuneSpec(tune, f))), Emit(written));
  }
  EXPECT_GE(TuneKeys().size(), 20u);
  EXPECT_GE(RoaKeys().size(), 40u);
}

// A copied spec shares no YAML with its source: assigning a copy's kept section leaves the
// source's as it was (yaml-cpp's Node assignment writes through to a shared node), and threads
// writing the text of copies of one spec (what the tuner does) all get the same text.
TEST(scenario, CopiedSpecsShareNoYaml) {
  const Scenario s = LoadScenario(testing::SourcePath("scenarios/rov-tune.yaml"));
  ASSERT_TRUE(s.spec.tune.IsMap());
  const std::string before = ScenarioToYaml(s.spec);
  ScenarioSpec copy = s.spec;
  copy.tune = YAML::Node();
  copy.roa = YAML::Load("{levels: 3}");
  EXPECT_FALSE(copy.tune.IsMap());
  EXPECT_TRUE(s.spec.tune.IsMap());
  EXPECT_FALSE(s.spec.roa.IsMap());
  ScenarioSpec other;
  other = s.spec;
  other.tune["seed"] = 99;
  EXPECT_EQ(ScenarioToYaml(s.spec), before);
  EXPECT_EQ(s.resolved["tune"]["seed"].IsDefined(), s.spec.tune["seed"].IsDefined());

  std::vector<std::string> texts(64);
  ParallelFor(64, 2, [&](int i) {
    ScenarioSpec c = s.spec;
    if (i % 2) c.tune = YAML::Node();
    texts[i] = ScenarioToYaml(c);
  });
  for (int i = 0; i < 64; i += 2) EXPECT_EQ(texts[i], before) << i;
  EXPECT_EQ(ScenarioToYaml(s.spec), before);
  EXPECT_TRUE(s.spec.tune.IsMap());
}

// Every key docs/scenarios.md documents (first column of its key table) is in the key table.
TEST(scenario, EveryDocumentedKeyIsInTheTable) {
  std::ifstream doc(testing::SourcePath("docs/scenarios.md"));
  ASSERT_TRUE(doc) << "docs/scenarios.md";
  const std::vector<std::string> table = ScenarioKeys();
  const std::set<std::string> keys(table.begin(), table.end());
  const std::regex tick("`([^`]+)`");
  int documented = 0;
  for (std::string line; std::getline(doc, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    const std::string cell = line.substr(1, line.find('|', 1) - 1);
    std::string prefix;
    for (std::sregex_iterator it(cell.begin(), cell.end(), tick), end; it != end; ++it) {
      std::string key = (*it)[1];
      if (key.find('/') != std::string::npos) break;  // the shipped-scenarios table
      if (prefix.empty())
        prefix = key.substr(0, key.rfind('.') + 1);
      else if (key.find('.') == std::string::npos)
        key = prefix + key;
      EXPECT_TRUE(keys.count(key)) << "documented key '" << key << "' is not in ScenarioKeys()";
      ++documented;
    }
  }
  EXPECT_GE(documented, 30);
}

}  // namespace
}  // namespace etsdre
