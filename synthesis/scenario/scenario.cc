// Loading (overrides, then ResolveScenario in scenario_spec.cc) and building the loop from the
// typed spec.
#include "etsdre/synthesis/scenario/scenario.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre {

void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError(source + ": --set '" + assignment +
                        "': expected key=value with a dotted key");
  const std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  // getline drops a trailing empty component ("a.b." reads as a, b): refuse it here.
  if (key.back() == '.')
    throw ScenarioError(source + ": --set '" + assignment + "': empty component in key '" + key +
                        "'");
  for (const char ch : key)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '.' || ch == '-'))
      throw ScenarioError(source + ": --set '" + assignment + "': key '" + key +
                          "' has a character other than letters, digits, '_', '-' and '.'");
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty())
      throw ScenarioError(source + ": --set '" + assignment + "': empty component in key '" + key +
                          "'");
    parts.push_back(p);
  }
  const YAML::Node parsed = LoadStrictYaml(value, source + ": --set '" + assignment + "': value");
  // Walk with explicit node copies (yaml-cpp nodes are references).
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    if (cur[parts[i]] && !cur[parts[i]].IsMap() && !cur[parts[i]].IsNull())
      throw ScenarioError(source + ": --set key '" + key + "': '" + parts[i] +
                          "' is not a mapping");
    if (!cur[parts[i]] || cur[parts[i]].IsNull()) cur[parts[i]] = YAML::Node(YAML::NodeType::Map);
    chain.push_back(cur[parts[i]]);
  }
  chain.back()[parts.back()] = parsed;
}

Scenario LoadScenarioText(const std::string& yaml, const std::string& source,
                          const std::vector<std::string>& overrides, const std::string& base_dir) {
  YAML::Node raw = LoadStrictYaml(yaml, source);
  if (!raw.IsMap()) throw ScenarioError(source + ": expected a YAML mapping at the top level");
  for (const std::string& o : overrides) ApplyOverride(raw, o, source);
  return ResolveScenario(raw, source, base_dir);
}

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string text = ReadTextFile(path, kMaxYamlBytes, "a scenario file");
  const std::string dir = std::filesystem::absolute(path).parent_path().string();
  return LoadScenarioText(text, path, overrides, dir);
}

BuiltLoop BuildLoopWithPlant(const Scenario& s, const BuiltLoop& base,
                             std::shared_ptr<const Model> plant) {
  BuiltLoop b = base;
  b.plant = std::move(plant);
  b.spec.plant = b.plant.get();
  b.spec.design = b.design.get();
  return b;
}

namespace {

Eigen::VectorXd VectorOf(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

void AddReference(const ReferenceSpec& c, int state, ReferenceExosystem& r) {
  if (c.IsStep()) {
    std::vector<ReferenceStep> steps;
    for (const ReferenceStepSpec& st : c.steps) steps.push_back({st.t, st.by});
    r.AddSteps(state, c.initial, steps);
  } else if (c.type == "sine") {
    r.AddSine(state, c.amplitude, c.frequency, c.phase, c.start);
  } else {
    r.AddDampedSine(state, c.amplitude, c.decay, c.frequency, c.phase, c.start);
  }
}

ControllerOptions ControllerOf(const ControllerSpec& c) {
  ControllerOptions co;
  co.sigma = c.sigma;
  co.trigger = c.trigger == "periodic" ? TriggerMode::kPeriodic : TriggerMode::kEvent;
  ParseTriggerRule(c.trigger_rule, &co.trigger_rule.rule);  // the table admits only its words
  co.trigger_rule.floor = c.trigger_floor;
  co.trigger_rule.rate = c.trigger_rate;
  co.trigger_rule.theta = c.trigger_theta;
  co.on_infeasible = c.on_infeasible == "fail"   ? InfeasiblePolicy::kFail
                     : c.on_infeasible == "hold" ? InfeasiblePolicy::kHold
                                                 : InfeasiblePolicy::kRaiseGamma;
  co.gamma_margin = c.gamma_margin;
  co.compute_gamma_star = c.report_gamma_star;
  co.offset_free = c.offset_free == "none"                ? OffsetFree::kNone
                   : c.offset_free == "disturbance_model" ? OffsetFree::kDisturbanceModel
                                                          : OffsetFree::kIntegral;
  co.integral_weight = c.integral_weight;
  co.anti_windup = c.anti_windup == "none" ? AntiWindup::kNone : AntiWindup::kConditional;
  co.rate_limit = c.rate_limit == "stops" ? RateLimit::kStops : RateLimit::kNone;
  co.disturbance_estimator.gain = c.disturbance_observer_gain;
  co.disturbance_estimator.input_gain.enabled = c.input_gain_estimate == "scalar";
  co.disturbance_estimator.input_gain.forgetting = c.input_gain_forgetting;
  co.disturbance_estimator.input_gain.lower = c.input_gain_lower;
  co.disturbance_estimator.input_gain.upper = c.input_gain_upper;
  co.disturbance_estimator.input_gain.covariance = c.input_gain_covariance;
  ParseHoldKind(c.hold, &co.hold);  // the table admits only its words
  co.packet_length = c.packet_length;
  co.hold_model = c.hold_model == "nonlinear" ? HoldModel::kNonlinear : HoldModel::kFrozenLinear;
  co.packet_law = c.packet_law == "frozen_gain" ? PacketLaw::kFrozenGain : PacketLaw::kResolved;
  co.packet_plan = c.packet_plan == "stops" ? PacketPlan::kStops : PacketPlan::kSdre;
  co.plan_horizon = c.plan_horizon;
  co.gamma = c.gamma;
  return co;
}

SimulationOptions SimulationOf(const SimulationSpec& sim) {
  SimulationOptions so;
  so.sampling_time = sim.sampling_time;
  so.t_final = sim.t_final;
  so.output_dt = sim.output_dt;
  so.integrator.rtol = sim.rtol;
  so.integrator.atol = sim.atol;
  so.tracking_band = sim.tracking_band;
  so.tracking_window = sim.tracking_window;
  return so;
}

}  // namespace

BuiltLoop BuildLoop(const Scenario& s) {
  const ScenarioSpec& r = s.spec;
  if (!s.design || !s.plant)
    throw std::invalid_argument("BuildLoop: the scenario was not loaded by LoadScenario");
  BuiltLoop b;
  b.design = s.design;
  b.plant = s.plant;
  LoopSpec& L = b.spec;
  L.design = b.design.get();
  L.plant = b.plant.get();
  const Model& d = *b.design;
  if (d.num_inputs() == 0)
    throw ScenarioError(s.source + ": key 'model': model '" + d.name() +
                        "' has no inputs: a closed-loop scenario needs a controlled plant (this "
                        "scenario can only be analysed by `etsdre roa`)");
  L.sdc_weights.assign(d.num_factorizations(), 0.0);
  for (const auto& [name, w] : r.model.factorization) L.sdc_weights[d.FactorizationIndex(name)] = w;
  const ControllerSpec& c = r.controller;
  L.augment_input = c.saturation == "augment";
  const std::vector<std::string> names = DesignStateNames(d, L.augment_input);
  for (const ReferenceSpec& comp : r.reference)
    AddReference(
        comp, static_cast<int>(std::find(names.begin(), names.end(), comp.state) - names.begin()),
        L.reference);
  L.alpha = c.alpha;
  L.Qa = c.Q;
  L.R = c.R;
  L.controller = ControllerOf(c);
  L.simulation = SimulationOf(r.simulation);
  L.x0 = VectorOf(r.plant.initial_state);
  L.u0 = VectorOf(r.plant.initial_input);
  if (r.plant.has_disturbance) L.disturbance = VectorOf(r.plant.disturbance);
  if (c.gamma_auto) {
    b.gamma_auto = true;
    b.gamma_star_initial = InitialGammaStar(L);
    if (!std::isfinite(b.gamma_star_initial))
      throw std::runtime_error(
          "gamma: auto: no admissible gamma found at the initial state (the game Riccati equation "
          "(8) has no stabilizing positive semidefinite solution in the search range)");
    L.controller.gamma = (1.0 + c.gamma_margin) * b.gamma_star_initial;
  }
  b.gamma = L.controller.gamma;
  return b;
}

std::string ScenarioToYaml(const Scenario& s) {
  YAML::Emitter e;
  e.SetIndent(2);
  e.SetDoublePrecision(15);
  e << s.resolved;
  return std::string(e.c_str()) + "\n";
}

}  // namespace etsdre
