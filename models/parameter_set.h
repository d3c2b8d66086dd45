// etsdre/models/parameter_set.h — named scalar parameters of a model.
//
// A ParameterSet is an ordered list of (name, value) pairs, e.g. the ROV's Tables I-II.
// It loads from a YAML mapping of name: number (a file, or a node of a scenario), and the
// Monte Carlo draws perturbed copies of it.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace YAML {
class Node;
}

namespace etsdre {

class ParameterSet {
 public:
  ParameterSet() = default;
  ParameterSet(std::initializer_list<std::pair<std::string, double>> values);

  /// Value of `name`; throws std::invalid_argument naming the parameter if absent.
  double Get(const std::string& name) const;
  bool Has(const std::string& name) const;
  /// Sets an existing or new parameter.
  void Set(const std::string& name, double value);
  const std::vector<std::pair<std::string, double>>& values() const { return values_; }
  size_t size() const { return values_.size(); }

  /// Overrides values from a YAML mapping {name: number}. Every key must already exist in
  /// this set (the model's defaults) and every value must be a finite number; otherwise
  /// throws std::invalid_argument with "<where>: key '<name>': <expectation>".
  void UpdateFromYaml(const YAML::Node& node, const std::string& where);
  /// Reads a YAML file holding a mapping {name: number} (the shipped parameter files).
  static ParameterSet FromYamlFile(const std::string& path);

 private:
  std::vector<std::pair<std::string, double>> values_;
};

}  // namespace etsdre
