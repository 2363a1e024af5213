/* bench_capacity - time of `optimizer capacity`'s solves on the committed
 * networks: one capacity solve (network geometry + Ipopt) per DOF and
 * direction, and all 3 DOFs x 2 directions x 20 poses of one model (generic),
 * with the reference geometry and the closed form beside them.
 * Usage: bench_capacity [WEIGHTS_DIR] (MSK_SHARED for the model). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "bench_util.h"

#include "capacity.h"
#include "msk/osim.h"
#include "msk/plan.h"

int main(int argc, char **argv)
{
    const char *shared = getenv("MSK_SHARED") && *getenv("MSK_SHARED") ? getenv("MSK_SHARED") : "../shared";
    const char *weights = argc > 1 ? argv[1] : "weights/Hamner_modified";
    char model_path[4096], params[4096];
    snprintf(model_path, sizeof model_path, "%s/models/Hamner_modified.osim", shared);
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", shared);
    msk_error err;
    msk_model *g = msk_osim_read(model_path, &err);
    if (!g) { fprintf(stderr, "%s\n", err.message); return 1; }
    double *sigma = malloc(sizeof *sigma * (size_t)g->nmuscle), *f = malloc(sizeof *f * (size_t)g->nbody * 3);
    cap_networks nets;
    cap_model gen;
    msk_plan plan;
    for (int i = 0; i < 3 * g->nbody; i++) f[i] = 1;
    double t0 = bench_now();
    if (msk_muscle_read_parameters(params, g, sigma, NULL, NULL, &err) || cap_networks_load(&nets, g, model_path, weights, &err) ||
        cap_model_build(&gen, g, &nets, "generic", f, NULL, sigma, &err) || msk_plan_load(&plan, NULL, g, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    double t_load = bench_now() - t0;
    printf("load: vetted.json + SHA-256 + 92 networks + generic parameters: %.1f ms\n", 1e3 * t_load);
    nlp_options o = {.tol = 1e-8};
    printf("coordinate\tdirection\tmuscles\tsolves\tnet_ms_per_solve\tnet_iterations_mean\tref_ms_per_solve\t"
           "closed_form_us\n");
    double total_net = 0, total_ref = 0;
    int nsolve = 0;
    for (int k = 0; k < cap_ndof; k++) {
        int c = msk_model_coordinate(g, cap_dofs[k].coord);
        for (int dir = 0; dir < 2; dir++) {
            double tn = 0, tr = 0, to = 0, it = 0;
            int n = 0, nm = 0;
            for (int p = 0; p < 20; p++) {
                double q = plan.range_lo[c] + (plan.range_hi[c] - plan.range_lo[c]) * p / 19.0, v;
                cap_problem cp;
                nlp_result r;
                double a = bench_now();
                if (cap_problem_setup(&cp, g, &nets, &gen, c, q, dir ? -1 : 1, 1, &err) ||
                    cap_solve(&cp, &o, &v, &r, &err)) { fprintf(stderr, "%s\n", err.message); return 1; }
                double b = bench_now();
                for (int rep = 0; rep < 100; rep++) v = cap_oracle(&cp, NULL, NULL);
                double cc = bench_now();
                nm = cp.n;
                cap_problem_free(&cp);
                tn += b - a;
                to += (cc - b) / 100;
                it += r.iterations;
                a = bench_now();
                if (cap_problem_setup(&cp, g, &nets, &gen, c, q, dir ? -1 : 1, 0, &err) ||
                    cap_solve(&cp, &o, &v, &r, &err)) { fprintf(stderr, "%s\n", err.message); return 1; }
                tr += bench_now() - a;
                cap_problem_free(&cp);
                n++;
            }
            printf("%s\t%s\t%d\t%d\t%.2f\t%.1f\t%.2f\t%.1f\n", cap_dofs[k].coord,
                   dir ? cap_dofs[k].negative : cap_dofs[k].positive, nm, n, 1e3 * tn / n, it / n, 1e3 * tr / n,
                   1e6 * to / n);
            total_net += tn;
            total_ref += tr;
            nsolve += n;
        }
    }
    printf("one model, all DOFs and poses (%d network solves): %.2f s networks, %.2f s reference geometry\n", nsolve,
           total_net, total_ref);
    msk_plan_free(&plan);
    cap_model_free(&gen);
    cap_networks_free(&nets);
    free(sigma);
    free(f);
    msk_model_destroy(g);
    return 0;
}
