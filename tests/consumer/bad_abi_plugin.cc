// A plugin that claims another ABI version: LoadModelPlugin must refuse it before calling
// create (which would crash here).
#include "etsdre/models/plugin.h"

extern "C" __attribute__((visibility("default"))) const etsdre::ModelPluginDescriptor*
etsdre_model_plugin_entry() {
  static const etsdre::ModelPluginDescriptor descriptor{ETSDRE_MODEL_PLUGIN_ABI_VERSION + 100,
                                                        "0.0.0", nullptr};
  return &descriptor;
}
