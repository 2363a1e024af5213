/* run.c - `sampler run`: l_mt and moment arms of every selected muscle over
 * random poses of many randomly scaled models.
 *
 * Models are processed in fixed chunks. Each chunk is computed in parallel
 * (OpenMP over models, then over muscle x model tasks) and saved as one part
 * file (written to a temporary name, then renamed) in OUT.parts/, so a killed
 * run loses at most the chunk in progress and --resume picks up the rest. When
 * every part exists, one thread assembles the HDF5 file (OUT.tmp, renamed to
 * OUT). Every random number is a pure function of (seed, model, muscle,
 * sample), so the bytes do not depend on thread count, order or restarts.
 *
 * Under MPI (built with MSK_MPI, started by mpirun with N > 1 ranks) rank r
 * computes the chunks c with c % N == r into the same OUT.parts/; after a
 * barrier (an all-reduce of the ranks' status) rank 0 assembles the file from
 * the parts exactly as a single process does, so the bytes are the same.
 * libhdf5 stays serial: only rank 0 opens the HDF5 file. Progress is printed
 * by rank 0 (its own share of the chunks). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "msk/dataset.h"
#include "msk/io.h"
#include "msk/kinematics.h"
#include "msk/osim.h"
#include "msk/path.h"
#include "msk/progress.h"
#include "msk/ranks.h"
#include "msk/rng.h"
#include "msk/scale.h"
#include "msk/sha256.h"
#include "msk/plan.h"
#include "run.h"
#ifdef MSK_HAVE_MPI
#include <mpi.h>
#endif

enum { STREAM_FACTORS = 1, STREAM_POSE = 2 };
#define PART_MAGIC "MSKPART1"
#define CHUNK_BYTES (32u << 20) /* target size of one chunk's samples */
#define MAX_MUSCLE_COORDS 64

/* One muscle's share of the run. */
typedef struct muscle_job {
    int muscle;               /* index in the model                      */
    int ncoord, nbody, njoint;
    const int *coords, *bodies;
    int *joints;              /* kinematic chain of its bodies           */
    int nin, nout;
    int64_t nsample, base, extra; /* model i gets base + (i < extra)      */
    double *lo, *hi;          /* pose range per coordinate               */
    char **names;             /* nin input then nout output column names */
    char **units;             /* nin input units                         */
} muscle_job;

typedef struct run_state {
    const run_options *opt;
    msk_model *model;
    msk_plan plan;
    char sha[65];
    int njob;
    muscle_job *jobs;
    double *factors;          /* nmodel x 3 ngroup                       */
    int chunk_models, nchunk;
    uint64_t fingerprint;
    char *parts_dir;
    size_t chunk_doubles;     /* capacity of the chunk buffer            */
    int rank, nrank;          /* MPI: this rank and the number of ranks  */
} run_state;

/* ---- MPI ------------------------------------------------------------------ */

/* ---- samples per model --------------------------------------------------- */
static int64_t model_start(const muscle_job *j, int64_t i)
{
    return i * j->base + (i < j->extra ? i : j->extra);
}

static int64_t model_count(const muscle_job *j, int64_t i)
{
    return j->base + (i < j->extra ? 1 : 0);
}

/* ---- small utilities ---------------------------------------------------- */
static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 0x100000001b3ULL;
    return h;
}

#define FNV_OFFSET 0xcbf29ce484222325ULL

static char *format_string(const char *fmt, const char *a, const char *b)
{
    size_t n = strlen(fmt) + strlen(a) + strlen(b) + 1;
    char *s = malloc(n);
    if (s) snprintf(s, n, fmt, a, b);
    return s;
}

static void free_strings(char **s, int n)
{
    for (int i = 0; s && i < n; i++) free(s[i]);
    free(s);
}

/* ---- set-up --------------------------------------------------------------- */
static int job_names(const msk_model *m, muscle_job *j)
{
    j->names = calloc((size_t)(j->nin + j->nout), sizeof *j->names);
    j->units = calloc((size_t)j->nin, sizeof *j->units);
    if (!j->names || !j->units) return MSK_FAIL;
    const char *axes[3] = {"x", "y", "z"};
    int c = 0;
    for (int b = 0; b < j->nbody; b++)
        for (int e = 0; e < 3; e++, c++) {
            char body[512];
            snprintf(body, sizeof body, "%s.%s", MSK_NAME(m, m->bodies[j->bodies[b]].name), axes[e]);
            j->names[c] = format_string("scale.%s%s", body, "");
            j->units[c] = strdup("1");
        }
    const char *mname = MSK_NAME(m, m->muscles[j->muscle].name);
    for (int k = 0; k < j->ncoord; k++, c++) {
        int coord = j->coords[k];
        j->names[c] = strdup(MSK_NAME(m, m->coords[coord].name));
        j->units[c] = strdup(msk_coordinate_unit(m, coord));
    }
    j->names[c++] = format_string("%s%s", mname, ".length");
    for (int k = 0; k < j->ncoord; k++, c++)
        j->names[c] = format_string("%s.moment_arm.%s", mname, MSK_NAME(m, m->coords[j->coords[k]].name));
    for (int i = 0; i < j->nin + j->nout; i++)
        if (!j->names[i] || (i < j->nin && !j->units[i])) return MSK_FAIL;
    return MSK_OK;
}

static int setup_job(run_state *s, muscle_job *j, int muscle, msk_error *err)
{
    const msk_model *m = s->model;
    const msk_muscle *mu = &m->muscles[muscle];
    j->muscle = muscle;
    j->ncoord = mu->ncoord;
    j->coords = m->muscle_coords + mu->coord_adr;
    j->nbody = mu->nbody;
    j->bodies = m->muscle_bodies + mu->body_adr;
    if (j->ncoord < 1 || j->ncoord > MAX_MUSCLE_COORDS)
        return msk_error_set(err, "muscle '%s' spans %d coordinates (1..%d supported)",
                             MSK_NAME(m, mu->name), j->ncoord, MAX_MUSCLE_COORDS);
    j->lo = malloc(sizeof *j->lo * (size_t)j->ncoord);
    j->hi = malloc(sizeof *j->hi * (size_t)j->ncoord);
    j->joints = malloc(sizeof *j->joints * (size_t)(m->njoint + 1));
    if (!j->lo || !j->hi || !j->joints) return msk_error_set(err, "out of memory");
    for (int k = 0; k < j->ncoord; k++) {
        int c = j->coords[k];
        if (!s->plan.has_range[c])
            return msk_error_set(err, "plan: coordinate '%s' of muscle '%s' has no range",
                                 MSK_NAME(m, m->coords[c].name), MSK_NAME(m, mu->name));
        j->lo[k] = s->plan.range_lo[c];
        j->hi[k] = s->plan.range_hi[c];
    }
    j->njoint = msk_kinematics_chain(m, j->nbody, j->bodies, j->joints);
    if (j->njoint < 0) return msk_error_set(err, "out of memory");
    j->nin = 3 * j->nbody + j->ncoord;
    j->nout = 1 + j->ncoord;
    j->nsample = msk_plan_samples(&s->plan, j->ncoord);
    j->base = j->nsample / s->plan.nmodel;
    j->extra = j->nsample % s->plan.nmodel;
    if (job_names(m, j)) return msk_error_set(err, "out of memory");
    return MSK_OK;
}

/* Muscles in model order: all, or those listed. */
static int select_muscles(run_state *s, msk_error *err)
{
    const msk_model *m = s->model;
    unsigned char *chosen = calloc((size_t)m->nmuscle + 1, 1);
    if (!chosen) return msk_error_set(err, "out of memory");
    int status = MSK_OK;
    if (!s->opt->muscles) memset(chosen, 1, (size_t)m->nmuscle);
    else {
        char *list = strdup(s->opt->muscles), *save = NULL;
        for (char *name = list ? strtok_r(list, ",", &save) : NULL; name && !status;
             name = strtok_r(NULL, ",", &save)) {
            int i = msk_model_muscle(m, name);
            if (i < 0) status = msk_error_set(err, "--muscles: unknown muscle '%s'", name);
            else chosen[i] = 1;
        }
        if (!list) status = msk_error_set(err, "out of memory");
        free(list);
    }
    s->jobs = calloc((size_t)m->nmuscle + 1, sizeof *s->jobs);
    if (!status && !s->jobs) status = msk_error_set(err, "out of memory");
    /* A muscle whose path no sampled coordinate moves (its coordinates all
       locked, say) has a constant length: no samples, no network. Left
       out with a note when all muscles are sampled, an error when listed. */
    for (int i = 0; i < m->nmuscle && !status; i++) {
        if (!chosen[i]) continue;
        if (m->muscles[i].ncoord == 0 && !s->opt->muscles) {
            if (s->rank == 0)
                fprintf(stderr, "sampler run: note: muscle '%s' is left out: no unlocked coordinate moves its path\n",
                        MSK_NAME(m, m->muscles[i].name));
            continue;
        }
        status = setup_job(s, &s->jobs[s->njob++], i, err);
    }
    free(chosen);
    if (!status && s->njob == 0) status = msk_error_set(err, "--muscles: no muscle selected");
    return status;
}

/* Factor triples of every group for every model. */
static int draw_factors(run_state *s, msk_error *err)
{
    int ncol = 3 * s->plan.ngroup, nm = s->plan.nmodel;
    s->factors = malloc(sizeof *s->factors * (size_t)(ncol > 0 ? ncol : 1) * (size_t)nm);
    if (!s->factors) return msk_error_set(err, "out of memory");
    double lo = s->plan.factor_lo, hi = s->plan.factor_hi;
    for (int i = 0; i < nm; i++) {
        double *row = s->factors + (size_t)i * ncol;
        msk_rng_uniform(s->opt->seed, STREAM_FACTORS, (uint32_t)i, 0, 0, ncol, row);
        for (int c = 0; c < ncol; c++) row[c] = lo + (hi - lo) * row[c];
    }
    return MSK_OK;
}

/* Per-body factors (nbody x 3) of model i. */
static void body_factors(const run_state *s, int i, double *f)
{
    const double *row = s->factors + (size_t)i * 3 * s->plan.ngroup;
    for (int b = 0; b < s->model->nbody; b++) {
        int g = s->plan.body_group[b];
        for (int e = 0; e < 3; e++) f[3 * b + e] = g >= 0 ? row[3 * g + e] : 1.0;
    }
}

/* ---- chunk layout (identical in memory and in the part file) ----------- */
typedef struct chunk_layout {
    int begin, end;           /* models [begin, end)                    */
    size_t ndouble;           /* doubles after the part header          */
} chunk_layout;

static chunk_layout layout_of(const run_state *s, int c)
{
    chunk_layout l = {c * s->chunk_models, (c + 1) * s->chunk_models, 0};
    if (l.end > s->plan.nmodel) l.end = s->plan.nmodel;
    for (int k = 0; k < s->njob; k++) {
        const muscle_job *j = &s->jobs[k];
        int64_t rows = model_start(j, l.end) - model_start(j, l.begin);
        l.ndouble += (size_t)(l.end - l.begin) + (size_t)rows * (size_t)(j->nin + j->nout);
    }
    return l;
}

/* Offsets of job k's default lengths, inputs and outputs in a chunk buffer. */
static void job_offsets(const run_state *s, const chunk_layout *l, int k, size_t off[3])
{
    size_t o = 0;
    for (int q = 0; q <= k; q++) {
        const muscle_job *j = &s->jobs[q];
        int64_t rows = model_start(j, l->end) - model_start(j, l->begin);
        off[0] = o;
        off[1] = o + (size_t)(l->end - l->begin);
        off[2] = off[1] + (size_t)rows * (size_t)j->nin;
        o = off[2] + (size_t)rows * (size_t)j->nout;
    }
}

static void choose_chunks(run_state *s)
{
    size_t per_model = 1;
    for (int k = 0; k < s->njob; k++) {
        const muscle_job *j = &s->jobs[k];
        per_model += (size_t)(8 * (j->base + 1) * (j->nin + j->nout) + 8);
    }
    size_t models = CHUNK_BYTES / per_model;
    /* Tuning and test knob; the output bytes do not depend on it. */
    const char *env = getenv("MSK_SAMPLER_CHUNK_MODELS");
    if (env && atoi(env) > 0) models = (size_t)atoi(env);
    s->chunk_models = models < 1 ? 1 : (models > (size_t)s->plan.nmodel ? s->plan.nmodel : (int)models);
    s->nchunk = (s->plan.nmodel + s->chunk_models - 1) / s->chunk_models;
}

/* Everything that determines the bytes of the result. */
static void compute_fingerprint(run_state *s)
{
    uint64_t h = FNV_OFFSET;
    h = fnv1a(h, MSK_VERSION, strlen(MSK_VERSION));
    h = fnv1a(h, s->sha, 64);
    h = fnv1a(h, s->plan.text, strlen(s->plan.text));
    h = fnv1a(h, &s->opt->seed, sizeof s->opt->seed);
    h = fnv1a(h, &s->chunk_models, sizeof s->chunk_models);
    for (int k = 0; k < s->njob; k++) h = fnv1a(h, &s->jobs[k].muscle, sizeof(int));
    s->fingerprint = h;
}

/* ---- computing a chunk ------------------------------------------------- */
static void sample_block(const run_state *s, const msk_model *scaled, msk_data *d,
                         const muscle_job *j, int i, const double *bf, double *in, double *out)
{
    double u[MAX_MUSCLE_COORDS];
    int64_t n = model_count(j, i);
    for (int64_t r = 0; r < n; r++) {
        double *row_in = in + r * j->nin, *row_out = out + r * j->nout;
        msk_rng_uniform(s->opt->seed, STREAM_POSE, (uint32_t)i, (uint32_t)j->muscle, (uint32_t)r, j->ncoord, u);
        for (int b = 0; b < j->nbody; b++)
            for (int e = 0; e < 3; e++) row_in[3 * b + e] = bf[3 * j->bodies[b] + e];
        for (int k = 0; k < j->ncoord; k++) {
            double q = j->lo[k] + (j->hi[k] - j->lo[k]) * u[k];
            d->q[j->coords[k]] = q;
            row_in[3 * j->nbody + k] = q;
        }
        msk_kinematics_joints(scaled, d, j->njoint, j->joints);
        row_out[0] = msk_path_length(scaled, d, j->muscle, j->ncoord, j->coords, row_out + 1);
    }
    /* Leave the pose as found so the next task starts from the defaults. */
    for (int k = 0; k < j->ncoord; k++) d->q[j->coords[k]] = scaled->coords[j->coords[k]].default_value;
}

typedef struct chunk_work {
    msk_model **scaled;       /* chunk_models                            */
    double *bf;               /* chunk_models x nbody x 3                */
    msk_data **data;          /* per thread                              */
    int nthread;
    double *buffer;           /* chunk_doubles                           */
} chunk_work;

static int scale_chunk(const run_state *s, const chunk_layout *l, chunk_work *w, double *buf,
                       msk_error *err)
{
    int nm = l->end - l->begin, failed = 0, nbody = s->model->nbody;
    size_t off[3];
#pragma omp parallel for schedule(dynamic, 1) reduction(| : failed)
    for (int t = 0; t < nm; t++) {
        double *bf = w->bf + (size_t)t * 3 * nbody;
        body_factors(s, l->begin + t, bf);
        msk_model_destroy(w->scaled[t]);
        w->scaled[t] = msk_scale(s->model, bf, 0.0, NULL);
        if (!w->scaled[t]) failed = 1;
    }
    if (failed) return msk_error_set(err, "scaling failed (out of memory?)");
    /* l_mt at the default pose of every scaled model, per muscle. */
    msk_data *d = w->data[0];
    for (int t = 0; t < nm; t++) {
        msk_data_default_pose(w->scaled[t], d);
        msk_kinematics(w->scaled[t], d);
        for (int k = 0; k < s->njob; k++) {
            job_offsets(s, l, k, off);
            double dummy[MAX_MUSCLE_COORDS];
            buf[off[0] + (size_t)t] = msk_path_length(w->scaled[t], d, s->jobs[k].muscle, 0, NULL, dummy);
        }
    }
    return MSK_OK;
}

static int compute_chunk(const run_state *s, const chunk_layout *l, chunk_work *w, msk_error *err)
{
    double *buf = w->buffer;
    if (scale_chunk(s, l, w, buf, err)) return MSK_FAIL;
    int nm = l->end - l->begin, ntask = nm * s->njob, nbody = s->model->nbody;
#pragma omp parallel for schedule(dynamic, 4)
    for (int task = 0; task < ntask; task++) {
        int k = task / nm, t = task % nm, i = l->begin + t;
#ifdef _OPENMP
        msk_data *d = w->data[omp_get_thread_num()];
#else
        msk_data *d = w->data[0];
#endif
        const muscle_job *j = &s->jobs[k];
        size_t off[3];
        job_offsets(s, l, k, off);
        int64_t row = model_start(j, i) - model_start(j, l->begin);
        sample_block(s, w->scaled[t], d, j, i, w->bf + (size_t)t * 3 * nbody,
                     buf + off[1] + (size_t)row * j->nin, buf + off[2] + (size_t)row * j->nout);
    }
    return MSK_OK;
}

/* ---- part files ---------------------------------------------------------- */
typedef struct part_header {
    char magic[8];
    uint64_t fingerprint;
    uint32_t chunk, begin, end, njob;
} part_header;

static char *part_path(const run_state *s, int c)
{
    char name[32];
    snprintf(name, sizeof name, "chunk-%06d.bin", c);
    return format_string("%s/%s", s->parts_dir, name);
}

static part_header header_of(const run_state *s, const chunk_layout *l, int c)
{
    part_header h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, PART_MAGIC, 8);
    h.fingerprint = s->fingerprint;
    h.chunk = (uint32_t)c;
    h.begin = (uint32_t)l->begin;
    h.end = (uint32_t)l->end;
    h.njob = (uint32_t)s->njob;
    return h;
}

static int write_part(const run_state *s, int c, const chunk_layout *l, const double *buf, msk_error *err)
{
    char *path = part_path(s, c), *tmp = path ? format_string("%s%s", path, ".tmp") : NULL;
    if (!tmp) { free(path); return msk_error_set(err, "out of memory"); }
    part_header h = header_of(s, l, c);
    uint64_t sum = fnv1a(fnv1a(FNV_OFFSET, &h, sizeof h), buf, l->ndouble * sizeof *buf);
    FILE *f = fopen(tmp, "wb");
    int ok = f && fwrite(&h, sizeof h, 1, f) == 1 &&
             fwrite(buf, sizeof *buf, l->ndouble, f) == l->ndouble && fwrite(&sum, sizeof sum, 1, f) == 1;
    int saved = errno;
    if (f && fclose(f) != 0 && ok) { ok = 0; saved = errno; }
    if (ok && rename(tmp, path) != 0) { ok = 0; saved = errno; }
    int status = ok ? MSK_OK : msk_error_set(err, "%s: cannot write: %s", tmp, strerror(saved));
    if (!ok) remove(tmp);
    free(path);
    free(tmp);
    return status;
}

/* Reads a part into buf; 0 if valid, -1 if missing or invalid. */
static int read_part(const run_state *s, int c, const chunk_layout *l, double *buf)
{
    char *path = part_path(s, c);
    FILE *f = path ? fopen(path, "rb") : NULL;
    free(path);
    if (!f) return -1;
    part_header h, want = header_of(s, l, c);
    uint64_t sum = 0;
    int ok = fread(&h, sizeof h, 1, f) == 1 && memcmp(&h, &want, sizeof h) == 0 &&
             fread(buf, sizeof *buf, l->ndouble, f) == l->ndouble && fread(&sum, sizeof sum, 1, f) == 1 &&
             fgetc(f) == EOF;
    fclose(f);
    return ok && sum == fnv1a(fnv1a(FNV_OFFSET, &h, sizeof h), buf, l->ndouble * sizeof *buf) ? 0 : -1;
}

static int remove_parts(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return errno == ENOENT ? MSK_OK : MSK_FAIL;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
            char *p = format_string("%s/%s", dir, e->d_name);
            if (p) remove(p);
            free(p);
        }
    closedir(d);
    return rmdir(dir) == 0 ? MSK_OK : MSK_FAIL;
}

/* The manifest names the run the parts belong to. */
static int check_or_create_parts(run_state *s, msk_error *err)
{
    const run_options *o = s->opt;
    struct stat st;
    char *manifest = format_string("%s/%s", s->parts_dir, "run.txt");
    if (!manifest) return msk_error_set(err, "out of memory");
    int status = MSK_OK;
    if (stat(s->parts_dir, &st) == 0) {
        if (o->force && !o->resume) {
            if (remove_parts(s->parts_dir))
                status = msk_error_set(err, "%s: cannot remove the parts of an earlier run", s->parts_dir);
        } else if (!o->resume) {
            status = msk_error_set(err, "%s exists (an interrupted run): use --resume to continue it or --force to start over",
                                   s->parts_dir);
        } else {
            FILE *f = fopen(manifest, "r");
            unsigned long long fp = 0;
            int matched = f && fscanf(f, "fingerprint %llx", &fp) == 1 && fp == s->fingerprint;
            if (f) fclose(f);
            if (!matched)
                status = msk_error_set(err, "%s: --resume: the parts were made with other settings (model, plan, seed, muscles or version); use --force to start over",
                                       s->parts_dir);
        }
    }
    if (status == MSK_OK && stat(s->parts_dir, &st) != 0) {
        FILE *f = NULL;
        if (mkdir(s->parts_dir, 0777) != 0 || !(f = fopen(manifest, "w")) ||
            fprintf(f, "fingerprint %016llx\nmodel %s\nsha256 %s\nseed %llu\n", (unsigned long long)s->fingerprint,
                    o->model_path, s->sha, (unsigned long long)o->seed) < 0 || fclose(f) != 0)
            status = msk_error_set(err, "%s: cannot create: %s", s->parts_dir, strerror(errno));
    }
    free(manifest);
    return status;
}

/* ---- assembling the HDF5 file ------------------------------------------ */
static msk_dataset *create_dataset(const run_state *s, const char *path, msk_error *err)
{
    const msk_model *m = s->model;
    const char **bodies = malloc(sizeof *bodies * (size_t)m->nbody);
    if (!bodies) { msk_error_set(err, "out of memory"); return NULL; }
    for (int b = 0; b < m->nbody; b++) bodies[b] = MSK_NAME(m, m->bodies[b].name);
    msk_dataset_header h = {MSK_VERSION, msk_file_name(s->opt->model_path), s->sha, s->plan.text, s->opt->seed,
                            s->plan.nmodel, s->plan.ngroup, (const char *const *)s->plan.group_names,
                            m->nbody, bodies, s->plan.body_group, s->factors};
    msk_dataset *ds = msk_dataset_create(path, &h, err);
    free(bodies);
    return ds;
}

/* Default lengths of every job and model, gathered from the parts. */
static int gather_default_lengths(const run_state *s, double *buf, double *lengths, msk_error *err)
{
    for (int c = 0; c < s->nchunk; c++) {
        chunk_layout l = layout_of(s, c);
        if (read_part(s, c, &l, buf))
            return msk_error_set(err, "%s: part %d is missing or damaged; run again with --resume", s->parts_dir, c);
        for (int k = 0; k < s->njob; k++) {
            size_t off[3];
            job_offsets(s, &l, k, off);
            memcpy(lengths + (size_t)k * s->plan.nmodel + l.begin, buf + off[0],
                   sizeof *lengths * (size_t)(l.end - l.begin));
        }
    }
    return MSK_OK;
}

/* The range each input of a job is drawn from: the plan's factor range for
 * a body in a group (1 for an unscaled body), the coordinate's pose range. */
static void job_domain(const run_state *s, const muscle_job *j, double *lo, double *hi)
{
    int i = 0;
    for (int b = 0; b < j->nbody; b++)
        for (int e = 0; e < 3; e++, i++) {
            int scaled = s->plan.body_group[j->bodies[b]] >= 0;
            lo[i] = scaled ? s->plan.factor_lo : 1.0;
            hi[i] = scaled ? s->plan.factor_hi : 1.0;
        }
    for (int k = 0; k < j->ncoord; k++, i++) {
        lo[i] = j->lo[k];
        hi[i] = j->hi[k];
    }
}

static int add_muscles(const run_state *s, msk_dataset *ds, double *buf, msk_error *err)
{
    double *lengths = malloc(sizeof *lengths * (size_t)s->plan.nmodel * (size_t)s->njob);
    if (!lengths) return msk_error_set(err, "out of memory");
    int status = gather_default_lengths(s, buf, lengths, err);
    for (int k = 0; k < s->njob && !status; k++) {
        const muscle_job *j = &s->jobs[k];
        double *lo = malloc(sizeof *lo * 3 * (size_t)j->nin), *hi = lo + j->nin, *def = hi + j->nin;
        if (!lo) {
            status = msk_error_set(err, "out of memory");
            break;
        }
        job_domain(s, j, lo, hi);
        for (int i = 0; i < j->nin; i++)
            def[i] = i < 3 * j->nbody ? 1.0 : s->model->coords[j->coords[i - 3 * j->nbody]].default_value;
        msk_dataset_muscle mu = {MSK_NAME(s->model, s->model->muscles[j->muscle].name), j->nsample, j->nin,
                                 j->nout, (const char *const *)j->names, (const char *const *)j->units,
                                 (const char *const *)(j->names + j->nin),
                                 lengths + (size_t)k * s->plan.nmodel, lo, hi, def};
        if (msk_dataset_add_muscle(ds, &mu, err) < 0) status = MSK_FAIL;
        free(lo);
    }
    free(lengths);
    return status;
}

static int write_chunk_rows(const run_state *s, msk_dataset *ds, int c, double *buf, int32_t *model,
                            msk_error *err)
{
    chunk_layout l = layout_of(s, c);
    if (read_part(s, c, &l, buf))
        return msk_error_set(err, "%s: part %d is missing or damaged; run again with --resume", s->parts_dir, c);
    for (int k = 0; k < s->njob; k++) {
        const muscle_job *j = &s->jobs[k];
        size_t off[3];
        job_offsets(s, &l, k, off);
        int64_t row0 = model_start(j, l.begin), nrow = model_start(j, l.end) - row0;
        for (int i = l.begin; i < l.end; i++)
            for (int64_t r = model_start(j, i); r < model_start(j, i) + model_count(j, i); r++)
                model[r - row0] = i;
        if (msk_dataset_write_rows(ds, k, row0, nrow, buf + off[1], buf + off[2], model, err)) return MSK_FAIL;
    }
    return MSK_OK;
}

static int assemble(const run_state *s, double *buf, msk_error *err)
{
    char *tmp = format_string("%s%s", s->opt->out_path, ".tmp");
    int64_t most = 1; /* rows of the largest muscle block of any chunk */
    for (int c = 0; c < s->nchunk; c++) {
        chunk_layout l = layout_of(s, c);
        for (int k = 0; k < s->njob; k++) {
            int64_t rows = model_start(&s->jobs[k], l.end) - model_start(&s->jobs[k], l.begin);
            if (rows > most) most = rows;
        }
    }
    int32_t *model = malloc(sizeof *model * (size_t)most);
    msk_dataset *ds = tmp && model ? create_dataset(s, tmp, err) : NULL;
    int status = ds ? add_muscles(s, ds, buf, err) : MSK_FAIL;
    if (!tmp || !model) status = msk_error_set(err, "out of memory");
    msk_progress p;
    msk_progress_start(&p, "assembling", s->nchunk, "chunks");
    for (int c = 0; c < s->nchunk && !status; c++) {
        status = write_chunk_rows(s, ds, c, buf, model, err);
        msk_progress_update(&p, c + 1);
    }
    if (ds && msk_dataset_close(ds, status ? NULL : err)) status = MSK_FAIL;
    if (!status && rename(tmp, s->opt->out_path) != 0)
        status = msk_error_set(err, "%s: cannot rename to %s: %s", tmp, s->opt->out_path, strerror(errno));
    if (status && tmp) remove(tmp);
    free(tmp);
    free(model);
    return status;
}

/* ---- the run --------------------------------------------------------------- */
static int create_work(const run_state *s, chunk_work *w)
{
#ifdef _OPENMP
    w->nthread = omp_get_max_threads();
#else
    w->nthread = 1;
#endif
    w->scaled = calloc((size_t)s->chunk_models, sizeof *w->scaled);
    w->bf = malloc(sizeof *w->bf * 3 * (size_t)s->model->nbody * (size_t)s->chunk_models);
    w->data = calloc((size_t)w->nthread, sizeof *w->data);
    w->buffer = malloc(sizeof *w->buffer * (s->chunk_doubles ? s->chunk_doubles : 1));
    if (!w->scaled || !w->bf || !w->data || !w->buffer) return MSK_FAIL;
    for (int t = 0; t < w->nthread; t++)
        if (!(w->data[t] = msk_data_create(s->model))) return MSK_FAIL;
    return MSK_OK;
}

static void destroy_work(const run_state *s, chunk_work *w)
{
    for (int t = 0; w->scaled && t < s->chunk_models; t++) msk_model_destroy(w->scaled[t]);
    for (int t = 0; w->data && t < w->nthread; t++) msk_data_destroy(w->data[t]);
    free(w->scaled);
    free(w->bf);
    free(w->data);
    free(w->buffer);
}

/* Test hook: MSK_SAMPLER_KILL_AFTER=N kills the process (SIGKILL) after N
 * new parts, to test that an interrupted run resumes to the same bytes. */
static void maybe_kill(int written)
{
    const char *v = getenv("MSK_SAMPLER_KILL_AFTER");
    if (v && *v && written >= atoi(v)) raise(SIGKILL);
}

static int compute_all(run_state *s, chunk_work *w, msk_error *err)
{
    int64_t total = 0, done = 0;
    for (int c = s->rank; c < s->nchunk; c += s->nrank) {
        chunk_layout l = layout_of(s, c);
        for (int k = 0; k < s->njob; k++)
            total += model_start(&s->jobs[k], l.end) - model_start(&s->jobs[k], l.begin);
    }
    msk_progress p;
    if (s->rank == 0) msk_progress_start(&p, s->nrank > 1 ? "sampling (rank 0)" : "sampling", (double)total, "samples");
    int written = 0;
    for (int c = s->rank; c < s->nchunk; c += s->nrank) {
        chunk_layout l = layout_of(s, c);
        if (!(s->opt->resume && read_part(s, c, &l, w->buffer) == 0)) {
            if (compute_chunk(s, &l, w, err) || write_part(s, c, &l, w->buffer, err)) return MSK_FAIL;
            maybe_kill(++written);
        }
        for (int k = 0; k < s->njob; k++)
            done += model_start(&s->jobs[k], l.end) - model_start(&s->jobs[k], l.begin);
        if (s->rank == 0) msk_progress_update(&p, (double)done);
    }
    if (s->rank == 0) msk_progress_finish(&p, (double)done);
    return MSK_OK;
}

static int prepare(run_state *s, msk_error *err)
{
    const run_options *o = s->opt;
    struct stat st;
    if (stat(o->out_path, &st) == 0 && !o->force)
        return msk_error_set(err, "%s exists: use --force to overwrite it", o->out_path);
    if (!(s->model = msk_osim_read(o->model_path, err))) return MSK_FAIL;
    if (msk_sha256_file(o->model_path, s->sha, err)) return MSK_FAIL;
    if (msk_plan_load(&s->plan, o->plan_path, s->model, err)) return MSK_FAIL;
    if (msk_plan_topology(&s->plan, s->model, err)) return MSK_FAIL;
    if (o->nmodel > 0 && msk_plan_set_models(&s->plan, s->model, o->nmodel, err)) return MSK_FAIL;
    if (select_muscles(s, err) || draw_factors(s, err)) return MSK_FAIL;
    choose_chunks(s);
    for (int c = 0; c < s->nchunk; c++) {
        chunk_layout l = layout_of(s, c);
        if (l.ndouble > s->chunk_doubles) s->chunk_doubles = l.ndouble;
    }
    compute_fingerprint(s);
    s->parts_dir = format_string("%s%s", o->out_path, ".parts");
    if (!s->parts_dir) return msk_error_set(err, "out of memory");
    /* One rank checks, clears or creates the parts directory. */
    return s->rank == 0 ? check_or_create_parts(s, err) : MSK_OK;
}

static void cleanup(run_state *s)
{
    for (int k = 0; s->jobs && k < s->njob; k++) {
        muscle_job *j = &s->jobs[k];
        free(j->lo);
        free(j->hi);
        free(j->joints);
        free_strings(j->names, j->nin + j->nout);
        free_strings(j->units, j->nin);
    }
    free(s->jobs);
    free(s->factors);
    free(s->parts_dir);
    msk_plan_free(&s->plan);
    msk_model_destroy(s->model);
}

int sampler_run(const run_options *o, msk_error *err)
{
#ifdef _OPENMP
    if (o->threads > 0) omp_set_num_threads(o->threads);
#endif
    run_state s;
    memset(&s, 0, sizeof s);
    s.opt = o;
    chunk_work w;
    memset(&w, 0, sizeof w);
    msk_ranks_start(&s.rank, &s.nrank);
    int status = msk_ranks_agree(s.nrank, prepare(&s, err), err);
    if (!status && create_work(&s, &w)) status = msk_error_set(err, "out of memory");
    if (!status) status = compute_all(&s, &w, err);
    status = msk_ranks_agree(s.nrank, status, err); /* every part is written */
    if (!status && s.rank == 0) {
        status = assemble(&s, w.buffer, err);
        if (!status && remove_parts(s.parts_dir))
            fprintf(stderr, "sampler run: warning: could not remove %s\n", s.parts_dir);
    }
    destroy_work(&s, &w);
    cleanup(&s);
    msk_ranks_stop(s.nrank);
    return status;
}
