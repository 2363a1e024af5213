/* msk/muscle_scaling.h - the scaling of the predictive simulations' muscles
 * (predictive-simulation.md 3.2) one muscle at a time, for users that do not
 * have a network for every muscle (msk_muscle_set needs all of them; the
 * optimizer's capacity skips a joint with an unvetted muscle instead).
 *
 *   k_mass = sum_b m_b sx sy sz / sum_b m_b   (bodies 1.., generic masses)
 *   lambda = l_mt(s, q = 0) / l_mt(1, q = 0)  (the muscle's network)
 *
 * are the formulas of msk_muscle_set_scaling (core/src/muscles.c), in the same
 * operation order; test_capacity_paper checks that both agree on every muscle.
 * The scaled parameters l_opt', l_ts', v_max', F_iso', m_mus are not
 * recomputed here: msk_muscle_point_scaled reads them from msk_muscle_point's
 * own terms, so the one implementation is core/src/muscle_point.h. */
#ifndef MSK_MUSCLE_SCALING_H
#define MSK_MUSCLE_SCALING_H

#include "msk/mlp.h"
#include "msk/model.h"
#include "msk/muscles.h"

#ifdef __cplusplus
extern "C" {
#endif

/* k_mass of the body factors (nbody x 3, row 0 ignored) of generic model m;
 * dk (3 (nbody - 1): d/d factors of bodies 1..) may be NULL. */
double msk_muscle_k_mass(const msk_model *m, const double *factors, double *dk);

/* lambda of a network whose first nin - ncoord inputs are body factors:
 * factors holds those inputs (the coordinates are taken as 0); dlambda
 * (nin - ncoord) may be NULL. */
double msk_muscle_lambda(const msk_mlp *net, const double *factors, double *dlambda);

/* The generic parameters of model muscle i with specific tension sigma (Pa)
 * and slow-twitch ratio slow_twitch (as msk_muscle_set_create sets them). */
void msk_muscle_point_params_of(const msk_model *m, int i, double sigma, double slow_twitch,
                                msk_muscle_point_params *p);

/* Scaled parameters of spec 3.2 for lambda, k_mass and volume factor c_m. */
typedef struct msk_muscle_scaled {
    double lambda;
    double l_opt, l_ts, v_max;   /* m, m, m/s                               */
    double f_iso;                /* F_iso' (N)                              */
    double volume;               /* V' = k_mass c_m V0 (m^3)                */
    double mass;                 /* 1059.7 V' (kg)                          */
} msk_muscle_scaled;

/* From msk_muscle_point's terms (at any fibre state: the parameters do not
 * depend on it); volume as the terms' mass is formed, (k_mass c_m) V0. */
void msk_muscle_point_scaled(const msk_muscle_point_params *p, double lambda, double k_mass, double c_m,
                             msk_muscle_scaled *s);

#ifdef __cplusplus
}
#endif
#endif
