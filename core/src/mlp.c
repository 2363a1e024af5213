/* mlp.c - the surrogate network: value, gradient and Hessian w.r.t. inputs.
 *
 * With a1 = W1 z + b1, h1 = tanh a1, d1 = 1 - h1^2 (and likewise for layer 2):
 *   dy/dz = W1^T (d1 . (W2^T (d2 . w3)))
 *   d2y/dz2 = W1^T diag(-2 u1 h1 d1) W1 + J2^T diag(-2 w3 h2 d2) J2,
 * u1 = W2^T (d2 . w3), J2 = W2 diag(d1) W1; then the chain rule through the
 * affine input and output normalisation. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "msk/mlp.h"
#include "vector_math.h"

/* The tanh of the units is vector_math.h's vm_tanh_network (branch-free, so
 * the loops over units vectorise; mlp_group.c uses the same). */

/* Vector width in doubles, from the target the file is compiled for: one
 * AVX-512 register (8), one AVX/AVX2 register (4), else one SSE2/NEON
 * register (2). The packed layout pads to it. A vector wider than the target's
 * registers is split by the compiler into 128-bit pieces that go through the
 * stack: with the fixed 8-double vector (and the scalar tanh an int64 k
 * gave, above) an AVX2 build was ~10x slower than AVX-512.
 * The results do not depend on it (the values are bit-identical across
 * AVX-512, AVX2 + FMA builds): every output of a matrix-vector product is its
 * own chain of fused multiply-adds over the inputs, and the one reduction
 * (w3 . h2, dot_w3) has a fixed order of 8 slots. That needs the widest
 * register: a narrower vector lets the loop vectoriser widen the loops over
 * inputs into two interleaved partial sums (-fassociative-math).
 * MSK_MLP_LANES overrides it, for benchmarks only. SSE2 has no FMA, so an
 * SSE2 build (MSK_NATIVE=OFF) differs in the last bits. */
#ifndef MSK_MLP_LANES
#if defined(__AVX512F__)
#define MSK_MLP_LANES 8
#elif defined(__AVX__)
#define MSK_MLP_LANES 4
#else
#define MSK_MLP_LANES 2
#endif
#endif
#define LANES MSK_MLP_LANES
#if LANES != 2 && LANES != 4 && LANES != 8
#error "MSK_MLP_LANES must be 2, 4 or 8"
#endif
/* Outputs a matrix-vector product keeps in registers per pass: 16 doubles
 * (2 AVX-512, 4 AVX2 or 8 SSE2 registers), all the units of the default
 * networks' layers in one pass over the inputs. */
#define GEMV_VECTORS (16 / LANES)

static int round_up(int n) { return (n + LANES - 1) / LANES * LANES; }

/* Packed blocks: P1 = W1^T (nin x nh1_pad), R1 = W1 rows (nh1 x nin_pad),
 * P2 = W2^T (nh1 x nh2_pad), R2 = W2 rows (nh2 x nh1_pad), b1 (nh1_pad),
 * b2, w3 (nh2_pad). Zero padding makes every inner loop whole vectors. */
typedef struct packed_view {
    double *p1, *r1, *p2, *r2, *b1, *b2, *w3;
} packed_view;

static size_t packed_size(int nin, int nh1, int nh2)
{
    int ip = round_up(nin), h1 = round_up(nh1), h2 = round_up(nh2);
    return (size_t)nin * h1 + (size_t)nh1 * ip + (size_t)nh1 * h2 + (size_t)nh2 * h1 + h1 + 2 * (size_t)h2;
}

static packed_view packed_of(const msk_mlp *n)
{
    packed_view v;
    v.p1 = n->packed;
    v.r1 = v.p1 + (size_t)n->nin * n->nh1_pad;
    v.p2 = v.r1 + (size_t)n->nh1 * n->nin_pad;
    v.r2 = v.p2 + (size_t)n->nh1 * n->nh2_pad;
    v.b1 = v.r2 + (size_t)n->nh2 * n->nh1_pad;
    v.b2 = v.b1 + n->nh1_pad;
    v.w3 = v.b2 + n->nh2_pad;
    return v;
}

void msk_mlp_prepare(msk_mlp *n)
{
    memset(n->packed, 0, sizeof(double) * packed_size(n->nin, n->nh1, n->nh2));
    packed_view v = packed_of(n);
    for (int j = 0; j < n->nh1; j++)
        for (int i = 0; i < n->nin; i++) {
            double w = n->w1[(size_t)j * n->nin + i];
            v.p1[(size_t)i * n->nh1_pad + j] = w;
            v.r1[(size_t)j * n->nin_pad + i] = w;
        }
    for (int j = 0; j < n->nh2; j++)
        for (int i = 0; i < n->nh1; i++) {
            double w = n->w2[(size_t)j * n->nh1 + i];
            v.p2[(size_t)i * n->nh2_pad + j] = w;
            v.r2[(size_t)j * n->nh1_pad + i] = w;
        }
    memcpy(v.b1, n->b1, sizeof(double) * (size_t)n->nh1);
    memcpy(v.b2, n->b2, sizeof(double) * (size_t)n->nh2);
    memcpy(v.w3, n->w3, sizeof(double) * (size_t)n->nh2);
}

msk_mlp *msk_mlp_create(int nin, int nh1, int nh2, int ncoord, msk_error *err)
{
    if (nin < 1 || nin > MSK_MLP_MAX_IN || nh1 < 1 || nh1 > MSK_MLP_MAX_HIDDEN || nh2 < 1 ||
        nh2 > MSK_MLP_MAX_HIDDEN || ncoord < 0 || ncoord > nin) {
        msk_error_set(err, "network shape %d-%d-%d-1 with %d coordinates is outside the limits "
                      "(inputs 1..%d, hidden 1..%d)", nin, nh1, nh2, ncoord, MSK_MLP_MAX_IN, MSK_MLP_MAX_HIDDEN);
        return NULL;
    }
    msk_mlp *n = calloc(1, sizeof *n);
    if (!n) { msk_error_set(err, "out of memory"); return NULL; }
    n->nin = nin;
    n->nh1 = nh1;
    n->nh2 = nh2;
    n->ncoord = ncoord;
    n->in_mean = calloc((size_t)nin, sizeof(double));
    n->in_scale = calloc((size_t)nin, sizeof(double));
    n->w1 = calloc((size_t)(nh1 * nin), sizeof(double));
    n->b1 = calloc((size_t)nh1, sizeof(double));
    n->w2 = calloc((size_t)(nh2 * nh1), sizeof(double));
    n->b2 = calloc((size_t)nh2, sizeof(double));
    n->w3 = calloc((size_t)nh2, sizeof(double));
    n->nin_pad = round_up(nin);
    n->nh1_pad = round_up(nh1);
    n->nh2_pad = round_up(nh2);
    n->packed = aligned_alloc(64, (packed_size(nin, nh1, nh2) * sizeof(double) + 63) / 64 * 64);
    if (!n->in_mean || !n->in_scale || !n->w1 || !n->b1 || !n->w2 || !n->b2 || !n->w3 || !n->packed) {
        msk_mlp_destroy(n);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    for (int i = 0; i < nin; i++) n->in_scale[i] = 1.0;
    n->out_scale = 1.0;
    msk_mlp_prepare(n);
    return n;
}

void msk_mlp_destroy(msk_mlp *n)
{
    if (!n) return;
    free(n->in_mean);
    free(n->in_scale);
    free(n->w1);
    free(n->b1);
    free(n->w2);
    free(n->b2);
    free(n->w3);
    free(n->packed);
    free(n);
}

int msk_mlp_nparam(const msk_mlp *n)
{
    return n->nh1 * n->nin + n->nh1 + n->nh2 * n->nh1 + n->nh2 + n->nh2 + 1;
}

/* Copies between the network and a flat vector in parameter order. */
static void transfer(msk_mlp *n, double *theta, int to_theta)
{
    struct { double *p; int count; } parts[] = {
        {n->w1, n->nh1 * n->nin}, {n->b1, n->nh1}, {n->w2, n->nh2 * n->nh1},
        {n->b2, n->nh2}, {n->w3, n->nh2}, {&n->b3, 1},
    };
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++) {
        size_t bytes = sizeof(double) * (size_t)parts[i].count;
        if (to_theta) memcpy(theta, parts[i].p, bytes);
        else memcpy(parts[i].p, theta, bytes);
        theta += parts[i].count;
    }
}

void msk_mlp_get_params(const msk_mlp *n, double *theta) { transfer((msk_mlp *)n, theta, 1); }
void msk_mlp_set_params(msk_mlp *n, const double *theta)
{
    transfer(n, (double *)theta, 0);
    msk_mlp_prepare(n);
}

msk_mlp *msk_mlp_copy(const msk_mlp *n)
{
    msk_mlp *c = msk_mlp_create(n->nin, n->nh1, n->nh2, n->ncoord, NULL);
    if (!c) return NULL;
    memcpy(c->in_mean, n->in_mean, sizeof(double) * (size_t)n->nin);
    memcpy(c->in_scale, n->in_scale, sizeof(double) * (size_t)n->nin);
    c->out_mean = n->out_mean;
    c->out_scale = n->out_scale;
    double *theta = malloc(sizeof *theta * (size_t)msk_mlp_nparam(n));
    if (!theta) { msk_mlp_destroy(c); return NULL; }
    msk_mlp_get_params(n, theta);
    msk_mlp_set_params(c, theta);
    free(theta);
    return c;
}

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

int msk_mlp_check(const msk_mlp *n, msk_error *err)
{
    struct { const char *name; const double *v; int count; } fields[] = {
        {"in_mean", n->in_mean, n->nin}, {"in_scale", n->in_scale, n->nin}, {"out_mean", &n->out_mean, 1},
        {"out_scale", &n->out_scale, 1}, {"w1", n->w1, n->nh1 * n->nin}, {"b1", n->b1, n->nh1},
        {"w2", n->w2, n->nh2 * n->nh1}, {"b2", n->b2, n->nh2}, {"w3", n->w3, n->nh2}, {"b3", &n->b3, 1},
    };
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++)
        if (!all_finite(fields[i].v, fields[i].count))
            return msk_error_set(err, "network field '%s' has a non-finite value", fields[i].name);
    for (int i = 0; i < n->nin; i++)
        if (!(n->in_scale[i] > 0.0)) return msk_error_set(err, "network field 'in_scale' has a non-positive entry");
    if (!(n->out_scale > 0.0)) return msk_error_set(err, "network field 'out_scale' is not positive");
    return MSK_OK;
}

/* Forward pass: z, h1, d1, h2, d2 (padded lengths); returns y. */
typedef struct forward_state {
    double z[MSK_MLP_MAX_IN];
    double h1[MSK_MLP_MAX_HIDDEN], d1[MSK_MLP_MAX_HIDDEN];
    double h2[MSK_MLP_MAX_HIDDEN], d2[MSK_MLP_MAX_HIDDEN];
} forward_state;

/* A whole vector of LANES doubles (GCC vector extension: the compiler
 * lowers it to AVX-512, AVX2 or SSE2 registers). */
typedef double lane_vector __attribute__((vector_size(LANES * sizeof(double))));

static inline lane_vector load_lanes(const double *p)
{
    lane_vector v;
    memcpy(&v, p, sizeof v);
    return v;
}

static inline void store_lanes(double *p, lane_vector v) { memcpy(p, &v, sizeof v); }

/* out[j..j + count LANES) = init[...] + sum_i x[i] * P[i * len + j + ...]
 * (init NULL: 0): count accumulators, a constant after inlining, so they stay
 * in registers. */
static inline __attribute__((always_inline)) void gemv_block(double *restrict out, const double *restrict init,
                                                             const double *restrict P, const double *restrict x,
                                                             int n, int len, int j, int count)
{
    lane_vector a[GEMV_VECTORS];
#pragma GCC unroll 8
    for (int k = 0; k < count; k++) a[k] = init ? load_lanes(init + j + k * LANES) : (lane_vector){0};
    for (int i = 0; i < n; i++) {
        const double *w = P + (size_t)i * len + j;
#pragma GCC unroll 8
        for (int k = 0; k < count; k++) a[k] += x[i] * load_lanes(w + k * LANES);
    }
#pragma GCC unroll 8
    for (int k = 0; k < count; k++) store_lanes(out + j + k * LANES, a[k]);
}

/* out[0..len) = init[0..len) + sum_i x[i] * P[i * len + (0..len)] (init NULL:
 * 0), len a multiple of LANES: GEMV_VECTORS vectors of outputs per pass over
 * i, then the rest in one pass. Every output is the same chain (in i) whatever
 * LANES is. The accumulators start from init, not from a copy in out: a
 * variable-length memcpy is a library call. */
static inline __attribute__((always_inline)) void gemv_columns(double *restrict out, const double *restrict init,
                                                               const double *restrict P, const double *restrict x,
                                                               int n, int len)
{
    int j = 0;
    for (; j + GEMV_VECTORS * LANES <= len; j += GEMV_VECTORS * LANES)
        gemv_block(out, init, P, x, n, len, j, GEMV_VECTORS);
    switch ((len - j) / LANES) {
#if GEMV_VECTORS > 7
    case 7: gemv_block(out, init, P, x, n, len, j, 7); break;
    case 6: gemv_block(out, init, P, x, n, len, j, 6); break;
    case 5: gemv_block(out, init, P, x, n, len, j, 5); break;
    case 4: gemv_block(out, init, P, x, n, len, j, 4); break;
#endif
#if GEMV_VECTORS > 3
    case 3: gemv_block(out, init, P, x, n, len, j, 3); break;
    case 2: gemv_block(out, init, P, x, n, len, j, 2); break;
#endif
    case 1: gemv_block(out, init, P, x, n, len, j, 1); break;
    default: break;
    }
}

/* Keeps the compiler from reassociating across this value
 * (-fassociative-math): the reduction below has one order on every target. */
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define FIX_ORDER(v) __asm__("" : "+x"(v))
#elif defined(__GNUC__) && defined(__aarch64__)
#define FIX_ORDER(v) __asm__("" : "+w"(v))
#else
#define FIX_ORDER(v) ((void)0)
#endif

/* b3 + w3 . h2 over len entries (a multiple of LANES) in the order an
 * 8-double accumulator gives, whatever LANES is: slot s sums the entries
 * j = s (mod 8) in j order (fused multiply-adds from 0), then the halving
 * tree ((s0 + s4) + (s2 + s6)) + ((s1 + s5) + (s3 + s7)), then + b3. */
static inline double dot_w3(const double *restrict w3, const double *restrict h, int len, double b3)
{
    enum { NACC = 8 / LANES };
    lane_vector acc[NACC];
    for (int k = 0; k < NACC; k++) acc[k] = (lane_vector){0};
    int j = 0;
    for (; j + 8 <= len; j += 8)
        for (int k = 0; k < NACC; k++) acc[k] += load_lanes(w3 + j + k * LANES) * load_lanes(h + j + k * LANES);
    for (int k = 0; k < NACC; k++)
        if (j + k * LANES < len) acc[k] += load_lanes(w3 + j + k * LANES) * load_lanes(h + j + k * LANES);
    double s[8];
    memcpy(s, acc, sizeof s);
    double q[4], t[2];
    for (int k = 0; k < 4; k++) { q[k] = s[k] + s[k + 4]; FIX_ORDER(q[k]); }
    for (int k = 0; k < 2; k++) { t[k] = q[k] + q[k + 2]; FIX_ORDER(t[k]); }
    double y = t[0] + t[1];
    FIX_ORDER(y);
    return y + b3;
}

/* h = tanh(a), d = 1 - h^2 over len entries (a multiple of LANES). */
static void activate(double *restrict h, double *restrict d, int len)
{
#pragma omp simd
    for (int j = 0; j < len; j++) {
        double t = vm_tanh_network(h[j]);
        h[j] = t;
        d[j] = 1.0 - t * t;
    }
}

static double forward(const msk_mlp *n, const double *x, forward_state *f)
{
    packed_view v = packed_of(n);
    int h1p = n->nh1_pad, h2p = n->nh2_pad;
    for (int i = 0; i < n->nin; i++) f->z[i] = (x[i] - n->in_mean[i]) / n->in_scale[i];
    gemv_columns(f->h1, v.b1, v.p1, f->z, n->nin, h1p);
    activate(f->h1, f->d1, h1p);
    gemv_columns(f->h2, v.b2, v.p2, f->h1, n->nh1, h2p);
    activate(f->h2, f->d2, h2p);
    return dot_w3(v.w3, f->h2, h2p, n->b3);
}

double msk_mlp_value(const msk_mlp *n, const double *x)
{
    forward_state f;
    return n->out_mean + n->out_scale * forward(n, x, &f);
}

/* u1 = W2^T (d2 . w3); grad_z = W1^T (d1 . u1); u1 has nh1_pad entries. */
static void backward(const msk_mlp *n, const forward_state *f, double *u1, double *grad)
{
    packed_view v = packed_of(n);
    int h1p = n->nh1_pad, ip = n->nin_pad;
    double g[MSK_MLP_MAX_IN], c2[MSK_MLP_MAX_HIDDEN], c1[MSK_MLP_MAX_HIDDEN];
    for (int j = 0; j < n->nh2; j++) c2[j] = f->d2[j] * v.w3[j];
    gemv_columns(u1, NULL, v.r2, c2, n->nh2, h1p);
    for (int j = 0; j < n->nh1; j++) c1[j] = f->d1[j] * u1[j];
    gemv_columns(g, NULL, v.r1, c1, n->nh1, ip);
    /* dl/dx = out_scale * dy/dz / in_scale */
    for (int k = 0; k < n->nin; k++) grad[k] = g[k] * (n->out_scale / n->in_scale[k]);
}

double msk_mlp_gradient(const msk_mlp *n, const double *x, double *grad)
{
    forward_state f;
    double y = forward(n, x, &f);
    if (grad) {
        double u1[MSK_MLP_MAX_HIDDEN];
        backward(n, &f, u1, grad);
    }
    return n->out_mean + n->out_scale * y;
}

double msk_mlp_hessian(const msk_mlp *n, const double *x, double *grad, double *hess)
{
    forward_state f;
    double y = forward(n, x, &f), u1[MSK_MLP_MAX_HIDDEN], gbuf[MSK_MLP_MAX_IN];
    backward(n, &f, u1, grad ? grad : gbuf);
    int nin = n->nin;
    for (int k = 0; k < nin * nin; k++) hess[k] = 0.0;
    /* First term: W1^T diag(alpha) W1 with alpha = -2 u1 h1 d1. */
    for (int j = 0; j < n->nh1; j++) {
        double alpha = -2.0 * u1[j] * f.h1[j] * f.d1[j];
        const double *w = n->w1 + (size_t)j * nin;
        for (int a = 0; a < nin; a++)
            for (int b = 0; b < nin; b++) hess[a * nin + b] += alpha * w[a] * w[b];
    }
    /* Second term: J2^T diag(beta) J2, J2 = W2 diag(d1) W1, beta = -2 w3 h2 d2. */
    double j2[MSK_MLP_MAX_IN];
    for (int j = 0; j < n->nh2; j++) {
        double beta = -2.0 * n->w3[j] * f.h2[j] * f.d2[j];
        const double *w2 = n->w2 + (size_t)j * n->nh1;
        for (int a = 0; a < nin; a++) j2[a] = 0.0;
        for (int i = 0; i < n->nh1; i++) {
            double c = w2[i] * f.d1[i];
            const double *w1 = n->w1 + (size_t)i * nin;
            for (int a = 0; a < nin; a++) j2[a] += c * w1[a];
        }
        for (int a = 0; a < nin; a++)
            for (int b = 0; b < nin; b++) hess[a * nin + b] += beta * j2[a] * j2[b];
    }
    for (int a = 0; a < nin; a++)
        for (int b = 0; b < nin; b++) hess[a * nin + b] *= n->out_scale / (n->in_scale[a] * n->in_scale[b]);
    return n->out_mean + n->out_scale * y;
}

/* Dot product of two padded vectors of len (a multiple of LANES). */
static inline double dot_lanes(const double *restrict a, const double *restrict b, int len)
{
    lane_vector acc = {0};
    for (int j = 0; j < len; j += LANES) acc += load_lanes(a + j) * load_lanes(b + j);
    double s[LANES], t = 0.0;
    memcpy(s, &acc, sizeof s);
    for (int k = 0; k < LANES; k++) t += s[k];
    return t;
}

/* The coordinate rows of the Hessian in z (rows c = ns .. nin-1, all
 * columns): H = W1^T diag(alpha) W1 + J2^T diag(beta) J2 with alpha =
 * -2 u1 h1 d1, beta = -2 w3 h2 d2, J2 = W2 diag(d1) W1. J2 is built
 * transposed, J2T[a] = P2^T (d1 o W1[:, a]), one matrix-vector product per
 * input over the second layer's units; the rows are then dot products of
 * padded vectors. */
static void coordinate_hessian(const msk_mlp *n, const forward_state *f, const double *u1, double *rows)
{
    packed_view v = packed_of(n);
    int nin = n->nin, ns = nin - n->ncoord, h1p = n->nh1_pad, h2p = n->nh2_pad;
    double J2T[MSK_MLP_MAX_IN * MSK_MLP_MAX_HIDDEN] __attribute__((aligned(64)));
    double xa[MSK_MLP_MAX_HIDDEN], wa[MSK_MLP_MAX_HIDDEN] __attribute__((aligned(64)));
    double wb[MSK_MLP_MAX_HIDDEN] __attribute__((aligned(64)));
    for (int a = 0; a < nin; a++) {
        const double *w1a = v.p1 + (size_t)a * h1p;
        for (int i = 0; i < n->nh1; i++) xa[i] = f->d1[i] * w1a[i];
        gemv_columns(J2T + (size_t)a * h2p, NULL, v.p2, xa, n->nh1, h2p);
    }
    for (int c = ns; c < nin; c++) {
        const double *w1c = v.p1 + (size_t)c * h1p, *j2c = J2T + (size_t)c * h2p;
        for (int h = 0; h < h1p; h++) wa[h] = -2.0 * u1[h] * f->h1[h] * f->d1[h] * w1c[h];
        for (int j = 0; j < h2p; j++) wb[j] = -2.0 * v.w3[j] * f->h2[j] * f->d2[j] * j2c[j];
        double *row = rows + (size_t)(c - ns) * nin;
        for (int b = 0; b < nin; b++)
            row[b] = dot_lanes(wa, v.p1 + (size_t)b * h1p, h1p) + dot_lanes(wb, J2T + (size_t)b * h2p, h2p);
    }
}

double msk_mlp_geometry(const msk_mlp *n, const double *x, double *moment_arms, double *dl_ds,
                        double *dR_dq, double *dR_ds)
{
    int ns = n->nin - n->ncoord, nc = n->ncoord, nin = n->nin;
    forward_state f;
    double grad[MSK_MLP_MAX_IN], u1[MSK_MLP_MAX_HIDDEN] __attribute__((aligned(64)));
    double y = forward(n, x, &f);
    backward(n, &f, u1, grad);
    for (int k = 0; k < nc; k++) moment_arms[k] = -grad[ns + k];
    if (dl_ds)
        for (int s = 0; s < ns; s++) dl_ds[s] = grad[s];
    if (dR_dq || dR_ds) {
        double rows[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN];
        /* padded entries of u1 beyond nh1 are 0 (zero weights), so the
           padded products vanish */
        for (int h = n->nh1; h < n->nh1_pad; h++) u1[h] = 0.0;
        coordinate_hessian(n, &f, u1, rows);
        for (int k = 0; k < nc; k++) {
            double sk = -n->out_scale / n->in_scale[ns + k];
            for (int c = 0; dR_dq && c < nc; c++) dR_dq[k * nc + c] = sk * rows[k * nin + ns + c] / n->in_scale[ns + c];
            for (int s = 0; dR_ds && s < ns; s++) dR_ds[k * ns + s] = sk * rows[k * nin + s] / n->in_scale[s];
        }
    }
    return n->out_mean + n->out_scale * y;
}
