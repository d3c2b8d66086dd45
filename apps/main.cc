// The `etsdre` executable: one CLI11 subcommand per file (cmd_*.cc), each registering itself
// with a SubcommandRegistration (cli_common.h).
#include <cstdio>
#include <exception>
#include <iostream>
#include <vector>

#include "batch_cli.h"
#include "cli_common.h"
#include "etsdre/version.h"
#include "output_files.h"

int main(int argc, char** argv) {
  using namespace etsdre::cli;
  RecordCommandLine(argc, argv);
  CLI::App app{"etsdre " ETSDRE_VERSION
               " — event-triggered SDRE H-infinity tracking control of nonlinear plants"};
  app.set_version_flag("--version", std::string("etsdre ") + ETSDRE_VERSION);
  app.require_subcommand(1);

  const std::vector<Registrar> registrars = RegisteredSubcommands();
  std::vector<std::pair<CLI::App*, Action>> actions;
  for (Registrar r : registrars) {
    const size_t before = app.get_subcommands({}).size();
    Action a = r(app);
    actions.emplace_back(app.get_subcommands({})[before], std::move(a));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  InstallInterruptHandlers();
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) {
        const int code = action();
        FinishOutputs();
        return code;
      }
  } catch (...) {
    return ExitStatusOf(std::current_exception(), true);
  }
  return kExitOk;
}
