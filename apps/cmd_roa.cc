// `etsdre roa SCENARIO.yaml --out DIR`: region of attraction by Lyapunov level sets (c* by
// Ipopt + NLopt for the continuous-time field, certified by interval branch-and-bound where the
// field has an interval extension) and its validation by simulation of the real
// (sampled-data, event-triggered) loop. Writes roa.json, samples.csv and slice plots.
#include <cstdio>
#include <iostream>

#include "batch_cli.h"
#include "cli_common.h"
#include "output_files.h"
#include "roa_output.h"
#include "run_output.h"
#include "scenario_checks.h"

namespace etsdre::cli {
namespace {

// "roa: certificate, c = ..., N boxes" (the level attempted and the boxes so far).
CertificateProgress CertificateProgressLine(ProgressReporter* reporter) {
  if (!reporter->enabled()) return {};
  return [reporter](double c, long boxes) {
    char text[96];
    std::snprintf(text, sizeof text, "c = %.6g, %ld boxes", c, boxes);
    reporter->Update("certificate", 0, 0, text);
  };
}

void PrintLevel(const RoaProblem& p, const LevelSetResult& level) {
  std::cout << "roa: " << p.V->kind() << " V, c* = " << level.c_star << " (" << level.starts_agreed
            << " of " << level.starts_converged << " converged Ipopt starts agree";
  if (level.nlopt.ran) std::cout << "; NLopt " << level.nlopt.c_star;
  std::cout << ")\n";
}

}  // namespace

Action RegisterRoa(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "roa",
      "Region of attraction: c* = min V s.t. Vdot >= 0 (Ipopt multi-start, NLopt check) "
      "for the continuous-time loop, an interval certificate of the largest provable level "
      "(autonomous models), then sampled validation of the real loop");
  struct Opts {
    std::string scenario, out;
    std::vector<std::string> sets;
    int threads = -1;
    bool no_validate = false;
    bool progress = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("scenario", o->scenario, "Scenario YAML file (an `roa:` section is optional)")
      ->required();
  sub->add_option("--set", o->sets, "Override a scenario key (roa.validation.final_samples=500)")
      ->type_name("KEY=VALUE");
  sub->add_option("--threads", o->threads, "Worker threads for the validation runs (0: all cores)")
      ->check(IntegerIn(0, kMaxThreads));
  sub->add_flag("--no-validate", o->no_validate, "Compute c* only (no simulation)");
  sub->add_option("--out", o->out, "Output folder");
  AddForceFlag(sub);
  AddProgressFlag(sub, &o->progress);
  return BatchAction(sub, [o]() -> int {
    if (o->threads >= 0) o->sets.push_back("roa.validation.threads=" + std::to_string(o->threads));
    if (o->no_validate) o->sets.push_back("roa.validation.enabled=false");
    const Scenario s = LoadScenarioChecked(o->scenario, o->sets);
    NoteBatchContext(YAML::Dump(s.resolved));
    RoaProblem p;
    try {
      p = BuildRoaProblem(s);
    } catch (const ScenarioError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      throw InputError(o->scenario + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw VerdictError(e.what());
    }
    if (!p.spec.validate) RefuseSlicing("roa.validation.enabled is false (or --no-validate)");
    const auto dir = WritesOutputs() ? ResolveOutDir(o->out, "roa") : std::filesystem::path();
    RoaReport r;
    try {
      ProgressReporter progress("roa", o->progress);
      progress.Update("level set", 0, 0);
      std::string best;  // c* once the level set is known
      std::function<void(int, int)> validation;
      if (progress.enabled())
        validation = [&](int done, int total) {
          progress.Update("validation runs", done, total, best);
        };
      r = RunRoa(p, validation, CertificateProgressLine(&progress),
                 [&](const LevelSetResult& level) {
                   PrintLevel(p, level);
                   std::cout.flush();
                   char text[64];
                   std::snprintf(text, sizeof text, "c* = %.9g", level.c_star);
                   best = text;
                   progress.Note(std::string("level set: ") + text);
                 });
      progress.Finish();
    } catch (const std::invalid_argument& e) {
      throw InputError(o->scenario + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw VerdictError(o->scenario + ": " + e.what());
    }
    if (!WritesOutputs()) return r.level.status == LevelSetStatus::kOk ? kExitOk : kExitVerdict;
    std::string plot_error;
    if (!WriteRoaOutputs(dir, p, r, &plot_error))
      std::cerr << "etsdre: warning: " << plot_error << "\n";
    const auto& C = r.certificate;
    if (C.ran)
      std::cout << "roa: certified c = " << C.certified_c << " (interval proof; gap to c* "
                << C.relative_gap << ", " << C.boxes << " boxes, depth " << C.max_depth << ", "
                << C.seconds << " s)" << (C.reason.empty() ? "" : "; " + C.reason) << "\n";
    else
      std::cout << "roa: no certificate: " << C.reason << "\n";
    if (r.validated_ran) {
      const auto& v = r.validation;
      std::cout << "roa: sampled: c* "
                << (v.c_star_checked ? (v.c_star_passed ? "confirmed" : "NOT confirmed")
                                     : "not checked")
                << "; largest level without observed failure c = " << v.c_validated << " ("
                << v.final.samples << " runs, " << v.final.failures << " failures, failure "
                << "probability < " << v.failure_probability_bound << " at " << 100 * v.confidence
                << " %); " << v.runs << " runs in " << v.seconds << " s\n";
    }
    std::cout << "roa: outputs in " << dir.string() << "\n";
    if (r.level.status == LevelSetStatus::kFailed)
      throw VerdictError(o->scenario + ": no level set: " + r.level.message);
    if (r.level.status == LevelSetStatus::kNoCrossing)
      throw VerdictError(o->scenario + ": no level set: " + r.level.message +
                         "; c* is bounded only by the domain, not by Vdot (roa.json status "
                         "no_crossing): enlarge roa.level_set.domain or its radius");
    return kExitOk;
  });
}

static const SubcommandRegistration kRegistration{50, &RegisterRoa};

}  // namespace etsdre::cli
