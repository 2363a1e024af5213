/* muscle_point_internal.h - the instantiations of muscle_point.h (private). */
#ifndef MSK_MUSCLE_POINT_INTERNAL_H
#define MSK_MUSCLE_POINT_INTERNAL_H

#include "msk/muscles.h"

void muscle_point_value(const msk_muscle_point_params *p, const double *in, double *out,
                        msk_muscle_point_terms *terms);
void muscle_point_tangent(const msk_muscle_point_params *p, const double *in, double *out, double *jac);
/* The parameters of n muscles as columns: par[f * n + i] is field f (in
 * the order of msk_muscle_point_params) of muscle i. */
enum {
    MUSCLE_PAR_F_ISO, MUSCLE_PAR_L_OPT, MUSCLE_PAR_L_TS, MUSCLE_PAR_ALPHA0, MUSCLE_PAR_SIGMA,
    MUSCLE_PAR_SLOW_TWITCH, MUSCLE_PAR_VOLUME, MUSCLE_NPAR
};
/* The outputs of n muscles, vectorised across them: out[k * n + i] = output
 * k of muscle i at the inputs in[j * n + i] (j < MSK_MUSCLE_POINT_NIN). */
void muscle_point_values(int n, const double *restrict par, const double *restrict in, double *restrict out);

#endif
