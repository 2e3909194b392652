"""The Dormand–Prince 8(5,3) pair (DOP853) as C: its coefficients, and the stage sums unrolled over them.

The coefficients are those of Hairer's dop853 (E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary
Differential Equations I*, 2nd ed., II.5 and II.6; P. J. Prince, J. R. Dormand 1981), as SciPy's
``scipy.integrate._ivp.dop853_coefficients`` holds them, printed here once as round-trip doubles so that the
generated C does not depend on a private SciPy module. Stages 0..11 are the method's, row 12 of :data:`A` the
eighth-order solution's weights (stage 12 is f(t + h, ynew), the next step's stage 0), rows 13..15 the dense
output's three extra stages. :data:`E5` and :data:`E3` weigh stages 0..12 for the fifth- and third-order error
estimates; :data:`D` gives the dense output's coefficient vectors 3..6 over the 16 stages.

:func:`tableau_header` writes the runtime's ``codegen/runtime/ua_dop853_tableau.h``: per row the nonzero weights
and their stages only (the zero weights dropped, the sum in stage order), which is what makes a DOP853 step cost
little besides its right-hand sides.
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


def _row(weights: Sequence[float]) -> str:
    """One ``ua_d8_row_t`` initialiser: the count, indices and values of the nonzero weights, in stage order."""
    terms = [(j, float(w)) for j, w in enumerate(weights) if w != 0.0]
    if not terms:
        return "{0, {0}, {0.0}}"
    idx = ", ".join(str(j) for j, _ in terms)
    val = ", ".join(repr(w) for _, w in terms)
    return f"{{{len(terms)}, {{{idx}}}, {{{val}}}}}"


def _wrap(text: str, indent: str) -> list[str]:
    """``text`` broken at commas into lines of at most 116 columns, continuations starting with ``indent``."""
    return textwrap.wrap(text, 116, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)


def tableau_header() -> str:
    """The C header ``codegen/runtime/ua_dop853_tableau.h``: the stage times and the nonzero weights by row.

    Rows 0..15 are :data:`A` (row 12 the eighth-order solution, rows 13..15 the dense output's stages), row 16
    :data:`E5`, row 17 :data:`E3`, rows 18..21 :data:`D`. ``ua_dop853.c`` sums each row over its nonzero weights
    in stage order, the first term first (the arithmetic of the unrolled sums this table replaced).
    """
    rows = [*A, E5, E3, *D]
    lines = [
        "/* underact C runtime: the coefficients of the Dormand-Prince 8(5,3) pair (DOP853), as Hairer's dop853 and",
        " * SciPy's dop853_coefficients hold them, written by underact.codegen.dop853.tableau_header (tests/",
        " * test_runtime.py checks that this file is what it writes). Do not edit by hand. */",
        "#ifndef UA_DOP853_TABLEAU_H",
        "#define UA_DOP853_TABLEAU_H",
        "",
        "/* A row of weights over the stages: the nonzero ones only, in stage order. */",
        "typedef struct {",
        "  int n;",
        "  int j[16];",
        "  double w[16];",
        "} ua_d8_row_t;",
        "",
        "/* Stage times (fractions of the step). */",
        *_wrap("static const double ua_d8_c[16] = {" + ", ".join(repr(float(v)) for v in C) + "};", "  "),
        "",
        "/* Rows 0..15: the stages' weights (12: the solution; 13..15: dense output); 16: the fifth-order error",
        " * estimate; 17: the third-order one; 18..21: the dense output's coefficient vectors 3..6. */",
        "#define UA_D8_E5 16",
        "#define UA_D8_E3 17",
        "#define UA_D8_D 18",
        f"static const ua_d8_row_t ua_d8_rows[{len(rows)}] = {{",
    ]
    for r, weights in enumerate(rows):
        lines += _wrap(f"  {_row(weights)}{',' if r + 1 < len(rows) else ''} /* {r} */", "   ")
    lines += ["};", "", "#endif /* UA_DOP853_TABLEAU_H */", ""]
    return "\n".join(lines)
