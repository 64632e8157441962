// The model the built-in controllers are designed on, for closed-loop checks: a unicycle whose
// speeds follow the commands through first-order-plus-dead-time channels, integrated at 1 ms with
// the commands held over each control period.
#pragma once

#include <cmath>
#include <deque>
#include <functional>
#include <numbers>
#include <vector>

#include "sim/experiment/controller_plugin.hpp"

namespace tracklab::test {

struct Fopdt {
  double k = 1, tau = 0, t0 = 0;  // 1, s, s
};

// Reference position at time t.
using Reference = std::function<void(double t, double& x, double& y)>;

// Side `side` square from the origin heading +x, counter-clockwise, at `speed`; holds the end.
inline Reference square(double side = 4, double speed = 0.3) {
  return [=](double t, double& x, double& y) {
    double s = std::min(speed * t, 4 * side);
    const int edge = std::min(static_cast<int>(s / side), 3);
    const double a = s - edge * side;
    const double xs[] = {a, side, side - a, 0}, ys[] = {0, a, side, side - a};
    x = xs[edge], y = ys[edge];
  };
}

// Radius `r` circle from the origin heading +x, counter-clockwise (centre (0, r)), at `speed`.
inline Reference circle(double r = 4, double speed = 0.3) {
  return [=](double t, double& x, double& y) {
    const double phi = std::min(speed * t / r, 2 * std::numbers::pi);
    x = r * std::sin(phi), y = r - r * std::cos(phi);
  };
}

struct Sample {
  double t, x_ref, y_ref, x, y, theta, v, w;
  tl_controller_output out;
};

struct RunResult {
  std::vector<Sample> samples;
  // Paper eq. 43: (1/t_f) * integral of e^2, trapezoidal on the control samples.
  double ise(double (*e)(const Sample&)) const {
    double sum = 0;
    for (size_t i = 1; i < samples.size(); ++i) {
      const double a = e(samples[i - 1]), b = e(samples[i]);
      sum += 0.5 * (a * a + b * b) * (samples[i].t - samples[i - 1].t);
    }
    return sum / (samples.back().t - samples.front().t);
  }
  double max_position_error(double from_t) const {
    double m = 0;
    for (const auto& s : samples)
      if (s.t >= from_t) m = std::max(m, std::hypot(s.x_ref - s.x, s.y_ref - s.y));
    return m;
  }
};

inline double e_x(const Sample& s) {
  return s.x_ref - s.x;
}
inline double e_y(const Sample& s) {
  return s.y_ref - s.y;
}
inline double e_v(const Sample& s) {
  return s.out.v_ref - s.v;
}
inline double e_w(const Sample& s) {
  return s.out.w_ref - s.w;
}

struct ClosedLoop {
  Fopdt linear{1, 0.5, 0.22}, angular{1, 0.15, 0.32};  // the paper's Pioneer (eqs. 41-42)
  double T = 0.1, dt = 1e-3;
  double x0 = 0, y0 = 0, theta0 = 0;  // initial pose; the robot starts at rest

  RunResult run(Controller& c, const Reference& ref, double duration) const {
    RunResult r;
    double x = x0, y = y0, th = theta0, v = 0, w = 0;
    std::vector<double> cmd_v, cmd_w;
    const int periods = static_cast<int>(std::lround(duration / T)) + 1;
    const int sub = static_cast<int>(std::lround(T / dt));
    for (int n = 0; n < periods; ++n) {
      const double t = n * T;
      tl_controller_input in{};
      in.n = static_cast<uint64_t>(n);
      in.t = t;
      for (int k = 0; k < TRACKLAB_REF_HORIZON; ++k) ref(t + k * T, in.x_ref[k], in.y_ref[k]);
      in.x = x, in.y = y, in.theta = th, in.v = v, in.w = w;
      const tl_controller_output out = c.compute(in);
      r.samples.push_back({t, in.x_ref[0], in.y_ref[0], x, y, th, v, w, out});
      cmd_v.push_back(out.v_cmd);
      cmd_w.push_back(out.w_cmd);
      for (int i = 0; i < sub; ++i) {
        const double mid = t + (i + 0.5) * dt;  // the delayed command at the substep's middle
        const auto delayed = [&](const std::vector<double>& cmd, double t0) {
          const double td = mid - t0;
          return td < 0 ? 0.0 : cmd[static_cast<size_t>(std::floor(td / T))];
        };
        const double v_new =
            v + (linear.k * delayed(cmd_v, linear.t0) - v) * (1 - std::exp(-dt / linear.tau));
        const double w_new =
            w + (angular.k * delayed(cmd_w, angular.t0) - w) * (1 - std::exp(-dt / angular.tau));
        const double vm = 0.5 * (v + v_new), wm = 0.5 * (w + w_new);
        const double th_mid = th + 0.5 * wm * dt;
        x += vm * std::cos(th_mid) * dt;
        y += vm * std::sin(th_mid) * dt;
        th += wm * dt;
        v = v_new, w = w_new;
      }
    }
    return r;
  }
};

}  // namespace tracklab::test
