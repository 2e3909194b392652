/* underact C runtime: the integrators and the random numbers every generated model's C shares, written once.
 *
 * Ordinary C99 sources (codegen/runtime/ of underact), copied unchanged beside each model's generated C and
 * compiled with it (the generated Makefile and CMakeLists.txt list them). No heap, no mutable globals: all state
 * is the caller's. The right-hand side of an ODE is a function pointer plus an opaque context.
 *
 * The state type ua_real is the model's plant real type (ua_config.h, generated per model: double, or float
 * under -D<P>_FLOAT). Arithmetic is that of the drivers the runtime replaced, operation for operation, so that
 * their results do not change by a bit.
 *
 * Integrators (UA_*: one value each; a new one is one C file defining its ua_method_t and one value here, its
 * row in ua_methods of ua_integrators.c):
 *   UA_RK4     classical fixed-step Runge-Kutta of order 4 (ua_rk4.c)
 *   UA_DOPRI5  Dormand-Prince 5(4), adaptive, dense output of order 4 (ua_dopri5.c)
 *   UA_DOP853  Dormand-Prince 8(5,3), adaptive, dense output of order 7 (ua_dop853.c)
 * Event location on the dense output (ua_event.c), the noise generators (ua_rng.c), and what every kind's
 * simulation driver shares: the status words and exit codes, JSON output, strict numbers, the CSV file
 * (ua_driver.c). */
#ifndef UA_RUNTIME_H
#define UA_RUNTIME_H

#include <stdio.h>

#include "ua_config.h"

/* splitmix64 needs C99's uint64_t (the rest of the runtime is C90 as well). */
#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L
#include <stdint.h>
#define UA_HAVE_UINT64 1
#else
#define UA_HAVE_UINT64 0
#endif

#define UA_RK4 0
#define UA_DOPRI5 1
#define UA_DOP853 2
#define UA_NINTEGRATORS 3

/* Stages an adaptive step holds at most (DOP853: its 12, f(t + h, ynew) and the 3 dense-output ones). */
#define UA_KMAX 16

/* dy = f(t, y) for the caller's system (ctx), y and dy of the length the caller integrates. */
typedef void (*ua_rhs_fn)(void *ctx, double t, const ua_real *y, ua_real *dy);

/* An ODE: its right-hand side, the entries integrated (n), the row stride of stage arrays (>= n), and for the
 * adaptive pairs the tolerances of the error norm. */
typedef struct {
  ua_rhs_fn f;
  void *ctx;
  int n;
  int stride;
  double rtol;
  double atol;
} ua_ode_t;

/* One accepted adaptive step: from (t, y) by h to ynew, its stages k (UA_KMAX rows of stride entries), the
 * dense-output coefficients F (7 rows of stride) once prepared (ready), and work (n entries) for the stages the
 * preparation evaluates. h = 0: no step yet (the start of a run). */
typedef struct {
  double t, h;
  const ua_real *y;
  const ua_real *ynew;
  ua_real *k;
  double *F;
  ua_real *work;
  int ready;
} ua_step_t;

/* An integrator: its name on a command line, whether it is adaptive; for a fixed-step method its step (y in
 * place, k1 = f(t, y) given, work of 4 n entries); for the adaptive pairs the step (the stages k[1..], ynew, the
 * error norm), the dense output (prepare may evaluate more stages), the index of the
 * stage that is f(t + h, ynew) (the next step's k[0]) and the step-size control constants of Hairer's codes:
 * h_new = h / clamp(err^expo / facold^beta / 0.9, fac_lo, fac_hi), i.e. the step grows at most 1 / fac_lo
 * and shrinks at most 1 / fac_hi times. */
typedef struct {
  const char *name;
  int adaptive;
  void (*fixed)(const ua_ode_t *o, ua_real t, ua_real h, const ua_real *k1, ua_real *y, ua_real *work);
  double (*step)(const ua_ode_t *o, double t, double h, const ua_real *y, ua_real *k, ua_real *ynew);
  void (*dense_prepare)(const ua_ode_t *o, ua_step_t *S);
  void (*dense)(const ua_ode_t *o, const ua_step_t *S, double theta, ua_real *out);
  int fsal;
  double expo, beta, fac_lo, fac_hi;
  int eighth_root; /* err^(1/8) as three square roots (DOP853), not pow */
} ua_method_t;

/* The integrator of a UA_* value, or NULL for another value. */
const ua_method_t *ua_method(int integrator);

/* NAME or NAME:RTOL or NAME:RTOL:ATOL (the tolerances of an adaptive one, > 0 and finite; defaults 1e-9 and
 * 1e-12) into *integrator, *rtol, *atol; 0, or -1 for another text (the outputs then unspecified). */
int ua_integrator_parse(const char *text, int *integrator, double *rtol, double *atol);

/* "rk4, dopri5[:RTOL[:ATOL]] or dop853[:RTOL[:ATOL]]": the names for a usage line or a message. */
const char *ua_integrator_list(void);

/* One RK4 step of length h from (t, y) in place, k1 = f(t, y) given; work holds 4 n entries. */
void ua_rk4_step(const ua_ode_t *o, ua_real t, ua_real h, const ua_real *k1, ua_real *y, ua_real *work);

/* The step-size factor after an accepted step of error err (facold updated): h_new = h / factor. */
double ua_accept_factor(const ua_method_t *m, double err, double *facold);

/* The step-size factor after a rejected step of error err (NaN: the largest decrease): h_new = h / factor. */
double ua_reject_factor(const ua_method_t *m, double err);

/* A root of g(theta) in (a, b] given ga > 0 >= gb: regula falsi with the Illinois modification, to
 * |b - a| h <= 4 eps max(t, 1) or 60 iterations; returns the bracket's right end (the first point found with
 * g <= 0). */
double ua_locate_root(double (*g)(void *ctx, double theta), void *ctx, double t, double h, double a, double ga,
    double b, double gb);

/* Noise. xoshiro128** (D. Blackman, S. Vigna) on 32-bit words held in unsigned long, seeded by splitmix32
 * steps (both halves of a 64-bit seed); uniforms in (0, 1) of 53 bits, Gaussian by Box-Muller (one value per two
 * uniforms). */
void ua_xoshiro_seed(unsigned long s[4], unsigned long seed);
double ua_xoshiro_uniform(unsigned long s[4]);
double ua_xoshiro_gaussian(unsigned long s[4]);

/* splitmix64 (S. Vigna): the next 64-bit output of the state *s; a standard normal by Box-Muller from two
 * 53-bit uniforms u1 in (0, 1], u2 in [0, 1). */
#if UA_HAVE_UINT64
uint64_t ua_splitmix64_next(uint64_t *s);
double ua_splitmix64_gaussian(uint64_t *s);
#endif

/* What every kind's simulation driver shares (ua_driver.c). One status vocabulary: each driver prints one JSON
 * line {"status": WORD, ...} and exits with ua_status_exit(WORD):
 *   0  ok, unmonitored (finished; unmonitored: a constrained run checked at the end only)
 *   3  contact_lost, diverged, step_failed, controller_error, no_control (the run ended early or did not control)
 *   2  bad_arguments, bad_parameters, too_long (refused before integrating; the reason also on stderr)
 *   1  io_error (an output file that cannot be written; nothing written)
 * A word not in the table exits 3. */
int ua_status_exit(const char *status);

/* The text as a JSON string, without quotes, backslashes and control characters. */
void ua_json_text(const char *text);

/* ', "key": v' (null when v is not finite) / the array entry i ('v' or ', v'; null when not finite). */
void ua_json_number(const char *key, double v);
void ua_json_item(int i, double v);

/* A number as strtod reads it, without leading white space (which strtod would skip); end as strtod's. */
double ua_strict_strtod(const char *text, char **end);

/* A decimal long, refusing leading white space, trailing text and values outside [lo, hi]: 0, or -1. */
int ua_parse_long(const char *text, long lo, long hi, long *out);

/* The CSV file, written atomically: to a temporary file beside the target (its name + ".tmp-" + the process
 * id), renamed onto it by ua_csv_commit once complete (0, or -1 with the temporary file removed); ua_csv_abort
 * drops it. The target is never left half-written. c->f is NULL while nothing is open. */
typedef struct {
  FILE *f;
  const char *target;
  char tmp[4096];
} ua_csv_t;

int ua_csv_open(ua_csv_t *c, const char *target);
int ua_csv_commit(ua_csv_t *c);
void ua_csv_abort(ua_csv_t *c);

#endif /* UA_RUNTIME_H */
