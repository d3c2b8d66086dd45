// Fuzzes the scenario reader (LoadScenarioText: the strict YAML loader, then every section's
// key table). Any input ends in a Scenario or a ScenarioError; anything else is a finding.
// Seed corpus: tests/fuzz/corpus/scenario (the shipped scenarios).
#include <cstddef>
#include <cstdint>

#include "etsdre/synthesis/scenario/scenario.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = etsdre::fuzz::Text(data, size);
  if (etsdre::fuzz::NamesAPlugin(text)) return 0;
  try {
    const etsdre::Scenario s = etsdre::LoadScenarioText(text, "fuzz.yaml", {}, "/nonexistent");
    // The resolved scenario must reload to itself.
    const std::string once = etsdre::ScenarioToYaml(s);
    const etsdre::Scenario again = etsdre::LoadScenarioText(once, "again.yaml", {}, "/nonexistent");
    if (etsdre::ScenarioToYaml(again) != once) __builtin_trap();
  } catch (const etsdre::ScenarioError&) {
  }
  return 0;
}
