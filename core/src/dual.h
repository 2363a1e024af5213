/* dual.h - forward-mode dual numbers with DN tangent directions (private).
 *
 * Included by a translation unit that defines DN first: DN = 0 gives plain
 * values (every tangent statement compiles away), DN > 0 carries DN
 * directional derivatives, laid out contiguously so that the loops
 * vectorise. Outputs may alias inputs unless a function says otherwise. */
#ifndef MSK_DUAL_H
#define MSK_DUAL_H

#include <math.h>

#ifndef DN
#error "define DN (tangent directions) before including dual.h"
#endif

/* The elementary functions of the values: libm's, unless the including
 * unit defines DN_VECTOR_MATH (then vector_math.h's branch-free ones, so that
 * a loop over many points of one instantiation vectorises). */
#ifdef DN_VECTOR_MATH
#include "vector_math.h"
#define DN_EXP vm_exp
#define DN_LOG vm_log
#define DN_SIN vm_sin
#define DN_COS vm_cos
#define DN_TANH vm_tanh
#else
#define DN_EXP exp
#define DN_LOG log
#define DN_SIN sin
#define DN_COS cos
#define DN_TANH tanh
#endif

#if DN > 0
typedef struct dn { double v; double t[DN]; } dn;
#define TAN(stmt) for (int j = 0; j < DN; j++) { stmt; }
#else
typedef struct dn { double v; } dn;
#define TAN(stmt)
#endif

static inline void dn_const(dn *o, double v) { o->v = v; TAN(o->t[j] = 0.0) }
static inline void dn_copy(dn *o, const dn *a) { *o = *a; }
static inline void dn_add(dn *o, const dn *a, const dn *b) { o->v = a->v + b->v; TAN(o->t[j] = a->t[j] + b->t[j]) }
static inline void dn_sub(dn *o, const dn *a, const dn *b) { o->v = a->v - b->v; TAN(o->t[j] = a->t[j] - b->t[j]) }
static inline void dn_neg(dn *o, const dn *a) { o->v = -a->v; TAN(o->t[j] = -a->t[j]) }
/* o = c a, o = a + c */
static inline void dn_scale(dn *o, const dn *a, double c) { o->v = c * a->v; TAN(o->t[j] = c * a->t[j]) }
static inline void dn_div_const(dn *o, const dn *a, double c) { o->v = a->v / c; TAN(o->t[j] = a->t[j] / c) }
static inline void dn_add_const(dn *o, const dn *a, double c) { o->v = a->v + c; TAN(o->t[j] = a->t[j]) }
/* o += c a (o distinct from a) */
static inline void dn_axpy(dn *o, double c, const dn *a) { o->v += c * a->v; TAN(o->t[j] += c * a->t[j]) }

static inline void dn_mul(dn *o, const dn *a, const dn *b)
{
    double av = a->v, bv = b->v;
    TAN(o->t[j] = av * b->t[j] + bv * a->t[j])
    o->v = av * bv;
}

/* o += a b (o distinct from a and b) */
static inline void dn_fma(dn *o, const dn *a, const dn *b)
{
    double av = a->v, bv = b->v;
    TAN(o->t[j] += av * b->t[j] + bv * a->t[j])
    o->v += av * bv;
}

/* o -= a b (o distinct from a and b) */
static inline void dn_fms(dn *o, const dn *a, const dn *b)
{
    double av = a->v, bv = b->v;
    TAN(o->t[j] -= av * b->t[j] + bv * a->t[j])
    o->v -= av * bv;
}

static inline void dn_div(dn *o, const dn *a, const dn *b)
{
    double q = a->v / b->v;
#if DN > 0
    double ib = 1.0 / b->v;
    TAN(o->t[j] = (a->t[j] - q * b->t[j]) * ib)
#endif
    o->v = q;
}

/* o = f(a) given f = f(a.v) and its slope df. */
static inline void dn_apply(dn *o, const dn *a, double f, double df)
{
    TAN(o->t[j] = df * a->t[j])
    o->v = f;
    (void)df;
    (void)a;
}

static inline void dn_sqrt(dn *o, const dn *a) { double r = sqrt(a->v); dn_apply(o, a, r, 0.5 / r); }
static inline void dn_tanh(dn *o, const dn *a) { double t = DN_TANH(a->v); dn_apply(o, a, t, 1.0 - t * t); }
static inline void dn_exp(dn *o, const dn *a) { double e = DN_EXP(a->v); dn_apply(o, a, e, e); }
static inline void dn_log(dn *o, const dn *a) { dn_apply(o, a, DN_LOG(a->v), 1.0 / a->v); }
static inline void dn_sin(dn *o, const dn *a) { dn_apply(o, a, DN_SIN(a->v), DN_COS(a->v)); }
static inline void dn_cos(dn *o, const dn *a) { dn_apply(o, a, DN_COS(a->v), -DN_SIN(a->v)); }
/* asinh(x) = ln(x + sqrt(x^2 + 1)), as the authors write the force-velocity curve */
static inline void dn_asinh(dn *o, const dn *a)
{
    double r = sqrt(a->v * a->v + 1.0);
    dn_apply(o, a, DN_LOG(a->v + r), 1.0 / r);
}
static inline void dn_fabs(dn *o, const dn *a) { if (a->v < 0.0) dn_neg(o, a); else dn_copy(o, a); }

/* Tangent-only update o.t += c b.t (o's value unchanged): rotations carry
 * their tangents as angular vectors of value 0. */
static inline void dn_tan_axpy(dn *o, double c, const dn *b) { TAN(o->t[j] += c * b->t[j]) (void)o; (void)c; (void)b; }

/* ---- 3-vectors of duals ---------------------------------------------------- */
static inline void v3_const(dn o[3], const double v[3]) { for (int e = 0; e < 3; e++) dn_const(&o[e], v[e]); }
static inline void v3_add(dn o[3], const dn a[3], const dn b[3]) { for (int e = 0; e < 3; e++) dn_add(&o[e], &a[e], &b[e]); }
static inline void v3_sub(dn o[3], const dn a[3], const dn b[3]) { for (int e = 0; e < 3; e++) dn_sub(&o[e], &a[e], &b[e]); }
static inline void v3_copy(dn o[3], const dn a[3]) { for (int e = 0; e < 3; e++) o[e] = a[e]; }

/* o = a x b (o distinct from a and b) */
static inline void v3_cross(dn o[3], const dn a[3], const dn b[3])
{
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        dn_mul(&o[e], &a[e1], &b[e2]);
        dn_fms(&o[e], &a[e2], &b[e1]);
    }
}

/* o += a x b (o distinct from a and b) */
static inline void v3_cross_add(dn o[3], const dn a[3], const dn b[3])
{
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        dn_fma(&o[e], &a[e1], &b[e2]);
        dn_fms(&o[e], &a[e2], &b[e1]);
    }
}

/* o += a x b, a a dual vector, b plain values (o distinct from a) */
static inline void v3_cross_add_value(dn o[3], const dn a[3], const double b[3])
{
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        dn_axpy(&o[e], b[e2], &a[e1]);
        dn_axpy(&o[e], -b[e1], &a[e2]);
    }
}

static inline void v3_dot(dn *o, const dn a[3], const dn b[3])
{
    dn_mul(o, &a[0], &b[0]);
    dn_fma(o, &a[1], &b[1]);
    dn_fma(o, &a[2], &b[2]);
}

/* A rotation R (values) whose tangent is the angular vector phi (values 0,
 * ground frame): dR = [dphi]x R. */

/* o = R x (o distinct from x): tangent R dx + dphi x (R x). */
static inline void rot_apply(dn o[3], const double R[9], const dn phi[3], const dn x[3])
{
    double y[3];
    for (int e = 0; e < 3; e++) {
        dn_scale(&o[e], &x[0], R[3 * e]);
        dn_axpy(&o[e], R[3 * e + 1], &x[1]);
        dn_axpy(&o[e], R[3 * e + 2], &x[2]);
        y[e] = o[e].v;
    }
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        dn_tan_axpy(&o[e], y[e2], &phi[e1]);
        dn_tan_axpy(&o[e], -y[e1], &phi[e2]);
    }
}

/* o = R x for a constant x: tangent dphi x (R x). */
static inline void rot_apply_const(dn o[3], const double R[9], const dn phi[3], const double x[3])
{
    double y[3];
    for (int e = 0; e < 3; e++) y[e] = R[3 * e] * x[0] + R[3 * e + 1] * x[1] + R[3 * e + 2] * x[2];
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        dn_const(&o[e], y[e]);
        dn_tan_axpy(&o[e], y[e2], &phi[e1]);
        dn_tan_axpy(&o[e], -y[e1], &phi[e2]);
    }
}

/* o = R^T x (o distinct from x): tangent R^T (dx - dphi x x). */
static inline void rot_apply_transpose(dn o[3], const double R[9], const dn phi[3], const dn x[3])
{
    dn u[3];
    for (int e = 0; e < 3; e++) {
        int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
        u[e] = x[e];
        dn_tan_axpy(&u[e], -x[e2].v, &phi[e1]);
        dn_tan_axpy(&u[e], x[e1].v, &phi[e2]);
    }
    for (int e = 0; e < 3; e++) {
        dn_scale(&o[e], &u[0], R[e]);
        dn_axpy(&o[e], R[3 + e], &u[1]);
        dn_axpy(&o[e], R[6 + e], &u[2]);
    }
}

#endif
