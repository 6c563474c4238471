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
