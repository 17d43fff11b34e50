/*
 * energy_dissipation - wear proportional to the frictional power density
 * (the energy wear approach of Fouvry et al., Wear 203-204 (1997) 393-403):
 *
 *   hdot = alpha_E mu p |v|,   p > 0;   hdot = 0 otherwise.
 *
 * alpha_E (m^3/J) is the worn volume per dissipated energy.  Default: the
 * value that matches the archard_thermal slider default at mu = 0.25 and
 * 293.15 K, alpha_E = k'' mu^4.5 / (mu H(293.15 K)) = 4.19e-13 m^3/J
 * (Al 6061-T6, our assumption like k'').
 */
#include <math.h>

#include "wear_law.h"

enum { ALPHA_E, NPAR };

static const WearParameter PARAMETERS[NPAR] = {
    [ALPHA_E] = {"alpha_E", "m3/J", 4.19e-13, 0.0, 1.0e-6,
                 "energy wear coefficient: worn volume per dissipated frictional energy "
                 "(Al 6061-T6, matched to archard_thermal at mu = 0.25, 293.15 K)"},
};

static int rate(const double *par, size_t n, const double *p, const double *v,
                const double *mu, const double *T, double *hdot, size_t *bad, size_t *floored,
                char *msg, size_t msg_len)
{
    (void)T;
    (void)bad;
    (void)msg;
    (void)msg_len;
    *floored = n;
    for (size_t j = 0; j < n; j++)
        hdot[j] = p[j] > 0.0 ? par[ALPHA_E] * mu[j] * p[j] * fabs(v[j]) : 0.0;
    return 0;
}

const WearLaw WEAR_LAW = {
    "energy_dissipation",
    "Energy-dissipation wear hdot = alpha_E mu p |v| (Fouvry et al. 1997)",
    NPAR, PARAMETERS, rate,
};
