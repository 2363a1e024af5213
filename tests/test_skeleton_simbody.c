/* test_skeleton_simbody - the core skeleton's inverse dynamics and mass
 * matrix (msk/skeleton.h, contact off) against Debian's Simbody 3.7 (the
 * validator's shim, simbody_shim.h) on the same models: the generic model and
 * 24 ScaleTool-scaled ones (factors U(0.8, 1.2)), 50 random states each
 * (1,250 states), pelvis free. The shim replaces non-physical central
 * inertias (the toes) by physical ones; the core evaluates the same model
 * with the shim's inertias, so both codes see identical mass properties.
 * Also: the skeleton on the generic model with the factors equals the
 * skeleton on the scaled model with unit factors (the shape map is
 * msk_scale's). Tolerance 1e-9 N m / N (and kg m^2 for M). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "msk/scale.h"
#include "msk/skeleton.h"
#include "simbody_shim.h"
#include "test_util.h"

#define NMODEL 25
#define NSTATE 50

static void random_state(const msk_model *m, test_rng *rng, double *q, double *qd, double *qdd)
{
    for (int k = 0; k < m->ncoord; k++) {
        double lo, hi;
        int rot = strcmp(msk_coordinate_unit(m, k), "rad") == 0;
        if (!test_running_range(MSK_NAME(m, m->coords[k].name), &lo, &hi)) {
            lo = rot ? -0.5 : -0.2;
            hi = rot ? 0.5 : 1.0;
        }
        q[k] = test_uniform(rng, lo, hi);
        qd[k] = rot ? test_uniform(rng, -3, 3) : test_uniform(rng, -2, 8);
        qdd[k] = rot ? test_uniform(rng, -50, 50) : test_uniform(rng, -10, 10);
    }
}

typedef struct worst {
    double tau, M, shape;
} worst;

/* The scaled model with the shim's inertias, then both codes on NSTATE states. */
static void compare_model(const msk_model *scaled, const msk_model *generic, const double *factors, test_rng *rng,
                          worst *w)
{
    msk_error err;
    msk_simbody *sb = msk_simbody_create(scaled, 0, NULL, &err);
    if (!sb) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    msk_model *same = msk_model_copy(scaled);
    for (int b = 1; b < same->nbody; b++) msk_simbody_body_inertia(sb, b, same->bodies[b].inertia);
    msk_skeleton *sk = msk_skeleton_create(same, MSK_SHAPE_SCALETOOL, NULL, &err);
    msk_skeleton *sg = msk_skeleton_create(generic, MSK_SHAPE_SCALETOOL, NULL, &err);
    msk_skeleton *ss = msk_skeleton_create(scaled, MSK_SHAPE_SCALETOOL, NULL, &err);
    msk_skeleton_data *d = msk_skeleton_data_create(sk);
    msk_skeleton_layout L;
    msk_skeleton_get_layout(sk, &L);
    int nc = L.ncoord;
    double *q = malloc(sizeof(double) * nc), *qd = malloc(sizeof(double) * nc), *qdd = malloc(sizeof(double) * nc);
    double *tau = malloc(sizeof(double) * nc), *out = malloc(sizeof(double) * L.noutput);
    double *out2 = malloc(sizeof(double) * L.noutput);
    double *M = malloc(sizeof(double) * nc * nc), *Ms = malloc(sizeof(double) * nc * nc);
    double *ones = malloc(sizeof(double) * 3 * L.nbody);
    for (int i = 0; i < 3 * L.nbody; i++) ones[i] = 1.0;
    for (int n = 0; n < NSTATE; n++) {
        random_state(scaled, rng, q, qd, qdd);
        msk_skeleton_eval(sk, d, q, qd, qdd, ones, out, NULL);
        if (msk_simbody_inverse_dynamics(sb, q, qd, qdd, tau, &err)) {
            fprintf(stderr, "FAIL: %s\n", err.message);
            exit(1);
        }
        for (int k = 0; k < nc; k++) w->tau = fmax(w->tau, fabs(out[L.tau + k] - tau[k]));
        msk_skeleton_mass_matrix(sk, d, q, ones, M);
        msk_simbody_mass_matrix(sb, q, Ms, &err);
        for (int k = 0; k < nc * nc; k++) w->M = fmax(w->M, fabs(M[k] - Ms[k]));
        /* the shape map: generic + factors = scaled + ones */
        msk_skeleton_eval(sg, d, q, qd, qdd, factors, out, NULL);
        msk_skeleton_eval(ss, d, q, qd, qdd, ones, out2, NULL);
        for (int i = 0; i < L.noutput; i++)
            if (isfinite(out[i])) w->shape = fmax(w->shape, fabs(out[i] - out2[i]) / fmax(1.0, fabs(out2[i])));
    }
    free(q); free(qd); free(qdd); free(tau); free(out); free(out2); free(M); free(Ms); free(ones);
    msk_skeleton_data_destroy(d);
    msk_skeleton_destroy(sk);
    msk_skeleton_destroy(sg);
    msk_skeleton_destroy(ss);
    msk_model_destroy(same);
    msk_simbody_destroy(sb);
}

int main(void)
{
    msk_model *g = test_read_generic();
    double *factors = malloc(sizeof(double) * 3 * g->nbody);
    test_rng rng = {2024};
    worst w = {0};
    msk_error err;
    for (int mi = 0; mi < NMODEL; mi++) {
        for (int i = 0; i < 3 * g->nbody; i++) factors[i] = mi == 0 || i < 3 ? 1.0 : test_uniform(&rng, 0.8, 1.2);
        msk_model *scaled = msk_scale(g, factors, 0.0, &err);
        compare_model(scaled, g, factors, &rng, &w);
        msk_model_destroy(scaled);
    }
    printf("%d models x %d states against Simbody 3.7: max |tau - Simbody| %.2e (N m / N), max |M - Simbody| "
           "%.2e; generic + factors vs scaled model: max relative %.2e\n",
           NMODEL, NSTATE, w.tau, w.M, w.shape);
    CHECK(w.tau <= 1e-9);
    CHECK(w.M <= 1e-9);
    CHECK(w.shape <= 1e-12);
    free(factors);
    msk_model_destroy(g);
    return check_report("test_skeleton_simbody");
}
