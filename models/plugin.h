// etsdre/models/plugin.h — export a model functor from a shared library (a model plugin).
//
// In the user's .cc, after the functor:
//
//     #include "etsdre/models/plugin.h"
//     struct MassSpringDamper { ... };            // see etsdre/models/autodiff_model.h
//     ETSDRE_MODEL_PLUGIN(MassSpringDamper)
//
// build it with etsdre_add_model_plugin(<target> <sources>) from find_package(etsdre), and load
// it with etsdre::LoadModelPlugin("/path/lib<target>.so") (etsdre/models/registry.h) or from a
// scenario as `model: {plugin: /path/lib<target>.so}`. The macro defines one extern "C" entry
// point returning a descriptor whose first field is the plugin ABI version; the loader refuses
// a plugin built against another ABI version (another layout of etsdre::Model).
#pragma once

#include "etsdre/models/autodiff_model.h"
#include "etsdre/models/model.h"
#include "etsdre/models/parameter_set.h"
#include "etsdre/version.h"

/// Bumped whenever etsdre::Model, ParameterSet or ModelPluginDescriptor change layout.
#define ETSDRE_MODEL_PLUGIN_ABI_VERSION 1

namespace etsdre {

/// What a plugin's entry point returns. abi_version stays the first member in every version.
struct ModelPluginDescriptor {
  int abi_version;
  const char* etsdre_version;  // ETSDRE_VERSION the plugin was compiled against
  /// A new model with the functor's defaults overridden by *overrides (may be null).
  /// May throw std::invalid_argument (unknown parameter, rejected value).
  Model* (*create)(const ParameterSet* overrides);
};

/// Name of the entry point the macro defines: `const ModelPluginDescriptor* NAME()`.
inline constexpr const char kModelPluginEntrySymbol[] = "etsdre_model_plugin_entry";

namespace internal {
template <typename Functor>
Model* CreatePluginModel(const ParameterSet* overrides) {
  return new AutoDiffModel<Functor>(overrides ? *overrides : ParameterSet());
}
}  // namespace internal

}  // namespace etsdre

/// Exports `FunctorType` (a model functor) as this shared library's etsdre model. Use once per
/// plugin, at namespace scope in one .cc file.
#define ETSDRE_MODEL_PLUGIN(FunctorType)                                                   \
  extern "C" __attribute__((visibility("default"))) const ::etsdre::ModelPluginDescriptor* \
  etsdre_model_plugin_entry() {                                                            \
    static const ::etsdre::ModelPluginDescriptor descriptor{                               \
        ETSDRE_MODEL_PLUGIN_ABI_VERSION, ETSDRE_VERSION,                                   \
        &::etsdre::internal::CreatePluginModel<FunctorType>};                              \
    return &descriptor;                                                                    \
  }
