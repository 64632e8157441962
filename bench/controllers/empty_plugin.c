/* The benchmark's baseline: a controller that does nothing, through the same ABI. */
#include "tracklab/controller.h"

static int token;
static void* create(void) {
  return &token;
}
static void destroy(void* self) {
  (void)self;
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
  out->v_cmd = in->v; /* touches its input so the call cannot be folded away */
  return 0;
}
static const tl_controller_plugin plugin = {TRACKLAB_CONTROLLER_ABI_VERSION,
                                            "bench_empty",
                                            "does nothing (benchmark baseline)",
                                            0,
                                            NULL,
                                            create,
                                            destroy,
                                            configure,
                                            reset,
                                            compute};
const tl_controller_plugin* tracklab_controller_plugin(void) {
  return &plugin;
}
