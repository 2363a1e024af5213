/* skeleton_pass.h - the skeleton's equations, written once (private).
 *
 * Included by skeleton_value.c (DN = 0: plain values) and skeleton_tangent.c
 * (DN = MSK_SKELETON_CHUNK: forward-mode derivatives along that many
 * directions at once); SUFFIX names the instantiation's entry points.
 *
 * Everything is in ground coordinates, and motions are twists at the ground
 * origin (w, v0: a body point at x moves with v0 + w x x), so a rigid offset
 * between frames leaves a twist unchanged, an axis fixed in a frame moving
 * with twist V changes at V x s, and every degree of freedom of a joint
 * transmits the same wrench (the frames between them are massless):
 *   forward:  V_child = V_parent + sum s_i thd_i,
 *             A_child = A_parent + sum (s_i thdd_i + (V_before_i x s_i) thd_i),
 *             over a joint's translations (along F's axes), then rotations
 *             (about the axis after the rotations before it, through M);
 *   body:     W = (n_c + c x f, f), f = m (a_c - g), n_c = I a + w x I w,
 *             minus the contact forces on it (p x F, F);
 *   backward: W_joint = W_body + sum W_joint(children),
 *             tau_k = S_k . W_joint, S_k = sum over the axes k drives of
 *             f_i'(q_k) (axis . s_parent for scaled translations) s_i.
 * A joint axis i driven by coordinate k moves by th_i = mult f_i(q_k), so
 * thd_i = mult f_i' qd_k and thdd_i = mult (f_i' qdd_k + f_i'' qd_k^2); its
 * derivatives need f_i''' (msk_function_eval3). */
#include <float.h>
#include <stdint.h>
#include <string.h>

#include "dual.h"
#include "mat3.h"
#include "msk/function.h"
#include "skeleton_internal.h"

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define ENTRY(name) CAT(name, SUFFIX)

/* The per-body state, as one field list so that the derivative pass can
 * read the value pass's work (the same fields as plain doubles; a dn of
 * DN = 0 is a struct of one double, laid out as a double). */
#define BODY_STATE_FIELDS(T)                                                   \
    T phi[3];        /* tangent of R as an angular vector                   */ \
    T p[3];          /* origin in ground                                    */ \
    T V[6], A[6];    /* twist and its rate at the ground origin             */ \
    T W[6];          /* wrench (n at the origin, f): body, then the whole     \
                        subtree after the backward pass                     */ \
    T mass, com[3];  /* scaled mass, mass centre (body frame)               */ \
    T inertia[6];    /* scaled central inertia, body frame                  */ \
    T cg[3];         /* mass centre in ground                               */

typedef struct body_state {
    double R[9];             /* body -> ground                               */
    BODY_STATE_FIELDS(dn)
} body_state;

typedef struct pass_work {
    body_state *body;        /* nbody                                        */
    dn *S;                   /* ncoord x 6: coordinate twists (w, v0)        */
    dn *x, *xd, *xdd;        /* ncoord: q, qdot, qddot after the couplers    */
    dn *s;                   /* nbody x 3: factors                           */
    dn *out;                 /* noutput                                      */
} pass_work;

static size_t align64(size_t n) { return (n + 63) & ~(size_t)63; }

/* Byte offsets of the body array and of the dn block for the given sizes of
 * a body state and of a dn (both instantiations lay their work out so). */
static size_t work_layout(const msk_skeleton *sk, size_t body_size, size_t dn_size, size_t *dn_offset)
{
    const msk_skeleton_layout *L = &sk->L;
    size_t ndn = (size_t)(6 + 3) * (size_t)L->ncoord + 3 * (size_t)L->nbody + (size_t)L->noutput;
    *dn_offset = align64((size_t)L->nbody * body_size);
    return 64 + *dn_offset + align64(ndn * dn_size);
}

static size_t pass_work_size(const msk_skeleton *sk)
{
    size_t off;
    return work_layout(sk, sizeof(body_state), sizeof(dn), &off);
}

static char *aligned_base(void *base) { return (char *)(((uintptr_t)base + 63) & ~(uintptr_t)63); }

static void pass_work_map(const msk_skeleton *sk, void *base, pass_work *w)
{
    const msk_skeleton_layout *L = &sk->L;
    size_t off;
    work_layout(sk, sizeof(body_state), sizeof(dn), &off);
    char *p = aligned_base(base);
    w->body = (body_state *)p;
    dn *d = (dn *)(p + off);
    w->S = d; d += 6 * L->ncoord;
    w->x = d; d += L->ncoord;
    w->xd = d; d += L->ncoord;
    w->xdd = d; d += L->ncoord;
    w->s = d; d += 3 * L->nbody;
    w->out = d;
}

size_t ENTRY(skeleton_work_size_)(const msk_skeleton *sk) { return pass_work_size(sk); }

/* ---- shape: mass properties from the factors ------------------------------ */
/* SimTK::isNumericallyEqual, as the ScaleTool decides "uniform". */
static int numerically_equal(double a, double b)
{
    double scale = fmax(fmax(fabs(a), fabs(b)), 1.0);
    return fabs(a - b) <= scale * pow(DBL_EPSILON, 0.875);
}

static int cylinder_axis(const double I[6])
{
    if (I[0] <= I[1]) return I[0] <= I[2] ? 0 : 2;
    return I[1] <= I[2] ? 1 : 2;
}

/* Products of inertia: I0_xy sx sy k (and xz, yz), k the mass ratio. */
static void scale_products(const double I0[6], const dn s[3], const dn *k, dn I[6])
{
    static const int pa[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (int i = 0; i < 3; i++) {
        dn t;
        dn_mul(&t, &s[pa[i][0]], &s[pa[i][1]]);
        dn_scale(&t, &t, I0[3 + i]);
        dn_mul(&I[3 + i], &t, k);
    }
}

/* Body::scaleInertialProperties (opensim-geometry.md section 4), as
 * msk_scale did it: |sx sy sz| for the mass, the inertia exactly when the
 * factors are equal, else as a cylinder along the axis of least inertia. */
static void shape_scaletool(const msk_body *b0, const dn s[3], dn *mass, dn I[6])
{
    const double *I0 = b0->inertia;
    double m0 = b0->mass;
    dn ms;
    dn_mul(&ms, &s[0], &s[1]);
    dn_mul(&ms, &ms, &s[2]);
    dn_fabs(&ms, &ms);
    dn_scale(mass, &ms, m0);
    if (mass->v <= DBL_EPSILON) {
        for (int i = 0; i < 6; i++) dn_const(&I[i], 0.0);
        return;
    }
    if (numerically_equal(s[0].v, s[1].v) && numerically_equal(s[1].v, s[2].v)) {
        dn k, t;
        dn_mul(&k, &s[0], &s[0]);
        for (int i = 0; i < 6; i++) {
            dn_scale(&t, &ms, I0[i]);
            dn_mul(&I[i], &t, &k);
        }
        return;
    }
    int axis = cylinder_axis(I0);
    double term = 2.0 * I0[axis] / m0;
    double radius = term < 0.0 ? 0.0 : sqrt(term);
    int oa = axis == 0 ? 1 : 0;
    term = 12.0 * (I0[oa] - 0.25 * m0 * radius * radius) / m0;
    double length0 = term < 0.0 ? 0.0 : sqrt(term);
    int o1 = (axis + 1) % 3, o2 = (axis + 2) % 3;
    if (o1 > o2) { int t = o1; o1 = o2; o2 = t; }
    dn length, rad_sqr, side, t;
    dn_scale(&length, &s[axis], length0);
    dn_scale(&rad_sqr, &s[o1], radius);
    dn_scale(&rad_sqr, &rad_sqr, radius);
    dn_mul(&rad_sqr, &rad_sqr, &s[o2]);
    dn_mul(&side, &length, &length);
    dn_div_const(&side, &side, 12.0);
    dn_axpy(&side, 0.25, &rad_sqr);
    dn_mul(&side, mass, &side);
    dn_mul(&t, mass, &rad_sqr);
    dn_scale(&I[axis], &t, 0.5);
    I[o1] = side;
    I[o2] = side;
    scale_products(I0, s, &ms, I);
}

/* predictive-simulation.md section 1.3: m = m0 r, r = sx sy sz; the root body
 * (pelvis) I = r I0 (sy sz, sx sz, sx sy), the others r I0 (sy^2, sx sz, sy^2). */
static void shape_paper(const msk_body *b0, int root, const dn s[3], dn *mass, dn I[6])
{
    static const int root_pair[3][2] = {{1, 2}, {0, 2}, {0, 1}};
    static const int limb_pair[3][2] = {{1, 1}, {0, 2}, {1, 1}};
    const int (*pair)[2] = root ? root_pair : limb_pair;
    dn r;
    dn_mul(&r, &s[0], &s[1]);
    dn_mul(&r, &r, &s[2]);
    dn_scale(mass, &r, b0->mass);
    for (int i = 0; i < 3; i++) {
        dn t;
        dn_scale(&t, &r, b0->inertia[i]);
        dn_mul(&t, &t, &s[pair[i][0]]);
        dn_mul(&I[i], &t, &s[pair[i][1]]);
    }
    scale_products(b0->inertia, s, &r, I);
}

static void shape_body(const msk_model *m, msk_shape_rule rule, int b, const dn s[3], dn *mass,
                       dn com[3], dn I[6])
{
    const msk_body *b0 = &m->bodies[b];
    for (int e = 0; e < 3; e++) dn_scale(&com[e], &s[e], b0->com[e]);
    if (rule == MSK_SHAPE_PAPER) shape_paper(b0, b0->parent == 0, s, mass, I);
    else shape_scaletool(b0, s, mass, I);
}

/* ---- contact --------------------------------------------------------------- */
/* contact.h's force law on centre c of a sphere on a body moving with twist
 * (w, v0): contact point pt and force F on the body. */
static void sphere_force(const msk_contact_params *P, double radius, const dn c[3], const dn w[3],
                         const dn v0[3], dn pt[3], dn F[3])
{
    dn d, vp[3], vn, t, u, fh, fn, vslip, ff;
    dn_neg(&d, &c[1]);
    dn_add_const(&d, &d, radius);                  /* d = r - c_y            */
    pt[0] = c[0];
    pt[2] = c[2];
    dn_scale(&t, &d, 0.5);
    dn_add_const(&pt[1], &c[1], -radius);
    dn_add(&pt[1], &pt[1], &t);                    /* c_y - r + d/2          */
    v3_copy(vp, v0);
    v3_cross_add(vp, w, pt);                       /* station velocity at pt */
    dn_neg(&vn, &vp[1]);

    double k = 0.5 * cbrt(P->stiffness * P->stiffness);  /* stiffness^(2/3) / 2 */
    double cf = P->constant_contact_force, c_hc = P->dissipation;
    dn_mul(&t, &d, &d);
    dn_add_const(&t, &t, cf);
    dn_sqrt(&t, &t);
    dn_sqrt(&u, &t);
    dn_mul(&t, &t, &u);                            /* (sqrt(d^2 + cf))^(3/2) */
    dn_scale(&fh, &t, (4.0 / 3.0) * k * sqrt(radius * k));
    dn_scale(&u, &d, P->hertz_smoothing);
    dn_tanh(&u, &u);
    dn_scale(&u, &u, 0.5);
    dn_add_const(&u, &u, 0.5);
    dn_mul(&fh, &fh, &u);                          /* smooth Hertz force     */
    dn_scale(&t, &vn, 1.5 * c_hc);
    dn_add_const(&t, &t, 1.0);
    dn_mul(&fn, &fh, &t);
    dn_add_const(&u, &vn, 2.0 / (3.0 * c_hc));
    dn_scale(&u, &u, P->hunt_crossley_smoothing);
    dn_tanh(&u, &u);
    dn_scale(&u, &u, 0.5);
    dn_add_const(&u, &u, 0.5);
    dn_mul(&fn, &fn, &u);                          /* smooth Hunt-Crossley   */

    dn_mul(&t, &vp[0], &vp[0]);
    dn_fma(&t, &vp[2], &vp[2]);
    dn_add_const(&t, &t, cf);
    dn_sqrt(&vslip, &t);
    dn vr, g, h;
    dn_scale(&vr, &vslip, 1.0 / P->transition_velocity);
    double us = P->static_friction, ud = P->dynamic_friction;
    dn_mul(&g, &vr, &vr);
    dn_add_const(&g, &g, 1.0);
    dn_const(&h, 2.0 * (us - ud));
    dn_div(&g, &h, &g);
    dn_add_const(&g, &g, ud);                      /* ud + 2(us-ud)/(1+vr^2) */
    if (vr.v < 1.0) dn_mul(&g, &g, &vr);           /* min(vr, 1)             */
    dn_axpy(&g, P->viscous_friction, &vslip);
    dn_mul(&ff, &fn, &g);
    dn_div(&t, &ff, &vslip);
    dn_mul(&F[0], &t, &vp[0]);
    dn_neg(&F[0], &F[0]);
    F[1] = fn;
    dn_mul(&F[2], &t, &vp[2]);
    dn_neg(&F[2], &F[2]);
}

/* ---- kinematics and motion of one joint ------------------------------------ */
typedef struct axis_motion {
    int active;               /* driven by a coordinate                      */
    dn th, thd, thdd;         /* displacement, rate, acceleration            */
    dn slope;                 /* d th / d q_k                                */
} axis_motion;

static void axis_motions(const msk_skeleton *sk, const pass_work *w, int ji, const dn *sp,
                         axis_motion ax[6])
{
    const msk_model *m = sk->m;
    const msk_joint *jt = &m->joints[ji];
    for (int i = 0; i < 6; i++) {
        const msk_transform_axis *a = &jt->axes[i];
        const msk_function *f = &m->functions[a->fn];
        axis_motion *o = &ax[i];
        dn mult;
        dn_const(&mult, 1.0);
        if (i >= 3 && sk->translation_scaled[6 * ji + i]) {
            dn_scale(&mult, &sp[0], a->axis[0]);
            dn_axpy(&mult, a->axis[1], &sp[1]);
            dn_axpy(&mult, a->axis[2], &sp[2]);
        }
        o->active = a->coord >= 0;
        if (!o->active) {
            dn_scale(&o->th, &mult, msk_function_eval(m, f, 0.0, NULL));
            continue;
        }
        const dn *x = &w->x[a->coord], *xd = &w->xd[a->coord], *xdd = &w->xdd[a->coord];
        double f1, f2, f3, f0 = msk_function_eval3(m, f, x->v, &f1, &f2, &f3);
        dn fx, f1x, f2x, t;
        dn_apply(&fx, x, f0, f1);
        dn_apply(&f1x, x, f1, f2);
        dn_apply(&f2x, x, f2, f3);
        dn_mul(&o->th, &mult, &fx);
        dn_mul(&o->slope, &mult, &f1x);
        dn_mul(&o->thd, &o->slope, xd);
        dn_mul(&t, &f2x, xd);
        dn_mul(&t, &t, xd);
        dn_fma(&t, &f1x, xdd);
        dn_mul(&o->thdd, &mult, &t);
    }
}

/* A degree of freedom with unit twist s moves the frame: A += s thdd +
 * (V x s) thd, V += s thd; and S_k += slope s. */
static void move_along(dn V[6], dn A[6], const dn s[6], const axis_motion *ax, dn *S)
{
    dn vxs[6];
    v3_cross(vxs, V, s);                     /* w x s_w                      */
    v3_cross(vxs + 3, V, s + 3);             /* w x s_v + v x s_w            */
    v3_cross_add(vxs + 3, V + 3, s);
    for (int e = 0; e < 6; e++) {
        dn_fma(&A[e], &s[e], &ax->thdd);
        dn_fma(&A[e], &vxs[e], &ax->thd);
        dn_fma(&V[e], &s[e], &ax->thd);
        dn_fma(&S[e], &s[e], &ax->slope);
    }
}

/* Pose (and with motion != 0 twist, its rate and the coordinate twists) of
 * the joint's child from its parent's. */
static void joint_pass(const msk_skeleton *sk, pass_work *w, int ji, int motion)
{
    const msk_model *m = sk->m;
    const msk_joint *jt = &m->joints[ji];
    const body_state *P = &w->body[jt->parent_body];
    body_state *C = &w->body[jt->child_body];
    const dn *sp = &w->s[3 * jt->parent_body], *sc = &w->s[3 * jt->child_body];

    double R_GF[9];
    mat_mul(P->R, jt->parent_rot, R_GF);
    dn off[3], t[3], p_F[3], p_M[3];
    for (int e = 0; e < 3; e++) dn_scale(&off[e], &sp[e], jt->parent_pos[e]);
    rot_apply(t, P->R, P->phi, off);
    v3_add(p_F, P->p, t);

    axis_motion ax[6];
    axis_motions(sk, w, ji, sp, ax);
    dn tr[3];
    for (int e = 0; e < 3; e++) {
        dn_const(&tr[e], 0.0);
        for (int i = 3; i < 6; i++) dn_axpy(&tr[e], jt->axes[i].axis[e], &ax[i].th);
    }
    rot_apply(t, R_GF, P->phi, tr);
    v3_add(p_M, p_F, t);

    dn V[6], A[6];
    if (motion) {
        memcpy(V, P->V, sizeof V);
        memcpy(A, P->A, sizeof A);
        for (int c = 0; c < jt->ncoord; c++)
            for (int e = 0; e < 6; e++) dn_const(&w->S[6 * (jt->coord_adr + c) + e], 0.0);
        for (int i = 3; i < 6; i++) {
            if (!ax[i].active) continue;
            dn s[6];
            v3_const(s, (double[3]){0, 0, 0});
            rot_apply_const(s + 3, R_GF, P->phi, jt->axes[i].axis);
            move_along(V, A, s, &ax[i], &w->S[6 * jt->axes[i].coord]);
        }
    }

    /* Rotations: axis i is fixed in the frame after rotations 0..i-1. */
    double R_FM[9], Rt[9];
    memcpy(R_FM, mat3_identity, sizeof R_FM);
    dn phi[3];
    v3_copy(phi, P->phi);
    for (int i = 0; i < 3; i++) {
        const double *a = jt->axes[i].axis;
        double a_f[3], u_g[3];
        mat_vec(R_FM, a, a_f);
        mat_vec(R_GF, a_f, u_g);
        if (motion && ax[i].active) {
            dn s[6];
            rot_apply_const(s, mat3_identity, phi, u_g);   /* u with tangent phi x u */
            v3_cross(s + 3, p_M, s);                   /* p_M x u                */
            move_along(V, A, s, &ax[i], &w->S[6 * jt->axes[i].coord]);
        }
        for (int e = 0; e < 3; e++) dn_tan_axpy(&phi[e], u_g[e], &ax[i].th);
        if (ax[i].th.v != 0.0) {
            double Ri[9];
            axis_rotation(a, ax[i].th.v, Ri);
            mat_mul(R_FM, Ri, Rt);
            memcpy(R_FM, Rt, sizeof Rt);
        }
    }
    double R_GM[9];
    mat_mul(R_GF, R_FM, R_GM);
    mat_mul_transpose(R_GM, jt->child_rot, C->R);
    v3_copy(C->phi, phi);
    for (int e = 0; e < 3; e++) dn_scale(&off[e], &sc[e], jt->child_pos[e]);
    rot_apply(t, C->R, C->phi, off);
    v3_sub(C->p, p_M, t);
    if (motion) {
        memcpy(C->V, V, sizeof V);
        memcpy(C->A, A, sizeof A);
    }
}

static void ground_state(pass_work *w)
{
    body_state *G = &w->body[0];
    memcpy(G->R, mat3_identity, sizeof G->R);
    for (int e = 0; e < 3; e++) {
        dn_const(&G->phi[e], 0.0);
        dn_const(&G->p[e], 0.0);
    }
    for (int e = 0; e < 6; e++) {
        dn_const(&G->V[e], 0.0);
        dn_const(&G->A[e], 0.0);
    }
}

/* q, qdot, qddot with every coupler's dependent coordinate set from its
 * independent one (q_d = k f(q_i), its rate and acceleration). */
static void apply_couplers(const msk_model *m, pass_work *w)
{
    for (int c = 0; c < m->ncoupler; c++) {
        const msk_coupler *cp = &m->couplers[c];
        const dn *x = &w->x[cp->independent], *xd = &w->xd[cp->independent], *xdd = &w->xdd[cp->independent];
        double f1, f2, f3, f0 = msk_function_eval3(m, &m->functions[cp->fn], x->v, &f1, &f2, &f3);
        dn g1, g2, t;
        dn_apply(&w->x[cp->dependent], x, cp->scale * f0, cp->scale * f1);
        dn_apply(&g1, x, cp->scale * f1, cp->scale * f2);
        dn_apply(&g2, x, cp->scale * f2, cp->scale * f3);
        dn_mul(&w->xd[cp->dependent], &g1, xd);
        dn_mul(&t, &g2, xd);
        dn_mul(&t, &t, xd);
        dn_fma(&t, &g1, xdd);
        w->xdd[cp->dependent] = t;
    }
}

/* ---- the body wrenches ------------------------------------------------------ */
static void body_wrench(const msk_model *m, body_state *B)
{
    dn rc[3], vc[3], ac[3], f[3], wb[3], ab[3], Iw_b[3], Ia_b[3], Iw[3], Ia[3], n[3];
    rot_apply(rc, B->R, B->phi, B->com);
    v3_add(B->cg, B->p, rc);
    const dn *w = B->V, *v0 = B->V + 3, *al = B->A, *a0 = B->A + 3;
    v3_copy(vc, v0);
    v3_cross_add(vc, w, B->cg);
    v3_copy(ac, a0);
    v3_cross_add(ac, al, B->cg);
    v3_cross_add(ac, w, vc);
    for (int e = 0; e < 3; e++) {
        dn_add_const(&ac[e], &ac[e], -m->gravity[e]);
        dn_mul(&f[e], &B->mass, &ac[e]);
    }
    rot_apply_transpose(wb, B->R, B->phi, w);
    rot_apply_transpose(ab, B->R, B->phi, al);
    static const int sym[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};
    for (int e = 0; e < 3; e++) {
        dn_mul(&Iw_b[e], &B->inertia[sym[e][0]], &wb[0]);
        dn_mul(&Ia_b[e], &B->inertia[sym[e][0]], &ab[0]);
        for (int k = 1; k < 3; k++) {
            dn_fma(&Iw_b[e], &B->inertia[sym[e][k]], &wb[k]);
            dn_fma(&Ia_b[e], &B->inertia[sym[e][k]], &ab[k]);
        }
    }
    rot_apply(Iw, B->R, B->phi, Iw_b);
    rot_apply(Ia, B->R, B->phi, Ia_b);
    v3_copy(n, Ia);
    v3_cross_add(n, w, Iw);
    v3_cross_add(n, B->cg, f);
    v3_copy(B->W, n);
    v3_copy(B->W + 3, f);
}

/* Contact forces act on their bodies (W -= (p x F, F)) and sum per foot into
 * the outputs; only spheres on bodies the pass moves (flags, skeleton_flags). */
static void contact_wrenches(const msk_skeleton *sk, pass_work *w, const unsigned char *flags)
{
    const msk_skeleton_layout *L = &sk->L;
    dn *grf = &w->out[L->grf], *grm = &w->out[L->grm];
    for (int e = 0; e < 12; e++) dn_const(&grf[e], 0.0);
    for (int i = 0; i < sk->contact.nsphere; i++) {
        const msk_contact_sphere *sph = &sk->contact.spheres[i];
        if (!(skeleton_flags(flags, sph->body) & SKELETON_FORWARD)) continue;
        body_state *B = &w->body[sph->body];
        dn c[3], t[3], pt[3], F[3], M[3];
        rot_apply_const(t, B->R, B->phi, sph->loc);
        v3_add(c, B->p, t);
        sphere_force(&sk->contact.params, sph->radius, c, B->V, B->V + 3, pt, F);
        v3_cross(M, pt, F);
        v3_sub(B->W, B->W, M);
        v3_sub(B->W + 3, B->W + 3, F);
        v3_add(grf + 3 * sph->foot, grf + 3 * sph->foot, F);
        v3_add(grm + 3 * sph->foot, grm + 3 * sph->foot, M);
    }
}

/* Lane l of the pass differentiates along direction lane_dir[l] (-1: none;
 * lane_dir NULL: values only). */
static void seed_inputs(const msk_skeleton *sk, pass_work *w, const double *q, const double *qdot,
                        const double *qddot, const double *factors, const int *lane_dir)
{
    int nc = sk->L.ncoord;
    for (int k = 0; k < nc; k++) {
        dn_const(&w->x[k], q[k]);
        dn_const(&w->xd[k], qdot[k]);
        dn_const(&w->xdd[k], qddot[k]);
    }
    for (int e = 0; e < 3; e++) dn_const(&w->s[e], 1.0);
    for (int i = 3; i < 3 * sk->L.nbody; i++) dn_const(&w->s[i], factors[i]);
#if DN > 0
    for (int l = 0; lane_dir && l < DN; l++) {
        int d = lane_dir[l];
        if (d < 0) continue;
        dn *x = d < nc ? &w->x[d] : d < 2 * nc ? &w->xd[d - nc] : &w->s[3 + d - 2 * nc];
        x->t[l] = 1.0;
    }
#else
    (void)lane_dir;
#endif
}

/* height at q = 0 (spec 1.1): kinematics of the joints above humerus_r and
 * toes_r only, before the main pass. */
static void height_pass(const msk_skeleton *sk, pass_work *w, dn *height)
{
    const msk_model *m = sk->m;
    if (sk->height_top < 0) {
        dn_const(height, NAN);
        return;
    }
    for (int k = 0; k < m->ncoord; k++) {
        /* q = 0 for every coordinate (couplers then set their dependents). */
        dn_const(&w->x[k], 0.0);
        dn_const(&w->xd[k], 0.0);
        dn_const(&w->xdd[k], 0.0);
    }
    apply_couplers(m, w);
    ground_state(w);
    for (int i = 0; i < sk->nheight_joint; i++) joint_pass(sk, w, sk->height_joints[i], 0);
    dn_sub(height, &w->body[sk->height_top].p[1], &w->body[sk->height_bottom].p[1]);
    dn_scale(height, height, 1.30);
}

#if DN > 0
/* The value pass's work seen from the derivative pass (same layout with
 * doubles): values of bodies the chunk does not move. */
typedef struct body_values {
    double R[9];
    BODY_STATE_FIELDS(double)
} body_values;

typedef struct value_view {
    const body_values *body;
    const double *S;
} value_view;

static void value_view_map(const msk_skeleton *sk, const void *base, value_view *v)
{
    size_t off;
    work_layout(sk, sizeof(body_values), sizeof(double), &off);
    const char *p = aligned_base((void *)base);
    v->body = (const body_values *)p;
    v->S = (const double *)(p + off);
}

/* A body the chunk does not move: zero wrench tangent (its subtree's
 * tangents collect there); for a parent of moved bodies also its pose and
 * motion (values, zero tangents), which they build on. */
static void import_unmoved(body_state *B, const body_values *v, int flags)
{
    for (int e = 0; e < 6; e++) dn_const(&B->W[e], 0.0);
    if (!(flags & SKELETON_BOUNDARY)) return;
    memcpy(B->R, v->R, sizeof B->R);
    for (int e = 0; e < 3; e++) {
        dn_const(&B->phi[e], 0.0);
        dn_const(&B->p[e], v->p[e]);
    }
    for (int e = 0; e < 6; e++) {
        dn_const(&B->V[e], v->V[e]);
        dn_const(&B->A[e], v->A[e]);
    }
}
#endif

/* tau_k = S_k . W_joint of coordinate k; for a joint the chunk does not move
 * only W carries tangents (S from the value pass). */
static void coordinate_force(const pass_work *w, const body_state *C, int k, int flags, const double *S_value,
                             dn *tau)
{
    const dn *S = &w->S[6 * k];
    if (flags & SKELETON_FORWARD) {
        dn t;
        v3_dot(tau, S, C->W);
        v3_dot(&t, S + 3, C->W + 3);
        dn_add(tau, tau, &t);
        return;
    }
    dn_const(tau, 0.0);
    if (flags & SKELETON_TOUCHED)
        for (int e = 0; e < 6; e++) dn_tan_axpy(tau, S_value[6 * k + e], &C->W[e]);
}

/* The inverse dynamics; flags (NULL: every body) and values (the value
 * pass's work, derivative chunks only) restrict the work to the bodies a
 * chunk's directions move. */
static void main_pass(const msk_skeleton *sk, pass_work *w, const unsigned char *flags, const void *values)
{
    const msk_model *m = sk->m;
    const msk_skeleton_layout *L = &sk->L;
    const double *S_value = NULL;
#if DN > 0
    value_view vv = {0};
    if (values) {
        value_view_map(sk, values, &vv);
        S_value = vv.S;
    }
#else
    (void)values;
#endif
    apply_couplers(m, w);
    ground_state(w);
    for (int o = 0; o < m->njoint; o++) {
        int ji = m->joint_order[o], c = m->joints[ji].child_body, f = skeleton_flags(flags, c);
        if (f & SKELETON_FORWARD) joint_pass(sk, w, ji, 1);
#if DN > 0
        else if ((f & SKELETON_TOUCHED) && values) import_unmoved(&w->body[c], &vv.body[c], f);
#endif
    }
    dn_const(&w->out[L->body_mass], 0.0);
    for (int b = 1; b < L->nbody; b++) {
        body_state *B = &w->body[b];
        dn *origin = &w->out[L->origin + 3 * (b - 1)];
        if (!(skeleton_flags(flags, b) & SKELETON_FORWARD)) {
            for (int e = 0; e < 3; e++) dn_const(&origin[e], 0.0);
            continue;
        }
        shape_body(m, sk->rule, b, &w->s[3 * b], &B->mass, B->com, B->inertia);
        body_wrench(m, B);
        dn_add(&w->out[L->body_mass], &w->out[L->body_mass], &B->mass);
        v3_copy(origin, B->p);
    }
    contact_wrenches(sk, w, flags);
    for (int o = m->njoint - 1; o >= 0; o--) {
        const msk_joint *jt = &m->joints[m->joint_order[o]];
        body_state *C = &w->body[jt->child_body];
        int f = skeleton_flags(flags, jt->child_body);
        for (int c = 0; c < jt->ncoord; c++)
            coordinate_force(w, C, jt->coord_adr + c, f, S_value, &w->out[L->tau + jt->coord_adr + c]);
        if (jt->parent_body > 0 && (f & SKELETON_TOUCHED))
            for (int e = 0; e < 6; e++)
                dn_add(&w->body[jt->parent_body].W[e], &w->body[jt->parent_body].W[e], &C->W[e]);
    }
}

#if DN == 0
void skeleton_eval_value(const msk_skeleton *sk, void *work, skeleton_height_cache *cache, const double *q,
                         const double *qdot, const double *qddot, const double *factors, double *out)
{
    pass_work w;
    dn height;
    size_t nf = 3 * (size_t)sk->L.nbody;
    pass_work_map(sk, work, &w);
    /* The height depends on the factors alone: reuse it for the same bytes. */
    if (cache->valid && !memcmp(cache->factors, factors, nf * sizeof *factors)) {
        dn_const(&height, cache->height);
    } else {
        seed_inputs(sk, &w, q, qdot, qddot, factors, NULL);
        height_pass(sk, &w, &height);
        memcpy(cache->factors, factors, nf * sizeof *factors);
        cache->height = height.v;
        cache->valid = 1;
    }
    seed_inputs(sk, &w, q, qdot, qddot, factors, NULL);
    main_pass(sk, &w, NULL, NULL);
    w.out[sk->L.height] = height;
    if (out)
        for (int i = 0; i < sk->L.noutput; i++) out[i] = w.out[i].v;
}

/* Wrench at the origin of body B for twist rate a with no velocity:
 * f = m (a0 + al x cg), n = I al + cg x f. */
static void inertia_times(const body_state *B, const double a[6], double W[6])
{
    static const int sym[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};
    double cg[3], ab[3], Iab[3], Ia[3];
    for (int e = 0; e < 3; e++) cg[e] = B->cg[e].v;
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        W[3 + e] = B->mass.v * (a[3 + e] + a[e1] * cg[e2] - a[e2] * cg[e1]);
    }
    for (int e = 0; e < 3; e++) ab[e] = B->R[e] * a[0] + B->R[3 + e] * a[1] + B->R[6 + e] * a[2];
    for (int e = 0; e < 3; e++)
        Iab[e] = B->inertia[sym[e][0]].v * ab[0] + B->inertia[sym[e][1]].v * ab[1] +
                 B->inertia[sym[e][2]].v * ab[2];
    mat_vec(B->R, Iab, Ia);
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        W[e] = Ia[e] + cg[e1] * W[3 + e2] - cg[e2] * W[3 + e1];
    }
}

/* d V_b / d qd_l for a coordinate l that moves b: S_l, plus slope S_d for a
 * coupler's dependent d that moves b (l its independent); 0 for dependents.
 * (A coupler's independent that moves only the dependent's bodies is listed
 * with them: body_coords.) */
static int body_speed_twist(const msk_skeleton *sk, const pass_work *w, int b, int l, double S[6])
{
    const msk_model *m = sk->m;
    int any = 0;
    for (int e = 0; e < 6; e++) S[e] = 0.0;
    if (m->ncoupler && msk_model_coupler_of(m, l) >= 0) return 0;
    if (m->body_coord[b * m->ncoord + l]) {
        for (int e = 0; e < 6; e++) S[e] = w->S[6 * l + e].v;
        any = 1;
    }
    for (int c = 0; c < m->ncoupler; c++) {
        const msk_coupler *cp = &m->couplers[c];
        if (cp->independent != l || !m->body_coord[b * m->ncoord + cp->dependent]) continue;
        double slope;
        msk_function_eval(m, &m->functions[cp->fn], w->x[l].v, &slope);
        for (int e = 0; e < 6; e++) S[e] += cp->scale * slope * w->S[6 * cp->dependent + e].v;
        any = 1;
    }
    return any;
}

/* Spatial inertia about the ground origin, in ground: mass, first moment
 * h = m c and rotational inertia J = I_c + m ((c.c) 1 - c c^T), so that a
 * twist rate a gives n = J al + h x a0, f = m a0 + al x h. Sums over bodies
 * are the composite inertias. */
typedef struct spatial_inertia {
    double m, h[3], J[9];
} spatial_inertia;

static void body_spatial_inertia(const body_state *B, spatial_inertia *I)
{
    static const int sym[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};
    double c[3], RI[9], cc;
    for (int e = 0; e < 3; e++) c[e] = B->cg[e].v;
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    I->m = B->mass.v;
    for (int e = 0; e < 3; e++) I->h[e] = I->m * c[e];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            RI[3 * i + j] = B->R[3 * i] * B->inertia[sym[0][j]].v + B->R[3 * i + 1] * B->inertia[sym[1][j]].v +
                            B->R[3 * i + 2] * B->inertia[sym[2][j]].v;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double v = RI[3 * i] * B->R[3 * j] + RI[3 * i + 1] * B->R[3 * j + 1] + RI[3 * i + 2] * B->R[3 * j + 2];
            I->J[3 * i + j] = v + I->m * ((i == j ? cc : 0.0) - c[i] * c[j]);
        }
}

static void spatial_inertia_times(const spatial_inertia *I, const double a[6], double W[6])
{
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        W[e] = I->J[3 * e] * a[0] + I->J[3 * e + 1] * a[1] + I->J[3 * e + 2] * a[2] + I->h[e1] * a[3 + e2] -
               I->h[e2] * a[3 + e1];
        W[3 + e] = I->m * a[3 + e] + a[e1] * I->h[e2] - a[e2] * I->h[e1];
    }
}

/* Without couplers (composite rigid bodies): M_kl = S_k . Ic(child of l's
 * joint) S_l for every k that moves that child, and M_lk = M_kl. */
static void mass_columns_composite(const msk_skeleton *sk, const pass_work *w, spatial_inertia *Ic, double *jac,
                                   int stride, int col0)
{
    const msk_model *m = sk->m;
    const msk_skeleton_layout *L = &sk->L;
    for (int b = 1; b < L->nbody; b++) body_spatial_inertia(&w->body[b], &Ic[b]);
    for (int o = m->njoint - 1; o >= 0; o--) {
        const msk_joint *jt = &m->joints[m->joint_order[o]];
        if (jt->parent_body <= 0) continue;
        spatial_inertia *P = &Ic[jt->parent_body];
        const spatial_inertia *C = &Ic[jt->child_body];
        P->m += C->m;
        for (int e = 0; e < 3; e++) P->h[e] += C->h[e];
        for (int e = 0; e < 9; e++) P->J[e] += C->J[e];
    }
    for (int l = 0; l < L->ncoord; l++) {
        int b = m->joints[m->coords[l].joint].child_body;
        double S[6], F[6];
        for (int e = 0; e < 6; e++) S[e] = w->S[6 * l + e].v;
        spatial_inertia_times(&Ic[b], S, F);
        const int *moving = sk->body_coords + sk->body_coord_adr[b];
        int n = sk->body_coord_adr[b + 1] - sk->body_coord_adr[b];
        for (int ik = 0; ik < n; ik++) {
            int k = moving[ik];
            double dot = 0.0;
            for (int e = 0; e < 6; e++) dot += w->S[6 * k + e].v * F[e];
            jac[(size_t)(L->tau + k) * stride + col0 + l] = dot;
            jac[(size_t)(L->tau + l) * stride + col0 + k] = dot;
        }
    }
}

/* With couplers: tau_k gets S_k . I_b (d V_b / d qd_l) from every body b
 * that k moves (the dependents' twists tie bodies of other branches). */
static void mass_columns_general(const msk_skeleton *sk, const pass_work *w, double *jac, int stride, int col0)
{
    const msk_skeleton_layout *L = &sk->L;
    for (int b = 1; b < L->nbody; b++) {
        const body_state *B = &w->body[b];
        const int *moving = sk->body_coords + sk->body_coord_adr[b];
        int n = sk->body_coord_adr[b + 1] - sk->body_coord_adr[b];
        for (int il = 0; il < n; il++) {
            int l = moving[il];
            double S[6], F[6];
            if (!body_speed_twist(sk, w, b, l, S)) continue;
            inertia_times(B, S, F);
            for (int ik = 0; ik < n; ik++) {
                if (!sk->m->body_coord[b * L->ncoord + moving[ik]]) continue;
                const dn *Sk = &w->S[6 * moving[ik]];
                double dot = 0.0;
                for (int e = 0; e < 6; e++) dot += Sk[e].v * F[e];
                jac[(size_t)(L->tau + moving[ik]) * stride + col0 + l] += dot;
            }
        }
    }
}

void skeleton_mass_columns(const msk_skeleton *sk, void *work, void *scratch, double *jac, int stride, int col0)
{
    const msk_skeleton_layout *L = &sk->L;
    pass_work w;
    pass_work_map(sk, work, &w);
    for (int k = 0; k < L->ncoord; k++)
        for (int l = 0; l < L->ncoord; l++) jac[(size_t)(L->tau + k) * stride + col0 + l] = 0.0;
    if (sk->m->ncoupler) mass_columns_general(sk, &w, jac, stride, col0);
    else mass_columns_composite(sk, &w, scratch, jac, stride, col0);
}

size_t skeleton_mass_scratch_size(const msk_skeleton *sk) { return sizeof(spatial_inertia) * (size_t)sk->L.nbody; }

void skeleton_shape_body_value(const msk_model *m, msk_shape_rule rule, int b, const double s[3],
                               double *mass, double com[3], double inertia[6])
{
    dn sd[3], md, cd[3], Id[6];
    for (int e = 0; e < 3; e++) dn_const(&sd[e], s[e]);
    shape_body(m, rule, b, sd, &md, cd, Id);
    *mass = md.v;
    for (int e = 0; e < 3; e++) com[e] = cd[e].v;
    for (int e = 0; e < 6; e++) inertia[e] = Id[e].v;
}

void skeleton_contact_force_value(const msk_contact_params *p, double radius, const double c[3],
                                  const double w[3], const double v0[3], double point[3],
                                  double force[3])
{
    dn cd[3], wd[3], vd[3], pd[3], fd[3];
    v3_const(cd, c);
    v3_const(wd, w);
    v3_const(vd, v0);
    sphere_force(p, radius, cd, wd, vd, pd, fd);
    for (int e = 0; e < 3; e++) {
        point[e] = pd[e].v;
        force[e] = fd[e].v;
    }
}
#else
void skeleton_eval_tangent(const msk_skeleton *sk, void *work, const void *value_work, const double *q,
                           const double *qdot, const double *qddot, const double *factors, int chunk,
                           double *jac)
{
    pass_work w;
    dn height;
    const int *lane_dir = sk->chunk_dir + (size_t)chunk * DN;
    const unsigned char *flags = sk->chunk_flags ? sk->chunk_flags + (size_t)chunk * sk->L.nbody : NULL;
    pass_work_map(sk, work, &w);
    seed_inputs(sk, &w, q, qdot, qddot, factors, lane_dir);
    if (sk->chunk_height[chunk]) height_pass(sk, &w, &height);
    else dn_const(&height, 0.0);
    seed_inputs(sk, &w, q, qdot, qddot, factors, lane_dir);
    main_pass(sk, &w, flags, flags ? value_work : NULL);
    w.out[sk->L.height] = height;
    for (int i = 0; i < sk->L.noutput; i++) {
        double *row = jac + (size_t)i * sk->L.ninput;
        for (int l = 0; l < DN; l++)
            if (lane_dir[l] >= 0) row[skeleton_direction_column(sk, lane_dir[l])] = w.out[i].t[l];
    }
}
#endif
