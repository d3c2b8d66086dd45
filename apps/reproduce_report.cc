// report.md of `etsdre reproduce-paper`: the typed results of ReproducePaper rendered as prose
// and tables, the paper's numbers (benchmarks/paper/paper_values.yaml) beside ours.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "etsdre/version.h"
#include "reproduce_output.h"

namespace etsdre::cli {
namespace {

using paper::DesignRun;
using paper::PaperReproduction;

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

/// A Riccati number, or "-" when the solve gave no P to speak of.
std::string RiccatiNumber(const GameRiccatiSummary& s, double v, int digits) {
  const bool has_p = s.status == RiccatiStatus::kOk || s.status == RiccatiStatus::kIndefinite;
  return has_p ? Fixed(v, digits) : std::string("-");
}

void Header(std::ostream& md, const ReportContext& c) {
  md << "# etsdre reproduction of the paper: event-triggered H-infinity depth control of an "
        "ROV\n\n"
     << "Produced by `etsdre reproduce-paper --out " << c.dir.string() << "` (etsdre "
     << ETSDRE_VERSION << ", Monte Carlo seed " << c.seed << ", " << c.runs << " runs) in "
     << Fixed(c.seconds, 2)
     << " s. Every number below comes from the files beside this report; the scenario files are "
        "`scenarios/rov-paper.yaml` and `scenarios/rov-fig7.yaml`, the paper's printed numbers "
        "are in `benchmarks/paper/paper_values.yaml`, and the reading of the paper "
        "is the one pinned in `docs/paper-scenario.md` (deviations in "
        "`docs/paper-notes.md`).\n\n";
}

void GammaSection(std::ostream& md, const PaperReproduction& r) {
  const paper::GammaFinding& g = r.gamma;
  md << "## 1. The attenuation level gamma: the printed gamma = " << r.paper.gamma
     << " is infeasible\n\n"
     << "Equation (8) at the initial state X(0), in the paper's own 9-state coordinates (25) "
        "(X = [x; z_d; u], z_d = [0, 0, beta, 0], Qtilde = Q c c^T with c = e3 - e7), solved by "
        "the robust Hamiltonian-Schur path (`gamma/paper_coordinates_x0.csv`):\n\n"
     << "| gamma | verdict | min eig P | max Re eig(A - G P) |\n|---|---|---|---|\n";
  for (const auto& c : g.paper_coordinates)
    md << "| " << Fixed(c.gamma, 4) << " | " << ToString(c.summary.status) << " | "
       << RiccatiNumber(c.summary, c.summary.min_eig_P, 4) << " | "
       << RiccatiNumber(c.summary, c.summary.max_real_closed_loop, 5) << " |\n";
  md << "\nThe smallest admissible gamma at X(0) (stabilizing and P >= 0, bisection to 1e-3 "
        "relative, structured solve) is **gamma*(X0) = "
     << Fixed(g.gamma_star_initial, 4) << "**; the largest gamma*(X(iT)) along the periodic run is "
     << Fixed(g.gamma_star_max, 4) << ". With gamma = " << r.paper.gamma
     << " the controller cannot be formed at all, so every run below uses **gamma = "
     << Fixed(g.gamma_used, 4)
     << "** = (1 + gamma_margin) gamma*(X0) with gamma_margin = " << g.gamma_margin
     << " (`controller.gamma: auto`), and `on_infeasible: raise_gamma` for any sample where "
        "that gamma is not admissible (counted below). Why not closer to gamma*: the central "
        "H-infinity gain grows without bound as gamma -> gamma*, and the sampled loop "
        "(T = 0.2 s, held fin rate) does not survive it; the periodic baseline against gamma "
        "(`gamma/gamma_sweep.csv`, fixed gamma, `on_infeasible: hold`):\n\n"
     << "| gamma | status | J | MSE | max fin [deg] | infeasible samples "
        "|\n|---|---|---|---|---|---|\n";
  for (const auto& s : g.sweep)
    md << "| " << s.gamma << " | " << s.status << " | " << Fixed(s.cost, 2) << " | "
       << Fixed(s.mse, 4) << " | " << Fixed(s.max_fin_deg, 1) << " | " << s.infeasible << " |\n";
}

void Table3Section(std::ostream& md, const PaperReproduction& r) {
  md << "\n## 2. Table III: transmissions and cost against sigma\n\n"
     << "225 samples (T = 0.2 s, t_f = 45 s), x(0) = [0.5, 0, -1, 0], u(0) = 0. J = int e^{-2 "
        "alpha t} (Q (z - beta)^2 + R u~^2) dt on the continuous trajectory, J_u with R sat(u)^2 "
        "in place of R u~^2, MSE = (1/t_f) int (z - beta)^2 dt (`table3/table3.csv`).\n\n"
     << "| design | transmissions | reduction % (paper) | J (paper) | J_u | MSE | max fin [deg] "
        "| infeasible samples |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const DesignRun& d : r.table3.rows) {
    const RunResult& x = d.result;
    // The periodic baseline transmits every sample: 0 % by definition.
    const paper::PaperTable3Row* p = d.periodic ? nullptr : r.paper.Table3Row(d.sigma);
    md << "| " << d.name << " | " << x.transmissions << " / " << x.samples << " | "
       << Fixed(x.reduction_percent, 1) << " (" << (p ? Fixed(p->reduction_percent, 1) : "0")
       << ") | " << Fixed(x.cost, 2) << " (" << (p ? Fixed(p->cost, 2) : "-") << ") | "
       << Fixed(x.cost_u, 2) << " | " << Fixed(x.mse, 4) << " | " << Fixed(d.MaxFinDegrees(), 1)
       << " | " << x.infeasible.size() << " |\n";
  }
  md << "\nThe paper calls sigma = 1 periodic (0 % reduction), but (10)-(12) with sigma = 1 make "
        "Psi11 = 0 and eta = 2 X^T P E = 2 u~_c R (u~_c - u~_held), which is negative whenever "
        "the held command overshoots the candidate: sigma = 1 is *not* periodic. Both rows are "
        "shown.\n\n"
     << "![Fig. 3](fig3_depth.png)\n\n![Fig. 4](fig4_fin.png)\n\n![Fig. 5](fig5_eta.png)\n\n";
}

void Fig6Section(std::ostream& md, const PaperReproduction& r, const ReportContext& c) {
  const MonteCarloSummary& a = r.fig6.summary;
  const MonteCarloSummary& b = r.fig6_coupled.summary;
  const double nominal = r.table3.Base().result.mse;
  md << "## 3. Fig. 6: robustness to +-50 % parameter uncertainty\n\n"
     << a.runs
     << " plants, every Table I-II parameter drawn uniformly in [0.5 p, 1.5 p] (zeros stay "
        "zero, forward speed v fixed), seed "
     << c.seed
     << ", controller on the nominal parameters, sigma = 0.35 (`fig6/runs.csv`, "
        "`fig6/summary.json`).\n\n"
     << "| quantity | paper | etsdre, independent draws | etsdre, W and B0 one factor "
        "|\n|---|---|---|---|\n"
     << "| mean MSE over the runs that ended ok | " << Fixed(r.paper.fig6_mean_mse, 4) << " | "
     << Fixed(a.mean_mse, 4) << " | " << Fixed(b.mean_mse, 4) << " |\n"
     << "| nominal MSE | " << Fixed(r.paper.fig6_nominal_mse, 4) << " | " << Fixed(nominal, 4)
     << " | " << Fixed(nominal, 4) << " |\n"
     << "| runs that tracked (abs(z - beta) < 0.1 m over the last 5 s) | all (from the figure) | "
     << a.tracked << " / " << a.runs << " | " << b.tracked << " / " << b.runs << " |\n"
     << "| runs that ended ok | - | " << a.ok << " / " << a.runs << " | " << b.ok << " / " << b.runs
     << " |\n"
     << "| runs meeting an infeasible SDRE sample | - | " << a.with_infeasible << " | "
     << b.with_infeasible << " |\n"
     << "| plants the fins can hold (a trim inside the fin limit) | - | " << a.can_hold << " / "
     << a.runs << " | " << b.can_hold << " / " << b.runs << " |\n"
     << "| of those, runs that tracked | - | " << a.can_hold_tracked << " / " << a.can_hold << " | "
     << b.can_hold_tracked << " / " << b.can_hold << " |\n"
     << "| cannot hold, tracked | - | " << a.cannot_hold_tracked << " / " << a.cannot_hold << " | "
     << b.cannot_hold_tracked << " / " << b.cannot_hold << " |\n"
     << "| mean reduction % | - | " << Fixed(a.mean_reduction_percent, 1) << " | "
     << Fixed(b.mean_reduction_percent, 1) << " |\n\n"
     << "With every parameter drawn independently (the reading of docs/paper-scenario.md), the "
        "weight W and the "
        "buoyancy B0 move apart by up to +-150 N while the nominal net buoyancy is -7 N; the fins "
        "(v^2 Z_vv sat(u) <= 19 N) and the pitch cannot hold depth against that, and the "
        "vehicles sink or rise at their terminal heave speed (`fig6/runs.csv`: tracking fails in "
        "step with |W - B0|). Drawing W and B0 with one common factor keeps the net buoyancy "
        "within +-50 % of nominal (`fig6_coupled/`). Whether the fins can hold a drawn plant is "
        "decided "
        "before its run, by the force balance: a trim (the plant at rest at each set-point depth) "
        "solved by Newton's method for w, q, theta and the fin angle, with the fin inside its "
        "limit (`runs.csv` columns `can_hold`, `trim_fin_angle`; verify/montecarlo/monte_carlo.h); "
        "a plant just past the limit drifts so slowly that it can stay inside the 0.1 m band over "
        "the last 5 s, which the row \"cannot hold, tracked\" counts. "
        "The H-infinity SDRE has no integral action, "
        "so even the nominal run keeps a steady depth offset from the net buoyancy d1 of (19) "
        "(Fig. 3).\n\n"
     << "![Fig. 6](fig6/montecarlo.png)\n\n![Fig. 6, W and B0 "
        "coupled](fig6_coupled/montecarlo.png)\n\n";
}

void Fig7Section(std::ostream& md, const PaperReproduction& r) {
  const RunResult& x = r.fig7.result;
  md << "## 4. Fig. 7: steps and damped sinusoids\n\n"
     << "beta(t) = -1.5 - 1(t >= 15) + 0.5 e^{-0.1 (t - 30)} sin(0.8 (t - 30)) 1(t >= 30) (the "
        "paper gives no formula; this one is ours), realised as a reference exosystem with a step "
        "state and a damped-oscillator pair, through the tracking form (5)-(6); sigma = 0.35, "
        "t_f = 60 s.\n\n"
     << "| quantity | paper | etsdre |\n|---|---|---|\n"
     << "| reduction % | " << Fixed(r.paper.fig7_reduction_percent, 2) << " | "
     << Fixed(x.reduction_percent, 2) << " |\n"
     << "| transmissions | - | " << x.transmissions << " / " << x.samples << " |\n"
     << "| J | - | " << Fixed(x.cost, 2) << " |\n| MSE | - | " << Fixed(x.mse, 4) << " |\n"
     << "| status | - | " << x.status << " |\n\n![Fig. 7](fig7/tracking.png)\n\n";
}

/// "m/n (r %)" of a bound's lowest contracting pattern, or why there is none.
std::string BoundText(const HoldBoundResult& b) {
  if (!b.found) return "no contracting pattern in the class";
  const size_t m = b.best.spacings.size();
  return std::to_string(m) + "/" + std::to_string(std::lround(m / b.best.rate)) + " = " +
         Fixed(100 * b.best.rate, 1) + " % of the samples";
}

std::string Met(bool ok) { return ok ? "**met**" : "**not met**"; }

void BeyondSection(std::ostream& md, const PaperReproduction& r) {
  const paper::BeyondThePaper& b = r.beyond;
  const DesignRun& periodic = r.table3.Periodic();
  md << "\n## 6. Beyond the paper: offset-free tracking and model-based holds\n\n"
     << "The shipped designs of `scenarios/` (`beyond/beyond.csv`, one run folder each under "
        "`beyond/`): the net buoyancy estimated as a constant disturbance state and fed forward "
        "(`controller.offset_free: disturbance_model`), and an actuator that between messages "
        "either holds the last command (`zoh`, the paper), runs its own copy of the model with "
        "the last transmitted state and gain (`generator`, Lunze and Lehmann 2010) or plays a "
        "packet of 10 planned commands (`packet`, Quevedo and Nesic); docs/simulation.md. "
        "Baseline: the paper-form periodic SDRE (Table III's periodic row; for Fig. 7, "
        "`rov-fig7.yaml` with `controller.trigger=periodic`, `beyond/fig7_periodic/`). J as in "
        "section 2; settled: the trajectory rows and samples of t in [10, 15), [25, 30), "
        "[40, 45) (75 samples).\n\n"
     << "| design | scenario | hold | messages | % fewer than periodic | numbers per message | "
        "payload | J | J / J_periodic | settled mean abs(z - beta) [mm] | settled transmissions "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|\n"
     << "| paper-form periodic SDRE | rov-paper.yaml | zoh | " << periodic.result.messages()
     << " / " << periodic.result.samples << " | 0 | " << periodic.result.message_size << " | "
     << periodic.result.payload() << " | " << Fixed(periodic.result.cost, 2) << " | 1 | "
     << Fixed(1e3 * b.periodic_settled.mean_abs_error, 2) << " | " << b.periodic_settled.transmitted
     << " / " << b.periodic_settled.samples << " |\n";
  for (const paper::BeyondRow& row : b.rows) {
    const RunResult& x = row.run.result;
    const bool settled = row.settled.samples > 0;
    md << "| " << row.run.name << " | " << row.run.scenario.resolved["name"].as<std::string>()
       << ".yaml | " << row.hold << " | " << x.messages() << " / " << x.samples << " | "
       << Fixed(row.FewerMessagesPercent(), 1) << " | " << x.message_size << " | " << x.payload()
       << " | " << Fixed(x.cost, 2) << " | " << Fixed(row.CostRatio(), 3) << " | "
       << (settled ? Fixed(1e3 * row.settled.mean_abs_error, 3) : "-") << " | "
       << (settled ? std::to_string(row.settled.transmitted) + " / " +
                         std::to_string(row.settled.samples)
                   : "-")
       << " |\n";
  }
  const paper::BeyondRow& zoh = b.Row(paper::BeyondThePaper::kZoh);
  const LoopHoldAnalysis& a = b.zoh_bound;
  md << "\nThe `" << paper::BeyondThePaper::kSettled
     << "` design weighs the fin rate with R = 0.5 and its J uses that R, so its J / J_periodic "
        "is not comparable with the others. Zero-order hold: best zoh design "
     << zoh.run.result.messages() << "/" << zoh.run.result.samples
     << " (rov-offset-free.yaml); the "
     << "zoh bound (`etsdre hold-bound scenarios/rov-offset-free.yaml --set-point " << a.set_point
     << "`, status " << ToString(a.status) << ") with the SDRE gain frozen at the "
     << "trim: " << BoundText(a.frozen)
     << " (periodic spacing patterns of period <= " << LoopHoldOptions{}.bound.max_period
     << " samples" << (a.frozen.proven ? ", proven in that class" : "")
     << "); with the SDRE law at its equilibrium: " << BoundText(a.law_bound)
     << ".\n\nTargets of issue 12 (target / measured / met?):\n\n";
  for (std::string_view name : {paper::BeyondThePaper::kGenerator, paper::BeyondThePaper::kPacket,
                                paper::BeyondThePaper::kSettled}) {
    const paper::BeyondRow& row = b.Row(name);
    const double mm = 1e3 * row.settled.mean_abs_error;
    const double tx = 100.0 * row.settled.transmitted / std::max(row.settled.samples, 1);
    md << "- " << name << ", settled mean abs(z - beta) < 1 mm and <= 10 % of the settled samples "
       << "transmit / " << Fixed(mm, 3) << " mm, " << row.settled.transmitted << " of "
       << row.settled.samples << " (" << Fixed(tx, 1) << " %) / " << Met(mm < 1 && tx <= 10)
       << "\n";
  }
  for (std::string_view name :
       {paper::BeyondThePaper::kGenerator, paper::BeyondThePaper::kPacket}) {
    const paper::BeyondRow& row = b.Row(name);
    const RunResult& x = row.run.result;
    md << "- " << name << ", >= 80 % fewer messages than the periodic SDRE (<= 45 of 225) at J "
       << "<= 1.05 J_periodic / " << x.messages() << " of " << x.samples << " ("
       << Fixed(row.FewerMessagesPercent(), 1) << " % fewer, payload " << x.payload()
       << " numbers against " << periodic.result.payload()
       << "), J / J_periodic = " << Fixed(row.CostRatio(), 3) << " / "
       << Met(row.FewerMessagesPercent() >= 80 && row.CostRatio() <= 1.05) << "\n";
  }
  const paper::BeyondRow& f7 = b.Row(paper::BeyondThePaper::kFig7Packet);
  md << "- Fig. 7, >= " << Fixed(r.paper.fig7_reduction_percent, 2)
     << " % fewer messages at J <= 1.05 J_periodic / " << f7.run.result.messages() << " of "
     << f7.run.result.samples << " (" << Fixed(f7.FewerMessagesPercent(), 2)
     << " % fewer), J / J_periodic = " << Fixed(f7.CostRatio(), 3) << " / "
     << Met(f7.FewerMessagesPercent() >= r.paper.fig7_reduction_percent && f7.CostRatio() <= 1.05)
     << "\n"
     << "- The Monte Carlo and speed targets of issue 12 are not part of this section.\n\n";
  // The unstable modes of the input-held vehicle at the trim.
  std::ostringstream unstable;
  for (Eigen::Index i = 0; i < a.trim.open_loop_eigenvalues.size(); ++i)
    if (a.trim.open_loop_eigenvalues(i).real() > 0)
      unstable << (unstable.tellp() > 0 ? ", " : "") << "+"
               << Fixed(a.trim.open_loop_eigenvalues(i).real(), 3);
  const double trim_fin_deg = a.trim.u.size() ? a.trim.u(0) * 180 / M_PI : NAN;
  md << "Why: the paper's SDRE does not reject the net buoyancy W - B0 = -7 N, so the periodic "
        "loop rests "
     << Fixed(1e3 * b.periodic_settled.mean_abs_error, 1)
     << " mm from every set-point and the static trigger fires at almost every settled sample. "
        "Estimating that force as a disturbance state and feeding it forward removes the offset "
        "(the offset-free designs above settle within a few millimetres). With the offset gone, "
        "the zero-order hold is still capped: at the trim of depth "
     << a.set_point << " m (fin " << Fixed(trim_fin_deg, 2)
     << " deg) the input-held vehicle is unstable (eigenvalues " << unstable.str()
     << " 1/s), so a held command drifts and no trigger rule can transmit less than the zoh bound "
        "above. A model-based hold does not hold the command: the actuator follows the plan of "
        "the model, which reproduces the unstable open loop under the frozen law, so between "
        "messages the plan and the plant part only by model error and the trigger rarely fires "
        "(the price is the payload: "
     << b.Row(paper::BeyondThePaper::kGenerator).run.result.message_size
     << " numbers per generator message, "
     << b.Row(paper::BeyondThePaper::kPacket).run.result.message_size << " per packet).\n\n"
     << "![Beyond the paper: depth](beyond/depth.png)\n\n"
     << "![Fig. 7, packet hold](beyond/fig7_packet/tracking.png)\n\n";
}

void DeviationsSection(std::ostream& md, const PaperReproduction& r) {
  md << "## 5. Reading and deviations\n\n"
     << "- **gamma**: printed " << r.paper.gamma
     << ", infeasible (section 1); we use gamma = " << Fixed(r.gamma.gamma_used, 3)
     << " and say so in every summary.json (`gamma_used`).\n"
     << "- **The SDC form (18)** has typos (F1 without M^-1, f_{4,12} without v, a + sign on "
        "m (x_G v + z_G w)); we use the form derived from (17) (docs/models.md) and test "
        "F(x) x + b1 u + b2 d1 = f(x, u) to machine precision.\n"
     << "- **Coordinates**: the controller works in the error coordinates of (5)-(6), "
        "X = e^{-alpha t} [x - x_d; z_d]; (25) uses [x; z_d; u] with Qtilde = Q c c^T. The two "
        "are related by a constant similarity, so P, K, eta and every run are the same; the "
        "error form is block triangular and lets the solver skip the reference block whose "
        "modes sit at -alpha.\n"
     << "- **Held command**: the actuator holds the physical fin-rate command u~ (zero-order "
        "hold); E in (11) is B1 (U_held - U_c) with U_held = e^{-alpha t} u~_held.\n"
     << "- **sigma = 1 is not periodic** (section 2).\n"
     << "- **Magnitudes**: our J and MSE are larger than the paper's for every design. With 1 m "
        "depth steps at v = 2 m/s and fins within +-45 deg the error integral cannot be as small "
        "as an MSE of "
     << Fixed(r.paper.fig6_nominal_mse, 4)
     << " implies (that needs a response time near 0.4 s for a 1 m step); the paper does not "
        "say how it computed J and the MSE (sampled, discounted, over which interval), so the "
        "comparison is of trends, not of digits.\n"
     << "- **Transmission reductions** are smaller than the paper's 70-76 % at sigma <= 0.9. At "
        "the steady offset the decrease term X^T M X is negative (the net buoyancy holds X away "
        "from 0), so eta > 0 and every steady-state sample transmits: in the sigma = 0.35 run, "
     << r.steady.transmitted << " of the " << r.steady.samples
     << " samples in the last 5 s before each step (t in [10, 15), [25, 30), [40, 45)) transmit "
        "(docs/paper-notes.md, section 11). `etsdre tune` searches designs that reach further "
        "(docs/tuning.md).\n";
}

}  // namespace

std::string ReportMarkdown(const PaperReproduction& r, const ReportContext& c) {
  std::ostringstream md;
  Header(md, c);
  GammaSection(md, r);
  Table3Section(md, r);
  Fig6Section(md, r, c);
  Fig7Section(md, r);
  DeviationsSection(md, r);
  if (r.beyond.ran()) BeyondSection(md, r);
  return md.str();
}

}  // namespace etsdre::cli
