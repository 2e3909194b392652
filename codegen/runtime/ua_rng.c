/* underact C runtime: the noise generators (ua_runtime.h). */
#include <math.h>

#include "ua_runtime.h"

#define MASK32 0xFFFFFFFFUL

static unsigned long rotl32(unsigned long x, int k)
{
  return ((x << k) | (x >> (32 - k))) & MASK32;
}

static unsigned long next32(unsigned long s[4])
{
  unsigned long r = (rotl32((s[1] * 5UL) & MASK32, 7) * 9UL) & MASK32, t = (s[1] << 9) & MASK32;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl32(s[3], 11);
  return r;
}

void ua_xoshiro_seed(unsigned long s[4], unsigned long seed)
{
  unsigned long z = (seed ^ ((seed >> 16) >> 16)) & MASK32; /* both halves of a 64-bit seed */
  int i;
  for (i = 0; i < 4; ++i) {
    unsigned long v;
    z = (z + 0x9E3779B9UL) & MASK32;
    v = z;
    v = ((v ^ (v >> 16)) * 0x85EBCA6BUL) & MASK32;
    v = ((v ^ (v >> 13)) * 0xC2B2AE35UL) & MASK32;
    s[i] = v ^ (v >> 16);
  }
  if ((s[0] | s[1] | s[2] | s[3]) == 0) s[0] = 1UL;
}

double ua_xoshiro_uniform(unsigned long s[4])
{
  double hi = (double)(next32(s) >> 5), lo = (double)(next32(s) >> 6); /* 27 + 26 bits */
  return (hi * 67108864.0 + lo + 0.5) * (1.0 / 9007199254740992.0); /* in (0, 1) */
}

double ua_xoshiro_gaussian(unsigned long s[4])
{
  double a = ua_xoshiro_uniform(s), b = ua_xoshiro_uniform(s);
  return sqrt(-2.0 * log(a)) * cos(6.283185307179586 * b);
}

#if UA_HAVE_UINT64
uint64_t ua_splitmix64_next(uint64_t *s)
{
  uint64_t z = (*s += UINT64_C(0x9E3779B97F4A7C15));
  z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
  z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
  return z ^ (z >> 31);
}

double ua_splitmix64_gaussian(uint64_t *s)
{
  const double u1 = ((double)(ua_splitmix64_next(s) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  const double u2 = (double)(ua_splitmix64_next(s) >> 11) * (1.0 / 9007199254740992.0);
  return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}
#endif
