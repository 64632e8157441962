// What the run loop adds to physics: a 60-s square with each built-in controller through
// TrackingRun (report, compute through the plugin ABI, command, log row formatting, metrics)
// against SimBackend advancing the same 60 s under a constant command. Goal: at most 1.10.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "sim/scenario.hpp"
#include "sim/sim_backend.hpp"
#include "sim/tracking_run.hpp"

namespace {

using namespace tracklab;

constexpr double kDuration = 60;

Scenario scenario(const char* controller) {
  return load_scenario(
      {}, {std::string("controller.name=") + controller, "trajectory.name=square", "duration=60"});
}

void physics_only(benchmark::State& state) {
  const Scenario s = scenario("lacr");
  const RobotProfile profile = load_profile(s.robot.profile);
  for (auto _ : state) {
    SimBackend sim(profile);
    sim.write({0.3, 0.0});
    for (int n = 0; n < 600; ++n) {
      benchmark::DoNotOptimize(sim.read());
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

BENCHMARK(physics_only)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(full_run, lacr, "lacr")->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(full_run, lacr_kinematic, "lacr-kinematic")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK_CAPTURE(full_run, pi, "pi")->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Prints each full run's CPU time as a ratio to physics_only's, measured in the same process.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_name.function_name == "physics_only") {
        base_ = r.GetAdjustedCPUTime();
      } else if (base_ > 0) {
        std::printf("  %-28s %.3f x physics alone (goal <= 1.10)\n", r.benchmark_name().c_str(),
                    r.GetAdjustedCPUTime() / base_);
      }
    }
  }

 private:
  double base_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
}
