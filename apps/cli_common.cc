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

std::function<void(int, int)> TerminalProgress(const std::string& label) {
  if (!isatty(fileno(stderr))) return {};
  return [label](int done, int total) {
    std::fprintf(stderr, "\r%s: %d/%d", label.c_str(), done, total);
    if (done >= total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
}

}  // namespace etsdre::cli
