// The "real" robot of the calibration tests: `tracklab serve --lockstep`'s world in-process, with
// a profile the fit is not told, recorded through the project's own ARCOS client.
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "sim/calibrate/excite.hpp"
#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/robot/profile.hpp"
#include "sim/serve/served_world.hpp"

namespace tracklab::test {

class ServedRobot {
 public:
  // physics: "bullet" (the robot `serve` serves by default) or "firmware" (its drive train).
  explicit ServedRobot(const std::filesystem::path& profile, const std::string& physics = "bullet")
      : profile_(load_profile(profile)), world_(session::make_served_world(profile_, 1, physics)) {
    arcos::ServerOptions o;
    o.speed = 1e6;  // in lockstep the world waits for the client: the pace is only a cap
    o.lockstep = true;
    o.log = [](const std::string&) {};
    server_ = std::make_unique<arcos::Server>(*world_, o);
    port_ = server_->listen_tcp(0, "127.0.0.1", 0);
    thread_ = std::thread([this] { server_->run(quit_); });
  }
  ~ServedRobot() {
    quit_ = true;
    thread_.join();
  }
  ServedRobot(const ServedRobot&) = delete;
  ServedRobot& operator=(const ServedRobot&) = delete;

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

  // One `excite --backend arcos --lockstep` session through the plan.
  calibrate::CommandLog record(const calibrate::ExcitePlan& plan) {
    arcos::ArcosOptions o;
    o.connect = address();
    o.lockstep = true;
    o.print = [](const std::string&) {};
    arcos::ArcosBackend b(o);
    return calibrate::record(b, plan, calibrate::identify_backend(b, "pioneer3dx"));
  }

 private:
  RobotProfile profile_;
  std::unique_ptr<arcos::ServedWorld> world_;
  std::unique_ptr<arcos::Server> server_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
  int port_ = 0;
};

}  // namespace tracklab::test
