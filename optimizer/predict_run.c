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
#include "predict_forward.h"
#include "predict_internal.h"
#include "predict_run.h"

#define ITERATE_MAGIC "MSKITER1"
#define SAVE_EVERY 10

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- iterate files: magic, nx, task, mesh, then nx doubles ---------------- */
static int write_vector(const char *path, const predict_problem *p, const double *x, msk_error *err)
{
    FILE *f;
    msk_atomic_file *a = msk_atomic_open(path, &f, err);
    if (!a) return MSK_FAIL;
    int head[3] = {p->L.nx, (int)p->cfg.task, p->L.N};
    fwrite(ITERATE_MAGIC, 1, 8, f);
    fwrite(head, sizeof head, 1, f);
    fwrite(x, sizeof(double), (size_t)p->L.nx, f);
    return msk_atomic_commit(a, err);
}

/* 1 when read, 0 when absent, MSK_FAIL when present but not this problem's. */
static int read_vector(const char *path, const predict_problem *p, double *x, msk_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    char magic[8];
    int head[3];
    int ok = fread(magic, 1, 8, f) == 8 && !memcmp(magic, ITERATE_MAGIC, 8) && fread(head, sizeof head, 1, f) == 1;
    if (ok && (head[0] != p->L.nx || head[1] != (int)p->cfg.task || head[2] != p->L.N)) {
        fclose(f);
        return msk_error_set(err, "%s: an iterate of another problem (%d variables, task %d, mesh %d; this one %d, %d, %d)",
                             path, head[0], head[1], head[2], p->L.nx, (int)p->cfg.task, p->L.N);
    }
    ok = ok && fread(x, sizeof(double), (size_t)p->L.nx, f) == (size_t)p->L.nx;
    fclose(f);
    if (!ok) return msk_error_set(err, "%s: not a complete iterate file", path);
    return 1;
}

typedef struct progress {
    predict_problem *p;
    const char *iterate_path;
    double t0;
    int saved_at;
    msk_error save_err;
    int save_failed;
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
    fprintf(stderr, "iter %5d  objective %.8g  inf_pr %.2e  inf_du %.2e  speed %.3f m/s  tf %.4f s  %.1f s\n", iter, obj,
            inf_pr, inf_du, D / tf, tf, now() - g->t0);
    if (iter - g->saved_at >= SAVE_EVERY && iter > 0) {
        if (write_vector(g->iterate_path, p, x, &g->save_err)) g->save_failed = 1;
        g->saved_at = iter;
    }
    return !g->save_failed;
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
                         double wall, msk_error *err)
{
    FILE *f;
    msk_atomic_file *af = msk_atomic_open(path, &f, err);
    if (!af) return MSK_FAIL;
    fprintf(f, "{\n  \"task\": \"%s\",\n  \"mesh\": %d,\n  \"geometry\": \"%s\",\n  \"status\": \"%s\",\n"
               "  \"iterations\": %d,\n",
            a->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon", a->cfg.mesh,
            a->cfg.native_geometry ? "native" : "networks", status_name(r->status), r->iterations);
    fprintf(f, "  \"wall_seconds\": %.3f,\n  \"ipopt_seconds\": %.3f,\n", wall, r->seconds);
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
 * From a saved iterate or solution (only x is kept: Ipopt 3.11 gives
 * no multipliers during a solve) a fresh start's barrier parameter 0.1
 * and unit bound multipliers pushed a nearly converged marathon from
 * objective 1380 to 40000 within ten iterations; a warm start at mu
 * 1e-4 with multipliers mu / slack (nlp.h) starts it near where it
 * stopped (README).
 */
nlp_options predict_solver_options(int max_iter, int warm)
{
    return (nlp_options){.tol = 1e-3, .constr_viol_tol = 1e-5, .max_iter = max_iter > 0 ? max_iter : 100000,
                         .print_level = 0, .bfgs = 1,
                         .ipopt_options = "bound_push=1e-32,bound_frac=1e-32,slack_bound_push=1e-32,"
                                          "slack_bound_frac=1e-32,mumps_pivtolmax=1e-6",
                         .warm_mu = warm ? 1e-4 : 0.0};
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
        int got = read_vector(guess_bin, p, p->nlp.x0, err);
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
    int status = MSK_OK, warm = guess_bin[0] != 0;
    if (a->resume) {
        int got = read_vector(iterate_path, p, np->x0, err);
        if (got < 0) status = MSK_FAIL;
        else if (got) fprintf(stderr, "optimizer predict: resuming from %s\n", iterate_path);
        warm |= got > 0;
    }
    const predict_layout *L = &p->L;
    if (status == MSK_OK)
        fprintf(stderr, "optimizer predict: %s, mesh %d: %d variables, %d constraints, %d Jacobian entries, %d threads\n",
                a->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon", L->N, np->nx, np->ng, np->nnz, p->nthread);
    progress g = {p, iterate_path, now(), 0, {{0}}, 0};
    nlp_options o = predict_solver_options(a->max_iter, warm);
    o.iterate = on_iteration;
    o.iterate_user = &g;
    double *x = malloc(sizeof(double) * np->nx);
    nlp_result r = {0};
    if (!x) status = msk_error_set(err, "out of memory");
    if (status == MSK_OK && a->evaluate_only) { /* the starting point's outputs, no solve */
        memcpy(x, np->x0, sizeof(double) * np->nx);
        r.status = -100;
    } else if (status == MSK_OK)
        status = nlp_solve(np, &o, x, &r, err);
    if (status == MSK_OK && g.save_failed) status = msk_error_set(err, "%s", g.save_err.message);
    if (status == MSK_OK) status = write_vector(solution_path, p, x, err);
    if (status == MSK_OK) status = write_vector(iterate_path, p, x, err);
    predict_summary s;
    if (status == MSK_OK) {
        predict_summarise(p, x, &s);
        status = write_summary(summary_path, a, &s, &r, now() - t0, err);
    }
    if (status == MSK_OK) status = predict_write_outputs(p, x, a->out_dir, err);
    char forward[1024] = "";
    if (status == MSK_OK) status = predict_forward_report(p, x, a->out_dir, stderr, forward, sizeof forward, err);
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
