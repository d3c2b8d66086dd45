// The cost of a failed game Riccati solve against a solvable one at n = 200 (SolveGameRiccati,
// the robust Schur path, with its failure diagnosis), side by side in one run:
//   Care200/solvable          RandomProblem(200, 51): the stabilizing solution exists
//   Care200/not_stabilizable  the same construction with an uncontrollable mode at +0.7, hidden
//                             by a random orthogonal similarity (HiddenModeProblem): the Schur
//                             path fails, the PBH test finds the mode
//   Care200/stabilizable_fail a game equation at gamma far below gamma* (B2 with 4 columns,
//                             gamma = 1e-2): the Schur path fails and the PBH test runs at every
//                             unstable eigenvalue of A (the diagnosis' worst case) and finds none
//   Pbh200/...                the PBH test alone (internal::PbhAtUnstableEigenvalues) on the
//                             pairs above
// The target (issue 14): a failure answered in less than 2 x the solvable solve. Results:
// docs/riccati.md ("Failure diagnosis").
#include <benchmark/benchmark.h>

#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/internal/riccati_internal.h"
#include "riccati_test_problems.h"

namespace {

using etsdre::GameRiccatiProblem;
using etsdre::RiccatiStatus;

constexpr int kN = 200, kM = 1 + kN / 4;

const GameRiccatiProblem& Problem(int which) {
  static const GameRiccatiProblem problems[3] = {
      etsdre::testing::RandomProblem(kN, kM, 0, 2026),
      etsdre::testing::HiddenModeProblem(kN, kM, Eigen::MatrixXd::Constant(1, 1, 0.7), 2026), [] {
        GameRiccatiProblem p = etsdre::testing::RandomProblem(kN, kM, 4, 2026);
        p.gamma = 1e-2;
        return p;
      }()};
  return problems[which];
}

constexpr RiccatiStatus kExpected[3] = {RiccatiStatus::kOk, RiccatiStatus::kNotStabilizable,
                                        RiccatiStatus::kImaginaryAxis};
constexpr const char* kNames[3] = {"solvable", "not_stabilizable", "stabilizable_fail"};

void Care200(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const GameRiccatiProblem& p = Problem(which);
  Eigen::MatrixXd P;
  for (auto _ : state) {
    const etsdre::GameRiccatiSummary s = etsdre::SolveGameRiccati(p, {}, &P);
    if (s.status != kExpected[which]) {
      state.SkipWithError(("unexpected status: " + s.BriefReport()).c_str());
      return;
    }
    benchmark::DoNotOptimize(P.data());
  }
  state.SetLabel(kNames[which]);
}
BENCHMARK(Care200)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void Pbh200(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const GameRiccatiProblem& p = Problem(which);
  size_t tested = 0;
  for (auto _ : state) {
    const auto modes = etsdre::internal::PbhAtUnstableEigenvalues(p.A, p.B1, 1e-9, true);
    tested = modes.size();
    benchmark::DoNotOptimize(modes.data());
  }
  state.counters["eigenvalues_tested"] = static_cast<double>(tested);
  state.SetLabel(kNames[which]);
}
BENCHMARK(Pbh200)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
