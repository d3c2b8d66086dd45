// etsdre/models/autodiff_model.h — write a plant once as a templated functor, get an
// etsdre::Model with automatic-differentiation Jacobians and a generic SDC factorization.
//
// A plant xdot = f(x) + b1(x) u + b2(x) w is a small struct whose evaluation members are
// templates on the scalar type T, exactly like a Ceres cost functor. AutoDiffModel<Functor>
// substitutes double for values and ceres::Jet<double, kStates> for Jacobians.
//
// Worked example: a damped pendulum with a torque input and a torque disturbance.
//
//   #include "etsdre/models/autodiff_model.h"
//   #include "etsdre/models/sdc_functions.h"   // Sinc, CosM1OverX
//
//   struct MyPendulum {
//     static constexpr int kStates = 2, kInputs = 1, kDisturbances = 1;
//     static std::string Name() { return "my_pendulum"; }
//     static std::vector<std::string> StateNames() { return {"theta", "omega"}; }
//     static std::vector<std::string> InputNames() { return {"torque"}; }
//     static etsdre::ParameterSet DefaultParameters() { return {{"g_over_l", 9.81}, {"c", 0.1}}; }
//
//     explicit MyPendulum(const etsdre::ParameterSet& p)
//         : g_over_l_(p.Get("g_over_l")), c_(p.Get("c")) {}
//
//     std::vector<etsdre::InputBound> InputBounds() const { return {{-2.0, 2.0}}; }
//
//     template <typename T> void Drift(const T* x, T* f) const {
//       using std::sin;                      // ADL finds ceres::sin for Jets
//       f[0] = x[1];
//       f[1] = g_over_l_ * sin(x[0]) - c_ * x[1];
//     }
//     template <typename T> void InputMatrix(const T* x, T* b1) const {      // n x m, col-major
//       b1[0] = T(0.0);  b1[1] = T(1.0);
//     }
//     template <typename T> void DisturbanceMatrix(const T* x, T* b2) const {  // n x q
//       b2[0] = T(0.0);  b2[1] = T(1.0);
//     }
//
//     // Optional: hand-written SDC factorizations F_k(x) with F_k(x) x = f(x) - b2 w0.
//     static std::vector<std::string> FactorizationNames() { return {"sinc"}; }
//     template <typename T> void Sdc(int k, const T* x, T* F) const {          // n x n, col-major
//       F[0] = T(0.0);                      F[2] = T(1.0);
//       F[1] = g_over_l_ * etsdre::Sinc(x[0]); F[3] = T(-c_);
//     }
//   };
//
//   etsdre::AutoDiffModel<MyPendulum> model;              // default parameters
//   // model.factorization_names() == {"sinc", "generic"}
//
// Required members: kStates (>= 1), kInputs (>= 0), kDisturbances (>= 0), Name(), StateNames(),
// DefaultParameters(), a constructor from ParameterSet, Drift<T>; InputMatrix<T> when
// kInputs > 0; DisturbanceMatrix<T> when kDisturbances > 0.
// Optional members (detected with requires-expressions): InputNames() (default "u1", ...),
// InputBounds() (default unbounded), FactorizationNames() together with Sdc<T>(k, x, F),
// ConstantDisturbance(double* w0) (default 0), FixedParameters() (default none).
//
// Pitfalls:
//  - Convert constants with T(k) where a T is expected: `f[0] = T(1.0)`, `T(0.0)`; a bare
//    `f[0] = 1` does not compile for Jets. Products and sums with double members are fine
//    (`c_ * x[1]`), ceres::Jet defines the mixed operators.
//  - Call math functions unqualified after `using std::sin;` so that ceres::sin is found for
//    Jets; `std::sin(x[0])` does not compile for Jets.
//  - Branches on the state (`if (x[0] > 0)`) compare Jets by value; that is fine, but at a kink
//    (|w| at w = 0) the derivative is a one-sided one.
//  - Quotients with removable singularities (sin(th)/th, (cos(th) - 1)/th) must go through
//    etsdre::Sinc / etsdre::CosM1OverX, which are exact at 0 and keep Jet derivatives accurate.
//  - Outputs are column-major: entry (i, j) of an n x m matrix is b1[i + n * j].
//  - Evaluation members must not allocate (the controller calls them every sample): use
//    fixed-size locals, no std::vector or dynamic Eigen objects in Drift/Sdc.
//
// The generic factorization, always offered as "generic", is
//     F(x) = int_0^1 dg/dx(s x) ds,   g(x) = f(x) - b2(x) w0,
// by Gauss-Legendre quadrature with autodiff Jacobians; it satisfies F(x) x = g(x) - g(0) = g(x)
// whenever the origin is an equilibrium of the unforced, undisturbed-but-biased plant,
// f(0) = b2(0) w0. The constructor checks this and throws otherwise.
#pragma once

#include <ceres/jet.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/models/fused_dynamics.h"
#include "etsdre/models/model.h"
#include "etsdre/models/parameter_set.h"

namespace etsdre {

/// Options of AutoDiffModel.
struct AutoDiffModelOptions {
  /// Gauss-Legendre nodes of the "generic" factorization. The integrand s -> dg/dx(s x) is a
  /// polynomial of degree < 2 nodes for polynomial plants (exact), and entire for the built-in
  /// trigonometric ones: 10 nodes reach machine precision for |theta| up to ~10 rad.
  int quadrature_nodes = 10;
  /// The origin must be an equilibrium: |f(0) - b2(0) w0|_inf <= tolerance * (1 + |f(0)|_inf).
  double equilibrium_tolerance = 1e-10;

  bool IsValid(std::string* error) const;
};

namespace internal {

/// Gauss-Legendre nodes and weights on [0, 1] (n in [1, 64]).
void GaussLegendreUnitInterval(int n, std::vector<double>* nodes, std::vector<double>* weights);

/// defaults overridden by `overrides`; a name absent from `defaults` is an error
/// (std::invalid_argument naming the model, the parameter and the known names).
ParameterSet MergeParameters(const std::string& model, const ParameterSet& defaults,
                             const ParameterSet& overrides);

/// Throws std::invalid_argument "<model>: <what> has size <got>, expected <want>".
void ThrowSizeMismatch(const std::string& model, const char* what, long got_rows, long got_cols,
                       long want_rows, long want_cols);

/// Throws std::out_of_range naming the model, k and the count.
void ThrowBadFactorization(const std::string& model, int k, int count);

}  // namespace internal

// ---- the functor concept --------------------------------------------------------------------

template <typename F>
concept ModelFunctorBasics = requires(const ParameterSet& p) {
  { F::kStates } -> std::convertible_to<int>;
  { F::kInputs } -> std::convertible_to<int>;
  { F::kDisturbances } -> std::convertible_to<int>;
  { F::Name() } -> std::convertible_to<std::string>;
  { F::StateNames() } -> std::convertible_to<std::vector<std::string>>;
  { F::DefaultParameters() } -> std::convertible_to<ParameterSet>;
  F(p);
};

template <typename F, typename T>
concept HasDrift = requires(const F& f, const T* x, T* out) {
  f.Drift(x, out);
};
template <typename F, typename T>
concept HasInputMatrix = requires(const F& f, const T* x, T* out) {
  f.InputMatrix(x, out);
};
template <typename F, typename T>
concept HasDisturbanceMatrix = requires(const F& f, const T* x, T* out) {
  f.DisturbanceMatrix(x, out);
};
template <typename F>
concept HasInputNames = requires {
  { F::InputNames() } -> std::convertible_to<std::vector<std::string>>;
};
template <typename F>
concept HasStateUnits = requires {
  { F::StateUnits() } -> std::convertible_to<std::vector<std::string>>;
};
template <typename F>
concept HasInputUnits = requires {
  { F::InputUnits() } -> std::convertible_to<std::vector<std::string>>;
};
template <typename F>
concept HasInputBounds = requires(const F& f) {
  { f.InputBounds() } -> std::convertible_to<std::vector<InputBound>>;
};
template <typename F>
concept HasSdc = requires(const F& f, const double* x, double* out) {
  { F::FactorizationNames() } -> std::convertible_to<std::vector<std::string>>;
  f.Sdc(0, x, out);
};
template <typename F>
concept HasConstantDisturbance = requires(const F& f, double* w0) {
  f.ConstantDisturbance(w0);
};
template <typename F>
concept HasFixedParameters = requires {
  { F::FixedParameters() } -> std::convertible_to<std::vector<std::string>>;
};

/// What AutoDiffModel needs from a functor (see the example at the top of this file).
template <typename F>
concept ModelFunctor = ModelFunctorBasics<F> && F::kStates >= 1 && F::kInputs >= 0 &&
                       F::kDisturbances >= 0 &&
                       HasDrift<F, double>&& HasDrift<F, ceres::Jet<double, F::kStates>> &&
                       (F::kInputs == 0 || HasInputMatrix<F, double>)&&(
                           F::kDisturbances == 0 ||
                           HasDisturbanceMatrix<F, ceres::Jet<double, F::kStates>>);

// ---- the model --------------------------------------------------------------------------------

/// etsdre::Model implemented by a templated functor. Evaluations through the Model interface
/// never allocate: all work arrays are fixed-size (kStates is a compile-time constant).
/// The whole right-hand side is also offered in one call (FusedDynamics, fused_dynamics.h).
template <typename Functor>
class AutoDiffModel final : public Model, public FusedDynamics {
  static_assert(ModelFunctorBasics<Functor>,
                "a model functor needs kStates, kInputs, kDisturbances, Name(), StateNames(), "
                "DefaultParameters() and a constructor from etsdre::ParameterSet");
  static_assert(Functor::kStates >= 1 && Functor::kInputs >= 0 && Functor::kDisturbances >= 0,
                "kStates must be >= 1, kInputs and kDisturbances >= 0");
  static_assert(HasDrift<Functor, double> &&
                    HasDrift<Functor, ceres::Jet<double, Functor::kStates>>,
                "a model functor needs `template <typename T> void Drift(const T* x, T* f) const`");
  static_assert(
      Functor::kInputs == 0 || HasInputMatrix<Functor, double>,
      "kInputs > 0 needs `template <typename T> void InputMatrix(const T* x, T* b1) const`");
  static_assert(Functor::kDisturbances == 0 ||
                    HasDisturbanceMatrix<Functor, ceres::Jet<double, Functor::kStates>>,
                "kDisturbances > 0 needs `template <typename T> void DisturbanceMatrix(const T* x, "
                "T* b2) const`");

 public:
  static constexpr int kN = Functor::kStates;
  static constexpr int kM = Functor::kInputs;
  static constexpr int kQ = Functor::kDisturbances;
  using Jet = ceres::Jet<double, kN>;

  /// The functor's DefaultParameters() overridden by `overrides`.
  /// @throws std::invalid_argument for an unknown parameter name, invalid options, values the
  ///         functor's constructor rejects, or a plant whose origin is not an equilibrium.
  explicit AutoDiffModel(const ParameterSet& overrides = ParameterSet(),
                         const AutoDiffModelOptions& options = AutoDiffModelOptions())
      : parameters_(
            internal::MergeParameters(Functor::Name(), Functor::DefaultParameters(), overrides)),
        functor_(parameters_),
        options_(options) {
    std::string error;
    if (!options_.IsValid(&error))
      throw std::invalid_argument(Functor::Name() + ": AutoDiffModelOptions: " + error);
    internal::GaussLegendreUnitInterval(options_.quadrature_nodes, &nodes_, &weights_);
    if constexpr (HasSdc<Functor>) hand_names_ = Functor::FactorizationNames();
    num_hand_ = static_cast<int>(hand_names_.size());
    if constexpr (HasConstantDisturbance<Functor>) functor_.ConstantDisturbance(w0_.data());
    CheckNames();
    CheckEquilibrium();
  }

  /// The functor (for direct templated evaluation, e.g. with other scalar types).
  const Functor& functor() const { return functor_; }
  const AutoDiffModelOptions& options() const { return options_; }

  std::string name() const override { return Functor::Name(); }
  int num_states() const override { return kN; }
  int num_inputs() const override { return kM; }
  int num_disturbances() const override { return kQ; }
  std::vector<std::string> state_names() const override { return Functor::StateNames(); }
  std::vector<std::string> input_names() const override {
    if constexpr (HasInputNames<Functor>) {
      return Functor::InputNames();
    } else {
      std::vector<std::string> names;
      for (int i = 0; i < kM; ++i) names.push_back("u" + std::to_string(i + 1));
      return names;
    }
  }
  std::vector<std::string> state_units() const override {
    if constexpr (HasStateUnits<Functor>)
      return Functor::StateUnits();
    else
      return std::vector<std::string>(kN);
  }
  std::vector<std::string> input_units() const override {
    if constexpr (HasInputUnits<Functor>)
      return Functor::InputUnits();
    else
      return std::vector<std::string>(kM);
  }
  std::vector<InputBound> input_bounds() const override {
    if constexpr (HasInputBounds<Functor>)
      return functor_.InputBounds();
    else
      return std::vector<InputBound>(kM);
  }
  const ParameterSet& parameters() const override { return parameters_; }
  std::vector<std::string> fixed_parameters() const override {
    if constexpr (HasFixedParameters<Functor>)
      return Functor::FixedParameters();
    else
      return {};
  }
  std::unique_ptr<Model> WithParameters(const ParameterSet& p) const override {
    return std::make_unique<AutoDiffModel>(
        internal::MergeParameters(Functor::Name(), parameters_, p), options_);
  }

  void Drift(const VecRef& x, VecOut f) const override {
    CheckVector(x, kN, "x");
    CheckVector(f, kN, "f");
    functor_.Drift(x.data(), f.data());
  }

  void InputMatrix(const VecRef& x, MatOut b1) const override {
    CheckVector(x, kN, "x");
    CheckMatrix(b1, kN, kM, "b1");
    if constexpr (kM > 0) {
      std::array<double, kN * kM> buf;
      functor_.InputMatrix(x.data(), buf.data());
      CopyColumnMajor(buf.data(), kM, b1);
    }
  }

  void DisturbanceMatrix(const VecRef& x, MatOut b2) const override {
    CheckVector(x, kN, "x");
    CheckMatrix(b2, kN, kQ, "b2");
    if constexpr (kQ > 0) {
      std::array<double, kN * kQ> buf;
      functor_.DisturbanceMatrix(x.data(), buf.data());
      CopyColumnMajor(buf.data(), kQ, b2);
    }
  }

  void EvaluateDynamics(const double* x, const double* u, const double* w,
                        double* out) const override {
    functor_.Drift(x, out);
    if constexpr (kM > 0) {
      std::array<double, kN * kM> b1;
      functor_.InputMatrix(x, b1.data());
      AddColumnMajorProduct<kM>(b1.data(), u, out);
    }
    if constexpr (kQ > 0) {
      if (w != nullptr) {
        std::array<double, kN * kQ> b2;
        functor_.DisturbanceMatrix(x, b2.data());
        AddColumnMajorProduct<kQ>(b2.data(), w, out);
      }
    }
  }

  void DriftJacobian(const VecRef& x, MatOut J) const override {
    CheckVector(x, kN, "x");
    CheckMatrix(J, kN, kN, "J");
    std::array<Jet, kN> xj;
    for (int i = 0; i < kN; ++i) xj[i] = Jet(x[i], i);
    std::array<Jet, kN> fj;
    functor_.Drift(xj.data(), fj.data());
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j) J(i, j) = fj[i].v[j];
  }

  void ConstantDisturbance(VecOut w0) const override {
    CheckVector(w0, kQ, "w0");
    for (int i = 0; i < kQ; ++i) w0[i] = w0_[i];
  }

  std::vector<std::string> factorization_names() const override {
    std::vector<std::string> names = hand_names_;
    names.push_back("generic");
    return names;
  }

  int num_factorizations() const override { return num_hand_ + 1; }

  void Sdc(int k, const VecRef& x, MatOut F) const override {
    if (k < 0 || k > num_hand_) internal::ThrowBadFactorization(Functor::Name(), k, num_hand_ + 1);
    CheckVector(x, kN, "x");
    CheckMatrix(F, kN, kN, "F");
    if (k == num_hand_) return GenericSdc(x, F);
    if constexpr (HasSdc<Functor>) {
      std::array<double, kN * kN> buf;
      functor_.Sdc(k, x.data(), buf.data());
      CopyColumnMajor(buf.data(), kN, F);
    }
  }

 private:
  /// F(x) = sum_i omega_i dg/dx(s_i x), g = f - b2 w0.
  void GenericSdc(const VecRef& x, MatOut F) const {
    F.setZero();
    std::array<Jet, kN> xs, g;
    for (size_t node = 0; node < nodes_.size(); ++node) {
      for (int i = 0; i < kN; ++i) xs[i] = Jet(nodes_[node] * x[i], i);
      functor_.Drift(xs.data(), g.data());
      if constexpr (kQ > 0) {
        std::array<Jet, kN * kQ> b2;
        functor_.DisturbanceMatrix(xs.data(), b2.data());
        for (int c = 0; c < kQ; ++c)
          if (w0_[c] != 0.0)
            for (int i = 0; i < kN; ++i) g[i] -= b2[i + kN * c] * w0_[c];
      }
      for (int i = 0; i < kN; ++i)
        for (int j = 0; j < kN; ++j) F(i, j) += weights_[node] * g[i].v[j];
    }
  }

  /// out[i] += sum_j A[i + kN j] v[j], the sum over j in increasing order, then added.
  template <int kCols>
  static void AddColumnMajorProduct(const double* A, const double* v, double* out) {
    for (int i = 0; i < kN; ++i) {
      double p = A[i] * v[0];
      for (int j = 1; j < kCols; ++j) p += A[i + kN * j] * v[j];
      out[i] += p;
    }
  }

  static void CopyColumnMajor(const double* buf, int cols, MatOut out) {
    for (int j = 0; j < cols; ++j)
      for (int i = 0; i < kN; ++i) out(i, j) = buf[i + kN * j];
  }
  template <typename V>
  static void CheckVector(const V& v, int n, const char* what) {
    if (v.size() != n) internal::ThrowSizeMismatch(Functor::Name(), what, v.size(), 1, n, 1);
  }
  static void CheckMatrix(const MatOut& m, int rows, int cols, const char* what) {
    if (m.rows() != rows || m.cols() != cols)
      internal::ThrowSizeMismatch(Functor::Name(), what, m.rows(), m.cols(), rows, cols);
  }

  void CheckNames() const {
    const auto fail = [](const std::string& what) {
      throw std::invalid_argument(Functor::Name() + ": " + what);
    };
    if (static_cast<int>(Functor::StateNames().size()) != kN)
      fail("StateNames() must have kStates entries");
    if (static_cast<int>(input_names().size()) != kM)
      fail("InputNames() must have kInputs entries");
    if (static_cast<int>(input_bounds().size()) != kM)
      fail("InputBounds() must have kInputs entries");
    if (static_cast<int>(state_units().size()) != kN)
      fail("StateUnits() must have kStates entries");
    if (static_cast<int>(input_units().size()) != kM)
      fail("InputUnits() must have kInputs entries");
    for (const auto& n : hand_names_)
      if (n == "generic" || std::count(hand_names_.begin(), hand_names_.end(), n) != 1)
        fail("factorization names must be unique and not 'generic' (got '" + n + "')");
    for (const auto& n : fixed_parameters())
      if (!parameters_.Has(n)) fail("fixed parameter '" + n + "' is not a parameter");
  }

  void CheckEquilibrium() const {
    std::array<double, kN> zero{}, f0{};
    functor_.Drift(zero.data(), f0.data());
    double f0_norm = 0, g0_norm = 0;
    std::array<double, kN> g0 = f0;
    if constexpr (kQ > 0) {
      std::array<double, kN * kQ> b2;
      functor_.DisturbanceMatrix(zero.data(), b2.data());
      for (int c = 0; c < kQ; ++c)
        for (int i = 0; i < kN; ++i) g0[i] -= b2[i + kN * c] * w0_[c];
    }
    for (int i = 0; i < kN; ++i) {
      f0_norm = std::max(f0_norm, std::abs(f0[i]));
      g0_norm = std::max(g0_norm, std::abs(g0[i]));
    }
    if (!(g0_norm <= options_.equilibrium_tolerance * (1.0 + f0_norm)))
      throw std::invalid_argument(
          Functor::Name() +
          ": the origin is not an equilibrium: |f(0) - b2(0) w0| = " + std::to_string(g0_norm) +
          " (an SDC form f(x) = F(x) x + b2 w0 needs f(0) = b2(0) w0; provide "
          "ConstantDisturbance() or shift the state)");
  }

  ParameterSet parameters_;
  Functor functor_;
  AutoDiffModelOptions options_;
  std::vector<double> nodes_, weights_;
  std::vector<std::string> hand_names_;
  int num_hand_ = 0;
  std::array<double, kQ> w0_{};
};

}  // namespace etsdre
