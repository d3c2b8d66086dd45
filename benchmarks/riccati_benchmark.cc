// Per-solve time of the game Riccati solvers on a sequence of slowly varying 9-state ROV-like
// tracking equations (tests/riccati_test_problems.h: 5-state plant block with the fin angle,
// B1 = e5, B2 = [I2; 0], reference block -1e-4 I4 with a coupling block, Qa = 10 c c^T + 0.1 I),
// the state-dependent block of Aa doing a random walk (step 1e-3) — what the SDRE loop sees
// sample after sample. All solvers run on the same matrices in the same run:
//   SchurFull       SolveGameRiccati on the full 9 x 9 equation
//   NewtonFull      SolveGameRiccatiNewton on the full 9 x 9, warm-started from the previous P
//   Structured      TrackingRiccatiSolver::Solve, warm-started (the per-sample path)
//   SlicotFull      SLICOT SB02MD on the full 9 x 9 (G given, preallocated workspace)
//   StructuredDynamicSize  Structured on the dynamic-size core (what na > 8 or nd > 8 run)
//   StructuredRefresh/r    Structured with chord_refresh_ratio = r / 1000
// and on the ROV's own SDRE sequence (the paper's closed loop, 6 states):
//   StructuredRov, SlicotRov, StructuredRovDoubleInverse (the kept inverse in double),
//   StructuredRovRefresh/r, StructuredRovSameEquation (a solve without chord step), RovPerSolve and
//   RandomWalkPerSolve (per-solve medians and means of the structured solve and SB02MD, timed back
//   to back in one loop: the steadiest ratio on a loaded machine)
// plus the refactorization kernels at na = 5 (Kernel*) and the Lyapunov solver crossover (Kronecker
// form vs Bartels-Stewart) behind LinearMatrixEquationOptions::kronecker_max_unknowns. Results:
// docs/riccati.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/riccati/game_riccati.h"
#include "etsdre/synthesis/riccati/internal/riccati_internal.h"
#include "etsdre/synthesis/riccati/lyapunov.h"
#include "etsdre/synthesis/riccati/tracking_riccati.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/version.h"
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

/// The ROV's own SDRE sequence: the equations (8) the controller solves at the 225 samples of
/// the paper's closed-loop run (scenarios/rov-paper.yaml, periodic trigger; na = 5, nd = 1, so
/// 6 states in full), rebuilt from the run's trajectory rows, played forward then backward so
/// that consecutive equations are always neighbouring samples (T = 0.2 s apart).
struct RovSequence {
  std::vector<TrackingProblem> tracking;
  std::vector<etsdre::GameRiccatiProblem> full;
  std::vector<Eigen::MatrixXd> G;
  RovSequence() {
    using namespace etsdre;
    const BuiltLoop b =
        BuildLoop(LoadScenario(std::string(ETSDRE_SOURCE_DIR) + "/scenarios/rov-paper.yaml",
                               {"controller.trigger=periodic"}));
    const LoopSpec& L = b.spec;
    const RunResult r = RunClosedLoop(L);
    if (r.status != etsdre::RunStatus::kOk)
      throw std::runtime_error(std::string("the paper run failed: ") + ToString(r.status));
    TrackingForm form(*L.design, L.reference, L.sdc_weights, L.augment_input, L.alpha);
    const int n = L.design->num_states();
    std::vector<TrackingProblem> forward;
    for (const double t : r.sample_time) {
      const auto row = static_cast<size_t>(std::lround(t / L.simulation.output_dt));
      Eigen::VectorXd x(n), u(1);
      for (int k = 0; k < n; ++k) x(k) = r.rows[row][1 + k];
      u(0) = r.rows[row][1 + n];
      form.Evaluate(x, u);
      TrackingProblem p;
      p.Aa = form.Aa();
      p.Aad = form.Aad();
      p.Ad = form.Ad();
      p.B1a = form.B1a();
      p.B2a = form.B2a();
      p.Qa = L.Qa;
      p.R = L.R;
      p.gamma = b.gamma;
      forward.push_back(p);
    }
    // Sample 0 (the loop's cold start) is left out: the warm path never sees the step 1 -> 0.
    tracking.assign(forward.begin() + 1, forward.end());
    tracking.insert(tracking.end(), forward.rbegin(), forward.rend() - 1);
    for (const TrackingProblem& t : tracking) {
      full.push_back(t.Full());
      G.push_back(etsdre::GameRiccatiG(full.back()));
    }
  }
};

const RovSequence& TheRovSequence() {
  static const RovSequence s;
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

/// The warm structured solve with the given options on a sequence (random walk or ROV).
/// Relative residual of the full equation A^T X + X A - X G X + Q = 0 at X, the measure of
/// residual_rel (|F| / (|Q| + |A^T X + X A| + |X G X|), Frobenius norms).
double FullResidual(const etsdre::GameRiccatiProblem& f, const Eigen::MatrixXd& G,
                    const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd S = f.A.transpose() * X + X * f.A, XGX = X * G * X;
  return (S - XGX + f.Q).norm() / (f.Q.norm() + S.norm() + XGX.norm());
}
/// Counters residual_max and residual_log10_mean over one more pass of the sequence (outside the
/// timed loop): solution(k) gives the solver's X for equation k.
template <class Seq, class Solution>
void ResidualCounters(benchmark::State& state, const Seq& seq, Solution solution) {
  double worst = 0, log_sum = 0;
  for (size_t k = 0; k < seq.full.size(); ++k) {
    const double r = FullResidual(seq.full[k], seq.G[k], solution(k));
    worst = std::max(worst, r);
    log_sum += std::log10(std::max(r, 1e-300));
  }
  state.counters["residual_max"] = worst;
  state.counters["residual_log10_mean"] = log_sum / static_cast<double>(seq.full.size());
}

template <class Seq>
void RunStructured(benchmark::State& state, const Seq& seq, const etsdre::GameRiccatiOptions& o) {
  const TrackingProblem& t0 = seq.tracking[0];
  etsdre::TrackingRiccatiSolver solver(t0.na(), t0.nd(), static_cast<int>(t0.B1a.cols()),
                                       static_cast<int>(t0.B2a.cols()), o);
  size_t k = 0;
  int64_t fallbacks = 0, iterations = 0, solves = 0, factorizations = 0;
  for (auto _ : state) {
    const TrackingProblem& t = seq.tracking[k];
    const auto& s = solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, t.gamma);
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
  ResidualCounters(state, seq, [&](size_t j) -> const Eigen::MatrixXd& {
    const TrackingProblem& t = seq.tracking[j];
    solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, t.gamma);  // warm, as timed
    return solver.P();
  });
}

void Structured(benchmark::State& state) { RunStructured(state, TheSequence(), {}); }
BENCHMARK(Structured);

/// The same on the dynamic-size implementation (what na > 8 or nd > 8 run).
void StructuredDynamicSize(benchmark::State& state) {
  etsdre::GameRiccatiOptions o;
  o.fixed_size_kernels = false;
  RunStructured(state, TheSequence(), o);
}
BENCHMARK(StructuredDynamicSize);

/// The chord/Newton trade-off: chord_refresh_ratio = arg / 1000 (the default is 50).
etsdre::GameRiccatiOptions RefreshOptions(const benchmark::State& state) {
  etsdre::GameRiccatiOptions o;
  o.chord_refresh_ratio = 1e-3 * static_cast<double>(state.range(0));
  return o;
}
void StructuredRefresh(benchmark::State& state) {
  RunStructured(state, TheSequence(), RefreshOptions(state));
}
BENCHMARK(StructuredRefresh)->Arg(200)->Arg(100)->Arg(70)->Arg(50)->Arg(20)->Arg(10)->Arg(5);

template <class Seq>
void RunSlicot(benchmark::State& state, const Seq& seq) {
  etsdre::testing::SlicotCare slicot(static_cast<int>(seq.full[0].A.rows()));
  Eigen::MatrixXd X;
  size_t k = 0;
  for (auto _ : state) {
    const int info = slicot.Solve(seq.full[k].A, seq.G[k], seq.full[k].Q, &X);
    if (info != 0) return state.SkipWithError("SB02MD failed");
    benchmark::DoNotOptimize(X.data());
    k = (k + 1) % seq.full.size();
  }
  ResidualCounters(state, seq, [&](size_t j) -> const Eigen::MatrixXd& {
    slicot.Solve(seq.full[j].A, seq.G[j], seq.full[j].Q, &X);
    return X;
  });
}
void SlicotFull(benchmark::State& state) { RunSlicot(state, TheSequence()); }
BENCHMARK(SlicotFull);

/// The same two on the ROV's own SDRE sequence.
void StructuredRov(benchmark::State& state) { RunStructured(state, TheRovSequence(), {}); }
BENCHMARK(StructuredRov);
void SlicotRov(benchmark::State& state) { RunSlicot(state, TheRovSequence()); }
BENCHMARK(SlicotRov);
/// The kept chord inverse in double (linear_equation.single_precision_inverse = false).
void StructuredRovDoubleInverse(benchmark::State& state) {
  etsdre::GameRiccatiOptions o;
  o.linear_equation.single_precision_inverse = false;
  RunStructured(state, TheRovSequence(), o);
}
BENCHMARK(StructuredRovDoubleInverse);
void StructuredRovRefresh(benchmark::State& state) {
  RunStructured(state, TheRovSequence(), RefreshOptions(state));
}
/// The fixed work of a warm solve (input checks, Hurwitz certificate, P >= 0, assembly, one
/// evaluation of F): one ROV equation solved again and again after it was solved once, so that
/// no chord step is taken (the kept factorization comes from the step before it).
void StructuredRovSameEquation(benchmark::State& state) {
  const TrackingProblem& t0 = TheRovSequence().tracking[0];
  const TrackingProblem& t = TheRovSequence().tracking[1];
  etsdre::TrackingRiccatiSolver solver(t0.na(), t0.nd(), static_cast<int>(t0.B1a.cols()),
                                       static_cast<int>(t0.B2a.cols()));
  for (const TrackingProblem* p : {&t0, &t, &t}) {
    const auto& s = solver.Solve(p->Aa, p->Aad, p->Ad, p->B1a, p->B2a, p->Qa, p->R, p->gamma);
    if (!s.ok()) return Fail(state, s);
  }
  int64_t iterations = 0, solves = 0;
  for (auto _ : state) {
    const auto& s = solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, t.gamma);
    if (!s.ok()) return Fail(state, s);
    iterations += s.iterations;
    ++solves;
    benchmark::DoNotOptimize(solver.P11().data());
  }
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(solves);
}
BENCHMARK(StructuredRovSameEquation);
BENCHMARK(StructuredRovRefresh)->Arg(300)->Arg(200)->Arg(100)->Arg(70)->Arg(50)->Arg(35)->Arg(20);

/// The per-solve time distribution on a sequence (RovPerSolve: the ROV's own; RandomWalkPerSolve:
/// the 9-state random walk): every solve timed alone
/// (steady_clock around it), the structured warm solve over the whole sequence, then SB02MD over
/// it, once per benchmark iteration. Counters: median, 90th percentile and mean of each (ns),
/// the ratios SB02MD / structured of the medians and of the means, and the clock's own cost per
/// reading pair (timer_ns, included in every per-solve time, not subtracted).
template <class Seq>
void PerSolve(benchmark::State& state, const Seq& seq) {
  using Clock = std::chrono::steady_clock;
  const TrackingProblem& t0 = seq.tracking[0];
  etsdre::TrackingRiccatiSolver solver(t0.na(), t0.nd(), static_cast<int>(t0.B1a.cols()),
                                       static_cast<int>(t0.B2a.cols()));
  etsdre::testing::SlicotCare slicot(static_cast<int>(seq.full[0].A.rows()));
  Eigen::MatrixXd X;
  std::vector<double> structured, sb02md;
  const auto ns = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::nano>(b - a).count();
  };
  for (auto _ : state) {
    for (const TrackingProblem& t : seq.tracking) {
      const auto a = Clock::now();
      const auto& s = solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, t.gamma);
      const auto b = Clock::now();
      if (!s.ok()) return Fail(state, s);
      structured.push_back(ns(a, b));
    }
    for (size_t k = 0; k < seq.full.size(); ++k) {
      const auto a = Clock::now();
      const int info = slicot.Solve(seq.full[k].A, seq.G[k], seq.full[k].Q, &X);
      const auto b = Clock::now();
      if (info != 0) return state.SkipWithError("SB02MD failed");
      sb02md.push_back(ns(a, b));
    }
  }
  std::vector<double> timer(1000);
  for (double& v : timer) {
    const auto a = Clock::now();
    v = ns(a, Clock::now());
  }
  const auto quantile = [](std::vector<double> v, double p) {
    const auto k = static_cast<std::ptrdiff_t>(p * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[static_cast<size_t>(k)];
  };
  const auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  if (structured.empty()) return;
  const double ms = quantile(structured, 0.5), ml = quantile(sb02md, 0.5);
  state.counters["structured_median_ns"] = ms;
  state.counters["structured_p90_ns"] = quantile(structured, 0.9);
  state.counters["structured_mean_ns"] = mean(structured);
  state.counters["sb02md_median_ns"] = ml;
  state.counters["sb02md_p90_ns"] = quantile(sb02md, 0.9);
  state.counters["sb02md_mean_ns"] = mean(sb02md);
  state.counters["median_ratio"] = ml / ms;
  state.counters["mean_ratio"] = mean(sb02md) / mean(structured);
  state.counters["timer_ns"] = quantile(timer, 0.5);
}
void RovPerSolve(benchmark::State& state) { PerSolve(state, TheRovSequence()); }
BENCHMARK(RovPerSolve)->Unit(benchmark::kMillisecond);
/// The same on the 9-state random walk.
void RandomWalkPerSolve(benchmark::State& state) { PerSolve(state, TheSequence()); }
BENCHMARK(RandomWalkPerSolve)->Unit(benchmark::kMillisecond);

/// The refactorization kernels of the warm path at na = 5 (the packed 15 x 15 Kronecker system of
/// the Lyapunov operator of a 5 x 5 closed loop): the whole PackedLyapunov<5>::Factor (build, the
/// single-precision Gauss-Jordan inverse and its probe check; KernelPackedFactorDouble: the same
/// with the inverse in double), the Gauss-Jordan inverse alone in double and in single
/// precision, the LU alone and the LU with the inverse from it by triangular solves (the
/// factorization before Gauss-Jordan), and one solve by the two triangular substitutions against
/// one product with the inverse (what a chord step does).
using M5 = Eigen::Matrix<double, 5, 5>;
using M15 = Eigen::Matrix<double, 15, 15>;
using V15 = Eigen::Matrix<double, 15, 1>;
M5 KernelClosedLoop() {
  std::mt19937_64 rng(3);
  return M5(etsdre::testing::Uniform(5, 5, rng)) - 3.0 * M5::Identity();
}
void KernelPackedFactor(benchmark::State& state) {
  const M5 A = KernelClosedLoop();
  etsdre::internal::PackedLyapunov<5> op;
  for (auto _ : state) {
    if (!op.Factor(A)) return state.SkipWithError("singular");
    benchmark::ClobberMemory();
  }
}
BENCHMARK(KernelPackedFactor);
/// KernelPackedFactor over 64 different closed loops in turn (the branches of the pivot search
/// see new data at every call, as along an SDRE sequence; the fixed-matrix kernels above let the
/// branch predictor learn the pivot order).
void KernelPackedFactorVarying(benchmark::State& state) {
  std::mt19937_64 rng(5);
  std::vector<M5> loops;
  for (int i = 0; i < 64; ++i)
    loops.push_back(M5(etsdre::testing::Uniform(5, 5, rng)) - 3.0 * M5::Identity());
  etsdre::internal::PackedLyapunov<5> op;
  size_t k = 0;
  for (auto _ : state) {
    if (!op.Factor(loops[k])) return state.SkipWithError("singular");
    benchmark::ClobberMemory();
    k = (k + 1) % loops.size();
  }
}
BENCHMARK(KernelPackedFactorVarying);
void KernelPackedFactorDouble(benchmark::State& state) {
  const M5 A = KernelClosedLoop();
  etsdre::LinearMatrixEquationOptions lo;
  lo.single_precision_inverse = false;
  etsdre::internal::PackedLyapunov<5> op(5, lo);
  for (auto _ : state) {
    if (!op.Factor(A)) return state.SkipWithError("singular");
    benchmark::ClobberMemory();
  }
}
BENCHMARK(KernelPackedFactorDouble);
void KernelLu15(benchmark::State& state) {
  M15 M0, M;
  etsdre::internal::BuildPackedLyapunov(KernelClosedLoop(), M0);
  int piv[15];
  for (auto _ : state) {
    M = M0;
    if (!etsdre::internal::LuFactor(M, piv, 1e-14)) return state.SkipWithError("singular");
    benchmark::DoNotOptimize(M.data());
  }
}
BENCHMARK(KernelLu15);
void KernelLuInverse15(benchmark::State& state) {
  M15 M0, M, Minv;
  etsdre::internal::BuildPackedLyapunov(KernelClosedLoop(), M0);
  int piv[15];
  for (auto _ : state) {
    M = M0;
    if (!etsdre::internal::LuFactor(M, piv, 1e-14)) return state.SkipWithError("singular");
    Minv.setIdentity();
    etsdre::internal::LuSolveColumns(M, piv, Minv);
    benchmark::DoNotOptimize(Minv.data());
  }
}
BENCHMARK(KernelLuInverse15);
/// The Gauss-Jordan inverse alone, T = double or float (KernelGaussJordan15 / ...Float).
template <class T>
void KernelGaussJordan(benchmark::State& state) {
  Eigen::Matrix<double, 16, 15> M0 = Eigen::Matrix<double, 16, 15>::Zero();
  auto top = M0.topRows<15>();
  etsdre::internal::BuildPackedLyapunov(KernelClosedLoop(), top);
  const Eigen::Matrix<T, 16, 15> M0t = M0.cast<T>();
  Eigen::Matrix<T, 16, 15> M;
  for (auto _ : state) {
    M = M0t;
    if (!etsdre::internal::GaussJordanInverse<T, 15, 16>(M.data(), 1e-14))
      return state.SkipWithError("singular");
    benchmark::DoNotOptimize(M.data());
  }
}
BENCHMARK(KernelGaussJordan<double>)->Name("KernelGaussJordan15");
BENCHMARK(KernelGaussJordan<float>)->Name("KernelGaussJordan15Float");
/// The single-precision Gauss-Jordan inverse over the packed operators of the ROV's closed loops
/// (Aa - G11 P11 at the solution of each sample of TheRovSequence, in sequence order), the rows
/// laid out in natural order (KernelGaussJordanRovNatural) or, as PackedLyapunov<5> does, in the
/// pivot order of the previous elimination (KernelGaussJordanRovKeptOrder). Counter:
/// interchanges = row interchanges per elimination.
void KernelGaussJordanRov(benchmark::State& state, bool kept_order) {
  const auto& seq = TheRovSequence();
  etsdre::TrackingRiccatiSolver solver(seq.tracking[0].na(), seq.tracking[0].nd(),
                                       static_cast<int>(seq.tracking[0].B1a.cols()),
                                       static_cast<int>(seq.tracking[0].B2a.cols()));
  std::vector<Eigen::Matrix<float, 5, 5>> loops;
  for (const TrackingProblem& t : seq.tracking) {
    const auto& s = solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, t.gamma);
    if (!s.ok()) return Fail(state, s);
    loops.push_back((t.Aa - solver.G11() * solver.P11()).cast<float>());
  }
  std::array<int, 15> order, slot;
  for (int r = 0; r < 15; ++r) order[r] = slot[r] = r;
  Eigen::Matrix<float, 16, 15> M = Eigen::Matrix<float, 16, 15>::Zero();
  auto top = M.topRows<15>();
  std::size_t k = 0;
  long interchanges = 0, eliminations = 0;
  for (auto _ : state) {
    etsdre::internal::BuildPackedLyapunov(loops[k], top, kept_order ? slot.data() : nullptr);
    int pivots[15];
    if (!etsdre::internal::GaussJordanInverse<float, 15, 16>(M.data(), 1e-14, pivots))
      return state.SkipWithError("singular");
    benchmark::DoNotOptimize(M.data());
    for (int i = 0; i < 15; ++i) {
      interchanges += pivots[i] != i;
      if (kept_order) std::swap(order[i], order[pivots[i]]);
    }
    if (kept_order)
      for (int r = 0; r < 15; ++r) slot[order[r]] = r;
    ++eliminations;
    k = (k + 1) % loops.size();
  }
  state.counters["interchanges"] =
      static_cast<double>(interchanges) / static_cast<double>(std::max(1L, eliminations));
}
void KernelGaussJordanRovNatural(benchmark::State& state) { KernelGaussJordanRov(state, false); }
void KernelGaussJordanRovKeptOrder(benchmark::State& state) { KernelGaussJordanRov(state, true); }
BENCHMARK(KernelGaussJordanRovNatural);
BENCHMARK(KernelGaussJordanRovKeptOrder);
void KernelLuSolve15(benchmark::State& state) {
  M15 M;
  etsdre::internal::BuildPackedLyapunov(KernelClosedLoop(), M);
  int piv[15];
  etsdre::internal::LuFactor(M, piv, 1e-14);
  const V15 b = V15::Ones();
  V15 x;
  for (auto _ : state) {
    x = b;
    etsdre::internal::LuSolveColumns(M, piv, x);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(KernelLuSolve15);
void KernelInverseProduct15(benchmark::State& state) {
  M15 M, Minv = M15::Identity();
  etsdre::internal::BuildPackedLyapunov(KernelClosedLoop(), M);
  int piv[15];
  etsdre::internal::LuFactor(M, piv, 1e-14);
  etsdre::internal::LuSolveColumns(M, piv, Minv);
  const V15 b = V15::Ones();
  V15 x;
  for (auto _ : state) {
    benchmark::DoNotOptimize(b.data());
    x.noalias() = Minv.lazyProduct(b);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(KernelInverseProduct15);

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
