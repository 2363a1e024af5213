/* muscles_cmd.c - `optimizer muscles`: the muscle set (msk/muscles.h) on the
 * rows of a TSV (muscles_cmd.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "msk/io.h"
#include "msk/muscle.h"
#include "msk/muscles.h"
#include "msk/osim.h"
#include "msk/tsv.h"
#include "muscles_cmd.h"
#include "table_io.h"

static void input_name(const void *s, int i, char *buf, size_t size) { msk_muscle_set_input_name(s, i, buf, size); }
static void output_name(const void *s, int i, char *buf, size_t size) { msk_muscle_set_output_name(s, i, buf, size); }

typedef struct command_state {
    msk_model *model;
    cap_networks nets;
    int have_nets;
    double *sigma, *slow_twitch;
    msk_passive_limit *limits;
    msk_muscle_set *set;
    msk_muscle_set_data *data;
    msk_tsv *table;
    int *input;
    double *x, *out, *jac, *factors, *netx;
    msk_atomic_file *jfile;
} command_state;

static void command_free(command_state *s)
{
    if (s->jfile) msk_atomic_abort(s->jfile);
    free(s->input);
    free(s->x);
    free(s->out);
    free(s->jac);
    free(s->factors);
    free(s->netx);
    free(s->sigma);
    free(s->slow_twitch);
    free(s->limits);
    msk_tsv_destroy(s->table);
    msk_muscle_set_data_destroy(s->data);
    msk_muscle_set_destroy(s->set);
    if (s->have_nets) cap_networks_free(&s->nets);
    msk_model_destroy(s->model);
}

static int parse_gait(const char *name, msk_gait *gait, msk_error *err)
{
    if (!name || !strcmp(name, "sprint")) *gait = MSK_GAIT_SPRINT;
    else if (!strcmp(name, "running")) *gait = MSK_GAIT_MARATHON;
    else return msk_error_set(err, "unknown gait '%s' (sprint or running)", name);
    return MSK_OK;
}

/* Every muscle needs a vetted network: the set has no other geometry. */
static int check_networks(const command_state *s, msk_error *err)
{
    for (int i = 0; i < s->model->nmuscle; i++)
        if (!s->nets.net[i])
            return msk_error_set(err, "muscle %s has no vetted network (%s)", MSK_NAME(s->model, s->model->muscles[i].name),
                                 s->nets.reason[i]);
    return MSK_OK;
}

static int command_setup(const muscles_command_args *a, command_state *s, msk_error *err)
{
    msk_gait gait = MSK_GAIT_SPRINT;
    if (parse_gait(a->gait, &gait, err)) return MSK_FAIL;
    if (!(s->model = msk_osim_read(a->model, err))) return MSK_FAIL;
    const msk_model *m = s->model;
    if (cap_networks_load(&s->nets, m, a->model, a->weights, err)) return MSK_FAIL;
    s->have_nets = 1;
    s->nets.allow_extrapolation = a->allow_extrapolation;
    if (check_networks(s, err)) return MSK_FAIL;
    s->sigma = calloc((size_t)m->nmuscle + 1, sizeof *s->sigma);
    s->slow_twitch = calloc((size_t)m->nmuscle + 1, sizeof *s->slow_twitch);
    s->limits = calloc((size_t)m->ncoord + 1, sizeof *s->limits);
    if (!s->sigma || !s->slow_twitch || !s->limits) return msk_error_set(err, "out of memory");
    if (msk_muscle_read_parameters(a->muscle_parameters, m, s->sigma, s->slow_twitch, NULL, err) ||
        msk_passive_read_limits(a->joint_limits, m, s->limits, err))
        return MSK_FAIL;
    msk_muscle_set_config c = {m, (const msk_mlp *const *)s->nets.net, (const int *const *)s->nets.source,
                               s->sigma, s->slow_twitch, s->limits, gait, MSK_GEOMETRY_NETWORKS};
    if (!(s->set = msk_muscle_set_create(&c, err))) return MSK_FAIL;
    if (!(s->table = msk_tsv_read(a->input, err))) return MSK_FAIL;
    msk_muscle_set_layout L;
    msk_muscle_set_get_layout(s->set, &L);
    s->data = msk_muscle_set_data_create(s->set);
    s->input = calloc((size_t)s->table->ncol + 1, sizeof *s->input);
    s->x = calloc((size_t)L.ninput, sizeof *s->x);
    s->out = calloc((size_t)L.noutput, sizeof *s->out);
    s->factors = calloc(3 * (size_t)L.nbody, sizeof *s->factors);
    s->netx = calloc(MSK_MLP_MAX_IN, sizeof *s->netx);
    if (a->jacobian) s->jac = calloc((size_t)L.nnz + 1, sizeof *s->jac);
    if (!s->data || !s->input || !s->x || !s->out || !s->factors || !s->netx || (a->jacobian && !s->jac))
        return msk_error_set(err, "out of memory");
    return table_map_columns(s->table, L.ninput, input_name, s->set,
                             "<coordinate>, <coordinate>.speed, scale.<body>.x|y|z, <muscle>.activation, "
                             "<muscle>.tendon_force, <muscle>.tendon_force_rate or <muscle>.volume_factor",
                             s->input, err);
}

/* Defaults of absent columns: coordinates and speeds 0, factors 1, the
 * spec's initial guess a = fT = 0.1 (section 6.7), dfT/dt 0, c_m 1. */
static void row_defaults(const msk_muscle_set_layout *L, double *x)
{
    for (int i = 0; i < L->ninput; i++) x[i] = 0.0;
    for (int i = 0; i < 3 * (L->nbody - 1); i++) x[L->scale + i] = 1.0;
    for (int i = 0; i < L->nmuscle; i++) {
        x[L->activation + i] = 0.1;
        x[L->tendon_force + i] = 0.1;
        x[L->volume + i] = 1.0;
    }
}

/* Values the equations cannot take: activation outside [0, 1], tendon force
 * at or below -0.25 (the tendon curve's asymptote), zero factors, a
 * non-positive volume factor. */
static int check_value(const msk_muscle_set_layout *L, const msk_tsv *t, int r, int c, int i, double v, msk_error *err)
{
    const char *why = NULL;
    if (i >= L->activation && i < L->tendon_force && !(v >= 0.0 && v <= 1.0)) why = "an activation must be in [0, 1]";
    else if (i >= L->tendon_force && i < L->tendon_force_rate && !(v > -0.25))
        why = "a normalised tendon force must exceed -0.25";
    else if (i >= L->volume && !(v > 0.0)) why = "a volume factor must be positive";
    else if (i >= L->scale && i < L->activation && v == 0.0) why = "a scale factor must be non-zero";
    if (!why) return MSK_OK;
    return msk_error_set(err, "%s:%d: column '%s': %g: %s", t->name, t->line[r], t->header[c], v, why);
}

static int read_row(command_state *s, int r, msk_error *err)
{
    msk_muscle_set_layout L;
    msk_muscle_set_get_layout(s->set, &L);
    row_defaults(&L, s->x);
    for (int c = 0; c < s->table->ncol; c++) {
        double v;
        if (msk_tsv_number(s->table, r, c, &v, err) || check_value(&L, s->table, r, c, s->input[c], v, err))
            return MSK_FAIL;
        s->x[s->input[c]] = v;
    }
    /* the networks' training domains (cap_network_inputs names what is outside) */
    s->factors[0] = s->factors[1] = s->factors[2] = 1.0;
    memcpy(s->factors + 3, s->x + L.scale, sizeof(double) * 3 * (size_t)(L.nbody - 1));
    char what[64];
    snprintf(what, sizeof what, "%s:%d", s->table->name, s->table->line[r]);
    for (int i = 0; i < L.nmuscle; i++)
        if (cap_network_inputs(&s->nets, i, s->factors, s->x + L.q, s->netx, what, err)) return MSK_FAIL;
    return MSK_OK;
}

int muscles_command(const muscles_command_args *a, FILE *out, msk_error *err)
{
    command_state s = {0};
    int status = command_setup(a, &s, err);
    FILE *jf = NULL;
    if (status == MSK_OK && a->jacobian && !(s.jfile = table_open_jacobian(a->jacobian, &jf, err))) status = MSK_FAIL;
    msk_muscle_set_layout L;
    if (status == MSK_OK) {
        msk_muscle_set_get_layout(s.set, &L);
        table_write_header(out, L.noutput, output_name, s.set);
    }
    for (int r = 0; status == MSK_OK && r < s.table->nrow; r++) {
        if ((status = read_row(&s, r, err))) break;
        msk_muscle_set_eval(s.set, s.data, s.x, s.out, s.jac);
        table_write_row(out, L.noutput, s.out);
        if (jf)
            table_write_jacobian(jf, r, L.noutput, L.ninput, msk_muscle_set_pattern_rows(s.set),
                                 msk_muscle_set_pattern_cols(s.set), L.nnz, s.jac, output_name, input_name, s.set);
    }
    if (status == MSK_OK && s.jfile) {
        status = msk_atomic_commit(s.jfile, err);
        s.jfile = NULL;
    }
    if (status == MSK_OK && *s.nets.nextrapolated)
        fprintf(stderr, "optimizer muscles: warning: %ld network evaluations outside their training domain "
                        "(--allow-extrapolation)\n", *s.nets.nextrapolated);
    command_free(&s);
    return status;
}
