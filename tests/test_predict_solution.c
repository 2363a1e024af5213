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
 * check drifted 411 deg within 6 ms while it integrated the generic body). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "nlp.h"
#include "predict.h"
#include "predict_forward.h"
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
    check_forward_body(p, x, s.body_mass);
    check_resume(np, x, &r, &s, p);
    free(x);
    predict_destroy(p);
    return check_report("test_predict_solution");
}
