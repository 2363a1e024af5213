/* msk/excitation.h - muscle excitations recorded in a motion: the
 * `<muscle>/activation` columns of a .mot file (the sprint motion of
 * ../shared/motions has one per Hamner_modified muscle), read through the
 * motion's C2 splines (msk/motion.h) and clamped to [0, 1]. A muscle without
 * a column (other models) takes the constant MSK_EXCITATION_DEFAULT. */
#ifndef MSK_EXCITATION_H
#define MSK_EXCITATION_H

#include "msk/model.h"
#include "msk/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Excitation of a muscle the motion has no column for. */
#define MSK_EXCITATION_DEFAULT 0.1

/* The motion's excitation column of every muscle of m into column[i] (-1
 * where it has none); returns the number without one. Unless who is NULL,
 * they are named in one warning line on stderr, "WHO: warning: N muscles
 * have no excitation in MOTION and take 0.1: a, b, ..." (MOTION: mo->name). */
int msk_excitation_columns(const msk_motion *mo, const msk_model *m, int *column, const char *who);

/* Excitation from column `column` of mo at time t (the spline value clamped
 * to [0, 1]; beyond the motion its end value), MSK_EXCITATION_DEFAULT for
 * column -1. */
double msk_excitation_eval(const msk_motion *mo, int column, double t);

#ifdef __cplusplus
}
#endif
#endif
