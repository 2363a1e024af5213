/* kinematics.c - body poses and coordinate twists from q.
 *
 * X_G,child = X_G,parent * X_PF * X_FM(q) * inverse(X_BM); for a CustomJoint
 * X_FM is three successive body-fixed rotations about its axes by the values
 * of their functions, and a translation sum f_i a_i expressed in F (Simbody's
 * FunctionBased mobilizer). The other joint types (Pin, Weld, Universal,
 * Slider, Planar, Ball, Gimbal, Free) are stored as the same six axes with
 * Linear(1,0) functions (model.h), which is exactly their Simbody mobilizer's
 * X_FM(q); their twists are then dX_FM/dq_k, so moment arms are -dL/dq_k. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/function.h"
#include "msk/kinematics.h"
#include "mat3.h"

msk_data *msk_data_create(const msk_model *m)
{
    msk_data *d = calloc(1, sizeof *d);
    if (!d) return NULL;
    d->ncoord = m->ncoord;
    d->nbody = m->nbody;
    d->npoint = m->npoint;
    d->nmuscle = m->nmuscle;
    d->nmuscle_coord = m->nmuscle_coord;
    d->ncoupler = m->ncoupler;
    /* +1 keeps calloc(0) from returning NULL for empty models. */
    d->q = calloc((size_t)m->ncoord + 1, sizeof *d->q);
    d->qdot = calloc((size_t)m->ncoord + 1, sizeof *d->qdot);
    d->coupler_slope = calloc((size_t)m->ncoupler + 1, sizeof *d->coupler_slope);
    d->body_rot = calloc((size_t)m->nbody * 9 + 1, sizeof *d->body_rot);
    d->body_pos = calloc((size_t)m->nbody * 3 + 1, sizeof *d->body_pos);
    d->coord_w = calloc((size_t)m->ncoord * 3 + 1, sizeof *d->coord_w);
    d->coord_v = calloc((size_t)m->ncoord * 3 + 1, sizeof *d->coord_v);
    d->point_pos = calloc((size_t)m->npoint * 3 + 1, sizeof *d->point_pos);
    d->point_active = calloc((size_t)m->npoint + 1, 1);
    d->length = calloc((size_t)m->nmuscle + 1, sizeof *d->length);
    d->moment_arm = calloc((size_t)m->nmuscle_coord + 1, sizeof *d->moment_arm);
    if (!d->q || !d->qdot || !d->coupler_slope || !d->body_rot || !d->body_pos ||
        !d->coord_w || !d->coord_v || !d->point_pos || !d->point_active || !d->length ||
        !d->moment_arm) {
        msk_data_destroy(d);
        return NULL;
    }
    msk_data_default_pose(m, d);
    return d;
}

void msk_data_destroy(msk_data *d)
{
    if (!d) return;
    free(d->q);
    free(d->qdot);
    free(d->coupler_slope);
    free(d->body_rot);
    free(d->body_pos);
    free(d->coord_w);
    free(d->coord_v);
    free(d->point_pos);
    free(d->point_active);
    free(d->length);
    free(d->moment_arm);
    free(d);
}

void msk_data_default_pose(const msk_model *m, msk_data *d)
{
    for (int k = 0; k < m->ncoord; k++) {
        d->q[k] = m->coords[k].default_value;
        d->qdot[k] = 0.0;
    }
}

/* Per-axis value and derivative of a joint's six functions at q. */
static void axis_values(const msk_model *m, const msk_joint *jt, const double *q,
                        double value[6], double slope[6])
{
    for (int i = 0; i < 6; i++) {
        const msk_transform_axis *ax = &jt->axes[i];
        double x = ax->coord >= 0 ? q[ax->coord] : 0.0;
        value[i] = msk_function_eval(m, &m->functions[ax->fn], x, &slope[i]);
        if (ax->coord < 0) slope[i] = 0.0;
    }
}

/* X_FM of a joint: rotation, translation in F, and each rotation axis as seen
 * in F (after the rotations before it), for the twists. */
static void joint_transform(const double value[6], const msk_joint *jt,
                            double R[9], double t[3], double axis_in_f[3][3])
{
    memcpy(R, mat3_identity, sizeof mat3_identity);
    for (int i = 0; i < 3; i++) {
        mat_vec(R, jt->axes[i].axis, axis_in_f[i]);
        if (value[i] != 0.0) {
            double Ri[9], tmp[9];
            axis_rotation(jt->axes[i].axis, value[i], Ri);
            mat_mul(R, Ri, tmp);
            memcpy(R, tmp, sizeof tmp);
        }
    }
    t[0] = t[1] = t[2] = 0.0;
    for (int i = 3; i < 6; i++)
        for (int k = 0; k < 3; k++) t[k] += value[i] * jt->axes[i].axis[k];
}

/* Twist of each of the joint's coordinates: w = R_GF * sum f_i' axis_i (F),
 * v = R_GF * sum f_i' a_i - w x origin_M, so dp/dq = v + w x p. */
static void joint_twists(const msk_joint *jt, const double slope[6],
                         const double axis_in_f[3][3], const double R_GF[9],
                         const double origin_m[3], msk_data *d)
{
    for (int c = 0; c < jt->ncoord; c++) {
        int k = jt->coord_adr + c;
        double wf[3] = {0, 0, 0}, vf[3] = {0, 0, 0};
        for (int i = 0; i < 6; i++) {
            if (jt->axes[i].coord != k || slope[i] == 0.0) continue;
            const double *a = i < 3 ? axis_in_f[i] : jt->axes[i].axis;
            double *acc = i < 3 ? wf : vf;
            for (int e = 0; e < 3; e++) acc[e] += slope[i] * a[e];
        }
        double *w = d->coord_w + 3 * k, *v = d->coord_v + 3 * k, wxo[3], vg[3];
        mat_vec(R_GF, wf, w);
        mat_vec(R_GF, vf, vg);
        cross(w, origin_m, wxo);
        for (int e = 0; e < 3; e++) v[e] = vg[e] - wxo[e];
    }
}

static void joint_kinematics(const msk_model *m, const msk_joint *jt, msk_data *d)
{
    const double *Rp = d->body_rot + 9 * jt->parent_body;
    const double *pp = d->body_pos + 3 * jt->parent_body;
    double *Rc = d->body_rot + 9 * jt->child_body;
    double *pc = d->body_pos + 3 * jt->child_body;

    double R_GF[9], p_GF[3], tmp[3];
    mat_mul(Rp, jt->parent_rot, R_GF);
    mat_vec(Rp, jt->parent_pos, tmp);
    for (int e = 0; e < 3; e++) p_GF[e] = pp[e] + tmp[e];

    double value[6], slope[6], R_FM[9], t_FM[3], axis_in_f[3][3];
    axis_values(m, jt, d->q, value, slope);
    joint_transform(value, jt, R_FM, t_FM, axis_in_f);

    double R_GM[9], p_GM[3];
    mat_mul(R_GF, R_FM, R_GM);
    mat_vec(R_GF, t_FM, tmp);
    for (int e = 0; e < 3; e++) p_GM[e] = p_GF[e] + tmp[e];

    joint_twists(jt, slope, axis_in_f, R_GF, p_GM, d);

    /* child = M * inverse(B->M offset) */
    mat_mul_transpose(R_GM, jt->child_rot, Rc);
    mat_vec(Rc, jt->child_pos, tmp);
    for (int e = 0; e < 3; e++) pc[e] = p_GM[e] - tmp[e];
}

/* q_dep = scale * f(q_ind) and its rate. Chained couplers are refused by the
 * reader, so one pass in any order reaches the constrained pose. */
static void apply_couplers(const msk_model *m, msk_data *d)
{
    for (int c = 0; c < m->ncoupler; c++) {
        const msk_coupler *cp = &m->couplers[c];
        double slope;
        double value = msk_function_eval(m, &m->functions[cp->fn], d->q[cp->independent], &slope);
        d->q[cp->dependent] = cp->scale * value;
        d->coupler_slope[c] = cp->scale * slope;
        d->qdot[cp->dependent] = d->coupler_slope[c] * d->qdot[cp->independent];
    }
}

void msk_kinematics(const msk_model *m, msk_data *d)
{
    apply_couplers(m, d);
    memcpy(d->body_rot, mat3_identity, sizeof mat3_identity);
    d->body_pos[0] = d->body_pos[1] = d->body_pos[2] = 0.0;
    for (int o = 0; o < m->njoint; o++)
        joint_kinematics(m, &m->joints[m->joint_order[o]], d);
}

int msk_kinematics_chain(const msk_model *m, int nbody, const int *bodies, int *joints)
{
    unsigned char *needed = calloc((size_t)m->nbody + 1, 1);
    if (!needed) return -1;
    for (int i = 0; i < nbody; i++)
        for (int b = bodies[i]; b > 0; b = m->bodies[b].parent) needed[b] = 1;
    int n = 0;
    for (int o = 0; o < m->njoint; o++) {
        int j = m->joint_order[o];
        if (needed[m->joints[j].child_body]) joints[n++] = j;
    }
    free(needed);
    return n;
}

void msk_kinematics_joints(const msk_model *m, msk_data *d, int njoint, const int *joints)
{
    apply_couplers(m, d);
    memcpy(d->body_rot, mat3_identity, sizeof mat3_identity);
    d->body_pos[0] = d->body_pos[1] = d->body_pos[2] = 0.0;
    for (int i = 0; i < njoint; i++) joint_kinematics(m, &m->joints[joints[i]], d);
}

void msk_body_point(const msk_data *d, int b, const double p[3], double out[3])
{
    mat_vec(d->body_rot + 9 * b, p, out);
    for (int e = 0; e < 3; e++) out[e] += d->body_pos[3 * b + e];
}
