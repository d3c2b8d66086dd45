// etsdre/synthesis/tuning/pareto.h — non-dominated filtering of (rate, cost) points, both
// minimized: a dominates b if a is no worse in both and better in one.
//
//   std::vector<ObjectivePoint> pts = {{0.2, 90}, {0.3, 85}, {0.3, 95}};
//   std::vector<int> front = ParetoFront(pts);   // {0, 1}: {0.3, 95} is dominated by both
#pragma once

#include <vector>

namespace etsdre {

struct ObjectivePoint {
  double rate = 0;  ///< first objective (minimized): transmission rate
  double cost = 0;  ///< second objective (minimized): J or MSE
};

/// a dominates b: a.rate <= b.rate and a.cost <= b.cost with at least one strict.
bool Dominates(const ObjectivePoint& a, const ObjectivePoint& b);

/// Indices of the non-dominated points, sorted by increasing rate (and so decreasing cost).
/// Of exact duplicates only the first (lowest index) is kept. O(n log n).
std::vector<int> ParetoFront(const std::vector<ObjectivePoint>& points);

/// Index of the point with the least cost among those with rate <= budget (-1: none).
/// Ties: the lower rate, then the lower index.
int BestWithinBudget(const std::vector<ObjectivePoint>& points, double budget);

}  // namespace etsdre
