// The `tracklab` subcommands; each lives in app/cmd_<name>.cpp and registers itself on the CLI.
#pragma once

#include <CLI/CLI.hpp>

namespace tracklab::cli {

void add_identify_command(CLI::App& app);     // cmd_identify.cpp: reaction-curve FOPDT fit
void add_run_command(CLI::App& app);          // cmd_run.cpp: one scenario, one controller
void add_compare_command(CLI::App& app);      // cmd_compare.cpp: one scenario, many controllers
void add_sweep_command(CLI::App& app);        // cmd_sweep.cpp: many runs over a grid or at random
void add_tune_command(CLI::App& app);         // cmd_tune.cpp: gains searched with NLopt
void add_bench_command(CLI::App& app);        // cmd_bench.cpp: a suite, a leaderboard, statistics
void add_reproduce_command(CLI::App& app);    // cmd_reproduce.cpp: the paper's tables
void add_controllers_command(CLI::App& app);  // cmd_controllers.cpp: list plugins and parameters
void add_plot_command(CLI::App& app);         // cmd_plot.cpp: redraw a run's figures
void add_serve_command(CLI::App& app);        // cmd_serve.cpp: the simulator as an ARCOS server
void add_robot_command(CLI::App& app);        // cmd_robot.cpp: a robot from its URDF (init, check)
void add_excite_command(CLI::App& app);       // cmd_excite.cpp: record an excitation plan
void add_calibrate_command(CLI::App& app);    // cmd_calibrate.cpp: fit the profile to logs
void add_replay_command(CLI::App& app);       // cmd_replay.cpp: a log's commands on the sim

}  // namespace tracklab::cli
