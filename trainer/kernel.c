/* kernel.c - minibatch forward pass, input-derivative tangents, and the
 * reverse pass through both, for the Sobolev loss.
 *
 * Value and the nc tangents share layer 2: S1 = [h1 | dh1^(1) .. dh1^(nc)]
 * (nh1 x (1 + nc) B) gives A2 = W2 S1 in one product, and the reverse pass
 * uses W2^T on the stacked adjoints. Tangent k: dh1 = d1 . W1[:, c_k],
 * da2 = W2 dh1, dh2 = d2 . da2, g_k = w3 . dh2, with d = 1 - h^2. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "kernel.h"

struct kernel_work {
    kernel_shape s;
    int n;                       /* samples loaded                          */
    int cols;                    /* (1 + nc) * batch                        */
    int *coord;
    kernel_real *z;              /* nin x B                                  */
    kernel_real *t;              /* B                                        */
    kernel_real *g;              /* nc x B                                   */
    kernel_real *h1, *d1;        /* nh1 x B                                  */
    kernel_real *s1;             /* nh1 x cols: h1 then tangents             */
    kernel_real *a2;             /* nh2 x cols: a2 then da2 (tangents)       */
    kernel_real *h2, *d2;        /* nh2 x B                                  */
    kernel_real *e;              /* cols: residual weights (value, tangents) */
    kernel_real *adj2;           /* nh2 x cols                               */
    kernel_real *adj1;           /* nh1 x cols                               */
    kernel_real *abar1;          /* nh1 x B                                  */
};

/* tanh as a rational function (|error| ~ 1 ulp in float), branch-free so
 * the compiler vectorises the loops that call it. */
static inline kernel_real tanh_fast(kernel_real x)
{
#ifdef KERNEL_EXACT_TANH
    return tanh(x); /* the double build of the tests checks the algebra */
#endif
    const kernel_real clamp = (kernel_real)7.90531110763549805;
    x = x > clamp ? clamp : (x < -clamp ? -clamp : x);
    kernel_real x2 = x * x;
    kernel_real p = (kernel_real)-2.76076847742355e-16;
    p = p * x2 + (kernel_real)2.00018790482477e-13;
    p = p * x2 + (kernel_real)-8.60467152213735e-11;
    p = p * x2 + (kernel_real)5.12229709037114e-08;
    p = p * x2 + (kernel_real)1.48572235717979e-05;
    p = p * x2 + (kernel_real)6.37261928875436e-04;
    p = p * x2 + (kernel_real)4.89352455891786e-03;
    p = p * x;
    kernel_real q = (kernel_real)1.19825839466702e-06;
    q = q * x2 + (kernel_real)1.18534705686654e-04;
    q = q * x2 + (kernel_real)2.26843463243900e-03;
    q = q * x2 + (kernel_real)4.89352518554385e-03;
    return p / q;
}

int kernel_nparam(const kernel_shape *s)
{
    return s->nh1 * s->nin + s->nh1 + s->nh2 * s->nh1 + s->nh2 + s->nh2 + 1;
}

kernel_params kernel_split(const kernel_shape *s, kernel_real *theta)
{
    kernel_params p;
    p.w1 = theta;
    p.b1 = p.w1 + s->nh1 * s->nin;
    p.w2 = p.b1 + s->nh1;
    p.b2 = p.w2 + s->nh2 * s->nh1;
    p.w3 = p.b2 + s->nh2;
    p.b3 = p.w3 + s->nh2;
    return p;
}

static kernel_real *alloc_real(size_t n)
{
    /* 64-byte alignment for full-width vector loads. */
    size_t bytes = ((n * sizeof(kernel_real) + 63) / 64) * 64;
    void *p = aligned_alloc(64, bytes ? bytes : 64);
    if (p) memset(p, 0, bytes ? bytes : 64);
    return p;
}

kernel_work *kernel_work_create(const kernel_shape *s)
{
    kernel_work *w = calloc(1, sizeof *w);
    if (!w) return NULL;
    w->s = *s;
    int B = s->batch, cols = (1 + s->nc) * B;
    w->cols = cols;
    w->coord = malloc(sizeof *w->coord * (size_t)(s->nc + 1));
    if (w->coord) memcpy(w->coord, s->coord, sizeof *w->coord * (size_t)s->nc);
    w->s.coord = w->coord;
    w->z = alloc_real((size_t)s->nin * B);
    w->t = alloc_real((size_t)B);
    w->g = alloc_real((size_t)(s->nc + 1) * B);
    w->h1 = alloc_real((size_t)s->nh1 * B);
    w->d1 = alloc_real((size_t)s->nh1 * B);
    w->s1 = alloc_real((size_t)s->nh1 * cols);
    w->a2 = alloc_real((size_t)s->nh2 * cols);
    w->h2 = alloc_real((size_t)s->nh2 * B);
    w->d2 = alloc_real((size_t)s->nh2 * B);
    w->e = alloc_real((size_t)cols);
    w->adj2 = alloc_real((size_t)s->nh2 * cols);
    w->adj1 = alloc_real((size_t)s->nh1 * cols);
    w->abar1 = alloc_real((size_t)s->nh1 * B);
    if (!w->coord || !w->z || !w->t || !w->g || !w->h1 || !w->d1 || !w->s1 || !w->a2 || !w->h2 ||
        !w->d2 || !w->e || !w->adj2 || !w->adj1 || !w->abar1) {
        kernel_work_destroy(w);
        return NULL;
    }
    return w;
}

void kernel_work_destroy(kernel_work *w)
{
    if (!w) return;
    free(w->coord);
    free(w->z);
    free(w->t);
    free(w->g);
    free(w->h1);
    free(w->d1);
    free(w->s1);
    free(w->a2);
    free(w->h2);
    free(w->d2);
    free(w->e);
    free(w->adj2);
    free(w->adj1);
    free(w->abar1);
    free(w);
}

/* A partial batch is padded with zero columns whose residuals are zero, so
 * every loop below runs over whole, contiguous batches. */
void kernel_load(kernel_work *w, int n, const kernel_real *z, const kernel_real *t, const kernel_real *g)
{
    const kernel_shape *s = &w->s;
    int B = s->batch;
    w->n = n;
    for (int b = 0; b < B; b++) {
        int real = b < n;
        for (int i = 0; i < s->nin; i++) w->z[i * B + b] = real ? z[b * s->nin + i] : 0;
        w->t[b] = real ? t[b] : 0;
        for (int k = 0; k < s->nc; k++) w->g[k * B + b] = real ? g[b * s->nc + k] : 0;
    }
}

void kernel_load_rows(kernel_work *w, int n, const int64_t *idx, const kernel_real *z, const kernel_real *t,
                      const kernel_real *g)
{
    const kernel_shape *s = &w->s;
    int B = s->batch;
    w->n = n;
    for (int b = 0; b < B; b++) {
        int real = b < n;
        const kernel_real *zr = real ? z + idx[b] * s->nin : NULL;
        const kernel_real *gr = real ? g + idx[b] * s->nc : NULL;
        for (int i = 0; i < s->nin; i++) w->z[i * B + b] = real ? zr[i] : 0;
        w->t[b] = real ? t[idx[b]] : 0;
        for (int k = 0; k < s->nc; k++) w->g[k * B + b] = real ? gr[k] : 0;
    }
}

/* Layer 1 and the tangents' first layer: h1, d1, and S1 = [h1 | d1 . W1[:, c_k]]. */
static void forward_layer1(kernel_work *w, const kernel_params *p)
{
    const kernel_shape *s = &w->s;
    int B = s->batch, n = B;
    for (int j = 0; j < s->nh1; j++) {
        kernel_real *h = w->h1 + j * B, *d = w->d1 + j * B;
        const kernel_real *wr = p->w1 + j * s->nin;
        for (int b = 0; b < n; b++) h[b] = p->b1[j];
        for (int i = 0; i < s->nin; i++) {
            kernel_real c = wr[i];
            const kernel_real *zi = w->z + i * B;
            for (int b = 0; b < n; b++) h[b] += c * zi[b];
        }
        kernel_real *row = w->s1 + (size_t)j * w->cols;
        for (int b = 0; b < n; b++) {
            h[b] = tanh_fast(h[b]);
            d[b] = 1 - h[b] * h[b];
            row[b] = h[b];
        }
        for (int k = 0; k < s->nc; k++) {
            kernel_real c = wr[s->coord[k]];
            kernel_real *tk = row + (k + 1) * B;
            for (int b = 0; b < n; b++) tk[b] = d[b] * c;
        }
    }
}

/* Layer 2 on all channels: A2 = W2 S1 (+ b2 on the value channel). */
static void forward_layer2(kernel_work *w, const kernel_params *p)
{
    const kernel_shape *s = &w->s;
    int B = s->batch, cols = w->cols;
    for (int j = 0; j < s->nh2; j++) {
        kernel_real *a = w->a2 + (size_t)j * cols;
        for (int c = 0; c < cols; c++) a[c] = c < B ? p->b2[j] : 0;
        const kernel_real *wr = p->w2 + j * s->nh1;
        for (int i = 0; i < s->nh1; i++) {
            kernel_real c = wr[i];
            const kernel_real *si = w->s1 + (size_t)i * cols;
            for (int col = 0; col < cols; col++) a[col] += c * si[col];
        }
        kernel_real *h = w->h2 + j * B, *d = w->d2 + j * B;
        for (int b = 0; b < B; b++) {
            h[b] = tanh_fast(a[b]);
            d[b] = 1 - h[b] * h[b];
        }
    }
}

/* Outputs, loss and the residual weights e (dLoss/dy, dLoss/dg_k). */
static double outputs_and_loss(kernel_work *w, const kernel_params *p, double lambda)
{
    const kernel_shape *s = &w->s;
    int B = s->batch, n = w->n, nc = s->nc;
    /* Columns past n are padding: their residuals stay zero. */
    double loss = 0.0, wd = nc ? lambda / nc : 0.0;
    kernel_real *e = w->e;
    for (int c = 0; c < (1 + nc) * B; c++) e[c] = 0;
    /* y and g_k accumulate into e first, then become residuals. */
    for (int j = 0; j < s->nh2; j++) {
        kernel_real c3 = p->w3[j];
        const kernel_real *h = w->h2 + j * B, *d = w->d2 + j * B, *a = w->a2 + (size_t)j * w->cols;
        for (int b = 0; b < B; b++) e[b] += c3 * h[b];
        for (int k = 0; k < nc; k++)
            for (int b = 0; b < B; b++) e[(k + 1) * B + b] += c3 * d[b] * a[(k + 1) * B + b];
    }
    kernel_real inv = (kernel_real)(1.0 / n);
    for (int b = 0; b < B; b++) {
        kernel_real r = b < n ? e[b] + *p->b3 - w->t[b] : 0;
        loss += (double)r * r;
        e[b] = 2 * r * inv;
    }
    for (int k = 0; k < nc; k++)
        for (int b = 0; b < B; b++) {
            kernel_real r = b < n ? e[(k + 1) * B + b] - w->g[k * B + b] : 0;
            loss += wd * (double)r * r;
            e[(k + 1) * B + b] = (kernel_real)(2 * wd) * r * inv;
        }
    return loss / n;
}

/* Adjoints of layer-2 pre-activations on every channel, and dLoss/dw3, b3.
 * Value channel: e_y w3 d2 + sum_k e_k w3 da2_k (-2 h2 d2); tangent k:
 * e_k w3 d2. */
static void backward_output(kernel_work *w, const kernel_params *p, kernel_params *gp)
{
    const kernel_shape *s = &w->s;
    int B = s->batch, n = B, nc = s->nc;
    const kernel_real *e = w->e;
    kernel_real gb3 = 0;
    for (int b = 0; b < n; b++) gb3 += e[b];
    *gp->b3 = gb3;
    for (int j = 0; j < s->nh2; j++) {
        kernel_real c3 = p->w3[j], gw3 = 0;
        const kernel_real *h = w->h2 + j * B, *d = w->d2 + j * B, *a = w->a2 + (size_t)j * w->cols;
        kernel_real *adj = w->adj2 + (size_t)j * w->cols;
        for (int b = 0; b < n; b++) {
            gw3 += e[b] * h[b];
            adj[b] = e[b] * c3 * d[b];
        }
        for (int k = 0; k < nc; k++) {
            const kernel_real *ak = a + (k + 1) * B, *ek = e + (k + 1) * B;
            kernel_real *adjk = adj + (k + 1) * B;
            for (int b = 0; b < n; b++) {
                gw3 += ek[b] * d[b] * ak[b];
                adj[b] += ek[b] * c3 * ak[b] * (-2 * h[b] * d[b]);
                adjk[b] = ek[b] * c3 * d[b];
            }
        }
        gp->w3[j] = gw3;
    }
}

/* dLoss/dW2 = adj2 S1^T, dLoss/db2 = sum of the value channel, and
 * adj1 = W2^T adj2 (adjoints of S1). */
static void backward_layer2(kernel_work *w, const kernel_params *p, kernel_params *gp)
{
    const kernel_shape *s = &w->s;
    int B = s->batch, cols = w->cols;
    memset(w->adj1, 0, sizeof(kernel_real) * (size_t)s->nh1 * (size_t)cols);
    for (int j = 0; j < s->nh2; j++) {
        const kernel_real *adj = w->adj2 + (size_t)j * cols;
        kernel_real gb = 0;
        for (int b = 0; b < B; b++) gb += adj[b];
        gp->b2[j] = gb;
        const kernel_real *wr = p->w2 + j * s->nh1;
        kernel_real *gw = gp->w2 + j * s->nh1;
        for (int i = 0; i < s->nh1; i++) {
            const kernel_real *si = w->s1 + (size_t)i * cols;
            kernel_real *a1 = w->adj1 + (size_t)i * cols, c = wr[i], acc = 0;
            for (int col = 0; col < cols; col++) {
                acc += adj[col] * si[col];
                a1[col] += c * adj[col];
            }
            gw[i] = acc;
        }
    }
}

/* Through layer 1: the value channel's adjoint of h1 and the tangents'
 * adjoints (of dh1 = d1 . W1[:, c_k]) give dLoss/dW1, b1. */
static void backward_layer1(kernel_work *w, const kernel_params *p, kernel_params *gp)
{
    const kernel_shape *s = &w->s;
    int B = s->batch, n = B, nc = s->nc;
    for (int j = 0; j < s->nh1; j++) {
        const kernel_real *h = w->h1 + j * B, *d = w->d1 + j * B, *a1 = w->adj1 + (size_t)j * w->cols;
        const kernel_real *wr = p->w1 + j * s->nin;
        kernel_real *abar = w->abar1 + j * B, *gw = gp->w1 + j * s->nin;
        for (int b = 0; b < n; b++) abar[b] = a1[b] * d[b];
        for (int i = 0; i < s->nin; i++) gw[i] = 0;
        for (int k = 0; k < nc; k++) {
            const kernel_real *ak = a1 + (k + 1) * B;
            kernel_real c = wr[s->coord[k]], acc = 0;
            for (int b = 0; b < n; b++) {
                acc += ak[b] * d[b];
                abar[b] += ak[b] * c * (-2 * h[b] * d[b]);
            }
            gw[s->coord[k]] += acc;
        }
        kernel_real gb = 0;
        for (int b = 0; b < n; b++) gb += abar[b];
        gp->b1[j] = gb;
        for (int i = 0; i < s->nin; i++) {
            const kernel_real *zi = w->z + i * B;
            kernel_real acc = 0;
            for (int b = 0; b < n; b++) acc += abar[b] * zi[b];
            gw[i] += acc;
        }
    }
}

double kernel_loss(kernel_work *w, const kernel_real *theta, double lambda, kernel_real *grad)
{
    kernel_params p = kernel_split(&w->s, (kernel_real *)theta);
    forward_layer1(w, &p);
    forward_layer2(w, &p);
    double loss = outputs_and_loss(w, &p, lambda);
    if (grad) {
        kernel_params gp = kernel_split(&w->s, grad);
        backward_output(w, &p, &gp);
        backward_layer2(w, &p, &gp);
        backward_layer1(w, &p, &gp);
    }
    return loss;
}
