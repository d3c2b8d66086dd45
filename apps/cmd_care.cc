// `etsdre care FILE.json`: solves one game Riccati equation (synthesis/riccati/game_riccati.h) and
// prints the result as one JSON object (docs/interfaces.md, "etsdre care").
//   input:  {"A": [[...]], "B1": [[...]], "B2": [[...]], "Q": [[...]], "R": [[...]], "gamma": g}
//           (B2, gamma optional; "P0" optional with --method newton)
//   output: status, message, P, K, residual_rel, closed_loop_eigs, min_eig_P, method, seconds,
//           iterations, fell_back.
// Exit 0 when ok, 2 on bad input (the message names the file and the key), 3 when there is no
// admissible solution (the JSON is printed first, the reason goes to stderr).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "care_input.h"
#include "cli_common.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre::cli {
namespace {

using nlohmann::json;

const char* TypeName(const json& j) { return j.type_name(); }

/// A matrix given as a list of rows of numbers.
Eigen::MatrixXd ReadMatrix(const json& doc, const std::string& key, const std::string& file) {
  const std::string where = file + ": key '" + key + "': ";
  const json& j = doc.at(key);
  if (!j.is_array())
    throw InputError(where + "expected a matrix as a list of rows, got a " + TypeName(j));
  const size_t rows = j.size();
  size_t cols = 0;
  for (size_t i = 0; i < rows; ++i) {
    if (!j[i].is_array())
      throw InputError(where + "expected a matrix as a list of rows, row " + std::to_string(i) +
                       " is a " + TypeName(j[i]));
    if (i == 0) cols = j[i].size();
    if (j[i].size() != cols)
      throw InputError(where + "expected rows of equal length, row 0 has " + std::to_string(cols) +
                       " entries and row " + std::to_string(i) + " has " +
                       std::to_string(j[i].size()));
  }
  Eigen::MatrixXd M(rows, cols);
  for (size_t i = 0; i < rows; ++i)
    for (size_t k = 0; k < cols; ++k) {
      const json& e = j[i][k];
      if (!e.is_number())
        throw InputError(where + "expected a matrix of numbers, entry [" + std::to_string(i) +
                         "][" + std::to_string(k) + "] is a " + TypeName(e) +
                         (e.is_string() ? " (\"" + e.get<std::string>() + "\")" : std::string()));
      M(i, k) = e.get<double>();
      if (!std::isfinite(M(i, k)))
        throw InputError(where + "expected finite numbers, entry [" + std::to_string(i) + "][" +
                         std::to_string(k) + "] overflows");
    }
  return M;
}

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

CareInput ParseCareInput(const std::string& text, const std::string& file) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, out_of_range (number overflow), ...
    throw InputError(file + ": malformed JSON: " + e.what());
  }
  if (!doc.is_object()) throw InputError(file + ": expected a JSON object with keys A, B1, Q, R");
  static const std::set<std::string> known = {"A", "B1", "B2", "Q", "R", "gamma", "P0"};
  for (const auto& item : doc.items())
    if (!known.count(item.key()))
      throw InputError(file + ": unknown key '" + item.key() +
                       "' (expected A, B1, B2, Q, R, gamma, P0)");
  for (const char* key : {"A", "B1", "Q", "R"})
    if (!doc.contains(key)) throw InputError(file + ": key '" + key + "': missing (required)");
  CareInput c;
  GameRiccatiProblem& p = c.problem;
  p.A = ReadMatrix(doc, "A", file);
  p.B1 = ReadMatrix(doc, "B1", file);
  p.Q = ReadMatrix(doc, "Q", file);
  p.R = ReadMatrix(doc, "R", file);
  p.B2.resize(p.A.rows(), 0);
  if (doc.contains("B2") && !(doc["B2"].is_array() && doc["B2"].empty()))
    p.B2 = ReadMatrix(doc, "B2", file);
  if (doc.contains("P0")) c.P0 = ReadMatrix(doc, "P0", file);
  if (doc.contains("gamma") && !doc["gamma"].is_null()) {
    const json& g = doc["gamma"];
    if (!g.is_number() || !(g.get<double>() > 0))
      throw InputError(file + ": key 'gamma': expected a number > 0 (or absent for +inf), got " +
                       g.dump());
    p.gamma = g.get<double>();
  }
  if (p.A.rows() > kMaxCareStates)
    throw InputError(file + ": key 'A': expected at most " + std::to_string(kMaxCareStates) +
                     " states, got " + std::to_string(p.A.rows()) + " (the Hamiltonian's Schur " +
                     "form costs about 200 n^3 flops and 128 n^2 bytes)");
  std::string error;
  if (!ValidateGameRiccatiProblem(p, {}, &error)) throw InputError(file + ": " + error);
  return c;
}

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

int RunCare(const std::string& file, const std::string& method) {
  const CareInput in = ReadCareInput(file);
  const GameRiccatiProblem& p = in.problem;
  const GameRiccatiOptions options;
  Eigen::MatrixXd P;
  GameRiccatiSummary s;
  if (method == "newton") {
    const Eigen::MatrixXd P0 = in.P0.size() ? in.P0 : Eigen::MatrixXd::Zero(p.A.rows(), p.A.cols());
    s = SolveGameRiccatiNewton(p, P0, options, &P);
  } else {
    s = SolveGameRiccati(p, options, &P);
  }
  if (s.status == RiccatiStatus::kInvalidInput) throw InputError(file + ": " + s.message);

  json out;
  out["status"] = ToString(s.status);
  out["message"] = s.message;
  out["P"] = MatrixToJson(P);
  out["K"] = nullptr;
  out["closed_loop_eigs"] = json::array();
  if (P.size() > 0) {
    out["K"] = MatrixToJson(p.R.llt().solve(p.B1.transpose() * P));
    const Eigen::MatrixXd Acl = p.A - GameRiccatiG(p) * P;
    const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(Acl, false).eigenvalues();
    for (Eigen::Index i = 0; i < eig.size(); ++i)
      out["closed_loop_eigs"].push_back({eig(i).real(), eig(i).imag()});
  }
  out["residual_rel"] = Number(s.residual_rel);
  out["min_eig_P"] = Number(s.min_eig_P);
  out["max_real_closed_loop"] = Number(s.max_real_closed_loop);
  out["method"] = ToString(s.method);
  out["fell_back"] = s.fell_back;
  out["iterations"] = s.iterations;
  out["seconds"] = s.seconds;
  std::cout << out.dump() << std::endl;
  if (!std::cout)
    throw InputError(std::string("cannot write the result to stdout: ") + std::strerror(errno));
  if (!s.ok())
    throw VerdictError(file + ": no admissible solution: " + ToString(s.status) + ": " + s.message);
  return kExitOk;
}

}  // namespace

Action RegisterCare(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "care",
      "Solve one game Riccati equation A'P + PA - P(B1 R^-1 B1' - gamma^-2 B2 B2')P + Q = 0 "
      "and print the result as JSON");
  auto file = std::make_shared<std::string>();
  auto method = std::make_shared<std::string>("schur");
  sub->add_option("FILE", *file,
                  "JSON input with keys A, B1, B2 (optional), Q, R, gamma (optional)")
      ->required();
  sub->add_option("--method", *method,
                  "schur (robust, default) or newton (Newton-Kleinman from key P0, default 0, with "
                  "Schur fallback)")
      ->check(CLI::IsMember({"schur", "newton"}));
  return [file, method]() { return RunCare(*file, *method); };
}

static const SubcommandRegistration kRegistration{10, &RegisterCare};

}  // namespace etsdre::cli
