/* test_predict_solution - a free-shape marathon (spec 6.6) solved to
 * convergence on a 2-interval mesh: at the solution the free factors are
 * tied (the same at every collocation point), inside [0.8, 1.2], the height
 * is the fixed 1.76 m and the BMI inside [17.5, 25.5], to Ipopt's constraint
 * tolerance (issue 16: "the ties and constraints hold at the solution").
 * Then a resume from that solution (as `--resume` does from a saved
 * iterate: only x, Ipopt's warm start of predict_solver_options) stays
 * at the optimum within a few iterations (issue 15). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "nlp.h"
#include "predict.h"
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
    nlp_options o = predict_solver_options(3000, 1);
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

int main(void)
{
    char model[4096];
    test_shared_path(model, sizeof model, "models/Hamner_modified.osim");
    predict_config c = {PREDICT_MARATHON, 2, model, getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT,
                        test_shared_dir(), NULL, NULL, NULL, 1, 1, 0.0, 0, 0};
    msk_error err;
    predict_problem *p = predict_create(&c, &err);
    if (!p) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        return 1;
    }
    const nlp *np = predict_nlp(p);
    const predict_layout *L = predict_get_layout(p);
    double *x = malloc(sizeof(double) * np->nx);
    nlp_options o = predict_solver_options(3000, 0);
    nlp_result r = {0};
    CHECK(nlp_solve(np, &o, x, &r, &err) == MSK_OK);
    CHECK(r.status == 0 || r.status == 1);
    double tie = 0.0, lo = INFINITY, hi = -INFINITY;
    CHECK(L->nfree == 12);
    for (int f = 0; f < L->nfree; f++) {
        double v1 = predict_physical(p, x, L->slack0 + L->c_s + f);
        for (int n = 1; n < L->nnode; n++) {
            double v = predict_physical(p, x, L->slack0 + (n - 1) * L->nslack + L->c_s + f);
            tie = fmax(tie, fabs(v - v1));
            lo = fmin(lo, v);
            hi = fmax(hi, v);
        }
    }
    predict_summary s;
    predict_summarise(p, x, &s);
    printf("free-shape marathon, mesh 2: status %d after %d iterations; factors tied to %.1e, in [%.4f, %.4f]; "
           "height %.7f m, BMI %.4f, mass %.3f kg\n",
           r.status, r.iterations, tie, lo, hi, s.height, s.bmi, s.body_mass);
    CHECK(tie <= 1e-5);
    CHECK(lo >= 0.8 - 1e-9 && hi <= 1.2 + 1e-9);
    CHECK(fabs(s.height - 1.76) <= 1e-5);
    CHECK(s.bmi >= 17.5 - 1e-4 && s.bmi <= 25.5 + 1e-4);
    check_resume(np, x, &r, &s, p);
    free(x);
    predict_destroy(p);
    return check_report("test_predict_solution");
}
