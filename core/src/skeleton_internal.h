/* skeleton_internal.h - the compiled skeleton shared by skeleton.c and the
 * two instantiations of skeleton_pass.h (private). */
#ifndef MSK_SKELETON_INTERNAL_H
#define MSK_SKELETON_INTERNAL_H

#include <stddef.h>

#include "msk/skeleton.h"

struct msk_skeleton {
    const msk_model *m;
    msk_shape_rule rule;
    msk_skeleton_layout L;
    msk_contact_set contact;       /* spheres owned (nsphere may be 0)      */
    int height_top, height_bottom; /* humerus_r, toes_r, or -1              */
    int ndir;                      /* tangent directions: q, qdot, s        */
    /* Per joint and axis: 1 when the ScaleTool multiplies the translation
       function by (axis . s_parent) (msk_scale_translation_scales). */
    unsigned char *translation_scaled;  /* njoint x 6 */
    size_t work_value, work_tangent;    /* bytes of each pass's workspace  */
};

struct msk_skeleton_data {
    void *work_value, *work_tangent;
    double *zero;                  /* ncoord zeros (mass matrix: qdot, qddot) */
};

/* Input column of tangent direction j (q, qdot, then the factors; qddot
 * columns come from the mass matrix). */
static inline int skeleton_direction_column(const msk_skeleton *sk, int j)
{
    return j < 2 * sk->L.ncoord ? j : j + sk->L.ncoord;
}

/* skeleton_value.c (DN = 0) and skeleton_tangent.c (DN = MSK_SKELETON_CHUNK). */
size_t skeleton_work_size_value(const msk_skeleton *sk);
size_t skeleton_work_size_tangent(const msk_skeleton *sk);
/* Values into out (noutput) when out is not NULL. */
void skeleton_eval_value(const msk_skeleton *sk, void *work, const double *q, const double *qdot,
                         const double *qddot, const double *factors, double *out);
/* Derivatives along directions dir0 .. dir0 + CHUNK - 1 into their Jacobian
 * columns (jac: noutput x ninput). */
void skeleton_eval_tangent(const msk_skeleton *sk, void *work, const double *q, const double *qdot,
                           const double *qddot, const double *factors, int dir0, double *jac);
/* d tau / d qddot into columns col0 .. col0 + ncoord - 1 of the tau rows of
 * jac (row stride `stride`), after skeleton_eval_value on the same work. */
void skeleton_mass_columns(const msk_skeleton *sk, void *work, double *jac, int stride, int col0);
void skeleton_shape_body_value(const msk_model *m, msk_shape_rule rule, int b, const double s[3],
                               double *mass, double com[3], double inertia[6]);
void skeleton_contact_force_value(const msk_contact_params *p, double radius, const double c[3],
                                  const double w[3], const double v0[3], double point[3],
                                  double force[3]);

#endif
