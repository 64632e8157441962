/* A plugin built against the version-2 header kept in tests/controllers/abi_v2/ (the ABI before
 * tl_controller_input grew its reference horizon): the host must load and run it unchanged. Its
 * law reads every field a version-2 plugin knows, so a layout change would show in its output:
 * v_cmd = x_ref[3] - x + v, w_cmd = y_ref[2] - y + theta + w + t. */
#include <stdlib.h>

#include "tracklab/controller.h"

#if TRACKLAB_CONTROLLER_ABI_VERSION != 2
#error "abi_v2.c must build against tests/controllers/abi_v2/tracklab/controller.h"
#endif

static void* create(void) {
  return malloc(1);
}
static void destroy(void* self) {
  free(self);
}
static int configure(void* self, const tl_controller_config* c, char* err, size_t len) {
  (void)self, (void)c, (void)err, (void)len;
  return 0;
}
static void reset(void* self) {
  (void)self;
}
static int compute(void* self, const tl_controller_input* in, tl_controller_output* out, char* err,
                   size_t len) {
  (void)self, (void)err, (void)len;
  out->v_cmd = in->x_ref[3] - in->x + in->v;
  out->w_cmd = in->y_ref[2] - in->y + in->theta + in->w + in->t;
  out->v_ref = out->v_cmd;
  out->w_ref = out->w_cmd;
  return 0;
}

static const tl_controller_plugin kPlugin = {TRACKLAB_CONTROLLER_ABI_VERSION,
                                             "abi_v2",
                                             "built against the version-2 header",
                                             0,
                                             NULL,
                                             create,
                                             destroy,
                                             configure,
                                             reset,
                                             compute};

TL_CONTROLLER_EXPORT const tl_controller_plugin* tracklab_controller_plugin(void) {
  return &kPlugin;
}
