/* skeleton.c - dynamic audit part 2: the skeleton (Simbody, pelvis welded)
 * and De Groote 2016 muscles integrated together, reference geometry
 * against the networks (skeleton.h). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common.h"
#include "contact_audit.h"
#include "msk/excitation.h"
#include "msk/json.h"
#include "msk/kinematics.h"
#include "msk/motion.h"
#include "msk/muscle.h"
#include "msk/ode.h"
#include "msk/passive.h"
#include "msk/path.h"
#include "msk/plot.h"
#include "simbody_shim.h"
#include "skeleton.h"

#define MAX_MUSCLE_COORD MSK_MLP_MAX_IN
#define RAD2DEG VALIDATOR_RAD2DEG

/* The passive torque of a free coordinate (skeleton.h). */
enum { PASSIVE_DAMPING = 0, PASSIVE_LIMIT, PASSIVE_MTP };

void skeleton_config_default(skeleton_config *c)
{
    memset(c, 0, sizeof *c);
    c->nsample = 101;
    c->rtol = 1e-6;
    c->atol = 1e-8;
    c->max_step = 1e-3;
    c->runs = SKELETON_RUN_REFERENCE | SKELETON_RUN_NETWORK;
}

/* ---- what both runs share ------------------------------------------------ */
typedef struct setup {
    const msk_model *m;
    const msk_motion *sprint;
    const skeleton_config *c;
    int nfree;
    const int *free_coords;
    const double *q_fixed;           /* ncoord                               */
    int nm;
    const int *column;               /* per muscle: excitation column        */
    const msk_muscle_params *params; /* per muscle                           */
    const dynamics_network *nets;    /* per muscle (net NULL: none)          */
    const double *factors;           /* nbody x 3, all 1 (generic model)     */
    const int *passive_kind;         /* per model coordinate                 */
    const msk_passive_limit *limit;  /* per model coordinate                 */
    msk_passive_spring mtp;          /* the sprint's mtp spring-damper       */
    double t0, t1;
    int nsample;
    const double *time;
} setup;

typedef struct run_ctx {
    const setup *S;
    int use_net;
    int need_core;                   /* some muscle uses msk_geometry        */
    msk_simbody *sb;
    msk_data *d;
    double *q, *qdot, *tau, *qddot;  /* ncoord                               */
    double *l, *v, *R;               /* nm, nm, nm x MAX_MUSCLE_COORD        */
} run_ctx;

static double excitation(const setup *S, int i, double t)
{
    if (S->c->zero_muscles) return 0.0;
    return msk_excitation_eval(S->sprint, S->column[i], t);
}

static double passive_torque(const setup *S, int k, double q, double qd)
{
    switch (S->passive_kind[k]) {
    case PASSIVE_LIMIT:
        return msk_passive_limit_torque(&S->limit[k], q, qd, NULL, NULL);
    case PASSIVE_MTP:
        return msk_passive_spring_torque(&S->mtp, q, qd, NULL, NULL);
    default:
        return msk_passive_damping_torque(qd, NULL, NULL);
    }
}

/* Model q, qdot from the state, then l_mt, v_mt and R of every muscle. */
static void geometry(run_ctx *g, const double *Y)
{
    const setup *S = g->S;
    const msk_model *m = S->m;
    int nf = S->nfree;
    for (int k = 0; k < m->ncoord; k++) {
        g->q[k] = S->q_fixed[k];
        g->qdot[k] = 0.0;
    }
    for (int f = 0; f < nf; f++) {
        g->q[S->free_coords[f]] = Y[f];
        g->qdot[S->free_coords[f]] = Y[nf + f];
    }
    if (g->need_core) {
        memcpy(g->d->q, g->q, sizeof *g->q * (size_t)m->ncoord);
        memcpy(g->d->qdot, g->qdot, sizeof *g->qdot * (size_t)m->ncoord);
        msk_geometry(m, g->d);
    }
    for (int i = 0; i < S->nm; i++) {
        const dynamics_network *nw = g->use_net && S->nets[i].net ? &S->nets[i] : NULL;
        double *R = g->R + (size_t)i * MAX_MUSCLE_COORD;
        g->l[i] = dynamics_muscle_geometry(m, g->d, nw, S->factors, g->q, g->qdot, i, R, &g->v[i]);
    }
}

/* ydot (msk_ode_rhs_fn); returns 0, or 1 (recoverable: CVODES takes a
 * smaller step) when something is not finite or Simbody refuses. */
static int rhs(double t, const double *Y, double *D, void *user)
{
    run_ctx *g = user;
    const setup *S = g->S;
    const msk_model *m = S->m;
    int nf = S->nfree;
    for (int k = 0; k < 2 * nf; k++)
        if (!isfinite(Y[k])) return 1;
    geometry(g, Y);
    for (int k = 0; k < m->ncoord; k++) g->tau[k] = 0.0;
    const double *MY = Y + 2 * nf;
    double *MD = D + 2 * nf;
    for (int i = 0; i < S->nm; i++) {
        if (S->c->zero_muscles) {
            MD[2 * i] = MD[2 * i + 1] = 0.0;
            continue;
        }
        double a = MY[2 * i], ft = MY[2 * i + 1];
        MD[2 * i] = msk_muscle_activation_rate(excitation(S, i, t), a);
        MD[2 * i + 1] = msk_muscle_tendon_force_rate(&S->params[i], a, ft, g->l[i], g->v[i], NULL);
        if (!isfinite(MD[2 * i]) || !isfinite(MD[2 * i + 1])) return 1;
        double force = ft * S->params[i].f_iso;
        const msk_muscle *mu = &m->muscles[i];
        const double *R = g->R + (size_t)i * MAX_MUSCLE_COORD;
        for (int j = 0; j < mu->ncoord; j++) g->tau[m->muscle_coords[mu->coord_adr + j]] += R[j] * force;
    }
    for (int f = 0; f < nf; f++) {
        int k = S->free_coords[f];
        g->tau[k] += passive_torque(S, k, g->q[k], g->qdot[k]);
    }
    if (msk_simbody_accelerations(g->sb, g->q, g->qdot, g->tau, g->qddot, NULL)) return 1;
    for (int f = 0; f < nf; f++) {
        D[f] = Y[nf + f];
        D[nf + f] = g->qddot[S->free_coords[f]];
        if (!isfinite(D[nf + f])) return 1;
    }
    return 0;
}

static void record(run_ctx *g, skeleton_run *o, int k, const double *Y)
{
    const setup *S = g->S;
    int nf = S->nfree, nm = S->nm;
    for (int f = 0; f < nf; f++) {
        o->q[(size_t)k * nf + f] = Y[f];
        o->qdot[(size_t)k * nf + f] = Y[nf + f];
    }
    geometry(g, Y);
    int floored = 0;
    for (int i = 0; i < nm; i++) {
        double a = Y[2 * nf + 2 * i], ft = Y[2 * nf + 2 * i + 1];
        o->a[(size_t)k * nm + i] = a;
        o->ft[(size_t)k * nm + i] = ft;
        if (!S->c->zero_muscles) {
            msk_muscle_info info;
            msk_muscle_tendon_force_rate(&S->params[i], a, ft, g->l[i], g->v[i], &info);
            floored |= info.floored;
        }
    }
    o->guarded += floored;
    int outside = 0;
    for (int i = 0; i < nm && g->use_net && !outside; i++)
        outside = S->nets[i].net && dynamics_network_outside(&S->nets[i], S->factors, g->q);
    o->outside += outside;
    o->nvalid = k + 1;
    o->t_reached = S->time[k];
}

/* record() as the sampling loop's callback (common.h). */
typedef struct run_sink {
    run_ctx *g;
    skeleton_run *o;
} run_sink;

static void record_sample(void *user, int k, const double *y)
{
    run_sink *s = user;
    record(s->g, s->o, k, y);
}

static void run_free(skeleton_run *o)
{
    free(o->q);
    free(o->qdot);
    free(o->a);
    free(o->ft);
    o->q = o->qdot = o->a = o->ft = NULL;
}

/* One run; MSK_FAIL only for set-up problems (memory, SUNDIALS); an
 * integration that stops early is recorded in o. */
static int integrate(const setup *S, int use_net, msk_simbody *sb, skeleton_run *o, msk_error *err)
{
    const msk_model *m = S->m;
    int nf = S->nfree, nm = S->nm, ns = S->nsample, n = 2 * nf + 2 * nm;
    double t_start = validator_seconds();
    o->requested = 1;
    run_ctx g = {0};
    g.S = S;
    g.use_net = use_net;
    g.sb = sb;
    g.need_core = !use_net;
    for (int i = 0; i < nm && !g.need_core; i++) g.need_core = !S->nets[i].net;
    g.d = g.need_core ? msk_data_create(m) : NULL;
    g.q = calloc((size_t)m->ncoord, sizeof *g.q);
    g.qdot = calloc((size_t)m->ncoord, sizeof *g.qdot);
    g.tau = calloc((size_t)m->ncoord, sizeof *g.tau);
    g.qddot = calloc((size_t)m->ncoord, sizeof *g.qddot);
    g.l = calloc((size_t)nm, sizeof *g.l);
    g.v = calloc((size_t)nm, sizeof *g.v);
    g.R = calloc((size_t)nm * MAX_MUSCLE_COORD, sizeof *g.R);
    size_t nq = (size_t)ns * nf, nmu = (size_t)ns * nm;
    o->q = malloc(sizeof *o->q * nq);
    o->qdot = malloc(sizeof *o->qdot * nq);
    o->a = malloc(sizeof *o->a * nmu);
    o->ft = malloc(sizeof *o->ft * nmu);
    double *Y = malloc(sizeof *Y * (size_t)n); /* the initial state */
    msk_ode *ode = NULL;
    int status = MSK_FAIL;
    if ((g.need_core && !g.d) || !g.q || !g.qdot || !g.tau || !g.qddot || !g.l || !g.v || !g.R || !o->q ||
        !o->qdot || !o->a || !o->ft || !Y) {
        msk_error_set(err, "skeleton: out of memory");
        goto done;
    }
    for (size_t i = 0; i < nq; i++) o->q[i] = o->qdot[i] = NAN;
    for (size_t i = 0; i < nmu; i++) o->a[i] = o->ft[i] = NAN;
    /* Initial state: the motion's first frame, muscles in static equilibrium. */
    double *qdot0 = malloc(sizeof *qdot0 * (size_t)m->ncoord);
    if (!qdot0) {
        msk_error_set(err, "skeleton: out of memory");
        goto done;
    }
    msk_motion_pose(S->sprint, m, S->t0, g.q, qdot0, NULL);
    for (int f = 0; f < nf; f++) {
        Y[f] = g.q[S->free_coords[f]];
        Y[nf + f] = qdot0[S->free_coords[f]];
    }
    free(qdot0);
    for (int i = 0; i < 2 * nm; i++) Y[2 * nf + i] = 0.0;
    geometry(&g, Y);
    for (int i = 0; i < nm && !S->c->zero_muscles; i++) {
        double a = excitation(S, i, S->t0);
        Y[2 * nf + 2 * i] = a;
        Y[2 * nf + 2 * i + 1] = msk_muscle_static_equilibrium(&S->params[i], a, g.l[i], NULL);
    }
    record(&g, o, 0, Y);

    /* Dense: the skeleton couples every state; CVODES' difference quotients. */
    msk_ode_options opt;
    msk_ode_options_default(&opt);
    opt.rtol = S->c->rtol > 0 ? S->c->rtol : 1e-6;
    opt.atol = S->c->atol > 0 ? S->c->atol : 1e-8;
    opt.max_step = S->c->max_step > 0 ? S->c->max_step : 1e-3;
    opt.t_stop = S->t1;
    if (!(ode = msk_ode_create(n, S->t0, Y, rhs, &g, &opt, err))) {
        msk_error_prefix(err, "skeleton: ");
        goto done;
    }
    run_sink sink = {&g, o};
    o->complete = validator_ode_samples(ode, n, ns, S->time, record_sample, &sink, o->failure, sizeof o->failure);
    dynamics_collect_stats(ode, &o->stats);
    status = MSK_OK;
done:
    o->stats.seconds = validator_seconds() - t_start;
    msk_ode_destroy(ode);
    free(Y);
    msk_data_destroy(g.d);
    free(g.q);
    free(g.qdot);
    free(g.tau);
    free(g.qddot);
    free(g.l);
    free(g.v);
    free(g.R);
    if (status) run_free(o);
    return status;
}

/* ---- passive torques ------------------------------------------------------- */
/* The joint-limit table (msk/passive.h) and the kind of passive torque of
 * every free coordinate: the sprint's mtp spring-damper for mtp (also when
 * the table has no row for it), the limit torque for the table's other
 * coordinates, damping alone for the rest. A row for a welded coordinate is
 * an error (its torque would be dropped silently). */
static int read_passive(const char *path, const msk_model *m, const unsigned char *is_free, int *kind,
                        msk_passive_limit *limit, msk_error *err)
{
    if (msk_passive_read_limits(path, m, limit, err)) return MSK_FAIL;
    for (int k = 0; k < m->ncoord; k++) {
        const char *name = MSK_NAME(m, m->coords[k].name);
        if (limit[k].line && !is_free[k])
            return msk_error_set(err, "%s:%d: '%s' is welded with the pelvis", path, limit[k].line, name);
        if (!is_free[k]) kind[k] = PASSIVE_DAMPING; /* never applied */
        else if (msk_passive_is_mtp(name)) kind[k] = PASSIVE_MTP;
        else kind[k] = limit[k].line ? PASSIVE_LIMIT : PASSIVE_DAMPING;
    }
    return MSK_OK;
}

/* ---- the audit ------------------------------------------------------------------ */
void skeleton_free(skeleton_result *r)
{
    if (!r) return;
    run_free(&r->ref);
    run_free(&r->net);
    free(r->free_coords);
    free(r->rotational);
    free(r->q_fixed);
    free(r->network);
    free(r->reason);
    free(r->time);
    free(r->max_div);
    free(r->final_div);
    free(r->div_time);
    free(r->motion_dev);
    memset(r, 0, sizeof *r);
}

int skeleton_free_index(const skeleton_result *r, int k)
{
    for (int f = 0; f < r->nfree; f++)
        if (r->free_coords[f] == k) return f;
    return -1;
}

int skeleton_audit(const msk_model *g, const char *weights_dir, const char *sprint_motion, const char *limits_tsv,
                   const char *params_tsv, double duration, skeleton_result *out, msk_error *err)
{
    skeleton_config c;
    skeleton_config_default(&c);
    return skeleton_audit_config(g, weights_dir, sprint_motion, limits_tsv, params_tsv, duration, &c, out, err);
}

int skeleton_audit_config(const msk_model *g, const char *weights_dir, const char *sprint_motion,
                          const char *limits_tsv, const char *params_tsv, double duration,
                          const skeleton_config *cfg, skeleton_result *r, msk_error *err)
{
    memset(r, 0, sizeof *r);
    double t_start = validator_seconds();
    skeleton_config c = *cfg;
    if (c.nsample < 2) c.nsample = 101;
    if (c.rtol <= 0) c.rtol = 1e-6;
    if (c.atol <= 0) c.atol = 1e-8;
    if (c.max_step <= 0) c.max_step = 1e-3;
    if (!(c.runs & (SKELETON_RUN_REFERENCE | SKELETON_RUN_NETWORK)))
        c.runs = SKELETON_RUN_REFERENCE | SKELETON_RUN_NETWORK;
    r->config = c;
    r->generic = g;
    int nm = g->nmuscle, nc = g->ncoord, ns = c.nsample;
    r->nmuscle = nm;
    r->nsample = ns;

    msk_motion *sprint = NULL;
    msk_simbody *sb[2] = {NULL, NULL};
    double *sigma = calloc((size_t)nm, sizeof *sigma);
    int *column = calloc((size_t)nm, sizeof *column);
    msk_muscle_params *params = calloc((size_t)nm, sizeof *params);
    dynamics_network *nets = calloc((size_t)nm, sizeof *nets);
    double *factors = malloc(sizeof *factors * 3 * (size_t)g->nbody);
    int *kind = calloc((size_t)nc, sizeof *kind);
    msk_passive_limit *limit = calloc((size_t)nc, sizeof *limit);
    unsigned char *is_free = calloc((size_t)nc, 1);
    r->free_coords = calloc((size_t)nc, sizeof *r->free_coords);
    r->rotational = calloc((size_t)nc, sizeof *r->rotational);
    r->q_fixed = calloc((size_t)nc, sizeof *r->q_fixed);
    r->network = calloc((size_t)nm, 1);
    r->reason = calloc((size_t)nm, sizeof *r->reason);
    r->time = calloc((size_t)ns, sizeof *r->time);
    r->max_div = calloc((size_t)nc, sizeof *r->max_div);
    r->final_div = calloc((size_t)nc, sizeof *r->final_div);
    r->div_time = calloc((size_t)ns, sizeof *r->div_time);
    r->motion_dev = calloc((size_t)nc, sizeof *r->motion_dev);
    double *q_motion = calloc((size_t)nc, sizeof *q_motion);
    int status = MSK_FAIL;
    if (!sigma || !column || !params || !nets || !factors || !kind || !limit || !is_free || !r->free_coords ||
        !r->rotational || !r->q_fixed || !r->network || !r->reason || !r->time || !r->max_div || !r->final_div ||
        !r->div_time || !r->motion_dev || !q_motion) {
        msk_error_set(err, "skeleton: out of memory");
        goto done;
    }
    for (int i = 0; i < 3 * g->nbody; i++) factors[i] = 1.0;
    if (msk_muscle_read_sigma(params_tsv, g, sigma, "validator: skeleton audit", err)) goto done;
    if (!(sprint = msk_motion_read(sprint_motion, g, err))) goto done;
    const char *base = strrchr(sprint_motion, '/');
    snprintf(r->motion_name, sizeof r->motion_name, "%s", base ? base + 1 : sprint_motion);
    r->motion_duration = msk_motion_duration(sprint);
    r->t0 = sprint->time[0];
    r->t1 = duration > 0 ? r->t0 + duration : sprint->time[sprint->nrow - 1];
    for (int k = 0; k < ns; k++) r->time[k] = k == ns - 1 ? r->t1 : r->t0 + (r->t1 - r->t0) * k / (ns - 1);
    msk_excitation_columns(sprint, g, column, "validator: skeleton audit");
    for (int i = 0; i < nm; i++) {
        msk_muscle_params base_params;
        msk_muscle_params_from_model(g, i, &base_params);
        msk_muscle_scale_params(&base_params, 1.0, 1.0, 1.0, sigma[i], &params[i], NULL, NULL);
    }
    /* The pelvis pose of the first frame; free = not on a joint on ground. */
    double *qdot_tmp = calloc((size_t)nc, sizeof *qdot_tmp);
    if (!qdot_tmp) {
        msk_error_set(err, "skeleton: out of memory");
        goto done;
    }
    msk_motion_pose(sprint, g, r->t0, r->q_fixed, qdot_tmp, NULL);
    free(qdot_tmp);
    for (int k = 0; k < nc; k++)
        if (g->joints[g->coords[k].joint].parent_body != 0) {
            is_free[k] = 1;
            r->rotational[r->nfree] = validator_is_rotational(g, k);
            r->free_coords[r->nfree++] = k;
        }
    if (read_passive(limits_tsv, g, is_free, kind, limit, err)) goto done;
    /* Networks (only the network run uses them). */
    for (int i = 0; i < nm; i++) {
        if (!(c.runs & SKELETON_RUN_NETWORK)) {
            snprintf(r->reason[i], sizeof r->reason[i], "network run not requested");
            continue;
        }
        if (dynamics_network_load(g, i, weights_dir, &nets[i], r->reason[i], sizeof r->reason[i])) {
            r->network[i] = 1;
            r->reason[i][0] = '\0';
            r->nnetwork++;
        }
    }
    /* The multibody systems, one per run (a system is not shared between
       threads), created here, one after the other. */
    for (int w = 0; w < 2; w++) {
        if (!(c.runs & (w ? SKELETON_RUN_NETWORK : SKELETON_RUN_REFERENCE))) continue;
        if (!(sb[w] = msk_simbody_create(g, 1, r->q_fixed, err))) goto done;
        if (msk_simbody_num_mobilities(sb[w]) != r->nfree) {
            msk_error_set(err, "skeleton: %d mobilities with the pelvis welded, %d free coordinates expected",
                          msk_simbody_num_mobilities(sb[w]), r->nfree);
            goto done;
        }
    }
    setup S = {0};
    S.m = g;
    S.sprint = sprint;
    S.c = &r->config;
    S.nfree = r->nfree;
    S.free_coords = r->free_coords;
    S.q_fixed = r->q_fixed;
    S.nm = nm;
    S.column = column;
    S.params = params;
    S.nets = nets;
    S.factors = factors;
    S.passive_kind = kind;
    S.limit = limit;
    S.mtp = msk_passive_mtp_spring(MSK_GAIT_SPRINT);
    S.t0 = r->t0;
    S.t1 = r->t1;
    S.nsample = ns;
    S.time = r->time;
    int jstatus[2] = {MSK_OK, MSK_OK};
    msk_error jerr[2];
    memset(jerr, 0, sizeof jerr);
#pragma omp parallel for schedule(static, 1)
    for (int w = 0; w < 2; w++) {
        if (!sb[w]) continue;
        jstatus[w] = integrate(&S, w, sb[w], w ? &r->net : &r->ref, &jerr[w]);
    }
    for (int w = 0; w < 2; w++)
        if (jstatus[w]) {
            if (err) *err = jerr[w];
            goto done;
        }
    /* The reference run against the recorded motion (for scale). */
    for (int k = 0; k < r->ref.nvalid; k++) {
        msk_motion_pose(sprint, g, r->time[k], q_motion, NULL, NULL);
        for (int f = 0; f < r->nfree; f++) {
            double d = fabs(r->ref.q[(size_t)k * r->nfree + f] - q_motion[r->free_coords[f]]);
            d *= r->rotational[f] ? RAD2DEG : 1e3;
            if (d > r->motion_dev[f]) r->motion_dev[f] = d;
        }
    }
    /* Divergence over the samples both runs have. */
    for (int k = 0; k < ns; k++) r->div_time[k] = NAN;
    if (r->ref.requested && r->net.requested) {
        int nf = r->nfree;
        r->ncommon = r->ref.nvalid < r->net.nvalid ? r->ref.nvalid : r->net.nvalid;
        for (int k = 0; k < r->ncommon; k++) {
            double worst = 0;
            for (int f = 0; f < nf; f++) {
                double d = fabs(r->net.q[(size_t)k * nf + f] - r->ref.q[(size_t)k * nf + f]);
                d *= r->rotational[f] ? RAD2DEG : 1e3;
                if (d > r->max_div[f]) r->max_div[f] = d;
                if (k == r->ncommon - 1) r->final_div[f] = d;
                if (r->rotational[f] && d > worst) worst = d;
            }
            r->div_time[k] = worst;
        }
    }
    status = MSK_OK;
done:
    for (int w = 0; w < 2; w++) msk_simbody_destroy(sb[w]);
    for (int i = 0; nets && i < nm; i++) dynamics_network_free(&nets[i]);
    free(nets);
    free(sigma);
    free(column);
    free(params);
    free(factors);
    free(kind);
    free(limit);
    free(is_free);
    free(q_motion);
    msk_motion_destroy(sprint);
    r->seconds = validator_seconds() - t_start;
    if (status) skeleton_free(r);
    return status;
}

/* ---- JSON ------------------------------------------------------------------------ */
static void json_run(FILE *f, const char *name, const skeleton_run *o)
{
    validator_json_run(f, name, o->requested, o->complete, o->t_reached, o->failure, o->nvalid, o->guarded, o->outside,
                       &o->stats);
}

int skeleton_write_json(const skeleton_result *r, FILE *f) { return skeleton_write_json_with(r, NULL, f); }

int skeleton_write_json_with(const skeleton_result *r, const contact_result *contact, FILE *f)
{
    const msk_model *g = r->generic;
    int nf = r->nfree, ns = r->nsample;
    fputs("{\n \"model\":\"generic\",\n \"motion\":", f);
    msk_json_string(f, r->motion_name);
    fputs(",\n \"t0\":", f);
    msk_json_number(f, r->t0);
    fputs(",\"t1\":", f);
    msk_json_number(f, r->t1);
    fputs(",\"motion_duration\":", f);
    msk_json_number(f, r->motion_duration);
    fputs(",\n \"seconds\":", f);
    msk_json_number(f, r->seconds);
    fputs(",\n \"skeleton\":{\"system\":\"Simbody 3.7 via simbody_shim (toes' inertia made physical, see "
          "msk_simbody_body_inertia)\",\"pelvis\":\"welded to ground at the motion's first-frame pelvis pose\","
          "\"free_coordinates\":",
          f);
    fprintf(f, "%d,\"arms\":\"free: no muscles, damping 0.1 N m s/rad, gravity\"},\n", nf);
    fputs(" \"pelvis_pose\":{", f);
    int first = 1;
    for (int k = 0; k < g->ncoord; k++) {
        if (skeleton_free_index(r, k) >= 0) continue;
        fputs(first ? "" : ",", f);
        first = 0;
        validator_json_key(f, MSK_NAME(g, g->coords[k].name));
        msk_json_number(f, r->q_fixed[k]);
    }
    fputs("},\n \"passive\":{\"limit\":\"k1 exp(k2 (q - theta_upper)) + k3 exp(k4 (q - theta_lower)) - 0.1 qdot "
          "(joint_limit_torques.tsv, mtp excepted)\",\"mtp\":\"-40 q - 0.4 qdot (sprint spring-damper, instead of "
          "the limit torque and the 0.1 damping)\",\"others\":\"-0.1 qdot\"},\n",
          f);
    fputs(" \"muscles\":{\"model\":\"De Groote 2016, explicit, normalised tendon force state (msk/muscle.h)\","
          "\"parameters\":\"generic: lambda 1, k_mass 1, c_m 1, sigma from muscle_parameters.tsv\","
          "\"excitation\":\"sprint motion <muscle>/activation columns, clamped to [0, 1]\","
          "\"initial\":\"a = e(t0), F~T static equilibrium at l_mt(q(t0)) of the run's geometry\",",
          f);
    fprintf(f, "\"count\":%d,\"with_network\":%d,\"zero_muscles\":%s,\"without_network\":", r->nmuscle,
            r->nnetwork, r->config.zero_muscles ? "true" : "false");
    validator_json_without_network(f, g, r->network, (const char(*)[256])r->reason);
    fputs("},\n \"solver\":{\"method\":\"CVODES BDF, Newton, dense direct solver, difference-quotient "
          "Jacobian\",\"rtol\":",
          f);
    msk_json_number(f, r->config.rtol);
    fputs(",\"atol\":", f);
    msk_json_number(f, r->config.atol);
    fputs(",\"max_step\":", f);
    msk_json_number(f, r->config.max_step);
    fprintf(f, ",\"samples\":%d,\"states\":%d},\n \"runs\":{", ns, 2 * nf + 2 * r->nmuscle);
    json_run(f, "reference", &r->ref);
    fputc(',', f);
    json_run(f, "network", &r->net);
    fprintf(f, "},\n \"common_samples\":%d,\n \"coordinates\":[", r->ncommon);
    for (int u = 0; u < nf; u++) {
        int k = r->free_coords[u];
        fputs(u ? ",\n  {" : "\n  {", f);
        validator_json_key(f, "name");
        msk_json_string(f, MSK_NAME(g, g->coords[k].name));
        fputs(",\"unit\":", f);
        msk_json_string(f, r->rotational[u] ? "deg" : "mm");
        fputs(",\"max_divergence\":", f);
        msk_json_number(f, r->ncommon ? r->max_div[u] : NAN);
        fputs(",\"final_divergence\":", f);
        msk_json_number(f, r->ncommon ? r->final_div[u] : NAN);
        fputs(",\"reference_vs_motion_max\":", f);
        msk_json_number(f, r->ref.requested ? r->motion_dev[u] : NAN);
        fputc('}', f);
    }
    fputs("],\n \"traces\":{\"time\":", f);
    validator_json_series(f, r->time, ns, 1, 1.0);
    fputs(",\n  \"max_divergence_deg\":", f);
    validator_json_series(f, r->div_time, ns, 1, 1.0);
    fputs(",\n  \"q\":[", f);
    for (int u = 0; u < nf; u++) {
        double scale = r->rotational[u] ? RAD2DEG : 1e3;
        fputs(u ? ",\n   {" : "\n   {", f);
        validator_json_key(f, "coordinate");
        msk_json_string(f, MSK_NAME(g, g->coords[r->free_coords[u]].name));
        fputs(",\"reference\":", f);
        if (r->ref.requested) validator_json_series(f, r->ref.q + u, ns, nf, scale);
        else fputs("null", f);
        fputs(",\"network\":", f);
        if (r->net.requested) validator_json_series(f, r->net.q + u, ns, nf, scale);
        else fputs("null", f);
        fputc('}', f);
    }
    fputs("]}", f);
    if (contact) {
        fputs(",\n \"contact\":", f);
        contact_write_json(contact, f);
    }
    fputs("\n}\n", f);
    return ferror(f) ? MSK_FAIL : MSK_OK;
}

/* ---- plots ----------------------------------------------------------------------- */
int skeleton_plots(const skeleton_result *r, const char *dir, figure_list *list, msk_error *err)
{
    const msk_model *g = r->generic;
    int nf = r->nfree, ns = r->nsample;
    char path[4400], file[256], caption[512];
    double *ys = malloc(sizeof *ys * (size_t)ns * 6);
    if (!ys) return msk_error_set(err, "out of memory");
    int status = MSK_OK;
    static const char *const joints[3] = {"hip_flexion", "knee_angle", "ankle_angle"};
    for (int side = 0; side < 2 && !status; side++) {
        msk_plot_series s[6];
        char labels[6][96];
        int n = 0;
        for (int u = 0; u < 3; u++) {
            char name[64];
            snprintf(name, sizeof name, "%s_%c", joints[u], "rl"[side]);
            int k = msk_model_coordinate(g, name);
            int fi = k >= 0 ? skeleton_free_index(r, k) : -1;
            if (fi < 0) continue;
            for (int w = 0; w < 2; w++) {
                const skeleton_run *o = w ? &r->net : &r->ref;
                if (!o->requested) continue;
                double *yv = ys + (size_t)n * ns;
                for (int i = 0; i < ns; i++) yv[i] = RAD2DEG * o->q[(size_t)i * nf + fi];
                snprintf(labels[n], sizeof labels[n], "%s %s", name, w ? "network" : "reference");
                s[n] = (msk_plot_series){labels[n], ns, r->time, yv, w};
                n++;
            }
        }
        snprintf(file, sizeof file, "skeleton_angles_%c.png", "rl"[side]);
        snprintf(path, sizeof path, "%s/%s", dir, file);
        char title[256];
        snprintf(title, sizeof title, "Forward dynamics, %s leg: joint angles (pelvis welded, sprint excitations)",
                 side ? "left" : "right");
        status = msk_plot_lines(path, title, "time (s)", "angle (deg)", n, s, err);
        if (status) break;
        snprintf(caption, sizeof caption,
                 "Skeleton and muscles integrated together from the sprint motion's first state (pelvis welded): "
                 "%s hip, knee and ankle flexion with the reference geometry (solid) and the networks (dashed).",
                 side ? "left" : "right");
        validator_add_figure(list, file, caption);
    }
    if (!status && r->ref.requested && r->net.requested) {
        /* max over all free coordinates, and |dq| of hip / knee / ankle flexion */
        msk_plot_series s[7];
        char labels[7][96];
        double *div = malloc(sizeof *div * (size_t)ns * 6);
        if (!div) {
            free(ys);
            return msk_error_set(err, "out of memory");
        }
        s[0] = (msk_plot_series){"max over all free coordinates", ns, r->time, r->div_time, 0};
        int n = 1;
        for (int side = 0; side < 2; side++)
            for (int u = 0; u < 3; u++) {
                snprintf(labels[n], sizeof labels[n], "%s_%c", joints[u], "rl"[side]);
                int k = msk_model_coordinate(g, labels[n]);
                int fi = k >= 0 ? skeleton_free_index(r, k) : -1;
                if (fi < 0) continue;
                double *yv = div + (size_t)(n - 1) * ns;
                for (int i = 0; i < ns; i++)
                    yv[i] = i < r->ncommon ? RAD2DEG * fabs(r->net.q[(size_t)i * nf + fi] - r->ref.q[(size_t)i * nf + fi])
                                           : NAN;
                s[n] = (msk_plot_series){labels[n], ns, r->time, yv, 1};
                n++;
            }
        snprintf(file, sizeof file, "skeleton_divergence.png");
        snprintf(path, sizeof path, "%s/%s", dir, file);
        status = msk_plot_lines(path, "Forward dynamics: joint-angle divergence, networks vs reference", "time (s)",
                                "|q_net - q_ref| (deg)", n, s, err);
        if (!status)
            validator_add_figure(list, file,
                       "Joint-angle difference between the network and the reference run of the forward-dynamic "
                       "simulation (pelvis welded, sprint excitations): the largest over all free coordinates "
                       "(solid) and that of hip, knee and ankle flexion (dashed).");
        free(div);
    }
    free(ys);
    return status;
}

/* ---- the validator's entry ------------------------------------------------------- */
int skeleton_report(const msk_model *g, const char *weights_dir, const char *sprint_motion, const char *limits_tsv,
                    const char *params_tsv, const char *out_dir, figure_list *list, char *html, size_t size,
                    msk_error *err)
{
    html[0] = '\0';
    const char *shared = validator_shared_dir();
    char limits[4096], params[4096];
    snprintf(limits, sizeof limits, "%s/reference/joint_limit_torques.tsv", shared);
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", shared);
    skeleton_result r;
    if (skeleton_audit(g, weights_dir, sprint_motion, limits_tsv ? limits_tsv : limits, params_tsv ? params_tsv : params,
                       0.0, &r, err))
        return MSK_FAIL;
    /* Part 3: the sprint with ground contact on core's skeleton (contact_audit.h). */
    contact_inputs in = {weights_dir, sprint_motion, NULL, limits_tsv, params_tsv, {NULL, NULL, NULL}};
    contact_config cc;
    contact_config_default(&cc);
    contact_result contact;
    if (contact_audit(g, &in, &cc, &contact, err)) {
        skeleton_free(&r);
        return MSK_FAIL;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/skeleton.json", out_dir);
    FILE *f = fopen(path, "w");
    int status = f && skeleton_write_json_with(&r, &contact, f) == 0 ? MSK_OK : msk_error_set(err, "%s: cannot write", path);
    if (f && fclose(f) != 0) status = msk_error_set(err, "%s: cannot write", path);
    if (!status) status = skeleton_plots(&r, out_dir, list, err);
    if (!status) status = contact_plots(&contact, out_dir, list, err);
    if (!status) {
        int worst = -1, worst_max = -1;
        for (int u = 0; u < r.nfree; u++)
            if (r.rotational[u]) {
                if (worst < 0 || r.final_div[u] > r.final_div[worst]) worst = u;
                if (worst_max < 0 || r.max_div[u] > r.max_div[worst_max]) worst_max = u;
            }
        size_t n = 0;
#define APPEND(...) \
    do { \
        if (n < size) n += (size_t)snprintf(html + n, size - n, __VA_ARGS__); \
    } while (0)
        APPEND("<h2>Dynamic audit (forward dynamics of the skeleton)</h2>\n<p>The generic model as a Simbody "
               "system with the pelvis welded at the first-frame pose of <code>%s</code>; its %d other coordinates "
               "and the De Groote 2016 states of all %d muscles (%d states) integrated together with CVODES (BDF, "
               "dense, rtol %g, atol %g) over %.3f s from the motion's first state under its excitations, with "
               "passive joint-limit torques, 0.1 N m s/rad damping and the sprint's mtp spring-damper (40 N m/rad, "
               "0.4 N m s/rad, instead of the mtp limit torque). The arms, crossed by no muscle and without "
               "actuators, keep the motion's initial arm-swing velocities and move under gravity and damping alone "
               "(far outside the recorded range), the same way in both runs. Without ground contact the simulation "
               "leaves the recorded sprint (last column), so it compares the two geometries, not the motion. "
               "Reference run: %s (%ld steps, %.1f s); network run (%d muscles with networks): %s (%ld steps, "
               "%.1f s); wall time %.1f s.",
               r.motion_name, r.nfree, r.nmuscle, 2 * r.nfree + 2 * r.nmuscle, r.config.rtol, r.config.atol,
               r.t1 - r.t0, r.ref.complete ? "complete" : r.ref.failure, r.ref.stats.steps, r.ref.stats.seconds,
               r.nnetwork, r.net.complete ? "complete" : r.net.failure, r.net.stats.steps, r.net.stats.seconds,
               r.seconds);
        if (r.nnetwork < r.nmuscle) {
            APPEND(" Reference geometry in both runs for the muscles without a network:");
            int first = 1;
            for (int i = 0; i < r.nmuscle; i++)
                if (!r.network[i]) {
                    APPEND("%s %s", first ? "" : ",", MSK_NAME(g, g->muscles[i].name));
                    first = 0;
                }
            APPEND(".");
        }
        if (worst >= 0 && r.ncommon > 0)
            APPEND(" Largest joint-angle divergence: %.3f&deg; (%s) over the run, %.3f&deg; (%s) at t = %.3f s. "
                   "Details in <code>skeleton.json</code> and the plots below.</p>\n",
                   r.max_div[worst_max], MSK_NAME(g, g->coords[r.free_coords[worst_max]].name), r.final_div[worst],
                   MSK_NAME(g, g->coords[r.free_coords[worst]].name), r.time[r.ncommon - 1]);
        else
            APPEND("</p>\n");
        APPEND("<table><tr><th>coordinate</th><th>max |&Delta;q| (deg)</th><th>|&Delta;q| at t1 (deg)</th>"
               "<th>max |q_ref - q_motion| (deg)</th></tr>\n");
        for (int u = 0; u < r.nfree; u++)
            APPEND("<tr><td class=\"l\">%s</td><td>%.4f</td><td>%.4f</td><td>%.2f</td></tr>\n",
                   MSK_NAME(g, g->coords[r.free_coords[u]].name), r.max_div[u], r.final_div[u], r.motion_dev[u]);
        APPEND("</table>\n");
#undef APPEND
        if (n >= size) html[size - 1] = '\0';
        contact_html(&contact, html, size);
    }
    contact_free(&contact);
    skeleton_free(&r);
    return status;
}
