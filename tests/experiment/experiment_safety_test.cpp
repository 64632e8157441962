// The host's guard on its own: the caps, the soft start's ramp and the rate limits, the time
// clamped, the fence and the deadline count, each against a hand calculation.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/experiment/safety.hpp"
#include "sim/experiment/trajectory.hpp"
#include "tests/support/expect_error.hpp"

namespace tracklab {
namespace {

using test::expect_error;

constexpr double kT = 0.1;  // s, the control period

TEST(CommandLimiter, ClampsToTheSpeedCapsKeepingTheSign) {
  CommandLimits l;
  l.v_max = 0.3, l.w_max = 0.5;
  CommandLimiter lim(l);
  Twist2 out = lim.apply(0, kT, {1.0, -2.0});
  EXPECT_EQ(out.v, 0.3);
  EXPECT_EQ(out.w, -0.5);
  EXPECT_TRUE(lim.clamped());
  out = lim.apply(kT, kT, {-0.2, 0.1});  // inside the caps: sent as it is
  EXPECT_EQ(out.v, -0.2);
  EXPECT_EQ(out.w, 0.1);
  EXPECT_FALSE(lim.clamped());
}

TEST(CommandLimiter, TheSoftStartRampsTheCapsFromZero) {
  CommandLimits l;
  l.v_max = 0.4, l.w_max = 1.0, l.soft_start = 1.0;
  CommandLimiter lim(l);
  // cap(t) = cap * t / S for t < S: 0 at t = 0, 0.1 m/s and 0.25 rad/s at 0.25 s, full from 1 s.
  EXPECT_EQ(lim.apply(0, kT, {1, 1}).v, 0.0);
  const Twist2 quarter = lim.apply(0.25, kT, {1, -1});
  EXPECT_NEAR(quarter.v, 0.1, 1e-15);
  EXPECT_NEAR(quarter.w, -0.25, 1e-15);
  EXPECT_EQ(lim.apply(1.0, kT, {1, 1}).v, 0.4);
  EXPECT_EQ(lim.apply(3.0, kT, {1, 1}).v, 0.4);
  // Without a cap the ramp has nothing to scale: no cap of 0 * inf.
  CommandLimits none;
  none.soft_start = 1.0;
  CommandLimiter free(none);
  EXPECT_EQ(free.apply(0, kT, {2, 3}).v, 2.0);
  EXPECT_FALSE(free.clamped());
}

TEST(CommandLimiter, RateLimitsAgainstThePreviousCommandSent) {
  CommandLimits l;
  l.accel = 0.5, l.alpha = 2.0;  // per 0.1 s: 0.05 m/s and 0.2 rad/s
  CommandLimiter lim(l);
  Twist2 a = lim.apply(0, kT, {0.3, -1.0});
  EXPECT_NEAR(a.v, 0.05, 1e-15);
  EXPECT_NEAR(a.w, -0.2, 1e-15);
  Twist2 b = lim.apply(kT, kT, {0.3, -1.0});
  EXPECT_NEAR(b.v, 0.10, 1e-15);
  EXPECT_NEAR(b.w, -0.4, 1e-15);
  Twist2 c = lim.apply(2 * kT, kT, {0.0, 0.0});  // slowing down is limited the same way
  EXPECT_NEAR(c.v, 0.05, 1e-15);
  EXPECT_NEAR(c.w, -0.2, 1e-15);
  lim.reset();
  EXPECT_NEAR(lim.apply(3 * kT, kT, {-1, 0}).v, -0.05, 1e-15);  // from rest again
}

TEST(CommandLimiter, ANonFiniteCommandPassesForTheBackendToRefuse) {
  CommandLimits l;
  l.v_max = 0.3;
  CommandLimiter lim(l);
  EXPECT_TRUE(std::isnan(lim.apply(0, kT, {NAN, 0}).v));
}

TEST(CheckLimits, NamesTheKeyAndRefusesACapAboveTheTopSpeed) {
  const RobotLimits robot{1.2, 5.0};
  CommandLimits l;
  EXPECT_NO_THROW(check_limits(l, robot));
  l.v_max = 1.2;  // at the top speed: allowed
  EXPECT_NO_THROW(check_limits(l, robot));
  l.v_max = 1.5;
  expect_error([&] { check_limits(l, robot); },
               {"limits.max_v", "1.5 m/s", "above the robot's top speed 1.2 m/s"});
  l.v_max = 0.3, l.w_max = 6;
  expect_error([&] { check_limits(l, robot); }, {"limits.max_w", "6 rad/s", "5 rad/s"});
  l.w_max = 1, l.accel = -1;
  expect_error([&] { check_limits(l, robot); }, {"limits.max_accel", "expected a number > 0"});
  l.accel = 1, l.soft_start = -1;
  expect_error([&] { check_limits(l, robot); }, {"limits.soft_start", ">= 0"});
}

TEST(EffectiveLimits, TheRobotsTopSpeedsWhereTheUserSetNone) {
  CommandLimits l;
  l.w_max = 0.5;
  const CommandLimits e = effective_limits(l, {1.2, 5.0});
  EXPECT_EQ(e.v_max, 1.2);
  EXPECT_EQ(e.w_max, 0.5);
  EXPECT_EQ(e.accel, CommandLimits::none);
  const RobotLimits c = capped({1.2, 5.0}, l);
  EXPECT_EQ(c.v_max, 1.2);
  EXPECT_EQ(c.w_max, 0.5);
}

TEST(SaturationWatch, TotalAndLongestStretch) {
  SaturationWatch w;
  // Clamped in periods 0-2 (0.3 s), free in 3, clamped in 4-8 (0.5 s from t = 0.4).
  const bool flags[] = {true, true, true, false, true, true, true, true, true, false};
  for (int k = 0; k < 10; ++k) w.add(k * kT, kT, flags[k]);
  EXPECT_NEAR(w.total(), 0.8, 1e-12);
  EXPECT_NEAR(w.longest(), 0.5, 1e-12);
  EXPECT_NEAR(w.longest_from(), 0.4, 1e-12);
}

TEST(Fence, MarginIsTheDistanceToTheNearestEdgeNegativeOutside) {
  const Fence f{-1, -2, 3, 4};
  EXPECT_DOUBLE_EQ(f.margin(0, 0), 1.0);    // 1 m from x0
  EXPECT_DOUBLE_EQ(f.margin(2.5, 1), 0.5);  // 0.5 m from x1
  EXPECT_DOUBLE_EQ(f.margin(0, 4.25), -0.25);
  EXPECT_TRUE(f.contains(3, 4));  // on the edge is inside
  EXPECT_FALSE(f.contains(3.001, 0));
}

TEST(Fence, ParsedFromFourNumbersOrRefusedNamingTheFlag) {
  const Fence f = parse_fence("-1,-2.5,3,+4", "--fence");
  EXPECT_EQ(f.x0, -1);
  EXPECT_EQ(f.y0, -2.5);
  EXPECT_EQ(f.x1, 3);
  EXPECT_EQ(f.y1, 4);
  EXPECT_EQ(format_fence(f), "-1,-2.5,3,4");
  for (const char* bad : {"", "1,2,3", "1,2,3,4,5", "a,0,1,1", "0,0,1,", "0,0,inf,1"})
    expect_error([&] { parse_fence(bad, "--fence"); }, {"--fence", "expected X0,Y0,X1,Y1"});
  expect_error([&] { parse_fence("1,0,0,1", "--fence"); }, {"--fence", "X0 < X1"});
}

TEST(Fence, AroundTheReferenceIsItsExtentPlusTheMargin) {
  // The 4 m square from the origin, counter-clockwise: corners (0,0), (4,0), (4,4), (0,4).
  const auto square = make_trajectory("square", {{"size", 4.0}, {"speed", 0.4}});
  const Fence f = fence_around(*square, square->duration(), kT, 1.0);
  EXPECT_NEAR(f.x0, -1, 1e-9);
  EXPECT_NEAR(f.y0, -1, 1e-9);
  EXPECT_NEAR(f.x1, 5, 1e-9);
  EXPECT_NEAR(f.y1, 5, 1e-9);
}

TEST(DeadlineWatch, StopsAfterNMissesInARowAndCountsThemAll) {
  DeadlineWatch d(0.1, 3);
  EXPECT_FALSE(d.record(0.2));
  EXPECT_FALSE(d.record(0.2));
  EXPECT_FALSE(d.record(0.05));  // on time: the run of misses starts again
  EXPECT_FALSE(d.record(0.15));
  EXPECT_FALSE(d.record(0.11));
  EXPECT_TRUE(d.record(0.3));
  EXPECT_EQ(d.misses(), 5u);
  EXPECT_EQ(d.longest_run(), 3u);
  EXPECT_EQ(d.worst(), 0.3);
  EXPECT_FALSE(d.record(0.1));  // exactly the budget is on time
}

}  // namespace
}  // namespace tracklab
