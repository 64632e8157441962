// Loads one controller through the host loader, configures it with its defaults, computes one
// step and prints it; with expected values, exits non-zero unless v_cmd and w_cmd match.
//   ctl_example_host NAME|PATH [V_CMD W_CMD]
// The step: T = 0.1 s, robot at (0, -0.1) heading +x at 0.3 m/s, reference along +x at 0.3 m/s
// starting at the origin (x_ref(k) = 0.03 k m, y_ref = 0).
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "sim/experiment/controller_plugin.hpp"

int main(int argc, char** argv) {
  if (argc != 2 && argc != 4) {
    std::fprintf(stderr, "usage: %s NAME|PATH [V_CMD W_CMD]\n", argv[0]);
    return 2;
  }
  try {
    tracklab::Controller c = tracklab::Controller::load(argv[1]);
    c.configure({}, 0.1, {1.2, 5.0});
    tl_controller_input in{};
    for (int k = 0; k < TRACKLAB_REF_HORIZON; ++k) in.x_ref[k] = 0.03 * k;
    in.y = -0.1;
    in.v = 0.3;
    const tl_controller_output out = c.compute(in);
    std::printf("%s %s v_cmd=%.17g w_cmd=%.17g\n", c.name().c_str(), c.path().c_str(), out.v_cmd,
                out.w_cmd);
    if (argc == 4) {
      const double v = std::atof(argv[2]), w = std::atof(argv[3]);
      // The plugin evaluates a few products of decimal inputs: 1e-12 is ~1e4 ulps of 0.3.
      if (std::abs(out.v_cmd - v) > 1e-12 || std::abs(out.w_cmd - w) > 1e-12) {
        std::fprintf(stderr, "expected v_cmd=%g w_cmd=%g\n", v, w);
        return 1;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
