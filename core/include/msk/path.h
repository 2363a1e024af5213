/* msk/path.h - muscle-tendon length, analytic moment arms, lengthening velocity;
 * the same geometry for path forces (PathActuator, PathSpring, ...: model.h).
 *
 * Length is the sum of distances between consecutive active path points.
 * Moment arms r_k = -dl/dq_k by the chain rule through the joint transforms,
 * joint functions and moving-point functions; conditional switches are
 * ignored in the derivative, as OpenSim's MomentArmSolver does.
 *
 * With coordinate couplers (model.h) the moment arm is OpenSim 4.5's
 * computeMomentArm, the derivative along the constraint: about an
 * independent coordinate i, r_i = -(dl/dq_i + sum over its couplers of
 * dl/dq_d * df/dq_i); about a dependent coordinate d, r_d = r_i / (df/dq_i)
 * (the motion that moves d at unit speed moves i at 1/slope). Free
 * coordinates are unchanged. */
#ifndef MSK_PATH_H
#define MSK_PATH_H

#include "msk/kinematics.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Length and moment arms of one muscle after msk_kinematics, w.r.t. ncoord
 * given coordinates (any, in any order; zero for coordinates that do not move
 * the path, also through a coupler). Writes d->point_pos / point_active for
 * its points. */
double msk_path_length(const msk_model *m, msk_data *d, int muscle,
                       int ncoord, const int *coords, double *moment_arms);

/* The same for path force `path_force` (m->path_forces); the same code as
 * msk_path_length, so a path force on a muscle's points has its geometry. */
double msk_path_force_length(const msk_model *m, msk_data *d, int path_force,
                             int ncoord, const int *coords, double *moment_arms);

/* The moment arms OpenSim 4.x's computeMomentArm reports, from the -dl/dq
 * ones msk_path_length gave for the same ncoord coords (replaced in place).
 * They differ only for the rotation coordinates of BallJoint and FreeJoint:
 * OpenSim's speeds there are the angular velocity of M in F (Simbody's Ball
 * and Free mobilizers), so its "moment arm" is the torque per unit tension
 * about F's x, y or z axis, r_u = N^T r_q with qdot = N(q) u for the
 * body-fixed X-Y-Z angles. The networks and datasets keep -dl/dq (the
 * derivative a network's gradient is trained to), so this serves reports
 * meant to be compared with OpenSim (`sampler eval`). Needs d after
 * msk_kinematics. */
void msk_path_opensim_moment_arms(const msk_model *m, msk_data *d, int muscle, int ncoord, const int *coords,
                                  double *moment_arms);

/* 1 when path point pt is active at q (after the couplers): always, but for
 * a ConditionalPathPoint only within its range +- OpenSim's 1e-5. Shared
 * with the native geometry (native_geometry.h), which decides alike. */
int msk_path_point_active(const msk_path_point *pt, const double *q);

/* d->length and d->moment_arm for every muscle (after msk_kinematics). */
void msk_path_all(const msk_model *m, msk_data *d);

/* Kinematics then msk_path_all. */
void msk_geometry(const msk_model *m, msk_data *d);

/* v_mt = -R^T qdot for one muscle, from d->moment_arm and d->qdot. */
double msk_path_velocity(const msk_model *m, const msk_data *d, int muscle);

/* Spec 3b topology of every muscle and every path force (each kind into its
 * own lists, by the same rule): its bodies (the tree path joining its
 * points) and its coordinates: those of the tree path (and of its moving and
 * conditional points; a coupler's dependent coordinate replaced by its
 * independent one; locked coordinates left out) whose moment arm exceeds
 * 1e-4 m
 *   MSK_TOPOLOGY_RANGES: anywhere in the ranges [lo[k], hi[k]] (the default
 *     pose and 512 fixed random poses; coordinates with lo == hi stay at
 *     their default);
 *   MSK_TOPOLOGY_DEFAULT_POSE: at the default pose (the paper's rule, which
 *     drops add_mag2's hip_rotation although its arm reaches 6 mm).
 * lo/hi NULL: the default pose only. */
typedef enum msk_topology_rule { MSK_TOPOLOGY_RANGES, MSK_TOPOLOGY_DEFAULT_POSE } msk_topology_rule;
int msk_path_topology_rule(msk_model *m, msk_topology_rule rule, const double *lo, const double *hi,
                           msk_error *err);

/* The default: MSK_TOPOLOGY_RANGES over msk_plan_default_ranges. Called when
 * a model is read; scaled copies keep it. */
int msk_path_topology(msk_model *m, msk_error *err);

/* Replaces m's muscle and path force topology by that of `generic` (matched
 * by muscle, path force, coordinate and body names). Spec 3b defines the topology on the generic
 * model, so a model read from a scaled file, whose moment arms at the default
 * pose differ, adopts the generic model's lists this way. */
int msk_path_topology_copy(msk_model *m, const msk_model *generic, msk_error *err);

#ifdef __cplusplus
}
#endif
#endif
