// Turns a C++ controller class into the C function table of tracklab/controller.h, so no
// exception ever crosses the ABI. The built-ins use it; it is an ordinary client of the ABI.
#pragma once

#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "tracklab/controller.h"

namespace tracklab::builtin {

// A range of (0, 1): the gains the equations keep strictly inside.
constexpr tl_param_info unit_gain(const char* name, double default_value, const char* help) {
  return {name, default_value, 0, 1, "1", help, nullptr, TL_PARAM_MIN_OPEN | TL_PARAM_MAX_OPEN};
}

// Paper Remark 1's estimates of theta_ez(n+1), by equation number.
constexpr tl_param_info theta_ez_estimate_param() {
  return {"theta_ez_estimate",
          0,
          0,
          2,
          "1",
          "estimate of theta_ez(n+1): paper eq. 16 (hold), 17 (linear) or 18 (quadratic)",
          "16|17|18",
          0};
}

// The kinematic layer's parameters, with the one set of defaults every built-in shares, so a
// comparison of lacr, lacr-kinematic and pi compares their speed loops alone (the paper's Tables 1
// and 2 put different inner layers under the same kinematic law, eqs. 14-15). k_theta = 0.9: the
// paper finds "similar trajectory tracking quality" for its controllers, and at 0.95 pi's ZN
// angular loop (K_p 0.42) weaves up to 1 m off the square on the Bullet robot
// (session_closed_loop_test), while at 0.9 all three track it; the price is a faster heading
// demand, lacr's and lacr-kinematic's e_w ISE ~5x (docs/findings.md). k_x = k_y = 0.9.
#define TRACKLAB_KINEMATIC_PARAMS                                                       \
  unit_gain("k_x", 0.9, "fraction of the x position error kept after one period"),      \
      unit_gain("k_y", 0.9, "fraction of the y position error kept after one period"),  \
      unit_gain("k_theta", 0.9, "fraction of the heading error kept after one period"), \
      theta_ez_estimate_param()

// One FOPDT model parameter; names and the paper's values (shared/docs/controllers.md section 3).
constexpr tl_param_info model_param(const char* name, double default_value, const char* unit,
                                    const char* help) {
  return {name, default_value, 0, 100, unit, help, nullptr, TL_PARAM_MIN_OPEN};
}

// The six FOPDT model parameters, in this order, for the controllers built on the models (the
// host fills them from the robot profile or `tracklab identify`'s YAML).
#define TRACKLAB_FOPDT_MODEL_PARAMS                                           \
  model_param("k_v", 1.0, "1", "linear channel FOPDT gain"),                  \
      model_param("tau_v", 0.5, "s", "linear channel FOPDT time constant"),   \
      model_param("t0_v", 0.22, "s", "linear channel FOPDT dead time"),       \
      model_param("k_w", 1.0, "1", "angular channel FOPDT gain"),             \
      model_param("tau_w", 0.15, "s", "angular channel FOPDT time constant"), \
      model_param("t0_w", 0.32, "s", "angular channel FOPDT dead time")

// Rejects a configuration no controller can run with (the host checks parameters, not this).
inline void check_config(const tl_controller_config& c) {
  if (!(c.T > 0) || !std::isfinite(c.T))
    throw std::invalid_argument("control period T must be positive, got " + std::to_string(c.T));
  if (!(c.v_max > 0) || !std::isfinite(c.v_max))
    throw std::invalid_argument("v_max must be positive, got " + std::to_string(c.v_max));
  if (!(c.w_max > 0) || !std::isfinite(c.w_max))
    throw std::invalid_argument("w_max must be positive, got " + std::to_string(c.w_max));
}

template <class C>
struct PluginGlue {
  static void* create() noexcept {
    try {
      return new C();
    } catch (...) {
      return nullptr;
    }
  }
  static void destroy(void* self) noexcept { delete static_cast<C*>(self); }
  static int configure(void* self, const tl_controller_config* config, char* err,
                       size_t err_len) noexcept {
    return guard(err, err_len, [&] { static_cast<C*>(self)->configure(*config); });
  }
  static void reset(void* self) noexcept { static_cast<C*>(self)->reset(); }
  static int compute(void* self, const tl_controller_input* in, tl_controller_output* out,
                     char* err, size_t err_len) noexcept {
    return guard(err, err_len, [&] { static_cast<C*>(self)->compute(*in, *out); });
  }

  static constexpr tl_controller_plugin table(const char* name, const char* summary,
                                              size_t n_params, const tl_param_info* params) {
    return {TRACKLAB_CONTROLLER_ABI_VERSION,
            name,
            summary,
            n_params,
            params,
            create,
            destroy,
            configure,
            reset,
            compute};
  }

 private:
  template <class F>
  static int guard(char* err, size_t err_len, F&& f) noexcept {
    try {
      f();
      return 0;
    } catch (const std::exception& e) {
      if (err && err_len) std::snprintf(err, err_len, "%s", e.what());
    } catch (...) {
      if (err && err_len) std::snprintf(err, err_len, "unknown exception");
    }
    return 1;
  }
};

}  // namespace tracklab::builtin
