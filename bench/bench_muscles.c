/* bench_muscles - time per collocation point of the predictive simulations'
 * muscles (msk/muscles.h): all 92 muscles of Hamner_modified with their
 * vetted networks (l_mt, R; with the Jacobian also dR/dq, dR/ds), the
 * muscle equations, metabolic rates and joint torques; values, and values +
 * the sparse Jacobian; one body for all points (lambda, k_mass reused) and
 * another body at every point. One thread, best of 5. Targets (issue 14):
 * <= 20 us value, <= 150 us with the Jacobian. The value path before it was
 * vectorised across muscles (muscle_set_eval_scalar: one network and one
 * muscle at a time, libm) is timed in the same run as the baseline, so that
 * the speed-up shows on a loaded machine too.
 * Usage: bench_muscles [N] [WEIGHTS_DIR] (MSK_SHARED for the model). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_util.h"

#include "capacity.h"
#include "msk/muscle.h"
#include "msk/muscles.h"
#include "msk/osim.h"
#include "muscle_set_internal.h"

#define NSTATE 32

/* Best of 5 rounds of n points, us per point; scalar: the baseline value path. */
static double time_us(msk_muscle_set *set, msk_muscle_set_data *d, const double *x, int ninput, double *out,
                      double *jac, int n, int scalar)
{
    double best = INFINITY;
    for (int round = 0; round < 5; round++) {
        double t0 = bench_now();
        for (int i = 0; i < n; i++) {
            const double *xi = x + (size_t)(i % NSTATE) * ninput;
            if (scalar) muscle_set_eval_scalar(set, d, xi, out);
            else msk_muscle_set_eval(set, d, xi, out, jac);
        }
        best = fmin(best, (bench_now() - t0) / n);
    }
    return 1e6 * best;
}

int main(int argc, char **argv)
{
    const char *shared = getenv("MSK_SHARED") && *getenv("MSK_SHARED") ? getenv("MSK_SHARED") : "../shared";
    int n = argc > 1 ? atoi(argv[1]) : 20000;
    const char *weights = argc > 2 ? argv[2] : "weights/Hamner_modified";
    char model[4096], params[4096], limits_path[4096];
    snprintf(model, sizeof model, "%s/models/Hamner_modified.osim", shared);
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", shared);
    snprintf(limits_path, sizeof limits_path, "%s/reference/joint_limit_torques.tsv", shared);
    msk_error err;
    msk_model *m = msk_osim_read(model, &err);
    cap_networks nets;
    if (!m || cap_networks_load(&nets, m, model, weights, &err)) {
        fprintf(stderr, "bench_muscles: %s\n", err.message);
        return 1;
    }
    double *sigma = malloc(sizeof(double) * m->nmuscle), *slow = malloc(sizeof(double) * m->nmuscle);
    msk_passive_limit *limits = calloc((size_t)m->ncoord, sizeof *limits);
    if (msk_muscle_read_parameters(params, m, sigma, slow, NULL, &err) ||
        msk_passive_read_limits(limits_path, m, limits, &err)) {
        fprintf(stderr, "bench_muscles: %s\n", err.message);
        return 1;
    }
    msk_muscle_set_config c = {m, (const msk_mlp *const *)nets.net, (const int *const *)nets.source, sigma, slow,
                               limits, MSK_GAIT_SPRINT, MSK_GEOMETRY_NETWORKS};
    msk_muscle_set *set = msk_muscle_set_create(&c, &err);
    if (!set) {
        fprintf(stderr, "bench_muscles: %s\n", err.message);
        return 1;
    }
    msk_muscle_set_data *d = msk_muscle_set_data_create(set);
    msk_muscle_set_layout L;
    msk_muscle_set_get_layout(set, &L);
    double *x = malloc(sizeof(double) * NSTATE * L.ninput), *out = malloc(sizeof(double) * L.noutput);
    double *jac = malloc(sizeof(double) * L.nnz);
    unsigned long long seed = 9;
    for (int s = 0; s < NSTATE; s++) {
        double *xs = x + (size_t)s * L.ninput;
        for (int k = 0; k < L.ncoord; k++) {
            xs[L.q + k] = bench_uniform(&seed, -0.3, 0.3);
            xs[L.qdot + k] = bench_uniform(&seed, -3, 3);
        }
        for (int i = 0; i < 3 * (L.nbody - 1); i++) xs[L.scale + i] = bench_uniform(&seed, 0.85, 1.15);
        for (int i = 0; i < L.nmuscle; i++) {
            xs[L.activation + i] = bench_uniform(&seed, 0.05, 1);
            xs[L.tendon_force + i] = bench_uniform(&seed, 0.05, 1);
            xs[L.tendon_force_rate + i] = bench_uniform(&seed, -10, 10);
            xs[L.volume + i] = 1.0;
        }
    }
    double ts_other = time_us(set, d, x, L.ninput, out, NULL, n, 1);
    double tv_other = time_us(set, d, x, L.ninput, out, NULL, n, 0);
    double tj_other = time_us(set, d, x, L.ninput, out, jac, n / 10 + 1, 0);
    for (int s = 1; s < NSTATE; s++)
        memcpy(x + (size_t)s * L.ninput + L.scale, x + L.scale, sizeof(double) * 3 * (L.nbody - 1));
    double ts_one = time_us(set, d, x, L.ninput, out, NULL, n, 1);
    double tv_one = time_us(set, d, x, L.ninput, out, NULL, n, 0);
    double tj_one = time_us(set, d, x, L.ninput, out, jac, n / 10 + 1, 0);
    printf("Hamner_modified, 92 muscles with vetted networks, sprint mtp spring; 1 thread, best of 5\n");
    printf("what\tus_per_point\ttarget\n");
    printf("value (%d outputs), one body for all points\t%.2f\t20\n", L.noutput, tv_one);
    printf("  baseline: scalar value path (one network, one muscle at a time)\t%.2f\t-\n", ts_one);
    printf("value, another body at every point (lambda from the networks again)\t%.2f\t20\n", tv_other);
    printf("  baseline: scalar value path\t%.2f\t-\n", ts_other);
    printf("value + Jacobian (%d entries), one body for all points\t%.2f\t150\n", L.nnz, tj_one);
    printf("value + Jacobian, another body at every point\t%.2f\t150\n", tj_other);
    return 0;
}
