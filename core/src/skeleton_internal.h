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
    /* The derivative pass runs in chunks of MSK_SKELETON_CHUNK directions,
       grouped per joint (its coordinates' q and qdot and its child's factors)
       in depth-first order, so that a chunk moves few bodies. */
    int nchunk;
    int *chunk_dir;                /* nchunk x CHUNK: direction per lane, -1 */
    unsigned char *chunk_flags;    /* nchunk x nbody: SKELETON_* (NULL: every
                                      body in every chunk, models with couplers) */
    unsigned char *chunk_height;   /* nchunk: the chunk can move the height  */
    /* Per body the coordinates that move it, and the independents of
       couplers whose dependent moves it: body_coords[body_coord_adr[b] ..
       body_coord_adr[b + 1]] (the mass matrix's non-zero pattern). */
    int *body_coord_adr, *body_coords;
    int nheight_joint;
    int *height_joints;            /* joints above humerus_r and toes_r      */
    /* Per joint and axis: 1 when the ScaleTool multiplies the translation
       function by (axis . s_parent) (msk_scale_translation_scales). */
    unsigned char *translation_scaled;  /* njoint x 6 */
    size_t work_value, work_tangent;    /* bytes of each pass's workspace  */
};

/* What a derivative chunk does with a body: FORWARD, its pose and motion
 * depend on the chunk's directions (so do its descendants'); TOUCHED, it or
 * a descendant is FORWARD (its subtree wrench has tangents); BOUNDARY, not
 * FORWARD but a child is (its pose and motion are taken as values). */
enum { SKELETON_FORWARD = 1, SKELETON_TOUCHED = 2, SKELETON_BOUNDARY = 4 };

static inline int skeleton_flags(const unsigned char *flags, int b)
{
    return flags ? flags[b] : SKELETON_FORWARD | SKELETON_TOUCHED;
}

/* The height of the last factors the value pass saw (it depends on them
 * alone; collocation points of one body share them). */
typedef struct skeleton_height_cache {
    int valid;
    double height;
    double *factors;               /* nbody x 3                             */
} skeleton_height_cache;

struct msk_skeleton_data {
    skeleton_height_cache height;
    void *work_value, *work_tangent;
    double *zero;                  /* ncoord zeros (mass matrix: qdot, qddot) */
    void *mass_scratch;            /* composite inertias                    */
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
void skeleton_eval_value(const msk_skeleton *sk, void *work, skeleton_height_cache *cache, const double *q,
                         const double *qdot, const double *qddot, const double *factors, double *out);
/* Derivatives along the directions of chunk `chunk` into their Jacobian
 * columns (jac: noutput x ninput), after skeleton_eval_value on value_work
 * with the same inputs (bodies the chunk does not move take its values). */
void skeleton_eval_tangent(const msk_skeleton *sk, void *work, const void *value_work, const double *q,
                           const double *qdot, const double *qddot, const double *factors, int chunk,
                           double *jac);
/* d tau / d qddot into columns col0 .. col0 + ncoord - 1 of the tau rows of
 * jac (row stride `stride`), after skeleton_eval_value on the same work. */
void skeleton_mass_columns(const msk_skeleton *sk, void *work, void *scratch, double *jac, int stride, int col0);
/* Bytes of the scratch space skeleton_mass_columns needs. */
size_t skeleton_mass_scratch_size(const msk_skeleton *sk);
void skeleton_shape_body_value(const msk_model *m, msk_shape_rule rule, int b, const double s[3],
                               double *mass, double com[3], double inertia[6]);
void skeleton_contact_force_value(const msk_contact_params *p, double radius, const double c[3],
                                  const double w[3], const double v0[3], double point[3],
                                  double force[3]);

#endif
