// Fuzzes the plugin loader's checks (ModelFromPluginDescriptor, models/registry.h): what
// LoadModelPlugin does with a plugin once dlsym found its entry point. dlopen of arbitrary bytes
// would run their code, so the descriptor is built in-process from the input instead:
//   line 1:  ABI CREATE [VERSION]   ABI an integer or '-' (the entry point returns no descriptor);
//            CREATE one of null (no create function), none (returns no model), throws
//            (std::invalid_argument), throws_runtime (std::runtime_error), model (the pendulum,
//            exactly what ETSDRE_MODEL_PLUGIN(Pendulum) exports); VERSION the etsdre_version text
//   rest:    the parameter overrides as YAML {name: value} (read with the strict YAML reader as a
//            scenario's `model: {plugin: ..., parameters: ...}` is), passed to create and then
//            to WithParameters as CreateModelFromYaml does.
// Every input ends in a model whose metadata agree with its dimensions, or an
// std::invalid_argument naming the path; anything else is a finding. Seed corpus:
// tests/fuzz/corpus/plugin_descriptor.
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "etsdre/models/pendulum.h"
#include "etsdre/models/plugin.h"
#include "etsdre/models/registry.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/scenario/strict_yaml.h"
#include "fuzz_common.h"

namespace {

etsdre::Model* ReturnsNoModel(const etsdre::ParameterSet*) { return nullptr; }
etsdre::Model* Throws(const etsdre::ParameterSet*) {
  throw std::invalid_argument("parameter rejected by the plugin");
}
etsdre::Model* ThrowsRuntime(const etsdre::ParameterSet*) {
  throw std::runtime_error("the plugin failed");
}

void Check(bool ok) {
  if (!ok) __builtin_trap();
}

/// The metadata a model must report consistently before the controller sizes anything by them.
void CheckModel(const etsdre::Model& m) {
  const int n = m.num_states(), q = m.num_inputs();
  Check(n > 0 && q > 0 && m.num_disturbances() >= 0);
  Check(static_cast<int>(m.state_names().size()) == n);
  Check(static_cast<int>(m.input_names().size()) == q);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = etsdre::fuzz::Text(data, size);
  const std::size_t eol = text.find('\n');
  std::istringstream header(text.substr(0, eol));
  std::string abi, create, version;
  header >> abi >> create >> version;
  etsdre::ModelPluginDescriptor descriptor{0, version.c_str(), nullptr};
  bool present = abi != "-";
  try {
    std::size_t used = 0;
    descriptor.abi_version = present ? std::stoi(abi, &used) : 0;
    present = present && used == abi.size();
  } catch (const std::logic_error&) {  // not an int, or out of range
    present = false;
  }
  if (create == "none") descriptor.create = &ReturnsNoModel;
  if (create == "throws") descriptor.create = &Throws;
  if (create == "throws_runtime") descriptor.create = &ThrowsRuntime;
  if (create == "model") descriptor.create = &etsdre::internal::CreatePluginModel<etsdre::Pendulum>;

  etsdre::ParameterSet overrides = etsdre::Pendulum::DefaultParameters();
  bool with_overrides = false;
  if (eol != std::string::npos && eol + 1 < text.size()) {
    try {
      const YAML::Node node = etsdre::LoadStrictYaml(text.substr(eol + 1), "fuzz.yaml");
      if (!node.IsNull()) {
        overrides.UpdateFromYaml(node, "fuzz.yaml");
        with_overrides = true;
      }
    } catch (const etsdre::ScenarioError&) {
      return 0;  // the strict reader's own verdict (scenario_fuzz covers it)
    } catch (const std::invalid_argument&) {
      return 0;  // an unknown parameter or a value that is not a finite number
    }
  }
  try {
    const auto model = etsdre::ModelFromPluginDescriptor(
        "fuzz.so", present ? &descriptor : nullptr, with_overrides ? &overrides : nullptr, nullptr);
    Check(model != nullptr);
    CheckModel(*model);
    CheckModel(*model->WithParameters(overrides));
  } catch (const std::invalid_argument& e) {
    Check(std::string(e.what()).find("model plugin 'fuzz.so'") != std::string::npos);
  }
  return 0;
}
