#include "sim/hardware/arcos/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "sim/hardware/arcos/transport.hpp"  // hostbaud_rate
#include "sim/hardware/arcos/units.hpp"

namespace tracklab::arcos {

namespace {

double wrap_pi(double a) {
  return std::remainder(a, 2 * std::numbers::pi);
}

constexpr double kHeadingGain = 2.0;     // 1/s: HEAD/DHEAD turn rate per rad of error
constexpr double kMoveGain = 1.5;        // 1/s: MOVE speed per m of distance left
constexpr double kMoveDone = 0.0005;     // m: MOVE holds still once this close (half a SIP mm)
constexpr int kSonarsPerArray = 8;       // ARCOS: arrays of 8 discs, one disc each fires per cycle
constexpr int kBumpSegments = 5;         // P3-DX: 5 front and 5 rear bumper segments (CONFIG)
constexpr double kHeadingUpdate = 0.02;  // s between heading-mode set-point updates

}  // namespace

Session::Session(ServedRobot& robot, Identity identity, bool offer_autobaud, LogFn log)
    : robot_(robot),
      caps_(robot.caps()),
      identity_(std::move(identity)),
      offer_autobaud_(offer_autobaud),
      log_(std::move(log)),
      v_max_(caps_.trans_vel_max),
      w_max_(caps_.rot_vel_max),
      ta_(caps_.trans_accel),
      td_(caps_.trans_decel),
      ra_(caps_.rot_accel),
      rd_(caps_.rot_decel) {
  // Default polling order 0..7 per array, every array on (ARCOS's FLASH defaults).
  const int arrays = (caps_.sonars + kSonarsPerArray - 1) / kSonarsPerArray;
  for (int a = 0; a < arrays; ++a) {
    std::vector<int> seq;
    for (int d = a * kSonarsPerArray; d < std::min(caps_.sonars, (a + 1) * kSonarsPerArray); ++d)
      seq.push_back(d);
    polling_.push_back(seq);
    if (a < 4) sonar_flags_ |= static_cast<std::uint16_t>(1u << (a + 1));
  }
  arrays_present_ = sonar_flags_;
  poll_next_.assign(polling_.size(), 0);
}

int Session::take_baud_change() {
  int b = baud_change_;
  baud_change_ = -1;
  return b;
}

void Session::receive(std::span<const std::uint8_t> bytes, double t,
                      std::vector<std::uint8_t>& out) {
  rx_.feed(bytes);
  while (auto p = rx_.next()) {
    dropped_at_last_packet_ = rx_.stats().dropped_bytes;
    handle(*p, t, out);
    if (closed() || !drop_reason_.empty()) return;
  }
}

void Session::motion(double t) {
  last_host_command_ = t;
  if (estopped_) {
    // E-stopped: motion commands are not stored (ENABLE 1 would otherwise replay them).
    v_ = w_ = 0;
    robot_.keepalive();
    return;
  }
  robot_.command({v_, w_});
}

void Session::halt() {
  heading_mode_ = move_mode_ = false;
  v_ = w_ = 0;
  robot_.command({0, 0});
}

bool Session::malformed(const std::string& what) {
  ++counters_.malformed;
  // Logged, but not without bound: a hostile client must not flood the log.
  if (log_ && (counters_.malformed <= 10 || counters_.malformed % 1000 == 0))
    log_("dropped " + what + " (" + std::to_string(counters_.malformed) + " so far)");
  return false;
}

double Session::heading_now() const {
  RobotReport r = robot_.report();
  // A SETO whose report has not come yet: the heading is already 0 in the frame it made.
  if (seto_at_ >= 0 && r.t <= seto_at_) return 0;
  return r.odom.theta;
}

double Session::path_travelled() const {
  // The signed path length from the encoders: SETO does not touch them, turns do not count.
  if (!(caps_.ticks_per_m > 0)) return 0;
  return 0.5 *
         (static_cast<double>(robot_.encoder_left()) +
          static_cast<double>(robot_.encoder_right())) /
         caps_.ticks_per_m;
}

ConfigPacket Session::config() const {
  ConfigPacket c;
  c.type = identity_.robot_class;
  c.subtype = identity_.subclass;
  c.name = identity_.name;
  c.serial = "0";
  c.rot_vel_top = static_cast<std::uint16_t>(units::speed_deg(caps_.rot_vel_top));
  c.trans_vel_top = static_cast<std::uint16_t>(units::speed_mm(caps_.trans_vel_top));
  c.rot_acc_top = static_cast<std::uint16_t>(units::speed_deg(std::max(ra_, rd_)));
  c.trans_acc_top = static_cast<std::uint16_t>(units::speed_mm(std::max(ta_, td_)));
  c.pwm_max = 1000;
  c.sip_cycle = static_cast<std::uint8_t>(units::saturate(caps_.report_period * 1000, 1, 255));
  c.host_baud = 0;  // 9600 until HOSTBAUD
  c.watchdog = static_cast<std::uint16_t>(units::saturate(caps_.watchdog_timeout * 1000, 0, 65535));
  c.rev_count = static_cast<std::uint16_t>(
      units::saturate(caps_.ticks_per_m * std::numbers::pi * caps_.wheel_separation, 0, 65535));
  c.rot_vel_max = static_cast<std::uint16_t>(units::speed_deg(w_max_));
  c.trans_vel_max = static_cast<std::uint16_t>(units::speed_mm(v_max_));
  c.rot_acc = static_cast<std::uint16_t>(units::speed_deg(ra_));
  c.rot_decel = static_cast<std::uint16_t>(units::speed_deg(rd_));
  c.trans_acc = static_cast<std::uint16_t>(units::speed_mm(ta_));
  c.trans_decel = static_cast<std::uint16_t>(units::speed_mm(td_));
  c.auto_baud = offer_autobaud_ ? 2 : 0;
  c.ticks_mm = static_cast<std::uint16_t>(units::saturate(caps_.ticks_per_m / 1000, 0, 65535));
  // What the robot carries: the SIP's sonar and bumper bits mean something only with these. The
  // doc's layout has FrontSonar as the count of front discs (array 1) and RearSonar the rear ones.
  const int arrays = (caps_.sonars + kSonarsPerArray - 1) / kSonarsPerArray;
  c.front_sonar = static_cast<std::uint16_t>(std::min(caps_.sonars, kSonarsPerArray));
  c.rear_sonar = static_cast<std::uint8_t>(std::max(0, caps_.sonars - kSonarsPerArray));
  c.front_bumps = caps_.bumpers ? kBumpSegments : 0;
  c.rear_bumps = caps_.bumpers ? kBumpSegments : 0;
  c.sonar_cycle = arrays > 0 ? static_cast<std::uint8_t>(std::lround(sonar_interval_ * 1000)) : 0;
  c.firmware_version = "tracklab-sim";
  return c;
}

void Session::handle(const Packet& p, double t, std::vector<std::uint8_t>& out) {
  auto append = [&](const std::vector<std::uint8_t>& b) {
    out.insert(out.end(), b.begin(), b.end());
  };
  const std::uint8_t id = p.id();
  // The handshake: SYNC0, SYNC1, SYNC2 in order; anything out of sequence starts again.
  if (state_ == State::kSync0 || state_ == State::kSync1 || state_ == State::kSync2) {
    ++counters_.commands;
    if (id == cmd::kSync0) {
      append(command(cmd::kSync0));
      state_ = State::kSync1;
    } else if (id == cmd::kSync1 && state_ == State::kSync1) {
      append(command(cmd::kSync1));
      state_ = State::kSync2;
    } else if (id == cmd::kSync2 && state_ == State::kSync2) {
      append(encode(identity_));
      state_ = State::kReady;
    } else {
      state_ = State::kSync0;
    }
    return;
  }
  if (state_ == State::kClosed) return;

  Argument a = parse_argument(p);
  auto need_int = [&]() {
    if (a.kind == Argument::Kind::kInt) return true;
    return malformed(command_name(id) + ": expected an integer argument");
  };
  ++counters_.commands;
  // The watchdog is fed by any command (ARIA sends only PULSE during a long MOVE or HEAD); STEP
  // is simulation control, not a command to the robot.
  if (id != cmd::kStep) last_host_command_ = std::max(last_host_command_, t);
  switch (id) {
    case cmd::kPulse:
      robot_.keepalive();
      break;
    case cmd::kOpen:
      if (state_ != State::kOpen) {
        state_ = State::kOpen;
        // Phase-locked to the firmware's own report cycle, so no SIP is older than one step.
        double last = robot_.report().t;
        next_report_ = last > t - caps_.report_period && last <= t ? last + caps_.report_period
                                                                   : t + caps_.report_period;
      }
      robot_.keepalive();
      break;
    case cmd::kClose:
      robot_.command({0, 0});
      robot_.enable(false);
      state_ = State::kClosed;
      break;
    case cmd::kEnable:
      if (!need_int()) break;
      // Both ways the robot starts from rest: no set-point or goal from before (or from an
      // e-stop) is replayed.
      halt();
      if (a.value != 0) estopped_ = false;
      robot_.enable(a.value != 0);
      robot_.keepalive();
      break;
    case cmd::kSetA:
    case cmd::kSetRa: {
      if (!need_int()) break;
      bool rot = id == cmd::kSetRa;
      double mag = rot ? units::deg_to_rad(std::abs(a.value)) : units::mm_to_m(std::abs(a.value));
      if (mag <= 0) break;  // zero acceleration would freeze the profile: ignored
      double& acc = rot ? ra_ : ta_;
      double& dec = rot ? rd_ : td_;
      (a.value > 0 ? acc : dec) = mag;
      robot_.set_accelerations(ta_, td_, ra_, rd_);
      robot_.keepalive();
      break;
    }
    case cmd::kSetV:
    case cmd::kSetRv:
      if (!need_int()) break;
      if (id == cmd::kSetV)
        v_max_ = std::min(units::mm_to_m(std::abs(a.value)), caps_.trans_vel_top);
      else
        w_max_ = std::min(units::deg_to_rad(std::abs(a.value)), caps_.rot_vel_top);
      robot_.set_max_speeds(v_max_, w_max_);
      robot_.keepalive();
      break;
    case cmd::kSetO: {
      // Goals in progress keep their meaning: a MOVE counts encoder travel, which SETO does not
      // touch; a HEAD keeps the turn it has left, now in the new frame (heading 0).
      if (heading_mode_) heading_target_ = wrap_pi(heading_target_ - heading_now());
      seto_at_ = t;
      robot_.reset_odometry();
      robot_.keepalive();
      break;
    }
    case cmd::kMove: {
      if (!need_int()) break;
      move_mode_ = true;
      move_start_ = path_travelled();
      move_distance_ = units::mm_to_m(a.value);
      last_heading_update_ = -1e9;  // the next tick sets the speed
      robot_.keepalive();
      break;
    }
    case cmd::kVel:
      if (!need_int()) break;
      move_mode_ = false;
      v_ = units::mm_to_m(a.value);
      motion(t);
      break;
    case cmd::kRVel:
    case cmd::kRotate:
      if (!need_int()) break;
      heading_mode_ = false;
      w_ = units::deg_to_rad(a.value);
      motion(t);
      break;
    case cmd::kVel2: {
      if (!need_int()) break;
      auto [l, r] = split_vel2(a.value);
      double vl = l * units::kVel2Unit, vr = r * units::kVel2Unit;
      v_ = (vl + vr) / 2;
      w_ = caps_.wheel_separation > 0 ? (vr - vl) / caps_.wheel_separation : 0;
      heading_mode_ = move_mode_ = false;
      motion(t);
      break;
    }
    case cmd::kHead:
    case cmd::kDHead: {
      if (!need_int()) break;
      double th = heading_now();
      heading_target_ = wrap_pi(units::deg_to_rad(a.value) + (id == cmd::kDHead ? th : 0.0));
      heading_mode_ = true;
      last_heading_update_ = -1e9;
      robot_.keepalive();
      break;
    }
    case cmd::kStop:
      halt();
      break;
    case cmd::kEStop:
      halt();
      estopped_ = true;
      robot_.estop();
      break;
    case cmd::kConfig:
      append(encode(config()));
      robot_.keepalive();
      break;
    case cmd::kEncoder:
      if (!need_int()) break;
      encoder_mode_ = a.value;
      robot_.keepalive();
      break;
    case cmd::kSonar: {
      // ARCOS: bit 0 on/off, bits 1-4 the arrays it applies to (none given: all of them). Only
      // arrays the robot has can be on: FLAGS bits 1-4 say which arrays are firing.
      if (!need_int()) break;
      unsigned arrays = (static_cast<unsigned>(a.value) >> 1) & 0xF;
      if (arrays == 0) arrays = 0xF;
      auto bits = static_cast<std::uint16_t>((arrays << 1) & arrays_present_);
      sonar_flags_ = a.value & 1 ? sonar_flags_ | bits : sonar_flags_ & ~bits;
      robot_.keepalive();
      break;
    }
    case cmd::kPolling: {
      // A string of disc numbers 1..32 (1-8 array 1, 9-16 array 2, ...): each array named gets
      // that firing order; an empty string turns every array off, orders kept.
      if (a.kind != Argument::Kind::kString) {
        malformed("POLLING: expected a string of sonar numbers");
        break;
      }
      if (a.text.empty()) {
        sonar_flags_ = 0;
      } else {
        std::vector<std::vector<int>> seq(polling_.size());
        bool bad = false;
        for (unsigned char c : a.text) {
          int disc = static_cast<int>(c) - 1;
          if (disc < 0 || disc >= caps_.sonars) {
            bad = true;
            break;
          }
          auto& s = seq[static_cast<std::size_t>(disc / kSonarsPerArray)];
          if (s.size() < 16) s.push_back(disc);
        }
        if (bad) {
          malformed("POLLING: a sonar number outside 1.." + std::to_string(caps_.sonars));
          break;
        }
        for (std::size_t k = 0; k < seq.size(); ++k) {
          if (seq[k].empty()) continue;
          polling_[k] = seq[k];
          poll_next_[k] = 0;
        }
      }
      robot_.keepalive();
      break;
    }
    case cmd::kSonarCycle:
      if (!need_int()) break;
      // The 2..120 ms bounds are estimates, not from a source at hand: the CONFIG field is a u8
      // of ms, and below 2 ms the echo of a 5 m range (29 ms) could not return anyway.
      sonar_interval_ = std::clamp(a.value, 2, 120) / 1000.0;
      robot_.keepalive();
      break;
    case cmd::kBumpStall:
      if (!need_int()) break;
      bump_stall_ = std::clamp(a.value, 0, 3);
      robot_.keepalive();
      break;
    case cmd::kHostBaud: {
      if (!need_int()) break;
      int rate = hostbaud_rate(a.value);
      if (rate < 0) {
        malformed("HOSTBAUD " + std::to_string(a.value) + ": unknown rate code");
        break;
      }
      if (offer_autobaud_) baud_change_ = rate;
      robot_.keepalive();
      break;
    }
    case cmd::kStep:
      // Simulation control, not a motion command: it does not feed the watchdog.
      if (!need_int()) break;
      if (a.value < 0) {
        ++counters_.malformed;
        break;
      }
      if (!allow_lockstep_) {
        if (log_ && !told_no_lockstep_) log_("ignored STEP: this server runs without --lockstep");
        told_no_lockstep_ = true;
        break;
      }
      if (!lockstep_) {
        if (log_) log_("lockstep: the world waits for this client's STEP");
        // Held from the reports already sent, not from the first: a session that turns
        // lockstep late is not held until it has asked for every report it has had.
        granted_ = counters_.reports;
      }
      lockstep_ = true;
      // Only as the session's first report: later, an extra report out of its cycle would take
      // the pending sonar readings and shift the client's report count by a cycle.
      if (a.value == 0 && state_ == State::kOpen && counters_.reports == 0) {
        // STEP 0 when open: this instant's report, at once, without a step. The world has been
        // held since OPEN, so ENABLE, SETO and VEL/RVEL sent since have all taken effect: the
        // client's t = 0 is the instant it opened, where the direct simulation's is too. (Three
        // report cycles awaited here started the served run 0.3 s after the robot was placed and
        // the direct one at once, while the contacts still settle by micrometres: v 0.027
        // against 0.028 m/s at t = 0.2 s at a 200 Hz physics step.)
        ++granted_;
        send_report(t, out);
        break;
      }
      granted_ += static_cast<std::uint64_t>(a.value);
      break;
    case cmd::kSetRvDir:
    case cmd::kBatteryInfo:
      robot_.keepalive();  // accepted, nothing to model
      break;
    default:
      --counters_.commands;
      ++counters_.unknown;
      // Logged, but not without bound: a hostile client must not flood the log.
      if (log_ && (counters_.unknown <= 10 || counters_.unknown % 1000 == 0))
        log_("ignored unknown command " + std::to_string(id) + " (" +
             std::to_string(counters_.unknown) + " so far)");
      break;
  }
}

void Session::position_control(double t) {
  if (!heading_mode_ && !move_mode_) return;
  if (estopped_) return;
  if (t - last_host_command_ >= caps_.watchdog_timeout) {
    // The watchdog: no host command for too long holds the robot at a zero set-point; the goals
    // stay, and the next command (a PULSE will do) resumes them, as the firmware does.
    if (!watchdog_tripped_) robot_.command({0, 0});
    watchdog_tripped_ = true;
    return;
  }
  if (watchdog_tripped_) last_heading_update_ = -1e9;  // resumed: set the speeds now
  watchdog_tripped_ = false;
  if (t - last_heading_update_ < kHeadingUpdate) return;
  RobotReport r = robot_.report();
  // After SETO the heading goal is in the new frame: wait for the first report made in it.
  if (heading_mode_ && seto_at_ >= 0 && r.t <= seto_at_) return;
  if (heading_mode_) {
    double err = wrap_pi(heading_target_ - r.odom.theta);
    // The fastest turn that can still brake at RotDecel in time, then proportional near 0.
    double mag = std::min({w_max_, std::sqrt(rd_ * std::abs(err)), kHeadingGain * std::abs(err)});
    w_ = std::copysign(mag, err);
  }
  if (move_mode_) {
    // Progress is path length from the encoders, now (not the report's age), as the firmware
    // counts it: a turn on the way neither adds nor takes away.
    double left = move_distance_ - (path_travelled() - move_start_);
    // The same braking law on the translational profile: as fast as SETV allows while a stop at
    // TransDecel (with a factor 2 of margin for the latency and the report's age) still fits.
    double mag =
        std::abs(left) < kMoveDone
            ? 0.0
            : std::min({v_max_, std::sqrt(td_ * std::abs(left)), kMoveGain * std::abs(left)});
    v_ = std::copysign(mag, left);
  }
  robot_.command({v_, w_});
  last_heading_update_ = t;
}

void Session::fire_sonar(double t) {
  if (polling_.empty()) return;
  if (next_sonar_ <= 0) next_sonar_ = t;
  while (t + 1e-9 >= next_sonar_) {
    for (std::size_t a = 0; a < polling_.size(); ++a) {
      if (!(sonar_flags_ & (1u << (a + 1))) || polling_[a].empty()) continue;
      int disc = polling_[a][poll_next_[a] % polling_[a].size()];
      poll_next_[a] = (poll_next_[a] + 1) % polling_[a].size();
      double range = std::clamp(robot_.sonar_range(disc), 0.0, caps_.sonar_max_range);
      auto mm = static_cast<std::uint16_t>(units::saturate(units::m_to_mm(range), 0, 65535));
      // One reading per disc per SIP: a disc fired twice since the last SIP sends its latest.
      auto it = std::find_if(fresh_.begin(), fresh_.end(),
                             [&](const SonarReading& s) { return s.number == disc; });
      if (it != fresh_.end())
        it->range = mm;
      else
        fresh_.push_back({static_cast<std::uint8_t>(disc), mm});
    }
    next_sonar_ += sonar_interval_;
  }
}

void Session::tick(double t, std::vector<std::uint8_t>& out) {
  // Bump stall: a bumper newly pressed on a side the robot is driving toward stops it.
  Bumps b = robot_.bumps();
  bool front_hit = (b.front & ~last_bumps_.front) && (bump_stall_ & 1) && v_ >= 0;
  bool rear_hit = (b.rear & ~last_bumps_.rear) && (bump_stall_ & 2) && v_ <= 0;
  if (front_hit || rear_hit) {
    if (log_)
      log_(std::string("bump stall: ") + (front_hit ? "front" : "rear") + " bumper pressed");
    halt();
    bump_stalled_ = true;
  }
  // ARIA: BUMPSTALL "stops and registers a stall": the SIP's stall bits stay set while the
  // bumper that stopped the robot is pressed.
  if (bump_stalled_ && !((b.front && (bump_stall_ & 1)) || (b.rear && (bump_stall_ & 2))))
    bump_stalled_ = false;
  last_bumps_ = b;
  position_control(t);
  fire_sonar(t);
  if (state_ == State::kOpen && t + 1e-9 >= next_report_) {
    send_report(t, out);
    next_report_ += caps_.report_period;
    if (next_report_ <= t) next_report_ = t + caps_.report_period;  // after a stall, no burst
  }
}

void Session::send_report(double /*t*/, std::vector<std::uint8_t>& out) {
  RobotReport r = robot_.report();
  MotorReport m;
  m.x = units::pos_to_wire(r.odom.x);
  m.y = units::pos_to_wire(r.odom.y);
  m.th = units::angle_to_wire(r.odom.theta);
  m.vel_left = units::wheel_to_wire(r.v_left);
  m.vel_right = units::wheel_to_wire(r.v_right);
  m.moving = m.vel_left != 0 || m.vel_right != 0;
  m.battery = units::battery_to_wire(r.battery);
  const bool stall_l = r.stall_left || bump_stalled_, stall_r = r.stall_right || bump_stalled_;
  m.stall_bumpers = static_cast<std::uint16_t>(
      (stall_l ? kStallLeft : 0) | (stall_r ? kStallRight : 0) | ((last_bumps_.rear & 0x7F) << 1) |
      ((last_bumps_.front & 0x7F) << 9));
  m.sonar = std::move(fresh_);
  fresh_.clear();
  m.control = heading_mode_ ? units::angle_to_wire(heading_target_) : m.th;
  m.flags = static_cast<std::uint16_t>((r.motors_enabled && !estopped_ ? kFlagMotorsEnabled : 0) |
                                       sonar_flags_ | (estopped_ ? kFlagEStop : 0));
  m.extras.count = SipExtras::kAll;
  m.extras.battery_x10 = units::battery_x10_to_wire(r.battery);
  m.extras.rotvel = units::rotvel_to_wire(r.twist.w);
  auto b = encode(m);
  out.insert(out.end(), b.begin(), b.end());
  ++counters_.reports;
  if (encoder_mode_ != 0) {
    auto clamp32 = [](std::int64_t v) {
      return static_cast<std::int32_t>(std::clamp<std::int64_t>(v, INT32_MIN, INT32_MAX));
    };
    auto e = encode(EncoderPacket{clamp32(robot_.encoder_left()), clamp32(robot_.encoder_right())});
    out.insert(out.end(), e.begin(), e.end());
    if (encoder_mode_ == 1) encoder_mode_ = 0;
  }
}

}  // namespace tracklab::arcos
