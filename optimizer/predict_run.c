/* predict_run.c - `optimizer predict`: solves the predictive problem with
 * Ipopt (spec 6.8 options), prints progress, saves the iterate every few
 * iterations (OUT/iterate.bin, written whole) so that --resume warm-starts
 * from it, and writes the solution and its summary (predict_run.h). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "msk/io.h"
#include "msk/json.h"
#include "predict_forward.h"
#include "predict_internal.h"
#include "predict_run.h"
#include "predict_stall.h"

/* MSKITER2 files carry the solve's phase (see predict_solve); MSKITER1
   files (earlier builds) are read as phase 1. */
#define ITERATE_MAGIC "MSKITER2"
#define ITERATE_MAGIC_V1 "MSKITER1"
#define SAVE_EVERY 10

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- iterate files: magic, nx, task, mesh, phase, then nx doubles -------- */
static int write_vector(const char *path, const predict_problem *p, const double *x, int phase, msk_error *err)
{
    FILE *f;
    msk_atomic_file *a = msk_atomic_open(path, &f, err);
    if (!a) return MSK_FAIL;
    int head[4] = {p->L.nx, (int)p->cfg.task, p->L.N, phase};
    fwrite(ITERATE_MAGIC, 1, 8, f);
    fwrite(head, sizeof head, 1, f);
    fwrite(x, sizeof(double), (size_t)p->L.nx, f);
    return msk_atomic_commit(a, err);
}

/* 1 when read, 0 when absent, MSK_FAIL when present but not this problem's;
   *phase (may be NULL) gets the phase it was saved in. */
static int read_vector(const char *path, const predict_problem *p, double *x, int *phase, msk_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    char magic[8];
    int head[4] = {0, 0, 0, 1};
    int ok = fread(magic, 1, 8, f) == 8, v1 = ok && !memcmp(magic, ITERATE_MAGIC_V1, 8);
    ok = ok && (v1 || !memcmp(magic, ITERATE_MAGIC, 8)) && fread(head, sizeof(int), v1 ? 3 : 4, f) == (v1 ? 3u : 4u);
    if (ok && (head[0] != p->L.nx || head[1] != (int)p->cfg.task || head[2] != p->L.N)) {
        fclose(f);
        return msk_error_set(err, "%s: an iterate of another problem (%d variables, task %d, mesh %d; this one %d, %d, %d)",
                             path, head[0], head[1], head[2], p->L.nx, (int)p->cfg.task, p->L.N);
    }
    ok = ok && fread(x, sizeof(double), (size_t)p->L.nx, f) == (size_t)p->L.nx;
    fclose(f);
    if (!ok) return msk_error_set(err, "%s: not a complete iterate file", path);
    if (phase) *phase = head[3] == 2 ? 2 : 1;
    return 1;
}

typedef struct progress {
    predict_problem *p;
    const char *iterate_path;
    double t0;
    int saved_at;
    msk_error save_err;
    int save_failed;
    int phase;                        /* saved with the iterate             */
    int iter0;                        /* iterations of earlier phases       */
    int stall_check;
    predict_stall_reason stalled;     /* why phase 1 stopped, if it did     */
    predict_stall stall;
} progress;

static int on_iteration(void *user, int iter, double obj, double inf_pr, double inf_du)
{
    progress *g = user;
    predict_problem *p = g->p;
    const double *x = p->x_accepted;
    const predict_layout *L = &p->L;
    double tf = x[L->tf] * p->scale[L->tf];
    int e = L->state0 + (L->nnode - 1) * L->nstate + L->s_q + p->tx, s = L->state0 + L->s_q + p->tx;
    double D = x[e] * p->scale[e] - x[s] * p->scale[s];
    fprintf(stderr, "iter %5d  objective %.8g  inf_pr %.2e  inf_du %.2e  speed %.3f m/s  tf %.4f s  %.1f s\n",
            g->iter0 + iter, obj, inf_pr, inf_du, D / tf, tf, now() - g->t0);
    if (iter - g->saved_at >= SAVE_EVERY && iter > 0) {
        if (write_vector(g->iterate_path, p, x, g->phase, &g->save_err)) g->save_failed = 1;
        g->saved_at = iter;
    }
    if (g->stall_check) g->stalled = predict_stall_update(&g->stall, obj, inf_pr);
    return !g->save_failed && !g->stalled;
}

static const char *status_name(int s)
{
    switch (s) {
    case -100: return "Evaluated_Only";
    case 0: return "Solve_Succeeded";
    case 1: return "Solved_To_Acceptable_Level";
    case 2: return "Infeasible_Problem_Detected";
    case 3: return "Search_Direction_Becomes_Too_Small";
    case 4: return "Diverging_Iterates";
    case 5: return "User_Requested_Stop";
    case 6: return "Feasible_Point_Found";
    case -1: return "Maximum_Iterations_Exceeded";
    case -2: return "Restoration_Failed";
    case -3: return "Error_In_Step_Computation";
    case -4: return "Maximum_CpuTime_Exceeded";
    default: return "Ipopt_Error";
    }
}

static int write_summary(const char *path, const predict_run_args *a, const predict_summary *s, const nlp_result *r,
                         int phase1_iterations, double wall, msk_error *err)
{
    FILE *f;
    msk_atomic_file *af = msk_atomic_open(path, &f, err);
    if (!af) return MSK_FAIL;
    fprintf(f, "{\n  \"task\": \"%s\",\n  \"mesh\": %d,\n  \"geometry\": \"%s\",\n  \"status\": \"%s\",\n"
               "  \"iterations\": %d,\n  \"phase1_iterations\": %d,\n",
            a->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon", a->cfg.mesh,
            a->cfg.native_geometry ? "native" : "networks", status_name(r->status), r->iterations,
            phase1_iterations);
    /* where the solve started (a resumed run: from its iterate.bin) */
    fputs("  \"initial_guess\": ", f);
    msk_json_string(f, a->cfg.guess_motion ? a->cfg.guess_motion : "spec 6.7 (" PREDICT_DEFAULT_GUESS ")");
    fprintf(f, ",\n  \"wall_seconds\": %.3f,\n  \"ipopt_seconds\": %.3f,\n", wall, r->seconds);
    fprintf(f, "  \"speed\": %.6f,\n  \"final_time\": %.6f,\n  \"step_length\": %.6f,\n  \"step_frequency\": %.6f,\n",
            s->speed, s->tf, s->step_length, s->frequency);
    fprintf(f, "  \"body_mass\": %.6f,\n  \"height\": %.6f,\n  \"bmi\": %.6f,\n", s->body_mass, s->height, s->bmi);
    fprintf(f, "  \"total_volume_ratio\": %.6f,\n", s->volume_ratio);
    fprintf(f, "  \"metabolic_energy_per_half_cycle_J\": %.6f,\n  \"basal_energy_per_half_cycle_J\": %.6f,\n",
            s->energy_muscle, s->energy_basal);
    fprintf(f, "  \"marathon_kcal\": %.3f,\n  \"marathon_kcal_muscle\": %.3f,\n", s->kcal, s->kcal_muscle);
    fprintf(f, "  \"objective\": %.10g,\n  \"J\": %.10g,\n  \"objective_terms\": {\"metabolic\": %.10g, "
               "\"activation\": %.10g, \"arm_excitation\": %.10g, \"acceleration\": %.10g, \"passive\": %.10g, "
               "\"controls\": %.10g}\n}\n",
            s->objective, s->J, s->J_metabolic, s->J_activation, s->J_arm, s->J_acceleration, s->J_passive,
            s->J_control);
    return msk_atomic_commit(af, err);
}

static int make_dir(const char *path, msk_error *err)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *c = buf + 1; *c; c++)
        if (*c == '/') {
            *c = 0;
            mkdir(buf, 0777);
            *c = '/';
        }
    if (mkdir(buf, 0777) && errno != EEXIST)
        return msk_error_set(err, "%s: cannot create the folder: %s", path, strerror(errno));
    return MSK_OK;
}

/* The authors' options (spec 6.8), and MUMPS's pivot tolerance kept at
 * its 1e-6: when iterative refinement stalls (the limited-memory
 * Hessian's low-rank solves), Ipopt raises it to 0.1 for the rest of the
 * solve (sqrt steps), and each factorisation then costs 1.7x as much
 * (measured, README); a stalled refinement below 1e-5 is accepted
 * instead, above it the system is treated as singular, as Ipopt does.
 * Phase 1 (predict_solve) holds it at 1e-3 instead.
 * From a saved iterate or solution (only x is kept: Ipopt 3.11 gives
 * no multipliers during a solve) a fresh start's barrier parameter 0.1
 * and unit bound multipliers pushed a nearly converged marathon from
 * objective 1380 to 40000 within ten iterations; a warm start at mu
 * 1e-4 with multipliers mu / slack (nlp.h) starts it near where it
 * stopped (README).
 */
/* Scotch seeds tried for MUMPS's ordering (mumps_order.h): on the mesh-50
 * sprint's KKT system seeds 1-6 gave 8.8-11.1 GFlop per factorisation
 * (README); each try is one analysis (2-4 s), once per phase. */
#define PREDICT_ORDERING_SEEDS 8
#define BOUND_PUSHES "bound_push=1e-32,bound_frac=1e-32,slack_bound_push=1e-32,slack_bound_frac=1e-32"
nlp_options predict_solver_options(int max_iter, int warm, int phase)
{
    return (nlp_options){.tol = 1e-3, .constr_viol_tol = 1e-5, .max_iter = max_iter > 0 ? max_iter : 100000,
                         .print_level = 0, .bfgs = 1,
                         .ipopt_options = phase == 1 ? BOUND_PUSHES ",mumps_pivtol=1e-3,mumps_pivtolmax=1e-3"
                                                     : BOUND_PUSHES ",mumps_pivtolmax=1e-6",
                         .warm_mu = warm ? 1e-4 : 0.0, .ordering_seeds = PREDICT_ORDERING_SEEDS};
}

/* Two phases (README). With MUMPS's pivot tolerance at 1e-6 Ipopt meets
 * "wrong inertia" in a third of the sprint's iterations and refactorises
 * up to six times per iteration; at 1e-3 it does not, and reaches the
 * authors' optimum sooner, but its last digits never come (the sprint
 * oscillated around objective -6.582 for 400 iterations). So phase 1 runs
 * at 1e-3 until it stalls (predict_stall.h), saves its
 * iterate as phase 2's, and phase 2 continues from its x, multipliers and
 * barrier parameter at 1e-6 (from that oscillating sprint 21 iterations
 * to Solve_Succeeded, where 1e-3 took 236). r sums both phases;
 * *phase1_iterations gets phase 1's. */
static nlp_options phase_options(int max_iter, int warm, int phase, progress *g, nlp_duals *d)
{
    nlp_options o = predict_solver_options(max_iter, warm, phase);
    o.iterate = on_iteration;
    o.iterate_user = g;
    o.duals = d;
    return o;
}

static void print_ordering(const nlp_result *r, int phase)
{
    fprintf(stderr, "optimizer predict: phase %d: MUMPS's ordering from Scotch seed %d, the best of %d seeds tried: "
                    "%.2f GFlop per factorisation (MUMPS's estimate)\n",
            phase, r->ordering_seed, PREDICT_ORDERING_SEEDS, 1e-9 * r->ordering_flops);
}

static int predict_solve(predict_problem *p, progress *g, int max_iter, int warm, const char *kkt_report, double *x,
                         nlp_result *r, int *phase1_iterations, msk_error *err)
{
    nlp *np = &p->nlp;
    *phase1_iterations = 0;
    nlp_duals d = {malloc(sizeof(double) * (size_t)(np->ng + 1)), malloc(sizeof(double) * (size_t)np->nx),
                   malloc(sizeof(double) * (size_t)np->nx), 0.0};
    int status = d.g && d.x_lo && d.x_hi ? MSK_OK : msk_error_set(err, "out of memory");
    int run_phase2 = g->phase == 2, continued = 0;
    if (status == MSK_OK && g->phase == 1) {
        nlp_options o = phase_options(max_iter, warm, 1, g, &d);
        g->stall_check = 1;
        status = nlp_solve(np, &o, x, r, err);
        if (status == MSK_OK) print_ordering(r, 1);
        *phase1_iterations = r->iterations;
        g->stall_check = 0;
        if (status == MSK_OK && g->stalled) {
            fprintf(stderr, "optimizer predict: the %s at iteration %d; on at pivot tolerance 1e-6\n",
                    g->stalled == PREDICT_OBJECTIVE_STALLED ? "objective stalled" : "constraints stopped closing",
                    r->iterations);
            g->stalled = PREDICT_GOING_ON;
            g->phase = 2;
            status = write_vector(g->iterate_path, p, x, 2, err);
            memcpy(np->x0, x, sizeof(double) * np->nx);
            continued = 1;
            if (max_iter > 0 && (max_iter -= r->iterations) <= 0) r->status = -1, continued = 0;
            run_phase2 = continued;
        }
    }
    if (status == MSK_OK && run_phase2) {
        nlp_result r2 = {0};
        nlp_options o = phase_options(max_iter, warm && !continued, 2, g, &d);
        o.warm_duals = continued;
        g->iter0 = *phase1_iterations;
        g->saved_at = 0;
        status = nlp_solve(np, &o, x, &r2, err);
        if (status == MSK_OK) print_ordering(&r2, 2);
        r2.iterations += *phase1_iterations;
        r2.seconds += *phase1_iterations ? r->seconds : 0;
        *r = r2;
    }
    if (status == MSK_OK && kkt_report) status = predict_kkt_report(p, x, &d, kkt_report, err);
    free(d.g);
    free(d.x_lo);
    free(d.x_hi);
    return status;
}

int predict_run(const predict_run_args *a, msk_error *err)
{
    double t0 = now();
    if (make_dir(a->out_dir, err)) return MSK_FAIL;
    /* --guess SOLUTION: a solution.bin (or a folder holding one) of the same
       problem, instead of a motion */
    predict_config cfg = a->cfg;
    char guess_bin[4200] = "";
    if (cfg.guess_motion) {
        struct stat st;
        size_t n = strlen(cfg.guess_motion);
        if (!stat(cfg.guess_motion, &st) && S_ISDIR(st.st_mode))
            snprintf(guess_bin, sizeof guess_bin, "%s/solution.bin", cfg.guess_motion);
        else if (n > 4 && !strcmp(cfg.guess_motion + n - 4, ".bin"))
            snprintf(guess_bin, sizeof guess_bin, "%s", cfg.guess_motion);
        if (guess_bin[0]) cfg.guess_motion = NULL;
    }
    predict_problem *p = predict_create(&cfg, err);
    if (!p) return MSK_FAIL;
    if (guess_bin[0]) {
        int got = read_vector(guess_bin, p, p->nlp.x0, NULL, err);
        if (got <= 0) {
            if (got == 0) msk_error_set(err, "%s: cannot open the guess solution", guess_bin);
            predict_destroy(p);
            return MSK_FAIL;
        }
    }
    char iterate_path[4096], solution_path[4096], summary_path[4096];
    snprintf(iterate_path, sizeof iterate_path, "%s/iterate.bin", a->out_dir);
    snprintf(solution_path, sizeof solution_path, "%s/solution.bin", a->out_dir);
    snprintf(summary_path, sizeof summary_path, "%s/summary.json", a->out_dir);
    nlp *np = &p->nlp;
    int status = MSK_OK, warm = guess_bin[0] != 0, phase = a->one_phase ? 2 : 1, saved_phase = 1;
    if (a->resume) {
        int got = read_vector(iterate_path, p, np->x0, &saved_phase, err);
        if (got > 0 && saved_phase == 2) phase = 2;
        if (got < 0) status = MSK_FAIL;
        else if (got) fprintf(stderr, "optimizer predict: resuming from %s in phase %d\n", iterate_path, phase);
        warm |= got > 0;
    }
    const predict_layout *L = &p->L;
    if (status == MSK_OK)
        fprintf(stderr, "optimizer predict: %s, mesh %d: %d variables, %d constraints, %d Jacobian entries, %d threads\n",
                a->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon", L->N, np->nx, np->ng, np->nnz, p->nthread);
    progress g = {.p = p, .iterate_path = iterate_path, .t0 = now(), .phase = phase};
    int phase1_iterations = 0;
    double *x = malloc(sizeof(double) * np->nx);
    nlp_result r = {0};
    if (!x) status = msk_error_set(err, "out of memory");
    if (status == MSK_OK && a->evaluate_only) { /* the starting point's outputs, no solve */
        memcpy(x, np->x0, sizeof(double) * np->nx);
        r.status = -100;
    } else if (status == MSK_OK)
        status = predict_solve(p, &g, a->max_iter, warm, a->kkt_report, x, &r, &phase1_iterations, err);
    if (status == MSK_OK && g.save_failed) status = msk_error_set(err, "%s", g.save_err.message);
    if (status == MSK_OK) status = write_vector(solution_path, p, x, g.phase, err);
    if (status == MSK_OK) status = write_vector(iterate_path, p, x, g.phase, err);
    predict_summary s;
    if (status == MSK_OK) {
        predict_summarise(p, x, &s);
        status = write_summary(summary_path, a, &s, &r, phase1_iterations, now() - t0, err);
    }
    if (status == MSK_OK) status = predict_write_outputs(p, x, a->out_dir, err);
    char forward[1024] = "";
    predict_forward_options fo;
    predict_forward_options_default(&fo);
    if (a->forward_seconds > 0) fo.max_seconds = a->forward_seconds;
    if (status == MSK_OK) status = predict_forward_report(p, x, &fo, a->out_dir, stderr, forward, sizeof forward, err);
    if (status == MSK_OK) status = predict_write_report(p, x, &s, status_name(r.status), forward, a->out_dir, err);
    if (status == MSK_OK)
        printf("%s: %s after %d iterations, %.1f s; speed %.4f m/s, tf %.5f s, step %.4f m, objective %.8g, "
               "marathon kcal %.1f\n",
               a->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon", status_name(r.status), r.iterations,
               now() - t0, s.speed, s.tf, s.step_length, s.objective, s.kcal);
    /* Stopping at the --max-iter asked for is what the user wanted (CI runs,
       resumable chunks); every other unsuccessful end is an error. */
    int asked_stop = (r.status == -1 && a->max_iter > 0) || r.status == -100;
    if (status == MSK_OK && asked_stop && r.status == -1)
        fprintf(stderr, "optimizer predict: stopped at --max-iter %d, not converged (--resume continues)\n",
                a->max_iter);
    if (status == MSK_OK && r.status != 0 && r.status != 1 && !asked_stop)
        status = msk_error_set(err, "Ipopt stopped with %s after %d iterations (iterate in %s; --resume continues)",
                               status_name(r.status), r.iterations, iterate_path);
    free(x);
    predict_destroy(p);
    return status;
}
