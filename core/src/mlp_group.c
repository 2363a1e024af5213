/* mlp_group.c - eight networks at once, one per lane (mlp_group.h): the
 * forward pass and the gradient w.r.t. the inputs, each lane with the
 * operations of mlp.c's forward() and backward() in their order. Compiled
 * with MSK_FAST_FLAGS like mlp.c (the same tanh must give the same bits). */
#include <stdlib.h>
#include <string.h>

#include "mlp_group.h"
#include "msk/error.h"
#include "vector_math.h"

#define L MLP_GROUP_LANES

/* The vector of the target (GCC vector extension), as mlp.c's lane_vector:
 * 8 doubles on AVX-512, 4 on AVX, else 2; the 8 lanes of a group are then
 * L / VL slices, each run on its own. A fixed 8-double vector would be split
 * by the compiler on AVX2 into pieces that go through the stack (measured:
 * slower than one network at a time). Each lane's operations, and so the
 * results, are the same whatever VL is. */
#if defined(__AVX512F__)
#define VL 8
#elif defined(__AVX__)
#define VL 4
#else
#define VL 2
#endif
#define SLICES (L / VL)
typedef double vl __attribute__((vector_size(VL * sizeof(double))));

static inline vl loadv(const double *p)
{
    vl v;
    memcpy(&v, p, sizeof v);
    return v;
}

static inline void storev(double *p, vl v) { memcpy(p, &v, sizeof v); }

/* Keeps the compiler from reassociating across this value
 * (-fassociative-math): the final dot product has mlp.c's order. */
#define FIX_ORDER(v) __asm__("" : "+m"(v))

static int round8(int n) { return (n + 7) / 8 * 8; }

/* Entries (of 8 lanes) of each array, in block order. */
static size_t block_entries(const mlp_group *g)
{
    return 3 * (size_t)g->nin + (size_t)g->nh1 * g->nin + g->nh1 + (size_t)g->nh2_pad * g->nh1 + 2 * (size_t)g->nh2_pad +
           3;
}

int mlp_group_init(mlp_group *g, const msk_mlp *const *nets, int count)
{
    memset(g, 0, sizeof *g);
    g->count = count;
    for (int l = 0; l < count; l++) {
        const msk_mlp *n = nets[l];
        if (n->nin > g->nin) g->nin = n->nin;
        if (n->nh1 > g->nh1) g->nh1 = n->nh1;
        if (n->nh2 > g->nh2) g->nh2 = n->nh2;
    }
    g->nh2_pad = round8(g->nh2);
    size_t bytes = block_entries(g) * L * sizeof(double);
    double *p = aligned_alloc(64, (bytes + 63) / 64 * 64);
    if (!p) return MSK_FAIL;
    memset(p, 0, bytes);
    g->in_mean = p;
    g->in_scale = g->in_mean + (size_t)L * g->nin;
    g->grad_scale = g->in_scale + (size_t)L * g->nin;
    g->w1 = g->grad_scale + (size_t)L * g->nin;
    g->b1 = g->w1 + (size_t)L * g->nh1 * g->nin;
    g->w2 = g->b1 + (size_t)L * g->nh1;
    g->b2 = g->w2 + (size_t)L * g->nh2_pad * g->nh1;
    g->w3 = g->b2 + (size_t)L * g->nh2_pad;
    g->b3 = g->w3 + (size_t)L * g->nh2_pad;
    g->out_mean = g->b3 + L;
    g->out_scale = g->out_mean + L;
    for (int k = 0; k < g->nin; k++)
        for (int l = 0; l < L; l++) g->in_scale[k * L + l] = 1.0;
    for (int l = 0; l < count; l++) {
        const msk_mlp *n = nets[l];
        for (int k = 0; k < n->nin; k++) {
            g->in_mean[k * L + l] = n->in_mean[k];
            g->in_scale[k * L + l] = n->in_scale[k];
            g->grad_scale[k * L + l] = n->out_scale / n->in_scale[k];
        }
        for (int j = 0; j < n->nh1; j++) {
            for (int k = 0; k < n->nin; k++) g->w1[((size_t)j * g->nin + k) * L + l] = n->w1[(size_t)j * n->nin + k];
            g->b1[j * L + l] = n->b1[j];
        }
        for (int j = 0; j < n->nh2; j++) {
            for (int i = 0; i < n->nh1; i++) g->w2[((size_t)j * g->nh1 + i) * L + l] = n->w2[(size_t)j * n->nh1 + i];
            g->b2[j * L + l] = n->b2[j];
            g->w3[j * L + l] = n->w3[j];
        }
        g->b3[l] = n->b3;
        g->out_mean[l] = n->out_mean;
        g->out_scale[l] = n->out_scale;
    }
    return MSK_OK;
}

void mlp_group_free(mlp_group *g)
{
    free(g->in_mean);
    memset(g, 0, sizeof *g);
}

/* z, h1, d1, h2, d2, u1, c, g */
size_t mlp_group_work_size(const mlp_group *g)
{
    int c = g->nh1 > g->nh2_pad ? g->nh1 : g->nh2_pad;
    return (size_t)L * (2 * (size_t)g->nin + 3 * (size_t)g->nh1 + 2 * (size_t)g->nh2_pad + (size_t)c);
}

/* out[o] = init[o] + sum_r W[o so + r sr] x[r] for o < nout, r < nr (every
 * index an entry of 8 lanes; init NULL: 0) on the VL lanes of one slice
 * (the pointers point at its first lane): per output one fused multiply-add
 * chain in r order from init, as mlp.c's gemv. Four outputs per pass keep
 * their accumulators in registers. */
static inline __attribute__((always_inline)) void gemv_slice(double *restrict out, const double *restrict init,
                                                             const double *restrict W, int so, int sr,
                                                             const double *restrict x, int nout, int nr)
{
    int o = 0;
    for (; o + 4 <= nout; o += 4) {
        vl a0 = {0}, a1 = {0}, a2 = {0}, a3 = {0};
        if (init) {
            a0 = loadv(init + (size_t)L * o);
            a1 = loadv(init + (size_t)L * (o + 1));
            a2 = loadv(init + (size_t)L * (o + 2));
            a3 = loadv(init + (size_t)L * (o + 3));
        }
        const double *w = W + (size_t)L * o * so;
        for (int r = 0; r < nr; r++, w += (size_t)L * sr) {
            vl xr = loadv(x + (size_t)L * r);
            a0 += loadv(w) * xr;
            a1 += loadv(w + (size_t)L * so) * xr;
            a2 += loadv(w + (size_t)L * 2 * so) * xr;
            a3 += loadv(w + (size_t)L * 3 * so) * xr;
        }
        storev(out + (size_t)L * o, a0);
        storev(out + (size_t)L * (o + 1), a1);
        storev(out + (size_t)L * (o + 2), a2);
        storev(out + (size_t)L * (o + 3), a3);
    }
    for (; o < nout; o++) {
        vl a = init ? loadv(init + (size_t)L * o) : (vl){0};
        const double *w = W + (size_t)L * o * so;
        for (int r = 0; r < nr; r++, w += (size_t)L * sr) a += loadv(w) * loadv(x + (size_t)L * r);
        storev(out + (size_t)L * o, a);
    }
}

/* gemv_slice on every slice of the 8 lanes. */
static void gemv8(double *restrict out, const double *restrict init, const double *restrict W, int so, int sr,
                  const double *restrict x, int nout, int nr)
{
    for (int q = 0; q < SLICES; q++)
        gemv_slice(out + q * VL, init ? init + q * VL : NULL, W + q * VL, so, sr, x + q * VL, nout, nr);
}

/* h = tanh(a), d = 1 - h^2 over n doubles (mlp.c's activate). */
static void activate(double *restrict h, double *restrict d, int n)
{
#pragma omp simd
    for (int j = 0; j < n; j++) {
        double t = vm_tanh_network(h[j]);
        h[j] = t;
        d[j] = 1.0 - t * t;
    }
}

/* l = out_mean + out_scale (b3 + w3 . h2), the dot product in the order of
 * mlp.c's dot_w3 on every lane: slot s sums the units j = s (mod 8) in j
 * order, then ((s0 + s4) + (s2 + s6)) + ((s1 + s5) + (s3 + s7)), then + b3. */
static void output(const mlp_group *g, const double *h2, double *l)
{
    for (int q = 0; q < SLICES; q++) {
        int o = q * VL;
        vl s[8];
        for (int k = 0; k < 8; k++) s[k] = (vl){0};
        for (int j = 0; j < g->nh2_pad; j++)
            s[j % 8] += loadv(g->w3 + (size_t)L * j + o) * loadv(h2 + (size_t)L * j + o);
        vl t4[4], t2[2];
        for (int k = 0; k < 4; k++) { t4[k] = s[k] + s[k + 4]; FIX_ORDER(t4[k]); }
        for (int k = 0; k < 2; k++) { t2[k] = t4[k] + t4[k + 2]; FIX_ORDER(t2[k]); }
        vl y = t2[0] + t2[1];
        FIX_ORDER(y);
        y += loadv(g->b3 + o);
        storev(l + o, loadv(g->out_mean + o) + loadv(g->out_scale + o) * y);
    }
}

/* o = a b over n doubles. */
static void multiply(double *restrict o, const double *restrict a, const double *restrict b, int n)
{
#pragma omp simd
    for (int e = 0; e < n; e++) o[e] = a[e] * b[e];
}

/* The work areas: z, h1, d1, h2, d2, then the backward pass's u1, c, gz. */
typedef struct group_work {
    double *z, *h1, *d1, *h2, *d2, *u1, *c, *gz;
} group_work;

static group_work work_areas(const mlp_group *g, double *work)
{
    group_work w;
    w.z = work;
    w.h1 = w.z + (size_t)L * g->nin;
    w.d1 = w.h1 + (size_t)L * g->nh1;
    w.h2 = w.d1 + (size_t)L * g->nh1;
    w.d2 = w.h2 + (size_t)L * g->nh2_pad;
    w.u1 = w.d2 + (size_t)L * g->nh2_pad;
    w.c = w.u1 + (size_t)L * g->nh1;
    w.gz = w.c + (size_t)L * (g->nh1 > g->nh2_pad ? g->nh1 : g->nh2_pad);
    return w;
}

/* mlp.c's forward(): z, a1 = b1 + W1 z (unit j, input k at j nin + k), h1,
 * a2 = b2 + W2 h1, h2, then l. */
static void forward(const mlp_group *g, const double *x, const group_work *w, double *l)
{
    int nin = g->nin, nh1 = g->nh1, nh2p = g->nh2_pad;
    double *restrict z = w->z;
#pragma omp simd
    for (int e = 0; e < L * nin; e++) z[e] = (x[e] - g->in_mean[e]) / g->in_scale[e];
    gemv8(w->h1, g->b1, g->w1, nin, 1, w->z, nh1, nin);
    activate(w->h1, w->d1, L * nh1);
    gemv8(w->h2, g->b2, g->w2, nh1, 1, w->h1, nh2p, nh1);
    activate(w->h2, w->d2, L * nh2p);
    output(g, w->h2, l);
}

void mlp_group_value(const mlp_group *g, const double *x, double *work, double *l)
{
    group_work w = work_areas(g, work);
    forward(g, x, &w, l);
}

void mlp_group_gradient(const mlp_group *g, const double *x, int k0, double *work, double *l, double *grad)
{
    int nin = g->nin, nh1 = g->nh1;
    group_work w = work_areas(g, work);
    double *d1 = w.d1, *d2 = w.d2, *u1 = w.u1, *c = w.c, *gz = w.gz;
    forward(g, x, &w, l);
    /* backward: u1 = W2^T (d2 . w3), dy/dz_k = sum_i (d1 . u1)_i W1[i][k] */
    multiply(c, d2, g->w3, L * g->nh2);
    gemv8(u1, NULL, g->w2, 1, nh1, c, nh1, g->nh2);
    multiply(c, d1, u1, L * nh1);
    gemv8(gz, NULL, g->w1 + (size_t)L * k0, 1, nin, c, nin - k0, nh1);
    multiply(grad, gz, g->grad_scale + (size_t)L * k0, L * (nin - k0));
}
