// A test plugin that becomes slow on request: it drives straight on at `v` and, from period
// `after` on, sleeps `sleep` seconds in every compute (a controller that misses its deadline, as
// a Python controller stalled by a garbage collection or a slow solver would).
#include <chrono>
#include <thread>

#include "tracklab/controller.h"

namespace {

const tl_param_info kParams[] = {
    {"v", 0.2, 0, 2, "m/s", "v_cmd, every period", nullptr, 0},
    {"sleep", 0.25, 0, 10, "s", "wall time each compute takes from period `after` on", nullptr, 0},
    {"after", 5, 0, 1e9, "1", "periods computed at once before the sleeping starts", nullptr, 0},
};

struct Sleepy {
  double v = 0, sleep = 0, after = 0;
};

void* create() {
  return new Sleepy;
}
void destroy(void* self) {
  delete static_cast<Sleepy*>(self);
}
int configure(void* self, const tl_controller_config* c, char*, size_t) {
  auto* s = static_cast<Sleepy*>(self);
  s->v = c->params[0];
  s->sleep = c->params[1];
  s->after = c->params[2];
  return 0;
}
void reset(void*) {}
int compute(void* self, const tl_controller_input* in, tl_controller_output* out, char*, size_t) {
  auto* s = static_cast<Sleepy*>(self);
  if (static_cast<double>(in->n) >= s->after)
    std::this_thread::sleep_for(std::chrono::duration<double>(s->sleep));
  out->v_cmd = s->v;
  return 0;
}

const tl_controller_plugin kPlugin = {TRACKLAB_CONTROLLER_ABI_VERSION,
                                      "sleepy",
                                      "slow on request",
                                      3,
                                      kParams,
                                      create,
                                      destroy,
                                      configure,
                                      reset,
                                      compute};

}  // namespace

extern "C" const tl_controller_plugin* tracklab_controller_plugin(void) {
  return &kPlugin;
}
