// SPDX-License-Identifier: BSD-3-Clause
// parakin: the command-line front end (docs/cli.md). One file per group of subcommands;
// each registers itself here. Exit status: 0 done; 1 valid input some of which this tool
// could not answer; 2 bad arguments or input (one line on stderr).

#include <iostream>
#include <string>

#include "command.hpp"
#include "parakin/io/model_file.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
  using namespace parakin::cli;
  CLI::App app{
      "parakin: kinematics of three-branch parallel manipulators and the RSI hand controller.\n"
      "Lengths are in the model's unit, angles in radians (docs/cli.md).",
      "parakin"};
  app.require_subcommand(1);
  app.set_version_flag("--version", version_line("parakin"));

  Subcommands commands;
  add_kinematics_commands(app, commands);
#ifdef PARAKIN_HAVE_CALIBRATION
  add_calibration_commands(app, commands);
#endif
  add_monitor_commands(app, commands);
  add_screw_commands(app, commands);
  require_decimal_numbers(app);
  show_defaults(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion& e) {
    std::cout << e.what() << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    const std::vector<std::string> extra = app.remaining();
    if (app.get_subcommands().empty() && !extra.empty() && extra.front().rfind("-", 0) != 0)
      std::cerr << "parakin: unknown subcommand \"" << extra.front() << "\" (see parakin --help)\n";
    else
      std::cerr << "parakin: " << one_line(e.what()) << " (see parakin --help)\n";
    return exit_bad;
  }

  try {
    std::ios::sync_with_stdio(false);
    for (const Subcommand& c : commands)
      if (*c.app) return c.run();
  } catch (const UsageError& e) {
    std::cerr << "parakin: " << one_line(e.what()) << "\n";
  } catch (const parakin::ModelFileError& e) {
    std::cerr << "parakin: " << one_line(e.what()) << "\n";
  }
  return exit_bad;
}
