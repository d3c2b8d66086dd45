#include "etsdre/synthesis/common/batch.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <numeric>
#include <thread>

#include "etsdre/synthesis/common/parallel.h"

namespace etsdre {
namespace {

LocalBatchEngine g_local;
BatchEngine* g_engine = nullptr;
BatchFailureHook g_failure_hook;

std::string FailureText(const std::string& batch, const std::vector<JobFailure>& f) {
  std::string s = batch + ": " + std::to_string(f.size()) + " job(s) failed:";
  for (size_t k = 0; k < f.size() && k < 10; ++k)
    s += (k ? "; " : " ") + std::string("run ") + std::to_string(f[k].index) + ": " + f[k].message;
  if (f.size() > 10) s += "; ...";
  return s;
}

// "BATCH:I" of a test-hook variable matches this job.
bool HookMatches(const char* var, const std::string& batch, int index) {
  const char* v = std::getenv(var);
  if (!v) return false;
  const std::string s = v;
  const size_t colon = s.rfind(':');
  if (colon == std::string::npos) return false;
  return s.substr(0, colon) == batch && s.substr(colon + 1) == std::to_string(index);
}

BatchJournal* g_journal = nullptr;
const Batch* g_journal_batch = nullptr;  // the batch the journal keeps (between Begin and End)
thread_local const char* t_job_batch = nullptr;
thread_local int t_job_index = -1;

}  // namespace

void SetBatchJournal(BatchJournal* journal) { g_journal = journal; }

JournalScope::JournalScope(const Batch& b)
    : b_(b), j_(b.shardable && g_journal && !g_journal_batch ? g_journal : nullptr) {
  if (!j_) return;
  j_->Begin(b);
  g_journal_batch = &b;
}

JournalScope::~JournalScope() {
  if (j_) Complete(true);
}

void JournalScope::Finished(int i) const {
  if (j_) j_->Finished(b_, i);
}

void JournalScope::Assigned(int i, int rank) const {
  if (j_) j_->Assigned(i, rank);
}

void JournalScope::Complete(bool keep) {
  if (!j_) return;
  BatchJournal* j = j_;
  j_ = nullptr;
  g_journal_batch = nullptr;
  j->End(b_, keep);
}

int CurrentJob(const char** batch) {
  if (t_job_index >= 0 && batch) *batch = t_job_batch;
  return t_job_index;
}

CurrentJobScope::CurrentJobScope(const std::string& batch, int i) {
  t_job_batch = batch.c_str();
  t_job_index = i;
}

CurrentJobScope::~CurrentJobScope() { t_job_index = -1; }

BatchError::BatchError(const std::string& b, std::vector<JobFailure> f)
    : std::runtime_error(FailureText(b, f)), batch(b), failures(std::move(f)) {}

void SetBatchEngine(BatchEngine* engine) { g_engine = engine; }

BatchEngine& CurrentBatchEngine() { return g_engine ? *g_engine : g_local; }

void RunBatch(const Batch& b) { CurrentBatchEngine().Run(b); }

void SetBatchFailureHook(BatchFailureHook hook) { g_failure_hook = std::move(hook); }

void ReportBatchFailure(const Batch& b, const std::vector<int>& finished, const BatchError& e) {
  if (g_failure_hook) g_failure_hook(b, finished, e);
}

void TestFaultHook(const std::string& batch, int index) {
  if (HookMatches("ETSDRE_TEST_ABORT_JOB", batch, index)) std::abort();
  if (HookMatches("ETSDRE_TEST_STALL_JOB", batch, index))
    for (;;) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (HookMatches("ETSDRE_TEST_THROW_JOB", batch, index))
    throw std::runtime_error("test hook ETSDRE_TEST_THROW_JOB");
}

std::vector<JobFailure> RunJobs(const Batch& b, const std::vector<int>& indices, int threads,
                                const std::function<void(int, int)>& progress,
                                const JournalScope* journal) {
  std::vector<JobFailure> failures;
  std::mutex m;
  ParallelFor(
      static_cast<int>(indices.size()), threads,
      [&](int k) {
        const int i = indices[k];
        try {
          const CurrentJobScope current(b.name, i);
          TestFaultHook(b.name, i);
          b.run(i);
          if (journal) journal->Finished(i);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(m);
          failures.push_back({i, e.what(), std::current_exception()});
        } catch (...) {
          std::lock_guard<std::mutex> lock(m);
          failures.push_back({i, "unknown exception", std::current_exception()});
        }
      },
      progress);
  std::sort(failures.begin(), failures.end(),
            [](const JobFailure& x, const JobFailure& y) { return x.index < y.index; });
  return failures;
}

void LocalBatchEngine::Run(const Batch& b) {
  if (b.size <= 0) return;
  std::vector<int> all(b.size);
  std::iota(all.begin(), all.end(), 0);
  JournalScope journal(b);
  std::vector<JobFailure> f = RunJobs(b, all, b.threads, b.progress, &journal);
  if (f.empty()) {
    journal.Complete(false);
    return;
  }
  std::vector<int> finished;
  size_t k = 0;
  for (int i = 0; i < b.size; ++i)
    if (k < f.size() && f[k].index == i)
      ++k;
    else
      finished.push_back(i);
  const std::exception_ptr first = f.front().error;
  BatchError e(b.name, std::move(f));
  ReportBatchFailure(b, finished, e);
  // Bad input found by a job (a scenario it built) keeps its type: exit 2, not a verdict.
  try {
    std::rethrow_exception(first);
  } catch (const std::invalid_argument&) {
    throw;
  } catch (...) {
  }
  throw e;
}

}  // namespace etsdre
