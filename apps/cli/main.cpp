// tracklab: simulate, compare, record and drive trajectory-tracking controllers.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "apps/cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tracklab - trajectory-tracking controllers on a simulated or real Pioneer 3-DX"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "tracklab 0.1.0");
#define TRACKLAB_COMMAND(name) tracklab::cli::add_##name##_command(app);
#include "command_list.inc"
#undef TRACKLAB_COMMAND
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tracklab: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
