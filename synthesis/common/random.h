// etsdre/synthesis/common/random.h — seeding and parameter draws shared by every batch.
//
// A batch job i (a Monte Carlo run, a robust tuning plant, an ROA sample) takes its random
// stream from SplitMix64(seed + i), so results depend on the base seed and the index only,
// never on the thread count or the order in which workers pick up jobs. DrawParameters is the
// one place where uncertain plant parameters are drawn (Monte Carlo, robust tuning, tests).
//
//   const ParameterSet p = DrawParameters(nominal, model.fixed_parameters(), 0.5,
//                                         SplitMix64(seed + i), {{"W", "B0"}});
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "etsdre/models/parameter_set.h"

namespace etsdre {

/// 64-bit SplitMix (Steele, Lea, Flood 2014): the per-run seed derivation.
std::uint64_t SplitMix64(std::uint64_t x);

/// One draw of the uncertain parameters of `nominal`.
/// One factor is drawn per parameter in order, whatever `fixed` and `groups` say, so adding a
/// fixed parameter or a group does not shift the other parameters' draws.
ParameterSet DrawParameters(const ParameterSet& nominal, const std::vector<std::string>& fixed,
                            double spread, std::uint64_t seed,
                            const std::vector<std::vector<std::string>>& groups = {});

}  // namespace etsdre
