/* The C runtime (codegen/runtime/) exercised on its own, once for every model (tests/test_runtime.py).
 *
 *   runtime_harness check          closed-form anchors as one JSON line: RK4, DOPRI5 and DOP853 on y' = -y (one
 *                                  step and dense output against exp), the error ratio of halved steps, a root
 *                                  located on a known function, the first outputs of the noise generators
 *   runtime_harness SEED CALLS     random calls of every runtime function (integrator names and tolerances,
 *                                  integers and numbers as the drivers read them, status words,
 *                                  steps of random linear systems with non-finite entries among them, dense
 *                                  output at random points, event location, noise) for the sanitizers and
 *                                  valgrind; one JSON line with the counts
 * The state type is ua_config.h's (the test writes a double and a float one).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ua_runtime.h"

#define NMAX 12
#define STRIDE 16

/* y' = A y for an n x n matrix A (row-major, NMAX x NMAX). */
typedef struct {
  int n;
  double a[NMAX][NMAX];
  long evals;
} linear_t;

static void linear_rhs(void *ctx, double t, const ua_real *y, ua_real *dy)
{
  linear_t *L = (linear_t *)ctx;
  int i, j;
  (void)t;
  for (i = 0; i < L->n; ++i) {
    double d = 0.0;
    for (j = 0; j < L->n; ++j) d += L->a[i][j] * (double)y[j];
    dy[i] = (ua_real)d;
  }
  ++L->evals;
}

/* A uniform double in [0, 1) of the harness's own generator (splitmix-like on unsigned long, 32 bits used). */
static double unit(unsigned long *s)
{
  unsigned long z;
  *s = (*s * 1103515245UL + 12345UL) & 0xFFFFFFFFUL;
  z = *s;
  z ^= z >> 13;
  return (double)(z & 0xFFFFFFUL) / 16777216.0;
}

static double pick(unsigned long *s)
{
  static const double edge[] = {0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, -1e300, 1e-12, 0.5};
  double u = unit(s);
  if (u < 0.03) return HUGE_VAL;
  if (u < 0.05) return -HUGE_VAL;
  if (u < 0.07) return HUGE_VAL * 0.0;
  if (u < 0.2) return edge[(int)(unit(s) * 9.0) % 9];
  return (unit(s) - 0.5) * pow(10.0, (unit(s) - 0.5) * 8.0);
}

static double scalar_decay(const ua_method_t *m, double h, double theta, double *dense_out, double *err)
{
  linear_t L;
  ua_ode_t o;
  ua_real k[UA_KMAX * STRIDE], y[STRIDE], ynew[STRIDE], work[4 * STRIDE], out[STRIDE];
  double F[7 * STRIDE];
  ua_step_t S;
  memset(&L, 0, sizeof L);
  L.n = 1;
  L.a[0][0] = -1.0;
  o.f = linear_rhs;
  o.ctx = &L;
  o.n = 1;
  o.stride = STRIDE;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  y[0] = (ua_real)1.0;
  linear_rhs(&L, 0.0, y, k);
  if (!m->adaptive) {
    ua_rk4_step(&o, (ua_real)0.0, (ua_real)h, k, y, work);
    *dense_out = 0.0;
    *err = 0.0;
    return (double)y[0];
  }
  *err = m->step(&o, 0.0, h, y, k, ynew);
  S.t = 0.0;
  S.h = h;
  S.y = y;
  S.ynew = ynew;
  S.k = k;
  S.F = F;
  S.work = work;
  S.ready = 0;
  if (m->dense_prepare != NULL) m->dense_prepare(&o, &S);
  m->dense(&o, &S, theta, out);
  *dense_out = (double)out[0];
  return (double)ynew[0];
}

static double root_g(void *ctx, double theta)
{
  return *(const double *)ctx - theta; /* > 0 left of the root */
}

static int check(void)
{
  const char *names[UA_NINTEGRATORS];
  double e1[UA_NINTEGRATORS], e2[UA_NINTEGRATORS], de[UA_NINTEGRATORS], errn[UA_NINTEGRATORS];
  static const char *const words[12] = {"ok", "unmonitored", "contact_lost", "diverged", "step_failed",
                                        "controller_error", "no_control", "bad_arguments", "bad_parameters",
                                        "too_long", "io_error", "unknown_word"};
  double root = 0.3125, located, g;
  unsigned long xs[4];
  uint64_t sm = 42;
  int i;
  for (i = 0; i < UA_NINTEGRATORS; ++i) {
    const ua_method_t *m = ua_method(i);
    double d, y1 = scalar_decay(m, 0.2, 0.5, &d, &errn[i]), y2, d2, e;
    names[i] = m->name;
    e1[i] = fabs(y1 - exp(-0.2));
    de[i] = m->adaptive ? fabs(d - exp(-0.1)) : 0.0;
    y2 = scalar_decay(m, 0.1, 0.5, &d2, &e);
    e2[i] = fabs(y2 - exp(-0.1));
  }
  located = ua_locate_root(root_g, &root, 0.0, 1.0, 0.0, root_g(&root, 0.0), 1.0, root_g(&root, 1.0));
  printf("{\"integrators\": [");
  for (i = 0; i < UA_NINTEGRATORS; ++i) {
    printf("%s{\"value\": %d, \"name\": \"%s\", \"adaptive\": %d, \"error_h\": %.17g, \"error_h2\": %.17g, "
           "\"dense_error\": %.17g, \"error_norm\": %.17g}", i ? ", " : "", i, names[i], ua_method(i)->adaptive,
           e1[i], e2[i], de[i], errn[i]);
  }
  g = root_g(&root, located);
  printf("], \"root\": %.17g, \"located\": %.17g, \"g_located\": %.17g, \"unknown_is_null\": %d, \"xoshiro\": [",
         root, located, g, ua_method(UA_NINTEGRATORS) == NULL && ua_method(-1) == NULL);
  ua_xoshiro_seed(xs, 12345UL);
  for (i = 0; i < 4; ++i) printf("%s%lu", i ? ", " : "", xs[i]);
  printf("], \"uniform\": [");
  for (i = 0; i < 3; ++i) printf("%s%.17g", i ? ", " : "", ua_xoshiro_uniform(xs));
  printf("], \"splitmix64\": [");
  for (i = 0; i < 3; ++i) printf("%s%.17g", i ? ", " : "", (double)ua_splitmix64_next(&sm));
  printf("], \"gaussian\": %.17g, \"real_bytes\": %d, \"exits\": {", ua_splitmix64_gaussian(&sm),
         (int)sizeof(ua_real));
  for (i = 0; i < 12; ++i) printf("%s\"%s\": %d", i ? ", " : "", words[i], ua_status_exit(words[i]));
  printf("}}\n");
  return 0;
}

static void fuzz_parse(unsigned long *s, long *accepted)
{
  static const char *const pieces[] = {"rk4", "dopri5", "dop853", ":", "1e-9", "1e-12", "0", "-1", "nan", "inf",
                                       " ", "e", "1e400", "x", "", "1e-320", "."};
  char text[96];
  int i, n = (int)(unit(s) * 7.0), integrator = -1;
  double rtol, atol;
  text[0] = '\0';
  for (i = 0; i < n; ++i) {
    const char *p = pieces[(int)(unit(s) * 17.0) % 17];
    if (strlen(text) + strlen(p) < sizeof text) strcat(text, p);
  }
  {
    long v;
    char *end;
    if (ua_parse_long(text, -5, 5, &v) == 0 && !(v >= -5 && v <= 5)) exit(1);
    (void)ua_strict_strtod(text, &end);
    if (end < text || end > text + strlen(text)) exit(1);
    (void)ua_status_exit(text);
  }
  if (ua_integrator_parse(text, &integrator, &rtol, &atol) == 0) {
    if (ua_method(integrator) == NULL || !(rtol > 0.0 && rtol < HUGE_VAL && atol > 0.0 && atol < HUGE_VAL)) {
      printf("{\"error\": \"parse accepted '%s' with integrator %d\"}\n", text, integrator);
      exit(1);
    }
    ++*accepted;
  }
}

static void fuzz_step(unsigned long *s, linear_t *L)
{
  ua_ode_t o;
  ua_real k[UA_KMAX * STRIDE], y[STRIDE], ynew[STRIDE], work[4 * STRIDE], out[STRIDE];
  double F[7 * STRIDE], h = pick(s), t = pick(s);
  const ua_method_t *m = ua_method((int)(unit(s) * UA_NINTEGRATORS) % UA_NINTEGRATORS);
  ua_step_t S;
  int i, j;
  L->n = 1 + (int)(unit(s) * NMAX) % NMAX;
  for (i = 0; i < L->n; ++i) {
    for (j = 0; j < L->n; ++j) L->a[i][j] = unit(s) < 0.9 ? (unit(s) - 0.5) * 4.0 : pick(s);
    y[i] = (ua_real)((unit(s) - 0.5) * 2.0);
  }
  o.f = linear_rhs;
  o.ctx = L;
  o.n = L->n;
  o.stride = L->n + (int)(unit(s) * (STRIDE - L->n + 1)) % (STRIDE - L->n + 1);
  o.rtol = pick(s);
  o.atol = pick(s);
  for (i = 0; i < UA_KMAX * STRIDE; ++i) k[i] = (ua_real)0.0;
  linear_rhs(L, t, y, k);
  if (!m->adaptive) {
    ua_rk4_step(&o, (ua_real)t, (ua_real)h, k, y, work);
    return;
  }
  (void)m->step(&o, t, h, y, k, ynew);
  S.t = t;
  S.h = h;
  S.y = y;
  S.ynew = ynew;
  S.k = k;
  S.F = F;
  S.work = work;
  S.ready = 0;
  if (m->dense_prepare != NULL) m->dense_prepare(&o, &S);
  m->dense(&o, &S, unit(s), out);
  (void)ua_accept_factor(m, pick(s), &t);
  (void)ua_reject_factor(m, pick(s));
}

int main(int argc, char **argv)
{
  unsigned long s;
  long calls, c, accepted = 0, located = 0;
  double noise = 0.0;
  linear_t L;
  if (argc == 2 && strcmp(argv[1], "check") == 0) return check();
  if (argc != 3) {
    fprintf(stderr, "usage: runtime_harness check | runtime_harness SEED CALLS\n");
    return 2;
  }
  s = strtoul(argv[1], NULL, 10) & 0xFFFFFFFFUL;
  calls = strtol(argv[2], NULL, 10);
  memset(&L, 0, sizeof L);
  for (c = 0; c < calls; ++c) {
    double u = unit(&s);
    if (u < 0.3) {
      fuzz_parse(&s, &accepted);
    } else if (u < 0.85) {
      fuzz_step(&s, &L);
    } else if (u < 0.95) {
      double root = unit(&s), a = 0.0, b = 1.0, h = pick(&s), t = pick(&s), r;
      r = ua_locate_root(root_g, &root, t, h, a, root_g(&root, a) + 1e-3, b, root_g(&root, b));
      if (r == r) ++located;
    } else {
      unsigned long xs[4];
      uint64_t sm = (uint64_t)s;
      ua_xoshiro_seed(xs, s);
      noise += ua_xoshiro_gaussian(xs) + ua_splitmix64_gaussian(&sm);
    }
  }
  printf("{\"calls\": %ld, \"accepted_names\": %ld, \"located\": %ld, \"rhs_evals\": %ld, \"noise_finite\": %d}\n",
         calls, accepted, located, L.evals, noise - noise == 0.0);
  return 0;
}
