// One ARCOS client's protocol state machine, as the simulated robot's firmware runs it: bytes in,
// robot calls and bytes out (SYNC handshake, commands, SIPs, lockstep's STEP). No I/O and no
// clock: the socket server (server.hpp) feeds it and passes the world's time in.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "sim/hardware/arcos/packets.hpp"
#include "sim/hardware/arcos/protocol.hpp"
#include "sim/hardware/arcos/served_robot.hpp"

namespace tracklab::arcos {

using LogFn = std::function<void(const std::string&)>;

// One client's protocol state: bytes in, robot calls and bytes out. No I/O and no clock: time
// is the world's, passed in.
class Session {
 public:
  struct Counters {
    std::uint64_t commands = 0;   // valid packets handled
    std::uint64_t unknown = 0;    // unknown IDs ignored
    std::uint64_t malformed = 0;  // known IDs with a bad argument, dropped
    std::uint64_t reports = 0;    // SIPs sent
  };
  // The robot must outlive the session.
  Session(ServedRobot& robot, Identity identity, bool offer_autobaud, LogFn log);
  void receive(std::span<const std::uint8_t> bytes, double t, std::vector<std::uint8_t>& out);
  void handle(const Packet& p, double t, std::vector<std::uint8_t>& out);
  // After each world step: heading control, and the SIP (and encoder packet) when one is due.
  void tick(double t, std::vector<std::uint8_t>& out);
  bool open() const { return state_ == State::kOpen; }  // reports flowing
  bool closed() const { return state_ == State::kClosed; }
  const std::string& drop_reason() const { return drop_reason_; }  // non-empty: hang up
  int take_baud_change();  // a HOSTBAUD rate to switch to after the reply, or -1
  const Receiver::Stats& receiver_stats() const { return rx_.stats(); }
  const Counters& counters() const { return counters_; }
  std::uint64_t garbage_since_last_packet() const {
    return rx_.stats().dropped_bytes - dropped_at_last_packet_;
  }
  // Valid packets handled so far (commands, unknown and malformed alike): the link is alive.
  std::uint64_t packets() const {
    return counters_.commands + counters_.unknown + counters_.malformed;
  }
  // Lets STEP put this session in lockstep (`serve --lockstep`); otherwise STEP is ignored.
  void allow_lockstep(bool on) { allow_lockstep_ = on; }
  bool lockstep() const { return lockstep_; }  // the client asked for lockstep with STEP
  // True while the world must wait for this client: in lockstep, not yet OPEN or every report
  // it asked for (STEP) already sent.
  bool holds_world() const { return lockstep_ && (!open() || counters_.reports >= granted_); }

 private:
  enum class State { kSync0, kSync1, kSync2, kReady, kOpen, kClosed };
  void motion(double t);
  void send_report(double t, std::vector<std::uint8_t>& out);
  ConfigPacket config() const;

  ServedRobot& robot_;
  RobotCaps caps_;
  Identity identity_;
  bool offer_autobaud_;
  LogFn log_;
  Receiver rx_;
  State state_ = State::kSync0;
  Counters counters_;
  std::string drop_reason_;
  std::uint64_t dropped_at_last_packet_ = 0;
  int baud_change_ = -1;
  void position_control(double t);  // MOVE and HEAD/DHEAD: the set-points toward the goals
  void fire_sonar(double t);        // the discs due by t, one per array per sonar cycle
  void halt();  // both channels to velocity 0 and the position goals ended, as STOP
  bool malformed(const std::string& what);  // counts and (throttled) logs a dropped command
  double heading_now() const;     // the odometry heading, 0 while a SETO's report is pending
  double path_travelled() const;  // m, signed path length from the encoders (+ forward)
  double v_ = 0, w_ = 0;          // set-points as last commanded
  double v_max_, w_max_, ta_, td_, ra_, rd_;
  // ARCOS drives the two channels independently: translation by VEL (speed) or MOVE (distance),
  // rotation by RVEL (speed) or HEAD/DHEAD (heading); VEL2 and STOP set both to speed.
  bool heading_mode_ = false, move_mode_ = false;
  double heading_target_ = 0, last_heading_update_ = -1e9, last_host_command_ = 0;
  double move_start_ = 0, move_distance_ = 0;  // m: path_travelled() at MOVE, distance asked
  bool watchdog_tripped_ = false;              // held at zero by the watchdog, goals kept
  double seto_at_ = -1;  // SETO's time: position goals wait for the report after it
  double next_report_ = 0;
  int encoder_mode_ = 0;
  std::uint16_t sonar_flags_ = 0;          // SIP FLAGS bits 1-4: arrays on
  std::uint16_t arrays_present_ = 0;       // the same bits for the arrays the robot has
  std::vector<std::vector<int>> polling_;  // per array, the discs in firing order
  std::vector<std::size_t> poll_next_;     // per array, the index of the next disc to fire
  // 40 ms per disc and array (25 Hz): an estimate of ARCOS's default SonarCycle, no source at
  // hand gives it; SONAR_CYCLE changes it and CONFIG reports it.
  double sonar_interval_ = 0.04, next_sonar_ = 0;
  std::vector<SonarReading> fresh_;  // readings since the last SIP, one per disc
  // BUMPSTALL: 1 front, 2 rear, 3 both stop the robot; ARIA's ArCommands.h: "Off (default) is 0".
  int bump_stall_ = 0;
  bool bump_stalled_ = false;  // stopped by a bumper still pressed: the SIP's stall bits are set
  Bumps last_bumps_;
  bool estopped_ = false;
  bool allow_lockstep_ = false, lockstep_ = false, told_no_lockstep_ = false;
  std::uint64_t granted_ = 0;  // reports the lockstep client has asked for, in all
};

}  // namespace tracklab::arcos
