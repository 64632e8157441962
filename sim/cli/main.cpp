// tracklab: simulate, compare, record and drive trajectory-tracking controllers.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/cli/commands.hpp"
#include "sim/cli/exit_guard.hpp"
#include "sim/cli/options.hpp"
#include "sim/session/version.hpp"

namespace {

int run_main(int argc, char** argv) {
  CLI::App app{"tracklab - trajectory-tracking controllers on a simulated or real Pioneer 3-DX"};
  app.require_subcommand(1);
  app.formatter(tracklab::cli::help_formatter());  // before the commands: they copy it
  app.set_version_flag("--version",
                       std::string("tracklab ") + tracklab::session::tracklab_version());
  // Where package:// meshes are found, for every command: put in front of ROS_PACKAGE_PATH,
  // which the URDF loader reads (as ROS tools do). Accepted after the subcommand too.
  app.fallthrough();
  app.add_option("--package-path",
                 "Folders holding the URDFs' packages (package:// URIs), DIR[:DIR]")
      ->each([](const std::string& dirs) {
        const char* old = std::getenv("ROS_PACKAGE_PATH");
        const std::string value = old && *old ? dirs + ":" + old : dirs;
        setenv("ROS_PACKAGE_PATH", value.c_str(), 1);
      });
#define TRACKLAB_COMMAND(name) tracklab::cli::add_##name##_command(app);
#include "command_list.inc"
#undef TRACKLAB_COMMAND
  tracklab::cli::check_numeric_flags(app);
  if (argc > 1) {
    if (const std::string m = tracklab::cli::unknown_command_message(app, argv[1]); !m.empty()) {
      std::fprintf(stderr, "tracklab: error: %s\nRun with --help for more information.\n",
                   m.c_str());
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version (exit code 0) and a command's own exit code go through CLI11; a bad
    // flag or value is an error like any other: plain words and exit code 1.
    if (e.get_exit_code() == 0 || dynamic_cast<const CLI::RuntimeError*>(&e)) return app.exit(e);
    std::fprintf(stderr, "tracklab: error: %s\nRun with --help for more information.\n",
                 tracklab::cli::parse_error_message(e).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tracklab: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const int rc = run_main(argc, argv);
  tracklab::cli::guarded_exit_code(rc);  // run, compare, reproduce: the command has finished
  return rc;
}
