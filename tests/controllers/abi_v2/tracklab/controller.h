/* tracklab controller plugin ABI: a tracking controller as a shared library, loaded by name at run
 * time. Plain C so any compiler can build a plugin; SI units throughout (m, rad, s).
 *
 * Lifecycle: create -> configure(params, T, limits) -> reset -> compute once per period -> destroy.
 * A controller never reads a clock: time and period come in its input. reset() returns it to the
 * state configure() left, so runs repeat bit for bit.
 *
 * Threads: `tracklab sweep` runs many instances of one plugin at once, one per worker thread,
 * from one dlopen of the library. So instances must be independent: every bit of state lives in
 * the object create() returns, and a plugin keeps no mutable globals or statics (constant tables
 * are fine), calls nothing that is not thread-safe (strtok, rand, setlocale, a non-reentrant
 * library) and never changes process state (environment, working folder, signals). The host
 * calls one instance from one thread at a time; different instances may run concurrently, and
 * tracklab_controller_plugin() itself may be called from several threads at once (return a
 * pointer to a static const description). */
#ifndef TRACKLAB_CONTROLLER_H
#define TRACKLAB_CONTROLLER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped on any change to the structs or the function table below; the host refuses a mismatch. */
#define TRACKLAB_CONTROLLER_ABI_VERSION 2u

/* The one symbol a plugin exports: returns its static description (never NULL). */
#define TRACKLAB_CONTROLLER_ENTRY "tracklab_controller_plugin"

/* Reference samples handed to compute(): index k is the reference at t + k*T. */
#define TRACKLAB_REF_HORIZON 4

/* tl_param_info.flags: an open end of the range, for gains the equations keep strictly inside. */
#define TL_PARAM_MIN_OPEN 1u /* min itself is rejected */
#define TL_PARAM_MAX_OPEN 2u /* max itself is rejected */

/* One parameter a controller declares. Values are doubles; a choice is the index into `choices`. */
typedef struct tl_param_info {
  const char* name;     /* key under `controller.` in a scenario, e.g. "k_x" */
  double default_value; /* used when the scenario does not set it */
  double min, max;      /* range, inclusive unless flags open an end; ignored for a choice */
  const char* unit;     /* "1", "s", "m/s", ... */
  const char* help;     /* one line */
  const char* choices;  /* NULL for a number; "zn|simc" for a choice whose value is the index */
  uint32_t flags;       /* TL_PARAM_* bits */
} tl_param_info;

/* Everything configure() may depend on. */
typedef struct tl_controller_config {
  double T;             /* control period, s */
  double v_max;         /* robot's linear speed limit, m/s: commands saturate here */
  double w_max;         /* robot's angular speed limit, rad/s */
  const double* params; /* one value per entry of the plugin's params, in that order */
} tl_controller_config;

/* What the controller sees each period: what the real robot would report, and the reference. */
typedef struct tl_controller_input {
  uint64_t n;                         /* period index, 0 at the first compute after reset */
  double t;                           /* s, n*T */
  double x_ref[TRACKLAB_REF_HORIZON]; /* m, reference at t + k*T */
  double y_ref[TRACKLAB_REF_HORIZON]; /* m */
  double x, y, theta;                 /* measured pose: m, m, rad */
  double v, w;                        /* measured speeds: m/s, rad/s */
} tl_controller_input;

typedef struct tl_controller_output {
  double v_cmd, w_cmd; /* commands sent to the robot, m/s and rad/s, already saturated */
  double v_ref, w_ref; /* the kinematic layer's speed references (x1ez, x3ez), logged */
} tl_controller_output;

/* A plugin's description and function table. Functions returning int return 0 on success, else
 * write a NUL-terminated message into err (at most err_len bytes) and return non-zero. The host
 * zeroes *out before each compute() and rejects NaN or infinity in it. */
typedef struct tl_controller_plugin {
  uint32_t abi_version; /* TRACKLAB_CONTROLLER_ABI_VERSION at the plugin's build */
  const char* name;     /* e.g. "lacr"; the file is libtracklab_<name>.so by convention */
  const char* summary;  /* one line for `tracklab controllers` */
  size_t n_params;
  const tl_param_info* params;

  void* (*create)(void);
  void (*destroy)(void* self);
  int (*configure)(void* self, const tl_controller_config* config, char* err, size_t err_len);
  void (*reset)(void* self);
  int (*compute)(void* self, const tl_controller_input* in, tl_controller_output* out, char* err,
                 size_t err_len);
} tl_controller_plugin;

typedef const tl_controller_plugin* (*tl_controller_entry_fn)(void);

/* Marks the entry point exported even when a plugin builds with -fvisibility=hidden. */
#if defined(_WIN32)
#define TL_CONTROLLER_EXPORT __declspec(dllexport)
#else
#define TL_CONTROLLER_EXPORT __attribute__((visibility("default")))
#endif

/* The entry point a plugin defines (named by TRACKLAB_CONTROLLER_ENTRY). */
TL_CONTROLLER_EXPORT const tl_controller_plugin* tracklab_controller_plugin(void);

#ifdef __cplusplus
}
#endif

#endif /* TRACKLAB_CONTROLLER_H */
