#include "etsdre/synthesis/scenario/scenario.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using MapReader = StrictYamlMap;

YAML::Node Seq(const std::vector<double>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double x : v) n.push_back(x);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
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
    throw ScenarioError(source + ": key 'model." + (plugin.empty() ? "name" : "plugin") +
                        "': " + e.what());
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

// Design-state names: the model's states, then its inputs when augmented.
std::vector<std::string> DesignStateNames(const Model& m, bool aug) {
  std::vector<std::string> names = m.state_names();
  if (aug)
    for (const std::string& u : m.input_names()) names.push_back(u);
  return names;
}

int StateIndex(const YAML::Node& n, const std::vector<std::string>& names, const std::string& key,
               const std::string& source) {
  if (!n.IsScalar()) throw ScenarioError(source + ": key '" + key + "': expected a state name");
  const std::string s = n.as<std::string>();
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == s) return static_cast<int>(i);
  throw ScenarioError(source + ": key '" + key + "': unknown state '" + s +
                      "' (expected one of: " + JoinNames(names) + ")");
}

Eigen::MatrixXd Matrix(const YAML::Node& n, int rows, int cols, const std::string& key,
                       const std::string& source) {
  auto fail = [&](const std::string& w) {
    throw ScenarioError(source + ": key '" + key + "': " + w);
  };
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
  if (!n.IsSequence() || static_cast<int>(n.size()) != rows)
    fail("expected a " + shape + " matrix (list of rows)");
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i) {
    if (!n[i].IsSequence() || static_cast<int>(n[i].size()) != cols)
      fail("expected a " + shape + " matrix (list of rows)");
    for (int j = 0; j < cols; ++j) {
      double v;
      try {
        v = n[i][j].as<double>();
      } catch (const YAML::Exception&) {
        fail("expected numbers in the matrix");
      }
      if (!std::isfinite(v)) fail("expected finite numbers in the matrix");
      M(i, j) = v;
    }
  }
  return M;
}

YAML::Node MatrixNode(const Eigen::MatrixXd& M) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < M.rows(); ++i) {
    std::vector<double> row(M.cols());
    for (int j = 0; j < M.cols(); ++j) row[j] = M(i, j);
    n.push_back(Seq(row));
  }
  return n;
}

// Validates `raw` and returns the resolved tree (defaults filled).
YAML::Node Resolve(const YAML::Node& raw, const std::string& source, const std::string& base_dir) {
  if (!raw.IsMap()) throw ScenarioError(source + ": expected a YAML mapping at the top level");
  MapReader top(raw, "", source);
  YAML::Node out;
  out["name"] = top.String("name", std::filesystem::path(source).stem().string());
  if (top.Has("description")) out["description"] = top.String("description", "");

  // ---- model ----
  if (!top.Has("model"))
    top.Fail("model", "is required: expected {name: <built-in>} or {plugin: <path>}");
  MapReader mr(top.Get("model"), "model", source);
  const std::string mname = mr.String("name", "");
  const std::string mplugin = mr.String("plugin", "");
  if (mname.empty() == mplugin.empty())
    mr.Fail("model", "expected exactly one of 'name' (built-in: " + JoinNames(BuiltinModelNames()) +
                         ") or 'plugin' (path to a model plugin)");
  const YAML::Node mparams = mr.Get("parameters");
  auto base = MakeModel(mname, mplugin, base_dir, source);
  auto design = WithParams(base, mparams, "model.parameters", source);
  YAML::Node model_out;
  if (!mname.empty()) model_out["name"] = mname;
  if (!mplugin.empty()) model_out["plugin"] = mplugin;
  YAML::Node pout(YAML::NodeType::Map);
  for (const auto& [k, v] : design->parameters().values()) pout[k] = v;
  model_out["parameters"] = pout;
  // factorization: a name or {name: weight}
  const std::vector<std::string> fnames = design->factorization_names();
  YAML::Node fout(YAML::NodeType::Map);
  if (mr.Has("factorization")) {
    const YAML::Node f = mr.Get("factorization");
    if (f.IsScalar()) {
      const std::string fn = f.as<std::string>();
      if (design->FactorizationIndex(fn) < 0)
        mr.Fail("model.factorization", "unknown factorization '" + fn + "' (expected one of: " +
                                           JoinNames(fnames) + ", or a mapping name: weight)");
      fout[fn] = 1.0;
    } else if (f.IsMap()) {
      double sum = 0;
      for (const auto& kv : f) {
        const std::string fn = kv.first.as<std::string>();
        if (design->FactorizationIndex(fn) < 0)
          mr.Fail("model.factorization." + fn,
                  "unknown factorization (expected one of: " + JoinNames(fnames) + ")");
        const double w = mr.ParseNumber(kv.second, "model.factorization." + fn, "a weight >= 0");
        if (!(w >= 0) || !std::isfinite(w))
          mr.Fail("model.factorization." + fn, "expected a weight >= 0");
        sum += w;
        fout[fn] = w;
      }
      if (!(sum > 0)) mr.Fail("model.factorization", "expected weights with a positive sum");
      for (const auto& kv : f)
        fout[kv.first.as<std::string>()] = fout[kv.first.as<std::string>()].as<double>() / sum;
    } else {
      mr.Fail("model.factorization", "expected a factorization name or a mapping name: weight");
    }
  } else {
    fout[fnames.front()] = 1.0;
  }
  model_out["factorization"] = fout;
  mr.Finish();
  out["model"] = model_out;

  const int n = design->num_states(), m = design->num_inputs(), q = design->num_disturbances();
  if (m == 0) {
    // An autonomous vector field: only the plant and the region-of-attraction analysis apply.
    for (const char* k : {"reference", "controller", "simulation"})
      if (top.Has(k))
        top.Fail(k, "model '" + design->name() +
                        "' has no inputs: a closed-loop scenario needs a "
                        "controlled plant (an autonomous model allows only 'plant' and 'roa')");
    MapReader pr(top.Get("plant"), "plant", source);
    YAML::Node plant_out;
    auto truth = WithParams(design, pr.Get("parameters"), "plant.parameters", source);
    YAML::Node tp(YAML::NodeType::Map);
    for (const auto& [k, v] : truth->parameters().values()) tp[k] = v;
    plant_out["parameters"] = tp;
    plant_out["initial_state"] =
        Seq(pr.Vector("initial_state", n, std::vector<double>(n, 0.0), false));
    pr.Finish();
    out["plant"] = plant_out;
    // Sections kept verbatim for their subcommands (which need BuildLoop for all but roa).
    for (const char* k : {"tune", "roa", "montecarlo"})
      if (top.Has(k)) {
        if (!top.Get(k).IsMap()) top.Fail(k, "expected a mapping");
        out[k] = YAML::Clone(top.Get(k));
      }
    top.Finish();
    return out;
  }
  bool bounded = false;
  for (const InputBound& b : design->input_bounds()) bounded = bounded || b.bounded();

  // ---- controller (saturation first: it decides the design state) ----
  MapReader cr(top.Get("controller"), "controller", source);
  const std::string sat =
      cr.Choice("saturation", bounded ? "augment" : "none", {"augment", "none"});
  const bool aug = sat == "augment";
  const std::vector<std::string> dnames = DesignStateNames(*design, aug);
  const int na = static_cast<int>(dnames.size());

  // ---- plant ----
  MapReader pr(top.Get("plant"), "plant", source);
  YAML::Node plant_out;
  const YAML::Node pparams = pr.Get("parameters");
  auto truth = WithParams(design, pparams, "plant.parameters", source);
  YAML::Node tp(YAML::NodeType::Map);
  for (const auto& [k, v] : truth->parameters().values()) tp[k] = v;
  plant_out["parameters"] = tp;
  plant_out["initial_state"] = Seq(pr.Vector("initial_state", n, {}, true));
  plant_out["initial_input"] =
      Seq(pr.Vector("initial_input", m, std::vector<double>(m, 0.0), false));
  if (pr.Has("disturbance")) plant_out["disturbance"] = Seq(pr.Vector("disturbance", q, {}, true));
  pr.Finish();
  out["plant"] = plant_out;

  // ---- reference ----
  YAML::Node ref_out(YAML::NodeType::Sequence);
  if (top.Has("reference")) {
    const YAML::Node rl = top.Get("reference");
    if (!rl.IsSequence()) top.Fail("reference", "expected a list of components");
    for (size_t i = 0; i < rl.size(); ++i) {
      const std::string key = "reference[" + std::to_string(i) + "]";
      MapReader rr(rl[i], key, source);
      YAML::Node c;
      if (!rr.Has("state"))
        rr.Fail(key + ".state", "is required: expected a state name (" + JoinNames(dnames) + ")");
      StateIndex(rr.Get("state"), dnames, key + ".state", source);
      c["state"] = rr.Get("state").as<std::string>();
      const std::string type =
          rr.Choice("type", "steps", {"steps", "constant", "sine", "damped_sine"});
      c["type"] = type;
      auto finite = [](double v) { return std::isfinite(v); };
      if (type == "steps" || type == "constant") {
        c["initial"] = rr.Number("initial", 0.0, finite, "a finite number");
        YAML::Node steps(YAML::NodeType::Sequence);
        if (type == "steps" && rr.Has("steps")) {
          const YAML::Node sl = rr.Get("steps");
          if (!sl.IsSequence()) rr.Fail(key + ".steps", "expected a list of {t, by} or {t, to}");
          double level = c["initial"].as<double>();
          double last_t = -kInf;
          for (size_t j = 0; j < sl.size(); ++j) {
            const std::string sk = key + ".steps[" + std::to_string(j) + "]";
            MapReader sr(sl[j], sk, source);
            const double t = sr.Number(
                "t", kInf, [](double v) { return std::isfinite(v) && v >= 0; }, "a time >= 0");
            if (!std::isfinite(t)) sr.Fail(sk + ".t", "is required: expected a time >= 0");
            if (t < last_t) sr.Fail(sk + ".t", "expected steps in increasing time order");
            last_t = t;
            const bool by = sr.Has("by"), to = sr.Has("to");
            if (by == to)
              sr.Fail(sk, "expected exactly one of 'by' (increment) or 'to' (new value)");
            double delta = by ? sr.Number("by", 0, finite, "a finite number")
                              : sr.Number("to", 0, finite, "a finite number") - level;
            level += delta;
            sr.Finish();
            YAML::Node s;
            s["t"] = t;
            s["by"] = delta;
            s.SetStyle(YAML::EmitterStyle::Flow);
            steps.push_back(s);
          }
        } else if (type == "constant") {
          rr.Get("steps");
        }
        c["steps"] = steps;
      } else {
        c["amplitude"] = rr.Number("amplitude", 1.0, finite, "a finite number");
        c["frequency"] = rr.Number(
            "frequency", 1.0, [](double v) { return std::isfinite(v) && v > 0; },
            "a positive frequency [rad/s]");
        c["phase"] = rr.Number("phase", 0.0, finite, "a finite number [rad]");
        c["start"] = rr.Number(
            "start", 0.0, [](double v) { return std::isfinite(v) && v >= 0; }, "a time >= 0");
        if (type == "damped_sine")
          c["decay"] = rr.Number(
              "decay", 0.0, [](double v) { return std::isfinite(v) && v >= 0; },
              "a decay rate >= 0 [1/s]");
      }
      rr.Finish();
      ref_out.push_back(c);
    }
  }
  out["reference"] = ref_out;

  // ---- controller (rest) ----
  YAML::Node c_out;
  c_out["saturation"] = sat;
  auto positive = [](double v) { return v > 0 && std::isfinite(v); };
  // Q
  Eigen::MatrixXd Qa = Eigen::MatrixXd::Zero(na, na);
  std::vector<int> tracked;
  for (const auto& comp : ref_out) {
    const int idx = StateIndex(comp["state"], dnames, "reference.state", source);
    if (std::find(tracked.begin(), tracked.end(), idx) == tracked.end()) tracked.push_back(idx);
  }
  if (cr.Has("Q")) {
    const YAML::Node Qn = cr.Get("Q");
    if (Qn.IsScalar()) {
      const double qv = cr.ParseNumber(Qn, "controller.Q", "a number >= 0");
      if (!(qv >= 0) || !std::isfinite(qv)) cr.Fail("controller.Q", "expected a number >= 0");
      if (tracked.empty())
        cr.Fail("controller.Q",
                "a scalar Q weighs the tracked states, but the scenario has no reference: give a "
                "mapping state: weight or a matrix");
      for (int i : tracked) Qa(i, i) = qv;
    } else if (Qn.IsMap()) {
      for (const auto& kv : Qn) {
        const int idx = StateIndex(kv.first, dnames, "controller.Q", source);
        const double qv = cr.ParseNumber(kv.second, "controller.Q." + kv.first.as<std::string>(),
                                         "a number >= 0");
        if (!(qv >= 0) || !std::isfinite(qv))
          cr.Fail("controller.Q." + kv.first.as<std::string>(), "expected a number >= 0");
        Qa(idx, idx) = qv;
      }
    } else {
      Qa = Matrix(Qn, na, na, "controller.Q", source);
      if ((Qa - Qa.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1 + Qa.cwiseAbs().maxCoeff()))
        cr.Fail("controller.Q", "expected a symmetric matrix");
    }
  } else {
    for (int i : tracked) Qa(i, i) = 10.0;
  }
  {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Qa);
    if (es.eigenvalues().minCoeff() < -1e-12 * (1 + Qa.norm()))
      cr.Fail("controller.Q", "expected a positive semidefinite matrix");
  }
  c_out["Q"] = MatrixNode(Qa);
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(m, m);
  if (cr.Has("R")) {
    const YAML::Node Rn = cr.Get("R");
    if (Rn.IsScalar()) {
      const double rv = cr.ParseNumber(Rn, "controller.R", "a positive number");
      if (!positive(rv)) cr.Fail("controller.R", "expected a positive number");
      R *= rv;
    } else {
      R = Matrix(Rn, m, m, "controller.R", source);
      if ((R - R.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1 + R.cwiseAbs().maxCoeff()))
        cr.Fail("controller.R", "expected a symmetric matrix");
      Eigen::LLT<Eigen::MatrixXd> llt(R);
      if (llt.info() != Eigen::Success)
        cr.Fail("controller.R", "expected a positive definite matrix");
    }
  } else {
    R *= 10.0;
  }
  c_out["R"] = MatrixNode(R);
  c_out["alpha"] = cr.Number(
      "alpha", 1e-4, [](double v) { return v >= 0 && std::isfinite(v); }, "a number >= 0");
  if (cr.Has("gamma") && cr.Get("gamma").IsScalar() &&
      cr.Get("gamma").as<std::string>() == "auto") {
    c_out["gamma"] = "auto";
  } else {
    const double g = cr.Number(
        "gamma", 1.0, [](double v) { return v > 0; }, "a positive number, inf or auto");
    if (std::isinf(g))
      c_out["gamma"] = "inf";
    else
      c_out["gamma"] = g;
  }
  c_out["gamma_margin"] = cr.Number("gamma_margin", 0.1, positive, "a positive number");
  c_out["sigma"] = cr.Number(
      "sigma", 0.35, [](double v) { return v > 0 && v <= 1; }, "a number in (0, 1]");
  c_out["trigger"] = cr.Choice("trigger", "event", {"event", "periodic"});
  c_out["on_infeasible"] = cr.Choice("on_infeasible", "fail", {"fail", "hold", "raise_gamma"});
  c_out["report_gamma_star"] = cr.Bool("report_gamma_star", false);
  cr.Finish();
  out["controller"] = c_out;

  // ---- simulation ----
  MapReader sr(top.Get("simulation"), "simulation", source);
  YAML::Node s_out;
  s_out["sampling_time"] = sr.Number("sampling_time", 0.2, positive, "a positive time [s]");
  s_out["t_final"] = sr.Number("t_final", 45.0, positive, "a positive time [s]");
  s_out["output_dt"] = sr.Number(
      "output_dt", 0.02, [](double v) { return v >= 0 && std::isfinite(v); },
      "a time >= 0 [s] (0: one row per sample)");
  s_out["rtol"] = sr.Number(
      "rtol", 1e-9, [](double v) { return v > 0 && v < 1; }, "a number in (0, 1)");
  s_out["atol"] = sr.Number("atol", 1e-11, positive, "a positive number");
  s_out["tracking_band"] = sr.Number("tracking_band", 0.1, positive, "a positive number");
  s_out["tracking_window"] = sr.Number(
      "tracking_window", 5.0, [](double v) { return v >= 0 && std::isfinite(v); },
      "a time >= 0 [s]");
  sr.Finish();
  if (s_out["sampling_time"].as<double>() > s_out["t_final"].as<double>())
    sr.Fail("simulation.sampling_time", "expected a sampling time no longer than t_final");
  out["simulation"] = s_out;

  // Sections validated by their own subcommands (tune, roa, montecarlo) are kept as given.
  for (const char* k : {"tune", "roa", "montecarlo"})
    if (top.Has(k)) {
      const YAML::Node sec = top.Get(k);
      if (!sec.IsMap()) top.Fail(k, "expected a mapping");
      out[k] = YAML::Clone(sec);
    }
  top.Finish();
  return out;
}

}  // namespace

void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError(source + ": --set '" + assignment +
                        "': expected key=value with a dotted key");
  const std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty())
      throw ScenarioError(source + ": --set '" + assignment + "': empty component in key '" + key +
                          "'");
    parts.push_back(p);
  }
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source + ": --set '" + assignment +
                        "': value is not valid YAML: " + e.what());
  }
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
  YAML::Node raw;
  try {
    raw = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source + ": not valid YAML: " + e.what());
  }
  if (!raw.IsMap()) throw ScenarioError(source + ": expected a YAML mapping at the top level");
  for (const std::string& o : overrides) ApplyOverride(raw, o, source);
  Scenario s;
  s.source = source;
  s.base_dir = base_dir;
  s.resolved = Resolve(raw, source, base_dir);
  return s;
}

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream f(path);
  if (!f) throw ScenarioError(path + ": cannot open the scenario file");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string dir = std::filesystem::absolute(path).parent_path().string();
  return LoadScenarioText(ss.str(), path, overrides, dir);
}

namespace {

std::vector<double> VecOf(const YAML::Node& n) {
  std::vector<double> v;
  for (const auto& x : n) v.push_back(x.as<double>());
  return v;
}

Eigen::MatrixXd MatOf(const YAML::Node& n) {
  const int r = static_cast<int>(n.size());
  const int c = r ? static_cast<int>(n[0].size()) : 0;
  Eigen::MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = n[i][j].as<double>();
  return M;
}

double GammaValue(const YAML::Node& n) {
  const std::string s = n.as<std::string>();
  if (s == "inf") return kInf;
  return n.as<double>();
}

}  // namespace

BuiltLoop BuildLoopWithPlant(const Scenario& s, const BuiltLoop& base,
                             std::shared_ptr<const Model> plant) {
  BuiltLoop b = base;
  b.plant = std::move(plant);
  b.spec.plant = b.plant.get();
  b.spec.design = b.design.get();
  return b;
}

BuiltLoop BuildLoop(const Scenario& s) {
  const YAML::Node& r = s.resolved;
  BuiltLoop b;
  const YAML::Node model = r["model"];
  auto base =
      MakeModel(model["name"] ? model["name"].as<std::string>() : "",
                model["plugin"] ? model["plugin"].as<std::string>() : "", s.base_dir, s.source);
  b.design = WithParams(base, model["parameters"], "model.parameters", s.source);
  b.plant = WithParams(b.design, r["plant"]["parameters"], "plant.parameters", s.source);
  LoopSpec& L = b.spec;
  L.design = b.design.get();
  L.plant = b.plant.get();
  const Model& d = *b.design;
  if (d.num_inputs() == 0)
    throw ScenarioError(s.source + ": key 'model': model '" + d.name() +
                        "' has no inputs: a closed-loop scenario needs a controlled plant (this "
                        "scenario can only be analysed by `etsdre roa`)");
  L.sdc_weights.assign(d.num_factorizations(), 0.0);
  for (const auto& kv : model["factorization"])
    L.sdc_weights[d.FactorizationIndex(kv.first.as<std::string>())] = kv.second.as<double>();
  const YAML::Node c = r["controller"];
  L.augment_input = c["saturation"].as<std::string>() == "augment";
  const std::vector<std::string> dnames = DesignStateNames(d, L.augment_input);
  for (const auto& comp : r["reference"]) {
    const int st = StateIndex(comp["state"], dnames, "reference.state", s.source);
    const std::string type = comp["type"].as<std::string>();
    if (type == "steps" || type == "constant") {
      std::vector<ReferenceStep> steps;
      for (const auto& st_n : comp["steps"])
        steps.push_back({st_n["t"].as<double>(), st_n["by"].as<double>()});
      L.reference.AddSteps(st, comp["initial"].as<double>(), steps);
    } else if (type == "sine") {
      L.reference.AddSine(st, comp["amplitude"].as<double>(), comp["frequency"].as<double>(),
                          comp["phase"].as<double>(), comp["start"].as<double>());
    } else {
      L.reference.AddDampedSine(st, comp["amplitude"].as<double>(), comp["decay"].as<double>(),
                                comp["frequency"].as<double>(), comp["phase"].as<double>(),
                                comp["start"].as<double>());
    }
  }
  L.alpha = c["alpha"].as<double>();
  L.Qa = MatOf(c["Q"]);
  L.R = MatOf(c["R"]);
  ControllerOptions& co = L.controller;
  co.sigma = c["sigma"].as<double>();
  co.trigger =
      c["trigger"].as<std::string>() == "periodic" ? TriggerMode::kPeriodic : TriggerMode::kEvent;
  const std::string inf = c["on_infeasible"].as<std::string>();
  co.on_infeasible = inf == "fail"   ? InfeasiblePolicy::kFail
                     : inf == "hold" ? InfeasiblePolicy::kHold
                                     : InfeasiblePolicy::kRaiseGamma;
  co.gamma_margin = c["gamma_margin"].as<double>();
  co.compute_gamma_star = c["report_gamma_star"].as<bool>();
  const YAML::Node sim = r["simulation"];
  SimulationOptions& so = L.simulation;
  so.sampling_time = sim["sampling_time"].as<double>();
  so.t_final = sim["t_final"].as<double>();
  so.output_dt = sim["output_dt"].as<double>();
  so.integrator.rtol = sim["rtol"].as<double>();
  so.integrator.atol = sim["atol"].as<double>();
  so.tracking_band = sim["tracking_band"].as<double>();
  so.tracking_window = sim["tracking_window"].as<double>();
  const YAML::Node p = r["plant"];
  const std::vector<double> x0 = VecOf(p["initial_state"]), u0 = VecOf(p["initial_input"]);
  L.x0 = Eigen::Map<const Eigen::VectorXd>(x0.data(), x0.size());
  L.u0 = Eigen::Map<const Eigen::VectorXd>(u0.data(), u0.size());
  if (p["disturbance"]) {
    const std::vector<double> w = VecOf(p["disturbance"]);
    L.disturbance = Eigen::Map<const Eigen::VectorXd>(w.data(), w.size());
  }
  if (c["gamma"].as<std::string>() == "auto") {
    b.gamma_auto = true;
    b.gamma_star_initial = InitialGammaStar(L);
    if (!std::isfinite(b.gamma_star_initial))
      throw std::runtime_error(
          "gamma: auto: no admissible gamma found at the initial state (the game Riccati equation "
          "(8) has no stabilizing positive semidefinite solution in the search range)");
    co.gamma = (1.0 + co.gamma_margin) * b.gamma_star_initial;
  } else {
    co.gamma = GammaValue(c["gamma"]);
  }
  b.gamma = co.gamma;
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
