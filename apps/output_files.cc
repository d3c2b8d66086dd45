#include "output_files.h"

#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>

#include "etsdre/synthesis/common/batch.h"

namespace etsdre::cli {
namespace {

// The registry the signal handler reads: fixed storage, so the handler neither allocates nor
// locks (unlink, kill, write and _exit are async-signal-safe).
constexpr int kSlots = 64;
constexpr int kPathBytes = 4096;
char g_paths[kSlots][kPathBytes];
std::atomic<bool> g_used[kSlots];
std::atomic<pid_t> g_child{0};
std::mutex g_slot_mutex;  // registration only (never taken by the handler)

std::atomic<SignalHook> g_signal_hook{nullptr};
char g_label[64] = "";  // "rank 1: " under MPI

// Stops the gnuplot child and removes the registered .partial files; returns how many.
int RemovePartials() {
  const pid_t child = g_child.load();
  if (child > 0) ::kill(child, SIGTERM);
  int removed = 0;
  for (int i = 0; i < kSlots; ++i)
    if (g_used[i].load() && ::unlink(g_paths[i]) == 0) ++removed;
  return removed;
}

extern "C" void OnInterrupt(int sig) {
  if (const SignalHook hook = g_signal_hook.load()) hook(sig);
  SignalText msg;
  msg.Add("etsdre: ").Add(g_label).Add("interrupted by ").Add(SignalName(sig)).Add(": removed ");
  msg.Add(static_cast<long>(RemovePartials())).Add(" partial file(s)\n");
  msg.Write(2);
  ::_exit(128 + sig);
}

// A crash (an abort, a bad access): names the job the thread was running, lets the hook keep
// what finished, removes the partial files, then ends the process by the same signal.
extern "C" void OnCrash(int sig) {
  SignalText msg;
  msg.Add("etsdre: ").Add(g_label).Add(SignalName(sig));
  const char* batch = "";
  const int job = CurrentJob(&batch);
  if (job >= 0) msg.Add(" while running job ").Add(static_cast<long>(job)).Add(" of ").Add(batch);
  msg.Add(": the process ends\n");
  msg.Write(2);
  if (const SignalHook hook = g_signal_hook.exchange(nullptr)) hook(sig);
  RemovePartials();
  struct sigaction sa {};
  sa.sa_handler = SIG_DFL;
  sigemptyset(&sa.sa_mask);
  sigaction(sig, &sa, nullptr);
  ::raise(sig);
}

bool g_force = false;
std::mutex g_outputs_mutex;
std::set<std::filesystem::path> g_written, g_earlier;
std::filesystem::path g_earlier_dir;
std::filesystem::path g_out_dir;  // the run's --out folder (ResolveOutDir), for the marker

}  // namespace

void InstallInterruptHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaddset(&sa.sa_mask, SIGINT);
  sigaddset(&sa.sa_mask, SIGTERM);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // Installed before MPI_Init, so OpenMPI keeps them (it replaces no handler already there).
  struct sigaction crash {};
  crash.sa_handler = OnCrash;
  sigemptyset(&crash.sa_mask);
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) sigaction(sig, &crash, nullptr);
}

void SetSignalHook(SignalHook hook) { g_signal_hook.store(hook); }

void SetProcessLabel(const std::string& label) {
  std::snprintf(g_label, sizeof g_label, "%s: ", label.c_str());
}

const char* SignalName(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGABRT:
      return "SIGABRT";
    case SIGSEGV:
      return "SIGSEGV";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    default:
      return "a signal";
  }
}

SignalText& SignalText::Add(const char* s) {
  for (; *s; ++s) {
    if (len_ == sizeof buf_) {
      if (fd_ < 0) break;
      Flush();
    }
    buf_[len_++] = *s;
  }
  return *this;
}

SignalText& SignalText::Add(long v) {
  char digits[24];
  int k = 0;
  const bool negative = v < 0;
  unsigned long u = negative ? 0UL - static_cast<unsigned long>(v) : static_cast<unsigned long>(v);
  do {
    digits[k++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u > 0);
  if (negative) digits[k++] = '-';
  char text[24];
  int n = 0;
  while (k > 0) text[n++] = digits[--k];
  text[n] = '\0';
  return Add(text);
}

void SignalText::Flush() {
  for (size_t at = 0; at < len_;) {
    const ssize_t n = ::write(fd_, buf_ + at, len_ - at);
    if (n <= 0) break;
    at += static_cast<size_t>(n);
  }
  len_ = 0;
}

void SignalText::Write(int fd) {
  fd_ = fd;
  Flush();
}

PartialFile::PartialFile(const std::filesystem::path& path) {
  const std::string text = std::filesystem::absolute(path).string();
  if (text.size() >= kPathBytes) return;  // not registered: too long to keep
  std::lock_guard<std::mutex> lock(g_slot_mutex);
  for (int i = 0; i < kSlots; ++i)
    if (!g_used[i].load()) {
      std::memcpy(g_paths[i], text.c_str(), text.size() + 1);
      g_used[i].store(true);
      slot_ = i;
      return;
    }
}

PartialFile::~PartialFile() {
  if (slot_ >= 0) g_used[slot_].store(false);
}

void SetChildProcess(pid_t pid) { g_child.store(pid); }

void AddForceFlag(CLI::App* sub) {
  sub->add_flag("--force", g_force,
                "Write into an --out folder that holds files no etsdre run wrote; every file this "
                "run does not write there is removed once it has written its own");
}

bool ForceOutput() { return g_force; }

void RecordOutput(const std::filesystem::path& path) {
  std::lock_guard<std::mutex> lock(g_outputs_mutex);
  g_written.insert(std::filesystem::absolute(path).lexically_normal());
}

void RememberEarlierOutputs(const std::filesystem::path& dir) {
  std::lock_guard<std::mutex> lock(g_outputs_mutex);
  g_earlier_dir = std::filesystem::absolute(dir).lexically_normal();
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(g_earlier_dir, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
    if (it->is_regular_file(ec) || it->is_symlink(ec))
      g_earlier.insert(it->path().lexically_normal());
}

void RememberListedOutputs(const std::filesystem::path& dir) {
  std::lock_guard<std::mutex> lock(g_outputs_mutex);
  g_earlier_dir = std::filesystem::absolute(dir).lexically_normal();
  std::ifstream in(g_earlier_dir / kOutputsMarker);
  std::string line;
  while (std::getline(in, line)) {
    // Only plain relative paths inside the folder (a hand-edited marker cannot reach outside).
    const std::filesystem::path rel = std::filesystem::path(line).lexically_normal();
    if (line.empty() || rel.is_absolute() || rel.empty() || *rel.begin() == "..") continue;
    g_earlier.insert((g_earlier_dir / rel).lexically_normal());
  }
  g_earlier.insert(g_earlier_dir / kOutputsMarker);
}

void SetOutputFolder(const std::filesystem::path& dir) {
  std::lock_guard<std::mutex> lock(g_outputs_mutex);
  g_out_dir = std::filesystem::absolute(dir).lexically_normal();
}

void FinishOutputs() {
  std::lock_guard<std::mutex> lock(g_outputs_mutex);
  std::error_code ec;
  for (const auto& f : g_earlier)
    if (!g_written.count(f)) std::filesystem::remove(f, ec);
  // Folders the earlier run made and this one left empty.
  std::set<std::filesystem::path, std::greater<>> dirs;
  for (const auto& f : g_earlier)
    for (auto d = f.parent_path(); d != g_earlier_dir && d.has_relative_path(); d = d.parent_path())
      dirs.insert(d);
  for (const auto& d : dirs)
    if (std::filesystem::is_empty(d, ec)) std::filesystem::remove(d, ec);
  g_earlier.clear();
  // The marker: the files this run wrote into its --out folder, one relative path per line, so a
  // later run into the same folder replaces exactly these (ResolveOutDir).
  if (g_out_dir.empty() || !std::filesystem::is_directory(g_out_dir, ec)) return;
  std::string list;
  for (const auto& f : g_written) {
    const std::filesystem::path rel = f.lexically_relative(g_out_dir);
    if (!rel.empty() && *rel.begin() != "..") list += rel.string() + "\n";
  }
  if (list.empty()) return;
  const std::filesystem::path marker = g_out_dir / kOutputsMarker;
  const std::filesystem::path tmp = marker.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << list;
    if (!out.flush()) {
      std::filesystem::remove(tmp, ec);
      return;
    }
  }
  std::filesystem::rename(tmp, marker, ec);
  if (ec) std::filesystem::remove(tmp, ec);
}

}  // namespace etsdre::cli
