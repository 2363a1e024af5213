/* morphosim - the whole job in one command.
 *
 *   morphosim run --model M.osim [--work DIR] [--name NAME] [--quick] [--threads N] [--force]
 *
 * Runs the stage programs (found beside this executable's directory:
 * BUILD/morphosim/morphosim -> BUILD/sampler/sampler, ...) as child processes:
 *
 *   sampler run          -> DIR/data/NAME.h5
 *   trainer run          -> DIR/weights/NAME/
 *   validator run        -> DIR/reports/NAME/ (+ DIR/weights/NAME/vetted.json)
 *   optimizer capacity   -> DIR/reports/NAME/capacity/
 *
 * NAME defaults to the model file's stem (with "_quick" appended for --quick,
 * so a quick job never touches the full job's files). After a stage succeeds
 * it gets a stamp, OUTPUT.stamp (JSON: stage, command, SHA-256 of its inputs
 * and of its outputs, program version). On a re-run a stage whose stamp equals
 * the one it would write now is skipped (only hashing); otherwise it runs
 * again, with --resume where the stage supports it (sampler, trainer), so an
 * interrupted stage continues where it stopped, else with --force. --force
 * ignores the stamps and redoes every stage. */
#define _XOPEN_SOURCE 700
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "msk/cli.h"
#include "msk/progress.h"
#include "msk/io.h"
#include "msk/sha256.h"

extern char **environ;

enum { OPT_MODEL, OPT_WORK, OPT_NAME, OPT_THREADS, OPT_QUICK, OPT_FORCE, NOPT };
#define BIT(o) MSK_CLI_BIT(o)
#define FLAGS (BIT(OPT_QUICK) | BIT(OPT_FORCE))

static const char *const option_names[NOPT] = {"--model", "--work", "--name", "--threads", "--quick", "--force"};

#define PATH_SIZE 4096
#define MAX_ARGS 48

/* ---- small utilities ---------------------------------------------------- */
typedef struct arglist {
    int n;
    char *v[MAX_ARGS + 1];
} arglist;

static void arg_add(arglist *a, const char *s)
{
    if (a->n < MAX_ARGS) a->v[a->n++] = strdup(s);
    a->v[a->n] = NULL;
}

static void arg_free(arglist *a)
{
    for (int i = 0; i < a->n; i++) free(a->v[i]);
    a->n = 0;
    a->v[0] = NULL;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* mkdir -p. */
static int make_dirs(const char *path, msk_error *err)
{
    char p[PATH_SIZE];
    snprintf(p, sizeof p, "%s", path);
    for (char *q = p + 1; *q; q++) {
        if (*q != '/') continue;
        *q = '\0';
        mkdir(p, 0777);
        *q = '/';
    }
    mkdir(p, 0777);
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode))
        return msk_error_set(err, "%s: cannot create directory: %s", path, strerror(errno));
    return MSK_OK;
}

static int write_file(const char *path, const char *text, msk_error *err)
{
    char tmp[PATH_SIZE + 8];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    int ok = f && fputs(text, f) >= 0;
    if (f && fclose(f) != 0) ok = 0;
    if (ok && rename(tmp, path) != 0) ok = 0;
    if (!ok) {
        remove(tmp);
        return msk_error_set(err, "%s: cannot write: %s", path, strerror(errno));
    }
    return MSK_OK;
}

/* The whole file, malloc'ed (NULL if it cannot be read). */
static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, n = 0;
    char *s = malloc(cap);
    for (size_t got; s && (got = fread(s + n, 1, cap - n - 1, f)) > 0;) {
        n += got;
        if (cap - n < 2) {
            char *t = realloc(s, cap *= 2);
            if (!t) { free(s); s = NULL; }
            else s = t;
        }
    }
    fclose(f);
    if (s) s[n] = '\0';
    return s;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* SHA-256 of a directory's regular files: of the lines "NAME SHA256\n" in
 * name order, leaving out the names in `skip` (NULL-terminated), stamps and
 * temporary files. "none" when the directory does not exist or is empty. */
static int dir_digest(const char *dir, const char *const *skip, char hex[65], msk_error *err)
{
    strcpy(hex, "none");
    DIR *d = opendir(dir);
    if (!d) return MSK_OK;
    char **names = NULL;
    int n = 0, cap = 0, status = MSK_OK;
    for (struct dirent *e; (e = readdir(d));) {
        const char *nm = e->d_name;
        size_t len = strlen(nm);
        /* Stamps of later stages may sit inside an earlier stage's output
           (reports/NAME/capacity.stamp): never part of a digest. */
        int skipped = nm[0] == '.' || (len > 4 && strcmp(nm + len - 4, ".tmp") == 0) ||
                      (len > 6 && strcmp(nm + len - 6, ".stamp") == 0);
        for (int i = 0; skip && skip[i] && !skipped; i++) skipped = strcmp(nm, skip[i]) == 0;
        char path[PATH_SIZE];
        snprintf(path, sizeof path, "%s/%s", dir, nm);
        struct stat st;
        if (skipped || stat(path, &st) != 0 || !S_ISREG(st.st_mode)) continue;
        if (n == cap) {
            char **t = realloc(names, sizeof *names * (size_t)(cap = cap ? 2 * cap : 64));
            if (!t) { status = msk_error_set(err, "out of memory"); break; }
            names = t;
        }
        names[n++] = strdup(nm);
    }
    closedir(d);
    if (!status && n > 0) {
        qsort(names, (size_t)n, sizeof *names, by_name);
        size_t size = (size_t)n * (PATH_SIZE + 80), used = 0;
        char *listing = malloc(size);
        if (!listing) status = msk_error_set(err, "out of memory");
        for (int i = 0; i < n && !status; i++) {
            char path[PATH_SIZE], h[65];
            snprintf(path, sizeof path, "%s/%s", dir, names[i]);
            status = msk_sha256_file(path, h, err);
            if (!status) used += (size_t)snprintf(listing + used, size - used, "%s %s\n", names[i], h);
        }
        if (!status) msk_sha256_hex(listing, used, hex);
        free(listing);
    }
    for (int i = 0; i < n; i++) free(names[i]);
    free(names);
    return status;
}

static int file_digest(const char *path, char hex[65], msk_error *err)
{
    if (!exists(path)) {
        strcpy(hex, "none");
        return MSK_OK;
    }
    return msk_sha256_file(path, hex, err);
}

static void json_string(char *buf, size_t size, size_t *used, const char *s)
{
    if (*used + 1 >= size) return;
    buf[(*used)++] = '"';
    for (; *s && *used + 8 < size; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') *used += (size_t)snprintf(buf + *used, size - *used, "\\%c", c);
        else if (c < 0x20) *used += (size_t)snprintf(buf + *used, size - *used, "\\u%04x", c);
        else buf[(*used)++] = (char)c;
    }
    *used += (size_t)snprintf(buf + *used, size - *used, "\"");
}

/* ---- stages ------------------------------------------------------------ */
typedef struct pair {
    const char *key;
    char value[65];
} pair;

typedef struct stage {
    const char *name;          /* "sampler"                                */
    arglist cmd;               /* the canonical command (no --resume etc.) */
    char stamp[PATH_SIZE];
    pair inputs[4], outputs[4];
    int ninput, noutput;
    const char *status;        /* for the summary                          */
    double seconds;
} stage;

static char *stamp_text(const stage *s)
{
    size_t size = 65536, used = 0;
    char *b = malloc(size);
    if (!b) return NULL;
    used += (size_t)snprintf(b + used, size - used, "{\n  \"format\": \"morphosim-stamp\",\n  \"stage\": ");
    json_string(b, size, &used, s->name);
    used += (size_t)snprintf(b + used, size - used, ",\n  \"program_version\": \"%s\",\n  \"command\": [", MSK_VERSION);
    /* Paths by their file names only: inputs are identified by their
       SHA-256 below, so a job moved to another folder stays current. */
    for (int i = 0; i < s->cmd.n; i++) {
        used += (size_t)snprintf(b + used, size - used, "%s", i ? ", " : "");
        json_string(b, size, &used, msk_file_name(s->cmd.v[i]));
    }
    const pair *lists[2] = {s->inputs, s->outputs};
    int counts[2] = {s->ninput, s->noutput};
    const char *names[2] = {"inputs_sha256", "outputs_sha256"};
    used += (size_t)snprintf(b + used, size - used, "]");
    for (int l = 0; l < 2; l++) {
        used += (size_t)snprintf(b + used, size - used, ",\n  \"%s\": {", names[l]);
        for (int i = 0; i < counts[l]; i++)
            used += (size_t)snprintf(b + used, size - used, "%s\"%s\": \"%s\"", i ? ", " : "", lists[l][i].key,
                                     lists[l][i].value);
        used += (size_t)snprintf(b + used, size - used, "}");
    }
    used += (size_t)snprintf(b + used, size - used, "\n}\n");
    return b;
}

typedef struct job {
    const char *const *opt;
    char bindir[PATH_SIZE / 2]; /* BUILD/ (parent of morphosim/)             */
    char name[256];
    char model[PATH_SIZE], data[PATH_SIZE], plan[PATH_SIZE], weights[PATH_SIZE], reports[PATH_SIZE],
        capacity[PATH_SIZE];
    int quick, force;
    const char *threads;
    double hashing;            /* seconds spent hashing                     */
    stage stages[4];
    int nstage;
} job;

static void program_path(const job *j, const char *prog, char *out, size_t size)
{
    snprintf(out, size, "%s/%s/%s", j->bindir, prog, prog);
}

/* Runs argv (program first), extra flags appended; returns its exit status,
 * 128 + signal when killed, -1 when it cannot be started. */
static int spawn_wait(char *const *argv, int quiet)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (quiet) {
        posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
        posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
    }
    pid_t pid;
    fflush(stdout);
    fflush(stderr);
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return -1;
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return -1;
    if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
    return WEXITSTATUS(st);
}

static void print_command(const char *prefix, const arglist *a, const char *extra1, const char *extra2)
{
    fprintf(stderr, "%s", prefix);
    for (int i = 0; i < a->n; i++) fprintf(stderr, " %s", a->v[i]);
    if (extra1) fprintf(stderr, " %s", extra1);
    if (extra2) fprintf(stderr, " %s", extra2);
    fputc('\n', stderr);
}

/* Is the stage current? Compares the stamp on disk with the one it would
 * get now (inputs and outputs already hashed into s). */
static int current(const job *j, const stage *s)
{
    if (j->force) return 0;
    char *want = stamp_text(s), *have = read_text(s->stamp);
    int same = want && have && strcmp(want, have) == 0;
    free(want);
    free(have);
    return same;
}

/* Runs the stage's command with up to two extra flags; then the caller
 * hashes the outputs and writes the stamp. */
static int run_command(job *j, stage *s, const char *extra1, const char *extra2, msk_error *err)
{
    (void)j;
    arglist a = {0};
    for (int i = 0; i < s->cmd.n; i++) arg_add(&a, s->cmd.v[i]);
    if (extra1) arg_add(&a, extra1);
    if (extra2) arg_add(&a, extra2);
    if (j->threads) {
        arg_add(&a, "--threads");
        arg_add(&a, j->threads);
    }
    char prefix[64];
    snprintf(prefix, sizeof prefix, "morphosim: %s: running", s->name);
    print_command(prefix, &a, NULL, NULL);
    int rc = spawn_wait(a.v, 0);
    arg_free(&a);
    if (rc == 0) return MSK_OK;
    if (rc < 0) return msk_error_set(err, "%s: cannot start %s: %s", s->name, s->cmd.v[0], strerror(errno));
    if (rc > 128) return msk_error_set(err, "%s was killed (signal %d); run the same command again to resume", s->name, rc - 128);
    return msk_error_set(err, "%s failed (exit status %d; its message is above)", s->name, rc);
}

static int write_stamp(job *j, stage *s, msk_error *err)
{
    (void)j;
    char *text = stamp_text(s);
    if (!text) return msk_error_set(err, "out of memory");
    int status = write_file(s->stamp, text, err);
    free(text);
    return status;
}

static stage *new_stage(job *j, const char *name, const char *prog, const char *command, const char *stamp_of)
{
    stage *s = &j->stages[j->nstage++];
    memset(s, 0, sizeof *s);
    s->name = name;
    char path[PATH_SIZE];
    program_path(j, prog, path, sizeof path);
    arg_add(&s->cmd, path);
    arg_add(&s->cmd, command);
    snprintf(s->stamp, sizeof s->stamp, "%s.stamp", stamp_of);
    return s;
}

static void add_pair(pair *list, int *n, const char *key, const char *value)
{
    list[*n].key = key;
    snprintf(list[*n].value, sizeof list[*n].value, "%s", value);
    (*n)++;
}

static int hash_into(job *j, int (*fn)(const char *, char *, msk_error *), const char *path, char hex[65],
                     msk_error *err)
{
    double t = msk_seconds();
    int status = fn(path, hex, err);
    j->hashing += msk_seconds() - t;
    return status;
}

static int weights_digest(const char *dir, char hex[65], msk_error *err)
{
    static const char *const skip[] = {"vetted.json", NULL};
    return dir_digest(dir, skip, hex, err);
}

static int reports_digest(const char *dir, char hex[65], msk_error *err)
{
    return dir_digest(dir, NULL, hex, err);
}

/* sampler run: model (+ plan) -> dataset. */
static int stage_sampler(job *j, char data_sha[65], msk_error *err)
{
    stage *s = new_stage(j, "sampler", "sampler", "run", j->data);
    arg_add(&s->cmd, "--model");
    arg_add(&s->cmd, j->model);
    arg_add(&s->cmd, "--out");
    arg_add(&s->cmd, j->data);
    char sha[65];
    if (hash_into(j, msk_sha256_file, j->model, sha, err)) return MSK_FAIL;
    add_pair(s->inputs, &s->ninput, "model", sha);
    if (j->quick) {
        arg_add(&s->cmd, "--models");
        arg_add(&s->cmd, "40");
        arg_add(&s->cmd, "--plan");
        arg_add(&s->cmd, j->plan);
        static const char plan[] = "# morphosim run --quick: few samples per muscle\n"
                                   "samples 1 2000\nsamples 2 4000\nsamples 3 6000\n";
        char *have = read_text(j->plan); /* rewritten only when it differs */
        int same = have && strcmp(have, plan) == 0;
        free(have);
        if (!same && write_file(j->plan, plan, err)) return MSK_FAIL;
        if (hash_into(j, msk_sha256_file, j->plan, sha, err)) return MSK_FAIL;
        add_pair(s->inputs, &s->ninput, "plan", sha);
    }
    if (hash_into(j, file_digest, j->data, data_sha, err)) return MSK_FAIL;
    add_pair(s->outputs, &s->noutput, "dataset", data_sha);
    if (current(j, s)) {
        s->status = "skipped (up to date)";
        return MSK_OK;
    }
    double t = msk_seconds();
    char parts[PATH_SIZE + 8];
    snprintf(parts, sizeof parts, "%s.parts", j->data);
    int status;
    if (exists(parts) && !j->force) {
        /* An interrupted run: continue it (--force lets it replace an older
           file); parts of other settings are refused, then start over. */
        s->status = "resumed";
        status = run_command(j, s, "--resume", "--force", err);
        if (status && exists(parts)) {
            fprintf(stderr, "morphosim: sampler: could not resume (%s); starting over\n", err->message);
            s->status = "ran";
            status = run_command(j, s, "--force", NULL, err);
        }
    } else {
        s->status = "ran";
        status = run_command(j, s, exists(j->data) ? "--force" : NULL, NULL, err);
    }
    s->seconds = msk_seconds() - t;
    if (status) return status;
    s->noutput = 0;
    if (hash_into(j, msk_sha256_file, j->data, data_sha, err)) return MSK_FAIL;
    add_pair(s->outputs, &s->noutput, "dataset", data_sha);
    return write_stamp(j, s, err);
}

/* trainer run: dataset -> weights/NAME/ (*.h5, training.json, training.tsv). */
static int stage_trainer(job *j, const char *data_sha, char weights_sha[65], msk_error *err)
{
    stage *s = new_stage(j, "trainer", "trainer", "run", j->weights);
    arg_add(&s->cmd, "--data");
    arg_add(&s->cmd, j->data);
    arg_add(&s->cmd, "--out");
    arg_add(&s->cmd, j->weights);
    if (j->quick) {
        arg_add(&s->cmd, "--epochs");
        arg_add(&s->cmd, "20");
    }
    add_pair(s->inputs, &s->ninput, "dataset", data_sha);
    if (hash_into(j, weights_digest, j->weights, weights_sha, err)) return MSK_FAIL;
    add_pair(s->outputs, &s->noutput, "weights", weights_sha);
    if (current(j, s)) {
        s->status = "skipped (up to date)";
        return MSK_OK;
    }
    double t = msk_seconds();
    /* --resume keeps the networks that are up to date (a killed run's
       finished muscles) and retrains the others. */
    s->status = strcmp(weights_sha, "none") ? "resumed" : "ran";
    int status = run_command(j, s, j->force ? "--force" : "--resume", NULL, err);
    s->seconds = msk_seconds() - t;
    if (status) return status;
    s->noutput = 0;
    if (hash_into(j, weights_digest, j->weights, weights_sha, err)) return MSK_FAIL;
    add_pair(s->outputs, &s->noutput, "weights", weights_sha);
    return write_stamp(j, s, err);
}

/* validator run: model + weights -> reports/NAME/ and weights/NAME/vetted.json. */
static int stage_validator(job *j, const char *weights_sha, msk_error *err)
{
    stage *s = new_stage(j, "validator", "validator", "run", j->reports);
    arg_add(&s->cmd, "--model");
    arg_add(&s->cmd, j->model);
    arg_add(&s->cmd, "--weights");
    arg_add(&s->cmd, j->weights);
    arg_add(&s->cmd, "--out");
    arg_add(&s->cmd, j->reports);
    if (j->quick) {
        const char *q[] = {"--test-models", "10", "--poses", "20", "--allow-partial"};
        for (int i = 0; i < 5; i++) arg_add(&s->cmd, q[i]);
    }
    char sha[65], vetted[PATH_SIZE + 16];
    snprintf(vetted, sizeof vetted, "%s/vetted.json", j->weights);
    if (hash_into(j, msk_sha256_file, j->model, sha, err)) return MSK_FAIL;
    add_pair(s->inputs, &s->ninput, "model", sha);
    add_pair(s->inputs, &s->ninput, "weights", weights_sha);
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            if (current(j, s)) {
                s->status = "skipped (up to date)";
                return MSK_OK;
            }
            if (make_dirs(j->reports, err)) return MSK_FAIL;
            double t = msk_seconds();
            s->status = "ran";
            int status = run_command(j, s, NULL, NULL, err);
            s->seconds = msk_seconds() - t;
            if (status) return status;
        }
        s->noutput = 0;
        if (hash_into(j, reports_digest, j->reports, sha, err)) return MSK_FAIL;
        add_pair(s->outputs, &s->noutput, "reports", sha);
        if (hash_into(j, file_digest, vetted, sha, err)) return MSK_FAIL;
        add_pair(s->outputs, &s->noutput, "vetted", sha);
    }
    return write_stamp(j, s, err);
}

/* optimizer capacity: the paper's five models (generic, uniform 0.85 and
 * 1.15, sprint- and marathon-optimised segments); --quick: the generic
 * model at 5 poses. */
static int stage_optimizer(job *j, const char *weights_sha, msk_error *err)
{
    stage *s = new_stage(j, "optimizer", "optimizer", "capacity", j->capacity);
    if (j->quick) {
        arg_add(&s->cmd, "--poses");
        arg_add(&s->cmd, "5");
    } else {
        arg_add(&s->cmd, "--paper");
    }
    arg_add(&s->cmd, "--model");
    arg_add(&s->cmd, j->model);
    arg_add(&s->cmd, "--weights");
    arg_add(&s->cmd, j->weights);
    arg_add(&s->cmd, "--out");
    arg_add(&s->cmd, j->capacity);
    char sha[65], vetted[PATH_SIZE + 16];
    snprintf(vetted, sizeof vetted, "%s/vetted.json", j->weights);
    if (hash_into(j, msk_sha256_file, j->model, sha, err)) return MSK_FAIL;
    add_pair(s->inputs, &s->ninput, "model", sha);
    add_pair(s->inputs, &s->ninput, "weights", weights_sha);
    if (hash_into(j, file_digest, vetted, sha, err)) return MSK_FAIL;
    add_pair(s->inputs, &s->ninput, "vetted", sha);
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            if (current(j, s)) {
                s->status = "skipped (up to date)";
                return MSK_OK;
            }
            double t = msk_seconds();
            s->status = "ran";
            int status = run_command(j, s, NULL, NULL, err);
            s->seconds = msk_seconds() - t;
            if (status) return status;
        }
        s->noutput = 0;
        if (hash_into(j, reports_digest, j->capacity, sha, err)) return MSK_FAIL;
        add_pair(s->outputs, &s->noutput, "capacity", sha);
    }
    return write_stamp(j, s, err);
}

static void print_summary(const job *j, double wall, int failed)
{
    printf("morphosim run: %s%s\n", j->name, failed ? " (stopped: see the error)" : "");
    printf("  %-10s %-10s %s\n", "stage", "seconds", "status");
    for (int i = 0; i < j->nstage; i++) {
        const stage *s = &j->stages[i];
        printf("  %-10s %-10.1f %s\n", s->name, s->seconds, s->status ? s->status : "failed");
    }
    printf("  total %.1f s wall (%.1f s hashing)\n", wall, j->hashing);
    if (!failed)
        printf("  dataset %s\n  networks %s/ (vetted list: vetted.json)\n  report %s/index.html\n", j->data,
               j->weights, j->reports);
    fflush(stdout);
}

/* The directory holding the stage programs: BUILD/ for BUILD/morphosim/morphosim. */
static int find_bindir(char *out, size_t size, msk_error *err)
{
    char self[PATH_SIZE];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) return msk_error_set(err, "/proc/self/exe: cannot read: %s", strerror(errno));
    self[n] = '\0';
    for (int up = 0; up < 2; up++) {
        char *slash = strrchr(self, '/');
        if (!slash) return msk_error_set(err, "%s: cannot find the build directory", self);
        *slash = '\0';
    }
    if (!self[0]) strcpy(self, "/");
    if (strlen(self) >= size) return msk_error_set(err, "%s: path too long", self);
    memcpy(out, self, strlen(self) + 1);
    /* The shared data (motions, reference numbers) of the validator: MSK_SHARED,
       else ../shared beside the repository holding this build. */
    const char *shared = getenv("MSK_SHARED");
    if (!shared || !*shared) {
        char guess[PATH_SIZE], real[PATH_MAX];
        snprintf(guess, sizeof guess, "%.*s/../../shared", PATH_SIZE - 32, out);
        if (realpath(guess, real) && exists(real)) setenv("MSK_SHARED", real, 1);
    }
    return MSK_OK;
}

static int run_run(const char *const *opt, msk_error *err)
{
    static job j;
    memset(&j, 0, sizeof j);
    j.opt = opt;
    j.quick = opt[OPT_QUICK] != NULL;
    j.force = opt[OPT_FORCE] != NULL;
    double v;
    if (opt[OPT_THREADS]) {
        if (msk_cli_count("morphosim", "--threads", opt[OPT_THREADS], 1, 1024, &v)) return MSK_EXIT_USAGE;
        j.threads = opt[OPT_THREADS];
    }
    snprintf(j.model, sizeof j.model, "%s", opt[OPT_MODEL]);
    if (!exists(j.model)) return msk_error_set(err, "%s: %s", j.model, strerror(errno)), MSK_EXIT_ERROR;
    if (opt[OPT_NAME]) {
        if (strchr(opt[OPT_NAME], '/') || strlen(opt[OPT_NAME]) >= 200) {
            fprintf(stderr, "morphosim: --name: '%s' is not a file name\n", opt[OPT_NAME]);
            return MSK_EXIT_USAGE;
        }
        snprintf(j.name, sizeof j.name, "%s", opt[OPT_NAME]);
    } else {
        const char *base = strrchr(j.model, '/');
        base = base ? base + 1 : j.model;
        size_t len = strcspn(base, ".");
        if (len == 0 || len >= 200) len = strlen(base) < 200 ? strlen(base) : 199;
        snprintf(j.name, sizeof j.name, "%.*s%s", (int)len, base, j.quick ? "_quick" : "");
    }
    const char *work = opt[OPT_WORK] ? opt[OPT_WORK] : ".";
    snprintf(j.data, sizeof j.data, "%s/data/%s.h5", work, j.name);
    snprintf(j.plan, sizeof j.plan, "%s/data/%s.plan.txt", work, j.name);
    snprintf(j.weights, sizeof j.weights, "%s/weights/%s", work, j.name);
    snprintf(j.reports, sizeof j.reports, "%s/reports/%s", work, j.name);
    snprintf(j.capacity, sizeof j.capacity, "%s/reports/%s/capacity", work, j.name);
    const char *dirs[] = {"data", "weights", "reports"};
    for (int i = 0; i < 3; i++) {
        char d[PATH_SIZE + 16];
        snprintf(d, sizeof d, "%s/%s", work, dirs[i]);
        if (make_dirs(d, err)) return MSK_EXIT_ERROR;
    }
    if (find_bindir(j.bindir, sizeof j.bindir, err)) return MSK_EXIT_ERROR;

    double start = msk_seconds();
    char data_sha[65], weights_sha[65];
    int status = stage_sampler(&j, data_sha, err);
    if (!status) status = stage_trainer(&j, data_sha, weights_sha, err);
    if (!status) status = stage_validator(&j, weights_sha, err);
    if (!status) status = stage_optimizer(&j, weights_sha, err);
    int ran = 0;
    for (int i = 0; i < j.nstage; i++)
        ran += j.stages[i].status && (strcmp(j.stages[i].status, "ran") == 0 || strcmp(j.stages[i].status, "resumed") == 0);
    print_summary(&j, msk_seconds() - start, status != MSK_OK);
    if (!status && ran == 0) printf("  nothing to do: every stage is up to date\n");
    for (int i = 0; i < j.nstage; i++) arg_free(&j.stages[i].cmd);
    return status ? MSK_EXIT_ERROR : 0;
}

static const msk_cli_command commands[] = {
    {"run", "--model M.osim [--work DIR] [--name NAME] [--quick] [--threads N] [--force]",
     BIT(OPT_MODEL) | BIT(OPT_WORK) | BIT(OPT_NAME) | BIT(OPT_THREADS) | BIT(OPT_QUICK) | BIT(OPT_FORCE),
     BIT(OPT_MODEL), run_run},
};

static const char help[] =
    "\n"
    "run: sampler run -> trainer run -> validator run -> optimizer capacity,\n"
    "     the paper's defaults, into DIR/data/NAME.h5, DIR/weights/NAME/, DIR/reports/NAME/\n"
    "     (DIR: --work, default .; NAME: --name, default the model file's stem, plus _quick\n"
    "     with --quick). Each stage leaves OUTPUT.stamp (SHA-256 of its inputs and outputs);\n"
    "     a stage whose stamp is current is skipped, an interrupted one is resumed.\n"
    "     --quick: 40 models, 2000/4000/6000 samples per muscle, 20 epochs, 10 test models x\n"
    "     20 poses, partial vetting accepted: a few minutes on 2 cores.\n";

int main(int argc, char **argv)
{
    static const msk_cli cli = {"morphosim", NOPT, option_names, FLAGS, commands, 1, help};
    return msk_cli_main(&cli, argc, argv);
}
