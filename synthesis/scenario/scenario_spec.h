// etsdre/synthesis/scenario/scenario_spec.h — the typed scenario: one struct per section, every
// default filled in, parsed once from YAML by the key tables in scenario_spec.cc.
//
// LoadScenario (scenario.h) fills a ScenarioSpec and keeps it as Scenario::spec; BuildLoop reads
// only this struct. SpecToYaml writes it back with the same key tables, so the resolved YAML
// (summary.json's "scenario", the tuner's ready-to-run files) and the parser cannot disagree:
//
//   ScenarioSpec spec = LoadScenario("scenarios/rov-paper.yaml").spec;
//   spec.controller.sigma = 0.5;
//   std::string text = ScenarioToYaml(spec);   // loads back to an equal spec
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/models/expression_model.h"

namespace etsdre {

/// A YAML subtree with value semantics. yaml-cpp's Node is a handle: copies share the tree, and
/// assigning to a Node writes through to the shared node and moves the other side's memory
/// holder, so two threads copying one spec and assigning a section race on the scenario's own
/// tree. This type copies and assigns by YAML::Clone; reading it is reading a Node.
class YamlValue : public YAML::Node {
 public:
  YamlValue() = default;
  YamlValue(const YAML::Node& n) : YAML::Node(YAML::Clone(n)) {}  // NOLINT: implicit by design
  YamlValue(const YamlValue& o) : YAML::Node(YAML::Clone(o)) {}
  YamlValue(YamlValue&&) noexcept = default;
  YamlValue& operator=(const YAML::Node& n) {
    reset(YAML::Clone(n));
    return *this;
  }
  YamlValue& operator=(const YamlValue& o) {
    if (this != &o) reset(YAML::Clone(o));
    return *this;
  }
  YamlValue& operator=(YamlValue&& o) noexcept {
    reset(o);
    return *this;
  }
};

/// name -> value pairs in the model's order (parameters, factorization weights).
using NamedValues = std::vector<std::pair<std::string, double>>;

struct ModelSpec {
  std::string name;           ///< built-in model, or the name of an expression model (or empty)
  std::string plugin;         ///< plugin path as written, relative to the scenario's folder
  NamedValues parameters;     ///< every design parameter, defaults filled
  NamedValues factorization;  ///< SDC weights (normalized to sum 1 when read)
  /// The formulas of an expression model (model.f given); f is empty otherwise.
  ExpressionModelSpec expression;
  bool is_expression() const { return !expression.f.empty(); }
  bool operator==(const ModelSpec&) const = default;
};

struct PlantSpec {
  bool controlled = true;             ///< the model has inputs (else only initial_state applies)
  NamedValues parameters;             ///< every truth parameter
  std::vector<double> initial_state;  ///< x(0)
  std::vector<double> initial_input;  ///< u(0) (controlled models)
  bool has_disturbance = false;
  std::vector<double> disturbance;  ///< constant w (when has_disturbance)
  bool operator==(const PlantSpec&) const = default;
};

struct ReferenceStepSpec {
  double t = 0, by = 0;  ///< time and increment ({t, to} is read as the increment)
  bool operator==(const ReferenceStepSpec&) const = default;
};

/// One exosystem component.
struct ReferenceSpec {
  std::string state;           ///< design-state name
  std::string type = "steps";  ///< steps | constant | sine | damped_sine
  double initial = 0;          ///< steps / constant
  std::vector<ReferenceStepSpec> steps;
  double amplitude = 1, frequency = 1, phase = 0, start = 0;  ///< sine / damped_sine
  double decay = 0;                                           ///< damped_sine
  bool IsStep() const { return type == "steps" || type == "constant"; }
  bool operator==(const ReferenceSpec&) const = default;
};

struct ControllerSpec {
  std::string saturation = "none";  ///< augment | none (default: augment when inputs are bounded)
  Eigen::MatrixXd Q;                ///< over the design state
  Eigen::MatrixXd R;
  double alpha = 1e-4;
  bool gamma_auto = false;  ///< gamma: auto = (1 + gamma_margin) gamma*(X0)
  double gamma = 1.0;       ///< when !gamma_auto; may be +inf
  double gamma_margin = 0.1;
  double sigma = 0.35;
  std::string trigger = "event";        ///< event | periodic
  std::string trigger_rule = "static";  ///< static | mixed | dynamic | predictive
  double trigger_floor = 0;             ///< eps >= 0 of mixed and predictive
  double trigger_rate = 1;              ///< lambda > 0 [1/s] of dynamic
  double trigger_theta = 1;             ///< theta >= (e^{lambda T} - 1) / lambda of dynamic
  std::string on_infeasible = "fail";   ///< fail | hold | raise_gamma
  bool report_gamma_star = false;
  std::string offset_free = "none";          ///< none | disturbance_model | integral
  double disturbance_observer_gain = 0.5;    ///< L in (0, 1] of the estimator
  std::string input_gain_estimate = "none";  ///< none | scalar (disturbance_model)
  double input_gain_forgetting = 0.98;       ///< lambda in (0, 1] of the theta estimate
  double input_gain_lower = 0.5;             ///< projection interval of theta, lower in (0, 1]
  double input_gain_upper = 2.0;             ///< and upper >= 1
  double input_gain_covariance = 100;        ///< p_max > 0 of the theta estimate
  std::string hold = "zoh";                  ///< zoh | generator | packet
  int packet_length = 10;                    ///< commands per packet (hold: packet)
  std::string hold_model = "nonlinear";      ///< nonlinear | frozen_linear
  std::string packet_law = "resolved";       ///< resolved | frozen_gain
  double integral_weight = 1.0;              ///< Q_I of the integrators (integral)
  std::string anti_windup = "conditional";   ///< conditional | none (integral)
  std::string rate_limit = "none";           ///< none | stops (augment)
  std::string packet_plan = "sdre";          ///< sdre | stops (augment; zoh or packet)
  int plan_horizon = 50;                     ///< samples of the stops plan (packet_plan: stops)
  bool operator==(const ControllerSpec& o) const;
};

/// Size limits checked when the simulation section is read (docs/scenarios.md, "Limits"): a run
/// keeps every sample's record (time, eta, gamma*, the candidate command) and every trajectory
/// row in memory before writing them.
inline constexpr double kMaxSamples = 1e7;         ///< t_final / sampling_time
inline constexpr double kMaxTrajectoryRows = 2e6;  ///< t_final / output_dt + 1

struct SimulationSpec {
  double sampling_time = 0.2, t_final = 45.0, output_dt = 0.02;
  double rtol = 1e-9, atol = 1e-11;
  double tracking_band = 0.1, tracking_window = 5.0;
  bool operator==(const SimulationSpec&) const = default;
};

struct ScenarioSpec {
  std::string name;
  std::optional<std::string> description;
  ModelSpec model;
  PlantSpec plant;
  /// Closed-loop sections (absent from the YAML of an autonomous model: plant.controlled false).
  std::vector<ReferenceSpec> reference;
  ControllerSpec controller;
  SimulationSpec simulation;
  /// Sections validated by their own subcommands (ParseTuneSpec, ParseRoaSpec), kept as given;
  /// not a mapping (null) when absent. Deep copies (YamlValue): a copied spec shares nothing.
  YamlValue tune, roa, montecarlo;
  bool operator==(const ScenarioSpec& o) const;
};

/// The spec as the resolved YAML tree (keys in table order; Scenario::resolved).
YAML::Node SpecToYaml(const ScenarioSpec& spec);
/// The same as text (block style, 15 significant digits).
std::string ScenarioToYaml(const ScenarioSpec& spec);

/// Every key the tables read, dotted ("controller.sigma", "reference[i].type", "tune").
std::vector<std::string> ScenarioKeys();

/// Throws ScenarioError "<source>: key 'simulation.sampling_time' | 'simulation.output_dt':
/// expected at most ..., got ..." when a run of `sim` would pass kMaxSamples or
/// kMaxTrajectoryRows, with the count it would need.
void CheckSimulationSize(const SimulationSpec& sim, const std::string& source);

}  // namespace etsdre
