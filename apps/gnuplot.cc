#include "gnuplot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#include "cli_common.h"
#include "output_files.h"

extern char** environ;

namespace etsdre::cli {

std::string GnuplotQuote(std::string_view text) {
  std::string q;
  q.reserve(text.size() + 2);
  q += '\'';
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\'') {
      q += "''";
    } else if (u < 0x20 || u == 0x7f) {
      q += ' ';
    } else {
      q += c;
    }
  }
  q += '\'';
  return q;
}

std::string GnuplotTerminal(int width, int height) {
  return "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
         " noenhanced font 'Sans,10'\n";
}

PlotUnit DisplayUnit(const std::string& unit, bool degrees) {
  if (degrees && unit == "rad") return {"deg", 180.0 / M_PI};
  if (degrees && unit == "rad/s") return {"deg/s", 180.0 / M_PI};
  return {unit, 1.0};
}

std::string WithUnit(const std::string& name, const std::string& unit) {
  return unit.empty() ? name : name + " [" + unit + "]";
}

RobustRange RobustYRange(const std::vector<double>& values, const std::vector<double>& include) {
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  RobustRange r;
  if (v.empty()) return r;
  std::sort(v.begin(), v.end());
  r.min = v.front();
  r.max = v.back();
  const auto quantile = [&](double q) {
    return v[static_cast<size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
  };
  double lo = quantile(0.02), hi = quantile(0.98);
  for (double x : include)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  double spread = hi - lo;
  if (!(spread > 0)) spread = std::max(std::abs(hi), 1.0);
  r.lo = std::max(r.min, lo - 0.5 * spread);
  r.hi = std::min(r.max, hi + 0.5 * spread);
  for (double x : include)
    if (std::isfinite(x)) r.lo = std::min(r.lo, x), r.hi = std::max(r.hi, x);
  for (double x : v) {
    r.above += x > r.hi;
    r.below += x < r.lo;
  }
  return r;
}

namespace {

/// posix_spawn file actions that release themselves.
struct FileActions {
  posix_spawn_file_actions_t fa;
  FileActions() { posix_spawn_file_actions_init(&fa); }
  ~FileActions() { posix_spawn_file_actions_destroy(&fa); }
  FileActions(const FileActions&) = delete;
  FileActions& operator=(const FileActions&) = delete;
};

/// Runs gnuplot with `args` (after argv[0]) in dir; stderr to dir/<log_name>, removed on
/// success. `what` names the script in the failure message.
bool SpawnGnuplot(const std::filesystem::path& dir, const std::vector<std::string>& args,
                  const std::string& log_name, const std::string& what, std::string* error) {
  FileActions actions;
  const std::string dir_text = dir.string();
  int rc = posix_spawn_file_actions_addchdir_np(&actions.fa, dir_text.c_str());
  if (rc == 0) rc = posix_spawn_file_actions_addopen(&actions.fa, 0, "/dev/null", O_RDONLY, 0);
  if (rc == 0) rc = posix_spawn_file_actions_addopen(&actions.fa, 1, "/dev/null", O_WRONLY, 0);
  // Opened after the chdir above, so relative to dir.
  if (rc == 0)
    rc = posix_spawn_file_actions_addopen(&actions.fa, 2, log_name.c_str(),
                                          O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (rc != 0) {
    if (error) *error = std::string("cannot prepare gnuplot: ") + std::strerror(rc);
    return false;
  }
  std::vector<char*> argv = {const_cast<char*>("gnuplot")};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  rc = posix_spawnp(&pid, "gnuplot", &actions.fa, nullptr, argv.data(), environ);
  if (rc != 0) {
    if (error) *error = std::string("cannot run gnuplot: ") + std::strerror(rc);
    return false;
  }
  SetChildProcess(pid);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      SetChildProcess(0);
      if (error) *error = std::string("waiting for gnuplot: ") + std::strerror(errno);
      return false;
    }
  }
  SetChildProcess(0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    if (error) {
      *error = "gnuplot failed on " + what +
               (WIFSIGNALED(status) ? " (killed by signal " + std::to_string(WTERMSIG(status)) + ")"
                                    : " (see " + log_name + ")");
    }
    return false;
  }
  std::error_code ec;
  std::filesystem::remove(dir / log_name, ec);
  return true;
}

/// Runs gnuplot writing the plot to dir/<output>.partial (registered for removal on SIGINT /
/// SIGTERM), then renames it to dir/<output>; on any failure the .partial file is removed.
bool SpawnPlot(const std::filesystem::path& dir, const std::vector<std::string>& args,
               const std::string& output, const std::string& log_name, const std::string& what,
               std::string* error) {
  const std::filesystem::path final_path = dir / output;
  const std::filesystem::path partial = dir / (output + ".partial");
  const PartialFile guard(partial);
  bool ok = SpawnGnuplot(dir, args, log_name, what, error);
  std::error_code ec;
  if (ok && !std::filesystem::exists(partial, ec)) {
    ok = false;
    if (error) *error = "gnuplot wrote no " + output + " (" + what + ")";
  }
  if (ok) {
    std::filesystem::rename(partial, final_path, ec);
    if (ec) {
      ok = false;
      if (error) *error = "cannot rename '" + partial.string() + "': " + ec.message();
    }
  }
  if (!ok) {
    std::filesystem::remove(partial, ec);
    return false;
  }
  RecordOutput(final_path);
  return true;
}

}  // namespace

bool RunGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script, std::string* error) {
  const std::string gp_name = name + ".gp", png = name + ".png";
  const std::filesystem::path gp = dir / gp_name;
  // Run by hand, the saved script writes <name>.png; run here, <name>.png.partial.
  WriteFileAtomic(gp, "if (!exists('outfile')) outfile = " + GnuplotQuote(png) + "\n" + script);
  return SpawnPlot(dir, {"-e", "outfile = " + GnuplotQuote(png + ".partial"), gp_name}, png,
                   name + ".gnuplot.log", gp.string(), error);
}

bool RunGnuplotScript(const std::filesystem::path& dir, const std::filesystem::path& script,
                      const std::vector<std::string>& args, std::string* error) {
  // The script's absolute path: gnuplot runs in dir.
  const std::string path = std::filesystem::absolute(script).string();
  std::vector<std::string> argv = {"-c", path};
  argv.insert(argv.end(), args.begin(), args.end());
  if (args.empty()) {
    if (error) *error = "RunGnuplotScript: no output file (ARG1) for " + path;
    return false;
  }
  argv[2] = args[0] + ".partial";
  return SpawnPlot(dir, argv, args[0], script.stem().string() + ".gnuplot.log", path, error);
}

}  // namespace etsdre::cli
