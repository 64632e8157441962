#include "sim/hardware/arcos/arcos_backend.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/hardware/arcos/units.hpp"

namespace tracklab::arcos {

namespace {

using clock = std::chrono::steady_clock;
using std::chrono::duration_cast;
using std::chrono::milliseconds;

clock::duration seconds(double s) {
  return duration_cast<clock::duration>(std::chrono::duration<double>(s));
}

// Without CONFIG: conservative P3-DX limits well inside every published maximum.
constexpr double kFallbackVMax = 0.5;           // m/s
constexpr double kFallbackWMax = 0.8726646259;  // rad/s, 50 deg/s

}  // namespace

ArcosBackend::ArcosBackend(ArcosOptions options) : opt_(std::move(options)) {
  if (!opt_.print)
    opt_.print = [](const std::string& s) { std::fprintf(stderr, "arcos: %s\n", s.c_str()); };
  if (!(opt_.report_timeout > 0)) throw std::invalid_argument("report timeout must be > 0 s");
  if (opt_.dry_run) {
    identity_ = {"dry-run", "Pioneer", "p3dx-sh"};
    limits_ = {opt_.v_max > 0 ? opt_.v_max : kFallbackVMax,
               opt_.w_max > 0 ? opt_.w_max : kFallbackWMax};
    opt_.print("dry run: nothing is opened; limits v_max=" + std::to_string(limits_.v_max) +
               " m/s w_max=" + std::to_string(limits_.w_max) + " rad/s");
    send(command(cmd::kSync0));
    send(command(cmd::kSync1));
    send(command(cmd::kSync2));
    send(command(cmd::kOpen));
    send(command(cmd::kConfig, 1));
    return;
  }
  connect();
  handshake();
}

ArcosBackend::ArcosBackend(std::unique_ptr<Transport> transport, ArcosOptions options)
    : opt_(std::move(options)), io_(std::move(transport)) {
  if (!opt_.print)
    opt_.print = [](const std::string& s) { std::fprintf(stderr, "arcos: %s\n", s.c_str()); };
  if (!io_) throw std::invalid_argument("ArcosBackend: no transport");
  opt_.dry_run = false;
  handshake();
}

ArcosBackend::~ArcosBackend() {
  stop();
}

std::string ArcosBackend::name() const {
  return "arcos:" + identity_.name + "(" + identity_.robot_class + "/" + identity_.subclass + ")";
}

void ArcosBackend::connect() {
  try {
    if (!opt_.serial.empty()) {
      io_ = SerialTransport::open(opt_.serial, opt_.baud);
    } else {
      auto [host, port] = parse_host_port(opt_.connect, 8101);
      io_ = TcpTransport::connect(host, port, milliseconds(2000));
    }
  } catch (const std::invalid_argument& e) {
    throw;
  } catch (const std::exception& e) {
    throw ArcosError(std::string("cannot reach the robot: ") + e.what());
  }
}

void ArcosBackend::send(const std::vector<std::uint8_t>& f) {
  ++stats_.sent;
  if (opt_.dry_run) {
    Receiver r;
    r.feed(f);
    auto p = r.next();
    std::string hex;
    char b[4];
    for (auto c : f) {
      std::snprintf(b, sizeof b, "%02x ", c);
      hex += b;
    }
    opt_.print("would send " + (p ? describe_command(*p) : std::string("?")) + "  [" +
               hex.substr(0, hex.size() - 1) + "]");
    return;
  }
  try {
    io_->write(f, milliseconds(500));
  } catch (const TransportError& e) {
    link_lost_ = e.what();
    fail(std::string("lost the robot while sending: ") + e.what());
  }
}

std::optional<Packet> ArcosBackend::receive(clock::time_point deadline) {
  for (;;) {
    if (auto p = rx_.next()) return p;
    auto left = duration_cast<milliseconds>(deadline - clock::now());
    if (left.count() < 0) return std::nullopt;
    std::uint8_t buf[512];
    std::size_t n = 0;
    try {
      n = io_->read(buf, std::max(left, milliseconds(1)));
    } catch (const TransportError& e) {
      link_lost_ = e.what();
      fail(std::string(handshaking_ ? "the robot closed the connection during the handshake (is "
                                      "another client connected?): "
                                    : "lost the robot: ") +
           e.what());
    }
    if (n == 0 && clock::now() >= deadline) return std::nullopt;
    rx_.feed(std::span(buf, n));
  }
}

std::optional<Packet> ArcosBackend::receive_waiting() {
  if (auto p = rx_.next()) return p;
  std::uint8_t buf[512];
  try {
    const std::size_t n = io_->read(buf, milliseconds(0));
    rx_.feed(std::span(buf, n));
  } catch (const TransportError& e) {
    link_lost_ = e.what();
    fail(std::string("lost the robot: ") + e.what());
  }
  return rx_.next();
}

void ArcosBackend::fail(const std::string& why) {
  stop();
  throw ArcosError(why);
}

void ArcosBackend::handshake() {
  const std::string where = io_->description();
  handshaking_ = true;
  int attempt = 0;
  for (;;) {
    if (attempt++ >= opt_.handshake_attempts)
      fail("no ARCOS robot answered the handshake on " + where + " (" +
           std::to_string(opt_.handshake_attempts) + " attempts; is another client connected?)");
    bool ok = true;
    for (std::uint8_t step = 0; step < 3 && ok; ++step) {
      send(command(step));
      auto deadline = clock::now() + seconds(opt_.handshake_timeout);
      for (;;) {
        auto p = receive(deadline);
        if (!p) {
          ok = false;
          break;
        }
        if (p->id() == type::kSipStopped || p->id() == type::kSipMoving) {
          // A robot still open from an earlier session: close it and start again.
          send(command(cmd::kClose));
          ok = false;
          break;
        }
        if (p->id() != step) {
          ok = false;  // out of sequence: start again at SYNC0
          break;
        }
        if (step == 2) {
          auto id = decode_identity(*p);
          if (!id) {
            ok = false;
            break;
          }
          identity_ = *id;
        }
        break;
      }
    }
    if (ok) break;
    rx_.reset();
  }
  handshaking_ = false;
  distance_factor_ = units::distance_factor_mm(identity_.subclass);
  opt_.print("connected to " + identity_.name + " (" + identity_.robot_class + " " +
             identity_.subclass + ") on " + where);

  // Lockstep from before OPEN, so the world waits for this client from its first report on.
  if (opt_.lockstep) send(command(cmd::kStep, 0));
  send(command(cmd::kOpen));
  // CONFIG every 200 ms until it arrives or config_timeout passes.
  bool have_config = false;
  auto give_up = clock::now() + seconds(opt_.config_timeout);
  while (!have_config && clock::now() < give_up) {
    send(command(cmd::kConfig, 1));
    auto deadline = std::min(give_up, clock::now() + milliseconds(200));
    while (auto p = receive(deadline)) {
      if (auto c = decode_config(*p)) {
        config_ = *c;
        have_config = true;
        break;
      }
      if (auto m = decode_motor_report(*p)) take_report(*m);
    }
  }
  have_config_ = have_config;
  if (have_config) {
    double v = units::mm_to_m(std::min(config_.trans_vel_max, config_.trans_vel_top));
    double w = units::deg_to_rad(std::min(config_.rot_vel_max, config_.rot_vel_top));
    if (config_.trans_vel_top == 0) v = units::mm_to_m(config_.trans_vel_max);
    if (config_.rot_vel_top == 0) w = units::deg_to_rad(config_.rot_vel_max);
    limits_ = {v > 0 ? v : kFallbackVMax, w > 0 ? w : kFallbackWMax};
    if (config_.sip_cycle > 0) sip_cycle_ = config_.sip_cycle * 1e-3;
  } else {
    limits_ = {kFallbackVMax, kFallbackWMax};
    opt_.print("no CONFIG packet within " + std::to_string(opt_.config_timeout) +
               " s: using conservative limits");
  }
  if (opt_.v_max > 0) limits_.v_max = std::min(limits_.v_max, opt_.v_max);
  if (opt_.w_max > 0) limits_.w_max = std::min(limits_.w_max, opt_.w_max);

  if (have_config && config_.auto_baud == 2 && opt_.host_baud > 0 && !opt_.serial.empty()) {
    int code = hostbaud_code(opt_.host_baud);
    if (code < 0) fail("HOSTBAUD: " + std::to_string(opt_.host_baud) + " is not an offered rate");
    send(command(cmd::kHostBaud, code));
    try {
      io_->set_baud(opt_.host_baud);
    } catch (const std::exception& e) {
      fail(std::string("HOSTBAUD: ") + e.what());
    }
  }
}

std::vector<std::vector<std::uint8_t>> ArcosBackend::cap_commands(bool restore) const {
  std::vector<std::vector<std::uint8_t>> out;
  const ArcosOptions::FirmwareCaps& c = opt_.firmware;
  // Rounded down to the wire's whole units: a cap is never raised by its conversion.
  auto mm = [](double si) { return units::saturate(std::floor(units::m_to_mm(si)), 1, 32767); };
  auto deg = [](double si) { return units::saturate(std::floor(units::rad_to_deg(si)), 1, 32767); };
  if (c.v_max > 0)
    out.push_back(command(cmd::kSetV,
                          restore ? config_.trans_vel_max : mm(std::min(c.v_max, limits_.v_max))));
  if (c.w_max > 0)
    out.push_back(command(cmd::kSetRv,
                          restore ? config_.rot_vel_max : deg(std::min(c.w_max, limits_.w_max))));
  if (c.accel > 0) out.push_back(command(cmd::kSetA, restore ? config_.trans_acc : mm(c.accel)));
  if (c.alpha > 0) out.push_back(command(cmd::kSetRa, restore ? config_.rot_acc : deg(c.alpha)));
  return out;
}

void ArcosBackend::require_active(const char* what) const {
  if (stopped_) throw ArcosError(std::string("ArcosBackend: ") + what + " after stop()");
  if (!active_) throw ArcosError(std::string("ArcosBackend: ") + what + " before activate()");
}

void ArcosBackend::activate() {
  if (stopped_) throw ArcosError("ArcosBackend: activate after stop()");
  if (active_) return;
  // The reports sent between OPEN and now (while the run was being checked) are of a robot
  // with its motors off and the odometry not yet reset: none of them may count as the first.
  if (!opt_.dry_run)
    while (receive(clock::now() + milliseconds(1))) {
    }
  send(command(cmd::kEnable, 1));
  active_ = true;
  if (opt_.reset_odometry) send(command(cmd::kSetO));
  // Without CONFIG there is nothing to restore at stop(): the caps are written all the same
  // (the robot's safety outweighs its settings), and the restore is skipped.
  for (const auto& f : cap_commands(false)) send(f);
  caps_written_ = have_config_;
  send(command(cmd::kVel, 0));
  send(command(cmd::kRVel, 0));
  if (opt_.dry_run) return;
  // Lockstep: STEP 0 asks for this instant's report (the world has not moved since OPEN, so it
  // is already SETO's) and the run starts where the robot was placed, as a direct simulation
  // does. Otherwise skip the reports produced before SETO took effect; fail if none come at all.
  if (opt_.lockstep) send(command(cmd::kStep, 0));
  have_pos_ = false;
  for (int i = 0; i < (opt_.lockstep ? 0 : 2); ++i) {
    auto deadline = clock::now() + seconds(opt_.report_timeout);
    for (;;) {
      auto p = receive(deadline);
      if (!p)
        fail("no motor report within " + std::to_string(opt_.report_timeout) + " s after OPEN");
      if (decode_motor_report(*p)) break;
    }
  }
  x_units_ = y_units_ = 0;
  sip_count_ = 0;
  report_ = RobotReport{};
  auto deadline = clock::now() + seconds(opt_.report_timeout);
  for (;;) {
    auto p = receive(deadline);
    if (!p) fail("no motor report within " + std::to_string(opt_.report_timeout) + " s after OPEN");
    if (auto m = decode_motor_report(*p)) {
      take_report(*m);
      break;
    }
  }
  sip_count_ = 0;
  report_.t = 0;
}

void ArcosBackend::take_report(const MotorReport& m) {
  ++stats_.reports;
  last_sip_ = m;
  ++sip_count_;
  // Positions are 15-bit counters: accumulate the unwrapped change, never the raw value.
  if (!have_pos_) {
    x_units_ = units::pos_delta(m.x, 0);
    y_units_ = units::pos_delta(m.y, 0);
    have_pos_ = true;
  } else {
    x_units_ += units::pos_delta(m.x, last_x_);
    y_units_ += units::pos_delta(m.y, last_y_);
  }
  last_x_ = m.x;
  last_y_ = m.y;
  RobotReport r;
  r.t = static_cast<double>(sip_count_) * sip_cycle_;
  r.odom.x = units::pos_units_to_m(static_cast<double>(x_units_), distance_factor_);
  r.odom.y = units::pos_units_to_m(static_cast<double>(y_units_), distance_factor_);
  r.odom.theta = units::angle_from_wire(m.th);
  r.v_left = units::wheel_from_wire(m.vel_left);
  r.v_right = units::wheel_from_wire(m.vel_right);
  r.twist.v = (r.v_left + r.v_right) / 2;
  r.twist.w = m.extras.count >= 8 ? units::rotvel_from_wire(m.extras.rotvel)
                                  : (m.vel_right - m.vel_left) / 2.0 * units::kDiffConvFactor;
  r.battery = m.extras.count >= 6 && m.extras.battery_x10 > 0
                  ? units::battery_from_wire(m.extras.battery_x10)
                  : units::battery_from_wire(m.battery);
  r.stall_left = (m.stall_bumpers & kStallLeft) != 0;
  r.stall_right = (m.stall_bumpers & kStallRight) != 0;
  r.motors_enabled = (m.flags & kFlagMotorsEnabled) != 0;
  report_ = r;
}

void ArcosBackend::write(const Twist2& c) {
  require_active("write");
  double v = std::isfinite(c.v) ? std::clamp(c.v, -limits_.v_max, limits_.v_max) : 0.0;
  double w = std::isfinite(c.w) ? std::clamp(c.w, -limits_.w_max, limits_.w_max) : 0.0;
  send(command(cmd::kVel, units::speed_mm(v)));
  send(command(cmd::kRVel, units::speed_deg(w)));
  wrote_this_period_ = true;
}

void ArcosBackend::send_command(std::uint8_t id, int value) {
  require_active("send_command");
  send(command(id, value));
  wrote_this_period_ = true;
}

void ArcosBackend::advance(double period) {
  require_active("advance");
  if (!(period > 0)) throw std::invalid_argument("advance: period must be > 0 s");
  const double t_now = report_.t;
  if (!wrote_this_period_ || t_now - last_pulse_ >= opt_.pulse_period - 1e-9) {
    send(command(cmd::kPulse));
    last_pulse_ = t_now;
  }
  wrote_this_period_ = false;
  // The period is measured in report cycles: the robot's clock, not ours.
  auto cycles =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(period / sip_cycle_)));
  const std::uint64_t target = sip_count_ + cycles;
  // After this period's commands: the lockstep world may now run to the period's last report.
  if (opt_.lockstep && !opt_.dry_run)
    send(command(cmd::kStep, static_cast<int>(std::min<std::uint64_t>(cycles, 65535))));
  if (opt_.dry_run) {
    sip_count_ = target;
    report_.t = static_cast<double>(sip_count_) * sip_cycle_;
    return;
  }
  while (sip_count_ < target) {
    auto deadline = clock::now() + seconds(opt_.report_timeout);
    bool got = false;
    while (!got) {
      auto p = receive(deadline);
      if (!p)
        fail("no motor report from " + io_->description() + " for " +
             std::to_string(static_cast<int>(opt_.report_timeout * 1000)) + " ms: robot stopped");
      if (p->id() == type::kSipStopped || p->id() == type::kSipMoving) {
        if (auto m = decode_motor_report(*p)) {
          take_report(*m);
          got = true;
        } else {
          ++stats_.bad_reports;
        }
      } else {
        ++stats_.other_packets;
      }
    }
  }
  // The loop was away longer than the period (a slow controller): the reports that came
  // meanwhile are newer than the one above. The robot is acted on from the newest.
  std::uint64_t skipped = 0;
  while (auto p = receive_waiting()) {
    if (p->id() != type::kSipStopped && p->id() != type::kSipMoving) {
      ++stats_.other_packets;
      continue;
    }
    if (auto m = decode_motor_report(*p)) {
      take_report(*m);
      ++skipped;
    } else {
      ++stats_.bad_reports;
    }
  }
  stats_.stale_reports += skipped;
  stats_.most_behind = std::max(stats_.most_behind, skipped);
}

Backend::Lag ArcosBackend::lag() const {
  return {static_cast<std::size_t>(stats_.stale_reports),
          static_cast<double>(stats_.most_behind) * sip_cycle_};
}

void ArcosBackend::stop() noexcept {
  if (stopped_) return;
  stopped_ = true;
  if (!opt_.dry_run && !io_) return;
  // A link already seen dead (read or write failed): whatever is written now reaches no robot.
  if (!link_lost_.empty())
    stop_error_ = "the link to the robot is gone (" + link_lost_ + "): the stop could not be sent";
  // Each packet on its own: a dead link must not skip the rest, and nothing may leave here.
  try {
    // The stop first; then the robot's own caps back, so the next program finds it as it was.
    std::vector<std::vector<std::uint8_t>> frames = {command(cmd::kVel, 0), command(cmd::kRVel, 0)};
    if (caps_written_)
      for (auto& f : cap_commands(true)) frames.push_back(std::move(f));
    frames.push_back(command(cmd::kEnable, 0));
    frames.push_back(command(cmd::kClose));
    for (const auto& f : frames) {
      try {
        if (opt_.dry_run) {
          send(f);
        } else {
          ++stats_.sent;
          io_->write(f, milliseconds(200));
        }
      } catch (const std::exception& e) {
        if (stop_error_.empty())
          stop_error_ = std::string("the stop could not be sent: ") + e.what();
      } catch (...) {
        if (stop_error_.empty()) stop_error_ = "the stop could not be sent";
      }
    }
    if (io_) io_->close();
  } catch (...) {
  }
}

ArcosBackend::Stats ArcosBackend::stats() const {
  Stats s = stats_;
  s.rx = rx_.stats();
  return s;
}

}  // namespace tracklab::arcos
