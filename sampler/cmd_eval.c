/* cmd_eval.c - `sampler eval`: reference geometry (muscle-tendon lengths and
 * moment arms) for rows of coordinates and scale factors.
 *
 * Input columns are coordinate names (model units) and scale.<body>.x|y|z; a
 * coordinate not given takes its default, a factor not given is 1. Output:
 * <muscle>.length and <muscle>.moment_arm.<coordinate> for each of the
 * muscle's coordinates (spec 3b), muscles in model order or as listed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/kinematics.h"
#include "msk/model.h"
#include "msk/osim.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "msk/tsv.h"
#include "sampler.h"

typedef struct eval_state {
    msk_model *model;     /* generic, as read */
    msk_tsv *input;
    int *coord_col;       /* ncoord: input column, or -1 for the default */
    int *scale_col;       /* nbody x 3: input column, or -1 for 1 */
    int *muscles;         /* output muscles */
    int nmuscle;
    double *factors;      /* nbody x 3 of the current row */
    double *cached;       /* nbody x 3 the cached scaled model was made with */
    msk_model *scaled;    /* cache: consecutive rows often share factors */
    msk_data *data;
} eval_state;

static void eval_free(eval_state *s)
{
    if (s->data)
        msk_data_destroy(s->data);
    if (s->scaled)
        msk_model_destroy(s->scaled);
    if (s->model)
        msk_model_destroy(s->model);
    msk_tsv_destroy(s->input);
    free(s->coord_col);
    free(s->scale_col);
    free(s->muscles);
    free(s->factors);
    free(s->cached);
}

/* "scale.<body>.<axis>" -> index into factors (body * 3 + axis); the body is
 * everything between the prefix and the last dot, so dotted body names work. */
static int scale_target(const msk_model *m, const msk_tsv *t, const char *col,
                        int *target, msk_error *err)
{
    const char *body = col + strlen("scale.");
    const char *dot = strrchr(body, '.');
    int axis = -1;
    if (dot && dot[1] && !dot[2] && dot[1] >= 'x' && dot[1] <= 'z')
        axis = dot[1] - 'x';
    if (axis < 0)
        return msk_error_set(err, "%s: column '%.200s': expected "
                             "scale.<body>.x, .y or .z", t->name, col);
    char name[256];
    size_t len = (size_t)(dot - body);
    int b = -1;
    if (len < sizeof name) {
        memcpy(name, body, len);
        name[len] = '\0';
        b = msk_model_body(m, name);
    }
    if (b < 0)
        return msk_error_set(err, "%s: column '%.200s': unknown body '%.*s'",
                             t->name, col, (int)(len < 200 ? len : 200), body);
    if (b == 0)
        return msk_error_set(err, "%s: column '%.200s': ground cannot be "
                             "scaled", t->name, col);
    *target = b * 3 + axis;
    return MSK_OK;
}

/* Assigns every input column to a coordinate or a scale factor. */
static int map_columns(eval_state *s, msk_error *err)
{
    const msk_model *m = s->model;
    const msk_tsv *t = s->input;
    for (int j = 0; j < t->ncol; j++) {
        const char *col = t->header[j];
        int k = msk_model_coordinate(m, col);
        int *slot;
        if (k >= 0) {
            slot = &s->coord_col[k];
        } else if (strncmp(col, "scale.", 6) == 0) {
            int target = -1;
            if (scale_target(m, t, col, &target, err))
                return MSK_FAIL;
            slot = &s->scale_col[target];
        } else {
            return msk_error_set(err, "%s: unknown column '%.200s' (not a "
                                 "coordinate of the model, nor "
                                 "scale.<body>.x|y|z)", t->name, col);
        }
        /* The reader refuses repeated names; this guards the mapping too. */
        if (*slot >= 0)
            return msk_error_set(err, "%s: column '%.200s' given twice",
                                 t->name, col);
        *slot = j;
    }
    return MSK_OK;
}

static int add_muscle(eval_state *s, const char *name, msk_error *err)
{
    int i = msk_model_muscle(s->model, name);
    if (i < 0)
        return msk_error_set(err, "--muscles: unknown muscle '%.200s'", name);
    for (int k = 0; k < s->nmuscle; k++)
        if (s->muscles[k] == i)
            return msk_error_set(err, "--muscles: muscle '%.200s' listed twice",
                                 name);
    s->muscles[s->nmuscle++] = i;
    return MSK_OK;
}

/* The muscles to print: all in model order, or a comma-separated list. */
static int select_muscles(eval_state *s, const char *list, msk_error *err)
{
    const msk_model *m = s->model;
    size_t cap = (size_t)m->nmuscle + 1;
    s->muscles = malloc(cap * sizeof *s->muscles);
    if (!s->muscles)
        return msk_error_set(err, "out of memory");
    if (!list) {
        for (int i = 0; i < m->nmuscle; i++)
            s->muscles[s->nmuscle++] = i;
        return MSK_OK;
    }
    char name[256];
    for (const char *p = list;; p++) {
        size_t len = strcspn(p, ",");
        if (len == 0)
            return msk_error_set(err, "--muscles: empty muscle name in '%.200s'",
                                 list);
        if (len >= sizeof name)
            return msk_error_set(err, "--muscles: unknown muscle '%.*s...'",
                                 40, p);
        memcpy(name, p, len);
        name[len] = '\0';
        if (add_muscle(s, name, err))
            return MSK_FAIL;
        p += len;
        if (!*p)
            return MSK_OK;
    }
}

static void print_header(const eval_state *s, FILE *out)
{
    const msk_model *m = s->model;
    for (int k = 0; k < s->nmuscle; k++) {
        const msk_muscle *mu = &m->muscles[s->muscles[k]];
        const char *name = MSK_NAME(m, mu->name);
        fprintf(out, "%s%s.length", k ? "\t" : "", name);
        for (int c = 0; c < mu->ncoord; c++)
            fprintf(out, "\t%s.moment_arm.%s", name,
                    MSK_NAME(m, m->coords[m->muscle_coords[mu->coord_adr + c]].name));
    }
    fputc('\n', out);
}

/* Factors and coordinates of input row r into s->factors and s->data->q. */
static int read_row(eval_state *s, int r, msk_error *err)
{
    const msk_model *m = s->model;
    const msk_tsv *t = s->input;
    for (int i = 0; i < m->nbody * 3; i++) {
        s->factors[i] = 1.0;
        if (s->scale_col[i] < 0)
            continue;
        if (msk_tsv_number(t, r, s->scale_col[i], &s->factors[i], err))
            return MSK_FAIL;
        if (!(s->factors[i] > 0))
            return msk_error_set(err, "%s:%d: column '%.200s': scale factor "
                                 "must be positive", t->name, t->line[r],
                                 t->header[s->scale_col[i]]);
    }
    msk_data_default_pose(m, s->data);
    for (int k = 0; k < m->ncoord; k++)
        if (s->coord_col[k] >= 0 &&
            msk_tsv_number(t, r, s->coord_col[k], &s->data->q[k], err))
            return MSK_FAIL;
    return MSK_OK;
}

/* The scaled model for the current factors, rebuilt only when they change. */
static const msk_model *scaled_model(eval_state *s, int r, msk_error *err)
{
    size_t n = (size_t)s->model->nbody * 3;
    if (s->scaled) {
        size_t i = 0;
        while (i < n && s->factors[i] == s->cached[i])
            i++;
        if (i == n)
            return s->scaled;
        msk_model_destroy(s->scaled);
        s->scaled = NULL;
    }
    s->scaled = msk_scale(s->model, s->factors, 0, err);
    if (!s->scaled) {
        msk_error_prefix(err, "%s:%d: ", s->input->name, s->input->line[r]);
        return NULL;
    }
    memcpy(s->cached, s->factors, n * sizeof *s->cached);
    return s->scaled;
}

static int print_row(const eval_state *s, int r, FILE *out, msk_error *err)
{
    const msk_model *m = s->model;
    const msk_data *d = s->data;
    for (int k = 0; k < s->nmuscle; k++) {
        const msk_muscle *mu = &m->muscles[s->muscles[k]];
        /* A NaN here would be a bug upstream; refuse to print it as data. */
        int finite = isfinite(d->length[s->muscles[k]]);
        for (int c = 0; c < mu->ncoord; c++)
            finite = finite && isfinite(d->moment_arm[mu->coord_adr + c]);
        if (!finite)
            return msk_error_set(err, "%s:%d: muscle '%s': geometry is not "
                                 "finite", s->input->name, s->input->line[r],
                                 MSK_NAME(m, mu->name));
        fprintf(out, "%s%.17g", k ? "\t" : "", d->length[s->muscles[k]]);
        for (int c = 0; c < mu->ncoord; c++)
            fprintf(out, "\t%.17g", d->moment_arm[mu->coord_adr + c]);
    }
    fputc('\n', out);
    return MSK_OK;
}

static int setup(eval_state *s, const char *model_path, const char *generic_path, const char *plan_path,
                 const char *input_path, const char *muscles, msk_error *err)
{
    s->model = sampler_read_model(model_path, generic_path, plan_path, err);
    if (!s->model)
        return MSK_FAIL;
    s->input = msk_tsv_read(input_path, err);
    if (!s->input)
        return MSK_FAIL;
    const msk_model *m = s->model;
    size_t nf = (size_t)m->nbody * 3;
    s->coord_col = malloc(((size_t)m->ncoord + 1) * sizeof *s->coord_col);
    s->scale_col = malloc(nf * sizeof *s->scale_col);
    s->factors = malloc(nf * sizeof *s->factors);
    s->cached = malloc(nf * sizeof *s->cached);
    /* One msk_data serves every scaled model: its size depends only on
       counts, which scaling does not change. */
    s->data = msk_data_create(m);
    if (!s->coord_col || !s->scale_col || !s->factors || !s->cached || !s->data)
        return msk_error_set(err, "out of memory");
    for (int k = 0; k < m->ncoord; k++)
        s->coord_col[k] = -1;
    for (size_t i = 0; i < nf; i++)
        s->scale_col[i] = -1;
    if (map_columns(s, err))
        return MSK_FAIL;
    return select_muscles(s, muscles, err);
}

int sampler_eval(const char *model_path, const char *generic_path, const char *plan_path,
                 const char *input_path, const char *muscles, FILE *out,
                 msk_error *err)
{
    eval_state s = {0};
    int status = setup(&s, model_path, generic_path, plan_path, input_path, muscles, err);
    if (status == MSK_OK)
        print_header(&s, out);
    for (int r = 0; status == MSK_OK && r < s.input->nrow; r++) {
        const msk_model *scaled;
        if (read_row(&s, r, err) || !(scaled = scaled_model(&s, r, err))) {
            status = MSK_FAIL;
            break;
        }
        msk_geometry(scaled, s.data);
        status = print_row(&s, r, out, err);
    }
    eval_free(&s);
    return status;
}
