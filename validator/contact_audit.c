/* contact_audit.c - dynamic audit part 3: the sprint model with foot-ground
 * contact and arm actuators run forward on core's msk_skeleton, reference
 * geometry against the networks, on three bodies (contact_audit.h). */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "contact_audit.h"
#include "msk/contact.h"
#include "msk/excitation.h"
#include "msk/json.h"
#include "msk/kinematics.h"
#include "msk/motion.h"
#include "msk/muscle.h"
#include "msk/ode.h"
#include "msk/passive.h"
#include "msk/path.h"
#include "msk/plot.h"
#include "msk/scale.h"

#define MAXC MSK_MLP_MAX_IN           /* stride of the moment-arm arrays     */

static const char *const body_name[CONTACT_NBODY] = {"generic", "sprint-optimised", "marathon-optimised"};
static const char *const body_key[CONTACT_NBODY] = {"generic", "sprint_optimised", "marathon_optimised"};
static const char *const body_file[CONTACT_NBODY] = {NULL, "paper-models/sprint_optimised_segments.tsv",
                                                      "paper-models/marathon_optimised_segments.tsv"};
static const char *const kind_name[] = {"pelvis", "muscle", "mtp", "arm"};
/* The bodies of the predictive simulations' model (spec 1.1): the paper's
 * factor tables and contact spheres name them. */
static const char *const paper_bodies[] = {"pelvis",    "femur_r",   "tibia_r",  "talus_r",  "calcn_r",
                                           "toes_r",    "femur_l",   "tibia_l",  "talus_l",  "calcn_l",
                                           "toes_l",    "torso",     "humerus_r", "ulna_r",  "radius_r",
                                           "hand_r",    "humerus_l", "ulna_l",   "radius_l", "hand_l"};

void contact_config_default(contact_config *c)
{
    memset(c, 0, sizeof *c);
    c->nsample = 101;
    c->rtol = 1e-6;
    c->atol = 1e-8;
    c->max_step = 1e-3;
    c->max_steps = 20000;
    c->nbody = CONTACT_NBODY;
    c->runs = CONTACT_RUN_REFERENCE | CONTACT_RUN_NETWORK;
    c->jacobian = CONTACT_JACOBIAN_BLOCK;
}

/* Zero or negative fields take their defaults. */
static void config_complete(contact_config *c)
{
    contact_config d;
    contact_config_default(&d);
    if (c->nsample < 2) c->nsample = d.nsample;
    if (c->rtol <= 0) c->rtol = d.rtol;
    if (c->atol <= 0) c->atol = d.atol;
    if (c->max_step <= 0) c->max_step = d.max_step;
    if (c->max_steps <= 0) c->max_steps = d.max_steps;
    if (c->nbody < 1 || c->nbody > CONTACT_NBODY) c->nbody = d.nbody;
    if (!(c->runs & (CONTACT_RUN_REFERENCE | CONTACT_RUN_NETWORK))) c->runs = d.runs;
}

int contact_applies(const msk_model *m, char *why, size_t size)
{
    for (size_t i = 0; i < sizeof paper_bodies / sizeof paper_bodies[0]; i++)
        if (msk_model_body(m, paper_bodies[i]) < 0) {
            snprintf(why, size, "the model has no body '%s' (not the predictive simulations' model, spec 1.1)",
                     paper_bodies[i]);
            return 0;
        }
    for (int k = 0; k < m->ncoord; k++)
        if (msk_model_coupler_of(m, k) >= 0) {
            snprintf(why, size, "coordinate '%s' is coupled (the forward map needs a regular mass matrix)",
                     MSK_NAME(m, m->coords[k].name));
            return 0;
        }
    return 1;
}

/* ---- what every run shares ------------------------------------------------ */
/* The states that depend on time alone (contact_audit.h): muscle
 * activations a(t) under e(t) and arm activations aArm(t) under eArm(t),
 * integrated once per body onto a uniform grid, values and rates, read back
 * by cubic Hermite interpolation. */
typedef struct drive_table {
    int n, ng;                       /* columns (nm + narm), grid points     */
    double t0, h;                    /* grid t0 + i h                        */
    double *z, *zd;                  /* ng x n: values, rates                */
} drive_table;

typedef struct body_setup {
    double *factors;                 /* nbody x 3                            */
    msk_model *scaled;               /* msk_scale'd: the reference geometry  */
    double body_mass, k_mass, height;
    msk_muscle_params *params[2];    /* per muscle: reference, network lambda */
    msk_motion *arm;                 /* a* of each arm coordinate at the
                                        motion's rows, splined (NULL: none) */
    double lift;                     /* m added to the vertical pelvis
                                        coordinate at t0                    */
    drive_table drive;               /* a(t), aArm(t)                        */
} body_setup;

struct contact_setup {
    const msk_model *g;
    contact_config c;
    msk_skeleton *sk;
    msk_skeleton_layout L;
    msk_contact_set *spheres;
    int vertical;                    /* the pelvis's vertical translation, or -1 */
    msk_motion *sprint;
    double t0, t1;                   /* integrated interval                  */
    double mo0, mo1;                 /* the motion's span                    */
    int nc, nm, narm;
    contact_kind *kind;              /* nc                                   */
    msk_passive_limit *limit;        /* nc                                   */
    msk_passive_spring mtp;
    int *arm_coord, *arm_of;         /* narm: coordinate; nc: arm or -1      */
    int *column;                     /* nm: excitation column                */
    dynamics_network *nets;          /* nm (net NULL: none)                  */
    char (*reason)[256];             /* nm                                   */
    int nnetwork;
    /* Muscles crossing coordinate k: cross[cross_adr[k] .. cross_adr[k+1]). */
    int *cross_adr, *cross;
    int nbody;
    body_setup body[CONTACT_NBODY];
};

const msk_skeleton *contact_setup_skeleton(const contact_setup *s) { return s->sk; }
const double *contact_setup_factors(const contact_setup *s, int b) { return s->body[b].factors; }
contact_kind contact_setup_kind(const contact_setup *s, int k) { return s->kind[k]; }

void contact_setup_destroy(contact_setup *s)
{
    if (!s) return;
    msk_skeleton_destroy(s->sk);
    msk_contact_destroy(s->spheres);
    msk_motion_destroy(s->sprint);
    for (int i = 0; s->nets && i < s->nm; i++) dynamics_network_free(&s->nets[i]);
    for (int b = 0; b < CONTACT_NBODY; b++) {
        free(s->body[b].factors);
        msk_model_destroy(s->body[b].scaled);
        free(s->body[b].params[0]);
        free(s->body[b].params[1]);
        msk_motion_destroy(s->body[b].arm);
        free(s->body[b].drive.z);
        free(s->body[b].drive.zd);
    }
    free(s->nets);
    free(s->reason);
    free(s->kind);
    free(s->limit);
    free(s->arm_coord);
    free(s->arm_of);
    free(s->column);
    free(s->cross_adr);
    free(s->cross);
    free(s);
}

/* $MSK_SHARED/reference/REL into buf unless path is given. */
static const char *shared_path(const char *path, const char *rel, char *buf, size_t size)
{
    if (path) return path;
    snprintf(buf, size, "%s/reference/%s", validator_shared_dir(), rel);
    return buf;
}

/* 1 when coordinate k translates its joint along the vertical (against
 * gravity). */
static int is_vertical(const msk_model *m, int k)
{
    const msk_joint *jt = &m->joints[m->coords[k].joint];
    const double *g = m->gravity;
    double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    for (int i = 3; i < 6; i++) {
        const double *a = jt->axes[i].axis;
        if (jt->axes[i].coord == k && gn > 0 && -(a[0] * g[0] + a[1] * g[1] + a[2] * g[2]) > 0.999 * gn) return 1;
    }
    return 0;
}

/* The actuator of every coordinate (contact_audit.h) from the joint-limit
 * table. Couplers would make M singular; a limit row for a pelvis
 * coordinate would be a torque the spec does not apply. */
static int classify(contact_setup *S, const char *limits, msk_error *err)
{
    const msk_model *g = S->g;
    if (msk_passive_read_limits(limits, g, S->limit, err)) return MSK_FAIL;
    for (int k = 0; k < S->nc; k++) {
        const char *name = MSK_NAME(g, g->coords[k].name);
        if (msk_model_coupler_of(g, k) >= 0)
            return msk_error_set(err, "coordinate '%s' is coupled (its mass matrix would be singular)", name);
        S->arm_of[k] = -1;
        if (g->joints[g->coords[k].joint].parent_body == 0) S->kind[k] = CONTACT_PELVIS;
        else if (msk_passive_is_mtp(name)) S->kind[k] = CONTACT_MTP;
        else if (S->limit[k].line) S->kind[k] = CONTACT_MUSCLE;
        else S->kind[k] = CONTACT_ARM;
        if (S->kind[k] == CONTACT_PELVIS && S->limit[k].line)
            return msk_error_set(err, "%s:%d: '%s' is a pelvis coordinate, which has no actuator (spec 5)", limits,
                                 S->limit[k].line, name);
        if (S->kind[k] == CONTACT_ARM) {
            S->arm_of[k] = S->narm;
            S->arm_coord[S->narm++] = k;
        }
        if (S->kind[k] == CONTACT_PELVIS && is_vertical(g, k)) S->vertical = k;
    }
    return MSK_OK;
}

/* The muscles crossing each coordinate (CSR), for the Jacobian's
 * geometry differences. */
static int cross_lists(contact_setup *S)
{
    const msk_model *g = S->g;
    S->cross_adr = calloc((size_t)S->nc + 1, sizeof *S->cross_adr);
    S->cross = malloc(sizeof *S->cross * (size_t)(g->nmuscle_coord > 0 ? g->nmuscle_coord : 1));
    if (!S->cross_adr || !S->cross) return MSK_FAIL;
    int n = 0;
    for (int k = 0; k < S->nc; k++) {
        S->cross_adr[k] = n;
        for (int i = 0; i < S->nm; i++) {
            const msk_muscle *mu = &g->muscles[i];
            for (int j = 0; j < mu->ncoord; j++)
                if (g->muscle_coords[mu->coord_adr + j] == k) S->cross[n++] = i;
        }
    }
    S->cross_adr[S->nc] = n;
    return MSK_OK;
}

/* The arm feed-forward of body B (contact_audit.h): a* at every row of the
 * motion from its inverse dynamics on the body, through core's C2 cubic
 * splines (a motion in memory, one column per arm coordinate), so that eArm
 * = a* + 0.035 d(a*)/dt is smooth: the motion's own qddot is only piecewise
 * linear, and its kinks in eArm cost CVODES a third more steps and 2.7
 * times the time (measured on the generic body). */
static int arm_feedforward(const contact_setup *S, body_setup *B, double *out, msk_error *err)
{
    const msk_motion *mo = S->sprint;
    int nc = S->nc;
    if (S->narm == 0) return MSK_OK;
    size_t size = (size_t)(mo->nrow + 2) * (size_t)(S->narm + 1) * 32 + 256, n = 0;
    char *text = malloc(size);
    double *pose = malloc(sizeof *pose * 3 * (size_t)nc);
    if (!text || !pose) {
        free(text);
        free(pose);
        return msk_error_set(err, "out of memory");
    }
    n += (size_t)snprintf(text + n, size - n, "arm feed-forward\nendheader\ntime");
    for (int j = 0; j < S->narm; j++) n += (size_t)snprintf(text + n, size - n, "\ta%d", j);
    msk_skeleton_data *sd = msk_skeleton_data_create(S->sk);
    for (int i = 0; i < mo->nrow && sd; i++) {
        double *q = pose, *qd = q + nc, *qdd = qd + nc;
        msk_motion_pose(mo, S->g, mo->time[i], q, qd, qdd);
        msk_skeleton_eval(S->sk, sd, q, qd, qdd, B->factors, out, NULL);
        n += (size_t)snprintf(text + n, size - n, "\n%.17g", mo->time[i]);
        for (int j = 0; j < S->narm; j++) {
            int k = S->arm_coord[j];
            double a = (out[S->L.tau + k] - msk_passive_damping_torque(qd[k], NULL, NULL)) / CONTACT_ARM_GAIN;
            n += (size_t)snprintf(text + n, size - n, "\t%.17g", a);
        }
    }
    int status = sd && n < size ? MSK_OK : msk_error_set(err, "out of memory");
    if (!status && !(B->arm = msk_motion_read_memory(text, n, "arm feed-forward", NULL, err))) status = MSK_FAIL;
    msk_skeleton_data_destroy(sd);
    free(text);
    free(pose);
    return status;
}

/* eArm of arm coordinate j at t: a* + 0.035 d(a*)/dt, clamped. */
static double arm_excitation(const body_setup *B, int j, double t)
{
    double rate, a = msk_motion_eval(B->arm, j, t, &rate, NULL);
    return fmin(1.0, fmax(-1.0, a + CONTACT_ARM_TAU * rate));
}

typedef struct drive_ctx {
    const contact_setup *S;
    const body_setup *B;
} drive_ctx;

/* Rates of the time-only states: activation dynamics, then the arms'. */
static int drive_rhs(double t, const double *z, double *zd, void *user)
{
    const drive_ctx *x = user;
    const contact_setup *S = x->S;
    for (int i = 0; i < S->nm; i++)
        zd[i] = msk_muscle_activation_rate(msk_excitation_eval(S->sprint, S->column[i], t), z[i]);
    for (int j = 0; j < S->narm; j++) zd[S->nm + j] = (arm_excitation(x->B, j, t) - z[S->nm + j]) / CONTACT_ARM_TAU;
    return 0;
}

/* The time-only states do not couple: a diagonal Jacobian. */
static int drive_jacobian(double t, const double *z, const double *fz, msk_ode_matrix *J, void *user)
{
    const drive_ctx *x = user;
    const contact_setup *S = x->S;
    for (int i = 0; i < S->nm; i++) {
        double e = msk_excitation_eval(S->sprint, S->column[i], t), h = sqrt(DBL_EPSILON) * fmax(fabs(z[i]), 0.1);
        msk_ode_matrix_set(J, i, i, (msk_muscle_activation_rate(e, z[i] + h) - fz[i]) / h);
    }
    for (int j = 0; j < S->narm; j++) msk_ode_matrix_set(J, S->nm + j, S->nm + j, -1.0 / CONTACT_ARM_TAU);
    return 0;
}

/* The drive table of body B over [t0, t1] (CONTACT_DRIVE_STEP apart). */
static int drive_build(const contact_setup *S, body_setup *B, msk_error *err)
{
    drive_table *D = &B->drive;
    D->n = S->nm + S->narm;
    D->ng = (int)ceil((S->t1 - S->t0) / CONTACT_DRIVE_STEP) + 1;
    if (D->ng < 2) D->ng = 2;
    D->t0 = S->t0;
    D->h = (S->t1 - S->t0) / (D->ng - 1);
    D->z = malloc(sizeof *D->z * (size_t)D->ng * (D->n ? D->n : 1));
    D->zd = malloc(sizeof *D->zd * (size_t)D->ng * (D->n ? D->n : 1));
    if (!D->z || !D->zd) return msk_error_set(err, "out of memory");
    if (D->n == 0) return MSK_OK;
    for (int i = 0; i < S->nm; i++) D->z[i] = msk_excitation_eval(S->sprint, S->column[i], S->t0);
    for (int j = 0; j < S->narm; j++) D->z[S->nm + j] = msk_motion_eval(B->arm, j, S->t0, NULL, NULL);
    drive_ctx x = {S, B};
    msk_ode_options opt;
    msk_ode_options_default(&opt);
    opt.linear_solver = MSK_ODE_BAND;
    opt.lower = opt.upper = 0;
    opt.rtol = CONTACT_DRIVE_RTOL;
    opt.atol = CONTACT_DRIVE_ATOL;
    opt.t_stop = S->t1;
    opt.jacobian = drive_jacobian;
    msk_ode *ode = msk_ode_create(D->n, S->t0, D->z, drive_rhs, &x, &opt, err);
    if (!ode) return MSK_FAIL;
    int status = MSK_OK;
    drive_rhs(S->t0, D->z, D->zd, &x);
    for (int k = 1; k < D->ng && !status; k++) {
        double t = k == D->ng - 1 ? S->t1 : S->t0 + k * D->h;
        status = msk_ode_advance(ode, t, NULL, err);
        if (status) break;
        memcpy(D->z + (size_t)k * D->n, msk_ode_state(ode), sizeof *D->z * (size_t)D->n);
        drive_rhs(t, D->z + (size_t)k * D->n, D->zd + (size_t)k * D->n, &x);
    }
    msk_ode_destroy(ode);
    return status;
}

/* The time-only states at t (clamped to the grid), cubic Hermite. */
static void drive_eval(const drive_table *D, double t, double *z)
{
    double u = (t - D->t0) / D->h;
    int i = (int)floor(u);
    if (i < 0) i = 0;
    if (i > D->ng - 2) i = D->ng - 2;
    double s = fmin(1.0, fmax(0.0, u - i)), s2 = s * s, s3 = s2 * s;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    const double *z0 = D->z + (size_t)i * D->n, *z1 = z0 + D->n, *d0 = D->zd + (size_t)i * D->n, *d1 = d0 + D->n;
    for (int c = 0; c < D->n; c++) z[c] = h00 * z0[c] + h10 * D->h * d0[c] + h01 * z1[c] + h11 * D->h * d1[c];
}

/* Height above the floor of the lowest contact sphere of model m (the
 * generic or a scaled body) at the motion's first frame (m; < 0: indented). */
static double lowest_sphere(const contact_setup *S, const msk_model *m)
{
    if (S->spheres->nsphere == 0) return 0.0;
    msk_data *d = msk_data_create(m);
    if (!d) return NAN;
    msk_motion_pose(S->sprint, m, S->t0, d->q, NULL, NULL);
    msk_kinematics(m, d);
    double low = INFINITY;
    for (int i = 0; i < S->spheres->nsphere; i++) {
        const msk_contact_sphere *sp = &S->spheres->spheres[i];
        double c[3];
        msk_body_point(d, sp->body, sp->loc, c);
        low = fmin(low, c[1] - sp->radius);
    }
    msk_data_destroy(d);
    return low;
}

/* Factors, scaled model, mass, height, arm feed-forward, muscle parameters
 * and the lift of body b: the first frame was recorded on the generic body,
 * so the pelvis of a body with other legs is raised or lowered until its
 * lowest sphere is as high above (or in) the floor as the generic body's
 * (the marathon body's longer shanks would start 5 cm deep, under 19 kN). */
static int body_create(contact_setup *S, int b, const char *factors_path, const double *sigma, const double *l0,
                       double *lz, double *out, msk_error *err)
{
    const msk_model *g = S->g;
    body_setup *B = &S->body[b];
    int nf = 3 * g->nbody, nm = S->nm;
    B->factors = malloc(sizeof *B->factors * (size_t)nf);
    B->params[0] = calloc((size_t)nm, sizeof *B->params[0]);
    B->params[1] = calloc((size_t)nm, sizeof *B->params[1]);
    if (!B->factors || !B->params[0] || !B->params[1]) return msk_error_set(err, "out of memory");
    for (int i = 0; i < nf; i++) B->factors[i] = 1.0;
    if (factors_path && msk_scale_read_tsv(g, factors_path, B->factors, err)) return MSK_FAIL;
    if (!(B->scaled = msk_scale(g, B->factors, 0.0, err))) return MSK_FAIL;
    if (S->vertical >= 0) B->lift = lowest_sphere(S, g) - lowest_sphere(S, B->scaled);
    if (!isfinite(B->lift)) return msk_error_set(err, "out of memory");
    /* Mass and height from the skeleton (spec 1.1, outputs 103-104). */
    double *zero = calloc((size_t)S->nc, sizeof *zero);
    msk_skeleton_data *sd = msk_skeleton_data_create(S->sk);
    if (!zero || !sd) {
        free(zero);
        msk_skeleton_data_destroy(sd);
        return msk_error_set(err, "out of memory");
    }
    msk_skeleton_eval(S->sk, sd, zero, zero, zero, B->factors, out, NULL);
    B->body_mass = out[S->L.body_mass];
    B->height = out[S->L.height];
    msk_skeleton_eval(S->sk, sd, zero, zero, zero, S->body[0].factors, out, NULL);
    B->k_mass = B->body_mass / out[S->L.body_mass];
    free(zero);
    msk_skeleton_data_destroy(sd);
    if (arm_feedforward(S, B, out, err) || drive_build(S, B, err)) return MSK_FAIL;
    /* lambda from each geometry source at q = 0 (spec 3.2). */
    if (dynamics_lengths_at_zero(B->scaled, lz)) return msk_error_set(err, "out of memory");
    for (int i = 0; i < nm; i++) {
        msk_muscle_params base;
        msk_muscle_params_from_model(g, i, &base);
        double lambda_ref = lz[i] / l0[i], lambda_net = lambda_ref;
        if (S->nets[i].net)
            lambda_net = dynamics_network_length_at_zero(&S->nets[i], B->factors) /
                         dynamics_network_length_at_zero(&S->nets[i], S->body[0].factors);
        msk_muscle_scale_params(&base, lambda_ref, B->k_mass, 1.0, sigma[i], &B->params[0][i], NULL, NULL);
        msk_muscle_scale_params(&base, lambda_net, B->k_mass, 1.0, sigma[i], &B->params[1][i], NULL, NULL);
    }
    return MSK_OK;
}

/* Everything but the bodies. */
static int setup_tables(contact_setup *S, const contact_inputs *in, msk_error *err)
{
    const msk_model *g = S->g;
    char buf[4096];
    if (!(S->sprint = msk_motion_read(in->sprint_motion, g, err))) return MSK_FAIL;
    S->mo0 = S->sprint->time[0];
    S->mo1 = S->sprint->time[S->sprint->nrow - 1];
    S->t0 = S->mo0;
    S->t1 = S->c.duration > 0 ? S->t0 + S->c.duration : S->mo1;
    const char *spheres = shared_path(in->spheres, "contact_spheres.tsv", buf, sizeof buf);
    if (!(S->spheres = msk_contact_read(g, spheres, MSK_CONTACT_SPRINT, err))) return MSK_FAIL;
    if (!(S->sk = msk_skeleton_create(g, MSK_SHAPE_PAPER, S->spheres, err))) return MSK_FAIL;
    msk_skeleton_get_layout(S->sk, &S->L);
    if (classify(S, shared_path(in->limits, "joint_limit_torques.tsv", buf, sizeof buf), err)) return MSK_FAIL;
    S->mtp = msk_passive_mtp_spring(MSK_GAIT_SPRINT);
    /* The skeleton audit on the same motion and tables has warned about
       missing excitation columns and specific tensions already. */
    msk_excitation_columns(S->sprint, g, S->column, NULL);
    for (int i = 0; i < S->nm; i++) {
        if (!(S->c.runs & CONTACT_RUN_NETWORK)) {
            snprintf(S->reason[i], sizeof S->reason[i], "network run not requested");
            continue;
        }
        if (dynamics_network_load(g, i, in->weights_dir, &S->nets[i], S->reason[i], sizeof S->reason[i])) {
            S->reason[i][0] = '\0';
            S->nnetwork++;
        }
    }
    if (cross_lists(S)) return msk_error_set(err, "out of memory");
    return MSK_OK;
}

contact_setup *contact_setup_create(const msk_model *g, const contact_inputs *in, const contact_config *c,
                                    msk_error *err)
{
    contact_setup *S = calloc(1, sizeof *S);
    if (!S) {
        msk_error_set(err, "contact audit: out of memory");
        return NULL;
    }
    S->g = g;
    S->c = *c;
    config_complete(&S->c);
    S->nc = g->ncoord;
    S->nm = g->nmuscle;
    S->nbody = S->c.nbody;
    S->vertical = -1;
    int nm = S->nm;
    S->kind = calloc((size_t)S->nc, sizeof *S->kind);
    S->limit = calloc((size_t)S->nc, sizeof *S->limit);
    S->arm_coord = calloc((size_t)S->nc, sizeof *S->arm_coord);
    S->arm_of = calloc((size_t)S->nc, sizeof *S->arm_of);
    S->column = calloc((size_t)(nm ? nm : 1), sizeof *S->column);
    S->nets = calloc((size_t)(nm ? nm : 1), sizeof *S->nets);
    S->reason = calloc((size_t)(nm ? nm : 1), sizeof *S->reason);
    double *sigma = calloc((size_t)(nm ? nm : 1), sizeof *sigma);
    double *l0 = calloc(2 * (size_t)(nm ? nm : 1), sizeof *l0);
    double *out = NULL;
    int status = MSK_FAIL;
    if (!S->kind || !S->limit || !S->arm_coord || !S->arm_of || !S->column || !S->nets || !S->reason || !sigma ||
        !l0) {
        msk_error_set(err, "out of memory");
        goto done;
    }
    if (setup_tables(S, in, err)) goto done;
    char buf[4096];
    if (msk_muscle_read_sigma(shared_path(in->params, "muscle_parameters.tsv", buf, sizeof buf), g, sigma, NULL, err))
        goto done;
    if (!(out = malloc(sizeof *out * (size_t)S->L.noutput)) || dynamics_lengths_at_zero(g, l0)) {
        msk_error_set(err, "out of memory");
        goto done;
    }
    for (int b = 0; b < S->nbody; b++) {
        const char *path = b ? shared_path(in->factors[b], body_file[b], buf, sizeof buf) : NULL;
        if (body_create(S, b, path, sigma, l0, l0 + nm, out, err)) goto done;
    }
    status = MSK_OK;
done:
    free(sigma);
    free(l0);
    free(out);
    if (status) {
        msk_error_prefix(err, "contact audit: ");
        contact_setup_destroy(S);
        return NULL;
    }
    return S;
}

/* ---- one run's ODE ----------------------------------------------------------- */
struct contact_model {
    const contact_setup *S;
    const body_setup *B;
    int network;                     /* geometry source: networks            */
    int need_core;                   /* some muscle uses msk_geometry        */
    const msk_muscle_params *params;
    msk_skeleton_data *sd;
    msk_data *d;                     /* of B->scaled                         */
    int n, im;                       /* states; offset of the tendon forces  */
    double *zero;                    /* nc                                   */
    double *out, *out_ff;            /* noutput: skeleton outputs (rhs, Jacobian) */
    double *M;                       /* nc x nc, then its Cholesky factor    */
    double *tau, *qdd;               /* nc: applied forces, accelerations    */
    double *l, *v, *R;               /* nm, nm, nm x MAXC                    */
    double *drive;                   /* nm + narm: a, aArm at t_drive        */
    double t_drive;
    int drive_valid;
    /* Jacobian scratch */
    double *jac;                     /* noutput x ninput                     */
    double *qp, *l2, *v2, *R2;       /* perturbed pose and its geometry      */
    double *part;                    /* nm x 3: muscle-rate partials         */
    double *cols;                    /* ncol x nc: right-hand sides of M X = B */
    double *fy;                      /* n                                    */
    double *J;                       /* n x n (the ODE callback's)           */
};

void contact_model_destroy(contact_model *cm)
{
    if (!cm) return;
    msk_skeleton_data_destroy(cm->sd);
    msk_data_destroy(cm->d);
    double **arrays[] = {&cm->zero, &cm->out, &cm->out_ff, &cm->M, &cm->tau, &cm->qdd, &cm->l, &cm->v, &cm->R,
                         &cm->drive, &cm->jac, &cm->qp, &cm->l2, &cm->v2, &cm->R2,
                         &cm->part, &cm->cols, &cm->fy, &cm->J};
    for (size_t i = 0; i < sizeof arrays / sizeof arrays[0]; i++) free(*arrays[i]);
    free(cm);
}

int contact_model_size(const contact_model *cm) { return cm->n; }
const double *contact_model_applied(const contact_model *cm) { return cm->tau; }

static int ncol_of(const contact_model *cm) { return 2 * cm->S->nc + cm->S->nm; }

contact_model *contact_model_create(const contact_setup *S, int body, int network, msk_error *err)
{
    contact_model *cm = calloc(1, sizeof *cm);
    if (!cm) {
        msk_error_set(err, "out of memory");
        return NULL;
    }
    int nc = S->nc, nm = S->nm, na = S->narm;
    cm->S = S;
    cm->B = &S->body[body];
    cm->network = network;
    cm->params = cm->B->params[network ? 1 : 0];
    cm->need_core = !network;
    for (int i = 0; i < nm && !cm->need_core; i++) cm->need_core = !S->nets[i].net;
    cm->im = 2 * nc;
    cm->n = 2 * nc + nm;
    size_t no = (size_t)S->L.noutput, n = (size_t)cm->n, mx = (size_t)(nm ? nm : 1) * MAXC;
    cm->sd = msk_skeleton_data_create(S->sk);
    cm->d = cm->need_core ? msk_data_create(cm->B->scaled) : NULL;
    cm->zero = calloc((size_t)nc, sizeof *cm->zero);
    cm->out = calloc(no, sizeof *cm->out);
    cm->out_ff = calloc(no, sizeof *cm->out_ff);
    cm->M = calloc((size_t)nc * nc, sizeof *cm->M);
    cm->tau = calloc((size_t)nc, sizeof *cm->tau);
    cm->qdd = calloc((size_t)nc, sizeof *cm->qdd);
    cm->l = calloc((size_t)nm + 1, sizeof *cm->l);
    cm->v = calloc((size_t)nm + 1, sizeof *cm->v);
    cm->R = calloc(mx, sizeof *cm->R);
    cm->drive = calloc((size_t)(nm + na) + 1, sizeof *cm->drive);
    cm->jac = calloc(no * (size_t)S->L.ninput, sizeof *cm->jac);
    cm->qp = calloc((size_t)nc, sizeof *cm->qp);
    cm->l2 = calloc((size_t)nm + 1, sizeof *cm->l2);
    cm->v2 = calloc((size_t)nm + 1, sizeof *cm->v2);
    cm->R2 = calloc(mx, sizeof *cm->R2);
    cm->part = calloc(3 * (size_t)nm + 1, sizeof *cm->part);
    cm->cols = calloc((size_t)ncol_of(cm) * nc, sizeof *cm->cols);
    cm->fy = calloc(n, sizeof *cm->fy);
    cm->J = calloc(n * n, sizeof *cm->J);
    if (!cm->sd || (cm->need_core && !cm->d) || !cm->zero || !cm->out || !cm->out_ff || !cm->M || !cm->tau ||
        !cm->qdd || !cm->l || !cm->v || !cm->R || !cm->drive || !cm->jac ||
        !cm->qp || !cm->l2 || !cm->v2 || !cm->R2 || !cm->part || !cm->cols || !cm->fy || !cm->J) {
        contact_model_destroy(cm);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    return cm;
}

/* ---- small dense linear algebra (M is 31 x 31) ---------------------------- */
/* In-place Cholesky M = L L^T, L in the lower triangle (row-major);
 * MSK_FAIL when M is not positive definite. */
static int cholesky(int n, double *A)
{
    for (int j = 0; j < n; j++) {
        double s = A[j * n + j];
        for (int k = 0; k < j; k++) s -= A[j * n + k] * A[j * n + k];
        if (!(s > 0)) return MSK_FAIL;
        double d = sqrt(s);
        A[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double t = A[i * n + j];
            for (int k = 0; k < j; k++) t -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = t / d;
        }
    }
    return MSK_OK;
}

/* b <- (L L^T)^-1 b. */
static void cholesky_solve(int n, const double *L, double *b)
{
    for (int i = 0; i < n; i++) {
        double t = b[i];
        for (int k = 0; k < i; k++) t -= L[i * n + k] * b[k];
        b[i] = t / L[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double t = b[i];
        for (int k = i + 1; k < n; k++) t -= L[k * n + i] * b[k];
        b[i] = t / L[i * n + i];
    }
}

/* ---- pieces of the right-hand side -------------------------------------------- */
/* l_mt, v_mt and R of every muscle at (q, qdot) from the run's source. */
static void muscle_geometry(contact_model *cm, const double *q, const double *qd, double *l, double *v, double *R)
{
    const contact_setup *S = cm->S;
    const msk_model *m = cm->B->scaled;
    if (cm->need_core) {
        memcpy(cm->d->q, q, sizeof *q * (size_t)S->nc);
        memcpy(cm->d->qdot, qd, sizeof *qd * (size_t)S->nc);
        msk_geometry(m, cm->d);
    }
    for (int i = 0; i < S->nm; i++) {
        const dynamics_network *nw = cm->network && S->nets[i].net ? &S->nets[i] : NULL;
        l[i] = dynamics_muscle_geometry(m, cm->d, nw, cm->B->factors, q, qd, i, R + (size_t)i * MAXC, &v[i]);
    }
}

/* a(t) and aArm(t) (cached: Newton iterations and the Jacobian ask at the
 * same t again). */
static void drive_at(contact_model *cm, double t)
{
    if (cm->drive_valid && cm->t_drive == t) return;
    drive_eval(&cm->B->drive, t, cm->drive);
    cm->t_drive = t;
    cm->drive_valid = 1;
}

void contact_model_drive(contact_model *cm, double t, double *a, double *arm, double *arm_excitation_out)
{
    const contact_setup *S = cm->S;
    drive_at(cm, t);
    if (a) memcpy(a, cm->drive, sizeof *a * (size_t)S->nm);
    if (arm) memcpy(arm, cm->drive + S->nm, sizeof *arm * (size_t)S->narm);
    for (int j = 0; arm_excitation_out && j < S->narm; j++) arm_excitation_out[j] = arm_excitation(cm->B, j, t);
}

/* The passive and damping part of coordinate k's applied force (the arm
 * actuator's 150 aArm and the muscles come on top), with its derivatives. */
static double passive(const contact_setup *S, int k, double q, double qd, double *dq, double *dqd)
{
    double t = 0, a = 0, b = 0, sa, sb;
    *dq = *dqd = 0;
    switch (S->kind[k]) {
    case CONTACT_MTP:
        t = msk_passive_spring_torque(&S->mtp, q, qd, &a, &b);
        if (!S->limit[k].line) break;
        t += msk_passive_limit_torque(&S->limit[k], q, qd, &sa, &sb);
        a += sa;
        b += sb;
        break;
    case CONTACT_MUSCLE:
        t = msk_passive_limit_torque(&S->limit[k], q, qd, &a, &b);
        break;
    case CONTACT_ARM:
        t = msk_passive_damping_torque(qd, &a, &b);
        break;
    default:
        break;
    }
    *dq = a;
    *dqd = b;
    return t;
}

/* tau_applied from the state (geometry already at y). */
static void applied_forces(contact_model *cm, const double *y)
{
    const contact_setup *S = cm->S;
    const msk_model *g = S->g;
    const double *q = y, *qd = y + S->nc, *arm = cm->drive + S->nm;
    double dq, dqd;
    for (int k = 0; k < S->nc; k++) {
        cm->tau[k] = passive(S, k, q[k], qd[k], &dq, &dqd);
        if (S->kind[k] == CONTACT_ARM) cm->tau[k] += CONTACT_ARM_GAIN * arm[S->arm_of[k]];
    }
    for (int i = 0; i < S->nm; i++) {
        const msk_muscle *mu = &g->muscles[i];
        double force = y[cm->im + i] * cm->params[i].f_iso;
        for (int j = 0; j < mu->ncoord; j++) {
            int k = g->muscle_coords[mu->coord_adr + j];
            if (S->kind[k] == CONTACT_MUSCLE) cm->tau[k] += cm->R[(size_t)i * MAXC + j] * force;
        }
    }
}

static int muscle_rates(contact_model *cm, const double *y, double *ydot)
{
    for (int i = 0; i < cm->S->nm; i++) {
        double *d = ydot + cm->im + i;
        *d = msk_muscle_tendon_force_rate(&cm->params[i], cm->drive[i], y[cm->im + i], cm->l[i], cm->v[i], NULL);
        if (!isfinite(*d)) return 1;
    }
    return 0;
}

/* qddot from M qddot = tau_applied - tau_ID(q, qdot, 0); M keeps its
 * Cholesky factor for the Jacobian. */
static int accelerations(contact_model *cm, const double *q, const double *qd)
{
    const contact_setup *S = cm->S;
    int nc = S->nc;
    msk_skeleton_eval(S->sk, cm->sd, q, qd, cm->zero, cm->B->factors, cm->out, NULL);
    msk_skeleton_mass_matrix(S->sk, cm->sd, q, cm->B->factors, cm->M);
    if (cholesky(nc, cm->M)) return 1;
    for (int k = 0; k < nc; k++) cm->qdd[k] = cm->tau[k] - cm->out[S->L.tau + k];
    cholesky_solve(nc, cm->M, cm->qdd);
    for (int k = 0; k < nc; k++)
        if (!isfinite(cm->qdd[k])) return 1;
    return 0;
}

int contact_model_rhs(contact_model *cm, double t, const double *y, double *ydot)
{
    const contact_setup *S = cm->S;
    int nc = S->nc;
    for (int i = 0; i < cm->n; i++)
        if (!isfinite(y[i])) return 1;
    drive_at(cm, t);
    muscle_geometry(cm, y, y + nc, cm->l, cm->v, cm->R);
    if (muscle_rates(cm, y, ydot)) return 1;
    applied_forces(cm, y);
    if (accelerations(cm, y, y + nc)) return 1;
    memcpy(ydot, y + nc, sizeof *ydot * (size_t)nc);
    memcpy(ydot + nc, cm->qdd, sizeof *ydot * (size_t)nc);
    return 0;
}

void contact_model_initial(contact_model *cm, double *y)
{
    const contact_setup *S = cm->S;
    int nc = S->nc;
    msk_motion_pose(S->sprint, S->g, S->t0, y, y + nc, NULL);
    if (S->vertical >= 0) y[S->vertical] += cm->B->lift;
    drive_at(cm, S->t0);
    muscle_geometry(cm, y, y + nc, cm->l, cm->v, cm->R);
    for (int i = 0; i < S->nm; i++)
        y[cm->im + i] = msk_muscle_static_equilibrium(&cm->params[i], cm->drive[i], cm->l[i], NULL);
}

/* ---- the block Jacobian ---------------------------------------------------------- */
/* Forward-difference partials of muscle i's tendon-force rate: dF'/dF~T,
 * dF'/dl_mt, dF'/dv_mt; fy holds the rates at the point. */
static void muscle_partials(contact_model *cm, int i, const double *y, double *p)
{
    const msk_muscle_params *mp = &cm->params[i];
    const double s = sqrt(DBL_EPSILON);
    double a = cm->drive[i], ft = y[cm->im + i], l = cm->l[i], v = cm->v[i], rf = cm->fy[cm->im + i];
    double hf = s * fmax(fabs(ft), 0.1), hl = s * fmax(l, mp->l_opt), hv = s * fmax(fabs(v), 0.1);
    p[0] = (msk_muscle_tendon_force_rate(mp, a, ft + hf, l, v, NULL) - rf) / hf;
    p[1] = (msk_muscle_tendon_force_rate(mp, a, ft, l + hl, v, NULL) - rf) / hl;
    p[2] = (msk_muscle_tendon_force_rate(mp, a, ft, l, v + hv, NULL) - rf) / hv;
}

/* Column c of B (right-hand sides of M X = B): q_k (c = k), qdot_k (nc + k),
 * F~T of muscle i (2 nc + i): the state of index c. */
static double *col(contact_model *cm, int c) { return cm->cols + (size_t)c * cm->S->nc; }

/* d tau_applied/dx - d tau_ID/dx for x = q, qdot: the passive torques
 * (diagonal) and the skeleton's Jacobian at the solved accelerations. */
static void skeleton_columns(contact_model *cm, const double *y)
{
    const contact_setup *S = cm->S;
    const msk_skeleton_layout *L = &S->L;
    int nc = S->nc;
    msk_skeleton_eval(S->sk, cm->sd, y, y + nc, cm->qdd, cm->B->factors, cm->out_ff, cm->jac);
    for (int k = 0; k < nc; k++) {
        double *cq = col(cm, k), *cv = col(cm, nc + k), dq, dqd;
        for (int r = 0; r < nc; r++) {
            const double *row = cm->jac + (size_t)(L->tau + r) * L->ninput;
            cq[r] = -row[L->q + k];
            cv[r] = -row[L->qdot + k];
        }
        passive(S, k, y[k], y[nc + k], &dq, &dqd);
        cq[k] += dq;
        cv[k] += dqd;
    }
}

/* The muscles' share: F~T columns of B, the q columns' moment-arm
 * changes, and the F~T rows in q and qdot. dR/dq, dl/dq, dv/dq by forward
 * differences of the geometry, one crossed coordinate at a time. */
static void muscle_columns(contact_model *cm, const double *y, double *J)
{
    const contact_setup *S = cm->S;
    const msk_model *g = S->g;
    int nc = S->nc, n = cm->n;
    for (int i = 0; i < S->nm; i++) {
        const msk_muscle *mu = &g->muscles[i];
        const double *p = cm->part + 3 * (size_t)i, *R = cm->R + (size_t)i * MAXC;
        double *cf = col(cm, 2 * nc + i), *row = J + (size_t)(cm->im + i) * n;
        for (int j = 0; j < mu->ncoord; j++) {
            int k = g->muscle_coords[mu->coord_adr + j];
            if (S->kind[k] == CONTACT_MUSCLE) cf[k] += R[j] * cm->params[i].f_iso;
            row[nc + k] += -p[2] * R[j]; /* v_mt = -R^T qdot */
        }
    }
    for (int k = 0; k < nc; k++) {
        if (S->cross_adr[k + 1] == S->cross_adr[k]) continue;
        memcpy(cm->qp, y, sizeof *cm->qp * (size_t)nc);
        cm->qp[k] += sqrt(DBL_EPSILON) * fmax(1.0, fabs(y[k]));
        double h = cm->qp[k] - y[k], *cq = col(cm, k);
        muscle_geometry(cm, cm->qp, y + nc, cm->l2, cm->v2, cm->R2);
        for (int c = S->cross_adr[k]; c < S->cross_adr[k + 1]; c++) {
            int i = S->cross[c];
            const msk_muscle *mu = &g->muscles[i];
            const double *p = cm->part + 3 * (size_t)i;
            double dl = (cm->l2[i] - cm->l[i]) / h, dv = (cm->v2[i] - cm->v[i]) / h;
            J[(size_t)(cm->im + i) * n + k] += p[1] * dl + p[2] * dv;
            double force = y[cm->im + i] * cm->params[i].f_iso;
            for (int j = 0; j < mu->ncoord; j++) {
                int kk = g->muscle_coords[mu->coord_adr + j];
                size_t at = (size_t)i * MAXC + j;
                if (S->kind[kk] == CONTACT_MUSCLE) cq[kk] += (cm->R2[at] - cm->R[at]) / h * force;
            }
        }
    }
}

int contact_model_jacobian(contact_model *cm, double t, const double *y, double *J)
{
    const contact_setup *S = cm->S;
    int nc = S->nc, n = cm->n, ncol = ncol_of(cm);
    if (contact_model_rhs(cm, t, y, cm->fy)) return 1;
    memset(J, 0, sizeof *J * (size_t)n * n);
    memset(cm->cols, 0, sizeof *cm->cols * (size_t)ncol * nc);
    for (int i = 0; i < S->nm; i++) muscle_partials(cm, i, y, cm->part + 3 * (size_t)i);
    skeleton_columns(cm, y);
    muscle_columns(cm, y, J);
    /* qddot rows: M^-1 B (M's Cholesky factor is still in cm->M). */
    for (int c = 0; c < ncol; c++) {
        double *x = col(cm, c);
        cholesky_solve(nc, cm->M, x);
        for (int r = 0; r < nc; r++) J[(size_t)(nc + r) * n + c] = x[r];
    }
    for (int k = 0; k < nc; k++) J[(size_t)k * n + nc + k] = 1.0;
    for (int i = 0; i < S->nm; i++) J[(size_t)(cm->im + i) * n + cm->im + i] = cm->part[3 * (size_t)i];
    for (size_t i = 0; i < (size_t)n * n; i++)
        if (!isfinite(J[i])) return 1;
    return 0;
}

/* ---- integration ------------------------------------------------------------------ */
static int ode_rhs(double t, const double *y, double *ydot, void *user) { return contact_model_rhs(user, t, y, ydot); }

static int ode_jacobian(double t, const double *y, const double *fy, msk_ode_matrix *J, void *user)
{
    (void)fy;
    contact_model *cm = user;
    if (contact_model_jacobian(cm, t, y, cm->J)) return 1;
    for (int r = 0; r < cm->n; r++)
        for (int c = 0; c < cm->n; c++) {
            double v = cm->J[(size_t)r * cm->n + c];
            if (v != 0.0) msk_ode_matrix_set(J, r, c, v);
        }
    return 0;
}

/* Sample k of a run from the state y: q, ground reaction forces, guards,
 * training domains. */
static void record(contact_model *cm, contact_run *o, int k, const double *y, double t)
{
    const contact_setup *S = cm->S;
    int nc = S->nc;
    memcpy(o->q + (size_t)k * nc, y, sizeof *y * (size_t)nc);
    msk_skeleton_eval(S->sk, cm->sd, y, y + nc, cm->zero, cm->B->factors, cm->out, NULL);
    memcpy(o->grf + (size_t)k * 6, cm->out + S->L.grf, 6 * sizeof *o->grf);
    drive_at(cm, t);
    muscle_geometry(cm, y, y + nc, cm->l, cm->v, cm->R);
    int floored = 0, outside = 0;
    for (int i = 0; i < S->nm; i++) {
        msk_muscle_info info;
        msk_muscle_tendon_force_rate(&cm->params[i], cm->drive[i], y[cm->im + i], cm->l[i], cm->v[i], &info);
        floored |= info.floored;
        if (cm->network && S->nets[i].net && !outside)
            outside = dynamics_network_outside(&S->nets[i], cm->B->factors, y);
    }
    o->guarded += floored;
    if (outside && !o->outside) o->t_outside = t;
    o->outside += outside;
    o->nvalid = k + 1;
    o->t_reached = t;
}

/* record() as the sampling loop's callback (common.h). */
typedef struct run_sink {
    contact_model *cm;
    contact_run *o;
    const double *time;
} run_sink;

static void record_sample(void *user, int k, const double *y)
{
    run_sink *s = user;
    record(s->cm, s->o, k, y, s->time[k]);
}

static void run_free(contact_run *o)
{
    free(o->q);
    free(o->grf);
    o->q = o->grf = NULL;
}

/* One run; MSK_FAIL only for set-up problems; a run that stops early is
 * recorded in o. */
static int integrate(const contact_setup *S, int body, int network, const double *time, contact_run *o,
                     msk_error *err)
{
    double t_start = validator_seconds();
    int nc = S->nc, ns = S->c.nsample;
    o->requested = 1;
    o->t_outside = NAN;
    o->q = malloc(sizeof *o->q * (size_t)ns * nc);
    o->grf = malloc(sizeof *o->grf * (size_t)ns * 6);
    contact_model *cm = contact_model_create(S, body, network, err);
    double *y = cm ? malloc(sizeof *y * (size_t)cm->n) : NULL;
    msk_ode *ode = NULL;
    int status = MSK_FAIL;
    if (!o->q || !o->grf || !cm || !y) {
        if (cm) msk_error_set(err, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < (size_t)ns * nc; i++) o->q[i] = NAN;
    for (size_t i = 0; i < (size_t)ns * 6; i++) o->grf[i] = NAN;
    contact_model_initial(cm, y);
    record(cm, o, 0, y, time[0]);
    msk_ode_options opt;
    msk_ode_options_default(&opt);
    opt.rtol = S->c.rtol;
    opt.atol = S->c.atol;
    opt.max_step = S->c.max_step;
    opt.max_steps = S->c.max_steps;
    opt.t_stop = S->t1;
    opt.jacobian = S->c.jacobian == CONTACT_JACOBIAN_BLOCK ? ode_jacobian : NULL;
    if (!(ode = msk_ode_create(cm->n, S->t0, y, ode_rhs, cm, &opt, err))) goto done;
    run_sink sink = {cm, o, time};
    o->complete = validator_ode_samples(ode, cm->n, ns, time, record_sample, &sink, o->failure, sizeof o->failure);
    dynamics_collect_stats(ode, &o->stats);
    status = MSK_OK;
done:
    o->stats.seconds = validator_seconds() - t_start;
    msk_ode_destroy(ode);
    free(y);
    contact_model_destroy(cm);
    if (status) run_free(o);
    return status;
}

/* ---- comparison ---------------------------------------------------------------------- */
static double unit_scale(const contact_result *r, int k) { return r->rotational[k] ? VALIDATOR_RAD2DEG : 1e3; }

/* The recorded coordinate k at sample s, the body's lift included. */
static double motion_at(const contact_result *r, const contact_body *cb, int s, int k)
{
    return r->motion_q[(size_t)s * r->ncoord + k] + (k == r->vertical ? cb->lift : 0.0);
}

/* Samples before the reference run's pelvis leaves the motion. */
static int horizon(const contact_result *r, const contact_body *cb)
{
    int nc = r->ncoord;
    for (int s = 0; s < cb->ref.nvalid; s++)
        for (int k = 0; k < nc; k++) {
            if (r->kind[k] != CONTACT_PELVIS) continue;
            double d = fabs(cb->ref.q[(size_t)s * nc + k] - motion_at(r, cb, s, k));
            if (d > (r->rotational[k] ? CONTACT_HORIZON_ROTATION : CONTACT_HORIZON_TRANSLATION)) return s;
        }
    return cb->ref.nvalid;
}

/* |a - b| of two 3-vectors; b NULL: |a|. */
static double distance3(const double *a, const double *b)
{
    double s = 0;
    for (int i = 0; i < 3; i++) s += (a[i] - (b ? b[i] : 0.0)) * (a[i] - (b ? b[i] : 0.0));
    return sqrt(s);
}

static void compare(const contact_result *r, contact_body *cb)
{
    int nc = r->ncoord;
    for (int s = 0; s < cb->ref.nvalid; s++) {
        for (int k = 0; k < nc; k++) {
            double d = fabs(cb->ref.q[(size_t)s * nc + k] - motion_at(r, cb, s, k));
            cb->motion_dev[k] = fmax(cb->motion_dev[k], unit_scale(r, k) * d);
        }
        for (int f = 0; f < 2; f++) cb->grf_peak[f] = fmax(cb->grf_peak[f], distance3(cb->ref.grf + 6 * s + 3 * f, NULL));
    }
    cb->nhorizon = cb->ref.requested ? horizon(r, cb) : 0;
    cb->t_horizon = cb->nhorizon > 0 ? r->time[cb->nhorizon - 1] : NAN;
    if (!cb->ref.requested || !cb->net.requested) return;
    cb->ncommon = cb->ref.nvalid < cb->net.nvalid ? cb->ref.nvalid : cb->net.nvalid;
    for (int s = 0; s < cb->ncommon; s++) {
        int within = s < cb->nhorizon;
        for (int k = 0; k < nc; k++) {
            size_t at = (size_t)s * nc + k;
            double d = unit_scale(r, k) * fabs(cb->net.q[at] - cb->ref.q[at]);
            cb->max_div[k] = fmax(cb->max_div[k], d);
            if (within) cb->horizon_div[k] = fmax(cb->horizon_div[k], d);
        }
        for (int f = 0; f < 2; f++) {
            double d = distance3(cb->net.grf + 6 * s + 3 * f, cb->ref.grf + 6 * s + 3 * f);
            cb->grf_diff[f] = fmax(cb->grf_diff[f], d);
            if (within) cb->grf_diff_horizon[f] = fmax(cb->grf_diff_horizon[f], d);
        }
    }
}

/* ---- the audit ------------------------------------------------------------------------ */
static void body_free(contact_body *cb)
{
    run_free(&cb->ref);
    run_free(&cb->net);
    free(cb->max_div);
    free(cb->horizon_div);
    free(cb->motion_dev);
}

void contact_free(contact_result *r)
{
    if (!r) return;
    for (int b = 0; b < CONTACT_NBODY; b++) body_free(&r->bodies[b]);
    free(r->kind);
    free(r->rotational);
    free(r->network);
    free(r->reason);
    free(r->time);
    free(r->motion_q);
    memset(r, 0, sizeof *r);
}

/* What the result keeps of the set-up: sizes, kinds, networks, times, the
 * recorded motion at the sample times, the bodies' names and masses. */
static int result_from_setup(const contact_setup *S, const contact_inputs *in, contact_result *r)
{
    const msk_model *g = S->g;
    int nc = S->nc, nm = S->nm, ns = S->c.nsample;
    r->ncoord = nc;
    r->nmuscle = nm;
    r->nnetwork = S->nnetwork;
    r->narm = S->narm;
    r->nstate = 2 * nc + nm;
    r->nsphere = S->spheres->nsphere;
    r->nsample = ns;
    r->nbody = S->nbody;
    r->vertical = S->vertical;
    r->t0 = S->t0;
    r->t1 = S->t1;
    r->motion_duration = S->mo1 - S->mo0;
    const char *base = strrchr(in->sprint_motion, '/');
    snprintf(r->motion_name, sizeof r->motion_name, "%s", base ? base + 1 : in->sprint_motion);
    r->kind = calloc((size_t)nc, sizeof *r->kind);
    r->rotational = calloc((size_t)nc, sizeof *r->rotational);
    r->network = calloc((size_t)(nm ? nm : 1), 1);
    r->reason = calloc((size_t)(nm ? nm : 1), sizeof *r->reason);
    r->time = calloc((size_t)ns, sizeof *r->time);
    r->motion_q = calloc((size_t)ns * nc, sizeof *r->motion_q);
    if (!r->kind || !r->rotational || !r->network || !r->reason || !r->time || !r->motion_q) return MSK_FAIL;
    for (int k = 0; k < nc; k++) {
        r->kind[k] = S->kind[k];
        r->rotational[k] = validator_is_rotational(g, k);
    }
    for (int i = 0; i < nm; i++) {
        r->network[i] = S->nets[i].net != NULL;
        memcpy(r->reason[i], S->reason[i], sizeof r->reason[i]);
    }
    for (int s = 0; s < ns; s++) {
        r->time[s] = s == ns - 1 ? r->t1 : r->t0 + (r->t1 - r->t0) * s / (ns - 1);
        msk_motion_pose(S->sprint, g, r->time[s], r->motion_q + (size_t)s * nc, NULL, NULL);
    }
    for (int b = 0; b < S->nbody; b++) {
        contact_body *cb = &r->bodies[b];
        snprintf(cb->name, sizeof cb->name, "%s", body_name[b]);
        snprintf(cb->key, sizeof cb->key, "%s", body_key[b]);
        if (b) {
            const char *f = in->factors[b] ? in->factors[b] : body_file[b];
            const char *fb = strrchr(f, '/');
            snprintf(cb->factors_file, sizeof cb->factors_file, "%s", fb ? fb + 1 : f);
        }
        cb->body_mass = S->body[b].body_mass;
        cb->k_mass = S->body[b].k_mass;
        cb->height = S->body[b].height;
        cb->lift = S->body[b].lift;
        cb->max_div = calloc((size_t)nc, sizeof *cb->max_div);
        cb->horizon_div = calloc((size_t)nc, sizeof *cb->horizon_div);
        cb->motion_dev = calloc((size_t)nc, sizeof *cb->motion_dev);
        if (!cb->max_div || !cb->horizon_div || !cb->motion_dev) return MSK_FAIL;
    }
    return MSK_OK;
}

typedef struct job {
    int body, network, status;
    msk_error err;
} job;

int contact_audit(const msk_model *g, const contact_inputs *in, const contact_config *cfg, contact_result *r,
                  msk_error *err)
{
    memset(r, 0, sizeof *r);
    double t_start = validator_seconds();
    r->generic = g;
    r->config = *cfg;
    config_complete(&r->config);
    if (!contact_applies(g, r->note, sizeof r->note)) {
        r->skipped = 1;
        return MSK_OK;
    }
    contact_setup *S = contact_setup_create(g, in, &r->config, err);
    if (!S) return MSK_FAIL;
    int status = MSK_FAIL;
    if (result_from_setup(S, in, r)) {
        msk_error_set(err, "contact audit: out of memory");
        goto done;
    }
    job jobs[2 * CONTACT_NBODY];
    int njob = 0;
    for (int b = 0; b < S->nbody; b++)
        for (int w = 0; w < 2; w++)
            if (S->c.runs & (w ? CONTACT_RUN_NETWORK : CONTACT_RUN_REFERENCE)) jobs[njob++] = (job){b, w, MSK_OK, {{0}}};
    /* Independent runs: one thread each. */
#pragma omp parallel for schedule(dynamic, 1)
    for (int j = 0; j < njob; j++) {
        contact_body *cb = &r->bodies[jobs[j].body];
        jobs[j].status = integrate(S, jobs[j].body, jobs[j].network, r->time, jobs[j].network ? &cb->net : &cb->ref,
                                   &jobs[j].err);
    }
    for (int j = 0; j < njob; j++)
        if (jobs[j].status) {
            if (err) *err = jobs[j].err;
            msk_error_prefix(err, "contact audit, %s body, %s run: ", body_name[jobs[j].body],
                             jobs[j].network ? "network" : "reference");
            goto done;
        }
    for (int b = 0; b < S->nbody; b++) compare(r, &r->bodies[b]);
    status = MSK_OK;
done:
    contact_setup_destroy(S);
    r->seconds = validator_seconds() - t_start;
    if (status) contact_free(r);
    return status;
}

/* ---- JSON ------------------------------------------------------------------------------ */
/* "key":[a,b] */
static void json_pair(FILE *f, const char *key, const double *v)
{
    validator_json_key(f, key);
    validator_json_series(f, v, 2, 1, 1.0);
}

/* {"coordinate":[...], ...} of an nsample x ncoord array (deg / mm). */
static void json_coordinates(FILE *f, const contact_result *r, const double *q)
{
    const msk_model *g = r->generic;
    fputc('{', f);
    for (int k = 0; k < r->ncoord; k++) {
        fputs(k ? "," : "", f);
        validator_json_key(f, MSK_NAME(g, g->coords[k].name));
        validator_json_series(f, q + k, r->nsample, r->ncoord, unit_scale(r, k));
    }
    fputc('}', f);
}

/* Traces of a run: q per coordinate (deg / mm), GRF per foot and axis (N). */
static void json_traces(FILE *f, const contact_result *r, const contact_run *o)
{
    if (!o->requested) {
        fputs("null", f);
        return;
    }
    fputs("{\"q\":", f);
    json_coordinates(f, r, o->q);
    fputs(",\"grf\":{", f);
    static const char *const axes[6] = {"r.x", "r.y", "r.z", "l.x", "l.y", "l.z"};
    for (int a = 0; a < 6; a++) {
        fputs(a ? "," : "", f);
        validator_json_key(f, axes[a]);
        validator_json_series(f, o->grf + a, r->nsample, 6, 1.0);
    }
    fputs("}}", f);
}

static void json_body(FILE *f, const contact_result *r, const contact_body *cb)
{
    const msk_model *g = r->generic;
    fputs("{\"name\":", f);
    msk_json_string(f, cb->name);
    fputs(",\"factors\":", f);
    msk_json_string(f, cb->factors_file[0] ? cb->factors_file : "all 1");
    validator_json_field(f, "body_mass_kg", cb->body_mass);
    validator_json_field(f, "k_mass", cb->k_mass);
    validator_json_field(f, "height_m", cb->height);
    validator_json_field(f, "lift_m", cb->lift);
    fputs(",\n   \"runs\":{", f);
    for (int w = 0; w < 2; w++) {
        const contact_run *o = w ? &cb->net : &cb->ref;
        fputs(w ? "," : "", f);
        validator_json_run(f, w ? "network" : "reference", o->requested, o->complete, o->t_reached, o->failure,
                           o->nvalid, o->guarded, o->outside, &o->stats);
    }
    fprintf(f, "},\n   \"common_samples\":%d,\"horizon_samples\":%d", cb->ncommon, cb->nhorizon);
    validator_json_field(f, "t_horizon", cb->t_horizon);
    validator_json_field(f, "network_first_outside_domain_t", cb->net.requested ? cb->net.t_outside : NAN);
    fputs(",\n   \"grf\":{", f);
    json_pair(f, "peak_reference_N", cb->grf_peak);
    fputc(',', f);
    json_pair(f, "max_difference_N", cb->grf_diff);
    fputc(',', f);
    json_pair(f, "max_difference_within_horizon_N", cb->grf_diff_horizon);
    fputs("},\n   \"coordinates\":[", f);
    for (int k = 0; k < r->ncoord; k++) {
        fputs(k ? ",\n    {" : "\n    {", f);
        validator_json_key(f, "name");
        msk_json_string(f, MSK_NAME(g, g->coords[k].name));
        fputs(",\"unit\":", f);
        msk_json_string(f, r->rotational[k] ? "deg" : "mm");
        validator_json_field(f, "max_divergence", cb->ncommon ? cb->max_div[k] : NAN);
        validator_json_field(f, "horizon_divergence", cb->ncommon ? cb->horizon_div[k] : NAN);
        validator_json_field(f, "reference_vs_motion_max", cb->ref.requested ? cb->motion_dev[k] : NAN);
        fputc('}', f);
    }
    fputs("],\n   \"traces\":{\"reference\":", f);
    json_traces(f, r, &cb->ref);
    fputs(",\n    \"network\":", f);
    json_traces(f, r, &cb->net);
    fputs("}}", f);
}

/* How the simulation is made, for the reader of skeleton.json. */
static void json_model(FILE *f, const contact_result *r)
{
    const msk_model *g = r->generic;
    fputs(",\n \"skeleton\":\"core msk_skeleton of the generic model, paper shape rule (MSK_SHAPE_PAPER) with the "
          "body's factors, sprint floor (contact_spheres.tsv, stiffness 1.6e6), pelvis free; qddot from M(q,s) qddot "
          "= tau_applied - tau_ID(q, qdot, 0, s) by Cholesky\",\n \"actuators\":{\"muscle\":\"sum R F_T + limit torque "
          "(joint_limit_torques.tsv, 0.1 damping)\",\"mtp\":\"limit torque - 40 q - 0.4 qdot\",\"pelvis\":\"none\","
          "\"arm\":\"150 aArm - 0.1 qdot, daArm/dt = (eArm - aArm)/0.035\",\"arm_excitation\":\"eArm = a* + 0.035 "
          "d(a*)/dt clamped to [-1, 1], a* = (tau_ID,arm of the sprint motion on the body + 0.1 qdot) / 150, aArm(t0) = "
          "a*(t0)\"},\n \"coordinates\":{",
          f);
    for (int k = 0; k < r->ncoord; k++) {
        fputs(k ? "," : "", f);
        validator_json_key(f, MSK_NAME(g, g->coords[k].name));
        msk_json_string(f, kind_name[r->kind[k]]);
    }
    fputs("},\n \"muscles\":{\"model\":\"De Groote 2016, explicit (msk/muscle.h)\",\"parameters\":\"spec 3.2: lambda "
          "from the run's geometry at q = 0, k_mass from the skeleton's body mass, c_m 1, sigma from "
          "muscle_parameters.tsv\",\"excitation\":\"sprint motion <muscle>/activation, clamped to [0, 1]\",",
          f);
    fprintf(f, "\"activations\":\"a and aArm depend on time alone: integrated once per body (CVODES BDF, rtol %g) "
               "onto a %g ms grid, cubic Hermite in between; the runs integrate q, qdot and F~T\",",
            CONTACT_DRIVE_RTOL, 1e3 * CONTACT_DRIVE_STEP);
    fprintf(f, "\"count\":%d,\"with_network\":%d,\"without_network\":", r->nmuscle, r->nnetwork);
    validator_json_without_network(f, g, r->network, (const char(*)[256])r->reason);
    fprintf(f, "},\n \"solver\":{\"method\":\"CVODES BDF, Newton, dense direct solver\",\"jacobian\":\"%s\"",
            r->config.jacobian == CONTACT_JACOBIAN_BLOCK ? "block (contact_audit.h)" : "difference quotients");
    validator_json_field(f, "rtol", r->config.rtol);
    validator_json_field(f, "atol", r->config.atol);
    validator_json_field(f, "max_step", r->config.max_step);
    fprintf(f, ",\"max_steps\":%ld,\"samples\":%d,\"states\":%d},\n \"horizon\":{\"rule\":\"samples before the "
               "reference run's pelvis leaves the motion by more than\"",
            r->config.max_steps, r->nsample, r->nstate);
    validator_json_field(f, "translation_m", CONTACT_HORIZON_TRANSLATION);
    validator_json_field(f, "rotation_deg", CONTACT_HORIZON_ROTATION * VALIDATOR_RAD2DEG);
    fputc('}', f);
}

int contact_write_json(const contact_result *r, FILE *f)
{
    fputs("{\"skipped\":", f);
    fputs(r->skipped ? "true" : "false", f);
    fputs(",\"note\":", f);
    msk_json_string(f, r->note);
    if (!r->skipped) {
        fputs(",\n \"motion\":", f);
        msk_json_string(f, r->motion_name);
        validator_json_field(f, "t0", r->t0);
        validator_json_field(f, "t1", r->t1);
        validator_json_field(f, "motion_duration", r->motion_duration);
        validator_json_field(f, "seconds", r->seconds);
        json_model(f, r);
        fputs(",\n \"time\":", f);
        validator_json_series(f, r->time, r->nsample, 1, 1.0);
        fputs(",\n \"motion_q\":", f);
        json_coordinates(f, r, r->motion_q);
        fputs(",\n \"bodies\":[", f);
        for (int b = 0; b < r->nbody; b++) {
            fputs(b ? ",\n  " : "\n  ", f);
            json_body(f, r, &r->bodies[b]);
        }
        fputs("]", f);
    }
    fputs("}", f);
    return ferror(f) ? MSK_FAIL : MSK_OK;
}

/* ---- plots --------------------------------------------------------------------------------- */
/* Series of column c (stride n, scaled) of both runs of a body into ys. */
static int run_series(const contact_result *r, const contact_body *cb, const double *const src[2], int c, int n,
                      double scale, const char *label, double *ys, msk_plot_series *s, char (*labels)[96])
{
    int count = 0;
    for (int w = 0; w < 2; w++) {
        const contact_run *o = w ? &cb->net : &cb->ref;
        if (!o->requested) continue;
        double *y = ys + (size_t)count * r->nsample;
        for (int i = 0; i < r->nsample; i++) y[i] = scale * src[w][(size_t)i * n + c];
        snprintf(labels[count], sizeof labels[count], "%s %s", label, w ? "network" : "reference");
        s[count] = (msk_plot_series){labels[count], r->nsample, r->time, y, w};
        count++;
    }
    return count;
}

/* A vertical line at the end of the horizon across the plotted values. */
static int horizon_line(const contact_body *cb, const msk_plot_series *s, int n, double *x, double *y,
                        msk_plot_series *line)
{
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < s[i].n; k++)
            if (isfinite(s[i].y[k])) lo = fmin(lo, s[i].y[k]), hi = fmax(hi, s[i].y[k]);
    if (!isfinite(cb->t_horizon) || !(hi >= lo)) return 0;
    x[0] = x[1] = cb->t_horizon;
    y[0] = lo;
    y[1] = hi;
    *line = (msk_plot_series){"horizon", 2, x, y, 1};
    return 1;
}

/* contact_<what>_<body key>.png of the series plus the horizon line, added
 * to the list with its caption. */
static int plot_body(const contact_body *cb, const char *dir, const char *what, const char *title, const char *ylabel,
                     int n, msk_plot_series *s, const char *caption, figure_list *list, msk_error *err)
{
    char path[4400], file[256], full_title[256];
    double hx[2], hy[2];
    snprintf(file, sizeof file, "contact_%s_%s.png", what, cb->key);
    snprintf(path, sizeof path, "%s/%s", dir, file);
    snprintf(full_title, sizeof full_title, "Sprint with ground contact, %s body: %s", cb->name, title);
    n += horizon_line(cb, s, n, hx, hy, s + n);
    if (msk_plot_lines(path, full_title, "time (s)", ylabel, n, s, err)) return MSK_FAIL;
    validator_add_figure(list, file, caption);
    return MSK_OK;
}

/* Right-leg angles and vertical GRF of a body (s holds 7 series). */
static int body_plots(const contact_result *r, const contact_body *cb, const char *dir, figure_list *list,
                      double *ys, msk_error *err)
{
    const msk_model *g = r->generic;
    static const char *const joints[3] = {"hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
    msk_plot_series s[7];
    char labels[6][96], caption[512];
    const double *q[2] = {cb->ref.q, cb->net.q}, *grf[2] = {cb->ref.grf, cb->net.grf};
    int n = 0;
    for (int u = 0; u < 3; u++) {
        int k = msk_model_coordinate(g, joints[u]);
        if (k >= 0) n += run_series(r, cb, q, k, r->ncoord, unit_scale(r, k), joints[u], ys + (size_t)n * r->nsample,
                                    s + n, labels + n);
    }
    snprintf(caption, sizeof caption,
             "Forward simulation with foot-ground contact and free pelvis (%s body): right hip, knee and ankle "
             "flexion with the reference geometry (solid) and the networks (dashed); the reference run stays with the "
             "recorded sprint's pelvis until t = %.3f s (vertical line).",
             cb->name, cb->t_horizon);
    if (plot_body(cb, dir, "angles", "right-leg joint angles", "angle (deg)", n, s, caption, list, err))
        return MSK_FAIL;
    n = run_series(r, cb, grf, 1, 6, 1.0, "right foot", ys, s, labels);
    n += run_series(r, cb, grf, 4, 6, 1.0, "left foot", ys + (size_t)n * r->nsample, s + n, labels + n);
    snprintf(caption, sizeof caption,
             "Vertical ground reaction force of each foot (%s body), reference geometry solid, networks dashed; "
             "largest difference %.1f N (right) and %.1f N (left) against peaks of %.0f N and %.0f N; the "
             "vertical line ends the horizon.",
             cb->name, cb->grf_diff[0], cb->grf_diff[1], cb->grf_peak[0], cb->grf_peak[1]);
    return plot_body(cb, dir, "grf", "vertical ground reaction force", "vertical GRF (N)", n, s, caption, list, err);
}

int contact_plots(const contact_result *r, const char *dir, figure_list *list, msk_error *err)
{
    if (r->skipped) return MSK_OK;
    double *ys = malloc(sizeof *ys * (size_t)r->nsample * 6);
    if (!ys) return msk_error_set(err, "out of memory");
    int status = MSK_OK;
    for (int b = 0; b < r->nbody && !status; b++) status = body_plots(r, &r->bodies[b], dir, list, ys, err);
    free(ys);
    return status;
}

/* ---- HTML ------------------------------------------------------------------------------------ */
typedef struct html_buf {
    char *p;
    size_t n, size;
} html_buf;

static void put(html_buf *h, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(html_buf *h, const char *fmt, ...)
{
    if (h->n >= h->size) return;
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(h->p + h->n, h->size - h->n, fmt, ap);
    va_end(ap);
    h->n = w < 0 ? h->size : h->n + (size_t)w;
    if (h->n >= h->size) h->p[h->size - 1] = '\0';
}

/* The coordinate with the largest divergence (deg) among rotations. */
static int worst_rotation(const contact_result *r, const double *div)
{
    int worst = -1;
    for (int k = 0; k < r->ncoord; k++)
        if (r->rotational[k] && (worst < 0 || div[k] > div[worst])) worst = k;
    return worst;
}

/* One run's table cell: outcome, solver counters, wall time, samples
 * outside the networks' training domains. */
static void html_run(html_buf *h, const contact_run *o)
{
    if (!o->requested) {
        put(h, "<td>-</td>");
        return;
    }
    put(h, "<td class=\"l\">%s: %ld steps, %ld rhs, %ld Jacobians, %.1f s", o->complete ? "complete" : o->failure,
        o->stats.steps, o->stats.rhs, o->stats.jac, o->stats.seconds);
    if (o->outside)
        put(h, "; %d samples with network inputs outside their training domain, the first at %.3f s", o->outside,
            o->t_outside);
    put(h, "</td>");
}

static void html_bodies(const contact_result *r, html_buf *h)
{
    const msk_model *g = r->generic;
    put(h, "<table><tr><th>body</th><th>mass (kg)</th><th>k_mass</th><th>lift (mm)</th><th>meaningful until (s)</th>"
           "<th>max |&Delta;q| until then (deg)</th><th>max |&Delta;q| over the run (deg)</th>"
           "<th>peak |GRF| r / l (N)</th><th>max |&Delta;GRF| r / l (N)</th><th>reference run</th>"
           "<th>network run</th></tr>\n");
    for (int b = 0; b < r->nbody; b++) {
        const contact_body *cb = &r->bodies[b];
        int wh = worst_rotation(r, cb->horizon_div), wr = worst_rotation(r, cb->max_div);
        put(h, "<tr><td class=\"l\">%s</td><td>%.1f</td><td>%.4f</td><td>%.1f</td><td>%.3f</td>", cb->name,
            cb->body_mass, cb->k_mass, 1e3 * cb->lift, cb->t_horizon);
        if (cb->ncommon && wh >= 0)
            put(h, "<td>%.3f (%s)</td><td>%.2f (%s)</td>", cb->horizon_div[wh], MSK_NAME(g, g->coords[wh].name),
                cb->max_div[wr], MSK_NAME(g, g->coords[wr].name));
        else
            put(h, "<td>-</td><td>-</td>");
        put(h, "<td>%.0f / %.0f</td><td>%.1f / %.1f</td>", cb->grf_peak[0], cb->grf_peak[1], cb->grf_diff[0],
            cb->grf_diff[1]);
        html_run(h, &cb->ref);
        html_run(h, &cb->net);
        put(h, "</tr>\n");
    }
    put(h, "</table>\n");
}

static void html_coordinates(const contact_result *r, html_buf *h)
{
    const msk_model *g = r->generic;
    put(h, "<table><tr><th>coordinate</th><th>actuator</th>");
    for (int b = 0; b < r->nbody; b++)
        put(h, "<th>%s: max |&Delta;q| until the horizon / over the run</th><th>%s: max |q_ref - q_motion|</th>",
            r->bodies[b].name, r->bodies[b].name);
    put(h, "</tr>\n");
    for (int k = 0; k < r->ncoord; k++) {
        const char *unit = r->rotational[k] ? "deg" : "mm";
        put(h, "<tr><td class=\"l\">%s (%s)</td><td class=\"l\">%s</td>", MSK_NAME(g, g->coords[k].name), unit,
            kind_name[r->kind[k]]);
        for (int b = 0; b < r->nbody; b++) {
            const contact_body *cb = &r->bodies[b];
            put(h, "<td>%.3f / %.2f</td><td>%.1f</td>", cb->horizon_div[k], cb->max_div[k], cb->motion_dev[k]);
        }
        put(h, "</tr>\n");
    }
    put(h, "</table>\n");
}

void contact_html(const contact_result *r, char *html, size_t size)
{
    size_t used = strlen(html);
    html_buf h = {html, used, size};
    put(&h, "<h2>Dynamic audit (sprint with ground contact, all bodies)</h2>\n");
    if (r->skipped) {
        put(&h, "<p>Not run: %s.</p>\n", r->note);
        return;
    }
    put(&h,
        "<p>The predictive simulations' sprint model run forward: core's inverse dynamics with the sprint floor "
        "(%d smooth contact spheres) and the paper's shape rule, pelvis free (%d coordinates), solved for the "
        "accelerations (M qddot = tau_applied - tau_ID(q, qdot, 0), Cholesky); the %d De Groote 2016 muscles under "
        "<code>%s</code>'s excitations with parameters scaled to the body (spec 3.2), limit torques, the mtp "
        "spring-damper added to the mtp limit torque (40 N m/rad, 0.4 N m s/rad) and %d arm torque actuators "
        "(150 aArm - 0.1 qdot, 35 ms activation lag) fed forward with the arm torques of the motion's own inverse "
        "dynamics on the body; no residual actuators on the pelvis. The activations depend on time alone and are "
        "integrated once per body; the %d states q, qdot and F~T from the motion's first frame (the pelvis lifted "
        "so that a scaled body's lowest contact sphere starts where the generic body's does) over %.3f s with "
        "CVODES (BDF, dense, block Jacobian, rtol %g), once with the reference geometry of the scaled body and once "
        "with the networks (%d of %d muscles), on the generic body and the paper's sprint- and marathon-optimised "
        "bodies; %.1f s wall for the %d runs. Open loop, the model leaves the recorded sprint: the <em>horizon</em> "
        "ends where the reference run's pelvis is more than %.0f mm or %.0f&deg; off the motion, and divergences "
        "are given up to it and over the whole run (which then compares the two geometries on a falling body; the "
        "arms, with feed-forward alone, swing far off the recorded ones once the trunk does). Details and traces in "
        "<code>skeleton.json</code> (<code>contact</code>).</p>\n",
        r->nsphere, r->ncoord, r->nmuscle, r->motion_name, r->narm, r->nstate, r->t1 - r->t0, r->config.rtol, r->nnetwork,
        r->nmuscle, r->seconds, 2 * r->nbody, 1e3 * CONTACT_HORIZON_TRANSLATION,
        CONTACT_HORIZON_ROTATION * VALIDATOR_RAD2DEG);
    html_bodies(r, &h);
    html_coordinates(r, &h);
}
