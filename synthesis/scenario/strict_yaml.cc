#include "etsdre/synthesis/scenario/strict_yaml.h"

#include <cmath>
#include <limits>

#include "etsdre/synthesis/scenario/scenario.h"

namespace etsdre {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& x : names) s += (s.empty() ? "" : ", ") + x;
  return s;
}

StrictYamlMap::StrictYamlMap(const YAML::Node& node, std::string path, std::string source)
    : node_(node), path_(std::move(path)), source_(std::move(source)) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) Fail(path_, "expected a mapping");
}

void StrictYamlMap::Fail(const std::string& key, const std::string& what) const {
  throw ScenarioError(source_ + ": key '" + key + "': " + what);
}

std::string StrictYamlMap::Key(const std::string& k) const {
  if (k.empty()) return path_;
  return path_.empty() ? k : path_ + "." + k;
}

bool StrictYamlMap::Has(const std::string& k) {
  known_.insert(k);
  if (!node_ || !node_.IsMap()) return false;
  const YAML::Node v = node_[k];  // const access: never inserts
  return v && !v.IsNull();
}

YAML::Node StrictYamlMap::Get(const std::string& k) {
  if (!Has(k)) return YAML::Node(YAML::NodeType::Undefined);
  return node_[k];
}

double StrictYamlMap::ParseNumber(const YAML::Node& n, const std::string& key,
                                  const std::string& expectation) const {
  if (!n.IsScalar()) Fail(key, "expected " + expectation);
  const std::string s = n.as<std::string>();
  if (s == "inf" || s == ".inf" || s == "Inf") return std::numeric_limits<double>::infinity();
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(key, "expected " + expectation + ", got '" + s + "'");
  }
  if (std::isnan(v)) Fail(key, "expected " + expectation + ", got NaN");
  return v;
}

double StrictYamlMap::Number(const std::string& k, double def,
                             const std::function<bool(double)>& ok,
                             const std::string& expectation) {
  const YAML::Node n = Get(k);
  if (!n) return def;
  const double v = ParseNumber(n, Key(k), expectation);
  if (!ok(v)) Fail(Key(k), "expected " + expectation + ", got " + n.as<std::string>());
  return v;
}

int StrictYamlMap::Int(const std::string& k, int def, int lo, int hi) {
  const std::string what = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return static_cast<int>(Number(
      k, def, [&](double x) { return x == std::floor(x) && x >= lo && x <= hi; }, what));
}

bool StrictYamlMap::Bool(const std::string& k, bool def) {
  const YAML::Node n = Get(k);
  if (!n) return def;
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(Key(k), "expected true or false");
  }
}

std::string StrictYamlMap::String(const std::string& k, const std::string& def) {
  const YAML::Node n = Get(k);
  if (!n) return def;
  if (!n.IsScalar()) Fail(Key(k), "expected a string");
  return n.as<std::string>();
}

std::string StrictYamlMap::Choice(const std::string& k, const std::string& def,
                                  const std::vector<std::string>& options) {
  const YAML::Node n = Get(k);
  if (!n) return def;
  if (!n.IsScalar()) Fail(Key(k), "expected one of " + JoinNames(options));
  const std::string v = n.as<std::string>();
  for (const auto& o : options)
    if (o == v) return v;
  Fail(Key(k), "expected one of " + JoinNames(options) + ", got '" + v + "'");
}

std::vector<double> StrictYamlMap::Vector(const std::string& k, int size,
                                          const std::vector<double>& def, bool required) {
  const std::string list = "a list of " + std::to_string(size) + " numbers";
  const YAML::Node n = Get(k);
  if (!n) {
    if (required) Fail(Key(k), "is required: expected " + list);
    return def;
  }
  if (!n.IsSequence() || static_cast<int>(n.size()) != size) Fail(Key(k), "expected " + list);
  std::vector<double> v;
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string key = Key(k) + "[" + std::to_string(i) + "]";
    const double x = ParseNumber(n[i], key, "a finite number");
    if (!std::isfinite(x)) Fail(key, "expected a finite number");
    v.push_back(x);
  }
  return v;
}

Eigen::MatrixXd StrictYamlMap::Matrix(const std::string& k, int rows, int cols) {
  const YAML::Node node = Get(k);
  if (!node) return {};
  const std::string shape =
      "a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix (list of rows)";
  if (!node.IsSequence() || static_cast<int>(node.size()) != rows)
    Fail(Key(k), "expected " + shape);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i) {
    if (!node[i].IsSequence() || static_cast<int>(node[i].size()) != cols)
      Fail(Key(k), "expected " + shape);
    for (int j = 0; j < cols; ++j) {
      M(i, j) = ParseNumber(node[i][j], Key(k), shape + " of finite numbers");
      if (!std::isfinite(M(i, j))) Fail(Key(k), "expected " + shape + " of finite numbers");
    }
  }
  return M;
}

void StrictYamlMap::Finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (!known_.count(k))
      Fail(Key(k), "unknown key (expected one of: " +
                       JoinNames(std::vector<std::string>(known_.begin(), known_.end())) + ")");
  }
}

}  // namespace etsdre
