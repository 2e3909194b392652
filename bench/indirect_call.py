"""The price of the runtime's indirect right-hand-side call (issue 20 item 5): function pointer against inlined.

RK4 through a function pointer against RK4 with the call inlined, in one program, one run. Both loops integrate
the reduced plant of a model from its first scenario's x0 with the input held at 0, at the scenario's step, over
its first second, as many times as make ``total_steps``: ``direct`` by the plant's own ``<p>_reduced_rk4_step``
(``<p>_plant.c``: the right-hand side called directly, in the same translation unit, where the compiler may inline
it), ``indirect`` by the C runtime's ``ua_rk4_step`` (``ua_rk4.c``), which calls a ``ua_rhs_fn`` through its
pointer and a context, as the simulation driver, the batch runner and the FMU do. The two do the same arithmetic
(the final states must be equal to the bit, which the program checks); each is timed by ``clock()``, best of
``repeats``, alternating. ``ratio`` = indirect / direct seconds (1 = free). Built by the bench's compiler and flags
from the generated folder's sources.
"""

from __future__ import annotations

import json
import subprocess
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from underact.codegen.build import STRICT, compile_c
from underact.codegen.emit import runtime_sources
from underact.codegen.plant import CNames
from underact.codegen.printer import real_literal
from underact.codegen.spec import CodegenSpec

#: The bench program: ``$p`` the prefix, ``$P`` the macro prefix, ``$x0`` the initial state, ``$h`` the step.
_MAIN = r"""#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "$p_plant.h"
#include "ua_runtime.h"

typedef $p_real_t real;

typedef struct {
  const $p_params_t *p;
  const real *u;
} ctx_t;

static void rhs(void *c, double t, const real *y, real *dy)
{
  const ctx_t *k = (const ctx_t *)c;
  (void)t;
  $p_reduced_rhs(k->p, y, k->u, dy);
}

int main(int argc, char **argv)
{
  static const real x0[$P_NX] = {$x0};
  const real h = $h;
  real y[$P_NX], z[$P_NX], k1[$P_NX], work[4 * $P_NX], u[$P_NU];
  $p_params_t p;
  ctx_t ctx;
  ua_ode_t ode;
  long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 1000, passes = argc > 2 ? strtol(argv[2], NULL, 10) : 1, k, n;
  int repeats = argc > 3 ? atoi(argv[3]) : 5, r, i;
  double best_direct = 1e300, best_indirect = 1e300;
  $p_params_default(&p);
  for (i = 0; i < $P_NU; ++i) u[i] = 0;
  ctx.p = &p;
  ctx.u = u;
  ode.f = rhs;
  ode.ctx = &ctx;
  ode.n = $P_NX;
  ode.stride = $P_NX;
  ode.rtol = ode.atol = 0.0;
  for (r = 0; r < repeats; ++r) {
    clock_t c0;
    double s;
    c0 = clock();
    for (n = 0; n < passes; ++n) {
      memcpy(y, x0, sizeof y);
      for (k = 0; k < steps; ++k) $p_reduced_rk4_step(&p, y, u, h, y);
    }
    s = (double)(clock() - c0) / CLOCKS_PER_SEC;
    if (s < best_direct) best_direct = s;
    c0 = clock();
    for (n = 0; n < passes; ++n) {
      memcpy(z, x0, sizeof z);
      for (k = 0; k < steps; ++k) {
        rhs(&ctx, (double)((real)k * h), z, k1);
        ua_rk4_step(&ode, (real)k * h, h, k1, z, work);
      }
    }
    s = (double)(clock() - c0) / CLOCKS_PER_SEC;
    if (s < best_indirect) best_indirect = s;
  }
  printf("{\"direct_s\": %.9g, \"indirect_s\": %.9g, \"identical\": %s, \"finite\": %s}\n", best_direct,
         best_indirect, memcmp(y, z, sizeof y) == 0 ? "true" : "false", y[0] - y[0] == 0 ? "true" : "false");
  return 0;
}
"""


@dataclass(frozen=True)
class IndirectCall:
    """Best-of seconds of the two RK4 loops, their ratio, and whether they ended in the same state."""

    steps: int
    repeats: int
    direct_s: float
    indirect_s: float
    ratio: float
    identical: bool
    finite: bool


def measure(spec: CodegenSpec, name: str, src: Path, work: Path, *, cc: str, opt: str, total_steps: int,
            repeats: int) -> dict[str, Any]:
    """Build and run the program for model ``name`` (generated C in ``src``); the figures as a dict.

    One pass is the first scenario's first second (at most) at its step, from x0; ``total_steps`` (at least)
    over the passes of one timing.
    """
    c = CNames(name)
    sc = spec.scenarios[0]
    steps = max(1, round(min(float(sc.duration), 1.0) / float(sc.step)))
    passes = max(1, -(-total_steps // steps))
    x0 = ", ".join(real_literal(float(v)) for v in sc.x0)
    text = (_MAIN.replace("$P_", c.macro).replace("$p_", c.prefix + "_").replace("$x0", x0)
            .replace("$h", real_literal(float(sc.step))))
    work.mkdir(parents=True, exist_ok=True)
    main = work / "indirect_call.c"
    main.write_text(text, encoding="utf-8")
    exe = compile_c([main, src / f"{c.prefix}_plant.c", *runtime_sources(src)], work / "indirect_call", cc=cc,
                    flags=(*STRICT, opt), include=(src,))
    out = subprocess.run([str(exe), str(steps), str(passes), str(repeats)], capture_output=True, text=True,
                         check=True)
    doc = json.loads(out.stdout)
    return asdict(IndirectCall(steps * passes, repeats, doc["direct_s"], doc["indirect_s"],
                               doc["indirect_s"] / max(doc["direct_s"], 1e-12), doc["identical"], doc["finite"]))
