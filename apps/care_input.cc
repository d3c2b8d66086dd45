// The reader of `etsdre care FILE.json` (care_input.h): matrices, scalar weights, tolerances and
// the gamma* search keys, each checked with the file, the key and the expectation in the error.
#include "care_input.h"

#include <cmath>
#include <set>
#include <sstream>
#include <vector>

#include "cli_common.h"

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

/// A matrix, or a number s for s I (size x size).
Eigen::MatrixXd ReadWeight(const json& doc, const std::string& key, Eigen::Index size,
                           const std::string& file) {
  const json& j = doc.at(key);
  if (!j.is_number()) return ReadMatrix(doc, key, file);
  const double v = j.get<double>();
  if (!std::isfinite(v))
    throw InputError(file + ": key '" + key + "': expected a finite number or a matrix");
  return v * Eigen::MatrixXd::Identity(size, size);
}

/// The keys of an optional object `section` (e.g. "tolerances"): each a number within a range.
struct NumberKey {
  const char* key;
  double lo, hi;  ///< lo <= x <= hi, open ends when the flags say so
  bool lo_open, hi_open, integer;
  double* target_double;
  int* target_int;
};

std::string RangeText(const NumberKey& k) {
  std::ostringstream os;
  os << (k.integer ? "an integer" : "a number");
  if (std::isfinite(k.hi) && k.lo > -INFINITY)
    os << " in " << (k.lo_open ? "(" : "[") << k.lo << ", " << k.hi << (k.hi_open ? ")" : "]");
  else if (k.lo > -INFINITY)
    os << (k.lo_open ? " > " : " >= ") << k.lo;
  return os.str();
}

void ReadNumberKeys(const json& doc, const std::string& section, const std::vector<NumberKey>& keys,
                    const std::string& file) {
  if (!doc.contains(section)) return;
  const json& obj = doc[section];
  if (!obj.is_object())
    throw InputError(file + ": key '" + section + "': expected an object, got a " + TypeName(obj));
  for (const auto& item : obj.items()) {
    const std::string where = file + ": key '" + section + "." + item.key() + "': ";
    const NumberKey* k = nullptr;
    for (const NumberKey& c : keys)
      if (item.key() == c.key) k = &c;
    if (!k) {
      std::string names;
      for (const NumberKey& c : keys) names += std::string(names.empty() ? "" : ", ") + c.key;
      throw InputError(file + ": unknown key '" + section + "." + item.key() + "' (expected " +
                       names + ")");
    }
    const json& v = item.value();
    const double x = v.is_number() ? v.get<double>() : NAN;
    const bool in_range = std::isfinite(x) && (k->lo_open ? x > k->lo : x >= k->lo) &&
                          (k->hi_open ? x < k->hi : x <= k->hi) &&
                          (!k->integer || x == std::floor(x));
    if (!in_range) throw InputError(where + "expected " + RangeText(*k) + ", got " + v.dump());
    if (k->integer)
      *k->target_int = static_cast<int>(x);
    else
      *k->target_double = x;
  }
}

}  // namespace

void ReadCareTolerances(const json& doc, GameRiccatiOptions* options, const std::string& file) {
  GameRiccatiOptions& o = *options;
  const double inf = INFINITY;
  ReadNumberKeys(
      doc, "tolerances",
      {{"max_residual_rel", 0, inf, true, false, false, &o.max_residual_rel, nullptr},
       {"symmetry_tolerance", 0, inf, false, false, false, &o.symmetry_tolerance, nullptr},
       {"hurwitz_tolerance", 0, inf, false, false, false, &o.hurwitz_tolerance, nullptr},
       {"psd_tolerance", 0, inf, false, false, false, &o.psd_tolerance, nullptr},
       {"imaginary_axis_tolerance", 0, inf, false, false, false, &o.imaginary_axis_tolerance,
        nullptr},
       {"near_axis_margin", 1, inf, false, false, false, &o.near_axis_margin, nullptr},
       {"min_rcond_u11", 0, 1, false, true, false, &o.min_rcond_u11, nullptr},
       {"stabilizability_tolerance", 0, inf, true, false, false, &o.stabilizability_tolerance,
        nullptr},
       {"newton_step_tolerance", 0, inf, true, false, false, &o.newton_step_tolerance, nullptr},
       {"max_newton_iterations", 1, 10000, false, false, true, nullptr, &o.max_newton_iterations},
       {"schur_refinement_steps", 0, 100, false, false, true, nullptr, &o.schur_refinement_steps},
       {"max_balancing_sweeps", 0, 1000, false, false, true, nullptr, &o.max_balancing_sweeps}},
      file);
}

namespace {

void ReadOptions(const json& doc, CareInput* c, const std::string& file) {
  ReadCareTolerances(doc, &c->options, file);
  const double inf = INFINITY;
  GammaStarOptions& g = c->gamma_star;
  ReadNumberKeys(doc, "gamma_star",
                 {{"relative_tolerance", 0, 1, true, false, false, &g.relative_tolerance, nullptr},
                  {"gamma_min", 0, inf, true, true, false, &g.gamma_min, nullptr},
                  {"gamma_max", 0, inf, true, true, false, &g.gamma_max, nullptr},
                  {"max_iterations", 2, 10000, false, false, true, nullptr, &g.max_iterations}},
                 file);
  if (!(g.gamma_max > g.gamma_min))
    throw InputError(file + ": key 'gamma_star.gamma_max': expected a number > gamma_min = " +
                     std::to_string(g.gamma_min) + ", got " + std::to_string(g.gamma_max));
}

}  // namespace

CareInput ParseCareInput(const std::string& text, const std::string& file) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, out_of_range (number overflow), ...
    throw InputError(file + ": malformed JSON: " + e.what());
  }
  if (!doc.is_object()) throw InputError(file + ": expected a JSON object with keys A, B1, Q, R");
  static const std::set<std::string> known = {"A",     "B1", "B2",         "Q",         "R",
                                              "gamma", "P0", "tolerances", "gamma_star"};
  for (const auto& item : doc.items())
    if (!known.count(item.key()))
      throw InputError(file + ": unknown key '" + item.key() +
                       "' (expected A, B1, B2, Q, R, gamma, P0, tolerances, gamma_star)");
  for (const char* key : {"A", "B1", "Q", "R"})
    if (!doc.contains(key)) throw InputError(file + ": key '" + key + "': missing (required)");
  CareInput c;
  GameRiccatiProblem& p = c.problem;
  p.A = ReadMatrix(doc, "A", file);
  p.B1 = ReadMatrix(doc, "B1", file);
  p.Q = ReadWeight(doc, "Q", p.A.rows(), file);
  p.R = ReadWeight(doc, "R", p.B1.cols(), file);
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
  ReadOptions(doc, &c, file);
  std::string error;
  if (!ValidateGameRiccatiProblem(p, c.options, &error)) throw InputError(file + ": " + error);
  return c;
}

}  // namespace etsdre::cli
