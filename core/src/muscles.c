/* muscles.c - all muscles of a model at one collocation point: network
 * geometry, scaling, the muscle equations of muscle_point.h, joint torques,
 * and the Jacobian by the chain rule through those pieces (muscles.h).
 * Values alone (jac NULL) go across the muscles: the networks eight at a
 * time (mlp_group.h, the same bits as one at a time), the muscle equations
 * in one vectorised loop (muscle_point_vector.c, a few ulp from libm's);
 * with the Jacobian one muscle at a time (muscle_point_tangent.c).
 * MSK_GEOMETRY_NATIVE puts msk_native_geometry in the networks' place (one
 * muscle at a time on both paths; its workspace lives in the data). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mlp_group.h"
#include "msk/muscle.h"
#include "msk/muscles.h"
#include "msk/muscle_scaling.h"
#include "msk/native_geometry.h"
#include "muscle_point_internal.h"
#include "muscle_set_internal.h"

void msk_muscle_point(const msk_muscle_point_params *p, const double *in, double *out, double *jac,
                      msk_muscle_point_terms *terms)
{
    if (jac) muscle_point_tangent(p, in, out, jac);
    if (terms || !jac) muscle_point_value(p, in, out, terms);
}

/* Which local inputs each output depends on (muscle_point.h), bit i = input i. */
#define BIT(i) (1u << (i))
static const unsigned point_depends[MSK_MUSCLE_POINT_NOUT] = {
    [MSK_MP_FIBER_LENGTH] = BIT(MSK_MP_TENDON_FORCE) | BIT(MSK_MP_LENGTH) | BIT(MSK_MP_LAMBDA),
    [MSK_MP_FIBER_VELOCITY] = BIT(MSK_MP_TENDON_FORCE) | BIT(MSK_MP_TENDON_FORCE_RATE) | BIT(MSK_MP_LENGTH) |
                              BIT(MSK_MP_VELOCITY) | BIT(MSK_MP_LAMBDA),
    [MSK_MP_FORCE] = BIT(MSK_MP_TENDON_FORCE) | BIT(MSK_MP_VOLUME) | BIT(MSK_MP_LAMBDA) | BIT(MSK_MP_KMASS),
    [MSK_MP_RESIDUAL] = BIT(MSK_MP_ACTIVATION) | BIT(MSK_MP_TENDON_FORCE) | BIT(MSK_MP_TENDON_FORCE_RATE) |
                        BIT(MSK_MP_LENGTH) | BIT(MSK_MP_VELOCITY) | BIT(MSK_MP_LAMBDA),
    [MSK_MP_METABOLIC_RATE] = 0xffu,
};

typedef struct set_muscle {
    const msk_mlp *net;
    int nin, nfactor, ncm;        /* inputs: factors first, then coordinates */
    int col[MSK_MLP_MAX_IN];      /* input column of each network input      */
    int coord[MSK_MLP_MAX_IN];    /* its coordinates (model indices)         */
    double l0;                    /* l_mt(1, q = 0), the generic length      */
    int nat[MSK_MLP_MAX_IN];      /* native: index of factor input k among
                                     msk_native_geometry's factors           */
    msk_muscle_point_params p;
} set_muscle;

/* Eight muscles whose networks the value path evaluates at once (lanes). */
typedef struct net_group {
    mlp_group net;
    int k0;                       /* first input with a gradient: the lanes'
                                     fewest factors (coordinates come last) */
    int muscle[MLP_GROUP_LANES];  /* of each lane (count of them)            */
    int *src;                     /* nin x 8: each network input's index in
                                     the inputs x, ninput for padding (a 0) */
} net_group;

struct msk_muscle_set {
    const msk_model *m;
    msk_geometry_source geometry;
    msk_muscle_set_layout L;
    set_muscle *mus;
    int ngroup;                   /* networks 8 at a time (values, scaling)  */
    net_group *groups;
    double *par;                  /* MUSCLE_NPAR x nmuscle: parameter columns */
    int group_nin;                /* largest network inputs of a group       */
    size_t group_work;            /* largest mlp_group_work_size             */
    msk_passive_limit *limits;
    msk_passive_spring mtp;
    unsigned char *is_mtp;        /* ncoord                                  */
    int *rows, *cols;             /* pattern                                 */
    int *row_adr;                 /* noutput + 1: entries of each row        */
};

struct msk_muscle_set_data {
    double *factors;              /* last factors of the scaling cache       */
    int scaling_valid;
    double *lambda, *dlambda;     /* nmuscle, nmuscle x MSK_MLP_MAX_IN       */
    double k_mass, *dk;           /* 3 (nbody - 1)                           */
    double *buf;                  /* noutput x ninput, zero between calls    */
    double *all_factors;          /* nbody x 3: ground's 1 and the inputs'   */
    /* the value path */
    double *x_ext;                /* ninput + 1: the inputs and a 0          */
    double *scale_ext;            /* ninput + 1: the factors, else 0         */
    double *gx, *gl, *ggrad;      /* a group's inputs, l, gradient (x 8)     */
    double *gwork;                /* mlp_group_gradient's workspace          */
    double *R;                    /* nmuscle x MSK_MLP_MAX_IN moment arms    */
    double *point_in, *point_out; /* NIN x nmuscle, NOUT x nmuscle columns   */
    /* the native geometry */
    msk_native_geometry *native;  /* its workspace (one per data)            */
    double *qn;                   /* ncoord: defaults, a muscle's q written in */
};

static int factor_column(const msk_muscle_set_layout *L, int source) { return L->scale + source - 3; }

/* ---- creation ------------------------------------------------------------- */
static void make_layout(const msk_model *m, msk_muscle_set_layout *L)
{
    int nc = m->ncoord, nm = m->nmuscle;
    L->ncoord = nc;
    L->nbody = m->nbody;
    L->nmuscle = nm;
    L->q = 0;
    L->qdot = nc;
    L->scale = 2 * nc;
    L->activation = L->scale + 3 * (m->nbody - 1);
    L->tendon_force = L->activation + nm;
    L->tendon_force_rate = L->tendon_force + nm;
    L->volume = L->tendon_force_rate + nm;
    L->ninput = L->volume + nm;
    L->muscle = 0;
    L->muscle_torque = nm * MSK_MUSCLE_POINT_NOUT;
    L->passive_torque = L->muscle_torque + nc;
    L->total_torque = L->passive_torque + nc;
    L->metabolic_rate = L->total_torque + nc;
    L->noutput = L->metabolic_rate + 1;
}

/* Native geometry inputs: the factors of the muscle's bodies but ground's,
 * then its coordinates, in msk_native_geometry's order. */
static void setup_native_inputs(msk_muscle_set *s, int i)
{
    const msk_model *m = s->m;
    set_muscle *mu = &s->mus[i];
    const msk_muscle *mm = &m->muscles[i];
    mu->nfactor = 0;
    for (int k = 0; k < mm->nbody; k++) {
        int b = m->muscle_bodies[mm->body_adr + k];
        for (int e = 0; b > 0 && e < 3; e++) {
            mu->nat[mu->nfactor] = 3 * k + e;
            mu->col[mu->nfactor++] = factor_column(&s->L, 3 * b + e);
        }
    }
    mu->ncm = mm->ncoord;
    mu->nin = mu->nfactor + mu->ncm;
    for (int k = 0; k < mu->ncm; k++) {
        mu->coord[k] = m->muscle_coords[mm->coord_adr + k];
        mu->col[mu->nfactor + k] = s->L.q + mu->coord[k];
    }
}

/* The network's inputs and its generic length l(1, 0). */
static int setup_network_inputs(msk_muscle_set *s, const msk_muscle_set_config *c, int i, msk_error *err)
{
    const msk_model *m = s->m;
    set_muscle *mu = &s->mus[i];
    const char *name = MSK_NAME(m, m->muscles[i].name);
    mu->net = c->nets[i];
    if (!mu->net) return msk_error_set(err, "muscle %s: no network", name);
    mu->nin = mu->net->nin;
    mu->ncm = mu->net->ncoord;
    mu->nfactor = mu->nin - mu->ncm;
    for (int k = 0; k < mu->nin; k++) {
        int src = c->sources[i][k];
        int ok = k < mu->nfactor ? src >= 3 && src < 3 * m->nbody : src < 0 && -1 - src < m->ncoord;
        if (!ok)
            return msk_error_set(err, "muscle %s: network input %d is not a body factor (first %d inputs) or a "
                                 "coordinate (the last %d)", name, k, mu->nfactor, mu->ncm);
        mu->col[k] = src >= 0 ? factor_column(&s->L, src) : s->L.q + (-1 - src);
        if (src < 0) mu->coord[k - mu->nfactor] = -1 - src;
    }
    double x[MSK_MLP_MAX_IN];
    for (int k = 0; k < mu->nin; k++) x[k] = k < mu->nfactor ? 1.0 : 0.0;
    mu->l0 = msk_mlp_value(mu->net, x);
    if (!(mu->l0 > 0.0)) return msk_error_set(err, "muscle %s: network length %g at q = 0", name, mu->l0);
    return MSK_OK;
}

static int setup_muscle(msk_muscle_set *s, const msk_muscle_set_config *c, int i, msk_error *err)
{
    const msk_model *m = s->m;
    set_muscle *mu = &s->mus[i];
    const msk_muscle *mm = &m->muscles[i];
    const char *name = MSK_NAME(m, mm->name);
    if (s->geometry == MSK_GEOMETRY_NATIVE) setup_native_inputs(s, i);
    else if (setup_network_inputs(s, c, i, err)) return MSK_FAIL;
    if (!(c->sigma[i] > 0.0) || !(c->slow_twitch[i] >= 0.0 && c->slow_twitch[i] <= 1.0))
        return msk_error_set(err, "muscle %s: specific tension %g Pa or slow-twitch ratio %g out of range", name,
                             c->sigma[i], c->slow_twitch[i]);
    mu->p = (msk_muscle_point_params){mm->f_iso, mm->l_opt, mm->l_ts, mm->pennation, c->sigma[i],
                                      c->slow_twitch[i], mm->f_iso * mm->l_opt / c->sigma[i]};
    return MSK_OK;
}

/* Columns each output depends on, as a mask row (ninput bytes). */
static void muscle_row_columns(const msk_muscle_set *s, int i, int o, unsigned char *mask)
{
    const msk_muscle_set_layout *L = &s->L;
    const set_muscle *mu = &s->mus[i];
    unsigned dep = point_depends[o];
    const int own[4] = {L->activation + i, L->tendon_force + i, L->tendon_force_rate + i, L->volume + i};
    for (int k = 0; k < 4; k++)
        if (dep & BIT(k)) mask[own[k]] = 1;
    if (dep & (BIT(MSK_MP_LENGTH) | BIT(MSK_MP_VELOCITY) | BIT(MSK_MP_LAMBDA)))
        for (int k = 0; k < mu->nfactor; k++) mask[mu->col[k]] = 1;
    if (dep & (BIT(MSK_MP_LENGTH) | BIT(MSK_MP_VELOCITY)))
        for (int k = 0; k < mu->ncm; k++) mask[L->q + mu->coord[k]] = 1;
    if (dep & BIT(MSK_MP_VELOCITY))
        for (int k = 0; k < mu->ncm; k++) mask[L->qdot + mu->coord[k]] = 1;
    if (dep & BIT(MSK_MP_KMASS))
        for (int k = 0; k < 3 * (L->nbody - 1); k++) mask[L->scale + k] = 1;
}

/* Index of coordinate j among muscle i's network coordinates, or -1. */
static int muscle_coord_index(const set_muscle *mu, int j)
{
    for (int k = 0; k < mu->ncm; k++)
        if (mu->coord[k] == j) return k;
    return -1;
}

static void torque_row_columns(const msk_muscle_set *s, int j, int kind, unsigned char *mask)
{
    const msk_muscle_set_layout *L = &s->L;
    int muscles = kind == 0 || (kind == 2 && !s->is_mtp[j]);
    int passive = kind >= 1;
    if (muscles)
        for (int i = 0; i < L->nmuscle; i++) {
            const set_muscle *mu = &s->mus[i];
            if (muscle_coord_index(mu, j) < 0) continue;
            muscle_row_columns(s, i, MSK_MP_FORCE, mask);
            for (int k = 0; k < mu->nfactor; k++) mask[mu->col[k]] = 1;
            for (int k = 0; k < mu->ncm; k++) mask[L->q + mu->coord[k]] = 1;
        }
    if (passive && (s->limits[j].line > 0 || s->is_mtp[j])) {
        mask[L->q + j] = 1;
        mask[L->qdot + j] = 1;
    }
}

static int build_pattern(msk_muscle_set *s)
{
    const msk_muscle_set_layout *L = &s->L;
    unsigned char *mask = calloc((size_t)L->ninput, 1);
    s->row_adr = malloc(sizeof(int) * ((size_t)L->noutput + 1));
    size_t cap = 1024, n = 0;
    s->rows = malloc(sizeof(int) * cap);
    s->cols = malloc(sizeof(int) * cap);
    if (!mask || !s->row_adr || !s->rows || !s->cols) { free(mask); return MSK_FAIL; }
    for (int r = 0; r < L->noutput; r++) {
        memset(mask, 0, (size_t)L->ninput);
        if (r < L->muscle_torque) muscle_row_columns(s, r / MSK_MUSCLE_POINT_NOUT, r % MSK_MUSCLE_POINT_NOUT, mask);
        else if (r < L->metabolic_rate) torque_row_columns(s, (r - L->muscle_torque) % L->ncoord,
                                                           (r - L->muscle_torque) / L->ncoord, mask);
        else
            for (int i = 0; i < L->nmuscle; i++) muscle_row_columns(s, i, MSK_MP_METABOLIC_RATE, mask);
        s->row_adr[r] = (int)n;
        for (int c = 0; c < L->ninput; c++) {
            if (!mask[c]) continue;
            if (n == cap) {
                cap *= 2;
                int *nr = realloc(s->rows, sizeof(int) * cap), *nc = nr ? realloc(s->cols, sizeof(int) * cap) : NULL;
                if (nr) s->rows = nr;
                if (!nr || !nc) { free(mask); return MSK_FAIL; }
                s->cols = nc;
            }
            s->rows[n] = r;
            s->cols[n++] = c;
        }
    }
    s->row_adr[L->noutput] = (int)n;
    s->L.nnz = (int)n;
    free(mask);
    return MSK_OK;
}

/* Groups of eight by network shape (hidden sizes, then inputs, factors),
 * so that little padding is evaluated; the muscle index last keeps the
 * order total. */
enum { SHAPE_KEYS = 5 };
static int by_shape(const void *a, const void *b)
{
    const int *x = a, *y = b;
    for (int k = 0; k < SHAPE_KEYS; k++)
        if (x[k] != y[k]) return x[k] < y[k] ? -1 : 1;
    return 0;
}

static int build_groups(msk_muscle_set *s)
{
    const msk_muscle_set_layout *L = &s->L;
    int nm = L->nmuscle;
    int *keys = malloc(sizeof(int) * SHAPE_KEYS * ((size_t)nm + 1)), *order = malloc(sizeof(int) * ((size_t)nm + 1));
    s->ngroup = (nm + MLP_GROUP_LANES - 1) / MLP_GROUP_LANES;
    s->groups = calloc((size_t)s->ngroup + 1, sizeof *s->groups);
    if (!keys || !order || !s->groups) { free(keys); free(order); return MSK_FAIL; }
    for (int i = 0; i < nm; i++) {
        const set_muscle *mu = &s->mus[i];
        int *k = keys + SHAPE_KEYS * i;
        k[0] = mu->net->nh1, k[1] = mu->net->nh2, k[2] = mu->nin, k[3] = mu->nfactor, k[4] = i;
    }
    qsort(keys, (size_t)nm, sizeof(int) * SHAPE_KEYS, by_shape);
    for (int i = 0; i < nm; i++) order[i] = keys[SHAPE_KEYS * i + SHAPE_KEYS - 1];
    free(keys);
    for (int g = 0; g < s->ngroup; g++) {
        net_group *ng = &s->groups[g];
        int count = nm - g * MLP_GROUP_LANES < MLP_GROUP_LANES ? nm - g * MLP_GROUP_LANES : MLP_GROUP_LANES;
        const msk_mlp *nets[MLP_GROUP_LANES];
        ng->k0 = MSK_MLP_MAX_IN;
        for (int l = 0; l < count; l++) {
            ng->muscle[l] = order[g * MLP_GROUP_LANES + l];
            nets[l] = s->mus[ng->muscle[l]].net;
            if (s->mus[ng->muscle[l]].nfactor < ng->k0) ng->k0 = s->mus[ng->muscle[l]].nfactor;
        }
        if (mlp_group_init(&ng->net, nets, count)) { free(order); return MSK_FAIL; }
        int nin = ng->net.nin;
        ng->src = malloc(sizeof(int) * (size_t)nin * MLP_GROUP_LANES);
        if (!ng->src) { free(order); return MSK_FAIL; }
        for (int k = 0; k < nin; k++)
            for (int l = 0; l < MLP_GROUP_LANES; l++) {
                const set_muscle *mu = l < count ? &s->mus[ng->muscle[l]] : NULL;
                ng->src[k * MLP_GROUP_LANES + l] = mu && k < mu->nin ? mu->col[k] : L->ninput;
            }
        if (nin > s->group_nin) s->group_nin = nin;
        if (mlp_group_work_size(&ng->net) > s->group_work) s->group_work = mlp_group_work_size(&ng->net);
    }
    free(order);
    return MSK_OK;
}

/* The parameter columns of the vectorised muscle equations. */
static int build_parameters(msk_muscle_set *s)
{
    int nm = s->L.nmuscle;
    s->par = malloc(sizeof(double) * MUSCLE_NPAR * ((size_t)nm + 1));
    if (!s->par) return MSK_FAIL;
    for (int i = 0; i < nm; i++) {
        const msk_muscle_point_params *p = &s->mus[i].p;
        const double field[MUSCLE_NPAR] = {p->f_iso, p->l_opt, p->l_ts, p->alpha0, p->sigma, p->slow_twitch, p->volume};
        for (int f = 0; f < MUSCLE_NPAR; f++) s->par[(size_t)f * nm + i] = field[f];
    }
    return MSK_OK;
}

/* The native geometry's limits and coupler rule, checked once with a
 * workspace of its own (each data makes its own). */
static int check_native(const msk_model *m, msk_error *err)
{
    msk_native_geometry *g = msk_native_geometry_create(m, err);
    if (!g) return MSK_FAIL;
    msk_native_geometry_destroy(g);
    return MSK_OK;
}

msk_muscle_set *msk_muscle_set_create(const msk_muscle_set_config *c, msk_error *err)
{
    const msk_model *m = c->model;
    msk_muscle_set *s = calloc(1, sizeof *s);
    if (!s) { msk_error_set(err, "out of memory"); return NULL; }
    s->m = m;
    s->geometry = c->geometry;
    make_layout(m, &s->L);
    if (s->geometry != MSK_GEOMETRY_NETWORKS && s->geometry != MSK_GEOMETRY_NATIVE) {
        msk_error_set(err, "muscle set: unknown geometry source %d", (int)s->geometry);
        msk_muscle_set_destroy(s);
        return NULL;
    }
    if (s->geometry == MSK_GEOMETRY_NATIVE && check_native(m, err)) {
        msk_muscle_set_destroy(s);
        return NULL;
    }
    s->mus = calloc((size_t)m->nmuscle + 1, sizeof *s->mus);
    s->limits = calloc((size_t)m->ncoord + 1, sizeof *s->limits);
    s->is_mtp = calloc((size_t)m->ncoord + 1, 1);
    if (!s->mus || !s->limits || !s->is_mtp) {
        msk_muscle_set_destroy(s);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    memcpy(s->limits, c->limits, sizeof *s->limits * (size_t)m->ncoord);
    s->mtp = msk_passive_mtp_spring(c->gait);
    for (int k = 0; k < m->ncoord; k++) s->is_mtp[k] = (unsigned char)msk_passive_is_mtp(MSK_NAME(m, m->coords[k].name));
    for (int i = 0; i < m->nmuscle; i++)
        if (setup_muscle(s, c, i, err)) {
            msk_muscle_set_destroy(s);
            return NULL;
        }
    if (build_pattern(s) || build_parameters(s) || (s->geometry == MSK_GEOMETRY_NETWORKS && build_groups(s))) {
        msk_muscle_set_destroy(s);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    return s;
}

void msk_muscle_set_destroy(msk_muscle_set *s)
{
    if (!s) return;
    for (int g = 0; s->groups && g < s->ngroup; g++) {
        mlp_group_free(&s->groups[g].net);
        free(s->groups[g].src);
    }
    free(s->groups);
    free(s->par);
    free(s->mus);
    free(s->limits);
    free(s->is_mtp);
    free(s->rows);
    free(s->cols);
    free(s->row_adr);
    free(s);
}

void msk_muscle_set_get_layout(const msk_muscle_set *s, msk_muscle_set_layout *l) { *l = s->L; }
const int *msk_muscle_set_pattern_rows(const msk_muscle_set *s) { return s->rows; }
const int *msk_muscle_set_pattern_cols(const msk_muscle_set *s) { return s->cols; }

/* ---- names ------------------------------------------------------------------ */
static const char *coord_name(const msk_model *m, int k) { return MSK_NAME(m, m->coords[k].name); }
static const char *muscle_name(const msk_model *m, int i) { return MSK_NAME(m, m->muscles[i].name); }

void msk_muscle_set_input_name(const msk_muscle_set *s, int i, char *buf, size_t size)
{
    const msk_model *m = s->m;
    const msk_muscle_set_layout *L = &s->L;
    static const char *const per_muscle[4] = {"activation", "tendon_force", "tendon_force_rate", "volume_factor"};
    if (i < L->qdot) snprintf(buf, size, "%s", coord_name(m, i));
    else if (i < L->scale) snprintf(buf, size, "%s.speed", coord_name(m, i - L->qdot));
    else if (i < L->activation)
        snprintf(buf, size, "scale.%s.%c", MSK_NAME(m, m->bodies[1 + (i - L->scale) / 3].name),
                 "xyz"[(i - L->scale) % 3]);
    else
        snprintf(buf, size, "%s.%s", muscle_name(m, (i - L->activation) % L->nmuscle),
                 per_muscle[(i - L->activation) / L->nmuscle]);
}

void msk_muscle_set_output_name(const msk_muscle_set *s, int i, char *buf, size_t size)
{
    const msk_model *m = s->m;
    const msk_muscle_set_layout *L = &s->L;
    static const char *const per_muscle[MSK_MUSCLE_POINT_NOUT] = {
        "fiber_length", "fiber_velocity", "tendon_force", "equilibrium_residual", "metabolic_rate"};
    static const char *const per_coord[3] = {"muscle_torque", "passive_torque", "total_torque"};
    if (i < L->muscle_torque)
        snprintf(buf, size, "%s.%s", muscle_name(m, i / MSK_MUSCLE_POINT_NOUT), per_muscle[i % MSK_MUSCLE_POINT_NOUT]);
    else if (i < L->metabolic_rate)
        snprintf(buf, size, "%s.%s", coord_name(m, (i - L->muscle_torque) % L->ncoord),
                 per_coord[(i - L->muscle_torque) / L->ncoord]);
    else snprintf(buf, size, "metabolic_rate");
}

/* ---- data ------------------------------------------------------------------- */
msk_muscle_set_data *msk_muscle_set_data_create(const msk_muscle_set *s)
{
    const msk_muscle_set_layout *L = &s->L;
    msk_muscle_set_data *d = calloc(1, sizeof *d);
    if (!d) return NULL;
    d->factors = calloc(3 * (size_t)L->nbody, sizeof *d->factors);
    d->lambda = calloc((size_t)L->nmuscle + 1, sizeof *d->lambda);
    d->dlambda = calloc((size_t)L->nmuscle * MSK_MLP_MAX_IN + 1, sizeof *d->dlambda);
    d->dk = calloc(3 * (size_t)L->nbody, sizeof *d->dk);
    d->buf = calloc((size_t)L->noutput * (size_t)L->ninput, sizeof *d->buf);
    d->all_factors = calloc(3 * (size_t)L->nbody, sizeof *d->all_factors);
    size_t nm = (size_t)L->nmuscle, lanes = MLP_GROUP_LANES;
    d->x_ext = calloc((size_t)L->ninput + 1, sizeof *d->x_ext);
    d->scale_ext = calloc((size_t)L->ninput + 1, sizeof *d->scale_ext);
    d->gx = calloc((size_t)s->group_nin * lanes + 1, sizeof *d->gx);
    d->gl = calloc(lanes, sizeof *d->gl);
    d->ggrad = calloc((size_t)s->group_nin * lanes + 1, sizeof *d->ggrad);
    d->gwork = calloc(s->group_work + 1, sizeof *d->gwork);
    d->R = calloc(nm * MSK_MLP_MAX_IN + 1, sizeof *d->R);
    d->point_in = calloc(nm * MSK_MUSCLE_POINT_NIN + 1, sizeof *d->point_in);
    d->point_out = calloc(nm * MSK_MUSCLE_POINT_NOUT + 1, sizeof *d->point_out);
    if (s->geometry == MSK_GEOMETRY_NATIVE) {
        const msk_model *m = s->m;
        d->native = msk_native_geometry_create(m, NULL);
        d->qn = calloc((size_t)m->ncoord + 1, sizeof *d->qn);
        if (!d->native || !d->qn) {
            msk_muscle_set_data_destroy(d);
            return NULL;
        }
        for (int k = 0; k < m->ncoord; k++) d->qn[k] = m->coords[k].default_value;
    }
    if (!d->factors || !d->lambda || !d->dlambda || !d->dk || !d->buf || !d->all_factors || !d->x_ext ||
        !d->scale_ext || !d->gx ||
        !d->gl || !d->ggrad || !d->gwork || !d->R || !d->point_in || !d->point_out) {
        msk_muscle_set_data_destroy(d);
        return NULL;
    }
    return d;
}

void msk_muscle_set_data_destroy(msk_muscle_set_data *d)
{
    if (!d) return;
    free(d->factors);
    free(d->lambda);
    free(d->dlambda);
    free(d->dk);
    free(d->buf);
    free(d->all_factors);
    free(d->x_ext);
    free(d->scale_ext);
    free(d->gx);
    free(d->gl);
    free(d->ggrad);
    free(d->gwork);
    free(d->R);
    free(d->point_in);
    free(d->point_out);
    msk_native_geometry_destroy(d->native);
    free(d->qn);
    free(d);
}

/* ---- scaling: lambda and k_mass, cached for the same factors ------------------ */
/* What the cache holds (scaling_valid): nothing, lambda and k_mass with dk,
 * or dlambda too (only the Jacobian needs it). */
enum { SCALING_NONE, SCALING_VALUES, SCALING_DERIVATIVES };

/* lambda = l(s, 0) / l(1, 0), with derivatives dlambda/ds too, from the
 * networks eight at a time (bit for bit msk_mlp_gradient's): the inputs as
 * in the value path, with every coordinate 0. */
static void group_lambda(const msk_muscle_set *s, msk_muscle_set_data *d, const double *factors, int derivatives)
{
    memcpy(d->scale_ext + s->L.scale, factors + 3, sizeof *factors * 3 * (size_t)(s->L.nbody - 1));
    for (int g = 0; g < s->ngroup; g++) {
        const net_group *ng = &s->groups[g];
        for (int e = 0; e < ng->net.nin * MLP_GROUP_LANES; e++) d->gx[e] = d->scale_ext[ng->src[e]];
        if (derivatives) mlp_group_gradient(&ng->net, d->gx, 0, d->gwork, d->gl, d->ggrad);
        else mlp_group_value(&ng->net, d->gx, d->gwork, d->gl);
        for (int l = 0; l < ng->net.count; l++) {
            int i = ng->muscle[l];
            const set_muscle *mu = &s->mus[i];
            d->lambda[i] = d->gl[l] / mu->l0;
            for (int k = 0; derivatives && k < mu->nfactor; k++)
                d->dlambda[i * MSK_MLP_MAX_IN + k] = d->ggrad[k * MLP_GROUP_LANES + l] / mu->l0;
        }
    }
}

/* The same one network at a time (the scalar value path's, the baseline). */
static void scalar_lambda(const msk_muscle_set *s, msk_muscle_set_data *d, const double *factors)
{
    for (int i = 0; i < s->L.nmuscle; i++) {
        const set_muscle *mu = &s->mus[i];
        double x[MSK_MLP_MAX_IN], g[MSK_MLP_MAX_IN];
        for (int k = 0; k < mu->nin; k++) x[k] = k < mu->nfactor ? factors[3 + mu->col[k] - s->L.scale] : 0.0;
        double l = msk_mlp_gradient(mu->net, x, g);
        d->lambda[i] = l / mu->l0;
        for (int k = 0; k < mu->nfactor; k++) d->dlambda[i * MSK_MLP_MAX_IN + k] = g[k] / mu->l0;
    }
}

/* The same from the native geometry (its own l(1, 0)), dlambda with it. */
static void native_lambda(const msk_muscle_set *s, msk_muscle_set_data *d, const double *factors)
{
    for (int i = 0; i < s->L.nmuscle; i++) {
        const set_muscle *mu = &s->mus[i];
        double dl[MSK_NATIVE_MAX_DIR];
        d->lambda[i] = msk_native_geometry_lambda(d->native, i, factors, dl);
        for (int k = 0; k < mu->nfactor; k++) d->dlambda[i * MSK_MLP_MAX_IN + k] = dl[mu->nat[k]];
    }
}

/* Brings the cache to at least `need` for these factors; scalar: one
 * network at a time, with derivatives; the native geometry always with
 * derivatives. */
static void update_scaling(const msk_muscle_set *s, msk_muscle_set_data *d, const double *factors, int need,
                           int scalar)
{
    const msk_model *m = s->m;
    size_t nf = 3 * (size_t)m->nbody;
    int same = d->scaling_valid != SCALING_NONE && !memcmp(d->factors, factors, nf * sizeof *factors);
    if (same && d->scaling_valid >= need) return;
    if (s->geometry == MSK_GEOMETRY_NATIVE) native_lambda(s, d, factors);
    else if (scalar) scalar_lambda(s, d, factors);
    else group_lambda(s, d, factors, need == SCALING_DERIVATIVES);
    d->k_mass = msk_muscle_k_mass(m, factors, d->dk);
    memcpy(d->factors, factors, nf * sizeof *factors);
    d->scaling_valid = scalar || s->geometry == MSK_GEOMETRY_NATIVE ? SCALING_DERIVATIVES : need;
}

void msk_muscle_set_scaling(const msk_muscle_set *s, msk_muscle_set_data *d, const double *factors,
                            double *lambda, double *k_mass, double *dlambda, double *dk)
{
    const msk_muscle_set_layout *L = &s->L;
    int nf = 3 * (L->nbody - 1);
    update_scaling(s, d, factors, dlambda ? SCALING_DERIVATIVES : SCALING_VALUES, 0);
    if (lambda) memcpy(lambda, d->lambda, sizeof *lambda * (size_t)L->nmuscle);
    if (k_mass) *k_mass = d->k_mass;
    if (dk) memcpy(dk, d->dk, sizeof *dk * (size_t)nf);
    if (!dlambda) return;
    memset(dlambda, 0, sizeof *dlambda * (size_t)L->nmuscle * nf);
    for (int i = 0; i < L->nmuscle; i++)
        for (int k = 0; k < s->mus[i].nfactor; k++)
            dlambda[(size_t)i * nf + s->mus[i].col[k] - L->scale] = d->dlambda[i * MSK_MLP_MAX_IN + k];
}

/* ---- evaluation ---------------------------------------------------------------- */
typedef struct muscle_geometry {
    double l, v;
    double R[MSK_MLP_MAX_IN], dl_ds[MSK_MLP_MAX_IN];
    double dR_dq[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN], dR_ds[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN];
    double dv_dq[MSK_MLP_MAX_IN], dv_ds[MSK_MLP_MAX_IN];
} muscle_geometry;

/* v_mt = -R^T qdot after g's R; with second derivatives its derivatives. */
static void velocity_geometry(const set_muscle *mu, const msk_muscle_set_layout *L, const double *x_in, int second,
                              muscle_geometry *g)
{
    const double *qdot = x_in + L->qdot;
    g->v = 0.0;
    for (int j = 0; j < mu->ncm; j++) g->v -= g->R[j] * qdot[mu->coord[j]];
    if (!second) return;
    for (int k = 0; k < mu->ncm; k++) {
        double t = 0.0;
        for (int j = 0; j < mu->ncm; j++) t -= g->dR_dq[j * mu->ncm + k] * qdot[mu->coord[j]];
        g->dv_dq[k] = t;
    }
    for (int f = 0; f < mu->nfactor; f++) {
        double t = 0.0;
        for (int j = 0; j < mu->ncm; j++) t -= g->dR_ds[j * mu->nfactor + f] * qdot[mu->coord[j]];
        g->dv_ds[f] = t;
    }
}

/* l_mt, R = -dl/dq and v_mt = -R^T qdot from the network at (s, q); with
 * second derivatives the v_mt derivatives too. */
static void network_geometry(const set_muscle *mu, const msk_muscle_set_layout *L, const double *x_in, int second,
                             muscle_geometry *g)
{
    double x[MSK_MLP_MAX_IN];
    const double *factors = x_in + L->scale;
    for (int k = 0; k < mu->nin; k++) x[k] = k < mu->nfactor ? factors[mu->col[k] - L->scale] : x_in[mu->col[k]];
    g->l = msk_mlp_geometry(mu->net, x, g->R, g->dl_ds, second ? g->dR_dq : NULL, second ? g->dR_ds : NULL);
    velocity_geometry(mu, L, x_in, second, g);
}

/* The same from the native geometry of muscle i: the muscle's coordinates
 * from x, the others at their defaults (d->qn), the factors of d's
 * all_factors (begin_eval); its factors compacted to the set's inputs. */
static void native_geometry(const msk_muscle_set *s, msk_muscle_set_data *d, int i, const double *x_in, int second,
                            muscle_geometry *g)
{
    const set_muscle *mu = &s->mus[i];
    double dl[MSK_NATIVE_MAX_DIR], dRf[MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_DIR];
    int nc, nf;
    msk_native_geometry_sizes(d->native, i, &nc, &nf);
    for (int k = 0; k < mu->ncm; k++) d->qn[mu->coord[k]] = x_in[s->L.q + mu->coord[k]];
    g->l = msk_native_geometry_eval(d->native, i, d->all_factors, d->qn, g->R, second ? dl : NULL,
                                    second ? g->dR_dq : NULL, second ? dRf : NULL);
    for (int k = 0; k < mu->ncm; k++) d->qn[mu->coord[k]] = s->m->coords[mu->coord[k]].default_value;
    for (int f = 0; second && f < mu->nfactor; f++) g->dl_ds[f] = dl[mu->nat[f]];
    for (int j = 0; second && j < nc; j++)
        for (int f = 0; f < mu->nfactor; f++) g->dR_ds[j * mu->nfactor + f] = dRf[j * nf + mu->nat[f]];
    velocity_geometry(mu, &s->L, x_in, second, g);
}

static void muscle_geometry_of(const msk_muscle_set *s, msk_muscle_set_data *d, int i, const double *x, int second,
                               muscle_geometry *g)
{
    if (s->geometry == MSK_GEOMETRY_NATIVE) native_geometry(s, d, i, x, second, g);
    else network_geometry(&s->mus[i], &s->L, x, second, g);
}

/* Row buffer += c * d(local input li)/d(global inputs). */
static void chain_local(const msk_muscle_set *s, const msk_muscle_set_data *d, int i, const muscle_geometry *g,
                        int li, double c, double *row)
{
    const msk_muscle_set_layout *L = &s->L;
    const set_muscle *mu = &s->mus[i];
    switch (li) {
    case MSK_MP_ACTIVATION: row[L->activation + i] += c; break;
    case MSK_MP_TENDON_FORCE: row[L->tendon_force + i] += c; break;
    case MSK_MP_TENDON_FORCE_RATE: row[L->tendon_force_rate + i] += c; break;
    case MSK_MP_VOLUME: row[L->volume + i] += c; break;
    case MSK_MP_LENGTH:
        for (int k = 0; k < mu->ncm; k++) row[L->q + mu->coord[k]] -= c * g->R[k];
        for (int f = 0; f < mu->nfactor; f++) row[mu->col[f]] += c * g->dl_ds[f];
        break;
    case MSK_MP_VELOCITY:
        for (int k = 0; k < mu->ncm; k++) {
            row[L->q + mu->coord[k]] += c * g->dv_dq[k];
            row[L->qdot + mu->coord[k]] -= c * g->R[k];
        }
        for (int f = 0; f < mu->nfactor; f++) row[mu->col[f]] += c * g->dv_ds[f];
        break;
    case MSK_MP_LAMBDA:
        for (int f = 0; f < mu->nfactor; f++) row[mu->col[f]] += c * d->dlambda[i * MSK_MLP_MAX_IN + f];
        break;
    case MSK_MP_KMASS:
        for (int f = 0; f < 3 * (L->nbody - 1); f++) row[L->scale + f] += c * d->dk[f];
        break;
    }
}

static double *row_of(const msk_muscle_set *s, msk_muscle_set_data *d, int r)
{
    return d->buf + (size_t)r * s->L.ninput;
}

/* Torque rows of muscle i: tau_j += R_j F_T; with derivatives
 * R_j dF_T + F_T dR_j. */
static void muscle_torques(const msk_muscle_set *s, msk_muscle_set_data *d, int i, const muscle_geometry *g,
                           double force, double *out, int with_jac)
{
    const msk_muscle_set_layout *L = &s->L;
    const set_muscle *mu = &s->mus[i];
    const double *force_row = row_of(s, d, L->muscle + i * MSK_MUSCLE_POINT_NOUT + MSK_MP_FORCE);
    int r0 = s->row_adr[L->muscle + i * MSK_MUSCLE_POINT_NOUT + MSK_MP_FORCE];
    int r1 = s->row_adr[L->muscle + i * MSK_MUSCLE_POINT_NOUT + MSK_MP_FORCE + 1];
    for (int j = 0; j < mu->ncm; j++) {
        int c = mu->coord[j];
        out[L->muscle_torque + c] += g->R[j] * force;
        if (!with_jac) continue;
        double *row = row_of(s, d, L->muscle_torque + c);
        for (int e = r0; e < r1; e++) row[s->cols[e]] += g->R[j] * force_row[s->cols[e]];
        for (int k = 0; k < mu->ncm; k++) row[L->q + mu->coord[k]] += force * g->dR_dq[j * mu->ncm + k];
        for (int f = 0; f < mu->nfactor; f++) row[mu->col[f]] += force * g->dR_ds[j * mu->nfactor + f];
    }
}

static void one_muscle(const msk_muscle_set *s, msk_muscle_set_data *d, int i, const double *x, double *out,
                       int with_jac)
{
    const msk_muscle_set_layout *L = &s->L;
    const set_muscle *mu = &s->mus[i];
    muscle_geometry g;
    muscle_geometry_of(s, d, i, x, with_jac, &g);
    double in[MSK_MUSCLE_POINT_NIN] = {x[L->activation + i], x[L->tendon_force + i], x[L->tendon_force_rate + i],
                                       x[L->volume + i], g.l, g.v, d->lambda[i], d->k_mass};
    double o[MSK_MUSCLE_POINT_NOUT], J[MSK_MUSCLE_POINT_NOUT * MSK_MUSCLE_POINT_NIN];
    if (with_jac) muscle_point_tangent(&mu->p, in, o, J);
    else muscle_point_value(&mu->p, in, o, NULL);
    for (int k = 0; k < MSK_MUSCLE_POINT_NOUT; k++) out[L->muscle + i * MSK_MUSCLE_POINT_NOUT + k] = o[k];
    out[L->metabolic_rate] += o[MSK_MP_METABOLIC_RATE];
    if (with_jac)
        for (int k = 0; k < MSK_MUSCLE_POINT_NOUT; k++) {
            double *row = row_of(s, d, L->muscle + i * MSK_MUSCLE_POINT_NOUT + k);
            for (int li = 0; li < MSK_MUSCLE_POINT_NIN; li++)
                if (point_depends[k] & BIT(li)) chain_local(s, d, i, &g, li, J[k * MSK_MUSCLE_POINT_NIN + li], row);
        }
    muscle_torques(s, d, i, &g, o[MSK_MP_FORCE], out, with_jac);
}

/* Passive torque of coordinate j (limit torque where tabulated, plus the
 * mtp spring-damper) and the totals. */
static void joint_torques(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x, double *out,
                          int with_jac)
{
    const msk_muscle_set_layout *L = &s->L;
    for (int j = 0; j < L->ncoord; j++) {
        double q = x[L->q + j], qd = x[L->qdot + j], tq = 0.0, tqd = 0.0, a, b, tau = 0.0;
        if (s->limits[j].line > 0) {
            tau += msk_passive_limit_torque(&s->limits[j], q, qd, &a, &b);
            tq += a;
            tqd += b;
        }
        if (s->is_mtp[j]) {
            tau += msk_passive_spring_torque(&s->mtp, q, qd, &a, &b);
            tq += a;
            tqd += b;
        }
        out[L->passive_torque + j] = tau;
        out[L->total_torque + j] = tau + (s->is_mtp[j] ? 0.0 : out[L->muscle_torque + j]);
        if (!with_jac) continue;
        double *prow = row_of(s, d, L->passive_torque + j), *trow = row_of(s, d, L->total_torque + j);
        prow[L->q + j] += tq;
        prow[L->qdot + j] += tqd;
        trow[L->q + j] += tq;
        trow[L->qdot + j] += tqd;
        if (s->is_mtp[j]) continue;
        const double *mrow = row_of(s, d, L->muscle_torque + j);
        for (int e = s->row_adr[L->muscle_torque + j]; e < s->row_adr[L->muscle_torque + j + 1]; e++)
            trow[s->cols[e]] += mrow[s->cols[e]];
    }
}

/* The metabolic row is the sum of the muscles' rows; then every row's
 * pattern entries are gathered and the buffer cleared again. */
static void gather(const msk_muscle_set *s, msk_muscle_set_data *d, double *jac)
{
    const msk_muscle_set_layout *L = &s->L;
    double *met = row_of(s, d, L->metabolic_rate);
    for (int i = 0; i < L->nmuscle; i++) {
        int r = L->muscle + i * MSK_MUSCLE_POINT_NOUT + MSK_MP_METABOLIC_RATE;
        const double *row = row_of(s, d, r);
        for (int e = s->row_adr[r]; e < s->row_adr[r + 1]; e++) met[s->cols[e]] += row[s->cols[e]];
    }
    for (int e = 0; e < L->nnz; e++) {
        double *v = &d->buf[(size_t)s->rows[e] * L->ninput + s->cols[e]];
        jac[e] = *v;
        *v = 0.0;
    }
}

/* ---- the value path: vectorised across muscles ------------------------------ */

/* l_mt, v_mt (into the point inputs' columns) and R of every muscle, eight
 * networks at a time: the same bits as network_geometry (mlp_group.h). */
static void group_geometry(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x)
{
    const msk_muscle_set_layout *L = &s->L;
    int nm = L->nmuscle;
    double *lmt = d->point_in + (size_t)MSK_MP_LENGTH * nm, *vmt = d->point_in + (size_t)MSK_MP_VELOCITY * nm;
    const double *qdot = x + L->qdot;
    memcpy(d->x_ext, x, sizeof *x * (size_t)L->ninput);
    d->x_ext[L->ninput] = 0.0;
    for (int g = 0; g < s->ngroup; g++) {
        const net_group *ng = &s->groups[g];
        for (int e = 0; e < ng->net.nin * MLP_GROUP_LANES; e++) d->gx[e] = d->x_ext[ng->src[e]];
        mlp_group_gradient(&ng->net, d->gx, ng->k0, d->gwork, d->gl, d->ggrad);
        for (int l = 0; l < ng->net.count; l++) {
            int i = ng->muscle[l];
            const set_muscle *mu = &s->mus[i];
            double *R = d->R + (size_t)i * MSK_MLP_MAX_IN, v = 0.0;
            for (int j = 0; j < mu->ncm; j++) {
                R[j] = -d->ggrad[(mu->nfactor + j - ng->k0) * MLP_GROUP_LANES + l];
                v -= R[j] * qdot[mu->coord[j]];
            }
            lmt[i] = d->gl[l];
            vmt[i] = v;
        }
    }
}

/* All outputs without the Jacobian: the networks by groups, the muscle
 * equations in one vectorised loop over the muscles (muscle_point_vector.c),
 * then the sums in muscle order as the scalar path makes them. */
/* The same inputs from the native geometry, one muscle at a time. */
static void native_values_geometry(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x)
{
    int nm = s->L.nmuscle;
    for (int i = 0; i < nm; i++) {
        muscle_geometry g;
        native_geometry(s, d, i, x, 0, &g);
        memcpy(d->R + (size_t)i * MSK_MLP_MAX_IN, g.R, sizeof *g.R * (size_t)s->mus[i].ncm);
        d->point_in[(size_t)MSK_MP_LENGTH * nm + i] = g.l;
        d->point_in[(size_t)MSK_MP_VELOCITY * nm + i] = g.v;
    }
}

static void eval_values(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x, double *out)
{
    const msk_muscle_set_layout *L = &s->L;
    int nm = L->nmuscle;
    if (s->geometry == MSK_GEOMETRY_NATIVE) native_values_geometry(s, d, x);
    else group_geometry(s, d, x);
    /* a, fT, dfT/dt, c_m are consecutive input blocks in both layouts */
    memcpy(d->point_in, x + L->activation, sizeof *x * 4 * (size_t)nm);
    memcpy(d->point_in + (size_t)MSK_MP_LAMBDA * nm, d->lambda, sizeof *x * (size_t)nm);
    for (int i = 0; i < nm; i++) d->point_in[(size_t)MSK_MP_KMASS * nm + i] = d->k_mass;
    muscle_point_values(nm, s->par, d->point_in, d->point_out);
    for (int i = 0; i < nm; i++) {
        const set_muscle *mu = &s->mus[i];
        for (int k = 0; k < MSK_MUSCLE_POINT_NOUT; k++)
            out[L->muscle + i * MSK_MUSCLE_POINT_NOUT + k] = d->point_out[(size_t)k * nm + i];
        out[L->metabolic_rate] += d->point_out[(size_t)MSK_MP_METABOLIC_RATE * nm + i];
        double force = d->point_out[(size_t)MSK_MP_FORCE * nm + i];
        const double *R = d->R + (size_t)i * MSK_MLP_MAX_IN;
        for (int j = 0; j < mu->ncm; j++) out[L->muscle_torque + mu->coord[j]] += R[j] * force;
    }
    joint_torques(s, d, x, out, 0);
}

static void begin_eval(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x, double *out, int need,
                       int scalar)
{
    const msk_muscle_set_layout *L = &s->L;
    double *f = d->all_factors;
    f[0] = f[1] = f[2] = 1.0;
    memcpy(f + 3, x + L->scale, sizeof(double) * 3 * (size_t)(L->nbody - 1));
    update_scaling(s, d, f, need, scalar);
    for (int r = L->muscle_torque; r < L->noutput; r++) out[r] = 0.0;
}

void msk_muscle_set_eval(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x, double *out,
                         double *jac)
{
    const msk_muscle_set_layout *L = &s->L;
    begin_eval(s, d, x, out, jac ? SCALING_DERIVATIVES : SCALING_VALUES, 0);
    if (!jac) {
        eval_values(s, d, x, out);
        return;
    }
    for (int i = 0; i < L->nmuscle; i++) one_muscle(s, d, i, x, out, 1);
    joint_torques(s, d, x, out, 1);
    gather(s, d, jac);
}

void muscle_set_eval_scalar(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x, double *out)
{
    const msk_muscle_set_layout *L = &s->L;
    begin_eval(s, d, x, out, SCALING_DERIVATIVES, 1);
    for (int i = 0; i < L->nmuscle; i++) one_muscle(s, d, i, x, out, 0);
    joint_torques(s, d, x, out, 0);
}
