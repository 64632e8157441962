// Physics cost against accuracy. For each physics configuration (rate, solver
// iterations, residual threshold, warm start, friction rows, wheel contact model, caster friction):
// the CPU cost of one simulated second, and every accuracy figure the physics tests assert, each
// beside its test's tolerance, in one table. The lacr square's ISE is compared with a reference
// run at 1 ms and 50 iterations. When the MuJoCo library was found at configure time the same
// figures come from a MuJoCo model of the same robot (bench/physics/pioneer3dx.xml) driven by the
// same motor and firmware code, at several steps, timed in alternation with Bullet; when
// `mujoco-testspeed` exists its bare-step timing of the model is printed too.
//
//   bench_physics_accuracy [--repeat N] [--only NAME[,NAME...]] [--no-mujoco]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include "sim/core/angle.hpp"
#include "sim/experiment/identify.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/robot/firmware.hpp"
#include "sim/robot/motor.hpp"
#include "sim/session/run_session.hpp"

#ifdef TRACKLAB_HAVE_MUJOCO
#include <mujoco/mujoco.h>
#endif

namespace {

using namespace tracklab;

const std::filesystem::path kSource = TRACKLAB_SOURCE_DIR;
const std::filesystem::path kProfile = kSource / "robots/pioneer3dx/profile.yaml";

double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A robot to measure: a backend with ground truth, and what the tests read beside it.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual Backend& backend() = 0;
  virtual const GroundTruth& truth() const = 0;
  virtual Firmware& firmware() = 0;
  virtual double rim_speed() const = 0;      // m/s, mean of the drive wheels' rim speeds
  virtual double caster_swivel() const = 0;  // rad
  virtual int contacts() const = 0;          // contact points the solver makes rows for now
};

// floor friction, start pose
using PlantFactory = std::function<std::unique_ptr<Plant>(double, const Pose2&)>;

class BulletPlant : public Plant {
 public:
  BulletPlant(const RobotProfile& p, double floor, const Pose2& start)
      : sim_(p, options(floor, start)) {
    swivel_ = sim_.robot().body().model().joint_index("caster_swivel_joint");
  }
  Backend& backend() override { return sim_; }
  const GroundTruth& truth() const override { return sim_; }
  Firmware& firmware() override { return sim_.robot().firmware(); }
  double rim_speed() const override {
    const SimRobot& r = sim_.robot();
    return 0.5 * (r.wheel_speed_left() * r.wheel_radius_left() +
                  r.wheel_speed_right() * r.wheel_radius_right());
  }
  double caster_swivel() const override { return sim_.robot().body().joint_position(swivel_); }
  int contacts() const override {
    btDispatcher* d = const_cast<SimBackend&>(sim_).world().bullet().getDispatcher();
    int n = 0;
    for (int i = 0; i < d->getNumManifolds(); ++i) {
      const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
      for (int k = 0; k < m->getNumContacts(); ++k)
        n += m->getContactPoint(k).getDistance() <= m->getContactProcessingThreshold();
    }
    return n;
  }

 private:
  static SimOptions options(double floor, const Pose2& start) {
    SimOptions o;
    o.world.floor.friction = floor;
    o.robot.start = start;
    return o;
  }
  SimBackend sim_;
  int swivel_ = -1;
};

#ifdef TRACKLAB_HAVE_MUJOCO
// MuJoCo's warnings, on stderr and appended to MUJOCO_LOG.TXT in the build folder: by default
// MuJoCo writes that file into the working directory, which is often the source tree.
void mujoco_warning(const char* msg) {
  std::fprintf(stderr, "MuJoCo warning: %s\n", msg);
  if (std::FILE* f = std::fopen(TRACKLAB_BINARY_DIR "/MUJOCO_LOG.TXT", "a")) {
    std::fprintf(f, "%s\n", msg);
    std::fclose(f);
  }
}

// The same motor and firmware code on a MuJoCo model of the robot, stepped at `dt`.
class MujocoPlant : public Plant, public Backend, public GroundTruth {
 public:
  MujocoPlant(const RobotProfile& p, const std::filesystem::path& xml, double dt, double floor,
              const Pose2& start)
      : profile_(p), firmware_(p.firmware), motor_(p.motor) {
    char error[1000] = "";
    model_ = mj_loadXML(xml.c_str(), nullptr, error, sizeof error);
    if (!model_) throw std::runtime_error(xml.string() + ": " + error);
    model_->opt.timestep = dt;
    model_->geom_friction[3 * mj_name2id(model_, mjOBJ_GEOM, "floor")] = floor;
    data_ = mj_makeData(model_);
    data_->qpos[0] = start.x;
    data_->qpos[1] = start.y;
    data_->qpos[3] = std::cos(0.5 * start.theta);
    data_->qpos[6] = std::sin(0.5 * start.theta);
    for (int i = 0; i < 2; ++i) {
      const int j =
          mj_name2id(model_, mjOBJ_JOINT, i == 0 ? "left_wheel_joint" : "right_wheel_joint");
      qpos_[i] = model_->jnt_qposadr[j];
      dof_[i] = model_->jnt_dofadr[j];
    }
    swivel_ = model_->jnt_qposadr[mj_name2id(model_, mjOBJ_JOINT, "caster_swivel_joint")];
    servo_every_ = std::llround(firmware_.servo_period() / dt);
    mj_forward(model_, data_);
  }
  ~MujocoPlant() override {
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  Backend& backend() override { return *this; }
  const GroundTruth& truth() const override { return *this; }
  Firmware& firmware() override { return firmware_; }
  double rim_speed() const override {
    return 0.5 * (data_->qvel[dof_[0]] + data_->qvel[dof_[1]]) *
           profile_.firmware.wheel_radius_left;
  }
  double caster_swivel() const override { return data_->qpos[swivel_]; }
  int contacts() const override { return data_->ncon; }

  std::string name() const override { return "mujoco:pioneer3dx"; }
  RobotLimits limits() const override {
    return {profile_.firmware.trans_vel_max, profile_.firmware.rot_vel_max};
  }
  double step_period() const override { return model_->opt.timestep; }
  std::string step_name() const override { return "MuJoCo steps"; }
  RobotReport read() override { return firmware_.report(time()); }
  void write(const Twist2& c) override {
    const RobotLimits l = limits();
    firmware_.command(time(),
                      {std::clamp(c.v, -l.v_max, l.v_max), std::clamp(c.w, -l.w_max, l.w_max)});
  }
  void advance(double period) override {
    for (long n = std::lround(period / model_->opt.timestep); n > 0; --n) step();
  }
  void stop() noexcept override {
    firmware_.command(time(), {0, 0});
    firmware_.enable(false);
  }
  const GroundTruth* ground_truth() const override { return this; }
  Pose2 pose() const override {
    const double* q = data_->qpos;
    return {q[0], q[1],
            std::atan2(2 * (q[3] * q[6] + q[4] * q[5]), 1 - 2 * (q[5] * q[5] + q[6] * q[6]))};
  }
  Twist2 twist() const override {
    const double* R = data_->xmat + 9 * 1;  // base_link's rotation, row-major
    const double* v = data_->qvel;          // world linear velocity, then body angular velocity
    const double forward = R[0] * v[0] + R[3] * v[1] + R[6] * v[2];
    const double wz = R[6] * v[3] + R[7] * v[4] + R[8] * v[5];
    return {forward, wz};
  }

 private:
  double time() const { return static_cast<double>(steps_) * model_->opt.timestep; }
  void step() {
    const double duty[2] = {duty_.left, duty_.right};
    for (int i = 0; i < 2; ++i)
      data_->qfrc_applied[dof_[i]] = motor_.torque(duty[i], data_->qvel[dof_[i]]).torque;
    mj_step(model_, data_);
    ++steps_;
    if (steps_ % servo_every_ == 0) {
      const double per_rad = profile_.firmware.encoder_ticks_per_rev / (2 * std::numbers::pi);
      const EncoderCounts counts{
          static_cast<std::int64_t>(std::floor(data_->qpos[qpos_[0]] * per_rad)),
          static_cast<std::int64_t>(std::floor(data_->qpos[qpos_[1]] * per_rad))};
      duty_ = firmware_.servo(time(), counts);
    }
  }
  RobotProfile profile_;
  Firmware firmware_;
  Motor motor_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  int qpos_[2] = {0, 0}, dof_[2] = {0, 0}, swivel_ = 0;
  std::int64_t steps_ = 0, servo_every_ = 1;
  WheelDuty duty_;
};
#endif

// Every figure a physics test asserts, and what it cost.
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
struct Figures {
  double drift = kNaN, heading = kNaN;          // OdometryDriftSmallOnGrippyFloor
  double settled = kNaN, settled_worst = kNaN;  // SettlesAtCommandedSpeed
  double turn_rate = kNaN, turn_offset = kNaN;  // TurnsInPlaceAtCommandedRate
  double slip_lo = kNaN, slip_hi = kNaN;        // HardLaunchSlipsOnSlipperyFloorOnly
  double caster_fwd = kNaN, caster_rev = kNaN;  // CasterTrailsTheMotion
  FopdtModel linear, angular;                   // DefaultPioneerReproducesThePapersModels
  ErrorComponents ise;                          // lacr square, against ground truth
  double contacts = 0;                          // mean contact points at 0.3 m/s cruise
  double cpu = 0, sim = 0;                      // s of CPU, simulated s, over all of the above
};

template <typename F>
void drive(Plant& p, Twist2 cmd, double seconds, F&& each) {
  const int periods = static_cast<int>(std::lround(seconds / 0.1));
  for (int k = 0; k < periods; ++k) {
    p.backend().write(cmd);
    p.backend().advance(0.1);
    each();
  }
}
void drive(Plant& p, Twist2 cmd, double seconds) {
  drive(p, cmd, seconds, [] {});
}

// The lacr square of worlds/paper-square.yaml on `make`; returns its ISE against ground truth
// and the simulated seconds.
std::pair<ErrorComponents, double> lacr_square(const PlantFactory& make) {
  const Scenario s = load_scenario(kSource / "worlds/paper-square.yaml");
  session::PreparedRun run = session::prepare_run(s, std::nullopt);
  auto plant = make(s.world.floor_friction, run.config.start_pose);
  TrackingRun loop(plant->backend(), *run.controller, *run.reference, run.config);
  while (!loop.done()) {
    loop.step();
    loop.advance();
  }
  return {loop.metrics().truth->ise, loop.time()};
}

// Fills f in order; figures not reached stay NaN.
void measure_into(const PlantFactory& make, Figures& f) {
  const double c0 = cpu_now();
  double sim = 0;
  {  // drift over 10 m, as tests/physics/physics_drive_test.cpp
    auto p = make(0.9, {});
    double travelled = 0;
    Pose2 last = p->truth().pose();
    while (travelled < 10.0) {
      drive(*p, {0.3, 0}, 0.1);
      const Pose2 q = p->truth().pose();
      travelled += std::hypot(q.x - last.x, q.y - last.y);
      last = q;
      sim += 0.1;
    }
    drive(*p, {0, 0}, 3.0);
    sim += 3;
    const RobotReport r = p->backend().read();
    const Pose2 t = p->truth().pose();
    f.drift = std::hypot(r.odom.x - t.x, r.odom.y - t.y);
    f.heading = std::abs(wrap_to_pi(r.odom.theta - t.theta));
  }
  {  // settled speed
    auto p = make(0.9, {});
    drive(*p, {0.3, 0}, 4.0);
    f.settled_worst = 0;
    double sum = 0;
    int n = 0;
    drive(*p, {0.3, 0}, 2.0, [&] {
      f.contacts += p->contacts() / 20.0;
      const double v = p->truth().twist().v;
      sum += v;
      f.settled_worst = std::max(f.settled_worst, std::abs(v - 0.3));
      ++n;
    });
    f.settled = sum / n;
    sim += 6;
  }
  {  // turning in place
    auto p = make(0.9, {});
    drive(*p, {0, 0.5}, 2.0);
    const Pose2 a = p->truth().pose();
    f.turn_offset = 0;
    double unwrapped = 0, prev = a.theta;
    drive(*p, {0, 0.5}, 4.0, [&] {
      const Pose2 q = p->truth().pose();
      unwrapped += wrap_to_pi(q.theta - prev);
      prev = q.theta;
      f.turn_offset = std::max(f.turn_offset, std::hypot(q.x - a.x, q.y - a.y));
    });
    f.turn_rate = unwrapped / 4.0;
    sim += 6;
  }
  for (double mu : {0.1, 0.9}) {  // slip on a hard launch
    auto p = make(mu, {});
    p->firmware().set_accelerations(2.0, 2.0, 10.0, 10.0);
    double peak = 0;
    for (int k = 0; k < 150; ++k) {
      p->backend().write({1.0, 0});
      p->backend().advance(0.01);
      const double rim = p->rim_speed();
      if (rim > 0.05) peak = std::max(peak, std::abs(rim - p->truth().twist().v) / rim);
    }
    (mu < 0.5 ? f.slip_lo : f.slip_hi) = peak;
    sim += 1.5;
  }
  {  // caster trails forward and swings round in reverse
    auto p = make(0.9, {});
    drive(*p, {0.3, 0}, 3.0);
    f.caster_fwd = std::abs(wrap_to_pi(p->caster_swivel()));
    drive(*p, {0, 0}, 2.0);
    drive(*p, {-0.3, 0}, 5.0);
    f.caster_rev = std::abs(std::abs(wrap_to_pi(p->caster_swivel())) - std::numbers::pi);
    sim += 10;
  }
  {  // identification, two-point
    auto p = make(0.9, {});
    IdentifyOptions opt;
    opt.method = FitMethod::two_point;
    const IdentifyResult r = identify(p->backend(), opt);
    f.linear = r.linear.model;
    f.angular = r.angular.model;
    sim += p->backend().read().t;
  }
  const auto [ise, t] = lacr_square(make);
  f.ise = ise;
  sim += t;
  f.cpu = cpu_now() - c0;
  f.sim = sim;
}

Figures measure(const PlantFactory& make) {
  Figures f;
  f.linear = f.angular = {kNaN, kNaN, kNaN};
  f.ise = {kNaN, kNaN, kNaN, kNaN};
  try {
    measure_into(make, f);
  } catch (const std::exception& e) {
    // A configuration that cannot run a figure fails it (NaN fails every check).
    std::fprintf(stderr, "  failed: %s\n", e.what());
  }
  return f;
}

// The tests' tolerances; the ISE one is this benchmark's (no test asserts it): 20 % of the
// reference run on each component. The lacr square's ISE is sensitive to any change of the
// physics (lacr's 2 Hz ripple): 20, 30 and 100 sweeps at 1 ms, all closer to convergence than
// the 10 every test passes with, differ from each other by up to 20 % in e_x, and the old
// default is 16 % off the reference.
struct Check {
  const char* name;
  const char* tolerance;
  std::function<double(const Figures&)> value;
  std::function<bool(const Figures&, const Figures&)> ok;  // figures, reference
  const char* format;
};

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

double ise_worst(const Figures& f, const Figures& ref) {
  return std::max({rel(f.ise.e_x, ref.ise.e_x), rel(f.ise.e_y, ref.ise.e_y),
                   rel(f.ise.e_v, ref.ise.e_v), rel(f.ise.e_w, ref.ise.e_w)});
}

const std::vector<Check>& checks() {
  static const std::vector<Check> c = {
      {"drift mm", "<20", [](const Figures& f) { return 1e3 * f.drift; },
       [](const Figures& f, const Figures&) { return f.drift < 0.02; }, "%6.2f"},
      {"head mrad", "<10", [](const Figures& f) { return 1e3 * f.heading; },
       [](const Figures& f, const Figures&) { return f.heading < 0.01; }, "%5.2f"},
      {"v m/s", ".3+-.006", [](const Figures& f) { return f.settled; },
       [](const Figures& f, const Figures&) {
         return std::abs(f.settled - 0.3) < 0.006 && f.settled_worst < 0.006;
       },
       "%6.4f"},
      {"turn %", "+-3", [](const Figures& f) { return 100 * (f.turn_rate - 0.5) / 0.5; },
       [](const Figures& f, const Figures&) { return std::abs(f.turn_rate - 0.5) <= 0.015; },
       "%5.2f"},
      {"axle mm", "<3", [](const Figures& f) { return 1e3 * f.turn_offset; },
       [](const Figures& f, const Figures&) { return f.turn_offset < 0.003; }, "%5.2f"},
      {"slip.1", ">0.3", [](const Figures& f) { return f.slip_lo; },
       [](const Figures& f, const Figures&) { return f.slip_lo > 0.3; }, "%5.3f"},
      {"slip.9", "<0.02", [](const Figures& f) { return f.slip_hi; },
       [](const Figures& f, const Figures&) { return f.slip_hi < 0.02; }, "%6.4f"},
      {"cast f", "<.05", [](const Figures& f) { return f.caster_fwd; },
       [](const Figures& f, const Figures&) { return f.caster_fwd < 0.05; }, "%5.3f"},
      {"cast r", "<.1", [](const Figures& f) { return f.caster_rev; },
       [](const Figures& f, const Figures&) { return f.caster_rev < 0.1; }, "%5.3f"},
      {"k_v", "1+-.05", [](const Figures& f) { return f.linear.k; },
       [](const Figures& f, const Figures&) { return std::abs(f.linear.k - 1) <= 0.05; }, "%5.3f"},
      {"tau_v", ".5+-15%", [](const Figures& f) { return f.linear.tau; },
       [](const Figures& f, const Figures&) { return rel(f.linear.tau, 0.5) <= 0.15; }, "%5.3f"},
      {"t0_v", ".22+-15%", [](const Figures& f) { return f.linear.t0; },
       [](const Figures& f, const Figures&) { return rel(f.linear.t0, 0.22) <= 0.15; }, "%5.3f"},
      {"k_w", "1+-.05", [](const Figures& f) { return f.angular.k; },
       [](const Figures& f, const Figures&) { return std::abs(f.angular.k - 1) <= 0.05; }, "%5.3f"},
      {"tau_w", ".15+-15%", [](const Figures& f) { return f.angular.tau; },
       [](const Figures& f, const Figures&) { return rel(f.angular.tau, 0.15) <= 0.15; }, "%5.3f"},
      {"t0_w", ".32+-15%", [](const Figures& f) { return f.angular.t0; },
       [](const Figures& f, const Figures&) { return rel(f.angular.t0, 0.32) <= 0.15; }, "%5.3f"},
      {"ISE %", "<20", [](const Figures&) { return 0.0; },
       [](const Figures& f, const Figures& ref) { return ise_worst(f, ref) < 0.2; }, "%5.2f"},
  };
  return c;
}

// One lever setting, from the old default (PhysicsParams{}: 1 kHz, 10 sweeps, cone, cylinder,
// caster joint motors, every contact point).
struct Levers {
  double rate = 1000, iterations = 10, residual = 0, threshold = 0;
  const char* friction = "cone";
  const char* wheel = "cylinder";
  const char* caster = "motor";
};

struct Config {
  std::string name;
  std::function<void(PhysicsParams&)> set;
};

Config lever(std::string name, Levers l) {
  return {std::move(name), [l](PhysicsParams& p) {
            p = PhysicsParams{};
            p.rate = l.rate;
            p.solver_iterations = l.iterations;
            p.solver_residual = l.residual;
            p.contact_threshold = l.threshold;
            p.friction = l.friction;
            p.wheel_contact = l.wheel;
            p.caster_friction = l.caster;
          }};
}

// The levers, one at a time from the old default, then combinations.
std::vector<Config> configs() {
  return {
      lever("old-default", {}),
      lever("iter5", {.iterations = 5}),
      lever("iter20", {.iterations = 20}),
      lever("iter30", {.iterations = 30}),
      lever("iter100", {.iterations = 100}),
      lever("resid1e-8", {.residual = 1e-8}),
      lever("box", {.friction = "box"}),
      lever("single", {.friction = "single"}),
      lever("sphere", {.wheel = "sphere"}),
      lever("ctorque", {.caster = "torque"}),
      lever("500Hz", {.rate = 500}),
      lever("400Hz", {.rate = 400}),
      lever("200Hz", {.rate = 200}),
      lever("ct500", {.rate = 500, .caster = "torque"}),
      lever("ct400", {.rate = 400, .caster = "torque"}),
      lever("ct400i20", {.rate = 400, .iterations = 20, .caster = "torque"}),
      lever("ct200", {.rate = 200, .caster = "torque"}),
      lever("ct400box", {.rate = 400, .friction = "box", .caster = "torque"}),
      lever("ct400res", {.rate = 400, .residual = 1e-8, .caster = "torque"}),
      lever("ct200box", {.rate = 200, .friction = "box", .caster = "torque"}),
      lever("ct200box5", {.rate = 200, .iterations = 5, .friction = "box", .caster = "torque"}),
      lever("ct200boxsph", {.rate = 200, .friction = "box", .wheel = "sphere", .caster = "torque"}),
      lever("ct400box5", {.rate = 400, .iterations = 5, .friction = "box", .caster = "torque"}),
      // Lifted manifold points without rows (contact_threshold), from the 200 Hz combinations.
      lever("ct200boxthr", {.rate = 200, .threshold = 1e-5, .friction = "box", .caster = "torque"}),
      lever(
          "ct200boxthr5",
          {.rate = 200, .iterations = 5, .threshold = 1e-5, .friction = "box", .caster = "torque"}),
      lever("ct200conethr", {.rate = 200, .threshold = 1e-5, .caster = "torque"}),
      lever("ct400boxthr", {.rate = 400, .threshold = 1e-5, .friction = "box", .caster = "torque"}),
      {"profile", [](PhysicsParams&) {}},  // whatever robots/pioneer3dx/profile.yaml chose
  };
}

void print_header() {
  std::printf("%-12s %8s %6s", "config", "ms/sim-s", "x RT");
  for (const Check& c : checks()) std::printf(" %8s", c.name);
  std::printf("  verdict\n%-12s %8s %6s", "tolerance", "", "");
  for (const Check& c : checks()) std::printf(" %8s", c.tolerance);
  std::printf("\n");
}

// cost: s of CPU per simulated s, from the timing repeats (the lacr square, min of N).
void print_row(const std::string& name, double cost, const Figures& f, const Figures& ref) {
  std::printf("%-12s %8.3f %6.0f", name.c_str(), 1e3 * cost, 1 / cost);
  bool all = true;
  std::string failed;
  for (const Check& c : checks()) {
    const bool ok = c.ok(f, ref);
    all = all && ok;
    if (!ok) failed += std::string(failed.empty() ? "" : ",") + c.name;
    char buf[32];
    const double v = std::string(c.name) == "ISE %" ? 100 * ise_worst(f, ref) : c.value(f);
    std::snprintf(buf, sizeof buf, c.format, v);
    std::printf(" %7s%s", buf, ok ? " " : "!");
  }
  std::printf("  %s\n", all ? "PASS" : ("FAIL " + failed).c_str());
}

// CPU s per simulated s of the lacr square on `make`.
double square_cost(const PlantFactory& make) {
  const double c0 = cpu_now();
  const auto [ise, t] = lacr_square(make);
  return (cpu_now() - c0) / t;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef TRACKLAB_HAVE_MUJOCO
  mju_user_warning = mujoco_warning;
#endif
  int repeat = 3;
  std::string only;
  bool mujoco = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc)
      repeat = std::atoi(argv[++i]);
    else if (a == "--only" && i + 1 < argc)
      only = "," + std::string(argv[++i]) + ",";
    else if (a == "--no-mujoco")
      mujoco = false;
    else {
      std::fprintf(stderr,
                   "bench_physics_accuracy: error: unknown argument '%s' (expected --repeat N, "
                   "--only NAME[,NAME], --no-mujoco)\n",
                   a.c_str());
      return 2;
    }
  }
  try {
    const RobotProfile base = load_profile(kProfile);
    struct Entry {
      std::string name;
      PlantFactory make;
      Figures f;
      double cost = 1e9;
    };
    std::vector<Entry> entries;
    auto bullet = [&](const std::function<void(PhysicsParams&)>& set) -> PlantFactory {
      RobotProfile p = base;
      set(p.physics);
      return [p](double mu, const Pose2& start) {
        return std::make_unique<BulletPlant>(p, mu, start);
      };
    };
    for (const Config& c : configs())
      if (only.empty() || only.find("," + c.name + ",") != std::string::npos)
        entries.push_back({c.name, bullet(c.set), {}, 1e9});
#ifdef TRACKLAB_HAVE_MUJOCO
    const std::filesystem::path xml = kSource / "bench/physics/pioneer3dx.xml";
    // MuJoCo's defaults, then its two remedies for soft-contact creep: noslip sweeps after the
    // main solver, and an elliptic cone with a high impedance ratio.
    // Last, drive wheels as spheres (one contact each, as Bullet's round tyres make).
    struct Variant {
      const char* suffix;
      const char* option;  // added to <option>
      bool spheres;        // drive wheels as spheres
      const char* geom;    // added to the default <geom>
    };
    const Variant variants[] = {
        {"", "", false, ""},
        {"-noslip", " noslip_iterations=\"5\"", false, ""},
        {"-ellip", " cone=\"elliptic\" impratio=\"10\"", false, ""},
        {"-ellip100", " cone=\"elliptic\" impratio=\"100\"", false, ""},
        {"-sph-ellip", " cone=\"elliptic\" impratio=\"10\"", true, ""},
        {"-sph-ellip100", " cone=\"elliptic\" impratio=\"100\"", true, ""},
        {"-sph-ellip-ns", " cone=\"elliptic\" impratio=\"10\" noslip_iterations=\"5\"", true, ""},
        {"-sph-stiff", " cone=\"elliptic\" impratio=\"10\"", true, " solref=\"0.005 1\""}};
    if (mujoco)
      for (const auto& [suffix, extra, spheres, geom] : variants)
        // Steps that divide the firmware's 5 ms servo period, as Bullet's must (2 ms would not).
        for (const auto& [dt, label] : {std::pair{0.001, "1"}, {0.0025, "2.5"}, {0.005, "5"}}) {
          const std::string name = std::string("mj") + label + "ms" + suffix;
          if (!only.empty() && only.find("," + name + ",") == std::string::npos) continue;
          std::string text;
          {
            std::ifstream in(xml);
            text.assign(std::istreambuf_iterator<char>(in), {});
          }
          const std::string opt = "gravity=\"0 0 -9.81\"";
          text.replace(text.find(opt), opt.size(), opt + extra);
          const std::string def = "condim=\"3\"";
          text.replace(text.find(def), def.size(), def + geom);
          const std::string tyre = "type=\"cylinder\" size=\"0.0975 0.0235\" zaxis=\"0 1 0\"";
          for (auto at = text.find(tyre); spheres && at != std::string::npos; at = text.find(tyre))
            text.replace(at, tyre.size(), "type=\"sphere\" size=\"0.0975\"");
          const auto file = std::filesystem::temp_directory_path() /
                            ("tracklab-bench-pioneer" + std::string(suffix) + ".xml");
          std::ofstream(file) << text;
          entries.push_back({name,
                             [base, file, dt](double mu, const Pose2& start) {
                               return std::make_unique<MujocoPlant>(base, file, dt, mu, start);
                             },
                             {},
                             1e9});
        }
#else
    if (mujoco)
      std::printf(
          "MuJoCo: not compared (libmujoco-dev was not found when this was configured; "
          "apt-get install libmujoco-dev libmujoco-samples, then re-run cmake)\n");
#endif
    // The reference: 1 ms, 50 sweeps, everything else the old default.
    const Figures ref = measure(bullet([](PhysicsParams& p) {
      p = PhysicsParams{};
      p.solver_iterations = 50;
    }));
    for (Entry& e : entries) {
      e.f = measure(e.make);
      std::fprintf(stderr, "measured %s\n", e.name.c_str());
    }
    // Cost: the lacr square, each configuration in turn, `repeat` rounds; the minimum of each.
    for (int r = 0; r < repeat; ++r)
      for (Entry& e : entries) e.cost = std::min(e.cost, square_cost(e.make));

    std::printf(
        "\nlacr square ISE (truth), reference 1 ms / 50 sweeps: e_x %.5f e_y %.5f "
        "e_v %.5f e_w %.5f\n",
        ref.ise.e_x, ref.ise.e_y, ref.ise.e_v, ref.ise.e_w);
    std::printf(
        "cost: CPU per simulated second on the lacr square, min of %d alternating rounds; "
        "figures from one deterministic run each ('!' = outside the tolerance)\n\n",
        repeat);
    print_header();
    for (const Entry& e : entries) print_row(e.name, e.cost, e.f, ref);
    std::printf("\n%-12s %9s %9s %9s %9s %9s %12s\n", "config", "ISE e_x", "e_y", "e_v", "e_w",
                "contacts", "cost, all");
    for (const Entry& e : entries)
      std::printf("%-12s %9.5f %9.5f %9.5f %9.5f %9.2f %9.3f ms\n", e.name.c_str(), e.f.ise.e_x,
                  e.f.ise.e_y, e.f.ise.e_v, e.f.ise.e_w, e.f.contacts, 1e3 * e.f.cpu / e.f.sim);
    // MuJoCo at equal accuracy: the figures the physics tests assert (drift, FOPDT, turning,
    // slip), not the caster's (MuJoCo's caster is a sphere, see pioneer3dx.xml, which needs no
    // swivel to roll); then also the benchmark's own ISE bound, which no test asserts.
    auto fastest_mujoco = [&](bool with_ise) {
      const Entry* best = nullptr;
      for (const Entry& e : entries) {
        if (!e.name.starts_with("mj")) continue;
        bool all = true;
        for (const Check& c : checks()) {
          const std::string name = c.name;
          if (name.starts_with("cast") || (!with_ise && name == "ISE %")) continue;
          all = all && c.ok(e.f, ref);
        }
        if (all && (!best || e.cost < best->cost)) best = &e;
      }
      return best;
    };
    for (const Entry& e : entries)
      if (e.name == "profile") {
        std::printf("\nprofile: %.0fx real time (goal >= 150)\n", 1 / e.cost);
        for (bool with_ise : {false, true}) {
          const char* figures = with_ise ? "those and the ISE bound" : "every test-asserted figure";
          if (const Entry* m = fastest_mujoco(with_ise))
            std::printf(
                "  %.2fx the fastest MuJoCo configuration passing %s (%s, %.3f ms; goal "
                ">= 1.5)\n",
                m->cost / e.cost, figures, m->name.c_str(), 1e3 * m->cost);
          else if (mujoco)
            std::printf("  no MuJoCo configuration here passes %s\n", figures);
        }
      }
    if (mujoco) {
      const char* testspeed = "/usr/bin/mujoco-testspeed";
      if (std::filesystem::exists(testspeed)) {
        std::printf("\nmujoco-testspeed (bare mj_step, no motor or firmware), this model:\n");
        std::fflush(stdout);
        const std::string cmd = std::string(testspeed) + " " +
                                (kSource / "bench/physics/pioneer3dx.xml").string() +
                                " 20000 1 0 | grep -E 'Time per step|Realtime|Contacts'";
        if (std::system(cmd.c_str()) != 0) std::printf("  (mujoco-testspeed failed)\n");
      } else {
        std::printf("\nmujoco-testspeed: not installed (Debian libmujoco-samples)\n");
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_physics_accuracy: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
