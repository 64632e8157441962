// `pi`: one discrete PI per speed channel making the measured speed follow the kinematic layer's
// reference (controllers.md section 4), the paper's experimental baseline (Table 2).
//
// Gains: `rule` picks Ziegler-Nichols reaction curve (default) or SIMC on the FOPDT models; any of
// kp_v, ti_v, kp_w, ti_w set above 0 overrides that one gain; `rule: explicit` takes all four as
// given and requires each to be set.
#include <algorithm>
#include <string>

#include "controllers/builtin/kinematic_layer.hpp"
#include "controllers/builtin/plugin_glue.hpp"

namespace tracklab::builtin {
namespace {

enum Param {
  kX,
  kY,
  kTheta,
  kEstimate,
  kRule,
  kKpV,
  kTiV,
  kKpW,
  kTiW,
  kKv,
  kTauV,
  kT0V,
  kKw,
  kTauW,
  kT0W,
  kCount
};
enum Rule { kZn = 0, kSimc = 1, kExplicit = 2 };

constexpr tl_param_info explicit_gain(const char* name, const char* unit, const char* help) {
  return {name, 0, 0, 1000, unit, help, nullptr, 0};
}

// The kinematic layer's shared defaults (plugin_glue.hpp): Table 2 compares the speed loops
// under the same heading demand (pi used k_theta = 0.9 before, a faster heading layer than lacr's).
constexpr tl_param_info kParams[kCount] = {
    TRACKLAB_KINEMATIC_PARAMS,
    {"rule", 0, 0, 2, "1",
     "PI tuning on the FOPDT models: zn (Ziegler-Nichols reaction curve), simc, or explicit",
     "zn|simc|explicit", 0},
    explicit_gain("kp_v", "1", "linear PI proportional gain; 0 = from rule, > 0 overrides it"),
    explicit_gain("ti_v", "s", "linear PI integral time; 0 = from rule, > 0 overrides it"),
    explicit_gain("kp_w", "1", "angular PI proportional gain; 0 = from rule, > 0 overrides it"),
    explicit_gain("ti_w", "s", "angular PI integral time; 0 = from rule, > 0 overrides it"),
    TRACKLAB_FOPDT_MODEL_PARAMS,
};

struct Gains {
  double kp = 0, ti = 0;
};

// controllers.md section 4's table.
Gains tune(int rule, double k, double tau, double t0) {
  if (rule == kSimc) return {tau / (2 * k * t0), std::min(tau, 8 * t0)};  // tau_c = t0
  return {0.9 * tau / (k * t0), 3.33 * t0};
}

// Incremental PI; clamping u and keeping the clamped value as u(n-1) is the anti-windup.
class Pi {
 public:
  void configure(Gains g, double T, double limit) {
    kp_ = g.kp, ki_ = g.kp * T / g.ti, limit_ = limit;
    reset();
  }
  void reset() { u_ = e_ = 0; }
  double step(double reference, double measured) {
    const double e = reference - measured;
    u_ = saturate(u_ + kp_ * (e - e_) + ki_ * e, limit_);
    e_ = e;
    return u_;
  }

 private:
  double kp_ = 0, ki_ = 0, limit_ = 0, u_ = 0, e_ = 0;
};

class PiController {
 public:
  void configure(const tl_controller_config& c) {
    check_config(c);
    const double* p = c.params;
    loops_.layer.configure(
        {p[kX], p[kY], p[kTheta], static_cast<Estimate>(static_cast<int>(p[kEstimate]))}, c.T,
        c.v_max, c.w_max);
    const int rule = static_cast<int>(p[kRule]);
    if (rule == kExplicit) {
      for (int i : {kKpV, kTiV, kKpW, kTiW})
        if (!(p[i] > 0))
          throw std::invalid_argument(std::string("rule: explicit needs ") + kParams[i].name +
                                      " > 0");
    }
    Gains v = tune(rule, p[kKv], p[kTauV], p[kT0V]);
    Gains w = tune(rule, p[kKw], p[kTauW], p[kT0W]);
    if (p[kKpV] > 0) v.kp = p[kKpV];
    if (p[kTiV] > 0) v.ti = p[kTiV];
    if (p[kKpW] > 0) w.kp = p[kKpW];
    if (p[kTiW] > 0) w.ti = p[kTiW];
    loops_.linear.configure(v, c.T, c.v_max);
    loops_.angular.configure(w, c.T, c.w_max);
  }
  void reset() { loops_.reset(); }
  void compute(const tl_controller_input& in, tl_controller_output& out) {
    // Each Pi saturates (with anti-windup) at the limit it was configured with.
    loops_.compute(in, out, [](Pi& loop, double ref, double measured, double) {
      return loop.step(ref, measured);
    });
  }

 private:
  SpeedLoops<Pi> loops_;
};

}  // namespace
}  // namespace tracklab::builtin

extern "C" TL_CONTROLLER_EXPORT const tl_controller_plugin* tracklab_controller_plugin(void) {
  using namespace tracklab::builtin;
  static constexpr tl_controller_plugin plugin = PluginGlue<PiController>::table(
      "pi", "PI per speed channel on the kinematic layer's references, ZN/SIMC or explicit gains",
      kCount, kParams);
  return &plugin;
}
