// Backends by name: `sim` (the Bullet Pioneer), `model` (the paper's FOPDT plant) and `arcos` (a
// real robot, or anything speaking ARCOS, over serial or TCP). The one registry of them: each
// name with what it can do and its factory, so the rest of the program asks what a backend can do
// rather than comparing its name.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sim/robot/profile.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::session {

// A backend and what it can do.
struct BackendKind {
  const char* name;
  const char* what;   // a line for help and errors
  bool simulated;     // no robot to endanger: sweeps, tuning and side-by-side races run on it
  bool ground_truth;  // the true pose is known (pose_source: truth, ISE against truth)
  bool world;         // a Bullet world: obstacles, maps, videos and snapshots
  bool real_robot;    // drives real motors: soft start, fence and --rehearse by default
  std::unique_ptr<Backend> (*make)(const Scenario&, const Pose2& start, const BackendOptions&);
};

// Every backend, in the order help lists them.
const std::vector<BackendKind>& backend_kinds();

// The backend of that name; throws std::runtime_error "backend: unknown backend 'x' (expected
// sim, model or arcos)" otherwise.
const BackendKind& backend_kind(const std::string& name);

// The scenario's backend, made by its kind's factory.
std::unique_ptr<Backend> make_backend(const Scenario& scenario, const Pose2& start_pose,
                                      const BackendOptions& options);

// The Bullet Pioneer of `profile` on a floor of the given friction, at `start`.
std::unique_ptr<Backend> make_sim_backend(const RobotProfile& profile, double floor_friction,
                                          const Pose2& start = {});

// A backend whose stop() may come from another thread: every call holds one lock, so a stop from
// a signal's watcher never meets the run loop inside the robot's link. For a robot that outlives
// the process (arcos) when its controller never returns: the loop's thread is then stuck in the
// controller, not in the backend, and the watcher stops the robot before the process ends.
class GuardedBackend final : public Backend {
 public:
  explicit GuardedBackend(std::unique_ptr<Backend> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  RobotLimits limits() const override { return inner_->limits(); }
  double step_period() const override { return inner_->step_period(); }
  std::string step_name() const override { return inner_->step_name(); }
  void activate() override;
  RobotReport read() override;
  void write(const Twist2& command) override;
  void advance(double period) override;
  void stop() noexcept override;
  std::string stop_error() const override;
  const GroundTruth* ground_truth() const override { return inner_->ground_truth(); }
  Lag lag() const override;
  // stop() from any thread, waiting at most `wait` for a call under way (a backend call is
  // bounded by the link's own timeouts). False when the call did not end in time: not stopped.
  bool stop_within(std::chrono::milliseconds wait) noexcept;
  Backend& inner() { return *inner_; }

 private:
  std::unique_ptr<Backend> inner_;
  mutable std::timed_mutex mutex_;
};

// Throws unless T is a whole number of the backend's own steps (physics steps in simulation,
// motor-report cycles over ARCOS): otherwise the robot's time and the reference's drift apart.
void check_period(Backend& backend, double T);

}  // namespace tracklab::session
