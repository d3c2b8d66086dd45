#include "etsdre/verify/roa/interval_field.h"

#include <algorithm>
#include <stdexcept>

#include "etsdre/models/autodiff_model.h"
#include "etsdre/models/cubic_1d.h"
#include "etsdre/models/expression_model.h"
#include "etsdre/models/pendulum.h"
#include "etsdre/models/roa_benchmarks.h"
#include "etsdre/models/rov.h"
#include "etsdre/models/vanderpol.h"

namespace etsdre {
namespace {

template <typename F>
std::unique_ptr<IntervalField> TryFunctor(const Model& model) {
  if (const auto* m = dynamic_cast<const AutoDiffModel<F>*>(&model))
    return std::make_unique<FunctorIntervalField<F>>(m->functor());
  return nullptr;
}

template <typename... F>
std::unique_ptr<IntervalField> TryFunctors(const Model& model) {
  std::unique_ptr<IntervalField> r;
  ((r = r ? std::move(r) : TryFunctor<F>(model)), ...);
  return r;
}

// The tape math of rigorous intervals: Boost's outward-rounded operations and the enclosures of
// interval.h. Functions without a rigorous enclosure here are refused before any evaluation.
struct IntervalTapeMath {
  static Interval Sqrt(const Interval& x) { return boost::numeric::sqrt(x); }
  static Interval Sin(const Interval& x) { return IntervalSin(x); }
  static Interval Cos(const Interval& x) { return IntervalCos(x); }
  static Interval Exp(const Interval& x) { return IntervalExp(x); }
  static Interval Abs(const Interval& x) { return boost::numeric::abs(x); }
  static Interval Sign(const Interval& x) {
    if (x.lower() > 0) return Interval(1.0);
    if (x.upper() < 0) return Interval(-1.0);
    if (x.lower() == 0 && x.upper() == 0) return Interval(0.0);
    return Interval(x.lower() < 0 ? -1.0 : 0.0, x.upper() > 0 ? 1.0 : 0.0);
  }
  static Interval PowI(const Interval& x, int n) {
    if (n > 0) return boost::numeric::pow(x, n);
    return Interval(1.0) / boost::numeric::pow(x, -n);
  }
  [[noreturn]] static Interval Unsupported() {
    throw std::logic_error("interval tape: a function without an interval enclosure");
  }
  static Interval Tan(const Interval&) { Unsupported(); }
  static Interval Log(const Interval&) { Unsupported(); }
  static Interval Tanh(const Interval&) { Unsupported(); }
  static Interval Atan(const Interval&) { Unsupported(); }
  static Interval Sinc(const Interval&) { Unsupported(); }
  static Interval CosM1OverX(const Interval&) { Unsupported(); }
};

// The first operation of f or df/dx without a rigorous interval enclosure, or "".
std::string WithoutEnclosure(const ExpressionModel& m) {
  for (const Tape* t : {&m.program().f, &m.program().jf})
    for (TapeOp op : {TapeOp::kTan, TapeOp::kLog, TapeOp::kTanh, TapeOp::kAtan, TapeOp::kSinc,
                      TapeOp::kCosM1OverX})
      if (t->Uses(op)) return TapeOpName(op);
  return "";
}

// The drift of an expression model over boxes: its f and df/dx tapes run on intervals.
class ExpressionIntervalField final : public IntervalField {
 public:
  explicit ExpressionIntervalField(const ExpressionModel& m) : m_(m) {}
  int dim() const override { return m_.num_states(); }
  void Enclose(const Box& x, Interval* g, Interval* J) const override {
    thread_local std::vector<Interval> work;
    if (work.size() < static_cast<size_t>(m_.program().max_slots))
      work.resize(m_.program().max_slots);
    m_.EvaluateDrift<Interval, IntervalTapeMath>(x.data(), g, J, work.data());
  }

 private:
  const ExpressionModel& m_;
};

std::unique_ptr<IntervalField> ExpressionField(const Model& model, std::string* why) {
  const auto* e = dynamic_cast<const ExpressionModel*>(&model);
  if (!e) return nullptr;
  const std::string missing = WithoutEnclosure(*e);
  if (!missing.empty()) {
    if (why)
      *why = "expression model '" + model.name() + "' uses " + missing +
             ", which has no rigorous interval enclosure (the certificate supports + - * / ^ "
             "sqrt sin cos exp abs sign)";
    return nullptr;
  }
  return std::make_unique<ExpressionIntervalField>(*e);
}

}  // namespace

std::unique_ptr<IntervalField> MakeModelIntervalField(const Model& model) {
  if (auto r = ExpressionField(model, nullptr)) return r;
  return TryFunctors<Rov, Pendulum, VanDerPol, VanDerPolReversed, Cubic1d, PowerTwoMachine, Parrilo,
                     Hachicho3>(model);
}

std::unique_ptr<IntervalField> MakeIntervalField(const VectorField& field, std::string* why) {
  const auto* mf = dynamic_cast<const ModelVectorField*>(&field);
  if (!mf) {
    *why =
        "the field is the continuous-time SDRE loop, whose feedback solves a Riccati equation "
        "at every state: it has no interval extension, so no certificate runs (c* is optimized, "
        "the region is sampled)";
    return nullptr;
  }
  if (dynamic_cast<const ExpressionModel*>(&mf->model())) return ExpressionField(mf->model(), why);
  auto r = MakeModelIntervalField(mf->model());
  if (!r)
    *why = "model '" + mf->model().name() +
           "' is not a built-in functor (plugins have no interval extension)";
  return r;
}

PolynomialIntervalCandidate::PolynomialIntervalCandidate(const PolynomialLyapunov& V)
    : n_(V.dim()), terms_(V.terms()) {
  for (const auto& t : terms_)
    for (int e : t.exponents) max_exponent_ = std::max(max_exponent_, e);
}

std::vector<Interval> PolynomialIntervalCandidate::Powers(const Box& x) const {
  // pw[i * (d + 1) + e] = x_i^e by Boost's pow (tight for even e), each computed once per box.
  const int d = max_exponent_;
  std::vector<Interval> pw(n_ * (d + 1), Interval(1.0));
  for (int i = 0; i < n_; ++i)
    for (int e = 1; e <= d; ++e) pw[i * (d + 1) + e] = e == 1 ? x[i] : boost::numeric::pow(x[i], e);
  return pw;
}

Interval PolynomialIntervalCandidate::Monomial(const std::vector<Interval>& pw,
                                               const std::vector<int>& e) const {
  Interval r(1.0);
  for (int i = 0; i < n_; ++i)
    if (e[i] > 0) r *= pw[i * (max_exponent_ + 1) + e[i]];
  return r;
}

Interval PolynomialIntervalCandidate::Value(const Box& x) const {
  const std::vector<Interval> pw = Powers(x);
  Interval v(0.0);
  for (const auto& t : terms_) v += Interval(t.coefficient) * Monomial(pw, t.exponents);
  return v;
}

void PolynomialIntervalCandidate::Gradient(const Box& x, Interval* g) const {
  const std::vector<Interval> pw = Powers(x);
  for (int i = 0; i < n_; ++i) g[i] = Interval(0.0);
  std::vector<int> e;
  for (const auto& t : terms_)
    for (int i = 0; i < n_; ++i) {
      if (t.exponents[i] == 0) continue;
      e = t.exponents;
      const double k = e[i]--;
      g[i] += Interval(t.coefficient) * k * Monomial(pw, e);
    }
}

void PolynomialIntervalCandidate::Hessian(const Box& x, Interval* H) const {
  const std::vector<Interval> pw = Powers(x);
  for (int i = 0; i < n_ * n_; ++i) H[i] = Interval(0.0);
  std::vector<int> e;
  for (const auto& t : terms_)
    for (int i = 0; i < n_; ++i)
      for (int j = i; j < n_; ++j) {
        e = t.exponents;
        double k = e[i]--;
        if (e[i] < 0) continue;
        k *= e[j]--;
        if (e[j] < 0 || k == 0) continue;
        const Interval h = Interval(t.coefficient) * k * Monomial(pw, e);
        H[i * n_ + j] += h;
        if (j != i) H[j * n_ + i] += h;
      }
}

LiftedIntervalCandidate::LiftedIntervalCandidate(const LiftedPolynomialLyapunov& V)
    : n_(V.dim()), trig_(V.trig()), P_(V.polynomial()) {}

Box LiftedIntervalCandidate::Lift(const Box& x) const {
  Box z(x.begin(), x.end());
  for (int j : trig_) {
    const Interval h = IntervalSin(x[j] * 0.5);
    z.push_back(IntervalSin(x[j]));
    z.push_back(boost::numeric::square(h) * 2.0);
  }
  return z;
}

Interval LiftedIntervalCandidate::Value(const Box& x) const { return P_.Value(Lift(x)); }

void LiftedIntervalCandidate::Gradient(const Box& x, Interval* g) const {
  const Box z = Lift(x);
  std::vector<Interval> gz(z.size());
  P_.Gradient(z, gz.data());
  for (int i = 0; i < n_; ++i) g[i] = gz[i];
  for (size_t a = 0; a < trig_.size(); ++a) {
    const int j = trig_[a];
    g[j] += gz[n_ + 2 * a] * IntervalCos(x[j]) + gz[n_ + 2 * a + 1] * IntervalSin(x[j]);
  }
}

void LiftedIntervalCandidate::Hessian(const Box& x, Interval* H) const {
  const Box z = Lift(x);
  const int m = static_cast<int>(z.size());
  std::vector<Interval> gz(m), Hz(m * m);
  P_.Gradient(z, gz.data());
  P_.Hessian(z, Hz.data());
  // D = dz/dx: row i < n is e_i; row n + 2a is cos(x_j) e_j, row n + 2a + 1 is sin(x_j) e_j.
  std::vector<int> col(m);
  std::vector<Interval> d(m, Interval(1.0));
  for (int i = 0; i < n_; ++i) col[i] = i;
  for (size_t a = 0; a < trig_.size(); ++a) {
    const int j = trig_[a];
    col[n_ + 2 * a] = col[n_ + 2 * a + 1] = j;
    d[n_ + 2 * a] = IntervalCos(x[j]);
    d[n_ + 2 * a + 1] = IntervalSin(x[j]);
  }
  for (int i = 0; i < n_ * n_; ++i) H[i] = Interval(0.0);
  for (int p = 0; p < m; ++p)
    for (int q = 0; q < m; ++q) H[col[p] * n_ + col[q]] += d[p] * Hz[p * m + q] * d[q];
  for (size_t a = 0; a < trig_.size(); ++a) {
    const int j = trig_[a];
    H[j * n_ + j] += -gz[n_ + 2 * a] * IntervalSin(x[j]) + gz[n_ + 2 * a + 1] * IntervalCos(x[j]);
  }
}

}  // namespace etsdre
