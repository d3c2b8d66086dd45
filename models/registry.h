// etsdre/models/registry.h — get a Model by name (built-in plants) or from a plugin file.
//
//     auto rov = etsdre::CreateModel("rov");                      // Tables I-II
//     etsdre::ParameterSet p;  p.Set("m", 35.0);
//     auto heavier = etsdre::CreateModel("rov", &p);               // overrides
//     auto msd = etsdre::LoadModelPlugin("build/libmass_spring_damper.so");
//
// Built-ins: "rov" (paper Sec. IV-A), "pendulum", "vanderpol", "vanderpol_reversed",
// "cubic_1d". A plugin's shared library stays loaded as long as any model created from it
// (including copies made by WithParameters) is alive.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/models/parameter_set.h"

namespace YAML {
class Node;
}

namespace etsdre {

/// Names accepted by CreateModel, in a stable order.
std::vector<std::string> BuiltinModelNames();

/// A built-in model with its default parameters, overridden by *overrides when given.
/// @throws std::invalid_argument for an unknown name (the message lists the known names), an
///         unknown parameter name, or a rejected parameter value.
std::unique_ptr<Model> CreateModel(const std::string& name,
                                   const ParameterSet* overrides = nullptr);

/// Loads a model plugin (a shared library built with ETSDRE_MODEL_PLUGIN, see plugin.h).
/// @throws std::invalid_argument naming the path if the file does not exist, cannot be loaded
///         (dlerror), has no entry symbol etsdre_model_plugin_entry, was built for another plugin
///         ABI version, or its model rejects the parameters.
std::unique_ptr<Model> LoadModelPlugin(const std::string& path,
                                       const ParameterSet* overrides = nullptr);

struct ModelPluginDescriptor;  // etsdre/models/plugin.h

/// The checks LoadModelPlugin runs on a plugin's descriptor once dlsym found the entry point:
/// a descriptor is returned, its ABI version is this build's, it has a create function, which
/// accepts *overrides (its std::exception becomes the invalid_argument) and returns a model. The
/// model keeps `library` (the dlopen handle; may be null) alive. Errors name `path`.
std::unique_ptr<Model> ModelFromPluginDescriptor(const std::string& path,
                                                 const ModelPluginDescriptor* descriptor,
                                                 const ParameterSet* overrides,
                                                 std::shared_ptr<void> library);

/// A model from a scenario node: either a name (`model: rov`) or a mapping
///     {name: rov | plugin: path/libX.so, parameters: {name: value, ...}, parameters_file: p.yaml}
/// (parameters_file first, then parameters). Relative paths are resolved against base_dir
/// when it is not empty. Errors are std::invalid_argument "<where>: key '<key>': ...".
std::unique_ptr<Model> CreateModelFromYaml(const YAML::Node& node, const std::string& where,
                                           const std::string& base_dir = "");

}  // namespace etsdre
