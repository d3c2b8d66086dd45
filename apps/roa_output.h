// What `etsdre roa` writes: roa.json (interfaces.md), samples.csv (the sampled initial states of
// the validation with their outcomes), one slice_<a>_<b>.csv per 2-D slice (level-set curves) and
// the slice plots roa_slice_<a>_<b>.png, all via atomic writes.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "etsdre/verify/roa/roa_analysis.h"

namespace etsdre::cli {

/// roa.json content.
nlohmann::json RoaJson(const RoaProblem& p, const RoaReport& r);

/// Writes every file into dir. Returns false (with the reason) when a plot failed; the data
/// files are written regardless.
bool WriteRoaOutputs(const std::filesystem::path& dir, const RoaProblem& p, const RoaReport& r,
                     std::string* plot_error);

}  // namespace etsdre::cli
