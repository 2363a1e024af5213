/* bench_predict - time per constraint Jacobian (and objective gradient) of
 * the predictive problem at the initial guess, mesh 50 (150 collocation
 * points), 1 and 2 threads, beside the authors' 2.0-3.2 s (CasADi with their
 * taped OpenSim, 10 threads; predictive-simulation.md section 8). The solves
 * themselves: bench/bench_predict.sh.
 * Usage: bench_predict [MESH] [WEIGHTS_DIR] (MSK_SHARED for the model). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_util.h"

#include "predict.h"

int main(int argc, char **argv)
{
    const char *shared = getenv("MSK_SHARED") && *getenv("MSK_SHARED") ? getenv("MSK_SHARED") : "../shared";
    int mesh = argc > 1 ? atoi(argv[1]) : 50;
    const char *weights = argc > 2 ? argv[2] : "weights/Hamner_modified";
    char model[4096];
    snprintf(model, sizeof model, "%s/models/Hamner_modified.osim", shared);
    printf("predictive sprint, mesh %d; best of 5\nthreads\tjacobian_ms\tvalues_ms\tauthors_jacobian_ms\n", mesh);
    for (int threads = 1; threads <= 2; threads++) {
        predict_config c = {PREDICT_SPRINT, mesh, model, weights, shared, NULL, NULL, NULL, threads, 0, 0.0, 0, 0};
        msk_error err;
        predict_problem *p = predict_create(&c, &err);
        if (!p) {
            fprintf(stderr, "bench_predict: %s\n", err.message);
            return 1;
        }
        const nlp *np = predict_nlp(p);
        double *x = malloc(sizeof(double) * np->nx), *g = malloc(sizeof(double) * np->ng);
        double *jac = malloc(sizeof(double) * np->nnz), *grad = malloc(sizeof(double) * np->nx);
        memcpy(x, np->x0, sizeof(double) * np->nx);
        double tj = INFINITY, tg = INFINITY;
        for (int round = 0; round < 5; round++) {
            x[0] *= 1 + 1e-12; /* a new point: nothing cached */
            double t0 = bench_now();
            nlp_eval_jac(np, x, jac);
            np->obj(np->obj_ctx, x, grad);
            tj = fmin(tj, bench_now() - t0);
            x[0] *= 1 + 1e-12;
            t0 = bench_now();
            nlp_eval_g(np, x, g);
            tg = fmin(tg, bench_now() - t0);
        }
        printf("%d\t%.1f\t%.1f\t2000-3200\n", threads, 1e3 * tj, 1e3 * tg);
        free(x); free(g); free(jac); free(grad);
        predict_destroy(p);
    }
    return 0;
}
