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

/* One entry of 8 lanes (GCC vector extension; two registers on AVX2). */
typedef double v8 __attribute__((vector_size(L * sizeof(double))));

static inline v8 load8(const double *p)
{
    v8 v;
    memcpy(&v, p, sizeof v);
    return v;
}

static inline void store8(double *p, v8 v) { memcpy(p, &v, sizeof v); }

/* Keeps the compiler from reassociating across this value
 * (-fassociative-math): the final dot product has mlp.c's order. Through
 * memory, so that it works for a v8 in one register (AVX-512) or two. */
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
 * index an entry of 8 lanes; init NULL: 0): per output one fused
 * multiply-add chain in r order from init, as mlp.c's gemv. Four outputs
 * per pass keep their accumulators in registers. */
static inline __attribute__((always_inline)) void gemv8(double *restrict out, const double *restrict init,
                                                        const double *restrict W, int so, int sr,
                                                        const double *restrict x, int nout, int nr)
{
    int o = 0;
    for (; o + 4 <= nout; o += 4) {
        v8 a0 = {0}, a1 = {0}, a2 = {0}, a3 = {0};
        if (init) {
            a0 = load8(init + (size_t)L * o);
            a1 = load8(init + (size_t)L * (o + 1));
            a2 = load8(init + (size_t)L * (o + 2));
            a3 = load8(init + (size_t)L * (o + 3));
        }
        const double *w = W + (size_t)L * o * so;
        for (int r = 0; r < nr; r++, w += (size_t)L * sr) {
            v8 xr = load8(x + (size_t)L * r);
            a0 += load8(w) * xr;
            a1 += load8(w + (size_t)L * so) * xr;
            a2 += load8(w + (size_t)L * 2 * so) * xr;
            a3 += load8(w + (size_t)L * 3 * so) * xr;
        }
        store8(out + (size_t)L * o, a0);
        store8(out + (size_t)L * (o + 1), a1);
        store8(out + (size_t)L * (o + 2), a2);
        store8(out + (size_t)L * (o + 3), a3);
    }
    for (; o < nout; o++) {
        v8 a = init ? load8(init + (size_t)L * o) : (v8){0};
        const double *w = W + (size_t)L * o * so;
        for (int r = 0; r < nr; r++, w += (size_t)L * sr) a += load8(w) * load8(x + (size_t)L * r);
        store8(out + (size_t)L * o, a);
    }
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

/* b3 + w3 . h2 in the order of mlp.c's dot_w3 on every lane: slot s sums
 * the units j = s (mod 8) in j order, then ((s0 + s4) + (s2 + s6)) +
 * ((s1 + s5) + (s3 + s7)), then + b3. */
static v8 dot_w3(const mlp_group *g, const double *h2)
{
    v8 s[8];
    for (int k = 0; k < 8; k++) s[k] = (v8){0};
    for (int j = 0; j < g->nh2_pad; j++) s[j % 8] += load8(g->w3 + (size_t)L * j) * load8(h2 + (size_t)L * j);
    v8 q[4], t[2];
    for (int k = 0; k < 4; k++) { q[k] = s[k] + s[k + 4]; FIX_ORDER(q[k]); }
    for (int k = 0; k < 2; k++) { t[k] = q[k] + q[k + 2]; FIX_ORDER(t[k]); }
    v8 y = t[0] + t[1];
    FIX_ORDER(y);
    return y + load8(g->b3);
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
    for (int k = 0; k < nin; k++)
        store8(w->z + (size_t)L * k, (load8(x + (size_t)L * k) - load8(g->in_mean + (size_t)L * k)) /
                                         load8(g->in_scale + (size_t)L * k));
    gemv8(w->h1, g->b1, g->w1, nin, 1, w->z, nh1, nin);
    activate(w->h1, w->d1, L * nh1);
    gemv8(w->h2, g->b2, g->w2, nh1, 1, w->h1, nh2p, nh1);
    activate(w->h2, w->d2, L * nh2p);
    v8 y = dot_w3(g, w->h2);
    store8(l, load8(g->out_mean) + load8(g->out_scale) * y);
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
    for (int j = 0; j < g->nh2; j++)
        store8(c + (size_t)L * j, load8(d2 + (size_t)L * j) * load8(g->w3 + (size_t)L * j));
    gemv8(u1, NULL, g->w2, 1, nh1, c, nh1, g->nh2);
    for (int i = 0; i < nh1; i++) store8(c + (size_t)L * i, load8(d1 + (size_t)L * i) * load8(u1 + (size_t)L * i));
    gemv8(gz, NULL, g->w1 + (size_t)L * k0, 1, nin, c, nin - k0, nh1);
    for (int k = k0; k < nin; k++)
        store8(grad + (size_t)L * (k - k0), load8(gz + (size_t)L * (k - k0)) * load8(g->grad_scale + (size_t)L * k));
}
