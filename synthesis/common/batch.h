// etsdre/synthesis/common/batch.h — the batch layer: independent jobs run by an engine that may
// be this process's threads, MPI ranks x threads, or a slice written for a later merge.
//
// A batch is n independent jobs (Monte Carlo runs, tuning designs and subproblems, ROA samples),
// job i seeded by its index. The caller gives three functions: run(i) computes slot i of its own
// result array, save(i, w) writes slot i to bytes and load(i, r) reads it back, exactly (doubles
// as their bits). An engine decides where each job runs and moves the bytes, so the caller's
// reductions, which read the slots in index order after the batch, give the same bytes at any
// scale.
//
//   std::vector<double> y(n);
//   Batch b{"example", n, threads, [&](int i) { y[i] = F(i); },
//           [&](int i, ByteWriter& w) { w.Put(y[i]); }, [&](int i, ByteReader& r) { r.Get(y[i]);
//           }};
//   RunBatch(b);  // the process's engine (SetBatchEngine); by default ParallelFor
//
// Engines: LocalBatchEngine (ParallelFor, the default), the MPI engine (mpi_engine.h, when built
// with ETSDRE_MPI), and the shard / merge engines of the command line (apps/batch_cli.h).
// Faults: every job runs even when others throw; after the batch the engine throws BatchError
// naming the failed job indices (the slots of the others are filled), after calling the failure
// hook (SetBatchFailureHook) with the finished jobs, so they can be kept. While a shardable batch
// runs, the process that writes the outputs hands each finished job to the journal
// (SetBatchJournal), so a process that is killed part-way leaves them too.
#pragma once

#include <cstdint>
#include <cstring>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace etsdre {

/// Appends values to a byte string: arithmetic values as their bytes (doubles exactly),
/// strings and vectors with a 64-bit length.
class ByteWriter {
 public:
  template <typename T>
  std::enable_if_t<std::is_arithmetic_v<T> || std::is_enum_v<T>> Put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    bytes_.append(p, sizeof(T));
  }
  void Put(const std::string& s) {
    Put(static_cast<std::uint64_t>(s.size()));
    bytes_.append(s);
  }
  template <typename T>
  void Put(const std::vector<T>& v) {
    Put(static_cast<std::uint64_t>(v.size()));
    for (const T& x : v) Put(x);
  }
  template <typename A, typename B>
  void Put(const std::pair<A, B>& p) {
    Put(p.first);
    Put(p.second);
  }
  const std::string& bytes() const { return bytes_; }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

/// Reads what ByteWriter wrote. @throws std::runtime_error when the bytes run out (a truncated or
/// foreign file), naming `what`.
class ByteReader {
 public:
  ByteReader(const char* data, size_t size, std::string what = "batch data")
      : p_(data), end_(data + size), what_(std::move(what)) {}
  explicit ByteReader(const std::string& s, std::string what = "batch data")
      : ByteReader(s.data(), s.size(), std::move(what)) {}
  template <typename T>
  std::enable_if_t<std::is_arithmetic_v<T> || std::is_enum_v<T>> Get(T& v) {
    Need(sizeof(T));
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
  }
  void Get(std::string& s) {
    const std::uint64_t n = Size();
    Need(n);
    s.assign(p_, n);
    p_ += n;
  }
  template <typename T>
  void Get(std::vector<T>& v) {
    v.resize(Size());
    for (T& x : v) Get(x);
  }
  void Get(std::vector<bool>& v) = delete;
  template <typename A, typename B>
  void Get(std::pair<A, B>& p) {
    Get(p.first);
    Get(p.second);
  }
  template <typename T>
  T Take() {
    T v{};
    Get(v);
    return v;
  }
  bool done() const { return p_ == end_; }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }

 private:
  std::uint64_t Size() {
    std::uint64_t n = 0;
    Get(n);
    if (n > remaining()) Fail();
    return n;
  }
  void Need(size_t n) {
    if (n > remaining()) Fail();
  }
  [[noreturn]] void Fail() const {
    throw std::runtime_error(what_ + ": truncated or not written by this etsdre");
  }
  const char* p_;
  const char* end_;
  std::string what_;
};

/// n independent jobs; see the top of the file.
struct Batch {
  std::string name;  ///< "montecarlo.runs", "tune.explore", ... (messages, shard files)
  int size = 0;
  int threads = 0;  ///< worker threads per process (0: all cores)
  std::function<void(int)> run;
  std::function<void(int, ByteWriter&)> save;
  std::function<void(int, ByteReader&)> load;
  /// The batch a `--shard i/N` job slices (one per command; the batches before it run whole in
  /// every shard, the ones after it run in `etsdre merge`).
  bool shardable = false;
  /// Whether every process needs every slot after the batch (the next phase reads them); false
  /// only for a command's last batch, whose slots only the writing process reads.
  bool results_everywhere = true;
  std::function<void(int, int)> progress;
};

/// A job that threw: its index and what().
struct JobFailure {
  int index = 0;
  std::string message;
  std::exception_ptr error;  ///< the exception, when thrown in this process
};

/// Thrown after a batch in which jobs failed; the other slots are filled.
struct BatchError : std::runtime_error {
  BatchError(const std::string& batch, std::vector<JobFailure> f);
  std::string batch;
  std::vector<JobFailure> failures;
};

class BatchEngine {
 public:
  virtual ~BatchEngine() = default;
  /// Runs every job of `b` (or, for a shard, the engine's slice) and fills the slots.
  virtual void Run(const Batch& b) = 0;
  /// Whether this process writes the outputs (MPI: rank 0 only).
  virtual bool writes_outputs() const { return true; }
  /// "threads", "mpi 3 ranks x 2 threads", ...
  virtual std::string description() const = 0;
};

/// ParallelFor on this process's threads.
class LocalBatchEngine final : public BatchEngine {
 public:
  void Run(const Batch& b) override;
  std::string description() const override { return "threads"; }
};

/// The engine RunBatch uses (not owned; nullptr restores the local one). Set it before any batch
/// starts, from one thread.
void SetBatchEngine(BatchEngine* engine);
BatchEngine& CurrentBatchEngine();
/// CurrentBatchEngine().Run(b).
void RunBatch(const Batch& b);

/// Called with a batch whose jobs failed (before BatchError is thrown) and the indices that
/// finished, so that a command can keep them (apps: a partial result merge can read).
using BatchFailureHook =
    std::function<void(const Batch&, const std::vector<int>& finished, const BatchError&)>;
void SetBatchFailureHook(BatchFailureHook hook);
void ReportBatchFailure(const Batch& b, const std::vector<int>& finished, const BatchError& e);

/// Keeps the finished jobs of a shardable batch while it runs, on the process that writes the
/// outputs (apps: OUT/shard.json and shard.bin, batch_cli.h), so that a process or rank killed
/// part-way leaves them usable. The engines call it; Finished may come from any thread.
class BatchJournal {
 public:
  virtual ~BatchJournal() = default;
  virtual void Begin(const Batch& b) = 0;
  /// Slot i is filled on this process.
  virtual void Finished(const Batch& b, int i) = 0;
  /// Job i was handed to MPI rank `rank` (the MPI engine's rank 0).
  virtual void Assigned(int i, int rank) = 0;
  /// The batch ended; `keep`: its jobs did not all finish (the failure hook wrote the partial
  /// result) or a slice follows, so the journal's files stay; otherwise they are removed.
  virtual void End(const Batch& b, bool keep) = 0;
};
/// The journal (not owned; nullptr: none). Set it before any batch starts, from one thread.
void SetBatchJournal(BatchJournal* journal);

/// The engines' side of the journal: Begin on construction when `b` is shardable and a journal
/// is set, End(keep = true) on destruction unless Complete() ended it first.
class JournalScope {
 public:
  explicit JournalScope(const Batch& b);
  ~JournalScope();
  JournalScope(const JournalScope&) = delete;
  JournalScope& operator=(const JournalScope&) = delete;
  void Finished(int i) const;
  void Assigned(int i, int rank) const;
  /// End(keep).
  void Complete(bool keep);

 private:
  const Batch& b_;
  BatchJournal* j_;
};

/// The batch and job index the calling thread is running (RunJobs and the engines set it), for
/// a crash handler: async-signal-safe. Returns -1 (and leaves *batch) when it runs none.
int CurrentJob(const char** batch);
/// Marks the calling thread as running job i of `batch` while in scope.
class CurrentJobScope {
 public:
  CurrentJobScope(const std::string& batch, int i);
  ~CurrentJobScope();
  CurrentJobScope(const CurrentJobScope&) = delete;
  CurrentJobScope& operator=(const CurrentJobScope&) = delete;
};

/// Runs jobs `indices` of `b` on `threads` workers, each job's exception caught: returns the
/// failures in index order; each finished job is reported to `journal` when given. The building
/// block of every engine.
std::vector<JobFailure> RunJobs(const Batch& b, const std::vector<int>& indices, int threads,
                                const std::function<void(int, int)>& progress = {},
                                const JournalScope* journal = nullptr);

/// Test hook (docs/interfaces.md): ETSDRE_TEST_THROW_JOB="BATCH:I" makes job I of batch BATCH
/// throw, ETSDRE_TEST_ABORT_JOB="BATCH:I" makes the process running it abort (a killed rank),
/// ETSDRE_TEST_STALL_JOB="BATCH:I" makes it never end (a job still running when the process is
/// stopped, e.g. by a scheduler's time limit).
/// Called by RunJobs before each job.
void TestFaultHook(const std::string& batch, int index);

}  // namespace etsdre
