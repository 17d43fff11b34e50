/*
 * wear_law.h - the contract between one wear law (physics, one small file in
 * fmus/laws/) and the FMI 3.0 plumbing shared by every wear FMU
 * (fmus/src/fmi3_wear.c, fmus/src/describe.c).
 *
 * A law is a pointwise rate  hdot = w(par; p, v, mu, T)  in SI units:
 *   p  contact pressure (Pa), v slip speed (m/s, sign ignored),
 *   mu friction coefficient (-), T contact temperature (K),
 *   hdot recession rate (m/s), never negative.
 */
#ifndef TRIBOSIM_WEAR_LAW_H
#define TRIBOSIM_WEAR_LAW_H

#include <stddef.h>

/* One tunable constant of the law, exposed as an FMU parameter. */
typedef struct {
    const char *name;        /* FMI variable name */
    const char *unit;        /* unit name; must be listed in wear_units */
    double start;            /* default value (the slider's, Al 6061-T6) */
    double min;              /* smallest admissible value */
    double max;              /* largest admissible value */
    const char *description; /* meaning and source */
} WearParameter;

/* Evaluate the rate at one point.  Returns 0 on success; on failure writes a
 * message (without the point index, which the caller adds) into msg and
 * returns non-zero.  The caller has checked the inputs: all finite, mu >= 0,
 * T > 0, and the parameters lie within [min, max]; p <= 0 must give
 * hdot = 0.  `floored` is set to 1 when a documented floor was applied. */
typedef int (*WearRateFn)(const double *par, double p, double v, double mu,
                          double T, double *hdot, int *floored,
                          char *msg, size_t msg_len);

typedef struct {
    const char *model_name;   /* also the model identifier and file name */
    const char *description;  /* one line: the law and its source */
    size_t n_parameters;
    const WearParameter *parameters;
    WearRateFn rate;
} WearLaw;

/* Each law file defines exactly one of these. */
extern const WearLaw WEAR_LAW;

#endif
