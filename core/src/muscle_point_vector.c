/* muscle_point_vector.c - the equations of muscle_point.h for the values of
 * many muscles at once: one vectorised loop over the muscles, each lane one
 * muscle, with vector_math.h's exp, log, sin, cos and tanh in place of
 * libm's calls (which would keep the loop scalar). The value path of
 * msk_muscle_set_eval; it agrees with muscle_point_value to a few ulp of
 * each elementary function (tests/test_muscle_set.c). Compiled with
 * MSK_VECTOR_MATH_FLAGS (core/CMakeLists.txt).
 *
 * Everything is in columns (one array per parameter, input and output):
 * the vectoriser loads and stores whole vectors of them, where a struct per
 * muscle (7 doubles) or interleaved outputs (5) are access groups it does
 * not vectorise. `ivdep`, not `omp simd`: omp simd turns the per-muscle
 * structs of muscle_point.h into per-lane arrays whose struct copies it then
 * cannot vectorise. */
#define DN 0
#define DN_VECTOR_MATH
#include "muscle_point.h"
#include "muscle_point_internal.h"

void muscle_point_values(int n, const double *restrict par, const double *restrict in, double *restrict out)
{
#pragma GCC ivdep
    for (int i = 0; i < n; i++) {
        msk_muscle_point_params p = {par[MUSCLE_PAR_F_ISO * n + i],  par[MUSCLE_PAR_L_OPT * n + i],
                                     par[MUSCLE_PAR_L_TS * n + i],   par[MUSCLE_PAR_ALPHA0 * n + i],
                                     par[MUSCLE_PAR_SIGMA * n + i],  par[MUSCLE_PAR_SLOW_TWITCH * n + i],
                                     par[MUSCLE_PAR_VOLUME * n + i]};
        double x[MSK_MUSCLE_POINT_NIN];
        for (int k = 0; k < MSK_MUSCLE_POINT_NIN; k++) x[k] = in[k * n + i];
        point_terms t;
        dn o[MSK_MUSCLE_POINT_NOUT];
        point_eval(&p, x, &t, o);
        for (int k = 0; k < MSK_MUSCLE_POINT_NOUT; k++) out[k * n + i] = o[k].v;
    }
}
