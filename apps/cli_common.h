// etsdre/apps/cli_common.h — what every subcommand of the `etsdre` executable shares:
// the exit-status contract (0 ok, 2 bad input, 3 numerical verdict) and output folders.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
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

/// `--out DIR`, or ./etsdre-out/<sub>-<timestamp>/ when empty. Creates the folder.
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

/// A progress reporter for long batches: rewrites one line on a terminal (stderr), prints
/// nothing when stderr is not a terminal.
std::function<void(int, int)> TerminalProgress(const std::string& label);

}  // namespace etsdre::cli
