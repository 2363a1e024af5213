/* test_predict - the predictive simulation's NLP (optimizer/predict.h) on a
 * small mesh: every constraint Jacobian entry and the objective gradient
 * against central differences (nlp_check_jacobian), for the sprint and the
 * marathon, fixed and free shape and free volumes (spec 6.6), and free shape
 * with the native geometry in place of the networks, at the initial guess
 * and at a perturbed point. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "predict.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

static void check_task(predict_task task, int shape_free, int volume_free, int native, const char *name)
{
    char model[4096];
    test_shared_path(model, sizeof model, "models/Hamner_modified.osim");
    predict_config c = {task, 2, model, getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT,
                        test_shared_dir(), NULL, NULL, NULL, 1, shape_free, 0, volume_free, native};
    msk_error err;
    predict_problem *p = predict_create(&c, &err);
    if (!p) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    const nlp *np = predict_nlp(p);
    double *x = malloc(sizeof(double) * np->nx);
    memcpy(x, np->x0, sizeof(double) * np->nx);
    FILE *rep = getenv("PREDICT_REPORT") ? stderr : NULL;
    double e0 = nlp_check_jacobian(np, x, 1e-6, rep);
    test_rng r = {77};
    for (int i = 0; i < np->nx; i++) {
        double lo = np->x_lo[i], hi = np->x_hi[i];
        double v = x[i] + 0.05 * test_uniform(&r, -1, 1) * fmax(1.0, fabs(x[i]));
        if (hi > lo) x[i] = fmin(hi, fmax(lo, v));
    }
    double e1 = nlp_check_jacobian(np, x, 1e-6, rep);
    printf("%s, mesh 2: %d variables, %d constraints, %d Jacobian entries; worst |analytic - central difference| / "
           "max(1, |analytic|): %.2e at the guess, %.2e perturbed\n", name, np->nx, np->ng, np->nnz, e0, e1);
    /* Central differences at h = 1e-6 carry round-off of about 1e-16 |g| / h:
       rows of ~1e4 N with contact give ~1e-5 on entries that are exactly 0
       (pelvis_tx: the floor is the same everywhere). Real errors are 1e-3 and up. */
    CHECK(e0 < 5e-5);
    CHECK(e1 < 5e-5);
    free(x);
    predict_destroy(p);
}

int main(void)
{
    check_task(PREDICT_SPRINT, 0, 0, 0, "sprint");
    check_task(PREDICT_MARATHON, 0, 0, 0, "marathon");
    check_task(PREDICT_SPRINT, 1, 0, 0, "sprint, free shape (12 factors, ties, height, BMI)");
    check_task(PREDICT_MARATHON, 1, 0, 0, "marathon, free shape");
    check_task(PREDICT_SPRINT, 0, 1, 0, "sprint, free volumes (46 pairs, ties, total volume)");
    check_task(PREDICT_MARATHON, 1, 0, 1, "marathon, free shape, native geometry (issue 16's surrogate check)");
    return check_report("test_predict");
}
