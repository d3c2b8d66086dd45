// etsdre/synthesis/scenario/strict_yaml.h — the strict reader of one YAML mapping that every input
// file section uses (scenario_spec.cc, tuning/tune_spec.cc, verify/roa/roa_spec.cc): each read
// records its key, Finish() rejects every key that was not read, and each error is a ScenarioError
// "<file>: key '<dotted.key>': <expectation>".
//
//   StrictYamlMap c(root["controller"], "controller", "scenarios/x.yaml");
//   const double sigma = c.Number("sigma", 0.5, [](double v) { return v > 0 && v <= 1; },
//                                 "a number in (0, 1]");
//   c.Finish();  // throws for "controller.sigmaa: unknown key (expected one of: sigma)"
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <functional>
#include <set>
#include <string>
#include <vector>

namespace etsdre {

/// The largest YAML text LoadStrictYaml accepts (bytes): shipped scenarios are under 4 KiB.
inline constexpr std::size_t kMaxYamlBytes = 1 << 20;
/// The deepest nesting of mappings and lists LoadStrictYaml accepts.
inline constexpr int kMaxYamlDepth = 64;

/// Parses one YAML document strictly: a duplicate key in any mapping, an alias (`*name`, which
/// could expand exponentially), a non-scalar mapping key, a second document, nesting deeper
/// than kMaxYamlDepth or text longer than kMaxYamlBytes throw ScenarioError
/// "<source>: key '<dotted.key>': <what> (line L)" (or "<source>: <what>" for the whole text).
/// Empty text reads as a null node.
YAML::Node LoadStrictYaml(const std::string& text, const std::string& source);

/// Reads a whole file for LoadStrictYaml: a missing or unreadable file, a directory or a file
/// larger than max_bytes throws ScenarioError "<path>: ..." naming the size and the limit.
std::string ReadTextFile(const std::string& path, std::size_t max_bytes, const std::string& what);

/// "a, b, c".
std::string JoinNames(const std::vector<std::string>& names);

class StrictYamlMap {
 public:
  /// An absent or null node reads as an empty mapping; any other non-mapping is an error at path.
  StrictYamlMap(const YAML::Node& node, std::string path, std::string source);

  /// Throws ScenarioError "<source>: key '<key>': <what>" with key as given (a full dotted key).
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  /// The same with key relative to this mapping ("" = the mapping itself).
  [[noreturn]] void FailAt(const std::string& k, const std::string& what) const {
    Fail(Key(k), what);
  }
  /// The full dotted key of k ("" = the mapping's own path).
  std::string Key(const std::string& k) const;
  /// The file name errors start with.
  const std::string& source() const { return source_; }

  /// Records k; true when it is present and not null.
  bool Has(const std::string& k);
  /// Records k; the value, or an undefined node when absent or null.
  YAML::Node Get(const std::string& k);

  /// A number (".inf", "inf" and "Inf" read as +infinity, NaN is rejected) for which ok holds,
  /// else def when absent.
  double Number(const std::string& k, double def, const std::function<bool(double)>& ok,
                const std::string& expectation);
  /// An integer in [lo, hi], else def when absent.
  int Int(const std::string& k, int def, int lo, int hi);
  /// A scalar node as a number (see Number), errors under the full key.
  double ParseNumber(const YAML::Node& n, const std::string& key,
                     const std::string& expectation) const;
  bool Bool(const std::string& k, bool def);
  std::string String(const std::string& k, const std::string& def);
  std::string Choice(const std::string& k, const std::string& def,
                     const std::vector<std::string>& options);
  /// A list of `size` finite numbers; def when absent unless required.
  std::vector<double> Vector(const std::string& k, int size, const std::vector<double>& def = {},
                             bool required = false);
  /// A rows x cols matrix of finite numbers given as a list of rows; empty when absent.
  Eigen::MatrixXd Matrix(const std::string& k, int rows, int cols);

  /// Throws for the first key of the mapping that no read asked for.
  void Finish() const;

 private:
  const YAML::Node node_;
  std::string path_, source_;
  std::set<std::string> known_;
};

}  // namespace etsdre
