// etsdre/apps/output_files.h — outputs that never look complete unless they are: every file is
// written to NAME.partial and renamed when complete (WriteFileAtomic in cli_common.h, plots in
// gnuplot.cc); SIGINT and SIGTERM stop the gnuplot child, remove the .partial files being
// written and exit 130 / 143; an --out folder that holds an earlier etsdre run (its marker
// .etsdre-outputs) is reused, its earlier files replaced; a folder that holds other files is
// refused unless --force is given (docs/interfaces.md, "Output folders").
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>

namespace CLI {
class App;
}

namespace etsdre::cli {

/// Installs the SIGINT / SIGTERM handlers (main.cc, once): each kills the running gnuplot child
/// (SIGTERM), unlinks every registered .partial file, prints
/// "etsdre: interrupted by SIGTERM: removed N partial file(s)" and exits 128 + signal.
void InstallInterruptHandlers();

/// They and the crash handlers (SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL: they print
/// "etsdre: [rank R: ]SIGABRT while running job I of BATCH", remove the partial files and end the
/// process by the same signal) call the hook first (async-signal-safe code only), so the batch
/// journal can keep the jobs that finished.
using SignalHook = void (*)(int sig);
void SetSignalHook(SignalHook hook);
/// "rank 1" under MPI: the signal messages start with it.
void SetProcessLabel(const std::string& label);
/// "SIGTERM", "SIGABRT", ... (async-signal-safe).
const char* SignalName(int sig);

/// Text built without allocating, for signal handlers: appended to a fixed buffer and written
/// with write(2). With a file descriptor set (SignalText(fd)) a full buffer is written out, so
/// the text may be of any length.
class SignalText {
 public:
  SignalText() = default;
  explicit SignalText(int fd) : fd_(fd) {}
  SignalText& Add(const char* s);
  SignalText& Add(long v);
  /// Writes what is buffered to `fd` (and keeps writing there).
  void Write(int fd);

 private:
  void Flush();
  int fd_ = -1;
  size_t len_ = 0;
  char buf_[4096];
};

/// Registers `path` (a .partial file) for removal on SIGINT / SIGTERM while in scope.
class PartialFile {
 public:
  explicit PartialFile(const std::filesystem::path& path);
  ~PartialFile();
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;

 private:
  int slot_ = -1;
};

/// The gnuplot child the handlers stop (0: none).
void SetChildProcess(pid_t pid);

/// Adds `--force` to a subcommand: write into an --out folder that already holds files.
void AddForceFlag(CLI::App* sub);
/// True when --force was given.
bool ForceOutput();

/// Records that this run wrote `path` (WriteFileAtomic and the plots call it).
void RecordOutput(const std::filesystem::path& path);
/// With --force into a used folder: removes the files that were there before the run and that
/// this run did not rewrite (main.cc calls it once the subcommand has written everything), so
/// the folder holds this run's files only. Does nothing otherwise.
void FinishOutputs();
/// Remembers the files of a used folder before the run (ResolveOutDir with --force).
void RememberEarlierOutputs(const std::filesystem::path& dir);
/// The marker file an etsdre run leaves in its --out folder: the relative paths it wrote.
inline constexpr char kOutputsMarker[] = ".etsdre-outputs";
/// Remembers the files an earlier etsdre run listed in dir/.etsdre-outputs (a rerun into the
/// same folder, without --force: only those files are replaced or removed).
void RememberListedOutputs(const std::filesystem::path& dir);
/// The run's --out folder, where FinishOutputs writes the marker.
void SetOutputFolder(const std::filesystem::path& dir);

}  // namespace etsdre::cli
