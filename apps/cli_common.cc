#include "cli_common.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "batch_cli.h"
#include "output_files.h"

namespace etsdre::cli {
namespace {
std::vector<std::pair<int, Registrar>>& Registry() {
  static std::vector<std::pair<int, Registrar>> r;
  return r;
}
}  // namespace

SubcommandRegistration::SubcommandRegistration(int order, Registrar r) {
  Registry().emplace_back(order, r);
}

std::vector<Registrar> RegisteredSubcommands() {
  auto r = Registry();
  std::stable_sort(r.begin(), r.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Registrar> out;
  for (const auto& [o, f] : r) out.push_back(f);
  return out;
}

namespace {
std::string Range(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}
}  // namespace

CLI::Validator IntegerIn(long long lo, long long hi) {
  const std::string what = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, what](std::string& text) -> std::string {
        long long v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        if (text.empty() || ec != std::errc() || ptr != end || v < lo || v > hi)
          return "expected " + what + ", got '" + text + "'";
        return "";
      },
      what);
}

CLI::Validator Uint64() {
  const std::string what = "an integer in [0, 18446744073709551615]";
  return CLI::Validator(
      [what](std::string& text) -> std::string {
        unsigned long long v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        if (text.empty() || ec != std::errc() || ptr != end)
          return "expected " + what + ", got '" + text + "'";
        return "";
      },
      what);
}

CLI::Validator FiniteIn(double lo, double hi) {
  const std::string what = "a finite number in " + Range(lo, hi);
  return CLI::Validator(
      [lo, hi, what](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = text.empty() ? NAN : std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < lo ||
            v > hi)
          return "expected " + what + ", got '" + text + "'";
        return "";
      },
      what);
}

std::string FormatBytes(double bytes) {
  static const char* const units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (bytes >= 1000 && u < 6) {
    bytes /= 1000;
    ++u;
  }
  std::ostringstream s;
  s << std::setprecision(3) << bytes << " " << units[u];
  return s.str();
}

void RequireMemory(const std::string& what, double bytes, const std::string& estimate) {
  if (bytes <= kMaxMemoryBytes) return;
  throw InputError(what + ": needs about " + FormatBytes(bytes) + " of memory (" + estimate +
                   "), more than the limit of " + FormatBytes(kMaxMemoryBytes));
}

std::filesystem::path ResolveOutDir(const std::string& out, const std::string& sub) {
  // The folder is checked once per process: a second call (the batch journal resolves it before
  // the command writes its files) returns the first one's folder.
  static std::filesystem::path resolved;
  if (!resolved.empty() &&
      (out.empty() || std::filesystem::absolute(out).lexically_normal() ==
                          std::filesystem::absolute(resolved).lexically_normal()))
    return resolved;
  std::filesystem::path dir;
  if (!out.empty()) {
    dir = out;
  } else {
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    dir = std::filesystem::path("etsdre-out") / (sub + "-" + stamp);
  }
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InputError("--out '" + dir.string() + "': exists and is not a directory");
  if (std::filesystem::is_directory(dir, ec) && !std::filesystem::is_empty(dir, ec)) {
    if (ForceOutput())
      RememberEarlierOutputs(dir);
    else if (std::filesystem::is_regular_file(dir / kOutputsMarker, ec))
      RememberListedOutputs(dir);  // an earlier etsdre run: its files are replaced
    else
      throw InputError("--out '" + dir.string() +
                       "': the folder holds files that no etsdre run wrote (no " + kOutputsMarker +
                       "): give a new or empty folder, or --force to replace its contents");
  }
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw InputError("--out: cannot create directory '" + dir.string() + "': " + ec.message());
  SetOutputFolder(dir);
  resolved = dir;
  return dir;
}

void WriteFileAtomic(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".partial";
  {
    const PartialFile guard(tmp);
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw InputError("cannot write '" + tmp.string() + "': " + std::strerror(errno));
    const size_t n = std::fwrite(text.data(), 1, text.size(), f);
    const int write_errno = n == text.size() ? 0 : errno;
    const bool closed = std::fclose(f) == 0;
    if (n != text.size() || !closed) {
      const int e = write_errno ? write_errno : errno;
      std::remove(tmp.c_str());
      throw InputError("error while writing '" + tmp.string() + "': " + std::strerror(e));
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
      std::remove(tmp.c_str());
      throw InputError("cannot rename '" + tmp.string() + "' to '" + path.string() +
                       "': " + ec.message());
    }
  }
  RecordOutput(path);
}

}  // namespace etsdre::cli

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "etsdre/version.h"

namespace etsdre::cli {

std::filesystem::path FindDataFile(const std::string& relative) {
  std::vector<std::filesystem::path> roots;
  if (const char* env = std::getenv("ETSDRE_DATA_DIR")) roots.emplace_back(env);
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) roots.push_back(exe.parent_path().parent_path() / "share" / "etsdre");
  roots.emplace_back(ETSDRE_SOURCE_DIR);
  // The command line's own data (plots/) sits under apps/ in the source tree.
  roots.push_back(std::filesystem::path(ETSDRE_SOURCE_DIR) / "apps");
  for (const auto& r : roots)
    if (std::filesystem::exists(r / relative)) return r / relative;
  throw InputError("cannot find the shipped file '" + relative +
                   "' (set ETSDRE_DATA_DIR to the folder holding scenarios/)");
}

struct ProgressReporter::State {
  std::mutex mutex;
  std::chrono::steady_clock::time_point phase_start = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_print{};
  std::string phase, pending;  // pending: a plain line held back by the rate limit
  long last_done = 0;          // a count that restarts begins a new batch of the phase
  bool printed_any = false, line_open = false;
};

ProgressReporter::ProgressReporter(std::string label, bool requested)
    // MPI ranks other than 0 print nothing (batch_cli.h).
    : mode_(!WritesOutputs()         ? Mode::kOff
            : isatty(fileno(stderr)) ? Mode::kTerminal
            : requested              ? Mode::kPlain
                                     : Mode::kOff),
      label_(std::move(label)),
      state_(std::make_unique<State>()) {}

ProgressReporter::~ProgressReporter() { Finish(); }

namespace {
std::string Duration(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%d min %02d s", int(s / 60), int(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%d h %02d min", int(s / 3600), int(s / 60) % 60);
  return buf;
}
}  // namespace

void ProgressReporter::Update(const std::string& phase, long done, long total,
                              const std::string& best) {
  if (mode_ == Mode::kOff) return;
  const std::lock_guard<std::mutex> lock(state_->mutex);
  State& st = *state_;
  const auto now = std::chrono::steady_clock::now();
  const bool new_phase = phase != st.phase || done < st.last_done;
  st.last_done = done;
  if (new_phase) {
    if (mode_ == Mode::kPlain && !st.pending.empty())
      std::fprintf(stderr, "%s\n", st.pending.c_str());
    if (mode_ == Mode::kTerminal && st.line_open) std::fprintf(stderr, "\n");
    st.pending.clear();
    st.line_open = false;
    st.phase = phase;
    st.phase_start = now;
  }
  std::string line = label_ + ": " + phase;
  if (total > 0) line += " " + std::to_string(done) + "/" + std::to_string(total);
  if (!best.empty()) line += ", " + best;
  const double elapsed = std::chrono::duration<double>(now - st.phase_start).count();
  if (total > 0 && done > 0 && done < total)
    line += ", ETA " + Duration(elapsed * double(total - done) / double(done));
  const bool last = total > 0 && done >= total;
  if (mode_ == Mode::kTerminal) {
    std::fprintf(stderr, "\r%s\033[K", line.c_str());
    st.line_open = true;
    if (last) {
      std::fprintf(stderr, "\n");
      st.line_open = false;
    }
  } else if (last || !st.printed_any ||
             std::chrono::duration<double>(now - st.last_print).count() >= 1.0) {
    std::fprintf(stderr, "%s\n", line.c_str());
    st.pending.clear();
    st.last_print = now;
    st.printed_any = true;
  } else {
    st.pending = line;
  }
  std::fflush(stderr);
}

void ProgressReporter::Note(const std::string& text) {
  if (mode_ == Mode::kOff) return;
  const std::lock_guard<std::mutex> lock(state_->mutex);
  if (state_->line_open) std::fprintf(stderr, "\n");
  state_->line_open = false;
  std::fprintf(stderr, "%s: %s\n", label_.c_str(), text.c_str());
  std::fflush(stderr);
}

void ProgressReporter::Finish() {
  if (mode_ == Mode::kOff) return;
  const std::lock_guard<std::mutex> lock(state_->mutex);
  if (!state_->pending.empty()) std::fprintf(stderr, "%s\n", state_->pending.c_str());
  if (state_->line_open) std::fprintf(stderr, "\n");
  state_->pending.clear();
  state_->line_open = false;
  std::fflush(stderr);
}

void AddProgressFlag(CLI::App* sub, bool* flag) {
  sub->add_flag("--progress", *flag,
                "Report progress on stderr (phase, done/total, best so far, ETA) also when "
                "stderr is a pipe or a file: one line per update, at most one a second plus the "
                "last (on a terminal a rewritten line is the default)");
}

std::function<void(int, int)> CountProgress(ProgressReporter* reporter, const std::string& phase) {
  if (!reporter->enabled()) return {};
  return [reporter, phase](int done, int total) { reporter->Update(phase, done, total); };
}

}  // namespace etsdre::cli
