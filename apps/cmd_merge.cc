// `etsdre merge DIR... --out D`: combines the slices of `--shard i/N` runs (montecarlo, tune,
// roa) into the files of one run (batch_cli.h, docs/cluster.md).
#include "batch_cli.h"
#include "cli_common.h"
#include "output_files.h"

namespace etsdre::cli {

Action RegisterMerge(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "merge",
      "Combine the --shard i/N slices of a montecarlo, tune or roa run into the files of one run "
      "(each slice once; a missing, duplicate or partial slice is an error naming it)");
  struct Opts {
    std::vector<std::string> dirs;
    std::string out;
    bool force = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("dirs", o->dirs, "The --out folders of the slices")->required();
  sub->add_option("--out", o->out, "Output folder of the merged run")->required();
  sub->add_flag("--force", o->force,
                "Write into an --out folder that holds files no etsdre run wrote");
  return [o]() -> int { return MergeSlices(o->dirs, o->out, o->force); };
}

static const SubcommandRegistration kRegistration{65, &RegisterMerge};

}  // namespace etsdre::cli
