/* underact C runtime: the coefficients of the Dormand-Prince 8(5,3) pair (DOP853), as Hairer's dop853 and
 * SciPy's dop853_coefficients hold them, as unrolled sums over the nonzero weights in stage order; written
 * by underact.codegen.dop853.tableau_header (tests/test_runtime.py checks that this file is what it
 * writes). Do not edit by hand. k: the stages, row j at j * w. */
#ifndef UA_DOP853_TABLEAU_H
#define UA_DOP853_TABLEAU_H

/* Stage times (fractions of the step). */
static const double ua_d8_c[16] = {0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274,
  0.2816496580927726, 0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571,
  1.0, 1.0, 0.1, 0.2, 0.7777777777777778};

/* Stage st (1..15; 12: the eighth-order solution) of a step: y + h sum_j A[st][j] k[j]. */
static void ua_d8_stage(int st, int n, int w, double h, const ua_real *y, const ua_real *k, ua_real *out)
{
  int i;
  switch (st) {
  case 1:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.05260015195876773 * (double)k[i]));
    }
    break;
  case 2:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.0197250569845379 * (double)k[i]
          + 0.0591751709536137 * (double)k[w + i]));
    }
    break;
  case 3:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.02958758547680685 * (double)k[i]
          + 0.08876275643042054 * (double)k[2 * w + i]));
    }
    break;
  case 4:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.2413651341592667 * (double)k[i]
          - 0.8845494793282861 * (double)k[2 * w + i] + 0.924834003261792 * (double)k[3 * w + i]));
    }
    break;
  case 5:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.037037037037037035 * (double)k[i]
          + 0.17082860872947386 * (double)k[3 * w + i] + 0.12546768756682242 * (double)k[4 * w + i]));
    }
    break;
  case 6:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.037109375 * (double)k[i]
          + 0.17025221101954405 * (double)k[3 * w + i] + 0.06021653898045596 * (double)k[4 * w + i]
          - 0.017578125 * (double)k[5 * w + i]));
    }
    break;
  case 7:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.03709200011850479 * (double)k[i]
          + 0.17038392571223998 * (double)k[3 * w + i] + 0.10726203044637328 * (double)k[4 * w + i]
          - 0.015319437748624402 * (double)k[5 * w + i] + 0.008273789163814023 * (double)k[6 * w + i]));
    }
    break;
  case 8:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.6241109587160757 * (double)k[i]
          - 3.3608926294469414 * (double)k[3 * w + i] - 0.868219346841726 * (double)k[4 * w + i]
          + 27.59209969944671 * (double)k[5 * w + i] + 20.154067550477894 * (double)k[6 * w + i]
          - 43.48988418106996 * (double)k[7 * w + i]));
    }
    break;
  case 9:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.47766253643826434 * (double)k[i]
          - 2.4881146199716677 * (double)k[3 * w + i] - 0.590290826836843 * (double)k[4 * w + i]
          + 21.230051448181193 * (double)k[5 * w + i] + 15.279233632882423 * (double)k[6 * w + i]
          - 33.28821096898486 * (double)k[7 * w + i] - 0.020331201708508627 * (double)k[8 * w + i]));
    }
    break;
  case 10:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (-0.9371424300859873 * (double)k[i]
          + 5.186372428844064 * (double)k[3 * w + i] + 1.0914373489967295 * (double)k[4 * w + i]
          - 8.149787010746927 * (double)k[5 * w + i] - 18.52006565999696 * (double)k[6 * w + i]
          + 22.739487099350505 * (double)k[7 * w + i] + 2.4936055526796523 * (double)k[8 * w + i]
          - 3.0467644718982196 * (double)k[9 * w + i]));
    }
    break;
  case 11:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (2.273310147516538 * (double)k[i]
          - 10.53449546673725 * (double)k[3 * w + i] - 2.0008720582248625 * (double)k[4 * w + i]
          - 17.9589318631188 * (double)k[5 * w + i] + 27.94888452941996 * (double)k[6 * w + i]
          - 2.8589982771350235 * (double)k[7 * w + i] - 8.87285693353063 * (double)k[8 * w + i]
          + 12.360567175794303 * (double)k[9 * w + i] + 0.6433927460157636 * (double)k[10 * w + i]));
    }
    break;
  case 12:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.054293734116568765 * (double)k[i]
          + 4.450312892752409 * (double)k[5 * w + i] + 1.8915178993145003 * (double)k[6 * w + i]
          - 5.801203960010585 * (double)k[7 * w + i] + 0.3111643669578199 * (double)k[8 * w + i]
          - 0.1521609496625161 * (double)k[9 * w + i] + 0.20136540080403034 * (double)k[10 * w + i]
          + 0.04471061572777259 * (double)k[11 * w + i]));
    }
    break;
  case 13:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.056167502283047954 * (double)k[i]
          + 0.25350021021662483 * (double)k[6 * w + i] - 0.2462390374708025 * (double)k[7 * w + i]
          - 0.12419142326381637 * (double)k[8 * w + i] + 0.15329179827876568 * (double)k[9 * w + i]
          + 0.00820105229563469 * (double)k[10 * w + i] + 0.007567897660545699 * (double)k[11 * w + i]
          - 0.008298 * (double)k[12 * w + i]));
    }
    break;
  case 14:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (0.03183464816350214 * (double)k[i]
          + 0.028300909672366776 * (double)k[5 * w + i] + 0.053541988307438566 * (double)k[6 * w + i]
          - 0.05492374857139099 * (double)k[7 * w + i] - 0.00010834732869724932 * (double)k[10 * w + i]
          + 0.0003825710908356584 * (double)k[11 * w + i] - 0.00034046500868740456 * (double)k[12 * w + i]
          + 0.1413124436746325 * (double)k[13 * w + i]));
    }
    break;
  case 15:
    for (i = 0; i < n; ++i) {
      out[i] = (ua_real)((double)y[i] + h * (-0.42889630158379194 * (double)k[i]
          - 4.697621415361164 * (double)k[5 * w + i] + 7.683421196062599 * (double)k[6 * w + i]
          + 4.06898981839711 * (double)k[7 * w + i] + 0.3567271874552811 * (double)k[8 * w + i]
          - 0.0013990241651590145 * (double)k[12 * w + i] + 2.9475147891527724 * (double)k[13 * w + i]
          - 9.15095847217987 * (double)k[14 * w + i]));
    }
    break;
  default:
    break;
  }
}

/* The fifth- and third-order error estimates of entry i over the stages 0..12 (before the scaling). */
static void ua_d8_errors(int i, int w, const ua_real *k, double *e5, double *e3)
{
  *e5 = 0.01312004499419488 * (double)k[i] - 1.2251564463762044 * (double)k[5 * w + i]
      - 0.4957589496572502 * (double)k[6 * w + i] + 1.6643771824549864 * (double)k[7 * w + i]
      - 0.35032884874997366 * (double)k[8 * w + i] + 0.3341791187130175 * (double)k[9 * w + i]
      + 0.08192320648511571 * (double)k[10 * w + i] - 0.022355307863886294 * (double)k[11 * w + i];
  *e3 = -0.18980075407240762 * (double)k[i] + 4.450312892752409 * (double)k[5 * w + i]
      + 1.8915178993145003 * (double)k[6 * w + i] - 5.801203960010585 * (double)k[7 * w + i]
      - 0.4226823213237919 * (double)k[8 * w + i] - 0.1521609496625161 * (double)k[9 * w + i]
      + 0.20136540080403034 * (double)k[10 * w + i] + 0.02265179219836082 * (double)k[11 * w + i];
}

/* The dense output's coefficient vectors 3..6: h sum_j D[r][j] k[j] over the 16 stages. */
static void ua_d8_dense_tail(int n, int w, double h, const ua_real *k, double *F)
{
  int i;
  for (i = 0; i < n; ++i) {
    F[3 * w + i] = h * (-8.428938276109013 * (double)k[i] + 0.5667149535193777 * (double)k[5 * w + i]
        - 3.0689499459498917 * (double)k[6 * w + i] + 2.38466765651207 * (double)k[7 * w + i]
        + 2.117034582445028 * (double)k[8 * w + i] - 0.871391583777973 * (double)k[9 * w + i]
        + 2.2404374302607883 * (double)k[10 * w + i] + 0.6315787787694688 * (double)k[11 * w + i]
        - 0.08899033645133331 * (double)k[12 * w + i] + 18.148505520854727 * (double)k[13 * w + i]
        - 9.194632392478356 * (double)k[14 * w + i] - 4.436036387594894 * (double)k[15 * w + i]);
    F[4 * w + i] = h * (10.427508642579134 * (double)k[i] + 242.28349177525817 * (double)k[5 * w + i]
        + 165.20045171727028 * (double)k[6 * w + i] - 374.5467547226902 * (double)k[7 * w + i]
        - 22.113666853125306 * (double)k[8 * w + i] + 7.733432668472264 * (double)k[9 * w + i]
        - 30.674084731089398 * (double)k[10 * w + i] - 9.332130526430229 * (double)k[11 * w + i]
        + 15.697238121770845 * (double)k[12 * w + i] - 31.139403219565178 * (double)k[13 * w + i]
        - 9.35292435884448 * (double)k[14 * w + i] + 35.81684148639408 * (double)k[15 * w + i]);
    F[5 * w + i] = h * (19.985053242002433 * (double)k[i] - 387.0373087493518 * (double)k[5 * w + i]
        - 189.17813819516758 * (double)k[6 * w + i] + 527.8081592054236 * (double)k[7 * w + i]
        - 11.57390253995963 * (double)k[8 * w + i] + 6.8812326946963 * (double)k[9 * w + i]
        - 1.0006050966910838 * (double)k[10 * w + i] + 0.7777137798053443 * (double)k[11 * w + i]
        - 2.778205752353508 * (double)k[12 * w + i] - 60.19669523126412 * (double)k[13 * w + i]
        + 84.32040550667716 * (double)k[14 * w + i] + 11.99229113618279 * (double)k[15 * w + i]);
    F[6 * w + i] = h * (-25.69393346270375 * (double)k[i] - 154.18974869023643 * (double)k[5 * w + i]
        - 231.5293791760455 * (double)k[6 * w + i] + 357.6391179106141 * (double)k[7 * w + i]
        + 93.40532418362432 * (double)k[8 * w + i] - 37.45832313645163 * (double)k[9 * w + i]
        + 104.0996495089623 * (double)k[10 * w + i] + 29.8402934266605 * (double)k[11 * w + i]
        - 43.53345659001114 * (double)k[12 * w + i] + 96.32455395918828 * (double)k[13 * w + i]
        - 39.17726167561544 * (double)k[14 * w + i] - 149.72683625798564 * (double)k[15 * w + i]);
  }
}

#endif /* UA_DOP853_TABLEAU_H */
