// Fuzzes the reader of `etsdre care FILE.json` (ParseCareInput, apps/care_input.h): any input
// ends in a validated problem or an InputError; anything else is a finding. The problem is not
// solved (the solver has its own tests). Seed corpus: tests/data/care.
#include <cstddef>
#include <cstdint>

#include "care_input.h"
#include "cli_common.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const etsdre::cli::CareInput in =
        etsdre::cli::ParseCareInput(etsdre::fuzz::Text(data, size), "fuzz.json");
    if (in.problem.A.rows() != in.problem.A.cols()) __builtin_trap();  // validated square
  } catch (const etsdre::cli::InputError&) {
  }
  return 0;
}
