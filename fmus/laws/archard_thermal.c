/*
 * archard_thermal - the paper's wear law (Eqs. 13, 22-24):
 *
 *   hdot = k' p^alpha |v|^beta / H^gamma,       p > 0   (Eq. 13)
 *   k'   = k'' mu^m                                      (Eq. 24)
 *   H    = 3 Y(T) (0.1)^(-n)                             (Eq. 22, Cahoon-Tabor)
 *   Y(T) = Y_c - Y_m tanh((T - T_c) / (2 dT0))           (Eq. 23)
 *
 * or, when H_fixed > 0, H = H_fixed (no thermal softening; the glass strip).
 *
 * Rule where Eq. 23 gives Y <= Y_floor: with Y_floor = 0 (default) the step
 * fails with fmi3Error and a message naming the point and T; with
 * Y_floor > 0 the user has opted in to the floor Y = Y_floor, which the FMU
 * logs (once per instance) instead of failing.
 *
 * Defaults: Al 6061-T6 (DESIGN.md section 3): tanh constants fitted to the
 * Aluminum Design Manual yield-vs-temperature table; n = 0.05; k'' = 0.05
 * (our assumption, K = k'' mu^4.5 ~ 1e-4 at mu = 0.25).
 */
#include <math.h>
#include <stdio.h>

#include "wear_law.h"

enum { K2, M_MU, ALPHA, BETA, GAMMA, Y_C, Y_M, T_C, DT0, N_HARD, H_FIXED, Y_FLOOR, NPAR };

static const WearParameter PARAMETERS[NPAR] = {
    [K2]      = {"k_wear", "1", 0.05, 0.0, 1.0,
                 "friction-independent wear coefficient k'' (Eq. 24); Al 6061-T6 assumed"},
    [M_MU]    = {"m_mu", "1", 4.5, 0.0, 10.0,
                 "friction exponent m of k' = k'' mu^m (Eq. 24; paper: 4.5)"},
    [ALPHA]   = {"alpha", "1", 1.0, 0.0, 5.0, "pressure exponent alpha (Eq. 13; Archard: 1)"},
    [BETA]    = {"beta", "1", 1.0, 0.0, 5.0, "speed exponent beta (Eq. 13; Archard: 1)"},
    [GAMMA]   = {"gamma", "1", 1.0, 0.0, 5.0, "hardness exponent gamma (Eq. 13; Archard: 1)"},
    [Y_C]     = {"Y_c", "Pa", 146.0e6, 0.0, 1.0e11,
                 "Eq. 23 centre yield strength Y_c; Al 6061-T6 fit to the Aluminum Design Manual"},
    [Y_M]     = {"Y_m", "Pa", 132.0e6, 0.0, 1.0e11,
                 "Eq. 23 yield strength amplitude Y_m; Al 6061-T6 fit"},
    [T_C]     = {"T_c", "K", 457.0, 0.0, 1.0e4,
                 "Eq. 23 softening temperature T_c; Al 6061-T6 fit"},
    [DT0]     = {"dT0", "K", 30.5, 1.0e-6, 1.0e4,
                 "Eq. 23 softening width Delta T_0; Al 6061-T6 fit"},
    [N_HARD]  = {"n_hard", "1", 0.05, 0.0, 1.0,
                 "strain-hardening exponent n of Eq. 22 (Al 6061-T6)"},
    [H_FIXED] = {"H_fixed", "Pa", 0.0, 0.0, 1.0e12,
                 "fixed hardness; 0 selects the softened H(T) of Eqs. 22-23 (glass: 5.5e9)"},
    [Y_FLOOR] = {"Y_floor", "Pa", 0.0, 0.0, 1.0e11,
                 "0: Y(T) <= 0 is an error; > 0: Y is floored at this value (logged)"},
};

static int rate(const double *par, double p, double v, double mu, double T,
                double *hdot, int *floored, char *msg, size_t msg_len)
{
    *floored = 0;
    if (p <= 0.0) {
        *hdot = 0.0;
        return 0;
    }
    double H = par[H_FIXED];
    if (H <= 0.0) {
        double Y = par[Y_C] - par[Y_M] * tanh((T - par[T_C]) / (2.0 * par[DT0]));
        if (Y <= par[Y_FLOOR]) {
            if (par[Y_FLOOR] <= 0.0) {
                snprintf(msg, msg_len,
                         "yield strength Y(T = %g K) = %g Pa <= 0 by Eq. 23; "
                         "set Y_floor > 0 to floor it", T, Y);
                return 1;
            }
            Y = par[Y_FLOOR];
            *floored = 1;
        }
        H = 3.0 * Y * pow(0.1, -par[N_HARD]);
    }
    double k1 = par[K2] * pow(mu, par[M_MU]);
    *hdot = k1 * pow(p, par[ALPHA]) * pow(fabs(v), par[BETA]) / pow(H, par[GAMMA]);
    return 0;
}

const WearLaw WEAR_LAW = {
    "archard_thermal",
    "Archard-family wear (Eq. 13) with k' = k'' mu^m (Eq. 24) and thermally softened "
    "hardness H = 3 Y(T) 0.1^-n (Eqs. 22-23), or a fixed hardness",
    NPAR, PARAMETERS, rate,
};
