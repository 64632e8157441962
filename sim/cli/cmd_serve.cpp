// `tracklab serve`: the simulated Pioneer behind the ARCOS protocol on TCP (MobileSim's port
// convention), so ARIA, RosAria, p2os or `tracklab run --backend arcos` drive it unchanged.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/core/data_path.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/transport.hpp"
#include "sim/robot/profile.hpp"
#include "sim/serve/served_world.hpp"

namespace tracklab::cli {

void add_serve_command(CLI::App& app) {
  struct Opts {
    std::string listen = "127.0.0.1:8101";
    int robots = 1;
    double speed = 1.0;
    std::string profile;  // default_profile_path()
    std::string name = "tracklab";
    double duration = 0;
    std::string physics = "bullet";
    double handshake_timeout = arcos::ServerOptions{}.handshake_timeout;
    double idle_timeout = arcos::ServerOptions{}.idle_timeout;
    bool lockstep = false;
    double lockstep_hold = arcos::ServerOptions{}.lockstep_hold;
    std::string world;  // a scenario YAML: its world (obstacles, map, floor) and start pose
    std::string out;
    std::string video, camera = "top-down", resolution = "1280x720";
    int fps = 30;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub =
      app.add_subcommand("serve", "Serve the simulated robot(s) over the ARCOS protocol (TCP)");
  sub->add_option("--listen", o->listen, "ADDR:PORT of the first robot; more on the next ports")
      ->capture_default_str();
  sub->add_option("--robots", o->robots, "Number of robots, on consecutive ports")
      ->check(whole_number_in(1, 64))
      ->capture_default_str();
  sub->add_option("--speed", o->speed, "Simulated seconds per wall-clock second")
      ->check(number_in(0, HUGE_VAL, true))
      ->capture_default_str();
  sub->add_option("--profile", o->profile, "Robot profile (YAML)")->check(CLI::ExistingFile);
  sub->add_option("--physics", o->physics,
                  "bullet: the full simulation; firmware: firmware and motors only, no physics")
      ->check(CLI::IsMember({"bullet", "firmware"}))
      ->capture_default_str();
  sub->add_option("--name", o->name, "Robot name in the SYNC2 reply")->capture_default_str();
  sub->add_option("--handshake-timeout", o->handshake_timeout,
                  "Wall-clock seconds a client has from connecting to OPEN before it is closed "
                  "and its robot freed (clients wait about 1 s per SYNC step)")
      ->check(number_in(0, HUGE_VAL, true))
      ->capture_default_str();
  sub->add_option("--idle-timeout", o->idle_timeout,
                  "Wall-clock seconds without a valid packet before an open client is closed and "
                  "its robot stopped (ARIA's own link timeout; clients PULSE every 0.5 s)")
      ->check(number_in(0, HUGE_VAL, true))
      ->capture_default_str();
  sub->add_flag("--lockstep", o->lockstep,
                "Simulated time runs only while a client is open, and a client that asks for it "
                "(run --backend arcos --lockstep) holds the world at each report until it has "
                "sent its command: results independent of the machine's load. Others are served "
                "as usual; --speed is then a cap");
  sub->add_option("--lockstep-hold", o->lockstep_hold,
                  "Wall-clock seconds a lockstep client may hold the world while another client "
                  "waits; then it is dropped and its robot stopped (a lone client may hold it as "
                  "long as it likes)")
      ->check(number_in(0, HUGE_VAL, true))
      ->capture_default_str();
  sub->add_option("--world", o->world,
                  "Scenario YAML whose world the robots live in: world.obstacles, world.map "
                  "(an ARIA 2D-Map), world.floor_friction; initial_offset is robot 0's start "
                  "pose (the same files run, compare and sweep take)")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", o->out,
                  "Write DIR/robot-N/log.csv (a run's columns: odometry and ground truth) from "
                  "each robot's first client to the end; `tracklab plot DIR/robot-0` draws it");
  sub->add_option("--video", o->video,
                  "Record the world to FILE.mp4 from the first client's connection, in simulated "
                  "time (Bullet only)");
  sub->add_option("--camera", o->camera,
                  "top-down (the whole world) | follow[:N] | chase[:N] | "
                  "fixed:PX,PY,PZ:TX,TY,TZ")
      ->capture_default_str();
  sub->add_option("--resolution", o->resolution, "Video size WxH (even numbers)")
      ->capture_default_str();
  sub->add_option("--fps", o->fps, "Video frames per simulated second")
      ->check(whole_number_in(1, 1000))
      ->capture_default_str();
  sub->add_option("--duration", o->duration,
                  "Stop after this many wall-clock seconds (0: run until Ctrl-C)")
      ->check(number_in(0));
  sub->callback([o] {
    auto [host, port] = arcos::parse_host_port(o->listen, 8101);
    if (port + o->robots - 1 > 65535)
      throw std::invalid_argument("--listen port + --robots exceeds 65535");
    const std::string profile_path =
        o->profile.empty() ? default_profile_path().string() : o->profile;
    RobotProfile profile = load_profile(profile_path);
    session::ServedWorldOptions wo;
    if (!o->world.empty()) {
      const Scenario sc = load_scenario(o->world);
      wo.floor_friction = sc.world.floor_friction;
      wo.obstacles = world_obstacles(sc);
      wo.start = sc.initial_offset;
    }
    // Locked like every output folder: two servers into one folder would write over each
    // other's robot-N/log.csv.
    std::optional<OutputFolder> folder;
    if (!o->out.empty()) folder.emplace(o->out);
    wo.out = o->out;
    wo.video = o->video;
    wo.camera = o->camera;
    wo.fps = o->fps;
    {
      char tail = 0;
      if (std::sscanf(o->resolution.c_str(), "%dx%d%c", &wo.width, &wo.height, &tail) != 2 ||
          wo.width <= 0 || wo.height <= 0)
        throw std::invalid_argument("--resolution: expected WxH with positive integers, got '" +
                                    o->resolution + "'");
    }
    auto world = session::make_served_world(profile, o->robots, o->physics, wo);
    arcos::ServerOptions so;
    so.speed = o->speed;
    so.identity.name = o->name;
    so.handshake_timeout = o->handshake_timeout;
    so.idle_timeout = o->idle_timeout;
    so.lockstep = o->lockstep;
    so.lockstep_hold = o->lockstep_hold;
    arcos::Server server(*world, so);
    // The handlers go in before the ports are announced: a client or a script that signals
    // serve as soon as it reads "listening on" gets the orderly stop, not the default exit.
    std::atomic<bool> g_stop{false};
    const Interrupts interrupts;
    const std::stop_callback on_interrupt(interrupts.token(), [&] { g_stop = true; });
    for (int i = 0; i < o->robots; ++i) server.listen_tcp(i, host, port == 0 ? 0 : port + i);
    std::fprintf(stderr, "serve: %d robot(s), speed %gx%s, profile %s; Ctrl-C stops\n", o->robots,
                 o->speed, o->lockstep ? " (lockstep)" : "", profile_path.c_str());
    if (o->duration > 0) {
      // jthread: joined even when run() throws, so an error is reported, not std::terminate.
      std::jthread timer([&g_stop, d = o->duration] {
        auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(d);
        while (!g_stop && std::chrono::steady_clock::now() < end)
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        g_stop = true;
      });
      try {
        server.run(g_stop);
      } catch (...) {
        g_stop = true;
        throw;
      }
    } else {
      server.run(g_stop);
    }
    // ~Server commands every connected robot to stop.
    for (const std::string& f : session::finish_served_world(*world))
      std::fprintf(stderr, "serve: wrote %s\n", f.c_str());
    std::fprintf(stderr, "serve: stopped\n");
    if (folder) folder->keep();
  });
}

}  // namespace tracklab::cli
