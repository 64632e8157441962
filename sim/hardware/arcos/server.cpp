#include "sim/hardware/arcos/server.hpp"

#include <poll.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

namespace tracklab::arcos {

namespace {

constexpr std::size_t kReadChunk = 4096;  // bytes read per connection per poll

}  // namespace

struct Server::Slot {
  std::size_t index = 0;
  ServedRobot* robot = nullptr;
  std::unique_ptr<TcpListener> listener;
  std::unique_ptr<Transport> conn;
  std::unique_ptr<Session> session;
  bool serial = false;
  std::vector<std::uint8_t> out;        // the output queue: bytes the client has not taken yet
  int pending_baud = -1;                // a HOSTBAUD rate to switch to once the queue is sent
  SteadyClock::time_point since;        // when this session began
  SteadyClock::time_point last_packet;  // when it last sent a valid packet
  std::uint64_t packets_seen = 0;
  double held_for = 0;  // s this session has held the lockstep world while another client waited
  double waited = 0;    // s since its last packet that the world was held by another client
  RobotStatus status;
  std::string name() const {
    return "robot " + std::to_string(index) +
           (serial ? " (serial)" : " (port " + std::to_string(status.port) + ")");
  }
};

Server::Server(ServedWorld& world, ServerOptions options)
    : world_(world), opt_(std::move(options)) {
  if (!opt_.log)
    opt_.log = [](const std::string& s) { std::fprintf(stderr, "serve: %s\n", s.c_str()); };
  if (!opt_.clock) opt_.clock = [] { return SteadyClock::now(); };
  if (!(opt_.speed > 0) || !std::isfinite(opt_.speed))
    throw std::invalid_argument("--speed must be a positive number");
  if (!(opt_.handshake_timeout > 0) || !std::isfinite(opt_.handshake_timeout))
    throw std::invalid_argument("--handshake-timeout must be a positive number of seconds");
  if (!(opt_.idle_timeout > 0) || !std::isfinite(opt_.idle_timeout))
    throw std::invalid_argument("--idle-timeout must be a positive number of seconds");
  if (!(opt_.lockstep_hold > 0) || !std::isfinite(opt_.lockstep_hold))
    throw std::invalid_argument("--lockstep-hold must be a positive number of seconds");
  if (opt_.max_queue < 1024)
    throw std::invalid_argument("the output queue must hold at least 1024 bytes (a few reports)");
  for (std::size_t i = 0; i < world_.robot_count(); ++i) {
    auto s = std::make_unique<Slot>();
    s->index = i;
    s->robot = &world_.robot(i);
    slots_.push_back(std::move(s));
  }
}

Server::~Server() {
  for (auto& s : slots_) {
    if (!s->conn) continue;
    s->robot->command({0, 0});
    opt_.log(s->name() + ": commanded to stop: the server is shutting down");
  }
}

int Server::listen_tcp(std::size_t robot, const std::string& host, int port) {
  Slot& s = *slots_.at(robot);
  s.listener = std::make_unique<TcpListener>(host, port);
  s.status.port = s.listener->port();
  opt_.log(s.name() + ": listening on " + host + ":" + std::to_string(s.status.port));
  return s.status.port;
}

void Server::new_session(Slot& s, bool serial) {
  auto& slot = s;
  s.session = std::make_unique<Session>(
      *s.robot, opt_.identity, serial,
      [this, &slot](const std::string& m) { opt_.log(slot.name() + ": " + m); });
  s.session->allow_lockstep(opt_.lockstep);
  s.robot->connected();
  s.out.clear();
  s.pending_baud = -1;
  s.since = s.last_packet = opt_.clock();
  s.packets_seen = 0;
  s.held_for = s.waited = 0;
}

void Server::attach_serial(std::size_t robot, std::unique_ptr<Transport> line) {
  Slot& s = *slots_.at(robot);
  s.serial = true;
  s.conn = std::move(line);
  new_session(s, true);
  ++s.status.clients;
  s.status.connected = true;
}

Server::RobotStatus Server::status(std::size_t robot) const {
  const Slot& s = *slots_.at(robot);
  RobotStatus st = s.status;
  st.connected = s.conn != nullptr;
  st.queued = s.out.size();
  if (s.session) {
    st.rx = s.session->receiver_stats();
    st.counters = s.session->counters();
  }
  return st;
}

void Server::log_connection(const std::string& line) {
  const auto now = SteadyClock::now();
  if (now - connection_window_ >= kConnectionWindow) {
    if (connection_hidden_ > 0)
      opt_.log(std::to_string(connection_hidden_) + " more connection message(s) not shown");
    connection_window_ = now;
    connection_lines_ = 0;
    connection_hidden_ = 0;
  }
  if (connection_lines_ < kConnectionLines) {
    ++connection_lines_;
    opt_.log(line);
  } else if (connection_hidden_++ == 0) {
    opt_.log("more than " + std::to_string(kConnectionLines) + " connection messages in " +
             std::to_string(kConnectionWindow.count()) +
             " s: the rest of this stretch are counted, not shown");
  }
}

void Server::drop(Slot& s, const std::string& why, bool bad_input, bool line_dead) {
  log_connection(s.name() + ": closing connection: " + why);
  // Safety first: a vanished client must not leave the robot driving.
  s.robot->command({0, 0});
  if (bad_input) ++s.status.dropped;
  if (s.session) {
    s.status.rx = s.session->receiver_stats();
    s.status.counters = s.session->counters();
  }
  s.out.clear();
  if (s.serial) {
    // The line stays: a fresh session waits for the next client's SYNC0.
    if (s.conn && !line_dead) {
      new_session(s, true);
      return;
    }
  }
  s.conn.reset();
  s.session.reset();
}

void Server::flush(Slot& s) {
  if (!s.conn) return;
  if (int b = s.session ? s.session->take_baud_change() : -1; b > 0) s.pending_baud = b;
  try {
    // Never waits: what the client does not take now stays queued for the next poll.
    std::size_t sent = 0;
    while (sent < s.out.size()) {
      std::size_t n = s.conn->write_some(std::span(s.out).subspan(sent));
      if (n == 0) break;
      sent += n;
    }
    s.out.erase(s.out.begin(), s.out.begin() + static_cast<std::ptrdiff_t>(sent));
  } catch (const TransportError& e) {
    drop(s, e.what(), false, true);
    return;
  }
  s.status.queue_peak = std::max(s.status.queue_peak, s.out.size());
  if (s.out.size() > opt_.max_queue) {
    ++s.status.overflowed;
    drop(s,
         "client is not reading (" + std::to_string(s.out.size()) + " bytes queued, limit " +
             std::to_string(opt_.max_queue) + ")",
         false, false);
    return;
  }
  // HOSTBAUD takes effect after the bytes before it have left at the old rate.
  if (s.pending_baud > 0 && s.out.empty()) {
    const int b = s.pending_baud;
    s.pending_baud = -1;
    try {
      s.conn->set_baud(b);
      opt_.log(s.name() + ": HOSTBAUD: line now at " + std::to_string(b) + " baud");
    } catch (const std::exception& e) {
      opt_.log(s.name() + ": HOSTBAUD failed: " + e.what());
    }
  }
}

void Server::service(Slot& s) {
  if (!s.conn) return;
  std::uint8_t buf[kReadChunk];
  try {
    std::size_t n = s.conn->read(buf, std::chrono::milliseconds(0));
    if (n == 0) return;
    s.session->receive(std::span(buf, n), world_.time(), s.out);
  } catch (const TransportError& e) {
    drop(s, e.what(), false, true);
    return;
  }
  Session& ss = *s.session;
  if (ss.packets() != s.packets_seen) {
    // A serial line's session exists before anyone is on it: its handshake starts with the
    // first packet, not when the line was opened.
    if (s.serial && s.packets_seen == 0) s.since = opt_.clock();
    s.packets_seen = ss.packets();
    s.last_packet = opt_.clock();
    s.waited = 0;
  }
  if (!ss.drop_reason().empty()) {
    drop(s, ss.drop_reason(), true, false);
    return;
  }
  if (ss.closed()) {
    const Session* closing = s.session.get();
    flush(s);
    if (s.session.get() != closing) return;  // the flush itself dropped it (queue overflow)
    drop(s, "client sent CLOSE", false, false);
    return;
  }
  if (std::uint64_t g = ss.garbage_since_last_packet(); g > opt_.garbage_limit) {
    drop(s, std::to_string(g) + " bytes without a valid packet: not an ARCOS client", true, false);
    return;
  }
  flush(s);
}

void Server::expire(Slot& s, SteadyClock::time_point now) {
  if (!s.conn || !s.session) return;
  // A serial line with nobody on it is not holding anything: only a begun session expires.
  if (s.serial && s.packets_seen == 0) return;
  auto secs = [](SteadyClock::duration d) { return std::chrono::duration<double>(d).count(); };
  char what[96];
  if (!s.session->open()) {
    if (secs(now - s.since) < opt_.handshake_timeout) return;
    std::snprintf(what, sizeof what, "no handshake (SYNC0-2, OPEN) within %g s",
                  opt_.handshake_timeout);
  } else {
    // A client waiting for a report the world, held by another client, has not produced is not
    // silent: that time does not count.
    if (secs(now - s.last_packet) - s.waited < opt_.idle_timeout) return;
    std::snprintf(what, sizeof what, "no valid packet for %g s", opt_.idle_timeout);
  }
  ++s.status.timed_out;
  drop(s, what, false, false);
}

void Server::poll_io(std::chrono::milliseconds wait) {
  std::vector<pollfd> fds;
  std::vector<std::pair<Slot*, bool>> who;  // slot, is-listener
  // Connections before listeners: a client that just left is noticed before the next one knocks.
  for (auto& s : slots_) {
    if (s->conn) {
      // POLLOUT only while bytes wait: then the client's reading wakes us to send more.
      short ev = POLLIN | (s->out.empty() ? 0 : POLLOUT);
      fds.push_back({s->conn->fd(), ev, 0});
      who.emplace_back(s.get(), false);
    }
  }
  for (auto& s : slots_) {
    if (s->listener) {
      fds.push_back({s->listener->fd(), POLLIN, 0});
      who.emplace_back(s.get(), true);
    }
  }
  int r = ::poll(fds.data(), fds.size(), static_cast<int>(std::max<long long>(0, wait.count())));
  for (std::size_t i = 0; r > 0 && i < fds.size(); ++i) {
    if (!fds[i].revents) continue;
    Slot& s = *who[i].first;
    if (!who[i].second) {
      if (s.conn && s.conn->fd() == fds[i].fd && (fds[i].revents & POLLOUT)) flush(s);
      if (s.conn && s.conn->fd() == fds[i].fd && (fds[i].revents & ~POLLOUT)) service(s);
      continue;
    }
    while (auto c = s.listener->accept()) {
      // The current client may have just sent CLOSE or hung up: drain what is already here.
      for (int k = 0; k < 4 && s.conn && !s.serial; ++k) service(s);
      if (s.conn) {
        // One client per robot, as the real serial port: refuse the newcomer, keep the first.
        ++s.status.refused;
        log_connection(s.name() + ": refused " + c->description() +
                       ": a client is already connected");
        continue;  // c closes here
      }
      log_connection(s.name() + ": client " + c->description() + " connected");
      c->limit_send_buffer(static_cast<int>(opt_.max_queue));
      s.conn = std::move(c);
      new_session(s, false);
      ++s.status.clients;
    }
  }
  const auto now = opt_.clock();
  account_holds(now);
  for (auto& s : slots_) expire(*s, now);
}

void Server::account_holds(SteadyClock::time_point now) {
  const double dt =
      last_account_ ? std::chrono::duration<double>(now - *last_account_).count() : 0.0;
  last_account_ = now;
  if (!opt_.lockstep) return;
  auto holds = [](const Slot& s) { return s.session && s.session->holds_world(); };
  auto waits = [](const Slot& s) {
    return s.session && s.session->open() && !s.session->holds_world();
  };
  const bool held = std::any_of(slots_.begin(), slots_.end(), [&](auto& s) { return holds(*s); });
  const bool waiting =
      std::any_of(slots_.begin(), slots_.end(), [&](auto& s) { return waits(*s); });
  for (auto& s : slots_) {
    if (waits(*s) && held) s->waited += dt;
    s->held_for = holds(*s) && waiting ? s->held_for + dt : 0.0;
  }
  for (auto& s : slots_) {
    if (s->held_for < opt_.lockstep_hold) continue;
    char what[160];
    std::snprintf(what, sizeof what,
                  "held the lockstep world for %.2f s without a STEP while another client "
                  "waited (limit %g s): let go so the others run",
                  s->held_for, opt_.lockstep_hold);
    ++s->status.timed_out;
    drop(*s, what, false, false);
  }
}

bool Server::can_step() const {
  if (!opt_.lockstep) return true;
  bool any_open = false;
  for (const auto& s : slots_) {
    if (!s->session) continue;
    if (s->session->holds_world()) return false;
    any_open = any_open || s->session->open();
  }
  return any_open;
}

void Server::step() {
  world_.advance();
  double t = world_.time();
  for (auto& s : slots_) {
    if (!s->session) continue;
    s->session->tick(t, s->out);
    flush(*s);
  }
}

void Server::run(const std::atomic<bool>& stop) {
  const double dt = world_.step_period();
  auto wall0 = opt_.clock();
  double sim0 = world_.time();
  // The only wall clock in the simulation's path: it paces how fast simulated time may run.
  while (!stop.load()) {
    double target = sim0 + std::chrono::duration<double>(opt_.clock() - wall0).count() * opt_.speed;
    int steps = 0;
    bool held = false;
    while (world_.time() + dt <= target + 1e-12) {
      if (!can_step()) {
        held = true;
        break;
      }
      step();
      if (++steps >= 1000) break;  // keep I/O serviced even when behind
    }
    if (held || !can_step()) {
      // Held in lockstep: the pace starts again from here, so a release is not a burst.
      wall0 = opt_.clock();
      sim0 = world_.time();
    } else if (target - world_.time() > 1.0) {
      opt_.log("falling behind by " + std::to_string(target - world_.time()) +
               " s of simulated time; resetting the pace (try a lower --speed)");
      wall0 = opt_.clock();
      sim0 = world_.time();
    }
    double ahead = world_.time() + dt - target;  // sim seconds until the next step is due
    auto wait = std::chrono::milliseconds(
        static_cast<long long>(std::clamp(ahead / opt_.speed * 1000, 0.0, 10.0)));
    if (held) wait = std::chrono::milliseconds(10);  // woken early by the client's STEP
    poll_io(wait);
  }
}

}  // namespace tracklab::arcos
