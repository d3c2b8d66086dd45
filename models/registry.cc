#include "etsdre/models/registry.h"

#include <dlfcn.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <utility>

#include "etsdre/models/autodiff_model.h"
#include "etsdre/models/cubic_1d.h"
#include "etsdre/models/pendulum.h"
#include "etsdre/models/plugin.h"
#include "etsdre/models/roa_benchmarks.h"
#include "etsdre/models/rov.h"
#include "etsdre/models/vanderpol.h"

namespace etsdre {

namespace {

using Factory = std::function<std::unique_ptr<Model>(const ParameterSet&)>;

template <typename Functor>
std::pair<std::string, Factory> Entry() {
  return {Functor::Name(),
          [](const ParameterSet& p) { return std::make_unique<AutoDiffModel<Functor>>(p); }};
}

const std::vector<std::pair<std::string, Factory>>& Builtins() {
  static const std::vector<std::pair<std::string, Factory>> builtins = {
      Entry<Rov>(),     Entry<Pendulum>(),        Entry<VanDerPol>(), Entry<VanDerPolReversed>(),
      Entry<Cubic1d>(), Entry<PowerTwoMachine>(), Entry<Parrilo>(),   Entry<Hachicho3>()};
  return builtins;
}

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// ---- plugins ----

using PluginHandle = std::shared_ptr<void>;

/// A plugin model plus the library it lives in. The inner model is destroyed before the
/// handle (members are destroyed in reverse order), so its code is still mapped then.
class PluginModel final : public Model {
 public:
  PluginModel(PluginHandle handle, std::unique_ptr<Model> inner)
      : handle_(std::move(handle)), inner_(std::move(inner)) {}

  std::string name() const override { return inner_->name(); }
  int num_states() const override { return inner_->num_states(); }
  int num_inputs() const override { return inner_->num_inputs(); }
  int num_disturbances() const override { return inner_->num_disturbances(); }
  std::vector<std::string> state_names() const override { return inner_->state_names(); }
  std::vector<std::string> input_names() const override { return inner_->input_names(); }
  std::vector<std::string> state_units() const override { return inner_->state_units(); }
  std::vector<std::string> input_units() const override { return inner_->input_units(); }
  std::vector<InputBound> input_bounds() const override { return inner_->input_bounds(); }
  const ParameterSet& parameters() const override { return inner_->parameters(); }
  std::vector<std::string> fixed_parameters() const override { return inner_->fixed_parameters(); }
  std::unique_ptr<Model> WithParameters(const ParameterSet& p) const override {
    return std::make_unique<PluginModel>(handle_, inner_->WithParameters(p));
  }
  void Drift(const VecRef& x, VecOut f) const override { inner_->Drift(x, f); }
  void InputMatrix(const VecRef& x, MatOut b1) const override { inner_->InputMatrix(x, b1); }
  void DisturbanceMatrix(const VecRef& x, MatOut b2) const override {
    inner_->DisturbanceMatrix(x, b2);
  }
  void DriftJacobian(const VecRef& x, MatOut J) const override { inner_->DriftJacobian(x, J); }
  void ConstantDisturbance(VecOut w0) const override { inner_->ConstantDisturbance(w0); }
  std::vector<std::string> factorization_names() const override {
    return inner_->factorization_names();
  }
  int num_factorizations() const override { return inner_->num_factorizations(); }
  void Sdc(int k, const VecRef& x, MatOut F) const override { inner_->Sdc(k, x, F); }

 private:
  PluginHandle handle_;
  std::unique_ptr<Model> inner_;
};

[[noreturn]] void PluginError(const std::string& path, const std::string& what) {
  throw std::invalid_argument("model plugin '" + path + "': " + what);
}

}  // namespace

std::vector<std::string> BuiltinModelNames() {
  std::vector<std::string> names;
  for (const auto& [name, factory] : Builtins()) names.push_back(name);
  return names;
}

std::unique_ptr<Model> CreateModel(const std::string& name, const ParameterSet* overrides) {
  for (const auto& [n, factory] : Builtins())
    if (n == name) return factory(overrides ? *overrides : ParameterSet());
  throw std::invalid_argument("unknown model '" + name +
                              "' (built-in models: " + Join(BuiltinModelNames()) +
                              "; a user model is loaded with {plugin: path/libX.so})");
}

std::unique_ptr<Model> LoadModelPlugin(const std::string& path, const ParameterSet* overrides) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    PluginError(path, "file not found (or not a regular file)");
  // A path with a slash makes dlopen take it literally instead of searching the library path.
  const std::string literal = path.find('/') == std::string::npos ? "./" + path : path;
  dlerror();
  void* raw = dlopen(literal.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!raw) {
    const char* why = dlerror();
    PluginError(path, std::string("cannot load: ") + (why ? why : "unknown dlopen error"));
  }
  PluginHandle handle(raw, [](void* h) { dlclose(h); });

  using Entry = const ModelPluginDescriptor* (*)();
  dlerror();
  void* symbol = dlsym(handle.get(), kModelPluginEntrySymbol);
  if (!symbol)
    PluginError(path, std::string("no entry symbol '") + kModelPluginEntrySymbol +
                          "' (was the model exported with ETSDRE_MODEL_PLUGIN(Functor)?)");
  return ModelFromPluginDescriptor(path, reinterpret_cast<Entry>(symbol)(), overrides,
                                   std::move(handle));
}

std::unique_ptr<Model> ModelFromPluginDescriptor(const std::string& path,
                                                 const ModelPluginDescriptor* descriptor,
                                                 const ParameterSet* overrides,
                                                 std::shared_ptr<void> library) {
  if (!descriptor) PluginError(path, "the entry point returned no descriptor");
  if (descriptor->abi_version != ETSDRE_MODEL_PLUGIN_ABI_VERSION)
    PluginError(path, "plugin ABI version mismatch: the plugin was built for ABI version " +
                          std::to_string(descriptor->abi_version) + ", this etsdre (" +
                          ETSDRE_VERSION + ") loads ABI version " +
                          std::to_string(ETSDRE_MODEL_PLUGIN_ABI_VERSION) +
                          "; rebuild the plugin against this installation");
  if (!descriptor->create) PluginError(path, "the descriptor has no create function");
  std::unique_ptr<Model> inner;
  try {
    inner.reset(descriptor->create(overrides));
  } catch (const std::exception& e) {
    PluginError(path, e.what());
  }
  if (!inner) PluginError(path, "the create function returned no model");
  return std::make_unique<PluginModel>(std::move(library), std::move(inner));
}

std::unique_ptr<Model> CreateModelFromYaml(const YAML::Node& node, const std::string& where,
                                           const std::string& base_dir) {
  const auto resolve = [&base_dir](const std::string& p) {
    const std::filesystem::path path(p);
    return base_dir.empty() || path.is_absolute()
               ? p
               : (std::filesystem::path(base_dir) / path).string();
  };
  const auto scalar = [&where](const YAML::Node& n, const std::string& key) {
    if (!n.IsScalar())
      throw std::invalid_argument(where + ": key '" + key + "': expected a string");
    return n.as<std::string>();
  };
  if (node.IsScalar()) return CreateModel(node.as<std::string>());
  if (!node.IsMap())
    throw std::invalid_argument(where +
                                ": expected a model name or a mapping with 'name' or "
                                "'plugin'");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (key != "name" && key != "plugin" && key != "parameters" && key != "parameters_file")
      throw std::invalid_argument(where + ": key '" + key +
                                  "': unknown (expected name, plugin, parameters, "
                                  "parameters_file)");
  }
  if (node["name"].IsDefined() == node["plugin"].IsDefined())
    throw std::invalid_argument(where + ": exactly one of 'name' and 'plugin' is required");
  std::unique_ptr<Model> model;
  try {
    model = node["name"].IsDefined() ? CreateModel(scalar(node["name"], "name"))
                                     : LoadModelPlugin(resolve(scalar(node["plugin"], "plugin")));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }
  if (!node["parameters_file"].IsDefined() && !node["parameters"].IsDefined()) return model;
  ParameterSet p = model->parameters();
  if (node["parameters_file"].IsDefined()) {
    const std::string file = resolve(scalar(node["parameters_file"], "parameters_file"));
    YAML::Node contents;
    try {
      contents = YAML::LoadFile(file);
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(where + ": key 'parameters_file': cannot read '" + file +
                                  "': " + e.what());
    }
    p.UpdateFromYaml(contents, file);
  }
  if (node["parameters"].IsDefined()) p.UpdateFromYaml(node["parameters"], where + ".parameters");
  return model->WithParameters(p);
}

}  // namespace etsdre
