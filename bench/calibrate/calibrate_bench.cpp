// The calibration's cost: the shipped default plan (about 3 minutes) recorded once on a Pioneer
// whose firmware and drive differ from the nominal profile (the direct simulation, which the
// served robot in lockstep reproduces bit for bit), then (a) one Bullet replay of that log and
// (b) the whole fit of the default parameters (firmware stage, Bullet stage, the Jacobian, the
// before/after replays). Reports the fit's CPU time against the 2-minute goal and as a multiple
// of one replay measured in the same run.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "bench/support/ratio_reporter.hpp"
#include "sim/calibrate/excite.hpp"
#include "sim/calibrate/fit.hpp"
#include "sim/calibrate/plan.hpp"
#include "sim/calibrate/replay.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/session/backends.hpp"

namespace {

using namespace tracklab;

const std::filesystem::path kProfile =
    std::filesystem::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/profile.yaml";

const RobotProfile& nominal() {
  static const RobotProfile p = load_profile(kProfile);
  return p;
}

// The default plan recorded on the "real" robot: a slower linear link, softer rotational
// brakes, a weaker integral gain, a stronger motor.
// The "real" robot's numbers where they differ from the nominal profile.
const std::vector<std::pair<std::string, double>> kTruth = {{"firmware.trans_latency", 0.08},
                                                            {"firmware.rot_decel", 1.5},
                                                            {"firmware.trans_accel", 0.33},
                                                            {"firmware.ki", 30},
                                                            {"motor.torque_constant", 0.025}};

double truth_of(const std::string& key, double nominal) {
  for (const auto& [k, v] : kTruth)
    if (k == key) return v;
  return nominal;
}

const calibrate::CommandLog& recorded() {
  static const calibrate::CommandLog log = [] {
    RobotProfile real = nominal();
    for (const auto& [key, value] : kTruth) set_profile_number(real, key, value);
    const auto plan = calibrate::load_plan(std::filesystem::path(TRACKLAB_SOURCE_DIR) /
                                           "worlds/excite/default.yaml");
    auto backend = session::make_sim_backend(real, Scenario::World{}.floor_friction);
    return calibrate::record(*backend, plan, calibrate::identify_backend(*backend, "pioneer3dx"));
  }();
  return log;
}

void replay_bullet(benchmark::State& state) {
  const auto& log = recorded();
  for (auto _ : state)
    benchmark::DoNotOptimize(calibrate::replay(nominal(), log, calibrate::Plant::bullet));
}

void replay_firmware(benchmark::State& state) {
  const auto& log = recorded();
  for (auto _ : state)
    benchmark::DoNotOptimize(calibrate::replay(nominal(), log, calibrate::Plant::firmware));
}

calibrate::FitResult last_fit;
std::map<int, calibrate::FitResult> fit_by_jobs;
std::map<int, double> wall_by_jobs;  // s

// state.range(0): FitOptions::jobs.
void calibrate_default(benchmark::State& state) {
  const std::vector<calibrate::CommandLog> logs{recorded()};
  calibrate::FitOptions o;
  // The default set and the wheel loop's gains and motor constant: ten parameters.
  o.params = calibrate::parse_params(
      "firmware.trans_latency,firmware.rot_latency,firmware.trans_accel,firmware.trans_decel,"
      "firmware.rot_accel,firmware.rot_decel,motor.current_limit,firmware.kp,firmware.ki,"
      "motor.torque_constant");
  o.jobs = static_cast<unsigned>(state.range(0));
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    last_fit = calibrate::fit(nominal(), logs, {}, o);
    wall_by_jobs[static_cast<int>(state.range(0))] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  fit_by_jobs[static_cast<int>(state.range(0))] = last_fit;
  state.counters["replays_firmware"] = last_fit.evaluations_firmware;
  state.counters["replays_bullet"] = last_fit.evaluations_bullet;
}

// Whether the default plan excites a payload: 5 kg on the "real" robot (otherwise nominal),
// body.payload_mass freed alone on the Bullet stage.
calibrate::ParamResult payload_result;
void payload_default(benchmark::State& state) {
  static const calibrate::CommandLog log = [] {
    SimOptions so;
    so.world.floor.friction = Scenario::World{}.floor_friction;
    so.robot.body.payload_mass = 5;
    SimBackend real(nominal(), so);
    return calibrate::record(real,
                             calibrate::load_plan(std::filesystem::path(TRACKLAB_SOURCE_DIR) /
                                                  "worlds/excite/default.yaml"),
                             calibrate::identify_backend(real, "pioneer3dx"));
  }();
  calibrate::FitOptions o;
  o.params = calibrate::parse_params("body.payload_mass");
  o.firmware_stage = false;
  o.bullet_evaluations = 15;
  o.jobs = 2;
  for (auto _ : state) payload_result = calibrate::fit(nominal(), {log}, {}, o).params[0];
}

BENCHMARK(replay_bullet)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(replay_firmware)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(payload_default)->UseRealTime()->Unit(benchmark::kSecond)->Iterations(1);
// Wall time: with jobs > 1 the replays run on other threads than the one timed for CPU.
BENCHMARK(calibrate_default)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

void summary(const tracklab::bench::Timings& timings) {
  tracklab::bench::Timings s;
  for (const auto& [name, sec] : timings) s[name.substr(0, name.find('/'))] = sec;
  std::printf("\n  log: %zu reports (%.0f s)\n", recorded().rows.size(),
              static_cast<double>(recorded().rows.size()) * recorded().period);
  if (s.count("replay_bullet") && s.count("replay_firmware"))
    std::printf("  one replay: bullet %.2f s, firmware %.3f s (%.0fx cheaper)\n",
                s.at("replay_bullet"), s.at("replay_firmware"),
                s.at("replay_bullet") / s.at("replay_firmware"));
  if (!payload_result.spec.key.empty())
    std::printf("  default plan, 5 kg payload: fitted %.3g kg, SE %.3g kg, %s\n",
                payload_result.fitted, payload_result.se,
                payload_result.identifiable ? "identifiable"
                                            : ("unidentifiable: " + payload_result.why).c_str());
  for (const auto& [jobs, sec] : wall_by_jobs)
    std::printf("  calibrate on %d thread(s): %.1f s wall%s\n", jobs, sec,
                s.count("replay_bullet")
                    ? (" = " + std::to_string(std::lround(sec / s.at("replay_bullet"))) +
                       " Bullet replays' worth")
                          .c_str()
                    : "");
  if (fit_by_jobs.count(1) && fit_by_jobs.count(2)) {
    bool same = true;
    for (std::size_t i = 0; i < fit_by_jobs[1].params.size(); ++i)
      same = same && fit_by_jobs[1].params[i].fitted == fit_by_jobs[2].params[i].fitted &&
             fit_by_jobs[1].params[i].se == fit_by_jobs[2].params[i].se;
    std::printf("  jobs 1 and 2: %s\n", same ? "the same fit to the bit" : "FITS DIFFER");
  }
  if (s.count("calibrate_default") && s.count("replay_bullet")) {
    std::printf(
        "  calibrate, %zu parameters (goal < 120 s on 2 cores): %d firmware + %d Bullet replays "
        "run\n",
        last_fit.params.size(), last_fit.evaluations_firmware, last_fit.evaluations_bullet);
    for (const auto& p : last_fit.params)
      std::printf("    %-24s nominal %-10.5g truth %-10.5g fitted %-10.5g SE %-9.2g %s\n",
                  p.spec.key.c_str(), p.nominal, truth_of(p.spec.key, p.nominal), p.fitted, p.se,
                  p.identifiable ? "" : ("unidentifiable: " + p.why).c_str());
    for (const auto& l : last_fit.logs)
      std::printf(
          "  gap nominal -> calibrated: position %.1f -> %.1f mm, heading %.2f -> %.2f "
          "deg, v %.1f -> %.1f mm/s, w %.2f -> %.2f deg/s\n",
          l.before.position * 1e3, l.after.position * 1e3, l.before.heading * 57.2958,
          l.after.heading * 57.2958, l.before.v * 1e3, l.after.v * 1e3, l.before.w * 57.2958,
          l.after.w * 57.2958);
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tracklab::bench::run_with_ratios(argc, argv, summary);
}
