#include "batch_cli.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <tuple>

#include "etsdre/synthesis/common/batch.h"
#include "etsdre/synthesis/common/mpi_engine.h"
#include "etsdre/version.h"
#include "output_files.h"

namespace etsdre::cli {
namespace {

constexpr char kShardFormat[] = "etsdre-shard 1";

std::vector<std::string> g_command_line;  // argv[1..]
std::string g_context;                    // NoteBatchContext's hash
bool g_writes_outputs = true;
bool g_slicing = false;  // --shard, --indices or --missing-of given

// Reached the shardable batch in a --shard run: the slice is in the engine, the command stops.
struct ShardComplete {};

std::string Hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a 64
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// "i/N" with 1 <= i <= N.
std::pair<int, int> ParseShard(const std::string& s) {
  const size_t slash = s.find('/');
  auto number = [&](const std::string& t) {
    if (t.empty() || t.size() > 7 || t.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("--shard '" + s + "': expected i/N with integers 1 <= i <= N <= 1000000");
    return std::stoi(t);
  };
  if (slash == std::string::npos)
    throw InputError("--shard '" + s + "': expected i/N with integers 1 <= i <= N <= 1000000");
  const int i = number(s.substr(0, slash)), n = number(s.substr(slash + 1));
  if (i < 1 || n < 1 || i > n || n > 1000000)
    throw InputError("--shard '" + s + "': expected i/N with integers 1 <= i <= N <= 1000000");
  return {i, n};
}

// The command line without --shard and --out (and their values), for merge to run again.
std::vector<std::string> ArgumentsForMerge() {
  std::vector<std::string> a;
  for (size_t k = 0; k < g_command_line.size(); ++k) {
    const std::string& x = g_command_line[k];
    if (x == "--shard" || x == "--out" || x == "--indices" || x == "--missing-of") {
      ++k;
      continue;
    }
    if (x.rfind("--shard=", 0) == 0 || x.rfind("--out=", 0) == 0 || x.rfind("--indices=", 0) == 0 ||
        x.rfind("--missing-of=", 0) == 0 || x == "--force")
      continue;
    a.push_back(x);
  }
  return a;
}

std::string OutOption(CLI::App* sub) {
  auto* opt = sub->get_option_no_throw("--out");
  return opt && opt->count() > 0 ? opt->as<std::string>() : std::string();
}

std::string Cwd() {
  std::error_code ec;
  return std::filesystem::current_path(ec).string();
}

std::vector<int> SliceIndices(int n, int shard, int shards) {
  std::vector<int> v;
  for (int i = shard - 1; i < n; i += shards) v.push_back(i);
  return v;
}

// "3,4,8-12": sorted, each once.
std::vector<int> ParseIndices(const std::string& s) {
  const std::string what = "--indices '" + s + "': expected job indices like 3,4,8-12";
  auto number = [&](const std::string& t) {
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos)
      throw InputError(what);
    return std::stoi(t);
  };
  std::vector<int> v;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, ',');) {
    const size_t dash = part.find('-');
    const int a = number(part.substr(0, dash));
    const int b = dash == std::string::npos ? a : number(part.substr(dash + 1));
    if (b < a || b - a > 10000000) throw InputError(what);
    for (int i = a; i <= b; ++i) v.push_back(i);
  }
  if (v.empty()) throw InputError(what);
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// "3-5, 8" (for messages and the rerun hint), at most `limit` items.
std::string IndexRanges(const std::vector<int>& v, size_t limit = 20) {
  std::string s;
  size_t items = 0;
  for (size_t k = 0; k < v.size(); ++k) {
    size_t e = k;
    while (e + 1 < v.size() && v[e + 1] == v[e] + 1) ++e;
    if (items++ == limit) return s + ", ...";
    s += (s.empty() ? "" : ",") + std::to_string(v[k]);
    if (e > k) s += "-" + std::to_string(v[e]);
    k = e;
  }
  return s;
}

nlohmann::json ReadManifest(const std::filesystem::path& dir) {
  const auto path = dir / "shard.json";
  std::ifstream in(path);
  if (!in)
    throw InputError(dir.string() +
                     ": no shard.json (not the --out folder of a --shard run or of a run that "
                     "kept its finished jobs)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw InputError(path.string() + ": not JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != kShardFormat)
    throw InputError(path.string() + ": key 'format': expected \"" + kShardFormat + "\"");
  return j;
}

// Which jobs of the shardable batch a run holds: all (1/1), a --shard i/N slice, or the jobs
// listed by --indices or --missing-of (shard = shards = 0).
struct Selection {
  int shard = 1, shards = 1;
  std::vector<int> indices;
  std::string from;   // --missing-of DIR
  nlohmann::json of;  // DIR/shard.json
  bool sliced() const { return shards != 1 || !from.empty(); }
  bool listed() const { return shards == 0; }
  // The jobs of `b` it holds. @throws InputError for an index past the batch or a --missing-of
  // run of other inputs.
  std::vector<int> Of(const Batch& b) const {
    if (!listed()) return SliceIndices(b.size, shard, shards);
    if (!from.empty() && (of.value("batch", "") != b.name || of.value("batch_size", -1) != b.size ||
                          of.value("context", "") != g_context))
      throw InputError("--missing-of " + from +
                       ": that run's batch, scenario or options differ from these (batch '" +
                       of.value("batch", "") + "' of " +
                       std::to_string(of.value("batch_size", -1)) + " jobs, context " +
                       of.value("context", "") + "; here '" + b.name + "' of " +
                       std::to_string(b.size) + ", context " + g_context + ")");
    for (int i : indices)
      if (i >= b.size)
        throw InputError("--indices: job " + std::to_string(i) + " is not a job of " + b.name +
                         " (0.." + std::to_string(b.size - 1) + ")");
    return indices;
  }
};

Selection ParseSelection(const std::string& command, const std::string& shard,
                         const std::string& indices, const std::string& missing_of) {
  Selection sel;
  if (!shard.empty() + !indices.empty() + !missing_of.empty() > 1)
    throw InputError("--shard, --indices and --missing-of: give at most one of them");
  if (!shard.empty()) std::tie(sel.shard, sel.shards) = ParseShard(shard);
  if (!indices.empty()) {
    sel.shard = sel.shards = 0;
    sel.indices = ParseIndices(indices);
  }
  if (!missing_of.empty()) {
    sel.shard = sel.shards = 0;
    sel.from = missing_of;
    sel.of = ReadManifest(missing_of);
    const std::string where = missing_of + "/shard.json";
    try {
      if (sel.of.at("command").get<std::string>() != command)
        throw InputError(where + ": key 'command': a " + sel.of.at("command").get<std::string>() +
                         " run, not " + command);
      sel.indices = sel.of.at("missing").get<std::vector<int>>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError(where + ": " + e.what());
    }
    if (sel.indices.empty() && sel.of.contains("later"))
      throw InputError("--missing-of " + missing_of + ": that run's " +
                       sel.of.value("batch", "first batch") +
                       " is complete, it stopped in a batch after it: finish the run with "
                       "etsdre merge " +
                       missing_of + " --out DIR2");
    if (sel.indices.empty())
      throw InputError("--missing-of " + missing_of + ": that run misses no job: nothing to run");
  }
  return sel;
}

// The keys every manifest of one run shares.
nlohmann::json SliceHeader(const std::string& command, const Batch& b, const Selection& sel) {
  nlohmann::json j;
  j["format"] = kShardFormat;
  j["etsdre_version"] = ETSDRE_VERSION;
  j["command"] = command;
  j["arguments"] = ArgumentsForMerge();
  j["cwd"] = Cwd();
  j["context"] = g_context;
  j["shard"] = sel.shard;
  j["shards"] = sel.shards;
  j["batch"] = b.name;
  j["batch_size"] = b.size;
  if (sel.listed()) {
    j["rule"] = "the slice holds the jobs listed in 'indices'";
    j["indices"] = sel.indices;
  } else {
    j["rule"] = "the slice i/N holds the jobs j with j mod N = i - 1";
  }
  return j;
}

// A slice's contents, serialized while the batch's slots exist.
struct SliceData {
  nlohmann::json header;
  std::vector<int> expected, held;
  std::vector<JobFailure> failed;
  std::string bytes;  // per held job: its index, then its slot
};

SliceData Serialize(const std::string& command, const Batch& b, const Selection& sel,
                    const std::vector<int>& expected, const std::vector<int>& held,
                    const std::vector<JobFailure>& failed) {
  SliceData d{SliceHeader(command, b, sel), expected, held, failed, {}};
  ByteWriter w;
  for (int i : held) {
    w.Put(i);
    ByteWriter slot;
    b.save(i, slot);
    w.Put(slot.bytes());
  }
  d.bytes = std::move(w.bytes());
  return d;
}

// The manifest's "failed": each job that threw, its index and message.
nlohmann::json FailedList(const std::vector<JobFailure>& failed) {
  nlohmann::json f = nlohmann::json::array();
  for (const JobFailure& x : failed) f.push_back({{"run", x.index}, {"message", x.message}});
  return f;
}

// Writes OUT/shard.bin, then OUT/shard.json (a folder without it holds no finished job).
void WriteSlice(const std::filesystem::path& dir, const SliceData& d) {
  WriteFileAtomic(dir / "shard.bin", d.bytes);
  nlohmann::json j = d.header;
  std::vector<int> missing;
  std::set_difference(d.expected.begin(), d.expected.end(), d.held.begin(), d.held.end(),
                      std::back_inserter(missing));
  j["complete"] = missing.empty();
  j["state"] = missing.empty() ? "complete" : "jobs failed";
  j["runs"] = d.held;
  j["missing"] = missing;
  j["failed"] = FailedList(d.failed);
  j["running_on"] = nlohmann::json::array();
  j["bytes"] = d.bytes.size();
  WriteFileAtomic(dir / "shard.json", j.dump(1) + "\n");
}

class ShardJournal;
std::atomic<ShardJournal*> g_journal{nullptr};  // the journal a signal handler finishes

// Text appended to a string: the counterpart of SignalText outside signal handlers, so that one
// writer formats the job lists of both.
struct StringText {
  std::string s;
  StringText& Add(const char* t) {
    s += t;
    return *this;
  }
  StringText& Add(long v) {
    s += std::to_string(v);
    return *this;
  }
};

// Keeps the finished jobs of the command's batches in OUT, each finished job's record appended
// whole as it finishes: the first shardable batch in OUT/shard.bin and, in a run that is not a
// slice, each batch after it in OUT/batch-K.bin (K = 1, 2, ...). OUT/shard.json says which jobs
// these are: the first batch's keys at the top (as a slice's: runs, missing, complete, ...), the
// later batches in "later" (each with its own runs, missing, bytes and file). It is written at
// the start and the end of every batch, every 2 s, and by the signal hook when the process is
// interrupted (SIGTERM from an MPI launcher whose other rank died, a scheduler's time limit,
// Ctrl-C) or crashes. A batch's entry lists the records up to its "bytes" only, so the manifest
// is consistent with the files whenever it was written. A run that returns normally removes the
// files (Discard); a run that ends otherwise leaves them, and `etsdre merge OUT` resumes it from
// every finished job (`--missing-of OUT` first when the first batch is incomplete).
// The hook runs in a signal handler: it allocates nothing (the arrays are allocated by Begin, the
// finished batches' text is built between batches and published by an atomic pointer, the text
// goes out through SignalText) and takes no lock.
class ShardJournal final : public BatchJournal {
 public:
  ShardJournal(CLI::App* sub, const Selection& sel) : sub_(sub), sel_(sel) {}
  ~ShardJournal() override { Stop(); }

  // The first shardable batch; in a run that is not a slice, every batch after it too.
  bool Keeps(const Batch& b) const override {
    return stage_ < 0 ? b.shardable : first_done_ && !sel_.sliced();
  }

  void Begin(const Batch& b) override {
    running_.store(false);
    if (stage_ < 0) {
      dir_ = ResolveOutDir(OutOption(sub_), sub_->get_name());
      expected_ = sel_.Of(b);
      std::string header = SliceHeader(sub_->get_name(), b, sel_).dump(1);
      header_ = header.substr(0, header.rfind('}'));
      while (!header_.empty() && (header_.back() == '\n' || header_.back() == ' '))
        header_.pop_back();
      json_ = (dir_ / "shard.json").string();
      tmp_ = json_ + ".journal";
      signal_tmp_ = json_ + ".signal";
      bin_ = (dir_ / "shard.bin").string();
      stage_ = 0;
    } else {
      ++stage_;
      expected_.resize(static_cast<size_t>(b.size));
      std::iota(expected_.begin(), expected_.end(), 0);
      bin_ = (dir_ / LaterFile(stage_)).string();
      file_ = LaterFile(stage_);
    }
    current_ = &b;
    batch_ = b.name;
    const size_t n = static_cast<size_t>(b.size);
    order_.assign(n, -1);
    bytes_at_.assign(n + 1, 0);
    marks_.assign(n, 0);
    signal_marks_.assign(n, 0);
    assigned_ = std::make_unique<std::atomic<int>[]>(n);
    for (size_t i = 0; i < n; ++i) assigned_[i].store(-1);
    count_.store(0);
    fd_ = ::open(bin_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw InputError("cannot write '" + bin_ + "': " + std::strerror(errno));
    last_ = std::chrono::steady_clock::now();
    running_.store(true);
    WriteManifest("running", "", tmp_.c_str(), marks_.data());
    g_journal.store(this);
  }

  void Finished(const Batch& b, int i) override {
    ByteWriter rec;
    rec.Put(i);
    ByteWriter slot;
    b.save(i, slot);
    rec.Put(slot.bytes());
    const std::string& r = rec.bytes();
    std::lock_guard<std::mutex> lock(mutex_);
    if (fd_ < 0) return;
    for (size_t at = 0; at < r.size();) {
      const ssize_t w = ::write(fd_, r.data() + at, r.size() - at);
      if (w <= 0) throw std::runtime_error("cannot write '" + bin_ + "': " + std::strerror(errno));
      at += static_cast<size_t>(w);
    }
    const int c = count_.load(std::memory_order_relaxed);
    order_[c] = i;
    bytes_at_[c + 1] = bytes_at_[c] + r.size();
    count_.store(c + 1, std::memory_order_release);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ > std::chrono::seconds(2)) {
      last_ = now;
      WriteManifest("running", "", tmp_.c_str(), marks_.data());
    }
  }

  void Assigned(int i, int rank) override {
    if (assigned_ && i >= 0 && static_cast<size_t>(i) < order_.size()) assigned_[i].store(rank);
  }

  // A batch that ended with all its jobs joins the finished text; the journal keeps answering
  // signals between batches (the manifest then lists the finished batches only).
  void End(const Batch& b, bool keep) override {
    Stop();
    current_ = nullptr;
    if (keep) return;
    StringText t;
    if (stage_ == 0) {
      first_done_ = true;
      t.Add(header_.c_str()).Add(",\n \"complete\": true");
      AddJobs(t, marks_.data(), "[]");
      t.Add(",\n \"later\": [");
    } else {
      t.Add(done_.load()->c_str()).Add(stage_ > 1 ? "," : "");
      AddLaterEntry(t, b.name.c_str(), b.size, "true", marks_.data(), "[]");
    }
    done_texts_.push_back(std::move(t.s));
    done_.store(&done_texts_.back());
    running_.store(false);
    WriteManifest("running", "", tmp_.c_str(), marks_.data());
    g_journal.store(this);
  }

  // No more signal-time manifests (the failure hook or the slice writes the final one).
  void Stop() {
    ShardJournal* self = this;
    g_journal.compare_exchange_strong(self, nullptr);
    std::lock_guard<std::mutex> lock(mutex_);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  // The run finished: its outputs are written, the journal's files go.
  void Discard() {
    Stop();
    if (stage_ < 0) return;
    std::error_code ec;
    std::filesystem::remove(json_, ec);
    std::filesystem::remove(dir_ / "shard.bin", ec);
    for (int k = 1; k <= stage_; ++k) std::filesystem::remove(dir_ / LaterFile(k), ec);
  }

  // The batch this journal keeps now (nullptr between batches).
  const Batch* current() const { return current_; }
  int stage() const { return stage_; }
  const std::filesystem::path& dir() const { return dir_; }

  // Jobs of a later batch failed (the others finished and are in its file): the final manifest
  // names them.
  void Failed(const std::vector<JobFailure>& failures) {
    Stop();
    const std::string f = FailedList(failures).dump();
    WriteManifest("jobs failed", "", tmp_.c_str(), marks_.data(), f.c_str());
    running_.store(false);
  }

  // The signal hook: the manifest of what finished, and a message saying what is missing.
  void OnSignal(int sig) {
    const bool running = running_.load();
    const int held = WriteManifest("interrupted by ", SignalName(sig), signal_tmp_.c_str(),
                                   signal_marks_.data());
    if (held < 0) return;
    SignalText msg;
    msg.Add("etsdre: ");
    if (!running) {
      msg.Add(SignalName(sig)).Add(" between batches: the finished batches are kept in ");
      msg.Add(json_.c_str()).Add("; finish the run with etsdre merge ").Add(dir_.c_str());
      msg.Add(" --out DIR2\n");
      msg.Write(2);
      return;
    }
    msg.Add(batch_.c_str()).Add(": ").Add(SignalName(sig)).Add(": ");
    msg.Add(static_cast<long>(held)).Add(" of ").Add(static_cast<long>(expected_.size()));
    msg.Add(" jobs finished, kept in ").Add(json_.c_str()).Add(" (partial); missing runs");
    int listed = 0;
    for (int i : expected_) {
      if (signal_marks_[i]) continue;
      if (listed++ == 20) {
        msg.Add(" ...");
        break;
      }
      msg.Add(" ").Add(static_cast<long>(i));
      const int rank = assigned_[i].load();
      if (rank >= 0) msg.Add(" (rank ").Add(static_cast<long>(rank)).Add(")");
    }
    if (stage_ == 0) {
      msg.Add("; run them with --missing-of ").Add(dir_.c_str());
      msg.Add(" --out DIR2, then etsdre merge both folders\n");
    } else {
      msg.Add("; the batches before it are complete: finish the run with etsdre merge ");
      msg.Add(dir_.c_str()).Add(" --out DIR2\n");
    }
    msg.Write(2);
  }

 private:
  static std::string LaterFile(int k) { return "batch-" + std::to_string(k) + ".bin"; }

  // The keys of the running batch's jobs: runs, missing, running_on, failed, bytes. `marks` is
  // the writer's scratch array. Returns how many jobs it lists as held.
  template <typename Text>
  int AddJobs(Text& t, char* marks, const char* failed) {
    const int c = count_.load(std::memory_order_acquire);
    const size_t n = order_.size();
    for (size_t i = 0; i < n; ++i) marks[i] = 0;
    for (int k = 0; k < c; ++k) marks[order_[k]] = 1;
    t.Add(",\n \"runs\": [");
    const char* sep = "";
    for (size_t i = 0; i < n; ++i)
      if (marks[i]) {
        t.Add(sep).Add(static_cast<long>(i));
        sep = ", ";
      }
    t.Add("],\n \"missing\": [");
    sep = "";
    for (int i : expected_)
      if (!marks[i]) {
        t.Add(sep).Add(static_cast<long>(i));
        sep = ", ";
      }
    t.Add("],\n \"running_on\": [");
    sep = "";
    for (int i : expected_)
      if (!marks[i] && assigned_[i].load() >= 0) {
        t.Add(sep).Add("{\"run\": ").Add(static_cast<long>(i)).Add(", \"rank\": ");
        t.Add(static_cast<long>(assigned_[i].load())).Add("}");
        sep = ", ";
      }
    t.Add("],\n \"failed\": ").Add(failed);
    t.Add(",\n \"bytes\": ").Add(static_cast<long>(bytes_at_[c]));
    return c;
  }

  template <typename Text>
  int AddLaterEntry(Text& t, const char* batch, long size, const char* complete, char* marks,
                    const char* failed) {
    t.Add("\n {\"batch\": \"").Add(batch).Add("\", \"batch_size\": ").Add(size);
    t.Add(", \"file\": \"").Add(file_.c_str()).Add("\", \"complete\": ").Add(complete);
    const int c = AddJobs(t, marks, failed);
    t.Add("}");
    return c;
  }

  // Writes shard.json through `tmp` (async-signal-safe: open, write, rename). Returns how many
  // jobs of the running batch it lists as held (0 between batches), or -1.
  int WriteManifest(const char* state, const char* state_tail, const char* tmp, char* marks,
                    const char* failed = "[]") {
    const int fd = ::open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return -1;
    SignalText t(fd);
    int c = 0;
    const bool running = running_.load();
    if (stage_ == 0 && running) {
      t.Add(header_.c_str()).Add(",\n \"complete\": false,\n \"state\": \"").Add(state);
      t.Add(state_tail).Add("\"");
      c = AddJobs(t, marks, failed);
    } else {
      const std::string* done = done_.load();
      t.Add(done->c_str());
      if (running) {
        t.Add(stage_ > 1 ? "," : "");
        c = AddLaterEntry(t, batch_.c_str(), static_cast<long>(expected_.size()), "false", marks,
                          failed);
      }
      t.Add("\n ],\n \"state\": \"").Add(state).Add(state_tail).Add("\"");
    }
    t.Add("\n}\n");
    t.Write(fd);
    ::close(fd);
    if (::rename(tmp, json_.c_str()) != 0) return -1;
    return c;
  }

  CLI::App* sub_;
  const Selection& sel_;
  std::filesystem::path dir_;
  std::string header_, json_, tmp_, signal_tmp_, bin_, batch_, file_;
  int stage_ = -1;  // -1: no batch yet; 0: the first shardable batch; K: the K-th batch after it
  bool first_done_ = false;
  const Batch* current_ = nullptr;
  std::atomic<bool> running_{false};
  std::deque<std::string> done_texts_;  // every version stays, a signal may be reading one
  std::atomic<const std::string*> done_{nullptr};
  std::vector<int> expected_, order_;
  std::vector<std::uint64_t> bytes_at_;
  std::vector<char> marks_, signal_marks_;
  std::unique_ptr<std::atomic<int>[]> assigned_;
  std::atomic<int> count_{0};
  std::mutex mutex_;
  int fd_ = -1;
  std::chrono::steady_clock::time_point last_;
};

void JournalSignalHook(int sig) {
  if (ShardJournal* j = g_journal.exchange(nullptr)) j->OnSignal(sig);
}

// --shard i/N, --indices, --missing-of: the batches before the shardable one run whole, the
// shardable one runs its selected jobs.
class ShardEngine final : public BatchEngine {
 public:
  ShardEngine(std::string command, const Selection& sel)
      : command_(std::move(command)), sel_(sel) {}
  void Run(const Batch& b) override {
    if (!b.shardable) return local_.Run(b);
    const std::vector<int> mine = sel_.Of(b);
    JournalScope journal(b);
    const std::vector<JobFailure> failures = RunJobs(b, mine, b.threads, b.progress, &journal);
    std::vector<int> held;
    size_t k = 0;
    for (int i : mine)
      if (k < failures.size() && failures[k].index == i)
        ++k;
      else
        held.push_back(i);
    slice_ = Serialize(command_, b, sel_, mine, held, failures);
    journal.Complete(true);
    throw ShardComplete{};
  }
  std::string description() const override { return "shard"; }
  const SliceData& slice() const { return slice_; }

 private:
  std::string command_;
  const Selection& sel_;
  LocalBatchEngine local_;
  SliceData slice_;
};

using Slots = std::map<int, std::pair<const char*, size_t>>;  // job index -> its slot's bytes

// A batch after the shardable one, as far as an interrupted run kept it ("later" in shard.json).
struct LaterBatch {
  std::string name;
  int size = 0;
  Slots slots;
};

// What merge read: the slots of the shardable batch, by job index, and of the batches after it
// that an interrupted run kept.
struct MergedSlices {
  std::string command, batch, context;
  int batch_size = 0;
  std::vector<std::string> arguments;
  std::string cwd;
  std::deque<std::string> bins;  // the files' contents (slots point into them)
  Slots slots;
  std::vector<LaterBatch> later;
};

// etsdre merge: the shardable batch is read from the slices, the others run on threads.
class MergeEngine final : public BatchEngine {
 public:
  explicit MergeEngine(const MergedSlices& m) : m_(m) {}
  /// The engine of the other batches: this process's threads, or the MPI engine when merge runs
  /// under an MPI launcher.
  void SetInner(BatchEngine* inner) { inner_ = inner; }
  void Run(const Batch& b) override {
    if (used_) return RunLater(b);
    if (!b.shardable) return inner_->Run(b);
    if (b.name != m_.batch || b.size != m_.batch_size)
      throw InputError("merge: the command now reaches batch '" + b.name + "' of " +
                       std::to_string(b.size) + " jobs, the slices hold '" + m_.batch + "' of " +
                       std::to_string(m_.batch_size) + ": the inputs changed since they ran");
    for (const auto& [i, slot] : m_.slots) {
      ByteReader r(slot.first, slot.second, "merge: job " + std::to_string(i));
      b.load(i, r);
    }
    used_ = true;
  }
  bool writes_outputs() const override { return inner_->writes_outputs(); }
  std::string description() const override { return "merge, then " + inner_->description(); }
  bool used() const { return used_; }

 private:
  // The K-th batch after the shardable one: the jobs an interrupted run kept are read, the
  // others run (Batch::jobs).
  void RunLater(const Batch& b) {
    const size_t k = later_++;
    if (k >= m_.later.size()) return inner_->Run(b);
    const LaterBatch& kept = m_.later[k];
    if (b.name != kept.name || b.size != kept.size)
      throw InputError("merge: the command now reaches batch '" + b.name + "' of " +
                       std::to_string(b.size) + " jobs where the folders hold '" + kept.name +
                       "' of " + std::to_string(kept.size) + " (batch " + std::to_string(k + 1) +
                       " after " + m_.batch + "): the inputs changed since they ran");
    std::vector<int> missing;
    for (int i = 0; i < b.size; ++i) {
      const auto at = kept.slots.find(i);
      if (at == kept.slots.end()) {
        missing.push_back(i);
        continue;
      }
      ByteReader r(at->second.first, at->second.second, "merge: job " + std::to_string(i));
      b.load(i, r);
    }
    if (missing.empty()) return;
    Batch rest = b;
    rest.jobs = std::move(missing);
    inner_->Run(rest);
  }

  const MergedSlices& m_;
  size_t later_ = 0;
  LocalBatchEngine local_;
  BatchEngine* inner_ = &local_;
  bool used_ = false;
};

MergeEngine* g_merge = nullptr;
const MergedSlices* g_merged = nullptr;

// Runs `action` on the MPI engine. `returned` (when given) says whether the action returned,
// rather than threw (rank 0 reports a thrown error itself and returns its exit status).
int RunUnderMpi(CLI::App* sub, const Action& action, bool* returned = nullptr) {
  if (!MpiBuilt())
    throw InputError(
        "started by an MPI launcher, but this etsdre was built without MPI: every rank would "
        "run the whole job and write the same files (rebuild with MPI found, or run one "
        "process)");
  MpiBatchEngine mpi;
  SetBatchEngine(&mpi);
  g_writes_outputs = mpi.writes_outputs();
  const int rank = mpi.rank();
  SetProcessLabel("rank " + std::to_string(rank));
  if (rank != 0) SetBatchJournal(nullptr);  // rank 0 keeps the finished jobs
  if (rank != 0 && !std::freopen("/dev/null", "w", stdout))
    throw std::runtime_error("rank " + std::to_string(rank) + ": cannot silence stdout");
  try {
    // The --out folder is checked on rank 0 before any batch, and every rank learns the outcome,
    // so a refused folder does not leave the other ranks waiting for work.
    int refused = 0;
    std::string why;
    const std::string out = OutOption(sub);
    if (rank == 0 && !out.empty()) try {
        ResolveOutDir(out, sub->get_name());
      } catch (const InputError& e) {
        refused = 1;
        why = e.what();
      }
    mpi.Broadcast(&refused);
    if (refused) {
      SetBatchEngine(nullptr);
      if (rank == 0) throw InputError(why);
      return kExitBadInput;
    }
    const int code = action();
    if (returned) *returned = true;
    SetBatchEngine(nullptr);
    return code;
  } catch (...) {
    SetBatchEngine(nullptr);
    const std::exception_ptr e = std::current_exception();
    // Rank 0 reports before MPI ends (the engine's destructor), so that the other ranks, which
    // end with the same status, do not make the launcher stop it before it has said why.
    if (rank == 0) return ExitStatusOf(e, true);
    const int code = ExitStatusOf(e, false);
    // Bad input and failed batches reach every rank alike (they run in lockstep): rank 0 reports
    // them. Anything else is this rank's own: report it and end the job.
    if (code == kExitBadInput || code == kExitVerdict) return code;
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& x) {
      std::cerr << "etsdre: rank " << rank << ": internal error: " << x.what() << "\n";
    } catch (...) {
      std::cerr << "etsdre: rank " << rank << ": internal error\n";
    }
    mpi.Abort(1);
  }
}

// Reads the records of DIR/FILE up to the size `j` (a manifest or one of its "later" entries)
// records into `slots` (pointing into the file's contents, kept in `bins`), each job in one folder
// only (`holder`), within `allowed` and as `j`'s "runs" lists them (all of `allowed` when
// `complete`). @throws InputError naming the file and what does not match.
void ReadRecords(const std::string& dir, const nlohmann::json& j, const std::string& file,
                 const std::string& batch, int batch_size, const std::vector<int>& allowed,
                 bool complete, std::deque<std::string>& bins, std::map<int, std::string>& holder,
                 Slots& slots) {
  const auto path = std::filesystem::path(dir) / file;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  bins.push_back(ss.str());
  std::string& bin = bins.back();
  const std::size_t bytes = j.value("bytes", std::size_t{0});
  if (!in || bin.size() < bytes || (complete && bin.size() != bytes))
    throw InputError(path.string() + ": expected " + std::to_string(bytes) +
                     " bytes (the size shard.json records), found " + std::to_string(bin.size()));
  bin.resize(bytes);
  std::vector<int> runs;
  try {
    runs = j.at("runs").get<std::vector<int>>();
  } catch (const std::exception& e) {
    throw InputError(dir + "/shard.json: key 'runs': " + e.what());
  }
  std::vector<int> got;
  ByteReader r(bin, path.string());
  while (!r.done()) {
    const int i = r.Take<int>();
    const auto n = r.Take<std::uint64_t>();
    if (n > r.remaining()) throw InputError(path.string() + ": truncated");
    const char* at = bin.data() + (bin.size() - r.remaining());
    if (i < 0 || i >= batch_size)
      throw InputError(path.string() + ": holds job " + std::to_string(i) + ", not a job of " +
                       batch + " (0.." + std::to_string(batch_size - 1) + ")");
    if (holder.count(i))
      throw InputError("merge: job " + std::to_string(i) + " of " + batch + " is in both " +
                       holder[i] + " and " + dir + " (give each job once)");
    holder[i] = dir;
    slots[i] = {at, static_cast<size_t>(n)};
    r = ByteReader(at + n, r.remaining() - n, path.string());
    got.push_back(i);
  }
  std::sort(got.begin(), got.end());
  std::sort(runs.begin(), runs.end());
  const bool within = std::includes(allowed.begin(), allowed.end(), got.begin(), got.end());
  if (got != runs || !within || (complete && got != allowed))
    throw InputError(path.string() + ": holds other job indices than its shard.json lists (" +
                     std::to_string(got.size()) + " records, " + std::to_string(runs.size()) +
                     " listed)");
}

}  // namespace

void RecordCommandLine(int argc, char** argv) { g_command_line.assign(argv + 1, argv + argc); }

bool WritesOutputs() { return g_writes_outputs; }

void RefuseSlicing(const std::string& why) {
  if (g_slicing)
    throw InputError("--shard/--indices/--missing-of: " + why +
                     ": the command runs no independent runs, so there is nothing to slice (run "
                     "it whole)");
}

void NoteBatchContext(const std::string& text) {
  g_context = Hash(text);
  if (g_merged && g_merged->context != g_context)
    throw InputError(
        "merge: the resolved scenario and options now differ from those the slices ran "
        "(context " +
        g_context + ", slices " + g_merged->context +
        "): the scenario file, a --set or an option changed; run the slices again");
}

Action BatchAction(CLI::App* sub, Action action) {
  struct Opts {
    std::string shard, indices, missing_of;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--shard", o->shard,
                  "Run slice i of N of the independent runs (jobs j with j mod N = i - 1) and "
                  "write a partial result (shard.json, shard.bin) for `etsdre merge`")
      ->type_name("I/N");
  sub->add_option("--indices", o->indices,
                  "Run only these jobs of the independent runs (3,4,8-12) and write them as a "
                  "partial result for `etsdre merge`")
      ->type_name("LIST");
  sub->add_option("--missing-of", o->missing_of,
                  "Run only the jobs that the partial result in DIR (its shard.json 'missing') "
                  "lacks and write them for `etsdre merge DIR ...`")
      ->type_name("DIR");
  // A batch whose jobs failed is a verdict (exit 3) naming them.
  action = [action]() -> int {
    try {
      return action();
    } catch (const BatchError& e) {
      throw VerdictError(e.what());
    }
  };
  return [sub, action, o]() -> int {
    if (g_merge) {
      // The shardable batch comes from the slices; the others run here, or on every rank when
      // merge runs under an MPI launcher (rank 0 writes the files).
      const Action merged = [action]() -> int {
        g_merge->SetInner(&CurrentBatchEngine());
        SetBatchEngine(g_merge);
        int code = 0;
        try {
          code = action();
        } catch (...) {
          SetBatchEngine(nullptr);
          throw;
        }
        SetBatchEngine(nullptr);
        if (!g_merge->used())
          throw InputError("merge: the command finished without reaching batch '" +
                           g_merged->batch + "': the inputs changed since the slices ran");
        return code;
      };
      return LaunchedByMpi() ? RunUnderMpi(sub, merged) : merged();
    }
    const std::string command = sub->get_name();
    const Selection sel = ParseSelection(command, o->shard, o->indices, o->missing_of);
    // The shardable batch's finished jobs are kept as they finish (a killed process or rank
    // leaves them in OUT/shard.json and shard.bin).
    ShardJournal journal(sub, sel);
    SetBatchJournal(&journal);
    SetSignalHook(&JournalSignalHook);
    struct Reset {
      ~Reset() {
        SetSignalHook(nullptr);
        SetBatchJournal(nullptr);
        SetBatchFailureHook(nullptr);
      }
    } reset;
    if (!sel.sliced()) {
      // The failures of a batch on threads or ranks leave the finished jobs as a partial result.
      SetBatchFailureHook([sub, &sel, &journal](const Batch& b, const std::vector<int>& finished,
                                                const BatchError& e) {
        if (&b != journal.current()) return;  // a batch the journal does not keep
        const auto dir = journal.dir();
        std::cerr << "etsdre: " << finished.size() << " of " << b.size << " jobs of " << b.name
                  << " finished; kept in " << (dir / "shard.json").string() << " (partial); ";
        if (journal.stage() > 0) {
          journal.Failed(e.failures);
          std::cerr << "the batches before it are complete: finish the run with etsdre merge "
                    << dir.string() << " --out DIR2 (it runs the failed jobs again)\n";
          return;
        }
        journal.Stop();
        WriteSlice(dir, Serialize(sub->get_name(), b, sel, sel.Of(b), finished, e.failures));
        std::cerr << "run the others with --missing-of " << dir.string()
                  << " --out DIR2, then etsdre merge both folders\n";
      });
      // A run that returns has written its outputs: the journal's files go. One that throws
      // (failed jobs, a signal, an error) leaves them for merge to resume from.
      bool returned = false;
      int code = 0;
      if (LaunchedByMpi()) {
        code = RunUnderMpi(sub, action, &returned);
      } else {
        code = action();
        returned = true;
      }
      if (returned) journal.Discard();
      return code;
    }
    g_slicing = true;
    if (LaunchedByMpi())
      throw InputError(
          "--shard/--indices/--missing-of: give either a slice (a job array) or an "
          "MPI launcher, not both");
    ShardEngine engine(command, sel);
    SetBatchEngine(&engine);
    try {
      action();
    } catch (const ShardComplete&) {
      SetBatchEngine(nullptr);
      const auto dir = ResolveOutDir(OutOption(sub), command);
      const SliceData& d = engine.slice();
      WriteSlice(dir, d);
      const std::string batch = d.header.at("batch");
      std::cout << command << ": "
                << (sel.listed()
                        ? "jobs " + IndexRanges(d.expected)
                        : "slice " + std::to_string(sel.shard) + "/" + std::to_string(sel.shards))
                << " of " << batch << ": " << d.held.size() << " of "
                << d.header.at("batch_size").get<int>() << " jobs in "
                << (dir / "shard.json").string() << "; combine the slices with etsdre merge\n";
      if (!d.failed.empty()) throw VerdictError(BatchError(batch, d.failed).what());
      return kExitOk;
    } catch (...) {
      SetBatchEngine(nullptr);
      throw;
    }
    SetBatchEngine(nullptr);
    throw InputError("--shard: the command finished without a batch to slice (" + command +
                     " with these options runs no independent runs)");
  };
}

static int MergeSlicesHere(const std::vector<std::string>& dirs, const std::string& out,
                           bool force);

int MergeSlices(const std::vector<std::string>& dirs, const std::string& out, bool force) {
  // Under an MPI launcher every rank reads the slices; only rank 0 reports what is wrong.
  const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
  if (!rank) rank = std::getenv("PMI_RANK");
  if (!rank) rank = std::getenv("PMIX_RANK");
  if (LaunchedByMpi() && rank && std::string(rank) != "0") try {
      return MergeSlicesHere(dirs, out, force);
    } catch (const InputError&) {
      return kExitBadInput;
    }
  return MergeSlicesHere(dirs, out, force);
}

static int MergeSlicesHere(const std::vector<std::string>& dirs, const std::string& out,
                           bool force) {
  MergedSlices m;
  struct Slice {
    std::string dir;
    nlohmann::json j;
    int shard = 0, shards = 0;
    bool complete = false;
  };
  std::vector<Slice> slices;
  for (const std::string& d : dirs) slices.push_back({d, ReadManifest(d)});
  if (slices.empty()) throw InputError("merge: expected at least one folder");
  const nlohmann::json& first = slices.front().j;
  try {
    m.command = first.at("command").get<std::string>();
    m.batch = first.at("batch").get<std::string>();
    m.context = first.at("context").get<std::string>();
    m.batch_size = first.at("batch_size").get<int>();
    m.arguments = first.at("arguments").get<std::vector<std::string>>();
    m.cwd = first.at("cwd").get<std::string>();
  } catch (const std::exception& e) {
    throw InputError(slices.front().dir + "/shard.json: " + e.what());
  }
  std::map<std::pair<int, int>, std::string> by_slice;  // (i, N) of a --shard slice -> folder
  for (Slice& s : slices) {
    const std::string where = s.dir + "/shard.json";
    for (const char* key :
         {"command", "arguments", "cwd", "context", "batch", "batch_size", "etsdre_version"})
      if (!s.j.contains(key) || s.j.at(key) != first.at(key))
        throw InputError(where + ": key '" + key + "': differs from " + slices.front().dir +
                         "/shard.json (slices of different runs do not merge)");
    s.shard = s.j.value("shard", -1);
    s.shards = s.j.value("shards", -1);
    s.complete = s.j.value("complete", false);
    if (s.shards < 0 || s.shard < 0 || s.shard > s.shards || (s.shards > 0 && s.shard < 1))
      throw InputError(where +
                       ": keys 'shard', 'shards': expected 1 <= shard <= shards, or 0 "
                       "and 0 for listed jobs");
    if (s.shards > 0) {
      const auto key = std::make_pair(s.shard, s.shards);
      if (by_slice.count(key))
        throw InputError("merge: slice " + std::to_string(s.shard) + "/" +
                         std::to_string(s.shards) + " given twice: " + by_slice[key] + " and " +
                         s.dir);
      by_slice[key] = s.dir;
    }
  }
  // Each folder's jobs: the records of its shard.bin up to the size its manifest records (a
  // partial result's shard.bin may hold more, appended after the manifest was written).
  std::map<int, std::string> holder;  // job index -> folder
  for (const Slice& s : slices) {
    const std::vector<int> allowed = s.shards > 0 ? SliceIndices(m.batch_size, s.shard, s.shards)
                                                  : s.j.value("indices", std::vector<int>{});
    ReadRecords(s.dir, s.j, "shard.bin", m.batch, m.batch_size, allowed, s.complete, m.bins, holder,
                m.slots);
  }
  // The batches after the shardable one that an interrupted run kept (its "later" entries).
  std::vector<std::map<int, std::string>> later_holder;
  for (const Slice& s : slices) {
    const nlohmann::json later = s.j.value("later", nlohmann::json::array());
    const std::string where = s.dir + "/shard.json";
    if (!later.is_array()) throw InputError(where + ": key 'later': expected an array");
    for (size_t k = 0; k < later.size(); ++k) {
      const nlohmann::json& e = later[k];
      std::string name, file;
      int size = 0;
      try {
        name = e.at("batch").get<std::string>();
        size = e.at("batch_size").get<int>();
        file = e.at("file").get<std::string>();
      } catch (const std::exception& x) {
        throw InputError(where + ": key 'later' entry " + std::to_string(k + 1) + ": " + x.what());
      }
      if (file != "batch-" + std::to_string(k + 1) + ".bin" || size < 0)
        throw InputError(where + ": key 'later' entry " + std::to_string(k + 1) +
                         ": expected file 'batch-" + std::to_string(k + 1) +
                         ".bin' and a batch_size >= 0");
      if (k == m.later.size()) {
        m.later.push_back({name, size, {}});
        later_holder.emplace_back();
      }
      if (m.later[k].name != name || m.later[k].size != size)
        throw InputError(where + ": key 'later' entry " + std::to_string(k + 1) + ": batch '" +
                         name + "' of " + std::to_string(size) + " jobs, another folder holds '" +
                         m.later[k].name + "' of " + std::to_string(m.later[k].size) +
                         " (folders of different runs do not merge)");
      std::vector<int> all(static_cast<size_t>(size));
      std::iota(all.begin(), all.end(), 0);
      ReadRecords(s.dir, e, file, name, size, all, e.value("complete", false), m.bins,
                  later_holder[k], m.later[k].slots);
    }
  }
  std::vector<int> missing;
  for (int i = 0; i < m.batch_size; ++i)
    if (!holder.count(i)) missing.push_back(i);
  if (!missing.empty()) {
    // Complete --shard slices of one N: name the slice that is not there.
    const int n = slices.front().shards;
    bool plain = n > 1;
    for (const Slice& s : slices) plain = plain && s.complete && s.shards == n;
    if (plain)
      for (int k = 1; k <= n; ++k)
        if (!by_slice.count({k, n})) {
          const std::vector<int> idx = SliceIndices(m.batch_size, k, n);
          std::string list;
          for (size_t q = 0; q < idx.size() && q < 5; ++q)
            list += (q ? ", " : "") + std::to_string(idx[q]);
          if (idx.size() > 5) list += ", ...";
          throw InputError("merge: slice " + std::to_string(k) + "/" + std::to_string(n) +
                           " is missing (run indices " + list + " of " + m.batch + "): run " +
                           m.command + " --shard " + std::to_string(k) + "/" + std::to_string(n) +
                           " and give its folder");
        }
    std::string partial;
    for (const Slice& s : slices)
      if (!s.complete)
        partial +=
            (partial.empty() ? "" : ", ") + s.dir + " (" + s.j.value("state", "partial") + ")";
    throw InputError("merge: " + std::to_string(missing.size()) + " job(s) of " + m.batch +
                     " in none of the folders: " + IndexRanges(missing) +
                     (partial.empty() ? "" : "; partial: " + partial) + "; run them with " +
                     m.command + " --indices " + IndexRanges(missing, 1000000) +
                     " (or --missing-of a partial folder) and give that folder too");
  }
  // Run the command again, from the folder it ran in, with --out D.
  const std::string out_abs = std::filesystem::absolute(out).string();
  std::error_code ec;
  std::filesystem::current_path(m.cwd, ec);
  if (ec) throw InputError("merge: cannot enter the slices' working folder '" + m.cwd + "'");
  CLI::App app{"etsdre"};
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, Action>> actions;
  for (Registrar reg : RegisteredSubcommands()) {
    const size_t before = app.get_subcommands({}).size();
    Action a = reg(app);
    actions.emplace_back(app.get_subcommands({})[before], std::move(a));
  }
  std::vector<std::string> args = m.arguments;
  args.push_back("--out");
  args.push_back(out_abs);
  if (force) args.push_back("--force");
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments last first
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    throw InputError("merge: the slices' command line does not parse: " + std::string(e.what()));
  }
  MergeEngine engine(m);
  g_merge = &engine;
  g_merged = &m;
  for (auto& [sub, action] : actions)
    if (sub->parsed()) {
      const int code = action();
      g_merge = nullptr;
      g_merged = nullptr;
      return code;
    }
  throw InputError("merge: the slices' command '" + m.command + "' is not a subcommand");
}

}  // namespace etsdre::cli
