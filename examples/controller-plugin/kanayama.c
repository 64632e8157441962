/* Kanayama's tracking controller (Kanayama et al., ICRA 1990) as a tracklab plugin, in plain C
 * against tracklab/controller.h alone:
 *   e = R(theta)^T (p_ref - p),  e_theta = wrap(theta_ref - theta)
 *   v = v_ref cos(e_theta) + K_x e_x
 *   w = w_ref + v_ref (K_y e_y + K_theta sin(e_theta))
 * The reference speeds and heading come from the reference samples by finite differences. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "tracklab/controller.h"

enum { P_KX, P_KY, P_KTHETA, P_COUNT };

static const tl_param_info params[P_COUNT] = {
    {"K_x", 1.0, 0, 100, "1/s", "gain on the along-track error", NULL, TL_PARAM_MIN_OPEN},
    /* K_theta = 2 sqrt(K_y): the linearised lateral dynamics are critically damped. */
    {"K_y", 4.0, 0, 1000, "1/m^2", "gain on the cross-track error", NULL, TL_PARAM_MIN_OPEN},
    {"K_theta", 4.0, 0, 100, "1/m", "gain on the heading error", NULL, TL_PARAM_MIN_OPEN},
};

typedef struct {
  double T, v_max, w_max, k[P_COUNT];
} kanayama;

static double wrap(double a) {
  double r = remainder(a, 2 * M_PI);
  return r <= -M_PI ? r + 2 * M_PI : r;
}

static double clamp(double x, double limit) {
  return x > limit ? limit : x < -limit ? -limit : x;
}

static void* create(void) {
  return calloc(1, sizeof(kanayama));
}
static void destroy(void* self) {
  free(self);
}

static int configure(void* self, const tl_controller_config* c, char* err, size_t err_len) {
  kanayama* k = self;
  int i;
  if (!(c->T > 0)) {
    snprintf(err, err_len, "T must be positive, got %g", c->T);
    return 1;
  }
  k->T = c->T, k->v_max = c->v_max, k->w_max = c->w_max;
  for (i = 0; i < P_COUNT; ++i) k->k[i] = c->params[i];
  return 0;
}

static void reset(void* self) {
  (void)self; /* stateless */
}

static int compute(void* self, const tl_controller_input* in, tl_controller_output* out, char* err,
                   size_t err_len) {
  const kanayama* k = self;
  const double dx0 = in->x_ref[1] - in->x_ref[0], dy0 = in->y_ref[1] - in->y_ref[0];
  const double dx1 = in->x_ref[2] - in->x_ref[1], dy1 = in->y_ref[2] - in->y_ref[1];
  const double v_ref = hypot(dx0, dy0) / k->T;
  /* A reference at rest has no heading: keep the robot's own. */
  const double th_ref = v_ref > 1e-9 ? atan2(dy0, dx0) : in->theta;
  const double th_next = hypot(dx1, dy1) > 1e-12 ? atan2(dy1, dx1) : th_ref;
  const double w_ref = wrap(th_next - th_ref) / k->T;
  const double c = cos(in->theta), s = sin(in->theta);
  const double ex = c * (in->x_ref[0] - in->x) + s * (in->y_ref[0] - in->y);
  const double ey = -s * (in->x_ref[0] - in->x) + c * (in->y_ref[0] - in->y);
  const double eth = wrap(th_ref - in->theta);
  (void)err, (void)err_len;
  out->v_ref = v_ref;
  out->w_ref = w_ref;
  out->v_cmd = clamp(v_ref * cos(eth) + k->k[P_KX] * ex, k->v_max);
  out->w_cmd = clamp(w_ref + v_ref * (k->k[P_KY] * ey + k->k[P_KTHETA] * sin(eth)), k->w_max);
  return 0;
}

static const tl_controller_plugin plugin = {
    TRACKLAB_CONTROLLER_ABI_VERSION,
    "kanayama",
    "Kanayama's tracking controller (example out-of-tree plugin, plain C)",
    P_COUNT,
    params,
    create,
    destroy,
    configure,
    reset,
    compute};

const tl_controller_plugin* tracklab_controller_plugin(void) {
  return &plugin;
}
