/* muscle_point_tangent.c - one muscle's equations with the derivatives along
 * its eight inputs (one 8-lane vector of doubles). */
#include "msk/muscles.h"
/* The preprocessor needs a number: MSK_MUSCLE_POINT_NIN is an enum. */
#define DN 8
#include "muscle_point.h"
_Static_assert(DN == MSK_MUSCLE_POINT_NIN, "one lane per local input");
#include "muscle_point_internal.h"

void muscle_point_tangent(const msk_muscle_point_params *p, const double *in, double *out, double *jac)
{
    point_terms t;
    dn o[MSK_MUSCLE_POINT_NOUT];
    point_eval(p, in, &t, o);
    for (int i = 0; i < MSK_MUSCLE_POINT_NOUT; i++) {
        out[i] = o[i].v;
        for (int j = 0; j < MSK_MUSCLE_POINT_NIN; j++) jac[i * MSK_MUSCLE_POINT_NIN + j] = o[i].t[j];
    }
}
