#include "etsdre/synthesis/common/random.h"

#include <algorithm>
#include <random>
#include <stdexcept>

namespace etsdre {

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

ParameterSet DrawParameters(const ParameterSet& nominal, const std::vector<std::string>& fixed,
                            double spread, std::uint64_t seed,
                            const std::vector<std::vector<std::string>>& groups) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(1.0 - spread, 1.0 + spread);
  const auto& values = nominal.values();
  std::vector<double> factor(values.size());
  for (double& f : factor) f = u(rng);
  auto index_of = [&](const std::string& name) -> int {
    for (size_t i = 0; i < values.size(); ++i)
      if (values[i].first == name) return static_cast<int>(i);
    throw std::invalid_argument("montecarlo: unknown parameter '" + name +
                                "' in a common-factor group");
  };
  for (const auto& g : groups) {
    if (g.empty()) continue;
    const int lead = index_of(g.front());
    for (const std::string& name : g) factor[index_of(name)] = factor[lead];
  }
  ParameterSet p = nominal;
  for (size_t i = 0; i < values.size(); ++i) {
    const auto& [name, value] = values[i];
    if (std::find(fixed.begin(), fixed.end(), name) != fixed.end()) continue;
    p.Set(name, value * factor[i]);
  }
  return p;
}

}  // namespace etsdre
