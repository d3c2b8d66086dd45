#include "run_output.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "cli_common.h"
#include "gnuplot.h"

namespace etsdre::cli {

double RecordBytes(const RunResult& r, double rows) {
  const double samples = static_cast<double>(r.sample_time.size());
  const double per_sample =
      3 * sizeof(double) + sizeof(char) +
      sizeof(double) * static_cast<double>(r.candidates.rows() + r.disturbance_estimates.rows());
  const double per_row = sizeof(std::vector<double>) + sizeof(double) * r.columns.size();
  return samples * per_sample + rows * per_row + sizeof(RunResult);
}

BuiltLoop BuildLoopOrVerdict(const Scenario& s) {
  try {
    return BuildLoop(s);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw VerdictError(s.source + ": " + e.what());
  }
}

nlohmann::json YamlToJson(const YAML::Node& node) {
  using nlohmann::json;
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      json j = json::object();
      for (const auto& kv : node) j[kv.first.as<std::string>()] = YamlToJson(kv.second);
      return j;
    }
    case YAML::NodeType::Sequence: {
      json j = json::array();
      for (const auto& x : node) j.push_back(YamlToJson(x));
      return j;
    }
    case YAML::NodeType::Scalar: {
      const std::string s = node.as<std::string>();
      if (s == "true") return true;
      if (s == "false") return false;
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (end && *end == '\0' && !s.empty() && std::isfinite(v)) return v;
      return s;
    }
    default:
      return nullptr;
  }
}

nlohmann::json Number(double v) {
  if (std::isfinite(v)) return v;
  return nullptr;
}

std::string Csv(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

nlohmann::json SummaryJson(const Scenario& s, const BuiltLoop& b, const RunResult& r) {
  nlohmann::json j;
  j["status"] = ToString(r.status);
  j["message"] = r.message;
  j["model"] = b.design->name();
  j["samples"] = r.samples;
  j["transmissions"] = r.transmissions;
  j["reduction_percent"] = Number(r.reduction_percent);
  j["cost"] = Number(r.cost);
  j["cost_u"] = Number(r.cost_u);
  j["mse"] = Number(r.mse);
  j["t_end"] = Number(r.t_end);
  nlohmann::json maxin = nlohmann::json::array();
  for (double v : r.max_abs_input) maxin.push_back(Number(v));
  j["max_abs_input"] = maxin;
  if (b.design->name() == "rov" && !r.max_abs_input.empty())
    j["max_abs_fin_deg"] = Number(r.max_abs_input[0] * 180.0 / M_PI);
  j["gamma_used"] = Number(b.gamma);
  j["gamma_auto"] = b.gamma_auto;
  j["gamma_star_initial"] = Number(b.gamma_star_initial);
  j["gamma_max_used"] = Number(r.gamma_max_used);
  j["gamma_star_max"] = Number(r.gamma_star_max);
  j["infeasible_samples"] = r.infeasible.size();
  nlohmann::json inf = nlohmann::json::array();
  for (const InfeasibleSample& x : r.infeasible)
    inf.push_back({{"t", x.t},
                   {"status", ToString(x.status)},
                   {"action", ToString(x.action)},
                   {"gamma", Number(x.gamma)}});
  j["infeasible"] = inf;
  // Only when on: the summaries of `none` runs (the golden paper outputs) stay as they were.
  if (s.spec.controller.offset_free != "none") j["offset_free"] = s.spec.controller.offset_free;
  // Likewise only with a model-based hold (under zoh: messages = transmissions, payload = m each).
  if (b.spec.controller.hold != HoldKind::kZoh) {
    j["hold"] = ToString(b.spec.controller.hold);
    j["messages"] = r.messages();
    j["message_size"] = r.message_size;
    j["payload"] = r.payload();
  }
  j["tracked_at_end"] = r.tracked_at_end;
  j["max_tracking_error_last_window"] = Number(r.max_tracking_error_window);
  j["seconds"] = r.seconds;
  j["rhs_evaluations"] = r.rhs_evaluations;
  j["scenario"] = YamlToJson(s.resolved);
  return j;
}

std::string TrajectoryCsv(const RunResult& r) {
  std::ostringstream os;
  for (size_t i = 0; i < r.columns.size(); ++i) os << (i ? "," : "") << r.columns[i];
  os << "\n";
  for (const auto& row : r.rows) {
    for (size_t i = 0; i < row.size(); ++i) os << (i ? "," : "") << Csv(row[i]);
    os << "\n";
  }
  return os.str();
}

std::string SamplesCsv(const RunResult& r) {
  std::ostringstream os;
  os << "t,eta,transmitted";
  for (int j = 0; j < r.candidates.rows(); ++j) os << ",candidate_" << j;
  os << ",gamma_star";
  const Eigen::MatrixXd& dh = r.disturbance_estimates;  // rows only with offset_free
  for (int k = 0; k < dh.rows(); ++k) os << ",d_hat_" << k;
  const Eigen::MatrixXd& qi = r.integrator_states;  // rows only with offset_free: integral
  for (const std::string& name : r.integrator_names) os << ",integral_" << name;
  const bool rule = !r.trigger_records.empty();  // trigger_rule other than static
  if (rule) os << ",trigger_decrease,trigger_nu,trigger_v,trigger_v_held,trigger_v_candidate";
  os << "\n";
  for (size_t i = 0; i < r.sample_time.size(); ++i) {
    os << Csv(r.sample_time[i]) << "," << Csv(r.eta[i]) << "," << int(r.transmitted[i]);
    for (int j = 0; j < r.candidates.rows(); ++j) os << "," << Csv(r.candidates(j, i));
    os << "," << (std::isfinite(r.gamma_star[i]) ? Csv(r.gamma_star[i]) : "nan");
    for (int k = 0; k < dh.rows(); ++k) os << "," << Csv(dh(k, i));
    for (int k = 0; k < qi.rows(); ++k) os << "," << Csv(qi(k, i));
    if (rule) {
      const TriggerRecord& tr = r.trigger_records[i];
      for (double v : {tr.decrease, tr.nu, tr.v, tr.v_held, tr.v_candidate})
        os << "," << (std::isfinite(v) ? Csv(v) : "nan");
    }
    os << "\n";
  }
  return os.str();
}

namespace {

int Column(const RunResult& r, const std::string& name) {
  for (size_t i = 0; i < r.columns.size(); ++i)
    if (r.columns[i] == name) return static_cast<int>(i) + 1;  // gnuplot is 1-based
  return -1;
}

}  // namespace

bool WriteRunOutputs(const std::filesystem::path& dir, const Scenario& s, const BuiltLoop& b,
                     const RunResult& r, std::string* plot_error,
                     const RunPlotOptions& plots_wanted) {
  WriteFileAtomic(dir / "trajectory.csv", TrajectoryCsv(r));
  WriteFileAtomic(dir / "samples.csv", SamplesCsv(r));
  bool ok = true;
  if (!r.rows.empty()) {
    const Model& m = *b.design;
    const bool rov = m.name() == "rov";
    const std::string head =
        "set terminal pngcairo size 900,500 enhanced font 'Sans,10'\n"
        "set datafile separator ','\nset key outside right top\nset grid\n"
        "set xlabel 't [s]'\n";
    // Tracked states and their references.
    std::ostringstream track;
    track << head << "set output outfile\n";
    track << "set title "
          << GnuplotQuote(s.resolved["name"].as<std::string>() + ": tracked states and reference")
          << " noenhanced\n";
    if (rov) track << "set ylabel 'depth z [m]'\n";
    std::string plots;
    for (size_t i = 0; i < r.columns.size(); ++i) {
      const std::string& c = r.columns[i];
      if (c.rfind("ref_", 0) == 0) {
        const std::string st = c.substr(4);
        const int sc = Column(r, st) > 0 ? Column(r, st) : Column(r, "actuator_" + st);
        if (sc > 0)
          plots += std::string(plots.empty() ? "plot " : ", ") +
                   "'trajectory.csv' using 1:" + std::to_string(sc) +
                   " skip 1 with lines lw 2 title " + GnuplotQuote(st) +
                   " noenhanced, '' using 1:" + std::to_string(i + 1) +
                   " skip 1 with lines dt 2 lw 2 title " + GnuplotQuote(st + " reference") +
                   " noenhanced";
      }
    }
    if (plots_wanted.tracking && !plots.empty()) {
      track << plots << "\n";
      ok = RunGnuplot(dir, "tracking", track.str(), plot_error) && ok;
    }
    // Applied inputs (degrees for the ROV's fin).
    std::ostringstream in;
    in << head << "set output outfile\nset title 'applied input'\n";
    in << (rov ? "set ylabel 'fin angle [deg]'\n" : "set ylabel 'input'\n");
    std::string ip;
    for (size_t i = 0; i < r.columns.size(); ++i)
      if (r.columns[i].rfind("applied_", 0) == 0)
        ip += std::string(ip.empty() ? "plot " : ", ") + "'trajectory.csv' using 1:($" +
              std::to_string(i + 1) + (rov ? "*180/pi" : "") + ") skip 1 with lines lw 2 title " +
              GnuplotQuote(r.columns[i].substr(8)) + " noenhanced";
    if (!ip.empty()) {
      in << ip << "\n";
      ok = RunGnuplot(dir, "input", in.str(), plot_error) && ok;
    }
    // eta at the samples with the transmission instants.
    std::ostringstream eta;
    eta << head
        << "set output outfile\nset title 'trigger condition eta (11) at the samples; "
           "transmissions marked'\n"
        << "set ylabel 'eta'\nset style fill solid\n"
        << "plot 'samples.csv' using 1:2 skip 1 with linespoints pt 7 ps 0.4 title 'eta', "
        << "'' using 1:($3 > 0 ? $2 : 1/0) skip 1 with points pt 6 ps 1.2 lc rgb 'red' title "
           "'transmitted'\n";
    ok = RunGnuplot(dir, "eta", eta.str(), plot_error) && ok;
  }
  nlohmann::json j = SummaryJson(s, b, r);
  if (!ok && plot_error) j["plot_error"] = *plot_error;
  WriteFileAtomic(dir / "summary.json", j.dump(2) + "\n");
  return ok;
}

}  // namespace etsdre::cli
