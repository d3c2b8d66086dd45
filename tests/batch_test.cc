// The batch layer (synthesis/common/batch.h): exact byte slots, failure semantics of the local
// engine, and the Monte Carlo run's slot (SaveRun / LoadRun) as the identity.
#include "etsdre/synthesis/common/batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>

#include "etsdre/verify/montecarlo/monte_carlo.h"

namespace etsdre {
namespace {

TEST(batch, BytesRoundTripExactly) {
  ByteWriter w;
  const double tiny = std::nextafter(0.0, 1.0), nan = std::numeric_limits<double>::quiet_NaN();
  w.Put(tiny);
  w.Put(nan);
  w.Put(-0.0);
  w.Put(std::string("a\0b", 3));
  w.Put(std::vector<std::vector<double>>{{1.0 / 3}, {}, {2, 3}});
  ByteReader r(w.bytes());
  EXPECT_EQ(r.Take<double>(), tiny);
  EXPECT_TRUE(std::isnan(r.Take<double>()));
  EXPECT_TRUE(std::signbit(r.Take<double>()));
  EXPECT_EQ(r.Take<std::string>(), std::string("a\0b", 3));
  const auto v = r.Take<std::vector<std::vector<double>>>();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0][0], 1.0 / 3);
  EXPECT_TRUE(v[1].empty());
  EXPECT_TRUE(r.done());
  // A truncated slot is an error, not garbage.
  ByteReader cut(w.bytes().data(), w.bytes().size() - 1);
  for (int k = 0; k < 4; ++k) cut.Take<double>();
  EXPECT_THROW(cut.Take<std::vector<std::vector<double>>>(), std::runtime_error);
}

TEST(batch, FailedJobsAreNamedAndTheOthersKept) {
  std::vector<int> y(20, -1);
  Batch b;
  b.name = "test.square";
  b.size = 20;
  b.threads = 2;
  b.run = [&](int i) {
    if (i == 3 || i == 17) throw std::runtime_error("bad " + std::to_string(i));
    y[i] = i * i;
  };
  std::vector<int> kept;
  SetBatchFailureHook(
      [&](const Batch&, const std::vector<int>& finished, const BatchError&) { kept = finished; });
  try {
    RunBatch(b);
    FAIL() << "expected BatchError";
  } catch (const BatchError& e) {
    ASSERT_EQ(e.failures.size(), 2u);
    EXPECT_EQ(e.failures[0].index, 3);
    EXPECT_EQ(e.failures[1].index, 17);
    EXPECT_NE(std::string(e.what()).find("run 17: bad 17"), std::string::npos);
  }
  SetBatchFailureHook({});
  EXPECT_EQ(kept.size(), 18u);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(y[i], i == 3 || i == 17 ? -1 : i * i) << i;
}

TEST(batch, JobsListRunsOnlyThoseAndTheJournalSeesWhatItKeeps) {
  // Batch::jobs (merge resuming a batch kept in part): only the listed jobs run.
  std::vector<int> ran(6, 0);
  Batch b;
  b.name = "subset";
  b.size = 6;
  b.threads = 2;
  b.run = [&](int i) { ran[i] += 1; };
  b.save = [](int, ByteWriter&) {};
  b.load = [](int, ByteReader&) {};
  b.jobs = {1, 4, 5};
  LocalBatchEngine().Run(b);
  EXPECT_EQ(ran, (std::vector<int>{0, 1, 0, 0, 1, 1}));
  // A journal is asked which batches it keeps, and sees only those.
  struct Recorder final : BatchJournal {
    bool Keeps(const Batch& x) const override { return x.name == "kept"; }
    void Begin(const Batch& x) override { begun.push_back(x.name); }
    void Finished(const Batch&, int i) override { finished.push_back(i); }
    void Assigned(int, int) override {}
    void End(const Batch&, bool keep) override { ended_keep.push_back(keep); }
    std::vector<std::string> begun;
    std::vector<int> finished;
    std::vector<bool> ended_keep;
  } journal;
  SetBatchJournal(&journal);
  Batch skipped = b;
  skipped.name = "skipped";
  skipped.jobs.clear();
  LocalBatchEngine().Run(skipped);
  Batch kept = b;
  kept.name = "kept";
  kept.threads = 1;
  LocalBatchEngine().Run(kept);
  SetBatchJournal(nullptr);
  EXPECT_EQ(journal.begun, (std::vector<std::string>{"kept"}));
  EXPECT_EQ(journal.finished, (std::vector<int>{1, 4, 5}));
  EXPECT_EQ(journal.ended_keep, (std::vector<bool>{false}));
  EXPECT_EQ(ran, (std::vector<int>{1, 3, 1, 1, 3, 3}));
}

TEST(batch, MonteCarloRunSlotIsTheIdentity) {
  MonteCarloRun a;
  a.index = 7;
  a.seed = 0xfedcba9876543210ULL;
  a.parameters.Set("W", 1.0 / 7);
  a.parameters.Set("B0", -2.5e-300);
  a.can_hold = HoldVerdict::kCannotHold;
  a.trim_input = Eigen::Vector2d(0.1, -0.2);
  a.result.status = RunStatus::kDiverged;
  a.result.message = "diverged at t = 3";
  a.result.transmissions = 12;
  a.result.mse = std::sqrt(2.0);
  a.result.infeasible.push_back({1.5, RiccatiStatus::kOk, SampleAction::kHeld, 3.25});
  a.result.tracked_at_end = true;
  a.result.columns = {"t", "z"};
  a.result.rows = {{0, 1.0 / 3}, {0.1, 2.0 / 3}};
  ByteWriter w;
  SaveRun(a, w);
  MonteCarloRun b;
  ByteReader r(w.bytes());
  LoadRun(r, &b);
  EXPECT_TRUE(r.done());
  ByteWriter w2;
  SaveRun(b, w2);
  EXPECT_EQ(w.bytes(), w2.bytes());
  EXPECT_EQ(b.parameters.values(), a.parameters.values());
  EXPECT_EQ(b.result.rows, a.result.rows);
  EXPECT_EQ(b.result.infeasible[0].gamma, 3.25);
  EXPECT_EQ(b.can_hold, HoldVerdict::kCannotHold);
  EXPECT_EQ(b.trim_input, a.trim_input);
}

}  // namespace
}  // namespace etsdre
