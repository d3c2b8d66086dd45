// etsdre/models/expression_model.h — a plant written as formulas (a scenario's model section),
// compiled once into evaluation tapes (models/expression_tape.h).
//
//   ExpressionModelSpec s;
//   s.states = {{"x", ""}, {"v", "m/s"}};
//   s.inputs = {{"u", "N", -1, 1}};
//   s.parameters = {{"k", 2.0}};
//   s.f = {"v", "-k*sin(x) - v"};
//   s.b1 = {{"0"}, {"1"}};
//   s.sdc = {{"sinc", {{"0", "1"}, {"-k*sinc(x)", "-1"}}}};
//   auto model = CompileExpressionModel(s);   // throws ExpressionModelError naming the key
//
// Formulas are parsed by GiNaC over the state, parameter and definition names; df/dx (and the
// Jacobian of g = f - b2 w0 for the generic SDC factorization) is derived symbolically. At run
// time nothing goes through GiNaC: each formula is a tape evaluated in double (Drift, matrices,
// Jacobian), and templated on the scalar type for Jets and intervals (EvaluateDrift below).
// Grammar, functions and checks: docs/models.md, "Models as expressions".
#pragma once

#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/models/expression_tape.h"
#include "etsdre/models/model.h"
#include "etsdre/models/parameter_set.h"

namespace etsdre {

/// A state, input or disturbance channel: its name, unit and (inputs) bounds.
struct ExpressionVariable {
  std::string name;
  std::string unit;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool operator==(const ExpressionVariable&) const = default;
};

using FormulaMatrix = std::vector<std::vector<std::string>>;  ///< rows of formulas

/// The formulas of a plant (xdot = f(x) + b1(x) u + b2(x) w, f(x) = F_k(x) x + b2(x) w0).
struct ExpressionModelSpec {
  std::string name = "expression";
  std::vector<ExpressionVariable> states, inputs, disturbances;
  std::vector<std::pair<std::string, double>> parameters;  ///< declared values (overridable)
  std::vector<std::string> fixed_parameters;               ///< kept at nominal by Monte Carlo draws
  std::vector<std::pair<std::string, std::string>> definitions;  ///< name: formula, in order
  std::vector<std::string> f;                                    ///< n formulas
  FormulaMatrix b1, b2;                                          ///< n x m, n x q
  std::vector<std::string> w0;  ///< q formulas in parameters only (empty: zero)
  std::vector<std::pair<std::string, FormulaMatrix>> sdc;  ///< named n x n SDC matrices
  bool operator==(const ExpressionModelSpec&) const = default;
};

/// Invalid formulas: `key` is the offending key relative to the model section ("f[1]",
/// "b1[0][0]", "sdc.paper[1][0]", "states[2].name", "parameters.m").
class ExpressionModelError : public std::invalid_argument {
 public:
  ExpressionModelError(std::string key, const std::string& what)
      : std::invalid_argument(what), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// The compiled formulas, shared by every parameter variant of a model.
struct ExpressionProgram {
  ExpressionModelSpec spec;
  Tape prologue;           ///< inputs: parameter values in spec order
  Tape f, b1, b2, jf, jg;  ///< bodies: inputs the states; jf = df/dx, jg = dg/dx (row-major)
  Tape w0;                 ///< constants only
  std::vector<Tape> sdc;   ///< row-major n x n each
  int max_slots = 0;       ///< the largest body
};

class ExpressionModel final : public Model {
 public:
  /// `overrides` on top of the declared parameter values; throws ExpressionModelError (key
  /// "parameters.<name>" for an unknown name, "f" when the origin is not an equilibrium).
  ExpressionModel(std::shared_ptr<const ExpressionProgram> program, const ParameterSet& overrides,
                  int quadrature_nodes = 10);

  const ExpressionProgram& program() const { return *program_; }
  /// The prologue's slots for this parameter set (the constants of every body tape).
  const std::vector<double>& constants() const { return constants_; }

  std::string name() const override { return program_->spec.name; }
  int num_states() const override { return n_; }
  int num_inputs() const override { return m_; }
  int num_disturbances() const override { return q_; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  std::vector<std::string> state_units() const override;
  std::vector<std::string> input_units() const override;
  std::vector<InputBound> input_bounds() const override;
  const ParameterSet& parameters() const override { return parameters_; }
  std::unique_ptr<Model> WithParameters(const ParameterSet& p) const override;
  std::vector<std::string> fixed_parameters() const override {
    return program_->spec.fixed_parameters;
  }

  void Drift(const VecRef& x, VecOut f) const override;
  void InputMatrix(const VecRef& x, MatOut b1) const override;
  void DisturbanceMatrix(const VecRef& x, MatOut b2) const override;
  void DriftJacobian(const VecRef& x, MatOut J) const override;
  void ConstantDisturbance(VecOut w0) const override;
  std::vector<std::string> factorization_names() const override;
  int num_factorizations() const override { return static_cast<int>(program_->sdc.size()) + 1; }
  void Sdc(int k, const VecRef& x, MatOut F) const override;

  /// f(x) and df/dx(x) (row-major, n x n) on any scalar type, with the math policy of that type
  /// (the interval certificate's, verify/roa/interval_field.cc). `work` holds max_slots.
  template <typename T, typename Math = TapeMath>
  void EvaluateDrift(const T* x, T* f, T* J, T* work) const {
    const double* c = constants_.data();
    program_->f.Run<T, Math>(x, c, work);
    for (int i = 0; i < n_; ++i) f[i] = program_->f.Output<T>(i, c, work);
    program_->jf.Run<T, Math>(x, c, work);
    for (int i = 0; i < n_ * n_; ++i) J[i] = program_->jf.Output<T>(i, c, work);
  }

 private:
  // Runs `tape` at x (double) and writes its outputs to out(i, j), row-major over cols.
  void RunInto(const Tape& tape, const double* x, int rows, int cols, double* dst_colmajor,
               Eigen::Index ld) const;
  void CheckEquilibrium() const;

  std::shared_ptr<const ExpressionProgram> program_;
  ParameterSet parameters_;
  int n_, m_, q_;
  std::vector<double> constants_;
  std::vector<double> w0_;
  std::vector<double> nodes_, weights_;
};

/// Parses, validates and compiles `spec` (GiNaC): unknown symbols, parse errors (with the column),
/// dimensions, duplicate or reserved names, state-dependent w0, SDC matrices that do not
/// reproduce f(x) - b2(x) w0 at sample points, and the origin not an equilibrium, each an
/// ExpressionModelError naming the key.
std::shared_ptr<const ExpressionProgram> CompileExpressions(const ExpressionModelSpec& spec);

/// CompileExpressions and an ExpressionModel at the declared parameter values.
std::unique_ptr<ExpressionModel> CompileExpressionModel(const ExpressionModelSpec& spec);

/// The function names formulas may call, and the reserved words (names no symbol may take).
std::vector<std::string> ExpressionFunctionNames();

}  // namespace etsdre
