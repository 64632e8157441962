// The simulator behind the ARCOS server: a world of robots as hardware/arcos/server.hpp wants it,
// either full Bullet physics or the firmware and motors alone.
#pragma once

#include <memory>
#include <string>

#include "hardware/arcos/served_robot.hpp"
#include "robot/profile.hpp"

namespace tracklab::session {

// `robots` copies of the profile's robot in one world; physics is "bullet" (the full simulation,
// robots 3 m apart along y) or "firmware" (the drive train without Bullet). Throws
// std::invalid_argument naming --robots or --physics.
std::unique_ptr<arcos::ServedWorld> make_served_world(const RobotProfile& profile, int robots,
                                                      const std::string& physics);

}  // namespace tracklab::session
