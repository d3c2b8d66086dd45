// Properties every model must have, checked for every built-in model and every factorization:
// the SDC identity, autodiff Jacobians against finite differences, F_k(0) = df/dx(0), the
// generic Gauss-Legendre factorization, convex mixtures, parameters and argument checks.
#include "etsdre/models/autodiff_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include "etsdre/models/cubic_1d.h"
#include "etsdre/models/registry.h"
#include "etsdre/models/rov.h"
#include "etsdre/models/sdc_mixture.h"
#include "etsdre/synthesis/control/small_products.h"
#include "model_test_checks.h"

namespace etsdre {
namespace {

using testing::FiniteDifferenceJacobian;
using testing::SampleStates;
using testing::SdcIdentityError;

class autodiff_model : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { model_ = CreateModel(GetParam()); }
  Eigen::VectorXd RandomVector(int size, std::mt19937_64& rng) const {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::VectorXd v(size);
    for (int i = 0; i < size; ++i) v[i] = u(rng);
    return v;
  }
  std::unique_ptr<Model> model_;
};

TEST_P(autodiff_model, DimensionsAndNamesAreConsistent) {
  const Model& m = *model_;
  EXPECT_EQ(m.name(), GetParam());
  EXPECT_EQ(static_cast<int>(m.state_names().size()), m.num_states());
  EXPECT_EQ(static_cast<int>(m.input_names().size()), m.num_inputs());
  EXPECT_EQ(static_cast<int>(m.input_bounds().size()), m.num_inputs());
  const auto names = m.factorization_names();
  ASSERT_GE(names.size(), 2u) << "a hand-written factorization plus generic";
  EXPECT_EQ(names.back(), "generic");
  EXPECT_EQ(m.num_factorizations(), static_cast<int>(names.size()));
  for (size_t k = 0; k < names.size(); ++k) EXPECT_EQ(m.FactorizationIndex(names[k]), int(k));
  EXPECT_EQ(m.FactorizationIndex("no_such"), -1);
}

TEST_P(autodiff_model, EveryFactorizationReproducesTheDrift) {
  const Model& m = *model_;
  std::mt19937_64 rng(20240601);
  const auto states = SampleStates(m, 500, 11);
  for (int k = 0; k < m.num_factorizations(); ++k) {
    double worst = 0;
    for (const auto& x : states) {
      const Eigen::VectorXd u = RandomVector(m.num_inputs(), rng);
      const Eigen::VectorXd w = RandomVector(m.num_disturbances(), rng);
      const double err = SdcIdentityError(m, k, x, u, w);
      worst = std::max(worst, err);
      ASSERT_LE(err, 1e-12) << m.factorization_names()[k] << " at x = " << x.transpose();
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", worst);
    RecordProperty(m.factorization_names()[k] + "_worst_relative_error", buf);
  }
}

TEST_P(autodiff_model, DriftJacobianMatchesCentralDifferences) {
  const Model& m = *model_;
  const int n = m.num_states();
  Eigen::MatrixXd J(n, n);
  // Skips the origin: the ROV's |w| w and |q| q are C1 but not C2 at w = 0, q = 0, where central
  // differences have an O(h) error (J(0) is checked analytically in rov_test.cc).
  const auto states = SampleStates(m, 100, 12);
  for (size_t i = 1; i < states.size(); ++i) {
    const Eigen::VectorXd& x = states[i];
    m.DriftJacobian(x, J);
    const Eigen::MatrixXd Jfd = FiniteDifferenceJacobian(m, x);
    const double scale = 1.0 + J.cwiseAbs().maxCoeff();
    EXPECT_LE((J - Jfd).cwiseAbs().maxCoeff(), 1e-7 * scale) << "x = " << x.transpose();
  }
}

TEST_P(autodiff_model, EveryFactorizationAtTheOriginIsTheLinearization) {
  // F_k(eps d) d = f(eps d)/eps -> J(0) d for every direction d, so F_k(0) = df/dx(0).
  const Model& m = *model_;
  const int n = m.num_states();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd J(n, n), F(n, n);
  m.DriftJacobian(zero, J);
  for (int k = 0; k < m.num_factorizations(); ++k) {
    m.Sdc(k, zero, F);
    EXPECT_LE((F - J).cwiseAbs().maxCoeff(), 1e-13 * (1.0 + J.cwiseAbs().maxCoeff()))
        << m.factorization_names()[k] << "\nF(0) =\n"
        << F << "\nJ(0) =\n"
        << J;
  }
}

TEST_P(autodiff_model, ConvexMixturesOfFactorizationsAreValid) {
  const Model& m = *model_;
  const int n = m.num_states(), K = m.num_factorizations();
  std::mt19937_64 rng(99);
  std::exponential_distribution<double> e(1.0);
  Eigen::MatrixXd F(n, n), work(n, n), Fk(n, n);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd weights(K);
    for (int k = 0; k < K; ++k) weights[k] = e(rng);
    weights /= weights.sum();  // uniform on the simplex
    for (const auto& x : SampleStates(m, 20, 100 + trial)) {
      MixedSdc(m, weights, x, F, work);
      Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(n, n);
      for (int k = 0; k < K; ++k) {
        m.Sdc(k, x, Fk);
        expected += weights[k] * Fk;
      }
      EXPECT_LE((F - expected).cwiseAbs().maxCoeff(), 1e-13 * (1 + expected.cwiseAbs().maxCoeff()));
      // The mixture satisfies the identity: f - b2 w0 = F x.
      Eigen::VectorXd f(n), w0(m.num_disturbances());
      Eigen::MatrixXd b2(n, m.num_disturbances());
      m.Drift(x, f);
      m.DisturbanceMatrix(x, b2);
      m.ConstantDisturbance(w0);
      const Eigen::VectorXd r = F * x + b2 * w0 - f;
      const double scale = 1 + (F.cwiseAbs() * x.cwiseAbs()).maxCoeff() + f.cwiseAbs().maxCoeff();
      EXPECT_LE(r.cwiseAbs().maxCoeff(), 1e-12 * scale) << "x = " << x.transpose();
    }
  }
}

TEST_P(autodiff_model, MixtureWeightsOffTheSimplexAreRejected) {
  const Model& m = *model_;
  const int n = m.num_states(), K = m.num_factorizations();
  Eigen::MatrixXd F(n, n), work(n, n);
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd w = Eigen::VectorXd::Constant(K, 1.0);  // sums to K != 1
  EXPECT_THROW(MixedSdc(m, w, x, F, work), std::invalid_argument);
  w = Eigen::VectorXd::Zero(K);
  w[0] = 1.5;
  w[1] = -0.5;
  EXPECT_THROW(MixedSdc(m, w, x, F, work), std::invalid_argument);
  EXPECT_THROW(MixedSdc(m, Eigen::VectorXd::Ones(K + 1) / (K + 1), x, F, work),
               std::invalid_argument);
  EXPECT_THROW(SdcWeights(m, "no_such"), std::invalid_argument);
  const Eigen::VectorXd generic = SdcWeights(m, "generic");
  EXPECT_EQ(generic[K - 1], 1.0);
  EXPECT_EQ(generic.sum(), 1.0);
  const std::string first = m.factorization_names()[0];
  const Eigen::VectorXd half = SdcWeights(m, {{first, 0.5}, {"generic", 0.5}});
  EXPECT_EQ(half[0], 0.5);
  EXPECT_THROW(SdcWeights(m, {{first, 0.5}, {first, 0.5}}), std::invalid_argument);
}

TEST_P(autodiff_model, WithParametersChangesBehaviourAndRejectsUnknownNames) {
  const Model& m = *model_;
  const int n = m.num_states();
  ParameterSet unknown;
  unknown.Set("no_such_parameter", 1.0);
  try {
    m.WithParameters(unknown);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_parameter"), std::string::npos) << e.what();
  }
  if (m.parameters().size() == 0) return;  // cubic_1d has none
  // Scaling every nonzero parameter by 1.1 changes f at a generic state.
  ParameterSet p = m.parameters();
  for (const auto& [name, value] : m.parameters().values()) p.Set(name, 1.1 * value);
  const auto changed = m.WithParameters(p);
  for (const auto& [name, value] : m.parameters().values())
    EXPECT_DOUBLE_EQ(changed->parameters().Get(name), 1.1 * value) << name;
  EXPECT_EQ(changed->name(), m.name());
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(n, 0.3, 0.7), f0(n), f1(n);
  m.Drift(x, f0);
  changed->Drift(x, f1);
  EXPECT_GT((f1 - f0).norm(), 1e-6);
  // The copy is valid too.
  EXPECT_LE(SdcIdentityError(*changed, 0, x, Eigen::VectorXd::Zero(m.num_inputs()),
                             Eigen::VectorXd::Zero(m.num_disturbances())),
            1e-12);
}

TEST_P(autodiff_model, BadArgumentsThrow) {
  const Model& m = *model_;
  const int n = m.num_states();
  Eigen::MatrixXd F(n, n);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), f(n);
  EXPECT_THROW(m.Sdc(-1, x, F), std::out_of_range);
  EXPECT_THROW(m.Sdc(m.num_factorizations(), x, F), std::out_of_range);
  Eigen::VectorXd too_long = Eigen::VectorXd::Zero(n + 1);
  EXPECT_THROW(m.Drift(too_long, f), std::invalid_argument);
  Eigen::MatrixXd wrong(n + 1, n);
  EXPECT_THROW(m.DriftJacobian(x, wrong), std::invalid_argument);
}

// The one-call right-hand side (FusedDynamics) against the three calls and Eigen's
// coefficient-based products: the same bits (the loops and the estimator rely on it), with and
// without the b2 term.
TEST_P(autodiff_model, FusedDynamicsGivesTheBitsOfTheThreeCalls) {
  const Model& m = *model_;
  const auto* fused = dynamic_cast<const FusedDynamics*>(&m);
  ASSERT_NE(fused, nullptr) << "every built-in model is an AutoDiffModel";
  const int n = m.num_states(), nu = m.num_inputs(), q = m.num_disturbances();
  std::mt19937_64 rng(20261217);
  Eigen::VectorXd f(n), ref(n), out(n), out_no_w(n);
  Eigen::MatrixXd b1(n, nu), b2(n, q);
  for (const auto& x : SampleStates(m, 200, 7)) {
    const Eigen::VectorXd u = 10 * RandomVector(nu, rng);
    const Eigen::VectorXd w = 10 * RandomVector(q, rng);
    m.Drift(x, f);
    m.InputMatrix(x, b1);
    m.DisturbanceMatrix(x, b2);
    ref = f;
    if (nu > 0) ref.noalias() += b1.lazyProduct(u);
    fused->EvaluateDynamics(x.data(), u.data(), nullptr, out_no_w.data());
    for (int i = 0; i < n; ++i) ASSERT_EQ(out_no_w(i), ref(i)) << "no w, row " << i;
    if (q > 0) ref.noalias() += b2.lazyProduct(w);
    fused->EvaluateDynamics(x.data(), u.data(), q > 0 ? w.data() : nullptr, out.data());
    for (int i = 0; i < n; ++i) ASSERT_EQ(out(i), ref(i)) << "row " << i << " at " << x.transpose();
  }
}

// A model seen only through the Model interface (no FusedDynamics): PlantRhs's general path.
class ThreeCallsOnly final : public Model {
 public:
  explicit ThreeCallsOnly(const Model& m) : m_(m) {}
  std::string name() const override { return m_.name(); }
  int num_states() const override { return m_.num_states(); }
  int num_inputs() const override { return m_.num_inputs(); }
  int num_disturbances() const override { return m_.num_disturbances(); }
  std::vector<std::string> state_names() const override { return m_.state_names(); }
  std::vector<std::string> input_names() const override { return m_.input_names(); }
  std::vector<InputBound> input_bounds() const override { return m_.input_bounds(); }
  const ParameterSet& parameters() const override { return m_.parameters(); }
  std::unique_ptr<Model> WithParameters(const ParameterSet& p) const override {
    return m_.WithParameters(p);
  }
  void Drift(const VecRef& x, VecOut f) const override { m_.Drift(x, f); }
  void InputMatrix(const VecRef& x, MatOut b1) const override { m_.InputMatrix(x, b1); }
  void DisturbanceMatrix(const VecRef& x, MatOut b2) const override { m_.DisturbanceMatrix(x, b2); }
  void DriftJacobian(const VecRef& x, MatOut J) const override { m_.DriftJacobian(x, J); }
  std::vector<std::string> factorization_names() const override { return m_.factorization_names(); }
  void Sdc(int k, const VecRef& x, MatOut F) const override { m_.Sdc(k, x, F); }

 private:
  const Model& m_;
};

// PlantRhs (the simulator's, the estimator's and the actuator copy's right-hand side) gives the
// same bits through FusedDynamics as through the three calls.
TEST_P(autodiff_model, PlantRhsGivesTheSameBitsWithAndWithoutFusedDynamics) {
  const ThreeCallsOnly general(*model_);
  ASSERT_EQ(dynamic_cast<const FusedDynamics*>(static_cast<const Model*>(&general)), nullptr);
  PlantRhs fused_rhs(*model_), general_rhs(general);
  const int n = model_->num_states();
  std::mt19937_64 rng(17);
  Eigen::VectorXd a(n), b(n);
  for (const auto& x : SampleStates(*model_, 100, 5)) {
    const Eigen::VectorXd u = RandomVector(model_->num_inputs(), rng);
    const Eigen::VectorXd w = RandomVector(model_->num_disturbances(), rng);
    for (const double* wp : {w.data(), static_cast<const double*>(nullptr)}) {
      fused_rhs.Evaluate(x.data(), u.data(), wp, a.data());
      general_rhs.Evaluate(x.data(), u.data(), wp, b.data());
      for (int i = 0; i < n; ++i) ASSERT_EQ(a(i), b(i)) << "row " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(builtin, autodiff_model, ::testing::ValuesIn(BuiltinModelNames()),
                         [](const auto& info) { return info.param; });

// ---- the generic factorization itself ----

// Test functors (member templates are not allowed in local classes).
struct Shifted {  // xdot = 1 - x: the origin is not an equilibrium
  static constexpr int kStates = 1, kInputs = 0, kDisturbances = 0;
  static std::string Name() { return "shifted"; }
  static std::vector<std::string> StateNames() { return {"x"}; }
  static ParameterSet DefaultParameters() { return {}; }
  explicit Shifted(const ParameterSet&) {}
  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = T(1.0) - x[0];
  }
};

struct Minimal {  // only the required members: xdot = -x^3 + u, one unbounded input
  static constexpr int kStates = 1, kInputs = 1, kDisturbances = 0;
  static std::string Name() { return "minimal"; }
  static std::vector<std::string> StateNames() { return {"x"}; }
  static ParameterSet DefaultParameters() { return {}; }
  explicit Minimal(const ParameterSet&) {}
  template <typename T>
  void Drift(const T* x, T* f) const {
    f[0] = -x[0] * x[0] * x[0];
  }
  template <typename T>
  void InputMatrix(const T*, T* b1) const {
    b1[0] = T(1.0);
  }
};

TEST(autodiff_model, GaussLegendreRuleIntegratesPolynomialsExactly) {
  for (int n : {1, 2, 5, 10, 20}) {
    std::vector<double> s, w;
    internal::GaussLegendreUnitInterval(n, &s, &w);
    for (int degree = 0; degree < 2 * n; ++degree) {
      double integral = 0;
      for (int i = 0; i < n; ++i) integral += w[i] * std::pow(s[i], degree);
      EXPECT_NEAR(integral, 1.0 / (degree + 1), 1e-14) << "n = " << n << " degree " << degree;
    }
  }
}

TEST(autodiff_model, QuadratureHasConvergedAtTheDefaultNodeCount) {
  // The default (10 nodes) agrees with 30 nodes to rounding on the ROV at |theta| <= 1.5.
  AutoDiffModelOptions fine;
  fine.quadrature_nodes = 30;
  const AutoDiffModel<Rov> coarse_model, fine_model(ParameterSet(), fine);
  const int k = coarse_model.FactorizationIndex("generic");
  Eigen::Matrix4d Fc, Ff;
  for (const auto& x : SampleStates(coarse_model, 200, 5)) {
    coarse_model.Sdc(k, x, Fc);
    fine_model.Sdc(k, x, Ff);
    EXPECT_LE((Fc - Ff).cwiseAbs().maxCoeff(), 1e-13 * (1 + Ff.cwiseAbs().maxCoeff()));
  }
}

TEST(autodiff_model, InvalidOptionsAndNonEquilibriaAreRejected) {
  AutoDiffModelOptions bad;
  bad.quadrature_nodes = 0;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("quadrature_nodes"), std::string::npos);
  EXPECT_THROW(AutoDiffModel<Rov>(ParameterSet(), bad), std::invalid_argument);

  EXPECT_THROW(AutoDiffModel<Shifted>{}, std::invalid_argument);
}

TEST(autodiff_model, OptionalMembersHaveDefaults) {
  static_assert(ModelFunctor<Minimal>);
  static_assert(!ModelFunctor<int>);
  const AutoDiffModel<Minimal> m;
  EXPECT_EQ(m.factorization_names(), std::vector<std::string>{"generic"});
  EXPECT_EQ(m.input_names(), std::vector<std::string>{"u1"});
  EXPECT_FALSE(m.input_bounds()[0].bounded());
  EXPECT_TRUE(m.fixed_parameters().empty());
  Eigen::Matrix<double, 1, 1> F;
  Eigen::VectorXd x(1);
  x << 1.7;
  m.Sdc(0, x, F);
  EXPECT_NEAR(F(0, 0), -x[0] * x[0], 1e-14);  // int_0^1 -3 s^2 x^2 ds = -x^2
}

TEST(autodiff_model, Cubic1dIsTheScalarCubic) {
  const auto m = CreateModel("cubic_1d");
  EXPECT_EQ(m->num_inputs(), 0);
  EXPECT_EQ(m->num_disturbances(), 0);
  Eigen::VectorXd x(1), f(1);
  for (double v : {-1.5, -1.0, 0.0, 0.3, 1.0, 2.0}) {
    x << v;
    m->Drift(x, f);
    EXPECT_DOUBLE_EQ(f[0], -v + v * v * v);
  }
}

}  // namespace
}  // namespace etsdre
