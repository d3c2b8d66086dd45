# etsdre_add_model_plugin(<target> <sources...>)
# Builds a user model into a plugin (a shared module) that the etsdre CLI loads from a
# scenario's `model: {plugin: path/to/lib<target>.so}` key. See examples/user_model.
function(etsdre_add_model_plugin target)
  add_library(${target} MODULE ${ARGN})
  target_link_libraries(${target} PRIVATE etsdre::models)
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET default)
endfunction()
