// etsdre/synthesis/common/mpi_engine.h — the batch layer on MPI ranks x threads (optional: the
// build has it when CMake found MPI and ETSDRE_MPI is on; MpiBuilt() tells).
//
// Every rank runs the same program in lockstep, so every rank reaches the same batches in the
// same order. For each batch, rank 0 hands out chunks of job indices on request (guided
// self-scheduling: a chunk is max(T, remaining / (4 K)) jobs for K ranks and a requester with T
// threads, so jobs that cost 100x more than others do not leave ranks idle at the end), runs jobs
// itself on its own threads from the same counter, and receives each chunk's slots as bytes
// (Batch::save / load). After the batch rank 0 broadcasts every slot (Batch::results_everywhere)
// and the failed job indices, so all ranks continue with identical data; reductions read the
// slots in index order, so the outputs are byte-identical to one process. Only rank 0 writes
// outputs (writes_outputs()). Only the main thread of a rank calls MPI (MPI_THREAD_FUNNELED);
// waits poll with a 0.2 ms sleep, so a waiting rank does not take a core from its workers.
//
// Messages per batch: one request and one reply per chunk and worker rank, plus the closing
// reply and two broadcasts (docs/cluster.md models the cost).
#pragma once

#include <memory>
#include <string>

#include "etsdre/synthesis/common/batch.h"

namespace etsdre {

/// Whether this build has the MPI engine.
bool MpiBuilt();
/// Whether the process was started by an MPI launcher (mpirun / mpiexec / srun with PMI):
/// OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK is set.
bool LaunchedByMpi();

class MpiBatchEngine final : public BatchEngine {
 public:
  /// MPI_Init_thread (FUNNELED). @throws std::runtime_error without MPI in the build.
  MpiBatchEngine();
  /// MPI_Finalize.
  ~MpiBatchEngine() override;
  MpiBatchEngine(const MpiBatchEngine&) = delete;
  MpiBatchEngine& operator=(const MpiBatchEngine&) = delete;
  void Run(const Batch& b) override;
  bool writes_outputs() const override { return rank_ == 0; }
  std::string description() const override;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Chunks handed out and messages exchanged by this rank so far (for benchmarks; with
  /// ETSDRE_MPI_STATS set, rank 0 prints these, the batches and the bytes moved at the end).
  long chunks() const { return chunks_; }
  long messages() const { return messages_; }
  /// Broadcasts *v from rank 0 (a collective: every rank calls it at the same point).
  void Broadcast(int* v);
  /// MPI_Abort on MPI_COMM_WORLD (ends every rank with `code`).
  [[noreturn]] void Abort(int code);

 private:
  void RunRoot(const Batch& b);
  void RunWorker(const Batch& b);
  void Finish(const Batch& b, std::vector<JobFailure> failures, const std::vector<char>& done);
  int rank_ = 0, size_ = 1;
  long chunks_ = 0, messages_ = 0, batches_ = 0, bytes_received_ = 0, bytes_broadcast_ = 0;
};

}  // namespace etsdre
