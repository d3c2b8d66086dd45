#include "etsdre/verify/roa/roa_validation.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>

#include "etsdre/synthesis/common/batch.h"
#include "etsdre/synthesis/common/random.h"
#include "etsdre/synthesis/simulation/integrator.h"
#include "etsdre/verify/roa/level_set.h"
#include "etsdre/verify/roa/sdre_loop_field.h"

namespace etsdre {

const char* ToString(LevelPhase p) {
  switch (p) {
    case LevelPhase::kCStar:
      return "c_star";
    case LevelPhase::kBisection:
      return "bisection";
    case LevelPhase::kConfirmation:
      return "confirmation";
    case LevelPhase::kNone:
      break;
  }
  return "";
}
namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::VectorXd UnitBall(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Eigen::VectorXd d(n);
  double norm = 0;
  do {
    for (int i = 0; i < n; ++i) d[i] = N(rng);
    norm = d.norm();
  } while (norm < 1e-12);
  return d / norm * std::pow(U(rng), 1.0 / n);
}

bool InDomain(const Eigen::VectorXd& x, const SublevelSamplingOptions& o) {
  for (size_t i = 0; i < o.domain_lower.size(); ++i)
    if (x[i] < o.domain_lower[i] || x[i] > o.domain_upper[i]) return false;
  return true;
}

std::string Sci(double v, int digits = 3) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

}  // namespace

// ---- oracles ------------------------------------------------------------------------------

TrialOutcome AutonomousOracle::Run(const VecRef& x0) const {
  const int n = model_.num_states();
  DormandPrince dp(n, {.rtol = options_.rtol, .atol = options_.atol});
  Eigen::VectorXd x = x0;
  auto rhs = [&](double, const Eigen::VectorXd& y, Eigen::VectorXd& dy) { model_.Drift(y, dy); };
  const double chunk = std::min(1.0, options_.horizon);
  for (double t = 0; t < options_.horizon; t += chunk) {
    if (x.norm() <= options_.converge_radius) return {true, "converged"};
    if (!dp.Integrate(rhs, t, std::min(t + chunk, options_.horizon), x) ||
        !(x.norm() < options_.divergence_radius))
      return {false, "diverged"};
  }
  if (x.norm() <= options_.converge_radius) return {true, "converged"};
  return {false, "not_converged"};
}

std::string AutonomousOracle::description() const {
  return "xdot = f(x) integrated by Dormand-Prince (rtol " + Sci(options_.rtol) + ") for " +
         Sci(options_.horizon) + " s; converged when |x| <= " + Sci(options_.converge_radius) +
         ", diverged when |x| >= " + Sci(options_.divergence_radius);
}

LoopOracle::LoopOracle(const LoopSpec& base, const SdreLoopField& field)
    : base_(base), field_(field) {
  base_.simulation.record_trajectory = false;
  base_.simulation.output_dt = 0;
}

int LoopOracle::dim() const { return field_.dim(); }

LoopSpec LoopOracle::SpecFor(const VecRef& x0) const {
  LoopSpec s = base_;
  const Eigen::VectorXd xi = field_.DesignState(x0);
  const int n = field_.plant_states();
  s.x0 = xi.head(n);
  if (s.augment_input) s.u0 = xi.tail(xi.size() - n);
  return s;
}

TrialOutcome LoopOracle::Run(const VecRef& x0) const {
  const RunResult r = RunClosedLoop(SpecFor(x0));
  if (r.status != RunStatus::kOk) return {false, ToString(r.status)};
  return {r.tracked_at_end, r.tracked_at_end ? "converged" : "not_converged"};
}

std::string LoopOracle::description() const {
  const SimulationOptions& s = base_.simulation;
  return std::string("the sampled-data ") +
         (base_.controller.trigger == TriggerMode::kEvent ? "event-triggered" : "periodic") +
         " SDRE loop (RunClosedLoop, T = " + Sci(s.sampling_time) +
         " s, sigma = " + Sci(base_.controller.sigma) + ", input saturation included) for " +
         Sci(s.t_final) + " s; converged = status ok and every tracked state within " +
         Sci(s.tracking_band) + " of its reference over the last " + Sci(s.tracking_window) + " s";
}

// ---- sampling -----------------------------------------------------------------------------

std::vector<Eigen::VectorXd> SampleSublevelSet(const LyapunovCandidate& V, double c, int count,
                                               std::uint64_t seed,
                                               const SublevelSamplingOptions& o) {
  const int n = V.dim();
  if (!(c > 0) || !std::isfinite(c))
    throw std::invalid_argument("SampleSublevelSet: c must be positive and finite");
  std::vector<Eigen::VectorXd> out(count);
  const Eigen::MatrixXd* P = V.quadratic_form();
  if (P) {
    // x = L^-T y with P = L L^T and y uniform in the ball of radius sqrt(c).
    Eigen::LLT<Eigen::MatrixXd> llt(*P);
    if (llt.info() != Eigen::Success)
      throw std::runtime_error("SampleSublevelSet: the quadratic form is not positive definite");
    const Eigen::MatrixXd LT = llt.matrixU();
    for (int i = 0; i < count; ++i) {
      std::mt19937_64 rng(SplitMix64(seed + i));
      for (int a = 0;; ++a) {
        if (a >= o.max_attempts)
          throw std::runtime_error("SampleSublevelSet: the domain excludes the sublevel set");
        Eigen::VectorXd x =
            LT.triangularView<Eigen::Upper>().solve(std::sqrt(c) * UnitBall(n, rng));
        if (InDomain(x, o)) {
          out[i] = std::move(x);
          break;
        }
      }
    }
    return out;
  }
  // Bounding box from the level radius along many directions.
  Eigen::VectorXd half = Eigen::VectorXd::Zero(n);
  std::mt19937_64 brng(SplitMix64(seed ^ 0x9e3779b97f4a7c15ULL));
  std::normal_distribution<double> N(0.0, 1.0);
  for (int k = 0; k < o.bounding_directions + 2 * n; ++k) {
    Eigen::VectorXd d(n);
    if (k < 2 * n) {
      d.setZero();
      d[k / 2] = k % 2 ? -1 : 1;
    } else {
      for (int i = 0; i < n; ++i) d[i] = N(brng);
      d.normalize();
    }
    const double r = LevelRadius(V, d, c, o.max_radius);
    if (!std::isfinite(r))
      throw std::runtime_error("SampleSublevelSet: the sublevel set {V <= " + Sci(c) +
                               "} reaches the search radius (unbounded?)");
    half = half.cwiseMax((r * d).cwiseAbs());
  }
  half *= 1.0 + o.bounding_margin;
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int i = 0; i < count; ++i) {
    std::mt19937_64 rng(SplitMix64(seed + i));
    for (int a = 0;; ++a) {
      if (a >= o.max_attempts)
        throw std::runtime_error("SampleSublevelSet: rejection sampling found no point");
      Eigen::VectorXd x(n);
      for (int j = 0; j < n; ++j) x[j] = half[j] * U(rng);
      if (V.Value(x) <= c && InDomain(x, o)) {
        out[i] = std::move(x);
        break;
      }
    }
  }
  return out;
}

// ---- validation ---------------------------------------------------------------------------

bool RoaValidationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& w) {
    if (error) *error = w;
    return false;
  };
  if (samples_at_c_star < 0) return fail("samples_at_c_star: expected >= 0");
  if (samples_per_level < 1) return fail("samples_per_level: expected >= 1");
  if (bisection_steps < 0) return fail("bisection_steps: expected >= 0");
  if (!(c_upper_factor > 1)) return fail("c_upper_factor: expected > 1");
  if (!(c_upper >= 0)) return fail("c_upper: expected >= 0");
  if (final_samples < 1) return fail("final_samples: expected >= 1");
  if (max_confirmations < 1) return fail("max_confirmations: expected >= 1");
  if (!(confirmation_shrink > 0 && confirmation_shrink < 1))
    return fail("confirmation_shrink: expected a number in (0, 1)");
  if (!(confidence > 0 && confidence < 1)) return fail("confidence: expected a number in (0, 1)");
  return true;
}

double ZeroFailureBound(int runs, double confidence) {
  if (runs <= 0) return 1.0;
  return 1.0 - std::pow(1.0 - confidence, 1.0 / runs);
}

LevelTrial TestLevel(const ConvergenceOracle& oracle, const LyapunovCandidate& V, double c,
                     int count, std::uint64_t seed, const RoaValidationOptions& o,
                     std::vector<Eigen::VectorXd>* states, std::vector<char>* converged,
                     const std::function<void(int, int)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  LevelTrial t;
  t.c = c;
  const std::vector<Eigen::VectorXd> xs = SampleSublevelSet(V, c, count, seed, o.sampling);
  std::vector<char> ok(count, 0);
  Batch b;
  b.name = "roa.samples";
  b.size = count;
  b.threads = o.threads;
  b.shardable = true;  // the first level a command tests is the one `--shard` slices
  b.progress = progress;
  b.run = [&](int i) { ok[i] = oracle.Run(xs[i]).converged ? 1 : 0; };
  b.save = [&](int i, ByteWriter& w) { w.Put(ok[i]); };
  b.load = [&](int i, ByteReader& r) { r.Get(ok[i]); };
  RunBatch(b);
  t.samples = count;
  t.converged = static_cast<int>(std::count(ok.begin(), ok.end(), 1));
  t.failures = count - t.converged;
  if (states) states->insert(states->end(), xs.begin(), xs.end());
  if (converged) converged->insert(converged->end(), ok.begin(), ok.end());
  t.seconds = Seconds(t0);
  return t;
}

RoaValidationResult ValidateRegion(const ConvergenceOracle& oracle, const LyapunovCandidate& V,
                                   double c_star, const RoaValidationOptions& o,
                                   const std::function<void(int, int)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  if (!o.IsValid(&err)) throw std::invalid_argument("RoaValidationOptions: " + err);
  if (oracle.dim() != V.dim())
    throw std::invalid_argument("ValidateRegion: the oracle and V have different dimensions");
  const bool have_c_star = std::isfinite(c_star) && c_star > 0;
  const double c_top = o.c_upper > 0 ? o.c_upper : (have_c_star ? o.c_upper_factor * c_star : 0);
  if (!(c_top > 0))
    throw std::invalid_argument(
        "ValidateRegion: no analytic c* is available: give the bisection's upper end c_upper");
  RoaValidationResult res;
  res.confidence = o.confidence;
  std::uint64_t seed = SplitMix64(o.seed);
  auto next_seed = [&] { return seed = SplitMix64(seed + 0x632be59bd9b4e019ULL); };

  // Levels that contain a known failing state are rejected without new runs.
  auto known_inside = [&](double c) {
    int k = 0;
    for (const auto& x : res.failures) k += V.Value(x) <= c ? 1 : 0;
    return k;
  };
  auto run_level = [&](LevelPhase phase, double c, int count, bool keep) {
    LevelTrial t;
    t.c = c;
    t.known_failures_inside = known_inside(c);
    if (t.known_failures_inside == 0) {
      std::vector<Eigen::VectorXd> xs;
      std::vector<char> ok;
      t = TestLevel(oracle, V, c, count, next_seed(), o, &xs, &ok, progress);
      res.runs += count;
      for (size_t i = 0; i < xs.size(); ++i)
        if (!ok[i]) res.failures.push_back(xs[i]);
      if (keep) {
        res.final_states = std::move(xs);
        res.final_converged = std::move(ok);
      }
    }
    t.phase = phase;
    if (!t.passed() && !(res.c_rejected <= c)) res.c_rejected = c;
    res.levels.push_back(t);
    return t;
  };

  if (have_c_star && o.samples_at_c_star > 0) {
    res.c_star_checked = true;
    res.c_star_passed = run_level(LevelPhase::kCStar, c_star, o.samples_at_c_star, false).passed();
  }
  // Bisection on (lo, hi]: lo passed (or 0), hi failed.
  double lo = res.c_star_passed ? c_star : 0.0;
  double hi = c_top;
  auto bisect = [&] {
    for (int k = 0; k < o.bisection_steps; ++k) {
      const double mid = lo > 0 ? std::sqrt(lo * hi) : 0.5 * hi;
      if (run_level(LevelPhase::kBisection, mid, o.samples_per_level, false).passed())
        lo = mid;
      else
        hi = mid;
    }
  };
  if (run_level(LevelPhase::kBisection, hi, o.samples_per_level, false).passed())
    lo = hi;
  else
    bisect();
  // Confirmation at the largest passed level. A failure found here makes the upper end just
  // below the smallest failing V; the bisection then resumes below it and confirms again.
  auto below_failures = [&](double x) {
    double vmin = std::numeric_limits<double>::infinity();
    for (const auto& f : res.failures) vmin = std::min(vmin, V.Value(f));
    return std::min(x, o.confirmation_shrink * vmin);
  };
  for (int attempt = 0; attempt < o.max_confirmations; ++attempt) {
    const double c = below_failures(lo > 0 ? lo : 0.5 * hi);
    res.final = run_level(LevelPhase::kConfirmation, c, o.final_samples, true);
    if (res.final.passed()) break;
    hi = below_failures(c);
    // The largest level that passed below the new upper end (0 if none).
    lo = 0;
    for (const LevelTrial& t : res.levels)
      if (t.passed() && t.c < hi) lo = std::max(lo, t.c);
    bisect();
  }
  res.c_validated = res.final.passed() ? res.final.c : 0.0;
  res.failure_probability_bound =
      res.final.passed() ? ZeroFailureBound(res.final.samples, o.confidence) : 1.0;
  std::ostringstream s;
  if (res.final.passed()) {
    s << res.final.samples << " initial states drawn uniformly in {V <= " << Sci(res.c_validated, 6)
      << "} all converged: with " << Sci(100 * o.confidence) << " % confidence the probability "
      << "that a uniformly drawn initial state of this set fails is below "
      << Sci(res.failure_probability_bound) << " (1 - (1 - " << o.confidence << ")^(1/N), ~ 3/N). "
      << "This is a sampled statement about " << oracle.description() << ", not a proof.";
  } else {
    s << "no level without observed failures was confirmed (" << res.final.failures
      << " failures in the last confirmation run at c = " << Sci(res.final.c, 6) << ")";
  }
  res.statement = s.str();
  res.seconds = Seconds(t0);
  return res;
}

}  // namespace etsdre
