/* muscle_point_internal.h - the two instantiations of muscle_point.h (private). */
#ifndef MSK_MUSCLE_POINT_INTERNAL_H
#define MSK_MUSCLE_POINT_INTERNAL_H

#include "msk/muscles.h"

void muscle_point_value(const msk_muscle_point_params *p, const double *in, double *out,
                        msk_muscle_point_terms *terms);
void muscle_point_tangent(const msk_muscle_point_params *p, const double *in, double *out, double *jac);

#endif
