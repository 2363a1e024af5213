/* msk/scale.h - OpenSim 4.3 ScaleTool (manual factors, preserve mass
 * distribution off), spec section 4. */
#ifndef MSK_SCALE_H
#define MSK_SCALE_H

#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Scaled copy of `model`. factors: nbody x 3 (row 0, ground, is ignored).
 * target_mass > 0 rescales all masses and inertias so the total is that mass
 * (ScaleTool's subject mass); <= 0 keeps the segment masses m0*|sx sy sz|.
 * l_opt and l_ts are multiplied by l_mt(scaled, q0) / l_mt(model, q0). */
msk_model *msk_scale(const msk_model *model, const double *factors,
                     double target_mass, msk_error *err);

/* 1 when the ScaleTool multiplies translation axis `axis` (3..5) of joint jt
 * by (axis . s_parent): a CustomJoint's translation functions that are not
 * the identity LinearFunction(1, 0), on a joint whose parent is not ground. */
int msk_scale_translation_scales(const msk_model *m, const msk_joint *jt, int axis);

/* Factors from a `body x y z` table (header row; bodies not listed keep 1).
 * factors: nbody x 3, filled with 1 first. */
int msk_scale_read_tsv(const msk_model *model, const char *path,
                       double *factors, msk_error *err);

#ifdef __cplusplus
}
#endif
#endif
