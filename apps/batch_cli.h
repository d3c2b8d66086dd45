// etsdre/apps/batch_cli.h — the batch engines on the command line (docs/cluster.md):
//   * `--shard i/N` on montecarlo, tune and roa: the command runs until its shardable batch
//     (montecarlo.runs, tune.explore, the first roa.samples), runs the jobs j with
//     j mod N = i - 1 of it, writes them to OUT/shard.json (which slice, which job indices) and
//     OUT/shard.bin (their slots, exact), and stops;
//   * `etsdre merge DIR... --out D` checks that the slices 1..N are there once each and agree,
//     then runs the command again with the shardable batch read from the slices: the same files
//     as one run;
//   * under mpirun (built with MPI) every batch runs on the MPI engine; rank 0 writes the files.
// A batch whose jobs failed leaves OUT/shard.json and shard.bin holding the jobs that finished
// and naming the failed ones (a partial result: merge names what is missing).
#pragma once

#include <string>
#include <vector>

#include "cli_common.h"

namespace etsdre::cli {

/// Keeps the command line (main.cc), which a shard records for merge.
void RecordCommandLine(int argc, char** argv);

/// Adds --shard to a batch subcommand and returns its action run by the right engine.
Action BatchAction(CLI::App* sub, Action action);

/// False on MPI ranks other than 0: they write no files and print nothing.
bool WritesOutputs();

/// The inputs that decide a sharded batch's jobs (the resolved scenario, the options): slices
/// whose contexts differ do not merge. Called by the command before its batches.
/// @throws InputError in merge when the context differs from the slices'.
void NoteBatchContext(const std::string& text);

/// For a command that will reach no shardable batch with these inputs: under --shard, --indices
/// or --missing-of, @throws InputError "--shard: <why>: nothing to slice" before any work.
void RefuseSlicing(const std::string& why);

/// `etsdre merge DIR... --out OUT [--force]`: checks the slices (each of 1..N once, complete,
/// from one command and context) and runs the command again from the folder it ran in, with
/// the shardable batch read from them. Returns the command's exit status.
/// @throws InputError naming a missing, duplicate, partial or foreign slice.
int MergeSlices(const std::vector<std::string>& dirs, const std::string& out, bool force);

}  // namespace etsdre::cli
