// One small plugin source built several ways (see CMakeLists.txt) to show each loader error:
//   VARIANT_EMPTY       a correct do-nothing controller (the lifecycle checks)
//   VARIANT_MISNAMED    correct, but its file name does not match its declared name
//   VARIANT_BAD_ABI     declares an ABI version this host does not speak
//   VARIANT_NO_ENTRY    exports no entry point
//   VARIANT_BAD_DEFAULT a parameter's default lies outside its range
//   VARIANT_NO_COMPUTE  a NULL compute in its table
//   VARIANT_ENTRY_NULL  its entry point returns NULL
#include <stdio.h>

#include "tracklab/controller.h"

static int g_resets = 0;

static void* create(void) {
  return &g_resets;
}
static void destroy(void* self) {
  (void)self;
}
static int configure(void* self, const tl_controller_config* c, char* err, size_t len) {
  (void)self, (void)c, (void)err, (void)len;
  return 0;
}
static void reset(void* self) {
  ++*(int*)self;
}
static int compute(void* self, const tl_controller_input* in, tl_controller_output* out, char* err,
                   size_t len) {
  (void)err, (void)len;
  out->v_cmd = in->v; /* echoes, so a test sees the call happened */
  out->w_cmd = (double)*(int*)self;
  return 0;
}

#if defined(VARIANT_BAD_DEFAULT)
static const tl_param_info params[] = {{"gain", 2.0, 0, 1, "1", "a gain", NULL, 0}};
#else
static const tl_param_info params[] = {{"gain", 0.5, 0, 1, "1", "a gain", NULL, TL_PARAM_MIN_OPEN}};
#endif

#if defined(VARIANT_BAD_ABI)
#define ABI (TRACKLAB_CONTROLLER_ABI_VERSION + 7u)
#else
#define ABI TRACKLAB_CONTROLLER_ABI_VERSION
#endif

#if defined(VARIANT_MISNAMED)
#define NAME "someone-else"
#else
#define NAME PLUGIN_NAME
#endif

#if defined(VARIANT_NO_COMPUTE)
#define COMPUTE NULL
/* Referenced so -Wunused-function stays quiet; never called. */
TL_CONTROLLER_EXPORT void* keep_compute(void) {
  return (void*)&compute;
}
#else
#define COMPUTE compute
#endif

static const tl_controller_plugin plugin = {ABI,    NAME,    "test plugin", 1,     params,
                                            create, destroy, configure,     reset, COMPUTE};

#if defined(VARIANT_NO_ENTRY)
TL_CONTROLLER_EXPORT const tl_controller_plugin* some_other_name(void) {
  return &plugin;
}
#elif defined(VARIANT_ENTRY_NULL)
const tl_controller_plugin* tracklab_controller_plugin(void) {
  return plugin.name ? NULL : &plugin; /* NULL; the table is referenced for -Wunused */
}
#else
const tl_controller_plugin* tracklab_controller_plugin(void) {
  return &plugin;
}
#endif
