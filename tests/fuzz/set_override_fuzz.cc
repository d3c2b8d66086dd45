// Fuzzes the --set parser (ApplyOverride): each input line is one `key=value` applied to the
// shipped scenarios/rov-paper.yaml, then the scenario is resolved. Any input ends in a Scenario
// or a ScenarioError; anything else is a finding. Seed corpus: tests/fuzz/corpus/set_override.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <vector>

#include "etsdre/synthesis/scenario/scenario.h"
#include "fuzz_common.h"

namespace {
const std::string& Base() {
  static const std::string text = [] {
    std::ifstream f(ETSDRE_SOURCE_DIR "/scenarios/rov-paper.yaml");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }();
  return text;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = etsdre::fuzz::Text(data, size);
  if (etsdre::fuzz::NamesAPlugin(text)) return 0;
  std::vector<std::string> sets;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line) && sets.size() < 8;) sets.push_back(line);
  try {
    etsdre::LoadScenarioText(Base(), "rov-paper.yaml", sets, ETSDRE_SOURCE_DIR "/scenarios");
  } catch (const etsdre::ScenarioError&) {
  }
  return 0;
}
