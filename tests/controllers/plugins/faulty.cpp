// A test plugin that misbehaves on request: parameter `mode` picks the fault.
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "tracklab/controller.h"

namespace {

enum Mode { kOk, kThrow, kThrowOther, kNan, kInf, kFail, kConfigureFail, kConfigureThrow };

const tl_param_info kParams[] = {
    {"mode", 0, 0, 0, "1", "which fault to show",
     "ok|throw|throw_other|nan|inf|fail|configure_fail|configure_throw", 0},
    {"x", 1, 0, 10, "m/s", "v_cmd when mode is ok", nullptr, TL_PARAM_MIN_OPEN},
};

struct Faulty {
  int mode = kOk;
  double x = 0;
};

void* create() {
  return new Faulty;
}
void destroy(void* self) {
  delete static_cast<Faulty*>(self);
}
int configure(void* self, const tl_controller_config* c, char* err, size_t err_len) {
  auto* f = static_cast<Faulty*>(self);
  f->mode = static_cast<int>(c->params[0]);
  f->x = c->params[1];
  if (f->mode == kConfigureFail) {
    snprintf(err, err_len, "refusing on purpose");
    return 1;
  }
  if (f->mode == kConfigureThrow) throw std::runtime_error("configure exploded");
  return 0;
}
void reset(void*) {}
int compute(void* self, const tl_controller_input*, tl_controller_output* out, char* err,
            size_t err_len) {
  auto* f = static_cast<Faulty*>(self);
  switch (f->mode) {
    case kThrow:
      throw std::runtime_error("compute exploded");
    case kThrowOther:
      throw 42;
    case kNan:
      out->w_cmd = std::numeric_limits<double>::quiet_NaN();
      return 0;
    case kInf:
      out->v_ref = std::numeric_limits<double>::infinity();
      return 0;
    case kFail:
      snprintf(err, err_len, "lost track on purpose");
      return 3;
    default:
      out->v_cmd = f->x;
      return 0;
  }
}

const tl_controller_plugin kPlugin = {TRACKLAB_CONTROLLER_ABI_VERSION,
                                      "faulty",
                                      "misbehaves",
                                      2,
                                      kParams,
                                      create,
                                      destroy,
                                      configure,
                                      reset,
                                      compute};

}  // namespace

// Built twice more with ENTRY_THROWS / ENTRY_THROWS_OTHER: the entry point itself throws.
extern "C" const tl_controller_plugin* tracklab_controller_plugin(void) {
#if defined(ENTRY_THROWS)
  throw std::runtime_error("entry exploded");
#elif defined(ENTRY_THROWS_OTHER)
  throw 7;
#endif
  return &kPlugin;
}
