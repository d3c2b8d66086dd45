// The warm-started per-sample structured Riccati solve never touches the heap.
//
// Two nets: (1) EIGEN_RUNTIME_NO_MALLOC with set_is_malloc_allowed(false) aborts on any Eigen heap
// allocation compiled in this file (eigen_assert is redefined so it also fires in Release);
// (2) malloc, calloc, realloc, the aligned allocators and operator new are replaced here and
// counted, which also covers the library (compiled without EIGEN_RUNTIME_NO_MALLOC), libstdc++
// and LAPACK.
#define EIGEN_RUNTIME_NO_MALLOC
#include <cstdio>
#include <cstdlib>
#define eigen_assert(x)                                         \
  do {                                                          \
    if (!(x)) {                                                 \
      std::fprintf(stderr, "Eigen assertion failed: %s\n", #x); \
      std::abort();                                             \
    }                                                           \
  } while (false)

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <new>
#include <vector>

#include "alloc_hooks.h"
#include "etsdre/synthesis/riccati/tracking_riccati.h"
#include "riccati_test_problems.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_mallocs{0}, g_news{0};
inline void Count() {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1);
}
}  // namespace

#if ETSDRE_ALLOC_HOOKS
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

extern "C" {
void* malloc(std::size_t n) {
  Count();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  Count();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  Count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) {
  Count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  Count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) {
  Count();
  *p = __libc_memalign(a, n);
  return *p ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_news.fetch_add(1);
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif  // ETSDRE_ALLOC_HOOKS

namespace etsdre {
namespace {

/// Counts allocations while it lives; with `eigen_net` Eigen's heap is forbidden too.
struct Window {
  explicit Window(bool eigen_net = true) {
    g_mallocs = 0;
    g_news = 0;
    Eigen::internal::set_is_malloc_allowed(!eigen_net);
    g_counting = true;
  }
  ~Window() {
    g_counting = false;
    Eigen::internal::set_is_malloc_allowed(true);
  }
};

/// Runs `steps` warm solves along a precomputed random walk; returns how many were ok on the
/// warm Newton path (no fallback). Allocation counts are in g_mallocs / g_news.
int WarmSequence(const GameRiccatiOptions& o, double gamma, int q, int steps) {
  testing::TrackingProblem t = testing::RovLikeProblem(12, gamma);
  if (q == 0) t.B2a.resize(5, 0);
  std::mt19937_64 rng(5);
  std::vector<Eigen::MatrixXd> Aa;
  for (int k = 0; k < steps; ++k) {
    testing::RandomWalkStep(&t, rng);
    Aa.push_back(t.Aa);
  }
  TrackingRiccatiSolver solver(5, 4, 1, q, o);
  if (!solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, gamma).ok()) return -1;  // cold
  int good = 0;
  {
    const Window w;
    for (int k = 0; k < steps; ++k) {
      const GameRiccatiSummary& s =
          solver.Solve(Aa[k], t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, gamma);
      good += s.ok() && !s.fell_back;
    }
  }
  return good;
}

TEST(riccati_alloc, CounterSeesAllocations) {
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  {
    const Window w;
    void* p = std::malloc(16);
    std::free(p);
  }
  EXPECT_EQ(g_mallocs.load(), 1);
}

TEST(riccati_alloc, CounterSeesLibraryAllocations) {
  // The cold solve (Schur path: LAPACK workspaces, Eigen temporaries) does allocate, inside the
  // library: the replaced malloc must see it, or the tests below would prove nothing. Without
  // Eigen's net: where this file's Eigen allocator (compiled with EIGEN_RUNTIME_NO_MALLOC) is not
  // inlined, the dynamic linker binds the library's calls to it, and an expected allocation
  // would abort (a plain -O1 build of this file does that).
  const testing::TrackingProblem t = testing::RovLikeProblem(12);
  TrackingRiccatiSolver solver(5, 4, 1, 2);
  bool ok = false;
  {
    const Window w(/*eigen_net=*/false);
    ok = solver.Solve(t.Aa, t.Aad, t.Ad, t.B1a, t.B2a, t.Qa, t.R, t.gamma).ok();
  }
  EXPECT_TRUE(ok);
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  EXPECT_GT(g_mallocs.load(), 0);
}

TEST(riccati_alloc, WarmStructuredGameSolveIsAllocationFree) {
  EXPECT_EQ(WarmSequence({}, 40.0, 2, 200), 200);
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  EXPECT_EQ(g_mallocs.load(), 0);
  EXPECT_EQ(g_news.load(), 0);
}

TEST(riccati_alloc, WarmStructuredLqrSolveIsAllocationFree) {
  EXPECT_EQ(WarmSequence({}, INFINITY, 0, 100), 100);
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  EXPECT_EQ(g_mallocs.load(), 0);
  EXPECT_EQ(g_news.load(), 0);
}

TEST(riccati_alloc, WarmSolveWithoutP22IsAllocationFree) {
  GameRiccatiOptions o;
  o.compute_p22 = false;
  EXPECT_EQ(WarmSequence(o, 40.0, 2, 100), 100);
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  EXPECT_EQ(g_mallocs.load(), 0);
}

TEST(riccati_alloc, DynamicSizeCoreIsAllocationFree) {
  GameRiccatiOptions o;
  o.fixed_size_kernels = false;  // what na > 8 or nd > 8 run
  EXPECT_EQ(WarmSequence(o, 40.0, 2, 100), 100);
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  EXPECT_EQ(g_mallocs.load(), 0);
  EXPECT_EQ(g_news.load(), 0);
}

TEST(riccati_alloc, BartelsStewartPathIsAllocationFree) {
  GameRiccatiOptions o;
  o.linear_equation.kronecker_max_unknowns = 0;  // LAPACK dgees + dtrsyl
  EXPECT_EQ(WarmSequence(o, 40.0, 2, 50), 50);
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  EXPECT_EQ(g_mallocs.load(), 0);
  EXPECT_EQ(g_news.load(), 0);
}

}  // namespace
}  // namespace etsdre
