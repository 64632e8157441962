// `tracklab excite --backend arcos` under the safety of `run`, against the hand-calculable
// RampRobot served in lockstep in this process, read from the robot's side of the wire: no
// set-point above the caps or the soft start's ramp, the fence braking an excitation that leaves
// it (exit code 3, nothing recorded), and a cap above the top speed refused before ENABLE.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <string>
#include <vector>

#include "tests/hardware/recording_robot.hpp"
#include "tests/support/cli.hpp"

namespace tracklab::arcos {
namespace {

namespace fs = std::filesystem;
using testing::Event;
using Served = testing::ServedRecording;

constexpr double kDeg = std::numbers::pi / 180;

// 0.5 s at rest, a linear step of 0.5 m/s out and back (2 s each way), a turn of 1 rad/s out and
// back (1.5 s each way): both faster than the caps below.
const char* kFastPlan = R"(name: fast
period: 0.1
segments:
  - {type: rest, duration: 0.5}
  - {type: step, v: 0.5, hold: 2, rest: 0.5}
  - {type: step, w: 1.0, hold: 1.5, rest: 0.5}
)";

// 0.5 s at rest, then 0.3 m/s straight ahead for 6 s (1.8 m) and back.
const char* kLongPlan = R"(name: long
period: 0.1
segments:
  - {type: rest, duration: 0.5}
  - {type: step, v: 0.3, hold: 6, rest: 1}
)";

class CliExciteSafety : public test::CliTest {
 protected:
  Served served_;
  fs::path plan(const char* name, const char* text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  test::Result excite(const fs::path& plan, const std::string& flags, const fs::path& out) {
    return test::tracklab(
        "excite --backend arcos --lockstep --connect 127.0.0.1:" + std::to_string(served_.port) +
        " --plan " + plan.string() + " " + flags + " --out " + out.string() + " 2>&1");
  }
};

// --max-v 0.25 --max-w 0.5 and the default 1 s soft start on arcos: every VEL and RVEL that
// reached the robot is within cap * min(1, (t - t0) / 1 s) (t0: ENABLE; half a wire unit of
// rounding), and the caps are reached (the plan asks for twice as much). SETV 250 mm/s and
// SETRV floor(28.65) = 28 deg/s come before the first motion, and the log is written.
TEST_F(CliExciteSafety, NoSetPointAboveTheCapsAndTheSoftStartRamps) {
  const fs::path out = dir_ / "caps";
  const auto r = excite(plan("fast.yaml", kFastPlan), "--max-v 0.25 --max-w 0.5", out);
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "excite.csv"));
  const std::vector<Event> ev = served_.robot.events();
  double t0 = -1;
  std::size_t first_move = ev.size(), caps = ev.size();
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (ev[i].kind == Event::kEnable && ev[i].a == 1 && t0 < 0) t0 = ev[i].t;
    if (ev[i].kind == Event::kCommand && (ev[i].a != 0 || ev[i].b != 0) && first_move == ev.size())
      first_move = i;
    if (ev[i].kind == Event::kMaxSpeeds && first_move == ev.size()) caps = i;
  }
  ASSERT_GE(t0, 0);
  ASSERT_LT(caps, first_move);
  EXPECT_NEAR(ev[caps].a, 0.25, 1e-12);
  EXPECT_NEAR(ev[caps].b, 28 * kDeg, 1e-12);
  double peak_v = 0, peak_w = 0;
  for (const Event& e : ev) {
    if (e.kind != Event::kCommand) continue;
    const double ramp = std::clamp(e.t - t0, 0.0, 1.0);
    EXPECT_LE(std::abs(e.a), 0.25 * ramp + 0.0005) << "t = " << e.t - t0;
    EXPECT_LE(std::abs(e.b), 0.5 * ramp + 0.5 * kDeg) << "t = " << e.t - t0;
    peak_v = std::max(peak_v, std::abs(e.a));
    peak_w = std::max(peak_w, std::abs(e.b));
  }
  EXPECT_NEAR(peak_v, 0.25, 0.0005);
  EXPECT_NEAR(peak_w, 0.5, 0.5 * kDeg);
  EXPECT_FALSE(served_.robot.enabled());
}

// The fence at x = 1 m, the plan driving 1.8 m at 0.3 m/s (RampRobot: 0.3 m/s^2 both ways):
// seen at most a period late (0.03 m), braked in v^2 / (2 decel) = 0.15 m on zero set-points with
// the motors on, then stopped; exit code 3 as `run` gives it, and no excite.csv.
TEST_F(CliExciteSafety, TheFenceBrakesAnExcitationThatLeavesItAndNothingIsRecorded) {
  const fs::path out = dir_ / "fenced";
  const auto r = excite(plan("long.yaml", kLongPlan), "--soft-start 0 --fence -1,-1,1,1", out);
  EXPECT_EQ(r.rc, 3) << r.output;
  EXPECT_NE(r.output.find("left the fence -1,-1,1,1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the robot was stopped"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "excite.csv"));
  EXPECT_FALSE(fs::exists(out / "excite.yaml"));
  const double x = served_.robot.pose().x;
  EXPECT_GT(x, 1.0);
  EXPECT_LT(x, 1.0 + 0.3 * 0.1 + 0.3 * 0.3 / (2 * 0.3) + 1e-3);
  EXPECT_NEAR(served_.robot.speed().v, 0, 1e-9);
  EXPECT_FALSE(served_.robot.enabled());
  // Braked on zeros: from the last non-zero set-point to ENABLE 0, about 1 s of periods.
  const std::vector<Event> ev = served_.robot.events();
  std::size_t last_move = 0, disable = ev.size();
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (ev[i].kind == Event::kCommand && ev[i].a != 0) last_move = i;
    if (ev[i].kind == Event::kEnable && ev[i].a == 0) disable = i;
  }
  std::size_t zeros = 0;
  for (std::size_t i = last_move + 1; i < disable; ++i) zeros += ev[i].kind == Event::kCommand;
  EXPECT_GE(zeros, 2u * 9u);
  // ... and the stop once at rest: well before the plan's end (8 s of it left at the crossing).
  EXPECT_LE(zeros, 2u * 15u);
}

// The default fence on arcos is the plan's footprint grown by 1 m: the plan above drives to
// x = 1.8 m, so the fence reaches x = 2.8 m, and the same excitation completes inside it.
TEST_F(CliExciteSafety, TheDefaultFenceHoldsThePlan) {
  const fs::path out = dir_ / "default";
  const auto r = excite(plan("long.yaml", kLongPlan), "", out);
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_TRUE(std::regex_search(r.output, std::regex(R"(fence -1,-1,2\.8\d*,1\n)"))) << r.output;
  EXPECT_TRUE(fs::exists(out / "excite.csv"));
}

// CONFIG's TransVelMax is 1000 mm/s: --max-v 1.5 is refused naming the flag and the top speed,
// with the robot connected but never enabled and nothing written.
TEST_F(CliExciteSafety, ACapAboveTheTopSpeedIsRefusedBeforeTheMotorsAreOn) {
  const fs::path out = dir_ / "refused";
  const auto r = excite(plan("fast.yaml", kFastPlan), "--max-v 1.5", out);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--max-v: 1.5 m/s is above the robot's top speed 1 m/s"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(served_.robot.ever_enabled());
  EXPECT_FALSE(fs::exists(out / "excite.csv"));
}

}  // namespace
}  // namespace tracklab::arcos
