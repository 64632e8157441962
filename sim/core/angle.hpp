// Angle and planar-pose helpers used on the robot side (firmware, odometry, the run loop).
#pragma once

#include "sim/core/types.hpp"

namespace tracklab {

// Wraps an angle to (-pi, pi].
double wrap_to_pi(double a);

// The pose b, given in the frame of pose a, in a's parent frame (heading wrapped).
Pose2 compose(const Pose2& a, const Pose2& b);

}  // namespace tracklab
