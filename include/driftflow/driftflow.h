/* The C API of driftflow: one gyro axis compensated sample by sample, for C programs, Python
   ctypes, or firmware tools. It wraps driftflow::Compensator (driftflow/compensator.hpp); the
   method and every default are the same.

     driftflow_options o;
     driftflow_options_init(&o);          // the defaults: n_min 5000, tau and m estimated, ...
     o.n_min = 2000;
     driftflow_compensator* c = NULL;
     if (driftflow_compensator_new(&o, &c) != DRIFTFLOW_OK) { ... driftflow_last_error() ... }
     double y;
     driftflow_compensator_push(c, x, &y);  // y == x during the prior window
     driftflow_compensator_free(c) DRIFTFLOW_NOEXCEPT;

   Errors: every function returns a driftflow_status; no C++ exception crosses this API. The
   message of the last failure on the calling thread is driftflow_last_error() (a failure of a
   compensator is also kept by it: driftflow_compensator_error()).

   Threading: a compensator is used by one thread at a time; different compensators are
   independent and may run on different threads. driftflow_last_error() is per thread.
   Lifetime: a compensator lives from _new to _free; the strings returned stay valid until the
   next call on the same compensator (or, for driftflow_last_error, on the same thread). */
#ifndef DRIFTFLOW_H
#define DRIFTFLOW_H

#include <stddef.h>
#include <stdint.h>

#include <driftflow/export.h>
#include <driftflow/version.h>

DRIFTFLOW_API_BEGIN

#ifdef __cplusplus
/* No exception leaves any of these functions. */
#define DRIFTFLOW_NOEXCEPT noexcept
extern "C" {
#else
#define DRIFTFLOW_NOEXCEPT
#endif

typedef enum driftflow_status {
  DRIFTFLOW_OK = 0,
  DRIFTFLOW_INVALID_ARGUMENT = 1, /* a null pointer, or an option out of its range */
  DRIFTFLOW_BAD_DATA = 2,  /* a sample or prior window the method cannot use; sticky once fit */
  DRIFTFLOW_NOT_READY = 3, /* the model is asked for before the prior window is complete */
  DRIFTFLOW_OUT_OF_MEMORY = 4,
  DRIFTFLOW_INTERNAL = 5, /* anything else; the message says what */
  DRIFTFLOW_IO_ERROR = 6  /* a file that cannot be read or written (a saved model) */
} driftflow_status;

typedef enum driftflow_method { DRIFTFLOW_AKF_PSR = 0, DRIFTFLOW_AR1_KF = 1 } driftflow_method;
typedef enum driftflow_transition {
  DRIFTFLOW_TRANSITION_PAPER = 0,
  DRIFTFLOW_TRANSITION_LOCAL_LINEAR = 1
} driftflow_transition;
typedef enum driftflow_adaptive {
  DRIFTFLOW_ADAPTIVE_NONE = 0,      /* fixed Q and R: the paper's experiment */
  DRIFTFLOW_ADAPTIVE_SAGE_HUSA = 1, /* R adapted from the innovations */
  DRIFTFLOW_ADAPTIVE_MOTION = 2,    /* compensate at rest, let fast motion through */
  DRIFTFLOW_ADAPTIVE_REST_LEVEL = 3 /* the default: the rest level at rest, every rotation it
                                       detects kept */
} driftflow_adaptive;
typedef enum driftflow_clip_apply {
  DRIFTFLOW_CLIP_PRIOR = 0,
  DRIFTFLOW_CLIP_STREAM = 1
} driftflow_clip_apply;

typedef enum driftflow_tau_rule {
  DRIFTFLOW_TAU_DS_BAR_MIN = 0, /* the first local minimum of dS_bar (the paper's) */
  DRIFTFLOW_TAU_S_BAR_ZERO = 1  /* the first zero of S_bar */
} driftflow_tau_rule;

typedef enum driftflow_m_rule {
  DRIFTFLOW_M_ROUND = 0, /* m = round(tau_w / tau) + 1, halves up */
  DRIFTFLOW_M_FLOOR = 1  /* m = floor(tau_w / tau) + 1 */
} driftflow_m_rule;

typedef enum driftflow_search {
  DRIFTFLOW_SEARCH_KDTREE = 0,      /* driftflow's own exact KD-tree */
  DRIFTFLOW_SEARCH_NANOFLANN = 1,   /* nanoflann's exact KD-tree */
  DRIFTFLOW_SEARCH_BRUTE_FORCE = 2, /* a float64 scan of every point */
  DRIFTFLOW_SEARCH_SCAN = 3,        /* a vectorised float32 scan with an exact float64 check */
  DRIFTFLOW_SEARCH_AUTO = 4         /* scan or KD-tree by m and n_max (the default) */
} driftflow_search;

/* The options of driftflow::CompensatorOptions that embedders set; fill with
   driftflow_options_init() first, then change what you need. 0 and negative values mean what
   they mean there: tau, m = 0 estimate; l = 0 is 2m + 2; n_max = 0 is n_min; q, r < 0 the
   defaults of the algorithm. */
typedef struct driftflow_options {
  size_t struct_size; /* set by driftflow_options_init: lets later versions add fields */
  int method;         /* driftflow_method */
  int n_min;          /* samples in the prior window */
  int n_max;          /* phase-space store */
  int tau;            /* lag */
  int m;              /* embedding dimension */
  int l;              /* neighbours */
  int transition;     /* driftflow_transition */
  int adaptive;       /* driftflow_adaptive */
  int clip_apply;     /* driftflow_clip_apply */
  double q;           /* process noise */
  double r;           /* measurement noise */
  double motion_gate; /* adaptive motion: normalised innovation squared that is motion */
  int rest_hold;      /* adaptive motion: samples within the gate before compensating again */
  /* Since 0.2.0 (a program built against 0.1.0's smaller struct gets their defaults): */
  double p0;            /* initial state covariance; < 0: r */
  double k_sigma;       /* the prior's outlier clip, in standard deviations */
  int t_max;            /* largest lag of the C-C statistics; n_min / t_max >= 7 when estimating */
  int tau_rule;         /* driftflow_tau_rule */
  int m_rule;           /* driftflow_m_rule */
  int m_max;            /* largest dimension the C-C estimate may choose */
  int theiler;          /* neighbours closer in time than this are left out */
  int search;           /* driftflow_search */
  double ridge;         /* local_linear: ridge factor of the transition fit */
  double fading_factor; /* sage_husa: the fading factor b (paper eq. 26) */
  double r_bound;       /* sage_husa: R stays within [r / r_bound, r * r_bound] */
  double min_rate;      /* rest_level: a persistent rate of at least this (input units) is rotation;
                           0: half the prior's long-run std */
} driftflow_options;

/* What the compensator chose on its prior window. */
typedef struct driftflow_model {
  int tau, m, l;
  double q, r;
} driftflow_model;

typedef struct driftflow_compensator driftflow_compensator;

/* "0.1.0": the library's version, which may differ from DRIFTFLOW_VERSION_STRING above (the
   headers') when a program runs against another build of the library. */
const char* driftflow_version(void) DRIFTFLOW_NOEXCEPT;
/* A short fixed text for a status, e.g. "invalid argument". */
const char* driftflow_status_text(driftflow_status status) DRIFTFLOW_NOEXCEPT;
/* The message of the last failure on this thread; "" when none. */
const char* driftflow_last_error(void) DRIFTFLOW_NOEXCEPT;

/* Fills `options` with the defaults (the whole struct of these headers). */
driftflow_status driftflow_options_init(driftflow_options* options) DRIFTFLOW_NOEXCEPT;
/* The same for a struct of `size` bytes, as a binding that mirrors the struct of an earlier
   version declares it (0.1.0's ends at rest_hold): only the fields it has are written, and the
   later ones take their defaults. Any other size is DRIFTFLOW_INVALID_ARGUMENT. */
driftflow_status driftflow_options_init_size(driftflow_options* options,
                                             size_t size) DRIFTFLOW_NOEXCEPT;
/* Checks the whole configuration (each option's range and the rules between them, such as
   l > m + 1 and n_min / t_max >= 7 when tau or m is estimated) and makes a compensator; *out
   is NULL on failure, and nothing that new accepts fails later for its options. */
driftflow_status driftflow_compensator_new(const driftflow_options* options,
                                           driftflow_compensator** out) DRIFTFLOW_NOEXCEPT;
void driftflow_compensator_free(driftflow_compensator* c) DRIFTFLOW_NOEXCEPT; /* NULL is allowed */

/* One raw sample in; *out is the compensated value (the raw value during the prior window, NaN
   for a non-finite sample after it, or one more than 1e6 half-ranges of the prior window from
   its middle, as driftflow::Compensator::push says). DRIFTFLOW_BAD_DATA for a non-finite sample
   inside the prior window or a prior the method cannot use; after a failed fit every push fails
   the same way. */
driftflow_status driftflow_compensator_push(driftflow_compensator* c, double raw,
                                            double* out) DRIFTFLOW_NOEXCEPT;
/* n samples at once; out may be the same array as raw. On failure *done (if not NULL) is the
   number of samples written. */
driftflow_status driftflow_compensator_push_many(driftflow_compensator* c, const double* raw,
                                                 double* out, size_t n,
                                                 size_t* done) DRIFTFLOW_NOEXCEPT;

/* 1 once the prior window is complete and the model fitted, else 0 (also for NULL). */
int driftflow_compensator_ready(const driftflow_compensator* c) DRIFTFLOW_NOEXCEPT;
uint64_t driftflow_compensator_samples(const driftflow_compensator* c) DRIFTFLOW_NOEXCEPT;
driftflow_status driftflow_compensator_model(const driftflow_compensator* c,
                                             driftflow_model* out) DRIFTFLOW_NOEXCEPT;
/* Saved models (docs/MODELS.md). save: writes the fitted model to `path` atomically, under the
   name `lane` (NULL: "compensator"); DRIFTFLOW_NOT_READY before the prior window is complete.
   load: before the first push, fits on the saved window, so that the first push is compensated
   as if the window had been pushed; DRIFTFLOW_BAD_DATA, with the reason, for a model of another
   version, lane or options. DRIFTFLOW_IO_ERROR for a file that cannot be read or written. */
driftflow_status driftflow_compensator_save(const driftflow_compensator* c, const char* path,
                                            const char* lane) DRIFTFLOW_NOEXCEPT;
driftflow_status driftflow_compensator_load(driftflow_compensator* c, const char* path,
                                            const char* lane) DRIFTFLOW_NOEXCEPT;
/* The compensator's own last failure; "" when none. */
const char* driftflow_compensator_error(const driftflow_compensator* c) DRIFTFLOW_NOEXCEPT;

#ifdef __cplusplus
}
#endif

DRIFTFLOW_API_END

#endif
