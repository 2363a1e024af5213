/* test_muscle_set_native - msk_muscle_set with MSK_GEOMETRY_NATIVE (issue
 * 16): all 92 muscles of Hamner_modified at one collocation point on the
 * scaled model's exact geometry (msk/native_geometry.h), no networks:
 *  - wiring: every muscle's outputs equal msk_muscle_point at the native
 *    l_mt, v_mt = -R^T qdot, lambda and k_mass; the muscle torques equal
 *    sum R F_T (mtp: none) with R from msk_native_geometry_eval;
 *  - lambda and dlambda from msk_muscle_set_scaling equal
 *    msk_native_geometry_lambda (compacted to the set's factor columns),
 *    dlambda against central differences;
 *  - the value path (jac NULL) against the Jacobian path's values and the
 *    scalar value path, every output, to 1e-13 of its scale (at least 1e-2);
 *  - the sparse Jacobian against central differences of the values (best
 *    of steps 1e-3 .. 1e-6, relative to max(|J|, |FD|, 1e-4 max(1,
 *    |output|)), as test_muscle_set does for the networks); entries outside
 *    the declared pattern must be zero in the differences too;
 *  - an unknown geometry source is refused with one line. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "muscle_set_internal.h"
#include "msk/muscle.h"
#include "msk/muscles.h"
#include "msk/native_geometry.h"
#include "msk/passive.h"
#include "test_util.h"

typedef struct fixture {
    msk_model *m;
    double *sigma, *slow;
    msk_passive_limit *limits;
    msk_muscle_set *set;
    msk_muscle_set_data *d;
    msk_muscle_set_layout L;
    msk_native_geometry *g;
} fixture;

static msk_muscle_set_config config_of(const fixture *f, msk_geometry_source source)
{
    msk_muscle_set_config c = {f->m, NULL, NULL, f->sigma, f->slow, f->limits, MSK_GAIT_SPRINT, source};
    return c;
}

static void setup(fixture *f)
{
    msk_error err;
    char path[4096];
    f->m = test_read_generic();
    f->sigma = calloc((size_t)f->m->nmuscle, sizeof(double));
    f->slow = calloc((size_t)f->m->nmuscle, sizeof(double));
    f->limits = calloc((size_t)f->m->ncoord, sizeof *f->limits);
    test_shared_path(path, sizeof path, "reference/muscle_parameters.tsv");
    int ok = msk_muscle_read_parameters(path, f->m, f->sigma, f->slow, NULL, &err) == MSK_OK;
    test_shared_path(path, sizeof path, "reference/joint_limit_torques.tsv");
    ok = ok && msk_passive_read_limits(path, f->m, f->limits, &err) == MSK_OK;
    msk_muscle_set_config c = config_of(f, MSK_GEOMETRY_NATIVE);
    ok = ok && (f->set = msk_muscle_set_create(&c, &err)) != NULL;
    ok = ok && (f->g = msk_native_geometry_create(f->m, &err)) != NULL;
    if (!ok) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    f->d = msk_muscle_set_data_create(f->set);
    TEST_CHECK(f->d != NULL, "msk_muscle_set_data_create");
    msk_muscle_set_get_layout(f->set, &f->L);
}

static void random_state(const fixture *f, test_rng *r, double *x)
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

/* Factors nbody x 3 (ground 1) and the native pose of muscle i (its
 * coordinates from x, the others at default) from the set's inputs. */
static void native_inputs(const fixture *f, const double *x, int i, double *factors, double *q)
{
    const msk_muscle_set_layout *L = &f->L;
    const msk_muscle *mu = &f->m->muscles[i];
    factors[0] = factors[1] = factors[2] = 1.0;
    memcpy(factors + 3, x + L->scale, sizeof *x * 3 * (size_t)(L->nbody - 1));
    for (int k = 0; k < L->ncoord; k++) q[k] = f->m->coords[k].default_value;
    for (int c = 0; c < mu->ncoord; c++) {
        int k = f->m->muscle_coords[mu->coord_adr + c];
        q[k] = x[L->q + k];
    }
}

static void wiring_check(fixture *f)
{
    const msk_muscle_set_layout *L = &f->L;
    const msk_model *m = f->m;
    double *x = malloc(sizeof *x * (size_t)L->ninput), *out = malloc(sizeof *out * (size_t)L->noutput);
    double *fac = malloc(sizeof *fac * 3 * (size_t)m->nbody), *q = malloc(sizeof *q * (size_t)m->ncoord);
    double *torque = calloc((size_t)m->ncoord, sizeof *torque), *lam = malloc(sizeof *lam * (size_t)m->nmuscle);
    test_rng r = {16};
    random_state(f, &r, x);
    msk_muscle_set_eval(f->set, f->d, x, out, NULL);
    double k_mass, worst = 0, worst_torque = 0;
    native_inputs(f, x, 0, fac, q);
    msk_muscle_set_scaling(f->set, f->d, fac, lam, &k_mass, NULL, NULL);
    for (int i = 0; i < m->nmuscle; i++) {
        const msk_muscle *mu = &m->muscles[i];
        double R[MSK_NATIVE_MAX_COORD], p_out[MSK_MUSCLE_POINT_NOUT];
        native_inputs(f, x, i, fac, q);
        double l = msk_native_geometry_eval(f->g, i, fac, q, R, NULL, NULL, NULL);
        double v = msk_native_geometry_velocity(f->g, i, x + L->qdot, R, NULL, NULL, NULL, NULL);
        double lambda = msk_native_geometry_lambda(f->g, i, fac, NULL);
        TEST_CHECK(lambda == lam[i], "%s: lambda %.17g vs the set's %.17g", MSK_NAME(m, mu->name), lambda, lam[i]);
        msk_muscle_point_params p;
        p = (msk_muscle_point_params){mu->f_iso, mu->l_opt, mu->l_ts, mu->pennation, f->sigma[i], f->slow[i],
                                      mu->f_iso * mu->l_opt / f->sigma[i]};
        double in[MSK_MUSCLE_POINT_NIN] = {x[L->activation + i], x[L->tendon_force + i], x[L->tendon_force_rate + i],
                                           x[L->volume + i], l, v, lambda, k_mass};
        msk_muscle_point(&p, in, p_out, NULL, NULL);
        for (int k = 0; k < MSK_MUSCLE_POINT_NOUT; k++) {
            double a = out[L->muscle + i * MSK_MUSCLE_POINT_NOUT + k], e = fabs(a - p_out[k]) / fmax(1.0, fabs(a));
            worst = fmax(worst, e);
        }
        for (int c = 0; c < mu->ncoord; c++)
            torque[m->muscle_coords[mu->coord_adr + c]] += R[c] * p_out[MSK_MP_FORCE];
    }
    for (int k = 0; k < m->ncoord; k++) {
        if (msk_passive_is_mtp(MSK_NAME(m, m->coords[k].name))) continue;
        worst_torque = fmax(worst_torque, fabs(out[L->muscle_torque + k] - torque[k]) / fmax(1.0, fabs(torque[k])));
    }
    printf("wiring: outputs against msk_muscle_point at the native l_mt, v_mt, lambda: worst %.2e; muscle torques "
           "against sum R F_T: %.2e\n", worst, worst_torque);
    TEST_CHECK(worst <= 1e-12, "muscle outputs differ by %.3g", worst);
    TEST_CHECK(worst_torque <= 1e-12, "muscle torques differ by %.3g", worst_torque);
    free(x); free(out); free(fac); free(q); free(torque); free(lam);
}

static void scaling_check(fixture *f)
{
    const msk_muscle_set_layout *L = &f->L;
    int nf = 3 * (L->nbody - 1);
    double *fac = malloc(sizeof(double) * 3 * L->nbody), *lam = malloc(sizeof(double) * L->nmuscle);
    double *dl = malloc(sizeof(double) * L->nmuscle * nf), *lp = malloc(sizeof(double) * L->nmuscle);
    double *lm = malloc(sizeof(double) * L->nmuscle), k;
    test_rng r = {3};
    for (int i = 0; i < 3 * L->nbody; i++) fac[i] = i < 3 ? 1.0 : test_uniform(&r, 0.85, 1.15);
    msk_muscle_set_scaling(f->set, f->d, fac, lam, &k, dl, NULL);
    int differ = 0;
    for (int i = 0; i < L->nmuscle; i++) {
        const msk_muscle *mu = &f->m->muscles[i];
        double g[MSK_NATIVE_MAX_DIR];
        differ += msk_native_geometry_lambda(f->g, i, fac, g) != lam[i];
        for (int j = 0; j < 3 * mu->nbody; j++) {
            int b = f->m->muscle_bodies[mu->body_adr + j / 3];
            if (b > 0) differ += dl[i * nf + 3 * (b - 1) + j % 3] != g[j];
        }
    }
    double worst = 0;
    for (int j = 0; j < nf; j++) {
        double x0 = fac[3 + j], h = 1e-5;
        fac[3 + j] = x0 + h;
        msk_muscle_set_scaling(f->set, f->d, fac, lp, NULL, NULL, NULL);
        fac[3 + j] = x0 - h;
        msk_muscle_set_scaling(f->set, f->d, fac, lm, NULL, NULL, NULL);
        fac[3 + j] = x0;
        for (int i = 0; i < L->nmuscle; i++) worst = fmax(worst, fabs((lp[i] - lm[i]) / (2 * h) - dl[i * nf + j]));
    }
    printf("lambda and dlambda/ds against msk_native_geometry_lambda: %d differ; dlambda/ds against central "
           "differences: max |difference| %.2e\n", differ, worst);
    TEST_CHECK(differ == 0, "lambda differs from msk_native_geometry_lambda");
    TEST_CHECK(worst < 1e-9, "dlambda/ds");
    free(fac); free(lam); free(dl); free(lp); free(lm);
}

/* |a - b| relative to the output's largest |value| over the states, at
 * least 1e-2 (SI units): tfl_l's metabolic rate stays below 1.2e-4 W on
 * these states, the sum of terms that leave 5e-16 W of round-off (7e-12
 * of that scale between the scalar and the Jacobian path, both libm). */
static void value_paths_check(fixture *f)
{
    const msk_muscle_set_layout *L = &f->L;
    enum { NSTATES = 6 };
    size_t no = (size_t)L->noutput, ni = (size_t)L->ninput;
    double *x = malloc(ni * NSTATES * sizeof *x), *scale = calloc(no, sizeof *scale);
    double *vec = malloc(no * NSTATES * sizeof *vec), *sca = malloc(no * NSTATES * sizeof *sca);
    double *tan = malloc(no * NSTATES * sizeof *tan), *jac = malloc((size_t)L->nnz * sizeof *jac);
    test_rng r = {4242};
    for (int n = 0; n < NSTATES; n++) {
        double *xn = x + ni * n;
        random_state(f, &r, xn);
        if (n % 2) memcpy(xn + L->scale, x + L->scale, sizeof *x * 3 * (L->nbody - 1)); /* cached scaling too */
        msk_muscle_set_eval(f->set, f->d, xn, vec + no * n, NULL);
        muscle_set_eval_scalar(f->set, f->d, xn, sca + no * n);
        msk_muscle_set_eval(f->set, f->d, xn, tan + no * n, jac);
        for (size_t o = 0; o < no; o++) scale[o] = fmax(scale[o], fabs(sca[no * n + o]));
    }
    double worst_tan = 0, worst_sca = 0, worst_st = 0;
    int wo = 0;
    for (int n = 0; n < NSTATES; n++)
        for (size_t o = 0; o < no; o++) {
            double s = fmax(scale[o], 1e-2), et = fabs(vec[no * n + o] - tan[no * n + o]) / s;
            if (et > worst_tan) { worst_tan = et; wo = (int)o; }
            worst_sca = fmax(worst_sca, fabs(vec[no * n + o] - sca[no * n + o]) / s);
            worst_st = fmax(worst_st, fabs(sca[no * n + o] - tan[no * n + o]) / s);
        }
    char on[128];
    msk_muscle_set_output_name(f->set, wo, on, sizeof on);
    printf("value path against the Jacobian path's values, %d states: worst %.2e of the output's scale (%s); against "
           "the scalar value path %.2e; scalar against Jacobian path %.2e\n", NSTATES, worst_tan, on, worst_sca, worst_st);
    TEST_CHECK(worst_tan <= 1e-13, "value path vs Jacobian path %.3g", worst_tan);
    TEST_CHECK(worst_sca <= 1e-13, "value path vs scalar path %.3g", worst_sca);
    free(x); free(scale); free(vec); free(sca); free(tan); free(jac);
}

static void jacobian_check(fixture *f)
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
    double worst = 0, outside = 0;
    int wo = 0, wi = 0;
    random_state(f, &r, x);
    msk_muscle_set_eval(f->set, f->d, x, out, jac);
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
                if (!in_pattern[o * ni + i] && step == 1e-5) outside = fmax(outside, fabs(fd) / fmax(1.0, fabs(out[o])));
            }
        }
        for (size_t o = 0; o < no; o++)
            if (best[o] > worst) { worst = best[o]; wo = (int)o; wi = (int)i; }
    }
    char on[128], in[128];
    msk_muscle_set_output_name(f->set, wo, on, sizeof on);
    msk_muscle_set_input_name(f->set, wi, in, sizeof in);
    printf("Jacobian (%d x %d, %d pattern entries) against central differences, native geometry: worst relative "
           "error %.2e (d %s / d %s); largest difference outside the pattern %.2e\n",
           L->noutput, L->ninput, L->nnz, worst, on, in, outside);
    TEST_CHECK(worst < 1e-5, "Jacobian worst %.3g", worst); /* test_muscle_set's bound */
    TEST_CHECK(outside < 1e-9, "outside the pattern %.3g", outside);
    free(x); free(out); free(jac); free(dense); free(best); free(op); free(om); free(in_pattern);
}

static void refusal_check(fixture *f)
{
    msk_error err;
    msk_muscle_set_config c = config_of(f, (msk_geometry_source)7);
    msk_muscle_set *s = msk_muscle_set_create(&c, &err);
    TEST_CHECK(!s && strstr(err.message, "geometry source"), "an unknown geometry source must be refused");
    msk_muscle_set_destroy(s);
}

int main(void)
{
    fixture f;
    setup(&f);
    wiring_check(&f);
    scaling_check(&f);
    value_paths_check(&f);
    jacobian_check(&f);
    refusal_check(&f);
    msk_muscle_set_data_destroy(f.d);
    msk_muscle_set_destroy(f.set);
    msk_native_geometry_destroy(f.g);
    free(f.sigma);
    free(f.slow);
    free(f.limits);
    msk_model_destroy(f.m);
    return test_finish("test_muscle_set_native");
}
