// `etsdre care FILE.json`: solves one game Riccati equation (synthesis/riccati/game_riccati.h) and
// prints the result as one JSON object or an aligned table (docs/interfaces.md, "etsdre care";
// the input schema: docs/riccati.md, "Input of etsdre care").
//   input:  {"A": [[...]], "B1": [[...]], "B2": [[...]], "Q": [[...]] or q, "R": [[...]] or r,
//            "gamma": g, "P0": [[...]], "tolerances": {...}, "gamma_star": {...}}
//   output: status, message, P, K, residual_rel, closed_loop_eigs, min_eig_P, method, seconds,
//           iterations, fell_back; with --gamma-star: gamma_star, gamma_lower, found, ...
// Exit 0 when ok, 2 on bad input (the message names the file and the key), 3 when there is no
// admissible solution (the JSON is printed first, the reason goes to stderr).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "care_input.h"
#include "cli_common.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/gamma_star.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre::cli {
namespace {

using nlohmann::json;

json MatrixToJson(const Eigen::MatrixXd& M) {
  if (M.size() == 0) return nullptr;
  json rows = json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index k = 0; k < M.cols(); ++k) row.push_back(M(i, k));
    rows.push_back(row);
  }
  return rows;
}

json Number(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

}  // namespace

namespace {

CareInput ReadCareInput(const std::string& file) {
  std::string text;
  try {
    text = ReadTextFile(file, kMaxCareFileBytes, "a JSON file");
  } catch (const ScenarioError& e) {
    throw InputError(e.what());
  }
  return ParseCareInput(text, file);
}

struct CareOptions {
  std::string file, method = "schur", format = "json";
  bool gamma_star = false, progress = false;
};

std::string Fixed(double x, const char* fmt = "%.6g") {
  if (!std::isfinite(x)) return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}

/// A matrix as aligned rows ("  name (r x c):" then one row a line).
void PrintMatrix(std::ostream& os, const std::string& name, const Eigen::MatrixXd& M) {
  os << name << " (" << M.rows() << " x " << M.cols() << "):\n";
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    os << " ";
    for (Eigen::Index k = 0; k < M.cols(); ++k) os << " " << std::setw(13) << Fixed(M(i, k));
    os << "\n";
  }
}

void WriteOut(const std::string& text) {
  std::cout << text << std::flush;
  if (!std::cout)
    throw InputError(std::string("cannot write the result to stdout: ") + std::strerror(errno));
}

int RunCare(const CareOptions& co) {
  const CareInput in = ReadCareInput(co.file);
  const GameRiccatiProblem& p = in.problem;
  const GameRiccatiOptions& options = in.options;
  Eigen::MatrixXd P;
  GameRiccatiSummary s;
  if (co.method == "newton") {
    const Eigen::MatrixXd P0 = in.P0.size() ? in.P0 : Eigen::MatrixXd::Zero(p.A.rows(), p.A.cols());
    s = SolveGameRiccatiNewton(p, P0, options, &P);
  } else {
    s = SolveGameRiccati(p, options, &P);
  }
  if (s.status == RiccatiStatus::kInvalidInput) throw InputError(co.file + ": " + s.message);

  Eigen::MatrixXd K;
  Eigen::VectorXcd eig;
  if (P.size() > 0) {
    K = p.R.llt().solve(p.B1.transpose() * P);
    eig = Eigen::EigenSolver<Eigen::MatrixXd>(p.A - GameRiccatiG(p) * P, false).eigenvalues();
  }
  std::ostringstream text;
  if (co.format == "table") {
    text << "status                " << ToString(s.status) << "\n"
         << "message               " << s.message << "\n"
         << "method                " << ToString(s.method) << (s.fell_back ? " (fell back)" : "")
         << "\n"
         << "gamma                 " << Fixed(p.gamma) << "\n"
         << "residual_rel          " << Fixed(s.residual_rel, "%.3e") << "\n"
         << "min_eig_P             " << Fixed(s.min_eig_P, "%.6e") << "\n"
         << "max_real_closed_loop  " << Fixed(s.max_real_closed_loop, "%.6e") << "\n"
         << (std::isfinite(s.axis_margin)
                 ? "axis_margin           " + Fixed(s.axis_margin, "%.3e") + "\n"
                 : std::string())
         << "iterations            " << s.iterations << "\n"
         << "seconds               " << Fixed(s.seconds, "%.3e") << "\n";
    if (P.size() > 0) {
      PrintMatrix(text, "P", P);
      PrintMatrix(text, "K = R^-1 B1^T P", K);
      text << "closed-loop eigenvalues of A - G P (" << eig.size() << "):\n";
      for (Eigen::Index i = 0; i < eig.size(); ++i)
        text << "  " << std::setw(13) << Fixed(eig(i).real()) << " "
             << (eig(i).imag() < 0 ? '-' : '+') << " " << std::setw(12) << std::left
             << Fixed(std::abs(eig(i).imag())) << std::right << "i\n";
    }
  } else {
    json out;
    out["status"] = ToString(s.status);
    out["message"] = s.message;
    out["P"] = MatrixToJson(P);
    out["K"] = nullptr;
    out["closed_loop_eigs"] = json::array();
    if (P.size() > 0) {
      out["K"] = MatrixToJson(K);
      for (Eigen::Index i = 0; i < eig.size(); ++i)
        out["closed_loop_eigs"].push_back({eig(i).real(), eig(i).imag()});
    }
    out["residual_rel"] = Number(s.residual_rel);
    out["min_eig_P"] = Number(s.min_eig_P);
    out["max_real_closed_loop"] = Number(s.max_real_closed_loop);
    if (std::isfinite(s.axis_margin)) out["axis_margin"] = s.axis_margin;
    out["method"] = ToString(s.method);
    out["fell_back"] = s.fell_back;
    out["iterations"] = s.iterations;
    out["seconds"] = s.seconds;
    text << out.dump() << "\n";
  }
  WriteOut(text.str());
  if (!s.ok())
    throw VerdictError(co.file + ": no admissible solution: " + ToString(s.status) + ": " +
                       s.message);
  return kExitOk;
}

/// `--gamma-star`: the bisection of gamma_star.h on the file's problem (its gamma ignored).
int RunGammaStar(const CareOptions& co) {
  const CareInput in = ReadCareInput(co.file);
  const GammaStarOptions& go = in.gamma_star;
  ProgressReporter progress("care --gamma-star", co.progress);
  const auto t0 = std::chrono::steady_clock::now();
  bool bisecting = false;  // the bracket is known: solves + remaining is the total
  const GammaStarResult r = FindGammaStar(
      in.problem, go, in.options, 0, [&](int solves, double lo, double hi, int remaining) {
        char best[96];
        std::snprintf(best, sizeof best, "gamma* in (%.6g, %.6g]", lo, hi);
        bisecting = bisecting || remaining > 0;
        progress.Update(bisecting ? "bisection solves" : "range solves", solves,
                        bisecting ? solves + remaining : 0, best);
      });
  progress.Finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ostringstream text;
  if (co.format == "table") {
    text << "found                 " << (r.found ? "true" : "false") << "\n"
         << "gamma_star            " << Fixed(r.gamma_star, "%.9g") << "\n"
         << "bracket               (" << Fixed(r.gamma_lower, "%.9g") << ", "
         << Fixed(r.gamma_star, "%.9g") << "]\n"
         << "relative_tolerance    " << Fixed(go.relative_tolerance, "%.3g") << "\n"
         << "search_range          [" << Fixed(go.gamma_min) << ", " << Fixed(go.gamma_max) << "]\n"
         << "solves                " << r.solves << "\n"
         << "seconds               " << Fixed(seconds, "%.3e") << "\n"
         << "message               " << r.message << "\n";
  } else {
    json out;
    out["found"] = r.found;
    out["gamma_star"] = Number(r.gamma_star);
    out["gamma_lower"] = Number(r.gamma_lower);
    out["relative_tolerance"] = go.relative_tolerance;
    out["gamma_min"] = go.gamma_min;
    out["gamma_max"] = go.gamma_max;
    out["solves"] = r.solves;
    out["seconds"] = seconds;
    out["message"] = r.message;
    text << out.dump() << "\n";
  }
  WriteOut(text.str());
  if (!r.found) throw VerdictError(co.file + ": no gamma*: " + r.message);
  return kExitOk;
}

}  // namespace

Action RegisterCare(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "care",
      "Solve one game Riccati equation A'P + PA - P(B1 R^-1 B1' - gamma^-2 B2 B2')P + Q = 0 "
      "(or search gamma*) and print the result as JSON or a table");
  auto o = std::make_shared<CareOptions>();
  sub->add_option("FILE", o->file,
                  "JSON input: A, B1, B2 (optional), Q, R (matrices; Q and R also a number s for "
                  "s I), gamma, P0, tolerances, gamma_star (optional; docs/riccati.md)")
      ->required();
  sub->add_option("--method", o->method,
                  "schur (robust, default) or newton (Newton-Kleinman from key P0, default 0, with "
                  "Schur fallback)")
      ->check(CLI::IsMember({"schur", "newton"}));
  sub->add_flag("--gamma-star", o->gamma_star,
                "Search gamma*, the smallest gamma with an admissible solution (bisection in "
                "log gamma, key gamma_star sets its tolerance and range), instead of solving at "
                "gamma");
  sub->add_option("--format", o->format, "json (one object, default) or table (aligned text)")
      ->check(CLI::IsMember({"json", "table"}));
  AddProgressFlag(sub, &o->progress);
  return [o]() { return o->gamma_star ? RunGammaStar(*o) : RunCare(*o); };
}

static const SubcommandRegistration kRegistration{10, &RegisterCare};

}  // namespace etsdre::cli
