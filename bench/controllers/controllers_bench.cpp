// compute() per call for each built-in through the host loader (goal: under 1 us), printed at
// the end as a ratio to an empty plugin's compute() through the same loader in the same run.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench/support/ratio_reporter.hpp"
#include "sim/experiment/controller_plugin.hpp"

namespace {

using tracklab::Controller;

// A lap of a 4 m circle at 0.3 m/s with the robot slightly off it, so every branch is live.
std::vector<tl_controller_input> inputs() {
  std::vector<tl_controller_input> out(1024);
  for (size_t n = 0; n < out.size(); ++n) {
    tl_controller_input& in = out[n];
    in.n = n;
    in.t = 0.1 * n;
    for (int k = 0; k < TRACKLAB_REF_HORIZON; ++k) {
      const double phi = 0.3 * (in.t + 0.1 * k) / 4;
      in.x_ref[k] = 4 * std::sin(phi), in.y_ref[k] = 4 - 4 * std::cos(phi);
    }
    in.x = in.x_ref[0] - 0.02 * std::sin(0.1 * n), in.y = in.y_ref[0] + 0.03;
    in.theta = 0.3 * in.t / 4 + 0.05 * std::cos(0.2 * n);
    in.v = 0.3 + 0.01 * std::sin(0.3 * n), in.w = 0.075;
  }
  return out;
}

void compute(benchmark::State& state, const std::string& plugin) {
  Controller c = Controller::load(plugin);
  c.configure({}, 0.1, {1.2, 5.236});
  const auto in = inputs();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.compute(in[i]));
    if (++i == in.size()) i = 0, c.reset();
  }
}

// Each built-in's time per call over the empty plugin's, from the same run.
void summary(const tracklab::bench::Timings& s) {
  const auto base = s.find("compute/empty");
  if (base == s.end()) return;
  std::printf("\ncompute() per call, ratio to the empty plugin (%.1f ns) in this run:\n",
              base->second * 1e9);
  for (const auto& [name, sec] : s)
    std::printf("  %-24s %8.1f ns  x%.2f  %s\n", name.c_str(), sec * 1e9, sec / base->second,
                sec < 1e-6 ? "(< 1 us goal met)" : "(over the 1 us goal)");
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("compute/empty", compute, std::string(CTL_BENCH_EMPTY_PLUGIN))
      ->Unit(benchmark::kNanosecond);
  for (const char* name : {"lacr-kinematic", "lacr", "pi"})
    benchmark::RegisterBenchmark((std::string("compute/") + name).c_str(), compute,
                                 std::string(name))
        ->Unit(benchmark::kNanosecond);
  return tracklab::bench::run_with_ratios(argc, argv, summary);
}
