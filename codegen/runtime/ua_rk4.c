/* underact C runtime: the classical fixed-step Runge-Kutta method of order 4 (ua_runtime.h). */
#include "ua_runtime.h"

void ua_rk4_step(const ua_ode_t *o, ua_real t, ua_real h, const ua_real *k1, ua_real *y, ua_real *work)
{
  const ua_real half = (ua_real)0.5, two = (ua_real)2.0, six = (ua_real)6.0;
  ua_real *k2 = work, *k3 = work + o->n, *k4 = work + 2 * o->n, *tmp = work + 3 * o->n;
  int i, n = o->n;
  for (i = 0; i < n; ++i) tmp[i] = y[i] + half * h * k1[i];
  o->f(o->ctx, (double)(t + half * h), tmp, k2);
  for (i = 0; i < n; ++i) tmp[i] = y[i] + half * h * k2[i];
  o->f(o->ctx, (double)(t + half * h), tmp, k3);
  for (i = 0; i < n; ++i) tmp[i] = y[i] + h * k3[i];
  o->f(o->ctx, (double)(t + h), tmp, k4);
  for (i = 0; i < n; ++i) y[i] += h / six * (k1[i] + two * (k2[i] + k3[i]) + k4[i]);
}

const ua_method_t ua_rk4_method = {"rk4", 0, ua_rk4_step, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 0};
