#include "scenario_checks.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "etsdre/synthesis/scenario/scenario_spec.h"
#include "etsdre/synthesis/tuning/tune_spec.h"
#include "etsdre/verify/roa/roa_spec.h"

namespace etsdre::cli {

void CheckKeptSections(const Scenario& s) {
  const ScenarioSpec& spec = s.spec;
  if (spec.tune.IsMap()) ParseTuneSpec(spec.tune, s.source);
  if (spec.roa.IsMap()) {
    // The coordinates BuildRoaProblem gives the field: the model's states, or for a loop the
    // design state's errors e_<name> (verify/roa/sdre_loop_field.cc).
    const bool loop = spec.plant.controlled;
    std::vector<std::string> names =
        loop ? DesignStateNames(*s.design, spec.controller.saturation == "augment")
             : s.design->state_names();
    if (loop)
      for (std::string& n : names) n = "e_" + n;
    const RoaSpec roa =
        ParseRoaSpec(spec.roa, static_cast<int>(names.size()), names, loop, s.source);
    // D \ B(r_min) must hold a point, or no level set exists (c* would read +inf).
    const LevelSetOptions& L = roa.level_set;
    double corner2 = 0;
    for (size_t i = 0; i < names.size(); ++i) {
      const double half = L.domain_lower.empty() ? L.default_domain_radius
                                                 : std::max(-L.domain_lower[i], L.domain_upper[i]);
      corner2 += half * half;
    }
    if (!(L.r_min < std::sqrt(corner2))) {
      std::ostringstream m;
      m << s.source << ": key 'roa.level_set.r_min': expected a radius below the distance "
        << std::sqrt(corner2) << " of the domain's farthest corner, got " << L.r_min
        << " (the search region D \\ B(r_min) is empty)";
      throw ScenarioError(m.str());
    }
    if (loop && roa.horizon > 0) {
      SimulationSpec sim = spec.simulation;
      sim.t_final = roa.horizon;
      CheckSimulationSize(sim, s.source + " (with roa.validation.horizon as t_final)");
    }
  }
  if (spec.montecarlo.IsMap() && spec.montecarlo.size() > 0)
    throw ScenarioError(s.source + ": key 'montecarlo." +
                        spec.montecarlo.begin()->first.as<std::string>() +
                        "': unknown key (the montecarlo section is reserved and reads no keys: "
                        "give --runs, --spread, --seed, --threads, --common-factor)");
}

Scenario LoadScenarioChecked(const std::string& path, const std::vector<std::string>& sets) {
  Scenario s = LoadScenario(path, sets);
  CheckKeptSections(s);
  return s;
}

}  // namespace etsdre::cli
