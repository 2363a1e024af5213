/* msk/skeleton.h - inverse dynamics of the model tree with foot-ground
 * contact, as a function of pose, speeds, accelerations and body scale
 * factors, with exact first derivatives (predictive-simulation.md sections
 * 1-2; the authors' external function F, done natively).
 *
 * One evaluation takes q, qdot, qddot (ncoord each, model order, SI) and the
 * body factors s (nbody x 3, row 0 = ground ignored) and returns, in order,
 *   tau[ncoord]   = M(q,s) qddot + c(q,qdot,s) - g(q,s) - J^T f_contact:
 *                   the generalised forces the actuators must supply
 *                   (N m rotations, N translations), OpenSim's residual
 *                   mobility forces with gravity m->gravity;
 *   grf_r[3] grf_l[3]  sum of the contact forces on each foot (ground frame,
 *                   force of the ground on the foot), N;
 *   grm_r[3] grm_l[3]  their moment about the ground origin, sum p x F, N m;
 *   origin[nbody-1][3] body origins in ground, m (bodies 1..nbody-1);
 *   body_mass     sum of the segment masses, kg;
 *   height        1.30 (y(humerus_r) - y(toes_r)) at q = 0 (spec 1.1), m;
 *                 NaN for a model without those bodies.
 * The Jacobian is d output / d input with the inputs in the order
 *   q[ncoord] qdot[ncoord] qddot[ncoord] s[1..nbody-1][3],
 * dense, row-major (noutput x ninput).
 *
 * Shape. The factors act on the model as given (generic or already scaled)
 * through one of two maps, both with joint frames p0 o s_parent (child
 * offsets p0 o s_child), CustomJoint translation functions times
 * (axis . s_parent) (the knee), mass centres c0 o s:
 *  - MSK_SHAPE_SCALETOOL: OpenSim's ScaleTool (msk_scale: m0 |sx sy sz|,
 *    the cylinder rule for inertias). Exact but not smooth: the inertia jumps
 *    where two factors of a body become equal (the rule switches to uniform
 *    scaling there), so its factor derivatives are those of the branch in use;
 *  - MSK_SHAPE_PAPER: the predictive simulations' smooth rule (spec 1.3):
 *    m = m0 r, r = sx sy sz; root bodies (the pelvis) I = r I0 (sy sz, sx sz,
 *    sx sy), every other body I = r I0 (sy^2, sx sz, sy^2), products of
 *    inertia scaled like the ScaleTool's (0 in Hamner_modified).
 *
 * Derivatives. Forward-mode automatic differentiation over the q, qdot and s
 * directions, with the equations written once (skeleton_pass.h, compiled for
 * plain values and for tangents in chunks of MSK_SKELETON_CHUNK directions);
 * d tau / d qddot = M(q, s) from the same pass's twists (tau is linear in
 * qddot). Couplers (model.h) set their dependent coordinate from the
 * independent one, as msk_kinematics does, in q, qdot and qddot; the inputs
 * of dependent coordinates are then ignored (zero Jacobian columns) and their
 * force is that of their own mobility (OpenSim's inverse dynamics ignores
 * constraints). Ball and Free joints take Euler-angle rates as speeds, so
 * their forces are conjugate to the Euler angles, not Simbody's u.
 *
 * Like msk_data: one msk_skeleton (immutable) serves many threads, each with
 * its own msk_skeleton_data. */
#ifndef MSK_SKELETON_H
#define MSK_SKELETON_H

#include <stddef.h>

#include "msk/contact.h"
#include "msk/error.h"
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum msk_shape_rule {
    MSK_SHAPE_SCALETOOL = 0,
    MSK_SHAPE_PAPER
} msk_shape_rule;

/* "scaletool", "paper". */
int msk_shape_rule_parse(const char *name, msk_shape_rule *rule, msk_error *err);
const char *msk_shape_rule_name(msk_shape_rule rule);

/* Mass, mass centre and central inertia of body b (b > 0) of m under factors
 * s[3] by the rule; the ScaleTool's are exactly msk_scale's. */
void msk_shape_body(const msk_model *m, msk_shape_rule rule, int b, const double s[3],
                    double *mass, double com[3], double inertia[6]);

/* Tangent directions per derivative pass: 24 was the fastest of 16-64 on
 * Hamner_modified (bench_skeleton: 78 us per Jacobian against 100 at 32 and
 * 113 at 64); the pelvis's 15 directions and a hip's 9 fill one chunk. */
#define MSK_SKELETON_CHUNK 24

typedef struct msk_skeleton msk_skeleton;
typedef struct msk_skeleton_data msk_skeleton_data;

/* The dynamics of model m (kept by pointer: it must outlive the skeleton)
 * under the shape rule, with the contact set (copied; NULL or no spheres:
 * no contact). */
msk_skeleton *msk_skeleton_create(const msk_model *m, msk_shape_rule rule,
                                  const msk_contact_set *contact, msk_error *err);
void msk_skeleton_destroy(msk_skeleton *sk);

/* Sizes and where each output block starts. */
typedef struct msk_skeleton_layout {
    int ncoord, nbody;               /* the model's (nbody incl. ground)      */
    int noutput, ninput;
    int tau, grf, grm, origin, body_mass, height;   /* output offsets        */
    int q, qdot, qddot, scale;       /* input offsets                        */
} msk_skeleton_layout;
void msk_skeleton_get_layout(const msk_skeleton *sk, msk_skeleton_layout *l);

/* Name of output / input i ("hip_flexion_r.force", "grf.r.x",
 * "pelvis.origin.y", "body_mass", "height"; "hip_flexion_r",
 * "hip_flexion_r.speed", "hip_flexion_r.acceleration", "scale.femur_r.x"),
 * the column names of `optimizer dynamics`. */
void msk_skeleton_output_name(const msk_skeleton *sk, int i, char *buf, size_t size);
void msk_skeleton_input_name(const msk_skeleton *sk, int i, char *buf, size_t size);

msk_skeleton_data *msk_skeleton_data_create(const msk_skeleton *sk);
void msk_skeleton_data_destroy(msk_skeleton_data *d);

/* All outputs (layout.noutput) and, when jac is not NULL, the dense Jacobian
 * (noutput x ninput, row-major). No allocation. */
void msk_skeleton_eval(const msk_skeleton *sk, msk_skeleton_data *d, const double *q,
                       const double *qdot, const double *qddot, const double *factors,
                       double *out, double *jac);

/* Mass matrix M(q, s) (ncoord x ncoord, row-major): d tau / d qddot, so with
 * couplers the columns of dependent coordinates are 0 and an independent's
 * column carries its dependent's share. */
void msk_skeleton_mass_matrix(const msk_skeleton *sk, msk_skeleton_data *d, const double *q,
                              const double *factors, double *M);

#ifdef __cplusplus
}
#endif
#endif
