"""The Dormand–Prince 8(5,3) pair (DOP853) as C: its coefficients, and the stage sums unrolled over them.

The coefficients are those of Hairer's dop853 (E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary
Differential Equations I*, 2nd ed., II.5 and II.6; P. J. Prince, J. R. Dormand 1981), as SciPy's
``scipy.integrate._ivp.dop853_coefficients`` holds them, printed here once as round-trip doubles so that the
generated C does not depend on a private SciPy module. Stages 0..11 are the method's, row 12 of :data:`A` the
eighth-order solution's weights (stage 12 is f(t + h, ynew), the next step's stage 0), rows 13..15 the dense
output's three extra stages. :data:`E5` and :data:`E3` weigh stages 0..12 for the fifth- and third-order error
estimates; :data:`D` gives the dense output's coefficient vectors 3..6 over the 16 stages.

:func:`tableau_header` writes the runtime's ``codegen/runtime/ua_dop853_tableau.h``: one loop per stage over the
state's entries with the stage's nonzero weights as literals (the zero weights dropped, the sum in stage order),
which is what makes a DOP853 step cost little besides its right-hand sides.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

#: Stage times (fractions of the step).
C: tuple[float, ...] = (
    0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726, 0.3333333333333333,
    0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571, 1.0, 1.0, 0.1, 0.2, 0.7777777777777778,
)
#: Stage weights, row s over stages 0..s-1 (row 12: the solution).
A: tuple[tuple[float, ...], ...] = (
    (),
    (0.05260015195876773,),
    (0.0197250569845379, 0.0591751709536137),
    (0.02958758547680685, 0.0, 0.08876275643042054),
    (0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792),
    (0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242),
    (0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125),
    (
        0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402,
        0.008273789163814023,
    ),
    (
        0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671,
        20.154067550477894, -43.48988418106996,
    ),
    (
        0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193,
        15.279233632882423, -33.28821096898486, -0.020331201708508627,
    ),
    (
        -0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927,
        -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196,
    ),
    (
        2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188,
        27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636,
    ),
    (
        0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585,
        0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259,
    ),
    (
        0.056167502283047954, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25350021021662483, -0.2462390374708025,
        -0.12419142326381637, 0.15329179827876568, 0.00820105229563469, 0.007567897660545699, -0.008298,
    ),
    (
        0.03183464816350214, 0.0, 0.0, 0.0, 0.0, 0.028300909672366776, 0.053541988307438566,
        -0.05492374857139099, 0.0, 0.0, -0.00010834732869724932, 0.0003825710908356584,
        -0.00034046500868740456, 0.1413124436746325,
    ),
    (
        -0.42889630158379194, 0.0, 0.0, 0.0, 0.0, -4.697621415361164, 7.683421196062599, 4.06898981839711,
        0.3567271874552811, 0.0, 0.0, 0.0, -0.0013990241651590145, 2.9475147891527724, -9.15095847217987,
    ),
)
#: Fifth-order error estimate over stages 0..12.
E5: tuple[float, ...] = (
    0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864,
    -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0,
)
#: Third-order error estimate over stages 0..12.
E3: tuple[float, ...] = (
    -0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585,
    -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0,
)
#: Dense output: coefficient vectors 3..6 are h sum_j D[r][j] k_j over the 16 stages.
D: tuple[tuple[float, ...], ...] = (
    (
        -8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777, -3.0689499459498917, 2.38466765651207,
        2.117034582445028, -0.871391583777973, 2.2404374302607883, 0.6315787787694688, -0.08899033645133331,
        18.148505520854727, -9.194632392478356, -4.436036387594894,
    ),
    (
        10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028, -374.5467547226902,
        -22.113666853125306, 7.733432668472264, -30.674084731089398, -9.332130526430229, 15.697238121770845,
        -31.139403219565178, -9.35292435884448, 35.81684148639408,
    ),
    (
        19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518, -189.17813819516758, 527.8081592054236,
        -11.57390253995963, 6.8812326946963, -1.0006050966910838, 0.7777137798053443, -2.778205752353508,
        -60.19669523126412, 84.32040550667716, 11.99229113618279,
    ),
    (
        -25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643, -231.5293791760455, 357.6391179106141,
        93.40532418362432, -37.45832313645163, 104.0996495089623, 29.8402934266605, -43.53345659001114,
        96.32455395918828, -39.17726167561544, -149.72683625798564,
    ),
)


def _sum(weights: Sequence[float], lead: str, indent: str) -> str:
    """``lead`` then ``w0 * (double)k[i] + w3 * (double)k[3 * w + i] ...`` over the nonzero weights, in stage order.

    ``k`` is the runtime's flat stage array (row j at ``j * w``). Continued on lines that start with ``indent``; no
    line (with the closing ``));``) longer than 116 columns.
    """
    terms = [(j, wt) for j, wt in enumerate(weights) if wt != 0.0]
    out, line = [], lead
    for n, (j, wt) in enumerate(terms):
        lit = repr(abs(float(wt)))
        sign = ("-" if wt < 0 else "") if n == 0 else (" - " if wt < 0 else " + ")
        row = "i" if j == 0 else ("w + i" if j == 1 else f"{j} * w + i")
        piece = f"{sign}{lit} * (double)k[{row}]"
        if len(line) + len(piece) + 3 > 116 and line.strip() != lead.strip():
            out.append(line)
            line = indent + piece.lstrip()
        else:
            line += piece
    out.append(line)
    return "\n".join(out)


def _wrap(text: str, indent: str) -> list[str]:
    """``text`` broken at commas into lines of at most 116 columns, continuations starting with ``indent``."""
    return textwrap.wrap(text, 116, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)


def tableau_header() -> str:
    """The C header ``codegen/runtime/ua_dop853_tableau.h``: the stage times and the stage sums, unrolled.

    ``ua_d8_stage`` (stages 1..15: :data:`A`; 12 the eighth-order solution, 13..15 the dense output's),
    ``ua_d8_errors`` (:data:`E5`, :data:`E3`) and ``ua_d8_dense_tail`` (:data:`D`): one loop per stage over the
    state's entries with the stage's nonzero weights as literals, in stage order.
    """
    cases = []
    for st in range(1, 16):
        stage = _sum(A[st], "      out[i] = (ua_real)((double)y[i] + h * (", "          ") + "));"
        cases += [f"  case {st}:", "    for (i = 0; i < n; ++i) {", stage, "    }", "    break;"]
    dense = [_sum(D[r], f"    F[{3 + r} * w + i] = h * (", "        ") + ");" for r in range(4)]
    lines = [
        "/* underact C runtime: the coefficients of the Dormand-Prince 8(5,3) pair (DOP853), as Hairer's dop853 and",
        " * SciPy's dop853_coefficients hold them, as unrolled sums over the nonzero weights in stage order; written",
        " * by underact.codegen.dop853.tableau_header (tests/test_runtime.py checks that this file is what it",
        " * writes). Do not edit by hand. k: the stages, row j at j * w. */",
        "#ifndef UA_DOP853_TABLEAU_H",
        "#define UA_DOP853_TABLEAU_H",
        "",
        "/* Stage times (fractions of the step). */",
        *_wrap("static const double ua_d8_c[16] = {" + ", ".join(repr(float(v)) for v in C) + "};", "  "),
        "",
        "/* Stage st (1..15; 12: the eighth-order solution) of a step: y + h sum_j A[st][j] k[j]. */",
        "static void ua_d8_stage(int st, int n, int w, double h, const ua_real *y, const ua_real *k, ua_real *out)",
        "{",
        "  int i;",
        "  switch (st) {",
        *cases,
        "  default:",
        "    break;",
        "  }",
        "}",
        "",
        "/* The fifth- and third-order error estimates of entry i over the stages 0..12 (before the scaling). */",
        "static void ua_d8_errors(int i, int w, const ua_real *k, double *e5, double *e3)",
        "{",
        _sum(E5, "  *e5 = ", "      ") + ";",
        _sum(E3, "  *e3 = ", "      ") + ";",
        "}",
        "",
        "/* The dense output's coefficient vectors 3..6: h sum_j D[r][j] k[j] over the 16 stages. */",
        "static void ua_d8_dense_tail(int n, int w, double h, const ua_real *k, double *F)",
        "{",
        "  int i;",
        "  for (i = 0; i < n; ++i) {",
        *dense,
        "  }",
        "}",
        "",
        "#endif /* UA_DOP853_TABLEAU_H */",
        "",
    ]
    return "\n".join(lines)
