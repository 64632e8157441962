// A test plugin that misbehaves on request: parameter `mode` picks the fault.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "tracklab/controller.h"

namespace {

// A genuine invalid write, with no UndefinedBehaviorSanitizer check before it: under the
// sanitizers UBSan would report the null pointer and exit 1 instead of the segfault under test.
__attribute__((no_sanitize("undefined"))) void write_through_null() {
  *static_cast<volatile int*>(nullptr) = 1;
}

enum Mode {
  kOk,
  kThrow,
  kThrowOther,
  kNan,
  kInf,
  kFail,
  kConfigureFail,
  kConfigureThrow,
  kSpin,   // from period 10 on, a busy loop that never returns
  kBlock,  // from period 10 on, waits for a signal forever
  kSegv,   // a null write
  kExit0,  // _exit(0): the process ends as if all went well
  kAbort,
  kHog,   // allocates and touches memory until the allocation fails or the process is killed
  kExit,  // exit(0): atexit handlers run, then the process ends as if all went well
};

const tl_param_info kParams[] = {
    {"mode", 0, 0, 0, "1", "which fault to show",
     "ok|throw|throw_other|nan|inf|fail|configure_fail|configure_throw|spin|block|segv|exit0|"
     "abort|hog|exit",
     0},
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
int compute(void* self, const tl_controller_input* in, tl_controller_output* out, char* err,
            size_t err_len) {
  auto* f = static_cast<Faulty*>(self);
  switch (f->mode) {
    case kSpin:
      if (in->n >= 10) {
        std::fprintf(stderr, "faulty: stuck in compute\n");  // tests wait for this line
        for (;;) asm volatile("" ::: "memory");              // a loop the optimiser keeps
      }
      out->v_cmd = f->x;
      return 0;
    case kBlock:
      if (in->n >= 10) {
        std::fprintf(stderr, "faulty: stuck in compute\n");
        for (;;) pause();
      }
      out->v_cmd = f->x;
      return 0;
    case kSegv:
      write_through_null();
      return 0;
    case kExit0:
      _exit(0);
    case kAbort:
      abort();
    case kExit:
      exit(0);
    case kHog:
      for (;;) {
        auto* p = static_cast<char*>(malloc(std::size_t{64} << 20));
        if (!p) {
          snprintf(err, err_len, "out of memory");
          return 4;
        }
        memset(p, 1, std::size_t{64} << 20);
      }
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
