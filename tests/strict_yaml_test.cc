// StrictYamlMap: every reader's value, default and error message, unknown keys, required vs
// optional; errors read "<file>: key '<dotted.key>': <expectation>".
#include "etsdre/synthesis/scenario/strict_yaml.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "etsdre/synthesis/scenario/scenario.h"

namespace etsdre {
namespace {

StrictYamlMap Map(const std::string& yaml) {
  return StrictYamlMap(YAML::Load(yaml), "sec", "f.yaml");
}

// The message of the ScenarioError `fn` throws ("" when none).
template <class F>
std::string Error(F fn) {
  try {
    fn();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

const auto kPositive = [](double v) { return v > 0; };

TEST(strict_yaml, AbsentOrNullNodeReadsAsEmptyMapping) {
  StrictYamlMap m(YAML::Node(), "sec", "f.yaml");
  EXPECT_FALSE(m.Has("a"));
  EXPECT_EQ(m.Number("a", 2.5, kPositive, "a positive number"), 2.5);
  m.Finish();
  StrictYamlMap n(YAML::Load("~"), "sec", "f.yaml");
  EXPECT_EQ(n.Int("k", 3, 0, 5), 3);
  n.Finish();
}

TEST(strict_yaml, NonMappingIsAnError) {
  EXPECT_EQ(Error([] { Map("[1, 2]"); }), "f.yaml: key 'sec': expected a mapping");
}

TEST(strict_yaml, KeysAreDottedUnderThePath) {
  StrictYamlMap m = Map("{}");
  EXPECT_EQ(m.Key("a"), "sec.a");
  EXPECT_EQ(m.Key(""), "sec");
  StrictYamlMap top(YAML::Load("{}"), "", "f.yaml");
  EXPECT_EQ(top.Key("a"), "a");
  EXPECT_EQ(m.source(), "f.yaml");
}

TEST(strict_yaml, UnknownKeyNamesTheKnownOnes) {
  StrictYamlMap m = Map("{b: 1, a: 2, zz: 3}");
  m.Number("a", 0, kPositive, "x");
  m.Has("b");
  EXPECT_EQ(Error([&] { m.Finish(); }),
            "f.yaml: key 'sec.zz': unknown key (expected one of: a, b)");
}

TEST(strict_yaml, NumberReadsInfinityAndRejectsNaNAndText) {
  StrictYamlMap m = Map("{a: .inf, b: inf, c: Inf, d: .nan, e: abc, f: [1], g: -1, h: 4}");
  EXPECT_TRUE(std::isinf(m.Number("a", 0, kPositive, "p")));
  EXPECT_TRUE(std::isinf(m.Number("b", 0, kPositive, "p")));
  EXPECT_TRUE(std::isinf(m.Number("c", 0, kPositive, "p")));
  EXPECT_EQ(Error([&] { m.Number("d", 0, kPositive, "a positive number"); }),
            "f.yaml: key 'sec.d': expected a positive number, got NaN");
  EXPECT_EQ(Error([&] { m.Number("e", 0, kPositive, "a positive number"); }),
            "f.yaml: key 'sec.e': expected a positive number, got 'abc'");
  EXPECT_EQ(Error([&] { m.Number("f", 0, kPositive, "a positive number"); }),
            "f.yaml: key 'sec.f': expected a positive number");
  EXPECT_EQ(Error([&] { m.Number("g", 0, kPositive, "a positive number"); }),
            "f.yaml: key 'sec.g': expected a positive number, got -1");
  EXPECT_EQ(m.Number("h", 0, kPositive, "p"), 4.0);
  EXPECT_EQ(m.Number("absent", 7, kPositive, "p"), 7.0);
}

TEST(strict_yaml, IntChecksRangeAndIntegrality) {
  StrictYamlMap m = Map("{a: 3, b: 2.5, c: 11}");
  EXPECT_EQ(m.Int("a", 0, 0, 10), 3);
  EXPECT_EQ(m.Int("absent", 4, 0, 10), 4);
  EXPECT_EQ(Error([&] { m.Int("b", 0, 0, 10); }),
            "f.yaml: key 'sec.b': expected an integer in [0, 10], got 2.5");
  EXPECT_EQ(Error([&] { m.Int("c", 0, 0, 10); }),
            "f.yaml: key 'sec.c': expected an integer in [0, 10], got 11");
}

TEST(strict_yaml, Bool) {
  StrictYamlMap m = Map("{a: true, b: no, c: maybe}");
  EXPECT_TRUE(m.Bool("a", false));
  EXPECT_FALSE(m.Bool("b", true));
  EXPECT_TRUE(m.Bool("absent", true));
  EXPECT_EQ(Error([&] { m.Bool("c", false); }), "f.yaml: key 'sec.c': expected true or false");
}

TEST(strict_yaml, StringAndChoice) {
  StrictYamlMap m = Map("{s: hello, l: [1], c: two, d: four, e: {x: 1}}");
  EXPECT_EQ(m.String("s", ""), "hello");
  EXPECT_EQ(m.String("absent", "def"), "def");
  EXPECT_EQ(Error([&] { m.String("l", ""); }), "f.yaml: key 'sec.l': expected a string");
  EXPECT_EQ(m.Choice("c", "one", {"one", "two"}), "two");
  EXPECT_EQ(m.Choice("absent2", "one", {"one", "two"}), "one");
  EXPECT_EQ(Error([&] {
              m.Choice("d", "one", {"one", "two"});
            }),
            "f.yaml: key 'sec.d': expected one of one, two, got 'four'");
  EXPECT_EQ(Error([&] {
              m.Choice("e", "one", {"one", "two"});
            }),
            "f.yaml: key 'sec.e': expected one of one, two");
}

TEST(strict_yaml, VectorRequiredOptionalAndElements) {
  StrictYamlMap m = Map("{v: [1, 2], short: [1], bad: [1, x], inf: [1, .inf]}");
  EXPECT_EQ(m.Vector("v", 2), (std::vector<double>{1, 2}));
  EXPECT_EQ(m.Vector("absent", 2, {5, 6}), (std::vector<double>{5, 6}));
  EXPECT_TRUE(m.Vector("absent", 2).empty());
  EXPECT_EQ(Error([&] { m.Vector("absent", 2, {}, true); }),
            "f.yaml: key 'sec.absent': is required: expected a list of 2 numbers");
  EXPECT_EQ(Error([&] { m.Vector("short", 2); }),
            "f.yaml: key 'sec.short': expected a list of 2 numbers");
  EXPECT_EQ(Error([&] { m.Vector("bad", 2); }),
            "f.yaml: key 'sec.bad[1]': expected a finite number, got 'x'");
  EXPECT_EQ(Error([&] { m.Vector("inf", 2); }),
            "f.yaml: key 'sec.inf[1]': expected a finite number");
}

TEST(strict_yaml, MatrixShapeAndEntries) {
  StrictYamlMap m =
      Map("{M: [[1, 2], [3, 4]], rows: [[1, 2]], cols: [[1], [2]], nan: [[1, x], [3, 4]]}");
  const Eigen::MatrixXd M = m.Matrix("M", 2, 2);
  EXPECT_EQ(M(1, 0), 3.0);
  EXPECT_EQ(m.Matrix("absent", 2, 2).size(), 0);
  EXPECT_EQ(Error([&] { m.Matrix("rows", 2, 2); }),
            "f.yaml: key 'sec.rows': expected a 2x2 matrix (list of rows)");
  EXPECT_EQ(Error([&] { m.Matrix("cols", 2, 2); }),
            "f.yaml: key 'sec.cols': expected a 2x2 matrix (list of rows)");
  EXPECT_EQ(Error([&] { m.Matrix("nan", 2, 2); }),
            "f.yaml: key 'sec.nan': expected a 2x2 matrix (list of rows) of finite numbers, got "
            "'x'");
}

TEST(strict_yaml, HasAndGetRecordTheKeyEvenWhenNull) {
  StrictYamlMap m = Map("{a: ~, b: 1}");
  EXPECT_FALSE(m.Has("a"));
  EXPECT_TRUE(m.Get("b"));
  EXPECT_FALSE(m.Get("c"));
  m.Finish();  // a, b were asked for
}

TEST(strict_yaml, FailAndJoinNames) {
  StrictYamlMap m = Map("{}");
  EXPECT_EQ(Error([&] { m.FailAt("k", "bad"); }), "f.yaml: key 'sec.k': bad");
  EXPECT_EQ(Error([&] { m.Fail("x.y", "bad"); }), "f.yaml: key 'x.y': bad");
  EXPECT_EQ(JoinNames({"a", "b", "c"}), "a, b, c");
  EXPECT_EQ(JoinNames({}), "");
}

// LoadStrictYaml: what YAML::Load accepts silently is refused with the file, key and line.
TEST(strict_yaml, DuplicateKeysAreRefusedAtEveryLevel) {
  // YAML::Load keeps the first of two equal keys; the strict loader names the second.
  EXPECT_EQ(YAML::Load("a: 1\na: 2")["a"].as<int>(), 1);
  EXPECT_EQ(Error([] { LoadStrictYaml("a: 1\na: 2\n", "f.yaml"); }),
            "f.yaml: key 'a': duplicate key (first given at line 1) (line 2)");
  EXPECT_EQ(Error([] { LoadStrictYaml("c:\n  s: 1\n  t: 2\n  s: 3\n", "f.yaml"); }),
            "f.yaml: key 'c.s': duplicate key (first given at line 2) (line 4)");
  EXPECT_EQ(Error([] { LoadStrictYaml("r:\n  - {t: 1, t: 2}\n", "f.yaml"); }),
            "f.yaml: key 'r[0].t': duplicate key (first given at line 2) (line 2)");
  // Equal keys in different mappings, and equal values, are fine.
  const YAML::Node ok = LoadStrictYaml("a: {x: 1}\nb: {x: 1}\nl: [1, 1]\n", "f.yaml");
  EXPECT_EQ(ok["b"]["x"].as<int>(), 1);
  EXPECT_EQ(ok["l"].size(), 2u);
}

TEST(strict_yaml, AliasesAreRefusedSoNoBombExpands) {
  // A billion-laughs document: each level doubles; 30 levels would expand to 2^30 scalars.
  std::string bomb = "a0: &a0 [x, x]\n";
  for (int i = 1; i < 30; ++i)
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [*a" + std::to_string(i - 1) +
            ", *a" + std::to_string(i - 1) + "]\n";
  EXPECT_EQ(Error([&] { LoadStrictYaml(bomb, "f.yaml"); }),
            "f.yaml: key 'a1[0]': aliases (*name) are not accepted: write the value out (line 2)");
  EXPECT_NE(Error([] { LoadStrictYaml("base: &b {x: 1}\nc:\n  <<: *b\n", "f.yaml"); }), "");
  // An anchor alone expands nothing and is accepted.
  EXPECT_EQ(LoadStrictYaml("a: &x 3\n", "f.yaml")["a"].as<int>(), 3);
}

TEST(strict_yaml, ComplexKeysDepthSizeAndDocumentsAreBounded) {
  EXPECT_EQ(Error([] { LoadStrictYaml("? [a, b]\n: 1\n", "f.yaml"); }),
            "f.yaml: expected a scalar key, got a list as a key (line 1)");
  std::string deep;
  for (int i = 0; i <= kMaxYamlDepth; ++i) deep += "[";
  for (int i = 0; i <= kMaxYamlDepth; ++i) deep += "]";
  EXPECT_NE(Error([&] { LoadStrictYaml(deep, "f.yaml"); }).find("nested deeper than 64 levels"),
            std::string::npos);
  std::string shallow = "k: ";
  for (int i = 0; i < kMaxYamlDepth - 1; ++i) shallow += "[";
  for (int i = 0; i < kMaxYamlDepth - 1; ++i) shallow += "]";
  EXPECT_TRUE(LoadStrictYaml(shallow, "f.yaml")["k"].IsSequence());
  EXPECT_EQ(Error([] { LoadStrictYaml(std::string(kMaxYamlBytes + 1, ' '), "f.yaml"); }),
            "f.yaml: 1048577 bytes, more than the limit of 1048576 bytes for a YAML input");
  EXPECT_EQ(Error([] { LoadStrictYaml("a: 1\n---\nb: 2\n", "f.yaml"); }),
            "f.yaml: expected one YAML document, got more");
  EXPECT_NE(Error([] { LoadStrictYaml("a: [1,\n", "f.yaml"); }).find("f.yaml: not valid YAML"),
            std::string::npos);
  EXPECT_TRUE(LoadStrictYaml("", "f.yaml").IsNull());
}

TEST(strict_yaml, ReadTextFileRefusesDirectoriesMissingAndLargeFiles) {
  const std::string dir = ::testing::TempDir();
  EXPECT_EQ(Error([&] { ReadTextFile(dir, 10, "a scenario file"); }),
            dir + ": is a directory, expected a scenario file");
  EXPECT_EQ(Error([&] { ReadTextFile(dir + "/no-such-file.yaml", 10, "a scenario file"); }),
            dir +
                "/no-such-file.yaml: cannot open file (expected a scenario file): No such file "
                "or directory");
  const std::string path = dir + "/strict_yaml_test_big.yaml";
  {
    std::ofstream f(path);
    f << std::string(11, 'x');
  }
  EXPECT_EQ(Error([&] { ReadTextFile(path, 10, "a scenario file"); }),
            path + ": 11 bytes, more than the limit of 10 bytes for a scenario file");
  EXPECT_EQ(ReadTextFile(path, 11, "a scenario file"), std::string(11, 'x'));
  std::remove(path.c_str());
}

}  // namespace
}  // namespace etsdre
