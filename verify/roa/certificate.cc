#include "etsdre/verify/roa/certificate.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "etsdre/synthesis/common/batch.h"
#include "etsdre/synthesis/common/parallel.h"

namespace etsdre {
namespace {

namespace bn = boost::numeric;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double Mag(const Interval& x) { return std::max(std::abs(x.lower()), std::abs(x.upper())); }
bool Empty(const Interval& x) { return !(x.lower() <= x.upper()); }
Interval Intersect(const Interval& a, const Interval& b) {
  return Interval(std::max(a.lower(), b.lower()), std::min(a.upper(), b.upper()), true);
}
bool Overlap(const Interval& a, const Interval& b) {
  return a.lower() <= b.upper() && b.lower() <= a.upper();
}
Box Point(const std::vector<double>& x) {
  Box b;
  for (double v : x) b.emplace_back(v);
  return b;
}
std::vector<double> Midpoint(const Box& X) {
  std::vector<double> m(X.size());
  for (size_t i = 0; i < X.size(); ++i) m[i] = bn::median(X[i]);
  return m;
}

// Every state of one box evaluation, kept per thread (no allocation per box).
struct Workspace {
  explicit Workspace(int n)
      : n(n),
        g(n),
        J(n * n),
        grad(n),
        H(n * n),
        gm(n),
        Jm(n * n),
        gradm(n),
        Hm(n * n),
        gv(n),
        Jv(n * n),
        gradv(n),
        Hv(n * n),
        dvdot(n) {}
  int n;
  std::vector<Interval> g, J, grad, H, gm, Jm, gradm, Hm, gv, Jv, gradv, Hv, dvdot;
};

enum class BoxOutcome { kBall, kExcluded, kProven, kSplit, kRefuted, kInconsistent };

struct LevelProblem {
  const IntervalField& g;
  const IntervalCandidate& V;
  double c;
  const Box& domain;
  double r;
  const CertificateOptions& o;
  /// region: component — a refuted box still gets its split coordinate, and V <= c on the
  /// boundary of D refutes the box after its Vdot enclosure (for that coordinate).
  bool component = false;
  const JoinLevel* join = nullptr;
};

Interval Dot(const std::vector<Interval>& a, const std::vector<Interval>& b) {
  Interval s(0.0);
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// V over X: natural extension intersected with the mean-value form around m.
Interval EncloseV(const LevelProblem& p, const Box& X, const std::vector<double>& m, Workspace& w) {
  Interval v = p.V.Value(X);
  p.V.Gradient(X, w.gv.data());
  Interval mv = p.V.Value(Point(m));
  for (int j = 0; j < w.n; ++j) mv += w.gv[j] * (X[j] - m[j]);
  return Intersect(v, mv);
}

// The mean-value theorem between m and the vertex v for f with slope enclosure D (rows of n).
bool MeanValueHolds(const Interval* fv, const Interval* fm, const Interval* D, int rows,
                    const std::vector<double>& v, const std::vector<double>& m) {
  for (int i = 0; i < rows; ++i) {
    Interval s(0.0);
    for (size_t j = 0; j < v.size(); ++j) s += D[i * v.size() + j] * (Interval(v[j]) - m[j]);
    if (!Overlap(fv[i] - fm[i], s)) return false;
  }
  return true;
}

BoxOutcome ProcessBox(const LevelProblem& p, const Box& X, Workspace& w, int* split_dim,
                      std::vector<double>* counterexample, std::string* reason) {
  const int n = w.n;
  bool in_ball = true;
  for (int i = 0; i < n; ++i) in_ball = in_ball && X[i].lower() >= -p.r && X[i].upper() <= p.r;
  if (in_ball) return BoxOutcome::kBall;
  const std::vector<double> m = Midpoint(X);
  const Interval v = EncloseV(p, X, m, w);
  if (Empty(v)) {
    *reason = "the enclosures of V (natural and mean-value form) do not intersect";
    return BoxOutcome::kInconsistent;
  }
  if (v.lower() > p.c) return BoxOutcome::kExcluded;

  // Faces of X on the boundary of D must have V > c.
  bool faces_ok = true;
  std::vector<double> boundary_point;
  for (int i = 0; i < n && faces_ok; ++i)
    for (int side = 0; side < 2; ++side) {
      const double b = side == 0 ? p.domain[i].lower() : p.domain[i].upper();
      if ((side == 0 ? X[i].lower() : X[i].upper()) != b) continue;
      Box F = X;
      F[i] = Interval(b);
      std::vector<double> fm = m;
      fm[i] = b;
      if (EncloseV(p, F, fm, w).lower() > p.c) continue;
      faces_ok = false;
      if (p.V.Value(Point(fm)).upper() <= p.c && boundary_point.empty()) {
        boundary_point = fm;
        if (p.component) continue;
        *counterexample = fm;
        *reason = "V <= c on the boundary of the domain";
        return BoxOutcome::kRefuted;
      }
    }

  p.V.Gradient(X, w.grad.data());
  p.V.Hessian(X, w.H.data());
  p.g.Enclose(X, w.g.data(), w.J.data());
  const Box M = Point(m);
  p.V.Gradient(M, w.gradm.data());
  p.V.Hessian(M, w.Hm.data());
  p.g.Enclose(M, w.gm.data(), w.Jm.data());
  const Interval vdot_m = Dot(w.gradm, w.gm);
  Interval mv = vdot_m;
  for (int j = 0; j < n; ++j) {
    Interval d(0.0);
    for (int k = 0; k < n; ++k) d += w.H[k * n + j] * w.g[k] + w.grad[k] * w.J[k * n + j];
    w.dvdot[j] = d;
    mv += d * (X[j] - m[j]);
  }
  const Interval vdot = Intersect(Dot(w.grad, w.g), mv);

  // The mean-value theorem at the lower vertex.
  std::vector<double> vx(n);
  for (int i = 0; i < n; ++i) vx[i] = X[i].lower();
  const Box VX = Point(vx);
  p.V.Gradient(VX, w.gradv.data());
  p.g.Enclose(VX, w.gv.data(), w.Jv.data());
  const Interval Vv = p.V.Value(VX), Vm = p.V.Value(M);
  if (Empty(vdot) || !MeanValueHolds(&Vv, &Vm, w.grad.data(), 1, vx, m)) {
    *reason = "grad V enclosure contradicts the mean-value theorem";
    return BoxOutcome::kInconsistent;
  }
  if (!MeanValueHolds(w.gv.data(), w.gm.data(), w.J.data(), n, vx, m)) {
    *reason = "the Jacobian enclosure of the field contradicts the mean-value theorem";
    return BoxOutcome::kInconsistent;
  }
  if (!MeanValueHolds(w.gradv.data(), w.gradm.data(), w.H.data(), n, vx, m)) {
    *reason = "Hess V enclosure contradicts the mean-value theorem";
    return BoxOutcome::kInconsistent;
  }
  if (vdot.upper() < 0 && faces_ok) return BoxOutcome::kProven;

  int best = 0;
  double best_score = -1;
  for (int j = 0; j < n; ++j) {
    const double wj = bn::width(X[j]);
    const double score = p.o.split == "width" ? wj : Mag(w.dvdot[j]) * wj;
    if (score > best_score) best = j, best_score = score;
  }
  if (!(best_score > 0)) {
    for (int j = 0; j < n; ++j)
      if (bn::width(X[j]) > bn::width(X[best])) best = j;
  }
  *split_dim = best;
  if (!boundary_point.empty()) {
    *counterexample = boundary_point;
    *reason = "V <= c on the boundary of the domain";
    return BoxOutcome::kRefuted;
  }
  bool origin = true;
  for (double x : m) origin = origin && x == 0;
  if (!origin && Vm.upper() <= p.c && vdot_m.lower() >= 0) {
    *counterexample = m;
    *reason = "Vdot >= 0 at a point with V <= c";
    return BoxOutcome::kRefuted;
  }
  return BoxOutcome::kSplit;
}

void Bisect(const Box& X, int j, Box* lo, Box* hi) {
  *lo = X;
  *hi = X;
  const double m = bn::median(X[j]);
  (*lo)[j] = Interval(X[j].lower(), m);
  (*hi)[j] = Interval(m, X[j].upper());
}

std::string Format(const std::vector<double>& x) {
  std::ostringstream s;
  s.precision(10);
  s << "[";
  for (size_t i = 0; i < x.size(); ++i) s << (i ? ", " : "") << x[i];
  s << "]";
  return s.str();
}

// region: component. A leaf of the subdivision that is not proven V > c: proven (Vdot < 0 on
// it, V > c on its faces on the boundary of D), inside the ball, or undecided: a counterexample
// (Vdot >= 0 at its centre with V <= c there, or V <= c at a face centre on the boundary of D)
// or the depth limit. An undecided leaf of the origin's box-component is split again (below).
enum class LeafKind : int { kBall, kProven, kCounterexample, kUnresolved };

struct Leaf {
  Box X;
  int depth = 0;
  /// Depth at which the first undecided ancestor was found (-1: none).
  int base = -1;
  int split = 0;
  LeafKind kind = LeafKind::kProven;
  std::vector<double> cex;
  std::string why;  ///< counterexample: what holds at cex
};

// Bisections an undecided leaf of the component may still get below its first undecided
// ancestor: 4 per coordinate (the leaf shrinks 16-fold in each), 2^(4n) leaves at most.
int RefineDepth(int n) { return 4 * n; }

struct Subtree {
  std::vector<Leaf> leaves;
  long boxes = 0;
  int depth = 0;
  CertificateVerdict verdict = CertificateVerdict::kCertified;
  std::string reason;
  std::vector<double> cex;  ///< refuted: the counterexample joined to the origin (p.join)
};

void LowerTo(std::atomic<int>* first, int k) {
  int prev = first->load();
  while (k < prev && !first->compare_exchange_weak(prev, k)) {
  }
}

bool Splits(const Box& X, int j) {
  const double m = bn::median(X[j]);
  return X[j].lower() < m && m < X[j].upper();
}

// The non-excluded leaves of the subtree of X (depth d, first undecided ancestor at `base`),
// depth first; stops at `budget` boxes (inconclusive), an inconsistent enclosure, a
// counterexample joined to the origin (p.join) or, for root `root`, when *first_fail < root.
void ExploreComponent(const LevelProblem& p, const Box& X0, int d0, int base0, long budget,
                      Workspace& w, Subtree* out, int root = -1,
                      std::atomic<int>* first_fail = nullptr) {
  struct Item {
    Box X;
    int d, base;
  };
  std::vector<Item> stack = {{X0, d0, base0}};
  std::vector<double> cex;
  std::string reason;
  Box lo, hi;
  while (!stack.empty() && !(first_fail && first_fail->load(std::memory_order_relaxed) < root)) {
    Item it = std::move(stack.back());
    stack.pop_back();
    if (++out->boxes > budget) {
      out->verdict = CertificateVerdict::kInconclusive;
      out->reason = "box budget of " + std::to_string(budget) + " exhausted";
      return;
    }
    out->depth = std::max(out->depth, it.d);
    int j = 0;
    const BoxOutcome r = ProcessBox(p, it.X, w, &j, &cex, &reason);
    Leaf leaf{it.X, it.d, it.base, j, LeafKind::kProven, {}, {}};
    switch (r) {
      case BoxOutcome::kExcluded:
        continue;
      case BoxOutcome::kBall:
        leaf.kind = LeafKind::kBall;
        break;
      case BoxOutcome::kProven:
        break;
      case BoxOutcome::kInconsistent:
        out->verdict = CertificateVerdict::kInconsistent;
        out->reason = reason + " on a box around " + Format(Midpoint(it.X));
        if (first_fail) LowerTo(first_fail, root);
        return;
      case BoxOutcome::kRefuted:
        if (p.join && *p.join && (*p.join)(cex) <= p.c) {
          out->verdict = CertificateVerdict::kRefuted;
          out->cex = cex;
          out->reason = reason + " at x = " + Format(cex) +
                        ", a point joined to the origin's component of {V <= c} on the grid "
                        "(sampled)";
          if (first_fail) LowerTo(first_fail, root);
          return;
        }
        leaf.kind = LeafKind::kCounterexample;
        leaf.cex = cex;
        leaf.why = reason;
        if (leaf.base < 0) leaf.base = it.d;
        break;
      case BoxOutcome::kSplit:
        // Below an undecided ancestor the depth is bounded as for its refinement.
        if (it.d >= p.o.max_depth || !Splits(it.X, j) ||
            (it.base >= 0 && it.d >= it.base + RefineDepth(static_cast<int>(it.X.size())))) {
          leaf.kind = LeafKind::kUnresolved;
          break;
        }
        Bisect(it.X, j, &lo, &hi);
        stack.push_back({hi, it.d + 1, it.base});
        stack.push_back({lo, it.d + 1, it.base});
        continue;
    }
    out->leaves.push_back(std::move(leaf));
  }
}

bool ContainsOrigin(const Box& X) {
  for (const Interval& x : X)
    if (!(x.lower() <= 0 && 0 <= x.upper())) return false;
  return true;
}

// Flags the leaves of the connected component (closed boxes sharing a point) of the union of
// all leaves that contains the origin.
std::vector<char> OriginComponent(const Box& domain, const std::vector<Leaf>& leaves) {
  std::vector<Box> boxes;
  boxes.reserve(leaves.size());
  for (const Leaf& l : leaves) boxes.push_back(l.X);
  const BoxIndex index(domain, boxes);
  std::vector<char> in(leaves.size(), 0);
  std::vector<int> queue;
  for (size_t k = 0; k < leaves.size(); ++k)
    if (ContainsOrigin(boxes[k])) in[k] = 1, queue.push_back(static_cast<int>(k));
  while (!queue.empty()) {
    const int k = queue.back();
    queue.pop_back();
    for (int t : index.Touching(boxes[k]))
      if (!in[t]) in[t] = 1, queue.push_back(t);
  }
  return in;
}

bool Refinable(const Leaf& l, int n, int max_depth) {
  return l.kind == LeafKind::kCounterexample && l.depth < max_depth &&
         l.depth < l.base + RefineDepth(n) && Splits(l.X, l.split);
}

// (b) on the origin's box-component only: the roots as in whole-set mode (a batch), keeping
// the leaves; then rounds that split the undecided leaves of the component (while Refinable)
// until none is left in it (certified) or those left cannot be split (refuted, inconclusive).
LevelAttempt CertifyComponent(const LevelProblem& p, const std::vector<std::pair<Box, int>>& roots,
                              const CertificateProgress& progress) {
  LevelAttempt a;
  a.c = p.c;
  const int n = static_cast<int>(p.domain.size());
  const int R = static_cast<int>(roots.size());
  std::vector<Subtree> sub(R);
  std::atomic<long> boxes{0};
  // As in whole-set mode: a refuted or inconsistent root k stops the roots after k only, and
  // the attempt's result is that of the first such root (the same for any thread count).
  std::atomic<int> first_fail{R};
  Batch batch;
  batch.name = "roa.certificate";
  batch.size = R;
  batch.threads = p.o.threads;
  batch.save = [&](int k, ByteWriter& out) {
    const Subtree& s = sub[k];
    out.Put(s.boxes);
    out.Put(s.depth);
    out.Put(s.verdict);
    out.Put(s.reason);
    out.Put(s.cex);
    out.Put(static_cast<std::uint64_t>(s.leaves.size()));
    for (const Leaf& l : s.leaves) {
      for (const Interval& x : l.X) out.Put(std::pair<double, double>(x.lower(), x.upper()));
      out.Put(l.depth);
      out.Put(l.base);
      out.Put(l.split);
      out.Put(l.kind);
      out.Put(l.cex);
      out.Put(l.why);
    }
  };
  batch.load = [&](int k, ByteReader& in) {
    Subtree& s = sub[k];
    in.Get(s.boxes);
    in.Get(s.depth);
    in.Get(s.verdict);
    in.Get(s.reason);
    in.Get(s.cex);
    if (s.verdict == CertificateVerdict::kRefuted || s.verdict == CertificateVerdict::kInconsistent)
      LowerTo(&first_fail, k);
    std::uint64_t count = 0;
    in.Get(count);
    s.leaves.assign(count, Leaf{});
    for (Leaf& l : s.leaves) {
      l.X.clear();
      for (int i = 0; i < n; ++i) {
        std::pair<double, double> x;
        in.Get(x);
        l.X.emplace_back(x.first, x.second);
      }
      in.Get(l.depth);
      in.Get(l.base);
      in.Get(l.split);
      in.Get(l.kind);
      in.Get(l.cex);
      in.Get(l.why);
    }
  };
  if (progress) batch.progress = [&](int, int) { progress(p.c, boxes.load()); };
  batch.run = [&](int k) {
    Workspace w(n);
    ExploreComponent(p, roots[k].first, roots[k].second, -1, p.o.max_boxes, w, &sub[k], k,
                     &first_fail);
    boxes.fetch_add(sub[k].boxes, std::memory_order_relaxed);
  };
  RunBatch(batch);
  const int kf = first_fail.load();
  if (kf < R) {
    for (int k = 0; k <= kf; ++k) {
      a.boxes += std::min<long>(sub[k].boxes, p.o.max_boxes);
      a.max_depth = std::max(a.max_depth, sub[k].depth);
    }
    a.verdict = sub[kf].verdict;
    a.reason = sub[kf].reason;
    a.counterexample = sub[kf].cex;
    return a;
  }
  std::vector<Leaf> leaves;
  for (int k = 0; k < R; ++k) {
    Subtree& s = sub[k];
    a.boxes += std::min<long>(s.boxes, p.o.max_boxes);
    a.max_depth = std::max(a.max_depth, s.depth);
    if (s.verdict != CertificateVerdict::kCertified &&
        a.verdict != CertificateVerdict::kInconsistent &&
        (s.verdict == CertificateVerdict::kInconsistent || a.reason.empty())) {
      a.verdict = s.verdict;
      a.reason = s.reason;
    }
    for (Leaf& l : s.leaves) leaves.push_back(std::move(l));
  }
  if (!a.reason.empty()) return a;
  // Splitting the undecided leaves of the component, one bisection of each per round (their
  // subtrees are bounded by RefineDepth): one more root's budget in all; when it runs out, the
  // leaves as they are decide.
  long refine_budget = p.o.max_boxes;
  std::vector<char> in;
  for (;;) {
    in = OriginComponent(p.domain, leaves);
    std::vector<int> split;
    for (size_t k = 0; k < leaves.size(); ++k)
      if (in[k] && Refinable(leaves[k], n, p.o.max_depth)) split.push_back(static_cast<int>(k));
    if (split.empty() || refine_budget < static_cast<long>(2 * split.size())) break;
    std::vector<Subtree> parts(2 * split.size());
    ParallelFor(static_cast<int>(split.size()), p.o.threads, [&](int s) {
      Workspace w(n);
      const Leaf& l = leaves[split[s]];
      Box lo, hi;
      Bisect(l.X, l.split, &lo, &hi);
      const long unbounded = std::numeric_limits<long>::max();
      ExploreComponent(p, lo, l.depth + 1, l.base, unbounded, w, &parts[2 * s]);
      ExploreComponent(p, hi, l.depth + 1, l.base, unbounded, w, &parts[2 * s + 1]);
    });
    ++a.component.refinement_rounds;
    std::vector<Leaf> next;
    size_t s = 0;
    for (size_t k = 0; k < leaves.size(); ++k) {
      if (s < split.size() && split[s] == static_cast<int>(k)) {
        for (int h = 0; h < 2; ++h) {
          Subtree& part = parts[2 * s + h];
          refine_budget -= part.boxes;
          a.boxes += part.boxes;
          a.max_depth = std::max(a.max_depth, part.depth);
          if (part.verdict != CertificateVerdict::kCertified && a.reason.empty()) {
            a.verdict = part.verdict;
            a.reason = part.reason;
            a.counterexample = part.cex;
          }
          for (Leaf& l : part.leaves) next.push_back(std::move(l));
        }
        ++s;
      } else {
        next.push_back(std::move(leaves[k]));
      }
    }
    leaves = std::move(next);
    if (!a.reason.empty()) return a;
    if (progress) progress(p.c, a.boxes);
  }
  a.component.leaves = static_cast<long>(leaves.size());
  const Leaf* refuting = nullptr;
  const Leaf* unresolved = nullptr;
  double refuting_v = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < leaves.size(); ++k) {
    const Leaf& l = leaves[k];
    const bool undecided = l.kind == LeafKind::kCounterexample || l.kind == LeafKind::kUnresolved;
    if (!in[k]) {
      a.component.bad_outside += undecided;
      continue;
    }
    ++a.component.component_boxes;
    if (l.kind == LeafKind::kUnresolved && !unresolved) unresolved = &l;
    if (l.kind == LeafKind::kCounterexample) {
      const double v = p.V.Value(Point(l.cex)).upper();
      if (v < refuting_v) refuting_v = v, refuting = &l;
    }
  }
  if (refuting) {
    a.verdict = CertificateVerdict::kRefuted;
    a.counterexample = refuting->cex;
    a.reason = refuting->why + " at x = " + Format(refuting->cex) +
               ", in a box of the origin's box-component (x itself is not proven to lie in the "
               "origin's component of {V <= c})";
    return a;
  }
  if (unresolved) {
    a.verdict = CertificateVerdict::kInconclusive;
    a.reason = "depth " + std::to_string(p.o.max_depth) +
               " reached in the origin's box-component near x = " + Format(Midpoint(unresolved->X));
    return a;
  }
  a.verdict = CertificateVerdict::kCertified;
  for (size_t k = 0; k < leaves.size(); ++k)
    if (in[k]) a.component.component.push_back(leaves[k].X);
  return a;
}

}  // namespace

BoxIndex::BoxIndex(const Box& domain, const std::vector<Box>& boxes)
    : boxes_(boxes), domain_(domain), n_(static_cast<int>(domain.size())), G_(1) {
  // About four boxes per cell on average, at most 2^20 cells.
  const double want = std::max(1.0, 4.0 * static_cast<double>(boxes.size()));
  while (std::pow(2.0 * G_, n_) <= std::min(want, 1048576.0)) G_ *= 2;
  const size_t cells = static_cast<size_t>(std::pow(G_, n_));
  // Compressed rows: first_[c] .. first_[c + 1] index the boxes registered in cell c.
  first_.assign(cells + 1, 0);
  for (const Box& X : boxes)
    for (int c : Cells(X)) ++first_[c + 1];
  for (size_t c = 0; c < cells; ++c) first_[c + 1] += first_[c];
  entries_.resize(first_[cells]);
  std::vector<long> fill(first_.begin(), first_.end() - 1);
  for (size_t k = 0; k < boxes.size(); ++k)
    for (int c : Cells(boxes[k])) entries_[fill[c]++] = static_cast<int>(k);
}

int BoxIndex::Cell(int axis, double v) const {
  const double t = (v - domain_[axis].lower()) / bn::width(domain_[axis]) * G_;
  return std::clamp(static_cast<int>(std::floor(std::clamp(t, 0.0, double(G_)))), 0, G_ - 1);
}

std::vector<int> BoxIndex::Cells(const Box& X) const {
  std::vector<int> out = {0};
  long stride = 1;
  for (int i = 0; i < n_; ++i) {
    const int a = Cell(i, X[i].lower()), b = Cell(i, X[i].upper());
    std::vector<int> next;
    for (int c : out)
      for (int q = a; q <= b; ++q) next.push_back(c + static_cast<int>(q * stride));
    out = std::move(next);
    stride *= G_;
  }
  return out;
}

std::vector<int> BoxIndex::Touching(const Box& X) const {
  std::vector<int> out;
  for (int c : Cells(X))
    for (long e = first_[c]; e < first_[c + 1]; ++e) {
      const int k = entries_[e];
      bool touch = true;
      for (int i = 0; i < n_ && touch; ++i)
        touch = boxes_[k][i].lower() <= X[i].upper() && X[i].lower() <= boxes_[k][i].upper();
      if (touch) out.push_back(k);
    }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool BoxIndex::Contains(const std::vector<double>& x) const {
  Box P;
  for (double v : x) P.emplace_back(v);
  return !Touching(P).empty();
}

bool CertificateOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    *error = e;
    return false;
  };
  if (!(relative_gap > 0 && relative_gap < 1)) return fail("relative_gap must be in (0, 1)");
  if (max_boxes < 1) return fail("max_boxes must be >= 1");
  if (max_depth < 1 || max_depth > 200) return fail("max_depth must be in [1, 200]");
  if (split != "smear" && split != "width") return fail("split must be smear or width");
  if (threads < 0) return fail("threads must be >= 0");
  if (!(ball_radius >= 0)) return fail("ball_radius must be >= 0");
  if (max_levels < 1) return fail("max_levels must be >= 1");
  if (region != "whole_set" && region != "component")
    return fail("region must be whole_set or component");
  return true;
}

const char* ToString(CertificateVerdict v) {
  switch (v) {
    case CertificateVerdict::kCertified:
      return "certified";
    case CertificateVerdict::kRefuted:
      return "refuted";
    case CertificateVerdict::kInconclusive:
      return "inconclusive";
    case CertificateVerdict::kInconsistent:
      return "inconsistent";
  }
  return "?";
}

BallProof ProveBall(const IntervalField& g, const IntervalCandidate& V, double radius) {
  BallProof b;
  b.radius = radius;
  const int n = g.dim();
  std::vector<Interval> g0(n), J(n * n), grad0(n), H(n * n);
  const Box zero(n, Interval(0.0));
  g.Enclose(zero, g0.data(), J.data());
  V.Gradient(zero, grad0.data());
  for (int i = 0; i < n; ++i)
    if (g0[i].lower() != 0 || g0[i].upper() != 0 || grad0[i].lower() != 0 ||
        grad0[i].upper() != 0) {
      b.reason = "g(0) = 0 and grad V(0) = 0 do not hold exactly in interval arithmetic";
      return b;
    }
  const Box B(n, Interval(-radius, radius));
  g.Enclose(B, g0.data(), J.data());
  V.Hessian(B, H.data());
  // S = sym(H J).
  std::vector<Interval> N(n * n), S(n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      Interval s(0.0);
      for (int k = 0; k < n; ++k) s += H[i * n + k] * J[k * n + j];
      N[i * n + j] = s;
    }
  Eigen::MatrixXd mid(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      S[i * n + j] = (N[i * n + j] + N[j * n + i]) * 0.5;
      mid(i, j) = bn::median(S[i * n + j]);
    }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(mid);
  const Eigen::MatrixXd T = es.eigenvectors();
  // Gershgorin on T^T T (nonsingular T) and on T^T S T (negative definite).
  for (int pass = 0; pass < 2; ++pass) {
    for (int a = 0; a < n; ++a) {
      Interval diag(0.0);
      double off = 0;
      for (int c = 0; c < n; ++c) {
        Interval e(0.0);
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            const Interval s = pass == 0 ? Interval(i == j ? 1.0 : 0.0) : S[i * n + j];
            e += Interval(T(i, a)) * s * T(j, c);
          }
        if (c == a)
          diag = e;
        else
          off = (Interval(off) + Mag(e)).upper();
      }
      const bool ok = pass == 0 ? (diag - off).lower() > 0 : (diag + off).upper() < 0;
      if (!ok) {
        b.reason = pass == 0 ? "the eigenvector matrix is not provably nonsingular"
                             : "sym(Hess V Dg) over the ball is not provably negative definite";
        return b;
      }
    }
  }
  b.proven = true;
  return b;
}

LevelAttempt CertifyLevel(const IntervalField& g, const IntervalCandidate& V, double c,
                          const Box& domain, double ball_radius, const CertificateOptions& o,
                          const CertificateProgress& progress, const JoinLevel& join) {
  const auto t0 = std::chrono::steady_clock::now();
  LevelAttempt a;
  a.c = c;
  const int n = g.dim();
  const LevelProblem p{g, V, c, domain, ball_radius, o, o.region == "component", &join};
  // Breadth-first splits of D by width into at least 64 boxes (the parallel grain).
  std::vector<std::pair<Box, int>> roots = {{domain, 0}};
  while (roots.size() < 64) {
    std::vector<std::pair<Box, int>> next;
    for (const auto& [X, d] : roots) {
      int j = 0;
      for (int i = 1; i < n; ++i)
        if (bn::width(X[i]) > bn::width(X[j])) j = i;
      Box lo, hi;
      Bisect(X, j, &lo, &hi);
      next.push_back({lo, d + 1});
      next.push_back({hi, d + 1});
    }
    roots = std::move(next);
  }
  if (p.component) {
    a = CertifyComponent(p, roots, progress);
    a.seconds = Seconds(t0);
    return a;
  }
  // Roots run independently; a failure in root k stops the roots after k only, and the result
  // is that of the first failing root with the boxes of the roots up to it: the same for any
  // thread count and schedule.
  const int R = static_cast<int>(roots.size());
  std::atomic<long> boxes{0};
  std::atomic<int> first_fail{R};
  std::vector<long> root_boxes(R, 0);
  std::vector<int> root_depth(R, 0);
  std::vector<CertificateVerdict> root_verdict(R, CertificateVerdict::kCertified);
  std::vector<std::string> root_reason(R);
  std::vector<std::vector<double>> root_cex(R);
  // The roots are a batch (batch.h): on MPI ranks x threads, each root's result moved as bytes.
  Batch batch;
  batch.name = "roa.certificate";
  batch.size = R;
  batch.threads = o.threads;
  // A root's result, written and read field by field in the same order.
  auto fields = [&](int k, auto&& io) {
    io(root_boxes[k]);
    io(root_depth[k]);
    io(root_verdict[k]);
    io(root_reason[k]);
    io(root_cex[k]);
  };
  batch.save = [&](int k, ByteWriter& out) { fields(k, [&](auto& v) { out.Put(v); }); };
  batch.load = [&](int k, ByteReader& in) {
    fields(k, [&](auto& v) { in.Get(v); });
    // A root that failed on another process stops the later roots here too.
    if (root_verdict[k] == CertificateVerdict::kRefuted ||
        root_verdict[k] == CertificateVerdict::kInconsistent)
      LowerTo(&first_fail, k);
  };
  if (progress) batch.progress = [&](int, int) { progress(c, boxes.load()); };
  batch.run = [&](int k) {
    Workspace w(n);
    std::vector<std::pair<Box, int>> stack = {roots[k]};
    Box lo, hi;
    std::vector<double> cex;
    std::string reason;
    // Refuted and inconsistent stop the later roots; inconclusive (budget, depth) only
    // records, so that a refutation elsewhere still shows.
    auto fail = [&](CertificateVerdict v, std::string why) {
      if (root_verdict[k] != CertificateVerdict::kCertified &&
          v == CertificateVerdict::kInconclusive)
        return;
      root_verdict[k] = v;
      root_reason[k] = std::move(why);
      if (v == CertificateVerdict::kInconclusive) return;
      LowerTo(&first_fail, k);
    };
    while (!stack.empty() && first_fail.load(std::memory_order_relaxed) > k) {
      auto [X, d] = std::move(stack.back());
      stack.pop_back();
      if (++root_boxes[k] > o.max_boxes)
        return fail(CertificateVerdict::kInconclusive,
                    "box budget of " + std::to_string(o.max_boxes) + " per root exhausted");
      boxes.fetch_add(1, std::memory_order_relaxed);
      root_depth[k] = std::max(root_depth[k], d);
      int j = 0;
      switch (ProcessBox(p, X, w, &j, &cex, &reason)) {
        case BoxOutcome::kBall:
        case BoxOutcome::kExcluded:
        case BoxOutcome::kProven:
          break;
        case BoxOutcome::kRefuted:
          root_cex[k] = cex;
          return fail(CertificateVerdict::kRefuted, reason + " at x = " + Format(cex));
        case BoxOutcome::kInconsistent:
          return fail(CertificateVerdict::kInconsistent,
                      reason + " on a box around " + Format(Midpoint(X)));
        case BoxOutcome::kSplit:
          if (d >= o.max_depth) {
            fail(CertificateVerdict::kInconclusive, "depth " + std::to_string(o.max_depth) +
                                                        " reached near x = " + Format(Midpoint(X)));
            break;
          }
          Bisect(X, j, &lo, &hi);
          stack.push_back({hi, d + 1});
          stack.push_back({lo, d + 1});
          break;
      }
    }
  };
  RunBatch(batch);
  const int kf = first_fail.load();
  CertificateVerdict verdict = CertificateVerdict::kCertified;
  int shown = kf;
  if (kf == R)
    for (int k = R - 1; k >= 0; --k)
      if (root_verdict[k] != CertificateVerdict::kCertified) shown = k;
  if (shown < R) {
    verdict = root_verdict[shown];
    a.reason = root_reason[shown];
    a.counterexample = root_cex[shown];
  }
  long total = 0;
  int depth = 0;
  for (int k = 0; k <= std::min(kf, R - 1); ++k) {
    total += std::min<long>(root_boxes[k], o.max_boxes);
    depth = std::max(depth, root_depth[k]);
  }
  a.verdict = verdict;
  a.boxes = total;
  a.max_depth = depth;
  a.seconds = Seconds(t0);
  return a;
}

RoaCertificate CertifyRegion(const IntervalField& g, const IntervalCandidate& V, double c_upper,
                             const Box& domain, const CertificateOptions& o,
                             const CertificateProgress& progress, const JoinLevel& join) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument("certificate options: " + error);
  const int n = g.dim();
  if (V.dim() != n || static_cast<int>(domain.size()) != n)
    throw std::invalid_argument("certificate: dimensions of field, V and domain differ");
  const auto t0 = std::chrono::steady_clock::now();
  RoaCertificate r;
  r.ran = true;
  r.c_upper = c_upper;
  double reach = std::numeric_limits<double>::infinity();
  for (const auto& d : domain) reach = std::min({reach, -d.lower(), d.upper()});
  if (!(reach > 0)) {
    r.reason = "the domain box does not contain the origin in its interior";
    r.seconds = Seconds(t0);
    return r;
  }
  if (o.ball_radius > 0) {
    r.ball = ProveBall(g, V, std::min(o.ball_radius, reach));
  } else {
    for (double rad = 0.5 * reach; rad > 1e-9 * reach; rad *= 0.5) {
      r.ball = ProveBall(g, V, rad);
      if (r.ball.proven) break;
    }
  }
  if (!r.ball.proven) {
    r.reason = "the neighbourhood of the origin is not proven: " + r.ball.reason;
    r.seconds = Seconds(t0);
    return r;
  }
  if (!(std::isfinite(c_upper) && c_upper > 0)) {
    r.reason = "no finite optimized level c* to start from";
    r.seconds = Seconds(t0);
    return r;
  }
  double lo = 0, hi = c_upper;
  double c = c_upper * (1 - o.relative_gap);
  int retries = 0;
  for (int k = 0; k < o.max_levels; ++k) {
    LevelAttempt a = CertifyLevel(g, V, c, domain, r.ball.radius, o, progress, join);
    // region: component — after a counterexample with nothing certified yet, the next attempts
    // are just below it, hi (1 - 2^k gap) for k = 0, 1, ... (the level of a counterexample is
    // usually close to the limit), before bisecting from 0.
    const bool retry_below = o.region == "component" && lo == 0 &&
                             a.verdict == CertificateVerdict::kRefuted && !a.counterexample.empty();
    r.boxes += a.boxes;
    r.max_depth = std::max(r.max_depth, a.max_depth);
    if (a.verdict == CertificateVerdict::kCertified) {
      lo = c;
    } else {
      hi = c;
      if (a.verdict == CertificateVerdict::kRefuted && !a.counterexample.empty())
        hi = std::min(hi, V.Value(Point(a.counterexample)).upper());
      if (a.verdict == CertificateVerdict::kRefuted) r.c_refuted = hi;
      if (a.verdict == CertificateVerdict::kInconsistent) r.reason = a.reason;
    }
    const bool inconsistent = a.verdict == CertificateVerdict::kInconsistent;
    if (a.verdict == CertificateVerdict::kCertified) r.component = std::move(a.component.component);
    r.attempts.push_back(std::move(a));
    if (inconsistent) {
      lo = 0;
      r.component.clear();
      break;
    }
    if ((hi - lo) <= o.relative_gap * hi * (1 + 1e-9)) break;
    c = lo > 0 ? 0.5 * (lo + hi) : 0.5 * hi;
    if (retry_below && o.relative_gap * (1 << std::min(retries, 30)) < 0.5)
      c = hi * (1 - o.relative_gap * (1 << retries++));
  }
  r.certified_c = lo;
  r.relative_gap = (c_upper - lo) / c_upper;
  r.seconds = Seconds(t0);
  return r;
}

}  // namespace etsdre
