// The real robot (or any ARCOS server) as a tracklab::Backend: the handshake and CONFIG at
// construction, ENABLE and the firmware's caps at activate(), VEL + RVEL each control period,
// PULSE, the cycle chained to the motor reports, a stop on every exit path.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "sim/core/backend.hpp"
#include "sim/hardware/arcos/packets.hpp"
#include "sim/hardware/arcos/protocol.hpp"
#include "sim/hardware/arcos/transport.hpp"

namespace tracklab::arcos {

// Connection lost, handshake failed, or the robot went silent.
struct ArcosError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ArcosOptions {
  std::string connect = "localhost:8101";  // TCP HOST:PORT, used when `serial` is empty
  std::string serial;                      // serial device, e.g. /dev/ttyUSB0
  int baud = 9600;                         // initial serial rate
  int host_baud = 0;                       // > 0: switch to it by HOSTBAUD if CONFIG allows
  double report_timeout = 0.5;             // s without a motor report: stop, throw ArcosError
  double handshake_timeout = 1.0;          // s to wait for each SYNC reply
  int handshake_attempts = 4;              // restarts at SYNC0 before giving up
  double config_timeout = 1.0;             // s to wait for the CONFIG packet
  double pulse_period = 0.5;               // s of robot time between PULSEs
  bool reset_odometry = true;              // SETO after the handshake: odometry starts at 0
  double v_max = 0, w_max = 0;             // m/s, rad/s: further caps below CONFIG's (0 = none)
  // The robot's own limits for this session, written at activate() (SETV, SETRV, SETA, SETRA;
  // each capped by CONFIG's) and CONFIG's values written back at stop(), after the stop itself:
  // the firmware holds the robot to them even if the host stalls. 0 = leave the robot's own.
  struct FirmwareCaps {
    double v_max = 0, w_max = 0;  // m/s, rad/s: SETV, SETRV
    double accel = 0, alpha = 0;  // m/s^2, rad/s^2: SETA, SETRA (acceleration; decel untouched)
  } firmware;
  bool dry_run = false;   // print the packets, decoded; open nothing
  bool lockstep = false;  // `serve --lockstep`: STEP after each period (others ignore it)
  std::function<void(const std::string&)> print;  // dry-run and log lines; default: stderr
};

class ArcosBackend : public Backend {
 public:
  // Opens options.serial or options.connect, runs the handshake and reads CONFIG; the motors
  // stay off until activate(). Throws ArcosError.
  explicit ArcosBackend(ArcosOptions options);
  // Same over an already open stream (a pty, a socket).
  ArcosBackend(std::unique_ptr<Transport> transport, ArcosOptions options);
  ~ArcosBackend() override;  // stop()
  ArcosBackend(const ArcosBackend&) = delete;
  ArcosBackend& operator=(const ArcosBackend&) = delete;

  std::string name() const override;
  RobotLimits limits() const override { return limits_; }
  double step_period() const override { return sip_cycle_; }  // s, CONFIG's SIP cycle
  std::string step_name() const override { return "motor-report cycles"; }
  // ENABLE 1, SETO, the firmware caps, VEL 0 + RVEL 0, and the first motor report after them.
  void activate() override;
  bool active() const { return active_; }
  RobotReport read() override { return report_; }
  void write(const Twist2& command) override;  // clamped, then VEL and RVEL
  // Waits for the motor reports covering `period` (at least one); t advances by SIP cycles.
  // Reports that arrived while the loop was away past those are taken too (the odometry needs
  // each), so read() is the newest: a loop that fell behind acts on where the robot is now.
  void advance(double period) override;
  Lag lag() const override;
  // VEL 0, RVEL 0, then CONFIG's SETV/SETRV/SETA/SETRA back (if activate() changed them),
  // ENABLE 0, CLOSE; idempotent.
  void stop() noexcept override;
  // Any other ARCOS command as the robot takes it (MOVE 1000, HEAD 90, SONAR 0, ...), for
  // programs beyond (v, w): sent now, counts as this period's write. Throws after stop().
  void send_command(std::uint8_t id, int value);
  const MotorReport& last_sip() const { return last_sip_; }  // sonar, bumpers, flags as sent
  std::string stop_error() const override { return stop_error_; }

  struct Stats {
    std::uint64_t reports = 0;        // SIPs decoded
    std::uint64_t other_packets = 0;  // valid packets that were not SIPs
    std::uint64_t bad_reports = 0;    // SIP type, undecodable body
    Receiver::Stats rx;               // bad checksums, bad COUNTs, dropped bytes
    std::uint64_t sent = 0;           // packets sent (or printed in a dry run)
    // Reports the loop never acted on: newer ones were already waiting when it came back (it
    // fell behind the robot, a slow controller), and the most of them skipped in one period.
    std::uint64_t stale_reports = 0;
    std::uint64_t most_behind = 0;
  };
  Stats stats() const;
  const ConfigPacket& config() const { return config_; }
  const Identity& identity() const { return identity_; }
  bool stopped() const { return stopped_; }

 private:
  void connect();
  void handshake();
  void send(const std::vector<std::uint8_t>& frame);
  std::optional<Packet> receive(std::chrono::steady_clock::time_point deadline);
  std::optional<Packet> receive_waiting();  // a packet already here, without waiting
  void take_report(const MotorReport& m);
  void require_active(const char* what) const;
  // The firmware caps as commands: activate()'s (the session's) or stop()'s (CONFIG's).
  std::vector<std::vector<std::uint8_t>> cap_commands(bool restore) const;
  [[noreturn]] void fail(const std::string& why);

  ArcosOptions opt_;
  std::unique_ptr<Transport> io_;
  Receiver rx_;
  Identity identity_;
  ConfigPacket config_;
  RobotLimits limits_;
  RobotReport report_;
  MotorReport last_sip_;
  Stats stats_;
  double sip_cycle_ = 0.1;
  double distance_factor_ = 1.0;
  std::uint64_t sip_count_ = 0;
  bool have_pos_ = false;
  std::uint16_t last_x_ = 0, last_y_ = 0;
  std::int64_t x_units_ = 0, y_units_ = 0;
  bool wrote_this_period_ = false;
  double last_pulse_ = -1e9;
  bool stopped_ = false;
  bool active_ = false;
  bool have_config_ = false;
  bool caps_written_ = false;  // activate() sent SETV/SETRV/SETA/SETRA: stop() restores them
  std::string link_lost_;      // why the link failed, once a read or write on it has
  std::string stop_error_;     // why stop() could not reach the robot
  bool handshaking_ = false;
};

}  // namespace tracklab::arcos
