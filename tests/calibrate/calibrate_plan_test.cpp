// Excitation plans: the shipped default's length, footprint and segments; the footprint by hand;
// a plan outside the space and bad plan files refused with the file, line and key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "sim/calibrate/plan.hpp"
#include "tests/support/expect_error.hpp"

namespace tracklab::calibrate {
namespace {

const std::filesystem::path kDefault =
    std::filesystem::path(TRACKLAB_SOURCE_DIR) / "worlds/excite/default.yaml";

std::string error_of(const std::string& text) {
  try {
    parse_plan(text, "plan.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Where the commands of [first, first + count) take a unicycle from (0, 0, 0), step by step.
Pose2 integrate(const ExcitePlan& p, std::size_t first, std::size_t count) {
  Pose2 q;
  for (std::size_t i = first; i < first + count; ++i) {
    const Twist2& c = p.commands[i];
    // Midpoint heading: exact for the straight and turn-in-place commands, O(dt^2) for arcs.
    q.x += c.v * p.period * std::cos(q.theta + 0.5 * c.w * p.period);
    q.y += c.v * p.period * std::sin(q.theta + 0.5 * c.w * p.period);
    q.theta += c.w * p.period;
  }
  return q;
}

TEST(CalibratePlan, TheDefaultPlanLastsAboutThreeMinutesAndFitsThreeByThreeMetres) {
  const ExcitePlan p = load_plan(kDefault);
  EXPECT_EQ(p.period, 0.1);
  EXPECT_GT(p.duration(), 150);
  EXPECT_LT(p.duration(), 210);
  EXPECT_NO_THROW(check_space(p, 3, 3, kBodyMargin));
  // Every kind the calibration relies on is there.
  for (const char* type : {"step", "ramp", "arc", "stop_and_go", "chirp", "square", "rest"}) {
    bool found = false;
    for (const auto& s : p.segments) found = found || s.type == type;
    EXPECT_TRUE(found) << type;
  }
}

TEST(CalibratePlan, EverySegmentOfTheDefaultPlanReturnsNearItsStart) {
  const ExcitePlan p = load_plan(kDefault);
  for (const PlanSegment& s : p.segments) {
    const Pose2 end = integrate(p, s.first, s.count);
    // Out-and-back segments (steps, ramps, arcs, chirps) retrace themselves and the square
    // closes on itself: back at the start to rounding.
    EXPECT_LT(std::hypot(end.x, end.y), 1e-9) << s.name;
    EXPECT_LT(std::abs(std::remainder(end.theta, 2 * std::numbers::pi)), 1e-9) << s.name;
  }
}

TEST(CalibratePlan, TheFootprintIsTheIntegratedPathGrownByTheBody) {
  // 0.5 m/s for 2 s, rest, back: the path spans 1 m along x and nothing across.
  const ExcitePlan p = parse_plan(
      "name: t\nperiod: 0.1\nsegments:\n  - {type: step, v: 0.5, hold: 2, rest: 1}\n", "t.yaml");
  ASSERT_EQ(p.commands.size(), 60u);
  const Footprint f = footprint(p, 0.3);
  EXPECT_NEAR(f.x_max, 1.0, 1e-12);
  EXPECT_NEAR(f.x_min, 0.0, 1e-12);
  EXPECT_NEAR(f.width(), 1.6, 1e-12);
  EXPECT_NEAR(f.height(), 0.6, 1e-12);
  EXPECT_NEAR(f.end_distance, 0, 1e-12);
  // A quarter turn in place at 0.5 rad/s takes pi s: 31 periods (rounded), turning back again.
  const ExcitePlan turn = parse_plan(
      "name: t\nperiod: 0.1\nsegments:\n  - {type: step, w: 0.5, hold: 3.1, rest: 0}\n", "t.yaml");
  EXPECT_EQ(turn.commands.size(), 62u);
  EXPECT_NEAR(footprint(turn, 0).width(), 0, 1e-12);
}

TEST(CalibratePlan, APlanOutsideTheSpaceIsRefusedNamingItsSize) {
  const ExcitePlan p =
      parse_plan("name: long\nperiod: 0.1\nsegments:\n  - {type: step, v: 0.5, hold: 6, rest: 1}\n",
                 "long.yaml");
  // 3 m of path plus 0.6 m of body is 3.6 m: a 3 x 3 room cannot hold it, a 4 x 1 one can.
  test::expect_error([&] { check_space(p, 3, 3, 0.3); },
                     {"long.yaml: the plan needs 3.60 m x 0.60 m"});
  EXPECT_NO_THROW(check_space(p, 4, 1, 0.3));
  test::expect_error<std::invalid_argument>([] { parse_space("3by3", "--space"); },
                                            {"--space: expected WxH", "'3by3'"});
  test::expect_error<std::invalid_argument>([] { parse_space("3x-1", "--space"); },
                                            {"--space: expected WxH"});
  EXPECT_EQ(parse_space("2.5x4", "--space"), std::make_pair(2.5, 4.0));
}

TEST(CalibratePlan, BadPlansAreRefusedNamingTheFileLineAndKey) {
  EXPECT_NE(
      error_of("name: a\nperiod: 0.1\nsegments:\n  - {type: step, v: 0.1, hold: 1, speed: 2}\n")
          .find("plan.yaml:4:"),
      std::string::npos);
  EXPECT_NE(
      error_of("name: a\nperiod: 0.1\nsegments:\n  - {type: step, v: 0.1, hold: 1, speed: 2}\n")
          .find("segments.0.speed: unknown key"),
      std::string::npos);
  EXPECT_NE(
      error_of("name: a\nperiod: 0.1\nsegments:\n  - {type: jump}\n").find("expected one of rest"),
      std::string::npos);
  EXPECT_NE(error_of("name: a\nperiod: 0.1\nsegments:\n  - {type: step, v: 9, hold: 1}\n")
                .find("segments.0.v: expected a number in [-1.5, 1.5] m/s, got 9"),
            std::string::npos);
  EXPECT_NE(error_of("name: a\nperiod: 0.1\nsegments: []\n").find("segments: expected a non-empty"),
            std::string::npos);
  EXPECT_NE(error_of("name: a\nsegments:\n  - {type: rest, duration: 1}\n")
                .find("period: missing required key"),
            std::string::npos);
  EXPECT_NE(error_of("name: a\nperiod: 0.1\nsegments:\n  - {type: square, side: 1, v: 0.3, w: 0.5, "
                     "direction: up}\n")
                .find("expected ccw or cw"),
            std::string::npos);
}

}  // namespace
}  // namespace tracklab::calibrate
