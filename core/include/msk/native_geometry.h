/* msk/native_geometry.h - the scaled model's exact muscle geometry and its
 * exact first and second derivatives, straight from the generic model
 * (issue 16: the networks' place taken by the geometry they were trained on).
 *
 * For generic model m, muscle i, body scale factors f (nbody x 3, the ground
 * row ignored) and pose q (ncoord), an evaluation gives what
 * msk_scale(m, f) + msk_kinematics + msk_path_length give (the same
 * ScaleTool rules: path point locations and joint offset frames scaled by
 * their bodies' factors, a CustomJoint's non-identity translation functions
 * by (axis . parent factors), moving-point functions by their body's factor
 * along their axis; couplers applied; conditional points active by the same
 * rule) and, with no finite differences,
 *   l_mt, R = -dl_mt/dq (the muscle's coordinates, m->muscle_coords as
 *   path.h lists them), dl_mt/df, dR/dq, dR/df
 * where f means the factors of the muscle's bodies (m->muscle_bodies, model
 * order, x y z each: the network's factor inputs; a ground entry, if any, has
 * zero derivatives). The path is computed over truncated second-order
 * forward-mode numbers (core/src/jet.h) along the muscle's coordinates and
 * factors, in the frame of the lowest body of its tree path (lengths do not
 * depend on the frame), through only the joints between its bodies.
 * Conditional points switch by coordinate ranges; the switches are ignored
 * in the derivatives, as in path.h. Couplers: a listed independent
 * coordinate carries its dependents' share (the total derivative, as
 * path.h's moment arms); a muscle that lists a dependent coordinate is
 * refused at creation.
 *
 * Coordinates that are not the muscle's enter at the values given in q
 * (their derivatives are not reported); a caller that wants the geometry to
 * depend on the listed coordinates only, as the networks do, passes their
 * default values there.
 *
 * Wrapping surfaces are not part of the model reader (osim.h refuses them),
 * so there are none here either. */
#ifndef MSK_NATIVE_GEOMETRY_H
#define MSK_NATIVE_GEOMETRY_H

#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Limits per muscle: coordinates, and coordinates + 3 x bodies. */
#define MSK_NATIVE_MAX_COORD 16
#define MSK_NATIVE_MAX_DIR 64

typedef struct msk_native_geometry msk_native_geometry;

/* Workspace for every muscle of m (kept by pointer: it must outlive the
 * workspace); also l_mt(1, q = 0) of each muscle for lambda. One workspace
 * per thread; no allocation after creation. NULL with err set for a muscle
 * beyond the limits above, a muscle listing a coupler's dependent
 * coordinate, or no memory. */
msk_native_geometry *msk_native_geometry_create(const msk_model *m, msk_error *err);
void msk_native_geometry_destroy(msk_native_geometry *g);

/* Sizes of muscle i's outputs: ncoord (its coordinates) and nfactor
 * (3 x its bodies). */
void msk_native_geometry_sizes(const msk_native_geometry *g, int muscle, int *ncoord, int *nfactor);

/* l_mt of muscle i at factors (nbody x 3, row 0 ignored) and q (ncoord),
 * and, when non-NULL: moment_arms R (ncoord of the muscle), dl_df (nfactor),
 * dR_dq (ncoord x ncoord, row-major: dR_c/dq_k at [c ncoord + k]) and dR_df
 * (ncoord x nfactor). The signature of msk_mlp_geometry, whose outputs these
 * replace. Only what is asked for is computed: without dR_dq and dR_df no
 * second derivatives, without dl_df and dR_df none along the factors,
 * without any output no derivatives at all (the value is the same bits). */
double msk_native_geometry_eval(msk_native_geometry *g, int muscle, const double *factors, const double *q,
                                double *moment_arms, double *dl_df, double *dR_dq, double *dR_df);

/* v_mt = -R^T qdot over the muscle's coordinates (qdot: ncoord of the
 * model) from an evaluation's R, and when non-NULL its derivatives
 * dv_dq (ncoord of the muscle) and dv_df (nfactor) from dR_dq and dR_df
 * (dv/dqdot is -R). */
double msk_native_geometry_velocity(const msk_native_geometry *g, int muscle, const double *qdot,
                                    const double *moment_arms, const double *dR_dq, const double *dR_df,
                                    double *dv_dq, double *dv_df);

/* lambda = l_mt(f, q = 0) / l_mt(1, q = 0) (predictive-simulation.md 3.2),
 * "q = 0" meaning the muscle's coordinates at 0 and the others at their
 * default values (as the networks saw them when sampled); dlambda (nfactor)
 * may be NULL. */
double msk_native_geometry_lambda(msk_native_geometry *g, int muscle, const double *factors, double *dlambda);

#ifdef __cplusplus
}
#endif
#endif
