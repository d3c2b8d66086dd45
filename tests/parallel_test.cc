// ParallelFor: every index runs exactly once, for any thread count; the first exception is
// rethrown after every worker stopped.
#include "etsdre/synthesis/common/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace etsdre {
namespace {

// Runs n jobs on `threads` workers and checks that every index ran once.
void ExpectEachIndexOnce(int n, int threads) {
  std::vector<std::atomic<int>> count(n);
  ParallelFor(n, threads, [&](int i) { count[i].fetch_add(1); });
  for (int i = 0; i < n; ++i) EXPECT_EQ(count[i].load(), 1) << "index " << i;
}

TEST(parallel, EveryIndexExactlyOnce) { ExpectEachIndexOnce(1000, 4); }

TEST(parallel, OneThread) { ExpectEachIndexOnce(37, 1); }

TEST(parallel, MoreThreadsThanJobs) { ExpectEachIndexOnce(3, 16); }

TEST(parallel, DefaultThreadCountAndNoJobs) {
  ExpectEachIndexOnce(50, 0);
  bool ran = false;
  ParallelFor(0, 4, [&](int) { ran = true; });
  EXPECT_FALSE(ran);
}

TEST(parallel, ProgressReportsTheEnd) {
  int last_done = -1, last_n = -1;
  ParallelFor(
      20, 2, [](int) {},
      [&](int done, int n) {
        last_done = done;
        last_n = n;
      });
  EXPECT_EQ(last_done, 20);
  EXPECT_EQ(last_n, 20);
}

TEST(parallel, RethrowsTheFirstExceptionAfterAllWorkersStopped) {
  for (int threads : {1, 3, 8}) {
    std::atomic<int> running{0};
    std::atomic<bool> thrown{false};
    try {
      ParallelFor(200, threads, [&](int i) {
        running.fetch_add(1);
        if (i == 5) {
          thrown = true;
          running.fetch_sub(1);
          throw std::runtime_error("job 5");
        }
        running.fetch_sub(1);
      });
      FAIL() << "no exception with " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "job 5");
      // Every worker has returned: nothing is still inside a job.
      EXPECT_EQ(running.load(), 0);
    }
  }
}

TEST(parallel, OnlyOneExceptionIsRethrown) {
  try {
    ParallelFor(100, 4, [](int i) { throw std::runtime_error("job " + std::to_string(i)); });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("job ", 0), 0u);
  }
}

}  // namespace
}  // namespace etsdre
