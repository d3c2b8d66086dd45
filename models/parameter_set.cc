#include "etsdre/models/parameter_set.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <stdexcept>

namespace etsdre {

ParameterSet::ParameterSet(std::initializer_list<std::pair<std::string, double>> values)
    : values_(values) {}

bool ParameterSet::Has(const std::string& name) const {
  for (const auto& [n, v] : values_)
    if (n == name) return true;
  return false;
}

double ParameterSet::Get(const std::string& name) const {
  for (const auto& [n, v] : values_)
    if (n == name) return v;
  throw std::invalid_argument("parameter '" + name + "' is not defined");
}

void ParameterSet::Set(const std::string& name, double value) {
  for (auto& [n, v] : values_)
    if (n == name) {
      v = value;
      return;
    }
  values_.emplace_back(name, value);
}

void ParameterSet::UpdateFromYaml(const YAML::Node& node, const std::string& where) {
  if (!node.IsMap())
    throw std::invalid_argument(where + ": expected a mapping of parameter names to numbers");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (!Has(key)) {
      std::string known;
      for (const auto& [n, v] : values_) known += (known.empty() ? "" : ", ") + n;
      throw std::invalid_argument(where + ": key '" + key +
                                  "': unknown parameter (known: " + known + ")");
    }
    double value = 0;
    try {
      if (!kv.second.IsScalar()) throw YAML::Exception(YAML::Mark(), "not a scalar");
      value = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(where + ": key '" + key + "': expected a number");
    }
    if (!std::isfinite(value))
      throw std::invalid_argument(where + ": key '" + key + "': expected a finite number");
    Set(key, value);
  }
}

ParameterSet ParameterSet::FromYamlFile(const std::string& path) {
  YAML::Node node;
  try {
    node = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ": cannot read YAML: " + e.what());
  }
  if (!node.IsMap()) throw std::invalid_argument(path + ": expected a mapping of name: number");
  ParameterSet p;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    double value = 0;
    try {
      value = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(path + ": key '" + key + "': expected a number");
    }
    if (!std::isfinite(value))
      throw std::invalid_argument(path + ": key '" + key + "': expected a finite number");
    p.Set(key, value);
  }
  return p;
}

}  // namespace etsdre
