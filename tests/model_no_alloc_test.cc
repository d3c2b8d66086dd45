// Evaluations through the Model interface must not allocate (the controller calls them every
// sample). Two guards: Eigen's runtime check (EIGEN_RUNTIME_NO_MALLOC, Eigen code in this file)
// and a replaced global operator new that counts every C++ allocation in the process (std::vector,
// std::string, make_unique, ... in this file or in libetsdre_models).
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "alloc_hooks.h"
#include "etsdre/models/registry.h"
#include "etsdre/models/sdc_mixture.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if ETSDRE_ALLOC_HOOKS
// GCC cannot see that new and delete below are a matching replacement pair.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  ++g_allocations;
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif  // ETSDRE_ALLOC_HOOKS

namespace etsdre {
namespace {

/// Counts C++ allocations and forbids Eigen ones within its scope.
class NoAllocationScope {
 public:
  NoAllocationScope() : before_(g_allocations.load()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoAllocationScope() { Eigen::internal::set_is_malloc_allowed(true); }
  long allocations() const { return g_allocations.load() - before_; }

 private:
  long before_;
};

class model_no_alloc : public ::testing::TestWithParam<std::string> {};

TEST_P(model_no_alloc, EvaluationsThroughTheModelInterfaceDoNotAllocate) {
  const auto model = CreateModel(GetParam());
  const int n = model->num_states(), m = model->num_inputs(), q = model->num_disturbances();
  const int K = model->num_factorizations();
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(n, -0.4, 0.6), f(n), w0(q), xdot(n);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(m, 0.1), w = Eigen::VectorXd::Constant(q, 0.05);
  Eigen::MatrixXd J(n, n), F(n, n), work(n, n), b1(n, m), b2(n, q);
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(n + 3, n + 3);  // outputs into blocks, too
  const Eigen::VectorXd weights = Eigen::VectorXd::Constant(K, 1.0 / K);
  const SdcMixture mixture(*model, weights);
  double checksum = 0;
  long allocations = 0;
  {
    NoAllocationScope scope;
    for (int rep = 0; rep < 3; ++rep) {
      model->Drift(x, f);
      model->InputMatrix(x, b1);
      model->DisturbanceMatrix(x, b2);
      model->DriftJacobian(x, J);
      model->DriftJacobian(x, big.topLeftCorner(n, n));
      model->ConstantDisturbance(w0);
      model->Dynamics(x, u, w, xdot, b1, b2);
      for (int k = 0; k < model->num_factorizations(); ++k) {
        model->Sdc(k, x, F);
        model->Sdc(k, x, big.bottomRightCorner(n, n));
        checksum += F(0, 0);
      }
      MixedSdc(*model, weights, x, F, work);
      mixture.Evaluate(x, F);
      checksum += f[0] + J(0, 0) + F(0, 0);
    }
    allocations = scope.allocations();
  }
  EXPECT_TRUE(std::isfinite(checksum));
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  EXPECT_EQ(allocations, 0) << GetParam();
}

TEST(model_no_alloc, TheAllocationCounterWorks) {
  ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN();
  NoAllocationScope scope;
  Eigen::internal::set_is_malloc_allowed(true);  // this test allocates on purpose
  auto* p = new std::vector<int>(100);
  delete p;
  EXPECT_GE(scope.allocations(), 2);
  // Allocations inside libetsdre_models are counted too (the replacement is process-wide).
  const auto model = CreateModel("rov");
  const long before = scope.allocations();
  EXPECT_EQ(model->factorization_names().size(), 3u);  // builds a vector of strings
  EXPECT_GT(scope.allocations(), before);
}

INSTANTIATE_TEST_SUITE_P(builtin, model_no_alloc, ::testing::ValuesIn(BuiltinModelNames()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace etsdre
