// The RampRobot with what reached it noted in order (set-points, SETV/SETRV, SETA/SETRA, ENABLE),
// served in lockstep on its own thread: the safety tests read the robot's side of the wire.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sim/hardware/arcos/server.hpp"
#include "sim/session/run_session.hpp"
#include "tests/hardware/arcos_test_robot.hpp"

namespace tracklab::arcos::testing {

// What reached the robot, in order, at the robot's time.
struct Event {
  enum Kind { kCommand, kMaxSpeeds, kAccel, kEnable } kind;
  double t, a, b;
};

class RecordingRobot : public RampRobot {
 public:
  void command(const Twist2& c) override {
    note({Event::kCommand, time(), c.v, c.w});
    RampRobot::command(c);
  }
  void set_max_speeds(double v, double w) override {
    note({Event::kMaxSpeeds, time(), v, w});
    RampRobot::set_max_speeds(v, w);
  }
  void set_accelerations(double ta, double td, double ra, double rd) override {
    note({Event::kAccel, time(), ta, ra});
    RampRobot::set_accelerations(ta, td, ra, rd);
  }
  void enable(bool on) override {
    note({Event::kEnable, time(), on ? 1.0 : 0.0, 0});
    RampRobot::enable(on);
  }
  std::vector<Event> events() const {
    std::lock_guard l(em_);
    return events_;
  }
  bool ever_enabled() const {
    for (const Event& e : events())
      if (e.kind == Event::kEnable && e.a == 1) return true;
    return false;
  }

 private:
  void note(const Event& e) {
    std::lock_guard l(em_);
    events_.push_back(e);
  }
  mutable std::mutex em_;
  std::vector<Event> events_;
};

// The RampRobot served in lockstep on its own thread: the world waits for the client's STEPs.
struct ServedRecording {
  RecordingRobot robot;
  Server server{robot, [] {
                  ServerOptions o;
                  o.lockstep = true;
                  o.speed = 1000;  // in lockstep: at most; the client sets the pace
                  o.log = [](const std::string&) {};
                  return o;
                }()};
  int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  std::thread th{[this] { server.run(quit); }};
  ~ServedRecording() {
    quit = true;
    th.join();
  }
  session::BackendOptions options() const {
    session::BackendOptions o;
    o.connect = "127.0.0.1:" + std::to_string(port);
    o.lockstep = true;
    return o;
  }
};

}  // namespace tracklab::arcos::testing
