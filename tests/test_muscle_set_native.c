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

#include "msk/muscle.h"
#include "msk/native_geometry.h"
#include "muscle_set_fixture.h"

static void setup(msf_fixture *f, msk_native_geometry **g)
{
    msk_error err;
    msf_load(f);
    msk_muscle_set_config c = msf_config(f, NULL, NULL, MSK_GEOMETRY_NATIVE);
    msf_create(f, &c);
    if (!(*g = msk_native_geometry_create(f->m, &err))) msf_fail(&err);
}

/* Factors nbody x 3 (ground 1) and the native pose of muscle i (its
 * coordinates from x, the others at default) from the set's inputs. */
static void native_inputs(const msf_fixture *f, const double *x, int i, double *factors, double *q)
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

static void wiring_check(const msf_fixture *f, msk_native_geometry *geom)
{
    const msk_muscle_set_layout *L = &f->L;
    const msk_model *m = f->m;
    double *x = malloc(sizeof *x * (size_t)L->ninput), *out = malloc(sizeof *out * (size_t)L->noutput);
    double *fac = malloc(sizeof *fac * 3 * (size_t)m->nbody), *q = malloc(sizeof *q * (size_t)m->ncoord);
    double *torque = calloc((size_t)m->ncoord, sizeof *torque), *lam = malloc(sizeof *lam * (size_t)m->nmuscle);
    test_rng r = {16};
    msf_random_state(f, &r, x);
    msk_muscle_set_eval(f->set, f->d, x, out, NULL);
    double k_mass, worst = 0, worst_torque = 0;
    native_inputs(f, x, 0, fac, q);
    msk_muscle_set_scaling(f->set, f->d, fac, lam, &k_mass, NULL, NULL);
    for (int i = 0; i < m->nmuscle; i++) {
        const msk_muscle *mu = &m->muscles[i];
        double R[MSK_NATIVE_MAX_COORD], p_out[MSK_MUSCLE_POINT_NOUT];
        native_inputs(f, x, i, fac, q);
        double l = msk_native_geometry_eval(geom, i, fac, q, R, NULL, NULL, NULL);
        double v = msk_native_geometry_velocity(geom, i, x + L->qdot, R, NULL, NULL, NULL, NULL);
        double lambda = msk_native_geometry_lambda(geom, i, fac, NULL);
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

static void scaling_check(const msf_fixture *f, msk_native_geometry *geom)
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
        differ += msk_native_geometry_lambda(geom, i, fac, g) != lam[i];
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
static void value_paths_check(const msf_fixture *f)
{
    double worst[3];
    msf_value_paths_check(f, 6, 1e-2, worst);
    TEST_CHECK(worst[0] <= 1e-13, "value path vs Jacobian path %.3g", worst[0]);
    TEST_CHECK(worst[1] <= 1e-13, "value path vs scalar path %.3g", worst[1]);
}

static void jacobian_check(const msf_fixture *f)
{
    double outside, worst = msf_jacobian_check(f, 1, "native geometry", &outside);
    TEST_CHECK(worst < 1e-5, "Jacobian worst %.3g", worst); /* test_muscle_set's bound */
    TEST_CHECK(outside < 1e-9, "outside the pattern %.3g", outside);
}

static void refusal_check(const msf_fixture *f)
{
    msk_error err;
    msk_muscle_set_config c = msf_config(f, NULL, NULL, (msk_geometry_source)7);
    msk_muscle_set *s = msk_muscle_set_create(&c, &err);
    TEST_CHECK(!s && strstr(err.message, "geometry source"), "an unknown geometry source must be refused");
    msk_muscle_set_destroy(s);
}

int main(void)
{
    msf_fixture f;
    msk_native_geometry *g;
    setup(&f, &g);
    wiring_check(&f, g);
    scaling_check(&f, g);
    value_paths_check(&f);
    jacobian_check(&f);
    refusal_check(&f);
    msk_native_geometry_destroy(g);
    msf_destroy(&f);
    return test_finish("test_muscle_set_native");
}
