/* underact C runtime: the adaptive Dormand-Prince 8(5,3) pair (DOP853: P. J. Prince, J. R. Dormand 1981; error
 * estimator, step control and dense output of order 7 as in E. Hairer, S. P. Norsett, G. Wanner, Solving ODEs I,
 * II.5 and Hairer's dop853: 12 stages, the 5th/3rd-order error estimator, step factors in [0.333, 6], dense output
 * from 3 more stages when asked for). Coefficients: ua_dop853_tableau.h. */
#include <math.h>

#include "ua_runtime.h"
#include "ua_dop853_tableau.h"

static double dmax(double a, double b) { return a > b ? a : b; }

/* Stage st's argument y + h sum_j A[st][j] k[j] (st 1..15; 12: the eighth-order solution) into out. */
static void stage(const ua_ode_t *o, int st, double h, const ua_real *y, const ua_real *k, ua_real *out)
{
  ua_d8_stage(st, o->n, o->stride, h, y, k, out);
}

/* The stages k[1..11] of a step of size h from (t, y) with k[0] = f(t, y); ynew = the eighth-order solution,
 * k[12] = f(t + h, ynew) (the next step's k[0]). Returns Hairer's error norm: with the scaled fifth- and
 * third-order estimates e5, e3 (sk_i = atol + rtol max(|y_i|, |ynew_i|)), |h| |e5|^2 / sqrt(n (|e5|^2 + 0.01
 * |e3|^2)); NaN or infinite when a stage is not finite. ynew holds each stage's argument. */
static double dop853_step(const ua_ode_t *o, double t, double h, const ua_real *y, ua_real *k, ua_real *ynew)
{
  double e5 = 0.0, e3 = 0.0, deno;
  int i, st, n = o->n, w = o->stride;
  for (st = 1; st < 12; ++st) {
    stage(o, st, h, y, k, ynew);
    o->f(o->ctx, t + ua_d8_c[st] * h, ynew, k + st * w);
  }
  stage(o, 12, h, y, k, ynew);
  o->f(o->ctx, t + h, ynew, k + 12 * w);
  for (i = 0; i < n; ++i) {
    double a5, a3, sk;
    ua_d8_errors(i, w, k, &a5, &a3);
    sk = o->atol + o->rtol * dmax(fabs((double)y[i]), fabs((double)ynew[i]));
    e5 += (a5 / sk) * (a5 / sk);
    e3 += (a3 / sk) * (a3 / sk);
  }
  deno = e5 + 0.01 * e3;
  if (deno <= 0.0) deno = 1.0;
  return fabs(h) * e5 * sqrt(1.0 / ((double)n * deno));
}

/* The dense-output coefficients of an accepted step: the stages k[13..15] (their arguments in S->work), then
 * F0 = dy, F1 = h k0 - dy, F2 = 2 dy - h (k12 + k0), F3..F6 = h sum_j D[r][j] k[j] (dy = ynew - y). */
static void dop853_prepare(const ua_ode_t *o, ua_step_t *S)
{
  int i, st, n = o->n, w = o->stride;
  double h = S->h;
  for (st = 13; st < 16; ++st) {
    stage(o, st, h, S->y, S->k, S->work);
    o->f(o->ctx, S->t + ua_d8_c[st] * h, S->work, S->k + st * w);
  }
  for (i = 0; i < n; ++i) {
    double dy = (double)S->ynew[i] - (double)S->y[i], k0 = (double)S->k[i];
    S->F[i] = dy;
    S->F[w + i] = h * k0 - dy;
    S->F[2 * w + i] = 2.0 * dy - h * ((double)S->k[12 * w + i] + k0);
  }
  ua_d8_dense_tail(n, w, h, S->k, S->F);
  S->ready = 1;
}

/* The order-7 dense output at t + theta h of the prepared step S. */
static void dop853_dense(const ua_ode_t *o, const ua_step_t *S, double theta, ua_real *out)
{
  const double s1 = 1.0 - theta;
  const double *F = S->F;
  int i, w = o->stride;
  for (i = 0; i < o->n; ++i) {
    double v = F[6 * w + i] * theta;
    v = (v + F[5 * w + i]) * s1;
    v = (v + F[4 * w + i]) * theta;
    v = (v + F[3 * w + i]) * s1;
    v = (v + F[2 * w + i]) * theta;
    v = (v + F[w + i]) * s1;
    v = (v + F[i]) * theta;
    out[i] = (ua_real)((double)S->y[i] + v);
  }
}

const ua_method_t ua_dop853_method = {"dop853", 1, 0, dop853_step, dop853_prepare, dop853_dense, 12, 0.125, 0.0,
                                      1.0 / 6.0, 1.0 / 0.333, 1};
