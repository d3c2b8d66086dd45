#include "etsdre/synthesis/tuning/pareto.h"

#include <algorithm>
#include <limits>
#include <numeric>

namespace etsdre {

bool Dominates(const ObjectivePoint& a, const ObjectivePoint& b) {
  return a.rate <= b.rate && a.cost <= b.cost && (a.rate < b.rate || a.cost < b.cost);
}

std::vector<int> ParetoFront(const std::vector<ObjectivePoint>& p) {
  std::vector<int> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  // By rate, then cost, then index: a point is on the front iff its cost is below every
  // cost seen before it in this order.
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (p[a].rate != p[b].rate) return p[a].rate < p[b].rate;
    if (p[a].cost != p[b].cost) return p[a].cost < p[b].cost;
    return a < b;
  });
  std::vector<int> front;
  double best = std::numeric_limits<double>::infinity();
  for (int i : order)
    if (p[i].cost < best) {
      front.push_back(i);
      best = p[i].cost;
    }
  return front;
}

int BestWithinBudget(const std::vector<ObjectivePoint>& p, double budget) {
  int best = -1;
  for (int i = 0; i < static_cast<int>(p.size()); ++i) {
    if (!(p[i].rate <= budget)) continue;
    if (best < 0 || p[i].cost < p[best].cost ||
        (p[i].cost == p[best].cost && p[i].rate < p[best].rate))
      best = i;
  }
  return best;
}

}  // namespace etsdre
