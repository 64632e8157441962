// Built-in trajectories against their geometry: where each must be, how fast it moves, which way
// it turns, how long a lap takes.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/experiment/trajectory.hpp"

namespace tracklab {
namespace {

constexpr double kPi = std::numbers::pi;
// Positions are sums of a few products of O(10 m) values: 1e-12 m is ~100 ulps.
constexpr double kTol = 1e-12;

void expect_near(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double tol = kTol) {
  EXPECT_NEAR(a.x(), b.x(), tol) << "x";
  EXPECT_NEAR(a.y(), b.y(), tol) << "y";
}

// Central difference of the position; for curvature k it errs by ~v^3 k^2 h^2 / 6, so 1e-7 with
// h = 1e-4 s is far above that and far below any real mistake.
void expect_velocity_consistent(const Trajectory& tr, double t) {
  const double h = 1e-4;
  Eigen::Vector2d fd = (tr.position(t + h) - tr.position(t - h)) / (2 * h);
  expect_near(tr.velocity(t), fd, 1e-7);
}

TEST(SquareTrajectory, CornersSidesAndLap) {
  auto sq = make_trajectory("square");  // side 4 m at 0.3 m/s
  EXPECT_DOUBLE_EQ(sq->duration(), 16.0 / 0.3);
  EXPECT_EQ(sq->initial_heading(), 0.0);
  const double side_time = 4.0 / 0.3;
  expect_near(sq->position(0), {0, 0});
  expect_near(sq->position(side_time / 2), {2, 0});
  expect_near(sq->position(side_time), {4, 0});
  expect_near(sq->position(1.5 * side_time), {4, 2});  // counter-clockwise: +y second
  expect_near(sq->position(2.5 * side_time), {2, 4});
  expect_near(sq->position(3.5 * side_time), {0, 2});
  expect_near(sq->velocity(0.5 * side_time), {0.3, 0});
  expect_near(sq->velocity(1.5 * side_time), {0, 0.3});
  expect_near(sq->velocity(2.5 * side_time), {-0.3, 0});
  expect_near(sq->velocity(3.5 * side_time), {0, -0.3});
  // Laps repeat: one lap later the reference is where it was.
  expect_near(sq->position(sq->duration() + 1.0), sq->position(1.0), 1e-11);
  expect_near(sq->position(sq->duration()), {0, 0}, 1e-11);
}

TEST(SquareTrajectory, SizeAndSpeedParameters) {
  auto sq = make_trajectory("square", {{"size", 2.0}, {"speed", 0.5}});
  EXPECT_DOUBLE_EQ(sq->duration(), 8.0 / 0.5);
  expect_near(sq->position(4.0 + 1.0), {2, 0.5});  // 2.5 m along: 0.5 m up the second side
  expect_near(sq->velocity(5.0), {0, 0.5});
}

TEST(CircleTrajectory, RadiusSpeedAndDirection) {
  auto c = make_trajectory("circle");  // radius 4 m, centre (0, 4)
  EXPECT_DOUBLE_EQ(c->duration(), 2 * kPi * 4 / 0.3);
  const Eigen::Vector2d centre(0, 4);
  for (double t = 0; t < 2 * c->duration(); t += 3.7) {
    Eigen::Vector2d r = c->position(t) - centre, v = c->velocity(t);
    EXPECT_NEAR(r.norm(), 4.0, kTol);
    EXPECT_NEAR(v.norm(), 0.3, kTol);
    EXPECT_NEAR(r.dot(v), 0.0, kTol);
    EXPECT_GT(r.x() * v.y() - r.y() * v.x(), 0) << "counter-clockwise";
    expect_velocity_consistent(*c, t + 0.5);
  }
  expect_near(c->position(0), {0, 0});
  expect_near(c->velocity(0), {0.3, 0});
  expect_near(c->position(c->duration() / 4), {4, 4});
  expect_near(c->position(c->duration() / 2), {0, 8});
}

// Bernoulli lemniscate: with half-axis a its length is 2 varpi a, varpi = 2.62205755429211981
// (the lemniscate constant); in the curve's own frame (x0, y0) = (a - y, x) it satisfies
// (x0^2 + y0^2)^2 = a^2 (x0^2 - y0^2).
TEST(LemniscateTrajectory, OnTheCurveAtConstantSpeed) {
  const double a = 4, varpi = 2.62205755429211981;
  auto l = make_trajectory("lemniscate");
  EXPECT_NEAR(l->duration(), 2 * varpi * a / 0.3, 1e-9);
  expect_near(l->position(0), {0, 0});
  expect_near(l->velocity(0), {0.3, 0});
  for (double t = 0.05; t < l->duration(); t += 1.3) {
    Eigen::Vector2d p = l->position(t);
    double x0 = a - p.y(), y0 = p.x();
    double r2 = x0 * x0 + y0 * y0;
    EXPECT_NEAR(r2 * r2, a * a * (x0 * x0 - y0 * y0), 1e-10) << "t = " << t;
    EXPECT_NEAR(l->velocity(t).norm(), 0.3, kTol);
    expect_velocity_consistent(*l, t);
  }
  // Constant arc-length speed puts the crossing at a quarter lap, the far tip at half a lap,
  // both by symmetry; 1e-9 m bounds the arc-length table's inversion error generously.
  expect_near(l->position(l->duration() / 4), {0, a}, 1e-9);
  expect_near(l->position(l->duration() / 2), {0, 2 * a}, 1e-9);
  expect_near(l->velocity(l->duration() / 2), {0.3, 0}, 1e-9);  // upper lobe clockwise
  // First lobe counter-clockwise: it reaches the crossing heading up-left (135 deg).
  Eigen::Vector2d v = l->velocity(l->duration() / 4);
  EXPECT_NEAR(std::atan2(v.y(), v.x()), 3 * kPi / 4, 1e-9);
  expect_near(l->position(l->duration() + 2.0), l->position(2.0), 1e-9);
}

TEST(FigureEightTrajectory, TwoTangentCircles) {
  const double r = 2;
  auto f = make_trajectory("figure-eight");
  EXPECT_DOUBLE_EQ(f->duration(), 4 * kPi * r / 0.3);
  const double lap = f->duration();
  expect_near(f->position(0), {0, 0});
  expect_near(f->velocity(0), {0.3, 0});
  expect_near(f->position(lap / 8), {r, r});      // lower circle, counter-clockwise
  expect_near(f->position(lap / 4), {0, 2 * r});  // the tangent point
  expect_near(f->velocity(lap / 4), {-0.3, 0});
  expect_near(f->position(3 * lap / 8), {-r, 3 * r});  // upper circle, clockwise
  expect_near(f->position(lap / 2), {0, 4 * r});
  expect_near(f->velocity(lap / 2), {0.3, 0});
  expect_near(f->position(3 * lap / 4), {0, 2 * r});
  expect_near(f->velocity(3 * lap / 4), {-0.3, 0});  // back into the lower circle
  expect_near(f->position(7 * lap / 8), {-r, r});
  for (double t = 0.1; t < lap; t += 2.9) {
    EXPECT_NEAR(f->velocity(t).norm(), 0.3, kTol);
    expect_velocity_consistent(*f, t);
  }
}

TEST(LineTrajectory, StraightThenHolds) {
  auto l = make_trajectory("line", {{"size", 3.0}});
  EXPECT_DOUBLE_EQ(l->duration(), 10.0);
  expect_near(l->position(5), {1.5, 0});
  expect_near(l->velocity(5), {0.3, 0});
  expect_near(l->position(25), {3, 0});
  expect_near(l->velocity(25), {0, 0});
}

TEST(TrajectoryFactory, RejectsBadNamesParametersAndTimes) {
  EXPECT_THROW(make_trajectory("triangle"), std::runtime_error);
  EXPECT_THROW(make_trajectory("square", {{"radius", 1.0}}), std::runtime_error);
  EXPECT_THROW(make_trajectory("circle", {{"size", -1.0}}), std::runtime_error);
  EXPECT_THROW(make_trajectory("circle", {{"speed", 0.0}}), std::runtime_error);
  EXPECT_THROW(make_trajectory("line", {{"speed", std::nan("")}}), std::runtime_error);
  auto sq = make_trajectory("square");
  EXPECT_THROW(sq->position(-1), std::runtime_error);
  EXPECT_THROW(sq->position(std::nan("")), std::runtime_error);
  try {
    make_trajectory("square", {{"radius", 1.0}});
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos) << e.what();
  }
  EXPECT_EQ(trajectory_defaults("figure-eight").at("size"), 2.0);
  EXPECT_EQ(trajectory_defaults("square").at("speed"), 0.3);
  EXPECT_TRUE(trajectory_defaults("csv:x.csv").empty());
}

}  // namespace
}  // namespace tracklab
