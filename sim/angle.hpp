// Angle helpers used on the robot side (firmware, odometry, metrics).
#pragma once

namespace tracklab {

// Wraps an angle to (-pi, pi].
double wrap_to_pi(double a);

}  // namespace tracklab
