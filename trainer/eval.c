/* eval.c - `trainer eval`: the networks' muscle-tendon lengths and moment
 * arms for rows of coordinates and scale factors, in the format of
 * `sampler eval`.
 *
 * Networks: DIR/<muscle>.h5 for each listed muscle, or every *.h5 file of
 * DIR, in the order of DIR/training.tsv and then by name. Every file must
 * load (msk_weights_load) and hold the muscle its name says.
 *
 * Input columns: coordinates that are inputs of at least one selected
 * network, and scale.<body>.x|y|z (any body: factors of bodies no network
 * uses are ignored); any other column is an error. A coordinate not given
 * takes the model's default value, recorded with each network, a factor not
 * given is 1. Output: <muscle>.length and
 * <muscle>.moment_arm.<coordinate> (R = -dl/dq of the network) for each
 * network, with 17 significant digits.
 *
 * Every row is checked against each network's training domain (the range
 * each input was sampled from): rows outside are still evaluated, counted
 * and reported on stderr with the worst input; with strict that is an
 * error (exit 1, after the output). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "msk/mlp.h"
#include "msk/tsv.h"
#include "msk/weights.h"
#include "trainer.h"

typedef struct network {
    char *name;              /* muscle                                     */
    msk_mlp *net;
    msk_weights_meta *meta;
    int *col;                /* nin: input column, or -1 for the default   */
} network;

typedef struct eval_state {
    network *nets;
    int nnet, cap;
    msk_tsv *input;
    /* inputs outside a network's training domain */
    int rows_outside;        /* rows with at least one                     */
    double worst_rel;        /* the worst: how far outside / domain width  */
    int worst_row, worst_net, worst_input;
    double worst_value;
} eval_state;

static void eval_free(eval_state *s)
{
    for (int k = 0; k < s->nnet; k++) {
        free(s->nets[k].name);
        msk_mlp_destroy(s->nets[k].net);
        free(s->nets[k].meta);
        free(s->nets[k].col);
    }
    free(s->nets);
    msk_tsv_destroy(s->input);
}

/* ---- which networks --------------------------------------------------- */
static int find_net(const eval_state *s, const char *name)
{
    for (int k = 0; k < s->nnet; k++)
        if (strcmp(s->nets[k].name, name) == 0) return k;
    return -1;
}

static int add_name(eval_state *s, const char *name, size_t len, msk_error *err)
{
    if (s->nnet == s->cap) {
        int cap = s->cap ? 2 * s->cap : 16;
        network *n = realloc(s->nets, sizeof *n * (size_t)cap);
        if (!n) return msk_error_set(err, "out of memory");
        s->nets = n;
        s->cap = cap;
    }
    network *n = &s->nets[s->nnet];
    memset(n, 0, sizeof *n);
    if (!(n->name = malloc(len + 1))) return msk_error_set(err, "out of memory");
    memcpy(n->name, name, len);
    n->name[len] = '\0';
    s->nnet++;
    return MSK_OK;
}

static int list_muscles(eval_state *s, const char *list, msk_error *err)
{
    for (const char *p = list;; p++) {
        size_t len = strcspn(p, ",");
        if (len == 0) return msk_error_set(err, "--muscles: empty muscle name in '%.200s'", list);
        if (len >= MSK_WEIGHTS_NAME_MAX || memchr(p, '/', len))
            return msk_error_set(err, "--muscles: bad muscle name '%.*s'", (int)(len < 60 ? len : 60), p);
        if (add_name(s, p, len, err)) return MSK_FAIL;
        for (int k = 0; k + 1 < s->nnet; k++)
            if (strcmp(s->nets[k].name, s->nets[s->nnet - 1].name) == 0)
                return msk_error_set(err, "--muscles: muscle '%s' listed twice", s->nets[k].name);
        p += len;
        if (!*p) return MSK_OK;
    }
}

static int by_name(const void *a, const void *b)
{
    return strcmp(((const network *)a)->name, ((const network *)b)->name);
}

/* Puts the muscles of DIR/training.tsv first, in its order. */
static int training_order(eval_state *s, const char *dir, msk_error *err)
{
    size_t n = strlen(dir) + sizeof "/training.tsv";
    char *path = malloc(n);
    if (!path) return msk_error_set(err, "out of memory");
    snprintf(path, n, "%s%straining.tsv", dir, dir[strlen(dir) - 1] == '/' ? "" : "/");
    struct stat st;
    if (stat(path, &st) != 0) {
        free(path);
        return MSK_OK;
    }
    msk_tsv *t = msk_tsv_read(path, err);
    int col = t ? msk_tsv_column(t, "muscle") : -1, status = MSK_OK;
    if (!t) status = MSK_FAIL;
    else if (col < 0) status = msk_error_set(err, "%s: no column 'muscle'", path);
    int next = 0;
    for (int r = 0; !status && r < t->nrow; r++) {
        int k = find_net(s, t->cells[(size_t)r * t->ncol + col]);
        if (k < next) continue; /* absent, or listed twice */
        network tmp = s->nets[k];
        memmove(s->nets + next + 1, s->nets + next, sizeof *s->nets * (size_t)(k - next));
        s->nets[next++] = tmp;
    }
    msk_tsv_destroy(t);
    free(path);
    return status;
}

/* Every *.h5 of dir: training.tsv order, then by name. */
static int directory_muscles(eval_state *s, const char *dir, msk_error *err)
{
    DIR *d = opendir(dir);
    if (!d) return msk_error_set(err, "%s: cannot open directory", dir);
    struct dirent *e;
    int status = MSK_OK;
    while (!status && (e = readdir(d))) {
        size_t len = strlen(e->d_name);
        if (e->d_name[0] == '.' || len <= 3 || strcmp(e->d_name + len - 3, ".h5") != 0) continue;
        status = add_name(s, e->d_name, len - 3, err);
    }
    closedir(d);
    if (status) return status;
    if (s->nnet == 0) return msk_error_set(err, "%s: no networks (*.h5 files)", dir);
    qsort(s->nets, (size_t)s->nnet, sizeof *s->nets, by_name);
    return training_order(s, dir, err);
}

static int load_networks(eval_state *s, const char *dir, msk_error *err)
{
    for (int k = 0; k < s->nnet; k++) {
        network *n = &s->nets[k];
        char *path = trainer_weights_path(dir, n->name);
        n->meta = malloc(sizeof *n->meta);
        if (!path || !n->meta) {
            free(path);
            return msk_error_set(err, "out of memory");
        }
        n->net = msk_weights_load(path, n->meta, err);
        int status = MSK_OK;
        if (!n->net) status = MSK_FAIL;
        else if (strcmp(n->meta->muscle, n->name) != 0)
            status = msk_error_set(err, "%s: holds the network of muscle '%s'", path, n->meta->muscle);
        else if (n->meta->nin != n->net->nin || n->meta->ncoord != n->net->ncoord)
            status = msk_error_set(err, "%s: metadata and network disagree on the inputs", path);
        free(path);
        if (status) return status;
        if (!(n->col = malloc(sizeof *n->col * (size_t)n->net->nin))) return msk_error_set(err, "out of memory");
    }
    return MSK_OK;
}

/* ---- input columns ------------------------------------------------------ */
static int is_coordinate(const eval_state *s, const char *col)
{
    for (int k = 0; k < s->nnet; k++) {
        const msk_weights_meta *m = s->nets[k].meta;
        for (int i = m->nin - m->ncoord; i < m->nin; i++)
            if (strcmp(m->in_names[i], col) == 0) return 1;
    }
    return 0;
}

static int is_scale_column(const char *col)
{
    if (strncmp(col, "scale.", 6) != 0) return 0;
    const char *dot = strrchr(col + 6, '.');
    return dot && dot > col + 6 && dot[1] >= 'x' && dot[1] <= 'z' && !dot[2];
}

static int map_columns(eval_state *s, msk_error *err)
{
    const msk_tsv *t = s->input;
    for (int j = 0; j < t->ncol; j++) {
        const char *col = t->header[j];
        if (strncmp(col, "scale.", 6) == 0) {
            if (!is_scale_column(col))
                return msk_error_set(err, "%s: column '%.200s': expected scale.<body>.x, .y or .z", t->name, col);
        } else if (!is_coordinate(s, col)) {
            return msk_error_set(err, "%s: unknown column '%.200s' (not a coordinate of the selected networks, "
                                 "nor scale.<body>.x|y|z)", t->name, col);
        }
    }
    for (int k = 0; k < s->nnet; k++) {
        network *n = &s->nets[k];
        for (int i = 0; i < n->net->nin; i++) n->col[i] = msk_tsv_column(t, n->meta->in_names[i]);
    }
    return MSK_OK;
}

/* ---- output --------------------------------------------------------------- */
static void print_header(const eval_state *s, FILE *out)
{
    for (int k = 0; k < s->nnet; k++) {
        const msk_weights_meta *m = s->nets[k].meta;
        fprintf(out, "%s%s.length", k ? "\t" : "", m->muscle);
        for (int c = 0; c < m->ncoord; c++)
            fprintf(out, "\t%s.moment_arm.%s", m->muscle, m->in_names[m->nin - m->ncoord + c]);
    }
    fputc('\n', out);
}

static int check_factors(const msk_tsv *t, int r, msk_error *err)
{
    for (int j = 0; j < t->ncol; j++) {
        if (strncmp(t->header[j], "scale.", 6) != 0) continue;
        double v;
        if (msk_tsv_number(t, r, j, &v, err)) return MSK_FAIL;
        if (!(v > 0))
            return msk_error_set(err, "%s:%d: column '%.200s': scale factor must be positive", t->name,
                                 t->line[r], t->header[j]);
    }
    return MSK_OK;
}

/* Counts a network input vector outside its training domain. */
static int note_domain(eval_state *s, int r, int k, const double *x)
{
    const msk_weights_meta *m = s->nets[k].meta;
    int worst;
    double by;
    if (!msk_weights_outside(m, x, &worst, &by)) return 0;
    double width = m->domain_hi[worst] - m->domain_lo[worst];
    double rel = by / (width > 0 ? width : 1.0);
    if (s->worst_net < 0 || rel > s->worst_rel) {
        s->worst_rel = rel;
        s->worst_row = r;
        s->worst_net = k;
        s->worst_input = worst;
        s->worst_value = x[worst];
    }
    return 1;
}

static int print_row(eval_state *s, int r, FILE *out, msk_error *err)
{
    const msk_tsv *t = s->input;
    if (check_factors(t, r, err)) return MSK_FAIL;
    int outside = 0;
    for (int k = 0; k < s->nnet; k++) {
        const network *n = &s->nets[k];
        const msk_weights_meta *m = n->meta;
        double x[MSK_MLP_MAX_IN], R[MSK_MLP_MAX_IN];
        for (int i = 0; i < m->nin; i++) {
            x[i] = m->input_default[i]; /* 1 for a factor, the model's default for a coordinate */
            if (n->col[i] >= 0 && msk_tsv_number(t, r, n->col[i], &x[i], err)) return MSK_FAIL;
        }
        outside |= note_domain(s, r, k, x);
        double l = msk_mlp_geometry(n->net, x, R, NULL, NULL, NULL);
        int finite = isfinite(l);
        for (int c = 0; c < m->ncoord; c++) finite = finite && isfinite(R[c]);
        if (!finite)
            return msk_error_set(err, "%s:%d: muscle '%s': network output is not finite", t->name, t->line[r],
                                 m->muscle);
        fprintf(out, "%s%.17g", k ? "\t" : "", l);
        for (int c = 0; c < m->ncoord; c++) fprintf(out, "\t%.17g", R[c]);
    }
    fputc('\n', out);
    s->rows_outside += outside;
    return MSK_OK;
}

/* The domain report: a warning on stderr, or with strict the error. */
static int report_domain(const eval_state *s, int strict, msk_error *err)
{
    if (s->rows_outside == 0) return MSK_OK;
    const network *n = &s->nets[s->worst_net];
    char what[512];
    msk_weights_describe_input(n->meta, s->worst_input, s->worst_value, what, sizeof what);
    char text[1024];
    snprintf(text, sizeof text,
             "%s: %d of %d rows lie outside the networks' training domain; worst: line %d, muscle %s: %s",
             s->input->name, s->rows_outside, s->input->nrow, s->input->line[s->worst_row], n->name, what);
    if (strict) return msk_error_set(err, "%s (--strict)", text);
    fprintf(stderr, "trainer eval: warning: %s (extrapolation)\n", text);
    return MSK_OK;
}

int trainer_eval(const char *weights_dir, const char *input_path, const char *muscles, int strict, FILE *out,
                 msk_error *err)
{
    eval_state s;
    memset(&s, 0, sizeof s);
    s.worst_net = -1;
    int status = muscles ? list_muscles(&s, muscles, err) : directory_muscles(&s, weights_dir, err);
    if (!status) status = load_networks(&s, weights_dir, err);
    if (!status && !(s.input = msk_tsv_read(input_path, err))) status = MSK_FAIL;
    if (!status) status = map_columns(&s, err);
    if (!status) print_header(&s, out);
    for (int r = 0; !status && s.input && r < s.input->nrow; r++) status = print_row(&s, r, out, err);
    if (!status) status = report_domain(&s, strict, err);
    eval_free(&s);
    return status;
}
