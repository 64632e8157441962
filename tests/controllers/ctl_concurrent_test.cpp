// The thread-safety contract of controller.h, checked on the built-ins: many threads load the
// same plugin at once (concurrent dlopen through the host) and each runs its own instance with
// its own gains through the design model. Any shared mutable state (a global, a static, the
// host's loader) would make some thread's run differ from the same run done alone, bit for bit.
#include <gtest/gtest.h>

#include <barrier>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "sim/experiment/controller_plugin.hpp"
#include "tests/controllers/closed_loop.hpp"

namespace tracklab {
namespace {

const RobotLimits kLimits{1.2, 5.0};
constexpr int kThreads = 8;
constexpr double kDuration = 20;  // s: 201 periods, every edge of the square's first side

// Thread i's gains: a different k_x per thread, so a state leak between instances shows.
ControllerParams params_for(int i) {
  return {{"k_x", std::to_string(0.5 + 0.05 * i)}};
}

// The run's every output as raw bits.
std::vector<tl_controller_output> run_once(const std::string& name, int i) {
  Controller c = Controller::load(name);
  c.configure(params_for(i), 0.1, kLimits);
  c.reset();
  const test::RunResult r = test::ClosedLoop{}.run(c, test::square(), kDuration);
  std::vector<tl_controller_output> out;
  for (const auto& s : r.samples) out.push_back(s.out);
  return out;
}

bool same_bits(const std::vector<tl_controller_output>& a,
               const std::vector<tl_controller_output>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(tl_controller_output)) == 0;
}

class Concurrent : public ::testing::TestWithParam<const char*> {};

TEST_P(Concurrent, InstancesOnThreadsMatchTheSameRunsAlone) {
  const std::string name = GetParam();
  std::vector<std::vector<tl_controller_output>> alone(kThreads);
  for (int i = 0; i < kThreads; ++i) alone[i] = run_once(name, i);
  // Different gains give different runs, or the comparison below would prove nothing.
  ASSERT_FALSE(same_bits(alone[0], alone[1]));

  std::vector<std::vector<tl_controller_output>> together(kThreads);
  std::vector<std::string> errors(kThreads);
  std::barrier start(kThreads);
  {
    std::vector<std::jthread> threads;
    for (int i = 0; i < kThreads; ++i)
      threads.emplace_back([&, i] {
        start.arrive_and_wait();  // every thread's dlopen at the same moment
        try {
          for (int round = 0; round < 3; ++round) together[i] = run_once(name, i);
        } catch (const std::exception& e) {
          errors[i] = e.what();
        }
      });
  }
  for (int i = 0; i < kThreads; ++i) {
    EXPECT_EQ(errors[i], "") << "thread " << i;
    EXPECT_TRUE(same_bits(together[i], alone[i])) << name << ", thread " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(BuiltIns, Concurrent, ::testing::Values("lacr", "lacr-kinematic", "pi"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

}  // namespace
}  // namespace tracklab
