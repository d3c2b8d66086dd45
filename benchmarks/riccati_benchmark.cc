// Per-solve time of the game Riccati solvers on a sequence of slowly varying 9-state ROV-like
// tracking equations (tests/riccati_test_problems.h: 5-state plant block with the fin angle,
// B1 = e5, B2 = [I2; 0], reference block -1e-4 I4 with a coupling block, Qa = 10 c c^T + 0.1 I),
// the state-dependent block of Aa doing a random walk (step 1e-3) — what the SDRE loop sees
// sample after sample. All solvers run on the same matrices in the same run:
//   SchurFull       SolveGameRiccati on the full 9 x 9 equation
//   NewtonFull      SolveGameRiccatiNewton on the full 9 x 9, warm-started from the previous P
//   Structured      TrackingRiccatiSolver::Solve, warm-started (the per-sample path)
//   SlicotFull      SLICOT SB02MD on the full 9 x 9 (G given, preallocated workspace)
// plus the Lyapunov solver crossover (Kronecker form vs Bartels-Stewart) behind
// LinearMatrixEquationOptions::kronecker_max_unknowns. Results: docs/riccati.md.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "etsdre/synthesis/game_riccati.h"
#include "etsdre/synthesis/lyapunov.h"
#include "etsdre/synthesis/tracking_riccati.h"
#include "riccati_test_problems.h"
#include "slicot.h"

namespace {

using etsdre::testing::TrackingProblem;

constexpr int kSequence = 2000;
constexpr double kGamma = 40.0;  // gamma* of this family is about 19

struct Sequence {
  std::vector<TrackingProblem> tracking;
  std::vector<etsdre::GameRiccatiProblem> full;
  std::vector<Eigen::MatrixXd> G;
  Sequence() {
    TrackingProblem t = etsdre::testing::RovLikeProblem(1, kGamma);
    std::mt19937_64 rng(42);
    for (int k = 0; k < kSequence; ++k) {
      tracking.push_back(t);
      full.push_back(t.Full());
      G.push_back(etsdre::GameRiccatiG(full.back()));
      etsdre::testing::RandomWalkStep(&t, rng);
    }
  }
};

const Sequence& TheSequence() {
  static const Sequence s;
  return s;
}

void Fail(benchmark::State& state, const etsdre::GameRiccatiSummary& s) {
  state.SkipWithError(s.BriefReport().c_str());
}

void SchurFull(benchmark::State& state) {
  const Sequence& seq = TheSequence();
  Eigen::MatrixXd P;
  size_t k = 0;
  for (auto _ : state) {
    const auto s = etsdre::SolveGameRiccati(seq.full[k], {}, &P);
    if (!s.ok()) return Fail(state, s);
    benchmark::DoNotOptimize(P.data());
    k = (k + 1) % seq.full.size();
  }
}
BENCHMARK(SchurFull);

void NewtonFull(benchmark::State& state) {
  const Sequence& seq = TheSequence();
  Eigen::MatrixXd P, P0;
  etsdre::SolveGameRiccati(seq.full[0], {}, &P0);
  size_t k = 0;
  int64_t fallbacks = 0;
  for (auto _ : state) {
    const auto s = etsdre::SolveGameRiccatiNewton(seq.full[k], P0, {}, &P);
    if (!s.ok()) return Fail(state, s);
    fallbacks += s.fell_back;
    P0.swap(P);
    k = (k + 1) % seq.full.size();
  }
  state.counters["fallbacks"] = static_cast<double>(fallbacks);
}
BENCHMARK(NewtonFull);

/// The warm structured solve with the given options.
void RunStructured(benchmark::State& state, const etsdre::GameRiccatiOptions& o) {
  const Sequence& seq = TheSequence();
  etsdre::TrackingRiccatiSolver solver(5, 4, 1, 2, o);
  size_t k = 0;
  int64_t fallbacks = 0, iterations = 0, solves = 0, factorizations = 0;
  for (auto _ : state) {
    const TrackingProblem& t = seq.tracking[k];
    const auto& s = solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, kGamma);
    if (!s.ok()) return Fail(state, s);
    fallbacks += s.fell_back;
    iterations += s.iterations;
    factorizations += solver.refactorizations();
    ++solves;
    benchmark::DoNotOptimize(solver.P11().data());
    k = (k + 1) % seq.tracking.size();
  }
  state.counters["fallbacks"] = static_cast<double>(fallbacks);
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(solves);
  state.counters["factorizations"] =
      static_cast<double>(factorizations) / static_cast<double>(solves);
}

void Structured(benchmark::State& state) { RunStructured(state, {}); }
BENCHMARK(Structured);

/// The same on the dynamic-size implementation (what na > 8 or nd > 8 run).
void StructuredDynamicSize(benchmark::State& state) {
  etsdre::GameRiccatiOptions o;
  o.fixed_size_kernels = false;
  RunStructured(state, o);
}
BENCHMARK(StructuredDynamicSize);

/// The chord/Newton trade-off: chord_refresh_ratio = arg / 1000 (the default is 50).
void StructuredRefresh(benchmark::State& state) {
  etsdre::GameRiccatiOptions o;
  o.chord_refresh_ratio = 1e-3 * static_cast<double>(state.range(0));
  RunStructured(state, o);
}
BENCHMARK(StructuredRefresh)->Arg(200)->Arg(100)->Arg(50)->Arg(20)->Arg(10)->Arg(5);

void SlicotFull(benchmark::State& state) {
  const Sequence& seq = TheSequence();
  etsdre::testing::SlicotCare slicot(9);
  Eigen::MatrixXd X;
  size_t k = 0;
  for (auto _ : state) {
    const int info = slicot.Solve(seq.full[k].A, seq.G[k], seq.full[k].Q, &X);
    if (info != 0) return state.SkipWithError("SB02MD failed");
    benchmark::DoNotOptimize(X.data());
    k = (k + 1) % seq.full.size();
  }
}
BENCHMARK(SlicotFull);

/// One Lyapunov solve A^T X + X A + C = 0 of size n (arg 0), Kronecker (arg 1 = 1) or
/// Bartels-Stewart (arg 1 = 0).
void Lyapunov(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  etsdre::LinearMatrixEquationOptions o;
  o.kronecker_max_unknowns = state.range(1) ? 1 << 20 : 0;
  etsdre::LyapunovSolver lyap(n, o);
  std::mt19937_64 rng(n);
  const Eigen::MatrixXd A =
      etsdre::testing::Uniform(n, n, rng) - 2.0 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd C = etsdre::testing::SpdMatrix(n, rng);
  Eigen::MatrixXd X(n, n);
  for (auto _ : state) {
    if (!lyap.Solve(A, C, X)) return state.SkipWithError("singular");
    benchmark::DoNotOptimize(X.data());
  }
}
BENCHMARK(Lyapunov)->ArgsProduct({{4, 5, 6, 7, 8, 9, 10, 12}, {1, 0}});

}  // namespace

BENCHMARK_MAIN();
