#include "etsdre/synthesis/control/reference.h"

#include <algorithm>
#include <cmath>

namespace etsdre {

void ReferenceExosystem::Grow(int k) {
  const int n = size();
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(n + k, n + k);
  F.topLeftCorner(n, n) = Fd_;
  Fd_ = F;
  z0_.resize(n + k, 0.0);
}

void ReferenceExosystem::AddSteps(int state, double initial,
                                  const std::vector<ReferenceStep>& steps) {
  Component c{.kind = Component::kSteps, .state = state, .offset = size()};
  c.initial = initial;
  c.steps = steps;
  std::sort(c.steps.begin(), c.steps.end(),
            [](const ReferenceStep& a, const ReferenceStep& b) { return a.t < b.t; });
  Grow(1);
  output_state_.push_back(state);
  components_.push_back(c);
}

void ReferenceExosystem::AddSine(int state, double amplitude, double frequency, double phase,
                                 double start) {
  AddDampedSine(state, amplitude, 0.0, frequency, phase, start);
  components_.back().kind = Component::kSine;
}

void ReferenceExosystem::AddDampedSine(int state, double amplitude, double decay, double frequency,
                                       double phase, double start) {
  Component c{.kind = Component::kDampedSine, .state = state, .offset = size()};
  c.amplitude = amplitude;
  c.decay = decay;
  c.frequency = frequency;
  c.phase = phase;
  c.start = start;
  Grow(2);
  const int o = c.offset;
  Fd_(o, o) = -decay;
  Fd_(o, o + 1) = frequency;
  Fd_(o + 1, o) = -frequency;
  Fd_(o + 1, o + 1) = -decay;
  output_state_.push_back(state);
  output_state_.push_back(-1);  // the cosine state drives nothing
  components_.push_back(c);
}

Eigen::MatrixXd ReferenceExosystem::Hd(int n) const {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, size());
  for (int j = 0; j < size(); ++j)
    if (output_state_[j] >= 0 && output_state_[j] < n) H(output_state_[j], j) = 1.0;
  return H;
}

std::vector<int> ReferenceExosystem::TrackedStates() const {
  std::vector<int> s;
  for (int o : output_state_)
    if (o >= 0 && std::find(s.begin(), s.end(), o) == s.end()) s.push_back(o);
  std::sort(s.begin(), s.end());
  return s;
}

Eigen::VectorXd ReferenceExosystem::StateAt(double t) const {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(size());
  for (const Component& c : components_) {
    if (c.kind == Component::kSteps) {
      double v = c.initial;
      for (const ReferenceStep& s : c.steps)
        if (t >= s.t) v += s.delta;
      z(c.offset) = v;
    } else if (t >= c.start) {
      const double tau = t - c.start;
      const double e = c.amplitude * std::exp(-c.decay * tau);
      z(c.offset) = e * std::sin(c.frequency * tau + c.phase);
      z(c.offset + 1) = e * std::cos(c.frequency * tau + c.phase);
    }
  }
  return z;
}

Eigen::VectorXd ReferenceExosystem::InitialState() const { return StateAt(0.0); }

double ReferenceExosystem::OutputAt(int state, double t) const {
  const Eigen::VectorXd z = StateAt(t);
  double v = 0;
  for (int j = 0; j < size(); ++j)
    if (output_state_[j] == state) v += z(j);
  return v;
}

std::vector<ReferenceJump> ReferenceExosystem::Jumps() const {
  std::vector<ReferenceJump> jumps;
  for (const Component& c : components_) {
    if (c.kind == Component::kSteps) {
      double v = c.initial;
      for (const ReferenceStep& s : c.steps) {
        v += s.delta;
        if (s.t > 0) jumps.push_back({s.t, c.offset, v});
      }
    } else if (c.start > 0) {
      jumps.push_back({c.start, c.offset, c.amplitude * std::sin(c.phase)});
      jumps.push_back({c.start, c.offset + 1, c.amplitude * std::cos(c.phase)});
    }
  }
  std::stable_sort(jumps.begin(), jumps.end(),
                   [](const ReferenceJump& a, const ReferenceJump& b) { return a.t < b.t; });
  return jumps;
}

}  // namespace etsdre
