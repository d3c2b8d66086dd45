// etsdre/models/expression_tape.h — a flat instruction tape that evaluates compiled formulas on any
// scalar type (double, ceres::Jet, the interval type of the ROA certificate).
//
// ExpressionModel (models/expression_model.h) compiles each formula of a scenario's model section
// once (GiNaC, symbolically differentiated where a Jacobian is needed) into two tapes:
//   * the prologue, evaluated in double once per parameter set: its inputs are the parameter
//     values, its slots every literal and every parameter-only subexpression (M^-1 entries, v^2);
//   * a body per output group (f, b1, b2, df/dx, F_k), evaluated per call on the scalar type T:
//     its inputs are the states, its operands either body slots (T) or prologue slots (double).
// Common subexpressions are shared within a tape (GiNaC's structural equality decides).
//
//   std::vector<double> c(program.prologue.num_slots());
//   program.prologue.Run<double>(params.data(), nullptr, c.data());    // once per parameter set
//   std::vector<T> work(body.num_slots());
//   body.Run<T>(x, c.data(), work.data());  body.Output(k, c.data(), work.data())
//
// Evaluation allocates nothing: the caller owns the slot arrays.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "etsdre/models/sdc_functions.h"

namespace etsdre {

/// Instruction codes. V: a body slot (type T), C: a constant (prologue slot, double).
enum class TapeOp : std::uint8_t {
  kLiteral,  ///< slot = literals[a] (prologue only)
  kAddVV,
  kAddVC,
  kSubVV,
  kSubVC,
  kSubCV,
  kMulVV,
  kMulVC,
  kDivVV,
  kDivVC,
  kDivCV,
  kNeg,
  kPowI,  ///< slot = a^b, b a non-zero integer (binary powering; negative: 1 / a^-b)
  kSqrt,
  kSin,
  kCos,
  kTan,
  kExp,
  kLog,
  kAbs,
  kSign,  ///< -1, 0, 1
  kTanh,
  kAtan,
  kSinc,        ///< sin(a)/a, 1 at 0 (etsdre::Sinc)
  kCosM1OverX,  ///< (cos(a) - 1)/a, 0 at 0 (etsdre::CosM1OverX)
};

/// The name of an operation in formulas and messages ("sin", "+", "^").
const char* TapeOpName(TapeOp op);

struct TapeInstruction {
  TapeOp op;
  std::int32_t a = 0, b = 0;  ///< operand indices (or literal index / integer exponent)
};

/// An output entry: a body slot or a constant.
struct TapeOperand {
  bool constant = false;
  std::int32_t index = 0;
};

// TapeMath::Name(x) calls fn(x) found by ADL next to std::fn (ceres::fn for Jets).
#define ETSDRE_TAPE_FUNCTION(Name, fn) \
  template <typename T>                \
  static T Name(const T& x) {          \
    using std::fn;                     \
    return fn(x);                      \
  }

/// The math of one scalar type: Ceres' and the standard library's functions by ADL for double
/// and Jets. Types without a function (rigorous intervals have no tan) supply their own policy.
struct TapeMath {
  ETSDRE_TAPE_FUNCTION(Sqrt, sqrt)
  ETSDRE_TAPE_FUNCTION(Sin, sin)
  ETSDRE_TAPE_FUNCTION(Cos, cos)
  ETSDRE_TAPE_FUNCTION(Tan, tan)
  ETSDRE_TAPE_FUNCTION(Exp, exp)
  ETSDRE_TAPE_FUNCTION(Log, log)
  ETSDRE_TAPE_FUNCTION(Abs, abs)
  ETSDRE_TAPE_FUNCTION(Tanh, tanh)
  ETSDRE_TAPE_FUNCTION(Atan, atan)
  template <typename T>
  static T Sign(const T& x) {
    const double v = ScalarPart(x);
    return T(v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0);
  }
  template <typename T>
  static T Sinc(const T& x) {
    return etsdre::Sinc(x);
  }
  template <typename T>
  static T CosM1OverX(const T& x) {
    return etsdre::CosM1OverX(x);
  }
  /// x^n, n != 0, by binary powering (x^2 = x * x, x^3 = x^2 * x as written by hand).
  template <typename T>
  static T PowI(const T& x, int n) {
    const bool invert = n < 0;
    unsigned k = invert ? -static_cast<unsigned>(n) : static_cast<unsigned>(n);
    T result = x;
    int top = 31;
    while (!((k >> top) & 1u)) --top;
    for (int bit = top - 1; bit >= 0; --bit) {
      result = result * result;
      if ((k >> bit) & 1u) result = result * x;
    }
    if (invert) return T(1.0) / result;
    return result;
  }
};
#undef ETSDRE_TAPE_FUNCTION

class Tape {
 public:
  Tape() = default;
  /// `num_inputs` input slots (states, or parameters for a prologue) come first.
  explicit Tape(int num_inputs) : num_inputs_(num_inputs) {}

  int num_inputs() const { return num_inputs_; }
  int num_slots() const { return num_inputs_ + static_cast<int>(code_.size()); }
  const std::vector<TapeInstruction>& code() const { return code_; }
  const std::vector<TapeOperand>& outputs() const { return outputs_; }
  const std::vector<double>& literals() const { return literals_; }

  /// Appends an instruction; returns its slot.
  int Emit(TapeOp op, int a, int b = 0) {
    code_.push_back({op, a, b});
    return num_slots() - 1;
  }
  /// Appends a literal (prologue tapes); returns its slot.
  int EmitLiteral(double v) {
    literals_.push_back(v);
    return Emit(TapeOp::kLiteral, static_cast<int>(literals_.size()) - 1);
  }
  void AddOutput(TapeOperand o) { outputs_.push_back(o); }
  /// Whether an operation occurs in the tape.
  bool Uses(TapeOp op) const {
    for (const TapeInstruction& i : code_)
      if (i.op == op) return true;
    return false;
  }

  /// Runs the tape: work[0, num_inputs) = inputs, then one slot per instruction. `c` is the
  /// prologue's slot array (ignored by a prologue itself, whose operands are all its own).
  template <typename T, typename Math = TapeMath>
  void Run(const T* inputs, const double* c, T* work) const {
    for (int i = 0; i < num_inputs_; ++i) work[i] = inputs[i];
    T* out = work + num_inputs_;
    for (const TapeInstruction& in : code_) {
      const T* v = work;
      switch (in.op) {
        case TapeOp::kLiteral:
          *out = T(literals_[in.a]);
          break;
        case TapeOp::kAddVV:
          *out = v[in.a] + v[in.b];
          break;
        case TapeOp::kAddVC:
          *out = v[in.a] + c[in.b];
          break;
        case TapeOp::kSubVV:
          *out = v[in.a] - v[in.b];
          break;
        case TapeOp::kSubVC:
          *out = v[in.a] - c[in.b];
          break;
        case TapeOp::kSubCV:
          *out = c[in.a] - v[in.b];
          break;
        case TapeOp::kMulVV:
          *out = v[in.a] * v[in.b];
          break;
        case TapeOp::kMulVC:
          *out = v[in.a] * c[in.b];
          break;
        case TapeOp::kDivVV:
          *out = v[in.a] / v[in.b];
          break;
        case TapeOp::kDivVC:
          *out = v[in.a] / c[in.b];
          break;
        case TapeOp::kDivCV:
          *out = c[in.a] / v[in.b];
          break;
        case TapeOp::kNeg:
          *out = -v[in.a];
          break;
        case TapeOp::kPowI:
          *out = Math::PowI(v[in.a], in.b);
          break;
        case TapeOp::kSqrt:
          *out = Math::Sqrt(v[in.a]);
          break;
        case TapeOp::kSin:
          *out = Math::Sin(v[in.a]);
          break;
        case TapeOp::kCos:
          *out = Math::Cos(v[in.a]);
          break;
        case TapeOp::kTan:
          *out = Math::Tan(v[in.a]);
          break;
        case TapeOp::kExp:
          *out = Math::Exp(v[in.a]);
          break;
        case TapeOp::kLog:
          *out = Math::Log(v[in.a]);
          break;
        case TapeOp::kAbs:
          *out = Math::Abs(v[in.a]);
          break;
        case TapeOp::kSign:
          *out = Math::Sign(v[in.a]);
          break;
        case TapeOp::kTanh:
          *out = Math::Tanh(v[in.a]);
          break;
        case TapeOp::kAtan:
          *out = Math::Atan(v[in.a]);
          break;
        case TapeOp::kSinc:
          *out = Math::Sinc(v[in.a]);
          break;
        case TapeOp::kCosM1OverX:
          *out = Math::CosM1OverX(v[in.a]);
          break;
      }
      ++out;
    }
  }

  /// Output k after Run.
  template <typename T>
  T Output(int k, const double* c, const T* work) const {
    const TapeOperand& o = outputs_[k];
    return o.constant ? T(c[o.index]) : work[o.index];
  }

 private:
  int num_inputs_ = 0;
  std::vector<TapeInstruction> code_;
  std::vector<TapeOperand> outputs_;
  std::vector<double> literals_;
};

}  // namespace etsdre
