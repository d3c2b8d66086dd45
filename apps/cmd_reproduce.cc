// `etsdre reproduce-paper --out DIR`: every table and figure of the paper, plus report.md.
//
// ReproducePaper (benchmarks/paper/reproduce.h) runs the shipped scenarios
// (scenarios/rov-paper.yaml, rov-fig7.yaml, and rov-generator, rov-packet,
// rov-generator-settled, rov-offset-free, rov-fig7-packet for "Beyond the paper") against the
// paper's printed numbers (benchmarks/paper/paper_values.yaml); the writers of reproduce_output.h
// put into DIR:
//   gamma/      the gamma finding: (8) at X(0) in the paper's own 9-state coordinates for the
//               printed gamma = 1 and for 2 and 5, gamma*(X0), gamma* along a run, a gamma sweep
//   table3/     sigma = 1, 0.9, 0.5, 0.35 and the periodic SDRE baseline, one run folder each
//   fig3_depth.png, fig4_fin.png, fig5_eta.png   (from the table3 runs, apps/plots/*.gp)
//   fig6/       the Monte Carlo (100 seeded plants, +-50 %, sigma = 0.35, both cores)
//   fig7/       steps and damped sinusoids
//   beyond/     "Beyond the paper": the offset-free designs with model-based holds (generator,
//               packet, generator_settled, offset_free_zoh, fig7_packet, fig7_periodic run
//               folders), beyond.csv, depth.png; the zoh bound of the offset-free design
//   report.md   every number the paper states beside ours, with the reading and deviations
#include <chrono>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.h"
#include "output_files.h"
#include "reproduce_output.h"

namespace etsdre::cli {
namespace {

/// Seconds since `start`, as " (12.34 s)".
std::string Elapsed(std::chrono::steady_clock::time_point start) {
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream os;
  os << " (" << std::fixed << std::setprecision(2) << s << " s)";
  return os.str();
}

/// Stage messages on stderr; Monte Carlo progress through `reporter`.
paper::ReproduceProgressFn Progress(std::chrono::steady_clock::time_point start,
                                    ProgressReporter* reporter) {
  return [start, reporter](const paper::ReproduceProgress& p) {
    if (p.stage.rfind("Monte Carlo", 0) == 0) {
      reporter->Update(p.stage, p.done, p.total);
    } else {
      std::cerr << "reproduce-paper: " << p.stage << " done" << Elapsed(start) << "\n";
    }
  };
}

/// ReproducePaper with the command line's error contract (bad input 2, verdict 3).
paper::PaperReproduction Reproduce(const paper::ReproduceOptions& o,
                                   const paper::ReproduceProgressFn& progress) {
  try {
    return paper::ReproducePaper(o, progress);
  } catch (const ScenarioError&) {
    throw;
  } catch (const paper::PaperValuesError& e) {
    throw InputError(e.what());
  } catch (const std::runtime_error& e) {
    throw VerdictError(e.what());
  }
}

}  // namespace

Action RegisterReproduce(CLI::App& app) {
  auto* sub = app.add_subcommand("reproduce-paper",
                                 "Every table and figure of the paper (ROV depth control) with a "
                                 "report comparing each number");
  struct Opts {
    std::string out;
    paper::ReproduceOptions run;
    bool progress = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--out", o->out, "Output folder (default ./etsdre-out/reproduce-paper-<time>/)");
  AddForceFlag(sub);
  AddProgressFlag(sub, &o->progress);
  sub->add_option("--runs", o->run.runs, "Monte Carlo runs for Fig. 6")
      ->check(IntegerIn(1, kMaxRuns))
      ->capture_default_str();
  sub->add_option("--seed", o->run.seed, "Monte Carlo base seed")
      ->check(Uint64())
      ->capture_default_str();
  sub->add_option("--threads", o->run.threads, "Worker threads (0: all cores)")
      ->check(IntegerIn(0, kMaxThreads))
      ->capture_default_str();
  return [o]() -> int {
    const auto start = std::chrono::steady_clock::now();
    const auto dir = ResolveOutDir(o->out, "reproduce-paper");
    paper::ReproduceOptions run = o->run;
    run.paper_scenario = FindDataFile("scenarios/rov-paper.yaml");
    run.fig7_scenario = FindDataFile("scenarios/rov-fig7.yaml");
    run.paper_values = FindDataFile("benchmarks/paper/paper_values.yaml");
    run.generator_scenario = FindDataFile("scenarios/rov-generator.yaml");
    run.packet_scenario = FindDataFile("scenarios/rov-packet.yaml");
    run.generator_settled_scenario = FindDataFile("scenarios/rov-generator-settled.yaml");
    run.offset_free_scenario = FindDataFile("scenarios/rov-offset-free.yaml");
    run.fig7_packet_scenario = FindDataFile("scenarios/rov-fig7-packet.yaml");
    std::cerr << "reproduce-paper: writing into " << dir.string() << "\n";
    ProgressReporter progress("reproduce-paper", o->progress);
    const paper::PaperReproduction r = Reproduce(run, Progress(start, &progress));
    progress.Finish();
    for (const std::string& w : WriteReproduceFiles(dir, r, run.threads))
      std::cerr << "etsdre: warning: " << w << "\n";
    const ReportContext context{
        dir, run.seed, run.runs,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()};
    WriteFileAtomic(dir / "report.md", ReportMarkdown(r, context));
    std::cout << "reproduce-paper: report " << (dir / "report.md").string() << Elapsed(start)
              << "\n";
    return kExitOk;
  };
}

static const SubcommandRegistration kRegistration{30, &RegisterReproduce};

}  // namespace etsdre::cli
