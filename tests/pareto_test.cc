// Non-dominated filtering: against the O(n^2) definition on random and tied point sets.
#include "etsdre/synthesis/tuning/pareto.h"

#include <gtest/gtest.h>

#include <random>

namespace etsdre {
namespace {

std::vector<int> BruteForceFront(const std::vector<ObjectivePoint>& p) {
  std::vector<int> front;
  for (size_t i = 0; i < p.size(); ++i) {
    bool dominated = false, duplicate = false;
    for (size_t j = 0; j < p.size(); ++j) {
      dominated = dominated || Dominates(p[j], p[i]);
      duplicate = duplicate || (j < i && p[j].rate == p[i].rate && p[j].cost == p[i].cost);
    }
    if (!dominated && !duplicate) front.push_back(static_cast<int>(i));
  }
  return front;
}

TEST(pareto, DominanceDefinition) {
  EXPECT_TRUE(Dominates({0.2, 10}, {0.3, 10}));
  EXPECT_TRUE(Dominates({0.2, 9}, {0.2, 10}));
  EXPECT_FALSE(Dominates({0.2, 10}, {0.2, 10}));  // equal points do not dominate
  EXPECT_FALSE(Dominates({0.2, 11}, {0.3, 10}));  // a trade-off
}

TEST(pareto, SmallExample) {
  const std::vector<ObjectivePoint> p{{0.2, 90}, {0.3, 85}, {0.3, 95}, {0.1, 120}, {0.5, 85}};
  EXPECT_EQ(ParetoFront(p), (std::vector<int>{3, 0, 1}));
}

TEST(pareto, MatchesBruteForceOnRandomSetsWithTies) {
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 60);
    std::vector<ObjectivePoint> p(n);
    for (auto& x : p) {
      // Coarse values so that ties in one or both objectives occur often.
      x.rate = static_cast<double>(rng() % 12) / 12;
      x.cost = static_cast<double>(rng() % 15);
    }
    std::vector<int> got = ParetoFront(p), want = BruteForceFront(p);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want) << "trial " << trial;
    const std::vector<int> front = ParetoFront(p);
    for (size_t i = 1; i < front.size(); ++i) {  // sorted by rate, cost strictly decreasing
      EXPECT_LT(p[front[i - 1]].rate, p[front[i]].rate);
      EXPECT_GT(p[front[i - 1]].cost, p[front[i]].cost);
    }
  }
}

TEST(pareto, BestWithinBudget) {
  const std::vector<ObjectivePoint> p{{0.2, 90}, {0.3, 85}, {0.1, 120}, {0.3, 85}};
  EXPECT_EQ(BestWithinBudget(p, 0.05), -1);
  EXPECT_EQ(BestWithinBudget(p, 0.1), 2);
  EXPECT_EQ(BestWithinBudget(p, 0.25), 0);
  EXPECT_EQ(BestWithinBudget(p, 1.0), 1);  // tie on cost and rate: the lower index
}

}  // namespace
}  // namespace etsdre
