// The model registry: built-in names, overrides, errors, and models from scenario YAML nodes.

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <functional>

#include "etsdre/models/registry.h"
#include "test_utilities.h"

namespace etsdre {
namespace {

using etsdre::testing::InvalidArgumentMessage;

TEST(model_registry, BuiltinsAreCreatedByName) {
  const std::vector<std::string> expected = {
      "rov",      "pendulum",          "vanderpol", "vanderpol_reversed",
      "cubic_1d", "power_two_machine", "parrilo",   "hachicho3"};
  EXPECT_EQ(BuiltinModelNames(), expected);
  for (const auto& name : expected) {
    const auto m = CreateModel(name);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->name(), name);
  }
}

TEST(model_registry, UnknownNameListsTheKnownOnes) {
  const std::string msg = InvalidArgumentMessage([] { CreateModel("submarine"); });
  EXPECT_NE(msg.find("submarine"), std::string::npos) << msg;
  for (const auto& name : BuiltinModelNames()) EXPECT_NE(msg.find(name), std::string::npos) << msg;
}

TEST(model_registry, OverridesAreAppliedAndUnknownParametersRejected) {
  ParameterSet p;
  p.Set("mu", 2.5);
  EXPECT_EQ(CreateModel("vanderpol", &p)->parameters().Get("mu"), 2.5);
  p.Set("nu", 1.0);
  const std::string msg = InvalidArgumentMessage([&] { CreateModel("vanderpol", &p); });
  EXPECT_NE(msg.find("'nu'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("mu"), std::string::npos) << "lists the known parameters: " << msg;
}

TEST(model_registry, ModelsFromScenarioYaml) {
  EXPECT_EQ(CreateModelFromYaml(YAML::Load("rov"), "model")->name(), "rov");
  const auto m =
      CreateModelFromYaml(YAML::Load("{name: rov, parameters: {m: 31.0, v: 2.0}}"), "model");
  EXPECT_EQ(m->parameters().Get("m"), 31.0);
  const auto from_file = CreateModelFromYaml(
      YAML::Load("{name: rov, parameters_file: rov.yaml, parameters: {W: 300}}"), "model",
      testing::SourcePath("models/data"));
  EXPECT_EQ(from_file->parameters().Get("W"), 300.0);
  EXPECT_EQ(from_file->parameters().Get("B0"), 306.0);

  std::string msg = InvalidArgumentMessage([] {
    CreateModelFromYaml(YAML::Load("{name: rov, parameters: {mass: 31.0}}"), "scenario.model");
  });
  EXPECT_NE(msg.find("scenario.model"), std::string::npos) << msg;
  EXPECT_NE(msg.find("mass"), std::string::npos) << msg;
  msg = InvalidArgumentMessage(
      [] { CreateModelFromYaml(YAML::Load("{name: rov, plugin: x.so}"), "model"); });
  EXPECT_NE(msg.find("exactly one"), std::string::npos) << msg;
  msg = InvalidArgumentMessage([] { CreateModelFromYaml(YAML::Load("{nmae: rov}"), "model"); });
  EXPECT_NE(msg.find("nmae"), std::string::npos) << msg;
  msg = InvalidArgumentMessage(
      [] { CreateModelFromYaml(YAML::Load("{plugin: /no/such/libx.so}"), "model"); });
  EXPECT_NE(msg.find("/no/such/libx.so"), std::string::npos) << msg;
}

}  // namespace
}  // namespace etsdre
