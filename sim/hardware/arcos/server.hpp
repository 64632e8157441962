// The simulator as an ARCOS robot: each robot of a ServedWorld on its own TCP port (or serial
// line), one client at a time, SIPs every report period, paced in simulated time. No client can
// stall the others (writes never block; a client that does not read is dropped) or hold a robot
// (a handshake deadline and an idle time close silent connections). The sockets and the pace
// are here; each client's protocol is a Session (session.hpp).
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
#include "sim/hardware/arcos/session.hpp"
#include "sim/hardware/arcos/transport.hpp"

namespace tracklab::arcos {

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
