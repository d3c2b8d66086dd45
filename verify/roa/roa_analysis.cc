#include "etsdre/verify/roa/roa_analysis.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <queue>
#include <random>
#include <stdexcept>

#include "etsdre/synthesis/common/parallel.h"
#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {
namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int FirstFactorization(const Scenario& s, const Model& model) {
  for (const auto& [name, w] : s.spec.model.factorization)
    if (w > 0) return model.FactorizationIndex(name);
  return 0;
}

// The scenario's reference frozen at t_ref (steps only).
ReferenceExosystem FrozenReference(const Scenario& s, const ReferenceExosystem& r, double t_ref) {
  if (r.Fd().size() > 0 && r.Fd().cwiseAbs().maxCoeff() != 0)
    throw ScenarioError(s.source +
                        ": key 'reference': the region of attraction of a loop needs a "
                        "constant reference (steps only); this one has oscillating components");
  ReferenceExosystem frozen;
  const Eigen::VectorXd z = r.StateAt(t_ref);
  for (int i = 0; i < r.size(); ++i) frozen.AddSteps(r.output_state()[i], z[i], {});
  return frozen;
}

void DomainBox(const LevelSetOptions& L, int n, std::vector<double>* lo, std::vector<double>* hi) {
  *lo = L.domain_lower;
  *hi = L.domain_upper;
  if (lo->empty()) {
    lo->assign(n, -L.default_domain_radius);
    hi->assign(n, L.default_domain_radius);
  }
}

// `count` states uniform in the box [lo, hi], state i from SplitMix64(seed + i).
std::vector<Eigen::VectorXd> UniformInBox(const std::vector<double>& lo,
                                          const std::vector<double>& hi, int count,
                                          std::uint64_t seed) {
  std::vector<Eigen::VectorXd> xs;
  for (int i = 0; i < count; ++i) {
    std::mt19937_64 rng(SplitMix64(seed + i));
    Eigen::VectorXd x(lo.size());
    for (size_t j = 0; j < lo.size(); ++j)
      x[j] = std::uniform_real_distribution<double>(lo[j], hi[j])(rng);
    xs.push_back(x);
  }
  return xs;
}

// Area of the connected component of the origin of {V < c} within the 2-D box (grid count).
// With `within`, only the cell centres inside its boxes count (the certified box-component).
double ComponentArea(const LyapunovCandidate& V, double c, const std::vector<double>& lo,
                     const std::vector<double>& hi, const BoxIndex* within = nullptr) {
  const int N = 400;
  const double hx = (hi[0] - lo[0]) / N, hy = (hi[1] - lo[1]) / N;
  std::vector<char> seen(N * N, 0);
  auto inside = [&](int i, int j) {
    const Eigen::Vector2d x(lo[0] + (i + 0.5) * hx, lo[1] + (j + 0.5) * hy);
    return V.Value(x) < c && (!within || within->Contains({x[0], x[1]}));
  };
  const int i0 = std::clamp(static_cast<int>(-lo[0] / hx), 0, N - 1),
            j0 = std::clamp(static_cast<int>(-lo[1] / hy), 0, N - 1);
  if (!inside(i0, j0)) return 0;
  std::vector<std::pair<int, int>> stack = {{i0, j0}};
  seen[i0 * N + j0] = 1;
  long count = 0;
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    ++count;
    const int di[] = {1, -1, 0, 0}, dj[] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int a = i + di[k], b = j + dj[k];
      if (a < 0 || b < 0 || a >= N || b >= N || seen[a * N + b]) continue;
      seen[a * N + b] = 1;
      if (inside(a, b)) stack.push_back({a, b});
    }
  }
  return count * hx * hy;
}

// Cells per axis of the component level's grid: 400 in 2-D, VolumeGridCells(n) otherwise.
int ComponentGridCells(int n);

int best_round(const RoaProblem& p) {
  for (size_t i = 0; i < p.fit_round_reports.size(); ++i)
    if (p.fit_round_reports[i].kept) return static_cast<int>(i);
  return 0;
}

// Alternation between the fit and its level (roa.fit.rounds): each round finds c* of the current
// fit, simulates `boundary_samples` states drawn uniformly in the band |V - c*| <= band c* of the
// domain box and a quarter as many around the minimizer (the point with Vdot >= 0 that limits the
// level), adds them to the training data and refits from the current L. The fit whose {V < c*}
// has the largest area (2-D; else the largest c*, relative to the round's) is kept.
void FitRounds(RoaProblem& p, FitData& data, const FitDataOptions& fd, const Eigen::MatrixXd& P0,
               const std::vector<double>& lo, const std::vector<double>& hi) {
  const int n = p.field->dim();
  const RoaSpec& S = p.spec;
  LyapunovFitResult cur = std::move(*p.fit);
  std::optional<LyapunovFitResult> best;
  // region: component — the level of a fit is the sampled level of the origin's component
  // (valleys of V elsewhere do not cap it), found on the grid instead of by the optimizers.
  const bool component = S.certificate.region == "component";
  auto level_of = [&](const LyapunovCandidate& V) {
    if (!component) return FindLevelSet(*p.field, V, S.level_set);
    const ComponentLevel cl = FindComponentLevel(V, *p.field, lo, hi, ComponentGridCells(n),
                                                 S.level_set.r_min, S.fit.threads);
    LevelSetResult l;
    if (cl.found) {
      l.status = LevelSetStatus::kOk;
      l.c_star = cl.c;
      l.minimizer = cl.point;
    }
    return l;
  };
  for (int round = 0; round <= S.fit_rounds; ++round) {
    const LevelSetResult l = level_of(*cur.V);
    FitRoundReport rep;
    rep.c_star = l.c_star;
    rep.seconds_fit = cur.seconds;
    if (l.status == LevelSetStatus::kOk)
      rep.optimized_area = n == 2 ? ComponentArea(*cur.V, l.c_star, lo, hi) : l.c_star;
    if (!best || rep.optimized_area > p.fit_round_reports[best_round(p)].optimized_area) {
      for (auto& r : p.fit_round_reports) r.kept = false;
      rep.kept = true;
      best.emplace();
      LyapunovFitResult& b = *best;
      b = LyapunovFitResult{cur.success,
                            cur.message,
                            CloneFittedCandidate(*cur.V),
                            cur.monomials,
                            cur.L,
                            cur.delta,
                            cur.linear_solver,
                            cur.ceres_report,
                            cur.residuals,
                            cur.parameters,
                            cur.initial_cost,
                            cur.final_cost,
                            cur.seconds};
    }
    if (round == S.fit_rounds || l.status != LevelSetStatus::kOk) {
      p.fit_round_reports.push_back(rep);
      break;
    }
    // New initial states: the band around {V = c*} and the minimizer's neighbourhood.
    std::vector<Eigen::VectorXd> xs;
    const std::uint64_t seed = S.fit_seed + 0x2545f4914f6cdd1dULL * (round + 1);
    // Draw i is state i from SplitMix64(seed + i), kept when in the band; the draws are tested in
    // batches on fit.threads threads and taken in order (the same states as one by one).
    const long draws = 1000L * S.fit_boundary_samples, batch = 4096;
    for (long b = 0; static_cast<int>(xs.size()) < S.fit_boundary_samples && b < draws;
         b += batch) {
      const int count = static_cast<int>(std::min(batch, draws - b));
      std::vector<Eigen::VectorXd> draw(count);
      std::vector<char> in_band(count, 0);
      ParallelFor(count, S.fit.threads, [&](int q) {
        std::mt19937_64 rng(SplitMix64(seed + b + q));
        Eigen::VectorXd x(n);
        for (int j = 0; j < n; ++j)
          x[j] = std::uniform_real_distribution<double>(lo[j], hi[j])(rng);
        in_band[q] = std::abs(cur.V->Value(x) - l.c_star) <= S.fit_boundary_band * l.c_star;
        draw[q] = std::move(x);
      });
      for (int q = 0; q < count && static_cast<int>(xs.size()) < S.fit_boundary_samples; ++q)
        if (in_band[q]) xs.push_back(draw[q]);
    }
    std::mt19937_64 rng(SplitMix64(seed ^ 0x9e3779b97f4a7c15ULL));
    std::normal_distribution<double> N01;
    const double spread = 0.05 * l.minimizer.norm();
    for (int i = 0; i < S.fit_boundary_samples / 4; ++i) {
      Eigen::VectorXd x = l.minimizer;
      for (int j = 0; j < n; ++j) x[j] += spread * N01(rng);
      xs.push_back(x);
    }
    rep.states_added = static_cast<int>(xs.size());
    p.fit_round_reports.push_back(rep);
    AppendFitData(&data, SimulateFitData(*p.field, xs, fd));
    LyapunovFitResult next = FitLyapunov(*p.field, data, P0, S.fit, cur.L);
    if (!next.V) break;
    cur = std::move(next);
  }
  p.fit = std::move(best);
}

}  // namespace

RoaProblem BuildRoaProblem(const Scenario& s) {
  RoaProblem p;
  p.scenario = s;
  const YAML::Node roa = s.spec.roa;
  // Does the model have inputs? (A controlled plant has a closed loop.)
  p.loop = s.spec.plant.controlled;
  if (!p.loop) {
    p.model = s.plant;
    p.field = std::make_unique<ModelVectorField>(*p.model);
  } else {
    try {
      p.built = std::make_unique<BuiltLoop>(BuildLoop(s));
    } catch (const ScenarioError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(s.source + ": " + e.what());
    }
    // Reference time and horizon come from the roa section: peek before the full parse.
    double t_ref = 0;
    if (roa && roa["reference_time"]) t_ref = roa["reference_time"].as<double>(0.0);
    p.built->spec.reference = FrozenReference(s, p.built->spec.reference, t_ref);
    auto field = std::make_unique<SdreLoopField>(p.built->spec);
    if (!field->FindEquilibrium())
      throw std::runtime_error(
          s.source +
          ": the continuous-time SDRE loop has no equilibrium near the reference "
          "(Newton's method failed): the region of attraction has no centre");
    p.equilibrium = field->equilibrium();
    p.design_reference = field->DesignState(-field->equilibrium());
    p.field = std::move(field);
  }
  const int n = p.field->dim();
  p.names = p.field->coordinate_names();
  p.spec = ParseRoaSpec(roa, n, p.names, p.loop, s.source);
  if (p.loop && p.spec.horizon > 0) p.built->spec.simulation.t_final = p.spec.horizon;

  if (p.loop)
    p.oracle = std::make_unique<LoopOracle>(p.built->spec, static_cast<SdreLoopField&>(*p.field));
  else
    p.oracle = std::make_unique<AutonomousOracle>(*p.model, p.spec.autonomous);

  const std::string& kind = p.spec.candidate;
  if (kind == "lyapunov_equation" || kind == "fitted") {
    p.V = LyapunovEquationCandidate(*p.field, p.spec.Q);
  } else if (kind == "quadratic") {
    p.V = PolynomialLyapunov::Quadratic(p.spec.P);
  } else if (kind == "polynomial") {
    p.V = std::make_unique<PolynomialLyapunov>(n, p.spec.terms);
  } else if (kind == "sdre") {
    p.V = SdreCandidate(static_cast<SdreLoopField&>(*p.field));
  } else if (kind == "sdre_frozen") {
    p.V = FrozenSdreCandidate(static_cast<SdreLoopField&>(*p.field));
  } else if (kind == "sdc_lyapunov") {
    p.V = SdcLyapunovCandidate(*p.model, FirstFactorization(s, *p.model), p.spec.Q);
  }
  if (kind == "fitted") {
    std::vector<Eigen::VectorXd> train, held;
    FitDataOptions fd = p.spec.fit_data;
    fd.threads = p.spec.fit.threads;
    if (p.spec.fit_sampling == "domain") {
      // Training states uniform in the domain box; non-converging ones kept as outside states.
      std::vector<double> lo, hi;
      DomainBox(p.spec.level_set, n, &lo, &hi);
      train = UniformInBox(lo, hi, p.spec.fit_samples, p.spec.fit_seed);
      held =
          UniformInBox(lo, hi, p.spec.fit_held_out, p.spec.fit_seed + 0x5bd1e995ULL * 1000003ULL);
      fd.keep_outside = true;
      fd.box_lower = lo;
      fd.box_upper = hi;
    } else {
      // Training region: {V0 <= factor c0*} of the Lyapunov-equation candidate V0.
      const LevelSetResult l0 = FindLevelSet(*p.field, *p.V, p.spec.level_set);
      if (l0.status != LevelSetStatus::kOk)
        throw std::runtime_error(s.source +
                                 ": fit: no level set of the Lyapunov-equation candidate "
                                 "to seed the training region (" +
                                 l0.message + ")");
      p.fit_seed_c_star = l0.c_star;
      const double c_train = p.spec.fit_region_factor * l0.c_star;
      SublevelSamplingOptions so = p.spec.validation.sampling;
      train = SampleSublevelSet(*p.V, c_train, p.spec.fit_samples, p.spec.fit_seed, so);
      held = SampleSublevelSet(*p.V, c_train, p.spec.fit_held_out,
                               p.spec.fit_seed + 0x5bd1e995ULL * 1000003ULL, so);
    }
    FitData data = SimulateFitData(*p.field, train, fd);
    const FitData held_data = SimulateFitData(*p.field, held, fd);
    const Eigen::MatrixXd P0 = *p.V->quadratic_form();
    p.fit_seed_P = P0;
    p.fit = FitLyapunov(*p.field, data, P0, p.spec.fit);
    if (!p.fit->V) throw std::runtime_error(s.source + ": fit: " + p.fit->message);
    if (p.spec.fit_rounds > 0) {
      std::vector<double> lo, hi;
      DomainBox(p.spec.level_set, n, &lo, &hi);
      FitRounds(p, data, fd, P0, lo, hi);
      if (!p.fit->V) throw std::runtime_error(s.source + ": fit: " + p.fit->message);
    }
    p.fit_train = CheckFit(*p.fit->V, *p.field, data.decrease_states, p.spec.fit.decrease_rate);
    p.fit_held_out =
        CheckFit(*p.fit->V, *p.field, held_data.decrease_states, p.spec.fit.decrease_rate);
    p.V = std::move(p.fit->V);
  }
  return p;
}

RegionBoundary ComputeRegionBoundary(const VectorField& g, double radius_limit) {
  RegionBoundary b;
  const int n = g.dim();
  if (n > 2) return b;
  auto reversed = [&](double, const Eigen::VectorXd& y, Eigen::VectorXd& dy) {
    if (!g.Eval(y, dy)) dy.setConstant(std::numeric_limits<double>::quiet_NaN());
    dy = -dy;
  };
  DormandPrince dp(n, {.rtol = 1e-10, .atol = 1e-12});
  if (n == 1) {
    for (double s : {-1.0, 1.0}) {
      Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 1e-2 * s);
      dp.Reset();
      if (!dp.Integrate(reversed, 0, 200, y) || !(std::abs(y[0]) < radius_limit)) return b;
      Eigen::VectorXd gy(1);
      if (!g.Eval(y, gy) || std::abs(gy[0]) > 1e-6) return b;
      b.points.push_back(y);
    }
    b.computed = true;
    b.method = "equilibria reached by the time-reversed flow from +-0.01";
    return b;
  }
  // Spiral out in reverse time onto the (reverse-stable) limit cycle.
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  y[0] = 1e-2;
  for (int k = 0; k < 200; ++k)
    if (!dp.Integrate(reversed, k, k + 1.0, y) || !(y.norm() < radius_limit)) return b;
  // One revolution: record until the orbit returns next to its start (after leaving it).
  const Eigen::VectorXd start = y;
  const double dt = 0.005;
  bool left = false;
  b.points.push_back(y);
  for (int k = 0; k < 20000; ++k) {
    if (!dp.Integrate(reversed, k * dt, (k + 1) * dt, y)) return {};
    b.points.push_back(y);
    const double d = (y - start).norm();
    if (d > 0.1 * start.norm()) left = true;
    if (left && d < 0.01 * start.norm()) {
      b.points.push_back(start);
      b.computed = true;
      b.method =
          "stable limit cycle of the time-reversed field (integrated 200 s from x = (0.01, 0), "
          "then one revolution)";
      return b;
    }
  }
  return {};
}

namespace {

// The area of {x0 in the box : the simulated trajectory from x0 converges} by an N x N grid of
// cell centres (AutonomousOracle: converged when |x| <= converge_radius within the horizon).
double GridRegionArea(const RoaProblem& p, int N, const std::vector<double>& lo,
                      const std::vector<double>& hi) {
  const double hx = (hi[0] - lo[0]) / N, hy = (hi[1] - lo[1]) / N;
  std::vector<char> ok(N * N, 0);
  ParallelFor(N, p.spec.validation.threads, [&](int i) {
    for (int j = 0; j < N; ++j)
      ok[i * N + j] =
          p.oracle->Run(Eigen::Vector2d(lo[0] + (i + 0.5) * hx, lo[1] + (j + 0.5) * hy)).converged;
  });
  long count = 0;
  for (char c : ok) count += c;
  return count * hx * hy;
}

}  // namespace

SampledVolume SampleRegionVolume(const ConvergenceOracle& oracle, const std::vector<double>& lo,
                                 const std::vector<double>& hi, int samples, std::uint64_t seed,
                                 int threads) {
  SampledVolume s;
  s.seed = seed;
  if (samples <= 0) return s;
  const size_t n = lo.size();
  std::vector<char> ok(samples, 0);
  ParallelFor(samples, threads, [&](int i) {
    std::mt19937_64 rng(SplitMix64(seed + static_cast<std::uint64_t>(i)));
    Eigen::VectorXd x(n);
    for (size_t k = 0; k < n; ++k) x[k] = std::uniform_real_distribution<double>(lo[k], hi[k])(rng);
    ok[i] = oracle.Run(x).converged;
  });
  double box = 1;
  for (size_t k = 0; k < n; ++k) box *= hi[k] - lo[k];
  for (char c : ok) s.converged += c;
  s.samples = samples;
  const double f = static_cast<double>(s.converged) / samples;
  s.volume = box * f;
  s.standard_error = box * std::sqrt(f * (1 - f) / samples);
  return s;
}

namespace {

/// The grid count of SublevelComponentVolume on one box, with the component's index range per
/// axis (first > last when empty).
struct GridCount {
  double volume = 0;
  std::vector<int> first, last;
  bool empty() const { return volume == 0; }
};

GridCount CountComponent(const LyapunovCandidate& V, double c, const std::vector<double>& lo,
                         const std::vector<double>& hi, int N, const BoxIndex* within) {
  const int n = static_cast<int>(lo.size());
  GridCount g;
  g.first.assign(n, N);
  g.last.assign(n, -1);
  std::vector<double> h(n);
  std::vector<long> stride(n);
  long cells = 1;
  double cell_volume = 1;
  for (int k = 0; k < n; ++k) {
    h[k] = (hi[k] - lo[k]) / N;
    cell_volume *= h[k];
    stride[k] = cells;
    cells *= N;
  }
  Eigen::VectorXd x(n);
  auto inside = [&](long index) {
    for (int k = 0; k < n; ++k) x[k] = lo[k] + ((index / stride[k]) % N + 0.5) * h[k];
    return V.Value(x) < c &&
           (!within || within->Contains(std::vector<double>(x.data(), x.data() + n)));
  };
  long origin = 0;
  for (int k = 0; k < n; ++k)
    origin += std::clamp(static_cast<int>(-lo[k] / h[k]), 0, N - 1) * stride[k];
  if (!inside(origin)) return g;
  std::vector<char> seen(cells, 0);
  std::vector<long> stack = {origin};
  seen[origin] = 1;
  long count = 0;
  while (!stack.empty()) {
    const long i = stack.back();
    stack.pop_back();
    ++count;
    for (int k = 0; k < n; ++k) {
      const int coordinate = static_cast<int>((i / stride[k]) % N);
      g.first[k] = std::min(g.first[k], coordinate);
      g.last[k] = std::max(g.last[k], coordinate);
      for (const int step : {-1, 1}) {
        if (coordinate + step < 0 || coordinate + step >= N) continue;
        const long j = i + step * stride[k];
        if (seen[j]) continue;
        seen[j] = 1;
        if (inside(j)) stack.push_back(j);
      }
    }
  }
  g.volume = count * cell_volume;
  return g;
}

}  // namespace

double SublevelComponentVolume(const LyapunovCandidate& V, double c, const std::vector<double>& lo,
                               const std::vector<double>& hi, int cells_per_axis,
                               const BoxIndex* within) {
  const int n = static_cast<int>(lo.size()), N = cells_per_axis;
  GridCount g = CountComponent(V, c, lo, hi, N, within);
  // A set much smaller than the box gets few cells: recount on its bounding box (one cell of
  // margin) while that is smaller, and only while the recounted component stays off the faces of
  // that box inside the domain (touching one, the margin missed part of the set).
  std::vector<double> a = lo, b = hi;
  for (int round = 0; round < 3 && !g.empty(); ++round) {
    std::vector<double> a2(n), b2(n);
    bool smaller = false;
    for (int k = 0; k < n; ++k) {
      const double h = (b[k] - a[k]) / N;
      a2[k] = std::max(lo[k], a[k] + (g.first[k] - 1) * h);
      b2[k] = std::min(hi[k], a[k] + (g.last[k] + 2) * h);
      smaller = smaller || b2[k] - a2[k] < 0.75 * (b[k] - a[k]);
    }
    if (!smaller) break;
    const GridCount f = CountComponent(V, c, a2, b2, N, within);
    bool touches = f.empty();
    for (int k = 0; k < n && !touches; ++k)
      touches = (f.first[k] == 0 && a2[k] > lo[k]) || (f.last[k] == N - 1 && b2[k] < hi[k]);
    if (touches) break;
    g = f;
    a = a2;
    b = b2;
  }
  return g.volume;
}

int VolumeGridCells(int n) {
  int N = 1;
  while (std::pow(N + 1.0, n) <= 2097152.0) ++N;
  return N;
}

namespace {
int ComponentGridCells(int n) { return n <= 2 ? 400 : VolumeGridCells(n); }
}  // namespace

ComponentLevel FindComponentLevel(const LyapunovCandidate& V, const VectorField& g,
                                  const std::vector<double>& lo, const std::vector<double>& hi,
                                  int cells_per_axis, double r_min, int threads) {
  const int n = static_cast<int>(lo.size()), N = cells_per_axis;
  ComponentLevel r;
  r.cells_per_axis = N;
  r.lo = lo;
  r.hi = hi;
  std::vector<double> h(n);
  std::vector<long> stride(n);
  long cells = 1;
  for (int k = 0; k < n; ++k) {
    h[k] = (hi[k] - lo[k]) / N;
    stride[k] = cells;
    cells *= N;
  }
  auto centre = [&](long index) {
    Eigen::VectorXd x(n);
    for (int k = 0; k < n; ++k) x[k] = lo[k] + ((index / stride[k]) % N + 0.5) * h[k];
    return x;
  };
  long origin = 0;
  for (int k = 0; k < n; ++k)
    origin += std::clamp(static_cast<int>(-lo[k] / h[k]), 0, N - 1) * stride[k];
  // V at every cell centre (the flood reaches every cell), in slabs on `threads` threads.
  std::vector<double> value(cells);
  const long slab = std::max<long>(1, cells / 64);
  ParallelFor(static_cast<int>((cells + slab - 1) / slab), threads, [&](int b) {
    for (long i = b * slab; i < std::min(cells, (b + 1) * slab); ++i) value[i] = V.Value(centre(i));
  });
  // Minimax flood (Dijkstra on the largest V along the path) over every cell.
  using Item = std::pair<double, long>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  r.join.assign(cells, std::numeric_limits<double>::infinity());
  std::vector<char> seen(cells, 0);
  seen[origin] = 1;
  queue.push({value[origin], origin});
  while (!queue.empty()) {
    const auto [key, i] = queue.top();
    queue.pop();
    r.join[i] = key;
    if (!r.found) {
      const Eigen::VectorXd x = centre(i);
      bool edge = false;
      for (int k = 0; k < n; ++k) {
        const int q = static_cast<int>((i / stride[k]) % N);
        edge = edge || q == 0 || q == N - 1;
      }
      if (edge || (x.norm() > r_min && !(LyapunovDerivative(V, g, x) < 0))) {
        r.found = std::isfinite(key);
        r.c = key;
        r.point = x;
        r.stop = edge ? "domain boundary" : "Vdot >= 0";
      }
    }
    for (int k = 0; k < n; ++k) {
      const int q = static_cast<int>((i / stride[k]) % N);
      for (const int step : {-1, 1}) {
        if (q + step < 0 || q + step >= N) continue;
        const long j = i + step * stride[k];
        if (seen[j]) continue;
        seen[j] = 1;
        const double v = value[j];
        queue.push({std::max(key, std::isnan(v) ? std::numeric_limits<double>::infinity() : v), j});
      }
    }
  }
  return r;
}

double ComponentLevel::JoinAt(const std::vector<double>& x) const {
  const int n = static_cast<int>(lo.size()), N = cells_per_axis;
  long index = 0, stride = 1;
  for (int k = 0; k < n; ++k) {
    if (!(x[k] >= lo[k] && x[k] <= hi[k])) return std::numeric_limits<double>::infinity();
    const int q = std::clamp(static_cast<int>((x[k] - lo[k]) / (hi[k] - lo[k]) * N), 0, N - 1);
    index += q * stride;
    stride *= N;
  }
  return join.empty() ? std::numeric_limits<double>::infinity() : join[index];
}

RoaCertificate CertifyProblem(const RoaProblem& p, double c_upper,
                              const CertificateProgress& progress, const JoinLevel& join) {
  RoaCertificate c;
  if (!p.spec.certificate.enabled) {
    c.reason = "disabled (roa.certificate.enabled: false)";
    return c;
  }
  std::string why;
  const auto g = MakeIntervalField(*p.field, &why);
  const auto* poly = dynamic_cast<const PolynomialLyapunov*>(p.V.get());
  const auto* lifted = dynamic_cast<const LiftedPolynomialLyapunov*>(p.V.get());
  if (g && !poly && !lifted)
    why = "V (" + p.V->kind() + ") is not a polynomial: it has no interval extension here";
  if (!g || (!poly && !lifted)) {
    c.reason = why;
    return c;
  }
  std::unique_ptr<IntervalCandidate> vi;
  if (poly)
    vi = std::make_unique<PolynomialIntervalCandidate>(*poly);
  else
    vi = std::make_unique<LiftedIntervalCandidate>(*lifted);
  std::vector<double> lo, hi;
  DomainBox(p.spec.level_set, p.field->dim(), &lo, &hi);
  Box domain;
  for (size_t i = 0; i < lo.size(); ++i) domain.emplace_back(lo[i], hi[i]);
  return CertifyRegion(*g, *vi, c_upper, domain, p.spec.certificate, progress, join);
}

RoaReport RunRoa(RoaProblem& p, const std::function<void(int, int)>& progress,
                 const CertificateProgress& certificate_progress,
                 const std::function<void(const LevelSetResult&)>& on_level) {
  const auto t0 = std::chrono::steady_clock::now();
  RoaReport r;
  r.level = FindLevelSet(*p.field, *p.V, p.spec.level_set);
  if (on_level) on_level(r.level);
  double c_upper = r.level.status == LevelSetStatus::kOk ? r.level.c_star : NAN;
  if (p.spec.certificate.region == "component" && !p.loop) {
    const int n = p.field->dim();
    std::vector<double> lo, hi;
    DomainBox(p.spec.level_set, n, &lo, &hi);
    r.component_level = FindComponentLevel(*p.V, *p.field, lo, hi, ComponentGridCells(n),
                                           p.spec.level_set.r_min, p.spec.certificate.threads);
    const ComponentLevel& cl = r.component_level;
    // The optimized c* bounds the component's level too when its minimizer joins the origin's
    // component (on the grid, its cell within 1 % of c*): then it is the tighter upper end.
    const bool joined =
        r.level.status == LevelSetStatus::kOk && r.level.minimizer.size() == n &&
        cl.JoinAt(std::vector<double>(r.level.minimizer.data(), r.level.minimizer.data() + n)) <=
            1.01 * r.level.c_star;
    c_upper = cl.found ? (joined ? std::min(cl.c, r.level.c_star) : cl.c) : NAN;
  }
  const ComponentLevel* cl = r.component_level.join.empty() ? nullptr : &r.component_level;
  r.certificate = CertifyProblem(
      p, c_upper, certificate_progress,
      cl ? JoinLevel([cl](const std::vector<double>& x) { return cl->JoinAt(x); }) : JoinLevel());
  std::unique_ptr<BoxIndex> within;
  if (!r.certificate.component.empty()) {
    std::vector<double> lo, hi;
    DomainBox(p.spec.level_set, p.field->dim(), &lo, &hi);
    Box domain;
    for (size_t i = 0; i < lo.size(); ++i) domain.emplace_back(lo[i], hi[i]);
    within = std::make_unique<BoxIndex>(domain, r.certificate.component);
  }
  if (p.spec.validate) {
    const bool have_level = std::isfinite(r.level.c_star) && r.level.c_star > 0;
    if (have_level || p.spec.validation.c_upper > 0) {
      r.validated_ran = true;
      r.validation = ValidateRegion(*p.oracle, *p.V, r.level.c_star, p.spec.validation, progress);
    }
  }
  if (!p.loop) {
    const auto& L = p.spec.level_set;
    double radius = L.default_domain_radius;
    for (size_t i = 0; i < L.domain_lower.size(); ++i)
      radius = std::max({radius, -L.domain_lower[i], L.domain_upper[i]});
    r.boundary = ComputeRegionBoundary(*p.field, 10 * radius);
  }
  if (p.field->dim() == 2) {
    std::vector<double> lo, hi;
    DomainBox(p.spec.level_set, 2, &lo, &hi);
    if (std::isfinite(r.level.c_star))
      r.optimized_area = ComponentArea(*p.V, r.level.c_star, lo, hi);
    if (r.certificate.ran && r.certificate.certified_c > 0)
      r.certified_area = ComponentArea(*p.V, r.certificate.certified_c, lo, hi, within.get());
    if (!r.boundary.computed && !p.loop && p.spec.true_region_grid > 0) {
      const int N = p.spec.true_region_grid;
      r.boundary_area = GridRegionArea(p, N, lo, hi);
      r.boundary.method = "simulation grid of " + std::to_string(N) + " x " + std::to_string(N) +
                          " initial states in the domain box (area of those that converge)";
    }
    if (r.boundary.computed && r.boundary.points.size() > 2) {
      double a = 0;
      const auto& q = r.boundary.points;
      for (size_t k = 0; k + 1 < q.size(); ++k) a += q[k][0] * q[k + 1][1] - q[k + 1][0] * q[k][1];
      r.boundary_area = 0.5 * std::abs(a);
    }
  }
  if (p.field->dim() >= 3 && !p.loop) {
    const int n = p.field->dim();
    std::vector<double> lo, hi;
    DomainBox(p.spec.level_set, n, &lo, &hi);
    const int N = VolumeGridCells(n);
    if (std::isfinite(r.level.c_star))
      r.optimized_area = SublevelComponentVolume(*p.V, r.level.c_star, lo, hi, N);
    if (r.certificate.ran && r.certificate.certified_c > 0)
      r.certified_area =
          SublevelComponentVolume(*p.V, r.certificate.certified_c, lo, hi, N, within.get());
    if (p.spec.true_region_samples > 0) {
      r.true_region_sampled =
          SampleRegionVolume(*p.oracle, lo, hi, p.spec.true_region_samples, p.spec.true_region_seed,
                             p.spec.validation.threads);
      r.boundary_area = r.true_region_sampled.volume;
      r.boundary.method = std::to_string(p.spec.true_region_samples) +
                          " initial states drawn uniformly in the domain box (seed " +
                          std::to_string(p.spec.true_region_seed) +
                          "), each simulated: volume of those that converge, with its binomial "
                          "standard error";
    }
  }
  r.seconds = Seconds(t0);
  return r;
}

}  // namespace etsdre
