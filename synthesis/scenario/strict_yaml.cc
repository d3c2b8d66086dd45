#include "etsdre/synthesis/scenario/strict_yaml.h"

#include <yaml-cpp/eventhandler.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "etsdre/synthesis/scenario/scenario.h"

namespace etsdre {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& x : names) s += (s.empty() ? "" : ", ") + x;
  return s;
}

namespace {

// Walks the parser's events (before any node is built) and throws for what YAML::Load would
// accept silently: duplicate keys (the first would win), aliases, non-scalar keys, deep nesting.
class StrictYamlScanner : public YAML::EventHandler {
 public:
  explicit StrictYamlScanner(std::string source) : source_(std::move(source)) {}

  void OnDocumentStart(const YAML::Mark&) override {
    if (++documents_ > 1) throw ScenarioError(source_ + ": expected one YAML document, got more");
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { Scalar(m, "~"); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override {
    Fail(Path(), "aliases (*name) are not accepted: write the value out", m);
  }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    Scalar(m, value);
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Open(m, false);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Open(m, true);
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Frame {
    bool map = false;
    std::string path;                 // dotted key of this node
    std::map<std::string, int> keys;  // key -> line (maps)
    bool expect_key = true;           // maps: the next node is a key
    std::string key;                  // maps: the key whose value comes next
    int index = 0;                    // lists: the next element's index
  };

  [[noreturn]] void Fail(const std::string& key, const std::string& what,
                         const YAML::Mark& m) const {
    const std::string line = " (line " + std::to_string(m.line + 1) + ")";
    if (key.empty()) throw ScenarioError(source_ + ": " + what + line);
    throw ScenarioError(source_ + ": key '" + key + "': " + what + line);
  }
  // The dotted key of the node about to start.
  std::string Path() const {
    if (stack_.empty()) return "";
    const Frame& f = stack_.back();
    if (!f.map) return f.path + "[" + std::to_string(f.index) + "]";
    const std::string& k = f.expect_key ? std::string() : f.key;
    return f.path.empty() ? k : k.empty() ? f.path : f.path + "." + k;
  }
  // A complete value was read in the innermost container.
  void Consumed() {
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (f.map)
      f.expect_key = true;
    else
      ++f.index;
  }
  void Scalar(const YAML::Mark& m, const std::string& value) {
    if (!stack_.empty() && stack_.back().map && stack_.back().expect_key) {
      Frame& f = stack_.back();
      const auto [it, fresh] = f.keys.emplace(value, m.line + 1);
      if (!fresh) {
        f.key = value;
        f.expect_key = false;
        Fail(Path(), "duplicate key (first given at line " + std::to_string(it->second) + ")", m);
      }
      f.key = value;
      f.expect_key = false;
      return;
    }
    Consumed();
  }
  void Open(const YAML::Mark& m, bool map) {
    if (!stack_.empty() && stack_.back().map && stack_.back().expect_key)
      Fail(stack_.back().path,
           "expected a scalar key, got a " + std::string(map ? "mapping" : "list") + " as a key",
           m);
    if (static_cast<int>(stack_.size()) >= kMaxYamlDepth)
      Fail(Path(), "nested deeper than " + std::to_string(kMaxYamlDepth) + " levels", m);
    Frame f;
    f.map = map;
    f.path = Path();
    stack_.push_back(std::move(f));
  }
  void Close() {
    stack_.pop_back();
    Consumed();
  }

  std::string source_;
  std::vector<Frame> stack_;
  int documents_ = 0;
};

}  // namespace

YAML::Node LoadStrictYaml(const std::string& text, const std::string& source) {
  if (text.size() > kMaxYamlBytes)
    throw ScenarioError(source + ": " + std::to_string(text.size()) +
                        " bytes, more than the limit of " + std::to_string(kMaxYamlBytes) +
                        " bytes for a YAML input");
  try {
    {
      std::istringstream in(text);
      YAML::Parser parser(in);
      StrictYamlScanner scanner(source);
      while (parser.HandleNextDocument(scanner)) {
      }
    }
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source + ": not valid YAML: " + e.what());
  }
}

std::string ReadTextFile(const std::string& path, std::size_t max_bytes, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ScenarioError(path + ": is a directory, expected " + what);
  std::ifstream f(path, std::ios::binary);
  if (!f)
    throw ScenarioError(path + ": cannot open file (expected " + what +
                        "): " + std::strerror(errno));
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > max_bytes)
    throw ScenarioError(path + ": " + std::to_string(size) + " bytes, more than the limit of " +
                        std::to_string(max_bytes) + " bytes for " + what);
  std::string text;
  char buf[65536];
  while (f.read(buf, sizeof buf) || f.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(f.gcount()));
    if (text.size() > max_bytes)  // a pipe or a growing file: no size known up front
      throw ScenarioError(path + ": more than the limit of " + std::to_string(max_bytes) +
                          " bytes for " + what);
  }
  if (f.bad()) throw ScenarioError(path + ": error while reading " + what);
  return text;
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
