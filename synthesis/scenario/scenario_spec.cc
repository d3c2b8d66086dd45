// The key tables of a scenario: each section's keys once, read by its resolver and written by
// SpecToYaml. Section resolvers validate in the order the keys are listed.
#include "etsdre/synthesis/scenario/scenario_spec.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <sstream>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/spec_fields.h"

namespace etsdre {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const auto kFinite = [](double v) { return std::isfinite(v); };
const auto kPositive = [](double v) { return v > 0 && std::isfinite(v); };
const auto kNonNegative = [](double v) { return v >= 0 && std::isfinite(v); };

[[noreturn]] void Fail(const std::string& source, const std::string& key, const std::string& w) {
  throw ScenarioError(source + ": key '" + key + "': " + w);
}

std::shared_ptr<const Model> MakeModel(const std::string& name, const std::string& plugin,
                                       const std::string& base_dir, const std::string& source) {
  try {
    if (!plugin.empty()) {
      std::filesystem::path p(plugin);
      if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
      return std::shared_ptr<const Model>(LoadModelPlugin(p.string()));
    }
    return std::shared_ptr<const Model>(CreateModel(name));
  } catch (const std::invalid_argument& e) {
    Fail(source, std::string("model.") + (plugin.empty() ? "name" : "plugin"), e.what());
  }
}

std::shared_ptr<const Model> WithParams(const std::shared_ptr<const Model>& base,
                                        const YAML::Node& params, const std::string& key,
                                        const std::string& source) {
  if (!params || params.IsNull() || (params.IsMap() && params.size() == 0)) return base;
  ParameterSet p = base->parameters();
  try {
    p.UpdateFromYaml(params, source + ": " + key);
    return std::shared_ptr<const Model>(base->WithParameters(p));
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(e.what());
  }
}

int StateIndex(const YAML::Node& n, const std::vector<std::string>& names, const std::string& key,
               const std::string& source) {
  if (!n.IsScalar()) Fail(source, key, "expected a state name");
  const std::string s = n.as<std::string>();
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == s) return static_cast<int>(i);
  Fail(source, key, "unknown state '" + s + "' (expected one of: " + JoinNames(names) + ")");
}

// A rows x cols matrix of finite numbers (the controller's own messages).
Eigen::MatrixXd ReadMatrix(const YAML::Node& n, int rows, int cols, const std::string& key,
                           const std::string& source) {
  const std::string shape =
      "expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix (list of rows)";
  if (!n.IsSequence() || static_cast<int>(n.size()) != rows) Fail(source, key, shape);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i) {
    if (!n[i].IsSequence() || static_cast<int>(n[i].size()) != cols) Fail(source, key, shape);
    for (int j = 0; j < cols; ++j) {
      try {
        M(i, j) = n[i][j].as<double>();
      } catch (const YAML::Exception&) {
        Fail(source, key, "expected numbers in the matrix");
      }
      if (!std::isfinite(M(i, j))) Fail(source, key, "expected finite numbers in the matrix");
    }
  }
  return M;
}

bool Symmetric(const Eigen::MatrixXd& M) {
  return (M - M.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * (1 + M.cwiseAbs().maxCoeff());
}

YAML::Node MatrixNode(const Eigen::MatrixXd& M) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < M.rows(); ++i) {
    std::vector<double> row(M.cols());
    for (int j = 0; j < M.cols(); ++j) row[j] = M(i, j);
    n.push_back(FlowSequence(row));
  }
  return n;
}

YAML::Node MapNode(const NamedValues& values) {
  YAML::Node n(YAML::NodeType::Map);
  for (const auto& [k, v] : values) n[k] = v;
  return n;
}

// A custom key: its reader and writer written out.
template <class S, class Ctx>
Field<S, Ctx> Custom(std::string name, std::string doc,
                     std::function<void(StrictYamlMap&, S&, Ctx&)> read,
                     std::function<void(const S&, YAML::Node&)> write,
                     std::function<bool(const S&)> when = {}) {
  return {std::move(name), std::move(doc), std::move(read), std::move(write), std::move(when)};
}

// ---------------------------------------------------------------- model

struct ModelContext {
  std::string source, base_dir;
  std::shared_ptr<const Model> design;
};

// factorization: a name or {name: weight}, normalized.
NamedValues ReadFactorization(StrictYamlMap& mr, const Model& design) {
  const std::vector<std::string> fnames = design.factorization_names();
  if (!mr.Has("factorization")) return {{fnames.front(), 1.0}};
  const YAML::Node f = mr.Get("factorization");
  const std::string key = "model.factorization";
  if (f.IsScalar()) {
    const std::string fn = f.as<std::string>();
    if (design.FactorizationIndex(fn) < 0)
      mr.Fail(key, "unknown factorization '" + fn + "' (expected one of: " + JoinNames(fnames) +
                       ", or a mapping name: weight)");
    return {{fn, 1.0}};
  }
  if (!f.IsMap()) mr.Fail(key, "expected a factorization name or a mapping name: weight");
  NamedValues w;
  double sum = 0;
  for (const auto& kv : f) {
    const std::string fn = kv.first.as<std::string>();
    if (design.FactorizationIndex(fn) < 0)
      mr.Fail(key + "." + fn, "unknown factorization (expected one of: " + JoinNames(fnames) + ")");
    const double v = mr.ParseNumber(kv.second, key + "." + fn, "a weight >= 0");
    if (!(v >= 0) || !std::isfinite(v)) mr.Fail(key + "." + fn, "expected a weight >= 0");
    sum += v;
    w.emplace_back(fn, v);
  }
  if (!(sum > 0)) mr.Fail(key, "expected weights with a positive sum");
  for (auto& kv : w) kv.second /= sum;
  return w;
}

// ---- expression models (model.f): formulas as YAML scalars

std::string ReadFormula(StrictYamlMap& m, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) m.Fail(key, "expected a formula (a string such as 'v' or '-k*sin(x) - c*v')");
  return n.as<std::string>();
}

std::vector<std::string> ReadFormulaList(StrictYamlMap& m, const std::string& k) {
  std::vector<std::string> v;
  if (!m.Has(k)) return v;
  const YAML::Node n = m.Get(k);
  if (!n.IsSequence()) m.FailAt(k, "expected a list of formulas");
  for (size_t i = 0; i < n.size(); ++i)
    v.push_back(ReadFormula(m, n[i], m.Key(k) + "[" + std::to_string(i) + "]"));
  return v;
}

// A list of rows of formulas; a list of formulas is one column (b1 of a single input).
FormulaMatrix ReadFormulaMatrix(StrictYamlMap& m, const YAML::Node& n, const std::string& key) {
  FormulaMatrix rows;
  if (!n.IsSequence()) m.Fail(key, "expected a matrix of formulas (a list of rows)");
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string ki = key + "[" + std::to_string(i) + "]";
    if (n[i].IsScalar()) {
      rows.push_back({ReadFormula(m, n[i], ki)});
      continue;
    }
    if (!n[i].IsSequence()) m.Fail(ki, "expected a row (a list of formulas)");
    std::vector<std::string> row;
    for (size_t j = 0; j < n[i].size(); ++j)
      row.push_back(ReadFormula(m, n[i][j], ki + "[" + std::to_string(j) + "]"));
    rows.push_back(row);
  }
  return rows;
}

YAML::Node FormulaMatrixNode(const FormulaMatrix& rows) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const auto& row : rows) {
    YAML::Node r(YAML::NodeType::Sequence);
    for (const auto& f : row) r.push_back(f);
    r.SetStyle(YAML::EmitterStyle::Flow);
    n.push_back(r);
  }
  return n;
}

// states / inputs / disturbances: each a name or {name, unit} (inputs also lower, upper).
std::vector<ExpressionVariable> ReadVariables(StrictYamlMap& m, const std::string& k, bool bounds) {
  std::vector<ExpressionVariable> vars;
  if (!m.Has(k)) return vars;
  const YAML::Node n = m.Get(k);
  if (!n.IsSequence()) m.FailAt(k, "expected a list of names or {name, unit} mappings");
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string ki = m.Key(k) + "[" + std::to_string(i) + "]";
    ExpressionVariable v;
    if (n[i].IsScalar()) {
      v.name = n[i].as<std::string>();
    } else {
      StrictYamlMap vr(n[i], ki, m.source());
      if (!vr.Has("name")) vr.Fail(ki + ".name", "is required: expected a name");
      v.name = vr.String("name", "");
      v.unit = vr.String("unit", "");
      if (bounds) {
        const auto any = [](double x) { return !std::isnan(x); };
        v.lower = vr.Number("lower", v.lower, any, "a number or -inf");
        v.upper = vr.Number("upper", v.upper, any, "a number or inf");
      }
      vr.Finish();
    }
    vars.push_back(v);
  }
  return vars;
}

YAML::Node VariablesNode(const std::vector<ExpressionVariable>& vars) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const ExpressionVariable& v : vars) {
    YAML::Node e;
    e["name"] = v.name;
    if (!v.unit.empty()) e["unit"] = v.unit;
    if (std::isfinite(v.lower)) e["lower"] = v.lower;
    if (std::isfinite(v.upper)) e["upper"] = v.upper;
    e.SetStyle(YAML::EmitterStyle::Flow);
    n.push_back(e);
  }
  return n;
}

// An expression key: only with model.f; written only for expression models.
template <class T>
Field<ModelSpec, ModelContext> ExpressionKey(
    const std::string& name, const std::string& doc, T ExpressionModelSpec::*member,
    std::function<T(StrictYamlMap&, const std::string&)> read,
    std::function<YAML::Node(const T&)> write) {
  return WrittenIf(Custom<ModelSpec, ModelContext>(
                       name, doc,
                       [name, member, read](StrictYamlMap& m, ModelSpec& s, ModelContext&) {
                         if (!s.is_expression()) {
                           if (m.Has(name))
                             m.FailAt(name,
                                      "applies to expression models only (give the formulas f)");
                           return;
                         }
                         s.expression.*member = read(m, name);
                       },
                       [name, member, write](const ModelSpec& s, YAML::Node& o) {
                         o[name] = write(s.expression.*member);
                       }),
                   [](const ModelSpec& s) { return s.is_expression(); });
}

YAML::Node StringList(const std::vector<std::string>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const auto& x : v) n.push_back(x);
  return n;
}

std::shared_ptr<const Model> MakeExpressionModel(StrictYamlMap& m, ModelSpec& s) {
  ExpressionModelSpec& e = s.expression;
  e.name = s.name;
  e.parameters.clear();
  const YAML::Node params = m.Get("parameters");
  if (params && !params.IsMap()) m.FailAt("parameters", "expected a mapping name: number");
  if (params)
    for (const auto& kv : params) {
      const std::string k = kv.first.as<std::string>();
      e.parameters.emplace_back(
          k, m.ParseNumber(kv.second, m.Key("parameters." + k), "a finite number"));
    }
  try {
    return std::make_shared<const ExpressionModel>(CompileExpressions(e), ParameterSet());
  } catch (const ExpressionModelError& error) {
    m.FailAt(error.key(), error.what());
  }
}

const FieldTable<ModelSpec, ModelContext>& ModelFields() {
  using S = ModelSpec;
  using C = ModelContext;
  using E = ExpressionModelSpec;
  auto non_empty = [](std::string S::*p) { return [p](const S& s) { return !(s.*p).empty(); }; };
  auto list = [](StrictYamlMap& m, const std::string& k) { return ReadFormulaList(m, k); };
  auto matrix = [](StrictYamlMap& m, const std::string& k) {
    return m.Has(k) ? ReadFormulaMatrix(m, m.Get(k), m.Key(k)) : FormulaMatrix();
  };
  auto variables = [](bool bounds) {
    return [bounds](StrictYamlMap& m, const std::string& k) { return ReadVariables(m, k, bounds); };
  };
  static const FieldTable<S, C> t = {
      WrittenIf(StringField<S, C>("name", &S::name,
                                  "built-in model (or the name of an expression model)"),
                non_empty(&S::name)),
      WrittenIf(Custom<S, C>(
                    "plugin", "path of a model plugin, relative to the scenario file",
                    [](StrictYamlMap& m, S& s, C&) {
                      s.plugin = m.String("plugin", "");
                      if (m.Has("f")) {
                        if (!s.plugin.empty())
                          m.Fail("model.plugin", "an expression model (model.f) takes no plugin");
                        s.expression.f = {""};  // marks the section; read by the key f
                        if (s.name.empty()) s.name = "expression";
                        return;
                      }
                      if (s.name.empty() == s.plugin.empty())
                        m.Fail("model", "expected exactly one of 'name' (built-in: " +
                                            JoinNames(BuiltinModelNames()) +
                                            "), 'plugin' (path to a model plugin) or 'f' "
                                            "(formulas of an expression model)");
                    },
                    [](const S& s, YAML::Node& o) { o["plugin"] = s.plugin; }),
                non_empty(&S::plugin)),
      ExpressionKey<std::vector<ExpressionVariable>>(
          "states", "expression model: states, each a name or {name, unit}", &E::states,
          variables(false), VariablesNode),
      ExpressionKey<std::vector<ExpressionVariable>>(
          "inputs", "expression model: inputs, each a name or {name, unit, lower, upper}",
          &E::inputs, variables(true), VariablesNode),
      ExpressionKey<std::vector<ExpressionVariable>>(
          "disturbances", "expression model: disturbance channels, each a name or {name, unit}",
          &E::disturbances, variables(false), VariablesNode),
      ExpressionKey<std::vector<std::pair<std::string, std::string>>>(
          "definitions", "expression model: named sub-formulas {name: formula}, in order",
          &E::definitions,
          [](StrictYamlMap& m, const std::string& k) {
            std::vector<std::pair<std::string, std::string>> d;
            if (!m.Has(k)) return d;
            const YAML::Node n = m.Get(k);
            if (!n.IsMap()) m.FailAt(k, "expected a mapping name: formula");
            for (const auto& kv : n) {
              const std::string name = kv.first.as<std::string>();
              d.emplace_back(name, ReadFormula(m, kv.second, m.Key(k + "." + name)));
            }
            return d;
          },
          [](const std::vector<std::pair<std::string, std::string>>& d) {
            YAML::Node n(YAML::NodeType::Map);
            for (const auto& [k, v] : d) n[k] = v;
            return n;
          }),
      ExpressionKey<std::vector<std::string>>(
          "f", "expression model: f(x), one formula per state", &E::f,
          [list](StrictYamlMap& m, const std::string& k) {
            std::vector<std::string> f = list(m, k);
            if (f.empty()) m.FailAt(k, "expected a list of formulas, one per state");
            return f;
          },
          StringList),
      ExpressionKey<FormulaMatrix>("b1", "expression model: b1(x), n rows of m formulas", &E::b1,
                                   matrix, FormulaMatrixNode),
      ExpressionKey<FormulaMatrix>("b2", "expression model: b2(x), n rows of q formulas", &E::b2,
                                   matrix, FormulaMatrixNode),
      ExpressionKey<std::vector<std::string>>(
          "w0", "expression model: constant disturbance w0 (parameters only), q formulas", &E::w0,
          list, StringList),
      ExpressionKey<std::vector<std::pair<std::string, FormulaMatrix>>>(
          "sdc", "expression model: SDC matrices {name: n x n formulas} with F(x) x = f - b2 w0",
          &E::sdc,
          [](StrictYamlMap& m, const std::string& k) {
            std::vector<std::pair<std::string, FormulaMatrix>> d;
            if (!m.Has(k)) return d;
            const YAML::Node n = m.Get(k);
            if (!n.IsMap()) m.FailAt(k, "expected a mapping name: matrix of formulas");
            for (const auto& kv : n) {
              const std::string name = kv.first.as<std::string>();
              d.emplace_back(name, ReadFormulaMatrix(m, kv.second, m.Key(k + "." + name)));
            }
            return d;
          },
          [](const std::vector<std::pair<std::string, FormulaMatrix>>& d) {
            YAML::Node n(YAML::NodeType::Map);
            for (const auto& [k, v] : d) n[k] = FormulaMatrixNode(v);
            return n;
          }),
      ExpressionKey<std::vector<std::string>>(
          "fixed_parameters",
          "expression model: parameters the Monte Carlo keeps at their nominal values",
          &E::fixed_parameters,
          [](StrictYamlMap& m, const std::string& k) {
            std::vector<std::string> v;
            if (!m.Has(k)) return v;
            const YAML::Node n = m.Get(k);
            if (!n.IsSequence()) m.FailAt(k, "expected a list of parameter names");
            for (size_t i = 0; i < n.size(); ++i) {
              if (!n[i].IsScalar())
                m.Fail(m.Key(k) + "[" + std::to_string(i) + "]", "expected a parameter name");
              v.push_back(n[i].as<std::string>());
            }
            return v;
          },
          StringList),
      Custom<S, C>(
          "parameters",
          "overrides of the design model's parameters (an expression model: its parameters)",
          [](StrictYamlMap& m, S& s, C& c) {
            if (s.is_expression()) {
              c.design = MakeExpressionModel(m, s);
            } else {
              const YAML::Node params = m.Get("parameters");
              auto base = MakeModel(s.name, s.plugin, c.base_dir, c.source);
              c.design = WithParams(base, params, "model.parameters", c.source);
            }
            s.parameters = c.design->parameters().values();
          },
          [](const S& s, YAML::Node& o) { o["parameters"] = MapNode(s.parameters); }),
      Custom<S, C>(
          "factorization", "an SDC factorization name or a mapping {name: weight}",
          [](StrictYamlMap& m, S& s, C& c) { s.factorization = ReadFactorization(m, *c.design); },
          [](const S& s, YAML::Node& o) { o["factorization"] = MapNode(s.factorization); }),
  };
  return t;
}

// ---------------------------------------------------------------- plant

struct PlantContext {
  std::string source;
  std::shared_ptr<const Model> design, truth;
};

const FieldTable<PlantSpec, PlantContext>& PlantFields() {
  using S = PlantSpec;
  using C = PlantContext;
  auto controlled = [](const S& s) { return s.controlled; };
  static const FieldTable<S, C> t = {
      Custom<S, C>(
          "parameters", "truth-model parameters on top of the design's",
          [](StrictYamlMap& m, S& s, C& c) {
            c.truth = WithParams(c.design, m.Get("parameters"), "plant.parameters", c.source);
            s.parameters = c.truth->parameters().values();
          },
          [](const S& s, YAML::Node& o) { o["parameters"] = MapNode(s.parameters); }),
      Custom<S, C>(
          "initial_state", "x(0), one number per model state",
          [](StrictYamlMap& m, S& s, C& c) {
            const int n = c.design->num_states();
            s.initial_state =
                m.Vector("initial_state", n, std::vector<double>(n, 0.0), s.controlled);
          },
          [](const S& s, YAML::Node& o) { o["initial_state"] = FlowSequence(s.initial_state); }),
      Custom<S, C>(
          "initial_input", "u(0)",
          [](StrictYamlMap& m, S& s, C& c) {
            const int k = c.design->num_inputs();
            s.initial_input = m.Vector("initial_input", k, std::vector<double>(k, 0.0), false);
          },
          [](const S& s, YAML::Node& o) { o["initial_input"] = FlowSequence(s.initial_input); },
          controlled),
      WrittenIf(
          Custom<S, C>(
              "disturbance", "a constant external disturbance w",
              [](StrictYamlMap& m, S& s, C& c) {
                s.has_disturbance = m.Has("disturbance");
                if (s.has_disturbance)
                  s.disturbance = m.Vector("disturbance", c.design->num_disturbances(), {}, true);
              },
              [](const S& s, YAML::Node& o) { o["disturbance"] = FlowSequence(s.disturbance); },
              controlled),
          [](const S& s) { return s.has_disturbance; }),
  };
  return t;
}

// ---------------------------------------------------------------- reference

struct ReferenceContext {
  std::string source, key;  ///< key: "reference[i]"
  std::vector<std::string> design_names;
};

std::vector<ReferenceStepSpec> ReadSteps(StrictYamlMap& rr, const ReferenceSpec& c,
                                         const ReferenceContext& ctx) {
  std::vector<ReferenceStepSpec> steps;
  if (c.type != "steps" || !rr.Has("steps")) {
    rr.Get("steps");  // constant: accepted and ignored
    return steps;
  }
  const YAML::Node sl = rr.Get("steps");
  const std::string& key = ctx.key;
  if (!sl.IsSequence()) rr.Fail(key + ".steps", "expected a list of {t, by} or {t, to}");
  double level = c.initial, last_t = -kInf;
  for (size_t j = 0; j < sl.size(); ++j) {
    const std::string sk = key + ".steps[" + std::to_string(j) + "]";
    StrictYamlMap sr(sl[j], sk, ctx.source);
    const double t = sr.Number(
        "t", kInf, [](double v) { return std::isfinite(v) && v >= 0; }, "a time >= 0");
    if (!std::isfinite(t)) sr.Fail(sk + ".t", "is required: expected a time >= 0");
    if (t < last_t) sr.Fail(sk + ".t", "expected steps in increasing time order");
    last_t = t;
    const bool by = sr.Has("by"), to = sr.Has("to");
    if (by == to) sr.Fail(sk, "expected exactly one of 'by' (increment) or 'to' (new value)");
    const double delta = by ? sr.Number("by", 0, kFinite, "a finite number")
                            : sr.Number("to", 0, kFinite, "a finite number") - level;
    level += delta;
    sr.Finish();
    steps.push_back({t, delta});
  }
  return steps;
}

YAML::Node StepsNode(const std::vector<ReferenceStepSpec>& steps) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const ReferenceStepSpec& st : steps) {
    YAML::Node s;
    s["t"] = st.t;
    s["by"] = st.by;
    s.SetStyle(YAML::EmitterStyle::Flow);
    n.push_back(s);
  }
  return n;
}

const FieldTable<ReferenceSpec, ReferenceContext>& ReferenceFields() {
  using S = ReferenceSpec;
  using C = ReferenceContext;
  auto step = [](const S& s) { return s.IsStep(); };
  auto sine = [](const S& s) { return !s.IsStep(); };
  static const FieldTable<S, C> t = {
      Custom<S, C>(
          "state", "design-state name",
          [](StrictYamlMap& m, S& s, C& c) {
            if (!m.Has("state"))
              m.Fail(c.key + ".state",
                     "is required: expected a state name (" + JoinNames(c.design_names) + ")");
            StateIndex(m.Get("state"), c.design_names, c.key + ".state", c.source);
            s.state = m.Get("state").as<std::string>();
          },
          [](const S& s, YAML::Node& o) { o["state"] = s.state; }),
      ChoiceField<S, C>("type", &S::type, {"steps", "constant", "sine", "damped_sine"},
                        "steps / constant / sine / damped_sine"),
      NumberField<S, C>("initial", &S::initial, kFinite, "a finite number", "initial value", step),
      Custom<S, C>(
          "steps", "[{t, by} or {t, to}]",
          [](StrictYamlMap& m, S& s, C& c) { s.steps = ReadSteps(m, s, c); },
          [](const S& s, YAML::Node& o) { o["steps"] = StepsNode(s.steps); }, step),
      NumberField<S, C>("amplitude", &S::amplitude, kFinite, "a finite number", "amplitude", sine),
      NumberField<S, C>("frequency", &S::frequency, kPositive, "a positive frequency [rad/s]",
                        "frequency [rad/s]", sine),
      NumberField<S, C>("phase", &S::phase, kFinite, "a finite number [rad]", "phase [rad]", sine),
      NumberField<S, C>("start", &S::start, kNonNegative, "a time >= 0", "start time [s]", sine),
      NumberField<S, C>("decay", &S::decay, kNonNegative, "a decay rate >= 0 [1/s]",
                        "decay rate [1/s]", [](const S& s) { return s.type == "damped_sine"; }),
  };
  return t;
}

// ---------------------------------------------------------------- controller

struct ControllerContext {
  std::string source;
  std::vector<std::string> design_names;
  std::vector<int> tracked;  ///< design-state indices of the reference components
  int inputs = 0;
};

Eigen::MatrixXd ReadQ(StrictYamlMap& cr, const ControllerContext& c) {
  const int na = static_cast<int>(c.design_names.size());
  const std::string key = "controller.Q";
  Eigen::MatrixXd Qa = Eigen::MatrixXd::Zero(na, na);
  const YAML::Node Qn = cr.Get("Q");
  if (!Qn) {
    for (int i : c.tracked) Qa(i, i) = 10.0;
  } else if (Qn.IsScalar()) {
    const double qv = cr.ParseNumber(Qn, key, "a number >= 0");
    if (!(qv >= 0) || !std::isfinite(qv)) cr.Fail(key, "expected a number >= 0");
    if (c.tracked.empty())
      cr.Fail(key,
              "a scalar Q weighs the tracked states, but the scenario has no reference: give a "
              "mapping state: weight or a matrix");
    for (int i : c.tracked) Qa(i, i) = qv;
  } else if (Qn.IsMap()) {
    for (const auto& kv : Qn) {
      const int idx = StateIndex(kv.first, c.design_names, key, c.source);
      const std::string k = key + "." + kv.first.as<std::string>();
      const double qv = cr.ParseNumber(kv.second, k, "a number >= 0");
      if (!(qv >= 0) || !std::isfinite(qv)) cr.Fail(k, "expected a number >= 0");
      Qa(idx, idx) = qv;
    }
  } else {
    Qa = ReadMatrix(Qn, na, na, key, c.source);
    if (!Symmetric(Qa)) cr.Fail(key, "expected a symmetric matrix");
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Qa);
  if (es.eigenvalues().minCoeff() < -1e-12 * (1 + Qa.norm()))
    cr.Fail(key, "expected a positive semidefinite matrix");
  return Qa;
}

Eigen::MatrixXd ReadR(StrictYamlMap& cr, const ControllerContext& c) {
  const std::string key = "controller.R";
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(c.inputs, c.inputs);
  const YAML::Node Rn = cr.Get("R");
  if (!Rn) return 10.0 * R;
  if (Rn.IsScalar()) {
    const double rv = cr.ParseNumber(Rn, key, "a positive number");
    if (!kPositive(rv)) cr.Fail(key, "expected a positive number");
    return rv * R;
  }
  R = ReadMatrix(Rn, c.inputs, c.inputs, key, c.source);
  if (!Symmetric(R)) cr.Fail(key, "expected a symmetric matrix");
  Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success) cr.Fail(key, "expected a positive definite matrix");
  return R;
}

void ReadGamma(StrictYamlMap& cr, ControllerSpec& s) {
  const YAML::Node g = cr.Get("gamma");
  s.gamma_auto = g && g.IsScalar() && g.as<std::string>() == "auto";
  if (!s.gamma_auto)
    s.gamma = cr.Number(
        "gamma", 1.0, [](double v) { return v > 0; }, "a positive number, inf or auto");
}

void WriteGamma(const ControllerSpec& s, YAML::Node& o) {
  if (s.gamma_auto)
    o["gamma"] = "auto";
  else if (std::isinf(s.gamma))
    o["gamma"] = "inf";
  else
    o["gamma"] = s.gamma;
}

// The estimate's keys are written only when it is asked for (resolved scenarios of `none` stay).
bool InputGainAsked(const ControllerSpec& s) { return s.input_gain_estimate != "none"; }

// saturation comes first: it decides the design state, which the reference needs.
const FieldTable<ControllerSpec, ControllerContext>& ControllerFields() {
  using S = ControllerSpec;
  using C = ControllerContext;
  static const FieldTable<S, C> t = {
      ChoiceField<S, C>("saturation", &S::saturation, {"augment", "none"},
                        "input saturation by augmentation"),
      Custom<S, C>(
          "Q", "state weight", [](StrictYamlMap& m, S& s, C& c) { s.Q = ReadQ(m, c); },
          [](const S& s, YAML::Node& o) { o["Q"] = MatrixNode(s.Q); }),
      Custom<S, C>(
          "R", "input weight", [](StrictYamlMap& m, S& s, C& c) { s.R = ReadR(m, c); },
          [](const S& s, YAML::Node& o) { o["R"] = MatrixNode(s.R); }),
      NumberField<S, C>("alpha", &S::alpha, kNonNegative, "a number >= 0", "discount of (3)"),
      Custom<S, C>(
          "gamma", "attenuation level: > 0, inf or auto",
          [](StrictYamlMap& m, S& s, C&) { ReadGamma(m, s); }, WriteGamma),
      NumberField<S, C>("gamma_margin", &S::gamma_margin, kPositive, "a positive number",
                        "margin for auto and raise_gamma"),
      NumberField<S, C>(
          "sigma", &S::sigma, [](double v) { return v > 0 && v <= 1; }, "a number in (0, 1]",
          "triggering factor of (12)"),
      ChoiceField<S, C>("trigger", &S::trigger, {"event", "periodic"}, "event or periodic"),
      // The rule and its parameters are written only where they apply, so that resolved
      // scenarios of the static rule stay as they were.
      WrittenIf(ChoiceField<S, C>("trigger_rule", &S::trigger_rule,
                                  {"static", "mixed", "dynamic", "predictive"},
                                  "the inequality deciding a transmission (docs/triggers.md)"),
                [](const S& s) { return s.trigger_rule != "static"; }),
      WrittenIf(
          NumberField<S, C>("trigger_floor", &S::trigger_floor, kNonNegative, "a number >= 0",
                            "absolute floor eps of mixed and predictive"),
          [](const S& s) { return s.trigger_rule == "mixed" || s.trigger_rule == "predictive"; }),
      WrittenIf(NumberField<S, C>("trigger_rate", &S::trigger_rate, kPositive,
                                  "a positive rate [1/s]", "filter rate lambda of dynamic"),
                [](const S& s) { return s.trigger_rule == "dynamic"; }),
      WrittenIf(NumberField<S, C>("trigger_theta", &S::trigger_theta, kPositive,
                                  "a positive number", "weight theta of dynamic"),
                [](const S& s) { return s.trigger_rule == "dynamic"; }),
      ChoiceField<S, C>("on_infeasible", &S::on_infeasible, {"fail", "hold", "raise_gamma"},
                        "policy where (8) has no admissible solution"),
      BoolField<S, C>("report_gamma_star", &S::report_gamma_star,
                      "compute gamma*(X(iT)) at every sample"),
      // Written only when not `none`, so that resolved scenarios of `none` stay as they were.
      WrittenIf(ChoiceField<S, C>("offset_free", &S::offset_free,
                                  {"none", "disturbance_model", "integral"},
                                  "constant-disturbance rejection"),
                [](const S& s) { return s.offset_free != "none"; }),
      WrittenIf(NumberField<S, C>(
                    "disturbance_observer_gain", &S::disturbance_observer_gain,
                    [](double v) { return v > 0 && v <= 1; }, "a number in (0, 1]",
                    "gain L of the disturbance estimator"),
                [](const S& s) { return s.offset_free == "disturbance_model"; }),
      WrittenIf(
          ChoiceField<S, C>("input_gain_estimate", &S::input_gain_estimate, {"none", "scalar"},
                            "online estimate theta of the input effectiveness"),
          InputGainAsked),
      WrittenIf(NumberField<S, C>(
                    "input_gain_forgetting", &S::input_gain_forgetting,
                    [](double v) { return v > 0 && v <= 1; }, "a number in (0, 1]",
                    "forgetting factor lambda of the theta estimate"),
                InputGainAsked),
      WrittenIf(
          NumberField<S, C>(
              "input_gain_lower", &S::input_gain_lower, [](double v) { return v > 0 && v <= 1; },
              "a number in (0, 1]", "lower end of theta's projection interval"),
          InputGainAsked),
      WrittenIf(NumberField<S, C>(
                    "input_gain_upper", &S::input_gain_upper,
                    [](double v) { return v >= 1 && std::isfinite(v); }, "a finite number >= 1",
                    "upper end of theta's projection interval"),
                InputGainAsked),
      WrittenIf(NumberField<S, C>(
                    "input_gain_covariance", &S::input_gain_covariance,
                    [](double v) { return v > 0 && std::isfinite(v); }, "a positive finite number",
                    "initial and largest covariance p_max of the theta estimate"),
                InputGainAsked),
      // Written only when not `zoh`, so that resolved scenarios of `zoh` stay as they were.
      WrittenIf(ChoiceField<S, C>("hold", &S::hold, {"zoh", "generator", "packet"},
                                  "what the actuator applies between transmissions"),
                [](const S& s) { return s.hold != "zoh"; }),
      WrittenIf(IntField<S, C>("packet_length", &S::packet_length, 1, 1000,
                               "commands per packet (hold: packet)"),
                [](const S& s) { return s.hold == "packet"; }),
      WrittenIf(ChoiceField<S, C>("hold_model", &S::hold_model, {"nonlinear", "frozen_linear"},
                                  "the model a generator or frozen-gain packet runs"),
                [](const S& s) { return s.hold != "zoh"; }),
      WrittenIf(ChoiceField<S, C>("packet_law", &S::packet_law, {"frozen_gain", "resolved"},
                                  "the law along a packet's prediction"),
                [](const S& s) { return s.hold == "packet"; }),
      WrittenIf(NumberField<S, C>(
                    "integral_weight", &S::integral_weight,
                    [](double v) { return v > 0 && std::isfinite(v); }, "a positive finite number",
                    "weight Q_I of the tracked-error integrators"),
                [](const S& s) { return s.offset_free == "integral"; }),
      WrittenIf(ChoiceField<S, C>("anti_windup", &S::anti_windup, {"conditional", "none"},
                                  "integrators under saturation"),
                [](const S& s) { return s.offset_free == "integral"; }),
      // Written only when not `none`, so that resolved scenarios of `none` stay as they were.
      WrittenIf(ChoiceField<S, C>("rate_limit", &S::rate_limit, {"none", "stops"},
                                  "the fin-rate command at the actuator's stops (augment)"),
                [](const S& s) { return s.rate_limit != "none"; }),
      // Written only when not `sdre`, so that resolved scenarios of `sdre` stay as they were.
      WrittenIf(ChoiceField<S, C>("packet_plan", &S::packet_plan, {"sdre", "stops"},
                                  "how a message's commands are planned (augment)"),
                [](const S& s) { return s.packet_plan != "sdre"; }),
      WrittenIf(IntField<S, C>("plan_horizon", &S::plan_horizon, 1, 1000,
                               "samples of the stops plan (packet_plan: stops)"),
                [](const S& s) { return s.packet_plan != "sdre"; }),
  };
  return t;
}

// ---------------------------------------------------------------- simulation

const FieldTable<SimulationSpec>& SimulationFields() {
  using S = SimulationSpec;
  static const FieldTable<S> t = {
      NumberField<S>("sampling_time", &S::sampling_time, kPositive, "a positive time [s]",
                     "T of Remark 4 [s]"),
      NumberField<S>("t_final", &S::t_final, kPositive, "a positive time [s]", "horizon [s]"),
      NumberField<S>("output_dt", &S::output_dt, kNonNegative,
                     "a time >= 0 [s] (0: one row per sample)", "trajectory row spacing [s]"),
      NumberField<S>(
          "rtol", &S::rtol, [](double v) { return v > 0 && v < 1; }, "a number in (0, 1)",
          "Dormand-Prince relative tolerance"),
      NumberField<S>("atol", &S::atol, kPositive, "a positive number",
                     "Dormand-Prince absolute tolerance"),
      NumberField<S>("tracking_band", &S::tracking_band, kPositive, "a positive number",
                     "tracked-at-the-end band"),
      NumberField<S>("tracking_window", &S::tracking_window, kNonNegative, "a time >= 0 [s]",
                     "tracked-at-the-end window [s]"),
  };
  return t;
}

// ---------------------------------------------------------------- top level

const char* const kKeptSections[] = {"tune", "roa", "montecarlo"};

YamlValue* KeptSection(ScenarioSpec& s, const std::string& k) {
  return k == "tune" ? &s.tune : k == "roa" ? &s.roa : &s.montecarlo;
}

// The model section; returns the design model.
std::shared_ptr<const Model> ResolveModel(StrictYamlMap& top, ScenarioSpec& spec,
                                          const std::string& base_dir) {
  if (!top.Has("model"))
    top.Fail("model",
             "is required: expected {name: <built-in>}, {plugin: <path>} or the formulas of an "
             "expression model {states, f, ...}");
  StrictYamlMap mr(top.Get("model"), "model", top.source());
  ModelContext ctx{top.source(), base_dir, nullptr};
  ReadFields(ModelFields(), mr, spec.model, ctx);
  mr.Finish();
  return ctx.design;
}

std::shared_ptr<const Model> ResolvePlant(StrictYamlMap& top, ScenarioSpec& spec,
                                          std::shared_ptr<const Model> design) {
  StrictYamlMap pr(top.Get("plant"), "plant", top.source());
  PlantContext ctx{top.source(), std::move(design), nullptr};
  ReadFields(PlantFields(), pr, spec.plant, ctx);
  pr.Finish();
  return ctx.truth;
}

void ResolveReference(StrictYamlMap& top, ScenarioSpec& spec,
                      const std::vector<std::string>& names) {
  if (!top.Has("reference")) return;
  const YAML::Node rl = top.Get("reference");
  if (!rl.IsSequence()) top.Fail("reference", "expected a list of components");
  for (size_t i = 0; i < rl.size(); ++i) {
    ReferenceContext ctx{top.source(), "reference[" + std::to_string(i) + "]", names};
    StrictYamlMap rr(rl[i], ctx.key, top.source());
    ReferenceSpec c;
    ReadFields(ReferenceFields(), rr, c, ctx);
    rr.Finish();
    spec.reference.push_back(c);
  }
}

void ResolveSimulation(StrictYamlMap& top, ScenarioSpec& spec) {
  StrictYamlMap sr(top.Get("simulation"), "simulation", top.source());
  ReadFields(SimulationFields(), sr, spec.simulation);
  sr.Finish();
  const SimulationSpec& sim = spec.simulation;
  if (sim.sampling_time > sim.t_final)
    sr.Fail("simulation.sampling_time", "expected a sampling time no longer than t_final");
  CheckSimulationSize(sim, top.source());
}

void ResolveKeptSections(StrictYamlMap& top, ScenarioSpec& spec) {
  for (const char* k : kKeptSections)
    if (top.Has(k)) {
      const YAML::Node sec = top.Get(k);
      if (!sec.IsMap()) top.Fail(k, "expected a mapping");
      *KeptSection(spec, k) = sec;  // YamlValue clones
    }
}

// An autonomous vector field: only the plant and the region-of-attraction analysis apply.
void ResolveAutonomous(StrictYamlMap& top, Scenario& s) {
  for (const char* k : {"reference", "controller", "simulation"})
    if (top.Has(k))
      top.Fail(k, "model '" + s.design->name() +
                      "' has no inputs: a closed-loop scenario needs a "
                      "controlled plant (an autonomous model allows only 'plant' and 'roa')");
  s.spec.plant.controlled = false;
  s.plant = ResolvePlant(top, s.spec, s.design);
}

void ResolveClosedLoop(StrictYamlMap& top, Scenario& s) {
  const Model& design = *s.design;
  ScenarioSpec& spec = s.spec;
  bool bounded = false;
  for (const InputBound& b : design.input_bounds()) bounded = bounded || b.bounded();
  StrictYamlMap cr(top.Get("controller"), "controller", top.source());
  ControllerContext ctx{top.source(), {}, {}, design.num_inputs()};
  spec.controller.saturation = bounded ? "augment" : "none";
  ReadFields(ControllerFields(), cr, spec.controller, ctx, 0, 1);  // saturation
  ctx.design_names = DesignStateNames(design, spec.controller.saturation == "augment");
  s.plant = ResolvePlant(top, spec, s.design);
  ResolveReference(top, spec, ctx.design_names);
  for (const ReferenceSpec& c : spec.reference) {
    const int idx =
        static_cast<int>(std::find(ctx.design_names.begin(), ctx.design_names.end(), c.state) -
                         ctx.design_names.begin());
    if (std::find(ctx.tracked.begin(), ctx.tracked.end(), idx) == ctx.tracked.end())
      ctx.tracked.push_back(idx);
  }
  ReadFields(ControllerFields(), cr, spec.controller, ctx, 1);
  cr.Finish();
  // A reference mode on the imaginary axis (a step: 0, a sine: +-i w) is uncontrollable, so
  // without the discount (8) has no stabilizing solution at any gamma.
  for (const ReferenceSpec& c : spec.reference)
    if (spec.controller.alpha == 0 && !(c.type == "damped_sine" && c.decay > 0))
      cr.Fail("controller.alpha",
              "expected a number > 0 with a " + c.type +
                  " reference: its exosystem mode on the imaginary axis is uncontrollable, so "
                  "with alpha = 0 the game Riccati equation (8) has no stabilizing solution "
                  "(the paper uses alpha = 1e-4)");
  if (spec.controller.rate_limit == "stops" && spec.controller.saturation != "augment")
    cr.Fail("controller.rate_limit",
            "expected none with saturation: none (stops clamps the actuator's rate command, "
            "which only input augmentation has)");
  if (spec.controller.input_gain_estimate != "none") {
    if (spec.controller.offset_free != "disturbance_model")
      cr.Fail("controller.input_gain_estimate",
              "expected none without offset_free: disturbance_model (theta is estimated beside "
              "d_hat from the same prediction)");
    if (spec.controller.hold == "generator")
      cr.Fail("controller.input_gain_estimate",
              "expected none with hold: generator (the actuator's model copy is not sent theta)");
  }
  if (spec.controller.packet_plan == "stops") {
    if (spec.controller.saturation != "augment")
      cr.Fail("controller.packet_plan",
              "expected sdre with saturation: none (stops plans the actuator position between its "
              "stops, which only input augmentation has)");
    if (spec.controller.hold == "generator")
      cr.Fail("controller.packet_plan",
              "expected sdre with hold: generator (stops plans the "
              "commands of a zoh or packet message)");
    if (spec.controller.hold == "packet" &&
        spec.controller.plan_horizon < spec.controller.packet_length)
      cr.Fail("controller.plan_horizon", "expected an integer >= packet_length (" +
                                             std::to_string(spec.controller.packet_length) + ")");
  }
  ResolveSimulation(top, spec);
  const ControllerSpec& c = spec.controller;
  if (c.trigger_rule == "dynamic") {
    auto num = [](double v) {
      std::ostringstream os;
      os << std::setprecision(6) << v;
      return os.str();
    };
    const double min_theta =
        TriggerRuleOptions::MinTheta(c.trigger_rate, spec.simulation.sampling_time);
    if (!(c.trigger_theta >= min_theta))
      cr.Fail("controller.trigger_theta",
              "expected theta >= (e^{lambda T} - 1) / lambda = " + num(min_theta) +
                  " for trigger_rate lambda = " + num(c.trigger_rate) +
                  " and sampling_time T = " + num(spec.simulation.sampling_time) +
                  " (nu >= 0 needs it), got " + num(c.trigger_theta));
  }
}

}  // namespace

void CheckSimulationSize(const SimulationSpec& sim, const std::string& source) {
  auto g = [](double v) {
    std::ostringstream s;
    s << std::setprecision(3) << v;
    return s.str();
  };
  const double samples = std::ceil(sim.t_final / sim.sampling_time);
  if (!(samples <= kMaxSamples))
    Fail(source, "simulation.sampling_time",
         "expected at most " + g(kMaxSamples) + " samples, got t_final / sampling_time = " +
             g(samples) + " samples (about " + g(samples * 40) +
             " bytes of per-sample records): raise sampling_time or shorten t_final");
  const double rows = sim.output_dt > 0 ? std::floor(sim.t_final / sim.output_dt) + 1 : samples + 1;
  if (!(rows <= kMaxTrajectoryRows))
    Fail(source, "simulation.output_dt",
         "expected at most " + g(kMaxTrajectoryRows) + " trajectory rows, got " +
             (sim.output_dt > 0 ? "t_final / output_dt + 1 = " : "one per sample: ") + g(rows) +
             " rows: raise output_dt or shorten t_final");
}

YAML::Node FlowSequence(const std::vector<double>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double x : v) n.push_back(x);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

std::vector<std::string> DesignStateNames(const Model& m, bool augment) {
  std::vector<std::string> names = m.state_names();
  if (augment)
    for (const std::string& u : m.input_names()) names.push_back(u);
  return names;
}

Scenario ResolveScenario(const YAML::Node& raw, const std::string& source,
                         const std::string& base_dir) {
  if (!raw.IsMap()) throw ScenarioError(source + ": expected a YAML mapping at the top level");
  Scenario s;
  s.source = source;
  s.base_dir = base_dir;
  StrictYamlMap top(raw, "", source);
  s.spec.name = top.String("name", std::filesystem::path(source).stem().string());
  if (top.Has("description")) s.spec.description = top.String("description", "");
  s.design = ResolveModel(top, s.spec, base_dir);
  if (s.design->num_inputs() == 0)
    ResolveAutonomous(top, s);
  else
    ResolveClosedLoop(top, s);
  ResolveKeptSections(top, s.spec);
  top.Finish();
  s.resolved = SpecToYaml(s.spec);
  return s;
}

YAML::Node SpecToYaml(const ScenarioSpec& spec) {
  YAML::Node out;
  out["name"] = spec.name;
  if (spec.description) out["description"] = *spec.description;
  out["model"] = FieldsToYaml(ModelFields(), spec.model);
  out["plant"] = FieldsToYaml(PlantFields(), spec.plant);
  if (spec.plant.controlled) {
    YAML::Node refs(YAML::NodeType::Sequence);
    for (const ReferenceSpec& c : spec.reference)
      refs.push_back(FieldsToYaml(ReferenceFields(), c));
    out["reference"] = refs;
    out["controller"] = FieldsToYaml(ControllerFields(), spec.controller);
    out["simulation"] = FieldsToYaml(SimulationFields(), spec.simulation);
  }
  for (const char* k : kKeptSections) {
    const YAML::Node& sec = *KeptSection(const_cast<ScenarioSpec&>(spec), k);
    // A clone: grafting the spec's own node would merge its memory holder into out's (a write
    // to the spec, a race when threads write one spec's scenario text).
    if (sec.IsMap()) out[k] = YAML::Clone(sec);
  }
  return out;
}

std::string ScenarioToYaml(const ScenarioSpec& spec) {
  YAML::Emitter e;
  e.SetIndent(2);
  e.SetDoublePrecision(15);
  e << SpecToYaml(spec);
  return std::string(e.c_str()) + "\n";
}

std::vector<std::string> ScenarioKeys() {
  std::vector<std::string> keys = {"name", "description", "reference"};
  auto add = [&](const std::vector<std::string>& v) {
    keys.insert(keys.end(), v.begin(), v.end());
  };
  add(FieldNames(ModelFields(), "model."));
  add(FieldNames(PlantFields(), "plant."));
  add(FieldNames(ReferenceFields(), "reference[i]."));
  add(FieldNames(ControllerFields(), "controller."));
  add(FieldNames(SimulationFields(), "simulation."));
  for (const char* k : kKeptSections) keys.push_back(k);
  return keys;
}

bool ControllerSpec::operator==(const ControllerSpec& o) const {
  auto same = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
  };
  return saturation == o.saturation && same(Q, o.Q) && same(R, o.R) && alpha == o.alpha &&
         gamma_auto == o.gamma_auto && (gamma_auto || gamma == o.gamma) &&
         gamma_margin == o.gamma_margin && sigma == o.sigma && trigger == o.trigger &&
         trigger_rule == o.trigger_rule && trigger_floor == o.trigger_floor &&
         trigger_rate == o.trigger_rate && trigger_theta == o.trigger_theta &&
         on_infeasible == o.on_infeasible && report_gamma_star == o.report_gamma_star &&
         offset_free == o.offset_free && disturbance_observer_gain == o.disturbance_observer_gain &&
         input_gain_estimate == o.input_gain_estimate &&
         input_gain_forgetting == o.input_gain_forgetting &&
         input_gain_lower == o.input_gain_lower && input_gain_upper == o.input_gain_upper &&
         input_gain_covariance == o.input_gain_covariance && hold == o.hold &&
         packet_length == o.packet_length && hold_model == o.hold_model &&
         packet_law == o.packet_law && integral_weight == o.integral_weight &&
         anti_windup == o.anti_windup && rate_limit == o.rate_limit &&
         packet_plan == o.packet_plan && plan_horizon == o.plan_horizon;
}

bool ScenarioSpec::operator==(const ScenarioSpec& o) const {
  auto text = [](const YAML::Node& n) {
    if (!n.IsMap()) return std::string("<absent>");
    YAML::Emitter e;
    e << n;
    return std::string(e.c_str());
  };
  return name == o.name && description == o.description && model == o.model && plant == o.plant &&
         reference == o.reference && controller == o.controller && simulation == o.simulation &&
         text(tune) == text(o.tune) && text(roa) == text(o.roa) &&
         text(montecarlo) == text(o.montecarlo);
}

}  // namespace etsdre
