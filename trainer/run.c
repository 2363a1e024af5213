/* run.c - `trainer run`: one surrogate network per muscle of a dataset.
 *
 * Muscles are trained in parallel (OpenMP, one muscle per thread, largest
 * expected cost first); each muscle's training is single-threaded and keyed
 * by its name (trainer_muscle_stream), so a network's bytes do not depend on
 * the thread count or on the other muscles. libhdf5 is serial: every read of
 * the dataset and every write of a weights file happens inside the critical
 * section `hdf5`. Each weights file is written to a temporary name and
 * renamed (msk_weights_save), so a killed run loses at most the muscles in
 * progress, and --resume trains only the muscles without an up-to-date file.
 * The summary (training.json, training.tsv) is written last.
 *
 * Under MPI (built with MSK_MPI, started by mpirun with N > 1 ranks) the
 * muscles to train, in the cost-sorted order, are dealt round-robin: rank r
 * trains those at positions t with t % N == r and saves their files; after a
 * barrier (an all-reduce of the ranks' status) rank 0 reads the other ranks'
 * files back for the summary. A network does not depend on who trains it, so
 * the files equal a single process's up to train_seconds. Only rank 0 prints
 * the per-muscle lines and the summary. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "msk/json.h"
#include "msk/dataset.h"
#include "msk/io.h"
#include "msk/progress.h"
#include "msk/ranks.h"
#include "msk/sha256.h"
#include "msk/tsv.h"
#include "msk/weights.h"
#include "train.h"
#include "trainer.h"
#ifdef MSK_HAVE_MPI
#include <mpi.h>
#endif

/* Fixed parts of the training set-up (train_config), recorded in the
 * summary's settings. */
#define FINAL_LR_FRACTION 0.1
#define VALIDATION_FRACTION 0.1
/* Seconds between a muscle's progress lines: on a terminal, in a log. */
#define REPORT_TTY 2.0
#define REPORT_LOG 60.0

typedef struct run_state run_state;

typedef struct job {
    run_state *run;
    int index;                 /* muscle index in the dataset              */
    int order;                 /* position in the summary                  */
    const msk_dataset_muscle *mu;
    int ncoord, nh1, nh2;
    double cost;               /* expected work, for the schedule and ETA  */
    char *path;                /* OUT/<muscle>.h5                          */
    int skipped;               /* --resume: its file is up to date         */
    int kept;                  /* not selected; a network of an earlier
                                  run on this dataset, in the summary      */
    int failed;
    msk_weights_meta *meta;    /* of the trained or skipped network        */
    char samples_sha[65];      /* identity of its samples                  */
    msk_error err;
    double start, next_report; /* progress                                 */
} job;

struct run_state {
    const trainer_run_options *o;
    msk_dataset *ds;
    char sha[65];
    const char *model_sha;
    int njob;                  /* selected muscles, then kept ones         */
    job *jobs;                 /* summary order: dataset or --muscles order,
                                  then the kept muscles in dataset order    */
    double total_cost, done_cost;
    int ntrain, ndone, nskipped, nkept;
    int nrerecorded;           /* kept networks whose records were rewritten */
    int nmine;                 /* muscles this rank trains                 */
    int threads;
    double start, train_start, interval;
    int abort;
    int nsaved;                /* networks saved by this run (test hook)   */
    int rank, nrank;           /* MPI: this rank and the number of ranks   */
};

/* ---- MPI ------------------------------------------------------------------ */

uint32_t trainer_muscle_stream(const char *name)
{
    uint32_t h = 2166136261u;
    for (const unsigned char *p = (const unsigned char *)name; *p; p++) {
        h ^= *p;
        h *= 16777619u;
    }
    return h;
}

char *trainer_weights_path(const char *dir, const char *muscle)
{
    size_t n = strlen(dir), size = n + strlen(muscle) + 5;
    char *p = malloc(size);
    if (p) snprintf(p, size, "%s%s%s.h5", dir, n && dir[n - 1] == '/' ? "" : "/", muscle);
    return p;
}

/* ---- set-up --------------------------------------------------------------- */
/* mkdir -p. */
static int make_dirs(const char *path, msk_error *err)
{
    char *p = strdup(path);
    if (!p) return msk_error_set(err, "out of memory");
    for (char *q = p + 1; *q; q++) {
        if (*q != '/') continue;
        *q = '\0';
        mkdir(p, 0777);
        *q = '/';
    }
    int saved = mkdir(p, 0777) == 0 ? 0 : errno;
    free(p);
    struct stat st;
    if (stat(path, &st) != 0)
        return msk_error_set(err, "%s: cannot create directory: %s", path, strerror(saved ? saved : errno));
    if (!S_ISDIR(st.st_mode)) return msk_error_set(err, "%s: not a directory", path);
    return MSK_OK;
}

static int copy_name(char *dst, size_t size, const char *src, const char *what, msk_error *err)
{
    if (strlen(src) >= size) return msk_error_set(err, "%s '%.60s...' is too long", what, src);
    memcpy(dst, src, strlen(src) + 1);
    return MSK_OK;
}

static int add_job(run_state *s, int index, msk_error *err)
{
    const trainer_run_options *o = s->o;
    const msk_dataset_muscle *mu = msk_dataset_muscle_info(s->ds, index);
    for (int k = 0; k < s->njob; k++)
        if (s->jobs[k].index == index)
            return msk_error_set(err, "--muscles: muscle '%s' listed twice", mu->name);
    job *j = &s->jobs[s->njob];
    j->run = s;
    j->index = index;
    j->order = s->njob;
    j->mu = mu;
    j->ncoord = mu->nout - 1;
    if (strchr(mu->name, '/') || strlen(mu->name) >= MSK_WEIGHTS_NAME_MAX)
        return msk_error_set(err, "%s: muscle '%.60s': unusable as a file name", o->data_path, mu->name);
    if (j->ncoord < 0 || mu->nin < j->ncoord || mu->nin > MSK_MLP_MAX_IN)
        return msk_error_set(err, "%s: muscle '%s': %d inputs and %d outputs (at most %d inputs)",
                             o->data_path, mu->name, mu->nin, mu->nout, MSK_MLP_MAX_IN);
    if (o->nh1 > 0) {
        j->nh1 = o->nh1;
        j->nh2 = o->nh2;
    } else {
        train_auto_hidden(j->ncoord, &j->nh1, &j->nh2);
    }
    j->cost = (double)mu->nsample * (j->nh1 * mu->nin + j->nh1 * j->nh2) * (1 + j->ncoord);
    j->path = trainer_weights_path(o->out_dir, mu->name);
    j->meta = calloc(1, sizeof *j->meta);
    if (!j->path || !j->meta) return msk_error_set(err, "out of memory");
    s->njob++;
    if (msk_dataset_samples_sha256(s->ds, index, j->samples_sha, err)) return MSK_FAIL;
    return MSK_OK;
}

/* All muscles in dataset order, or the listed ones in list order. */
static int select_muscles(run_state *s, msk_error *err)
{
    int n = msk_dataset_nmuscle(s->ds);
    s->jobs = calloc((size_t)n + 1, sizeof *s->jobs);
    if (!s->jobs) return msk_error_set(err, "out of memory");
    const char *list = s->o->muscles;
    if (!list) {
        for (int i = 0; i < n; i++)
            if (add_job(s, i, err)) return MSK_FAIL;
    } else {
        char name[MSK_WEIGHTS_NAME_MAX + 1];
        for (const char *p = list;; p++) {
            size_t len = strcspn(p, ",");
            if (len == 0) return msk_error_set(err, "--muscles: empty muscle name in '%.200s'", list);
            int i = -1;
            if (len < sizeof name) {
                memcpy(name, p, len);
                name[len] = '\0';
                i = msk_dataset_find_muscle(s->ds, name);
            }
            if (i < 0)
                return msk_error_set(err, "--muscles: no muscle '%.*s' in %s", (int)(len < 200 ? len : 200), p,
                                     s->o->data_path);
            if (s->njob >= n) return msk_error_set(err, "--muscles: muscle '%s' listed twice", name);
            if (add_job(s, i, err)) return MSK_FAIL;
            p += len;
            if (!*p) break;
        }
    }
    if (s->njob == 0) return msk_error_set(err, "%s: no muscles in the dataset", s->o->data_path);
    return MSK_OK;
}

/* NULL if the loaded network is what this run would train, else why not. */
static const char *outdated(const run_state *s, const job *j, const msk_mlp *n, const msk_weights_meta *m,
                            char *why, size_t size)
{
    const trainer_run_options *o = s->o;
    if (strcmp(m->muscle, j->mu->name) != 0)
        snprintf(why, size, "it holds muscle '%.100s'", m->muscle);
    else if (strcmp(m->samples_sha256, j->samples_sha) != 0)
        snprintf(why, size, "it was trained on other samples (samples sha256 %.12s..., not %.12s...)",
                 m->samples_sha256, j->samples_sha);
    else if (n->nin != j->mu->nin || n->ncoord != j->ncoord)
        snprintf(why, size, "it has %d inputs and %d coordinates, the dataset %d and %d", n->nin, n->ncoord,
                 j->mu->nin, j->ncoord);
    else if (n->nh1 != j->nh1 || n->nh2 != j->nh2)
        snprintf(why, size, "hidden layers %d,%d, not %d,%d", n->nh1, n->nh2, j->nh1, j->nh2);
    else if (m->epochs != o->epochs)
        snprintf(why, size, "%d epochs, not %d", m->epochs, o->epochs);
    else if (m->batch != o->batch)
        snprintf(why, size, "batch %d, not %d", m->batch, o->batch);
    else if (m->seed != o->seed)
        snprintf(why, size, "seed %llu, not %llu", (unsigned long long)m->seed, (unsigned long long)o->seed);
    else if (m->learning_rate != o->learning_rate)
        snprintf(why, size, "learning rate %g, not %g", m->learning_rate, o->learning_rate);
    else if (m->moment_weight != o->moment_weight)
        snprintf(why, size, "moment weight %g, not %g", m->moment_weight, o->moment_weight);
    else
        return NULL;
    return why;
}

/* An up-to-date network (same samples and settings) whose file names
 * another dataset file or model file (other bytes, same samples): its
 * records are brought up to date; the network is written back unchanged. */
static int rerecord(run_state *s, job *j, msk_error *err)
{
    msk_weights_meta *m = j->meta;
    const char *model_file = msk_dataset_attribute(s->ds, "model_file");
    const char *model_sha = s->model_sha ? s->model_sha : "";
    const char *dataset_file = msk_file_name(s->o->data_path);
    if (!model_file) model_file = "";
    const double *def = j->mu->input_default;
    size_t ndef = sizeof *def * (size_t)j->mu->nin;
    if (strcmp(m->dataset_sha256, s->sha) == 0 && strcmp(m->dataset_file, dataset_file) == 0 &&
        strcmp(m->model_file, model_file) == 0 && strcmp(m->model_sha256, model_sha) == 0 &&
        memcmp(m->input_default, def, ndef) == 0)
        return MSK_OK;
    memcpy(m->input_default, def, ndef);
    msk_mlp *n = msk_weights_load(j->path, NULL, err);
    int status = n ? MSK_OK : MSK_FAIL;
    if (!status)
        status = copy_name(m->dataset_file, sizeof m->dataset_file, dataset_file, "dataset name", err) ||
                 copy_name(m->dataset_sha256, sizeof m->dataset_sha256, s->sha, "dataset sha256", err) ||
                 copy_name(m->model_file, sizeof m->model_file, model_file, "model file", err) ||
                 copy_name(m->model_sha256, sizeof m->model_sha256, model_sha, "model sha256", err) ||
                 msk_weights_save(j->path, n, m, err);
    msk_mlp_destroy(n);
    if (!status) {
        s->nrerecorded++;
        fprintf(stderr, "trainer run: %s: network kept, its records now name %s (sha256 %.12s...)\n", j->mu->name,
                dataset_file, s->sha);
    }
    return status;
}

/* Existing weight files: an error without --resume or --force; with
 * --resume, up-to-date ones are skipped. */
static int check_existing(run_state *s, msk_error *err)
{
    const trainer_run_options *o = s->o;
    for (int k = 0; k < s->njob; k++) {
        job *j = &s->jobs[k];
        struct stat st;
        if (stat(j->path, &st) != 0) continue;
        if (!o->resume) {
            if (o->force) continue;
            return msk_error_set(err, "%s exists: use --resume to keep up-to-date networks or --force to retrain",
                                 j->path);
        }
        msk_error e = {{0}};
        char why[sizeof e.message + 64];
        const char *reason = why;
        msk_mlp *n = msk_weights_load(j->path, j->meta, &e);
        if (!n) snprintf(why, sizeof why, "%s", e.message);
        else reason = outdated(s, j, n, j->meta, why, sizeof why);
        msk_mlp_destroy(n);
        if (!reason) {
            j->skipped = 1;
            s->nskipped++;
            if (s->rank == 0 && rerecord(s, j, err)) return MSK_FAIL;
            if (s->rank == 0) fprintf(stderr, "trainer run: %s: skipped (%s is up to date)\n", j->mu->name, j->path);
        } else {
            memset(j->meta, 0, sizeof *j->meta);
            if (s->rank == 0) fprintf(stderr, "trainer run: %s: retraining: %s\n", j->mu->name, reason);
        }
    }
    return MSK_OK;
}

/* The dataset's muscles that this run did not select but whose networks
 * in OUT were trained on the same dataset: listed in the summary too, so a
 * run with --muscles does not drop them from it. Files that do not load are
 * left out with a note. */
static int add_kept(run_state *s, msk_error *err)
{
    int n = msk_dataset_nmuscle(s->ds), nselected = s->njob;
    for (int i = 0; i < n; i++) {
        int selected = 0;
        for (int k = 0; k < nselected && !selected; k++) selected = s->jobs[k].index == i;
        const msk_dataset_muscle *mu = msk_dataset_muscle_info(s->ds, i);
        char *path = selected ? NULL : trainer_weights_path(s->o->out_dir, mu->name);
        struct stat st;
        if (selected || (path && stat(path, &st) != 0)) {
            free(path);
            continue;
        }
        free(path);
        if (add_job(s, i, err)) return MSK_FAIL;
        job *j = &s->jobs[s->njob - 1];
        msk_error e = {{0}};
        msk_mlp *net = msk_weights_load(j->path, j->meta, &e);
        if (net && strcmp(j->meta->muscle, mu->name) == 0 && strcmp(j->meta->samples_sha256, j->samples_sha) == 0 &&
            net->nin == mu->nin && net->ncoord == j->ncoord) {
            j->kept = 1;
            j->nh1 = net->nh1;
            j->nh2 = net->nh2;
            s->nkept++;
        } else {
            fprintf(stderr, "trainer run: note: %s is left out of the summary: %s\n", j->path,
                    net ? "not a network of this muscle and dataset" : e.message);
            free(j->path);
            free(j->meta);
            memset(j, 0, sizeof *j);
            s->njob--;
        }
        msk_mlp_destroy(net);
    }
    return MSK_OK;
}

/* ---- training ----------------------------------------------------------- */
static void on_epoch(void *ctx, int epoch, int epochs, double train_loss, double val_loss)
{
    job *j = ctx;
    double now = msk_seconds();
    if (now < j->next_report) return;
    j->next_report = now + j->run->interval;
    if (j->run->rank != 0) return;
    double eta = (now - j->start) / epoch * (epochs - epoch);
    fprintf(stderr, "trainer run: %s: epoch %d/%d, loss train %.4g validation %.4g, ETA %.0f s\n", j->mu->name,
            epoch, epochs, train_loss, val_loss, eta);
}

static int fill_names(const run_state *s, const job *j, msk_weights_meta *m, msk_error *err)
{
    const msk_dataset_muscle *mu = j->mu;
    memset(m, 0, sizeof *m);
    m->nin = mu->nin;
    m->ncoord = j->ncoord;
    if (copy_name(m->muscle, sizeof m->muscle, mu->name, "muscle name", err)) return MSK_FAIL;
    for (int i = 0; i < mu->nin; i++)
        if (copy_name(m->in_names[i], sizeof m->in_names[i], mu->in_names[i], "input name", err)) return MSK_FAIL;
    for (int i = 0; i < mu->nout; i++)
        if (copy_name(m->out_names[i], sizeof m->out_names[i], mu->out_names[i], "output name", err))
            return MSK_FAIL;
    const char *model_sha = s->model_sha ? s->model_sha : "";
    const char *model_file = msk_dataset_attribute(s->ds, "model_file");
    if (copy_name(m->program_version, sizeof m->program_version, MSK_VERSION, "version", err) ||
        copy_name(m->dataset_file, sizeof m->dataset_file, msk_file_name(s->o->data_path), "dataset name", err) ||
        copy_name(m->dataset_sha256, sizeof m->dataset_sha256, s->sha, "dataset sha256", err) ||
        copy_name(m->samples_sha256, sizeof m->samples_sha256, j->samples_sha, "samples sha256", err) ||
        copy_name(m->model_file, sizeof m->model_file, model_file ? model_file : "", "model file", err) ||
        copy_name(m->model_sha256, sizeof m->model_sha256, model_sha, "model sha256", err))
        return MSK_FAIL;
    memcpy(m->domain_lo, mu->domain_lo, sizeof *m->domain_lo * (size_t)mu->nin);
    memcpy(m->domain_hi, mu->domain_hi, sizeof *m->domain_hi * (size_t)mu->nin);
    memcpy(m->input_default, mu->input_default, sizeof *m->input_default * (size_t)mu->nin);
    return MSK_OK;
}

static void format_moments(char *buf, size_t size, const double *v, int n, double scale)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int k = 0; k < n && used < size; k++) {
        int w = snprintf(buf + used, size - used, "%s%.4g", k ? "," : "", v[k] * scale);
        if (w < 0) break;
        used += (size_t)w;
    }
}

static void report_done(run_state *s, const job *j)
{
    if (s->rank != 0) return;
    const msk_weights_meta *m = j->meta;
    char moments[512];
    format_moments(moments, sizeof moments, m->val_rmse_moment, m->ncoord, 1e3);
#pragma omp critical(progress)
    {
        s->done_cost += j->cost;
        s->ndone++;
        double elapsed = msk_seconds() - s->train_start;
        double eta = s->done_cost > 0 ? elapsed * (s->total_cost - s->done_cost) / s->done_cost : 0;
        fprintf(stderr,
                "trainer run: [%d/%d] %s: %d-%d-%d-1 trained in %.1f s, best epoch %d/%d, validation RMSE "
                "l_mt %.4g mm, moment arms %s mm; ETA %.0f s\n",
                s->ndone, s->nmine, j->mu->name, j->mu->nin, j->nh1, j->nh2, m->train_seconds, m->best_epoch,
                m->epochs, m->val_rmse_length * 1e3, moments[0] ? moments : "-", eta);
    }
}

/* Test hook: MSK_TRAINER_KILL_AFTER=N kills the process (SIGKILL) once N
 * networks of this run are saved, to test that an interrupted run resumes
 * (mirrors the sampler's MSK_SAMPLER_KILL_AFTER). */
static void maybe_kill(run_state *s)
{
    const char *v = getenv("MSK_TRAINER_KILL_AFTER");
    if (!v || !*v) return;
    int saved;
#pragma omp atomic capture
    saved = ++s->nsaved;
    if (saved >= atoi(v)) raise(SIGKILL);
}

static int train_job(run_state *s, job *j)
{
    const trainer_run_options *o = s->o;
    const msk_dataset_muscle *mu = j->mu;
    size_t n = (size_t)mu->nsample;
    double *in = malloc(sizeof *in * (n * (size_t)mu->nin + 1));
    double *out = malloc(sizeof *out * (n * (size_t)mu->nout + 1));
    int32_t *model = malloc(sizeof *model * (n + 1));
    int status = in && out && model ? MSK_OK : msk_error_set(&j->err, "out of memory");
    if (!status) status = fill_names(s, j, j->meta, &j->err);
    if (!status) {
#pragma omp critical(hdf5)
        status = msk_dataset_read_rows(s->ds, j->index, 0, mu->nsample, in, out, model, &j->err);
    }
    msk_mlp *net = NULL;
    if (!status) {
        train_data d = {mu->nsample, mu->nin, j->ncoord, in, out, model, msk_dataset_nmodel(s->ds)};
        train_config c = {o->epochs, o->batch, j->nh1, j->nh2, o->learning_rate, FINAL_LR_FRACTION,
                          o->moment_weight, VALIDATION_FRACTION, o->seed};
        j->start = msk_seconds();
        j->next_report = j->start + s->interval;
        net = train_muscle(&d, &c, trainer_muscle_stream(mu->name), j->meta, on_epoch, j, &j->err);
        if (!net) status = MSK_FAIL;
    }
    free(in);
    free(out);
    free(model);
    if (!status) {
#pragma omp critical(hdf5)
        status = msk_weights_save(j->path, net, j->meta, &j->err);
    }
    msk_mlp_destroy(net);
    if (!status) maybe_kill(s);
    if (status) {
        msk_error_prefix(&j->err, "%s: ", mu->name);
        j->failed = 1;
    } else {
        report_done(s, j);
    }
    return status;
}

static int by_cost(const void *a, const void *b)
{
    const job *x = *(job *const *)a, *y = *(job *const *)b;
    if (x->cost != y->cost) return x->cost > y->cost ? -1 : 1;
    return x->order - y->order;
}

static int train_all(run_state *s, msk_error *err)
{
    job **todo = malloc(sizeof *todo * (size_t)s->njob);
    if (!todo) return msk_error_set(err, "out of memory");
    int ntodo = 0;
    for (int k = 0; k < s->njob; k++)
        if (!s->jobs[k].skipped && !s->jobs[k].kept) todo[ntodo++] = &s->jobs[k];
    qsort(todo, (size_t)ntodo, sizeof *todo, by_cost);
    s->ntrain = ntodo;
    /* This rank's share: every nrank-th muscle of the cost order. */
    int nmine = 0;
    for (int t = s->rank; t < ntodo; t += s->nrank) {
        todo[nmine++] = todo[t];
        s->total_cost += todo[t]->cost;
    }
    s->nmine = nmine;
    s->train_start = msk_seconds();
    int used = s->threads < nmine ? s->threads : nmine;
    if (ntodo > 0 && s->rank == 0) {
        if (s->nrank > 1)
            fprintf(stderr, "trainer run: training %d of %d muscles on %d MPI ranks (rank 0: %d on %d thread%s)\n",
                    ntodo, s->njob, s->nrank, nmine, used, used == 1 ? "" : "s");
        else
            fprintf(stderr, "trainer run: training %d of %d muscles on %d thread%s\n", ntodo, s->njob, used,
                    used == 1 ? "" : "s");
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (int t = 0; t < nmine; t++) {
        int stop;
#pragma omp atomic read
        stop = s->abort;
        if (stop) continue;
        if (train_job(s, todo[t])) {
#pragma omp atomic write
            s->abort = 1;
        }
    }
    int status = MSK_OK;
    for (int t = 0; t < nmine && !status; t++)
        if (todo[t]->failed) {
            *err = todo[t]->err;
            status = MSK_FAIL;
        }
    free(todo);
    status = msk_ranks_agree(s->nrank, status, err); /* every rank's files are saved */
    /* Rank 0: the other ranks' networks, read back for the summary. */
    for (int k = 0; k < s->njob && !status && s->nrank > 1 && s->rank == 0; k++) {
        job *j = &s->jobs[k];
        if (j->skipped || j->kept || j->meta->epochs > 0) continue;
        msk_mlp *n = msk_weights_load(j->path, j->meta, err);
        if (!n) status = MSK_FAIL;
        msk_mlp_destroy(n);
    }
    return status;
}

/* ---- summary ------------------------------------------------------------ */
/* {"coordinate": value in mm, ...} */
static void json_moments(FILE *f, const msk_weights_meta *m, const double *v)
{
    fputc('{', f);
    for (int k = 0; k < m->ncoord; k++) {
        fputs(k ? ", " : "", f);
        msk_json_string(f, m->in_names[m->nin - m->ncoord + k]);
        fputs(": ", f);
        msk_json_number(f, v[k] * 1e3);
    }
    fputc('}', f);
}

static void write_json(const run_state *s, FILE *f, double wall)
{
    const trainer_run_options *o = s->o;
    fputs("{\n  \"format\": \"morphosim-training-summary\",\n  \"format_version\": 1,\n", f);
    fputs("  \"program_version\": ", f);
    msk_json_string(f, MSK_VERSION);
    fputs(",\n  \"dataset_file\": ", f);
    msk_json_string(f, msk_file_name(o->data_path));
    fprintf(f, ",\n  \"dataset_sha256\": \"%s\",\n  \"model_sha256\": ", s->sha);
    msk_json_string(f, s->model_sha ? s->model_sha : "");
    fprintf(f, ",\n  \"threads\": %d,\n  \"wall_seconds\": %.3f,\n", s->threads, wall);
    fprintf(f, "  \"muscles_trained\": %d,\n  \"muscles_skipped\": %d,\n  \"muscles_kept\": %d,\n", s->ntrain,
            s->nskipped, s->nkept);
    fprintf(f, "  \"settings\": {\"epochs\": %d, \"batch\": %d, ", o->epochs, o->batch);
    if (o->nh1 > 0) fprintf(f, "\"hidden\": [%d, %d], ", o->nh1, o->nh2);
    else fputs("\"hidden\": \"auto\", ", f);
    fprintf(f, "\"seed\": %llu, \"learning_rate\": %.17g, \"final_lr_fraction\": %g, "
               "\"moment_weight\": %.17g, \"validation_fraction\": %g},\n",
            (unsigned long long)o->seed, o->learning_rate, FINAL_LR_FRACTION, o->moment_weight,
            VALIDATION_FRACTION);
    fputs("  \"muscles\": [", f);
    for (int k = 0; k < s->njob; k++) {
        const job *j = &s->jobs[k];
        const msk_weights_meta *m = j->meta;
        fputs(k ? ",\n    {" : "\n    {", f);
        fputs("\"muscle\": ", f);
        msk_json_string(f, j->mu->name);
        fprintf(f, ", \"status\": \"%s\", \"nin\": %d, \"ncoord\": %d, \"hidden\": [%d, %d], ",
                j->kept ? "kept" : j->skipped ? "skipped" : "trained", j->mu->nin, j->ncoord, j->nh1, j->nh2);
        fprintf(f, "\"samples_sha256\": \"%s\", ", j->samples_sha);
        fprintf(f, "\"epochs\": %d, \"batch\": %d, \"seed\": %llu, \"learning_rate\": %.17g, "
                   "\"moment_weight\": %.17g, ",
                m->epochs, m->batch, (unsigned long long)m->seed, m->learning_rate, m->moment_weight);
        fputs("\"inputs\": [", f);
        for (int i = 0; i < j->mu->nin; i++) {
            fputs(i ? ", " : "", f);
            msk_json_string(f, j->mu->in_names[i]);
        }
        fprintf(f, "], \"ntrain\": %lld, \"nval\": %lld, \"nval_models\": %d, \"best_epoch\": %d, ",
                (long long)m->ntrain, (long long)m->nval, m->nval_models, m->best_epoch);
        fputs("\"val_rmse_length_mm\": ", f);
        msk_json_number(f, m->val_rmse_length * 1e3);
        fputs(", \"val_max_length_mm\": ", f);
        msk_json_number(f, m->val_max_length * 1e3);
        fputs(", \"val_rmse_moment_mm\": ", f);
        json_moments(f, m, m->val_rmse_moment);
        fputs(", \"val_max_moment_mm\": ", f);
        json_moments(f, m, m->val_max_moment);
        fputs(", \"train_rmse_length_mm\": ", f);
        msk_json_number(f, m->train_rmse_length * 1e3);
        fputs(", \"train_rmse_moment_mm\": ", f);
        json_moments(f, m, m->train_rmse_moment);
        fputs(", \"seconds\": ", f);
        msk_json_number(f, m->train_seconds);
        fputc('}', f);
    }
    fputs("\n  ]\n}\n", f);
}

static void write_tsv(const run_state *s, FILE *f, double wall)
{
    (void)wall;
    fputs("muscle\tnin\thidden\tncoord\tval_rmse_length_mm\tval_max_length_mm\tval_rmse_moment_mm\t"
          "best_epoch\tseconds\n",
          f);
    for (int k = 0; k < s->njob; k++) {
        const job *j = &s->jobs[k];
        const msk_weights_meta *m = j->meta;
        char moments[1024];
        format_moments(moments, sizeof moments, m->val_rmse_moment, m->ncoord, 1e3);
        fprintf(f, "%s\t%d\t%d,%d\t%d\t%.4g\t%.4g\t%s\t%d\t%.3f\n", j->mu->name, j->mu->nin, j->nh1, j->nh2,
                j->ncoord, m->val_rmse_length * 1e3, m->val_max_length * 1e3, moments[0] ? moments : "-",
                m->best_epoch, m->train_seconds);
    }
}

/* OUT/name via OUT/name.tmp and rename. */
static int write_summary(const run_state *s, const char *name, void (*emit)(const run_state *, FILE *, double),
                         double wall, msk_error *err)
{
    char *path = trainer_weights_path(s->o->out_dir, name);
    if (!path) return msk_error_set(err, "out of memory");
    path[strlen(path) - 3] = '\0'; /* drop the ".h5" */
    size_t n = strlen(path) + 5;
    char *tmp = malloc(n);
    if (!tmp) {
        free(path);
        return msk_error_set(err, "out of memory");
    }
    snprintf(tmp, n, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    int ok = f != NULL, saved = errno;
    if (f) {
        emit(s, f, wall);
        if (ferror(f)) { ok = 0; saved = errno; }
        if (fclose(f) != 0 && ok) { ok = 0; saved = errno; }
    }
    if (ok && rename(tmp, path) != 0) { ok = 0; saved = errno; }
    int status = ok ? MSK_OK : msk_error_set(err, "%s: cannot write: %s", tmp, strerror(saved));
    if (!ok) remove(tmp);
    free(tmp);
    free(path);
    return status;
}

/* 1 when nothing was trained or re-recorded and OUT's summaries already
 * describe these networks (the same muscles in the same order, the same
 * dataset): they are kept, so an up-to-date directory stays byte for byte
 * what it was (the committed weights, for one). */
static int summaries_current(const run_state *s)
{
    if (s->ntrain > 0 || s->nrerecorded > 0) return 0;
    char *tsv = trainer_weights_path(s->o->out_dir, "training.tsv");
    char *json = trainer_weights_path(s->o->out_dir, "training.json");
    int same = 0;
    msk_error e;
    msk_tsv *t = NULL;
    size_t size;
    char *text = NULL;
    if (tsv && json) {
        tsv[strlen(tsv) - 3] = '\0'; /* drop the ".h5" */
        json[strlen(json) - 3] = '\0';
        t = msk_tsv_read(tsv, &e);
        text = t ? msk_read_file(json, &size, &e) : NULL;
    }
    if (t && text && t->nrow == s->njob && msk_tsv_column(t, "muscle") == 0) {
        char want[96];
        snprintf(want, sizeof want, "\"dataset_sha256\": \"%s\"", s->sha);
        same = strstr(text, want) != NULL;
        for (int k = 0; k < s->njob && same; k++) same = strcmp(t->cells[(size_t)k * t->ncol], s->jobs[k].mu->name) == 0;
    }
    msk_tsv_destroy(t);
    free(text);
    free(tsv);
    free(json);
    return same;
}

/* ---- the run --------------------------------------------------------------- */
static void cleanup(run_state *s)
{
    for (int k = 0; s->jobs && k < s->njob; k++) {
        free(s->jobs[k].path);
        free(s->jobs[k].meta);
    }
    free(s->jobs);
    if (s->ds) msk_dataset_close_read(s->ds);
}

int trainer_run(const trainer_run_options *o, msk_error *err)
{
#ifdef _OPENMP
    if (o->threads > 0) omp_set_num_threads(o->threads);
#endif
    run_state s;
    memset(&s, 0, sizeof s);
    s.o = o;
    s.start = msk_seconds();
    s.interval = isatty(STDERR_FILENO) ? REPORT_TTY : REPORT_LOG;
    msk_ranks_start(&s.rank, &s.nrank);
#ifdef _OPENMP
    s.threads = omp_get_max_threads();
#else
    s.threads = 1;
#endif
    int status = MSK_OK;
    if (!(s.ds = msk_dataset_open(o->data_path, err))) status = MSK_FAIL;
    if (!status) status = msk_sha256_file(o->data_path, s.sha, err);
    if (!status) {
        s.model_sha = msk_dataset_attribute(s.ds, "model_sha256");
        status = select_muscles(&s, err);
    }
    if (!status) status = make_dirs(o->out_dir, err);
    if (!status) status = check_existing(&s, err);
    status = msk_ranks_agree(s.nrank, status, err);
    if (!status) status = train_all(&s, err);
    if (s.rank != 0) { /* the summary is rank 0's */
        cleanup(&s);
        msk_ranks_stop(s.nrank);
        return status;
    }
    if (!status) status = add_kept(&s, err);
    double wall = msk_seconds() - s.start;
    int keep = !status && summaries_current(&s);
    if (!status && !keep) status = write_summary(&s, "training.json", write_json, wall, err);
    if (!status && !keep) status = write_summary(&s, "training.tsv", write_tsv, wall, err);
    if (keep) fprintf(stderr, "trainer run: nothing trained or re-recorded: training.json and training.tsv kept\n");
    if (!status)
        fprintf(stderr, "trainer run: %d muscles trained, %d skipped, %.1f s; summary of %d in %s%straining.json\n",
                s.ntrain, s.nskipped, wall, s.njob, o->out_dir,
                o->out_dir[0] && o->out_dir[strlen(o->out_dir) - 1] == '/' ? "" : "/");
    cleanup(&s);
    msk_ranks_stop(s.nrank);
    return status;
}
