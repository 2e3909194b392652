"""bench.md (and the stdout table) from a run's JSON document: one section per measurement, one row per model."""

from __future__ import annotations

from typing import Any

NOTE = ("Ops are counted from the C text (NumPy: the lambdified source), by one rule for all (`->` is no "
        "subtraction); underact's counts include the same-prefix helpers a function calls (loops once per "
        "iteration where a kind's plug-in says so), the lq_servo ctrl_step the printed law-46 sample, the "
        "reference's angles, their incremental sine and cosine and the integrator update, the oscillator's the "
        "branch of its law only. Instructions: callgrind, inclusive, per call. The baselines print model.json's "
        "explicit expressions (xc_ddot; eq. 21's λ), so they get the engine's simplifications too.")


def _f(v: float | None, spec: str = ".3g") -> str:
    return "—" if v is None else format(v, spec)


def kernel_rows(ks: list[dict[str, Any]]) -> list[str]:
    """Table rows of one model's kernel variants, with underact ÷ each."""
    by = {(k["kernel"], k["variant"]): k for k in ks}
    rows = []
    for k in ks:
        u = by[(k["kernel"], "underact")]
        ir, uir = k["instructions_per_call"], u["instructions_per_call"]
        ir_ratio = "" if ir is None or uir is None else f"; {uir / ir:.3g}"
        rows.append(f"| {k['kernel']} | {k['variant']} | {k['ns_median']:.1f} [{k['ns_min']:.1f}, "
                    f"{k['ns_max']:.1f}] | {k['ops']} ({k['add']} {k['mul']} {k['div']} {k['call']}) | "
                    f"{_f(ir, '.0f')} | {u['ns_median'] / k['ns_median']:.3g}{ir_ratio} |")
    return rows


def _kernels(doc: dict[str, Any]) -> list[str]:
    lines = []
    for name, m in doc["models"].items():
        lines += [f"## Generated code, {name} ({m['kind']}; ns per call, median [min, max])\n",
                  "| kernel | variant | ns/call | ops (+ × ÷ calls) | instructions/call "
                  "| underact ÷ this (ns; instr.) |",
                  "|---|---|---|---|---|---|", *kernel_rows(m["kernels"])]
        lines += [f"\nNot benchmarked: {k}: {why}." for k, why in sorted(m["skipped"].items())]
        lines.append("")
    return lines + [NOTE, ""]


def _closed_loop(doc: dict[str, Any]) -> list[str]:
    rows = [(n, m["closed_loop"]) for n, m in doc["models"].items() if "closed_loop" in m]
    if not rows:
        return []
    lines = ["## Closed loop: first scenario, continuous design, reduced plant, RK4 (C) against SciPy\n",
             "| model | scenario, law | T, h | C loop / monitored / process s | SciPy RK45 s (evaluations) | "
             "speed-up loop / monitored / process | floor bound | final-state max diff: C–RK45, C–DOP853, "
             "RK45–DOP853 |", "|---|---|---|---|---|---|---|---|"]
    for n, cl in rows:
        d = cl["differences"] or {}
        lines.append(
            f"| {n} | {cl['scenario']}, {cl['law']} ({cl['c_status']}) | {cl['duration_s']:g} s, {cl['step_s']:g} s | "
            f"{cl['c_loop_s']:.4f} / {cl['c_loop_monitored_s']:.4f} / {cl['c_process_s']:.4f} | "
            f"{cl['scipy_s']:.3f} ({cl['scipy_nfev']}) | {cl['speedup']:.0f}× / {cl['speedup_monitored']:.0f}× / "
            f"{cl['speedup_process']:.0f}× | {_f(cl.get('speedup_bound'), '.0f')}× | "
            f"{_f(d.get('c_vs_scipy'), '.1e')}, {_f(d.get('c_vs_tight'), '.1e')}, "
            f"{_f(d.get('scipy_vs_tight'), '.1e')} |")
    lines += ["", "The C time is the driver's stepping loop (processor time, best of the repeats; \"monitored\": "
              "contact force and residuals at every step, `underact sim`'s default); SciPy's excludes the "
              "lambdification. The floor bound is SciPy's time over four reduced-RHS calls per step at the kernel "
              "median: no RK4 driver at this step gets past it. DOP853 at rtol 1e-12 is the reference.", ""]
    return lines


def _equal_accuracy(doc: dict[str, Any]) -> list[str]:
    rows = [(n, m["equal_accuracy"]) for n, m in doc["models"].items() if "equal_accuracy" in m]
    if not rows:
        return []
    lines = ["## Closed loop at equal accuracy: final state within 1e-10 of DOP853 (rtol 1e-13)\n",
             "| model | method | setting | time s | final-state error | RHS evaluations | met |",
             "|---|---|---|---|---|---|---|"]
    for n, eq in rows:
        for r in eq["rows"]:
            lines.append(f"| {n} | {r['method']} | {r['setting']} | {r['seconds']:.4g} | {r['error']:.2g} | "
                         f"{r['rhs_evals'] if r['rhs_evals'] is not None else '–'} | {'yes' if r['met'] else 'no'} |")
    lines += ["", "Each method's first setting (cheapest first) within the target, timed best of the repeats; "
              "underact rows are the C call of `<p>_sim_batch` alone (unmonitored unless the name says "
              "monitored). Ratios: CVODES's and RK45's time over the fastest underact row that meets the target "
              "(reduced plant)."]
    lines += [f"underact's build ({n}): {eq['underact_build']['cc']} {eq['underact_build']['flags']}; fastest: "
              f"{eq['underact_fastest']}." for n, eq in rows if "underact_build" in eq]
    lines += [""]
    return lines


def _derivation(doc: dict[str, Any]) -> list[str]:
    rows = [(n, m) for n, m in doc["models"].items() if "derive" in m]
    if not rows:
        return []
    lines = ["## Derivation and pipeline (seconds, each command in a fresh interpreter)\n",
             "| model | derive CLI / engine alone (import, model) | LagrangesMethod process / in-process "
             "(form, LUsolve) | derive ÷ LagrangesMethod | synth | codegen | C build | sim |",
             "|---|---|---|---|---|---|---|---|"]
    for n, m in rows:
        d, lg, p = m["derive"], m["derive"]["lagranges"], m["pipeline_s"]
        bound = "≥ " if d["lagranges_lower_bound"] else ""
        ph = lg["phases"]
        inproc = (f"{ph['total_s']:.2f} ({ph['form_s']:.2f}, {ph['solve_s']:.2f})" if lg["finished"]
                  else "timeout")
        lines.append(f"| {n} | {d['cli_s']:.2f} / {d['engine_s']:.2f} ({d['import_s']:.2f}, {d['load_s']:.2f}) | "
                     f"{bound}{lg['total_s']:.2f} / {inproc} | {d['cli_s'] / lg['total_s']:.3g} | "
                     f"{p['synth']:.2f} | {p['codegen']:.2f} | {p['build']:.2f} | {p['sim']:.2f} |")
    return lines + ["", "The peer derives the same declaration (T, V, A(q)q̇ = 0, B·u and the dissipation) to its "
                    "explicit ODE, unsimplified (bench.lagranges).", ""]


def _ratios(doc: dict[str, Any]) -> list[str]:
    lines = ["## Ratios (underact ÷ baseline; the speed-up is baseline ÷ underact)\n",
             "| ratio | value | target | met |", "|---|---|---|---|"]
    for k, v in doc["ratios"].items():
        t = doc["targets"][k]
        tgt = "—" if t["target"] is None else f"{'≥' if t['at_least'] else '≤'} {t['target']:g}"
        lines.append(f"| {k} | {_f(v)} | {tgt} | {({True: 'yes', False: 'no', None: '—'})[t['met']]} |")
    return lines


def markdown(doc: dict[str, Any]) -> str:
    """The Markdown of a run."""
    c, v = doc["compiler"], doc["versions"]
    lines = [f"# underact benchmark\n\n{c['version']}, `{c['flags']}`; SymPy {v['sympy']}, CasADi {v['casadi']}, "
             f"NumPy {v['numpy']}, SciPy {v['scipy']}; {doc['machine']['cpu']}, nproc {doc['machine']['nproc']}"
             f"{'; tiny configuration' if doc['tiny'] else ''}.\n"]
    if doc["skipped_models"]:
        lines += ["Models not benchmarked:", *(f"- {n}: {why}" for n, why in sorted(doc["skipped_models"].items())),
                  ""]
    lines += _kernels(doc) + _closed_loop(doc) + _equal_accuracy(doc) + _derivation(doc) + _ratios(doc)
    lines.append(f"\nWhole run: {doc['seconds']:.0f} s.\n")
    return "\n".join(lines)
