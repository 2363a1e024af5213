/* msk/kinematics.h - per-evaluation data and forward kinematics.
 *
 * msk_data is MuJoCo's mjData: everything one evaluation writes, so that one
 * immutable model can serve many threads, each with its own msk_data. */
#ifndef MSK_KINEMATICS_H
#define MSK_KINEMATICS_H

#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct msk_data {
    int ncoord, nbody, npoint, nmuscle, nmuscle_coord, ncoupler;
    double *q;            /* ncoord, input (caller sets; msk_data_create puts
                             the defaults); kinematics overwrites each
                             coupler's dependent coordinate (model.h)       */
    double *qdot;         /* ncoord, input for velocities; the same         */
    double *coupler_slope;/* ncoupler: d q_dependent / d q_independent at q  */
    double *body_rot;     /* nbody x 9: rotation body -> ground, row-major  */
    double *body_pos;     /* nbody x 3: body origin in ground               */
    /* Motion of coordinate k as a twist at the ground origin, in ground:
       a point p fixed on a body that k moves has dp/dq_k = v_k + w_k x p.   */
    double *coord_w;      /* ncoord x 3                                     */
    double *coord_v;      /* ncoord x 3                                     */
    double *point_pos;    /* npoint x 3: path points in ground (path.h)     */
    unsigned char *point_active; /* npoint                                  */
    double *length;       /* nmuscle: l_mt                                  */
    double *moment_arm;   /* nmuscle_coord: r = -dl_mt/dq for each muscle's
                             coordinates (msk_muscle.coord_adr ..)          */
} msk_data;

msk_data *msk_data_create(const msk_model *m);
void msk_data_destroy(msk_data *d);

/* Resets q to the coordinates' default values and qdot to zero. */
void msk_data_default_pose(const msk_model *m, msk_data *d);

/* Body poses and coordinate twists from d->q, after setting every coupler's
 * dependent coordinate from its independent one (q and qdot; the constrained
 * pose, as OpenSim assembles it when the dependent coordinate has no goal). */
void msk_kinematics(const msk_model *m, msk_data *d);

/* The joints that place the given bodies in ground, parents first (in
 * m->joint_order order); joints must hold m->njoint entries. Returns the
 * count. */
int msk_kinematics_chain(const msk_model *m, int nbody, const int *bodies, int *joints);

/* Kinematics of those joints only (from msk_kinematics_chain): enough for
 * the paths on those bodies, cheaper than all joints. Other bodies keep
 * whatever poses they had. Couplers are applied as in msk_kinematics. */
void msk_kinematics_joints(const msk_model *m, msk_data *d, int njoint, const int *joints);

/* Position in ground of point p (body frame) on body b, after msk_kinematics. */
void msk_body_point(const msk_data *d, int b, const double p[3], double out[3]);

#ifdef __cplusplus
}
#endif
#endif
