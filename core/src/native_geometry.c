/* native_geometry.c - a muscle's length, moment arms and their derivatives
 * w.r.t. pose and body scale factors, exact, from the generic model
 * (native_geometry.h). The ScaleTool's rules (scale.c) and the kinematics
 * (kinematics.c) are written again over jets (jet.h): the factors become
 * variables instead of being folded into a model copy. */
#include <stdlib.h>
#include <string.h>

#include "jet.h"
#include "mat3.h"
#include "msk/function.h"
#include "msk/native_geometry.h"
#include "msk/path.h"
#include "msk/scale.h"

/* Jets per body slot: rotation to the base frame (9), origin (3), factors (3). */
#define SLOT_JETS 15
#define SLOT_R 0
#define SLOT_P 9
#define SLOT_S 12
/* Scratch jets: joint_pose uses 0..38, joint_motion 39..59, path_length
 * 0..13; the length itself is the last. */
#define TEMP_JETS 61

/* Per muscle, fixed at creation. */
typedef struct ng_muscle {
    int base;              /* lowest common body of its points: the frame    */
    int chain_adr, nchain; /* joints placing its other bodies, parents first */
    double l0;             /* l_mt(1, q = 0), lambda's denominator           */
} ng_muscle;

struct msk_native_geometry {
    const msk_model *m;
    ng_muscle *mus;        /* nmuscle                                        */
    int *chain;            /* the muscles' joint lists                       */
    int *slot;             /* nbody: slot of a body of the current muscle    */
    int *qdir;             /* ncoord: direction of a coordinate, or -1       */
    double *qval;          /* ncoord: values after the couplers              */
    double *lambda_q;      /* ncoord: lambda's pose                          */
    double *jets;          /* all jets, laid out for the current jet_space   */
    int maxslot, maxlen;
    /* the current evaluation */
    jet_space S;
    double *qj, *slots, *tmp;
};

/* ---- jet arrays: the i-th jet of a block ------------------------------------- */
static double *jet_at(const msk_native_geometry *g, double *block, int i) { return block + (size_t)i * g->S.len; }
static double *slot_jet(const msk_native_geometry *g, int slot, int i)
{
    return jet_at(g, g->slots, slot * SLOT_JETS + i);
}
static double *tmp_jet(const msk_native_geometry *g, int i) { return jet_at(g, g->tmp, i); }

/* Lays the jets out for nq second-order and nd first-order directions. */
static void set_space(msk_native_geometry *g, int nq, int nd)
{
    g->S = jet_space_of(nq, nd);
    g->qj = g->jets;
    g->slots = jet_at(g, g->qj, g->m->ncoord);
    g->tmp = jet_at(g, g->slots, g->maxslot * SLOT_JETS);
}

/* ---- 3x3 matrices and 3-vectors of jets (n consecutive jets) ---------------- */
/* C = A B (C distinct from A and B). */
static void jm_mul(const msk_native_geometry *g, double *C, double *A, double *B)
{
    const jet_space *S = &g->S;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double *c = jet_at(g, C, 3 * i + j);
            jet_mul(S, c, jet_at(g, A, 3 * i), jet_at(g, B, j));
            jet_fma(S, c, jet_at(g, A, 3 * i + 1), jet_at(g, B, 3 + j));
            jet_fma(S, c, jet_at(g, A, 3 * i + 2), jet_at(g, B, 6 + j));
        }
}

/* C = A B for constant B; with `transpose`, C = A B^T (C distinct from A). */
static void jm_mul_const(const msk_native_geometry *g, double *C, double *A, const double B[9], int transpose)
{
    const jet_space *S = &g->S;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double *c = jet_at(g, C, 3 * i + j);
            for (int k = 0; k < 3; k++) {
                double b = transpose ? B[3 * j + k] : B[3 * k + j];
                if (k == 0) jet_scale(S, c, jet_at(g, A, 3 * i), b);
                else jet_axpy(S, c, b, jet_at(g, A, 3 * i + k));
            }
        }
}

/* o = A v + p (o distinct from the others; p may be NULL for 0). */
static void jm_affine(const msk_native_geometry *g, double *o, double *A, double *v, double *p)
{
    const jet_space *S = &g->S;
    for (int i = 0; i < 3; i++) {
        double *e = jet_at(g, o, i);
        if (p) jet_copy(S, e, jet_at(g, p, i));
        else jet_const(S, e, 0.0);
        for (int k = 0; k < 3; k++) jet_fma(S, e, jet_at(g, A, 3 * i + k), jet_at(g, v, k));
    }
}

/* o = c .* s: a constant vector scaled by factor jets per axis. */
static void jv_scaled(const msk_native_geometry *g, double *o, const double c[3], double *s)
{
    for (int e = 0; e < 3; e++) jet_scale(&g->S, jet_at(g, o, e), jet_at(g, s, e), c[e]);
}

static void jm_identity(const msk_native_geometry *g, double *R)
{
    for (int i = 0; i < 9; i++) jet_const(&g->S, jet_at(g, R, i), mat3_identity[i]);
}

/* Rotation by the jet angle about unit axis a (Rodrigues, as axis_rotation
 * in mat3.h): R = a a^T + cos (I - a a^T) + sin [a]x. */
static void jm_rotation(const msk_native_geometry *g, double *R, const double a[3], double *angle, double *c,
                        double *s)
{
    const jet_space *S = &g->S;
    const double K[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
    jet_cos(S, c, angle);
    jet_sin(S, s, angle);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double *r = jet_at(g, R, 3 * i + j), aa = a[i] * a[j];
            jet_scale(S, r, c, (i == j ? 1.0 : 0.0) - aa);
            jet_axpy(S, r, K[3 * i + j], s);
            r[0] += aa;
        }
}

/* ---- coordinates ----------------------------------------------------------------- */
/* o = mult f(x) for a jet x (msk_function_eval2: value and slopes). */
static void jet_function(const msk_native_geometry *g, const msk_function *f, double *x, double *o, double mult)
{
    double d1, d2, v = msk_function_eval2(g->m, f, x[0], &d1, &d2);
    jet_apply(&g->S, o, x, mult * v, mult * d1, mult * d2);
}

/* Coordinate jets: the muscle's coordinates seeded as directions 0.., the
 * others constant; then each coupler's dependent from its independent
 * coordinate, as msk_kinematics sets it. */
static void set_coordinates(msk_native_geometry *g, const msk_muscle *mu, const double *q, int seeded)
{
    const msk_model *m = g->m;
    const int *coords = m->muscle_coords + mu->coord_adr;
    for (int c = 0; seeded && c < mu->ncoord; c++) g->qdir[coords[c]] = c;
    for (int k = 0; k < m->ncoord; k++) {
        g->qval[k] = q[k];
        if (g->qdir[k] >= 0) jet_seed(&g->S, jet_at(g, g->qj, k), q[k], g->qdir[k]);
        else jet_const(&g->S, jet_at(g, g->qj, k), q[k]);
    }
    for (int c = 0; c < m->ncoupler; c++) {
        const msk_coupler *cp = &m->couplers[c];
        double *dep = jet_at(g, g->qj, cp->dependent);
        jet_function(g, &m->functions[cp->fn], jet_at(g, g->qj, cp->independent), dep, cp->scale);
        g->qval[cp->dependent] = dep[0];
    }
    for (int c = 0; seeded && c < mu->ncoord; c++) g->qdir[coords[c]] = -1;
}

/* ---- bodies ----------------------------------------------------------------------- */
/* Slots of the muscle's bodies (their list order) and their factor jets,
 * directions ncoord + 3 slot + axis when seeded; the base body at identity.
 * Ground has no factors (the ScaleTool scales nothing on it). */
static void set_bodies(msk_native_geometry *g, int i, const double *factors, int seeded)
{
    const msk_model *m = g->m;
    const msk_muscle *mu = &m->muscles[i];
    const int *bodies = m->muscle_bodies + mu->body_adr;
    for (int k = 0; k < mu->nbody; k++) {
        int b = bodies[k];
        g->slot[b] = k;
        for (int e = 0; e < 3; e++) {
            double *s = slot_jet(g, k, SLOT_S + e);
            if (b == 0) jet_const(&g->S, s, 1.0);
            else if (seeded) jet_seed(&g->S, s, factors[3 * b + e], mu->ncoord + 3 * k + e);
            else jet_const(&g->S, s, factors[3 * b + e]);
        }
    }
    int base = g->slot[g->mus[i].base];
    jm_identity(g, slot_jet(g, base, SLOT_R));
    for (int e = 0; e < 3; e++) jet_const(&g->S, slot_jet(g, base, SLOT_P + e), 0.0);
}

/* An axis that never moves: no coordinate and a zero value. */
static int axis_is_still(const msk_model *m, const msk_transform_axis *ax)
{
    double v = msk_function_eval(m, &m->functions[ax->fn], 0.0, NULL);
    return ax->coord < 0 && v == 0.0;
}

/* Value jet of joint axis i: f(q) (or f(0)), a scaled translation times
 * (axis . parent factors), as scale.c multiplies its function. */
static void axis_value(msk_native_geometry *g, const msk_joint *jt, int i, double *sp, double *o, double *tmp)
{
    const msk_transform_axis *ax = &jt->axes[i];
    const msk_function *f = &g->m->functions[ax->fn];
    if (ax->coord >= 0) jet_function(g, f, jet_at(g, g->qj, ax->coord), o, 1.0);
    else jet_const(&g->S, o, msk_function_eval(g->m, f, 0.0, NULL));
    if (!msk_scale_translation_scales(g->m, jt, i)) return;
    jet_scale(&g->S, tmp, jet_at(g, sp, 0), ax->axis[0]);
    jet_axpy(&g->S, tmp, ax->axis[1], jet_at(g, sp, 1));
    jet_axpy(&g->S, tmp, ax->axis[2], jet_at(g, sp, 2));
    jet_mul(&g->S, o, o, tmp);
}

/* R_FM: successive body-fixed rotations (into R, 9 jets); t in F (3 jets).
 * Returns 0 when every translation axis is still (t = 0, not written). */
static int joint_motion(msk_native_geometry *g, const msk_joint *jt, double *sp, double *R, double *t)
{
    double *Ri = tmp_jet(g, 39), *prod = tmp_jet(g, 48), *v = tmp_jet(g, 57), *c = tmp_jet(g, 58),
           *s = tmp_jet(g, 59);
    int started = 0;
    for (int i = 0; i < 3; i++) {
        if (axis_is_still(g->m, &jt->axes[i])) continue;
        axis_value(g, jt, i, sp, v, c);
        jm_rotation(g, started ? Ri : R, jt->axes[i].axis, v, c, s);
        if (started) {
            jm_mul(g, prod, R, Ri);
            memcpy(R, prod, sizeof *R * 9 * (size_t)g->S.len);
        }
        started = 1;
    }
    if (!started) jm_identity(g, R);
    int moves = 0;
    for (int i = 3; i < 6; i++) {
        if (axis_is_still(g->m, &jt->axes[i])) continue;
        if (!moves) for (int e = 0; e < 3; e++) jet_const(&g->S, jet_at(g, t, e), 0.0);
        moves = 1;
        axis_value(g, jt, i, sp, v, c);
        for (int e = 0; e < 3; e++) jet_axpy(&g->S, jet_at(g, t, e), jt->axes[i].axis[e], v);
    }
    return moves;
}

/* The child body's pose from its parent's (kinematics.c's joint_kinematics):
 * X_child = X_parent X_PF X_FM(q) inverse(X_BM), offsets scaled by the
 * bodies they sit on (a ground parent has factors 1). */
static void joint_pose(msk_native_geometry *g, const msk_joint *jt)
{
    int ps = g->slot[jt->parent_body], cs = g->slot[jt->child_body];
    double *Rp = slot_jet(g, ps, SLOT_R), *pp = slot_jet(g, ps, SLOT_P), *sp = slot_jet(g, ps, SLOT_S);
    double *Rc = slot_jet(g, cs, SLOT_R), *pc = slot_jet(g, cs, SLOT_P), *sc = slot_jet(g, cs, SLOT_S);
    double *R_GF = tmp_jet(g, 0), *R_FM = tmp_jet(g, 9), *R_GM = tmp_jet(g, 18);
    double *off = tmp_jet(g, 27), *p_GF = tmp_jet(g, 30), *t = tmp_jet(g, 33), *p_GM = tmp_jet(g, 36);
    jm_mul_const(g, R_GF, Rp, jt->parent_rot, 0);
    jv_scaled(g, off, jt->parent_pos, sp);
    jm_affine(g, p_GF, Rp, off, pp);
    int moves = joint_motion(g, jt, sp, R_FM, t);
    jm_mul(g, R_GM, R_GF, R_FM);
    if (moves) jm_affine(g, p_GM, R_GF, t, p_GF);
    else memcpy(p_GM, p_GF, sizeof *p_GM * 3 * (size_t)g->S.len);
    jm_mul_const(g, Rc, R_GM, jt->child_rot, 1);
    jv_scaled(g, off, jt->child_pos, sc);
    jm_affine(g, t, Rc, off, NULL);
    for (int e = 0; e < 3; e++) jet_sub(&g->S, jet_at(g, pc, e), jet_at(g, p_GM, e), jet_at(g, t, e));
}

/* ---- the path ---------------------------------------------------------------------- */
/* Location jets of a point in its body frame, scaled as scale.c scales it:
 * fixed and conditional points per axis; a moving point's functions of a
 * coordinate by the factor along their axis (a constant axis stays). */
static void point_location(msk_native_geometry *g, const msk_path_point *pt, double *loc)
{
    double *s = slot_jet(g, g->slot[pt->body], SLOT_S);
    if (pt->type != MSK_POINT_MOVING) {
        jv_scaled(g, loc, pt->loc, s);
        return;
    }
    for (int a = 0; a < 3; a++) {
        double *o = jet_at(g, loc, a);
        const msk_function *f = &g->m->functions[pt->move_fn[a]];
        int k = pt->move_coord[a];
        if (k < 0) {
            jet_const(&g->S, o, msk_function_eval(g->m, f, 0.0, NULL));
            continue;
        }
        jet_function(g, f, jet_at(g, g->qj, k), o, 1.0);
        jet_mul(&g->S, o, o, jet_at(g, s, a));
    }
}

/* Sum of the distances between consecutive active points (path.c), into L. */
static void path_length(msk_native_geometry *g, const msk_muscle *mu, double *L)
{
    const jet_space *S = &g->S;
    double *loc = tmp_jet(g, 0), *x[2] = {tmp_jet(g, 3), tmp_jet(g, 6)}, *u = tmp_jet(g, 9),
           *uu = tmp_jet(g, 12), *len = tmp_jet(g, 13);
    int have = 0;
    jet_const(S, L, 0.0);
    for (int i = 0; i < mu->npoint; i++) {
        const msk_path_point *pt = &g->m->points[mu->point_adr + i];
        if (!msk_path_point_active(pt, g->qval)) continue;
        double *cur = x[have ? 1 : 0];
        int bs = g->slot[pt->body];
        point_location(g, pt, loc);
        jm_affine(g, cur, slot_jet(g, bs, SLOT_R), loc, slot_jet(g, bs, SLOT_P));
        if (have) {
            for (int e = 0; e < 3; e++) jet_sub(S, jet_at(g, u, e), jet_at(g, cur, e), jet_at(g, x[0], e));
            jet_mul(S, uu, u, u);
            jet_fma(S, uu, jet_at(g, u, 1), jet_at(g, u, 1));
            jet_fma(S, uu, jet_at(g, u, 2), jet_at(g, u, 2));
            /* A zero-length segment adds nothing, to the moment arms neither
               (path.c): its derivative is undefined. */
            if (uu[0] > 0.0) {
                jet_sqrt(S, len, uu);
                jet_add(S, L, L, len);
            }
            double *swap = x[0];
            x[0] = x[1];
            x[1] = swap;
        }
        have = 1;
    }
}

/* The muscle's path over the current jet space: L (a scratch jet). The
 * coordinates are seeded when the space has directions, the factors when
 * it has theirs too. */
static void muscle_length(msk_native_geometry *g, int i, const double *factors, const double *q, double *L)
{
    const msk_muscle *mu = &g->m->muscles[i];
    const ng_muscle *nm = &g->mus[i];
    set_coordinates(g, mu, q, g->S.nd > 0);
    set_bodies(g, i, factors, g->S.nd > mu->ncoord);
    for (int c = 0; c < nm->nchain; c++) joint_pose(g, &g->m->joints[g->chain[nm->chain_adr + c]]);
    path_length(g, mu, L);
    const int *bodies = g->m->muscle_bodies + mu->body_adr;
    for (int k = 0; k < mu->nbody; k++) g->slot[bodies[k]] = -1;
}

double msk_native_geometry_eval(msk_native_geometry *g, int muscle, const double *factors, const double *q,
                                double *moment_arms, double *dl_df, double *dR_dq, double *dR_df)
{
    const msk_muscle *mu = &g->m->muscles[muscle];
    int nc = mu->ncoord, nf = 3 * mu->nbody;
    int second = dR_dq || dR_df, first = second || moment_arms || dl_df, along_f = dl_df || dR_df;
    int nd = first ? nc + (along_f ? nf : 0) : 0;
    set_space(g, second ? nc : 0, nd);
    double *L = tmp_jet(g, TEMP_JETS - 1);
    muscle_length(g, muscle, factors, q, L);
    const double *grad = L + 1, *hess = L + 1 + nd;
    for (int c = 0; moment_arms && c < nc; c++) moment_arms[c] = -grad[c];
    for (int j = 0; dl_df && j < nf; j++) dl_df[j] = grad[nc + j];
    for (int c = 0; dR_dq && c < nc; c++)
        for (int k = 0; k < nc; k++) dR_dq[c * nc + k] = -hess[c * nd + k];
    for (int c = 0; dR_df && c < nc; c++)
        for (int j = 0; j < nf; j++) dR_df[c * nf + j] = -hess[c * nd + nc + j];
    return L[0];
}

double msk_native_geometry_velocity(const msk_native_geometry *g, int muscle, const double *qdot,
                                    const double *moment_arms, const double *dR_dq, const double *dR_df,
                                    double *dv_dq, double *dv_df)
{
    const msk_muscle *mu = &g->m->muscles[muscle];
    const int *coords = g->m->muscle_coords + mu->coord_adr;
    int nc = mu->ncoord, nf = 3 * mu->nbody;
    double v = 0.0;
    for (int c = 0; c < nc; c++) v -= moment_arms[c] * qdot[coords[c]];
    for (int k = 0; dv_dq && dR_dq && k < nc; k++) {
        dv_dq[k] = 0.0;
        for (int c = 0; c < nc; c++) dv_dq[k] -= dR_dq[c * nc + k] * qdot[coords[c]];
    }
    for (int j = 0; dv_df && dR_df && j < nf; j++) {
        dv_df[j] = 0.0;
        for (int c = 0; c < nc; c++) dv_df[j] -= dR_df[c * nf + j] * qdot[coords[c]];
    }
    return v;
}

/* Lambda's pose for muscle i: its coordinates 0, the others at default. */
static const double *lambda_pose(msk_native_geometry *g, int i)
{
    const msk_muscle *mu = &g->m->muscles[i];
    for (int k = 0; k < g->m->ncoord; k++) g->lambda_q[k] = g->m->coords[k].default_value;
    for (int c = 0; c < mu->ncoord; c++) g->lambda_q[g->m->muscle_coords[mu->coord_adr + c]] = 0.0;
    return g->lambda_q;
}

double msk_native_geometry_lambda(msk_native_geometry *g, int muscle, const double *factors, double *dlambda)
{
    const msk_muscle *mu = &g->m->muscles[muscle];
    int nc = mu->ncoord, nf = 3 * mu->nbody;
    set_space(g, 0, dlambda ? nc + nf : 0);
    double *L = tmp_jet(g, TEMP_JETS - 1), l0 = g->mus[muscle].l0;
    muscle_length(g, muscle, factors, lambda_pose(g, muscle), L);
    for (int j = 0; dlambda && j < nf; j++) dlambda[j] = L[1 + nc + j] / l0;
    return L[0] / l0;
}

void msk_native_geometry_sizes(const msk_native_geometry *g, int muscle, int *ncoord, int *nfactor)
{
    const msk_muscle *mu = &g->m->muscles[muscle];
    if (ncoord) *ncoord = mu->ncoord;
    if (nfactor) *nfactor = 3 * mu->nbody;
}

/* ---- creation -------------------------------------------------------------------- */
static int depth_of(const msk_model *m, int b)
{
    int n = 0;
    for (; b > 0; b = m->bodies[b].parent) n++;
    return n;
}

/* The base body (the shallowest of the muscle's bodies: its tree path's
 * lowest common ancestor) and the joints of the others, parents first. */
static void plan_chain(msk_native_geometry *g, int i, const int *order_of, int *joints)
{
    const msk_model *m = g->m;
    const msk_muscle *mu = &m->muscles[i];
    const int *bodies = m->muscle_bodies + mu->body_adr;
    ng_muscle *nm = &g->mus[i];
    nm->base = bodies[0];
    for (int k = 1; k < mu->nbody; k++)
        if (depth_of(m, bodies[k]) < depth_of(m, nm->base)) nm->base = bodies[k];
    int n = 0;
    for (int k = 0; k < mu->nbody; k++)
        if (bodies[k] != nm->base) joints[n++] = m->bodies[bodies[k]].joint;
    /* insertion sort by position in m->joint_order (a handful of joints) */
    for (int a = 1; a < n; a++)
        for (int b = a; b > 0 && order_of[joints[b]] < order_of[joints[b - 1]]; b--) {
            int t = joints[b];
            joints[b] = joints[b - 1];
            joints[b - 1] = t;
        }
    nm->nchain = n;
}

static int check_muscle(const msk_model *m, int i, msk_error *err)
{
    const msk_muscle *mu = &m->muscles[i];
    const char *name = MSK_NAME(m, mu->name);
    if (mu->ncoord > MSK_NATIVE_MAX_COORD || mu->ncoord + 3 * mu->nbody > MSK_NATIVE_MAX_DIR)
        return msk_error_set(err, "native geometry: muscle '%s' has %d coordinates and %d bodies (limits %d, %d "
                             "directions)", name, mu->ncoord, mu->nbody, MSK_NATIVE_MAX_COORD, MSK_NATIVE_MAX_DIR);
    if (mu->nbody < 1) return msk_error_set(err, "native geometry: muscle '%s' has no bodies", name);
    for (int c = 0; c < mu->ncoord; c++)
        if (msk_model_coupler_of(m, m->muscle_coords[mu->coord_adr + c]) >= 0)
            return msk_error_set(err, "native geometry: muscle '%s' lists coordinate '%s', which a coupler drives",
                                 name, MSK_NAME(m, m->coords[m->muscle_coords[mu->coord_adr + c]].name));
    return MSK_OK;
}

/* Muscle chains and the largest sizes, then every buffer. */
static int plan_all(msk_native_geometry *g, msk_error *err)
{
    const msk_model *m = g->m;
    int *order_of = malloc(sizeof *order_of * ((size_t)m->njoint + 1));
    g->chain = malloc(sizeof *g->chain * ((size_t)m->nmuscle_body + 1));
    if (!order_of || !g->chain) {
        free(order_of);
        return msk_error_set(err, "out of memory");
    }
    for (int o = 0; o < m->njoint; o++) order_of[m->joint_order[o]] = o;
    int adr = 0, status = MSK_OK;
    for (int i = 0; i < m->nmuscle && status == MSK_OK; i++) {
        status = check_muscle(m, i, err);
        if (status) break;
        const msk_muscle *mu = &m->muscles[i];
        g->mus[i].chain_adr = adr;
        plan_chain(g, i, order_of, g->chain + adr);
        adr += g->mus[i].nchain;
        int nd = mu->ncoord + 3 * mu->nbody, len = jet_space_of(mu->ncoord, nd).len;
        if (mu->nbody > g->maxslot) g->maxslot = mu->nbody;
        if (len > g->maxlen) g->maxlen = len;
    }
    free(order_of);
    return status;
}

static int allocate(msk_native_geometry *g, msk_error *err)
{
    const msk_model *m = g->m;
    size_t n = (size_t)m->ncoord + 1;
    size_t njet = (size_t)m->ncoord + (size_t)g->maxslot * SLOT_JETS + TEMP_JETS;
    g->slot = malloc(sizeof *g->slot * ((size_t)m->nbody + 1));
    g->qdir = malloc(sizeof *g->qdir * n);
    g->qval = malloc(sizeof *g->qval * n);
    g->lambda_q = malloc(sizeof *g->lambda_q * n);
    g->jets = malloc(sizeof *g->jets * njet * (size_t)(g->maxlen > 0 ? g->maxlen : 1));
    if (!g->slot || !g->qdir || !g->qval || !g->lambda_q || !g->jets) return msk_error_set(err, "out of memory");
    for (int b = 0; b < m->nbody; b++) g->slot[b] = -1;
    for (int k = 0; k < m->ncoord; k++) g->qdir[k] = -1;
    return MSK_OK;
}

/* l_mt(1, q = 0) of every muscle; a zero length would make lambda
 * meaningless. */
static int unit_lengths(msk_native_geometry *g, msk_error *err)
{
    const msk_model *m = g->m;
    double *ones = malloc(sizeof *ones * 3 * ((size_t)m->nbody + 1));
    if (!ones) return msk_error_set(err, "out of memory");
    for (int i = 0; i < 3 * m->nbody; i++) ones[i] = 1.0;
    int status = MSK_OK;
    for (int i = 0; i < m->nmuscle && status == MSK_OK; i++) {
        set_space(g, 0, 0);
        double *L = tmp_jet(g, TEMP_JETS - 1);
        muscle_length(g, i, ones, lambda_pose(g, i), L);
        g->mus[i].l0 = L[0];
        if (!(L[0] > 0.0))
            status = msk_error_set(err, "native geometry: muscle '%s' has length %g at q = 0",
                                   MSK_NAME(m, m->muscles[i].name), L[0]);
    }
    free(ones);
    return status;
}

msk_native_geometry *msk_native_geometry_create(const msk_model *m, msk_error *err)
{
    msk_native_geometry *g = calloc(1, sizeof *g);
    if (!g) { msk_error_set(err, "out of memory"); return NULL; }
    g->m = m;
    g->mus = calloc((size_t)m->nmuscle + 1, sizeof *g->mus);
    if (!g->mus) msk_error_set(err, "out of memory");
    if (!g->mus || plan_all(g, err) || allocate(g, err) || unit_lengths(g, err)) {
        msk_native_geometry_destroy(g);
        return NULL;
    }
    return g;
}

void msk_native_geometry_destroy(msk_native_geometry *g)
{
    if (!g) return;
    free(g->mus);
    free(g->chain);
    free(g->slot);
    free(g->qdir);
    free(g->qval);
    free(g->lambda_q);
    free(g->jets);
    free(g);
}
