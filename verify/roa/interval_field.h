// etsdre/verify/roa/interval_field.h — interval extensions of closed-loop vector fields and of
// Lyapunov candidates, the inputs of the certificate (verify/roa/certificate.h).
//
// IntervalField: for a box X, enclosures [g](X) of {g(x) : x in X} and [Dg](X) of the Jacobians
// {dg/dx(x) : x in X}. FunctorIntervalField<F> evaluates a model functor's Drift<T> with
// T = IGrad<n> (verify/roa/interval.h); MakeIntervalField finds the functor behind a
// ModelVectorField of a built-in model. The SDRE loop (SdreLoopField) has none: its feedback
// solves a Riccati equation at every state.
//
// IntervalCandidate: enclosures of V, grad V and Hess V over a box. PolynomialIntervalCandidate
// does it for PolynomialLyapunov (quadratic, polynomial and fitted V) term by term.
//
//   std::string why;
//   auto gi = etsdre::MakeIntervalField(field, &why);   // nullptr + why when none exists
//   etsdre::PolynomialIntervalCandidate vi(poly_V);
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/verify/roa/interval.h"
#include "etsdre/verify/roa/lyapunov_candidate.h"

namespace etsdre {

using Box = std::vector<Interval>;

class IntervalField {
 public:
  virtual ~IntervalField() = default;
  virtual int dim() const = 0;
  /// g: n enclosures; J: n x n, row-major (J[i * n + j] encloses dg_i/dx_j).
  virtual void Enclose(const Box& x, Interval* g, Interval* J) const = 0;
};

/// Drift of the functor F (u = 0, w = 0) over boxes, by IGrad<F::kStates>.
template <typename F>
class FunctorIntervalField final : public IntervalField {
 public:
  /// `functor` is borrowed and must outlive the field.
  explicit FunctorIntervalField(const F& functor) : f_(functor) {}
  int dim() const override { return F::kStates; }
  void Enclose(const Box& x, Interval* g, Interval* J) const override {
    constexpr int n = F::kStates;
    std::array<IGrad<n>, n> xi, gi;
    for (int i = 0; i < n; ++i) xi[i] = IGrad<n>(x[i], i);
    f_.Drift(xi.data(), gi.data());
    for (int i = 0; i < n; ++i) {
      g[i] = gi[i].a;
      for (int j = 0; j < n; ++j) J[i * n + j] = gi[i].v[j];
    }
  }

 private:
  const F& f_;
};

/// The interval extension of `field` when it is a ModelVectorField of a built-in model; else
/// nullptr and `why` says why no certificate can run.
std::unique_ptr<IntervalField> MakeIntervalField(const VectorField& field, std::string* why);

/// The interval extension of the drift of a model (built-in models only; nullptr otherwise).
std::unique_ptr<IntervalField> MakeModelIntervalField(const Model& model);

class IntervalCandidate {
 public:
  virtual ~IntervalCandidate() = default;
  virtual int dim() const = 0;
  virtual Interval Value(const Box& x) const = 0;
  /// n enclosures of dV/dx_i over x.
  virtual void Gradient(const Box& x, Interval* g) const = 0;
  /// n x n row-major enclosure of the Hessian over x.
  virtual void Hessian(const Box& x, Interval* H) const = 0;
};

/// Interval extension of a PolynomialLyapunov: sum of c_k prod_i x_i^{e_ki}, even powers by
/// Boost's pow (tight: [-1, 2]^2 = [0, 4]).
class PolynomialIntervalCandidate final : public IntervalCandidate {
 public:
  explicit PolynomialIntervalCandidate(const PolynomialLyapunov& V);
  int dim() const override { return n_; }
  Interval Value(const Box& x) const override;
  void Gradient(const Box& x, Interval* g) const override;
  void Hessian(const Box& x, Interval* H) const override;

 private:
  // x_i^e for e = 0..max_exponent_ (Boost's pow), row i at i * (max_exponent_ + 1).
  std::vector<Interval> Powers(const Box& x) const;
  // prod_i x_i^{e_i} from the table of powers.
  Interval Monomial(const std::vector<Interval>& pw, const std::vector<int>& e) const;
  int n_;
  std::vector<PolynomialTerm> terms_;
  int max_exponent_ = 0;
};

/// Interval extension of a LiftedPolynomialLyapunov: P and its derivatives over the box
/// Z = [X; sin X_j; 2 sin^2(X_j / 2)] (each lifted variable enclosed on its own, so Z contains
/// z(x) for every x in X), then the chain rule with [cos X_j], [sin X_j].
class LiftedIntervalCandidate final : public IntervalCandidate {
 public:
  explicit LiftedIntervalCandidate(const LiftedPolynomialLyapunov& V);
  int dim() const override { return n_; }
  Interval Value(const Box& x) const override;
  void Gradient(const Box& x, Interval* g) const override;
  void Hessian(const Box& x, Interval* H) const override;

 private:
  Box Lift(const Box& x) const;
  int n_;
  std::vector<int> trig_;
  PolynomialIntervalCandidate P_;
};

}  // namespace etsdre
