// The ROV model against the paper: (17) re-derived independently here, the corrected SDC (18),
// d1 of (19), the linearization at the origin, Tables I-II and the shipped YAML.
#include "etsdre/models/rov.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <random>

#include "etsdre/models/autodiff_model.h"
#include "etsdre/models/registry.h"
#include "model_test_checks.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

/// The parameters as plain fields, read independently of the model code.
struct P {
  explicit P(const ParameterSet& s)
      : Mqdot(s.Get("M_qdot")),
        Mwdot(s.Get("M_wdot")),
        Mqq(s.Get("M_qabsq")),
        Mww(s.Get("M_wabsw")),
        Mvq(s.Get("M_vq")),
        Mvw(s.Get("M_vw")),
        Zqdot(s.Get("Z_qdot")),
        Zwdot(s.Get("Z_wdot")),
        Zqq(s.Get("Z_qabsq")),
        Zww(s.Get("Z_wabsw")),
        Zvq(s.Get("Z_vq")),
        Zvw(s.Get("Z_vw")),
        Mvv(s.Get("M_vv")),
        Zvv(s.Get("Z_vv")),
        xG(s.Get("x_G")),
        zG(s.Get("z_G")),
        xB(s.Get("x_B")),
        zB(s.Get("z_B")),
        W(s.Get("W")),
        B0(s.Get("B0")),
        m(s.Get("m")),
        Iyy(s.Get("I_yy")),
        v(s.Get("v")) {}
  double Mqdot, Mwdot, Mqq, Mww, Mvq, Mvw, Zqdot, Zwdot, Zqq, Zww, Zvq, Zvw, Mvv, Zvv;
  double xG, zG, xB, zB, W, B0, m, Iyy, v;
};

/// xdot of (17) (with v^2 Z_vv u), by collecting the accelerations of each equation on the
/// left and solving the 2 x 2 system by Cramer's rule.
Eigen::Vector4d Equation17(const P& p, const Eigen::Vector4d& x, double u) {
  const double w = x[0], q = x[1], th = x[3];
  // Heave: m(wdot - v q - xG qdot - zG q^2) = Zq|q| q|q| + (W - B0) cos th + Zvq v q
  //          + Zw|w| w|w| + Zvw v w + v^2 Zvv u + Zqdot qdot + Zwdot wdot
  const double a11 = p.m - p.Zwdot, a12 = -p.m * p.xG - p.Zqdot;
  const double r1 = p.m * p.v * q + p.m * p.zG * q * q + p.Zqq * q * std::abs(q) +
                    (p.W - p.B0) * std::cos(th) + p.Zvq * p.v * q + p.Zww * w * std::abs(w) +
                    p.Zvw * p.v * w + p.v * p.v * p.Zvv * u;
  // Pitch: Iyy qdot + m(xG(v q - wdot) + zG w q) = Mqdot qdot + Mwdot wdot + Mvq v q + Mvw v w
  //          + Mq|q| q|q| + Mw|w| w|w| + Mvv v^2 u - (xG W - xB B0) cos th - (zG W - zB B0) sin th
  const double a21 = -p.m * p.xG - p.Mwdot, a22 = p.Iyy - p.Mqdot;
  const double r2 = -p.m * p.xG * p.v * q - p.m * p.zG * w * q + p.Mvq * p.v * q + p.Mvw * p.v * w +
                    p.Mqq * q * std::abs(q) + p.Mww * w * std::abs(w) + p.Mvv * p.v * p.v * u -
                    (p.xG * p.W - p.xB * p.B0) * std::cos(th) -
                    (p.zG * p.W - p.zB * p.B0) * std::sin(th);
  const double det = a11 * a22 - a12 * a21;
  Eigen::Vector4d xdot;
  xdot[0] = (r1 * a22 - a12 * r2) / det;
  xdot[1] = (a11 * r2 - a21 * r1) / det;
  xdot[2] = w * std::cos(th) - p.v * std::sin(th);
  xdot[3] = q;
  return xdot;
}

/// Residuals of the two dynamic equations of (17) exactly as printed, at (x, u, xdot).
Eigen::Vector2d Equation17Residual(const P& p, const Eigen::Vector4d& x, double u,
                                   const Eigen::Vector4d& xdot) {
  const double w = x[0], q = x[1], th = x[3], wd = xdot[0], qd = xdot[1];
  const double heave_lhs = p.m * (wd - p.v * q - p.xG * qd - p.zG * q * q);
  const double heave_rhs = p.Zqq * q * std::abs(q) + (p.W - p.B0) * std::cos(th) + p.Zvq * p.v * q +
                           p.Zww * w * std::abs(w) + p.Zvw * p.v * w + p.v * p.v * p.Zvv * u +
                           p.Zqdot * qd + p.Zwdot * wd;
  const double pitch_lhs = p.Iyy * qd + p.m * (p.xG * (p.v * q - wd) + p.zG * w * q);
  const double pitch_rhs = p.Mqdot * qd + p.Mwdot * wd + p.Mvq * p.v * q + p.Mvw * p.v * w +
                           p.Mqq * q * std::abs(q) + p.Mww * w * std::abs(w) +
                           p.Mvv * p.v * p.v * u - (p.xG * p.W - p.xB * p.B0) * std::cos(th) -
                           (p.zG * p.W - p.zB * p.B0) * std::sin(th);
  return {(heave_lhs - heave_rhs) / (std::abs(heave_lhs) + std::abs(heave_rhs) + 1.0),
          (pitch_lhs - pitch_rhs) / (std::abs(pitch_lhs) + std::abs(pitch_rhs) + 1.0)};
}

/// A parameter set with every entry of Tables I-II perturbed (and nonzero x_G, x_B, z_B so that
/// every term of (17) is exercised).
ParameterSet Perturbed(std::uint64_t seed) {
  const ParameterSet defaults = Rov::DefaultParameters();
  ParameterSet p = defaults;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  for (const auto& [name, value] : defaults.values())
    if (name != "v") p.Set(name, value * u(rng));
  p.Set("x_G", 0.01 * u(rng));
  p.Set("x_B", -0.02 * u(rng));
  p.Set("z_B", -0.005 * u(rng));
  return p;
}

class RovFixture : public ::testing::Test {
 protected:
  Eigen::Vector4d Xdot(const Model& m, const Eigen::Vector4d& x, double u) const {
    Eigen::Vector4d f;
    Eigen::Matrix<double, 4, 1> b1;
    m.Drift(x, f);
    m.InputMatrix(x, b1);
    return f + b1 * u;
  }
};
using rov = RovFixture;

TEST_F(rov, TruthMatchesIndependentEquation17) {
  for (std::uint64_t seed : {0u, 1u, 2u, 3u}) {
    const ParameterSet params = seed == 0 ? Rov::DefaultParameters() : Perturbed(seed);
    const auto model = CreateModel("rov", &params);
    const P p(params);
    std::mt19937_64 rng(seed + 40);
    for (const auto& x : testing::SampleStates(*model, 300, seed + 7)) {
      const double u = std::uniform_real_distribution<double>(-0.8, 0.8)(rng);
      const Eigen::Vector4d xdot = Xdot(*model, x, u);
      const Eigen::Vector4d expected = Equation17(p, x, u);
      EXPECT_LE((xdot - expected).cwiseAbs().maxCoeff(),
                1e-13 * (1.0 + expected.cwiseAbs().maxCoeff()))
          << "seed " << seed << " x = " << x.transpose();
      EXPECT_LE(Equation17Residual(p, x, u, xdot).cwiseAbs().maxCoeff(), 1e-13);
    }
  }
}

TEST_F(rov, EveryFactorizationIsValidForPerturbedParameters) {
  // The Monte Carlo draws parameters in [0.5 p, 1.5 p]: the factorizations must hold there too.
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    const ParameterSet params = Perturbed(seed);
    const auto model = CreateModel("rov", &params);
    for (int k = 0; k < model->num_factorizations(); ++k)
      for (const auto& x : testing::SampleStates(*model, 200, seed))
        ASSERT_LE(testing::SdcIdentityError(*model, k, x, Eigen::VectorXd::Constant(1, 0.3),
                                            Eigen::Vector2d(0.1, -0.2)),
                  1e-12)
            << model->factorization_names()[k] << " x = " << x.transpose();
  }
}

TEST_F(rov, FactorizationsAreTheDocumentedOnes) {
  const auto m = CreateModel("rov");
  EXPECT_EQ(m->factorization_names(),
            (std::vector<std::string>{"paper", "depth_split", "generic"}));
  const P p(m->parameters());
  const Eigen::Matrix2d M{{p.m - p.Zwdot, -p.m * p.xG - p.Zqdot},
                          {-p.m * p.xG - p.Mwdot, p.Iyy - p.Mqdot}};
  Eigen::Vector4d x(0.3, -0.2, 4.0, 0.7);
  const double w = x[0], q = x[1], th = x[3];
  Eigen::Matrix4d F;
  m->Sdc(0, x, F);
  // Rows 1-2 of "paper": M^-1 [F1' F2'] with F1', F2' of the corrected (18).
  Eigen::Matrix<double, 2, 4> Fp;
  Fp << p.Zww * std::abs(w) + p.Zvw * p.v,
      p.Zqq * std::abs(q) + p.Zvq * p.v + p.m * (p.zG * q + p.v), 0,
      (p.W - p.B0) * (std::cos(th) - 1) / th,  //
      p.Mww * std::abs(w) + p.Mvw * p.v,
      p.Mqq * std::abs(q) + p.Mvq * p.v - p.m * (p.xG * p.v + p.zG * w), 0,
      ((p.xB * p.B0 - p.xG * p.W) * (std::cos(th) - 1) -
       (p.zG * p.W - p.zB * p.B0) * std::sin(th)) /
          th;
  const Eigen::Matrix<double, 2, 4> top = M.lu().solve(Fp);
  EXPECT_LE((F.topRows<2>() - top).cwiseAbs().maxCoeff(), 1e-13 * top.cwiseAbs().maxCoeff());
  const Eigen::RowVector4d row3(std::cos(th), 0, 0, -p.v * std::sin(th) / th), row4(0, 1, 0, 0);
  EXPECT_LE((F.row(2) - row3).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(F.row(3), row4);
  // "depth_split" differs only in row 3: [1, 0, 0, ((cos th - 1) w - v sin th)/th].
  Eigen::Matrix4d G;
  m->Sdc(1, x, G);
  EXPECT_EQ(G.topRows<2>(), F.topRows<2>());
  EXPECT_EQ(G.row(3), F.row(3));
  const Eigen::RowVector4d split(1, 0, 0, ((std::cos(th) - 1) * w - p.v * std::sin(th)) / th);
  EXPECT_LE((G.row(2) - split).cwiseAbs().maxCoeff(), 1e-15);
}

TEST_F(rov, RemovableSingularitiesAreContinuousAtZeroPitch) {
  const auto m = CreateModel("rov");
  Eigen::Matrix4d F0, F1;
  for (int k = 0; k < m->num_factorizations(); ++k) {
    Eigen::Vector4d x(0.4, -0.3, 2.0, 0.0);
    m->Sdc(k, x, F0);
    EXPECT_TRUE(F0.allFinite());
    for (double th : {1e-300, 1e-12, -1e-9, 1e-6}) {
      x[3] = th;
      m->Sdc(k, x, F1);
      // Lipschitz in theta with a modest constant (the entries vary like -theta w / 2).
      EXPECT_LE((F1 - F0).cwiseAbs().maxCoeff(), 10 * std::abs(th) + 1e-15)
          << m->factorization_names()[k] << " theta = " << th;
    }
    // Across the switch to the Taylor series at |theta| = 0.1: continuous to rounding.
    x[3] = std::nextafter(0.1, 0.0);
    m->Sdc(k, x, F0);
    x[3] = 0.1;
    m->Sdc(k, x, F1);
    EXPECT_LE((F1 - F0).cwiseAbs().maxCoeff(), 1e-14) << m->factorization_names()[k];
  }
}

TEST_F(rov, SeriesHelpersMatchClosedFormsAndTheirDerivatives) {
  for (double th : {1e-8, 1e-4, 0.03, 0.0999, 0.1, 0.5, 1.5, -0.07}) {
    EXPECT_NEAR(Sinc(th), std::sin(th) / th, 2e-16);
    // Reference without cancellation: cos th - 1 = -2 sin^2(th/2).
    const double s2 = std::sin(th / 2);
    EXPECT_NEAR(CosM1OverX(th), -2 * s2 * s2 / th, 1e-16 + 1e-15 * std::abs(th));
    // The naive quotient agrees up to its own cancellation error (~eps / |th|).
    EXPECT_NEAR(CosM1OverX(th), (std::cos(th) - 1) / th, 1e-15 + 2.3e-16 / std::abs(th));
    // Jet derivatives: d/dth sinc = (th cos th - sin th)/th^2 ~ -th/3.
    const ceres::Jet<double, 1> j(th, 0);
    const double dsinc = Sinc(j).v[0];
    const double dref = std::abs(th) < 1e-3 ? -th / 3 + std::pow(th, 3) / 30
                                            : (th * std::cos(th) - std::sin(th)) / (th * th);
    EXPECT_NEAR(dsinc, dref, 1e-12) << th;
    // d/dth (cos th - 1)/th = (-th sin th - cos th + 1)/th^2 ~ -1/2.
    const double dcm1 = CosM1OverX(j).v[0];
    const double dref2 = std::abs(th) < 1e-3 ? -0.5 + th * th / 8
                                             : (-th * std::sin(th) - std::cos(th) + 1) / (th * th);
    EXPECT_NEAR(dcm1, dref2, 1e-10) << th;
  }
  EXPECT_EQ(Sinc(0.0), 1.0);
  EXPECT_EQ(CosM1OverX(0.0), 0.0);
}

TEST_F(rov, LinearizationAtTheOriginHasTheKnownStructure) {
  const auto m = CreateModel("rov");
  const P p(m->parameters());
  Eigen::Matrix4d J;
  m->DriftJacobian(Eigen::Vector4d::Zero(), J);
  const Eigen::Matrix2d M{{p.m - p.Zwdot, -p.m * p.xG - p.Zqdot},
                          {-p.m * p.xG - p.Mwdot, p.Iyy - p.Mqdot}};
  // d rhs/dx at 0: the |.| terms and q^2, w q vanish; cos -> 0, sin -> theta.
  Eigen::Matrix<double, 2, 4> D;
  D << p.Zvw * p.v, p.Zvq * p.v + p.m * p.v, 0, 0,  //
      p.Mvw * p.v, p.Mvq * p.v - p.m * p.xG * p.v, 0, -(p.zG * p.W - p.zB * p.B0);
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A.topRows<2>() = M.inverse() * D;
  A.row(2) << 1, 0, 0, -p.v;
  A.row(3) << 0, 1, 0, 0;
  EXPECT_LE((J - A).cwiseAbs().maxCoeff(), 1e-14 * A.cwiseAbs().maxCoeff()) << J << "\n\n" << A;
  EXPECT_TRUE(J.col(2).isZero(0.0)) << "depth does not feed back";
}

TEST_F(rov, ConstantDisturbanceIsTheNetBuoyancyD1) {
  const auto m = CreateModel("rov");
  const P p(m->parameters());
  Eigen::Vector2d d1;
  m->ConstantDisturbance(d1);
  const Eigen::Matrix2d M{{p.m - p.Zwdot, -p.m * p.xG - p.Zqdot},
                          {-p.m * p.xG - p.Mwdot, p.Iyy - p.Mqdot}};
  const Eigen::Vector2d expected =
      M.lu().solve(Eigen::Vector2d(p.W - p.B0, p.xB * p.B0 - p.xG * p.W));
  EXPECT_LE((d1 - expected).cwiseAbs().maxCoeff(), 1e-15);
  // Tables I-II: M = [65.98 1.93; 1.93 8.33], W - B0 = -7 N (positively buoyant).
  EXPECT_NEAR(d1[0], -7.0 * 8.33 / (65.98 * 8.33 - 1.93 * 1.93), 1e-15);
  // f(0) = b2 d1 (the origin is an equilibrium of the biased plant).
  Eigen::Vector4d f;
  m->Drift(Eigen::Vector4d::Zero(), f);
  EXPECT_LE((f.head<2>() - d1).cwiseAbs().maxCoeff(), 1e-16);
  EXPECT_EQ(f.tail<2>(), Eigen::Vector2d::Zero());
  Eigen::Matrix<double, 4, 2> b2;
  m->DisturbanceMatrix(Eigen::Vector4d::Zero(), b2);
  EXPECT_EQ(b2, (Eigen::Matrix<double, 4, 2>() << 1, 0, 0, 1, 0, 0, 0, 0).finished());
}

TEST_F(rov, InputIsTheFinAngleBoundedAt45Degrees) {
  const auto m = CreateModel("rov");
  ASSERT_EQ(m->num_inputs(), 1);
  EXPECT_EQ(m->input_names()[0], "fin_angle");
  EXPECT_EQ(m->state_names(), (std::vector<std::string>{"w", "q", "z", "theta"}));
  EXPECT_DOUBLE_EQ(m->input_bounds()[0].upper, std::numbers::pi / 4);
  EXPECT_DOUBLE_EQ(m->input_bounds()[0].lower, -std::numbers::pi / 4);
  const P p(m->parameters());
  Eigen::Vector4d b1;
  m->InputMatrix(Eigen::Vector4d(1, 2, 3, 0.4), b1);
  const Eigen::Matrix2d M{{p.m - p.Zwdot, -p.m * p.xG - p.Zqdot},
                          {-p.m * p.xG - p.Mwdot, p.Iyy - p.Mqdot}};
  const Eigen::Vector2d expected = M.lu().solve(p.v * p.v * Eigen::Vector2d(p.Zvv, p.Mvv));
  EXPECT_LE((b1.head<2>() - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(b1.tail<2>(), Eigen::Vector2d::Zero());
}

TEST_F(rov, DefaultsAreTablesIAndIIAndMatchTheShippedYaml) {
  const ParameterSet defaults = Rov::DefaultParameters();
  EXPECT_EQ(defaults.size(), 23u);
  EXPECT_EQ(defaults.Get("M_qabsq"), -188.0);
  EXPECT_EQ(defaults.Get("Z_wabsw"), -131.0);
  EXPECT_EQ(defaults.Get("z_G"), 0.0196);
  EXPECT_EQ(defaults.Get("I_yy"), 3.45);
  EXPECT_EQ(defaults.Get("v"), 2.0);
  const ParameterSet yaml = ParameterSet::FromYamlFile(testing::SourcePath("models/data/rov.yaml"));
  ASSERT_EQ(yaml.size(), defaults.size());
  for (const auto& [name, value] : defaults.values()) {
    ASSERT_TRUE(yaml.Has(name)) << name;
    EXPECT_EQ(yaml.Get(name), value) << name;
  }
}

TEST_F(rov, ForwardSpeedIsAFixedParameter) {
  EXPECT_EQ(CreateModel("rov")->fixed_parameters(), std::vector<std::string>{"v"});
}

TEST_F(rov, SingularMassMatrixIsRejected) {
  ParameterSet p = Rov::DefaultParameters();
  // det M = (m - Z_wdot)(I_yy - M_qdot) - (Z_qdot)(M_wdot) with x_G = 0: make it zero.
  const double a11 = p.Get("m") - p.Get("Z_wdot"), a12 = -p.Get("Z_qdot"), a21 = -p.Get("M_wdot");
  p.Set("I_yy", a12 * a21 / a11 + p.Get("M_qdot"));
  try {
    CreateModel("rov", &p);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos) << e.what();
  }
}

TEST_F(rov, WithParametersChangesTheDynamics) {
  const auto nominal = CreateModel("rov");
  ParameterSet heavier;
  heavier.Set("W", 320.0);  // now negatively buoyant: d1 changes sign
  const auto sinking = nominal->WithParameters(heavier);
  Eigen::Vector2d d_nominal, d_sinking;
  nominal->ConstantDisturbance(d_nominal);
  sinking->ConstantDisturbance(d_sinking);
  EXPECT_LT(d_nominal[0], 0);
  EXPECT_GT(d_sinking[0], 0);
  EXPECT_EQ(sinking->parameters().Get("W"), 320.0);
  EXPECT_EQ(sinking->parameters().Get("B0"), 306.0);
}

}  // namespace
}  // namespace etsdre
