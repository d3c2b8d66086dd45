// etsdre/synthesis/scenario/spec_fields.h — key tables: one list of keys per input section that
// both parses a YAML mapping into a typed struct and writes the struct back.
//
// A Field names one key and carries its doc line, a reader (StrictYamlMap -> struct member,
// with the key's type, range and expectation text) and a writer (struct member -> YAML). The
// default of a key is the member's value before the read (the struct's initializer, or what the
// section's resolver set from context), so a table lists every key exactly once:
//
//   const FieldTable<SimulationSpec> kSim = {
//       NumberField<SimulationSpec>("t_final", &SimulationSpec::t_final, kPositive,
//                                   "a positive time [s]", "horizon [s]")};
//   ReadFields(kSim, reader, spec);   WriteFields(kSim, spec, node);
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "etsdre/synthesis/scenario/strict_yaml.h"

namespace etsdre {

/// No resolver context: the key reads from the mapping alone.
struct NoContext {};

/// One key of a section of struct S (Ctx: what the resolver knows, e.g. the model's state names).
template <class S, class Ctx = NoContext>
struct Field {
  std::string name;  ///< the key relative to its section
  std::string doc;   ///< one line for docs and tests
  std::function<void(StrictYamlMap&, S&, Ctx&)> read;
  std::function<void(const S&, YAML::Node&)> write;
  /// Whether the key applies to this value (read and written only then); empty: always.
  std::function<bool(const S&)> when;
};

template <class S, class Ctx = NoContext>
using FieldTable = std::vector<Field<S, Ctx>>;

/// Reads the keys [begin, end) of `table` in order.
template <class S, class Ctx>
void ReadFields(const FieldTable<S, Ctx>& table, StrictYamlMap& m, S& s, Ctx& ctx, size_t begin = 0,
                size_t end = static_cast<size_t>(-1)) {
  for (size_t i = begin; i < table.size() && i < end; ++i)
    if (!table[i].when || table[i].when(s)) table[i].read(m, s, ctx);
}
template <class S>
void ReadFields(const FieldTable<S>& table, StrictYamlMap& m, S& s) {
  NoContext none;
  ReadFields(table, m, s, none);
}

/// Writes every applicable key of `table` into `out`, in table order.
template <class S, class Ctx>
void WriteFields(const FieldTable<S, Ctx>& table, const S& s, YAML::Node& out) {
  for (const auto& f : table)
    if (!f.when || f.when(s)) f.write(s, out);
}

/// The keys of `table` as a new mapping.
template <class S, class Ctx>
YAML::Node FieldsToYaml(const FieldTable<S, Ctx>& table, const S& s) {
  YAML::Node n;
  WriteFields(table, s, n);
  return n;
}

/// The names of a table's keys, each prefixed with `prefix`.
template <class S, class Ctx>
std::vector<std::string> FieldNames(const FieldTable<S, Ctx>& table, const std::string& prefix) {
  std::vector<std::string> names;
  for (const auto& f : table) names.push_back(prefix + f.name);
  return names;
}

/// A member of S (or of a struct inside S) reached by an accessor; writers use it on a copy-free
/// const_cast, so the accessor must not modify anything.
template <class S, class T>
using Member = std::function<T&(S&)>;

namespace internal {
template <class S, class T>
const T& Const(const Member<S, T>& get, const S& s) {
  return get(const_cast<S&>(s));
}
}  // namespace internal

/// A simple key: `read(m, name, current)` returns the new value; the writer emits it as is.
template <class S, class T, class Ctx = NoContext>
Field<S, Ctx> ValueField(std::string name, Member<S, T> get,
                         std::function<T(StrictYamlMap&, const std::string&, const T&)> read,
                         std::string doc, std::function<bool(const S&)> when = {}) {
  Field<S, Ctx> f{name, std::move(doc), {}, {}, std::move(when)};
  f.read = [name, get, read](StrictYamlMap& m, S& s, Ctx&) { get(s) = read(m, name, get(s)); };
  f.write = [name, get](const S& s, YAML::Node& out) { out[name] = internal::Const(get, s); };
  return f;
}

/// A string scalar.
template <class S, class Ctx = NoContext>
Field<S, Ctx> StringField(std::string name, Member<S, std::string> get, std::string doc,
                          std::function<bool(const S&)> when = {}) {
  return ValueField<S, std::string, Ctx>(
      std::move(name), std::move(get),
      [](StrictYamlMap& m, const std::string& k, const std::string& def) {
        return m.String(k, def);
      },
      std::move(doc), std::move(when));
}

/// A number for which ok holds ("expected <expectation>, got <value>" otherwise).
template <class S, class Ctx = NoContext>
Field<S, Ctx> NumberField(std::string name, Member<S, double> get, std::function<bool(double)> ok,
                          std::string expectation, std::string doc,
                          std::function<bool(const S&)> when = {}) {
  return ValueField<S, double, Ctx>(
      std::move(name), std::move(get),
      [ok, expectation](StrictYamlMap& m, const std::string& k, const double& def) {
        return m.Number(k, def, ok, expectation);
      },
      std::move(doc), std::move(when));
}

/// An integer in [lo, hi].
template <class S, class Ctx = NoContext>
Field<S, Ctx> IntField(std::string name, Member<S, int> get, int lo, int hi, std::string doc,
                       std::function<bool(const S&)> when = {}) {
  return ValueField<S, int, Ctx>(
      std::move(name), std::move(get),
      [lo, hi](StrictYamlMap& m, const std::string& k, const int& def) {
        return m.Int(k, def, lo, hi);
      },
      std::move(doc), std::move(when));
}

/// A seed: an integer in [0, 2^31 - 1], stored as uint64.
template <class S, class Ctx = NoContext>
Field<S, Ctx> SeedField(std::string name, Member<S, std::uint64_t> get, std::string doc,
                        std::function<bool(const S&)> when = {}) {
  return ValueField<S, std::uint64_t, Ctx>(
      std::move(name), std::move(get),
      [](StrictYamlMap& m, const std::string& k, const std::uint64_t& def) {
        return static_cast<std::uint64_t>(m.Int(k, static_cast<int>(def), 0, 2147483647));
      },
      std::move(doc), std::move(when));
}

template <class S, class Ctx = NoContext>
Field<S, Ctx> BoolField(std::string name, Member<S, bool> get, std::string doc,
                        std::function<bool(const S&)> when = {}) {
  return ValueField<S, bool, Ctx>(
      std::move(name), std::move(get),
      [](StrictYamlMap& m, const std::string& k, const bool& def) { return m.Bool(k, def); },
      std::move(doc), std::move(when));
}

/// One of `options`.
template <class S, class Ctx = NoContext>
Field<S, Ctx> ChoiceField(std::string name, Member<S, std::string> get,
                          std::vector<std::string> options, std::string doc,
                          std::function<bool(const S&)> when = {}) {
  return ValueField<S, std::string, Ctx>(
      std::move(name), std::move(get),
      [options](StrictYamlMap& m, const std::string& k, const std::string& def) {
        return m.Choice(k, def, options);
      },
      std::move(doc), std::move(when));
}

/// f, written only when `p` holds (e.g. an optional string left empty).
template <class S, class Ctx>
Field<S, Ctx> WrittenIf(Field<S, Ctx> f, std::type_identity_t<std::function<bool(const S&)>> p) {
  f.write = [w = f.write, p](const S& s, YAML::Node& out) {
    if (p(s)) w(s, out);
  };
  return f;
}

/// A list of numbers written in flow style ([1, 2]).
YAML::Node FlowSequence(const std::vector<double>& v);

}  // namespace etsdre
