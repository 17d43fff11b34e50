/*
 * oxidational - Arrhenius (mild oxidational) wear after Quinn's theory
 * (T.F.J. Quinn, "Review of oxidational wear", Tribology International 16
 * (1983) 257-271), in the Archard-like form
 *
 *   hdot = A exp(-Q / (R T)) p |v| / H,   p > 0;   hdot = 0 otherwise,
 *
 * R = 8.314462618 J/(mol K).  Defaults: Q = 96 kJ/mol, Quinn's parabolic
 * oxidation activation energy (Fe3O4 range; no aluminium value is published
 * in that form, so this is our assumption); A = 1.2446e13 makes
 * A exp(-Q/(R 293.15 K)) = k'' mu^4.5 at mu = 0.25 (the archard_thermal
 * slider default, K = 9.77e-5); H = 931.66 MPa, the Al 6061-T6 hardness at
 * 293.15 K by Eqs. 22-23.
 */
#include <math.h>

#include "wear_law.h"

#define GAS_CONSTANT 8.314462618 /* J/(mol K) */

enum { A_ARR, Q_ACT, HARD, NPAR };

static const WearParameter PARAMETERS[NPAR] = {
    [A_ARR] = {"A", "1", 1.2446e13, 0.0, 1.0e30,
               "Arrhenius pre-factor (dimensionless here); matched to K = 9.77e-5 at 293.15 K"},
    [Q_ACT] = {"Q", "J/mol", 96.0e3, 0.0, 1.0e7,
               "activation energy of oxidation (Quinn 1983, Fe3O4 range; our assumption for Al)"},
    [HARD]  = {"H", "Pa", 931.66e6, 1.0, 1.0e12,
               "hardness (Al 6061-T6 at 293.15 K by Eqs. 22-23)"},
};

static int rate(const double *par, size_t n, const double *p, const double *v,
                const double *mu, const double *T, double *hdot, size_t *bad, size_t *floored,
                char *msg, size_t msg_len)
{
    (void)mu;
    (void)bad;
    (void)msg;
    (void)msg_len;
    const double scale = par[A_ARR] / par[HARD], q_over_r = par[Q_ACT] / GAS_CONSTANT;
    *floored = n;
    for (size_t j = 0; j < n; j++)
        hdot[j] = p[j] > 0.0 ? scale * exp(-q_over_r / T[j]) * p[j] * fabs(v[j]) : 0.0;
    return 0;
}

const WearLaw WEAR_LAW = {
    "oxidational",
    "Oxidational (Arrhenius) wear hdot = A exp(-Q/(R T)) p |v| / H (Quinn 1983)",
    NPAR, PARAMETERS, rate,
};
