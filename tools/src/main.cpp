// gridwalk: one program, one subcommand per stage. Exit codes: 0 success, 2 bad input or usage,
// 1 an internal failure.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "cli_util.hpp"
#include "gridwalk/core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gridwalk: stereo vision, 3D grid maps and whole-body walking through narrow gates"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("gridwalk 0.1.0"));
  gridwalk::tools::add_stereo_commands(app);
  gridwalk::tools::add_map_commands(app, app.get_subcommand("bench"));
  gridwalk::tools::add_loco_commands(app, app.get_subcommand("bench"));
  gridwalk::tools::add_sim_commands(app);
  gridwalk::tools::add_odometry_commands(app);
  gridwalk::tools::add_sweep_commands(app);
  // An unknown command gets its own message (CLI11 would only say that one is required).
  bool known = argc < 2 || argv[1][0] == '-';
  for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->get_name() == argv[1];
  if (!known) {
    std::cerr << "gridwalk: error: unknown command '" << argv[1] << "' (commands:";
    for (const CLI::App* sub : app.get_subcommands({})) std::cerr << " " << sub->get_name();
    std::cerr << ")" << std::endl;
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "gridwalk: error: " << e.what() << std::endl;
    return 2;
  }
  gridwalk::tools::install_interrupt_handler();
  const gridwalk::tools::CommandFn* command = gridwalk::tools::selected_command(app);
  if (!command) {
    std::cerr << "gridwalk: error: no command given (see gridwalk --help)" << std::endl;
    return 2;
  }
  try {
    return (*command)();
  } catch (const gridwalk::InputError& e) {
    std::cerr << "gridwalk: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "gridwalk: internal error: " << e.what() << std::endl;
    return 1;
  }
}
