#include "reproduce_output.h"

#include <mutex>
#include <sstream>

#include "cli_common.h"
#include "etsdre/synthesis/common/parallel.h"
#include "gnuplot.h"
#include "montecarlo_output.h"
#include "run_output.h"

namespace etsdre::cli {
namespace {

using paper::DesignRun;
using paper::PaperReproduction;

/// 1-based column of `name` in the trajectory (0 when absent), as text for a gnuplot argument.
std::string TrajectoryColumn(const RunResult& r, const std::string& name) {
  for (size_t i = 0; i < r.columns.size(); ++i)
    if (r.columns[i] == name) return std::to_string(i + 1);
  return "0";
}

/// The paper's number for a design as CSV text, empty when the paper prints none.
template <typename Field>
std::string PaperCell(const PaperReproduction& r, const DesignRun& d, Field field) {
  const paper::PaperTable3Row* p = d.periodic ? nullptr : r.paper.Table3Row(d.sigma);
  return p ? Csv(p->*field) : "";
}

/// Collects warnings from workers.
class Warnings {
 public:
  void Add(const std::string& w) {
    std::lock_guard<std::mutex> lock(mu_);
    list_.push_back(w);
  }
  std::vector<std::string> Take() { return std::move(list_); }

 private:
  std::mutex mu_;
  std::vector<std::string> list_;
};

/// Fig. 7 (and the same reference under another design): tracking.png in the run folder by the
/// shipped script (apps/plots/fig7_tracking.gp).
void WriteFig7Plot(const std::filesystem::path& folder, const DesignRun& d, Warnings& warnings) {
  const std::string title =
      d.scenario.resolved["name"].as<std::string>() + ": tracked states and reference";
  std::string err;
  if (!RunGnuplotScript(folder, FindDataFile("plots/fig7_tracking.gp"),
                        {"tracking.png", "trajectory.csv", title, TrajectoryColumn(d.result, "z"),
                         TrajectoryColumn(d.result, "ref_z")},
                        &err))
    warnings.Add(err);
}

/// One run folder per design (table3/*, fig7/), written side by side.
void WriteRunFolders(const std::filesystem::path& dir, const PaperReproduction& r, int threads,
                     Warnings& warnings) {
  std::vector<const DesignRun*> runs;
  for (const DesignRun& d : r.table3.rows) runs.push_back(&d);
  runs.push_back(&r.fig7);
  const DesignRun* fig7_packet = nullptr;
  if (r.beyond.ran()) {
    for (const paper::BeyondRow& b : r.beyond.rows) runs.push_back(&b.run);
    runs.push_back(&r.beyond.fig7_periodic);
    fig7_packet = &r.beyond.Row(paper::BeyondThePaper::kFig7Packet).run;
  }
  ParallelFor(static_cast<int>(runs.size()), threads, [&](int i) {
    const DesignRun& d = *runs[i];
    const bool fig7 = &d == &r.fig7 || &d == fig7_packet;
    const std::filesystem::path folder = dir / d.folder;
    std::filesystem::create_directories(folder);
    std::string err;
    if (!WriteRunOutputs(folder, d.scenario, d.loop, d.result, &err, {.tracking = !fig7}))
      warnings.Add(err);
    if (fig7) WriteFig7Plot(folder, d, warnings);
  });
}

/// Figs. 3-5 from the Table III runs, by the shipped scripts (apps/plots).
void WriteFigures(const std::filesystem::path& dir, const PaperReproduction& r,
                  Warnings& warnings) {
  const paper::Table3& t = r.table3;
  const auto traj = [](const DesignRun& d) { return d.folder + "/trajectory.csv"; };
  const DesignRun& s1 = t.Row("sigma = 1");
  const DesignRun& base = t.Base();
  const RunResult& r1 = s1.result;
  const std::vector<std::pair<std::string, std::vector<std::string>>> figures = {
      {"fig3_depth",
       {"fig3_depth.png", traj(s1), traj(base), traj(t.Periodic()), TrajectoryColumn(r1, "z"),
        TrajectoryColumn(r1, "ref_z")}},
      {"fig4_fin",
       {"fig4_fin.png", traj(s1), traj(base), TrajectoryColumn(r1, "applied_fin_angle")}},
      {"fig5_eta", {"fig5_eta.png", base.folder + "/samples.csv"}},
  };
  for (const auto& [name, args] : figures) {
    std::string err;
    if (!RunGnuplotScript(dir, FindDataFile("plots/" + name + ".gp"), args, &err))
      warnings.Add(err);
  }
}

/// beyond/depth.png: rov-generator against the paper-form periodic SDRE, transmissions marked
/// (apps/plots/beyond_depth.gp).
void WriteBeyondFigure(const std::filesystem::path& dir, const PaperReproduction& r,
                       Warnings& warnings) {
  const DesignRun& g = r.beyond.Row(paper::BeyondThePaper::kGenerator).run;
  const DesignRun& p = r.table3.Periodic();
  // Paths relative to the output folder, where gnuplot runs.
  const std::vector<std::string> args = {"beyond/depth.png",
                                         g.folder + "/trajectory.csv",
                                         p.folder + "/trajectory.csv",
                                         g.folder + "/samples.csv",
                                         p.folder + "/samples.csv",
                                         TrajectoryColumn(g.result, "z"),
                                         TrajectoryColumn(g.result, "ref_z")};
  std::string err;
  if (!RunGnuplotScript(dir, FindDataFile("plots/beyond_depth.gp"), args, &err)) warnings.Add(err);
}

void WriteStudy(const std::filesystem::path& dir, const DesignRun& base,
                const paper::MonteCarloStudy& s, Warnings& warnings) {
  std::filesystem::create_directories(dir);
  std::string err;
  WriteMonteCarloOutputs(dir, base.scenario, base.loop, base.result, s.runs, s.options, &err);
  if (!err.empty()) warnings.Add(err);
}

}  // namespace

std::string PaperCoordinatesCsv(const paper::GammaFinding& g) {
  std::ostringstream os;
  os << "gamma,status,min_eig_P,max_real_closed_loop,residual_rel,message\n";
  for (const auto& c : g.paper_coordinates)
    os << Csv(c.gamma) << "," << ToString(c.summary.status) << "," << Csv(c.summary.min_eig_P)
       << "," << Csv(c.summary.max_real_closed_loop) << "," << Csv(c.summary.residual_rel) << ",\""
       << c.summary.message << "\"\n";
  return os.str();
}

std::string GammaSweepCsv(const paper::GammaFinding& g) {
  std::ostringstream os;
  os << "gamma,status,cost,mse,max_abs_fin_deg,infeasible_samples\n";
  for (const auto& w : g.sweep)
    os << w.gamma << "," << w.status << "," << Csv(w.cost) << "," << Csv(w.mse) << ","
       << Csv(w.max_fin_deg) << "," << w.infeasible << "\n";
  return os.str();
}

std::string Table3Csv(const PaperReproduction& r) {
  std::ostringstream os;
  os << "design,sigma,samples,transmissions,reduction_percent,cost,cost_u,mse,max_abs_fin_deg,"
        "infeasible_samples,status,paper_reduction_percent,paper_cost\n";
  for (const DesignRun& d : r.table3.rows) {
    const RunResult& x = d.result;
    os << (d.periodic ? "periodic" : "event") << "," << (d.periodic ? "" : Csv(d.sigma)) << ","
       << x.samples << "," << x.transmissions << "," << Csv(x.reduction_percent) << ","
       << Csv(x.cost) << "," << Csv(x.cost_u) << "," << Csv(x.mse) << "," << Csv(d.MaxFinDegrees())
       << "," << x.infeasible.size() << "," << x.status << ","
       << PaperCell(r, d, &paper::PaperTable3Row::reduction_percent) << ","
       << PaperCell(r, d, &paper::PaperTable3Row::cost) << "\n";
  }
  return os.str();
}

std::string BeyondCsv(const PaperReproduction& r) {
  std::ostringstream os;
  os << "design,folder,hold,samples,messages,message_size,payload,fewer_messages_percent,cost,"
        "cost_periodic,cost_ratio,settled_mean_abs_error,settled_transmitted,settled_samples,"
        "status\n";
  for (const paper::BeyondRow& b : r.beyond.rows) {
    const RunResult& x = b.run.result;
    const bool settled = b.settled.samples > 0;
    os << "\"" << b.run.name << "\"," << b.run.folder << "," << b.hold << "," << x.samples << ","
       << x.messages() << "," << x.message_size << "," << x.payload() << ","
       << Csv(b.FewerMessagesPercent()) << "," << Csv(x.cost) << "," << Csv(b.cost_periodic) << ","
       << Csv(b.CostRatio()) << "," << (settled ? Csv(b.settled.mean_abs_error) : std::string())
       << "," << (settled ? std::to_string(b.settled.transmitted) : std::string()) << ","
       << (settled ? std::to_string(b.settled.samples) : std::string()) << "," << x.status << "\n";
  }
  return os.str();
}

std::vector<std::string> WriteReproduceFiles(const std::filesystem::path& dir,
                                             const PaperReproduction& r, int threads) {
  Warnings warnings;
  std::filesystem::create_directories(dir / "table3");  // the shared parents, before the workers
  if (r.beyond.ran()) std::filesystem::create_directories(dir / "beyond");
  WriteRunFolders(dir, r, threads, warnings);
  std::filesystem::create_directories(dir / "gamma");
  WriteFileAtomic(dir / "gamma" / "paper_coordinates_x0.csv", PaperCoordinatesCsv(r.gamma));
  WriteFileAtomic(dir / "gamma" / "gamma_sweep.csv", GammaSweepCsv(r.gamma));
  WriteFigures(dir, r, warnings);
  WriteStudy(dir / "fig6", r.table3.Base(), r.fig6, warnings);
  WriteStudy(dir / "fig6_coupled", r.table3.Base(), r.fig6_coupled, warnings);
  WriteFileAtomic(dir / "table3" / "table3.csv", Table3Csv(r));
  if (r.beyond.ran()) {
    WriteBeyondFigure(dir, r, warnings);
    WriteFileAtomic(dir / "beyond" / "beyond.csv", BeyondCsv(r));
  }
  return warnings.Take();
}

}  // namespace etsdre::cli
