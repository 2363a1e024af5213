/* train.c - one muscle's network: split by model, normalise, Adam on the
 * Sobolev loss, keep the epoch with the best validation loss.
 *
 * Everything random (initial weights, validation models, the order of every
 * epoch) comes from Philox keyed by (seed, stream, purpose, epoch), so a
 * muscle's network does not depend on thread count or on the other muscles. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "kernel.h"
#include "msk/progress.h"
#include "msk/rng.h"
#include "train.h"

enum { STREAM_INIT = 11, STREAM_SPLIT = 12, STREAM_SHUFFLE = 13 };
#define ADAM_BETA1 0.9
#define ADAM_BETA2 0.999
#define ADAM_EPS 1e-8
#define M_PI_VALUE 3.14159265358979323846

void train_auto_hidden(int ncoord, int *nh1, int *nh2)
{
    int h = ncoord <= 1 ? 8 : (ncoord == 2 ? 12 : 16);
    *nh1 = *nh2 = h;
}

/* Training data in normalised float form, split into train and validation. */
typedef struct prepared {
    int nin, nc;
    int64_t ntrain, nval;
    float *z, *t, *g;            /* all samples, train first then validation */
    int nval_models;
    double in_mean[MSK_MLP_MAX_IN], in_scale[MSK_MLP_MAX_IN];
    double out_mean, out_scale;
    int64_t *order;              /* sample permutation for an epoch          */
} prepared;

/* splitmix64 step: the shuffle's fast stream, itself seeded from Philox so
 * that each (seed, stream, tag) has its own independent sequence. */
static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* Fisher-Yates shuffle of idx with draws keyed by (seed, stream, tag). */
static void shuffle(int64_t *idx, int64_t n, uint64_t seed, uint32_t stream, uint32_t tag, uint32_t purpose)
{
    uint32_t key[4];
    const uint32_t counter[4] = {stream, tag, purpose, 0}, k2[2] = {(uint32_t)seed, (uint32_t)(seed >> 32)};
    msk_philox4x32(counter, k2, key);
    uint64_t state = (uint64_t)key[0] << 32 | key[1];
    for (int64_t i = n - 1; i > 0; i--) {
        /* Multiply-shift maps 64 random bits to [0, i] without division. */
        int64_t j = (int64_t)(((unsigned __int128)splitmix64(&state) * (uint64_t)(i + 1)) >> 64);
        int64_t t = idx[i];
        idx[i] = idx[j];
        idx[j] = t;
    }
}

/* Validation models: a seeded random share of whole models. */
static unsigned char *choose_validation(const train_data *d, const train_config *c, uint32_t stream, int *nval)
{
    unsigned char *is_val = calloc((size_t)d->nmodel + 1, 1);
    int64_t *models = malloc(sizeof *models * (size_t)(d->nmodel + 1));
    if (!is_val || !models) { free(is_val); free(models); return NULL; }
    for (int i = 0; i < d->nmodel; i++) models[i] = i;
    shuffle(models, d->nmodel, c->seed, stream, 0, STREAM_SPLIT);
    int n = (int)floor(c->validation_fraction * d->nmodel + 0.5);
    if (n < 1 && d->nmodel > 1 && c->validation_fraction > 0) n = 1;
    if (n >= d->nmodel) n = d->nmodel - 1;
    for (int i = 0; i < n; i++) is_val[models[i]] = 1;
    free(models);
    *nval = n;
    return is_val;
}

/* Mean and standard deviation of each input and of l_mt over training rows. */
static void normalisation(const train_data *d, const unsigned char *is_val, prepared *p)
{
    int nin = d->nin, nout = 1 + d->ncoord;
    double sum[MSK_MLP_MAX_IN + 1] = {0}, sq[MSK_MLP_MAX_IN + 1] = {0};
    int64_t n = 0;
    for (int64_t r = 0; r < d->nsample; r++) {
        if (is_val[d->model[r]]) continue;
        n++;
        for (int i = 0; i <= nin; i++) {
            double v = i < nin ? d->inputs[r * nin + i] : d->outputs[r * nout];
            sum[i] += v;
            sq[i] += v * v;
        }
    }
    for (int i = 0; i <= nin; i++) {
        double mean = n ? sum[i] / n : 0.0, var = n ? sq[i] / n - mean * mean : 0.0;
        double sd = var > 1e-24 ? sqrt(var) : 1.0; /* a constant input stays as is */
        if (i < nin) { p->in_mean[i] = mean; p->in_scale[i] = sd; }
        else { p->out_mean = mean; p->out_scale = sd; }
    }
}

/* z = (x - mean)/scale; t = (l - mean)/scale; g_k = dl/dq_k * scale_q / scale_l
 * with dl/dq = -R. Training rows first, then validation rows. */
static void fill_normalised(const train_data *d, const unsigned char *is_val, prepared *p)
{
    int nin = d->nin, nc = d->ncoord, nout = 1 + nc;
    int64_t it = 0, iv = p->ntrain;
    for (int64_t r = 0; r < d->nsample; r++) {
        int64_t o = is_val[d->model[r]] ? iv++ : it++;
        for (int i = 0; i < nin; i++) p->z[o * nin + i] = (float)((d->inputs[r * nin + i] - p->in_mean[i]) / p->in_scale[i]);
        p->t[o] = (float)((d->outputs[r * nout] - p->out_mean) / p->out_scale);
        for (int k = 0; k < nc; k++)
            p->g[o * nc + k] = (float)(-d->outputs[r * nout + 1 + k] * p->in_scale[nin - nc + k] / p->out_scale);
    }
}

static int prepare(const train_data *d, const train_config *c, uint32_t stream, prepared *p, msk_error *err)
{
    memset(p, 0, sizeof *p);
    p->nin = d->nin;
    p->nc = d->ncoord;
    unsigned char *is_val = choose_validation(d, c, stream, &p->nval_models);
    if (!is_val) return msk_error_set(err, "out of memory");
    for (int64_t r = 0; r < d->nsample; r++) {
        if (d->model[r] < 0 || d->model[r] >= d->nmodel) {
            free(is_val);
            return msk_error_set(err, "sample %lld has model index %d outside 0..%d", (long long)r, d->model[r], d->nmodel - 1);
        }
        if (is_val[d->model[r]]) p->nval++;
        else p->ntrain++;
    }
    if (p->ntrain < 1) { free(is_val); return msk_error_set(err, "no training samples"); }
    size_t n = (size_t)d->nsample;
    p->z = malloc(sizeof *p->z * n * (size_t)d->nin);
    p->t = malloc(sizeof *p->t * n);
    p->g = malloc(sizeof *p->g * n * (size_t)(d->ncoord + 1));
    p->order = malloc(sizeof *p->order * (size_t)(p->ntrain + 1));
    if (!p->z || !p->t || !p->g || !p->order) { free(is_val); return msk_error_set(err, "out of memory"); }
    normalisation(d, is_val, p);
    fill_normalised(d, is_val, p);
    free(is_val);
    return MSK_OK;
}

static void release(prepared *p)
{
    free(p->z);
    free(p->t);
    free(p->g);
    free(p->order);
}

/* PyTorch's nn.Linear initialisation: U(-1/sqrt(fan_in), 1/sqrt(fan_in)). */
static void initialise(const kernel_shape *s, float *theta, uint64_t seed, uint32_t stream)
{
    kernel_params p = kernel_split(s, theta);
    struct { float *v; int count, fan_in; } parts[] = {
        {p.w1, s->nh1 * s->nin, s->nin}, {p.b1, s->nh1, s->nin}, {p.w2, s->nh2 * s->nh1, s->nh1},
        {p.b2, s->nh2, s->nh1}, {p.w3, s->nh2, s->nh2}, {p.b3, 1, s->nh2},
    };
    uint32_t counter = 0;
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++) {
        double bound = 1.0 / sqrt((double)parts[i].fan_in);
        for (int k = 0; k < parts[i].count; k++) {
            double u;
            msk_rng_uniform(seed, STREAM_INIT, stream, 0, counter++, 1, &u);
            parts[i].v[k] = (float)(bound * (2.0 * u - 1.0));
        }
    }
}

/* Constant for the first half, then cosine down to lr * final_fraction. */
static double learning_rate(const train_config *c, int epoch)
{
    int half = c->epochs / 2;
    if (epoch < half || c->epochs - half <= 1) return c->learning_rate;
    double x = (double)(epoch - half) / (double)(c->epochs - half - 1);
    double lo = c->learning_rate * c->final_lr_fraction;
    return lo + 0.5 * (c->learning_rate - lo) * (1.0 + cos(M_PI_VALUE * x));
}

typedef struct adam {
    int n;
    long step;
    float *m, *v, *grad;
} adam;

static void adam_update(adam *a, float *theta, double lr)
{
    a->step++;
    double c1 = 1.0 - pow(ADAM_BETA1, (double)a->step), c2 = 1.0 - pow(ADAM_BETA2, (double)a->step);
    float step = (float)(lr / c1), rc2 = (float)(1.0 / sqrt(c2));
    for (int i = 0; i < a->n; i++) {
        float g = a->grad[i];
        a->m[i] = (float)ADAM_BETA1 * a->m[i] + (float)(1.0 - ADAM_BETA1) * g;
        a->v[i] = (float)ADAM_BETA2 * a->v[i] + (float)(1.0 - ADAM_BETA2) * g * g;
        theta[i] -= step * a->m[i] / (sqrtf(a->v[i]) * rc2 + (float)ADAM_EPS);
    }
}

/* Mean loss over rows [begin, end) in batches (no gradient). */
static double mean_loss(const prepared *p, kernel_work *w, const kernel_shape *s, const float *theta,
                        double lambda, int64_t begin, int64_t end)
{
    double total = 0.0;
    for (int64_t r = begin; r < end; r += s->batch) {
        int n = (int)(end - r < s->batch ? end - r : s->batch);
        kernel_load(w, n, p->z + r * p->nin, p->t + r, p->g + r * p->nc);
        total += kernel_loss(w, theta, lambda, NULL) * n;
    }
    return end > begin ? total / (double)(end - begin) : 0.0;
}

static msk_mlp *to_network(const prepared *p, const kernel_shape *s, const float *theta, int ncoord)
{
    msk_mlp *n = msk_mlp_create(s->nin, s->nh1, s->nh2, ncoord, NULL);
    if (!n) return NULL;
    int np = kernel_nparam(s);
    double *dt = malloc(sizeof *dt * (size_t)np);
    if (!dt) { msk_mlp_destroy(n); return NULL; }
    for (int i = 0; i < np; i++) dt[i] = theta[i];
    msk_mlp_set_params(n, dt);
    free(dt);
    memcpy(n->in_mean, p->in_mean, sizeof(double) * (size_t)s->nin);
    memcpy(n->in_scale, p->in_scale, sizeof(double) * (size_t)s->nin);
    n->out_mean = p->out_mean;
    n->out_scale = p->out_scale;
    return n;
}

/* RMSE and max error in physical units (m) of the final network on the
 * rows of one split, in double with the core evaluator. */
static void physical_errors(const train_data *d, const msk_mlp *n, const unsigned char *want_val,
                            const unsigned char *is_val, double *rmse_l, double *max_l, double *rmse_r,
                            double *max_r)
{
    int nin = d->nin, nc = d->ncoord, nout = 1 + nc;
    double sl = 0, ml = 0, sr[MSK_MLP_MAX_IN] = {0}, mr[MSK_MLP_MAX_IN] = {0};
    int64_t count = 0;
    for (int64_t r = 0; r < d->nsample; r++) {
        if (is_val[d->model[r]] != *want_val) continue;
        double R[MSK_MLP_MAX_IN];
        double l = msk_mlp_geometry(n, d->inputs + r * nin, R, NULL, NULL, NULL);
        double e = fabs(l - d->outputs[r * nout]);
        sl += e * e;
        ml = e > ml ? e : ml;
        for (int k = 0; k < nc; k++) {
            double ek = fabs(R[k] - d->outputs[r * nout + 1 + k]);
            sr[k] += ek * ek;
            mr[k] = ek > mr[k] ? ek : mr[k];
        }
        count++;
    }
    double inv = count ? 1.0 / (double)count : 0.0;
    *rmse_l = sqrt(sl * inv);
    if (max_l) *max_l = ml;
    for (int k = 0; k < nc; k++) {
        rmse_r[k] = sqrt(sr[k] * inv);
        if (max_r) max_r[k] = mr[k];
    }
}

static void fill_metrics(const train_data *d, const train_config *c, uint32_t stream, const msk_mlp *n,
                         const prepared *p, msk_weights_meta *meta)
{
    int nval;
    unsigned char *is_val = choose_validation(d, c, stream, &nval);
    unsigned char yes = 1, no = 0;
    if (!is_val) return;
    physical_errors(d, n, &yes, is_val, &meta->val_rmse_length, &meta->val_max_length, meta->val_rmse_moment,
                    meta->val_max_moment);
    physical_errors(d, n, &no, is_val, &meta->train_rmse_length, NULL, meta->train_rmse_moment, NULL);
    free(is_val);
    meta->seed = c->seed;
    meta->epochs = c->epochs;
    meta->batch = c->batch;
    meta->learning_rate = c->learning_rate;
    meta->moment_weight = c->moment_weight;
    meta->ntrain = p->ntrain;
    meta->nval = p->nval;
    meta->nval_models = p->nval_models;
}

typedef struct trainer_state {
    kernel_shape shape;
    kernel_work *work;
    float *theta, *best;
    adam opt;
} trainer_state;

static int create_state(trainer_state *st, const prepared *p, const train_config *c, const int *coord)
{
    st->shape = (kernel_shape){p->nin, c->nh1, c->nh2, p->nc, coord, c->batch};
    int np = kernel_nparam(&st->shape);
    st->work = kernel_work_create(&st->shape);
    st->theta = calloc((size_t)np, sizeof(float));
    st->best = calloc((size_t)np, sizeof(float));
    st->opt = (adam){np, 0, calloc((size_t)np, sizeof(float)), calloc((size_t)np, sizeof(float)),
                     calloc((size_t)np, sizeof(float))};
    return st->work && st->theta && st->best && st->opt.m && st->opt.v && st->opt.grad ? MSK_OK : MSK_FAIL;
}

static void destroy_state(trainer_state *st)
{
    kernel_work_destroy(st->work);
    free(st->theta);
    free(st->best);
    free(st->opt.m);
    free(st->opt.v);
    free(st->opt.grad);
}

/* One epoch over the shuffled training rows; returns the mean batch loss. */
static double train_epoch(trainer_state *st, prepared *p, const train_config *c, uint32_t stream, int epoch)
{
    for (int64_t i = 0; i < p->ntrain; i++) p->order[i] = i;
    shuffle(p->order, p->ntrain, c->seed, stream, (uint32_t)epoch + 1, STREAM_SHUFFLE);
    double lr = learning_rate(c, epoch), total = 0.0;
    for (int64_t r = 0; r < p->ntrain; r += c->batch) {
        int n = (int)(p->ntrain - r < c->batch ? p->ntrain - r : c->batch);
        kernel_load_rows(st->work, n, p->order + r, p->z, p->t, p->g);
        total += kernel_loss(st->work, st->theta, c->moment_weight, st->opt.grad) * n;
        adam_update(&st->opt, st->theta, lr);
    }
    return total / (double)p->ntrain;
}

msk_mlp *train_muscle(const train_data *d, const train_config *c, uint32_t stream, msk_weights_meta *meta,
                      train_progress_fn progress, void *ctx, msk_error *err)
{
    if (d->nin < 1 || d->nin > MSK_MLP_MAX_IN || d->ncoord < 0 || d->ncoord > d->nin || c->batch < 1 ||
        c->epochs < 1 || c->nh1 < 1 || c->nh2 < 1 || c->nh1 > MSK_MLP_MAX_HIDDEN || c->nh2 > MSK_MLP_MAX_HIDDEN) {
        msk_error_set(err, "bad training set-up (inputs %d, coordinates %d, batch %d, epochs %d, hidden %d,%d)",
                      d->nin, d->ncoord, c->batch, c->epochs, c->nh1, c->nh2);
        return NULL;
    }
    double start = msk_seconds();
    prepared p;
    trainer_state st;
    memset(&st, 0, sizeof st);
    int coord[MSK_MLP_MAX_IN];
    for (int k = 0; k < d->ncoord; k++) coord[k] = d->nin - d->ncoord + k;
    msk_mlp *net = NULL;
    if (prepare(d, c, stream, &p, err) == MSK_OK) {
        if (create_state(&st, &p, c, coord) != MSK_OK) msk_error_set(err, "out of memory");
        else {
            int np = kernel_nparam(&st.shape);
            initialise(&st.shape, st.theta, c->seed, stream);
            memcpy(st.best, st.theta, sizeof(float) * (size_t)np);
            double best = INFINITY;
            int best_epoch = 0;
            for (int epoch = 0; epoch < c->epochs; epoch++) {
                double train_loss = train_epoch(&st, &p, c, stream, epoch);
                double val_loss = p.nval ? mean_loss(&p, st.work, &st.shape, st.theta, c->moment_weight, p.ntrain,
                                                     p.ntrain + p.nval)
                                         : train_loss;
                if (val_loss < best) {
                    best = val_loss;
                    best_epoch = epoch + 1;
                    memcpy(st.best, st.theta, sizeof(float) * (size_t)np);
                }
                if (progress) progress(ctx, epoch + 1, c->epochs, train_loss, val_loss);
            }
            net = to_network(&p, &st.shape, st.best, d->ncoord);
            if (!net) msk_error_set(err, "out of memory");
            else if (meta) {
                fill_metrics(d, c, stream, net, &p, meta);
                meta->best_epoch = best_epoch;
                meta->train_seconds = msk_seconds() - start;
            }
        }
    }
    destroy_state(&st);
    release(&p);
    return net;
}
