// The paper pipeline (benchmarks/paper/reproduce.h) with few Monte Carlo runs: typed results,
// Table III rows by name, and the paper's numbers as read from the shipped data file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include "etsdre/benchmarks/paper/reproduce.h"
#include "etsdre/version.h"

namespace etsdre::paper {
namespace {

std::filesystem::path Shipped(const std::string& relative) {
  return std::filesystem::path(ETSDRE_SOURCE_DIR) / relative;
}

/// Runs the pipeline once for the suite (2 Monte Carlo runs).
class paper_reproduce : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ReproduceOptions o;
    o.paper_scenario = Shipped("scenarios/rov-paper.yaml");
    o.fig7_scenario = Shipped("scenarios/rov-fig7.yaml");
    o.paper_values = Shipped("benchmarks/paper/paper_values.yaml");
    o.runs = 2;
    o.seed = 7;
    result_ = new PaperReproduction(ReproducePaper(o, [](const ReproduceProgress& p) {
      ++stages_[p.stage];
      EXPECT_LE(p.done, p.total);
    }));
  }
  static void TearDownTestSuite() {
    delete result_;
    result_ = nullptr;
  }
  static PaperReproduction* result_;
  static std::map<std::string, int> stages_;
};
PaperReproduction* paper_reproduce::result_ = nullptr;
std::map<std::string, int> paper_reproduce::stages_;

TEST_F(paper_reproduce, PaperValuesFileHoldsThePrintedNumbers) {
  const PaperValues v = LoadPaperValues(Shipped("benchmarks/paper/paper_values.yaml"));
  EXPECT_EQ(v.gamma, 1.0);
  const double sigma[] = {1, 0.9, 0.5, 0.35};
  const double reduction[] = {0, 70, 74.4, 76};
  const double cost[] = {32.16, 35.49, 37.16, 38.54};
  ASSERT_EQ(v.table3.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const PaperTable3Row* row = v.Table3Row(sigma[i]);
    ASSERT_NE(row, nullptr) << "sigma = " << sigma[i];
    EXPECT_EQ(row->reduction_percent, reduction[i]) << "sigma = " << sigma[i];
    EXPECT_EQ(row->cost, cost[i]) << "sigma = " << sigma[i];
  }
  EXPECT_EQ(v.Table3Row(0.7), nullptr);
  EXPECT_EQ(v.fig6_mean_mse, 0.0094);
  EXPECT_EQ(v.fig6_nominal_mse, 0.0091);
  EXPECT_EQ(v.fig7_reduction_percent, 67.86);
}

TEST_F(paper_reproduce, MissingKeyIsNamed) {
  const auto file = std::filesystem::temp_directory_path() / "etsdre_paper_values_bad.yaml";
  {
    std::ofstream f(file);
    f << "gamma: 1\ntable3: []\nfig6: {mean_mse: 0.0094}\n";
  }
  try {
    LoadPaperValues(file);
    FAIL() << "no error";
  } catch (const PaperValuesError& e) {
    EXPECT_NE(std::string(e.what()).find("nominal_mse"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
}

TEST_F(paper_reproduce, Table3RowsByNameWithTheirReduction) {
  const Table3& t = result_->table3;
  ASSERT_EQ(t.rows.size(), 5u);
  for (const char* name :
       {"sigma = 1", "sigma = 0.9", "sigma = 0.5", "sigma = 0.35", "periodic SDRE"}) {
    const DesignRun& d = t.Row(name);
    EXPECT_EQ(d.name, name);
    const RunResult& r = d.result;
    EXPECT_EQ(r.status, RunStatus::kOk) << name;
    ASSERT_GT(r.samples, 0) << name;
    EXPECT_NEAR(r.reduction_percent, 100.0 * (1.0 - double(r.transmissions) / r.samples), 1e-9)
        << name;
  }
  EXPECT_THROW(t.Row("sigma = 0.7"), std::out_of_range);
  EXPECT_EQ(&t.Base(), &t.Row("sigma = 0.35"));
  EXPECT_EQ(t.Row("sigma = 0.9").sigma, 0.9);
  EXPECT_EQ(t.Row("sigma = 0.5").folder, "table3/sigma_0.5");
}

TEST_F(paper_reproduce, PeriodicRowTransmitsEverySample) {
  const DesignRun& p = result_->table3.Periodic();
  EXPECT_TRUE(p.periodic);
  EXPECT_EQ(p.result.transmissions, p.result.samples);
  EXPECT_EQ(p.result.reduction_percent, 0.0);
  EXPECT_EQ(result_->paper.Table3Row(p.sigma), nullptr);
}

TEST_F(paper_reproduce, GammaFindingStartsAtThePrintedGamma) {
  const GammaFinding& g = result_->gamma;
  ASSERT_FALSE(g.paper_coordinates.empty());
  EXPECT_EQ(g.paper_coordinates.front().gamma, result_->paper.gamma);
  EXPECT_NE(g.paper_coordinates.front().summary.status, RiccatiStatus::kOk);
  EXPECT_TRUE(std::isfinite(g.gamma_star_initial));
  EXPECT_NEAR(g.gamma_used, (1 + g.gamma_margin) * g.gamma_star_initial, 1e-9 * g.gamma_used);
  EXPECT_EQ(g.paper_coordinates.back().gamma, g.gamma_used);
  EXPECT_EQ(g.sweep.size(), 9u);
  EXPECT_EQ(g.sweep.back().gamma, "inf");
}

TEST_F(paper_reproduce, MonteCarloAndFig7) {
  EXPECT_EQ(result_->fig6.summary.runs, 2);
  EXPECT_EQ(result_->fig6.runs.size(), 2u);
  EXPECT_EQ(result_->fig6_coupled.summary.runs, 2);
  EXPECT_TRUE(result_->fig6.options.common_factor_groups.empty());
  ASSERT_EQ(result_->fig6_coupled.options.common_factor_groups.size(), 1u);
  EXPECT_EQ(result_->fig7.folder, "fig7");
  EXPECT_GT(result_->fig7.result.samples, 0);
  EXPECT_GT(result_->steady.samples, 0);
  EXPECT_LE(result_->steady.transmitted, result_->steady.samples);
  EXPECT_EQ(stages_["Table III and Fig. 7"], 1);
  EXPECT_EQ(stages_["gamma finding"], 1);
  EXPECT_EQ(stages_["Fig. 6"], 1);
  EXPECT_GE(stages_["Monte Carlo"], 1);
}

}  // namespace
}  // namespace etsdre::paper
