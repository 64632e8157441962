// A RampRobot served over TCP on 127.0.0.1 at 1x on its own thread, its server's log kept in a
// list: for the command-line tests that drive a served robot with `tracklab run --connect`.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sim/hardware/arcos/server.hpp"
#include "tests/hardware/arcos_test_robot.hpp"

namespace tracklab::arcos::testing {

struct ServedRamp {
  RampRobot robot;
  std::mutex m;
  std::vector<std::string> log;
  Server server{robot, [this] {
                  ServerOptions o;
                  o.log = [this](const std::string& s) {
                    std::lock_guard l(m);
                    log.push_back(s);
                  };
                  return o;
                }()};
  int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  std::thread th{[this] { server.run(quit); }};
  ~ServedRamp() {
    quit = true;
    th.join();
  }
  bool logged(const std::string& s) {
    std::lock_guard l(m);
    for (const auto& line : log)
      if (line.find(s) != std::string::npos) return true;
    return false;
  }
  std::string all() {
    std::lock_guard l(m);
    std::string out;
    for (const auto& line : log) out += line + "\n";
    return out;
  }
};

}  // namespace tracklab::arcos::testing
