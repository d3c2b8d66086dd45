#include "cli_common.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>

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
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw InputError("--out: cannot create directory '" + dir.string() + "': " + ec.message());
  return dir;
}

void WriteFileAtomic(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".partial";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw InputError("cannot write '" + tmp.string() + "'");
    f << text;
    f.flush();
    if (!f) throw InputError("error while writing '" + tmp.string() + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw InputError("cannot rename '" + tmp.string() + "' to '" + path.string() + "'");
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
