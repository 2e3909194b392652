/* underact C runtime: event location on the dense output of a step (ua_runtime.h). */
#include <float.h>

#include "ua_runtime.h"

double ua_locate_root(double (*g)(void *ctx, double theta), void *ctx, double t, double h, double a, double ga,
    double b, double gb)
{
  const double scale = t > 1.0 ? t : 1.0;
  int it, side = 0;
  for (it = 0; it < 60 && (b - a) * h > 4.0 * DBL_EPSILON * scale; ++it) {
    double c = b - gb * (b - a) / (gb - ga), gc;
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    gc = g(ctx, c);
    if (gc > 0) {
      a = c;
      ga = gc;
      if (side == -1) gb *= 0.5;
      side = -1;
    } else {
      b = c;
      gb = gc;
      if (side == 1) ga *= 0.5;
      side = 1;
    }
  }
  return b;
}
