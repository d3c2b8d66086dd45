#include "etsdre/synthesis/tuning/tune_spec.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/spec_fields.h"
#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The strict mapping reader with the tune section's two additions: every number must be finite,
// and a searched parameter is a fixed number or a range {min, max, scale}.
class Reader : public StrictYamlMap {
 public:
  using StrictYamlMap::StrictYamlMap;
  // A finite number at the full key `key` for which ok holds.
  double Number(const YAML::Node& n, const std::string& key, const std::string& expect,
                const std::function<bool(double)>& ok) const {
    const double v = ParseNumber(n, key, expect);
    if (!std::isfinite(v) || !ok(v))
      Fail(key, "expected " + expect + ", got " + n.as<std::string>());
    return v;
  }
  double Num(const std::string& k, double def, const std::string& expect,
             const std::function<bool(double)>& ok) {
    const YAML::Node n = Get(k);
    return n ? Number(n, Key(k), expect, ok) : def;
  }
  // A fixed number, or {min, max, scale}. `ok` checks each bound/value.
  TuneRange Range(const std::string& k, bool default_log, const std::string& expect,
                  const std::function<bool(double)>& ok) {
    TuneRange r;
    r.value = kNaN;
    r.log = default_log;
    const YAML::Node n = Get(k);
    if (!n) return r;
    const std::string key = Key(k);
    if (n.IsScalar()) {
      r.value = Number(n, key, expect, ok);
      return r;
    }
    Reader m(n, key, source());
    const YAML::Node lo = m.Get("min"), hi = m.Get("max");
    if (!lo || !hi) Fail(key, "expected a number (fixed) or a mapping {min, max[, scale]}");
    r.free = true;
    r.lower = Number(lo, key + ".min", expect, ok);
    r.upper = Number(hi, key + ".max", expect, ok);
    if (!(r.upper > r.lower)) Fail(key + ".max", "expected max > min");
    r.log = m.Choice("scale", default_log ? "log" : "linear", {"log", "linear"}) == "log";
    if (r.log && !(r.lower > 0)) Fail(key + ".min", "expected min > 0 on a log scale");
    m.Finish();
    return r;
  }
  // A word or a list of distinct words from `words` (categorical knob). Absent: empty.
  std::vector<std::string> Words(const std::string& k, const std::vector<std::string>& words) {
    const YAML::Node n = Get(k);
    if (!n) return {};
    const std::string key = Key(k);
    std::string expect;
    for (const std::string& w : words) expect += (expect.empty() ? "" : " | ") + w;
    auto word = [&](const YAML::Node& v, const std::string& at) {
      const std::string w = v.IsScalar() ? v.as<std::string>() : std::string();
      if (std::find(words.begin(), words.end(), w) == words.end())
        Fail(at, "expected " + expect + " or a list of them" +
                     (v.IsScalar() ? ", got '" + w + "'" : std::string()));
      return w;
    };
    std::vector<std::string> out;
    if (n.IsScalar()) return {word(n, key)};
    if (!n.IsSequence() || n.size() == 0)
      Fail(key, "expected " + expect + " or a non-empty list of them");
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string at = key + "[" + std::to_string(i) + "]";
      const std::string w = word(n[i], at);
      if (std::find(out.begin(), out.end(), w) != out.end()) Fail(at, "'" + w + "' listed twice");
      out.push_back(w);
    }
    return out;
  }
};

// A finite number for which ok holds (every tune number is finite).
Field<TuneSpec> Finite(std::string name, Member<TuneSpec, double> get,
                       std::function<bool(double)> ok, std::string expectation, std::string doc) {
  return NumberField<TuneSpec>(
      std::move(name), std::move(get), [ok](double v) { return std::isfinite(v) && ok(v); },
      std::move(expectation), std::move(doc));
}

// A seed: an integer >= 0 below 9e15, read as a number.
Field<TuneSpec> Seed(std::string name, Member<TuneSpec, std::uint64_t> get, std::string doc) {
  return ValueField<TuneSpec, std::uint64_t>(
      std::move(name), std::move(get),
      [](StrictYamlMap& m, const std::string& k, const std::uint64_t& def) {
        return static_cast<std::uint64_t>(m.Number(
            k, static_cast<double>(def),
            [](double v) { return v >= 0 && v == std::floor(v) && v < 9e15; }, "an integer >= 0"));
      },
      std::move(doc));
}

const auto kRate = [](double v) { return v > 0 && v <= 1; };

// tune.robust.common_factor: a list of groups, each a list of distinct parameter names or one
// comma-separated string ("W,B0", as montecarlo's --common-factor). Whether the names are the
// model's is checked by RobustPlants, which knows the model.
std::vector<std::vector<std::string>> CommonFactorGroups(
    StrictYamlMap& m, const std::string& k, const std::vector<std::vector<std::string>>& def) {
  const YAML::Node n = m.Get(k);
  if (!n) return def;
  const std::string key = m.Key(k);
  const std::string expect = "expected a list of groups, each a list of parameter names or \"A,B\"";
  if (!n.IsSequence()) m.Fail(key, expect);
  std::vector<std::vector<std::string>> out;
  std::vector<std::string> seen;
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string at = key + "[" + std::to_string(i) + "]";
    std::vector<std::string> names;
    if (n[i].IsScalar()) {
      const std::string text = n[i].as<std::string>();
      std::stringstream ss(text);
      for (std::string p; std::getline(ss, p, ',');) names.push_back(p);
      if (!text.empty() && text.back() == ',') names.emplace_back();
    } else if (n[i].IsSequence()) {
      for (size_t j = 0; j < n[i].size(); ++j)
        names.push_back(n[i][j].IsScalar() ? n[i][j].as<std::string>() : std::string());
    } else {
      m.Fail(at, expect);
    }
    if (names.empty()) m.Fail(at, "expected at least one parameter name");
    for (const std::string& p : names) {
      if (p.empty() || p.find_first_of(" \t") != std::string::npos)
        m.Fail(at, "expected parameter names, got '" + p + "'");
      if (std::find(seen.begin(), seen.end(), p) != seen.end())
        m.Fail(at, "parameter '" + p + "' is already in a group (expected each in at most one)");
      seen.push_back(p);
    }
    out.push_back(names);
  }
  return out;
}

struct TuneSection {
  std::string name;
  const FieldTable<TuneSpec>* fields;
};

// The sections of plain keys (tune.parameters and tune.reference_sigmas are read apart).
const std::vector<TuneSection>& TuneSections() {
  using S = TuneSpec;
  static const FieldTable<S> constraints = {
      IntField<S>("max_infeasible", &S::max_infeasible, 0, 1000000,
                  "infeasible SDRE samples allowed per run"),
      BoolField<S>("tracked_at_end", &S::tracked_at_end, "tracked over the last window"),
      Finite("input_bound_fraction", &S::input_bound_fraction, kRate, "a fraction in (0, 1]",
             "max |input| / bound"),
  };
  static const FieldTable<S> front = {
      IntField<S>("points", &S::points, 1, 1000, "epsilon-constraint subproblems"),
      Finite("min_rate", &S::min_rate, kRate, "a rate in (0, 1]", "smallest rate budget"),
      Finite("max_rate", &S::max_rate, kRate, "a rate in (0, 1]", "largest rate budget"),
  };
  static const FieldTable<S> search = {
      ChoiceField<S>("method", &S::method, {"nlopt", "ipopt"}, "nlopt | ipopt"),
      IntField<S>("explore", &S::explore, 1, 10000000, "Latin-hypercube designs first"),
      ChoiceField<S>("local", &S::local, {"cobyla", "sbplx", "bobyqa", "neldermead"},
                     "NLopt local method"),
      IntField<S>("local_evaluations", &S::local_evaluations, 0, 10000000,
                  "per subproblem and round"),
      IntField<S>("rounds", &S::rounds, 0, 100, "sweeps over the budgets"),
      Seed("seed", &S::seed, "search seed"),
      IntField<S>("threads", &S::threads, 0, 1024, "0: all cores"),
  };
  static const FieldTable<S> robust = {
      IntField<S>("plants", &S::robust_plants, 0, 10000, "extra plants drawn"),
      Finite(
          "spread", &S::robust_spread, [](double v) { return v >= 0 && v < 1; },
          "a relative spread in [0, 1)", "relative parameter spread"),
      Seed("seed", &S::robust_seed, "draw seed"),
      ChoiceField<S>("aggregate", &S::robust_aggregate, {"max", "mean"}, "max | mean"),
      ValueField<S, std::vector<std::vector<std::string>>>(
          "common_factor", &S::robust_common_factor, CommonFactorGroups,
          "groups of parameters drawn with one factor"),
  };
  static const std::vector<TuneSection> sections = {
      {"constraints", &constraints}, {"front", &front}, {"search", &search}, {"robust", &robust}};
  return sections;
}

}  // namespace

std::vector<std::string> TuneKeys() {
  std::vector<std::string> keys = {"tune.objective", "tune.reference_sigmas"};
  for (const char* p : {"sigma", "gamma_ratio", "alpha", "Q", "R", "sampling_time", "factorization",
                        "disturbance_observer_gain", "trigger_floor", "trigger_rate",
                        "packet_length", "hold", "trigger_rule"})
    keys.push_back(std::string("tune.parameters.") + p);
  for (const TuneSection& sec : TuneSections())
    for (const std::string& k : FieldNames(*sec.fields, "tune." + sec.name + "."))
      keys.push_back(k);
  return keys;
}

YAML::Node TuneSectionsToYaml(const TuneSpec& spec) {
  YAML::Node out;
  for (const TuneSection& sec : TuneSections()) out[sec.name] = FieldsToYaml(*sec.fields, spec);
  return out;
}

int TuneSpec::Dimension(int num_factorizations) const {
  int d = 0;
  for (const TuneRange* r : {&sigma, &gamma_ratio, &alpha, &Q, &R, &sampling_time, &observer_gain,
                             &trigger_floor, &trigger_rate, &packet_length})
    d += r->free;
  d += holds.size() > 1;
  d += trigger_rules.size() > 1;
  if (free_factorization) d += std::max(0, num_factorizations - 1);
  return d;
}

TuneSpec ParseTuneSpec(const YAML::Node& tune, const std::string& source) {
  TuneSpec s;
  Reader top(tune, "tune", source);
  s.objective = top.Choice("objective", s.objective, {"cost", "mse"});
  auto positive = [](double v) { return v > 0; };
  {
    Reader p(top.Get("parameters"), "tune.parameters", source);
    s.sigma =
        p.Range("sigma", false, "a number in (0, 1]", [](double v) { return v > 0 && v <= 1; });
    s.gamma_ratio = p.Range("gamma_ratio", true, "a ratio gamma / gamma*(X0) > 1",
                            [](double v) { return v > 1; });
    s.alpha = p.Range("alpha", true, "a number >= 0", [](double v) { return v >= 0; });
    s.Q = p.Range("Q", true, "a positive weight", positive);
    s.R = p.Range("R", true, "a positive weight", positive);
    s.sampling_time = p.Range("sampling_time", false, "a positive time [s]", positive);
    s.free_factorization = p.Choice("factorization", "fixed", {"free", "fixed"}) == "free";
    s.observer_gain = p.Range("disturbance_observer_gain", false, "a gain in (0, 1]",
                              [](double v) { return v > 0 && v <= 1; });
    s.trigger_floor =
        p.Range("trigger_floor", false, "a floor >= 0", [](double v) { return v >= 0; });
    s.trigger_rate = p.Range("trigger_rate", true, "a rate > 0 [1/s]", positive);
    s.packet_length = p.Range("packet_length", false, "an integer >= 1 (rounded)",
                              [](double v) { return v >= 1 && v <= 1000; });
    s.holds = p.Words("hold", {"zoh", "generator", "packet"});
    s.trigger_rules = p.Words("trigger_rule", {"static", "mixed", "dynamic", "predictive"});
    p.Finish();
  }
  for (const TuneSection& sec : TuneSections()) {
    Reader m(top.Get(sec.name), "tune." + sec.name, source);
    ReadFields(*sec.fields, m, s);
    if (sec.name == "front" && s.max_rate < s.min_rate)
      m.Fail("tune.front.max_rate", "expected max_rate >= min_rate");
    m.Finish();
  }
  {
    const YAML::Node refs = top.Get("reference_sigmas");
    if (refs) {
      if (!refs.IsSequence())
        top.Fail("tune.reference_sigmas", "expected a list of sigmas in (0, 1]");
      s.reference_sigmas.clear();
      for (size_t i = 0; i < refs.size(); ++i)
        s.reference_sigmas.push_back(
            top.Number(refs[i], "tune.reference_sigmas[" + std::to_string(i) + "]",
                       "a number in (0, 1]", [](double v) { return v > 0 && v <= 1; }));
    }
  }
  top.Finish();
  return s;
}

}  // namespace etsdre
