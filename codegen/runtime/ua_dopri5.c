/* underact C runtime: the adaptive Dormand-Prince 5(4) pair (J. R. Dormand, P. J. Prince 1980; error norm and
 * step control as in E. Hairer, S. P. Norsett, G. Wanner, Solving ODEs I, II.4 and DOPRI5: PI control with
 * beta = 0.04, safety 0.9, factors in [0.2, 10]; dense output of order 4 by Shampine's coefficients). */
#include <math.h>

#include "ua_runtime.h"

static const double dp_c[7] = {0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0};
static const double dp_a[7][6] = {
  {0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
  {1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0},
  {3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0},
  {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0},
  {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0},
  {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0},
  {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0}};
/* The fifth-order solution minus the embedded fourth-order one, per stage. */
static const double dp_e[7] = {71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                               22.0 / 525.0, -1.0 / 40.0};
/* Dense output: y(t + theta h) = y + h sum_j k_j (P_j1 theta + P_j2 theta^2 + P_j3 theta^3 + P_j4 theta^4). */
static const double dp_p[7][4] = {
  {1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0, -12715105075.0 / 11282082432.0},
  {0.0, 0.0, 0.0, 0.0},
  {0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0, 87487479700.0 / 32700410799.0},
  {0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0, -10690763975.0 / 1880347072.0},
  {0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0, 701980252875.0 / 199316789632.0},
  {0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0, -1453857185.0 / 822651844.0},
  {0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0}};

static double dmax(double a, double b) { return a > b ? a : b; }

/* The stages k[1..6] of a step of size h from (t, y) with k[0] = f(t, y); ynew = the fifth-order solution (k[6]
 * = f(t + h, ynew), the next step's k[0]). Returns the error norm (Hairer's: RMS of err_i / (atol + rtol
 * max(|y_i|, |ynew_i|))), NaN or infinite when a stage is not finite. ynew holds each stage's argument. */
static double dopri5_step(const ua_ode_t *o, double t, double h, const ua_real *y, ua_real *k, ua_real *ynew)
{
  double acc = 0.0;
  int i, j, st, n = o->n, w = o->stride;
  for (st = 1; st < 7; ++st) {
    for (i = 0; i < n; ++i) {
      double d = 0.0;
      for (j = 0; j < st; ++j) d += dp_a[st][j] * (double)k[j * w + i];
      ynew[i] = (ua_real)((double)y[i] + h * d);
    }
    o->f(o->ctx, t + dp_c[st] * h, ynew, k + st * w);
  }
  for (i = 0; i < n; ++i) {
    double e = 0.0, sk;
    for (j = 0; j < 7; ++j) e += dp_e[j] * (double)k[j * w + i];
    e *= h;
    sk = o->atol + o->rtol * dmax(fabs((double)y[i]), fabs((double)ynew[i]));
    acc += (e / sk) * (e / sk);
  }
  return sqrt(acc / (double)n);
}

/* The order-4 dense output at t + theta h of the step S. */
static void dopri5_dense(const ua_ode_t *o, const ua_step_t *S, double theta, ua_real *out)
{
  double b[7], th2 = theta * theta, h = S->h;
  int i, j, w = o->stride;
  for (j = 0; j < 7; ++j) {
    b[j] = theta * (dp_p[j][0] + theta * dp_p[j][1] + th2 * dp_p[j][2] + th2 * theta * dp_p[j][3]);
  }
  for (i = 0; i < o->n; ++i) {
    double d = 0.0;
    for (j = 0; j < 7; ++j) d += b[j] * (double)S->k[j * w + i];
    out[i] = (ua_real)((double)S->y[i] + h * d);
  }
}

const ua_method_t ua_dopri5_method = {"dopri5", 1, 0, dopri5_step, 0, dopri5_dense, 6, 0.2 - 0.04 * 0.75, 0.04, 0.1,
                                      5.0, 0};
