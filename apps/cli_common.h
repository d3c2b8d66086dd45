// etsdre/apps/cli_common.h — what every subcommand of the `etsdre` executable shares:
// the exit-status contract (0 ok, 2 bad input, 3 numerical verdict) and output folders.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace etsdre::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitVerdict = 3;

/// Bad input: unreadable file, unknown key, wrong type or dimension, out-of-range value.
/// The message names the file, the key and what was expected. Exit status 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A numerical verdict the user must see (no stabilizing solution, infeasible gamma,
/// optimizer failed). Exit status 3.
struct VerdictError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A subcommand registers its options on `app` and returns the action to run when chosen.
/// The action returns the exit status (or throws one of the errors above).
using Action = std::function<int()>;
using Registrar = Action (*)(CLI::App& app);

/// Subcommands register themselves from their own file, so adding one never touches main.cc:
///   static const SubcommandRegistration kReg{30, &RegisterTune};
/// `order` sorts them in `etsdre --help`.
struct SubcommandRegistration {
  SubcommandRegistration(int order, Registrar r);
};
/// The registered subcommands, sorted by order.
std::vector<Registrar> RegisteredSubcommands();

/// Command-line numbers are range-checked like their YAML twins; a bad value is a CLI11
/// ValidationError "--opt: expected ..., got 'text'" (exit 2).
inline constexpr long long kMaxThreads = 1024;
/// Monte Carlo runs per command (each run keeps its samples and trajectory rows in memory; the
/// memory estimate is checked as well, see RequireMemory).
inline constexpr long long kMaxRuns = 1000000;
/// An integer in [lo, hi] written in decimal (no sign for lo >= 0, no exponent, no wrap-around).
CLI::Validator IntegerIn(long long lo, long long hi);
/// An unsigned 64-bit integer in [0, 2^64 - 1] in decimal (a seed).
CLI::Validator Uint64();
/// A finite number in [lo, hi] (NaN and infinities refused).
CLI::Validator FiniteIn(double lo, double hi);

/// The memory a command may plan to hold (bytes): 4 GB, below the 7 GB of a 2-core CI host.
inline constexpr double kMaxMemoryBytes = 4e9;
/// "1.2 GB", "340 kB".
std::string FormatBytes(double bytes);
/// Throws InputError "<what>: needs about <bytes> (<estimate>), more than the limit of 4 GB"
/// when bytes > kMaxMemoryBytes, before anything is allocated.
void RequireMemory(const std::string& what, double bytes, const std::string& estimate);

/// `--out DIR`, or ./etsdre-out/<sub>-<timestamp>/ when empty. Creates the folder. Checked once
/// per process: a later call with the same `out` (or none) returns the first call's folder.
std::filesystem::path ResolveOutDir(const std::string& out, const std::string& sub);

/// Writes `text` to `path` atomically (temporary file + rename), so that no partial file is
/// ever left looking complete.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& text);

}  // namespace etsdre::cli

namespace etsdre::cli {

/// Finds a shipped data file (e.g. "scenarios/rov-paper.yaml", "plots/fig3_depth.gp",
/// "benchmarks/paper/paper_values.yaml"): $ETSDRE_DATA_DIR, then the install tree
/// (<prefix>/share/etsdre), then the source tree the binary was built from (and its apps/,
/// which holds plots/).
std::filesystem::path FindDataFile(const std::string& relative);

/// Progress of a long command on stderr: "<label>: <phase> <done>/<total>[, <best>][, ETA <t>]".
/// On a terminal one line rewritten in place (always, as without --progress); with --progress
/// (`requested`) and stderr a pipe or a file, one plain line per update at most once a second,
/// plus the last update of each phase, no carriage returns; otherwise silent. Thread-safe. The
/// ETA extrapolates the phase's elapsed time linearly in done / total.
class ProgressReporter {
 public:
  ProgressReporter(std::string label, bool requested);
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;
  /// Whether anything is printed at all.
  bool enabled() const { return mode_ != Mode::kOff; }
  /// total <= 0: unknown (no count, no ETA). `best`: the best value so far ("" for none).
  void Update(const std::string& phase, long done, long total, const std::string& best = "");
  /// A line printed at once (when enabled), e.g. "c* = 7.11 (level set)".
  void Note(const std::string& text);
  /// Ends a rewritten line (and prints a pending plain line).
  void Finish();

 private:
  enum class Mode { kOff, kTerminal, kPlain };
  struct State;
  Mode mode_;
  std::string label_;
  std::unique_ptr<State> state_;
};

/// `--progress` on a subcommand (`flag` is set when given).
void AddProgressFlag(CLI::App* sub, bool* flag);

/// (done, total) callback of a ProgressReporter for `phase`; empty when nothing is printed. The
/// reporter must outlive the callback.
std::function<void(int, int)> CountProgress(ProgressReporter* reporter, const std::string& phase);

}  // namespace etsdre::cli
