#include "etsdre/models/rov.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace etsdre {

namespace internal {

Lu2::Lu2(double a11, double a12, double a21, double a22) {
  swap_ = std::abs(a21) > std::abs(a11);
  if (swap_) {
    std::swap(a11, a21);
    std::swap(a12, a22);
  }
  const double scale = std::max({std::abs(a11), std::abs(a12), std::abs(a21), std::abs(a22)});
  if (!(scale > 0) || !std::isfinite(scale)) throw std::invalid_argument("singular 2 x 2 matrix");
  u11_ = a11;
  u12_ = a12;
  l21_ = a21 / a11;
  u22_ = a22 - l21_ * a12;
  if (!(std::abs(u22_) > 1e-13 * scale)) throw std::invalid_argument("singular 2 x 2 matrix");
}

}  // namespace internal

ParameterSet Rov::DefaultParameters() {
  // Table I (hydrodynamic) and Table II (physical) of the paper; v = 2 m/s (Sec. IV-A).
  return {
      {"M_qdot", -4.88},   {"M_wdot", -1.93},   {"M_qabsq", -188.0}, {"M_wabsw", 3.18},
      {"M_vq", -2.0},      {"M_vw", 24.0},      {"Z_qdot", -1.93},   {"Z_wdot", -35.5},
      {"Z_qabsq", -0.632}, {"Z_wabsw", -131.0}, {"Z_vq", -5.22},     {"Z_vw", -28.6},
      {"M_vv", -6.15},     {"Z_vv", -6.15},     {"x_G", 0.0},        {"z_G", 0.0196},
      {"x_B", 0.0},        {"z_B", 0.0},        {"W", 299.0},        {"B0", 306.0},
      {"m", 30.48},        {"I_yy", 3.45},      {"v", 2.0},
  };
}

Rov::Rov(const ParameterSet& p)
    : M_wabsw_(p.Get("M_wabsw")),
      M_qabsq_(p.Get("M_qabsq")),
      M_vq_(p.Get("M_vq")),
      M_vw_(p.Get("M_vw")),
      Z_wabsw_(p.Get("Z_wabsw")),
      Z_qabsq_(p.Get("Z_qabsq")),
      Z_vq_(p.Get("Z_vq")),
      Z_vw_(p.Get("Z_vw")),
      x_G_(p.Get("x_G")),
      z_G_(p.Get("z_G")),
      m_(p.Get("m")),
      v_(p.Get("v")) {
  const double W = p.Get("W"), B0 = p.Get("B0"), x_B = p.Get("x_B"), z_B = p.Get("z_B");
  heave_bias_ = W - B0;
  pitch_bias_ = x_B * B0 - x_G_ * W;
  righting_ = z_G_ * W - z_B * B0;
  // The mass matrix under (18), factorized once per parameter set.
  const double m11 = m_ - p.Get("Z_wdot"), m12 = -m_ * x_G_ - p.Get("Z_qdot");
  const double m21 = -m_ * x_G_ - p.Get("M_wdot"), m22 = p.Get("I_yy") - p.Get("M_qdot");
  try {
    lu_ = internal::Lu2(m11, m12, m21, m22);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument(
        "model 'rov': the mass matrix M = [m - Z_wdot, -m x_G - Z_qdot; "
        "-m x_G - M_wdot, I_yy - M_qdot] is singular");
  }
  double b[2] = {v_ * v_ * p.Get("Z_vv"), v_ * v_ * p.Get("M_vv")};
  lu_.Solve(b, b);
  b1_[0] = b[0];
  b1_[1] = b[1];
  b1_[2] = b1_[3] = 0.0;
  d1_[0] = heave_bias_;
  d1_[1] = pitch_bias_;
  lu_.Solve(d1_, d1_);
}

std::vector<InputBound> Rov::InputBounds() const {
  const double limit = 45.0 * std::numbers::pi / 180.0;
  return {{-limit, limit}};
}

}  // namespace etsdre
