/* cmd_eval.c - `sampler eval`: reference geometry (muscle-tendon lengths and
 * moment arms) for rows of coordinates and scale factors.
 *
 * Input columns are coordinate names (model units) and scale.<body>.x|y|z; a
 * coordinate not given takes its default, a factor not given is 1. Output:
 * <muscle>.length and <muscle>.moment_arm.<coordinate> for each of the
 * muscle's coordinates (spec 3b), muscles in model order or as listed; the
 * list may name path forces too (PathActuator, PathSpring, ...), whose
 * columns are the same.
 *
 * --derivatives (issue 16): every muscle's geometry from msk_native_geometry
 * on the model as read, its factors the row's (no scaled copy), with its
 * exact derivatives after each muscle's columns:
 *   <muscle>.length.d.scale.<body>.<axis>                    dl/df
 *   <muscle>.moment_arm.<c>.d.<coordinate>                   dR_c/dq
 *   <muscle>.moment_arm.<c>.d.scale.<body>.<axis>            dR_c/df
 * (the muscle's coordinates and bodies, model order; moment arms -dl/dq). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/kinematics.h"
#include "msk/model.h"
#include "msk/native_geometry.h"
#include "msk/osim.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "msk/tsv.h"
#include "sampler.h"

/* One output path: a muscle (its geometry in msk_data) or a path force
 * (computed per row). */
typedef struct eval_path {
    int index;            /* in m->muscles or m->path_forces */
    int is_path_force;
} eval_path;

typedef struct eval_state {
    msk_model *model;     /* generic, as read */
    msk_tsv *input;
    int *coord_col;       /* ncoord: input column, or -1 for the default */
    int *scale_col;       /* nbody x 3: input column, or -1 for 1 */
    eval_path *paths;     /* output muscles and path forces */
    int npath;
    double *arms;         /* ncoord: a path force's moment arms */
    double *factors;      /* nbody x 3 of the current row */
    double *cached;       /* nbody x 3 the cached scaled model was made with */
    msk_model *scaled;    /* cache: consecutive rows often share factors */
    msk_data *data;
    int derivative;       /* moment arms as -dl/dq, not as OpenSim reports them */
    msk_native_geometry *native; /* --derivatives: the geometry and its derivatives */
    double *dl_df, *dR_dq, *dR_df; /* one muscle's derivatives (native.h limits) */
} eval_state;

static void eval_free(eval_state *s)
{
    msk_native_geometry_destroy(s->native);
    free(s->dl_df);
    free(s->dR_dq);
    free(s->dR_df);
    if (s->data)
        msk_data_destroy(s->data);
    if (s->scaled)
        msk_model_destroy(s->scaled);
    if (s->model)
        msk_model_destroy(s->model);
    msk_tsv_destroy(s->input);
    free(s->coord_col);
    free(s->scale_col);
    free(s->paths);
    free(s->arms);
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

static const msk_path *path_of(const msk_model *m, eval_path p)
{
    return p.is_path_force ? &m->path_forces[p.index].path
                           : &m->muscles[p.index].path;
}

/* The path's coordinates: its range of the coordinate list of its kind. */
static const int *coords_of(const msk_model *m, eval_path p)
{
    const int *list = p.is_path_force ? m->path_force_coords : m->muscle_coords;
    return list + path_of(m, p)->coord_adr;
}

static const char *name_of(const msk_model *m, eval_path p)
{
    return MSK_NAME(m, p.is_path_force ? m->path_forces[p.index].name
                                       : m->muscles[p.index].name);
}

/* Names are unique across muscles and path forces (the reader checks). */
static int add_path(eval_state *s, const char *name, msk_error *err)
{
    eval_path p = {msk_model_muscle(s->model, name), 0};
    if (p.index < 0)
        p = (eval_path){msk_model_path_force(s->model, name), 1};
    if (p.index < 0)
        return msk_error_set(err, "--muscles: unknown muscle or path force "
                             "'%.200s'", name);
    for (int k = 0; k < s->npath; k++)
        if (s->paths[k].index == p.index &&
            s->paths[k].is_path_force == p.is_path_force)
            return msk_error_set(err, "--muscles: '%.200s' listed twice",
                                 name);
    s->paths[s->npath++] = p;
    return MSK_OK;
}

/* What to print: all muscles in model order (path forces only when listed),
 * or a comma-separated list. */
static int select_paths(eval_state *s, const char *list, msk_error *err)
{
    const msk_model *m = s->model;
    size_t cap = (size_t)m->nmuscle + (size_t)m->npath_force + 1;
    s->paths = malloc(cap * sizeof *s->paths);
    if (!s->paths)
        return msk_error_set(err, "out of memory");
    if (!list) {
        for (int i = 0; i < m->nmuscle; i++)
            s->paths[s->npath++] = (eval_path){i, 0};
        return MSK_OK;
    }
    char name[256];
    for (const char *p = list;; p++) {
        size_t len = strcspn(p, ",");
        if (len == 0)
            return msk_error_set(err, "--muscles: empty muscle name in '%.200s'",
                                 list);
        if (len >= sizeof name)
            return msk_error_set(err, "--muscles: unknown muscle or path "
                                 "force '%.*s...'", 40, p);
        memcpy(name, p, len);
        name[len] = '\0';
        if (add_path(s, name, err))
            return MSK_FAIL;
        p += len;
        if (!*p)
            return MSK_OK;
    }
}

/* "\t<prefix>.d.scale.<body>.<axis>" for each factor of the path's bodies. */
static void print_factor_columns(const msk_model *m, const msk_path *path, const char *prefix,
                                 const char *prefix2, FILE *out)
{
    for (int b = 0; b < path->nbody; b++)
        for (int e = 0; e < 3; e++)
            fprintf(out, "\t%s%s.d.scale.%s.%c", prefix, prefix2,
                    MSK_NAME(m, m->bodies[m->muscle_bodies[path->body_adr + b]].name), "xyz"[e]);
}

/* --derivatives: dl/df, dR/dq, dR/df column names of one muscle. */
static void print_derivative_header(const msk_model *m, const msk_path *path, const int *coords,
                                    const char *name, FILE *out)
{
    print_factor_columns(m, path, name, ".length", out);
    for (int c = 0; c < path->ncoord; c++) {
        const char *cn = MSK_NAME(m, m->coords[coords[c]].name);
        for (int k = 0; k < path->ncoord; k++)
            fprintf(out, "\t%s.moment_arm.%s.d.%s", name, cn, MSK_NAME(m, m->coords[coords[k]].name));
        char arm[512];
        snprintf(arm, sizeof arm, ".moment_arm.%s", cn);
        print_factor_columns(m, path, name, arm, out);
    }
}

static void print_header(const eval_state *s, FILE *out)
{
    const msk_model *m = s->model;
    for (int k = 0; k < s->npath; k++) {
        const msk_path *path = path_of(m, s->paths[k]);
        const int *coords = coords_of(m, s->paths[k]);
        const char *name = name_of(m, s->paths[k]);
        fprintf(out, "%s%s.length", k ? "\t" : "", name);
        for (int c = 0; c < path->ncoord; c++)
            fprintf(out, "\t%s.moment_arm.%s", name,
                    MSK_NAME(m, m->coords[coords[c]].name));
        if (s->native)
            print_derivative_header(m, path, coords, name, out);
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

/* After msk_geometry on `scaled`: muscles' values are in s->data, path
 * forces' are computed here (their coordinate lists are the generic model's,
 * whose coordinate indices the scaled model shares). */
static int print_row(eval_state *s, const msk_model *scaled, int r, FILE *out,
                     msk_error *err)
{
    const msk_model *m = s->model;
    msk_data *d = s->data;
    for (int k = 0; k < s->npath; k++) {
        eval_path p = s->paths[k];
        const msk_path *path = path_of(m, p);
        double length;
        const double *arms;
        if (p.is_path_force) {
            length = msk_path_force_length(scaled, d, p.index, path->ncoord,
                                           coords_of(m, p), s->arms);
            arms = s->arms;
        } else {
            length = d->length[p.index];
            arms = d->moment_arm + path->coord_adr;
            if (!s->derivative) { /* OpenSim's convention: differs for Ball and Free rotations only */
                memcpy(s->arms, arms, sizeof *s->arms * (size_t)path->ncoord);
                msk_path_opensim_moment_arms(scaled, d, p.index, path->ncoord, coords_of(m, p), s->arms);
                arms = s->arms;
            }
        }
        /* A NaN here would be a bug upstream; refuse to print it as data. */
        int finite = isfinite(length);
        for (int c = 0; c < path->ncoord; c++)
            finite = finite && isfinite(arms[c]);
        if (!finite)
            return msk_error_set(err, "%s:%d: %s '%s': geometry is not "
                                 "finite", s->input->name, s->input->line[r],
                                 p.is_path_force ? "path force" : "muscle",
                                 name_of(m, p));
        fprintf(out, "%s%.17g", k ? "\t" : "", length);
        for (int c = 0; c < path->ncoord; c++)
            fprintf(out, "\t%.17g", arms[c]);
    }
    fputc('\n', out);
    return MSK_OK;
}

static void print_values(const double *v, int n, FILE *out)
{
    for (int i = 0; i < n; i++)
        fprintf(out, "\t%.17g", v[i]);
}

/* --derivatives: one evaluation per muscle on the model as read, at the
 * row's factors and pose (msk_native_geometry applies the couplers). */
static int print_native_row(eval_state *s, int r, FILE *out, msk_error *err)
{
    const msk_model *m = s->model;
    double arms[MSK_NATIVE_MAX_COORD];
    for (int k = 0; k < s->npath; k++) {
        int i = s->paths[k].index, nc, nf;
        msk_native_geometry_sizes(s->native, i, &nc, &nf);
        double l = msk_native_geometry_eval(s->native, i, s->factors, s->data->q, arms, s->dl_df, s->dR_dq,
                                            s->dR_df);
        int finite = isfinite(l);
        for (int j = 0; j < nc * nc; j++)
            finite = finite && isfinite(s->dR_dq[j]);
        for (int j = 0; j < nc * nf; j++)
            finite = finite && isfinite(s->dR_df[j]);
        if (!finite)
            return msk_error_set(err, "%s:%d: muscle '%s': geometry is not finite", s->input->name,
                                 s->input->line[r], name_of(m, s->paths[k]));
        fprintf(out, "%s%.17g", k ? "\t" : "", l);
        print_values(arms, nc, out);
        print_values(s->dl_df, nf, out);
        for (int c = 0; c < nc; c++) {
            print_values(s->dR_dq + c * nc, nc, out);
            print_values(s->dR_df + c * nf, nf, out);
        }
    }
    fputc('\n', out);
    return MSK_OK;
}

/* --derivatives: muscles only (the native geometry is per muscle), moment
 * arms as -dl/dq (the derivatives' convention). */
static int setup_native(eval_state *s, msk_error *err)
{
    for (int k = 0; k < s->npath; k++)
        if (s->paths[k].is_path_force)
            return msk_error_set(err, "--derivatives: '%.200s' is a path force (derivatives are for muscles only)",
                                 name_of(s->model, s->paths[k]));
    s->native = msk_native_geometry_create(s->model, err);
    if (!s->native)
        return MSK_FAIL;
    s->dl_df = malloc(sizeof *s->dl_df * MSK_NATIVE_MAX_DIR);
    s->dR_dq = malloc(sizeof *s->dR_dq * MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_COORD);
    s->dR_df = malloc(sizeof *s->dR_df * MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_DIR);
    if (!s->dl_df || !s->dR_dq || !s->dR_df)
        return msk_error_set(err, "out of memory");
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
    s->arms = malloc(((size_t)m->ncoord + 1) * sizeof *s->arms);
    /* One msk_data serves every scaled model: its size depends only on
       counts, which scaling does not change. */
    s->data = msk_data_create(m);
    if (!s->coord_col || !s->scale_col || !s->factors || !s->cached ||
        !s->arms || !s->data)
        return msk_error_set(err, "out of memory");
    for (int k = 0; k < m->ncoord; k++)
        s->coord_col[k] = -1;
    for (size_t i = 0; i < nf; i++)
        s->scale_col[i] = -1;
    if (map_columns(s, err))
        return MSK_FAIL;
    return select_paths(s, muscles, err);
}

int sampler_eval(const char *model_path, const char *generic_path, const char *plan_path,
                 const char *input_path, const char *muscles, int derivative, int derivatives, FILE *out,
                 msk_error *err)
{
    eval_state s = {0};
    s.derivative = derivative;
    int status = setup(&s, model_path, generic_path, plan_path, input_path, muscles, err);
    if (status == MSK_OK && derivatives)
        status = setup_native(&s, err);
    if (status == MSK_OK)
        print_header(&s, out);
    for (int r = 0; status == MSK_OK && s.native && r < s.input->nrow; r++)
        status = read_row(&s, r, err) ? MSK_FAIL : print_native_row(&s, r, out, err);
    for (int r = 0; status == MSK_OK && !s.native && r < s.input->nrow; r++) {
        const msk_model *scaled;
        if (read_row(&s, r, err) || !(scaled = scaled_model(&s, r, err))) {
            status = MSK_FAIL;
            break;
        }
        msk_geometry(scaled, s.data);
        status = print_row(&s, scaled, r, out, err);
    }
    eval_free(&s);
    return status;
}
