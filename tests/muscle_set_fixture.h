/* muscle_set_fixture.h - what test_muscle_set (networks) and
 * test_muscle_set_native (native geometry) share: the generic model with
 * its muscle parameters and joint limits, a muscle set over it, random
 * collocation-point states, and the two checks that do not depend on the
 * geometry source: the sparse Jacobian against central differences and the
 * value path against the Jacobian and scalar paths. Header-only, as
 * test_util.h. */
#ifndef MSK_TEST_MUSCLE_SET_FIXTURE_H
#define MSK_TEST_MUSCLE_SET_FIXTURE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "muscle_set_internal.h"
#include "msk/muscles.h"
#include "msk/passive.h"
#include "test_util.h"

typedef struct msf_fixture {
    msk_model *m;
    double *sigma, *slow;
    msk_passive_limit *limits;
    msk_muscle_set *set;
    msk_muscle_set_data *d;
    msk_muscle_set_layout L;
} msf_fixture;

static inline void msf_fail(const msk_error *err)
{
    fprintf(stderr, "FAIL: %s\n", err->message);
    exit(1);
}

/* The generic model, the shared muscle parameters and joint limit torques;
 * no set yet (msf_create). */
static inline void msf_load(msf_fixture *f)
{
    msk_error err;
    char path[4096];
    memset(f, 0, sizeof *f);
    f->m = test_read_generic();
    f->sigma = calloc((size_t)f->m->nmuscle, sizeof(double));
    f->slow = calloc((size_t)f->m->nmuscle, sizeof(double));
    f->limits = calloc((size_t)f->m->ncoord, sizeof *f->limits);
    test_shared_path(path, sizeof path, "reference/muscle_parameters.tsv");
    if (msk_muscle_read_parameters(path, f->m, f->sigma, f->slow, NULL, &err)) msf_fail(&err);
    test_shared_path(path, sizeof path, "reference/joint_limit_torques.tsv");
    if (msk_passive_read_limits(path, f->m, f->limits, &err)) msf_fail(&err);
}

/* The sprint set's configuration on the given geometry (networks and their
 * input sources, or NULL for the native geometry). */
static inline msk_muscle_set_config msf_config(const msf_fixture *f, const msk_mlp *const *nets,
                                               const int *const *source, msk_geometry_source geometry)
{
    msk_muscle_set_config c = {f->m, nets, source, f->sigma, f->slow, f->limits, MSK_GAIT_SPRINT, geometry};
    return c;
}

static inline void msf_create(msf_fixture *f, const msk_muscle_set_config *c)
{
    msk_error err;
    if (!(f->set = msk_muscle_set_create(c, &err))) msf_fail(&err);
    if (!(f->d = msk_muscle_set_data_create(f->set))) {
        fprintf(stderr, "FAIL: msk_muscle_set_data_create\n");
        exit(1);
    }
    msk_muscle_set_get_layout(f->set, &f->L);
}

static inline void msf_destroy(msf_fixture *f)
{
    msk_muscle_set_data_destroy(f->d);
    msk_muscle_set_destroy(f->set);
    free(f->sigma);
    free(f->slow);
    free(f->limits);
    msk_model_destroy(f->m);
}

/* A random state inside 70 % of the running ranges, bodies 0.85..1.15. */
static inline void msf_random_state(const msf_fixture *f, test_rng *r, double *x)
{
    const msk_muscle_set_layout *L = &f->L;
    for (int k = 0; k < L->ncoord; k++) {
        double lo = -0.1, hi = 0.1;
        test_running_range(MSK_NAME(f->m, f->m->coords[k].name), &lo, &hi);
        x[L->q + k] = test_uniform(r, 0.7 * lo, 0.7 * hi);
        x[L->qdot + k] = test_uniform(r, -5, 5);
    }
    for (int i = 0; i < 3 * (L->nbody - 1); i++) x[L->scale + i] = test_uniform(r, 0.85, 1.15);
    for (int i = 0; i < L->nmuscle; i++) {
        x[L->activation + i] = test_uniform(r, 0.05, 1);
        x[L->tendon_force + i] = test_uniform(r, 0.05, 1.2);
        x[L->tendon_force_rate + i] = test_uniform(r, -10, 10);
        x[L->volume + i] = test_uniform(r, 1, 1.2);
    }
}

/* The sparse Jacobian on `nstates` random states against central
 * differences of the values, every entry: best of steps 1e-3 .. 1e-6,
 * relative to max(|J|, |FD|, 1e-4 max(1, |output|)) (a muscle whose net
 * heat is cut to 0 has derivatives of 1e-8 W that are round-off). Prints
 * the worst entry under `label`; *outside gets the largest difference of an
 * entry outside the declared pattern (relative to max(1, |output|)).
 * Returns the worst relative error. */
static inline double msf_jacobian_check(const msf_fixture *f, int nstates, const char *label, double *outside)
{
    const msk_muscle_set_layout *L = &f->L;
    size_t no = (size_t)L->noutput, ni = (size_t)L->ninput;
    double *x = malloc(ni * sizeof *x), *out = malloc(no * sizeof *out), *jac = malloc((size_t)L->nnz * sizeof *jac);
    double *dense = calloc(no * ni, sizeof *dense), *best = malloc(no * sizeof *best);
    double *op = malloc(no * sizeof *op), *om = malloc(no * sizeof *om);
    unsigned char *in_pattern = calloc(no * ni, 1);
    const int *rows = msk_muscle_set_pattern_rows(f->set), *cols = msk_muscle_set_pattern_cols(f->set);
    for (int e = 0; e < L->nnz; e++) in_pattern[(size_t)rows[e] * ni + cols[e]] = 1;
    test_rng r = {31};
    double worst = 0;
    int wo = 0, wi = 0;
    *outside = 0;
    for (int n = 0; n < nstates; n++) {
        msf_random_state(f, &r, x);
        msk_muscle_set_eval(f->set, f->d, x, out, jac);
        memset(dense, 0, no * ni * sizeof *dense);
        for (int e = 0; e < L->nnz; e++) dense[(size_t)rows[e] * ni + cols[e]] = jac[e];
        for (size_t i = 0; i < ni; i++) {
            double x0 = x[i];
            for (size_t o = 0; o < no; o++) best[o] = INFINITY;
            for (double step = 1e-3; step > 1e-7; step /= 10) {
                double h = step * fmax(1.0, fabs(x0));
                x[i] = x0 + h;
                msk_muscle_set_eval(f->set, f->d, x, op, NULL);
                x[i] = x0 - h;
                msk_muscle_set_eval(f->set, f->d, x, om, NULL);
                x[i] = x0;
                for (size_t o = 0; o < no; o++) {
                    double fd = (op[o] - om[o]) / (2 * h), J = dense[o * ni + i];
                    double floor = 1e-4 * fmax(1.0, fabs(out[o]));
                    best[o] = fmin(best[o], fabs(J - fd) / fmax(fmax(fabs(J), fabs(fd)), floor));
                    if (!in_pattern[o * ni + i] && step == 1e-5)
                        *outside = fmax(*outside, fabs(fd) / fmax(1.0, fabs(out[o])));
                }
            }
            for (size_t o = 0; o < no; o++)
                if (best[o] > worst) { worst = best[o]; wo = (int)o; wi = (int)i; }
        }
    }
    char on[128], in[128];
    msk_muscle_set_output_name(f->set, wo, on, sizeof on);
    msk_muscle_set_input_name(f->set, wi, in, sizeof in);
    printf("Jacobian (%d x %d, %d pattern entries) against central differences, %s, %d states: worst relative "
           "error %.2e (d %s / d %s); largest difference outside the pattern %.2e\n",
           L->noutput, L->ninput, L->nnz, label, nstates, worst, on, in, *outside);
    free(x); free(out); free(jac); free(dense); free(best); free(op); free(om); free(in_pattern);
    return worst;
}

/* The value path (jac NULL) against the Jacobian path's values (worst[0])
 * and the scalar value path (worst[1]), and the scalar against the Jacobian
 * path (worst[2]), on `nstates` random states (every other one with the
 * previous state's body, so that the cached scaling is used too), each
 * |a - b| relative to the output's largest |value| over the states, at
 * least `floor`. Differences above 1e-13 are shown (the first five). */
static inline void msf_value_paths_check(const msf_fixture *f, int nstates, double floor, double worst[3])
{
    const msk_muscle_set_layout *L = &f->L;
    size_t no = (size_t)L->noutput, ni = (size_t)L->ninput;
    double *x = malloc(ni * (size_t)nstates * sizeof *x), *scale = calloc(no, sizeof *scale);
    double *vec = malloc(no * (size_t)nstates * sizeof *vec), *sca = malloc(no * (size_t)nstates * sizeof *sca);
    double *tan = malloc(no * (size_t)nstates * sizeof *tan), *jac = malloc((size_t)L->nnz * sizeof *jac);
    test_rng r = {4242};
    for (int n = 0; n < nstates; n++) {
        double *xn = x + ni * n;
        msf_random_state(f, &r, xn);
        if (n % 2) memcpy(xn + L->scale, x + L->scale, sizeof *x * 3 * (L->nbody - 1));
        msk_muscle_set_eval(f->set, f->d, xn, vec + no * n, NULL);
        muscle_set_eval_scalar(f->set, f->d, xn, sca + no * n);
        msk_muscle_set_eval(f->set, f->d, xn, tan + no * n, jac);
        for (size_t o = 0; o < no; o++) scale[o] = fmax(scale[o], fabs(sca[no * n + o]));
    }
    int wo = 0, shown = 0;
    worst[0] = worst[1] = worst[2] = 0;
    for (int n = 0; n < nstates; n++)
        for (size_t o = 0; o < no; o++) {
            double s = fmax(scale[o], floor), v = vec[no * n + o], c = sca[no * n + o], t = tan[no * n + o];
            double et = fabs(v - t) / s, es = fabs(v - c) / s;
            if (!(et <= worst[0])) { worst[0] = et; wo = (int)o; }
            if (!(es <= worst[1])) worst[1] = es;
            worst[2] = fmax(worst[2], fabs(c - t) / s);
            if ((!(et <= 1e-13) || !(es <= 1e-13)) && shown++ < 5) {
                char name[128];
                msk_muscle_set_output_name(f->set, (int)o, name, sizeof name);
                fprintf(stderr, "state %d %s: vector %.17g scalar %.17g tangent %.17g\n", n, name, v, c, t);
            }
        }
    char on[128];
    msk_muscle_set_output_name(f->set, wo, on, sizeof on);
    printf("value path against the Jacobian path's values, %d states: worst %.2e of the output's scale (%s); against "
           "the scalar value path %.2e; scalar against Jacobian path %.2e\n", nstates, worst[0], on, worst[1], worst[2]);
    free(x); free(scale); free(vec); free(sca); free(tan); free(jac);
}

#endif
