/* dynamics.c - dynamic audit part 1: kinematically driven De Groote 2016
 * muscle-tendon dynamics, reference geometry against the networks
 * (dynamics.h). */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common.h"
#include "dynamics.h"
#include "msk/excitation.h"
#include "msk/json.h"
#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/plot.h"
#include "msk/rng.h"
#include "msk/scale.h"
#include "msk/weights.h"

#define MAX_MUSCLE_COORD MSK_MLP_MAX_IN

void dynamics_collect_stats(const msk_ode *ode, dynamics_solver_stats *st)
{
    msk_ode_stats s;
    msk_ode_get_stats(ode, &s);
    st->steps = s.steps;
    st->rhs = s.rhs;
    st->jac = s.jac;
    st->lin_setups = s.lin_setups;
    st->err_fails = s.err_fails;
    st->conv_fails = s.conv_fails;
}

/* ---- networks --------------------------------------------------------------- */
int dynamics_network_load(const msk_model *m, int muscle, const char *dir, dynamics_network *out, char *reason,
                          size_t reason_size)
{
    memset(out, 0, sizeof *out);
    const msk_muscle *mu = &m->muscles[muscle];
    const char *name = MSK_NAME(m, mu->name);
    char path[4200];
    snprintf(path, sizeof path, "%s/%s.h5", dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(reason, reason_size, "no network file %s.h5 in %s", name, dir);
        return 0;
    }
    fclose(f);
    msk_weights_meta *meta = malloc(sizeof *meta);
    msk_error err;
    msk_mlp *net = meta ? msk_weights_load(path, meta, &err) : NULL;
    if (!net) {
        snprintf(reason, reason_size, "network does not load: %s", meta ? err.message : "out of memory");
        free(meta);
        return 0;
    }
    int n = 3 * mu->nbody + mu->ncoord;
    int *source = malloc(sizeof *source * (size_t)(MSK_MLP_MAX_IN > n ? MSK_MLP_MAX_IN : n));
    int same = source && msk_weights_match(m, muscle, meta, source) && n == net->nin && net->ncoord == mu->ncoord;
    if (!same) {
        snprintf(reason, reason_size, "%s", source ? "the network's inputs differ from the muscle's bodies and coordinates"
                                                   : "out of memory");
        free(source);
        free(meta);
        msk_mlp_destroy(net);
        return 0;
    }
    out->net = net;
    out->source = source;
    out->meta = meta;
    return 1;
}

double dynamics_muscle_geometry(const msk_model *m, const msk_data *d, const dynamics_network *nw,
                                const double *factors, const double *q, const double *qdot, int muscle, double *R,
                                double *v_mt)
{
    const msk_muscle *mu = &m->muscles[muscle];
    if (!nw) {
        for (int j = 0; j < mu->ncoord; j++) R[j] = d->moment_arm[mu->coord_adr + j];
        *v_mt = msk_path_velocity(m, d, muscle);
        return d->length[muscle];
    }
    double x[MSK_MLP_MAX_IN];
    msk_weights_gather(nw->source, nw->net->nin, factors, q, x);
    double l_mt = msk_mlp_geometry(nw->net, x, R, NULL, NULL, NULL);
    double v = 0;
    for (int j = 0; j < mu->ncoord; j++) v -= R[j] * qdot[m->muscle_coords[mu->coord_adr + j]];
    *v_mt = v;
    return l_mt;
}

int dynamics_network_outside(const dynamics_network *n, const double *factors, const double *q)
{
    double x[MSK_MLP_MAX_IN];
    msk_weights_gather(n->source, n->net->nin, factors, q, x);
    return msk_weights_outside(n->meta, x, NULL, NULL) > 0;
}

void dynamics_network_free(dynamics_network *n)
{
    if (!n) return;
    msk_mlp_destroy(n->net);
    free(n->source);
    free(n->meta);
    n->net = NULL;
    n->source = NULL;
    n->meta = NULL;
}

/* ---- the integrator ------------------------------------------------------------ */
typedef struct integ {
    const dynamics_problem *p;
    const msk_model *m;
    msk_data *d;
    int n;                    /* muscles                                   */
    double *q, *qdot;         /* model coordinates                         */
    double t_cached;
    int cached;
    double *l, *v, *e;        /* per muscle at t_cached                    */
    double *R;                /* n x MAX_MUSCLE_COORD                      */
    int *coord_pos;           /* model coordinate -> index in p->coords    */
} integ;

/* Geometry and excitations at t (cached: Newton iterations reuse them). */
static void geometry_at(integ *g, double t)
{
    if (g->cached && g->t_cached == t) return;
    const dynamics_problem *p = g->p;
    const msk_model *m = g->m;
    if (p->motion) {
        msk_motion_pose(p->motion, m, t, g->q, g->qdot, NULL);
    } else {
        for (int k = 0; k < m->ncoord; k++) {
            g->q[k] = p->q_const ? p->q_const[k] : m->coords[k].default_value;
            g->qdot[k] = 0.0;
        }
    }
    if (!p->networks) {
        memcpy(g->d->q, g->q, sizeof *g->q * (size_t)m->ncoord);
        memcpy(g->d->qdot, g->qdot, sizeof *g->qdot * (size_t)m->ncoord);
        msk_geometry(m, g->d);
    }
    for (int i = 0; i < g->n; i++) {
        int mi = p->muscles[i];
        double *R = g->R + (size_t)i * MAX_MUSCLE_COORD;
        const dynamics_network *nw = p->networks ? &p->networks[i] : NULL;
        g->l[i] = dynamics_muscle_geometry(m, g->d, nw, p->factors, g->q, g->qdot, mi, R, &g->v[i]);
        double e = p->excitation(p->excitation_user, mi, t);
        g->e[i] = e < 0 ? 0 : (e > 1 ? 1 : e);
    }
    g->t_cached = t;
    g->cached = 1;
}

static int rhs(double t, const double *Y, double *D, void *user)
{
    integ *g = user;
    geometry_at(g, t);
    for (int i = 0; i < g->n; i++) {
        double a = Y[2 * i], ft = Y[2 * i + 1];
        D[2 * i] = msk_muscle_activation_rate(g->e[i], a);
        D[2 * i + 1] = msk_muscle_tendon_force_rate(&g->p->params[i], a, ft, g->l[i], g->v[i], NULL);
        if (!isfinite(D[2 * i]) || !isfinite(D[2 * i + 1])) return 1; /* recoverable: smaller step */
    }
    return 0;
}

/* Each muscle's 2 x 2 block [da'/da 0; dF'/da dF'/dF] by forward
 * differences from fy (the kinematics depend on t only). */
static int jacobian(double t, const double *Y, const double *F, msk_ode_matrix *J, void *user)
{
    integ *g = user;
    geometry_at(g, t);
    const double s = sqrt(DBL_EPSILON);
    for (int i = 0; i < g->n; i++) {
        const msk_muscle_params *pp = &g->p->params[i];
        double a = Y[2 * i], ft = Y[2 * i + 1];
        double ha = s * fmax(fabs(a), 0.1), hf = s * fmax(fabs(ft), 0.1);
        double da = (msk_muscle_activation_rate(g->e[i], a + ha) - F[2 * i]) / ha;
        double dfa = (msk_muscle_tendon_force_rate(pp, a + ha, ft, g->l[i], g->v[i], NULL) - F[2 * i + 1]) / ha;
        double dff = (msk_muscle_tendon_force_rate(pp, a, ft + hf, g->l[i], g->v[i], NULL) - F[2 * i + 1]) / hf;
        if (!isfinite(da) || !isfinite(dfa) || !isfinite(dff)) return 1;
        msk_ode_matrix_set(J, 2 * i, 2 * i, da);
        msk_ode_matrix_set(J, 2 * i + 1, 2 * i, dfa);
        msk_ode_matrix_set(J, 2 * i + 1, 2 * i + 1, dff);
    }
    return 0;
}

void dynamics_trace_free(dynamics_trace *t)
{
    if (!t) return;
    free(t->time);
    free(t->a);
    free(t->ft);
    free(t->force);
    free(t->l_mt);
    free(t->v_mt);
    free(t->moment);
    free(t->guarded);
    memset(t, 0, sizeof *t);
}

/* Writes sample k of the trace from the state y at time t. */
static void record(integ *g, dynamics_trace *o, int k, double t, const double *Y)
{
    geometry_at(g, t);
    const dynamics_problem *p = g->p;
    const msk_model *m = g->m;
    o->time[k] = t;
    double *mom = o->moment + (size_t)k * o->ncoord;
    for (int c = 0; c < o->ncoord; c++) mom[c] = 0;
    int floored = 0;
    for (int i = 0; i < g->n; i++) {
        size_t at = (size_t)k * g->n + i;
        o->a[at] = Y[2 * i];
        o->ft[at] = Y[2 * i + 1];
        o->force[at] = Y[2 * i + 1] * p->params[i].f_iso;
        o->l_mt[at] = g->l[i];
        o->v_mt[at] = g->v[i];
        msk_muscle_info info;
        msk_muscle_tendon_force_rate(&p->params[i], Y[2 * i], Y[2 * i + 1], g->l[i], g->v[i], &info);
        floored |= info.floored;
        o->guarded[i] += info.floored;
        const msk_muscle *mu = &m->muscles[p->muscles[i]];
        const double *R = g->R + (size_t)i * MAX_MUSCLE_COORD;
        for (int j = 0; j < mu->ncoord; j++) {
            int c = g->coord_pos[m->muscle_coords[mu->coord_adr + j]];
            if (c >= 0) mom[c] += R[j] * o->force[at];
        }
    }
    o->floored += floored;
}

int dynamics_integrate(const dynamics_problem *p, dynamics_trace *o, msk_error *err)
{
    memset(o, 0, sizeof *o);
    const msk_model *m = p->model;
    int n = p->nmuscle, ns = p->nsample;
    if (n < 1 || ns < 2 || !(p->t1 > p->t0) || !p->excitation || !p->params)
        return msk_error_set(err, "dynamics: bad problem (%d muscles, %d samples, t %g..%g)", n, ns, p->t0, p->t1);
    for (int i = 0; i < n; i++)
        if (m->muscles[p->muscles[i]].ncoord > MAX_MUSCLE_COORD)
            return msk_error_set(err, "dynamics: muscle %s has too many coordinates",
                                 MSK_NAME(m, m->muscles[p->muscles[i]].name));
    double rtol = p->rtol > 0 ? p->rtol : 1e-6, atol = p->atol > 0 ? p->atol : 1e-8;
    double hmax = p->max_step > 0 ? p->max_step : 1e-3;
    double t_start = validator_seconds();

    integ g = {0};
    g.p = p;
    g.m = m;
    g.n = n;
    g.d = p->networks ? NULL : msk_data_create(m);
    g.q = calloc((size_t)m->ncoord, sizeof *g.q);
    g.qdot = calloc((size_t)m->ncoord, sizeof *g.qdot);
    g.l = calloc((size_t)n, sizeof *g.l);
    g.v = calloc((size_t)n, sizeof *g.v);
    g.e = calloc((size_t)n, sizeof *g.e);
    g.R = calloc((size_t)n * MAX_MUSCLE_COORD, sizeof *g.R);
    g.coord_pos = malloc(sizeof *g.coord_pos * (size_t)m->ncoord);
    double *Y = malloc(sizeof *Y * 2 * (size_t)n); /* the initial state */
    o->nsample = ns;
    o->nmuscle = n;
    o->ncoord = p->ncoord;
    o->time = calloc((size_t)ns, sizeof *o->time);
    size_t nm = (size_t)ns * n;
    o->a = calloc(nm, sizeof *o->a);
    o->ft = calloc(nm, sizeof *o->ft);
    o->force = calloc(nm, sizeof *o->force);
    o->l_mt = calloc(nm, sizeof *o->l_mt);
    o->v_mt = calloc(nm, sizeof *o->v_mt);
    o->moment = calloc((size_t)ns * (p->ncoord > 0 ? p->ncoord : 1), sizeof *o->moment);
    o->guarded = calloc((size_t)n, sizeof *o->guarded);

    msk_ode *ode = NULL;
    int status = MSK_FAIL;
    if ((!p->networks && !g.d) || !g.q || !g.qdot || !g.l || !g.v || !g.e || !g.R || !g.coord_pos || !Y || !o->time ||
        !o->a || !o->ft || !o->force || !o->l_mt || !o->v_mt || !o->moment || !o->guarded) {
        msk_error_set(err, "dynamics: out of memory");
        goto done;
    }
    for (int k = 0; k < m->ncoord; k++) g.coord_pos[k] = -1;
    for (int c = 0; c < p->ncoord; c++) g.coord_pos[p->coords[c]] = c;

    geometry_at(&g, p->t0);
    for (int i = 0; i < n; i++) {
        double a = p->a0 ? p->a0[i] : g.e[i];
        Y[2 * i] = a;
        Y[2 * i + 1] = p->ft0 ? p->ft0[i] : msk_muscle_static_equilibrium(&p->params[i], a, g.l[i], NULL);
    }
    record(&g, o, 0, p->t0, Y);

    /* The states are (a, F~T) per muscle: a 2 x 2 block each, band 1 / 1. */
    msk_ode_options opt;
    msk_ode_options_default(&opt);
    opt.linear_solver = MSK_ODE_BAND;
    opt.lower = opt.upper = 1;
    opt.rtol = rtol;
    opt.atol = atol;
    opt.max_step = hmax;
    opt.t_stop = p->t1;
    opt.jacobian = jacobian;
    if (!(ode = msk_ode_create(2 * n, p->t0, Y, rhs, &g, &opt, err))) {
        msk_error_prefix(err, "dynamics: ");
        goto done;
    }
    for (int k = 1; k < ns; k++) {
        double tk = k == ns - 1 ? p->t1 : p->t0 + (p->t1 - p->t0) * k / (ns - 1);
        if (msk_ode_advance(ode, tk, NULL, err)) {
            msk_error_prefix(err, "dynamics: ");
            goto done;
        }
        record(&g, o, k, tk, msk_ode_state(ode));
    }
    dynamics_collect_stats(ode, &o->stats);
    status = MSK_OK;
done:
    o->stats.seconds = validator_seconds() - t_start;
    msk_ode_destroy(ode);
    free(Y);
    msk_data_destroy(g.d);
    free(g.q);
    free(g.qdot);
    free(g.l);
    free(g.v);
    free(g.e);
    free(g.R);
    free(g.coord_pos);
    if (status) dynamics_trace_free(o);
    return status;
}

/* ---- the audit -------------------------------------------------------------------- */
static const char *const model_label[DYNAMICS_NMODEL] = {"generic", "uniform 0.85", "uniform 1.15", "random"};
static const char *const model_key[DYNAMICS_NMODEL] = {"generic", "uniform_0.85", "uniform_1.15", "random"};
static const char *const motion_label[DYNAMICS_NMOTION] = {"walking", "sprinting"};

void dynamics_config_default(dynamics_config *c)
{
    memset(c, 0, sizeof *c);
    c->nmodel = DYNAMICS_NMODEL;
    c->nmotion = DYNAMICS_NMOTION;
    c->nsample = 200;
    c->rtol = 1e-6;
    c->atol = 1e-8;
    c->max_step = 1e-3;
}

typedef struct excitation_map {
    const msk_motion *sprint;
    const int *column;        /* per model muscle: the sprint column        */
    double t0, scale;         /* tau = sprint t0 + (t - t0) * scale         */
    double motion_t0;
} excitation_map;

static double excitation_from_sprint(void *user, int muscle, double t)
{
    const excitation_map *x = user;
    double tau = x->t0 + (t - x->motion_t0) * x->scale;
    return msk_excitation_eval(x->sprint, x->column[muscle], tau);
}

static void model_factors(const msk_model *g, int t, uint64_t seed, double *f)
{
    int n = 3 * g->nbody;
    if (t < 3) {
        double v = t == 0 ? 1.0 : (t == 1 ? 0.85 : 1.15);
        for (int i = 0; i < n; i++) f[i] = v;
    } else {
        msk_rng_uniform(seed, DYNAMICS_STREAM_MODEL, (uint32_t)t, 0, 0, n, f);
        for (int i = 0; i < n; i++) f[i] = 0.8 + 0.4 * f[i];
    }
    for (int i = 0; i < 3; i++) f[i] = 1.0; /* ground */
}

int dynamics_lengths_at_zero(const msk_model *s, double *l)
{
    msk_data *d = msk_data_create(s);
    if (!d) return MSK_FAIL;
    for (int k = 0; k < s->ncoord; k++) d->q[k] = 0.0;
    msk_geometry(s, d);
    memcpy(l, d->length, sizeof *l * (size_t)s->nmuscle);
    msk_data_destroy(d);
    return MSK_OK;
}

double dynamics_network_length_at_zero(const dynamics_network *nw, const double *f)
{
    double x[MSK_MLP_MAX_IN];
    for (int k = 0; k < nw->net->nin; k++) x[k] = nw->source[k] >= 0 ? f[nw->source[k]] : 0.0;
    return msk_mlp_value(nw->net, x);
}

static void stats_of(const double *a, const double *b, int ns, int stride, int j, double scale, dynamics_stats *s)
{
    double s2 = 0, mx = 0;
    for (int k = 0; k < ns; k++) {
        double e = fabs(a[(size_t)k * stride + j] - b[(size_t)k * stride + j]) / scale;
        s2 += e * e;
        if (e > mx || isnan(e)) mx = e;
    }
    s->rms = sqrt(s2 / ns);
    s->max = mx;
}

void dynamics_free(dynamics_result *r)
{
    if (!r) return;
    for (int c = 0; c < DYNAMICS_NMODEL * DYNAMICS_NMOTION; c++) {
        dynamics_case *k = &r->cases[c];
        dynamics_trace_free(&k->ref);
        dynamics_trace_free(&k->net);
        free(k->force);
        free(k->force_rel);
        free(k->moment);
        free(k->f_iso);
        free(k->lambda_ref);
        free(k->lambda_net);
    }
    free(r->muscles);
    free(r->compared);
    free(r->coords);
    free(r->factors);
    memset(r, 0, sizeof *r);
}

const dynamics_case *dynamics_get_case(const dynamics_result *r, int model, int motion)
{
    if (model < 0 || model >= r->nmodel || motion < 0 || motion >= r->nmotion) return NULL;
    return &r->cases[model * DYNAMICS_NMOTION + motion];
}

int dynamics_compared_index(const dynamics_result *r, int muscle)
{
    for (int i = 0; i < r->ncompared; i++)
        if (r->compared[i] == muscle) return i;
    return -1;
}

int dynamics_kinematic(const msk_model *generic, const char *weights_dir, const char *const *motion_paths,
                       const char *muscle_parameters_tsv, uint64_t seed, dynamics_result *out, msk_error *err)
{
    dynamics_config c;
    dynamics_config_default(&c);
    return dynamics_kinematic_config(generic, weights_dir, motion_paths, muscle_parameters_tsv, seed, &c, out, err);
}

typedef struct job {
    int model, motion, network;
    int status;
    msk_error err;
} job;

int dynamics_kinematic_config(const msk_model *g, const char *weights_dir, const char *const *motion_paths,
                              const char *tsv, uint64_t seed, const dynamics_config *cfg, dynamics_result *r,
                              msk_error *err)
{
    memset(r, 0, sizeof *r);
    double t_start = validator_seconds();
    dynamics_config c = *cfg;
    if (c.nmodel < 1 || c.nmodel > DYNAMICS_NMODEL) c.nmodel = DYNAMICS_NMODEL;
    if (c.nmotion < 1 || c.nmotion > DYNAMICS_NMOTION) c.nmotion = DYNAMICS_NMOTION;
    if (c.nsample < 2) c.nsample = 200;
    r->config = c;
    r->seed = seed;
    r->generic = g;
    r->nmodel = c.nmodel;
    r->nmotion = c.nmotion;
    int nm = g->nmuscle, nf = 3 * g->nbody;

    msk_motion *motions[DYNAMICS_NMOTION] = {NULL, NULL};
    msk_model *scaled[DYNAMICS_NMODEL] = {NULL};
    dynamics_network *nets = calloc((size_t)nm, sizeof *nets);
    double *sigma = calloc((size_t)nm, sizeof *sigma);
    int *column = calloc((size_t)nm, sizeof *column);
    double *l0 = calloc((size_t)nm * (DYNAMICS_NMODEL + 1), sizeof *l0);
    double *ones = malloc(sizeof *ones * (size_t)nf);
    msk_muscle_params *base = calloc((size_t)nm, sizeof *base);
    r->muscles = calloc((size_t)nm, sizeof *r->muscles);
    r->compared = calloc((size_t)nm, sizeof *r->compared);
    r->coords = calloc((size_t)g->ncoord, sizeof *r->coords);
    r->factors = calloc((size_t)DYNAMICS_NMODEL * nf, sizeof *r->factors);
    r->nmuscle = nm;
    job jobs[DYNAMICS_NMODEL * DYNAMICS_NMOTION * 2];
    int status = MSK_FAIL;
    if (!nets || !sigma || !column || !l0 || !ones || !base || !r->muscles || !r->compared || !r->coords || !r->factors) {
        msk_error_set(err, "dynamics: out of memory");
        goto done;
    }
    for (int i = 0; i < nf; i++) ones[i] = 1.0;
    if (msk_muscle_read_sigma(tsv, g, sigma, "validator: dynamic audit", err)) goto done;
    /* Motions: both are needed for the excitations (sprint = second). */
    for (int k = 0; k < DYNAMICS_NMOTION; k++) {
        if (!(motions[k] = msk_motion_read(motion_paths[k], g, err))) goto done;
        const char *base_name = strrchr(motion_paths[k], '/');
        snprintf(r->motion_names[k], sizeof r->motion_names[k], "%s", base_name ? base_name + 1 : motion_paths[k]);
        r->motion_duration[k] = msk_motion_duration(motions[k]);
    }
    const msk_motion *sprint = motions[1];
    msk_excitation_columns(sprint, g, column, "validator: dynamic audit");
    for (int i = 0; i < nm; i++) msk_muscle_params_from_model(g, i, &base[i]);
    /* Networks, the compared muscles and their coordinates. */
    unsigned char *coord_used = calloc((size_t)g->ncoord, 1);
    if (!coord_used) {
        msk_error_set(err, "dynamics: out of memory");
        goto done;
    }
    for (int i = 0; i < nm; i++) {
        dynamics_muscle *dm = &r->muscles[i];
        dm->muscle = i;
        const char *name = MSK_NAME(g, g->muscles[i].name);
        int wanted = c.nonly <= 0;
        for (int k = 0; k < c.nonly && !wanted; k++) wanted = strcmp(c.only[k], name) == 0;
        if (!wanted) {
            snprintf(dm->reason, sizeof dm->reason, "not selected");
            continue;
        }
        if (!dynamics_network_load(g, i, weights_dir, &nets[i], dm->reason, sizeof dm->reason)) continue;
        dm->compared = 1;
        r->compared[r->ncompared++] = i;
        const msk_muscle *mu = &g->muscles[i];
        for (int j = 0; j < mu->ncoord; j++) coord_used[g->muscle_coords[mu->coord_adr + j]] = 1;
    }
    for (int k = 0; k < g->ncoord; k++)
        if (coord_used[k]) r->coords[r->ncoord++] = k;
    free(coord_used);
    if (dynamics_lengths_at_zero(g, l0)) {
        msk_error_set(err, "dynamics: out of memory");
        goto done;
    }
    /* Models. */
    double mass_generic = msk_model_total_mass(g);
    for (int t = 0; t < r->nmodel; t++) {
        double *f = r->factors + (size_t)t * nf;
        model_factors(g, t, seed, f);
        snprintf(r->model_names[t], sizeof r->model_names[t], "%s", model_label[t]);
        if (!(scaled[t] = msk_scale(g, f, 0.0, err))) goto done;
        r->k_mass[t] = msk_model_total_mass(scaled[t]) / mass_generic;
        if (dynamics_lengths_at_zero(scaled[t], l0 + (size_t)(t + 1) * nm)) {
            msk_error_set(err, "dynamics: out of memory");
            goto done;
        }
    }
    int nc = r->ncompared;
    for (int t = 0; t < r->nmodel; t++)
        for (int k = 0; k < r->nmotion; k++) {
            dynamics_case *cs = &r->cases[t * DYNAMICS_NMOTION + k];
            cs->model = t;
            cs->motion = k;
            cs->force = calloc((size_t)(nc ? nc : 1), sizeof *cs->force);
            cs->force_rel = calloc((size_t)(nc ? nc : 1), sizeof *cs->force_rel);
            cs->moment = calloc((size_t)(r->ncoord ? r->ncoord : 1), sizeof *cs->moment);
            cs->f_iso = calloc((size_t)(nc ? nc : 1), sizeof *cs->f_iso);
            cs->lambda_ref = calloc((size_t)(nc ? nc : 1), sizeof *cs->lambda_ref);
            cs->lambda_net = calloc((size_t)(nc ? nc : 1), sizeof *cs->lambda_net);
            if (!cs->force || !cs->force_rel || !cs->moment || !cs->f_iso || !cs->lambda_ref || !cs->lambda_net) {
                msk_error_set(err, "dynamics: out of memory");
                goto done;
            }
            const double *f = r->factors + (size_t)t * nf;
            for (int j = 0; j < nc; j++) {
                int i = r->compared[j];
                cs->lambda_ref[j] = l0[(size_t)(t + 1) * nm + i] / l0[i];
                cs->lambda_net[j] = dynamics_network_length_at_zero(&nets[i], f) / dynamics_network_length_at_zero(&nets[i], ones);
                msk_muscle_params sp;
                msk_muscle_scale_params(&base[i], cs->lambda_ref[j], r->k_mass[t], 1.0, sigma[i], &sp, NULL, NULL);
                cs->f_iso[j] = sp.f_iso;
            }
        }
    if (nc == 0) { /* nothing to compare: an empty, valid result */
        status = MSK_OK;
        goto done;
    }

    /* The runs: model x motion x {reference, network}, independent. */
    int njob = 0;
    for (int t = 0; t < r->nmodel; t++)
        for (int k = 0; k < r->nmotion; k++)
            for (int w = 0; w < 2; w++) jobs[njob++] = (job){t, k, w, MSK_OK, {{0}}};
#pragma omp parallel for schedule(dynamic, 1)
    for (int jn = 0; jn < njob; jn++) {
        job *jb = &jobs[jn];
        dynamics_case *cs = &r->cases[jb->model * DYNAMICS_NMOTION + jb->motion];
        const msk_motion *mo = motions[jb->motion];
        msk_muscle_params *params = malloc(sizeof *params * (size_t)nc);
        dynamics_network *nw = jb->network ? malloc(sizeof *nw * (size_t)nc) : NULL;
        if (!params || (jb->network && !nw)) {
            free(params);
            free(nw);
            jb->status = msk_error_set(&jb->err, "dynamics: out of memory");
            continue;
        }
        for (int j = 0; j < nc; j++) {
            int i = r->compared[j];
            double lambda = jb->network ? cs->lambda_net[j] : cs->lambda_ref[j];
            msk_muscle_scale_params(&base[i], lambda, r->k_mass[jb->model], 1.0, sigma[i], &params[j], NULL, NULL);
            if (nw) nw[j] = nets[i];
        }
        excitation_map ex = {sprint, column, sprint->time[0], msk_motion_duration(sprint) / msk_motion_duration(mo),
                             mo->time[0]};
        dynamics_problem p = {0};
        p.model = scaled[jb->model];
        p.factors = r->factors + (size_t)jb->model * nf;
        p.nmuscle = nc;
        p.muscles = r->compared;
        p.params = params;
        p.networks = nw;
        p.motion = mo;
        p.excitation = excitation_from_sprint;
        p.excitation_user = &ex;
        p.t0 = mo->time[0];
        p.t1 = mo->time[mo->nrow - 1];
        p.nsample = c.nsample;
        p.rtol = c.rtol;
        p.atol = c.atol;
        p.max_step = c.max_step;
        p.ncoord = r->ncoord;
        p.coords = r->coords;
        jb->status = dynamics_integrate(&p, jb->network ? &cs->net : &cs->ref, &jb->err);
        if (jb->status)
            msk_error_prefix(&jb->err, "%s model, %s motion, %s geometry: ", model_label[jb->model],
                             motion_label[jb->motion], jb->network ? "network" : "reference");
        free(params);
        free(nw);
    }
    for (int jn = 0; jn < njob; jn++)
        if (jobs[jn].status) {
            if (err) *err = jobs[jn].err;
            goto done;
        }
    /* Differences. */
    for (int t = 0; t < r->nmodel; t++)
        for (int k = 0; k < r->nmotion; k++) {
            dynamics_case *cs = &r->cases[t * DYNAMICS_NMOTION + k];
            int ns = cs->ref.nsample;
            for (int j = 0; j < nc; j++) {
                stats_of(cs->net.force, cs->ref.force, ns, nc, j, 1.0, &cs->force[j]);
                stats_of(cs->net.force, cs->ref.force, ns, nc, j, cs->f_iso[j], &cs->force_rel[j]);
            }
            for (int q = 0; q < r->ncoord; q++) stats_of(cs->net.moment, cs->ref.moment, ns, r->ncoord, q, 1.0, &cs->moment[q]);
        }
    status = MSK_OK;
done:
    for (int i = 0; nets && i < nm; i++) dynamics_network_free(&nets[i]);
    free(nets);
    free(sigma);
    free(column);
    free(l0);
    free(ones);
    free(base);
    for (int k = 0; k < DYNAMICS_NMOTION; k++) msk_motion_destroy(motions[k]);
    for (int t = 0; t < DYNAMICS_NMODEL; t++) msk_model_destroy(scaled[t]);
    r->seconds = validator_seconds() - t_start;
    if (status) dynamics_free(r);
    return status;
}

/* ---- plots and JSON -------------------------------------------------------------------- */
/* Up to 3 compared muscles (preferred ones first) and coordinates. */
static int pick_muscles(const dynamics_result *r, int *out)
{
    static const char *const pref[] = {"vas_med_l", "soleus_l", "med_gas_l", "glut_max1_l", "rect_fem_l"};
    int n = 0;
    for (size_t k = 0; k < sizeof pref / sizeof pref[0] && n < 3; k++) {
        int i = msk_model_muscle(r->generic, pref[k]);
        int j = i >= 0 ? dynamics_compared_index(r, i) : -1;
        if (j >= 0) out[n++] = j;
    }
    for (int j = 0; j < r->ncompared && n < 3; j++) {
        int dup = 0;
        for (int k = 0; k < n; k++) dup |= out[k] == j;
        if (!dup) out[n++] = j;
    }
    return n;
}

static int pick_coords(const dynamics_result *r, int *out)
{
    static const char *const pref[] = {"hip_flexion_l", "knee_angle_l", "ankle_angle_l"};
    int n = 0;
    for (size_t k = 0; k < 3; k++)
        for (int q = 0; q < r->ncoord; q++)
            if (strcmp(MSK_NAME(r->generic, r->generic->coords[r->coords[q]].name), pref[k]) == 0) out[n++] = q;
    if (n == 0)
        for (int q = 0; q < r->ncoord && n < 3; q++) out[n++] = q;
    return n;
}

int dynamics_plots(const dynamics_result *r, const char *dir, figure_list *list, msk_error *err)
{
    const msk_model *g = r->generic;
    int nc = r->ncompared, nq = r->ncoord;
    if (nc == 0) return MSK_OK;
    char path[4400], file[256], title[512], caption[512];
    const char *groups[DYNAMICS_NMODEL];
    for (int t = 0; t < r->nmodel; t++) groups[t] = r->model_names[t];
    const char **names = malloc(sizeof *names * (size_t)(nc > nq ? nc : nq));
    double *values = malloc(sizeof *values * (size_t)DYNAMICS_NMODEL * (nc > nq ? nc : nq));
    int status = MSK_OK;
    if (!names || !values) {
        free(names);
        free(values);
        return msk_error_set(err, "out of memory");
    }
    for (int k = 0; k < r->nmotion && !status; k++) {
        /* Per-muscle RMS tendon-force differences (% of F_iso'). */
        for (int j = 0; j < nc; j++) names[j] = MSK_NAME(g, g->muscles[r->compared[j]].name);
        for (int t = 0; t < r->nmodel; t++)
            for (int j = 0; j < nc; j++) values[t * nc + j] = 100.0 * dynamics_get_case(r, t, k)->force_rel[j].rms;
        snprintf(file, sizeof file, "dynamics_force_%s.png", motion_label[k]);
        snprintf(path, sizeof path, "%s/%s", dir, file);
        snprintf(title, sizeof title, "Dynamic audit, %s: RMS tendon-force difference, networks vs reference",
                 motion_label[k]);
        status = msk_plot_bars(path, title, "RMS |F_T net - F_T ref| (% of F_iso)", nc, names, r->nmodel, groups,
                               values, 0, NULL, NULL, err);
        if (status) break;
        snprintf(caption, sizeof caption,
                 "Kinematically driven De Groote 2016 muscles (%s motion, sprint excitations): RMS difference of "
                 "tendon force between network and reference geometry, per muscle and model, in %% of the "
                 "scaled maximal isometric force.",
                 motion_label[k]);
        validator_add_figure(list, file, caption);
        /* Per-coordinate RMS joint-moment differences. */
        for (int q = 0; q < nq; q++) names[q] = MSK_NAME(g, g->coords[r->coords[q]].name);
        for (int t = 0; t < r->nmodel; t++)
            for (int q = 0; q < nq; q++) values[t * nq + q] = dynamics_get_case(r, t, k)->moment[q].rms;
        snprintf(file, sizeof file, "dynamics_moment_%s.png", motion_label[k]);
        snprintf(path, sizeof path, "%s/%s", dir, file);
        snprintf(title, sizeof title, "Dynamic audit, %s: RMS joint-moment difference, networks vs reference",
                 motion_label[k]);
        status = msk_plot_bars(path, title, "RMS moment difference (N m)", nq, names, r->nmodel, groups, values, 0,
                               NULL, NULL, err);
        if (status) break;
        snprintf(caption, sizeof caption,
                 "Sum of R F_T over the compared muscles (%s motion): RMS difference between network and "
                 "reference geometry per coordinate and model.",
                 motion_label[k]);
        validator_add_figure(list, file, caption);

        /* Traces of the generic model. */
        const dynamics_case *cs = dynamics_get_case(r, 0, k);
        int pick[3], np = pick_muscles(r, pick);
        msk_plot_series s[6];
        char labels[6][160];
        double *ys = malloc(sizeof *ys * (size_t)cs->ref.nsample * 6);
        if (!ys) {
            status = msk_error_set(err, "out of memory");
            break;
        }
        int ns = cs->ref.nsample;
        for (int u = 0; u < np; u++)
            for (int w = 0; w < 2; w++) {
                const dynamics_trace *tr = w ? &cs->net : &cs->ref;
                double *yv = ys + (size_t)(2 * u + w) * ns;
                for (int i = 0; i < ns; i++) yv[i] = tr->force[(size_t)i * nc + pick[u]];
                snprintf(labels[2 * u + w], sizeof labels[0], "%s %s",
                         MSK_NAME(g, g->muscles[r->compared[pick[u]]].name), w ? "network" : "reference");
                s[2 * u + w] = (msk_plot_series){labels[2 * u + w], ns, cs->ref.time, yv, w};
            }
        snprintf(file, sizeof file, "dynamics_force_trace_%s.png", motion_label[k]);
        snprintf(path, sizeof path, "%s/%s", dir, file);
        snprintf(title, sizeof title, "Tendon force along the %s motion, generic model", motion_label[k]);
        status = msk_plot_lines(path, title, "time (s)", "tendon force (N)", 2 * np, s, err);
        if (!status) {
            snprintf(caption, sizeof caption,
                     "Tendon force F_T of the generic model along the %s motion with the reference geometry "
                     "(solid) and the networks (dashed).",
                     motion_label[k]);
            validator_add_figure(list, file, caption);
            int pq[3], npq = pick_coords(r, pq);
            for (int u = 0; u < npq; u++)
                for (int w = 0; w < 2; w++) {
                    const dynamics_trace *tr = w ? &cs->net : &cs->ref;
                    double *yv = ys + (size_t)(2 * u + w) * ns;
                    for (int i = 0; i < ns; i++) yv[i] = tr->moment[(size_t)i * nq + pq[u]];
                    snprintf(labels[2 * u + w], sizeof labels[0], "%s %s",
                             MSK_NAME(g, g->coords[r->coords[pq[u]]].name), w ? "network" : "reference");
                    s[2 * u + w] = (msk_plot_series){labels[2 * u + w], ns, cs->ref.time, yv, w};
                }
            snprintf(file, sizeof file, "dynamics_moment_trace_%s.png", motion_label[k]);
            snprintf(path, sizeof path, "%s/%s", dir, file);
            snprintf(title, sizeof title, "Muscle joint moments along the %s motion, generic model",
                     motion_label[k]);
            status = msk_plot_lines(path, title, "time (s)", "sum R F_T (N m)", 2 * npq, s, err);
            if (!status) {
                snprintf(caption, sizeof caption,
                         "Joint moments of the compared muscles (sum of R F_T) for the generic model along the %s "
                         "motion: reference geometry (solid) and networks (dashed).",
                         motion_label[k]);
                validator_add_figure(list, file, caption);
            }
        }
        free(ys);
    }
    free(names);
    free(values);
    return status;
}

static void json_stats(FILE *f, const char *krms, const char *kmax, dynamics_stats s)
{
    validator_json_key(f, krms);
    msk_json_number(f, s.rms);
    fputc(',', f);
    validator_json_key(f, kmax);
    msk_json_number(f, s.max);
}

/* ,{"model":M,"motion":K  -- the opening of one case's object. */
static void json_case_head(FILE *f, int comma, const char *model, const char *motion)
{
    fputs(comma ? "," : "", f);
    fputs("{\"model\":", f);
    msk_json_string(f, model);
    fputs(",\"motion\":", f);
    msk_json_string(f, motion);
}

int dynamics_write_json(const dynamics_result *r, FILE *f)
{
    const msk_model *g = r->generic;
    int nc = r->ncompared, nq = r->ncoord;
    fputs("{\n", f);
    fputs(" \"muscle_model\":{\"name\":\"De Groote 2016, explicit, normalised tendon force state\","
          "\"curves\":\"opensim-core DeGrooteFregly2016Muscle (active f_L b11..b43, passive kPE 4 e0 0.6, f_V d1..d4)\","
          "\"tendon\":{\"c1\":0.2,\"c2\":0.995,\"c3\":0.25,\"kT\":",
          f);
    msk_json_number(f, MSK_MUSCLE_KT);
    fputs("},\"activation\":{\"tau_act\":", f);
    msk_json_number(f, MSK_MUSCLE_TAU_ACT);
    fputs(",\"tau_deact\":", f);
    msk_json_number(f, MSK_MUSCLE_TAU_DEACT);
    fputs(",\"b\":", f);
    msk_json_number(f, MSK_MUSCLE_ACT_SMOOTHING);
    fputs("},\"min_active\":", f);
    msk_json_number(f, MSK_MUSCLE_MIN_ACTIVE);
    fputs(",\"v_max_per_l_opt\":", f);
    msk_json_number(f, MSK_MUSCLE_VMAX_NORM);
    fputs(",\"parameters\":\"paper scaling: lambda from the run's geometry at q = 0, k_mass unnormalised, c_m 1\"},\n",
          f);
    fputs(" \"solver\":{\"method\":\"CVODES BDF, Newton, banded direct solver, per-muscle difference Jacobian\","
          "\"rtol\":",
          f);
    msk_json_number(f, r->config.rtol);
    fputs(",\"atol\":", f);
    msk_json_number(f, r->config.atol);
    fputs(",\"max_step\":", f);
    msk_json_number(f, r->config.max_step);
    fputs(",\"samples_per_motion\":", f);
    fprintf(f, "%d},\n", r->config.nsample);
    fprintf(f, " \"seed\":%llu,\n \"seconds\":", (unsigned long long)r->seed);
    msk_json_number(f, r->seconds);
    fputs(",\n \"excitation\":\"sprint motion <muscle>/activation columns, time-normalised to each motion\",\n", f);
    fputs(" \"models\":[", f);
    for (int t = 0; t < r->nmodel; t++) {
        fputs(t ? ",\n  {" : "\n  {", f);
        validator_json_key(f, "name");
        msk_json_string(f, model_key[t]);
        fputs(",\"k_mass\":", f);
        msk_json_number(f, r->k_mass[t]);
        if (t == 3) {
            fputs(",\"factors\":{", f);
            for (int b = 1; b < g->nbody; b++) {
                if (b > 1) fputc(',', f);
                validator_json_key(f, MSK_NAME(g, g->bodies[b].name));
                validator_json_series(f, r->factors + (size_t)t * 3 * g->nbody + 3 * b, 3, 1, 1.0);
            }
            fputc('}', f);
        }
        fputc('}', f);
    }
    fputs("],\n \"motions\":[", f);
    for (int k = 0; k < r->nmotion; k++) {
        fputs(k ? "," : "", f);
        fputs("{\"name\":", f);
        msk_json_string(f, motion_label[k]);
        fputs(",\"file\":", f);
        msk_json_string(f, r->motion_names[k]);
        fputs(",\"duration\":", f);
        msk_json_number(f, r->motion_duration[k]);
        fputc('}', f);
    }
    fputs("],\n \"skipped\":[", f);
    int first = 1;
    for (int i = 0; i < r->nmuscle; i++) {
        if (r->muscles[i].compared) continue;
        fputs(first ? "\n  {" : ",\n  {", f);
        first = 0;
        validator_json_key(f, "muscle");
        msk_json_string(f, MSK_NAME(g, g->muscles[i].name));
        fputc(',', f);
        validator_json_key(f, "reason");
        msk_json_string(f, r->muscles[i].reason);
        fputc('}', f);
    }
    fputs("],\n \"muscles\":[", f);
    for (int j = 0; j < nc; j++) {
        fputs(j ? ",\n  {" : "\n  {", f);
        validator_json_key(f, "name");
        msk_json_string(f, MSK_NAME(g, g->muscles[r->compared[j]].name));
        dynamics_stats worst = {0, 0};
        fputs(",\"cases\":[", f);
        for (int t = 0; t < r->nmodel; t++)
            for (int k = 0; k < r->nmotion; k++) {
                const dynamics_case *cs = dynamics_get_case(r, t, k);
                json_case_head(f, t || k, model_key[t], motion_label[k]);
                fputs(",\"f_iso\":", f);
                msk_json_number(f, cs->f_iso[j]);
                fputs(",\"lambda_ref\":", f);
                msk_json_number(f, cs->lambda_ref[j]);
                fputs(",\"lambda_net\":", f);
                msk_json_number(f, cs->lambda_net[j]);
                fputc(',', f);
                json_stats(f, "rms_N", "max_N", cs->force[j]);
                fputc(',', f);
                json_stats(f, "rms_rel", "max_rel", cs->force_rel[j]);
                fprintf(f, ",\"guarded_samples_ref\":%d,\"guarded_samples_net\":%d}", cs->ref.guarded[j],
                        cs->net.guarded[j]);
                worst.rms = fmax(worst.rms, cs->force_rel[j].rms);
                worst.max = fmax(worst.max, cs->force_rel[j].max);
            }
        fputs("],", f);
        json_stats(f, "worst_rms_rel", "worst_max_rel", worst);
        fputc('}', f);
    }
    fputs("],\n \"coordinates\":[", f);
    for (int q = 0; q < nq; q++) {
        fputs(q ? ",\n  {" : "\n  {", f);
        validator_json_key(f, "name");
        msk_json_string(f, MSK_NAME(g, g->coords[r->coords[q]].name));
        dynamics_stats worst = {0, 0};
        fputs(",\"cases\":[", f);
        for (int t = 0; t < r->nmodel; t++)
            for (int k = 0; k < r->nmotion; k++) {
                const dynamics_case *cs = dynamics_get_case(r, t, k);
                json_case_head(f, t || k, model_key[t], motion_label[k]);
                fputc(',', f);
                json_stats(f, "rms_Nm", "max_Nm", cs->moment[q]);
                fputc('}', f);
                worst.rms = fmax(worst.rms, cs->moment[q].rms);
                worst.max = fmax(worst.max, cs->moment[q].max);
            }
        fputs("],", f);
        json_stats(f, "worst_rms_Nm", "worst_max_Nm", worst);
        fputc('}', f);
    }
    fputs("],\n \"runs\":[", f);
    first = 1;
    for (int t = 0; t < r->nmodel && nc; t++)
        for (int k = 0; k < r->nmotion; k++)
            for (int w = 0; w < 2; w++) {
                const dynamics_case *cs = dynamics_get_case(r, t, k);
                const dynamics_trace *tr = w ? &cs->net : &cs->ref;
                fputs(first ? "\n  {" : ",\n  {", f);
                first = 0;
                fputs("\"model\":", f);
                msk_json_string(f, model_key[t]);
                fputs(",\"motion\":", f);
                msk_json_string(f, motion_label[k]);
                fputs(",\"geometry\":", f);
                msk_json_string(f, w ? "network" : "reference");
                fprintf(f, ",\"steps\":%ld,\"rhs\":%ld,\"jacobians\":%ld,\"error_test_fails\":%ld,"
                           "\"guarded_samples\":%d,\"seconds\":",
                        tr->stats.steps, tr->stats.rhs, tr->stats.jac, tr->stats.err_fails, tr->floored);
                msk_json_number(f, tr->stats.seconds);
                fputc('}', f);
            }
    fputs("],\n \"traces\":{\"model\":\"generic\",\"motions\":[", f);
    for (int k = 0; k < r->nmotion && nc; k++) {
        const dynamics_case *cs = dynamics_get_case(r, 0, k);
        int ns = cs->ref.nsample;
        fputs(k ? ",\n  {" : "\n  {", f);
        fputs("\"motion\":", f);
        msk_json_string(f, motion_label[k]);
        fputs(",\"time\":", f);
        validator_json_series(f, cs->ref.time, ns, 1, 1.0);
        fputs(",\"tendon_force_N\":[", f);
        int pick[3], np = pick_muscles(r, pick);
        for (int u = 0; u < np; u++) {
            fputs(u ? ",{" : "{", f);
            validator_json_key(f, "muscle");
            msk_json_string(f, MSK_NAME(g, g->muscles[r->compared[pick[u]]].name));
            fputs(",\"reference\":", f);
            validator_json_series(f, cs->ref.force + pick[u], ns, nc, 1.0);
            fputs(",\"network\":", f);
            validator_json_series(f, cs->net.force + pick[u], ns, nc, 1.0);
            fputc('}', f);
        }
        fputs("],\"moment_Nm\":[", f);
        int pq[3], npq = pick_coords(r, pq);
        for (int u = 0; u < npq; u++) {
            fputs(u ? ",{" : "{", f);
            validator_json_key(f, "coordinate");
            msk_json_string(f, MSK_NAME(g, g->coords[r->coords[pq[u]]].name));
            fputs(",\"reference\":", f);
            validator_json_series(f, cs->ref.moment + pq[u], ns, nq, 1.0);
            fputs(",\"network\":", f);
            validator_json_series(f, cs->net.moment + pq[u], ns, nq, 1.0);
            fputc('}', f);
        }
        fputs("]}", f);
    }
    fputs("]}\n}\n", f);
    return ferror(f) ? MSK_FAIL : MSK_OK;
}
