// Expression models: formulas compiled by GiNaC into tapes reproduce the built-in models they
// transcribe (values, symbolic Jacobians against forward-mode AD of the tape, SDC matrices, whole
// closed-loop runs and the ROA level c*), and every bad formula is an error naming its key.
#include "etsdre/models/expression_model.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "etsdre/models/registry.h"
#include "etsdre/synthesis/scenario/scenario.h"
#include "etsdre/verify/roa/interval_field.h"
#include "etsdre/verify/roa/roa_analysis.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

Scenario Load(const char* file, const std::vector<std::string>& sets = {}) {
  return LoadScenario(testing::SourcePath(file), sets);
}

// Deterministic sample states with entries in [-scale, scale].
std::vector<Eigen::VectorXd> SamplePoints(int n, double scale) {
  std::vector<Eigen::VectorXd> points;
  for (int k = 0; k < 12; ++k) {
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = scale * std::sin(2.1 * k + 1.7 * i + 0.3 * k * i);
    points.push_back(x);
  }
  points.push_back(Eigen::VectorXd::Zero(n));
  return points;
}

double RelativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / (1.0 + b.cwiseAbs().maxCoeff());
}

// Every evaluation of `e` agrees with `ref` to `tol` (relative to the entries' size).
void ExpectSameModel(const Model& e, const Model& ref, double scale, double tol) {
  const int n = ref.num_states(), m = ref.num_inputs(), q = ref.num_disturbances();
  ASSERT_EQ(e.num_states(), n);
  ASSERT_EQ(e.num_inputs(), m);
  ASSERT_EQ(e.num_disturbances(), q);
  EXPECT_EQ(e.state_names(), ref.state_names());
  EXPECT_EQ(e.input_names(), ref.input_names());
  EXPECT_EQ(e.state_units(), ref.state_units());
  EXPECT_EQ(e.input_units(), ref.input_units());
  EXPECT_EQ(e.factorization_names(), ref.factorization_names());
  EXPECT_EQ(e.fixed_parameters(), ref.fixed_parameters());
  for (int j = 0; j < m; ++j) {
    EXPECT_EQ(e.input_bounds()[j].lower, ref.input_bounds()[j].lower);
    EXPECT_EQ(e.input_bounds()[j].upper, ref.input_bounds()[j].upper);
  }
  Eigen::VectorXd w0e(q), w0r(q);
  e.ConstantDisturbance(w0e);
  ref.ConstantDisturbance(w0r);
  if (q > 0) {
    EXPECT_LE(RelativeDifference(w0e, w0r), tol);
  }
  for (const Eigen::VectorXd& x : SamplePoints(n, scale)) {
    SCOPED_TRACE(::testing::Message() << "x = " << x.transpose());
    Eigen::VectorXd fe(n), fr(n);
    e.Drift(x, fe);
    ref.Drift(x, fr);
    EXPECT_LE(RelativeDifference(fe, fr), tol);
    Eigen::MatrixXd Je(n, n), Jr(n, n);
    e.DriftJacobian(x, Je);
    ref.DriftJacobian(x, Jr);
    EXPECT_LE(RelativeDifference(Je, Jr), tol);
    if (m > 0) {
      Eigen::MatrixXd be(n, m), br(n, m);
      e.InputMatrix(x, be);
      ref.InputMatrix(x, br);
      EXPECT_LE(RelativeDifference(be, br), tol);
    }
    if (q > 0) {
      Eigen::MatrixXd be(n, q), br(n, q);
      e.DisturbanceMatrix(x, be);
      ref.DisturbanceMatrix(x, br);
      EXPECT_LE(RelativeDifference(be, br), tol);
    }
    for (int k = 0; k < ref.num_factorizations(); ++k) {
      Eigen::MatrixXd Fe(n, n), Fr(n, n);
      e.Sdc(k, x, Fe);
      ref.Sdc(k, x, Fr);
      EXPECT_LE(RelativeDifference(Fe, Fr), tol) << "factorization " << k;
    }
  }
}

TEST(expression_model, ParriloAsFormulasIsTheBuiltIn) {
  const Scenario s = Load("scenarios/roa/parrilo-expr.yaml");
  ExpectSameModel(*s.design, *CreateModel("parrilo"), 3.0, 1e-15);
}

TEST(expression_model, PendulumAsFormulasIsTheBuiltIn) {
  const Scenario s = Load("scenarios/pendulum-expr.yaml");
  ExpectSameModel(*s.design, *CreateModel("pendulum"), 2.0, 1e-15);
}

// The ROV's M^-1 is an LU solve in the built-in and the adjugate in the formulas: rounding only.
TEST(expression_model, RovAsFormulasIsTheBuiltInAlsoForOtherParameters) {
  const Scenario s = Load("scenarios/rov-expr.yaml");
  const auto rov = CreateModel("rov");
  ExpectSameModel(*s.design, *rov, 1.0, 1e-13);
  // Parameters drawn by a Monte Carlo go through WithParameters (x_G != 0 couples M).
  ParameterSet p = rov->parameters();
  p.Set("x_G", 0.01);
  p.Set("m", 33.0);
  p.Set("Z_wabsw", -150.0);
  ExpectSameModel(*s.design->WithParameters(p), *rov->WithParameters(p), 1.0, 1e-13);
}

// Independent check of the symbolic Jacobian: forward-mode AD (ceres::Jet) through the f tape.
TEST(expression_model, SymbolicJacobianEqualsJetsThroughTheTape) {
  const Scenario s = Load("scenarios/rov-expr.yaml");
  const auto& e = dynamic_cast<const ExpressionModel&>(*s.design);
  using Jet = ceres::Jet<double, 4>;
  std::vector<Jet> work(e.program().max_slots);
  for (const Eigen::VectorXd& x : SamplePoints(4, 1.0)) {
    Jet xj[4], fj[4], Jj[16];
    for (int i = 0; i < 4; ++i) xj[i] = Jet(x[i], i);
    e.EvaluateDrift<Jet>(xj, fj, Jj, work.data());
    Eigen::MatrixXd J(4, 4);
    e.DriftJacobian(x, J);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(fj[i].v[j], J(i, j), 1e-12 * (1 + std::abs(J(i, j))));
  }
}

void ExpectSameRun(const char* builtin, const char* expression) {
  const RunResult a = RunClosedLoop(BuildLoop(Load(builtin)).spec);
  const RunResult b = RunClosedLoop(BuildLoop(Load(expression)).spec);
  ASSERT_EQ(a.status, RunStatus::kOk) << a.message;
  ASSERT_EQ(b.status, RunStatus::kOk) << b.message;
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.transmissions, b.transmissions);
  EXPECT_EQ(a.transmitted, b.transmitted);
  EXPECT_NEAR(b.cost, a.cost, 1e-9 * a.cost);
  EXPECT_NEAR(b.cost_u, a.cost_u, 1e-9 * a.cost_u);
}

TEST(expression_model, PendulumRunIsTheBuiltInRun) {
  ExpectSameRun("scenarios/pendulum.yaml", "scenarios/pendulum-expr.yaml");
}

TEST(expression_model, RovRunIsTheBuiltInRun) {
  ExpectSameRun("scenarios/rov-paper.yaml", "scenarios/rov-expr.yaml");
}

TEST(expression_model, ParriloLevelSetAndCertificateAreTheBuiltIns) {
  const std::vector<std::string> fast = {"roa.validation.enabled=false", "roa.true_region_grid=0"};
  RoaProblem pa = BuildRoaProblem(Load("scenarios/roa/parrilo.yaml", fast));
  RoaProblem pb = BuildRoaProblem(Load("scenarios/roa/parrilo-expr.yaml", fast));
  const RoaReport a = RunRoa(pa);
  const RoaReport b = RunRoa(pb);
  ASSERT_EQ(b.level.status, LevelSetStatus::kOk) << b.level.message;
  EXPECT_NEAR(b.level.c_star, a.level.c_star, 1e-9 * a.level.c_star);
  EXPECT_NEAR(b.level.c_star, 7.11147, 5e-6);
  ASSERT_TRUE(b.certificate.ran) << b.certificate.reason;
  EXPECT_LE(b.certificate.certified_c, b.level.c_star);
  EXPECT_GE(b.certificate.certified_c, b.level.c_star * (1 - 1e-3 * (1 + 1e-9)));
}

// The interval extension encloses point values; functions without a rigorous enclosure refuse.
TEST(expression_model, IntervalEnclosuresContainPointValues) {
  const Scenario s = Load("scenarios/rov-expr.yaml");
  const auto g = MakeModelIntervalField(*s.design);
  ASSERT_TRUE(g);
  const Box box = {Interval(-0.3, 0.2), Interval(-0.1, 0.4), Interval(-2, 1), Interval(-0.5, 0.3)};
  Interval gi[4], Ji[16];
  g->Enclose(box, gi, Ji);
  for (const Eigen::VectorXd& u : SamplePoints(4, 1.0)) {
    Eigen::VectorXd x(4);
    for (int i = 0; i < 4; ++i)
      x[i] = box[i].lower() + (box[i].upper() - box[i].lower()) * 0.5 * (1 + u[i]);
    Eigen::VectorXd f(4);
    Eigen::MatrixXd J(4, 4);
    s.design->Drift(x, f);
    s.design->DriftJacobian(x, J);
    for (int i = 0; i < 4; ++i) {
      EXPECT_TRUE(boost::numeric::in(f[i], gi[i])) << i;
      for (int j = 0; j < 4; ++j) EXPECT_TRUE(boost::numeric::in(J(i, j), Ji[i * 4 + j]));
    }
  }
  const Scenario t =
      Load("scenarios/roa/parrilo-expr.yaml", {"model.f=[-x + y, -tanh(y) - x^3]", "model.sdc={}"});
  EXPECT_FALSE(MakeModelIntervalField(*t.design));
}

const char* kSmall = R"(
name: small
model:
  states: [{name: x, unit: m}, v]
  inputs: [{name: u, unit: N, lower: -1, upper: 1}]
  parameters: {k: 2}
  f: [v, -k*sin(x) - v]
  b1: [0, 1]
  sdc:
    sinc: [[0, 1], [-k*sinc(x), -1]]
plant: {initial_state: [0.1, 0]}
reference: [{state: x, type: constant, initial: 0}]
controller: {gamma: 10}
simulation: {t_final: 1}
)";

void ExpectError(const std::vector<std::string>& sets, const std::vector<std::string>& fragments) {
  try {
    LoadScenarioText(kSmall, "case.yaml", sets);
    FAIL() << "no error for " << sets.back();
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    for (const auto& f : fragments)
      EXPECT_NE(m.find(f), std::string::npos) << "'" << f << "' not in: " << m;
  }
}

TEST(expression_model, BadFormulasNameTheirKey) {
  ExpectError({"model.f=[v, -k*sin(x) - vv]"},
              {"case.yaml", "key 'model.f[1]'", "unknown symbol 'vv'", "column 13"});
  ExpectError({"model.f=[v, -k*sin(x - v]"}, {"key 'model.f[1]'", "parse error at column"});
  ExpectError({"model.f=[v, 2x]"}, {"key 'model.f[1]'", "column 2"});
  ExpectError({"model.f=[v, sinh(x)]"}, {"key 'model.f[1]'", "unknown function 'sinh'"});
  ExpectError({"model.f=[v]"}, {"key 'model.f'", "2 formulas"});
  ExpectError({"model.b1=[[0, 1], [1, 0]]"}, {"key 'model.b1[0]'", "2 rows of 1"});
  ExpectError({"model.b1=[0]"}, {"key 'model.b1'", "got 1 rows"});
  ExpectError({"model.states=[x, x]"}, {"key 'model.states[1].name'", "duplicate name 'x'"});
  ExpectError({"model.parameters={v: 1}"}, {"key 'model.parameters.v'", "duplicate"});
  ExpectError({"model.states=[x, sin]"}, {"key 'model.states[1].name'", "function"});
  ExpectError({"model.f=[v + 1, -k*sin(x) - v]"}, {"key 'model.f'", "not an equilibrium"});
  ExpectError({"model.sdc.sinc=[[0, 1], [-k*sinc(x), -2]]"},
              {"key 'model.sdc.sinc'", "not an SDC factorization"});
  ExpectError({"model.sdc.sinc=[[0, 1], [-k*sin(x)/x, -1]]"},
              {"key 'model.sdc.sinc'", "not finite at the origin"});
  ExpectError({"model.f=[v, -k*sinc(x)*x - v]"}, {"key 'model.f[1]'", "no derivative"});
  ExpectError({"model.f=[v, -k*x^(1/3) - v]"}, {"key 'model.f[1]'", "exponents"});
  ExpectError({"model.disturbances=[w]", "model.b2=[0, 1]", "model.w0=[x]"},
              {"key 'model.w0[0]'", "parameters only"});
  ExpectError({"model.plugin=x.so"}, {"key 'model.plugin'", "no plugin"});
  ExpectError({"model.fixed_parameters=[c]"}, {"key 'model.fixed_parameters'", "not a parameter"});
  ExpectError({"model.inputs=[{name: u, lower: 1, upper: -1}]"},
              {"key 'model.inputs[0]'", "lower < upper"});
  try {
    LoadScenarioText("model: {name: rov, states: [x]}\nplant: {}\n", "case.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("model.states"), std::string::npos) << e.what();
  }
}

TEST(expression_model, ResolvedScenarioLoadsBackEqual) {
  for (const char* file : {"scenarios/rov-expr.yaml", "scenarios/pendulum-expr.yaml",
                           "scenarios/roa/parrilo-expr.yaml"}) {
    const Scenario s = Load(file);
    const Scenario again = LoadScenarioText(ScenarioToYaml(s), "again.yaml");
    EXPECT_TRUE(again.spec == s.spec) << file;
    EXPECT_EQ(ScenarioToYaml(again), ScenarioToYaml(s));
  }
}

// Plant parameters override the declared values; fixed parameters are the model's.
TEST(expression_model, PlantParametersAndSmallModelWork) {
  const Scenario s = LoadScenarioText(kSmall, "case.yaml", {"plant.parameters={k: 3}"});
  EXPECT_EQ(s.design->parameters().Get("k"), 2.0);
  EXPECT_EQ(s.plant->parameters().Get("k"), 3.0);
  Eigen::VectorXd x(2), f(2);
  x << 0.4, -0.2;
  s.plant->Drift(x, f);
  EXPECT_DOUBLE_EQ(f[1], -3.0 * std::sin(0.4) + 0.2);
  EXPECT_EQ(s.design->state_units(), (std::vector<std::string>{"m", ""}));
  const RunResult r = RunClosedLoop(BuildLoop(s).spec);
  EXPECT_EQ(r.status, RunStatus::kOk) << r.message;
}

}  // namespace
}  // namespace etsdre
