/* jet.h - truncated second-order forward-mode numbers (private).
 *
 * A jet carries a value, its gradient along nd directions and the second
 * derivatives d2/(dx_c dx_j) for the first nq directions c (c < nq <= nd)
 * against every direction j: exactly what the native geometry needs (the
 * moment arms are -dl/dq, their derivatives -d2l/dq dq and -d2l/dq ds), and
 * nothing of d2/ds ds, which nobody uses. Sizes are fixed per evaluation
 * (a jet_space), so a jet is a plain double array of jet_len(S) entries:
 *   [0]             value
 *   [1 .. nd]       gradient
 *   [1 + nd + c nd + j]  second derivative along (c, j), c < nq
 * The second-derivative rows along q are stored in full (the q-q block twice)
 * so that every operation is one loop over contiguous memory. Outputs may
 * alias inputs unless a function says otherwise. */
#ifndef MSK_JET_H
#define MSK_JET_H

#include <math.h>
#include <string.h>

typedef struct jet_space {
    int nq;   /* directions with second derivatives (the coordinates) */
    int nd;   /* all directions: coordinates, then factors            */
    int len;  /* doubles per jet: 1 + nd + nq nd                      */
} jet_space;

static inline jet_space jet_space_of(int nq, int nd)
{
    jet_space S = {nq, nd, 1 + nd + nq * nd};
    return S;
}

static inline double *jet_grad(const jet_space *S, double *a) { (void)S; return a + 1; }
static inline double *jet_hess(const jet_space *S, double *a) { return a + 1 + S->nd; }

static inline void jet_const(const jet_space *S, double *o, double v)
{
    memset(o, 0, sizeof *o * (size_t)S->len);
    o[0] = v;
}

/* The independent variable along direction dir (seeded with slope 1). */
static inline void jet_seed(const jet_space *S, double *o, double v, int dir)
{
    jet_const(S, o, v);
    o[1 + dir] = 1.0;
}

static inline void jet_copy(const jet_space *S, double *o, const double *a)
{
    memcpy(o, a, sizeof *o * (size_t)S->len);
}

static inline void jet_add(const jet_space *S, double *o, const double *a, const double *b)
{
    for (int i = 0; i < S->len; i++) o[i] = a[i] + b[i];
}

static inline void jet_sub(const jet_space *S, double *o, const double *a, const double *b)
{
    for (int i = 0; i < S->len; i++) o[i] = a[i] - b[i];
}

/* o = c a */
static inline void jet_scale(const jet_space *S, double *o, const double *a, double c)
{
    for (int i = 0; i < S->len; i++) o[i] = c * a[i];
}

/* o += c a (o distinct from a) */
static inline void jet_axpy(const jet_space *S, double *o, double c, const double *a)
{
    for (int i = 0; i < S->len; i++) o[i] += c * a[i];
}

/* o = a b, or o += a b with `accumulate` (then o must be distinct from a
 * and b): the product rule twice. Without accumulate o may alias a or b:
 * every entry reads only the same entry of a and b and their gradients,
 * which are written after the second derivatives. */
static inline void jet_mul_into(const jet_space *S, double *o, const double *a, const double *b, int accumulate)
{
    const int nq = S->nq, nd = S->nd;
    const double av = a[0], bv = b[0];
    const double *ag = a + 1, *bg = b + 1, *ah = a + 1 + nd, *bh = b + 1 + nd;
    double *og = o + 1, *oh = o + 1 + nd;
    for (int c = 0; c < nq; c++) {
        const double agc = ag[c], bgc = bg[c];
        double *row = oh + c * nd;
        const double *arow = ah + c * nd, *brow = bh + c * nd;
        if (accumulate)
            for (int j = 0; j < nd; j++) row[j] += av * brow[j] + bv * arow[j] + agc * bg[j] + bgc * ag[j];
        else
            for (int j = 0; j < nd; j++) row[j] = av * brow[j] + bv * arow[j] + agc * bg[j] + bgc * ag[j];
    }
    if (accumulate) {
        for (int j = 0; j < nd; j++) og[j] += av * bg[j] + bv * ag[j];
        o[0] += av * bv;
    } else {
        for (int j = 0; j < nd; j++) og[j] = av * bg[j] + bv * ag[j];
        o[0] = av * bv;
    }
}

static inline void jet_mul(const jet_space *S, double *o, const double *a, const double *b)
{
    jet_mul_into(S, o, a, b, 0);
}

/* o += a b (o distinct from a and b) */
static inline void jet_fma(const jet_space *S, double *o, const double *a, const double *b)
{
    jet_mul_into(S, o, a, b, 1);
}

/* o = f(a) given f(a.v) and its first two derivatives f1, f2 (the chain
 * rule to second order: d2f = f1 d2a + f2 da da). */
static inline void jet_apply(const jet_space *S, double *o, const double *a, double f, double f1, double f2)
{
    const int nq = S->nq, nd = S->nd;
    const double *ag = a + 1, *ah = a + 1 + nd;
    double *og = o + 1, *oh = o + 1 + nd;
    for (int c = 0; c < nq; c++) {
        const double w = f2 * ag[c];
        for (int j = 0; j < nd; j++) oh[c * nd + j] = f1 * ah[c * nd + j] + w * ag[j];
    }
    for (int j = 0; j < nd; j++) og[j] = f1 * ag[j];
    o[0] = f;
}

static inline void jet_sin(const jet_space *S, double *o, const double *a)
{
    double s = sin(a[0]), c = cos(a[0]);
    jet_apply(S, o, a, s, c, -s);
}

static inline void jet_cos(const jet_space *S, double *o, const double *a)
{
    double s = sin(a[0]), c = cos(a[0]);
    jet_apply(S, o, a, c, -s, -c);
}

/* sqrt of a positive value. */
static inline void jet_sqrt(const jet_space *S, double *o, const double *a)
{
    double r = sqrt(a[0]);
    jet_apply(S, o, a, r, 0.5 / r, -0.25 / (r * a[0]));
}

#endif
