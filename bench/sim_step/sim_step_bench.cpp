// Cost of one simulated second: SimBackend (the profile's physics + motor model + firmware at its
// servo rate) against a bare loop stepping the same multibody, loaded by the same loader with the
// same options, under a trivial wheel-speed torque law. Printed at the end: the ratio (goal <= 1.2)
// and each one's real-time factor (goal >= 150).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>

#include "bench/support/ratio_reporter.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/physics/urdf_multibody.hpp"
#include "sim/physics/world.hpp"
#include "sim/robot/motor.hpp"
#include "sim/robot/profile.hpp"

namespace {

using namespace tracklab;

const std::string kProfile = std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/profile.yaml";

// The same multibody SimRobot builds: same URDF, armature, start height.
void bare_bullet(benchmark::State& state) {
  const RobotProfile profile = load_profile(kProfile);
  World world;
  MultiBodyOptions opt;
  opt.base_pose.translation() = Eigen::Vector3d(0, 0, 0.0975);
  const double armature = Motor(profile.motor).reflected_inertia();
  opt.joint_armature[profile.left_wheel_joint] = armature;
  opt.joint_armature[profile.right_wheel_joint] = armature;
  UrdfMultiBody robot(world, load_urdf(profile.urdf), opt);
  const int l = robot.model().joint_index(profile.left_wheel_joint);
  const int r = robot.model().joint_index(profile.right_wheel_joint);
  const double w_ref = 0.3 / 0.0975;  // rad/s: the same 0.3 m/s cruise the backend runs
  world.add_pre_step([&](std::int64_t) {
    robot.add_joint_torque(l, 2.0 * (w_ref - robot.joint_velocity(l)));
    robot.add_joint_torque(r, 2.0 * (w_ref - robot.joint_velocity(r)));
  });
  for (int k = 0; k < 2000; ++k) world.step();  // up to speed before timing
  for (auto _ : state)
    for (int k = 0; k < 1000; ++k) world.step();
  benchmark::DoNotOptimize(robot.base_pose());
}

// `accurate`: the 1 kHz reference settings (PhysicsParams' defaults: 1 kHz, 10 cone sweeps, caster
// friction as joint motors), to compare with the profile's in the same run.
void sim_backend_with(benchmark::State& state, bool accurate) {
  RobotProfile profile = load_profile(kProfile);
  if (accurate) profile.physics = PhysicsParams{};
  SimBackend sim(profile);
  auto second = [&] {
    for (int k = 0; k < 10; ++k) {
      sim.write({0.3, 0});
      sim.advance(0.1);
      benchmark::DoNotOptimize(sim.read());
    }
  };
  second();
  second();
  for (auto _ : state) second();
}

void sim_backend(benchmark::State& state) {
  sim_backend_with(state, false);
}

void sim_backend_1khz(benchmark::State& state) {
  sim_backend_with(state, true);
}

// The real-time factors and the ratio, from the same run. The overhead ratio compares like with
// like: the bare loop steps Bullet at 1 kHz with the URDF's caster joint motors, as SimBackend
// does at the 1 kHz reference settings (sim_backend_1khz); sim_backend is the profile's physics.
void summary(const tracklab::bench::Timings& s) {
  const auto base = s.find("sim_second/bare_bullet");
  const auto sim = s.find("sim_second/sim_backend");
  const auto accurate = s.find("sim_second/sim_backend_1khz");
  if (base == s.end() || sim == s.end() || accurate == s.end()) return;
  std::printf("\none simulated second, CPU time in this run:\n");
  std::printf("  bare Bullet loop, 1 kHz          %8.3f ms  real-time factor %6.0f\n",
              1e3 * base->second, 1.0 / base->second);
  std::printf("  SimBackend, 1 kHz reference     %8.3f ms  real-time factor %6.0f\n",
              1e3 * accurate->second, 1.0 / accurate->second);
  std::printf(
      "  SimBackend, the profile's        %8.3f ms  real-time factor %6.0f  (goal >= 150: "
      "%s); %.2fx faster than at 1 kHz\n",
      1e3 * sim->second, 1.0 / sim->second, 1.0 / sim->second >= 150 ? "met" : "missed",
      accurate->second / sim->second);
  std::printf("  ratio SimBackend (1 kHz reference) / bare = %.3f  (goal <= 1.2: %s)\n",
              accurate->second / base->second,
              accurate->second / base->second <= 1.2 ? "met" : "missed");
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("sim_second/bare_bullet", bare_bullet)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("sim_second/sim_backend", sim_backend)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("sim_second/sim_backend_1khz", sim_backend_1khz)
      ->Unit(benchmark::kMillisecond);
  return tracklab::bench::run_with_ratios(argc, argv, summary);
}
