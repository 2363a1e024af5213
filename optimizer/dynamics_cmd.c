/* dynamics_cmd.c - `optimizer dynamics`: the skeleton (msk/skeleton.h) on the
 * rows of a TSV, for independent checks (dynamics_cmd.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics_cmd.h"
#include "msk/io.h"
#include "msk/osim.h"
#include "msk/skeleton.h"
#include "msk/tsv.h"
#include "table_io.h"

static void input_name(const void *sk, int i, char *buf, size_t size) { msk_skeleton_input_name(sk, i, buf, size); }
static void output_name(const void *sk, int i, char *buf, size_t size) { msk_skeleton_output_name(sk, i, buf, size); }

/* One row into q, qdot, qddot (missing 0) and factors (missing 1). */
static int read_row(const msk_skeleton *sk, const msk_tsv *t, int r, const int *input, double *x,
                    double *factors, msk_error *err)
{
    msk_skeleton_layout L;
    msk_skeleton_get_layout(sk, &L);
    for (int i = 0; i < L.scale; i++) x[i] = 0.0;
    for (int i = 0; i < 3 * L.nbody; i++) factors[i] = 1.0;
    for (int c = 0; c < t->ncol; c++) {
        double v;
        if (msk_tsv_number(t, r, c, &v, err)) return MSK_FAIL;
        if (input[c] < L.scale) {
            x[input[c]] = v;
            continue;
        }
        if (v == 0.0)
            return msk_error_set(err, "%s:%d: column '%s': a scale factor must be non-zero", t->name, t->line[r],
                                 t->header[c]);
        factors[3 + input[c] - L.scale] = v;
    }
    return MSK_OK;
}

typedef struct command_state {
    msk_model *model;
    msk_contact_set *contact;
    msk_skeleton *sk;
    msk_skeleton_data *data;
    msk_tsv *table;
    int *input;
    double *x, *factors, *out, *jac;
    msk_atomic_file *jfile;
} command_state;

static void command_free(command_state *s)
{
    if (s->jfile) msk_atomic_abort(s->jfile);
    free(s->input);
    free(s->x);
    free(s->factors);
    free(s->out);
    free(s->jac);
    msk_tsv_destroy(s->table);
    msk_skeleton_data_destroy(s->data);
    msk_skeleton_destroy(s->sk);
    msk_contact_destroy(s->contact);
    msk_model_destroy(s->model);
}

static int command_setup(const dynamics_command_args *a, command_state *s, msk_error *err)
{
    msk_contact_gait gait;
    msk_shape_rule rule;
    if (msk_contact_gait_parse(a->contact ? a->contact : "none", &gait, err) ||
        msk_shape_rule_parse(a->shape ? a->shape : "scaletool", &rule, err))
        return MSK_FAIL;
    if (!(s->model = msk_osim_read(a->model, err))) return MSK_FAIL;
    if (gait != MSK_CONTACT_NONE && !(s->contact = msk_contact_read(s->model, a->spheres, gait, err)))
        return MSK_FAIL;
    if (!(s->sk = msk_skeleton_create(s->model, rule, s->contact, err))) return MSK_FAIL;
    if (!(s->table = msk_tsv_read(a->input, err))) return MSK_FAIL;
    msk_skeleton_layout L;
    msk_skeleton_get_layout(s->sk, &L);
    s->data = msk_skeleton_data_create(s->sk);
    s->input = calloc((size_t)s->table->ncol + 1, sizeof *s->input);
    s->x = calloc((size_t)L.ninput, sizeof *s->x);
    s->factors = calloc(3 * (size_t)L.nbody, sizeof *s->factors);
    s->out = calloc((size_t)L.noutput, sizeof *s->out);
    if (a->jacobian) s->jac = calloc((size_t)L.noutput * (size_t)L.ninput, sizeof *s->jac);
    if (!s->data || !s->input || !s->x || !s->factors || !s->out || (a->jacobian && !s->jac))
        return msk_error_set(err, "out of memory");
    return table_map_columns(s->table, L.ninput, input_name, s->sk,
                             "<coordinate>, <coordinate>.speed, <coordinate>.acceleration or "
                             "scale.<body>.x|y|z of the model", s->input, err);
}

int dynamics_command(const dynamics_command_args *a, FILE *out, msk_error *err)
{
    command_state s = {0};
    int status = command_setup(a, &s, err);
    FILE *jf = NULL;
    if (status == MSK_OK && a->jacobian && !(s.jfile = table_open_jacobian(a->jacobian, &jf, err))) status = MSK_FAIL;
    msk_skeleton_layout L;
    if (status == MSK_OK) {
        msk_skeleton_get_layout(s.sk, &L);
        table_write_header(out, L.noutput, output_name, s.sk);
    }
    for (int r = 0; status == MSK_OK && r < s.table->nrow; r++) {
        status = read_row(s.sk, s.table, r, s.input, s.x, s.factors, err);
        if (status) break;
        msk_skeleton_eval(s.sk, s.data, s.x + L.q, s.x + L.qdot, s.x + L.qddot, s.factors, s.out, s.jac);
        table_write_row(out, L.noutput, s.out);
        if (jf) table_write_jacobian(jf, r, L.noutput, L.ninput, NULL, NULL, 0, s.jac, output_name, input_name, s.sk);
    }
    if (status == MSK_OK && s.jfile) {
        status = msk_atomic_commit(s.jfile, err);
        s.jfile = NULL;
    }
    command_free(&s);
    return status;
}
