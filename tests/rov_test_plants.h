// Test helpers shared by the estimator and robust-design tests: the ROV plant with the fin rate
// held between samples, and the `--set` lines of draw 179 of the independent Monte Carlo.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "etsdre/models/model.h"
#include "etsdre/synthesis/control/tracking_form.h"
#include "etsdre/synthesis/simulation/integrator.h"

namespace etsdre {

/// The ROV plant [x; u] with the fin rate held over each sample of T and an external constant w.
class HeldPlant {
 public:
  HeldPlant(const Model& plant, Eigen::VectorXd w, const Eigen::VectorXd& y0, double T,
            const DormandPrinceOptions& options = {})
      : plant_(plant), w_(std::move(w)), T_(T), dp_(5, options), y_(y0) {}
  void Step(double rate) {
    dp_.Integrate(
        [&](double, const Eigen::VectorXd& y, Eigen::VectorXd& dy) {
          Eigen::VectorXd f(4);
          Eigen::MatrixXd b1(4, 1), b2(4, 2);
          plant_.Drift(y.head(4), f);
          plant_.InputMatrix(y.head(4), b1);
          plant_.DisturbanceMatrix(y.head(4), b2);
          dy.head(4) = f + b1 * Saturate(y(4), plant_.input_bounds()[0]) + b2 * w_;
          dy(4) = rate;
        },
        0.0, T_, y_);
  }
  Eigen::VectorXd x() const { return y_.head(4); }
  Eigen::VectorXd u() const { return y_.tail(1); }

 private:
  const Model& plant_;
  Eigen::VectorXd w_;
  double T_;
  DormandPrince dp_;
  Eigen::VectorXd y_;
};

/// Draw 179 of `etsdre montecarlo scenarios/rov-robust-packet.yaml --runs 200 --spread 0.5
/// --seed 1` (its runs.csv row): `section`.parameters.NAME=VALUE for every parameter.
inline std::vector<std::string> Draw179(const std::string& section) {
  const std::vector<std::pair<const char*, const char*>> p = {{"M_qdot", "-7.240952259"},
                                                              {"M_wdot", "-1.009529511"},
                                                              {"M_qabsq", "-227.3275607"},
                                                              {"M_wabsw", "3.319745854"},
                                                              {"M_vq", "-2.118446094"},
                                                              {"M_vw", "30.20428871"},
                                                              {"Z_qdot", "-1.289948611"},
                                                              {"Z_wdot", "-37.3114071"},
                                                              {"Z_qabsq", "-0.363425552"},
                                                              {"Z_wabsw", "-104.6348326"},
                                                              {"Z_vq", "-4.585850727"},
                                                              {"Z_vw", "-16.01148491"},
                                                              {"M_vv", "-4.434340375"},
                                                              {"Z_vv", "-4.537858753"},
                                                              {"x_G", "0"},
                                                              {"z_G", "0.0227492065"},
                                                              {"x_B", "0"},
                                                              {"z_B", "0"},
                                                              {"W", "341.1935119"},
                                                              {"B0", "365.2977424"},
                                                              {"m", "44.82399821"},
                                                              {"I_yy", "2.231972039"},
                                                              {"v", "2"}};
  std::vector<std::string> sets;
  for (const auto& [k, v] : p) sets.push_back(section + ".parameters." + k + "=" + v);
  return sets;
}

}  // namespace etsdre
