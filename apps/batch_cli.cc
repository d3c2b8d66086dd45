#include "batch_cli.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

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
    if (x == "--shard" || x == "--out") {
      ++k;
      continue;
    }
    if (x.rfind("--shard=", 0) == 0 || x.rfind("--out=", 0) == 0 || x == "--force") continue;
    a.push_back(x);
  }
  return a;
}

std::string Cwd() {
  std::error_code ec;
  return std::filesystem::current_path(ec).string();
}

// A slice's contents, serialized while the batch's slots exist.
struct SliceData {
  std::string batch;
  int batch_size = 0;
  int shard = 1, shards = 1;
  std::vector<int> held;
  std::vector<JobFailure> failed;
  std::string bytes;  // per held job: its index, then its slot
};

SliceData Serialize(const Batch& b, int shard, int shards, const std::vector<int>& held,
                    const std::vector<JobFailure>& failed) {
  SliceData d{b.name, b.size, shard, shards, held, failed, {}};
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

// Writes OUT/shard.bin, then OUT/shard.json (the last file: a slice without it is unfinished).
void WriteSlice(const std::filesystem::path& dir, const std::string& command, const SliceData& d) {
  WriteFileAtomic(dir / "shard.bin", d.bytes);
  nlohmann::json j;
  j["format"] = kShardFormat;
  j["etsdre_version"] = ETSDRE_VERSION;
  j["command"] = command;
  j["arguments"] = ArgumentsForMerge();
  j["cwd"] = Cwd();
  j["context"] = g_context;
  j["shard"] = d.shard;
  j["shards"] = d.shards;
  j["batch"] = d.batch;
  j["batch_size"] = d.batch_size;
  j["rule"] = "the slice i/N holds the jobs j with j mod N = i - 1";
  j["complete"] = d.failed.empty();
  j["runs"] = d.held;
  nlohmann::json f = nlohmann::json::array();
  for (const JobFailure& x : d.failed) f.push_back({{"run", x.index}, {"message", x.message}});
  j["failed"] = f;
  j["bytes"] = d.bytes.size();
  WriteFileAtomic(dir / "shard.json", j.dump(1) + "\n");
}

std::vector<int> SliceIndices(int n, int shard, int shards) {
  std::vector<int> v;
  for (int i = shard - 1; i < n; i += shards) v.push_back(i);
  return v;
}

// --shard i/N: the batches before the shardable one run whole, the shardable one runs its slice.
class ShardEngine final : public BatchEngine {
 public:
  ShardEngine(int shard, int shards) : shard_(shard), shards_(shards) {}
  void Run(const Batch& b) override {
    if (!b.shardable) return local_.Run(b);
    const std::vector<int> mine = SliceIndices(b.size, shard_, shards_);
    const std::vector<JobFailure> failures = RunJobs(b, mine, b.threads, b.progress);
    std::vector<int> held;
    size_t k = 0;
    for (int i : mine)
      if (k < failures.size() && failures[k].index == i)
        ++k;
      else
        held.push_back(i);
    slice_ = Serialize(b, shard_, shards_, held, failures);
    throw ShardComplete{};
  }
  std::string description() const override { return "shard"; }
  const SliceData& slice() const { return slice_; }

 private:
  int shard_, shards_;
  LocalBatchEngine local_;
  SliceData slice_;
};

// What merge read: the slots of the shardable batch, by job index.
struct MergedSlices {
  std::string command, batch, context;
  int batch_size = 0;
  std::vector<std::string> arguments;
  std::string cwd;
  std::vector<std::string> bins;  // the shard.bin contents (slots point into them)
  std::map<int, std::pair<const char*, size_t>> slots;
};

// etsdre merge: the shardable batch is read from the slices, the others run on threads.
class MergeEngine final : public BatchEngine {
 public:
  explicit MergeEngine(const MergedSlices& m) : m_(m) {}
  void Run(const Batch& b) override {
    if (!b.shardable || used_) return local_.Run(b);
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
  std::string description() const override { return "merge"; }
  bool used() const { return used_; }

 private:
  const MergedSlices& m_;
  LocalBatchEngine local_;
  bool used_ = false;
};

MergeEngine* g_merge = nullptr;
const MergedSlices* g_merged = nullptr;

std::string OutOption(CLI::App* sub) {
  auto* opt = sub->get_option_no_throw("--out");
  return opt && opt->count() > 0 ? opt->as<std::string>() : std::string();
}

// The exit status main.cc gives an exception (for the ranks that do not reach it).
int ExitStatusOf(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const InputError&) {
    return kExitBadInput;
  } catch (const VerdictError&) {
    return kExitVerdict;
  } catch (const std::invalid_argument&) {
    return kExitBadInput;
  } catch (const BatchError&) {
    return kExitVerdict;
  } catch (...) {
    return 1;
  }
}

int RunUnderMpi(CLI::App* sub, const Action& action) {
  if (!MpiBuilt())
    throw InputError(
        "started by an MPI launcher, but this etsdre was built without MPI: every rank would "
        "run the whole job and write the same files (rebuild with MPI found, or run one "
        "process)");
  MpiBatchEngine mpi;
  SetBatchEngine(&mpi);
  g_writes_outputs = mpi.writes_outputs();
  const int rank = mpi.rank();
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
    SetBatchEngine(nullptr);
    return code;
  } catch (...) {
    SetBatchEngine(nullptr);
    const std::exception_ptr e = std::current_exception();
    const int code = ExitStatusOf(e);
    if (rank == 0) throw;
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

}  // namespace

void RecordCommandLine(int argc, char** argv) { g_command_line.assign(argv + 1, argv + argc); }

bool WritesOutputs() { return g_writes_outputs; }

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
  auto shard = std::make_shared<std::string>();
  sub->add_option("--shard", *shard,
                  "Run slice i of N of the independent runs (jobs j with j mod N = i - 1) and "
                  "write a partial result (shard.json, shard.bin) for `etsdre merge`")
      ->type_name("I/N");
  // A batch whose jobs failed is a verdict (exit 3) naming them.
  action = [action]() -> int {
    try {
      return action();
    } catch (const BatchError& e) {
      throw VerdictError(e.what());
    }
  };
  return [sub, action, shard]() -> int {
    if (g_merge) {
      SetBatchEngine(g_merge);
      const int code = action();
      SetBatchEngine(nullptr);
      if (!g_merge->used())
        throw InputError("merge: the command finished without reaching batch '" + g_merged->batch +
                         "': the inputs changed since the slices ran");
      return code;
    }
    if (shard->empty()) {
      // The failures of a batch on threads or ranks leave the finished jobs as a partial result.
      SetBatchFailureHook(
          [sub](const Batch& b, const std::vector<int>& finished, const BatchError& e) {
            if (!b.shardable) return;
            const auto dir = ResolveOutDir(OutOption(sub), sub->get_name());
            WriteSlice(dir, sub->get_name(), Serialize(b, 1, 1, finished, e.failures));
            std::cerr << "etsdre: " << finished.size() << " of " << b.size << " jobs of " << b.name
                      << " finished; kept in " << (dir / "shard.json").string() << "\n";
          });
      if (LaunchedByMpi()) return RunUnderMpi(sub, action);
      return action();
    }
    if (LaunchedByMpi())
      throw InputError("--shard " + *shard +
                       ": give either --shard (a job array) or an MPI launcher, not both");
    const auto [i, n] = ParseShard(*shard);
    ShardEngine engine(i, n);
    SetBatchEngine(&engine);
    try {
      action();
    } catch (const ShardComplete&) {
      SetBatchEngine(nullptr);
      const auto dir = ResolveOutDir(OutOption(sub), sub->get_name());
      const SliceData& d = engine.slice();
      WriteSlice(dir, sub->get_name(), d);
      std::cout << sub->get_name() << ": slice " << i << "/" << n << " of " << d.batch << ": "
                << d.held.size() << " of " << d.batch_size << " jobs in "
                << (dir / "shard.json").string() << "; combine the slices with etsdre merge\n";
      if (!d.failed.empty()) throw VerdictError(BatchError(d.batch, d.failed).what());
      return kExitOk;
    }
    SetBatchEngine(nullptr);
    throw InputError("--shard: the command finished without a batch to slice (" + sub->get_name() +
                     " with these options runs no independent runs)");
  };
}

int MergeSlices(const std::vector<std::string>& dirs, const std::string& out, bool force) {
  MergedSlices m;
  std::map<int, std::string> by_shard;  // slice -> folder
  int shards = 0;
  struct Slice {
    std::string dir;
    nlohmann::json j;
  };
  std::vector<Slice> slices;
  for (const std::string& d : dirs) {
    const auto path = std::filesystem::path(d) / "shard.json";
    std::ifstream in(path);
    if (!in)
      throw InputError(d +
                       ": no shard.json (not the --out folder of a --shard run, or that slice "
                       "did not finish)");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      throw InputError(path.string() + ": not JSON: " + e.what());
    }
    if (!j.is_object() || j.value("format", "") != kShardFormat)
      throw InputError(path.string() + ": key 'format': expected \"" + kShardFormat + "\"");
    slices.push_back({d, j});
  }
  if (slices.empty()) throw InputError("merge: expected at least one folder");
  const nlohmann::json& first = slices.front().j;
  try {
    m.command = first.at("command").get<std::string>();
    m.batch = first.at("batch").get<std::string>();
    m.context = first.at("context").get<std::string>();
    m.batch_size = first.at("batch_size").get<int>();
    m.arguments = first.at("arguments").get<std::vector<std::string>>();
    m.cwd = first.at("cwd").get<std::string>();
    shards = first.at("shards").get<int>();
  } catch (const std::exception& e) {
    throw InputError(slices.front().dir + "/shard.json: " + e.what());
  }
  for (const Slice& s : slices) {
    const std::string where = s.dir + "/shard.json";
    for (const char* key : {"command", "arguments", "cwd", "context", "shards", "batch",
                            "batch_size", "etsdre_version"})
      if (!s.j.contains(key) || s.j.at(key) != first.at(key))
        throw InputError(where + ": key '" + key + "': differs from " + slices.front().dir +
                         "/shard.json (slices of different runs do not merge)");
    const int k = s.j.value("shard", 0);
    if (k < 1 || k > shards)
      throw InputError(where + ": key 'shard': expected 1.." + std::to_string(shards));
    if (by_shard.count(k))
      throw InputError("merge: slice " + std::to_string(k) + "/" + std::to_string(shards) +
                       " given twice: " + by_shard[k] + " and " + s.dir);
    by_shard[k] = s.dir;
    if (!s.j.value("complete", false)) {
      std::string failed;
      for (const auto& f : s.j.at("failed")) failed += " " + std::to_string(f.at("run").get<int>());
      throw InputError("merge: slice " + std::to_string(k) + "/" + std::to_string(shards) + " (" +
                       s.dir + ") is partial: runs" + failed +
                       " failed (see its shard.json); run that slice again");
    }
  }
  for (int k = 1; k <= shards; ++k)
    if (!by_shard.count(k)) {
      const std::vector<int> idx = SliceIndices(m.batch_size, k, shards);
      std::string list;
      for (size_t q = 0; q < idx.size() && q < 5; ++q)
        list += (q ? ", " : "") + std::to_string(idx[q]);
      if (idx.size() > 5) list += ", ...";
      throw InputError("merge: slice " + std::to_string(k) + "/" + std::to_string(shards) +
                       " is missing (run indices " + list + " of " + m.batch + "): run " +
                       m.command + " --shard " + std::to_string(k) + "/" + std::to_string(shards) +
                       " and give its folder");
    }
  m.bins.reserve(slices.size());
  for (const Slice& s : slices) {
    const auto path = std::filesystem::path(s.dir) / "shard.bin";
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    m.bins.push_back(ss.str());
    const std::string& bin = m.bins.back();
    if (!in || bin.size() != s.j.value("bytes", std::size_t{0}))
      throw InputError(path.string() + ": expected " + std::to_string(s.j.value("bytes", 0ul)) +
                       " bytes (the size shard.json records), found " + std::to_string(bin.size()));
    const std::vector<int> expected = SliceIndices(m.batch_size, s.j.at("shard"), shards);
    std::vector<int> got;
    ByteReader r(bin, path.string());
    while (!r.done()) {
      const int i = r.Take<int>();
      const auto n = r.Take<std::uint64_t>();
      if (n > r.remaining()) throw InputError(path.string() + ": truncated");
      const char* at = bin.data() + (bin.size() - r.remaining());
      m.slots[i] = {at, static_cast<size_t>(n)};
      r = ByteReader(at + n, r.remaining() - n, path.string());
      got.push_back(i);
    }
    if (got != expected)
      throw InputError(path.string() + ": holds other run indices than slice " +
                       std::to_string(s.j.at("shard").get<int>()) + "/" + std::to_string(shards) +
                       " (" + std::to_string(got.size()) + " of " +
                       std::to_string(expected.size()) + ")");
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
