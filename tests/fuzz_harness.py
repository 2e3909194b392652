"""A seeded fuzz harness for the generated C, written per model from its headers (issue 12, "In CI").

Nothing here knows a model. :func:`load_api` reads the prototypes, structs, laws and variants of ``<p>_plant.h``
and ``<p>_ctrl.h`` from the folder's manifest (``manifest.json``, checked against the files on disk);
:func:`harness_source` turns them into one C file that calls every public
function of the model over a seeded stream of random and edge inputs; :func:`underact.sim_cases` reads the simulation
driver's header comment and lists bad command lines for it. tests/test_fuzz_c.py builds and runs them under
AddressSanitizer and UndefinedBehaviorSanitizer (gcc and clang, double and float) and under valgrind.

What the harness passes, by the declared type of each argument:

- ``[const] <p>_params_t *``: one heap-allocated parameter set per episode: ``<p>_params_default``, every field but
  the cache scaled by a factor in [0.5, 1.5), in a quarter of the episodes one or two fields set to an edge value
  (0, a negative value, NaN, +-Inf, +-1e300, ...), then ``<p>_params_update_cache`` (a fifth of the episodes
  ``<p>_params_update_derived``);
- ``[const] <p>_baumgarte_t *``: ``<p>_baumgarte_for_step`` at a fuzzed step, or the gains set directly;
- ``<p>_ctrl_config_t *``: every variant (0 .. ``<P>_CTRL_NVARIANTS`` - 1) and every law (the header's
  ``<P>_LAW*`` macros) of ``<p>_ctrl_config_init`` in turn, one pair per episode; in a fifth of the episodes one to
  three fields changed afterwards to edge values ("then change what you like"); as an argument of a fuzzed call of
  ``<p>_ctrl_config_init``, variants and laws outside the header's too;
- ``<p>_ctrl_state_t *``: from ``<p>_ctrl_init`` at the start of each episode, then carried through the calls; in
  an eighth of the episodes its ``long`` counters set at or next to LONG_MAX, or to LONG_MIN or -1 (caller-owned);
- real arrays ``x[8]``: a buffer of exactly that many reals on the heap (so ASan and valgrind see a one-element
  overrun), every element filled before each call: all moderate, moderate with one edge value, each element a
  random pick of moderate / log-uniform over the whole exponent range / edge, all one edge value, or all
  log-uniform; edge values include 0, -0, +-1e-300, +-1e300, NaN, +-Inf, the largest and smallest reals,
  subnormals, huge angles (1e6 .. 1e22) and values just past the ranges of int and long;
- a real scalar ``t``: a running time that advances by the period (``cfg->Ts`` where the config has one), with
  repeats, jitter, jumps backwards (small and large), jumps forwards up to 1e15, NaN, +-Inf and edge values;
- a real scalar ``h``: mostly a step in [1e-4, 0.1), sometimes 0 or any edge value; other real scalars: any value;
- ``int variant`` / ``int law`` as above; any other integer: small values, INT_MIN, INT_MAX, random.

Return values are consumed (strings by strlen, numbers into a volatile sink). ``<p>_ctrl_config_size``-style
functions are compared with sizeof of their struct and ``<p>_params_cache_size`` with the cache's length (the
summary counts disagreements as abi_errors). A prototype of a type the harness does not know is an error
(:class:`HarnessError`), never skipped. The harness prints one JSON line: the calls made in total and per
function, the episodes, the config_init calls refused for a header-listed variant and law, the abi errors.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from underact.codegen import layout, manifest


class HarnessError(Exception):
    """A header the generator cannot turn into a harness (an unknown type or declaration)."""


@dataclass(frozen=True)
class Arg:
    """One argument of a prototype, classified."""

    kind: str  # params | baumgarte | config | state | real | int | void
    ctype: str  # the declared type without const and *
    name: str
    const: bool
    size: int | None = None  # array length; None for a scalar or a struct pointer


@dataclass(frozen=True)
class Function:
    """One public function."""

    name: str
    ret: str  # normalised return type
    args: tuple[Arg, ...]
    header: str
    prototype: str


@dataclass(frozen=True)
class Member:
    """One member of a struct typedef: type, name and array dimensions."""

    ctype: str
    name: str
    dims: tuple[int, ...]


@dataclass
class Api:
    """What the harness reads of a model's plant and controller headers (from the folder's manifest)."""

    prefix: str
    functions: list[Function] = field(default_factory=list)
    structs: dict[str, list[Member]] = field(default_factory=dict)
    enums: set[str] = field(default_factory=set)
    laws: list[int] = field(default_factory=list)  # the header's <P>_LAW* values, in header order
    n_variants: int = 1

    @property
    def upper(self) -> str:
        return self.prefix.upper()

    def function(self, suffix: str) -> Function | None:
        name = f"{self.prefix}_{suffix}"
        return next((f for f in self.functions if f.name == name), None)


_INT_TYPES = ("int", "long", "unsigned", "unsigned int", "unsigned long", "size_t", "short", "long long")


def _function(api: Api, fn: layout.Function, header: str) -> Function:
    p = api.prefix
    name = fn.name
    if not name.startswith(p + "_"):
        raise HarnessError(f"{header}: public function {name} does not start with the model's prefix {p}_")
    ret = fn.returns.replace(" *", "*")
    reals = (f"{p}_real_t", f"{p}_ctrl_real_t")
    if ret not in ("void", "const char*", *reals, *_INT_TYPES) and ret not in api.enums:
        raise HarnessError(f"{header}: {name} returns {ret!r}, a type the harness does not know")
    return Function(name, ret, tuple(_arg(api, a, f"{header}: {name}({a.c()})") for a in fn.args), header, fn.c())


def _arg(api: Api, a: layout.Arg, where: str) -> Arg:
    p = api.prefix
    ctype, name, const, ptr, dims = a.ctype, a.name, a.const, a.pointer, a.dims
    structs = {f"{p}_params_t": "params", f"{p}_baumgarte_t": "baumgarte", f"{p}_ctrl_config_t": "config",
               f"{p}_ctrl_state_t": "state"}
    if ctype in structs and ptr and not dims:
        if ctype not in api.structs:
            raise HarnessError(f"{where}: {ctype} is not defined in the model's headers")
        return Arg(structs[ctype], ctype, name, const)
    if ctype in (f"{p}_real_t", f"{p}_ctrl_real_t"):
        if len(dims) == 1 and not ptr:
            return Arg("real", ctype, name, const, dims[0])
        if not dims and not ptr:
            return Arg("real", ctype, name, const)
        raise HarnessError(f"{where}: a real pointer or array without one known size cannot be fuzzed safely")
    if ctype in _INT_TYPES and not ptr and not dims:
        return Arg("int", ctype, name, const)
    raise HarnessError(f"{where}: argument type {a.c()} is not one the harness knows")


def load_api(c_dir: Path, prefix: str) -> Api:
    """The API of ``<prefix>_plant.h`` and ``<prefix>_ctrl.h`` in ``c_dir``, from its manifest (checked against
    the sources by :func:`underact.codegen.manifest.load`; a mismatch is a :class:`HarnessError`)."""
    try:
        man = manifest.load(c_dir)
    except manifest.ManifestError as e:
        raise HarnessError(str(e)) from e
    api = Api(prefix)
    headers = (f"{prefix}_plant.h", f"{prefix}_ctrl.h")
    for h in headers:
        if not (c_dir / h).is_file():
            raise HarnessError(f"{c_dir / h} is missing")
    api.structs = {n: [Member(f.ctype, f.name, f.dims) for f in s.fields] for n, s in man.structs.items()
                   if man.headers[n] in headers}
    api.enums = {e.ctype for e in man.enums.values() if e.ctype and e.key.startswith("ctrl_")}
    laws = man.enums.get("ctrl_law")
    api.laws = list(dict.fromkeys(laws.values().values())) if laws is not None else []
    api.n_variants = max(int(man.constants.get(f"{api.upper}_CTRL_NVARIANTS", 1)), 1)
    api.functions = [_function(api, f, man.headers[f.name]) for f in man.functions.values()
                     if man.headers[f.name] in headers]
    if api.function("params_default") is None:
        raise HarnessError(f"{prefix}_plant.h declares no {prefix}_params_default: the harness cannot make params")
    if any(a.kind == "config" for f in api.functions for a in f.args) and api.function("ctrl_config_init") is None:
        raise HarnessError(f"{prefix}_ctrl.h declares no {prefix}_ctrl_config_init")
    return api


def discover_models(root: Path) -> list[str]:
    """The models with generated C: the folders generated/<m>/c holding <m>_plant.h."""
    return sorted(d.parent.name for d in (root / "generated").glob("*/c") if (d / f"{d.parent.name}_plant.h").is_file())


# --------------------------------------------------------------------------------------------------------------
# The C harness

_PRELUDE = r"""
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef @P@_real_t preal;
typedef @P@_ctrl_real_t creal;

static uint64_t rng_state;
static long n_calls, n_budget, n_episodes, n_refused, n_abi, n_null;
static volatile double sink_d;
static volatile long sink_l;
static double t_now;

static uint64_t rnd64(void)
{
  uint64_t z = (rng_state += UINT64_C(0x9E3779B97F4A7C15));
  z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
  z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
  return z ^ (z >> 31);
}

static double rnd_unit(void) { return (double)(rnd64() >> 11) * (1.0 / 9007199254740992.0); }
static unsigned rnd_below(unsigned n) { return n == 0u ? 0u : (unsigned)(rnd64() % n); }

static const double edge_values[] = {
  0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, NAN, -NAN, INFINITY, -INFINITY, DBL_MAX, -DBL_MAX, DBL_MIN,
  -DBL_MIN, 4.9406564584124654e-324, -4.9406564584124654e-324, FLT_MAX, -FLT_MAX, FLT_MIN, 1.4e-45, 3.5e38,
  -3.5e38, 1.0, -1.0, 3.141592653589793, -6.283185307179586, 1e6, -1e6, 1e10, 1e15, -1e15, 1e17, 1e22, -1e22,
  2147483647.5, 2147483648.0, -2147483649.0, 4294967296.0, 9.2233720368547758e18, -9.3e18, 1.8446744073709552e19,
  65504.0, 1e-8, -1e-30
};
#define N_EDGE ((unsigned)(sizeof edge_values / sizeof edge_values[0]))

static double v_edge(void) { return edge_values[rnd_below(N_EDGE)]; }
static double v_moderate(void) { return (2.0 * rnd_unit() - 1.0) * pow(10.0, 6.0 * rnd_unit() - 3.0); }
static double v_wide(void) { return ((rnd64() & 1u) ? 1.0 : -1.0) * pow(10.0, 628.0 * rnd_unit() - 320.0); }
static double v_any(void)
{
  unsigned r = rnd_below(10);
  return r < 5 ? v_moderate() : r < 7 ? v_wide() : v_edge();
}

/* double -> the real types, out-of-range values to +-Inf explicitly (no implementation-defined conversion). */
static preal to_preal(double v)
{
  const double big = sizeof(preal) < sizeof(double) ? (double)FLT_MAX : DBL_MAX;
  if (v > big) return (preal)INFINITY;
  if (v < -big) return (preal)-INFINITY;
  return (preal)v;
}
static creal to_creal(double v)
{
  const double big = sizeof(creal) < sizeof(double) ? (double)FLT_MAX : DBL_MAX;
  if (v > big) return (creal)INFINITY;
  if (v < -big) return (creal)-INFINITY;
  return (creal)v;
}

/* n values of one of five mixtures. */
static void fill(double *d, int n)
{
  unsigned mode = rnd_below(100);
  int i;
  double e;
  if (mode < 40) {
    for (i = 0; i < n; ++i) d[i] = v_moderate();
  } else if (mode < 60) {
    for (i = 0; i < n; ++i) d[i] = v_moderate();
    d[rnd_below((unsigned)n)] = v_edge();
  } else if (mode < 80) {
    for (i = 0; i < n; ++i) d[i] = v_any();
  } else if (mode < 90) {
    e = v_edge();
    for (i = 0; i < n; ++i) d[i] = e;
  } else {
    for (i = 0; i < n; ++i) d[i] = v_wide();
  }
}
static void fill_preal(preal *a, int n)
{
  double d[64];
  int i, k, m;
  for (k = 0; k < n; k += 64) {
    m = n - k < 64 ? n - k : 64;
    fill(d, m);
    for (i = 0; i < m; ++i) a[k + i] = to_preal(d[i]);
  }
}
static void fill_creal(creal *a, int n)
{
  double d[64];
  int i, k, m;
  for (k = 0; k < n; k += 64) {
    m = n - k < 64 ? n - k : 64;
    fill(d, m);
    for (i = 0; i < m; ++i) a[k + i] = to_creal(d[i]);
  }
}

/* A time argument: the running time advanced by a period, repeats, jitter, jumps, NaN, infinities, edges. */
static double v_time(double ts)
{
  unsigned r = rnd_below(1000);
  const double step = (ts > 0.0 && ts < 1.0) ? ts : 0.01;
  if (!(t_now - t_now == 0.0)) t_now = 0.0;
  if (r < 740) return t_now += step * (1.0 + 0.02 * (rnd_unit() - 0.5));
  if (r < 790) return t_now;
  if (r < 840) return t_now -= step * (0.1 + 3.0 * rnd_unit());
  if (r < 870) return t_now -= pow(10.0, 9.0 * rnd_unit() - 3.0);
  if (r < 900) return t_now += pow(10.0, 16.0 * rnd_unit() - 1.0);
  if (r < 920) return NAN;
  if (r < 935) return INFINITY;
  if (r < 950) return -INFINITY;
  if (r < 990) return v_edge();
  return t_now = 0.0;
}
static void start_time(void)
{
  unsigned r = rnd_below(100);
  t_now = r < 60 ? 0.0 : r < 85 ? 100.0 * rnd_unit() : r < 95 ? pow(10.0, 6.0 + 9.0 * rnd_unit()) : -100.0 * rnd_unit();
}
static double v_step(void)
{
  unsigned r = rnd_below(100);
  if (r < 80) return pow(10.0, -4.0 + 3.0 * rnd_unit());
  if (r < 85) return 0.0;
  return v_any();
}
static int v_int(void)
{
  unsigned r = rnd_below(10);
  if (r < 6) return (int)rnd_below(44) - 3;
  if (r == 6) return INT_MIN;
  if (r == 7) return INT_MAX;
  return (int)(int32_t)(uint32_t)rnd64();
}
/* A perturbed parameter: mostly scaled by [0.5, 1.5). */
static double v_param(double v) { return v * (0.5 + rnd_unit()); }
static double v_param_edge(double v)
{
  unsigned r = rnd_below(4);
  return r == 0 ? 0.0 : r == 1 ? -v : v_edge();
}
"""


def _flat_index(dims: tuple[int, ...]) -> str:
    return "".join(f"[rnd_below({d}u)]" for d in dims)


def harness_source(api: Api) -> str:
    """The C source of the fuzz harness of one model (``fuzz_<p>.c``); argv: SEED CALLS."""
    p = api.prefix
    out: list[str] = [f"/* Fuzz harness of {p}, generated by tests/fuzz_harness.py from {p}_plant.h and {p}_ctrl.h."
                      " */", f'#include "{p}_plant.h"', f'#include "{p}_ctrl.h"', _PRELUDE.replace("@P@", p)]
    real_of = {f"{p}_real_t": ("preal", "to_preal", "fill_preal"), f"{p}_ctrl_real_t": ("creal", "to_creal",
                                                                                       "fill_creal")}
    objs = {"params": (f"{p}_params_t", "P"), "baumgarte": (f"{p}_baumgarte_t", "BG"),
            "config": (f"{p}_ctrl_config_t", "CFG"), "state": (f"{p}_ctrl_state_t", "ST")}
    have = {k: t in api.structs for k, (t, _) in objs.items()}
    for k, (t, v) in objs.items():
        if have[k]:
            out.append(f"static {t} *{v};")
    if have["config"]:
        out.append(f"static {p}_ctrl_config_t *CFG_GOOD;\nstatic int have_good;")
    laws = api.laws or [0]
    out.append(f"static const int laws[] = {{{', '.join(str(v) for v in laws)}}};")
    out.append(f"#define N_LAWS {len(laws)}u\n#define N_VARIANTS {api.n_variants}u")
    cfg_members = api.structs.get(f"{p}_ctrl_config_t", [])
    has_ts = any(m.name == "Ts" and not m.dims for m in cfg_members)
    ts_expr = "(double)CFG->Ts" if has_ts else "0.01"
    out.append(r"""
static int v_variant(void)
{
  static const int bad[] = {-1, (int)N_VARIANTS, (int)N_VARIANTS + 1, INT_MIN, INT_MAX, 1000};
  if (rnd_below(10) < 7) return (int)rnd_below(N_VARIANTS);
  return bad[rnd_below(6)];
}
static int v_law(void)
{
  static const int bad[] = {-2, 0, 1, 2, -1, 45, 47, 43, INT_MIN, INT_MAX};
  if (rnd_below(10) < 7) return laws[rnd_below(N_LAWS)];
  return rnd_below(5) == 0 ? (int)(int32_t)(uint32_t)rnd64() : bad[rnd_below(10)];
}
""")
    # Buffers and per-function callers.
    funcs = api.functions
    if not funcs:
        raise HarnessError(f"{p}: the headers declare no function")
    out.append(f"#define N_FUNCS {len(funcs)}")
    out.append("static long counts[N_FUNCS];")
    out.append("static const char *const names[N_FUNCS] = {" + ", ".join(f'"{f.name}"' for f in funcs) + "};")
    buf_decls, buf_allocs, buf_frees = [], [], []
    callers = []
    for i, f in enumerate(funcs):
        lines = [f"/* {f.prototype} */", f"static void call_{i}(void)", "{"]
        pre, actuals = [], []
        for j, a in enumerate(f.args):
            if a.kind in objs:
                if not have[a.kind]:
                    raise HarnessError(f"{f.name}: no struct {objs[a.kind][0]}")
                actuals.append(objs[a.kind][1])
            elif a.kind == "real" and a.size is not None:
                rt, _, filler = real_of[a.ctype]
                b = f"buf_{i}_{j}"
                buf_decls.append(f"static {rt} *{b};")
                buf_allocs.append(f"  {b} = ({rt} *)malloc({a.size} * sizeof *{b});\n  if ({b} == NULL) return 9;")
                buf_frees.append(f"  free({b});")
                pre.append(f"  {filler}({b}, {a.size});")
                actuals.append(b)
            elif a.kind == "real":
                _, conv, _ = real_of[a.ctype]
                gen = f"v_time({ts_expr if have['config'] else '0.01'})" if a.name == "t" else (
                    "v_step()" if a.name in ("h", "dt") else "v_any()")
                v = f"a{j}"
                pre.append(f"  const {real_of[a.ctype][0]} {v} = {conv}({gen});")
                actuals.append(v)
            else:  # integer scalar
                gen = "v_variant()" if a.name == "variant" else "v_law()" if a.name == "law" else "v_int()"
                v = f"a{j}"
                pre.append(f"  const {a.ctype} {v} = ({a.ctype}){gen};")
                actuals.append(v)
        lines += pre
        call = f"{f.name}({', '.join(actuals)})"
        lines.append(f"  counts[{i}]++;\n  n_calls++;")
        lines += _consume(api, f, call)
        lines.append("}")
        callers.append("\n".join(lines))
    out += buf_decls
    out += callers
    weights = [3 if any(a.kind == "state" and not a.const for a in f.args) else 1 for f in funcs]
    out.append("static void (*const callers[N_FUNCS])(void) = {" + ", ".join(f"call_{i}" for i in range(len(funcs)))
               + "};")
    out.append("static const unsigned weights[N_FUNCS] = {" + ", ".join(map(str, weights)) + "};")
    out.append(f"#define W_TOTAL {sum(weights)}u")
    out.append(_episode(api, have, funcs))
    out.append(_main(api, have, objs, buf_allocs, buf_frees))
    return "\n".join(out) + "\n"


def _consume(api: Api, f: Function, call: str) -> list[str]:
    p = api.prefix
    if f.ret == "void":
        return [f"  {call};"]
    if f.ret == "const char*":
        return [f"  {{\n    const char *s = {call};\n"
                "    if (s == NULL) n_null++; else sink_l += (long)strlen(s);\n  }"]
    if f.ret in (f"{p}_real_t", f"{p}_ctrl_real_t"):
        return [f"  sink_d += (double){call};"]
    # integers and enums
    size_of = re.fullmatch(rf"{p}_(\w+)_size", f.name)
    if size_of and not f.args and f"{p}_{size_of.group(1)}_t" in api.structs:
        return [f"  if ((size_t){call} != sizeof({p}_{size_of.group(1)}_t)) n_abi++;"]
    if f.name == f"{p}_params_cache_size" and not f.args:
        cache = next((m for m in api.structs.get(f"{p}_params_t", []) if m.name == "cache"), None)
        if cache is not None and len(cache.dims) == 1:
            return [f"  {{\n    const long n = (long){call};\n    if (n < 0 || n > {cache.dims[0]}) n_abi++;\n"
                    "    sink_l += n;\n  }"]
    return [f"  sink_l += (long){call};"]


def _setter(api: Api, var: str, members: list[Member], value: str, *, skip: tuple[str, ...] = ()) -> list[str]:
    """One C statement per member: set one element of it (chosen at random) to ``value(old)``."""
    p = api.prefix
    out = []
    for m in members:
        if m.name in skip:
            continue
        lhs = f"{var}->{m.name}{_flat_index(m.dims)}"
        if m.ctype == f"{p}_real_t":
            out.append(f"{lhs} = to_preal({value.replace('OLD', f'(double){lhs}')});")
        elif m.ctype == f"{p}_ctrl_real_t":
            out.append(f"{lhs} = to_creal({value.replace('OLD', f'(double){lhs}')});")
        elif m.ctype in _INT_TYPES and not m.dims:
            gen = "v_law()" if m.name == "law" else "v_int()"
            out.append(f"{lhs} = ({m.ctype}){gen};")
    return out


def _counter_edits(api: Api) -> list[str]:
    """C lines: in an eighth of the episodes, the state's counters (its ``long`` members) set at or near their
    limits (LONG_MAX - 0..3, LONG_MIN, -1): the caller owns the struct, and a counter must neither overflow nor
    decide which samples are accepted (issue 19)."""
    longs = [m for m in api.structs.get(f"{api.prefix}_ctrl_state_t", []) if m.ctype == "long" and not m.dims]
    if not longs:
        return []
    sets = " ".join(f"ST->{m.name} = r == 0u ? LONG_MIN : r == 1u ? -1L : LONG_MAX - (long)rnd_below(4);"
                    for m in longs)
    return [f"  if (rnd_below(8) == 0) {{ const unsigned r = rnd_below(4); {sets} }}"]


def _call_named(api: Api, funcs: list[Function], suffix: str, args: str, assign: str = "") -> str:
    """A counted call of ``<p>_<suffix>`` as C statements ("" when the header has no such function)."""
    f = api.function(suffix)
    if f is None:
        return ""
    return f"counts[{funcs.index(f)}]++; n_calls++; {assign}{f.name}({args})"


def _episode(api: Api, have: dict[str, bool], funcs: list[Function]) -> str:
    p = api.prefix
    lines = ["static void episode(void)", "{", "  unsigned i, len;", "  n_episodes++;"]
    pm = [m for m in api.structs[f"{p}_params_t"] if m.name != "cache"]
    lines.append(f"  if (n_calls >= n_budget) return;\n  {_call_named(api, funcs, 'params_default', 'P')};")
    # every field scaled (an array field: one random element of it)
    lines += [f"  {s}" for s in _setter(api, "P", pm, "v_param(OLD)")]
    if pm:
        edge_cases = _setter(api, "P", pm, "v_param_edge(OLD)")
        lines.append("  if (rnd_below(4) == 0) {\n    unsigned k, n = 1u + rnd_below(2);\n    for (k = 0; k < n; ++k) {"
                     f"\n      switch (rnd_below({len(edge_cases)}u)) {{")
        lines += [f"      case {k}: {s} break;" for k, s in enumerate(edge_cases)]
        lines.append("      default: break;\n      }\n    }\n  }")
    upd_cache = _call_named(api, funcs, "params_update_cache", "P")
    upd_derived = _call_named(api, funcs, "params_update_derived", "P")
    if upd_cache or upd_derived:
        lines.append("  if (n_calls >= n_budget) return;")
        if upd_cache and upd_derived:
            lines.append(f"  if (rnd_below(5) == 0) {{ {upd_derived}; }} else {{ {upd_cache}; }}")
        else:
            lines.append(f"  {upd_cache or upd_derived};")
    if have["baumgarte"]:
        bgm = api.structs[f"{p}_baumgarte_t"]
        direct = _setter(api, "BG", bgm, "(rnd_below(4) == 0 ? v_any() : 200.0 * rnd_unit())")
        for_step = _call_named(api, funcs, "baumgarte_for_step", "to_preal(v_step()), BG")
        lines.append("  if (n_calls >= n_budget) return;")
        if for_step:
            lines.append(f"  if (rnd_below(10) < 7) {{ {for_step}; }} else {{ " + " ".join(direct) + " }")
        else:
            lines.append("  " + " ".join(direct))
    if have["config"]:
        lines.append("  {\n    const unsigned combo = (unsigned)(n_episodes % (long)(N_VARIANTS * N_LAWS));"
                     "\n    if (n_calls >= n_budget) return;")
        init = _call_named(api, funcs, "ctrl_config_init", "CFG, (int)(combo % N_VARIANTS), laws[combo / N_VARIANTS]",
                           "r = ")
        lines.append(f"    {{ int r; {init};")
        lines.append("      if (r != 0) {\n        n_refused++;\n        if (!have_good) { fprintf(stderr, "
                     f"\"{p}_ctrl_config_init refused variant %u law %d of the header\\n\", combo % N_VARIANTS, "
                     "laws[combo / N_VARIANTS]); exit(5); }\n"
                     "        memcpy(CFG, CFG_GOOD, sizeof *CFG);\n      } else {\n        memcpy(CFG_GOOD, CFG, "
                     "sizeof *CFG);\n        have_good = 1;\n      }\n    }\n  }")
        cm = api.structs[f"{p}_ctrl_config_t"]
        edits = _setter(api, "CFG", cm, "(rnd_below(5) < 3 ? v_edge() : v_any())")
        if edits:
            lines.append("  if (rnd_below(5) == 0) {\n    unsigned k, n = 1u + rnd_below(3);\n"
                         f"    for (k = 0; k < n; ++k) {{\n      switch (rnd_below({len(edits)}u)) {{")
            lines += [f"      case {k}: {s} break;" for k, s in enumerate(edits)]
            lines.append("      default: break;\n      }\n    }\n  }")
        if have["state"]:
            ci = _call_named(api, funcs, "ctrl_init", "CFG, ST")
            if ci:
                lines.append(f"  if (n_calls >= n_budget) return;\n  {ci};")
            else:
                lines.append("  memset(ST, 0, sizeof *ST);")
            lines += _counter_edits(api)
    lines.append("  start_time();")
    lines.append("  len = 1u + rnd_below(rnd_below(4) == 0 ? 400u : 60u);")
    lines.append("  for (i = 0; i < len && n_calls < n_budget; ++i) {\n    unsigned w = rnd_below(W_TOTAL), k = 0;\n"
                 "    while (w >= weights[k]) w -= weights[k++];\n    callers[k]();\n  }")
    lines.append("}")
    return "\n".join(lines)


def _main(api: Api, have: dict[str, bool], objs: dict[str, tuple[str, str]], allocs: list[str],
          frees: list[str]) -> str:
    p = api.prefix
    lines = ["int main(int argc, char **argv)", "{", "  int i;",
             "  if (argc != 3) { fprintf(stderr, \"usage: %s SEED CALLS\\n\", argv[0]); return 2; }",
             "  rng_state = (uint64_t)strtoull(argv[1], NULL, 10);", "  n_budget = strtol(argv[2], NULL, 10);"]
    for k, (t, v) in objs.items():
        if have[k]:
            lines.append(f"  {v} = ({t} *)malloc(sizeof *{v});\n  if ({v} == NULL) return 9;")
    if have["config"]:
        lines.append(f"  CFG_GOOD = ({p}_ctrl_config_t *)malloc(sizeof *CFG_GOOD);\n  if (CFG_GOOD == NULL) return 9;")
    lines += allocs
    lines.append("  (void)v_int; (void)v_law; (void)v_variant; (void)v_time; (void)v_step; (void)fill_preal;"
                 " (void)fill_creal; (void)v_param; (void)v_param_edge;")
    lines.append("  while (n_calls < n_budget) episode();")
    lines.append(f"  printf(\"{{\\\"model\\\": \\\"{p}\\\", \\\"calls\\\": %ld, \\\"episodes\\\": %ld, "
                 "\\\"config_init_refused\\\": %ld, \\\"abi_errors\\\": %ld, \\\"null_strings\\\": %ld, "
                 "\\\"real_bytes\\\": %d, \\\"ctrl_real_bytes\\\": %d, \\\"functions\\\": {\", n_calls, n_episodes, "
                 "n_refused, n_abi, n_null, (int)sizeof(preal), (int)sizeof(creal));")
    lines.append("  for (i = 0; i < N_FUNCS; ++i)\n"
                 "    printf(\"%s\\\"%s\\\": %ld\", i ? \", \" : \"\", names[i], counts[i]);")
    lines.append("  printf(\"}}\\n\");")
    lines += frees
    for k, (_, v) in objs.items():
        if have[k]:
            lines.append(f"  free({v});")
    if have["config"]:
        lines.append("  free(CFG_GOOD);")
    lines.append("  return 0;\n}")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------------------------
# Bad command lines of the simulation driver, from its header comment


@dataclass(frozen=True)
class SimCase:
    """One command line of ``<p>_sim`` (argv after the program) and what it probes."""

    label: str
    argv: tuple[str, ...]


def _usage_comment(sim_c: Path) -> str:
    text = sim_c.read_text(encoding="utf-8")
    for block in re.findall(r"/\*.*?\*/", text, re.S):
        if re.search(r"^\s*\*\s+\w+_sim\b", block, re.M):
            return "\n".join(re.sub(r"^\s*\*? ?", "", ln) for ln in block.splitlines())
    raise HarnessError(f"{sim_c.name}: no header comment with the driver's usage line")


def _choices(comment: str, key: str) -> list[str]:
    m = re.search(rf"^\s*{key}\s+(.+)$", comment, re.M)
    if m is None:
        raise HarnessError(f"the driver's header comment lists no {key}")
    text = re.split(r"\s\(default|,\s*or\s", m.group(1))[0]
    return [c.strip() for c in text.split("|") if c.strip()]


NUMERIC_BAD = ("abc", "0", "-1", "nan", "inf", "1e300", "-1e300", "1e-300", "1.5x", "")


#: stands for a scratch folder in a :class:`SimCase`'s argv (the runner substitutes it).
TMP = "@TMP@"


def sim_cases(sim_c: Path, api: Api) -> list[SimCase]:
    """Bad (and a few good) command lines for a model's driver, read from its header comment."""
    tmp = Path(TMP)
    comment = _usage_comment(sim_c)
    usage = next(ln for ln in comment.splitlines() if re.match(r"\s*\w+_sim\b", ln))
    if "KEY=VALUE" in usage:
        return _keyvalue_cases(comment, api, tmp)
    return _positional_cases(comment, tmp)


def _positional_cases(comment: str, tmp: Path) -> list[SimCase]:
    plants, laws, variants = _choices(comment, "PLANT"), _choices(comment, "LAW"), _choices(comment, "VARIANT")
    scenarios = _choices(comment, "SCENARIO")
    m = re.search(r"DISTURBANCE\s+d_1,\.\.\.,d_(\d+)", comment)
    nu = int(m.group(1)) if m else 1
    zero = ",".join(["0"] * nu)
    base = (plants[0], laws[0], variants[0], "-")
    cases = [SimCase("no arguments", ()), SimCase("too few arguments", base[:3]),
             SimCase("good run", base), SimCase("good run, last plant, law, variant, scenario",
                                                (plants[-1], laws[-1], variants[-1], "-", "1000", zero, "0", "1",
                                                 scenarios[-1])),
             SimCase("good run, CSV written", (plants[0], laws[0], variants[-1], str(tmp / "out.csv"), "100000")),
             SimCase("unwritable CSV", (*base[:3], str(tmp / "no_such_dir" / "out.csv"))),
             SimCase("unknown plant", ("half", *base[1:])), SimCase("unknown plant ''", ("", *base[1:]))]
    for law in ("45", f"{laws[0]}abc", "", "-1", "nan", "LQR" if laws[0] != "LQR" else "lqr"):
        cases.append(SimCase(f"unknown law {law!r}", (plants[0], law, *base[2:])))
    for var in ("Ts0.5", f"{variants[0]}x", "", "0", "-1"):
        cases.append(SimCase(f"unknown variant {var!r}", (*base[:2], var, "-")))
    for v in NUMERIC_BAD:
        cases.append(SimCase(f"LOG_EVERY {v!r}", (*base, v)))
    for v in ("abc", "nan", "inf", "-inf", "1e300", "-1e300", "1e-300", ",".join(["1"] * (nu + 2)), "1,,", "nan,0",
              "1x", "", "5,abc", "1 2", " 1", ",".join(["1"] * (nu + 1)), ",".join(["1"] * nu) + ",",
              " " + ",".join(["1"] * nu), ",".join(["1"] * nu)):
        cases.append(SimCase(f"DISTURBANCE {v!r}", (*base, "1000", v)))
    cases.append(SimCase("LOG_EVERY ' 5'", (*base, " 5")))
    cases.append(SimCase("SAMPLE_TIME ' 0.01'", (*base, "1000", zero, " 0.01")))
    cases.append(SimCase("an argument beyond the usage", (*base, "1000", zero, "0", "1", scenarios[0], "rk4", "x")))
    for v in (*NUMERIC_BAD, "-0", "1e9"):
        cases.append(SimCase(f"SAMPLE_TIME {v!r} ({variants[0]})", (*base, "1000", zero, v)))
    cases.append(SimCase(f"SAMPLE_TIME '0.02' ({variants[-1]})", (plants[0], laws[0], variants[-1], "-", "1000",
                                                                zero, "0.02")))
    for v in NUMERIC_BAD:
        cases.append(SimCase(f"MONITOR_EVERY {v!r}", (*base, "1000", zero, "0", v)))
    for v in ("nope", "", f"{scenarios[0]}x"):
        cases.append(SimCase(f"unknown scenario {v!r}", (*base, "1000", zero, "0", "1", v)))
    if re.search(r"^\s*INTEGRATOR\s", comment, re.M):  # the adaptive integrator's argument, when the driver has it
        for v in ("dopri5", "dopri5:1e-6", "dopri5:1e-6:1e-9", "dop853", "dop853:1e-6", "dop853:1e-6:1e-9"):
            cases.append(SimCase(f"INTEGRATOR {v!r}", (*base, "1000", zero, "0", "1", scenarios[0], v)))
        for v in ("euler", "", "dopri5:0", "dopri5:-1", "dopri5:nan", "dopri5:inf", "dopri5:1e-6:0", "dopri5:1e-6:x",
                  "dopri5:", "dopri5:1e-6:1e-9:1", "dopri51", "rk4x", "dop853:0", "dop853:nan", "dop853:1e-6:-1",
                  "dop853:", "dop8531", "dop85"):
            cases.append(SimCase(f"INTEGRATOR {v!r}", (*base, "1000", zero, "0", "1", scenarios[0], v)))
    return cases


def _keyvalue_cases(comment: str, api: Api, tmp: Path) -> list[SimCase]:
    scenarios = _choices(comment, "SCENARIO")
    lm = re.search(r"law=([\w\s|]+?)\s*\|\s*duration=", comment)
    laws = [w.strip() for w in lm.group(1).split("|")] if lm else []
    sm = re.search(r"^\s*STATE:\s*(.+)$", comment, re.M)
    states = sm.group(1).split() if sm else []
    params = [m.name for m in api.structs.get(f"{api.prefix}_params_t", []) if m.name != "cache"]
    options = [m.name for m in api.structs.get(f"{api.prefix}_ctrl_config_t", []) if not m.dims and m.name != "law"]
    sc, short = scenarios[0], "duration=1"
    cases = [SimCase("no arguments (the first scenario)", ()), SimCase("list", ("list",)),
             SimCase("good run", (sc, "-", short)), SimCase("good run, CSV written", (sc, str(tmp / "o.csv"), short)),
             SimCase("unwritable CSV", (sc, str(tmp / "no_such_dir" / "o.csv"), short)),
             SimCase("unknown scenario", ("nope",)), SimCase("unknown scenario ''", ("",)),
             SimCase("no '='", (sc, "-", "duration")), SimCase("empty key", (sc, "-", "=1")),
             SimCase("unknown key", (sc, "-", short, "foo=1"))]
    for s in scenarios[1:]:
        cases.append(SimCase(f"scenario {s}", (s, "-", short)))
    for key in ("duration", "step", "variant", "seed"):
        for v in NUMERIC_BAD:
            cases.append(SimCase(f"{key}={v!r}", (sc, "-", *(() if key == "duration" else (short,)), f"{key}={v}")))
    for v in ("FOO", "", "pump", "1"):
        cases.append(SimCase(f"law={v!r}", (sc, "-", short, f"law={v}")))
    for law in laws:
        cases.append(SimCase(f"law={law}", (sc, "-", short, f"law={law}")))
    for st in states:
        for v in ("nan", "inf", "1e300", "abc"):
            cases.append(SimCase(f"x0.{st}={v!r}", (sc, "-", short, f"x0.{st}={v}")))
    for st in states:
        for key in ("noise", "bias"):
            for v in ("nan", "-1", "1e300"):
                cases.append(SimCase(f"{key}.{st}={v!r}", (sc, "-", short, f"{key}.{st}={v}")))
    cases.append(SimCase("x0.nope", (sc, "-", short, "x0.nope=1")))
    for name in params[:2] + params[-1:]:
        for v in ("nan", "inf", "-1", "0", "1e300", "abc"):
            cases.append(SimCase(f"param.{name}={v!r}", (sc, "-", short, f"param.{name}={v}")))
    cases.append(SimCase("param.nope", (sc, "-", short, "param.nope=1")))
    for name in options:
        for v in ("nan", "0", "-1", "1e300", "1e-300", "inf") if name == "Ts" else ("nan", "1e300", "-inf"):
            cases.append(SimCase(f"opt.{name}={v!r}", (sc, "-", short, f"opt.{name}={v}")))
    cases.append(SimCase("opt.nope", (sc, "-", short, "opt.nope=1")))
    st0 = states[0] if states else "x"
    for v in ("nan:{s}:1", "1:nope:1", "1:{s}:nan", "abc", "1e300:{s}:1", "-1:{s}:1", "0.5:{s}:1e300", "1:{s}",
              "1:{s}:1:2", ":::", "0.5:{s}:inf"):
        cases.append(SimCase(f"impulse={v.format(s=st0)!r}", (sc, "-", short, f"impulse={v.format(s=st0)}")))
    law0 = laws[0] if laws else "X"
    for v in ("abc:{l}", "1:FOO", "nan:{l}", "1e300:{l}", "0.5", "-1:{l}", "0.5:{l}:1"):
        cases.append(SimCase(f"switch={v.format(l=law0)!r}", (sc, "-", short, f"switch={v.format(l=law0)}")))
    cases.append(SimCase("33 impulses", (sc, "-", short, *(f"impulse=0.{i:02d}:{st0}:0.001" for i in range(33)))))
    cases.append(SimCase("33 switches", (sc, "-", short, *(f"switch=0.{i:02d}:{law0}" for i in range(33)))))
    cases.append(SimCase("more steps than a long counts", (sc, "-", "duration=1e7", "step=1e-9", "opt.Ts=1e-9")))
    for law in laws:
        for name in options:
            cases.append(SimCase(f"law={law}, opt.{name}=1e308", (sc, "-", short, f"law={law}", f"opt.{name}=1e308")))
    cases.append(SimCase("very long value", (sc, "-", short, "x0." + "a" * 5000 + "=1")))
    cases.append(SimCase("very long impulse", (sc, "-", short, "impulse=" + "1" * 300 + ":" + st0 + ":1")))
    return cases


# --------------------------------------------------------------------------------------------------------------
# The closed-loop runner of <p>_batch.h (issue 19): <p>_sim_run, _sim_run_stream, _sim_batch and the small ones

#: The public functions of ``<p>_batch.h`` the batch harness calls (by suffix); :func:`batch_functions` checks
#: that the header declares exactly these.
BATCH_FUNCTIONS = ("sim_settings_default", "sim_run", "sim_run_stream", "sim_batch", "sim_config_gains",
                   "sim_config_set_gains", "sim_config_set_Ts", "sim_settings_size", "sim_result_size")


def batch_functions(c_dir: Path, prefix: str) -> set[str]:
    """The names of the functions ``<prefix>_batch.h`` declares (its manifest's)."""
    man = manifest.load(c_dir)
    return {f.name for f in man.header_functions(f"{prefix}_batch.h")}


_BATCH = r"""
#define NX @P@_NX
#define NU @P@_NU
#define NG @P@_SIM_NG
#define COLS @P@_SIM_TRAJ_COLS
#define RUN_STEPS 600.0 /* accepted runs are kept below this many steps, samples and rows (the call stays short) */
typedef @p@_sim_settings_t settings_t;
typedef @p@_sim_result_t result_t;

static const int laws[] = {@LAWS@};
#define N_LAWS ((unsigned)(sizeof laws / sizeof laws[0]))
enum { F_DEFAULT, F_RUN, F_STREAM, F_BATCH, F_GAINS, F_SET_GAINS, F_SET_TS, F_SSIZE, F_RSIZE, N_BFUNCS };
static const char *const bnames[N_BFUNCS] = {"@p@_sim_settings_default", "@p@_sim_run", "@p@_sim_run_stream",
  "@p@_sim_batch", "@p@_sim_config_gains", "@p@_sim_config_set_gains", "@p@_sim_config_set_Ts",
  "@p@_sim_settings_size", "@p@_sim_result_size"};
static long bcounts[N_BFUNCS];
static long n_contract, n_status[8], n_rejected_codes[16], n_runs_ok;
static char contract_first[200];

static void contract(const char *what)
{
  if (n_contract++ == 0) snprintf(contract_first, sizeof contract_first, "%s (call %ld)", what, n_calls);
}

static double v_log(double lo, double hi) { return pow(10.0, lo + (hi - lo) * rnd_unit()); }
static double v_positive_or_edge(double lo, double hi, unsigned edge_pct)
{
  return rnd_below(100) < edge_pct ? (rnd_below(2) ? v_edge() : v_any()) : v_log(lo, hi);
}

/* A parameter set: the defaults, perturbed; edges in some; the cache updated (stale in a few: STALE_CACHE). */
static void make_params(@p@_params_t *p)
{
  preal *f = (preal *)(void *)p;
  const int n = (int)(offsetof(@p@_params_t, cache) / sizeof(preal));
  int i;
  @p@_params_default(p);
  if (rnd_below(100) < 50) {
    for (i = 0; i < n; ++i) f[i] = to_preal(v_param((double)f[i]));
  }
  if (rnd_below(100) < 8) f[rnd_below((unsigned)n)] = to_preal(v_param_edge((double)f[rnd_below((unsigned)n)]));
  if (rnd_below(100) < 95) @p@_params_update_cache(p);
}

/* A config of the header's variants and laws; Ts and gains changed in some. */
static void make_config(@p@_ctrl_config_t *c)
{
  creal g[NG ? NG : 1];
  int i;
  if (@p@_ctrl_config_init(c, (int)rnd_below(@P@_CTRL_NVARIANTS), laws[rnd_below(N_LAWS)]) != 0) {
    (void)@p@_ctrl_config_init(c, 0, laws[0]);
  }
  if (rnd_below(100) < 15) {
    unsigned r = rnd_below(4);
    const double ts = r == 0 ? 0.0 : r == 1 ? v_log(-4.0, -1.0) : v_any();
    @p@_sim_config_set_Ts(c, to_creal(ts)); ++bcounts[F_SET_TS]; ++n_calls;
  }
  if (rnd_below(100) < 15) {
    @p@_sim_config_gains(c, g); ++bcounts[F_GAINS]; ++n_calls;
    for (i = 0; i < NG; ++i) g[i] = rnd_below(100) < 90 ? to_creal((double)g[i] * (0.8 + 0.4 * rnd_unit()))
                                                          : to_creal(v_any());
    @p@_sim_config_set_gains(c, g); ++bcounts[F_SET_GAINS]; ++n_calls;
  }
}

/* Settings: the default scenario's, then each field random, edge or extreme; a run that C would accept is kept
 * short (RUN_STEPS), one that it must refuse (counts past @P@_SIM_MAX_COUNT, tiny traj_dt, NaN) is left as is. */
static void make_settings(settings_t *s, const @p@_ctrl_config_t *c, long cap)
{
  int i;
  unsigned r;
  double d, h, ts = (double)c->Ts, steps, dt;
  @p@_sim_settings_default(s); ++bcounts[F_DEFAULT]; ++n_calls;
  r = rnd_below(100);
  s->integrator = r < 45 ? @P@_SIM_RK4 : r < 70 ? @P@_SIM_DOPRI5 : r < 95 ? @P@_SIM_DOP853 : v_int();
  r = rnd_below(100);
  s->plant = r < 50 ? @P@_SIM_REDUCED : r < 95 ? @P@_SIM_FULL : v_int();
  d = v_positive_or_edge(-4.0, -0.5, 8);
  h = (ts > 0.0 && ts < 1.0 && rnd_below(100) < 80) ? ts / (double)(1 + rnd_below(10))
                                                     : v_positive_or_edge(-4.5, -2.0, 8);
  if (rnd_below(100) < 3) { d = 1e7; h = 1e-9; } /* 1e16 steps: TOO_LONG */
  /* what C must refuse (more steps or samples than it counts, non-finite) stays; the rest is kept short */
  steps = d / h;
  if (steps < @P@_SIM_MAX_COUNT && !(ts > 0.0 && d / ts >= @P@_SIM_MAX_COUNT) && d - d == 0.0) {
    if (steps > RUN_STEPS) d = h * RUN_STEPS * rnd_unit();
    if (ts > 0.0 && d / ts > RUN_STEPS) d = ts * RUN_STEPS * rnd_unit();
  }
  s->duration = to_preal(d);
  s->h = to_preal(h);
  s->window = rnd_below(100) < 90 ? to_preal(d * rnd_unit()) : to_preal(v_any());
  r = rnd_below(100);
  s->monitor_dt = r < 50 ? s->h : r < 65 ? (preal)0 : r < 80 ? (preal)-1 : r < 92 ? to_preal(d / (1 + rnd_below(20)))
                                                                               : to_preal(v_edge());
  if (s->monitor_dt > 0 && (double)s->monitor_dt < 0.2 * h) s->monitor_dt = s->h; /* <= 5 checks per step */
  if (s->monitor_dt > 0 && d / (double)s->monitor_dt > RUN_STEPS && d / (double)s->monitor_dt < @P@_SIM_MAX_COUNT) {
    s->monitor_dt = to_preal(d / RUN_STEPS); /* check points kept few (past MAX_COUNT: TOO_LONG) */
  }
  r = rnd_below(100);
  dt = r < 35 ? 0.0 : r < 75 ? d / (double)(1 + rnd_below(40)) : r < 88 ? v_edge() : v_any();
  if (cap < 0 && dt > 0 && d / dt > RUN_STEPS && d / dt < @P@_SIM_MAX_COUNT) dt = d / RUN_STEPS; /* the stream */
  s->traj_dt = to_preal(dt);
  s->rtol = to_preal(v_positive_or_edge(-11.0, -2.0, 8));
  s->atol = to_preal(v_positive_or_edge(-13.0, -2.0, 8));
  r = rnd_below(100);
  s->max_steps = r < 90 ? (long)(1 + rnd_below(600)) : r < 95 ? 0 : r < 98 ? -1 : LONG_MIN;
  if (s->max_steps <= 0 && !(d < 0.01 && (ts == 0.0 || d / ts < RUN_STEPS))) s->max_steps = 600; /* not 10^7 */
  s->seed = (unsigned long)rnd64();
  if (rnd_below(100) < 20) {
    for (i = 0; i < NX; ++i) s->x0[i] = to_preal((double)s->x0[i] + 0.1 * v_moderate() * 1e-3);
  }
  if (rnd_below(100) < 5) fill_preal(s->x0, NX);
  for (i = 0; i < NU; ++i) s->dist[i] = rnd_below(100) < 80 ? (preal)0 : to_preal(rnd_below(10) ? v_moderate() * 1e-3
                                                                                               : v_edge());
  for (i = 0; i < NX; ++i) s->noise_std[i] = (ts > 0.0 && rnd_below(100) < 15) ? to_preal(v_log(-6.0, -3.0)) : (preal)0;
  if (rnd_below(100) < 3) s->noise_std[rnd_below(NX)] = to_preal(v_edge());
}

/* What every result must hold, whatever the input. */
static void check_result(const settings_t *s, const result_t *res, int rc, long cap)
{
  if (rc != res->status) contract("return value != res->status");
  if (res->status < 0 || res->status > 5) contract("status outside 0..5");
  else ++n_status[res->status];
  if ((res->status == @P@_SIM_REJECTED) != (res->reject_code != 0)) contract("reject_code inconsistent with status");
  if (res->status == @P@_SIM_REJECTED) {
    int k = res->reject_code >= 1000 ? res->reject_code - 1000 + 1 : 0;
    if (k < 0 || k > 14) contract("unknown reject code");
    else ++n_rejected_codes[k];
  }
  if (res->steps < 0 || res->rejected_steps < 0 || res->rhs_evals < 0 || res->traj_rows < 0) contract("negative count");
  if (cap >= 0 && res->traj_rows > cap) contract("traj_rows > traj_cap");
  /* RK4 runs round(duration / h) steps: t_end may pass the duration by h / 2 */
  if (res->status != @P@_SIM_REJECTED && !((double)res->t_end <= ((double)s->duration + (s->integrator == @P@_SIM_RK4
      ? 0.5 * (double)s->h : 0.0)) * (1.0 + 1e-6))) {
    contract("t_end past the duration");
  }
  if (res->status == @P@_SIM_OK) ++n_runs_ok;
}

typedef struct { long rows; double last_t; int disorder; } sink_t;
static void sink_row(void *ctx, const preal row[COLS])
{
  sink_t *k = (sink_t *)ctx;
  if (k->rows > 0 && (double)row[0] < k->last_t) k->disorder = 1;
  k->last_t = (double)row[0];
  ++k->rows;
}

static void batch_episode(void)
{
  unsigned what = rnd_below(100);
  ++n_episodes;
  if (what < 40) {          /* <p>_sim_run */
    @p@_params_t *p = (@p@_params_t *)malloc(sizeof *p);
    @p@_ctrl_config_t *c = (@p@_ctrl_config_t *)malloc(sizeof *c);
    settings_t *s = (settings_t *)malloc(sizeof *s);
    result_t *res = (result_t *)malloc(sizeof *res);
    const long cap = rnd_below(100) < 20 ? 0 : (long)rnd_below(48);
    preal *traj = cap > 0 ? (preal *)malloc((size_t)cap * COLS * sizeof *traj) : NULL;
    int rc;
    if (p == NULL || c == NULL || s == NULL || res == NULL || (cap > 0 && traj == NULL)) exit(9);
    make_params(p); make_config(c); make_settings(s, c, cap > 0 ? cap : 0);
    rc = @p@_sim_run(p, c, s, res, rnd_below(100) < 5 ? NULL : traj, cap); ++bcounts[F_RUN]; ++n_calls;
    check_result(s, res, rc, cap);
    free(traj); free(res); free(s); free(c); free(p);
  } else if (what < 65) {   /* <p>_sim_run_stream */
    @p@_params_t *p = (@p@_params_t *)malloc(sizeof *p);
    @p@_ctrl_config_t *c = (@p@_ctrl_config_t *)malloc(sizeof *c);
    settings_t *s = (settings_t *)malloc(sizeof *s);
    result_t *res = (result_t *)malloc(sizeof *res);
    sink_t k;
    int rc, with_fn = rnd_below(100) < 90;
    if (p == NULL || c == NULL || s == NULL || res == NULL) exit(9);
    k.rows = 0; k.last_t = 0.0; k.disorder = 0;
    make_params(p); make_config(c); make_settings(s, c, -1);
    rc = @p@_sim_run_stream(p, c, s, res, with_fn ? sink_row : NULL, &k); ++bcounts[F_STREAM]; ++n_calls;
    check_result(s, res, rc, -1);
    if (with_fn && res->traj_rows != k.rows) contract("stream: traj_rows != rows delivered");
    if (k.disorder) contract("stream: rows out of time order");
    free(res); free(s); free(c); free(p);
  } else if (what < 85) {   /* <p>_sim_batch */
    const long n = (long)rnd_below(4), cap = rnd_below(100) < 30 ? 0 : (long)rnd_below(24);
    @p@_params_t *p = (@p@_params_t *)malloc((size_t)(n ? n : 1) * sizeof *p);
    @p@_ctrl_config_t *c = (@p@_ctrl_config_t *)malloc((size_t)(n ? n : 1) * sizeof *c);
    settings_t *s = (settings_t *)malloc((size_t)(n ? n : 1) * sizeof *s);
    result_t *res = (result_t *)malloc((size_t)(n ? n : 1) * sizeof *res);
    preal *traj = cap > 0 && n > 0 ? (preal *)malloc((size_t)(n * cap) * COLS * sizeof *traj) : NULL;
    long i, ok, want = 0;
    if (p == NULL || c == NULL || s == NULL || res == NULL || (cap > 0 && n > 0 && traj == NULL)) exit(9);
    for (i = 0; i < n; ++i) { make_params(p + i); make_config(c + i); make_settings(s + i, c + i, cap); }
    ok = @p@_sim_batch(n, p, c, s, res, traj, cap); ++bcounts[F_BATCH]; ++n_calls;
    for (i = 0; i < n; ++i) {
      check_result(s + i, res + i, res[i].status, traj != NULL ? cap : 0);
      if (res[i].status == @P@_SIM_OK) ++want;
    }
    if (ok != want) contract("sim_batch: return value != runs with status OK");
    free(traj); free(res); free(s); free(c); free(p);
  } else {                  /* the small ones */
    @p@_ctrl_config_t *c = (@p@_ctrl_config_t *)malloc(sizeof *c);
    settings_t *s = (settings_t *)malloc(sizeof *s);
    creal *g = (creal *)malloc(sizeof(creal) * (NG ? NG : 1));
    int i;
    if (c == NULL || s == NULL || g == NULL) exit(9);
    make_config(c);
    @p@_sim_settings_default(s); ++bcounts[F_DEFAULT]; ++n_calls;
    @p@_sim_config_gains(c, g); ++bcounts[F_GAINS]; ++n_calls;
    for (i = 0; i < NG; ++i) if (rnd_below(4) == 0) g[i] = to_creal(v_any());
    @p@_sim_config_set_gains(c, g); ++bcounts[F_SET_GAINS]; ++n_calls;
    @p@_sim_config_set_Ts(c, to_creal(v_any())); ++bcounts[F_SET_TS]; ++n_calls;
    if (@p@_sim_settings_size() != sizeof(settings_t)) ++n_abi;
    if (@p@_sim_result_size() != sizeof(result_t)) ++n_abi;
    bcounts[F_SSIZE] += 1; bcounts[F_RSIZE] += 1; n_calls += 2;
    free(g); free(s); free(c);
  }
}

int main(int argc, char **argv)
{
  int i;
  if (argc != 3) { fprintf(stderr, "usage: %s SEED CALLS\n", argv[0]); return 2; }
  rng_state = (uint64_t)strtoull(argv[1], NULL, 10);
  n_budget = strtol(argv[2], NULL, 10);
  (void)v_time; (void)v_step; (void)fill_creal; (void)start_time; (void)n_refused; (void)n_null; (void)sink_d;
  (void)sink_l;
  while (n_calls < n_budget) batch_episode();
  printf("{\"model\": \"@p@\", \"calls\": %ld, \"episodes\": %ld, \"abi_errors\": %ld, \"contract_errors\": %ld, "
         "\"contract_first\": \"%s\", \"runs_ok\": %ld, \"real_bytes\": %d, \"status\": [", n_calls, n_episodes,
         n_abi, n_contract, contract_first, n_runs_ok, (int)sizeof(preal));
  for (i = 0; i < 6; ++i) printf("%s%ld", i ? ", " : "", n_status[i]);
  printf("], \"reject_codes\": {");
  for (i = 0; i < 15; ++i) printf("%s\"%d\": %ld", i ? ", " : "", i ? 999 + i : 0, n_rejected_codes[i]);
  printf("}, \"functions\": {");
  for (i = 0; i < N_BFUNCS; ++i) printf("%s\"%s\": %ld", i ? ", " : "", bnames[i], bcounts[i]);
  printf("}}\n");
  return 0;
}
"""


def batch_harness_source(api: Api) -> str:
    """The C source of the fuzz harness of one model's ``<p>_batch.h`` (``fuzz_batch_<p>.c``); argv: SEED CALLS.

    Every public function of ``<p>_batch.h`` over seeded random, edge and extreme settings (durations, steps,
    sample times, traj_dt, capacities, tolerances, max_steps, NaN and infinities), parameters and configs, every
    variant and law of the header: runs that the C must refuse (more steps or rows than it counts, non-finite
    fields) are kept as drawn, runs that it would accept are kept short. Heap arrays of exactly the size each call
    may touch (a one-element overrun is an ASan report). The summary adds the contract errors: a status outside
    the header's, a reject code that disagrees with the status, ``traj_rows`` above the capacity, a stream's row
    count or order wrong, ``t_end`` past the duration, ``<p>_sim_batch``'s count wrong.
    """
    p = api.prefix
    laws = api.laws or [0]
    head = (f"/* Fuzz harness of {p}_batch.h, generated by tests/fuzz_harness.py. */\n#include <stddef.h>\n"
            f'#include "{p}_batch.h"\n')
    body = _PRELUDE.replace("@P@", p) + _BATCH
    return head + body.replace("@P@", api.upper).replace("@p@", p).replace("@LAWS@", ", ".join(map(str, laws)))
