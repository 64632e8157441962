// What the run loop adds to physics: a 60-s square with each built-in controller through
// TrackingRun (report, compute through the plugin ABI, command, log row formatting, metrics)
// against SimBackend replaying the same commands open loop. Goal: at most 1.10.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>
#include <vector>

#include "bench/support/ratio_reporter.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/physics/sim_backend.hpp"

namespace {

using namespace tracklab;

constexpr double kDuration = 60;

Scenario scenario(const char* controller) {
  return load_scenario(
      {}, {std::string("controller.name=") + controller, "trajectory.name=square", "duration=60"});
}

// The commands a controller sends on the square, recorded once outside any timing.
std::vector<Twist2> record_commands(const char* controller) {
  const Scenario s = scenario(controller);
  Controller ctl = Controller::load(controller);
  auto reference = make_trajectory(s.trajectory.name, s.trajectory.params);
  SimBackend sim(load_profile(s.robot.profile));
  ctl.configure({}, s.T, sim.limits());
  RunConfig config;
  config.T = s.T;
  config.duration = kDuration - s.T;
  TrackingRun run(sim, ctl, *reference, config);
  std::vector<Twist2> commands;
  while (!run.done()) {
    if (auto row = run.step()) commands.push_back({row->v_cmd, row->w_cmd});
    run.advance();
  }
  return commands;
}

// Physics alone: the same robot driven open loop by the same command sequence, so the contact
// work (straights, turns) is the same as in the closed-loop run it is compared with.
void physics_only(benchmark::State& state, const char* controller) {
  const Scenario s = scenario(controller);
  const RobotProfile profile = load_profile(s.robot.profile);
  const std::vector<Twist2> commands = record_commands(controller);
  for (auto _ : state) {
    SimBackend sim(profile);
    for (const Twist2& c : commands) {
      benchmark::DoNotOptimize(sim.read());
      sim.write(c);
      sim.advance(s.T);
    }
  }
  state.counters["sim_s_per_s"] =
      benchmark::Counter(kDuration * state.iterations(), benchmark::Counter::kIsRate);
}

void full_run(benchmark::State& state, const char* controller) {
  const Scenario s = scenario(controller);
  const RobotProfile profile = load_profile(s.robot.profile);
  Controller ctl = Controller::load(controller);
  auto reference = make_trajectory(s.trajectory.name, s.trajectory.params);
  RunConfig config;
  config.T = s.T;
  config.duration = kDuration - s.T;  // 600 periods, as physics_only
  std::size_t bytes = 0;
  for (auto _ : state) {
    SimBackend sim(profile);
    ctl.configure({}, s.T, sim.limits());
    TrackingRun run(sim, ctl, *reference, config);
    while (!run.done()) {
      if (auto row = run.step()) bytes += format_log_row(*row).size();
      run.advance();
    }
    benchmark::DoNotOptimize(run.metrics());
  }
  benchmark::DoNotOptimize(bytes);
  state.counters["sim_s_per_s"] =
      benchmark::Counter(kDuration * state.iterations(), benchmark::Counter::kIsRate);
}

#define TRACKLAB_RUN_BENCH(id, name)                                                      \
  BENCHMARK_CAPTURE(physics_only, id, name)->Unit(benchmark::kMillisecond)->MinTime(2.0); \
  BENCHMARK_CAPTURE(full_run, id, name)->Unit(benchmark::kMillisecond)->MinTime(2.0)
TRACKLAB_RUN_BENCH(lacr, "lacr");
TRACKLAB_RUN_BENCH(lacr_kinematic, "lacr-kinematic");
TRACKLAB_RUN_BENCH(pi, "pi");

// Each full run's CPU time as a ratio to physics_only with the same controller's commands.
void summary(const tracklab::bench::Timings& s) {
  std::printf("\n");
  for (const auto& [name, sec] : s) {
    if (name.rfind("full_run/", 0) != 0) continue;
    const auto base = s.find("physics_only/" + name.substr(9));
    if (base != s.end())
      std::printf("  %-28s %.3f x physics alone (goal <= 1.10)\n", name.c_str(),
                  sec / base->second);
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tracklab::bench::run_with_ratios(argc, argv, summary);
}
