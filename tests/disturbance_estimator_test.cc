// DisturbanceEstimator (synthesis/control/disturbance_estimator.h): on the ROV with the fin rate
// held between samples, the estimate stays at the design's w0 when the plant is the design model
// (to the integration tolerances), converges within a few samples to the constant disturbance of
// a plant that carries another one (w0 + w, and W scaled by 1.1), with the error shrinking by
// (1 - L) per sample; options are validated; on the shipped offset-free scenarios the default
// computation (8th-order pair, Taylor sum for S) agrees with the reference computation (5th-order
// pair, Van Loan exponential) to the tolerance the header derives.
#include "etsdre/synthesis/control/disturbance_estimator.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/QR>
#include <cmath>
#include <cstdio>
#include <memory>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/synthesis/simulation/integrator.h"
#include "rov_test_plants.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

constexpr double kT = 0.2;

/// The paper's X(0) with the fin at 0.
Eigen::VectorXd PaperStart() {
  Eigen::VectorXd y(5);
  y << 0.5, 0, -1, 0, 0;
  return y;
}

Eigen::VectorXd W0(const Model& m) {
  Eigen::VectorXd w0(m.num_disturbances());
  m.ConstantDisturbance(w0);
  return w0;
}

/// Runs `samples` samples of a fin-rate sequence; returns |d_hat - target(x)|_inf after each.
template <class Target>
std::vector<double> Errors(const Model& design, HeldPlant& plant, Target&& target, double gain,
                           int samples) {
  DisturbanceEstimator est(design, /*augmented=*/true, kT, {.gain = gain});
  std::vector<double> err;
  for (int i = 0; i < samples; ++i) {
    est.Update(plant.x(), plant.u());
    EXPECT_TRUE(est.ok());
    err.push_back((est.estimate() - target(plant.x())).cwiseAbs().maxCoeff());
    const double rate = 0.05 * std::sin(0.7 * i);  // a varied held command
    Eigen::VectorXd cmd(1);
    cmd << rate;
    est.Hold(cmd);
    plant.Step(rate);
  }
  return err;
}

TEST(disturbance_estimator, NominalPlantKeepsTheDesignDisturbance) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  HeldPlant plant(*rov, Eigen::VectorXd::Zero(2), PaperStart(), kT);
  const Eigen::VectorXd w0 = W0(*rov);
  const std::vector<double> err = Errors(
      *rov, plant, [&](const auto&) { return w0; }, 0.5, 20);
  EXPECT_EQ(err[0], 0.0);  // d_hat_0 = w0
  for (double e : err) EXPECT_LT(e, 1e-7 * W0(*rov).cwiseAbs().maxCoeff());
}

// A plant = design + b2 w: the difference is exactly a constant disturbance, w0 + w.
TEST(disturbance_estimator, ConvergesToAnotherConstantDisturbance) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  const Eigen::VectorXd w = 0.3 * W0(*rov);
  for (double gain : {1.0, 0.5}) {
    HeldPlant plant(*rov, w, PaperStart(), kT);
    const Eigen::VectorXd target = W0(*rov) + w;
    const std::vector<double> err = Errors(
        *rov, plant, [&](const auto&) { return target; }, gain, 15);
    const double e0 = err[0];
    EXPECT_NEAR(e0, w.cwiseAbs().maxCoeff(), 1e-15);
    if (gain == 1.0) {
      // Not one-step: S is the linearization at the last sample (ratio about 0.07 per sample).
      EXPECT_LT(err[4], 1e-4 * e0);
      // Down to the integration floor: the prediction's rtol 1e-10 over a sample times
      // |S^+| ~ 1/T (4.4e-11 absolute, 1.4e-9 of e0, measured with dop853.h).
      EXPECT_LT(err.back(), 5e-9 * e0);
    } else {
      // Contraction by (1 - L) per sample.
      for (int k = 1; k < 15; ++k) EXPECT_LT(err[k], 1.1 * std::pow(0.5, k) * e0) << k;
    }
  }
}

// W scaled by 1.1 (net buoyancy W - B0 from -7 N to +22.9 N): the plant's w0 differs in sign
// from the design's. W also enters through cos(theta) and the righting moment, so the plant is the
// design plus the state-dependent equivalent disturbance
//     d_eq(x) = w0_design + b2^+ (f_plant(x) - f_design(x)),
// which d_hat follows (while the open-loop pitch drifts from 0 to 0.28 rad in 5 samples).
TEST(disturbance_estimator, ConvergesToAPlantWithOtherWeight) {
  const std::unique_ptr<Model> rov = CreateModel("rov");
  ParameterSet p = rov->parameters();
  p.Set("W", 1.1 * p.Get("W"));
  const std::unique_ptr<Model> heavy = rov->WithParameters(p);
  HeldPlant plant(*heavy, Eigen::VectorXd::Zero(2), PaperStart(), kT);
  const Eigen::VectorXd w0 = W0(*rov);
  const auto d_eq = [&](const Eigen::VectorXd& x) {
    Eigen::VectorXd fp(4), fd(4);
    Eigen::MatrixXd b2(4, 2);
    heavy->Drift(x, fp);
    rov->Drift(x, fd);
    rov->DisturbanceMatrix(x, b2);
    return Eigen::VectorXd(w0 + b2.completeOrthogonalDecomposition().solve(fp - fd));
  };
  const double gap = (w0 - W0(*heavy)).cwiseAbs().maxCoeff();
  const std::vector<double> err = Errors(*rov, plant, d_eq, 0.5, 15);
  EXPECT_NEAR(err[0], gap, 1e-12);  // at theta = 0, d_eq = the plant's w0
  for (int k = 5; k < 15; ++k) EXPECT_LT(err[k], 0.05 * gap) << k;
}

// Every shipped offset-free design (scenarios/*.yaml with offset_free: disturbance_model), closed
// loop, run with the default and with the reference computation: the same samples transmit, the
// estimates agree to 1e-6 of |w0| at every sample and J to 2e-8 (measured: at most 2.3e-7 and
// 5e-9, rov-generator-settled; the prediction tolerance rtol 1e-10 times |S^+| ~ 1/T, echoed by
// the loop over the run). A different transmission would show as a jump in every later estimate.
TEST(disturbance_estimator, DefaultAgreesWithTheReferenceOnShippedScenarios) {
  for (const char* file :
       {"rov-offset-free.yaml", "rov-generator.yaml", "rov-generator-settled.yaml",
        "rov-packet.yaml", "rov-fig7-packet.yaml", "rov-tune-holds.yaml"}) {
    BuiltLoop b = BuildLoop(LoadScenario(testing::SourcePath(std::string("scenarios/") + file)));
    ASSERT_EQ(b.spec.controller.offset_free, OffsetFree::kDisturbanceModel) << file;
    const RunResult fast = RunClosedLoop(b.spec);
    b.spec.controller.disturbance_estimator.reference_computation = true;
    const RunResult ref = RunClosedLoop(b.spec);
    ASSERT_EQ(fast.status, RunStatus::kOk) << file << ": " << fast.message;
    ASSERT_EQ(ref.status, RunStatus::kOk) << file << ": " << ref.message;
    EXPECT_EQ(fast.transmitted, ref.transmitted) << file;
    const double scale = W0(*b.design).cwiseAbs().maxCoeff();
    const double d_err =
        (fast.disturbance_estimates - ref.disturbance_estimates).cwiseAbs().maxCoeff() / scale;
    EXPECT_LT(d_err, 1e-6) << file;
    const double j_err = std::abs(fast.cost - ref.cost) / ref.cost;
    EXPECT_LT(j_err, 2e-8) << file;
    std::printf("%s: max |d_hat - d_hat_ref| / |w0| = %.2g, |J - J_ref| / J_ref = %.2g, %d of %d\n",
                file, d_err, j_err, fast.transmissions, fast.samples);
  }
}

TEST(disturbance_estimator, OptionsAndModelsAreValidated) {
  std::string why;
  EXPECT_TRUE(DisturbanceEstimatorOptions{}.IsValid(&why)) << why;
  EXPECT_FALSE(DisturbanceEstimatorOptions{.gain = 0}.IsValid(&why));
  EXPECT_FALSE(DisturbanceEstimatorOptions{.gain = 1.5}.IsValid(&why));
  const std::unique_ptr<Model> rov = CreateModel("rov");
  EXPECT_THROW(DisturbanceEstimator(*rov, true, kT, {.gain = 2}), std::invalid_argument);
  EXPECT_THROW(DisturbanceEstimator(*rov, true, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace etsdre
