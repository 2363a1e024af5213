/* table1_capacity.c - table1.html's joint torque capacity of the optimised
 * bodies (table1_internal.h): `optimizer capacity --protocol paper` of the
 * generic body beside ours and the authors', as the paper's Figs 2F
 * (segments) and 3C (volumes). */
#define _POSIX_C_SOURCE 200809L /* stat's st_mtim */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "capacity.h"
#include "capacity_cmd.h"
#include "msk/io.h"
#include "msk/plot.h"
#include "msk/tsv.h"
#include "table1_internal.h"

#define NBODY_MAX 4

/* One figure's bodies: ours (from a finished case) and the authors'. */
typedef struct capacity_set {
    const char *dir, *title;
    capacity_body bodies[NBODY_MAX];
    int nbody;
    double *c_m[NBODY_MAX];          /* owned volume factors              */
    char scales[NBODY_MAX][4400];
} capacity_set;

static void set_free(capacity_set *s)
{
    for (int b = 0; b < NBODY_MAX; b++) free(s->c_m[b]);
}

/* Ours: case `name`'s scales.tsv or volumes.tsv when it finished. */
static int add_ours(capacity_set *s, const table1_args *a, const msk_model *g, const char *name, int volumes,
                    msk_error *err)
{
    int b = s->nbody;
    table1_finished_file(a, name, volumes ? "volumes.tsv" : "scales.tsv", s->scales[b], sizeof s->scales[b]);
    if (!s->scales[b][0]) return MSK_OK;
    if (volumes) {
        if (!(s->c_m[b] = malloc(sizeof(double) * (size_t)g->nmuscle))) return msk_error_set(err, "out of memory");
        if (cap_read_volumes(g, s->scales[b], s->c_m[b], err)) return MSK_FAIL;
    }
    s->bodies[s->nbody++] = (capacity_body){name, volumes ? NULL : s->scales[b], s->c_m[b]};
    return MSK_OK;
}

/* The authors': their segment factors ($MSK_SHARED/reference/paper-models)
 * or their volume factors (spec 8). */
static int add_authors(capacity_set *s, const table1_args *a, const msk_model *g, const char *name, int marathon,
                       int volumes, msk_error *err)
{
    int b = s->nbody;
    if (volumes) {
        if (!(s->c_m[b] = malloc(sizeof(double) * (size_t)g->nmuscle))) return msk_error_set(err, "out of memory");
        for (int i = 0; i < g->nmuscle; i++) s->c_m[b][i] = table1_authors_volume(marathon, MSK_NAME(g, g->muscles[i].name));
    } else {
        snprintf(s->scales[b], sizeof s->scales[b], "%s/reference/paper-models/%s_optimised_segments.tsv", a->shared_dir,
                 marathon ? "marathon" : "sprint");
    }
    s->bodies[s->nbody++] = (capacity_body){name, volumes ? NULL : s->scales[b], s->c_m[b]};
    return MSK_OK;
}

static int build_set(capacity_set *s, const table1_args *a, const msk_model *g, int volumes, msk_error *err)
{
    static const char *const ours[2][2] = {{"sim3", "sim4"}, {"sim7", "sim8"}};
    static const char *const authors[2][2] = {{"authors_case12", "authors_case14"}, {"authors_case18", "authors_case17"}};
    memset(s, 0, sizeof *s);
    s->dir = volumes ? "capacity_volumes" : "capacity_shape";
    s->title = volumes ? "optimised volumes (sim7 sprint, sim8 marathon; the paper's Fig. 3C)"
                       : "optimised segments (sim3 sprint, sim4 marathon; the paper's Fig. 2F)";
    for (int t = 0; t < 2; t++)
        if (add_ours(s, a, g, ours[volumes][t], volumes, err) ||
            add_authors(s, a, g, authors[volumes][t], t, volumes, err))
            return MSK_FAIL;
    return MSK_OK;
}

/* peaks.tsv, model by model (the generic one first), each with the same
 * coordinates and directions. */
typedef struct peaks {
    msk_tsv *t;
    int nmodel, ncat;
    const char *model[NBODY_MAX + 1];
    char cat[16][96], joint[16][96];   /* "hip_flexion_l flexion", "hip flexion" */
    double ratio[NBODY_MAX + 1][16], outside[NBODY_MAX + 1];
} peaks;

static int read_peaks(peaks *k, const char *path, msk_error *err)
{
    memset(k, 0, sizeof *k);
    msk_tsv *t = k->t = msk_tsv_read(path, err);
    if (!t) return MSK_FAIL;
    int cm = msk_tsv_column(t, "model"), cc = msk_tsv_column(t, "coordinate"), cd = msk_tsv_column(t, "direction"),
        cr = msk_tsv_column(t, "peak_over_generic_network"), co = msk_tsv_column(t, "muscles_outside_domain");
    if (cm < 0 || cc < 0 || cd < 0 || cr < 0 || co < 0) return msk_error_set(err, "%s: missing columns", path);
    while (k->ncat < t->nrow && !strcmp(t->cells[k->ncat * t->ncol + cm], t->cells[cm])) k->ncat++;
    if (k->ncat == 0 || k->ncat > 16 || t->nrow % k->ncat || t->nrow / k->ncat > NBODY_MAX + 1)
        return msk_error_set(err, "%s: %d rows are not the same coordinates for each model", path, t->nrow);
    k->nmodel = t->nrow / k->ncat;
    for (int j = 0; j < k->ncat; j++) {
        const char *coord = t->cells[j * t->ncol + cc], *dir = t->cells[j * t->ncol + cd];
        snprintf(k->cat[j], sizeof k->cat[j], "%s %s", coord, dir);
        snprintf(k->joint[j], sizeof k->joint[j], "%.*s %s", (int)strcspn(coord, "_"), coord, dir);
    }
    for (int m = 0; m < k->nmodel; m++) {
        k->model[m] = t->cells[m * k->ncat * t->ncol + cm];
        for (int j = 0; j < k->ncat; j++) {
            int i = m * k->ncat + j;
            double n;
            if (msk_tsv_number(t, i, cr, &k->ratio[m][j], err) || msk_tsv_number(t, i, co, &n, err)) return MSK_FAIL;
            k->outside[m] += n;
        }
    }
    return MSK_OK;
}

static void peaks_table(FILE *o, const peaks *k)
{
    fprintf(o, "<table><tr><th>body</th>");
    for (int j = 0; j < k->ncat; j++) fprintf(o, "<th>%s</th>", k->cat[j]);
    fprintf(o, "<th>evaluations outside the networks' domain</th></tr>\n");
    for (int m = 0; m < k->nmodel; m++) {
        fprintf(o, "<tr><td>%s</td>", k->model[m]);
        for (int j = 0; j < k->ncat; j++) fprintf(o, "<td>%.0f %%</td>", 100 * k->ratio[m][j]);
        fprintf(o, "<td>%.0f</td></tr>\n", k->outside[m]);
    }
    fprintf(o, "</table>\n");
}

/* The bodies' peak capacity / the generic body's, one bar per body and
 * coordinate direction (the generic body is the line at 1). */
static int peaks_bars(const peaks *k, const char *png, const char *title, msk_error *err)
{
    const char *cats[16], *groups[NBODY_MAX];
    double values[NBODY_MAX * 16];
    int ng = k->nmodel - 1;
    for (int j = 0; j < k->ncat; j++) cats[j] = k->joint[j];
    for (int m = 1; m < k->nmodel; m++) {
        groups[m - 1] = k->model[m];
        for (int j = 0; j < k->ncat; j++) values[(m - 1) * k->ncat + j] = k->ratio[m][j];
    }
    static const double one[1] = {1.0};
    static const char *const one_label[1] = {"generic"};
    return msk_plot_bars(png, title, "peak capacity / generic", k->ncat, cats, ng, groups, values, 1, one, one_label,
                         err);
}

/* What the figure was computed from: the bodies, their files and those
 * files' modification times; written as OUT/<dir>/inputs.txt so that the
 * capacity is recomputed only when a body changed (table1.html is rewritten
 * after every case). */
static void inputs_key(const capacity_set *s, const table1_args *a, char *key, size_t size)
{
    size_t n = (size_t)snprintf(key, size, "%s\t%s\n", a->model_path, a->weights_dir);
    for (int b = 0; b < s->nbody && n < size; b++) {
        struct stat sb;
        long long sec = 0, nsec = 0;
        if (s->scales[b][0] && !stat(s->scales[b], &sb)) {
            sec = (long long)sb.st_mtim.tv_sec;
            nsec = (long long)sb.st_mtim.tv_nsec;
        }
        n += (size_t)snprintf(key + n, size - n, "%s\t%s\t%lld.%09lld\n", s->bodies[b].name, s->scales[b], sec, nsec);
    }
}

static int up_to_date(const char *out, const char *key)
{
    char path[4400], have[16384];
    snprintf(path, sizeof path, "%s/inputs.txt", out);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    size_t n = fread(have, 1, sizeof have - 1, f);
    fclose(f);
    have[n] = 0;
    snprintf(path, sizeof path, "%s/peaks.tsv", out);
    return !strcmp(have, key) && !access(path, R_OK);
}

/* `optimizer capacity --protocol paper` of the set into OUT/<dir>, its
 * summary lines into summary.txt, then inputs.txt. */
static int compute(const capacity_set *s, const table1_args *a, const char *out, const char *key, msk_error *err)
{
    char params[4300], path[4400], tmp[4400];
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", a->shared_dir);
    /* OUT/<dir> exists only once capacity_command made it; the pid keeps two
     * table1 processes on one folder (a run and a report) off each other's file */
    snprintf(tmp, sizeof tmp, "%s.summary.tmp.%ld", out, (long)getpid());
    FILE *summary = fopen(tmp, "w");
    if (!summary) return msk_error_set(err, "%s: cannot write", tmp);
    capacity_command_args c = {a->model_path, a->weights_dir, out, NULL, NULL, params, a->shared_dir, 20, 0, 0, 1,
                               s->bodies, s->nbody, 1, summary};
    int st = capacity_command(&c, err);
    if (fclose(summary) && st == MSK_OK) st = msk_error_set(err, "%s: cannot write", tmp);
    snprintf(path, sizeof path, "%s/summary.txt", out);
    if (st == MSK_OK && rename(tmp, path)) st = msk_error_set(err, "%s: cannot write", path);
    remove(tmp);
    if (st != MSK_OK) return st;
    snprintf(path, sizeof path, "%s/inputs.txt", out);
    FILE *f;
    msk_atomic_file *af = msk_atomic_open(path, &f, err);
    if (!af) return MSK_FAIL;
    fputs(key, f);
    return msk_atomic_commit(af, err);
}

static int capacity_figure(const table1_args *a, const msk_model *g, FILE *o, int volumes, msk_error *err)
{
    capacity_set s;
    int st = build_set(&s, a, g, volumes, err);
    char out[4300], key[16384];
    snprintf(out, sizeof out, "%s/%s", a->out_dir, s.dir);
    fprintf(o, "<h3>%s</h3>\n", s.title);
    if (st == MSK_OK) {
        inputs_key(&s, a, key, sizeof key);
        if (!up_to_date(out, key)) st = compute(&s, a, out, key, err);
    }
    if (st == MSK_OK) {
        char file[4400], png[4400];
        peaks k;
        snprintf(file, sizeof file, "%s/peaks.tsv", out);
        snprintf(png, sizeof png, "%s/%s.png", a->out_dir, s.dir);
        st = read_peaks(&k, file, err);
        if (st == MSK_OK) st = peaks_bars(&k, png, s.title, err);
        if (st == MSK_OK) {
            fprintf(o, "<p>Peak capacity over the poses relative to the generic body's (networks; each body's "
                       "muscles scaled by its own k_mass and volume factors). Per pose and the solver's summary: "
                       "<code>%s/</code>.</p>\n<img src=\"%s.png\" width=\"100%%\">\n", s.dir, s.dir);
            peaks_table(o, &k);
        }
        msk_tsv_destroy(k.t);
    }
    set_free(&s);
    return st;
}

void table1_capacity_section(const table1_args *a, const msk_model *g, FILE *o)
{
    fprintf(o, "<h2>Joint torque capacity of the optimised bodies</h2>\n<p>The paper's protocol (spec 9): left "
               "hip, knee and ankle, 20 poses each, both directions, maximum of the summed muscle moments at static "
               "equilibrium with 1e-4 sum a^2, every activation in [0, 1]. A case that has not finished is left "
               "out; the authors' bodies are always there. Hip poses beyond the networks' -30..70 deg are "
               "extrapolated (counted in the last column).</p>\n");
    for (int v = 0; v < 2; v++) {
        msk_error e;
        if (capacity_figure(a, g, o, v, &e)) {
            fprintf(o, "<p>Not evaluated: %s</p>\n", e.message);
            fprintf(stderr, "optimizer table1: warning: capacity: %s\n", e.message);
        }
    }
}
