#include "etsdre/verify/roa/roa_spec.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <functional>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/spec_fields.h"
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

#define ETSDRE_ROA(type, member) Member<RoaSpec, type>([](RoaSpec& r) -> type& { return r.member; })

// roa.fit: the fitted candidate's options (lyapunov_fit.h).
const FieldTable<RoaSpec>& FitFields() {
  using S = RoaSpec;
  static const FieldTable<S> t = {
      IntField<S>("degree", ETSDRE_ROA(int, fit.degree), 1, 6, "polynomial degree"),
      NumberField<S>("delta", ETSDRE_ROA(double, fit.delta), kPositive, "a positive number",
                     "positivity margin"),
      NumberField<S>("decrease_rate", ETSDRE_ROA(double, fit.decrease_rate), kNonNegative,
                     "a number >= 0", "required decrease rate"),
      NumberField<S>("margin", ETSDRE_ROA(double, fit.margin), kNonNegative, "a number >= 0",
                     "decrease margin"),
      NumberField<S>("cost_weight", ETSDRE_ROA(double, fit.cost_weight), kPositive,
                     "a positive number", "weight of the cost-to-go term"),
      IntField<S>("max_iterations", ETSDRE_ROA(int, fit.max_iterations), 1, 100000,
                  "Ceres iterations"),
      ChoiceField<S>("linear_solver", ETSDRE_ROA(std::string, fit.linear_solver),
                     {"auto", "dense_qr", "dense_normal_cholesky", "sparse_normal_cholesky",
                      "parallel_normal_cholesky"},
                     "linear solver of the fit's Levenberg-Marquardt"),
      IntField<S>("samples", ETSDRE_ROA(int, fit_samples), 1, 1000000, "training initial states"),
      IntField<S>("held_out", ETSDRE_ROA(int, fit_held_out), 1, 1000000, "held-out states"),
      NumberField<S>(
          "region_factor", ETSDRE_ROA(double, fit_region_factor),
          [](double v) { return v > 0 && v <= 100; }, "a number in (0, 100]",
          "training states in {V0 <= factor c0*}"),
      NumberField<S>("horizon", ETSDRE_ROA(double, fit_data.horizon), kPositive,
                     "a positive time [s]", "trajectory horizon [s]"),
      IntField<S>("points_per_trajectory", ETSDRE_ROA(int, fit_data.points_per_trajectory), 1,
                  10000, "points kept per trajectory"),
      SeedField<S>("seed", ETSDRE_ROA(std::uint64_t, fit_seed), "training-state seed"),
  };
  return t;
}

bool InsideAsked(const RoaSpec& r) { return r.fit.inside_level > 0 || r.fit.inside_weight != 1; }

// roa.fit keys of the boundary-reaching fit (written to the resolved section only when one of
// them differs from its default, so that the resolved section of other fits stays as it is).
const FieldTable<RoaSpec>& FitTargetFields() {
  using S = RoaSpec;
  static const FieldTable<S> t = {
      ChoiceField<S>("target", ETSDRE_ROA(std::string, fit.target), {"cost_to_go", "zubov"},
                     "value target"),
      NumberField<S>("zubov_scale", ETSDRE_ROA(double, fit.zubov_scale), kPositive,
                     "a positive number", "s of W = 1 - exp(-J / s)"),
      NumberField<S>("outside_weight", ETSDRE_ROA(double, fit.outside_weight), kNonNegative,
                     "a number >= 0", "weight of V >= 1 on non-converging states"),
      NumberField<S>("outside_level", ETSDRE_ROA(double, fit.outside_level), kNonNegative,
                     "a number >= 0", "cost_to_go: V >= level on non-converging states (0: off)"),
      // Written only when the ceiling is asked for (the resolved section of other fits stays).
      WrittenIf(NumberField<S>("inside_weight", ETSDRE_ROA(double, fit.inside_weight), kNonNegative,
                               "a number >= 0", "weight of V <= inside_level on converging states"),
                InsideAsked),
      WrittenIf(NumberField<S>("inside_level", ETSDRE_ROA(double, fit.inside_level), kNonNegative,
                               "a number >= 0",
                               "V <= level on the states of converging trajectories (0: off)"),
                InsideAsked),
      ChoiceField<S>("sampling", ETSDRE_ROA(std::string, fit_sampling), {"sublevel", "domain"},
                     "training initial states"),
      IntField<S>("rounds", ETSDRE_ROA(int, fit_rounds), 0, 100, "fit / level alternations"),
      IntField<S>("boundary_samples", ETSDRE_ROA(int, fit_boundary_samples), 1, 1000000,
                  "states added per round"),
      NumberField<S>(
          "boundary_band", ETSDRE_ROA(double, fit_boundary_band),
          [](double v) { return v > 0 && v < 1; }, "a number in (0, 1)",
          "band |V - c*| <= band c* of the added states"),
      WrittenIf(IntField<S>("threads", ETSDRE_ROA(int, fit.threads), 1, 1024,
                            "threads of the fit and its training runs"),
                [](const S& r) { return r.fit.threads != 1; }),
  };
  return t;
}

// roa.level_set.domain: an optional box {lower, upper} around the equilibrium.
void ReadDomain(StrictYamlMap& ls, LevelSetOptions& L, int n) {
  StrictYamlMap dom(ls.Get("domain"), ls.Key("domain"), ls.source());
  L.domain_lower = dom.Vector("lower", n);
  L.domain_upper = dom.Vector("upper", n);
  if (L.domain_lower.empty() != L.domain_upper.empty())
    dom.FailAt("", "expected both 'lower' and 'upper'");
  for (size_t i = 0; i < L.domain_lower.size(); ++i)
    if (!(L.domain_lower[i] < 0 && L.domain_upper[i] > 0))
      dom.FailAt(
          "", "expected lower < 0 < upper in every coordinate (the box contains the equilibrium)");
  dom.Finish();
}

void WriteDomain(const LevelSetOptions& L, YAML::Node& out) {
  for (double v : L.domain_lower) out["domain"]["lower"].push_back(v);
  for (double v : L.domain_upper) out["domain"]["upper"].push_back(v);
}

// roa.level_set: the largest sublevel set c* (level_set.h).
const FieldTable<RoaSpec>& LevelSetFields() {
  using S = RoaSpec;
  auto boxed = [](const S& r) { return !r.level_set.domain_lower.empty(); };
  static const FieldTable<S> t = {
      NumberField<S>("r_min", ETSDRE_ROA(double, level_set.r_min), kPositive, "a positive number",
                     "excluded ball around the equilibrium"),
      WrittenIf(Field<S>{"domain",
                         "search box {lower, upper}",
                         [](StrictYamlMap& m, S& r, NoContext&) {
                           ReadDomain(m, r.level_set, r.dimension);
                         },
                         [](const S& r, YAML::Node& o) { WriteDomain(r.level_set, o); },
                         {}},
                boxed),
      WrittenIf(
          NumberField<S>("radius", ETSDRE_ROA(double, level_set.default_domain_radius), kPositive,
                         "a positive number (domain half-width when no box is given)",
                         "domain half-width when no box is given"),
          [boxed](const S& r) { return !boxed(r); }),
      IntField<S>("starts", ETSDRE_ROA(int, level_set.starts), 1, 100000, "Ipopt multistarts"),
      SeedField<S>("seed", ETSDRE_ROA(std::uint64_t, level_set.seed), "multistart seed"),
      IntField<S>("ipopt_max_iterations", ETSDRE_ROA(int, level_set.ipopt_max_iterations), 1,
                  100000, "Ipopt iterations per start"),
      NumberField<S>("ipopt_tolerance", ETSDRE_ROA(double, level_set.ipopt_tolerance), kPositive,
                     "a positive number", "Ipopt tolerance"),
      NumberField<S>("agreement_tolerance", ETSDRE_ROA(double, level_set.agreement_tolerance),
                     kPositive, "a positive number", "Ipopt / NLopt agreement"),
      BoolField<S>("nlopt", ETSDRE_ROA(bool, level_set.nlopt_check), "NLopt cross-check"),
      IntField<S>("nlopt_max_evaluations", ETSDRE_ROA(int, level_set.nlopt_max_evaluations), 10,
                  100000000, "NLopt evaluations"),
      IntField<S>("ray_points", ETSDRE_ROA(int, level_set.ray_points), 4, 1000000,
                  "points per ray of the ray scan"),
  };
  return t;
}

// roa.certificate: the interval certificate (certificate.h).
const FieldTable<RoaSpec>& CertificateFields() {
  using S = RoaSpec;
  static const FieldTable<S> t = {
      BoolField<S>("enabled", ETSDRE_ROA(bool, certificate.enabled), "run the certificate"),
      NumberField<S>(
          "relative_gap", ETSDRE_ROA(double, certificate.relative_gap),
          [](double v) { return v > 0 && v < 1; }, "a number in (0, 1)",
          "bisection over c stops at this relative gap"),
      IntField<S>("max_boxes", ETSDRE_ROA(int, certificate.max_boxes), 1, 2000000000,
                  "boxes per root subtree of a level attempt"),
      IntField<S>("max_depth", ETSDRE_ROA(int, certificate.max_depth), 1, 200,
                  "bisections of one box"),
      ChoiceField<S>("split", ETSDRE_ROA(std::string, certificate.split), {"smear", "width"},
                     "box splitting rule"),
      IntField<S>("threads", ETSDRE_ROA(int, certificate.threads), 0, 1024, "0: all cores"),
      NumberField<S>("ball_radius", ETSDRE_ROA(double, certificate.ball_radius), kNonNegative,
                     "a number >= 0 (0: automatic)", "box around 0 proven by linearization"),
      IntField<S>("max_levels", ETSDRE_ROA(int, certificate.max_levels), 1, 200,
                  "level attempts of the bisection"),
      WrittenIf(ChoiceField<S>("region", ETSDRE_ROA(std::string, certificate.region),
                               {"whole_set", "component"},
                               "where Vdot < 0 is proven: all of {V <= c} or the origin's "
                               "component"),
                [](const S& r) { return r.certificate.region != "whole_set"; }),
  };
  return t;
}

// roa.validation: the sampled check of c* (roa_validation.h).
const FieldTable<RoaSpec>& ValidationFields() {
  using S = RoaSpec;
  auto open_unit = [](double v) { return v > 0 && v < 1; };
  static const FieldTable<S> t = {
      BoolField<S>("enabled", ETSDRE_ROA(bool, validate), "run the validation"),
      IntField<S>("samples_at_c_star", ETSDRE_ROA(int, validation.samples_at_c_star), 0, 100000000,
                  "samples at c*"),
      IntField<S>("samples_per_level", ETSDRE_ROA(int, validation.samples_per_level), 1, 100000000,
                  "samples per bisection level"),
      IntField<S>("bisection_steps", ETSDRE_ROA(int, validation.bisection_steps), 0, 100,
                  "bisection steps above c*"),
      NumberField<S>(
          "c_upper_factor", ETSDRE_ROA(double, validation.c_upper_factor),
          [](double v) { return v > 1 && std::isfinite(v); }, "a number > 1",
          "bisection upper level / c*"),
      NumberField<S>("c_upper", ETSDRE_ROA(double, validation.c_upper), kNonNegative,
                     "a number >= 0 (0: c_upper_factor c*)", "bisection upper level"),
      IntField<S>("final_samples", ETSDRE_ROA(int, validation.final_samples), 1, 100000000,
                  "samples of the final statement"),
      IntField<S>("max_confirmations", ETSDRE_ROA(int, validation.max_confirmations), 1, 100,
                  "confirmation rounds"),
      NumberField<S>("confirmation_shrink", ETSDRE_ROA(double, validation.confirmation_shrink),
                     open_unit, "a number in (0, 1)", "level shrink per confirmation"),
      NumberField<S>("confidence", ETSDRE_ROA(double, validation.confidence), open_unit,
                     "a number in (0, 1)", "confidence of the statement"),
      IntField<S>("threads", ETSDRE_ROA(int, validation.threads), 0, 1024, "0: all cores"),
      SeedField<S>("seed", ETSDRE_ROA(std::uint64_t, validation.seed), "sample seed"),
      NumberField<S>("horizon", ETSDRE_ROA(double, horizon), kNonNegative,
                     "a time >= 0 [s] (0: the default)", "simulation horizon [s]"),
      NumberField<S>("converge_radius", ETSDRE_ROA(double, autonomous.converge_radius), kPositive,
                     "a positive number", "converged when |x| below this"),
  };
  return t;
}

#undef ETSDRE_ROA

}  // namespace

std::vector<std::string> RoaKeys() {
  std::vector<std::string> keys = {"roa.candidate",
                                   "roa.Q",
                                   "roa.P",
                                   "roa.terms",
                                   "roa.fit.trig_coordinates",
                                   "roa.reference_time",
                                   "roa.slices",
                                   "roa.true_region_grid",
                                   "roa.true_region_samples",
                                   "roa.true_region_seed"};
  for (const auto& [prefix, table] :
       {std::pair{"roa.fit.", &FitFields()}, std::pair{"roa.fit.", &FitTargetFields()},
        std::pair{"roa.level_set.", &LevelSetFields()},
        std::pair{"roa.certificate.", &CertificateFields()},
        std::pair{"roa.validation.", &ValidationFields()}})
    for (const std::string& k : FieldNames(*table, prefix)) keys.push_back(k);
  return keys;
}

RoaSpec ParseRoaSpec(const YAML::Node& roa, int n, const std::vector<std::string>& names, bool loop,
                     const std::string& source) {
  RoaSpec r;
  r.dimension = n;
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
  ReadFields(FitFields(), fit, r);
  ReadFields(FitTargetFields(), fit, r);
  if (const YAML::Node tc = fit.Get("trig_coordinates")) {
    if (!tc.IsSequence()) fit.FailAt("trig_coordinates", "expected a list of coordinates");
    for (size_t i = 0; i < tc.size(); ++i) {
      const std::string key = "trig_coordinates[" + std::to_string(i) + "]";
      const int j = CoordinateIndex(tc[i], names, fit, key);
      for (int k : r.fit.trig_coordinates)
        if (k == j) fit.FailAt(key, "expected each coordinate once");
      r.fit.trig_coordinates.push_back(j);
    }
  }
  fit.Finish();

  StrictYamlMap ls(top.Get("level_set"), "roa.level_set", source);
  ReadFields(LevelSetFields(), ls, r);
  ls.Finish();
  r.fit_data.divergence_radius = r.autonomous.divergence_radius;

  StrictYamlMap ce(top.Get("certificate"), "roa.certificate", source);
  ReadFields(CertificateFields(), ce, r);
  ce.Finish();

  StrictYamlMap va(top.Get("validation"), "roa.validation", source);
  ReadFields(ValidationFields(), va, r);
  va.Finish();
  if (!loop && r.horizon > 0) r.autonomous.horizon = r.horizon;
  RoaValidationOptions& V = r.validation;
  const LevelSetOptions& L = r.level_set;
  V.sampling.domain_lower = L.domain_lower;
  V.sampling.domain_upper = L.domain_upper;
  r.fit_data.converge_radius = r.autonomous.converge_radius;

  r.reference_time = top.Number("reference_time", 0.0, kNonNegative, "a time >= 0 [s]");
  const auto integer_in = [](double hi) {
    return [hi](double v) { return v >= 0 && v <= hi && v == std::floor(v); };
  };
  r.true_region_grid = static_cast<int>(
      top.Number("true_region_grid", 0.0, integer_in(2000), "an integer in [0, 2000]"));
  r.true_region_samples = static_cast<int>(
      top.Number("true_region_samples", 0.0, integer_in(1e7), "an integer in [0, 10000000]"));
  r.true_region_seed = static_cast<std::uint64_t>(top.Number(
      "true_region_seed", 1.0, integer_in(9007199254740992.0), "an integer in [0, 2^53]"));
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
    y["fit"] = FieldsToYaml(FitFields(), r);
    const YAML::Node extra = FieldsToYaml(FitTargetFields(), r);
    if (YAML::Dump(extra) != YAML::Dump(FieldsToYaml(FitTargetFields(), RoaSpec{})))
      for (const auto& kv : extra) y["fit"][kv.first] = kv.second;
    for (int j : r.fit.trig_coordinates) y["fit"]["trig_coordinates"].push_back(names[j]);
  }
  y["level_set"] = FieldsToYaml(LevelSetFields(), r);
  y["certificate"] = FieldsToYaml(CertificateFields(), r);
  y["validation"] = FieldsToYaml(ValidationFields(), r);
  y["reference_time"] = r.reference_time;
  if (r.true_region_grid > 0) y["true_region_grid"] = r.true_region_grid;
  if (r.true_region_samples > 0) {
    y["true_region_samples"] = r.true_region_samples;
    y["true_region_seed"] = r.true_region_seed;
  }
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
