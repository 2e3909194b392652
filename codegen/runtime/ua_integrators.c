/* underact C runtime: the table of integrators (ua_runtime.h), their names on a command line, and the step-size
 * control of the adaptive pairs (Hairer's codes: h_new = h / fac, fac = clamp(err^expo / facold^beta / safe,
 * fac_lo, fac_hi), safety 0.9, no growth right after a rejection (the caller's); DOP853 takes err^(1/8) as
 * three square roots). */
#include <math.h>
#include <string.h>

#include "ua_runtime.h"

extern const ua_method_t ua_rk4_method, ua_dopri5_method, ua_dop853_method;

/* One row per UA_* value, in that order. */
static const ua_method_t *const ua_methods[UA_NINTEGRATORS] = {&ua_rk4_method, &ua_dopri5_method,
                                                                &ua_dop853_method};

#define SAFE 0.9

const ua_method_t *ua_method(int integrator)
{
  return integrator >= 0 && integrator < UA_NINTEGRATORS ? ua_methods[integrator] : NULL;
}

const char *ua_integrator_list(void)
{
  return "rk4, dopri5[:RTOL[:ATOL]] or dop853[:RTOL[:ATOL]]";
}

int ua_integrator_parse(const char *text, int *integrator, double *rtol, double *atol)
{
  char *end;
  size_t len;
  int i;
  *rtol = 1e-9;
  *atol = 1e-12;
  for (i = 0; i < UA_NINTEGRATORS; ++i) {
    len = strlen(ua_methods[i]->name);
    if (strncmp(text, ua_methods[i]->name, len) == 0 && (text[len] == '\0' || text[len] == ':')) break;
  }
  if (i == UA_NINTEGRATORS) return -1;
  *integrator = i;
  text += len;
  if (*text == '\0') return 0;
  if (!ua_methods[i]->adaptive) return -1;
  *rtol = ua_strict_strtod(text + 1, &end);
  if (end == text + 1) return -1;
  if (*end == ':') {
    text = end + 1;
    *atol = ua_strict_strtod(text, &end);
    if (end == text) return -1;
  }
  if (*end != '\0') return -1;
  return *rtol > 0.0 && *rtol < HUGE_VAL && *atol > 0.0 && *atol < HUGE_VAL ? 0 : -1;
}

static double dmax(double a, double b) { return a > b ? a : b; }
static double dmin(double a, double b) { return a < b ? a : b; }

static double power(const ua_method_t *m, double err)
{
  return m->eighth_root ? sqrt(sqrt(sqrt(err))) : pow(err, m->expo);
}

double ua_accept_factor(const ua_method_t *m, double err, double *facold)
{
  double fac = power(m, err);
  if (m->beta != 0.0) fac /= pow(*facold, m->beta);
  *facold = dmax(err, 1e-4);
  return dmax(m->fac_lo, dmin(m->fac_hi, fac / SAFE));
}

double ua_reject_factor(const ua_method_t *m, double err)
{
  double fac = err == err ? power(m, err) : m->fac_hi * SAFE;
  return dmin(m->fac_hi, fac / SAFE);
}
