#include "run_output.h"

#include <algorithm>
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
  // Only with packet_plan: stops, so that the summaries of `sdre` runs stay as they were.
  if (b.spec.controller.packet_plan == PacketPlan::kStops) j["stops_plans"] = r.stops_plans;
  // Only with input_gain_estimate: scalar: theta_hat at the last sample, and its range.
  if (!r.input_gain_estimates.empty()) {
    const auto [lo, hi] =
        std::minmax_element(r.input_gain_estimates.begin(), r.input_gain_estimates.end());
    j["input_gain_estimate"] = Number(r.input_gain_estimates.back());
    j["input_gain_estimate_range"] = {Number(*lo), Number(*hi)};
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
  const bool theta = !r.input_gain_estimates.empty();  // input_gain_estimate: scalar
  if (theta) os << ",theta_hat";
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
    if (theta) os << "," << Csv(r.input_gain_estimates[i]);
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

/// One plotted trajectory column: its 1-based column, name and unit as shown.
struct Channel {
  int column = -1;
  std::string name;
  PlotUnit unit;
  /// gnuplot's `using` expression of the column in display units.
  std::string Using() const {
    return "($" + std::to_string(column) + (unit.scale == 1 ? "" : "*" + Csv(unit.scale)) + ")";
  }
};

/// `name [unit]` as a quoted, noenhanced gnuplot string.
std::string Label(const std::string& name, const PlotUnit& u) {
  return GnuplotQuote(WithUnit(name, u.unit)) + " noenhanced";
}

/// A multiplot of one panel per channel: height grows with the panels.
std::string PanelHead(size_t panels, const std::string& title) {
  const int h = std::max(500, 200 * static_cast<int>(panels));
  return GnuplotTerminal(900, h) +
         "set datafile separator ','\nset key outside right top\nset grid\nset output outfile\n" +
         (panels > 1 ? "set multiplot layout " + std::to_string(panels) + ",1 title " +
                           GnuplotQuote(title) + " noenhanced\nset lmargin 12\nset rmargin 28\n"
                     : "set title " + GnuplotQuote(title) + " noenhanced\nset lmargin 12\n");
}

std::string PanelTail(size_t panels) { return panels > 1 ? "unset multiplot\n" : ""; }

/// v with 4 significant digits, for notes on a plot.
std::string Short(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

/// The lower panel of eta.png under the predictive rule: what it decides on at each sample, V_h
/// (V_e at t_i + T under the held plan) against its threshold
///   V_e,i + sigma (V_c - V_e,i) + eps T e^{-2 alpha t_i}
/// (TriggerRecord::v_threshold; T the rule's horizon or the spacing of the last two samples), on a
/// log axis; a sample transmits when V_h is above it (or nothing was predicted: the first sample).
/// The values (samples.csv trigger_v, trigger_v_held, trigger_v_candidate) are in a datablock.
std::string PredictivePanel(const BuiltLoop& b, const RunResult& r) {
  const ControllerOptions& c = b.spec.controller;
  const TriggerRuleOptions& rule = c.trigger_rule;
  std::ostringstream data;
  int rows = 0;
  for (size_t i = 0; i < r.trigger_records.size() && i < r.sample_time.size(); ++i) {
    const TriggerRecord& t = r.trigger_records[i];
    const double ti = r.sample_time[i];
    const double bound = t.v_threshold;  // as the rule compared it (event_trigger.cc)
    // Log axis: only positive, finite predictions are drawn.
    if (!(t.v_held > 0) || !(bound > 0) || !std::isfinite(t.v_held) || !std::isfinite(bound))
      continue;
    data << Csv(ti) << "," << Csv(t.v_held) << "," << Csv(bound) << "," << int(r.transmitted[i])
         << "\n";
    ++rows;
  }
  std::ostringstream gp;
  gp << "set title "
     << GnuplotQuote(
            "predictive rule: transmit when V_h > V_e,i + sigma (V_c - "
            "V_e,i) + eps T exp(-2 alpha t_i), sigma = " +
            Csv(c.sigma) + ", eps = " + Csv(rule.floor))
     << "\nset autoscale y\nset ylabel 'V_e at t_i + T (log)'\nset logscale y\n"
     << "set format y '%.0e'\n";
  if (rows == 0) {
    gp << "set label 1 'no sample with a positive prediction' at graph 0.5, 0.5 center\n"
       << "plot [" << Csv(r.sample_time.empty() ? 0 : r.sample_time.front()) << ":"
       << Csv(r.sample_time.empty() ? 1 : r.sample_time.back()) << "] [1:10] NaN notitle\n";
    return gp.str();
  }
  gp << "$predicted << EOD\n"
     << data.str() << "EOD\n"
     << "plot $predicted using 1:2 with linespoints pt 7 ps 0.4 lc rgb '#1f77b4' title "
        "'V_h: the held plan', "
        "$predicted using 1:3 with steps dt 2 lw 2 lc rgb 'black' title 'threshold', "
        "$predicted using 1:($4 > 0 ? $2 : 1/0) with points pt 6 ps 1.2 lc rgb 'red' title "
        "'transmitted'\n";
  return gp.str();
}

/// eta.png: eta at the samples, the transmissions, the rule's threshold, clipped spikes marked.
std::string EtaScript(const BuiltLoop& b, const RunResult& r) {
  const ControllerOptions& c = b.spec.controller;
  const bool periodic = c.trigger == TriggerMode::kPeriodic;
  const TriggerRuleOptions& rule = c.trigger_rule;
  // The threshold eta is compared with, and its values at the samples (for the y range).
  std::string threshold, note;
  std::vector<double> include = {0.0};
  if (periodic) {
    note = "periodic: every sample transmits";
  } else if (rule.rule == TriggerRule::kStatic) {
    threshold = "0 with lines dt 2 lw 2 lc rgb 'black' title 'threshold: transmit when eta >= 0'";
  } else if (rule.rule == TriggerRule::kMixed) {
    const std::string eps = Csv(rule.floor), a2 = Csv(2 * b.spec.alpha);
    threshold =
        eps + "*exp(-" + a2 + "*x) with lines dt 2 lw 2 lc rgb 'black' title " +
        GnuplotQuote("threshold eps exp(-2 alpha t), eps = " + eps + ": transmit when eta >= it");
    include.push_back(rule.floor);
  } else if (rule.rule == TriggerRule::kDynamic) {
    // samples.csv: t, eta, transmitted, candidates, gamma*, d_hat, integrals, decrease, nu, ...
    const int nu_col = 3 + static_cast<int>(r.candidates.rows()) + 1 +
                       static_cast<int>(r.disturbance_estimates.rows()) +
                       static_cast<int>(r.integrator_states.rows()) + 2;
    threshold =
        "'samples.csv' using 1:($" + std::to_string(nu_col) + "/" + Csv(rule.theta) +
        ") skip 1 with steps dt 2 lw 2 lc rgb 'black' title " +
        GnuplotQuote("threshold nu/theta, theta = " + Csv(rule.theta) + ": transmit when eta > it");
    for (const TriggerRecord& t : r.trigger_records) include.push_back(t.nu / rule.theta);
  } else {
    note = "predictive: decided on V (lower panel)";
  }
  const bool predictive = !periodic && rule.rule == TriggerRule::kPredictive;
  const RobustRange y = RobustYRange(r.eta, include);
  std::ostringstream gp;
  gp << GnuplotTerminal(900, predictive ? 860 : 540)
     << "set datafile separator ','\nset key below horizontal\nset grid\nset xlabel 't [s]'\n"
     << "set output outfile\nset ylabel 'eta'\n";
  if (predictive) gp << "set multiplot layout 2,1\nset lmargin 12\n";
  std::string value = "($2)";
  std::vector<std::string> parts;
  if (y.clipped()) {
    const double m = 0.06 * (y.hi - y.lo);
    const std::string lo = Csv(y.lo), hi = Csv(y.hi);
    gp << "set yrange [" << Csv(y.below ? y.lo - m : y.lo) << ":" << Csv(y.above ? y.hi + m : y.hi)
       << "]\n";
    value = "($2 > " + hi + " ? " + hi + " : $2 < " + lo + " ? " + lo + " : $2)";
    std::string clip = "y range clipped at the 2-98 % quantiles:";
    if (y.above) clip += " " + std::to_string(y.above) + " above (max " + Short(y.max) + ")";
    if (y.below) clip += " " + std::to_string(y.below) + " below (min " + Short(y.min) + ")";
    note += (note.empty() ? "" : "; ") + clip;
    if (y.above)
      parts.push_back("'' using 1:($2 > " + hi + " ? " + hi +
                      " : 1/0) skip 1 with points pt 9 ps 1.6 lc rgb 'black' title " +
                      GnuplotQuote("clipped above (" + std::to_string(y.above) + ")"));
    if (y.below)
      parts.push_back("'' using 1:($2 < " + lo + " ? " + lo +
                      " : 1/0) skip 1 with points pt 11 ps 1.6 lc rgb 'black' title " +
                      GnuplotQuote("clipped below (" + std::to_string(y.below) + ")"));
  }
  // The note (text of this file only: numbers and words) as the title's second line.
  gp << "set title 'trigger condition eta (11) at the samples; transmissions marked'"
     << (note.empty() ? "" : " . \"\\n\" . " + GnuplotQuote(note)) << "\n";
  gp << "plot 'samples.csv' using 1:" << value
     << " skip 1 with linespoints pt 7 ps 0.4 title 'eta', '' using 1:($3 > 0 ? " << value
     << " : 1/0) skip 1 with points pt 6 ps 1.2 lc rgb 'red' title 'transmitted'";
  for (const std::string& part : parts) gp << ", " << part;
  if (!threshold.empty()) gp << ", " << threshold;
  gp << "\n";
  if (predictive) gp << PredictivePanel(b, r) << "unset multiplot\n";
  return gp.str();
}

}  // namespace

bool WriteRunOutputs(const std::filesystem::path& dir, const Scenario& s, const BuiltLoop& b,
                     const RunResult& r, std::string* plot_error,
                     const RunPlotOptions& plots_wanted) {
  WriteFileAtomic(dir / "trajectory.csv", TrajectoryCsv(r));
  WriteFileAtomic(dir / "samples.csv", SamplesCsv(r));
  bool ok = true;
  if (!r.rows.empty()) {
    const Model& m = *b.plant;
    const bool deg = b.design->name() == "rov";  // the paper's figures: angles in degrees
    const std::string name = s.resolved["name"].as<std::string>();
    // The plant's states by name, in the units shown.
    std::vector<Channel> states;
    const std::vector<std::string> sn = m.state_names(), su = m.state_units();
    for (size_t k = 0; k < sn.size(); ++k)
      if (Column(r, sn[k]) > 0)
        states.push_back({Column(r, sn[k]), sn[k], DisplayUnit(k < su.size() ? su[k] : "", deg)});
    // Tracked states (or actuator positions) and their references.
    const std::vector<std::string> in_names = m.input_names(), in_units = m.input_units();
    auto find_channel = [&](const std::string& st) {
      for (const Channel& c : states)
        if (c.name == st) return c;
      for (size_t k = 0; k < in_names.size(); ++k)
        if (st == in_names[k] && Column(r, "actuator_" + st) > 0)
          return Channel{Column(r, "actuator_" + st), st,
                         DisplayUnit(k < in_units.size() ? in_units[k] : "", deg)};
      return Channel{};
    };
    std::vector<std::pair<Channel, int>> tracked;  // channel, reference column
    for (size_t i = 0; i < r.columns.size(); ++i)
      if (r.columns[i].rfind("ref_", 0) == 0) {
        const Channel c = find_channel(r.columns[i].substr(4));
        if (c.column > 0) tracked.push_back({c, static_cast<int>(i) + 1});
      }
    const std::string head = GnuplotTerminal(900, 500) +
                             "set datafile separator ','\nset key outside right top\nset grid\n"
                             "set xlabel 't [s]'\n";
    if (plots_wanted.tracking && !tracked.empty()) {
      std::ostringstream track;
      track << head << "set output outfile\nset title "
            << GnuplotQuote(name + ": tracked states and reference") << " noenhanced\n";
      if (deg && tracked.size() == 1 && tracked[0].first.name == "z")
        track << "set ylabel 'depth z [m]'\n";
      else if (tracked.size() == 1)
        track << "set ylabel " << Label(tracked[0].first.name, tracked[0].first.unit) << "\n";
      std::string plots;
      for (const auto& [c, ref] : tracked) {
        Channel rc = c;
        rc.column = ref;
        plots += std::string(plots.empty() ? "plot " : ", ") +
                 "'trajectory.csv' using 1:" + c.Using() + " skip 1 with lines lw 2 title " +
                 Label(c.name, c.unit) + ", '' using 1:" + rc.Using() +
                 " skip 1 with lines dt 2 lw 2 title " + GnuplotQuote(c.name + " reference") +
                 " noenhanced";
      }
      track << plots << "\n";
      ok = RunGnuplot(dir, "tracking", track.str(), plot_error) && ok;
    }
    // Every plant state, one panel each, its reference where it has one.
    if (!states.empty()) {
      std::ostringstream st;
      st << PanelHead(states.size(), name + ": plant states");
      for (size_t k = 0; k < states.size(); ++k) {
        const Channel& c = states[k];
        st << "set ylabel " << Label(c.name, c.unit) << "\n"
           << (k + 1 == states.size() ? "set xlabel 't [s]'\n" : "unset xlabel\n")
           << "plot 'trajectory.csv' using 1:" << c.Using() << " skip 1 with lines lw 2 title "
           << GnuplotQuote(c.name) << " noenhanced";
        for (const auto& [tc, ref] : tracked)
          if (tc.name == c.name) {
            Channel rc = c;
            rc.column = ref;
            st << ", '' using 1:" << rc.Using() << " skip 1 with lines dt 2 lw 2 lc rgb 'black' "
               << "title 'reference'";
          }
        st << "\n";
      }
      st << PanelTail(states.size());
      ok = RunGnuplot(dir, "states", st.str(), plot_error) && ok;
    }
    // Applied inputs, one panel each, with their bounds dashed.
    const std::vector<InputBound> bounds = m.input_bounds();
    std::vector<std::pair<Channel, InputBound>> inputs;
    for (size_t k = 0; k < in_names.size(); ++k)
      if (Column(r, "applied_" + in_names[k]) > 0)
        inputs.push_back({{Column(r, "applied_" + in_names[k]), in_names[k],
                           DisplayUnit(k < in_units.size() ? in_units[k] : "", deg)},
                          k < bounds.size() ? bounds[k] : InputBound{}});
    if (!inputs.empty()) {
      std::ostringstream in;
      in << PanelHead(inputs.size(), "applied input");
      for (size_t k = 0; k < inputs.size(); ++k) {
        const auto& [c, bd] = inputs[k];
        in << "set ylabel " << Label(c.name, c.unit) << "\nset xlabel 't [s]'\n"
           << "plot 'trajectory.csv' using 1:" << c.Using() << " skip 1 with lines lw 2 title "
           << GnuplotQuote(bd.bounded() ? c.name : c.name + " (the model declares no bounds)")
           << " noenhanced";
        const double lo = bd.lower * c.unit.scale, hi = bd.upper * c.unit.scale;
        const std::string u = c.unit.unit.empty() ? "" : " " + c.unit.unit;
        if (std::isfinite(lo) && std::isfinite(hi) && lo == -hi)
          in << ", " << Csv(hi) << " with lines dt 2 lw 1.5 lc rgb 'black' title "
             << GnuplotQuote("bound +-" + Csv(hi) + u) << " noenhanced, " << Csv(lo)
             << " with lines dt 2 lw 1.5 lc rgb 'black' notitle";
        else
          for (const auto& [v, what] : {std::pair{lo, "lower"}, std::pair{hi, "upper"}})
            if (std::isfinite(v))
              in << ", " << Csv(v) << " with lines dt 2 lw 1.5 lc rgb 'black' title "
                 << GnuplotQuote(std::string(what) + " bound " + Csv(v) + u) << " noenhanced";
        in << "\n";
      }
      in << PanelTail(inputs.size());
      ok = RunGnuplot(dir, "input", in.str(), plot_error) && ok;
    }
    ok = RunGnuplot(dir, "eta", EtaScript(b, r), plot_error) && ok;
  }
  nlohmann::json j = SummaryJson(s, b, r);
  if (!ok && plot_error) j["plot_error"] = *plot_error;
  WriteFileAtomic(dir / "summary.json", j.dump(2) + "\n");
  return ok;
}

}  // namespace etsdre::cli
