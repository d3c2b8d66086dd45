#include "etsdre/verify/roa/roa_spec.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <functional>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre {
namespace {

const auto kPositive = [](double v) { return v > 0 && std::isfinite(v); };
const auto kNonNegative = [](double v) { return v >= 0 && std::isfinite(v); };

int CoordinateIndex(const YAML::Node& n, const std::vector<std::string>& names, StrictYamlMap& s,
                    const std::string& key) {
  if (!n.IsScalar()) s.FailAt(key, "expected a coordinate name or index");
  const std::string v = n.as<std::string>();
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == v || names[i] == "e_" + v) return static_cast<int>(i);
  try {
    const int i = n.as<int>();
    if (i >= 0 && i < static_cast<int>(names.size())) return i;
  } catch (const YAML::Exception&) {
  }
  s.FailAt(key, "unknown coordinate '" + v + "' (expected one of: " + JoinNames(names) +
                    ", or an index)");
}

}  // namespace

RoaSpec ParseRoaSpec(const YAML::Node& roa, int n, const std::vector<std::string>& names, bool loop,
                     const std::string& source) {
  RoaSpec r;
  StrictYamlMap top(roa, "roa", source);
  std::vector<std::string> kinds = {"lyapunov_equation", "quadratic", "polynomial", "fitted"};
  if (loop) {
    kinds.push_back("sdre");
    kinds.push_back("sdre_frozen");
  } else {
    kinds.push_back("sdc_lyapunov");
  }
  r.candidate = top.Choice("candidate", "lyapunov_equation", kinds);
  r.Q = top.Matrix("Q", n, n);
  if (r.Q.size()) {
    Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (r.Q + r.Q.transpose()));
    if (llt.info() != Eigen::Success || (r.Q - r.Q.transpose()).norm() > 1e-12 * (1 + r.Q.norm()))
      top.FailAt("Q", "expected a symmetric positive definite matrix");
  }
  r.P = top.Matrix("P", n, n);
  if (r.candidate == "quadratic") {
    if (!r.P.size())
      top.FailAt("P", "is required for candidate: quadratic: expected a " + std::to_string(n) +
                          "x" + std::to_string(n) + " matrix");
    Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (r.P + r.P.transpose()));
    if (llt.info() != Eigen::Success) top.FailAt("P", "expected a positive definite matrix");
  } else if (r.P.size()) {
    top.FailAt("P", "is only used with candidate: quadratic");
  }
  const YAML::Node terms = top.Get("terms");
  if (r.candidate == "polynomial") {
    if (!terms || !terms.IsSequence() || terms.size() == 0)
      top.FailAt(
          "terms",
          "is required for candidate: polynomial: expected a list of {coefficient, exponents}");
    for (size_t i = 0; i < terms.size(); ++i) {
      const std::string key = "terms[" + std::to_string(i) + "]";
      StrictYamlMap t(terms[i], "roa." + key, source);
      PolynomialTerm term;
      term.coefficient = t.Number(
          "coefficient", NAN, [](double v) { return std::isfinite(v); }, "a finite number");
      if (std::isnan(term.coefficient))
        t.FailAt("coefficient", "is required: expected a finite number");
      const std::vector<double> e = t.Vector("exponents", n);
      if (e.empty())
        t.FailAt("exponents",
                 "is required: expected a list of " + std::to_string(n) + " integers >= 0");
      for (double x : e) {
        if (!(x >= 0 && x == std::floor(x) && x <= 20))
          t.FailAt("exponents", "expected integers in [0, 20]");
        term.exponents.push_back(static_cast<int>(x));
      }
      t.Finish();
      r.terms.push_back(term);
    }
    try {
      PolynomialLyapunov check(n, r.terms);
      Eigen::LLT<Eigen::MatrixXd> llt(check.QuadraticPart());
      if (llt.info() != Eigen::Success)
        top.FailAt("terms",
                   "expected a polynomial with a positive definite quadratic part (V must be "
                   "positive definite near 0)");
    } catch (const std::invalid_argument& e) {
      top.FailAt("terms", e.what());
    }
  } else if (terms) {
    top.FailAt("terms", "is only used with candidate: polynomial");
  }

  StrictYamlMap fit(top.Get("fit"), "roa.fit", source);
  r.fit.degree = fit.Int("degree", r.fit.degree, 1, 4);
  r.fit.delta = fit.Number("delta", r.fit.delta, kPositive, "a positive number");
  r.fit.decrease_rate =
      fit.Number("decrease_rate", r.fit.decrease_rate, kNonNegative, "a number >= 0");
  r.fit.margin = fit.Number("margin", r.fit.margin, kNonNegative, "a number >= 0");
  r.fit.cost_weight = fit.Number("cost_weight", r.fit.cost_weight, kPositive, "a positive number");
  r.fit.max_iterations = fit.Int("max_iterations", r.fit.max_iterations, 1, 100000);
  r.fit.linear_solver = fit.Choice("linear_solver", r.fit.linear_solver,
                                   {"auto", "dense_qr", "sparse_normal_cholesky"});
  r.fit_samples = fit.Int("samples", r.fit_samples, 1, 1000000);
  r.fit_held_out = fit.Int("held_out", r.fit_held_out, 1, 1000000);
  r.fit_region_factor = fit.Number(
      "region_factor", r.fit_region_factor, [](double v) { return v > 0 && v <= 100; },
      "a number in (0, 100]");
  r.fit_data.horizon = fit.Number("horizon", r.fit_data.horizon, kPositive, "a positive time [s]");
  r.fit_data.points_per_trajectory =
      fit.Int("points_per_trajectory", r.fit_data.points_per_trajectory, 1, 10000);
  r.fit_seed = static_cast<std::uint64_t>(fit.Int("seed", 1, 0, 2147483647));
  fit.Finish();

  StrictYamlMap ls(top.Get("level_set"), "roa.level_set", source);
  LevelSetOptions& L = r.level_set;
  L.r_min = ls.Number("r_min", L.r_min, kPositive, "a positive number");
  StrictYamlMap dom(ls.Get("domain"), "roa.level_set.domain", source);
  L.domain_lower = dom.Vector("lower", n);
  L.domain_upper = dom.Vector("upper", n);
  if (L.domain_lower.empty() != L.domain_upper.empty())
    dom.FailAt("", "expected both 'lower' and 'upper'");
  for (size_t i = 0; i < L.domain_lower.size(); ++i)
    if (!(L.domain_lower[i] < 0 && L.domain_upper[i] > 0))
      dom.FailAt(
          "", "expected lower < 0 < upper in every coordinate (the box contains the equilibrium)");
  dom.Finish();
  L.default_domain_radius = ls.Number("radius", L.default_domain_radius, kPositive,
                                      "a positive number (domain half-width when no box is given)");
  L.starts = ls.Int("starts", L.starts, 1, 100000);
  L.seed = static_cast<std::uint64_t>(ls.Int("seed", 1, 0, 2147483647));
  L.ipopt_max_iterations = ls.Int("ipopt_max_iterations", L.ipopt_max_iterations, 1, 100000);
  L.ipopt_tolerance =
      ls.Number("ipopt_tolerance", L.ipopt_tolerance, kPositive, "a positive number");
  L.agreement_tolerance =
      ls.Number("agreement_tolerance", L.agreement_tolerance, kPositive, "a positive number");
  L.nlopt_check = ls.Bool("nlopt", L.nlopt_check);
  L.nlopt_max_evaluations = ls.Int("nlopt_max_evaluations", L.nlopt_max_evaluations, 10, 100000000);
  L.ray_points = ls.Int("ray_points", L.ray_points, 4, 1000000);
  ls.Finish();
  r.fit_data.divergence_radius = r.autonomous.divergence_radius;

  StrictYamlMap va(top.Get("validation"), "roa.validation", source);
  RoaValidationOptions& V = r.validation;
  r.validate = va.Bool("enabled", true);
  V.samples_at_c_star = va.Int("samples_at_c_star", V.samples_at_c_star, 0, 100000000);
  V.samples_per_level = va.Int("samples_per_level", V.samples_per_level, 1, 100000000);
  V.bisection_steps = va.Int("bisection_steps", V.bisection_steps, 0, 100);
  V.c_upper_factor = va.Number(
      "c_upper_factor", V.c_upper_factor, [](double v) { return v > 1 && std::isfinite(v); },
      "a number > 1");
  V.c_upper = va.Number("c_upper", V.c_upper, kNonNegative, "a number >= 0 (0: c_upper_factor c*)");
  V.final_samples = va.Int("final_samples", V.final_samples, 1, 100000000);
  V.max_confirmations = va.Int("max_confirmations", V.max_confirmations, 1, 100);
  V.confirmation_shrink = va.Number(
      "confirmation_shrink", V.confirmation_shrink, [](double v) { return v > 0 && v < 1; },
      "a number in (0, 1)");
  V.confidence = va.Number(
      "confidence", V.confidence, [](double v) { return v > 0 && v < 1; }, "a number in (0, 1)");
  V.threads = va.Int("threads", V.threads, 0, 1024);
  V.seed = static_cast<std::uint64_t>(va.Int("seed", 1, 0, 2147483647));
  r.horizon = va.Number("horizon", 0.0, kNonNegative, "a time >= 0 [s] (0: the default)");
  if (!loop && r.horizon > 0) r.autonomous.horizon = r.horizon;
  r.autonomous.converge_radius =
      va.Number("converge_radius", r.autonomous.converge_radius, kPositive, "a positive number");
  va.Finish();
  V.sampling.domain_lower = L.domain_lower;
  V.sampling.domain_upper = L.domain_upper;
  r.fit_data.converge_radius = r.autonomous.converge_radius;

  r.reference_time = top.Number("reference_time", 0.0, kNonNegative, "a time >= 0 [s]");
  const YAML::Node sl = top.Get("slices");
  if (sl) {
    if (!sl.IsSequence()) top.FailAt("slices", "expected a list of coordinate pairs");
    for (size_t i = 0; i < sl.size(); ++i) {
      const std::string key = "slices[" + std::to_string(i) + "]";
      if (!sl[i].IsSequence() || sl[i].size() != 2)
        top.FailAt(key, "expected a pair of coordinates");
      const int a = CoordinateIndex(sl[i][0], names, top, key),
                b = CoordinateIndex(sl[i][1], names, top, key);
      if (a == b) top.FailAt(key, "expected two different coordinates");
      r.slices.emplace_back(a, b);
    }
  } else if (n >= 2) {
    r.slices.emplace_back(0, 1);
  }
  top.Finish();
  return r;
}

YAML::Node RoaSpecToYaml(const RoaSpec& r, const std::vector<std::string>& names) {
  YAML::Node y;
  y["candidate"] = r.candidate;
  auto mat = [](const Eigen::MatrixXd& M) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (int i = 0; i < M.rows(); ++i) {
      YAML::Node row(YAML::NodeType::Sequence);
      for (int j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
      n.push_back(row);
    }
    return n;
  };
  if (r.Q.size()) y["Q"] = mat(r.Q);
  if (r.P.size()) y["P"] = mat(r.P);
  for (const auto& t : r.terms) {
    YAML::Node tn;
    tn["coefficient"] = t.coefficient;
    for (int e : t.exponents) tn["exponents"].push_back(e);
    y["terms"].push_back(tn);
  }
  if (r.candidate == "fitted") {
    YAML::Node f;
    f["degree"] = r.fit.degree;
    f["delta"] = r.fit.delta;
    f["decrease_rate"] = r.fit.decrease_rate;
    f["margin"] = r.fit.margin;
    f["cost_weight"] = r.fit.cost_weight;
    f["max_iterations"] = r.fit.max_iterations;
    f["linear_solver"] = r.fit.linear_solver;
    f["samples"] = r.fit_samples;
    f["held_out"] = r.fit_held_out;
    f["region_factor"] = r.fit_region_factor;
    f["horizon"] = r.fit_data.horizon;
    f["points_per_trajectory"] = r.fit_data.points_per_trajectory;
    f["seed"] = r.fit_seed;
    y["fit"] = f;
  }
  YAML::Node l;
  l["r_min"] = r.level_set.r_min;
  if (!r.level_set.domain_lower.empty()) {
    for (double v : r.level_set.domain_lower) l["domain"]["lower"].push_back(v);
    for (double v : r.level_set.domain_upper) l["domain"]["upper"].push_back(v);
  } else {
    l["radius"] = r.level_set.default_domain_radius;
  }
  l["starts"] = r.level_set.starts;
  l["seed"] = r.level_set.seed;
  l["ipopt_max_iterations"] = r.level_set.ipopt_max_iterations;
  l["ipopt_tolerance"] = r.level_set.ipopt_tolerance;
  l["agreement_tolerance"] = r.level_set.agreement_tolerance;
  l["nlopt"] = r.level_set.nlopt_check;
  l["nlopt_max_evaluations"] = r.level_set.nlopt_max_evaluations;
  l["ray_points"] = r.level_set.ray_points;
  y["level_set"] = l;
  YAML::Node v;
  const RoaValidationOptions& V = r.validation;
  v["enabled"] = r.validate;
  v["samples_at_c_star"] = V.samples_at_c_star;
  v["samples_per_level"] = V.samples_per_level;
  v["bisection_steps"] = V.bisection_steps;
  v["c_upper_factor"] = V.c_upper_factor;
  v["c_upper"] = V.c_upper;
  v["final_samples"] = V.final_samples;
  v["max_confirmations"] = V.max_confirmations;
  v["confirmation_shrink"] = V.confirmation_shrink;
  v["confidence"] = V.confidence;
  v["threads"] = V.threads;
  v["seed"] = V.seed;
  v["horizon"] = r.horizon;
  v["converge_radius"] = r.autonomous.converge_radius;
  y["validation"] = v;
  y["reference_time"] = r.reference_time;
  for (const auto& [a, b] : r.slices) {
    YAML::Node p(YAML::NodeType::Sequence);
    p.push_back(names[a]);
    p.push_back(names[b]);
    p.SetStyle(YAML::EmitterStyle::Flow);
    y["slices"].push_back(p);
  }
  return y;
}

}  // namespace etsdre
