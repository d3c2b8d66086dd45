// etsdre/apps/gnuplot.h — running gnuplot safely: user text as quoted data, no shell.
//
// Every plot of the command line is a gnuplot script written next to its data and run by
// RunGnuplot. Two rules keep text from a scenario, a model plugin or the command line from
// ever becoming a command:
//   1. gnuplot is started by posix_spawn with an argument vector (never through `sh -c`), in
//      the output folder, so no path or name is parsed by a shell;
//   2. text enters a script only through GnuplotQuote: a single-quoted gnuplot string, in
//      which gnuplot expands neither backquotes (command substitution) nor @macros nor
//      backslash escapes. A quote is doubled; a control character (a newline would end the
//      command and start another) becomes a space. Titles and labels built from such text
//      carry `noenhanced`, so that `fin_angle` is printed as written, not with a subscript.
//
//   script << "set title " << GnuplotQuote(name) << " noenhanced\n";
//   if (!RunGnuplot(dir, "tracking", script.str(), &error)) ...
//
// A shipped script (apps/plots/*.gp, installed to share/etsdre/plots) is run unchanged by
// RunGnuplotScript as `gnuplot -c script.gp ARG1 ARG2 ...`: every text (paths, titles, column
// numbers) reaches it as the string variables ARG1, ARG2, ..., never pasted into the script.
//
//   RunGnuplotScript(dir, FindDataFile("plots/fig5_eta.gp"), {"fig5_eta.png", "samples.csv"},
//                    &error);
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace etsdre::cli {

/// `text` as a gnuplot single-quoted string literal, quotes included.
std::string GnuplotQuote(std::string_view text);

/// The first lines of every generated plot: `set terminal pngcairo size W,H noenhanced` (enhanced
/// text off: `_`, `^`, `{`, `@` and backslashes in names, units and titles print as written)
/// and the font.
std::string GnuplotTerminal(int width, int height);

/// A quantity as plotted: its unit and the factor from the stored (SI) value. Angles of the ROV
/// are shown in degrees, as in the paper's figures (rad -> deg, rad/s -> deg/s); everything else
/// in its stored unit (factor 1).
struct PlotUnit {
  std::string unit;
  double scale = 1;
};
PlotUnit DisplayUnit(const std::string& unit, bool degrees);

/// "name [unit]", or "name" when the unit is empty (not quoted).
std::string WithUnit(const std::string& name, const std::string& unit);

/// A y range that one spike does not squash: [lo, hi] around the 2 %..98 % quantiles of the
/// finite values (widened by half their spread, and to hold `include`), or the full range when
/// nothing lies outside it. clipped() when some value lies outside [lo, hi] (above / below
/// count them): the plot then draws them at the edge it clips them to, marked.
struct RobustRange {
  double lo = 0, hi = 0;
  double min = 0, max = 0;  ///< of the finite values
  int above = 0, below = 0;
  bool clipped() const { return above + below > 0; }
};
RobustRange RobustYRange(const std::vector<double>& values, const std::vector<double>& include);

/// A script given to RunGnuplot sets its output with `set output outfile`.
/// Writes dir/<name>.gp (setting `outfile` to '<name>.png' when run by hand) and runs
/// `gnuplot -e "outfile = '<name>.png.partial'" <name>.gp` in dir, then renames the plot to
/// <name>.png (removing the .partial file on failure) (stdin and stdout on /dev/null,
/// stderr to dir/<name>.gnuplot.log, removed on success). Returns false with the reason when
/// gnuplot cannot be started, exits non-zero or is killed by a signal.
bool RunGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script, std::string* error);

/// Runs `gnuplot -c <script> <args...>` in dir with args[0] (ARG1, the output file) replaced by
/// args[0] + ".partial", renamed to args[0] when gnuplot has finished (stdin and stdout on
/// /dev/null, stderr to dir/<script stem>.gnuplot.log, removed on success). The script reads args
/// as ARG1, ARG2, ... Returns false with the reason like RunGnuplot.
bool RunGnuplotScript(const std::filesystem::path& dir, const std::filesystem::path& script,
                      const std::vector<std::string>& args, std::string* error);

}  // namespace etsdre::cli
