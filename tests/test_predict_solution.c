/* test_predict_solution - a free-shape marathon (spec 6.6) solved to
 * convergence on a 2-interval mesh: at the solution the free factors are
 * tied (the same at every collocation point), inside [0.8, 1.2], the height
 * is the fixed 1.76 m and the BMI inside [17.5, 25.5], to Ipopt's constraint
 * tolerance (issue 16: "the ties and constraints hold at the solution").
 * Then a resume from that solution (as `--resume` does from a saved
 * iterate: only x, Ipopt's warm start of predict_solver_options) stays
 * at the optimum within a few iterations (issue 15). And the forward check
 * of that solution works on its own body (54 kg here, the generic one is
 * 75.2 kg): the forward right-hand side at the collocation states gives
 * the NLP's own accelerations and tendon force rates (issue 16: sim3's
 * check drifted 411 deg within 6 ms while it integrated the generic body).
 * The KKT report (--kkt-report) at that solution: the gradient of the
 * Lagrangian with Ipopt's multipliers is small beside the objective's
 * gradient (a flipped sign of J^T y makes it about twice that gradient).
 * Last a free-volume marathon on a 4-interval mesh: the volume factors tied,
 * in [1, 1.2], each muscle's equal to its mirror twin's, and the total
 * volume within 5 % of the generic one. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "nlp.h"
#include "predict.h"
#include "predict_forward.h"
#include "predict_internal.h"
#include "predict_run.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

/* From the solution x (objective at r, summary s) with --resume's options:
 * converged again within 40 iterations, objective and body the same to
 * 1e-3 (Ipopt's tol). */
static void check_resume(const nlp *np, const double *x, const nlp_result *r, const predict_summary *s,
                         predict_problem *p)
{
    msk_error err;
    double *y = malloc(sizeof(double) * np->nx);
    memcpy(np->x0, x, sizeof(double) * np->nx);
    nlp_options o = predict_solver_options(3000, 1, 2);
    nlp_result r2 = {0};
    CHECK(nlp_solve(np, &o, y, &r2, &err) == MSK_OK);
    predict_summary s2;
    predict_summarise(p, y, &s2);
    printf("resumed from the solution: status %d after %d iterations; objective %.6f (was %.6f), mass %.3f kg "
           "(was %.3f), tf %.5f s (was %.5f)\n",
           r2.status, r2.iterations, r2.objective, r->objective, s2.body_mass, s->body_mass, s2.tf,
           s->tf);
    CHECK(r2.status == 0 || r2.status == 1);
    CHECK(r2.iterations <= 40);
    CHECK(fabs(r2.objective - r->objective) <= 1e-3 * fabs(r->objective));
    CHECK(fabs(s2.body_mass - s->body_mass) <= 1e-3 * s->body_mass);
    CHECK(fabs(s2.tf - s->tf) <= 1e-3 * s->tf);
    free(y);
}

/* The local defect of the forward check at the solution x: the forward
 * model's qddot and dfT/dt at the collocation states against x's slacks.
 * The joint and equilibrium equations hold there to Ipopt's tolerance, so
 * they agree closely if and only if the model is x's own body. */
static void check_forward_body(predict_problem *p, const double *x, double body_mass)
{
    msk_error err;
    predict_forward_options fo;
    predict_forward_options_default(&fo);
    fo.max_seconds = 30.0;
    predict_forward_result fr;
    CHECK(predict_forward_check_opts(p, x, &fo, &fr, &err) == MSK_OK);
    double qdd = 0.0;
    for (int c = 0; c < fr.nq; c++) qdd = isnan(fr.qdd_defect[c]) ? INFINITY : fmax(qdd, fr.qdd_defect[c]);
    printf("forward check of the solution: local defect %.3g (m or rad)/s^2 in qddot, %.3g 1/s in dfT/dt; "
           "body weight %.1f N\n",
           qdd, fr.dft_defect, fr.body_weight);
    CHECK(qdd <= 1.0);
    CHECK(fr.dft_defect <= 1e-2);
    CHECK(fabs(fr.body_weight - body_mass * 9.80665) <= 1e-6 * fr.body_weight);
    predict_forward_result_free(&fr);
}

/* Largest difference of free variable f (at offset off of each node's slacks) from
 * its node-1 value, and its range over the nodes. */
static double tie_spread(predict_problem *p, const double *x, int off, int nf, double *lo, double *hi)
{
    const predict_layout *L = predict_get_layout(p);
    double tie = 0.0;
    *lo = INFINITY, *hi = -INFINITY;
    for (int f = 0; f < nf; f++) {
        double v1 = predict_physical(p, x, L->slack0 + off + f);
        for (int n = 1; n < L->nnode; n++) {
            double v = predict_physical(p, x, L->slack0 + (n - 1) * L->nslack + off + f);
            tie = fmax(tie, fabs(v - v1));
            *lo = fmin(*lo, v);
            *hi = fmax(*hi, v);
        }
    }
    return tie;
}

static void free_duals(nlp_duals *d)
{
    free(d->g);
    free(d->x_lo);
    free(d->x_hi);
}

/* The KKT report at a converged x: every free variable listed and named,
 * the residual small beside the objective's gradient. */
static void check_kkt(predict_problem *p, const double *x, const nlp_duals *d)
{
    char path[] = "/tmp/test_predict_kkt_XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    if (fd < 0) return;
    close(fd);
    msk_error err;
    CHECK(predict_kkt_report(p, x, d, path, &err) == MSK_OK);
    FILE *f = fopen(path, "r");
    char line[1024];
    int rows = 0, unnamed = 0;
    double worst = 0.0, grad = 0.0;
    while (f && fgets(line, sizeof line, f)) {
        char group[64], comp[64];
        int j, node;
        double v[9];
        if (sscanf(line, "%d\t%63[^\t]\t%d\t%63[^\t]\t%lf\t%lf\t%lf\t%lf\t%lf\t%lf\t%lf\t%lf\t%lf", &j, group, &node, comp,
                   &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8]) != 13)
            continue;
        rows++;
        unnamed += !group[0] || !comp[0];
        grad = fmax(grad, fabs(v[4]));
        worst = fmax(worst, fabs(v[8]));
    }
    if (f) fclose(f);
    remove(path);
    const nlp *np = predict_nlp(p);
    int free_vars = 0;
    for (int j = 0; j < np->nx; j++) free_vars += np->x_lo[j] != np->x_hi[j];
    printf("KKT report at the solution: %d variables (%d free), largest |grad L| %.3e beside largest |grad f| "
           "%.3e\n", rows, free_vars, worst, grad);
    CHECK(rows == free_vars);
    CHECK(unnamed == 0);
    CHECK(grad > 0.0 && worst <= 1e-3 * grad);
}

/* A marathon on `mesh` intervals (free shape or free volumes) solved from
 * the guess with `optimizer predict`'s phase-1 options (MUMPS's pivot
 * tolerance 1e-3): at the single phase's 1e-6 the mesh-2 solve converged in
 * the release build (405 iterations) but not within 3000 in the Debug
 * AddressSanitizer build; at 1e-3 in 355 and 935. NULL if it could not be
 * set up. *x is the solution (malloc'd), r Ipopt's result, and d (may be
 * NULL) gets Ipopt's multipliers (its arrays malloc'd here). */
static predict_problem *solve_marathon(const char *model, int mesh, int shape_free, int volume_free, double **x,
                                       nlp_result *r, nlp_duals *d)
{
    predict_config c = {PREDICT_MARATHON, mesh, model, getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT,
                        test_shared_dir(), NULL, NULL, NULL, 1, shape_free, 0.0, volume_free, 0};
    msk_error err;
    predict_problem *p = predict_create(&c, &err);
    if (!p) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        CHECK(0);
        return NULL;
    }
    const nlp *np = predict_nlp(p);
    *x = malloc(sizeof(double) * np->nx);
    nlp_options o = predict_solver_options(3000, 0, 1);
    if (d) {
        *d = (nlp_duals){malloc(sizeof(double) * ((size_t)np->ng + 1)), malloc(sizeof(double) * (size_t)np->nx),
                         malloc(sizeof(double) * (size_t)np->nx), 0.0};
        o.duals = d;
    }
    *r = (nlp_result){0};
    CHECK(nlp_solve(np, &o, *x, r, &err) == MSK_OK);
    CHECK(r->status == 0 || r->status == 1);
    return p;
}

/* spec 6.6 "strength training" solved: ties, bounds, twins, total volume. */
static void check_free_volumes(const char *model)
{
    /* mesh 4: on 2 intervals Ipopt had not converged after 3000 iterations,
       on 4 it converges in ~320 */
    double *x;
    nlp_result r;
    predict_problem *p = solve_marathon(model, 4, 0, 1, &x, &r, NULL);
    if (!p) return;
    const predict_layout *L = predict_get_layout(p);
    double lo, hi, tie = tie_spread(p, x, L->c_v, L->nvol, &lo, &hi);
    int nm = p->model->nmuscle;
    double *factors = malloc(sizeof(double) * 3 * p->model->nbody), *c_m = malloc(sizeof(double) * nm);
    predict_solution_body(p, x, factors, c_m);
    double twin = 0.0;
    for (int i = 0; i < nm; i++) twin = fmax(twin, fabs(c_m[i] - c_m[p->mirror_muscle[i]]));
    predict_summary s;
    predict_summarise(p, x, &s);
    printf("free-volume marathon, mesh 4: status %d after %d iterations; %d volume factors tied to %.1e, in "
           "[%.4f, %.4f]; twins differ by %.1e; total volume %.5f of the generic\n",
           r.status, r.iterations, L->nvol, tie, lo, hi, twin, s.volume_ratio);
    CHECK(L->nvol == 46);
    CHECK(tie <= 1e-5);
    CHECK(lo >= 1.0 - 1e-9 && hi <= 1.2 + 1e-9);
    CHECK(twin == 0.0);
    CHECK(s.volume_ratio >= 0.95 - 1e-5 && s.volume_ratio <= 1.05 + 1e-5);
    free(factors);
    free(c_m);
    free(x);
    predict_destroy(p);
}

int main(void)
{
    char model[4096];
    test_shared_path(model, sizeof model, "models/Hamner_modified.osim");
    double *x;
    nlp_result r;
    nlp_duals d = {0};
    predict_problem *p = solve_marathon(model, 2, 1, 0, &x, &r, &d);
    if (!p) return check_report("test_predict_solution");
    check_kkt(p, x, &d);
    free_duals(&d);
    const nlp *np = predict_nlp(p);
    const predict_layout *L = predict_get_layout(p);
    CHECK(L->nfree == 12);
    double lo, hi, tie = tie_spread(p, x, L->c_s, L->nfree, &lo, &hi);
    predict_summary s;
    predict_summarise(p, x, &s);
    printf("free-shape marathon, mesh 2: status %d after %d iterations; factors tied to %.1e, in [%.4f, %.4f]; "
           "height %.7f m, BMI %.4f, mass %.3f kg\n",
           r.status, r.iterations, tie, lo, hi, s.height, s.bmi, s.body_mass);
    CHECK(tie <= 1e-5);
    CHECK(lo >= 0.8 - 1e-9 && hi <= 1.2 + 1e-9);
    CHECK(fabs(s.height - 1.76) <= 1e-5);
    CHECK(s.bmi >= 17.5 - 1e-4 && s.bmi <= 25.5 + 1e-4);
    check_forward_body(p, x, s.body_mass);
    check_resume(np, x, &r, &s, p);
    free(x);
    predict_destroy(p);
    check_free_volumes(model);
    return check_report("test_predict_solution");
}
