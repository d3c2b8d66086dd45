// The positive control of scripts/tsan.sh: the pattern of the race that failed CI (threads copy
// one spec whose kept section is a YAML::Node, a handle, and assign into their copy; yaml-cpp's
// Node assignment writes through to the shared node). scripts/tsan.sh builds this file with
// ThreadSanitizer and requires a data-race report in YAML::Node::operator=, so an audit whose
// toolchain or options could not see that race fails instead of passing silently.
#include <yaml-cpp/yaml.h>

#include <string>
#include <thread>
#include <vector>

namespace {
struct Spec {
  YAML::Node tune;  // a handle: a copied Spec shares the tree (before the fix, ScenarioSpec's)
};
}  // namespace

int main() {
  Spec s;
  s.tune = YAML::Load("{search: {explore: 8}, front: {points: 3}}");
  std::vector<std::thread> workers;
  for (int k = 0; k < 2; ++k)
    workers.emplace_back([&s, k] {
      for (int i = 0; i < 100; ++i) {
        Spec copy = s;
        copy.tune = YAML::Load("{search: {explore: " + std::to_string(k) + "}}");
      }
    });
  for (std::thread& w : workers) w.join();
  return 0;
}
