#include "etsdre/synthesis/common/mpi_engine.h"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#ifdef ETSDRE_HAVE_MPI
// The C interface only (the deprecated C++ bindings would need libmpi_cxx).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
// Every call goes to the profiling names (PMPI_*), which only the MPI library defines. Debian's
// sequential MUMPS (under IPOPT) exports dummy MPI_Init, MPI_Comm_rank and MPI_Finalize, and the
// dynamic loader binds a plain MPI_* call to whichever library it meets first: in a build whose
// libraries list MUMPS before libmpi (clang, which links without --as-needed) every rank read
// rank 0 of an n-rank world, ran every job and waited for workers that never reported.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <mutex>
#include <thread>
#include <vector>

#include "etsdre/synthesis/common/parallel.h"
#endif

namespace etsdre {

bool LaunchedByMpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

#ifndef ETSDRE_HAVE_MPI

bool MpiBuilt() { return false; }
MpiBatchEngine::MpiBatchEngine() {
  throw std::runtime_error(
      "this etsdre was built without MPI (CMake did not find MPI, or -DETSDRE_MPI=OFF)");
}
MpiBatchEngine::~MpiBatchEngine() = default;
void MpiBatchEngine::Run(const Batch& b) { LocalBatchEngine().Run(b); }
std::string MpiBatchEngine::description() const { return "threads"; }
void MpiBatchEngine::Abort(int code) { std::exit(code); }
void MpiBatchEngine::Broadcast(int*) {}

#else

namespace {

constexpr int kTagResult = 11;  // worker -> rank 0: the slots of its last chunk, and a request
constexpr int kTagChunk = 12;   // rank 0 -> worker: {begin, end} of the next chunk, {-1, -1}: done
constexpr auto kPoll = std::chrono::microseconds(200);

// Waits for a request by polling, so that the waiting thread sleeps instead of spinning.
void Wait(MPI_Request* r) {
  for (int flag = 0;;) {
    PMPI_Test(r, &flag, MPI_STATUS_IGNORE);
    if (flag) return;
    std::this_thread::sleep_for(kPoll);
  }
}

// Broadcasts `bytes` from rank 0 (its size first, then pieces below INT_MAX).
void BroadcastBytes(std::string& bytes) {
  unsigned long long n = bytes.size();
  MPI_Request r;
  PMPI_Ibcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD, &r);
  Wait(&r);
  bytes.resize(n);
  constexpr unsigned long long kPiece = 1ULL << 30;
  for (unsigned long long at = 0; at < n; at += kPiece) {
    const int len = static_cast<int>(std::min(kPiece, n - at));
    PMPI_Ibcast(bytes.data() + at, len, MPI_BYTE, 0, MPI_COMM_WORLD, &r);
    Wait(&r);
  }
}

void PutSlot(const Batch& b, int i, ByteWriter& w) {
  ByteWriter slot;
  b.save(i, slot);
  w.Put(slot.bytes());
}

}  // namespace

bool MpiBuilt() { return true; }

MpiBatchEngine::MpiBatchEngine() {
  int initialized = 0;
  PMPI_Initialized(&initialized);
  if (!initialized) {
    int provided = 0;
    PMPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  }
  PMPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  PMPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiBatchEngine::~MpiBatchEngine() {
  if (rank_ == 0 && std::getenv("ETSDRE_MPI_STATS"))
    std::fprintf(stderr,
                 "etsdre: mpi: %d ranks, %ld batches, %ld chunks, %ld messages, %ld bytes "
                 "received, %ld bytes broadcast\n",
                 size_, batches_, chunks_, messages_, bytes_received_, bytes_broadcast_);
  int finalized = 0;
  PMPI_Finalized(&finalized);
  if (!finalized) PMPI_Finalize();
}

std::string MpiBatchEngine::description() const {
  return "mpi " + std::to_string(size_) + " ranks";
}

void MpiBatchEngine::Abort(int code) {
  PMPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

void MpiBatchEngine::Broadcast(int* v) {
  MPI_Request r;
  PMPI_Ibcast(v, 1, MPI_INT, 0, MPI_COMM_WORLD, &r);
  Wait(&r);
}

void MpiBatchEngine::Run(const Batch& b) {
  if (b.size <= 0) return;
  if (size_ == 1) {
    LocalBatchEngine().Run(b);
    return;
  }
  if (rank_ == 0)
    RunRoot(b);
  else
    RunWorker(b);
}

void MpiBatchEngine::RunRoot(const Batch& b) {
  // Positions 0..n-1 of the jobs to run (b.jobs, or all).
  const int n = b.jobs.empty() ? b.size : static_cast<int>(b.jobs.size());
  const auto job = [&b](int p) { return b.jobs.empty() ? p : b.jobs[p]; };
  const int threads = b.threads > 0 ? b.threads : DefaultThreadCount();
  std::atomic<int> next{0}, finished{0};
  std::vector<char> done(b.size, 0);
  JournalScope journal(b);
  std::vector<JobFailure> failures;
  std::mutex failure_mutex;
  auto fail = [&](int i, const std::string& m) {
    std::lock_guard<std::mutex> lock(failure_mutex);
    failures.push_back({i, m, nullptr});
  };
  // This rank's own workers take single jobs from the counter the chunks come from.
  std::vector<std::thread> pool;
  std::atomic<int> running{threads};
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&] {
      for (int p; (p = next.fetch_add(1)) < n;) {
        const int i = job(p);
        try {
          const CurrentJobScope current(b.name, i);
          TestFaultHook(b.name, i);
          b.run(i);
          done[i] = 1;
          journal.Finished(i);
        } catch (const std::exception& e) {
          fail(i, e.what());
        } catch (...) {
          fail(i, "unknown exception");
        }
        finished.fetch_add(1);
      }
      running.fetch_sub(1);
    });
  auto last_report = std::chrono::steady_clock::now();
  auto report = [&] {
    if (!b.progress) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_report < std::chrono::milliseconds(100)) return;
    last_report = now;
    b.progress(finished.load(), n);
  };
  for (int active = size_ - 1; active > 0;) {
    int flag = 0;
    MPI_Status st;
    PMPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &st);
    if (!flag) {
      report();
      std::this_thread::sleep_for(kPoll);
      continue;
    }
    int count = 0;
    PMPI_Get_count(&st, MPI_BYTE, &count);
    std::string buf(count, '\0');
    PMPI_Recv(buf.data(), count, MPI_BYTE, st.MPI_SOURCE, kTagResult, MPI_COMM_WORLD,
              MPI_STATUS_IGNORE);
    ++messages_;
    bytes_received_ += count;
    ByteReader r(buf, b.name + ": message from rank " + std::to_string(st.MPI_SOURCE));
    const int requester_threads = std::max(1, r.Take<int>());
    while (!r.done()) {
      const int i = r.Take<int>();
      const char failed = r.Take<char>();
      const std::string payload = r.Take<std::string>();
      if (failed) {
        fail(i, payload + " (on rank " + std::to_string(st.MPI_SOURCE) + ")");
      } else {
        ByteReader slot(payload, b.name + ": job " + std::to_string(i));
        b.load(i, slot);
        done[i] = 1;
        journal.Finished(i);
      }
      finished.fetch_add(1);
    }
    // Guided self-scheduling: large chunks first, down to one job per requester thread.
    const int remaining = std::max(0, n - next.load());
    const int chunk = std::max(requester_threads, remaining / (4 * size_));
    int reply[2] = {-1, -1};
    const int begin = remaining > 0 ? next.fetch_add(chunk) : n;
    if (begin < n) {
      reply[0] = begin;
      reply[1] = std::min(n, begin + chunk);
      for (int p = reply[0]; p < reply[1]; ++p) journal.Assigned(job(p), st.MPI_SOURCE);
      ++chunks_;
    } else {
      --active;
    }
    PMPI_Send(reply, 2, MPI_INT, st.MPI_SOURCE, kTagChunk, MPI_COMM_WORLD);
    ++messages_;
  }
  while (running.load() > 0) {
    report();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  for (auto& t : pool) t.join();
  if (b.progress) b.progress(finished.load(), n);
  std::sort(failures.begin(), failures.end(),
            [](const JobFailure& x, const JobFailure& y) { return x.index < y.index; });
  Finish(b, std::move(failures), done);
  journal.Complete(false);
}

void MpiBatchEngine::RunWorker(const Batch& b) {
  const int threads = b.threads > 0 ? b.threads : DefaultThreadCount();
  ByteWriter w;
  w.Put(threads);
  for (;;) {
    MPI_Request req;
    PMPI_Isend(w.bytes().data(), static_cast<int>(w.bytes().size()), MPI_BYTE, 0, kTagResult,
               MPI_COMM_WORLD, &req);
    Wait(&req);
    int reply[2];
    PMPI_Irecv(reply, 2, MPI_INT, 0, kTagChunk, MPI_COMM_WORLD, &req);
    Wait(&req);
    messages_ += 2;
    if (reply[0] < 0) break;
    std::vector<int> indices;
    for (int p = reply[0]; p < reply[1]; ++p) indices.push_back(b.jobs.empty() ? p : b.jobs[p]);
    const std::vector<JobFailure> f = RunJobs(b, indices, threads);
    w = ByteWriter();
    w.Put(threads);
    size_t k = 0;
    for (int i : indices) {
      w.Put(i);
      if (k < f.size() && f[k].index == i) {
        w.Put(char{1});
        w.Put(f[k++].message);
      } else {
        w.Put(char{0});
        PutSlot(b, i, w);
      }
    }
    if (w.bytes().size() > static_cast<size_t>(INT_MAX))
      throw std::runtime_error(b.name + ": the results of one chunk exceed 2 GB");
  }
  Finish(b, {}, {});
}

void MpiBatchEngine::Finish(const Batch& b, std::vector<JobFailure> failures,
                            const std::vector<char>& done) {
  // The failed jobs, then (when the next phase needs them) every slot, from rank 0 to all.
  ByteWriter fw;
  if (rank_ == 0) {
    fw.Put(static_cast<int>(failures.size()));
    for (const JobFailure& f : failures) {
      fw.Put(f.index);
      fw.Put(f.message);
    }
  }
  BroadcastBytes(fw.bytes());
  ++batches_;
  bytes_broadcast_ += static_cast<long>(fw.bytes().size());
  if (rank_ != 0) {
    ByteReader r(fw.bytes(), b.name + ": failures");
    failures.resize(r.Take<int>());
    for (JobFailure& f : failures) {
      r.Get(f.index);
      r.Get(f.message);
    }
  }
  if (b.results_everywhere) {
    ByteWriter all;
    if (rank_ == 0)
      for (int i = 0; i < b.size; ++i)
        if (done[i]) {
          all.Put(i);
          PutSlot(b, i, all);
        }
    BroadcastBytes(all.bytes());
    bytes_broadcast_ += static_cast<long>(all.bytes().size());
    if (rank_ != 0) {
      ByteReader r(all.bytes(), b.name + ": broadcast");
      while (!r.done()) {
        const int i = r.Take<int>();
        const std::string payload = r.Take<std::string>();
        ByteReader slot(payload, b.name + ": job " + std::to_string(i));
        b.load(i, slot);
      }
    }
  }
  if (failures.empty()) return;
  BatchError e(b.name, std::move(failures));
  if (rank_ == 0) {
    std::vector<int> finished;
    for (int i = 0; i < b.size; ++i)
      if (done[i]) finished.push_back(i);
    ReportBatchFailure(b, finished, e);
  }
  throw e;
}

#endif

}  // namespace etsdre
