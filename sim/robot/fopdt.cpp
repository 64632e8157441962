#include "sim/robot/fopdt.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tracklab {
namespace {

[[noreturn]] void bad(const std::string& what) {
  throw std::runtime_error("FOPDT fit: " + what);
}

void check(const StepResponse& s) {
  if (s.t.size() != s.y.size()) bad("times and outputs differ in length");
  if (!std::isfinite(s.step_time) || !std::isfinite(s.step_size) || !std::isfinite(s.initial_value))
    bad("step time, size and initial value must be finite");
  if (s.step_size == 0) bad("step size is zero");
  if (!(s.tail_fraction > 0 && s.tail_fraction <= 1)) bad("tail fraction must be in (0, 1]");
  std::size_t after = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (!std::isfinite(s.t[i]) || !std::isfinite(s.y[i])) bad("NaN or inf in the record");
    if (i > 0 && !(s.t[i] > s.t[i - 1])) bad("times are not strictly increasing");
    if (s.t[i] > s.step_time) ++after;
  }
  if (after < 4) bad("fewer than 4 samples after the step");
}

double final_value(const StepResponse& s) {
  const double t_end = s.t.back();
  const double from = t_end - s.tail_fraction * (t_end - s.step_time);
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (s.t[i] >= from && s.t[i] > s.step_time) {
      sum += s.y[i];
      ++n;
    }
  }
  return sum / n;  // n >= 1: the last sample is always in the tail
}

// First time after the step at which the normalised response reaches `level`.
double crossing(const StepResponse& s, double y_final, double level) {
  const double dy = y_final - s.initial_value;
  double t_prev = s.step_time, r_prev = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (s.t[i] <= s.step_time) continue;
    double r = (s.y[i] - s.initial_value) / dy;
    if (r >= level) {
      if (r_prev >= level) return t_prev - s.step_time;
      return t_prev + (level - r_prev) / (r - r_prev) * (s.t[i] - t_prev) - s.step_time;
    }
    t_prev = s.t[i];
    r_prev = r;
  }
  bad("the response never reaches " + std::to_string(level * 100) + " % of its final value");
}

}  // namespace

double fopdt_step_value(const FopdtModel& m, const StepResponse& step, double t) {
  double s = t - step.step_time - m.t0;
  if (s <= 0) return step.initial_value;
  return step.initial_value + m.k * step.step_size * (1 - std::exp(-s / m.tau));
}

FopdtModel fit_two_point(const StepResponse& step) {
  check(step);
  const double y_final = final_value(step);
  const double dy = y_final - step.initial_value;
  if (!(std::abs(dy) > 0)) bad("the response does not change after the step");
  const double t28 = crossing(step, y_final, 0.283);
  const double t63 = crossing(step, y_final, 0.632);
  FopdtModel m;
  m.k = dy / step.step_size;
  m.tau = 1.5 * (t63 - t28);
  m.t0 = t63 - m.tau;
  return m;
}

FopdtFit fit_fopdt(const StepResponse& step) {
  FopdtFit fit;
  fit.two_point = fit_two_point(step);

  // The samples the model explains: those after the step.
  std::vector<double> t, y;
  for (std::size_t i = 0; i < step.t.size(); ++i) {
    if (step.t[i] > step.step_time) {
      t.push_back(step.t[i]);
      y.push_back(step.y[i]);
    }
  }
  const Eigen::Index n = static_cast<Eigen::Index>(t.size());
  // The smallest time scale the record can resolve bounds tau and t0 from below.
  const double resolution = (t.back() - step.step_time) / static_cast<double>(n) * 1e-3;

  auto clamp_model = [&](Eigen::Vector3d p) {
    p(1) = std::max(p(1), resolution);
    p(2) = std::max(p(2), 0.0);
    return p;
  };
  auto residuals = [&](const Eigen::Vector3d& p, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    FopdtModel m{p(0), p(1), p(2)};
    r.resize(n);
    if (J) J->setZero(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      r(i) = y[i] - fopdt_step_value(m, step, t[i]);
      double s = t[i] - step.step_time - m.t0;
      if (J && s > 0) {
        double e = std::exp(-s / m.tau);
        // Jacobian of the model (the residual's is its negative; the sign is taken below).
        (*J)(i, 0) = step.step_size * (1 - e);
        (*J)(i, 1) = -m.k * step.step_size * e * s / (m.tau * m.tau);
        (*J)(i, 2) = -m.k * step.step_size * e / m.tau;
      }
    }
    return r.squaredNorm();
  };

  Eigen::Vector3d p = clamp_model({fit.two_point.k, fit.two_point.tau, fit.two_point.t0});
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  double cost = residuals(p, r, &J);
  double lambda = 1e-3;
  for (fit.iterations = 0; fit.iterations < 200; ++fit.iterations) {
    Eigen::Matrix3d A = J.transpose() * J;
    Eigen::Vector3d g = J.transpose() * r;  // model Jacobian: the step that lowers the cost is +
    bool accepted = false;
    while (lambda < 1e12) {
      Eigen::Matrix3d M = A;
      for (int j = 0; j < 3; ++j) M(j, j) += lambda * std::max(A(j, j), 1e-12);
      Eigen::Vector3d delta = M.ldlt().solve(g);
      Eigen::Vector3d candidate = clamp_model(p + delta);
      Eigen::VectorXd r_new;
      double cost_new = residuals(candidate, r_new, nullptr);
      if (std::isfinite(cost_new) && cost_new < cost) {
        double moved = (candidate - p).cwiseAbs().maxCoeff();
        p = candidate;
        cost = residuals(p, r, &J);
        lambda = std::max(lambda / 3, 1e-12);
        accepted = true;
        if (moved < 1e-12) lambda = 1e12;  // converged: leave both loops
        break;
      }
      lambda *= 4;
    }
    if (!accepted || lambda >= 1e12) break;
  }
  fit.model = {p(0), p(1), p(2)};
  fit.rms_residual = std::sqrt(cost / static_cast<double>(n));
  if (!std::isfinite(fit.model.k) || !std::isfinite(fit.model.tau) || !std::isfinite(fit.model.t0))
    bad("least squares diverged");
  return fit;
}

}  // namespace tracklab
