#include "roa_output.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "cli_common.h"
#include "gnuplot.h"
#include "run_output.h"

namespace etsdre::cli {
namespace {

nlohmann::json Vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(Number(v[i]));
  return a;
}

nlohmann::json Mat(const Eigen::MatrixXd& M) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) a.push_back(Vec(M.row(i).transpose()));
  return a;
}

nlohmann::json Level(const LevelTrial& t) {
  return {{"phase", ToString(t.phase)}, {"c", Number(t.c)},
          {"samples", t.samples},       {"converged", t.converged},
          {"failures", t.failures},     {"known_failures_inside", t.known_failures_inside},
          {"passed", t.passed()},       {"seconds", Number(t.seconds)}};
}

const LevelTrial* CStarTrial(const RoaValidationResult& v) {
  for (const auto& t : v.levels)
    if (t.phase == LevelPhase::kCStar) return &t;
  return nullptr;
}

/// v with 6 significant digits, for legends.
std::string Short(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string Slug(const std::string& s) {
  std::string o;
  for (char c : s) o += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return o;
}

/// The 1-D case: roa_v_<x>.png, V(x) over the domain with the levels c*, certified c and
/// validated c, the intervals {V <= c} they bound on the x axis, the samples at their V and the
/// true region's ends.
bool WriteRoaLinePlot(const std::filesystem::path& dir, const RoaProblem& p, const RoaReport& r,
                      double lo, double hi, std::string* plot_error) {
  const LyapunovCandidate& V = *p.V;
  const std::string tag = Slug(p.names[0]);
  std::ostringstream vc;
  vc << p.names[0] << ",V\n";
  for (int k = 0; k <= 400; ++k) {
    Eigen::VectorXd x(1);
    x[0] = lo + (hi - lo) * k / 400;
    vc << Csv(x[0]) << "," << Csv(V.Value(x)) << "\n";
  }
  WriteFileAtomic(dir / ("v_" + tag + ".csv"), vc.str());
  const RoaCertificate& C = r.certificate;
  struct Level {
    double c;
    std::string what, colour;
    int row;  // where on the axis its interval is drawn, below the curve
  };
  std::vector<Level> levels;
  if (std::isfinite(r.level.c_star) && r.level.c_star > 0)
    levels.push_back({r.level.c_star, "c* (optimized)", "black", 1});
  if (C.ran && C.certified_c > 0 && std::isfinite(C.certified_c))
    levels.push_back({C.certified_c, "c certified (interval arithmetic)", "#006400", 2});
  if (r.validated_ran && r.validation.c_validated > 0)
    levels.push_back({r.validation.c_validated, "c validated (sampled)", "#1f77b4", 3});
  double vmax = 0;
  for (int k = 0; k <= 400; ++k) {
    Eigen::VectorXd x(1);
    x[0] = lo + (hi - lo) * k / 400;
    if (std::isfinite(V.Value(x))) vmax = std::max(vmax, V.Value(x));
  }
  std::ostringstream gp;
  gp << GnuplotTerminal(900, 560) << "set output outfile\nset datafile separator ','\n"
     << "set datafile missing 'nan'\nset key below maxcols 2\nset grid\n"
     << "set title " << GnuplotQuote(V.kind() + " V on the domain; bars: the intervals {V <= c}")
     << " noenhanced\nset xlabel " << GnuplotQuote(p.names[0]) << " noenhanced\n"
     << "set ylabel 'V'\nset xrange [" << Csv(lo) << ":" << Csv(hi) << "]\n";
  const double bar = 0.04 * std::max(vmax, 1e-12);
  gp << "set yrange [" << Csv(-bar * (levels.size() + 1.5)) << ":" << Csv(1.05 * vmax) << "]\n";
  std::vector<std::string> parts = {"'v_" + tag +
                                    ".csv' skip 1 using 1:2 with lines lw 2 lc rgb '#9467bd' "
                                    "title 'V'"};
  for (const Level& L : levels) {
    Eigen::VectorXd d(1);
    d[0] = 1;
    const double right = LevelRadius(V, d, L.c, 10 * std::max(std::abs(lo), std::abs(hi)));
    d[0] = -1;
    const double left = -LevelRadius(V, d, L.c, 10 * std::max(std::abs(lo), std::abs(hi)));
    const std::string y = Csv(-bar * L.row);
    parts.push_back(Csv(L.c) + " with lines dt 2 lw 1.5 lc rgb '" + L.colour + "' title " +
                    GnuplotQuote("V = " + L.what + " = " + Short(L.c)));
    if (std::isfinite(left) && std::isfinite(right))
      gp << "set arrow from " << Csv(left) << "," << y << " to " << Csv(right) << "," << y
         << " nohead lw 4 lc rgb '" << L.colour << "'\n";
  }
  const RoaValidationResult& v = r.validation;
  if (!v.final_states.empty() || !v.failures.empty()) {
    parts.push_back(
        "'samples.csv' skip 1 using 1:($3 > 0 ? $2 : 1/0) with points pt 7 ps 0.4 lc rgb "
        "'#2ca02c' title 'sampled, converged'");
    parts.push_back(
        "'samples.csv' skip 1 using 1:($3 > 0 ? 1/0 : $2) with points pt 7 ps 0.6 lc rgb "
        "'#d62728' title 'sampled, failed'");
  }
  if (r.boundary.computed)
    for (const auto& x : r.boundary.points)
      gp << "set arrow from " << Csv(x[0]) << ", graph 0 to " << Csv(x[0])
         << ", graph 1 nohead lw 2 dt 3 lc rgb '#ff7f0e'\n";
  if (r.boundary.computed)
    parts.push_back("NaN with lines lw 2 dt 3 lc rgb '#ff7f0e' title 'true region ends'");
  gp << "plot ";
  for (size_t i = 0; i < parts.size(); ++i) gp << (i ? ", \\\n     " : "") << parts[i];
  gp << "\n";
  return RunGnuplot(dir, "roa_v_" + tag, gp.str(), plot_error);
}

}  // namespace

nlohmann::json RoaJson(const RoaProblem& p, const RoaReport& r) {
  nlohmann::json j;
  const LevelSetResult& L = r.level;
  const bool level_ok = L.status == LevelSetStatus::kOk;
  j["status"] = ToString(L.status);
  j["message"] = L.message;
  j["coordinates"] = p.names;
  j["coordinates_meaning"] =
      p.loop ? "e = xi - H_d z_d - e_eq: the design state xi = [x; u] (u the actuator position) "
               "minus the constant reference and the closed-loop equilibrium e_eq of the "
               "continuous-time SDRE loop"
             : "the model's state x (origin = the equilibrium)";
  if (p.loop) {
    j["equilibrium"] = Vec(p.equilibrium);
    j["design_reference"] = Vec(p.design_reference);
    j["gamma_used"] = Number(p.built->gamma);
  }
  nlohmann::json cand;
  cand["kind"] = p.V->kind();
  cand["exact_derivatives"] = p.V->exact_derivatives();
  if (const Eigen::MatrixXd* P = p.V->quadratic_form()) cand["P"] = Mat(*P);
  if (const auto* poly = dynamic_cast<const PolynomialLyapunov*>(p.V.get());
      poly && !p.V->quadratic_form()) {
    nlohmann::json terms = nlohmann::json::array();
    for (const auto& t : poly->terms())
      terms.push_back({{"coefficient", Number(t.coefficient)}, {"exponents", t.exponents}});
    cand["terms"] = terms;
    cand["degree"] = poly->degree();
  }
  if (const auto* lifted = dynamic_cast<const LiftedPolynomialLyapunov*>(p.V.get())) {
    // V(x) = P(z), z = [x; sin x_j; 2 sin^2(x_j / 2)]: P's terms in z.
    nlohmann::json terms = nlohmann::json::array();
    for (const auto& t : lifted->polynomial().terms())
      terms.push_back({{"coefficient", Number(t.coefficient)}, {"exponents", t.exponents}});
    std::vector<std::string> z = p.names;
    for (int j : lifted->trig()) {
      z.push_back("sin(" + p.names[j] + ")");
      z.push_back("2 sin^2(" + p.names[j] + " / 2)");
    }
    cand["lifted"] = {{"form", "V(x) = P(z), z = [x; sin x_j; 2 sin^2(x_j / 2)] (1 - cos x_j)"},
                      {"variables", z},
                      {"terms", terms},
                      {"degree", lifted->polynomial().degree()}};
  }
  cand["quadratic_part"] = Mat(p.V->QuadraticPart());
  if (p.fit) {
    const LyapunovFitResult& f = *p.fit;
    cand["fit"] = {
        {"form", "V = m(x)^T L^T L m(x) + delta |x|^2 (positive definite by construction)"},
        {"monomials", f.monomials},
        {"L", Mat(f.L)},
        {"delta", f.delta},
        {"linear_solver", f.linear_solver},
        {"ceres", f.ceres_report},
        {"success", f.success},
        {"residuals", f.residuals},
        {"parameters", f.parameters},
        {"initial_cost", Number(f.initial_cost)},
        {"final_cost", Number(f.final_cost)},
        {"seconds", Number(f.seconds)},
        {"training_region_c_star_of_lyapunov_equation_V", Number(p.fit_seed_c_star)},
        {"train_check",
         {{"states", p.fit_train.states},
          {"decrease_violated", p.fit_train.decrease_violated},
          {"worst_ratio", Number(p.fit_train.worst_ratio)},
          {"min_v_over_r2", Number(p.fit_train.min_v_over_r2)}}},
        {"held_out_check",
         {{"states", p.fit_held_out.states},
          {"decrease_violated", p.fit_held_out.decrease_violated},
          {"worst_ratio", Number(p.fit_held_out.worst_ratio)},
          {"min_v_over_r2", Number(p.fit_held_out.min_v_over_r2)}}}};
    if (!p.fit_round_reports.empty()) {
      nlohmann::json rounds = nlohmann::json::array();
      for (const FitRoundReport& r : p.fit_round_reports)
        rounds.push_back({{"c_star", Number(r.c_star)},
                          {"optimized_area", Number(r.optimized_area)},
                          {"states_added", r.states_added},
                          {"fit_seconds", Number(r.seconds_fit)},
                          {"kept", r.kept}});
      cand["fit"]["rounds"] = rounds;
      cand["fit"]["rounds_statement"] =
          p.spec.certificate.region == "component"
              ? "each round (roa.certificate.region: component): in c_star the sampled level of "
                "the origin's component of the fit (grid flood), the area of that component of "
                "{V < c} (2-D; c otherwise), the states added in the band around {V = c} and "
                "around the cell that stopped the flood; the fit kept is the one with the "
                "largest area, and only the certificate of that fit proves anything"
              : "each round: c* of the fit (optimized), the area of {V < c*} (2-D; c* "
                "otherwise), the states added in the band around {V = c*} and around the "
                "minimizer; the fit kept is the one with the largest area, and only the "
                "certificate of that fit proves anything";
    }
  }
  j["candidate"] = cand;
  j["c_star"] = Number(L.c_star);
  j["minimizer"] = L.minimizer.size() ? Vec(L.minimizer) : nlohmann::json(nullptr);
  j["level_set"] = {
      {"starts", L.starts},
      {"starts_converged", L.starts_converged},
      {"starts_agreed", L.starts_agreed},
      {"start_values", L.start_values},
      {"exact_derivatives", L.exact_derivatives},
      {"relative_disagreement", Number(L.relative_disagreement)},
      {"seconds", Number(L.seconds)},
      {"nlopt",
       {{"ran", L.nlopt.ran},
        {"c_star", Number(L.nlopt.c_star)},
        {"minimizer", L.nlopt.minimizer.size() ? Vec(L.nlopt.minimizer) : nlohmann::json(nullptr)},
        {"algorithm", L.nlopt.algorithm},
        {"evaluations", L.nlopt.evaluations},
        {"seconds", Number(L.nlopt.seconds)}}}};
  j["optimized"] =
      level_ok ? "Optimized, not proven: c* is the smallest V that Ipopt (local, multi-start) and "
                 "NLopt (global radial search) found at a point with Vdot >= 0 for the " +
                     std::string(p.loop ? "continuous-time SDRE loop (T -> 0, every sample "
                                          "transmitted, saturation included)"
                                        : "vector field xdot = f(x)") +
                     ", up to the optimizers' tolerances; a missed pocket where Vdot >= 0 would "
                     "make it too large. It is an upper bound of what V can certify. What is "
                     "proven is under certificate."
               : "nothing: no level set was found (" + L.message + ")";
  const RoaCertificate& C = r.certificate;
  nlohmann::json cert;
  cert["ran"] = C.ran;
  cert["reason"] = C.reason;
  if (C.ran) {
    cert["ball"] = {
        {"proven", C.ball.proven}, {"radius", Number(C.ball.radius)}, {"reason", C.ball.reason}};
    cert["certified_c"] = Number(C.certified_c);
    cert["c_star_upper_bound"] = Number(C.c_upper);
    cert["c_refuted"] = Number(C.c_refuted);
    cert["relative_gap"] = Number(C.relative_gap);
    cert["target_relative_gap"] = p.spec.certificate.relative_gap;
    cert["boxes"] = C.boxes;
    cert["max_depth"] = C.max_depth;
    cert["seconds"] = Number(C.seconds);
    const bool component = p.spec.certificate.region == "component";
    nlohmann::json attempts = nlohmann::json::array();
    for (const auto& a : C.attempts) {
      attempts.push_back({{"c", Number(a.c)},
                          {"verdict", ToString(a.verdict)},
                          {"boxes", a.boxes},
                          {"max_depth", a.max_depth},
                          {"reason", a.reason},
                          {"seconds", Number(a.seconds)}});
      if (component)
        attempts.back()["component"] = {{"leaves", a.component.leaves},
                                        {"component_boxes", a.component.component_boxes},
                                        {"undecided_outside", a.component.bad_outside},
                                        {"refinement_rounds", a.component.refinement_rounds}};
    }
    cert["attempts"] = attempts;
    if (component) {
      const ComponentLevel& cl = r.component_level;
      cert["region"] = "component";
      cert["certified_boxes"] = C.component.size();
      cert["component_level"] = {
          {"c", Number(cl.c)},
          {"stopped_by", cl.stop},
          {"point", cl.point.size() ? Vec(cl.point) : nlohmann::json(nullptr)},
          {"cells_per_axis", cl.cells_per_axis},
          {"what",
           "sampled: the smallest level at which the origin's component of {V < c} on a grid of "
           "cell centres of the domain reaches a cell with Vdot >= 0 or the domain's edge; the "
           "upper end of the certificate's bisection, c_star_upper_bound (or the optimized c* "
           "when its minimizer joins the origin's component within 1 % of it: valleys of V "
           "away from the origin can hold c* below the component's level)"}};
    }
  }
  const bool component_region = p.spec.certificate.region == "component";
  cert["statement"] =
      C.ran && C.certified_c > 0
          ? (component_region
                 ? "Certified by interval arithmetic (Boost.Interval, outward rounding) for c = "
                   "certified_c: the boxes of the branch-and-bound not proven V > c cover "
                   "{V <= c} ∩ D; their connected component K containing the origin has Vdot < 0 "
                   "proven on every box (outside the proven ball around the origin) and V > c on "
                   "its faces on the domain boundary. K contains the connected component of "
                   "{V <= certified_c} around the origin, which therefore lies in the region of "
                   "attraction of xdot = f(x); certified_area counts that component inside K."
                 : "Certified by interval arithmetic (Boost.Interval, outward rounding): V > c on "
                   "the domain boundary and Vdot < 0 on {V <= c} ∩ D minus the origin for c = "
                   "certified_c, so the connected component of {V <= certified_c} around the "
                   "origin lies in the region of attraction of xdot = f(x).")
          : "Nothing certified: " +
                (C.reason.empty() ? std::string("no level was proven") : C.reason);
  j["certificate"] = cert;
  const RoaValidationResult& v = r.validation;
  const LevelTrial* at_c = CStarTrial(v);
  j["samples"] = at_c ? at_c->samples : 0;
  j["samples_converged"] = at_c ? at_c->converged : 0;
  j["validated"] = at_c ? at_c->passed() : false;
  if (r.validated_ran) {
    const double bound_c =
        at_c && at_c->passed() ? ZeroFailureBound(at_c->samples, v.confidence) : 1.0;
    std::ostringstream cs;
    if (at_c) {
      cs << "At the analytic c* = " << L.c_star << ": " << at_c->converged << " of "
         << at_c->samples << " initial states drawn uniformly in {V <= c*} converged";
      if (at_c->passed())
        cs << "; with " << 100 * v.confidence << " % confidence the failure probability of a "
           << "uniformly drawn initial state is below " << bound_c << " (~3/N). ";
      else
        cs << ": the analytic level set is NOT confirmed for the sampled-data loop. ";
    }
    cs << "Largest sampled level: " << v.statement;
    j["confidence"] = {{"level", v.confidence},
                       {"failure_probability_bound_at_c_star", Number(bound_c)},
                       {"statement", cs.str()}};
    j["sampled"] = {{"what", p.oracle->description()},
                    {"c_validated", Number(v.c_validated)},
                    {"c_rejected", Number(v.c_rejected)},
                    {"c_validated_over_c_star", Number(v.c_validated / L.c_star)},
                    {"final", Level(v.final)},
                    {"failure_probability_bound", Number(v.failure_probability_bound)},
                    {"runs", v.runs},
                    {"failures_seen", v.failures.size()},
                    {"seconds", Number(v.seconds)}};
    nlohmann::json levels = nlohmann::json::array();
    for (const auto& t : v.levels) levels.push_back(Level(t));
    j["sampled"]["levels"] = levels;
  } else {
    j["confidence"] = {{"statement", p.spec.validate
                                         ? "no validation: no level to validate"
                                         : "validation disabled (roa.validation.enabled: false)"}};
  }
  j["true_boundary"] = {{"computed", r.boundary.computed},
                        {"method", r.boundary.method},
                        {"points", r.boundary.points.size()}};
  if (r.boundary.computed && p.V) {
    double vmin = std::numeric_limits<double>::infinity();
    for (const auto& x : r.boundary.points) vmin = std::min(vmin, p.V->Value(x));
    j["true_boundary"]["min_V_on_boundary"] = Number(vmin);
  }
  j["true_boundary"]["area"] = Number(r.boundary_area);
  j["certified_area"] = Number(r.certified_area);
  j["optimized_area"] = Number(r.optimized_area);
  j["coverage"] = Number(r.certified_area / r.boundary_area);
  // Three and more coordinates (autonomous): the three fields above are n-volumes, and the true
  // region's is a sampled estimate with its binomial standard error.
  if (p.field->dim() >= 3 && !p.loop) {
    const int n = p.field->dim(), N = VolumeGridCells(n);
    j["measure"] = "volume in " + std::to_string(n) +
                   " dimensions: certified_area, optimized_area and true_boundary.area are "
                   "volumes (the first two by a grid count of " +
                   std::to_string(N) + "^" + std::to_string(n) + " cells of the domain box)";
    const SampledVolume& t = r.true_region_sampled;
    if (t.samples > 0) {
      j["true_boundary"]["standard_error"] = Number(t.standard_error);
      j["true_boundary"]["samples"] = t.samples;
      j["true_boundary"]["samples_converged"] = t.converged;
      j["true_boundary"]["seed"] = t.seed;
      j["coverage_standard_error"] =
          Number(r.certified_area / r.boundary_area * t.standard_error / t.volume);
    }
  }
  j["roa"] = YamlToJson(RoaSpecToYaml(p.spec, p.names));
  j["scenario"] = YamlToJson(p.scenario.resolved);
  j["seconds"] = Number(r.seconds);
  return j;
}

bool WriteRoaOutputs(const std::filesystem::path& dir, const RoaProblem& p, const RoaReport& r,
                     std::string* plot_error) {
  const int n = p.field->dim();
  const LyapunovCandidate& V = *p.V;
  const RoaValidationResult& v = r.validation;
  // samples.csv: last confirmation run, then every failure seen.
  std::ostringstream sc;
  for (const auto& name : p.names) sc << name << ",";
  sc << "V,converged,set\n";
  auto row = [&](const Eigen::VectorXd& x, int ok, const char* set) {
    for (int i = 0; i < n; ++i) sc << Csv(x[i]) << ",";
    sc << Csv(V.Value(x)) << "," << ok << "," << set << "\n";
  };
  for (size_t i = 0; i < v.final_states.size(); ++i)
    row(v.final_states[i], v.final_converged[i], "confirmation");
  for (const auto& x : v.failures) row(x, 0, "failure");
  WriteFileAtomic(dir / "samples.csv", sc.str());
  if (r.boundary.computed) {
    std::ostringstream bc;
    for (const auto& name : p.names) bc << (&name == &p.names.front() ? "" : ",") << name;
    bc << "\n";
    for (const auto& x : r.boundary.points) {
      for (int i = 0; i < n; ++i) bc << (i ? "," : "") << Csv(x[i]);
      bc << "\n";
    }
    WriteFileAtomic(dir / "true_boundary.csv", bc.str());
  }
  WriteFileAtomic(dir / "roa.json", RoaJson(p, r).dump(2) + "\n");

  bool ok = true;
  const bool have_c = std::isfinite(r.level.c_star) && r.level.c_star > 0;
  const LevelSetOptions& ls = p.spec.level_set;
  // The domain box D of the level-set search, per coordinate.
  auto domain = [&](int i, bool upper) {
    const std::vector<double>& d = upper ? ls.domain_upper : ls.domain_lower;
    return static_cast<size_t>(i) < d.size() ? d[i] : (upper ? 1 : -1) * ls.default_domain_radius;
  };
  double rmax = 0;
  for (int i = 0; i < n; ++i) rmax = std::max({rmax, domain(i, true), -domain(i, false)});
  rmax *= 10;
  const RoaCertificate& C = r.certificate;
  const bool certified = C.ran && C.certified_c > 0 && std::isfinite(C.certified_c);
  const bool validated = r.validated_ran && v.c_validated > 0;
  // The levels drawn: c*, the certified and the validated c, and (for a candidate cheap to
  // evaluate) every other level the sampling tried, passed or rejected.
  struct Drawn {
    double c;
    std::string title, style;
    /// A level of another candidate, x^T P x (the fit's seed), instead of V's.
    const Eigen::MatrixXd* quadratic = nullptr;
  };
  std::vector<Drawn> levels;
  if (have_c)
    levels.push_back(
        {r.level.c_star, "V = c* (optimized, continuous time)", "lw 2 lc rgb 'black'"});
  if (certified)
    levels.push_back(
        {C.certified_c, "V = c certified (interval arithmetic)", "lw 2.5 dt 4 lc rgb '#006400'"});
  if (validated)
    levels.push_back({v.c_validated, "V = c validated (sampled)", "lw 2 dt 2 lc rgb '#1f77b4'"});
  // The fitted V's seed: the Lyapunov-equation quadratic V0 at its own c0* and the training
  // region {V0 <= region_factor c0*} its states were drawn from.
  if (p.fit && p.fit_seed_P.rows() == n && p.fit_seed_c_star > 0 &&
      std::isfinite(p.fit_seed_c_star)) {
    levels.push_back({p.fit_seed_c_star,
                      "seed V0 (Lyapunov eq.) = its c0* = " + Short(p.fit_seed_c_star),
                      "lw 1.5 dt 2 lc rgb '#9467bd'", &p.fit_seed_P});
    levels.push_back({p.spec.fit_region_factor * p.fit_seed_c_star,
                      "fit training region V0 = " + Short(p.spec.fit_region_factor) + " c0*",
                      "lw 1 dt 3 lc rgb '#9467bd'", &p.fit_seed_P});
  }
  bool tried_passed = false, tried_rejected = false;
  if (r.validated_ran && V.exact_derivatives()) {
    std::vector<std::pair<double, bool>> tried;
    for (const LevelTrial& t : v.levels) {
      bool seen = false;
      for (const Drawn& d : levels) seen = seen || (d.c == t.c && !d.quadratic);
      for (const auto& [c, passed] : tried) seen = seen || c == t.c;
      if (!seen && t.c > 0 && std::isfinite(t.c)) tried.push_back({t.c, t.passed()});
    }
    for (const auto& [c, passed] : tried) {
      const bool first = passed ? !tried_passed : !tried_rejected;
      (passed ? tried_passed : tried_rejected) = true;
      levels.push_back(
          {c, first ? (passed ? "levels sampled, no failure" : "levels sampled, rejected") : "",
           passed ? "lw 1 lc rgb '#A0A0A0'" : "lw 1 dt 3 lc rgb '#E07070'"});
    }
  }
  const auto level_part = [](const std::string& file, int index, const Drawn& d) {
    return "'" + file + "' index " + std::to_string(index) + " using 1:2 with lines " + d.style +
           " " + (d.title.empty() ? "notitle" : "title " + GnuplotQuote(d.title));
  };
  const Eigen::MatrixXd* P = V.quadratic_form();
  // Units of the coordinates: the model's, for an autonomous model (loops: e mixes units).
  const std::vector<std::string> units =
      !p.loop && p.model ? p.model->state_units() : std::vector<std::string>();
  const auto unit = [&](int i) {
    return static_cast<size_t>(i) < units.size() ? units[i] : std::string();
  };
  for (const auto& [a, b] : p.spec.slices) {
    const std::string tag = Slug(p.names[a]) + "_" + Slug(p.names[b]);
    // Curves: V = c* and V = c_validated in the plane of a and b (other coordinates 0), and for a
    // quadratic V the projection (shadow) of {V <= c_validated} onto the plane.
    std::ostringstream cc;
    cc << "angle,cstar_a,cstar_b,validated_a,validated_b,shadow_a,shadow_b\n";
    Eigen::Matrix2d M = Eigen::Matrix2d::Zero();
    if (P) {
      const Eigen::MatrixXd S = P->inverse();
      Eigen::Matrix2d Sab;
      Sab << S(a, a), S(a, b), S(b, a), S(b, b);
      M = Sab.inverse();
    }
    // The indices by copy: clang 14 cannot capture a structured binding.
    auto direction = [&, a = a, b = b](int k) {
      const double phi = 2 * M_PI * k / 360;
      Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
      d[a] = std::cos(phi);
      d[b] = std::sin(phi);
      return d;
    };
    auto radius = [&](const Eigen::VectorXd& d, double c) {
      return c > 0 && std::isfinite(c) ? FirstLevelRadius(V, d, c, rmax) : NAN;
    };
    for (int k = 0; k <= 360; ++k) {
      const Eigen::VectorXd d = direction(k);
      const double r1 = have_c ? radius(d, r.level.c_star) : NAN;
      const double r2 = r.validated_ran ? radius(d, v.c_validated) : NAN;
      const Eigen::Vector2d u(d[a], d[b]);
      const double r3 =
          P && r.validated_ran && v.c_validated > 0 ? std::sqrt(v.c_validated / u.dot(M * u)) : NAN;
      cc << k << "," << Csv(r1 * d[a]) << "," << Csv(r1 * d[b]) << "," << Csv(r2 * d[a]) << ","
         << Csv(r2 * d[b]) << "," << Csv(r3 * u[0]) << "," << Csv(r3 * u[1]) << "\n";
    }
    WriteFileAtomic(dir / ("slice_" + tag + ".csv"), cc.str());
    // levels_<tag>.dat: one block (gnuplot index) per drawn level, in the order of `levels`.
    std::ostringstream lc;
    for (const Drawn& L : levels) {
      lc << "# V = " << Csv(L.c) << "\n";
      for (int k = 0; k <= 360; ++k) {
        const Eigen::VectorXd d = direction(k);
        const double rr = L.quadratic ? std::sqrt(L.c / d.dot(*L.quadratic * d)) : radius(d, L.c);
        lc << Csv(rr * d[a]) << "," << Csv(rr * d[b]) << "\n";
      }
      lc << "\n\n";
    }
    const std::string level_file = "levels_" + tag + ".dat";
    WriteFileAtomic(dir / level_file, lc.str());
    const int ca = a + 1, cb = b + 1;  // gnuplot columns in samples.csv
    const int cconv = n + 2;
    std::ostringstream gp;
    gp << GnuplotTerminal(800, 760) << "set output outfile\nset datafile separator ','\n"
       << "set datafile missing 'nan'\nset key outside bottom center horizontal maxcols 2\n"
       << "set title "
       << GnuplotQuote(p.V->kind() + " V, slice (" + p.names[a] + ", " + p.names[b] + ")" +
                       (n > 2 ? ", other coordinates 0; samples projected" : ""))
       << " noenhanced\n"
       << "set xlabel " << GnuplotQuote(WithUnit(p.names[a], unit(a))) << " noenhanced\nset ylabel "
       << GnuplotQuote(WithUnit(p.names[b], unit(b))) << " noenhanced\n"
       << "set size ratio -1\nset offsets graph 0.04, graph 0.04, graph 0.04, graph 0.04\n"
       << "$domain << EOD\n"
       << Csv(domain(a, false)) << "," << Csv(domain(b, false)) << "\n"
       << Csv(domain(a, true)) << "," << Csv(domain(b, false)) << "\n"
       << Csv(domain(a, true)) << "," << Csv(domain(b, true)) << "\n"
       << Csv(domain(a, false)) << "," << Csv(domain(b, true)) << "\n"
       << Csv(domain(a, false)) << "," << Csv(domain(b, false)) << "\nEOD\nplot ";
    std::vector<std::string> parts;
    if (!v.final_states.empty() || !v.failures.empty()) {
      parts.push_back("'samples.csv' skip 1 using " + std::to_string(ca) + ":($" +
                      std::to_string(cconv) + " > 0 ? $" + std::to_string(cb) +
                      " : 1/0) with points pt 7 ps 0.3 lc rgb '#2ca02c' title 'converged'");
      parts.push_back("'samples.csv' skip 1 using " + std::to_string(ca) + ":($" +
                      std::to_string(cconv) + " > 0 ? 1/0 : $" + std::to_string(cb) +
                      ") with points pt 7 ps 0.5 lc rgb '#d62728' title 'failed'");
    }
    // The domain box over the samples.
    parts.push_back(
        "$domain using 1:2 with lines lw 1.5 dt 5 lc rgb '#7F7F7F' title 'domain D of the "
        "search'");
    // The tried levels underneath, then c_validated, the certified c and c* on top.
    for (int i = static_cast<int>(levels.size()) - 1; i >= 0; --i)
      parts.push_back(level_part(level_file, i, levels[i]));
    if (validated && P && n > 2)
      parts.push_back("'slice_" + tag +
                      ".csv' skip 1 using 6:7 with lines lw 1 dt 3 lc rgb '#1f77b4' title "
                      "'projection of {V <= c validated}'");
    if (r.boundary.computed && n == 2)
      parts.push_back("'true_boundary.csv' skip 1 using " + std::to_string(ca) + ":" +
                      std::to_string(cb) +
                      " with lines lw 2 lc rgb '#ff7f0e' title 'true region boundary'");
    for (size_t i = 0; i < parts.size(); ++i) gp << (i ? ", \\\n     " : "") << parts[i];
    gp << "\n";
    ok = RunGnuplot(dir, "roa_slice_" + tag, gp.str(), plot_error) && ok;
  }
  if (n == 1) ok = WriteRoaLinePlot(dir, p, r, domain(0, false), domain(0, true), plot_error) && ok;
  return ok;
}

}  // namespace etsdre::cli
