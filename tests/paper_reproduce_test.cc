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
    o.generator_scenario = Shipped("scenarios/rov-generator.yaml");
    o.packet_scenario = Shipped("scenarios/rov-packet.yaml");
    o.generator_settled_scenario = Shipped("scenarios/rov-generator-settled.yaml");
    o.offset_free_scenario = Shipped("scenarios/rov-offset-free.yaml");
    o.fig7_packet_scenario = Shipped("scenarios/rov-fig7-packet.yaml");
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
  EXPECT_EQ(stages_["Table III, Fig. 7 and beyond the paper"], 1);
  EXPECT_EQ(stages_["gamma finding"], 1);
  EXPECT_EQ(stages_["Fig. 6"], 1);
  EXPECT_GE(stages_["Monte Carlo"], 1);
}

// "Beyond the paper": the generator design meets issue 12's message and cost target against the
// paper-form periodic SDRE, whose cost and messages are Table III's periodic row.
TEST_F(paper_reproduce, BeyondThePaperGeneratorBeatsThePeriodicBaseline) {
  const BeyondThePaper& b = result_->beyond;
  ASSERT_TRUE(b.ran());
  ASSERT_EQ(b.rows.size(), 5u);
  const RunResult& periodic = result_->table3.Periodic().result;
  const BeyondRow& g = b.Row(BeyondThePaper::kGenerator);
  EXPECT_EQ(g.run.folder, "beyond/generator");
  EXPECT_EQ(g.hold, "generator");
  EXPECT_EQ(g.cost_periodic, periodic.cost);
  EXPECT_EQ(g.samples_periodic, 225);
  EXPECT_LE(g.run.result.messages(), 45);
  EXPECT_LE(g.run.result.cost, 1.05 * periodic.cost);
  EXPECT_EQ(g.run.result.payload(), g.run.result.message_log.size());
  EXPECT_NEAR(g.FewerMessagesPercent(), 100.0 * (225 - g.run.result.messages()) / 225, 1e-12);
  // Offset-free: the settled error is far below the paper-form baseline's 6.7 cm offset.
  EXPECT_EQ(g.settled.samples, 75);
  EXPECT_LT(g.settled.mean_abs_error, 0.01);
  EXPECT_GT(b.periodic_settled.mean_abs_error, 0.05);
  EXPECT_EQ(b.periodic_settled.transmitted, 75);
  // Fig. 7 is measured against its own periodic baseline, without settled windows.
  const BeyondRow& f7 = b.Row(BeyondThePaper::kFig7Packet);
  EXPECT_TRUE(b.fig7_periodic.periodic);
  EXPECT_EQ(f7.samples_periodic, b.fig7_periodic.result.samples);
  EXPECT_EQ(f7.settled.samples, 0);
  EXPECT_EQ(b.Row(BeyondThePaper::kZoh).hold, "zoh");
  // The zoh bound at the last set-point: a rate in (0, 1] no higher than all-samples.
  EXPECT_TRUE(b.zoh_bound.ok()) << b.zoh_bound.message;
  EXPECT_DOUBLE_EQ(b.zoh_bound.set_point, -3.5);
  ASSERT_TRUE(b.zoh_bound.frozen.found);
  EXPECT_GT(b.zoh_bound.frozen.best.rate, 0);
  EXPECT_LE(b.zoh_bound.frozen.best.rate, 1);
  EXPECT_THROW(b.Row("no such design"), std::out_of_range);
}

/// A hand-made RunResult: z and ref_z at t = 0, 0.5, ..., 4.5 with z - ref_z = t (so the mean
/// over a window is the mean of its t), and a sample every 0.5 s transmitting at odd indices.
RunResult HandMadeRun() {
  RunResult r;
  r.columns = {"t", "w", "z", "ref_z"};
  for (int i = 0; i < 10; ++i) {
    const double t = 0.5 * i;
    r.rows.push_back({t, 100.0, -2 + t, -2});
    r.sample_time.push_back(t);
    r.transmitted.push_back(i % 2);
  }
  return r;
}

TEST_F(paper_reproduce, SettledMeanErrorAndTransmissionsOverHalfOpenWindows) {
  const RunResult r = HandMadeRun();
  // [1, 2): t = 1, 1.5 (error 1, 1.5; samples 2, 3 -> one transmits); [3, 4): t = 3, 3.5.
  const SettledWindows s = ComputeSettledWindows(r, {{1, 2}, {3, 4}});
  EXPECT_EQ(s.rows, 4);
  EXPECT_DOUBLE_EQ(s.mean_abs_error, (1 + 1.5 + 3 + 3.5) / 4);
  EXPECT_EQ(s.samples, 4);
  EXPECT_EQ(s.transmitted, 2);
  // A window with no row: NaN, not 0.
  const SettledWindows none = ComputeSettledWindows(r, {{10, 11}});
  EXPECT_TRUE(std::isnan(none.mean_abs_error));
  EXPECT_EQ(none.samples, 0);
  // The paper's windows are [10, 15), [25, 30), [40, 45).
  const auto w = PaperSettledWindows();
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[0], std::make_pair(10.0, 15.0));
  EXPECT_EQ(w[2], std::make_pair(40.0, 45.0));
}

TEST_F(paper_reproduce, SettledGridTimeOneRoundingBelowAnEdgeCountsInside) {
  RunResult r = HandMadeRun();
  r.rows[2][0] = std::nextafter(1.0, 0.0);  // 1 - ulp: in [1, 2) as a grid time
  r.sample_time[2] = std::nextafter(1.0, 0.0);
  r.rows[4][0] = std::nextafter(2.0, 0.0);  // 2 - ulp: outside [1, 2)
  r.sample_time[4] = std::nextafter(2.0, 0.0);
  const SettledWindows s = ComputeSettledWindows(r, {{1, 2}});
  EXPECT_EQ(s.rows, 2);
  EXPECT_EQ(s.samples, 2);
}

}  // namespace
}  // namespace etsdre::paper
