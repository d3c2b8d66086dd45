// Creates the ROV through an installed etsdre, optionally with the installed Tables I-II file,
// checks the SDC identity of every factorization and prints one line the script checks.
#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>

#include "etsdre/models/registry.h"
#include "etsdre/version.h"

int main(int argc, char** argv) {
  try {
    etsdre::ParameterSet p;
    if (argc > 1) p = etsdre::ParameterSet::FromYamlFile(argv[1]);
    const auto rov = etsdre::CreateModel("rov", argc > 1 ? &p : nullptr);
    const Eigen::Vector4d x(0.5, -0.1, -1.0, 0.3);
    Eigen::Vector4d f;
    Eigen::Vector2d d1;
    Eigen::Matrix<double, 4, 2> b2;
    Eigen::Matrix4d F;
    rov->Drift(x, f);
    rov->ConstantDisturbance(d1);
    rov->DisturbanceMatrix(x, b2);
    double worst = 0;
    for (int k = 0; k < rov->num_factorizations(); ++k) {
      rov->Sdc(k, x, F);
      worst = std::max(worst, (F * x + b2 * d1 - f).cwiseAbs().maxCoeff());
    }
    std::printf(
        "etsdre %s model=%s states=%d inputs=%d factorizations=%d parameters=%zu "
        "identity_error=%.3g\n",
        ETSDRE_VERSION, rov->name().c_str(), rov->num_states(), rov->num_inputs(),
        rov->num_factorizations(), rov->parameters().size(), worst);
    return worst < 1e-12 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 2;
  }
}
