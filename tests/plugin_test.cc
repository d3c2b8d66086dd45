// Model plugins: loading errors (always run) and a real user plugin (run by
// tests/scripts/plugin.sh, which builds examples/user_model against an installed etsdre and
// sets ETSDRE_TEST_PLUGIN and ETSDRE_TEST_BAD_ABI_PLUGIN; without them those tests skip, and
// the script fails on a skip).
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include "etsdre/models/registry.h"
#include "model_test_checks.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::InvalidArgumentMessage;

std::string EnvOrEmpty(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

TEST(plugin, MissingFileIsNamedInTheError) {
  const std::string msg =
      InvalidArgumentMessage([] { LoadModelPlugin("/no/such/dir/libnothing.so"); });
  EXPECT_NE(msg.find("/no/such/dir/libnothing.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
}

TEST(plugin, NonLibraryFileIsNamedInTheError) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("etsdre_not_a_library_" + std::to_string(getpid()) + ".so"))
                               .string();
  std::ofstream(path) << "not an ELF file\n";
  const std::string msg = InvalidArgumentMessage([&] { LoadModelPlugin(path); });
  std::filesystem::remove(path);
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot load"), std::string::npos) << msg;
}

TEST(plugin, LibraryWithoutEntrySymbolIsRejected) {
  // libetsdre_models itself is a shared library without the entry point.
  Dl_info info{};
  ASSERT_NE(dladdr(reinterpret_cast<void*>(&BuiltinModelNames), &info), 0);
  const std::string path = info.dli_fname;
  const std::string msg = InvalidArgumentMessage([&] { LoadModelPlugin(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("etsdre_model_plugin_entry"), std::string::npos) << msg;
}

TEST(plugin, WrongAbiVersionIsRejected) {
  const std::string path = EnvOrEmpty("ETSDRE_TEST_BAD_ABI_PLUGIN");
  if (path.empty()) GTEST_SKIP() << "ETSDRE_TEST_BAD_ABI_PLUGIN not set (tests/scripts/plugin.sh)";
  const std::string msg = InvalidArgumentMessage([&] { LoadModelPlugin(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("ABI version mismatch"), std::string::npos) << msg;
}

TEST(plugin, UserModelLoadsAndIsAValidModel) {
  const std::string path = EnvOrEmpty("ETSDRE_TEST_PLUGIN");
  if (path.empty()) GTEST_SKIP() << "ETSDRE_TEST_PLUGIN not set (tests/scripts/plugin.sh)";
  std::unique_ptr<Model> copy;
  {
    const auto model = LoadModelPlugin(path);
    ASSERT_NE(model, nullptr);
    EXPECT_EQ(model->name(), "mass_spring_damper");
    EXPECT_EQ(model->num_states(), 2);
    EXPECT_EQ(model->num_inputs(), 1);
    EXPECT_EQ(model->factorization_names(), (std::vector<std::string>{"stiffness", "generic"}));
    EXPECT_EQ(model->input_bounds()[0].upper, 5.0);
    // The optional units reach the caller through the loaded model.
    EXPECT_EQ(model->state_units(), (std::vector<std::string>{"m", "m/s"}));
    EXPECT_EQ(model->input_units(), (std::vector<std::string>{"N"}));
    // F(x) x = f(x) for both factorizations, and the drift is the cubic spring's.
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> u(-2, 2);
    Eigen::Vector2d f, b1;
    Eigen::Matrix2d J;
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector2d x(u(rng), u(rng));
      for (int k = 0; k < 2; ++k)
        EXPECT_LE(testing::SdcIdentityError(*model, k, x, Eigen::VectorXd::Constant(1, 0.3),
                                            Eigen::VectorXd::Constant(1, -0.1)),
                  1e-12);
      model->Drift(x, f);
      EXPECT_NEAR(f[1], -2.0 * x[0] - 0.5 * std::pow(x[0], 3) - 0.4 * x[1], 1e-13);
      model->DriftJacobian(x, J);
      EXPECT_NEAR(J(1, 0), -2.0 - 1.5 * x[0] * x[0], 1e-13);
    }
    ParameterSet stiffer;
    stiffer.Set("k3", 4.0);
    copy = model->WithParameters(stiffer);
    EXPECT_THROW(model->WithParameters(ParameterSet{{"k4", 1.0}}), std::invalid_argument);
  }
  // The copy outlives the first model: the library must still be loaded.
  Eigen::Vector2d f;
  copy->Drift(Eigen::Vector2d(1.0, 0.0), f);
  EXPECT_NEAR(f[1], -2.0 - 4.0, 1e-14);
  EXPECT_EQ(copy->parameters().Get("k3"), 4.0);
  // Loading twice gives independent models.
  const auto again = LoadModelPlugin(path);
  const ParameterSet heavier{{"m", 2.0}};
  const auto other = LoadModelPlugin(path, &heavier);
  EXPECT_EQ(other->parameters().Get("m"), 2.0);
  EXPECT_EQ(again->parameters().Get("m"), 1.0);
  const std::string msg = InvalidArgumentMessage([&] {
    const ParameterSet bad{{"no_such", 1.0}};
    LoadModelPlugin(path, &bad);
  });
  EXPECT_NE(msg.find("no_such"), std::string::npos) << msg;
}

}  // namespace
}  // namespace etsdre
