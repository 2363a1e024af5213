/* muscle_set_internal.h - internals of msk_muscle_set for tests and
 * benchmarks (private). */
#ifndef MSK_MUSCLE_SET_INTERNAL_H
#define MSK_MUSCLE_SET_INTERNAL_H

#include "msk/muscles.h"

/* msk_muscle_set_eval's values (jac NULL) one muscle at a time, with libm and
 * one network at a time: the value path before it was vectorised across
 * muscles, kept as the reference for tests/test_muscle_set.c and the
 * baseline of bench/bench_muscles.c. */
void muscle_set_eval_scalar(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x, double *out);

#endif
