// For the tests that replace malloc or operator new to count heap allocations
// (riccati_alloc_test, model_no_alloc_test). AddressSanitizer replaces the same symbols with its
// own allocator (a second replacement aborts at start-up, recurses or hides frees from the leak
// checker), so under ASan the counting hooks are compiled out (ETSDRE_ALLOC_HOOKS is 0) and each
// test skips its count checks after it has run its computation, which EIGEN_RUNTIME_NO_MALLOC
// still guards. ETSDRE_SANITIZED (every target of a -DETSDRE_SANITIZE build) counts as ASan: a
// test file compiled plain (ETSDRE_SANITIZE_TESTS=OFF) still runs on the sanitizers' runtime.
#ifndef ETSDRE_TESTS_ALLOC_HOOKS_H_
#define ETSDRE_TESTS_ALLOC_HOOKS_H_

#include <gtest/gtest.h>

#if defined(ETSDRE_SANITIZED) || defined(__SANITIZE_ADDRESS__)
#define ETSDRE_ALLOC_HOOKS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ETSDRE_ALLOC_HOOKS 0
#endif
#endif
#ifndef ETSDRE_ALLOC_HOOKS
#define ETSDRE_ALLOC_HOOKS 1
#endif

/// Ends the current test as skipped under AddressSanitizer (the counters see nothing there).
#define ETSDRE_SKIP_ALLOCATION_COUNTS_UNDER_ASAN()                                              \
  if (!ETSDRE_ALLOC_HOOKS)                                                                      \
  GTEST_SKIP() << "AddressSanitizer owns malloc and operator new: the allocation counters are " \
                  "compiled out, so the counts are not checked (the computation ran)"

#endif  // ETSDRE_TESTS_ALLOC_HOOKS_H_
