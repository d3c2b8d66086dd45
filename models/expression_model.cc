// ExpressionModel: formulas parsed and differentiated by GiNaC, compiled into tapes.
#include "etsdre/models/expression_model.h"

#include <ginac/ginac.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "etsdre/models/autodiff_model.h"  // GaussLegendreUnitInterval, MergeParameters

namespace GiNaC {
// abs with the derivative sign(x) (GiNaC's own abs differentiates to x/|x|, NaN at 0), sign with
// derivative 0, and the removable singularities of SDC matrices (no derivative: SDC only).
DECLARE_FUNCTION_1P(etsdre_abs)
DECLARE_FUNCTION_1P(etsdre_sign)
DECLARE_FUNCTION_1P(etsdre_sinc)
DECLARE_FUNCTION_1P(etsdre_cosm1_over_x)

static ex EtsdreAbsEval(const ex& x) {
  if (is_exactly_a<numeric>(x)) return abs(ex_to<numeric>(x));
  return etsdre_abs(x).hold();
}
static ex EtsdreAbsDerivative(const ex& x, unsigned) { return etsdre_sign(x); }
static ex EtsdreSignEval(const ex& x) {
  if (is_exactly_a<numeric>(x) && ex_to<numeric>(x).is_real())
    return numeric(ex_to<numeric>(x).is_zero() ? 0 : ex_to<numeric>(x).is_positive() ? 1 : -1);
  return etsdre_sign(x).hold();
}
static ex EtsdreSignDerivative(const ex&, unsigned) { return 0; }
static ex EtsdreSincEval(const ex& x) {
  if (x.is_zero()) return 1;
  return etsdre_sinc(x).hold();
}
static ex EtsdreCosM1Eval(const ex& x) {
  if (x.is_zero()) return 0;
  return etsdre_cosm1_over_x(x).hold();
}
REGISTER_FUNCTION(etsdre_abs, eval_func(EtsdreAbsEval).derivative_func(EtsdreAbsDerivative))
REGISTER_FUNCTION(etsdre_sign, eval_func(EtsdreSignEval).derivative_func(EtsdreSignDerivative))
REGISTER_FUNCTION(etsdre_sinc, eval_func(EtsdreSincEval))
REGISTER_FUNCTION(etsdre_cosm1_over_x, eval_func(EtsdreCosM1Eval))
}  // namespace GiNaC

namespace etsdre {

const char* TapeOpName(TapeOp op) {
  switch (op) {
    case TapeOp::kLiteral:
      return "literal";
    case TapeOp::kAddVV:
    case TapeOp::kAddVC:
      return "+";
    case TapeOp::kSubVV:
    case TapeOp::kSubVC:
    case TapeOp::kSubCV:
      return "-";
    case TapeOp::kMulVV:
    case TapeOp::kMulVC:
      return "*";
    case TapeOp::kDivVV:
    case TapeOp::kDivVC:
    case TapeOp::kDivCV:
      return "/";
    case TapeOp::kNeg:
      return "unary -";
    case TapeOp::kPowI:
      return "^";
    case TapeOp::kSqrt:
      return "sqrt";
    case TapeOp::kSin:
      return "sin";
    case TapeOp::kCos:
      return "cos";
    case TapeOp::kTan:
      return "tan";
    case TapeOp::kExp:
      return "exp";
    case TapeOp::kLog:
      return "log";
    case TapeOp::kAbs:
      return "abs";
    case TapeOp::kSign:
      return "sign";
    case TapeOp::kTanh:
      return "tanh";
    case TapeOp::kAtan:
      return "atan";
    case TapeOp::kSinc:
      return "sinc";
    case TapeOp::kCosM1OverX:
      return "cosm1_over_x";
  }
  return "?";
}

namespace {

using GiNaC::ex;
using GiNaC::ex_is_less;
using GiNaC::ex_to;
using GiNaC::is_a;

// Formula functions: name -> (GiNaC function name, tape op).
struct FunctionInfo {
  const char* name;
  const char* ginac;
  TapeOp op;
};
constexpr FunctionInfo kFunctions[] = {
    {"sin", "sin", TapeOp::kSin},
    {"cos", "cos", TapeOp::kCos},
    {"tan", "tan", TapeOp::kTan},
    {"exp", "exp", TapeOp::kExp},
    {"log", "log", TapeOp::kLog},
    {"tanh", "tanh", TapeOp::kTanh},
    {"atan", "atan", TapeOp::kAtan},
    {"abs", "etsdre_abs", TapeOp::kAbs},
    {"sign", "etsdre_sign", TapeOp::kSign},
    {"sinc", "etsdre_sinc", TapeOp::kSinc},
    {"cosm1_over_x", "etsdre_cosm1_over_x", TapeOp::kCosM1OverX},
};
// sqrt(x) and pow(x, y) are the parser's own (x^(1/2), x^y); Pi is GiNaC's constant.
const char* const kOtherReserved[] = {"sqrt", "pow", "Pi", "I", "Euler", "Catalan"};

[[noreturn]] void Fail(const std::string& key, const std::string& what) {
  throw ExpressionModelError(key, what);
}

std::string Index(const std::string& key, size_t i) { return key + "[" + std::to_string(i) + "]"; }
std::string Index(const std::string& key, size_t i, size_t j) { return Index(Index(key, i), j); }

bool IsIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

// ---- syntax check with positions (GiNaC's parser reports none) -------------------------------

// expr := sum; sum := product (('+'|'-') product)*; product := unary (('*'|'/') unary)*;
// unary := ('+'|'-') unary | power; power := primary ('^' unary)?;
// primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'.
class SyntaxCheck {
 public:
  SyntaxCheck(const std::string& text, const std::set<std::string>& symbols,
              const std::map<std::string, int>& functions)
      : s_(text), symbols_(symbols), functions_(functions) {}

  // Empty when the text is a formula of the grammar over known names; else the error.
  std::string Run() {
    try {
      Skip();
      if (pos_ >= s_.size()) Error("empty formula");
      Sum();
      if (pos_ < s_.size()) Error(std::string("unexpected '") + s_[pos_] + "'");
    } catch (const std::string& e) {
      return e;
    }
    return "";
  }

 private:
  [[noreturn]] void Error(const std::string& what, size_t at = std::string::npos) {
    if (at == std::string::npos) at = pos_;
    throw "parse error at column " + std::to_string(at + 1) + " of '" + s_ + "': " + what;
  }
  void Skip() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  bool Accept(char c) {
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      Skip();
      return true;
    }
    return false;
  }
  void Sum() {
    Product();
    while (Accept('+') || Accept('-')) Product();
  }
  void Product() {
    Unary();
    while (Accept('*') || Accept('/')) Unary();
  }
  void Unary() {
    if (Accept('+') || Accept('-')) return Unary();
    Primary();
    if (Accept('^')) Unary();
  }
  void Primary() {
    if (pos_ >= s_.size()) Error("unexpected end of formula");
    const char c = s_[pos_];
    if (Accept('(')) {
      Sum();
      if (!Accept(')')) Error("expected ')'");
      return;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return Number();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return Name();
    Error(std::string("unexpected '") + c + "'");
  }
  void Number() {
    const size_t start = pos_;
    bool digits = false;
    while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_])))
      ++pos_, digits = true;
    if (pos_ < s_.size() && s_[pos_] == '.') {
      ++pos_;
      while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_])))
        ++pos_, digits = true;
    }
    if (!digits) Error("malformed number", start);
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < s_.size() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
      if (!(pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))))
        Error("malformed exponent", start);
      while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    }
    if (pos_ < s_.size() && (std::isalpha(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
      Error("a number followed by a name (write 2*x, not 2x)");
    Skip();
  }
  void Name() {
    const size_t start = pos_;
    while (pos_ < s_.size() &&
           (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
      ++pos_;
    const std::string name = s_.substr(start, pos_ - start);
    Skip();
    if (Accept('(')) {
      const auto f = functions_.find(name);
      if (f == functions_.end()) Error("unknown function '" + name + "'", start);
      int args = 1;
      Sum();
      while (Accept(',')) Sum(), ++args;
      if (!Accept(')')) Error("expected ')' or ','");
      if (args != f->second)
        Error("'" + name + "' takes " + std::to_string(f->second) + " argument(s), got " +
                  std::to_string(args),
              start);
      return;
    }
    if (functions_.count(name)) Error("function '" + name + "' needs arguments", start);
    if (name == "Pi") return;
    if (!symbols_.count(name)) {
      std::vector<std::string> known(symbols_.begin(), symbols_.end());
      Error("unknown symbol '" + name + "' (known: " + JoinList(known) + ")", start);
    }
  }
  static std::string JoinList(const std::vector<std::string>& v) {
    std::string r;
    for (const auto& s : v) r += (r.empty() ? "" : ", ") + s;
    return r.empty() ? "none" : r;
  }

  const std::string& s_;
  const std::set<std::string>& symbols_;
  const std::map<std::string, int>& functions_;
  size_t pos_ = 0;
};

// ---- the compiler ------------------------------------------------------------------------------

class Compiler {
 public:
  explicit Compiler(const ExpressionModelSpec& spec) : spec_(spec) {
    program_.spec = spec;
    n_ = static_cast<int>(spec.states.size());
    CheckNames();
    for (const auto& s : spec.states) {
      GiNaC::realsymbol sym(s.name);
      state_index_[sym] = static_cast<int>(states_.size());
      states_.push_back(sym);
      table_[s.name] = sym;
    }
    for (const auto& p : spec.parameters) {
      GiNaC::realsymbol sym(p.first);
      param_index_[sym] = static_cast<int>(param_index_.size());
      table_[p.first] = sym;
    }
    program_.prologue = Tape(static_cast<int>(spec.parameters.size()));
    prologue_.tape = &program_.prologue;
    for (const FunctionInfo& f : kFunctions) functions_[f.name] = 1;
    functions_["sqrt"] = 1;
    functions_["pow"] = 2;
    const GiNaC::prototype_table& all = GiNaC::get_default_reader();
    for (const FunctionInfo& f : kFunctions) {
      const auto it = all.find({f.ginac, 1});
      if (it == all.end()) throw std::logic_error(std::string("GiNaC lacks ") + f.ginac);
      reader_[{f.name, 1}] = it->second;
      op_of_[f.ginac] = f.op;
    }
    for (const char* extra : {"sqrt", "pow"})
      for (const auto& kv : all)
        if (kv.first.first == extra) reader_[kv.first] = kv.second;
  }

  std::shared_ptr<const ExpressionProgram> Compile() {
    for (size_t i = 0; i < spec_.definitions.size(); ++i) {
      const auto& [name, text] = spec_.definitions[i];
      table_[name] = Parse(text, "definitions." + name);
    }
    // f, b1, b2, w0.
    if (spec_.f.size() != static_cast<size_t>(n_))
      Fail("f", "expected a list of " + std::to_string(n_) + " formulas (one per state), got " +
                    std::to_string(spec_.f.size()));
    std::vector<ex> f;
    for (size_t i = 0; i < spec_.f.size(); ++i) f.push_back(Parse(spec_.f[i], Index("f", i)));
    const int m = static_cast<int>(spec_.inputs.size());
    const int q = static_cast<int>(spec_.disturbances.size());
    const std::vector<ex> b1 = ParseMatrix(spec_.b1, "b1", n_, m, "inputs");
    const std::vector<ex> b2 = ParseMatrix(spec_.b2, "b2", n_, q, "disturbances");
    std::vector<ex> w0;
    if (!spec_.w0.empty()) {
      if (spec_.w0.size() != static_cast<size_t>(q))
        Fail("w0", "expected a list of " + std::to_string(q) +
                       " formulas (one per disturbance), got " + std::to_string(spec_.w0.size()));
      for (size_t c = 0; c < spec_.w0.size(); ++c) {
        w0.push_back(Parse(spec_.w0[c], Index("w0", c)));
        if (DependsOnState(w0.back()))
          Fail(Index("w0", c), "expected a formula of the parameters only (w0 is constant)");
      }
    }
    // Jacobians: df/dx and dg/dx, g = f - b2 w0.
    std::vector<ex> jf, jg;
    for (int i = 0; i < n_; ++i) {
      ex g = f[i];
      for (size_t c = 0; c < w0.size(); ++c) g -= b2[i * q + c] * w0[c];
      for (int j = 0; j < n_; ++j) {
        jf.push_back(f[i].diff(ex_to<GiNaC::symbol>(states_[j])));
        jg.push_back(g.diff(ex_to<GiNaC::symbol>(states_[j])));
      }
    }
    program_.f = Body(f, [](size_t i) { return Index("f", i); });
    program_.b1 = Body(b1, [m](size_t k) { return Index("b1", k / m, k % m); });
    program_.b2 = Body(b2, [q](size_t k) { return Index("b2", k / q, k % q); });
    program_.w0 = Body(w0, [](size_t c) { return Index("w0", c); });
    const int n = n_;
    auto jkey = [n](size_t k) { return Index("f", k / n); };
    program_.jf = Body(jf, jkey);
    program_.jg = Body(jg, jkey);
    std::set<std::string> sdc_names;
    for (const auto& [name, rows] : spec_.sdc) {
      const std::string key = "sdc." + name;
      if (!IsIdentifier(name) || name == "generic")
        Fail(key, "expected a factorization name (letters, digits, _) other than 'generic'");
      if (!sdc_names.insert(name).second) Fail(key, "duplicate factorization name");
      const std::vector<ex> F = ParseMatrix(rows, key, n_, n_, "states");
      program_.sdc.push_back(Body(F, [key, n](size_t k) { return Index(key, k / n, k % n); }));
    }
    return std::make_shared<const ExpressionProgram>(std::move(program_));
  }

 private:
  struct Target {
    Tape* tape = nullptr;
    bool body = false;
    std::map<ex, TapeOperand, ex_is_less> cse;
  };

  void CheckNames() const {
    std::set<std::string> reserved(std::begin(kOtherReserved), std::end(kOtherReserved));
    for (const FunctionInfo& f : kFunctions) reserved.insert(f.name);
    std::map<std::string, std::string> seen;
    auto check = [&](const std::string& name, const std::string& key) {
      if (!IsIdentifier(name))
        Fail(key, "expected a name of letters, digits and _ not starting with a digit, got '" +
                      name + "'");
      if (reserved.count(name) || name.rfind("etsdre_", 0) == 0)
        Fail(key, "'" + name + "' is a function or constant of the formulas, not a free name");
      const auto [it, fresh] = seen.emplace(name, key);
      if (!fresh) Fail(key, "duplicate name '" + name + "' (also " + it->second + ")");
    };
    if (spec_.states.empty()) Fail("states", "expected at least one state");
    auto vars = [&](const std::vector<ExpressionVariable>& v, const std::string& key) {
      for (size_t i = 0; i < v.size(); ++i) check(v[i].name, Index(key, i) + ".name");
    };
    vars(spec_.states, "states");
    vars(spec_.inputs, "inputs");
    vars(spec_.disturbances, "disturbances");
    for (size_t i = 0; i < spec_.inputs.size(); ++i) {
      const ExpressionVariable& u = spec_.inputs[i];
      if (!(u.lower < u.upper) || std::isnan(u.lower) || std::isnan(u.upper))
        Fail(Index("inputs", i), "expected lower < upper");
    }
    for (const auto& p : spec_.parameters) {
      check(p.first, "parameters." + p.first);
      if (!std::isfinite(p.second)) Fail("parameters." + p.first, "expected a finite number");
    }
    for (const auto& d : spec_.definitions) check(d.first, "definitions." + d.first);
    for (const std::string& p : spec_.fixed_parameters) {
      bool found = false;
      for (const auto& kv : spec_.parameters) found = found || kv.first == p;
      if (!found) Fail("fixed_parameters", "'" + p + "' is not a parameter");
    }
  }

  ex Parse(const std::string& text, const std::string& key) {
    std::set<std::string> symbols;
    for (const auto& kv : table_) symbols.insert(kv.first);
    const std::string error = SyntaxCheck(text, symbols, functions_).Run();
    if (!error.empty()) Fail(key, error);
    try {
      GiNaC::parser p(table_, true, reader_);
      return p(text);
    } catch (const std::exception& e) {
      std::string what = e.what();
      what = what.substr(0, what.find('\n'));
      Fail(key, "cannot parse '" + text + "': " + what);
    }
  }

  std::vector<ex> ParseMatrix(const FormulaMatrix& rows, const std::string& key, int r, int c,
                              const std::string& columns) {
    std::vector<ex> out;
    if (c == 0) {
      if (!rows.empty()) Fail(key, "the model has no " + columns + ": expected no matrix");
      return out;
    }
    const std::string shape = "expected " + std::to_string(r) + " rows of " + std::to_string(c) +
                              " formulas (one row per state, one column per " +
                              columns.substr(0, columns.size() - 1) + ")";
    if (rows.size() != static_cast<size_t>(r))
      Fail(key, shape + ", got " + std::to_string(rows.size()) + " rows");
    for (size_t i = 0; i < rows.size(); ++i) {
      if (rows[i].size() != static_cast<size_t>(c))
        Fail(Index(key, i), shape + ", got " + std::to_string(rows[i].size()) + " entries");
      for (size_t j = 0; j < rows[i].size(); ++j)
        out.push_back(Parse(rows[i][j], Index(key, i, j)));
    }
    return out;
  }

  bool DependsOnState(const ex& e) {
    const auto it = depends_.find(e);
    if (it != depends_.end()) return it->second;
    bool d = false;
    for (const auto& s : states_) d = d || e.has(s);
    depends_[e] = d;
    return d;
  }

  template <class KeyOf>
  Tape Body(const std::vector<ex>& outputs, KeyOf key_of) {
    Tape tape(n_);
    Target t;
    t.tape = &tape;
    t.body = true;
    for (size_t k = 0; k < outputs.size(); ++k) {
      key_ = key_of(k);
      tape.AddOutput(Node(t, outputs[k]));
    }
    program_.max_slots = std::max(program_.max_slots, tape.num_slots());
    return tape;
  }

  TapeOperand V(int slot) const { return {false, slot}; }

  // a (op) b with kinds VV / VC / CV (CC does not occur in a body: constants are combined first).
  TapeOperand Binary(Target& t, char op, TapeOperand a, TapeOperand b) {
    const bool ac = t.body && a.constant, bc = t.body && b.constant;
    if (ac && bc) throw std::logic_error("expression tape: constant operands in a body");
    if ((op == '+' || op == '*') && ac) std::swap(a, b);
    const bool a_const = t.body && a.constant, b_const = t.body && b.constant;
    TapeOp code;
    switch (op) {
      case '+':
        code = b_const ? TapeOp::kAddVC : TapeOp::kAddVV;
        break;
      case '-':
        code = a_const ? TapeOp::kSubCV : b_const ? TapeOp::kSubVC : TapeOp::kSubVV;
        break;
      case '*':
        code = b_const ? TapeOp::kMulVC : TapeOp::kMulVV;
        break;
      default:
        code = a_const ? TapeOp::kDivCV : b_const ? TapeOp::kDivVC : TapeOp::kDivVV;
        break;
    }
    return V(t.tape->Emit(code, a.index, b.index));
  }

  TapeOperand Constant(const ex& e) { return {true, Node(prologue_, e).index}; }

  TapeOperand Node(Target& t, const ex& e) {
    if (t.body && !DependsOnState(e)) return Constant(e);
    const auto it = t.cse.find(e);
    if (it != t.cse.end()) return it->second;
    const TapeOperand r = Build(t, e);
    t.cse[e] = r;
    return r;
  }

  [[noreturn]] void Unsupported(const std::string& what) const { Fail(key_, what); }

  TapeOperand Build(Target& t, const ex& e) {
    if (is_a<GiNaC::numeric>(e)) {
      const GiNaC::numeric& v = ex_to<GiNaC::numeric>(e);
      if (!v.is_real()) Unsupported("a complex number (I) is not allowed");
      return V(t.tape->EmitLiteral(v.to_double()));
    }
    if (is_a<GiNaC::constant>(e)) {
      return V(t.tape->EmitLiteral(ex_to<GiNaC::numeric>(e.evalf()).to_double()));
    }
    if (is_a<GiNaC::symbol>(e)) {
      if (t.body) return V(state_index_.at(e));
      const auto p = param_index_.find(e);
      if (p == param_index_.end()) throw std::logic_error("expression tape: state in prologue");
      return V(p->second);
    }
    if (is_a<GiNaC::add>(e)) return Sum(t, e);
    if (is_a<GiNaC::mul>(e)) return Product(t, e);
    if (is_a<GiNaC::power>(e)) return Power(t, e);
    if (is_a<GiNaC::fderivative>(e)) {
      const std::string name = ex_to<GiNaC::function>(e).get_name();
      Unsupported("'" + std::string(name == "etsdre_sinc" ? "sinc" : "cosm1_over_x") +
                  "' has no derivative: use it in SDC matrices (model.sdc), not in f");
    }
    if (is_a<GiNaC::function>(e)) {
      const std::string name = ex_to<GiNaC::function>(e).get_name();
      const auto op = op_of_.find(name);
      if (op == op_of_.end() || e.nops() != 1) Unsupported("unsupported function '" + name + "'");
      const TapeOperand a = Node(t, e.op(0));
      return V(t.tape->Emit(op->second, a.index));
    }
    std::ostringstream s;
    s << e;
    Unsupported("unsupported expression '" + s.str() + "'");
  }

  // Splits a term into (negative?, magnitude): -3 x -> (true, 3 x).
  static std::pair<bool, ex> SignAndMagnitude(const ex& term) {
    if (is_a<GiNaC::mul>(term)) {
      const ex last = term.op(term.nops() - 1);
      if (is_a<GiNaC::numeric>(last) && ex_to<GiNaC::numeric>(last).is_real() &&
          ex_to<GiNaC::numeric>(last).is_negative())
        return {true, -term};
    }
    if (is_a<GiNaC::numeric>(term) && ex_to<GiNaC::numeric>(term).is_real() &&
        ex_to<GiNaC::numeric>(term).is_negative())
      return {true, -term};
    return {false, term};
  }

  TapeOperand Sum(Target& t, const ex& e) {
    ex constant_part = 0;
    std::vector<ex> terms;
    for (size_t i = 0; i < e.nops(); ++i) {
      if (t.body && !DependsOnState(e.op(i)))
        constant_part += e.op(i);
      else
        terms.push_back(e.op(i));
    }
    std::optional<TapeOperand> acc;
    if (!constant_part.is_zero()) acc = Constant(constant_part);
    for (const ex& term : terms) {
      const auto [negative, magnitude] = SignAndMagnitude(term);
      const TapeOperand m = Node(t, magnitude);
      if (!acc)
        acc = negative ? V(t.tape->Emit(TapeOp::kNeg, m.index)) : m;
      else
        acc = Binary(t, negative ? '-' : '+', *acc, m);
    }
    return *acc;
  }

  TapeOperand Product(Target& t, const ex& e) {
    ex constant_part = 1;
    std::vector<ex> num, den;
    for (size_t i = 0; i < e.nops(); ++i) {
      const ex factor = e.op(i);
      if (t.body && !DependsOnState(factor)) {
        constant_part *= factor;
        continue;
      }
      if (is_a<GiNaC::power>(factor) && is_a<GiNaC::numeric>(factor.op(1)) &&
          ex_to<GiNaC::numeric>(factor.op(1)).is_real() &&
          ex_to<GiNaC::numeric>(factor.op(1)).is_negative())
        den.push_back(GiNaC::pow(factor.op(0), -factor.op(1)));
      else
        num.push_back(factor);
    }
    std::optional<TapeOperand> acc;
    for (const ex& f : num) acc = acc ? Binary(t, '*', *acc, Node(t, f)) : Node(t, f);
    std::optional<TapeOperand> d;
    for (const ex& f : den) d = d ? Binary(t, '*', *d, Node(t, f)) : Node(t, f);
    const bool minus_one = constant_part.is_equal(-1);
    if (!constant_part.is_equal(1) && !minus_one) {
      const TapeOperand c = Constant(constant_part);
      if (!acc && d) return Binary(t, '/', c, *d);  // c / den
      acc = acc ? Binary(t, '*', *acc, c) : c;
    }
    if (!acc) acc = t.body ? Constant(1) : V(t.tape->EmitLiteral(1.0));  // 1 / den
    if (d) acc = Binary(t, '/', *acc, *d);
    if (minus_one) acc = V(t.tape->Emit(TapeOp::kNeg, acc->index));
    return *acc;
  }

  TapeOperand Power(Target& t, const ex& e) {
    const ex base = e.op(0), exponent = e.op(1);
    if (!is_a<GiNaC::numeric>(exponent) || !ex_to<GiNaC::numeric>(exponent).is_rational())
      Unsupported("exponents must be integers or halves of integers (x^2, x^(-1), x^(3/2))");
    const GiNaC::numeric k = ex_to<GiNaC::numeric>(exponent);
    const GiNaC::numeric twice = k * 2;
    if (!twice.is_integer())
      Unsupported("exponents must be integers or halves of integers (x^2, x^(-1), x^(3/2))");
    TapeOperand b = Node(t, base);
    int power = twice.to_int();
    if (!k.is_integer())
      b = V(t.tape->Emit(TapeOp::kSqrt, b.index));
    else
      power /= 2;
    if (power == 1) return b;
    return V(t.tape->Emit(TapeOp::kPowI, b.index, power));
  }

  const ExpressionModelSpec& spec_;
  ExpressionProgram program_;
  int n_ = 0;
  std::vector<ex> states_;
  std::map<ex, int, ex_is_less> state_index_, param_index_;
  std::map<ex, bool, ex_is_less> depends_;
  GiNaC::symtab table_;
  std::map<std::string, int> functions_;
  GiNaC::prototype_table reader_;
  std::map<std::string, TapeOp> op_of_;
  Target prologue_;
  std::string key_;  // the output being compiled (messages)
};

ParameterSet DeclaredParameters(const ExpressionModelSpec& s) {
  ParameterSet p;
  for (const auto& [k, v] : s.parameters) p.Set(k, v);
  return p;
}

// The slot array of one thread (grown, never shrunk: no allocation once warm).
double* Work(int slots) {
  thread_local std::vector<double> work;
  if (static_cast<int>(work.size()) < slots) work.resize(slots);
  return work.data();
}

}  // namespace

std::vector<std::string> ExpressionFunctionNames() {
  std::vector<std::string> names;
  for (const FunctionInfo& f : kFunctions) names.push_back(f.name);
  for (const char* r : kOtherReserved) names.push_back(r);
  return names;
}

std::shared_ptr<const ExpressionProgram> CompileExpressions(const ExpressionModelSpec& spec) {
  return Compiler(spec).Compile();
}

std::unique_ptr<ExpressionModel> CompileExpressionModel(const ExpressionModelSpec& spec) {
  return std::make_unique<ExpressionModel>(CompileExpressions(spec), ParameterSet());
}

ExpressionModel::ExpressionModel(std::shared_ptr<const ExpressionProgram> program,
                                 const ParameterSet& overrides, int quadrature_nodes)
    : program_(std::move(program)) {
  const ExpressionModelSpec& s = program_->spec;
  n_ = static_cast<int>(s.states.size());
  m_ = static_cast<int>(s.inputs.size());
  q_ = static_cast<int>(s.disturbances.size());
  const ParameterSet declared = DeclaredParameters(s);
  for (const auto& [k, v] : overrides.values()) {
    if (!declared.Has(k)) Fail("parameters." + k, "unknown parameter of model '" + s.name + "'");
    if (!std::isfinite(v)) Fail("parameters." + k, "expected a finite number");
  }
  parameters_ = internal::MergeParameters(s.name, declared, overrides);
  std::vector<double> p;
  for (const auto& kv : parameters_.values()) p.push_back(kv.second);
  constants_.resize(program_->prologue.num_slots());
  program_->prologue.Run<double>(p.data(), nullptr, constants_.data());
  w0_.assign(q_, 0.0);
  for (int c = 0; c < static_cast<int>(program_->w0.outputs().size()); ++c)
    w0_[c] = program_->w0.Output<double>(c, constants_.data(), nullptr);
  internal::GaussLegendreUnitInterval(quadrature_nodes, &nodes_, &weights_);
  CheckEquilibrium();
}

std::vector<std::string> ExpressionModel::state_names() const {
  std::vector<std::string> r;
  for (const auto& v : program_->spec.states) r.push_back(v.name);
  return r;
}
std::vector<std::string> ExpressionModel::input_names() const {
  std::vector<std::string> r;
  for (const auto& v : program_->spec.inputs) r.push_back(v.name);
  return r;
}
std::vector<std::string> ExpressionModel::state_units() const {
  std::vector<std::string> r;
  for (const auto& v : program_->spec.states) r.push_back(v.unit);
  return r;
}
std::vector<std::string> ExpressionModel::input_units() const {
  std::vector<std::string> r;
  for (const auto& v : program_->spec.inputs) r.push_back(v.unit);
  return r;
}
std::vector<InputBound> ExpressionModel::input_bounds() const {
  std::vector<InputBound> r;
  for (const auto& v : program_->spec.inputs) r.push_back({v.lower, v.upper});
  return r;
}

std::unique_ptr<Model> ExpressionModel::WithParameters(const ParameterSet& p) const {
  try {
    return std::make_unique<ExpressionModel>(program_,
                                             internal::MergeParameters(name(), parameters_, p),
                                             static_cast<int>(nodes_.size()));
  } catch (const ExpressionModelError& e) {
    throw std::invalid_argument(std::string("model '") + name() + "': " + e.key() + ": " +
                                e.what());
  }
}

std::vector<std::string> ExpressionModel::factorization_names() const {
  std::vector<std::string> r;
  for (const auto& kv : program_->spec.sdc) r.push_back(kv.first);
  r.push_back("generic");
  return r;
}

void ExpressionModel::RunInto(const Tape& tape, const double* x, int rows, int cols, double* dst,
                              Eigen::Index ld) const {
  double* work = Work(program_->max_slots);
  const double* c = constants_.data();
  tape.Run<double>(x, c, work);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) dst[i + ld * j] = tape.Output<double>(i * cols + j, c, work);
}

namespace {
void CheckSize(const std::string& model, const char* what, long rows, long cols, long want_rows,
               long want_cols) {
  if (rows != want_rows || cols != want_cols)
    internal::ThrowSizeMismatch(model, what, rows, cols, want_rows, want_cols);
}
}  // namespace

void ExpressionModel::Drift(const VecRef& x, VecOut f) const {
  CheckSize(name(), "x", x.size(), 1, n_, 1);
  CheckSize(name(), "f", f.size(), 1, n_, 1);
  RunInto(program_->f, x.data(), n_, 1, f.data(), n_);
}

void ExpressionModel::InputMatrix(const VecRef& x, MatOut b1) const {
  CheckSize(name(), "x", x.size(), 1, n_, 1);
  CheckSize(name(), "b1", b1.rows(), b1.cols(), n_, m_);
  if (m_ > 0) RunInto(program_->b1, x.data(), n_, m_, b1.data(), b1.outerStride());
}

void ExpressionModel::DisturbanceMatrix(const VecRef& x, MatOut b2) const {
  CheckSize(name(), "x", x.size(), 1, n_, 1);
  CheckSize(name(), "b2", b2.rows(), b2.cols(), n_, q_);
  if (q_ > 0) RunInto(program_->b2, x.data(), n_, q_, b2.data(), b2.outerStride());
}

void ExpressionModel::DriftJacobian(const VecRef& x, MatOut J) const {
  CheckSize(name(), "x", x.size(), 1, n_, 1);
  CheckSize(name(), "J", J.rows(), J.cols(), n_, n_);
  RunInto(program_->jf, x.data(), n_, n_, J.data(), J.outerStride());
}

void ExpressionModel::ConstantDisturbance(VecOut w0) const {
  CheckSize(name(), "w0", w0.size(), 1, q_, 1);
  for (int c = 0; c < q_; ++c) w0[c] = w0_[c];
}

void ExpressionModel::Sdc(int k, const VecRef& x, MatOut F) const {
  const int hand = static_cast<int>(program_->sdc.size());
  if (k < 0 || k > hand) internal::ThrowBadFactorization(name(), k, hand + 1);
  CheckSize(name(), "x", x.size(), 1, n_, 1);
  CheckSize(name(), "F", F.rows(), F.cols(), n_, n_);
  if (k < hand) return RunInto(program_->sdc[k], x.data(), n_, n_, F.data(), F.outerStride());
  // Generic: F(x) = sum_i omega_i dg/dx(s_i x).
  constexpr int kMaxStack = 64;
  double xs_stack[kMaxStack];
  std::vector<double> xs_heap;
  double* xs = xs_stack;
  if (n_ > kMaxStack) {
    xs_heap.resize(n_);
    xs = xs_heap.data();
  }
  double* work = Work(program_->max_slots);
  const double* c = constants_.data();
  F.setZero();
  for (size_t node = 0; node < nodes_.size(); ++node) {
    for (int i = 0; i < n_; ++i) xs[i] = nodes_[node] * x[i];
    program_->jg.Run<double>(xs, c, work);
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        F(i, j) += weights_[node] * program_->jg.Output<double>(i * n_ + j, c, work);
  }
}

void ExpressionModel::CheckEquilibrium() const {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n_);
  Eigen::VectorXd f0(n_);
  Drift(zero, f0);
  Eigen::MatrixXd b2(n_, q_);
  DisturbanceMatrix(zero, b2);
  Eigen::VectorXd w0 = Eigen::Map<const Eigen::VectorXd>(w0_.data(), q_);
  const Eigen::VectorXd g0 = q_ > 0 ? Eigen::VectorXd(f0 - b2 * w0) : f0;
  const double f0_norm = f0.cwiseAbs().maxCoeff(), g0_norm = g0.cwiseAbs().maxCoeff();
  if (!(g0_norm <= 1e-10 * (1.0 + f0_norm))) {
    std::ostringstream s;
    s << "the origin is not an equilibrium: |f(0) - b2(0) w0| = " << g0_norm
      << " (an SDC form f(x) = F(x) x + b2 w0 needs f(0) = b2(0) w0: shift the state or give the "
         "constant part as w0)";
    Fail("f", s.str());
  }
  // Each written SDC matrix reproduces g(x) = f(x) - b2(x) w0 at sample points and is finite at 0.
  const int hand = static_cast<int>(program_->sdc.size());
  Eigen::MatrixXd F(n_, n_);
  Eigen::VectorXd x(n_), f(n_);
  for (int k = 0; k < hand; ++k) {
    const std::string key = "sdc." + program_->spec.sdc[k].first;
    Sdc(k, zero, F);
    if (!F.allFinite())
      Fail(key,
           "is not finite at the origin (write sin(x)/x as sinc(x), (cos(x) - 1)/x as "
           "cosm1_over_x(x))");
    for (int point = 0; point < 8; ++point) {
      for (int i = 0; i < n_; ++i)
        x[i] = std::sin(1.3 * (point + 1) + 0.7 * (i + 1) * (point + 2)) * (0.2 + 0.1 * point);
      Drift(x, f);
      if (q_ > 0) {
        DisturbanceMatrix(x, b2);
        f -= b2 * w0;
      }
      Sdc(k, x, F);
      const double residual = (F * x - f).cwiseAbs().maxCoeff();
      const double scale =
          1.0 + f.cwiseAbs().maxCoeff() + F.cwiseAbs().maxCoeff() * x.cwiseAbs().maxCoeff();
      if (!(residual <= 1e-9 * scale)) {
        std::ostringstream s;
        s << "F(x) x differs from f(x) - b2(x) w0 by " << residual << " at x = [" << x.transpose()
          << "]: not an SDC factorization of f";
        Fail(key, s.str());
      }
    }
  }
}

}  // namespace etsdre
