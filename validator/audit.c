/* audit.c - static audit of the surrogate networks against the core
 * geometry on fresh models (another seed, the generic model, uniform 0.85 and
 * 1.15, and corners at 0.8 / 1.2) and random poses in the sampling ranges. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "audit.h"
#include "msk/kinematics.h"
#include "msk/motion.h"
#include "msk/path.h"
#include "msk/plan.h"
#include "msk/progress.h"
#include "msk/rng.h"
#include "msk/scale.h"
#include "msk/sha256.h"

enum { STREAM_MODELS = 21, STREAM_POSES = 22, STREAM_CORNERS = 23 };
#define NCORNER 8
#define SWITCH_BAND (acos(-1.0) / 180.0) /* 1 degree */
#define MIRROR_SAMPLES 2000
/* Motions are played on the generic, 0.85, 1.15 and the first random models. */
#define MOTION_MODELS 6

/* ---- networks ----------------------------------------------------------- */
/* Loads the muscle's network if present; a file that exists but does not
 * load is an error for the run (a damaged weights directory). */
static int load_network(const msk_model *m, const char *dir, audit_muscle *a, msk_error *err)
{
    const char *name = MSK_NAME(m, m->muscles[a->muscle].name);
    snprintf(a->weights_path, sizeof a->weights_path, "%s/%s.h5", dir, name);
    FILE *f = fopen(a->weights_path, "rb");
    if (!f) {
        snprintf(a->reason, sizeof a->reason, "no network file %s.h5 in the weights directory", name);
        return MSK_OK;
    }
    fclose(f);
    if (!(a->net = msk_weights_load(a->weights_path, &a->meta, err))) return MSK_FAIL;
    if (msk_sha256_file(a->weights_path, a->weights_sha256, err)) return MSK_FAIL;
    a->have_network = 1;
    int source[MSK_MLP_MAX_IN], n = a->net->nin;
    if (!msk_weights_match(m, a->muscle, &a->meta, source) || n != a->meta.nin) {
        a->have_network = 0;
        snprintf(a->reason, sizeof a->reason, "the network's inputs differ from the muscle's coordinates and bodies");
        return MSK_OK;
    }
    a->source = malloc(sizeof *a->source * (size_t)n);
    if (!a->source) return msk_error_set(err, "out of memory");
    memcpy(a->source, source, sizeof *a->source * (size_t)n);
    return MSK_OK;
}

/* ---- test set ------------------------------------------------------------ */
/* nbody x 3 factors of test model t: generic, 0.85, 1.15, corners, random. */
static void test_factors(const msk_model *m, const audit_config *c, int t, double *f)
{
    int n = 3 * m->nbody;
    if (t < 3) {
        double v = t == 0 ? 1.0 : (t == 1 ? 0.85 : 1.15);
        for (int i = 0; i < n; i++) f[i] = v;
        return;
    }
    double *u = f;
    if (t < 3 + NCORNER) {
        msk_rng_uniform(c->seed, STREAM_CORNERS, (uint32_t)t, 0, 0, n, u);
        for (int i = 0; i < n; i++) f[i] = u[i] < 0.5 ? 0.8 : 1.2;
    } else {
        msk_rng_uniform(c->seed, STREAM_MODELS, (uint32_t)t, 0, 0, n, u);
        for (int i = 0; i < n; i++) f[i] = 0.8 + 0.4 * u[i];
    }
    for (int i = 0; i < 3; i++) f[i] = 1.0; /* ground */
}

static void test_pose(const msk_model *m, const msk_plan *plan, const audit_config *c, int t, int p, double *q)
{
    double u[256];
    int n = m->ncoord < 256 ? m->ncoord : 256;
    msk_rng_uniform(c->seed, STREAM_POSES, (uint32_t)t, (uint32_t)p, 0, n, u);
    for (int k = 0; k < m->ncoord; k++)
        q[k] = plan->has_range[k] && k < n ? plan->range_lo[k] + (plan->range_hi[k] - plan->range_lo[k]) * u[k]
                                           : m->coords[k].default_value;
}

static int near_switch(const msk_model *m, int i, const double *q)
{
    const msk_muscle *mu = &m->muscles[i];
    for (int p = 0; p < mu->npoint; p++) {
        const msk_path_point *pt = &m->points[mu->point_adr + p];
        if (pt->type != MSK_POINT_CONDITIONAL) continue;
        double v = q[pt->coord];
        if (fabs(v - pt->range[0]) < SWITCH_BAND || fabs(v - pt->range[1]) < SWITCH_BAND) return 1;
    }
    return 0;
}

/* Network inputs of a muscle at (factors, q). */
static void network_inputs(const audit_muscle *a, const double *f, const double *q, double *x)
{
    msk_weights_gather(a->source, a->net->nin, f, q, x);
}

/* ---- errors ----------------------------------------------------------------- */
typedef struct error_store {
    int64_t nsample;           /* random-pose samples, then motion samples */
    int64_t motion_begin;      /* first motion sample                      */
    int64_t motion_rows;       /* rows of all motions (per motion model)   */
    int nout;                  /* total outputs over muscles               */
    int *out_adr;              /* per audit muscle: first output           */
    float *err;                /* nout x nsample: network - reference (m)  */
    unsigned char *flag;       /* nmuscle x nsample: near a switch         */
    unsigned char *outside;    /* nmuscle x nsample: 0 inside the training
                                  domain, else 1 + its worst input         */
} error_store;

/* Errors of every network at the pose in d->q of scaled model s. */
static void evaluate_sample(const msk_model *s, const audit_result *r, error_store *es, msk_data *d,
                            const double *f, int64_t sample)
{
    msk_geometry(s, d);
    for (int i = 0; i < r->nmuscle; i++) {
        const audit_muscle *a = &r->muscles[i];
        if (!a->have_network) continue;
        const msk_muscle *mu = &s->muscles[a->muscle];
        double x[MSK_MLP_MAX_IN], R[MSK_MLP_MAX_IN];
        network_inputs(a, f, d->q, x);
        int worst = 0;
        if (msk_weights_outside(&a->meta, x, &worst, NULL))
            es->outside[(size_t)i * es->nsample + sample] = (unsigned char)(1 + worst);
        double l = msk_mlp_geometry(a->net, x, R, NULL, NULL, NULL);
        float *e = es->err + (size_t)es->out_adr[i] * es->nsample + sample;
        e[0] = (float)(l - d->length[a->muscle]);
        for (int k = 0; k < mu->ncoord; k++)
            e[(size_t)(k + 1) * es->nsample] = (float)(R[k] - d->moment_arm[mu->coord_adr + k]);
        es->flag[(size_t)i * es->nsample + sample] = (unsigned char)near_switch(s, a->muscle, d->q);
    }
}

/* Random poses of test model t, then (for the first models) the rows of
 * every motion. */
static void evaluate_model(const msk_model *g, const msk_plan *plan, const audit_config *c, audit_result *r,
                           error_store *es, const msk_motion *const *motions, int t, msk_data *d, double *f)
{
    test_factors(g, c, t, f);
    msk_model *s = msk_scale(g, f, 0.0, NULL);
    if (!s) return;
    for (int p = 0; p < c->poses_per_model; p++) {
        test_pose(g, plan, c, t, p, d->q);
        evaluate_sample(s, r, es, d, f, (int64_t)t * c->poses_per_model + p);
    }
    int slot = t < 3 ? t : t - NCORNER; /* generic, 0.85, 1.15, then random ones */
    if ((t < 3 || t >= 3 + NCORNER) && slot < MOTION_MODELS) {
        int64_t sample = (int64_t)r->nmodel * c->poses_per_model + (int64_t)slot * es->motion_rows;
        for (int k = 0; k < c->nmotion; k++)
            for (int row = 0; row < motions[k]->nrow; row++) {
                msk_motion_pose(motions[k], g, motions[k]->time[row], d->q, NULL, NULL);
                evaluate_sample(s, r, es, d, f, sample++);
            }
    }
    msk_model_destroy(s);
}

static int compare_abs(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

void audit_statistics(const float *e, const unsigned char *flag, int64_t n, float *work, audit_stats *st)
{
    memset(st, 0, sizeof *st);
    double s2 = 0, s2w = 0;
    int64_t m = 0, under = 0;
    for (int64_t i = 0; i < n; i++) {
        double v = fabs((double)e[i]);
        if (flag[i]) {
            st->n_switch++;
            s2w += v * v;
            st->max_switch = fmax(st->max_switch, v);
            continue;
        }
        work[m++] = (float)v;
        s2 += v * v;
        st->max = fmax(st->max, v);
        under += v < 1e-3;
    }
    st->n = m;
    if (m) {
        qsort(work, (size_t)m, sizeof *work, compare_abs);
        st->rmse = sqrt(s2 / m);
        st->p95 = work[(int64_t)(0.95 * (m - 1))];
        st->p99 = work[(int64_t)(0.99 * (m - 1))];
        st->share_under_1mm = (double)under / m;
    }
    if (st->n_switch) st->rmse_switch = sqrt(s2w / st->n_switch);
}

/* ---- mirror check ------------------------------------------------------- */
static double mirror_sign(const char *coord)
{
    static const char *negated[] = {"pelvis_list", "pelvis_rotation", "pelvis_tz", "lumbar_bending", "lumbar_rotation"};
    for (size_t i = 0; i < sizeof negated / sizeof negated[0]; i++)
        if (strcmp(coord, negated[i]) == 0) return -1.0;
    return 1.0;
}

static void swap_side(const char *in, char *out, size_t size)
{
    snprintf(out, size, "%s", in);
    /* the side suffix ends a body name (before ".x") or a coordinate name */
    char *p = strstr(out, "_r.");
    if (!p) p = strstr(out, "_l.");
    if (!p) {
        size_t n = strlen(out);
        if (n > 2 && out[n - 2] == '_' && (out[n - 1] == 'r' || out[n - 1] == 'l')) p = out + n - 2;
    }
    if (p) p[1] = p[1] == 'r' ? 'l' : 'r';
}

static void mirror_check(const msk_model *g, const msk_plan *plan, const audit_config *c, audit_result *r)
{
    for (int i = 0; i < r->nmuscle; i++) {
        audit_muscle *a = &r->muscles[i];
        a->twin = -1;
        const char *name = MSK_NAME(g, g->muscles[a->muscle].name);
        size_t len = strlen(name);
        if (!a->have_network || len < 2 || strcmp(name + len - 2, "_r")) continue;
        char twin[256];
        swap_side(name, twin, sizeof twin);
        for (int j = 0; j < r->nmuscle; j++)
            if (r->muscles[j].have_network && strcmp(MSK_NAME(g, g->muscles[r->muscles[j].muscle].name), twin) == 0) a->twin = j;
        if (a->twin < 0) continue;
        audit_muscle *b = &r->muscles[a->twin];
        /* input k of the twin takes input perm[k] of this muscle */
        int perm[MSK_MLP_MAX_IN], ok = a->net->nin == b->net->nin;
        double sign[MSK_MLP_MAX_IN];
        for (int k = 0; ok && k < b->net->nin; k++) {
            char want[MSK_WEIGHTS_NAME_MAX];
            swap_side(b->meta.in_names[k], want, sizeof want);
            perm[k] = -1;
            for (int q = 0; q < a->net->nin; q++)
                if (strcmp(a->meta.in_names[q], want) == 0) perm[k] = q;
            sign[k] = mirror_sign(b->meta.in_names[k]);
            ok = perm[k] >= 0;
        }
        if (!ok) continue;
        double *f = malloc(sizeof *f * 3 * (size_t)g->nbody), *q = malloc(sizeof *q * (size_t)g->ncoord);
        for (int s = 0; s < MIRROR_SAMPLES && f && q; s++) {
            int t = 3 + NCORNER + s % (c->test_models > 0 ? c->test_models : 1);
            test_factors(g, c, t, f);
            test_pose(g, plan, c, t, s, q);
            double x[MSK_MLP_MAX_IN], y[MSK_MLP_MAX_IN], Ra[MSK_MLP_MAX_IN], Rb[MSK_MLP_MAX_IN];
            network_inputs(a, f, q, x);
            for (int k = 0; k < b->net->nin; k++) y[k] = sign[k] * x[perm[k]];
            double la = msk_mlp_geometry(a->net, x, Ra, NULL, NULL, NULL);
            double lb = msk_mlp_geometry(b->net, y, Rb, NULL, NULL, NULL);
            a->mirror_length = fmax(a->mirror_length, fabs(la - lb));
            int ns = b->net->nin - b->net->ncoord;
            for (int k = 0; k < b->net->ncoord; k++)
                a->mirror_moment = fmax(a->mirror_moment, fabs(Ra[perm[ns + k] - (a->net->nin - a->net->ncoord)] -
                                                               sign[ns + k] * Rb[k]));
        }
        free(f);
        free(q);
    }
}

/* ---- the run ------------------------------------------------------------- */
static int allocate_store(audit_result *r, const audit_config *c, error_store *es, const msk_model *g,
                          const msk_motion *const *motions)
{
    es->motion_rows = 0;
    for (int k = 0; k < c->nmotion; k++) es->motion_rows += motions[k]->nrow;
    int motion_models = 3 + c->test_models < MOTION_MODELS ? 3 + c->test_models : MOTION_MODELS;
    es->motion_begin = (int64_t)r->nmodel * c->poses_per_model;
    es->nsample = es->motion_begin + motion_models * es->motion_rows;
    es->out_adr = malloc(sizeof *es->out_adr * (size_t)(r->nmuscle + 1));
    if (!es->out_adr) return MSK_FAIL;
    es->nout = 0;
    for (int i = 0; i < r->nmuscle; i++) {
        es->out_adr[i] = es->nout;
        es->nout += 1 + g->muscles[r->muscles[i].muscle].ncoord;
    }
    es->err = calloc((size_t)es->nout * (size_t)es->nsample + 1, sizeof *es->err);
    es->flag = calloc((size_t)r->nmuscle * (size_t)es->nsample + 1, 1);
    es->outside = calloc((size_t)r->nmuscle * (size_t)es->nsample + 1, 1);
    return es->err && es->flag && es->outside ? MSK_OK : MSK_FAIL;
}

static void count_outside(audit_muscle *a, const unsigned char *outside, const error_store *es)
{
    for (int64_t n = 0; n < es->nsample; n++) {
        if (!outside[n]) continue;
        a->outside++;
        a->outside_motion += n >= es->motion_begin;
        a->outside_by_input[outside[n] - 1]++;
    }
}

static void summarise(const msk_model *g, const audit_config *c, audit_result *r, const error_store *es)
{
    float *work = malloc(sizeof *work * (size_t)(es->nsample + 1));
    for (int i = 0; i < r->nmuscle && work; i++) {
        audit_muscle *a = &r->muscles[i];
        if (!a->have_network) { a->pass = 0; continue; }
        const unsigned char *flag = es->flag + (size_t)i * es->nsample;
        count_outside(a, es->outside + (size_t)i * es->nsample, es);
        const float *e = es->err + (size_t)es->out_adr[i] * es->nsample;
        audit_statistics(e, flag, es->nsample, work, &a->length);
        int nc = g->muscles[a->muscle].ncoord;
        for (int k = 0; k < nc; k++) audit_statistics(e + (size_t)(k + 1) * es->nsample, flag, es->nsample, work, &a->moment[k]);
        int64_t m0 = es->motion_begin, nm = es->nsample - m0;
        audit_statistics(e + m0, flag + m0, nm, work, &a->length_motion);
        for (int k = 0; k < nc; k++)
            audit_statistics(e + (size_t)(k + 1) * es->nsample + m0, flag + m0, nm, work, &a->moment_motion[k]);
        a->pass = a->length.rmse <= c->length_threshold;
        if (!a->pass)
            snprintf(a->reason, sizeof a->reason, "l_mt RMSE %.3f mm > %.3f mm", 1e3 * a->length.rmse,
                     1e3 * c->length_threshold);
        for (int k = 0; k < nc && a->pass; k++)
            if (a->moment[k].rmse > c->moment_threshold) {
                a->pass = 0;
                snprintf(a->reason, sizeof a->reason, "moment arm RMSE (%s) %.3f mm > %.3f mm", a->meta.in_names[a->net->nin - nc + k],
                         1e3 * a->moment[k].rmse, 1e3 * c->moment_threshold);
            }
    }
    free(work);
}

int audit_run(const msk_model *g, const char *weights_dir, const audit_config *c, audit_result *r, msk_error *err)
{
    double start = msk_seconds();
    memset(r, 0, sizeof *r);
    r->nmuscle = g->nmuscle;
    r->muscles = calloc((size_t)g->nmuscle + 1, sizeof *r->muscles);
    if (!r->muscles) return msk_error_set(err, "out of memory");
    for (int i = 0; i < g->nmuscle; i++) {
        r->muscles[i].muscle = i;
        if (load_network(g, weights_dir, &r->muscles[i], err)) return MSK_FAIL;
    }
    msk_plan plan;
    if (msk_plan_load(&plan, NULL, g, err)) return MSK_FAIL;
    msk_motion *motions[8] = {0};
    if (c->nmotion > 8) return msk_error_set(err, "at most 8 motions");
    for (int k = 0; k < c->nmotion; k++)
        if (!(motions[k] = msk_motion_read(c->motions[k], g, err))) {
            for (int q = 0; q < k; q++) msk_motion_destroy(motions[q]);
            msk_plan_free(&plan);
            return MSK_FAIL;
        }
    r->nmodel = 3 + NCORNER + c->test_models;
    error_store es = {0};
    if (allocate_store(r, c, &es, g, (const msk_motion *const *)motions)) {
        msk_plan_free(&plan);
        for (int k = 0; k < c->nmotion; k++) msk_motion_destroy(motions[k]);
        return msk_error_set(err, "out of memory");
    }
    msk_progress p;
    msk_progress_start(&p, "static audit", r->nmodel, "models");
    int done = 0;
#pragma omp parallel
    {
        msk_data *d = msk_data_create(g);
        double *f = malloc(sizeof *f * 3 * (size_t)g->nbody);
#pragma omp for schedule(dynamic, 1)
        for (int t = 0; t < r->nmodel; t++) {
            if (d && f) evaluate_model(g, &plan, c, r, &es, (const msk_motion *const *)motions, t, d, f);
#pragma omp critical(audit_progress)
            msk_progress_update(&p, ++done);
        }
        msk_data_destroy(d);
        free(f);
    }
    msk_progress_finish(&p, done);
    r->samples = es.nsample;
    r->motion_samples = es.nsample - es.motion_begin;
    summarise(g, c, r, &es);
    for (int k = 0; k < c->nmotion; k++) msk_motion_destroy(motions[k]);
    mirror_check(g, &plan, c, r);
    free(es.out_adr);
    free(es.err);
    free(es.flag);
    free(es.outside);
    msk_plan_free(&plan);
    r->seconds = msk_seconds() - start;
    return MSK_OK;
}

void audit_outside_totals(const audit_result *r, int64_t *all, int64_t *motion, int *muscles)
{
    *all = *motion = 0;
    *muscles = 0;
    for (int i = 0; i < r->nmuscle; i++) {
        *all += r->muscles[i].outside;
        *motion += r->muscles[i].outside_motion;
        *muscles += r->muscles[i].outside > 0;
    }
}

void audit_free(audit_result *r)
{
    for (int i = 0; r->muscles && i < r->nmuscle; i++) {
        msk_mlp_destroy(r->muscles[i].net);
        free(r->muscles[i].source);
    }
    free(r->muscles);
    memset(r, 0, sizeof *r);
}
