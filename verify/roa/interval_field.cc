#include "etsdre/verify/roa/interval_field.h"

#include <stdexcept>

#include "etsdre/models/autodiff_model.h"
#include "etsdre/models/cubic_1d.h"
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

}  // namespace

std::unique_ptr<IntervalField> MakeModelIntervalField(const Model& model) {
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
  auto r = MakeModelIntervalField(mf->model());
  if (!r)
    *why = "model '" + mf->model().name() +
           "' is not a built-in functor (plugins have no interval extension)";
  return r;
}

PolynomialIntervalCandidate::PolynomialIntervalCandidate(const PolynomialLyapunov& V)
    : n_(V.dim()), terms_(V.terms()) {}

Interval PolynomialIntervalCandidate::Monomial(const Box& x, const std::vector<int>& e) const {
  Interval r(1.0);
  for (int i = 0; i < n_; ++i)
    if (e[i] > 0) r *= e[i] == 1 ? x[i] : boost::numeric::pow(x[i], e[i]);
  return r;
}

Interval PolynomialIntervalCandidate::Value(const Box& x) const {
  Interval v(0.0);
  for (const auto& t : terms_) v += Interval(t.coefficient) * Monomial(x, t.exponents);
  return v;
}

void PolynomialIntervalCandidate::Gradient(const Box& x, Interval* g) const {
  for (int i = 0; i < n_; ++i) g[i] = Interval(0.0);
  std::vector<int> e;
  for (const auto& t : terms_)
    for (int i = 0; i < n_; ++i) {
      if (t.exponents[i] == 0) continue;
      e = t.exponents;
      const double k = e[i]--;
      g[i] += Interval(t.coefficient) * k * Monomial(x, e);
    }
}

void PolynomialIntervalCandidate::Hessian(const Box& x, Interval* H) const {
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
        const Interval h = Interval(t.coefficient) * k * Monomial(x, e);
        H[i * n_ + j] += h;
        if (j != i) H[j * n_ + i] += h;
      }
}

}  // namespace etsdre
