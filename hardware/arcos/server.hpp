// The simulator as an ARCOS robot: each robot of a ServedWorld on its own TCP port (or serial
// line), one client at a time, SIPs every report period, paced in simulated time.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hardware/arcos/packets.hpp"
#include "hardware/arcos/protocol.hpp"
#include "hardware/arcos/served_robot.hpp"
#include "hardware/arcos/transport.hpp"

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
  double v_ = 0, w_ = 0;  // set-points as last commanded
  double v_max_, w_max_, ta_, td_, ra_, rd_;
  bool heading_mode_ = false;
  double heading_target_ = 0, last_heading_update_ = -1e9, last_host_command_ = 0;
  double next_report_ = 0;
  int encoder_mode_ = 0;
  std::uint16_t sonar_flags_ = 0;
  bool estopped_ = false;
};

struct ServerOptions {
  double speed = 1.0;  // simulated seconds per wall-clock second
  Identity identity;   // name, class, subclass in the SYNC2 reply
  LogFn log;           // one line per event; default: stderr
  // Bytes of garbage without one valid packet before the connection is dropped as hostile.
  std::size_t garbage_limit = 4096;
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
  // Unpaced pieces, for tests and benchmarks: accept/read/write once, waiting at most `wait`;
  // and one world step with each session's tick.
  void poll_io(std::chrono::milliseconds wait);
  void step();

  struct RobotStatus {
    int port = 0;  // 0 for a serial line
    bool connected = false;
    std::uint64_t clients = 0;  // sessions accepted so far
    std::uint64_t refused = 0;  // second clients turned away
    std::uint64_t dropped = 0;  // connections dropped for bad input
    Receiver::Stats rx;         // of the current (or last) session
    Session::Counters counters;
  };
  RobotStatus status(std::size_t robot) const;

 private:
  struct Slot;
  void drop(Slot& s, const std::string& why, bool bad_input, bool line_dead);
  void flush(Slot& s);
  void service(Slot& s);  // reads and handles what a connection sent
  ServedWorld& world_;
  ServerOptions opt_;
  std::vector<std::unique_ptr<Slot>> slots_;
};

}  // namespace tracklab::arcos
