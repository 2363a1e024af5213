/* table1.c - `optimizer table1`: the paper's ten predictive simulations in
 * dependency order, independent cases in parallel processes, each resumable,
 * and one table beside the paper's Table 1 and the authors' values
 * (predictive-simulation.md sections 7-8; table1.h). */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "msk/io.h"
#include "msk/osim.h"
#include "msk/scale.h"
#include "predict_run.h"
#include "table1_internal.h"



static const table1_case cases[] = {
    {"sim1", "11", PREDICT_SPRINT, 0, 0, -1, NULL, 8.129, 0.23808, 1.935, 75.20, 1.8053, 23.07, 3677, 2.53, 696, "ok", 0, NULL},
    {"sim2", "13", PREDICT_MARATHON, 0, 0, -1, NULL, 3.33, 0.28365, 0.945, 75.20, 1.8053, 23.07, 3267, 1.67, 920, "ok", 0, NULL},
    {"sim3", "12", PREDICT_SPRINT, 1, 0, -1, NULL, 9.486, 0.20233, 1.919, 83.54, 1.8100, 25.50, 3818, 3.49, 1466, "ok", 0, NULL},
    {"sim4", "14", PREDICT_MARATHON, 1, 0, -1, NULL, 3.33, 0.28080, 0.935, 54.21, 1.7600, 17.50, 2074, 1.74, 870, "ok", 0, NULL},
    {"sim5", "16", PREDICT_MARATHON, 0, 0, 2, "scales.tsv", 3.33, 0.25636, 0.854, 83.35, 1.8080, 25.50, 3109, 0.89, 620,
     "ok", 0, NULL},
    {"sim6", "15", PREDICT_SPRINT, 0, 0, 3, "scales.tsv", 8.178, 0.23948, 1.958, 54.21, 1.7600, 17.50, 2535, 12.64, 5112,
     "ok", 0, "sim1"},
    {"sim7", "18", PREDICT_SPRINT, 0, 1, -1, NULL, 8.883, 0.23323, 2.072, 75.20, 1.8053, 23.07, 3745, 17.20, 5412, "ok", 0, NULL},
    {"sim8", "17", PREDICT_MARATHON, 0, 1, -1, NULL, 3.33, 0.28116, 0.936, 75.20, 1.8053, 23.07, 3219, 1.62, 774, "ok", 0, NULL},
    {"sim9", "19", PREDICT_MARATHON, 0, 0, 6, "volumes.tsv", 3.33, 0.28011, 0.933, 75.20, 1.8053, 23.07, 3277, 2.07, 882,
     "ok", 0, NULL},
    {"sim10", "20", PREDICT_SPRINT, 0, 0, 7, "volumes.tsv", 8.320, 0.24201, 2.013, 75.20, 1.8053, 23.07, 3894, 9.86, 3688,
     "Restoration Failed", 0, "sim1"},
    {"sim3_native", "12", PREDICT_SPRINT, 1, 0, 2, NULL, 9.486, 0.20233, 1.919, 83.54, 1.8100, 25.50, 3818, 3.49, 1466,
     "ok", 1, NULL},
    {"sim4_native", "14", PREDICT_MARATHON, 1, 0, 3, NULL, 3.33, 0.28080, 0.935, 54.21, 1.7600, 17.50, 2074, 1.74, 870,
     "ok", 1, NULL},
};
#define NCASE ((int)(sizeof cases / sizeof cases[0]))

/* The factor sets the authors' sim5/sim6 actually loaded (spec 7-8: not
 * what sim3/sim4 found), per group: pelvis = torso = arms, femur, tibia, foot. */
static const double published_sim5[4][3] = {{1.2, 0.9179272, 1.1758104}, {1.2, 0.9177167, 0.8}, {0.8, 1.2, 0.8},
                                            {0.8154901, 0.8, 0.8}};
static const double published_sim6[4][3] = {{1.0697239, 0.8, 0.8000309}, {0.9733235, 1.0974369, 0.8},
                                            {0.8, 1.0911625, 0.8}, {0.8, 0.8001004, 0.8}};
static const char *const group_bodies[TABLE1_NGROUP][11] = {
    {"pelvis", "torso", "humerus_r", "humerus_l", "ulna_r", "ulna_l", "radius_r", "radius_l", "hand_r", "hand_l", NULL},
    {"femur_r", "femur_l", NULL}, {"tibia_r", "tibia_l", NULL},
    {"talus_r", "talus_l", "calcn_r", "calcn_l", "toes_r", "toes_l", NULL}};

const table1_case *table1_cases(int *n)
{
    *n = NCASE;
    return cases;
}

const char *const *table1_group_bodies(int g) { return group_bodies[g]; }

const char *table1_guess_from(const table1_case *c) { return c->native ? cases[c->depends].name : c->guess_from; }

/* Index of the case whose solution is c's initial guess, or -1. */
static int guess_case(const table1_case *c)
{
    const char *from = table1_guess_from(c);
    for (int i = 0; from && i < NCASE; i++)
        if (!strcmp(cases[i].name, from)) return i;
    return -1;
}

static int write_published(const char *path, const double f[4][3], msk_error *err)
{
    FILE *o;
    msk_atomic_file *a = msk_atomic_open(path, &o, err);
    if (!a) return MSK_FAIL;
    fprintf(o, "body\tx\ty\tz\n");
    for (int g = 0; g < 4; g++)
        for (int i = 0; group_bodies[g][i]; i++)
            fprintf(o, "%s\t%.7f\t%.7f\t%.7f\n", group_bodies[g][i], f[g][0], f[g][1], f[g][2]);
    return msk_atomic_commit(a, err);
}

/* ---- a case's state on disk ----------------------------------------------- */
void table1_case_dir(const table1_args *a, const char *name, int published, char *buf, size_t size)
{
    snprintf(buf, size, "%s/%s%s", a->out_dir, name, published ? "_published" : "");
}

/* The summary's status, "" when there is none. */
void table1_summary_status(const char *dir, char *status, size_t size)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    status[0] = 0;
    size_t n;
    char *text = msk_read_file(path, &n, NULL);
    if (!text) {
        /* no summary yet: a case that has begun has its log (and, once saved, its iterate) */
        snprintf(path, sizeof path, "%s/log.txt", dir);
        snprintf(status, size, "%s", access(path, F_OK) == 0 ? "unfinished" : "not run");
        return;
    }
    const char *k = strstr(text, "\"status\": \"");
    if (k) {
        k += 11;
        size_t len = strcspn(k, "\"");
        if (len >= size) len = size - 1;
        memcpy(status, k, len);
        status[len] = 0;
    }
    free(text);
}

/* Each progress line ("iter N ... T s") counts from 0 again when a run
 * starts: a run ends at its last line before the count or the clock falls
 * (at the switch to phase 2 the count repeats and the clock goes on). */
void table1_case_totals(const char *dir, double *iterations, double *seconds, int *runs)
{
    char path[4200], line[1024];
    snprintf(path, sizeof path, "%s/log.txt", dir);
    *iterations = *seconds = NAN;
    *runs = 0;
    FILE *f = fopen(path, "r");
    if (!f) return;
    double it_sum = 0, t_sum = 0, it_last = -1, t_last = 0;
    while (fgets(line, sizeof line, f)) {
        int it;
        double t;
        char *end = strstr(line, " s\n"), *start = end;
        if (sscanf(line, "iter %d", &it) != 1 || !end) continue;
        while (start > line && start[-1] != ' ') start--;
        if (sscanf(start, "%lf", &t) != 1) continue;
        int new_run = it_last >= 0 && (it < it_last || t < t_last);
        if (new_run) {
            it_sum += it_last;
            t_sum += t_last;
        }
        if (new_run || it_last < 0) ++*runs;
        it_last = it;
        t_last = t;
    }
    fclose(f);
    if (*runs) {
        *iterations = it_sum + it_last;
        *seconds = t_sum + t_last;
    }
}

double table1_summary_number(const char *dir, const char *key)
{
    char path[4200], pat[128];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    snprintf(pat, sizeof pat, "\"%s\": ", key);
    size_t n;
    char *text = msk_read_file(path, &n, NULL);
    if (!text) return NAN;
    const char *k = strstr(text, pat);
    double v = k ? strtod(k + strlen(pat), NULL) : NAN;
    free(text);
    return v;
}

int table1_finished(const char *status)
{
    return !strcmp(status, "Solve_Succeeded") || !strcmp(status, "Solved_To_Acceptable_Level");
}

/* ---- running one case in a child process ----------------------------------- */
static int run_case(const table1_args *a, const table1_case *c, const char *published, msk_error *err)
{
    char dir[4200], dep[4200], load[4400];
    table1_case_dir(a, c->name, published != NULL, dir, sizeof dir);
    msk_model *g = msk_osim_read(a->model_path, err);
    if (!g) return MSK_FAIL;
    double *factors = NULL, *c_m = NULL;
    predict_run_args r = {{c->task, a->mesh, a->model_path, a->weights_dir, a->shared_dir, NULL, NULL, NULL, 1,
                           c->shape_free, 0.0, c->volume_free, 0},
                          dir, a->max_iter, 1, 0, 0, NULL, 0.0};
    int status = MSK_OK;
    char guess[4200];
    if (table1_guess_from(c)) { /* a solution.bin (the folder holding it) */
        table1_case_dir(a, table1_guess_from(c), 0, guess, sizeof guess);
        r.cfg.guess_motion = guess;
    }
    if (c->native) r.cfg.native_geometry = 1;
    else if (c->depends >= 0) {
        table1_case_dir(a, cases[c->depends].name, 0, dep, sizeof dep);
        snprintf(load, sizeof load, "%s/%s", dep, c->loads);
        if (published) snprintf(load, sizeof load, "%s", published);
        if (!strcmp(c->loads, "scales.tsv")) {
            factors = malloc(sizeof *factors * 3 * (size_t)g->nbody);
            status = !factors ? msk_error_set(err, "out of memory") : msk_scale_read_tsv(g, load, factors, err);
            r.cfg.factors = factors;
        } else {
            c_m = malloc(sizeof *c_m * (size_t)g->nmuscle);
            status = !c_m ? msk_error_set(err, "out of memory") : cap_read_volumes(g, load, c_m, err);
            r.cfg.c_m = c_m;
        }
    }
    if (status == MSK_OK) status = predict_run(&r, err);
    free(factors);
    free(c_m);
    msk_model_destroy(g);
    return status;
}

static pid_t start_case(const table1_args *a, const table1_case *c, const char *published)
{
    char dir[4200], log[4300];
    table1_case_dir(a, c->name, published != NULL, dir, sizeof dir);
    mkdir(dir, 0777);
    snprintf(log, sizeof log, "%s/log.txt", dir);
    fflush(NULL);
    pid_t pid = fork();
    if (pid != 0) return pid;
    if (!freopen(log, "a", stderr) || !freopen("/dev/null", "w", stdout)) _exit(1);
    setvbuf(stderr, NULL, _IOLBF, 0); /* a file is fully buffered: progress lines as they come */
    msk_error err;
    int st = run_case(a, c, published, &err);
    if (st) fprintf(stderr, "optimizer table1: %s: %s\n", c->name, err.message);
    fflush(NULL);
    _exit(st ? 1 : 0);
}

/* ---- the table ---------------------------------------------------------------- */
static double number(const char *dir, const char *key) { return table1_summary_number(dir, key); }

/* A number not there yet (a case not run or unfinished) is a dash, not "nan". */
static void md_number(FILE *md, const char *format, double v)
{
    char buf[64];
    table1_format(buf, sizeof buf, format, v);
    fputs(buf, md);
}

/* The paper's findings as changes from the generic case (table1_findings). */
static void md_findings(const table1_args *a, FILE *md)
{
    table1_finding f[TABLE1_NFINDING];
    table1_findings(a, f);
    fprintf(md, "\n| case | against | what | ours | change | authors | change |\n|---|---|---|---|---|---|---|\n");
    for (int k = 0; k < TABLE1_NFINDING; k++) {
        const char *format = !strcmp(f[k].quantity, "speed") ? "%.3f" : "%.0f";
        fprintf(md, "| %s | %s | %s | ", f[k].name, f[k].base, f[k].what);
        md_number(md, format, f[k].ours);
        fputs(" / ", md);
        md_number(md, format, f[k].ours_base);
        fputs(" | ", md);
        md_number(md, "%+.1f %%", f[k].ours_change);
        fprintf(md, " | ");
        md_number(md, format, f[k].authors);
        fputs(" / ", md);
        md_number(md, format, f[k].authors_base);
        fputs(" | ", md);
        md_number(md, "%+.1f %%", f[k].authors_change);
        fputs(" |\n", md);
    }
}

static void write_tables(const table1_args *a, int published)
{
    char path[4200];
    msk_error err;
    FILE *t = NULL, *md = NULL;
    snprintf(path, sizeof path, "%s/table1.tsv", a->out_dir);
    msk_atomic_file *at = msk_atomic_open(path, &t, &err);
    snprintf(path, sizeof path, "%s/table1.md", a->out_dir);
    msk_atomic_file *amd = at ? msk_atomic_open(path, &md, &err) : NULL;
    if (!amd) {
        if (at) msk_atomic_abort(at);
        fprintf(stderr, "optimizer table1: warning: %s\n", err.message);
        return;
    }
    fprintf(t, "case\tauthors_case\ttask\tstatus\titerations\twall_h\tspeed\ttf\tstep\tmass\theight\tbmi\tkcal\t"
               "authors_status\tauthors_iterations\tauthors_wall_h\tauthors_speed\tauthors_tf\tauthors_step\t"
               "authors_mass\tauthors_height\tauthors_bmi\tauthors_kcal\n");
    fprintf(md, "| case | task | status | iter | wall h | v m/s (authors) | tf s (authors) | L m (authors) | mass kg "
                "(authors) | h m (authors) | BMI (authors) | kcal (authors) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < NCASE + 2 * published; i++) {
        const table1_case *c = i < NCASE ? &cases[i] : &cases[i == NCASE ? 4 : 5];
        char dir[4200], status[64];
        table1_case_dir(a, c->name, i >= NCASE, dir, sizeof dir);
        table1_summary_status(dir, status, sizeof status);
        double v = number(dir, "speed"), tf = number(dir, "final_time"), L = number(dir, "step_length");
        double mass = number(dir, "body_mass"), h = number(dir, "height"), bmi = number(dir, "bmi");
        double kcal = number(dir, "marathon_kcal"), it, wall;
        int runs;
        table1_case_totals(dir, &it, &wall, &runs);
        wall /= 3600;
        const char *task = c->task == PREDICT_SPRINT ? "sprint" : "marathon";
        char label[32];
        snprintf(label, sizeof label, "%s%s", c->name, i >= NCASE ? " (published factors)" : "");
        fprintf(t, "%s\t%s\t%s\t%s\t%.0f\t%.3f\t%.4f\t%.5f\t%.4f\t%.2f\t%.4f\t%.2f\t%.0f\t%s\t%d\t%.2f\t%.3f\t%.5f\t%.3f\t%.2f"
                   "\t%.4f\t%.2f\t%.0f\n",
                label, c->authors_case, task, status, it, wall, v, tf, L, mass, h, bmi, kcal,
                c->status, c->iterations, c->wall_h, c->v, c->tf, c->L, c->mass, c->h, c->bmi, c->kcal);
        fprintf(md, "| %s | %s | %s", label, task, status);
        const double ours[9] = {it, wall, v, tf, L, mass, h, bmi, kcal};
        const double theirs[9] = {NAN, NAN, c->v, c->tf, c->L, c->mass, c->h, c->bmi, c->kcal};
        static const char *const f[9] = {"%.0f", "%.2f", "%.3f", "%.4f", "%.3f", "%.2f", "%.4f", "%.2f", "%.0f"};
        for (int k = 0; k < 9; k++) {
            fputs(" | ", md);
            md_number(md, f[k], ours[k]);
            if (isfinite(theirs[k])) {
                fputs(" (", md);
                md_number(md, f[k], theirs[k]);
                fputs(")", md);
            }
        }
        fputs(" |\n", md);
    }
    md_findings(a, md);
    if (msk_atomic_commit(at, &err)) fprintf(stderr, "optimizer table1: warning: %s\n", err.message);
    if (msk_atomic_commit(amd, &err)) fprintf(stderr, "optimizer table1: warning: %s\n", err.message);
    if (table1_write_html(a, published, &err))
        fprintf(stderr, "optimizer table1: warning: table1.html: %s\n", err.message);
}

/* The comma-separated name at *p: *name and its length; *p moves past it
 * and its comma. */
static size_t next_listed(const char **p, const char **name)
{
    const char *e = strchr(*p, ',');
    size_t len = e ? (size_t)(e - *p) : strlen(*p);
    *name = *p;
    *p += len + (e != NULL);
    return len;
}

static int same_name(const char *s, size_t len, const char *name) { return strlen(name) == len && !strncmp(s, name, len); }

/* Is case `name` one of --cases's names (all when none)? */
static int case_selected(const table1_args *a, const char *name)
{
    if (!a->cases) return 1;
    for (const char *p = a->cases, *s; *p;) {
        size_t len = next_listed(&p, &s);
        if (same_name(s, len, name)) return 1;
    }
    return 0;
}

/* Every name of --cases is a case's. */
static int check_case_names(const table1_args *a, msk_error *err)
{
    for (const char *p = a->cases, *s; p && *p;) {
        size_t len = next_listed(&p, &s);
        int known = 0;
        for (int i = 0; i < NCASE; i++) known |= same_name(s, len, cases[i].name);
        if (!known)
            return msk_error_set(err, "--cases: '%.*s' is not one of sim1 .. sim10, sim3_native, sim4_native", (int)len, s);
    }
    return MSK_OK;
}

int table1_run(const table1_args *a, msk_error *err)
{
    if (check_case_names(a, err)) return MSK_FAIL;
    mkdir(a->out_dir, 0777);
    char pub5[4200], pub6[4200];
    snprintf(pub5, sizeof pub5, "%s/published_sim5_scales.tsv", a->out_dir);
    snprintf(pub6, sizeof pub6, "%s/published_sim6_scales.tsv", a->out_dir);
    if (a->also_published &&
        (write_published(pub5, published_sim5, err) || write_published(pub6, published_sim6, err)))
        return MSK_FAIL;
    int n = NCASE + (a->also_published ? 2 : 0);
    int state[NCASE + 2] = {0}; /* 0 waiting, 1 running, 2 done, 3 failed, 4 not in --cases */
    pid_t pids[NCASE + 2] = {0};
    for (int i = 0; i < n; i++) {
        char dir[4200], status[64];
        const table1_case *c = i < NCASE ? &cases[i] : &cases[i == NCASE ? 4 : 5];
        table1_case_dir(a, c->name, i >= NCASE, dir, sizeof dir);
        table1_summary_status(dir, status, sizeof status);
        if (table1_finished(status)) state[i] = 2;
        else if (!case_selected(a, c->name)) state[i] = 4; /* not run now */
    }
    for (int i = 0; i < NCASE; i++) {
        int from[2] = {cases[i].depends, guess_case(&cases[i])};
        for (int k = 0; k < 2; k++)
            if (state[i] == 0 && from[k] >= 0 && state[from[k]] == 4)
                return msk_error_set(err, "--cases: %s starts from %s, which is neither finished nor in --cases",
                                     cases[i].name, cases[from[k]].name);
    }
    int running = 0, jobs = a->jobs > 0 ? a->jobs : 2;
    for (; !a->report_only;) {
        int waiting = 0;
        for (int i = 0; i < n; i++) {
            const table1_case *c = i < NCASE ? &cases[i] : &cases[i == NCASE ? 4 : 5];
            int dep = i < NCASE ? c->depends : -1; /* the published variants load the tables above */
            int from = guess_case(c);
            if (state[i] != 0) continue;
            if ((dep >= 0 && state[dep] == 3) || (from >= 0 && state[from] == 3)) { state[i] = 3; continue; }
            waiting++;
            if (running >= jobs || (dep >= 0 && state[dep] != 2) || (from >= 0 && state[from] != 2)) continue;
            const char *published = i == NCASE ? pub5 : i == NCASE + 1 ? pub6 : NULL;
            pids[i] = start_case(a, c, published);
            if (pids[i] < 0) return msk_error_set(err, "fork: %s", strerror(errno));
            fprintf(stderr, "optimizer table1: %s started (%s)\n", c->name, published ? "published factors" : "");
            state[i] = 1;
            running++;
        }
        if (!running && !waiting) break;
        if (!running) break; /* everything left waits on a failed case */
        int wstatus;
        pid_t pid = wait(&wstatus);
        if (pid < 0) break;
        for (int i = 0; i < n; i++)
            if (pids[i] == pid && state[i] == 1) {
                int ok = WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0;
                state[i] = ok ? 2 : 3;
                running--;
                fprintf(stderr, "optimizer table1: %s %s\n", cases[i < NCASE ? i : i == NCASE ? 4 : 5].name,
                        ok ? "done" : "failed (see its log.txt)");
            }
        write_tables(a, a->also_published);
    }
    write_tables(a, a->also_published);
    int failed = 0, left_out = 0;
    for (int i = 0; i < n; i++) failed += state[i] == 3, left_out += state[i] == 4;
    printf("table1: %d cases (%d not in --cases), %d failed; %s/table1.md\n", n, left_out, failed, a->out_dir);
    return failed ? msk_error_set(err, "%d of %d cases failed (their log.txt says why; rerun to resume)", failed, n)
                  : MSK_OK;
}
