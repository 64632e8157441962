// The simulator as an ARCOS robot: each robot of a ServedWorld on its own TCP port (or serial
// line), one client at a time, SIPs every report period, paced in simulated time. No client can
// stall the others (writes never block; a client that does not read is dropped) or hold a robot
// (a handshake deadline and an idle time close silent connections).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sim/hardware/arcos/packets.hpp"
#include "sim/hardware/arcos/protocol.hpp"
#include "sim/hardware/arcos/served_robot.hpp"
#include "sim/hardware/arcos/transport.hpp"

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

using SteadyClock = std::chrono::steady_clock;

struct ServerOptions {
  double speed = 1.0;  // simulated seconds per wall-clock second (in lockstep: at most)
  Identity identity;   // name, class, subclass in the SYNC2 reply
  LogFn log;           // one line per event; default: stderr
  // Bytes of garbage without one valid packet before the connection is dropped as hostile.
  std::size_t garbage_limit = 4096;
  // Bytes waiting to be sent to one client before it counts as not reading and is dropped; the
  // kernel's send buffer is capped to the same. 16 KiB is 30 s of the report stream (a 41-byte
  // SIP and a 14-byte encoder packet every 100 ms, 550 B/s): a client may pause for longer than
  // ARIA's own 8 s link timeout and catch up, while a client flooding requests without reading
  // (a 118-byte CONFIG reply each) is cut off after about 140 of them.
  std::size_t max_queue = 16384;
  // Wall-clock seconds from connecting to OPEN: clients wait about 1 s for each of the three
  // SYNC replies, so a client still not open after 5 s is not handshaking and loses the robot.
  double handshake_timeout = 5.0;
  // Wall-clock seconds without one valid packet from an open client before it is closed (a
  // silent client, one stopped mid-packet): ARIA's own 8 s without packets. Clients send at
  // least a PULSE every 0.5 s; the robot's 2 s watchdog has stopped it long before.
  double idle_timeout = 8.0;
  // `serve --lockstep`: simulated time advances only while a client is open, and a client that
  // sent STEP holds the world at each report until its next STEP. The world is one: while it is
  // held, every robot waits, so lockstep is for one client (or clients that all send STEP);
  // clients that never send STEP are served as usual when no STEP client holds the world.
  bool lockstep = false;
  // Wall-clock seconds a lockstep client may hold the world while another open client waits on
  // it; past that it is dropped (its robot stopped, the reason logged) and the world runs on. A
  // lone client holds as long as it likes. 0.3 s is three report periods: held that long, the
  // waiting clients still get their next report inside `run --backend arcos`'s 0.5 s deadline.
  double lockstep_hold = 0.3;
  // The wall clock for pacing and the link timeouts; default std::chrono::steady_clock.
  std::function<SteadyClock::time_point()> clock;
};

class Server {
 public:
  // The world must outlive the server; ~Server stops every connected robot.
  explicit Server(ServedWorld& world, ServerOptions options = {});
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Serves robot i on a TCP port (0 = any free one); returns the bound port.
  int listen_tcp(std::size_t robot, const std::string& host, int port);
  // Serves robot i on an open serial line or pty master (CONFIG offers AutoBaud there).
  void attach_serial(std::size_t robot, std::unique_ptr<Transport> line);

  // Paced loop until stop becomes true: world time follows the steady clock times speed.
  void run(const std::atomic<bool>& stop);
  // Unpaced pieces, for tests and benchmarks: accept/read/write once, waiting at most `wait`
  // (and close connections past their deadlines); and one world step with each session's tick.
  void poll_io(std::chrono::milliseconds wait);
  void step();
  // Whether the world may advance now: false in lockstep while no client is open or a lockstep
  // client holds it.
  bool can_step() const;

  struct RobotStatus {
    int port = 0;  // 0 for a serial line
    bool connected = false;
    std::uint64_t clients = 0;     // sessions accepted so far
    std::uint64_t refused = 0;     // second clients turned away
    std::uint64_t dropped = 0;     // connections dropped for bad input
    std::uint64_t timed_out = 0;   // closed for silence (handshake, idle) or a lockstep hold
    std::uint64_t overflowed = 0;  // connections dropped for not reading (queue full)
    std::size_t queued = 0;        // bytes now waiting to be sent
    std::size_t queue_peak = 0;    // most bytes ever waiting, over all sessions
    Receiver::Stats rx;            // of the current (or last) session
    Session::Counters counters;
  };
  RobotStatus status(std::size_t robot) const;

 private:
  struct Slot;
  void drop(Slot& s, const std::string& why, bool bad_input, bool line_dead);
  void flush(Slot& s);
  void service(Slot& s);                              // reads and handles what a connection sent
  void expire(Slot& s, SteadyClock::time_point now);  // closes a connection past its deadline
  // Lockstep: how long each client has held the world while others waited (dropping one held
  // past opt_.lockstep_hold), and how long each waiting client's silence was the world's.
  void account_holds(SteadyClock::time_point now);
  std::optional<SteadyClock::time_point> last_account_;
  // Logs a connection's arrival or end, at most kConnectionLines per kConnectionWindow: a flood
  // of garbage connections (thousands a second) is counted, not written line by line.
  void log_connection(const std::string& line);
  static constexpr int kConnectionLines = 20;
  static constexpr std::chrono::seconds kConnectionWindow{10};
  SteadyClock::time_point connection_window_{};
  int connection_lines_ = 0;
  std::uint64_t connection_hidden_ = 0;
  void new_session(Slot& s, bool serial);
  ServedWorld& world_;
  ServerOptions opt_;
  std::vector<std::unique_ptr<Slot>> slots_;
};

}  // namespace tracklab::arcos
