/* simbody_shim.h - the model as a Simbody multibody system (C API).
 *
 * A thin extern "C" layer over Simbody 3.7 (simbody_shim.cpp): the validator
 * uses it to check the core kinematics against an independent multibody code
 * and for forward dynamics. No Simbody type or C++ exception crosses this
 * interface; every failure comes back as MSK_FAIL with an msk_error message.
 *
 * Mapping (one MobilizedBody per joint, in m->joint_order):
 *  - a joint without coordinates (WeldJoint, or a CustomJoint whose axes have
 *    none) is a MobilizedBody::Weld at X_PF * X_FM(constants);
 *  - a joint that is exactly "rotation about z of F by its coordinate" (the
 *    PinJoint: axis 1 = z, LinearFunction(1, 0), scale 1, all other axes
 *    constant 0) is a MobilizedBody::Pin;
 *  - every other joint is a MobilizedBody::FunctionBased with the joint's
 *    coordinates as its q's, its six transform axes and SimTK::Function
 *    objects that call msk_function_eval2 (value, first and second
 *    derivative, multiplier scale included). The q's are in the joint's
 *    coordinate order unless Simbody 3.7's velocity-product terms (its Hdot
 *    assumes rotation 1 is driven by q0, ...; see hdot_exact in the .cpp) need
 *    another order, which is then searched for (a joint with none is
 *    refused); Hamner_modified keeps the joint order everywhere. Axes that
 *    carry no motion (no coordinate, constant 0) and are parallel to another
 *    are replaced by independent ones, as Simbody requires.
 * For all of these qdot = u and each model coordinate k is exactly one
 * mobility, so the generalised force of coordinate k is the mobility force of
 * that mobility: N m for rotational, N for translational coordinates.
 * Mass properties are the model's mass, mass centre and central inertia
 * (shifted to the body origin for Simbody), with one exception: Debian's
 * Simbody 3.7 keeps its argument checks (in the library too) and refuses a
 * central inertia whose principal moments violate the triangle inequality,
 * which OpenSim's Release builds accept; Hamner_modified's toes have 0.0001
 * 0.0002 0.001. Such an inertia is replaced by the nearest physical one
 * (Frobenius norm: same principal axes, each principal moment moved by a third
 * of the excess so that the largest = the sum of the other two; the toes get
 * 0.000333 0.000433 0.000767); msk_simbody_body_inertia tells which and what.
 * Gravity is m->gravity. */
#ifndef MSK_SIMBODY_SHIM_H
#define MSK_SIMBODY_SHIM_H

#include "msk/error.h"
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One system with one Simbody State: not for two threads at once (create one
 * per thread; the model is copied, so they share nothing). */
typedef struct msk_simbody msk_simbody;

/* Multibody system equivalent to the model (which is copied: the caller may
 * destroy it afterwards). fix_pelvis != 0 replaces every joint whose parent is
 * ground by a weld at the pose given by q_fixed (ncoord entries; only the
 * values of that joint's coordinates are used; q_fixed may be NULL for the
 * coordinates' default values). NULL on failure. */
msk_simbody *msk_simbody_create(const msk_model *m, int fix_pelvis,
                                const double *q_fixed, msk_error *err);
void msk_simbody_destroy(msk_simbody *s);

/* Number of mobilities (free coordinates) of the system: ncoord minus the
 * coordinates of welded joints. */
int msk_simbody_num_mobilities(const msk_simbody *s);

/* Central inertia (Ixx Iyy Izz Ixy Ixz Iyz, about the mass centre in the
 * body frame) that the system uses for body `body`. Returns 1 when it differs
 * from the model's (made physical, see above), 0 when it is the model's
 * (bitwise), -1 for a bad index. */
int msk_simbody_body_inertia(const msk_simbody *s, int body, double inertia[6]);

/* Body poses in ground for the model's coordinates q (ncoord; entries of a
 * welded joint ignored): body_pos nbody x 3 (body origin), body_rot nbody x 9
 * row-major rotation body -> ground (body 0 = ground), as msk_kinematics
 * stores them in msk_data. */
int msk_simbody_body_poses(msk_simbody *s, const double *q, double *body_pos,
                           double *body_rot, msk_error *err);

/* Forward dynamics: qddot (ncoord; 0 for welded coordinates) from q, qdot and
 * generalised forces tau (ncoord, in the model's coordinate order: N m for
 * rotations, N for translations; tau may be NULL for none), plus gravity. */
int msk_simbody_accelerations(msk_simbody *s, const double *q,
                              const double *qdot, const double *tau,
                              double *qddot, msk_error *err);

/* Inverse dynamics, the independent oracle for the native code: the
 * generalised forces tau (ncoord, coordinate order, N m / N; 0 for welded
 * coordinates) that produce qddot at q, qdot with gravity acting and nothing
 * else (no constraints): tau = M(q) qddot + C(q, qdot) - G(q), Simbody's
 * calcResidualForceIgnoringConstraints with the gravity element's body
 * forces. Entries of welded coordinates are ignored in q, qdot and qddot.
 * msk_simbody_accelerations(q, qdot, tau) gives qddot back. */
int msk_simbody_inverse_dynamics(msk_simbody *s, const double *q,
                                 const double *qdot, const double *qddot,
                                 double *tau, msk_error *err);

/* Mass matrix at q (Simbody's calcM): M ncoord x ncoord, row-major, in the
 * model's coordinate order; rows and columns of welded coordinates 0 (q's
 * entries for them ignored). Symmetric positive definite on the free
 * coordinates.
 * Both functions use the shim's inertias (msk_simbody_body_inertia), not the
 * model's where those were made physical (Hamner's toes), so a code using
 * the model's inertias differs by those bodies' share; masses and mass
 * centres are the model's. */
int msk_simbody_mass_matrix(msk_simbody *s, const double *q, double *M,
                            msk_error *err);

#ifdef __cplusplus
}
#endif
#endif
