// etsdre/models/rov.h — the ROV dive-plane model of the paper (Sec. IV-A, eq. (17)-(19),
// Tables I-II), as pinned by docs/models.md and the project's rov-paper-scenario spec.
//
// State x = [w, q, z, theta] (heave velocity m/s, pitch rate rad/s, depth m, pitch rad),
// input u = fin angle (rad, bounded to +-45 deg), disturbance channels w in R^2 entering
// through b2 = [I2; 0]. The truth is (17) with `v^2 Z_vm u` read as `v^2 Z_vv u`:
//
//     M [wdot; qdot] = rhs(w, q, theta) + v^2 [Z_vv; M_vv] u,     zdot = w cos th - v sin th,
//                                                                  thdot = q,
//     M = [m - Z_wdot, -m x_G - Z_qdot; -m x_G - M_wdot, I_yy - M_qdot]   (factorized once).
//
// The constant part of rhs is the disturbance w0 = d1 = M^-1 [W - B0; x_B B0 - x_G W] of (19).
// Factorizations: "paper" (the corrected (18)), "depth_split" (zdot = w + [((cos th - 1) w -
// v sin th)/th] th), and the generic one. The forward speed v is a fixed operating condition.
#pragma once

#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/models/parameter_set.h"
#include "etsdre/models/sdc_functions.h"

namespace etsdre {

namespace internal {

/// LU factorization with partial pivoting of a constant 2 x 2 matrix, P A = L U, applied to
/// right-hand sides of any scalar type (double, ceres::Jet).
class Lu2 {
 public:
  Lu2() = default;
  /// @throws std::invalid_argument if A is singular to working precision.
  Lu2(double a11, double a12, double a21, double a22);

  /// x = A^-1 b (x may alias b).
  template <typename T>
  void Solve(const T* b, T* x) const {
    const T b0 = swap_ ? b[1] : b[0];
    const T b1 = swap_ ? b[0] : b[1];
    const T x1 = (b1 - l21_ * b0) / u22_;
    const T x0 = (b0 - u12_ * x1) / u11_;
    x[0] = x0;
    x[1] = x1;
  }

 private:
  bool swap_ = false;
  double l21_ = 0, u11_ = 1, u12_ = 0, u22_ = 1;
};

}  // namespace internal

/// The ROV functor (use through AutoDiffModel<Rov> or CreateModel("rov")).
class Rov {
 public:
  static constexpr int kStates = 4, kInputs = 1, kDisturbances = 2;

  static std::string Name() { return "rov"; }
  static std::vector<std::string> StateNames() { return {"w", "q", "z", "theta"}; }
  static std::vector<std::string> InputNames() { return {"fin_angle"}; }
  static std::vector<std::string> StateUnits() { return {"m/s", "rad/s", "m", "rad"}; }
  static std::vector<std::string> InputUnits() { return {"rad"}; }
  /// Tables I and II, plus v = 2 m/s. Names: M_qdot, M_wdot, M_qabsq, M_wabsw, M_vq, M_vw,
  /// Z_qdot, Z_wdot, Z_qabsq, Z_wabsw, Z_vq, Z_vw, M_vv, Z_vv, x_G, z_G, x_B, z_B, W, B0, m,
  /// I_yy, v (SI units as in the tables).
  static ParameterSet DefaultParameters();
  /// v: the forward speed is held constant by another loop; the Monte Carlo does not draw it.
  static std::vector<std::string> FixedParameters() { return {"v"}; }
  static std::vector<std::string> FactorizationNames() { return {"paper", "depth_split"}; }

  /// @throws std::invalid_argument (via ParameterSet::Get) for a missing parameter, or if M is
  ///         singular.
  explicit Rov(const ParameterSet& p);

  /// +-45 deg in radians.
  std::vector<InputBound> InputBounds() const;

  /// f(x) of (17), u = 0, including the constant buoyancy terms.
  template <typename T>
  void Drift(const T* x, T* f) const {
    using std::cos;
    using std::sin;
    const T& w = x[0];
    const T& q = x[1];
    const T& th = x[3];
    const T c = cos(th), s = sin(th);  // once: each costs as much as the rest of Drift
    T rhs[2];
    Rhs(w, q, c, s, rhs);
    lu_.Solve(rhs, f);
    f[2] = w * c - v_ * s;
    f[3] = q;
  }

  template <typename T>
  void InputMatrix(const T* x, T* b1) const {
    for (int i = 0; i < 4; ++i) b1[i] = T(b1_[i]);
  }

  template <typename T>
  void DisturbanceMatrix(const T* x, T* b2) const {
    for (int i = 0; i < 8; ++i) b2[i] = T(0.0);
    b2[0] = T(1.0);  // (0, 0)
    b2[5] = T(1.0);  // (1, 1)
  }

  /// d1 = M^-1 [W - B0; x_B B0 - x_G W] (paper (18)-(19)).
  void ConstantDisturbance(double* w0) const {
    w0[0] = d1_[0];
    w0[1] = d1_[1];
  }

  /// k = 0 "paper": the corrected (18),
  ///     [wdot; qdot] = M^-1 F1'(x) [w; q] + M^-1 F2'(x) [z; th] + b1 u + d1,
  ///     F1' = [Z_w|w| |w| + Z_vw v,  Z_q|q| |q| + Z_vq v + m (z_G q + v);
  ///            M_w|w| |w| + M_vw v,  M_q|q| |q| + M_vq v - m (x_G v + z_G w)],
  ///     F2' = [0, (W - B0) (cos th - 1)/th;
  ///            0, ((x_B B0 - x_G W)(cos th - 1) - (z_G W - z_B B0) sin th)/th],
  ///     zdot = cos(th) w - v (sin th/th) th,  thdot = q.
  /// k = 1 "depth_split": rows 1, 2, 4 as "paper", zdot = w + [((cos th - 1) w - v sin th)/th] th.
  template <typename T>
  void Sdc(int k, const T* x, T* F) const {
    const T& w = x[0];
    const T& q = x[1];
    const T& th = x[3];
    using std::abs;
    const T cm1 = CosM1OverX(th);  // (cos th - 1)/th
    const T sinc = Sinc(th);       // sin th / th
    // Columns of F1' and F2' (the z column of F2' is zero), each solved with M.
    T c0[2] = {Z_wabsw_ * abs(w) + Z_vw_ * v_, M_wabsw_ * abs(w) + M_vw_ * v_};
    T c1[2] = {Z_qabsq_ * abs(q) + Z_vq_ * v_ + m_ * (z_G_ * q + v_),
               M_qabsq_ * abs(q) + M_vq_ * v_ - m_ * (x_G_ * v_ + z_G_ * w)};
    T c3[2] = {heave_bias_ * cm1, pitch_bias_ * cm1 - righting_ * sinc};
    lu_.Solve(c0, c0);
    lu_.Solve(c1, c1);
    lu_.Solve(c3, c3);
    using std::cos;
    const T zero(0.0), one(1.0);
    // Column-major 4 x 4: F[i + 4 j]. Column 0 (w), 1 (q), 2 (z), 3 (theta).
    F[0] = c0[0];
    F[1] = c0[1];
    F[2] = k == 1 ? one : T(cos(th));
    F[3] = zero;
    F[4] = c1[0];
    F[5] = c1[1];
    F[6] = zero;
    F[7] = one;
    F[8] = F[9] = F[10] = F[11] = zero;
    F[12] = c3[0];
    F[13] = c3[1];
    F[14] = k == 1 ? T(cm1 * w - v_ * sinc) : T(-v_ * sinc);
    F[15] = zero;
  }

 private:
  /// rhs of (17) for u = 0 with the accelerations moved to the left:
  ///   heave: m v q + m z_G q^2 + Z_q|q| q|q| + Z_vq v q + Z_w|w| w|w| + Z_vw v w + (W - B0) cos th
  ///   pitch: -m x_G v q - m z_G w q + M_vq v q + M_vw v w + M_q|q| q|q| + M_w|w| w|w|
  ///          + (x_B B0 - x_G W) cos th - (z_G W - z_B B0) sin th
  template <typename T>
  void Rhs(const T& w, const T& q, const T& c, const T& s, T* rhs) const {
    using std::abs;
    rhs[0] = (Z_wabsw_ * abs(w) + Z_vw_ * v_) * w +
             (Z_qabsq_ * abs(q) + Z_vq_ * v_ + m_ * (z_G_ * q + v_)) * q + heave_bias_ * c;
    rhs[1] = (M_wabsw_ * abs(w) + M_vw_ * v_) * w +
             (M_qabsq_ * abs(q) + M_vq_ * v_ - m_ * (x_G_ * v_ + z_G_ * w)) * q + pitch_bias_ * c -
             righting_ * s;
  }

  double M_wabsw_, M_qabsq_, M_vq_, M_vw_, Z_wabsw_, Z_qabsq_, Z_vq_, Z_vw_;
  double x_G_, z_G_, m_, v_;
  double heave_bias_;  // W - B0
  double pitch_bias_;  // x_B B0 - x_G W
  double righting_;    // z_G W - z_B B0
  internal::Lu2 lu_;   // of M
  double b1_[4];       // [M^-1 v^2 [Z_vv; M_vv]; 0; 0]
  double d1_[2];       // M^-1 [W - B0; x_B B0 - x_G W]
};

}  // namespace etsdre
