// `serve`'s Bullet world: the project's own ARCOS client drives it through MOVE, HEAD
// and DHEAD; sonar ranges in an obstacle world against distances worked out by hand; a drive
// into a wall presses the front bumper and stops the robot; ARIA map files become obstacles.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <thread>

#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/units.hpp"
#include "sim/physics/obstacles.hpp"
#include "sim/robot/profile.hpp"
#include "sim/serve/served_world.hpp"
#include "sim/session/backends.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab::arcos {
namespace {

// Runs the world for `seconds` of simulated time, whatever its physics rate (the profile's).
void advance_for(ServedWorld& world, double seconds) {
  for (long i = 0; i < std::lround(seconds / world.step_period()); ++i) world.advance();
}

constexpr double kDeg = std::numbers::pi / 180;

RobotProfile profile() {
  return load_profile(std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/profile.yaml");
}

// A wall whose face toward the robot is the line x = face (6 m long, 2 cm thick, 0.5 m high).
Obstacle wall_at(double face, bool front) {
  Obstacle w;
  w.x = face + (front ? 0.01 : -0.01);
  w.length = 0.02;
  w.width = 6;
  w.height = 0.5;
  return w;
}

TEST(ServedWorld, ClientDrivesMoveHeadAndDhead) {
  auto world = session::make_served_world(profile(), 1, "bullet");
  ServerOptions so;
  so.speed = 50;
  so.lockstep = true;  // the world waits for the client: the same run on any machine load
  so.log = [](const std::string&) {};
  Server server(*world, so);
  const int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  std::thread th([&] { server.run(quit); });
  RobotReport end{};
  {
    ArcosOptions o;
    o.connect = "127.0.0.1:" + std::to_string(port);
    o.lockstep = true;
    o.print = [](const std::string&) {};
    ArcosBackend b(o);
    b.activate();
    auto wait = [&](double seconds) {
      for (int k = 0; k < std::lround(seconds / 0.1); ++k) b.advance(0.1);
      return b.read();
    };
    // MOVE 1000: ARIA's isMoveDone (within 40 mm) within 8 s: the 0.3 m/s^2 ramp meets the
    // braking curve sqrt(0.3 (1 - x)) at x = 1/3 m after ~1.1 s, the rest takes a few seconds.
    b.send_command(cmd::kMove, 1000);
    RobotReport r = wait(8);
    EXPECT_NEAR(r.odom.x, 1.0, 0.01);  // held at the distance: 1 cm of the firmware's tracking
    EXPECT_NEAR(r.odom.y, 0.0, 0.005);
    EXPECT_NEAR(r.twist.v, 0.0, 0.005);
    // HEAD 90 turns in place to 90 deg (2 deg: the profile's 0.23 s latency on a 20 ms law).
    b.send_command(cmd::kHead, 90);
    r = wait(5);
    EXPECT_NEAR(r.odom.theta, 90 * kDeg, 2 * kDeg);
    EXPECT_NEAR(r.odom.x, 1.0, 0.02);
    // DHEAD -45 from there: 45 deg.
    b.send_command(cmd::kDHead, -45);
    r = wait(5);
    EXPECT_NEAR(r.odom.theta, 45 * kDeg, 2 * kDeg);
    // MOVE -500 along 45 deg: back by (0.354, 0.354) m from (1, 0).
    b.send_command(cmd::kMove, -500);
    r = wait(8);
    EXPECT_NEAR(r.odom.x, 1.0 - 0.5 * std::cos(45 * kDeg), 0.02);
    EXPECT_NEAR(r.odom.y, -0.5 * std::sin(45 * kDeg), 0.02);
    end = r;
  }
  quit = true;
  th.join();
  // The truth agrees with the odometry the client saw: no slip on a flat floor at these speeds.
  auto truth = world->robot(0).true_pose();
  ASSERT_TRUE(truth);
  EXPECT_NEAR(truth->x, end.odom.x, 0.02);
  EXPECT_NEAR(truth->y, end.odom.y, 0.02);
}

TEST(ServedWorld, SonarRangesMatchHandComputedDistances) {
  session::ServedWorldOptions wo;
  wo.obstacles.push_back(wall_at(1.5, true));    // ahead
  wo.obstacles.push_back(wall_at(-1.2, false));  // behind
  Obstacle post;
  post.shape = Obstacle::Shape::Cylinder;
  post.x = 0.069;  // on disc 0's axis (x = 69 mm, heading 90 deg)
  post.y = 1.0;
  post.radius = 0.2;
  wo.obstacles.push_back(post);
  auto world = session::make_served_world(profile(), 1, "bullet", wo);
  advance_for(*world, 0.2);  // 0.2 s: the robot settles on its wheels
  ServedRobot& r = world->robot(0);
  auto pose = r.true_pose();
  ASSERT_TRUE(pose);
  ASSERT_NEAR(pose->x, 0, 0.002);
  ASSERT_NEAR(pose->theta, 0, 0.002);
  // ARIA's p3dx.p positions; each cone 15 deg wide, rays at -7.5, -3.75, 0, 3.75, 7.5 deg: on a
  // wall the ray nearest the wall's normal is the shortest, distance / cos(angle off normal).
  auto mm = [&](int disc) { return r.sonar_range(disc) * 1000; };
  EXPECT_NEAR(mm(3), (1500 - 166) / std::cos(2.5 * kDeg), 3);   // 10 deg disc, 2.5 deg ray
  EXPECT_NEAR(mm(4), (1500 - 166) / std::cos(2.5 * kDeg), 3);   // -10 deg, mirror image
  EXPECT_NEAR(mm(2), (1500 - 148) / std::cos(22.5 * kDeg), 3);  // 30 deg disc
  EXPECT_NEAR(mm(1), (1500 - 114) / std::cos(42.5 * kDeg), 3);  // 50 deg disc
  // Disc 0 (69, 136) mm looking along +y at the post on its axis: 1000 - 200 - 136 mm (the
  // 7.5 deg rays meet the circle later: 864 cos 7.5 - sqrt(200^2 - (864 sin 7.5)^2) = 691 mm).
  EXPECT_NEAR(mm(0), 1000 - 200 - 136, 3);
  // Behind: discs 11, 12 at x = -255 mm, +-170 deg, to the face at x = -1.2 m.
  EXPECT_NEAR(mm(11), (1200 - 255) / std::cos(2.5 * kDeg), 3);
  EXPECT_NEAR(mm(12), (1200 - 255) / std::cos(2.5 * kDeg), 3);
  // Disc 7 (69, -136) mm looking along -y: nothing within 5 m reads the maximum.
  EXPECT_DOUBLE_EQ(mm(7), 5000);

  // The same numbers reach the client in the SIPs, one disc per array each 40 ms.
  Session s(r, Identity{}, false, {});
  std::vector<std::uint8_t> out;
  for (std::uint8_t c : {cmd::kSync0, cmd::kSync1, cmd::kSync2, cmd::kOpen})
    s.receive(command(c), world->time(), out);
  out.clear();
  // 0.4 s: every disc of both arrays has fired.
  for (long i = 0; i < std::lround(0.4 / world->step_period()); ++i) {
    world->advance();
    s.tick(world->time(), out);
  }
  Receiver rx;
  rx.feed(out);
  std::map<int, int> seen;
  while (auto p = rx.next())
    if (auto m = decode_motor_report(*p))
      for (auto& q : m->sonar) seen[q.number] = q.range;
  EXPECT_EQ(seen.size(), 16u);
  EXPECT_NEAR(seen[3], (1500 - 166) / std::cos(2.5 * kDeg), 3);
  EXPECT_NEAR(seen[0], 1000 - 200 - 136, 3);
  EXPECT_EQ(seen[7], 5000);
}

TEST(ServedWorld, DrivingIntoAWallPressesTheFrontBumperAndStops) {
  session::ServedWorldOptions wo;
  wo.obstacles.push_back(wall_at(1.0, true));
  auto world = session::make_served_world(profile(), 1, "bullet", wo);
  ServedRobot& r = world->robot(0);
  std::vector<std::string> log;
  Session s(r, Identity{}, false, [&](const std::string& m) { log.push_back(m); });
  std::vector<std::uint8_t> out;
  for (std::uint8_t c : {cmd::kSync0, cmd::kSync1, cmd::kSync2, cmd::kOpen})
    s.receive(command(c), world->time(), out);
  s.receive(command(cmd::kEnable, 1), world->time(), out);
  s.receive(command(cmd::kBumpStall, 3), world->time(), out);  // off by default (ArCommands.h)
  s.receive(command(cmd::kVel, 300), world->time(), out);
  std::uint16_t bumps = 0;
  // 0.79 m to go to the bumper's face (x = 0.21 m): ~3.1 s at 0.3 m/s after the 1 s ramp; 6 s
  // of steps, with the host's PULSE every 0.5 s so the 2 s watchdog does not stop it first.
  const long pulse_every = std::lround(0.5 / world->step_period());
  for (long i = 0; i < std::lround(6.0 / world->step_period()); ++i) {
    world->advance();
    out.clear();
    s.tick(world->time(), out);
    if (i % pulse_every == 0) s.receive(command(cmd::kPulse), world->time(), out);
    Receiver rx;
    rx.feed(out);
    while (auto p = rx.next())
      if (auto m = decode_motor_report(*p)) bumps |= m->stall_bumpers;
  }
  EXPECT_NE(bumps & 0x3E00, 0) << "front bumper bits 9-13";  // P3-DX: 5 front segments
  EXPECT_EQ(bumps & 0x3E, 0) << "no rear bumper";
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.front().find("bump stall"), std::string::npos);
  // Stopped with the bumper at the wall: the axle 0.21 m before it (Bullet's contact margin
  // and the slop of a stalled push: 2 cm).
  auto p = r.true_pose();
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x, 1.0 - 0.21, 0.02);
  EXPECT_NEAR(r.true_twist()->v, 0, 0.01);
}

TEST(ServedWorld, AriaMapLinesBecomeWallsAndDataPosts) {
  const std::string map =
      "2D-Map\nMinPos: -1000 -1000\nMaxPos: 3000 1000\nNumPoints: 2\nLineMinPos: 0 0\n"
      "LINES\n0 -1000 2000 -1000\n2000 -1000 2000 1000\nDATA\n1000 500\n-500 0\n";
  MapOptions mo;
  mo.wall_height = 0.4;
  auto obs = parse_aria_map(map, "test.map", mo);
  ASSERT_EQ(obs.size(), 4u);
  EXPECT_NEAR(obs[0].x, 1.0, 1e-12);
  EXPECT_NEAR(obs[0].y, -1.0, 1e-12);
  EXPECT_NEAR(obs[0].length, 2.0 + mo.wall_thickness, 1e-12);
  EXPECT_NEAR(obs[0].yaw, 0, 1e-12);
  EXPECT_NEAR(obs[1].yaw, std::numbers::pi / 2, 1e-12);
  EXPECT_DOUBLE_EQ(obs[1].height, 0.4);
  EXPECT_NEAR(obs[2].x, 1.0, 1e-12);
  EXPECT_NEAR(obs[2].y, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(obs[2].length, mo.post_size);
  // The wall at x = 2 m (the second line) seen by the front sonar from the origin.
  session::ServedWorldOptions wo;
  wo.obstacles = obs;
  auto world = session::make_served_world(profile(), 1, "bullet", wo);
  advance_for(*world, 0.2);
  EXPECT_NEAR(world->robot(0).sonar_range(3) * 1000, (2000 - 10 - 166) / std::cos(2.5 * kDeg),
              3);  // face at 2 m less half 20 mm
  // Bad lines name the file and line.
  try {
    parse_aria_map("2D-Map\nLINES\n0 0 1000\n", "bad.map");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.map:3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_aria_map("LINES\n", "x.map"), std::runtime_error);
}

TEST(ServedWorld, OutWritesARunLogFromTheFirstConnection) {
  test::TempDir dir;
  session::ServedWorldOptions wo;
  wo.out = dir.path();
  auto world = session::make_served_world(profile(), 1, "bullet", wo);
  advance_for(*world, 0.5);  // before any client: not logged
  world->robot(0).connected();
  world->robot(0).command({0.2, 0});
  advance_for(*world, 1);  // 1 s: rows at t = 0, 0.1, ..., 1.0
  auto files = session::finish_served_world(*world);
  ASSERT_EQ(files.size(), 1u);
  std::ifstream in(dir.path() / "robot-0" / "log.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, log_csv_header());
  int rows = 0;
  std::string last;
  while (std::getline(in, line)) ++rows, last = line;
  EXPECT_EQ(rows, 11);
  EXPECT_EQ(last.substr(0, 4), "1,0.");                      // t = 1 s, then x_ref (odometry)
  EXPECT_EQ(std::count(last.begin(), last.end(), ','), 19);  // 20 columns, none empty at the end
  EXPECT_NE(last.back(), ',');
  EXPECT_THROW(session::make_served_world(profile(), 1, "firmware", wo), std::invalid_argument);
}

// The bumpers seen from the server while the robot does one thing for `seconds`: the bits ever
// pressed, and the first rear value seen.
struct BumpWatch {
  std::uint8_t front = 0, rear = 0, first_rear = 0;
};
BumpWatch watch(ServedWorld& world, ServedRobot& r, double seconds) {
  BumpWatch b;
  for (int i = 0; i < std::lround(seconds / world.step_period()); ++i) {
    world.advance();
    if (i % std::lround(0.5 / world.step_period()) == 0) r.keepalive();  // PULSE every 0.5 s
    Bumps now = r.bumps();
    b.front |= now.front;
    b.rear |= now.rear;
    if (!b.first_rear) b.first_rear = now.rear;
  }
  return b;
}

TEST(ServedWorld, ASideScrapePressesNoBumper) {
  // A box beside the chassis' left side (y = 0.13 m), 5 mm away, between the left wheel
  // (|x| <= 97.5 mm) and the rear bumper (x <= -0.273 m): turning clockwise swings the rear left
  // of the chassis into its corner at (-0.25, 0.135) after 0.005 / 0.25 = 0.02 rad. The chassis'
  // side is no bumper: no bits, while the box holds the turn far short of the 0.4 rad free.
  session::ServedWorldOptions wo;
  Obstacle box;
  box.x = -0.185, box.y = 0.135 + 0.05;
  box.length = 0.13, box.width = 0.1, box.height = 0.3;
  wo.obstacles.push_back(box);
  auto world = session::make_served_world(profile(), 1, "bullet", wo);
  ServedRobot& r = world->robot(0);
  r.command({0, -0.3});
  BumpWatch b = watch(*world, r, 2.0);
  EXPECT_GT(r.true_pose()->theta, -0.15) << "the box did not stop the turn: no contact";
  EXPECT_EQ(b.front, 0);
  EXPECT_EQ(b.rear, 0);
}

TEST(ServedWorld, ARearHitPressesTheRearBumperInAriasOrder) {
  // A post behind the robot's right (y = -0.125 m): backing into it, the rear bumper's face
  // (x = -0.301 m) meets it at a bearing of atan2(-0.125, -0.301) = -157 deg, 67 deg clockwise
  // from the robot's right (-90 deg): rear segment 1 (36..72 deg), ARIA's rear-right side, bit 1.
  session::ServedWorldOptions wo;
  Obstacle post;
  post.shape = Obstacle::Shape::Cylinder;
  post.radius = 0.04;
  post.x = -0.301 - 0.04 - 0.15;
  post.y = -0.125;
  post.height = 0.3;
  wo.obstacles.push_back(post);
  auto world = session::make_served_world(profile(), 1, "bullet", wo);
  ServedRobot& r = world->robot(0);
  r.command({-0.2, 0});
  BumpWatch b = watch(*world, r, 3.0);
  EXPECT_EQ(b.front, 0);
  EXPECT_EQ(b.first_rear, 0b00010);
  EXPECT_NEAR(r.true_pose()->x, -0.15, 0.03);  // held at the post: the bumper at its face
}

TEST(ServedWorld, EstopStopsWellInsideTheDecelerationDistance) {
  // From 0.5 m/s, TransDecel 0.3 m/s^2 needs v^2 / (2 a) = 0.42 m; ESTOP overrides it: the
  // PID brakes the wheels at full duty. A third of that distance is a clear margin for "at once".
  auto world = session::make_served_world(profile(), 1, "bullet");
  ServedRobot& r = world->robot(0);
  r.set_max_speeds(0.5, 1.0);
  r.command({0.5, 0});
  auto run = [&](double seconds) {
    for (int i = 0; i < std::lround(seconds / world->step_period()); ++i) {
      world->advance();
      // The host's PULSE every 0.5 s: the 2 s watchdog must not stop it.
      if (i % std::lround(0.5 / world->step_period()) == 0) r.keepalive();
    }
  };
  run(3.0);  // the 1.7 s ramp and the latency
  ASSERT_NEAR(r.true_twist()->v, 0.5, 0.02);
  const double x0 = r.true_pose()->x;
  r.estop();
  run(2.0);
  EXPECT_LT(r.true_pose()->x - x0, 0.42 / 3);
  EXPECT_NEAR(r.true_twist()->v, 0, 0.01);
}

TEST(ServedWorld, OutLogsOdometryInTheWorldFrameOfEachRobot) {
  // serve --out with a start pose (1, 2, 90 deg) and two robots: robot 1 starts at (1, 5). Its
  // odometry (0, 0, 0 at start) composed with that start is where its truth is: x - x_true ~ 0.
  test::TempDir dir;
  session::ServedWorldOptions wo;
  wo.out = dir.path();
  wo.start = {1.0, 2.0, std::numbers::pi / 2};
  auto world = session::make_served_world(profile(), 2, "bullet", wo);
  advance_for(*world, 0.2);  // settled on the wheels
  world->robot(1).connected();
  world->robot(1).command({0.2, 0});
  advance_for(*world, 2);  // 2 s: 0.2 m north, heading +y
  session::finish_served_world(*world);
  std::ifstream in(dir.path() / "robot-1" / "log.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) v.push_back(std::stod(f));
    rows.push_back(v);
  }
  ASSERT_EQ(rows.size(), 21u);
  // Columns: t, x_ref, y_ref, x, y, theta, v, w, v_ref, w_ref, v_cmd, w_cmd, x_true, y_true,
  // theta_true, v_true, w_true, contact, v_ctl, w_ctl.
  for (const auto& row : {rows.front(), rows.back()}) {
    ASSERT_EQ(row.size(), 20u);
    EXPECT_NEAR(row[3], row[12], 0.005);  // odometry against truth: the SIP's mm and slip
    EXPECT_NEAR(row[4], row[13], 0.005);
    EXPECT_NEAR(std::remainder(row[5] - row[14], 2 * std::numbers::pi), 0, 0.01);
    EXPECT_EQ(row[17], 0);  // touched nothing
  }
  EXPECT_NEAR(rows.front()[3], 1.0, 0.005);
  EXPECT_NEAR(rows.front()[4], 5.0, 0.005);
  EXPECT_GT(rows.back()[4], 5.0 + 0.15);  // drove +y, the start's heading
}

// The lockstep served run is the direct simulation itself, at every physics rate the profile
// allows, when every command is one VEL (whole mm/s) and RVEL (whole deg/s) carry exactly: the
// same reports each period, bit for bit, and the same true pose at the end. Three things broke
// this at 200 Hz (and 500 Hz) and hid behind the SIP's rounding at 400 and 1000 Hz: the client's
// t = 0 was three report cycles after the robot was placed (the direct run's is at once), the
// served floor was FloorParams' 0.9 where `tracklab run`'s is the scenario's 0.8, and the SIP's w
// is ROTVEL's 0.1 deg/s where the direct report's was (R - L) / b unrounded.
TEST(ServedWorld, LockstepRunIsTheDirectSimulationAtEveryPhysicsRate) {
  // 4 s: a straight, a left arc, a right arc; the turns make the wheels' speeds differ.
  auto command = [](int k) {
    const int mm = k < 10 ? 300 : k < 25 ? 200 : 250, deg = k < 10 ? 0 : k < 25 ? 30 : -20;
    return Twist2{units::mm_to_m(mm), units::deg_to_rad(deg)};  // what the server decodes
  };
  constexpr int kPeriods = 40;
  // Every rate the profile may choose, the profile's own among them.
  const std::set<double> rates = {profile().physics.rate, 200.0, 400.0, 500.0, 1000.0};
  for (double rate : rates) {
    SCOPED_TRACE("physics rate " + std::to_string(rate) + " Hz");
    // `tracklab run`'s defaults and the served world's, from the same profile.
    const Scenario sc = load_scenario("", {"robot.profile=" + std::string(TRACKLAB_SOURCE_DIR) +
                                               "/robots/pioneer3dx/profile.yaml",
                                           "robot.physics.rate=" + std::to_string(rate)});
    auto direct = session::make_backend(sc, {}, {});
    std::vector<RobotReport> want;
    for (int k = 0; k < kPeriods; ++k) {
      want.push_back(direct->read());
      direct->write(command(k));
      direct->advance(0.1);
    }
    want.push_back(direct->read());

    auto world = session::make_served_world(load_robot_profile(sc), 1, "bullet");
    ServerOptions so;
    so.speed = 1000;  // a cap only: in lockstep the world waits for the client
    so.lockstep = true;
    so.log = [](const std::string&) {};
    Server server(*world, so);
    const int port = server.listen_tcp(0, "127.0.0.1", 0);
    std::atomic<bool> quit{false};
    std::thread th([&] { server.run(quit); });
    std::vector<RobotReport> got;
    {
      ArcosOptions o;
      o.connect = "127.0.0.1:" + std::to_string(port);
      o.lockstep = true;
      o.print = [](const std::string&) {};
      ArcosBackend b(o);
      b.activate();
      for (int k = 0; k < kPeriods; ++k) {
        got.push_back(b.read());
        b.write(command(k));
        b.advance(0.1);
      }
      got.push_back(b.read());
    }
    quit = true;
    th.join();

    ASSERT_EQ(got.size(), want.size());
    bool turned = false;
    for (std::size_t k = 0; k < got.size(); ++k) {
      SCOPED_TRACE("period " + std::to_string(k));
      EXPECT_EQ(got[k].odom.x, want[k].odom.x);
      EXPECT_EQ(got[k].odom.y, want[k].odom.y);
      EXPECT_EQ(got[k].odom.theta, want[k].odom.theta);
      EXPECT_EQ(got[k].v_left, want[k].v_left);
      EXPECT_EQ(got[k].v_right, want[k].v_right);
      EXPECT_EQ(got[k].twist.v, want[k].twist.v);
      EXPECT_EQ(got[k].twist.w, want[k].twist.w);
      turned = turned || want[k].v_left != want[k].v_right;
    }
    EXPECT_TRUE(turned);  // the wheels' speeds differed: w was compared where it is not 0
    // The truth too, where the world stopped with the client (held: no open lockstep session).
    const auto truth = world->robot(0).true_pose();
    ASSERT_TRUE(truth);
    const Pose2 p = direct->ground_truth()->pose();
    EXPECT_EQ(truth->x, p.x);
    EXPECT_EQ(truth->y, p.y);
    EXPECT_EQ(truth->theta, p.theta);
    EXPECT_GT(p.x, 0.5);  // it drove: 10 periods at up to 0.3 m/s, then the arcs
  }
}

}  // namespace
}  // namespace tracklab::arcos
