#include "etsdre/models/pendulum.h"

#include <stdexcept>

namespace etsdre {

ParameterSet Pendulum::DefaultParameters() {
  return {{"m", 1.0}, {"l", 1.0}, {"g", 9.81}, {"b", 0.1}, {"u_max", 3.0}};
}

Pendulum::Pendulum(const ParameterSet& p) {
  const double m = p.Get("m"), l = p.Get("l"), g = p.Get("g"), b = p.Get("b");
  u_max_ = p.Get("u_max");
  if (!(m > 0) || !(l > 0)) throw std::invalid_argument("model 'pendulum': m and l must be > 0");
  if (!(u_max_ > 0)) throw std::invalid_argument("model 'pendulum': u_max must be > 0");
  if (!(b >= 0)) throw std::invalid_argument("model 'pendulum': b must be >= 0");
  g_over_l_ = g / l;
  inv_inertia_ = 1.0 / (m * l * l);
  damping_ = b * inv_inertia_;
}

}  // namespace etsdre
