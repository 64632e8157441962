// A simulated differential-drive robot in a World: its URDF as a multibody, a DC motor per drive
// wheel, and the firmware closing the wheel loops on quantised encoder counts. Several may share
// one World; each schedules itself on the world's integer step count.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sim/core/types.hpp"
#include "sim/physics/urdf_multibody.hpp"
#include "sim/physics/world.hpp"
#include "sim/robot/firmware.hpp"
#include "sim/robot/motor.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab {

// The World a robot of this profile runs in: `base` (floor, gravity) with the profile's physics
// step and solver settings.
WorldParams world_params(const PhysicsParams& physics, const WorldParams& base);

struct SimRobotOptions {
  Pose2 start;                    // where the axle centre starts on the floor
  double tyre_friction = 1.0;     // colliders' coefficient; Bullet multiplies it by the floor's
  double rolling_friction = 0.0;  // m; see FloorParams
  std::map<std::string, double> joint_friction;  // N m by joint, overrides the URDF's (casters)
  BodyVariation body;                            // mass, inertia and payload against the URDF's
  // True drive-wheel radius against the URDF's (both tyres, collision and visual): the firmware
  // still believes the profile's firmware.wheel_radius_*, so this is a real odometry error.
  double wheel_radius_scale = 1;
  // Each side's tyre against the URDF's, on top of wheel_radius_scale (a worn or unevenly
  // inflated tyre), and the track: each drive joint's lateral offset from its parent link times
  // track_scale. The firmware's beliefs stay the profile's: real odometry errors, as UMBmark
  // measures them.
  double wheel_radius_scale_left = 1, wheel_radius_scale_right = 1;
  double track_scale = 1;
};

class SimRobot {
 public:
  // Loads profile.urdf and applies options.body; throws naming the joint if a wheel joint is
  // missing, not continuous, not lateral, or on the wrong side, or if a wheel cannot touch the
  // floor (another collision holds it up); throws if the servo period is shorter than a physics
  // step. A step that does not divide the servo period delays each servo tick to the end of the
  // step it falls in. Every joint of a side gets its own motor and the side's duty; the side's
  // encoder reads their mean angle.
  SimRobot(World& world, const RobotProfile& profile, const SimRobotOptions& options = {});
  ~SimRobot();
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  Firmware& firmware() { return firmware_; }
  const Firmware& firmware() const { return firmware_; }
  UrdfMultiBody& body() { return *body_; }
  const UrdfMultiBody& body() const { return *body_; }
  const RobotProfile& profile() const { return profile_; }

  Pose2 true_pose() const;           // axle centre (the URDF root link) in the world, yaw
  Twist2 true_twist() const;         // body-frame forward speed of the axle centre, yaw rate
  EncoderCounts encoders() const;    // wheel angle x ticks / 2 pi, floored, + forward
  double wheel_speed_left() const;   // rad/s, + forward
  double wheel_speed_right() const;  // rad/s, + forward
  double wheel_radius_left() const { return radius_[0]; }   // m, from the URDF's collision
  double wheel_radius_right() const { return radius_[1]; }  // m
  // m: lateral distance between the first drive wheels' collision centres at rest.
  double wheel_separation() const { return separation_; }
  // URDF joint indices of a side's drive wheels (0 left, 1 right).
  const std::vector<int>& wheel_joints(int side) const { return joints_[side]; }
  WheelDuty duty() const { return duty_; }              // as last set by the firmware
  Motor::Output motor_left() const { return out_[0]; }  // last step's motor state
  Motor::Output motor_right() const { return out_[1]; }

 private:
  void apply_torques();     // every physics step: motors from the held duty and wheel speeds
  void servo(double time);  // every servo period: encoders -> firmware -> duties
  // physics.caster_friction: torque: Coulomb friction of the non-drive joints as a torque each
  // step instead of a joint-motor row in the solver.
  void apply_joint_friction();

  World& world_;
  RobotProfile profile_;
  Firmware firmware_;
  Motor motor_;
  std::unique_ptr<UrdfMultiBody> body_;
  std::vector<int> joints_[2];    // URDF joint indices, left and right
  std::vector<double> signs_[2];  // +1 where the joint's positive rotation drives forward
  double radius_[2] = {0, 0};
  double separation_ = 0;
  std::int64_t servo_every_ = 1;  // physics steps per servo period
  std::int64_t servo_ticks_ = 0;  // servo ticks run, when the step does not divide the period
  WheelDuty duty_;
  Motor::Output out_[2];
  struct JointFriction {
    int joint;        // URDF joint index
    double friction;  // N m, Coulomb
    double viscous;   // N m s/rad, the slope it saturates from (stable at the physics step)
  };
  std::vector<JointFriction> joint_friction_;
  int pre_hook_ = -1, post_hook_ = -1;
};

}  // namespace tracklab
