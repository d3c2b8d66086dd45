// etsdre/synthesis/control/reference.h — the reference exosystem of the tracking problem (paper
// (2)).
//
//     zdot_d = F_d z_d,   x_d = H_d z_d,
//
// composed of independent linear components, each driving one tracked plant state:
//   steps         1 state, F_d = 0; piecewise constant, jumps at the step times
//   sine          2 states, F_d = [[0, w], [-w, 0]],   output A sin(w tau + phi)
//   damped_sine   2 states, F_d = [[-a, w], [-w, -a]], output A e^{-a tau} sin(w tau + phi)
// where tau = t - start. A component is zero before its start time, and its state is set
// at the start time (a jump). Jumps are the only discontinuities of z_d; the simulator
// stops its integrator at each jump time and the controller sees the reference as
// right-continuous (the sample at a jump time sees the new value).
//
// Example (the paper's beta(t) = -1.5 - 1(t >= 15) - 1(t >= 30) on the depth state z):
//   ReferenceExosystem r;
//   r.AddSteps(/*state=*/2, /*initial=*/-1.5, {{15, -1}, {30, -1}});
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace etsdre {

/// A step of a `steps` component: at time t the value changes by `delta`.
struct ReferenceStep {
  double t = 0;
  double delta = 0;
};

/// A discontinuity of z_d: at time t, z_d(index) is set to value.
struct ReferenceJump {
  double t = 0;
  int index = 0;
  double value = 0;
};

class ReferenceExosystem {
 public:
  /// Piecewise-constant reference on plant state `state`.
  void AddSteps(int state, double initial, const std::vector<ReferenceStep>& steps);
  /// A sin(w tau + phi) from `start` on (zero before).
  void AddSine(int state, double amplitude, double frequency, double phase, double start);
  /// A e^{-a tau} sin(w tau + phi) from `start` on (zero before).
  void AddDampedSine(int state, double amplitude, double decay, double frequency, double phase,
                     double start);

  /// Number of exosystem states n_d.
  int size() const { return static_cast<int>(z0_.size()); }
  /// F_d (n_d x n_d).
  const Eigen::MatrixXd& Fd() const { return Fd_; }
  /// H_d for a plant (design) state of dimension n: n x n_d.
  Eigen::MatrixXd Hd(int n) const;
  /// Plant state each exosystem state drives.
  const std::vector<int>& output_state() const { return output_state_; }
  /// Indices of the tracked plant states (unique, sorted).
  std::vector<int> TrackedStates() const;
  /// z_d(0) (right limit: jumps at t = 0 applied).
  Eigen::VectorXd InitialState() const;
  /// Jumps with t > 0, sorted by time.
  std::vector<ReferenceJump> Jumps() const;
  /// z_d(t) in closed form (right-continuous) — for tests and plots.
  Eigen::VectorXd StateAt(double t) const;
  /// The reference value x_d(t) for plant state `state`.
  double OutputAt(int state, double t) const;

 private:
  struct Component {
    enum Kind { kSteps, kSine, kDampedSine } kind;
    int state;   // plant state driven
    int offset;  // first exosystem state
    double amplitude = 0, decay = 0, frequency = 0, phase = 0, start = 0;
    double initial = 0;
    std::vector<ReferenceStep> steps = {};
  };
  void Grow(int k);
  std::vector<Component> components_;
  std::vector<double> z0_;
  std::vector<int> output_state_;
  Eigen::MatrixXd Fd_;
};

}  // namespace etsdre
