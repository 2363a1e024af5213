/* test_muscle_set - all 92 muscles of Hamner_modified at one collocation
 * point (msk/muscles.h) with the committed vetted networks:
 *  - the sparse Jacobian (553 outputs x 490 inputs: q, qdot, 60 factors,
 *    a, fT, dfT/dt, c_m) against central differences of the values (best of
 *    steps 1e-3 .. 1e-6), every entry, on random states and bodies, relative
 *    to max(|J|, |FD|, 1e-4 max(1, |output|)) (a muscle whose net heat is cut
 *    to 0 has derivatives of 1e-8 W that are round-off); entries outside the
 *    declared pattern must be zero in the differences too;
 *  - lambda and k_mass: k_mass of a uniform body s is s^3, lambda close to s
 *    (the networks' accuracy), their derivatives against differences;
 *  - the values of one muscle equal msk_muscle_point at the network's l_mt
 *    and v_mt = -R^T qdot; torques = sum R F_T + passive (mtp: no muscles);
 *  - the value path (jac NULL: networks eight at a time, muscle equations
 *    vectorised across muscles with vector_math.h) against the Jacobian
 *    path's values and the scalar value path (muscle_set_eval_scalar), every
 *    output, to 1e-13 of its scale; the grouped networks (mlp_group.h)
 *    against msk_mlp_gradient bit for bit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "check.h"
#include "mlp_group.h"
#include "msk/muscle.h"
#include "muscle_set_fixture.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

/* The fixture with the committed networks (their input sources index the
 * set's factors). */
static void setup(msf_fixture *f, cap_networks *nets, const char *model_path)
{
    msk_error err;
    msf_load(f);
    const char *w = getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT;
    if (cap_networks_load(nets, f->m, model_path, w, &err)) msf_fail(&err);
    msk_muscle_set_config c = msf_config(f, (const msk_mlp *const *)nets->net, (const int *const *)nets->source,
                                         MSK_GEOMETRY_NETWORKS);
    msf_create(f, &c);
}

static void scaling_check(const msf_fixture *f, const cap_networks *nets)
{
    const msk_muscle_set_layout *L = &f->L;
    int nf = 3 * (L->nbody - 1);
    double *fac = malloc(sizeof(double) * 3 * L->nbody), *lam = malloc(sizeof(double) * L->nmuscle);
    double *dl = malloc(sizeof(double) * L->nmuscle * nf), *dk = malloc(sizeof(double) * nf), k;
    double worst_k = 0, worst_lambda = 0;
    for (double s = 0.85; s < 1.151; s += 0.15) {
        for (int i = 0; i < 3 * L->nbody; i++) fac[i] = i < 3 ? 1.0 : s;
        msk_muscle_set_scaling(f->set, f->d, fac, lam, &k, NULL, NULL);
        worst_k = fmax(worst_k, fabs(k - s * s * s));
        for (int i = 0; i < L->nmuscle; i++) worst_lambda = fmax(worst_lambda, fabs(lam[i] / s - 1));
    }
    printf("uniform bodies s = 0.85, 1, 1.15: |k_mass - s^3| %.2e; lambda within %.2f %% of s (networks)\n", worst_k,
           100 * worst_lambda);
    CHECK(worst_k < 1e-14);
    CHECK(worst_lambda < 0.02);
    /* derivatives */
    test_rng r = {3};
    for (int i = 0; i < 3 * L->nbody; i++) fac[i] = i < 3 ? 1.0 : test_uniform(&r, 0.85, 1.15);
    msk_muscle_set_scaling(f->set, f->d, fac, lam, &k, dl, dk);
    double worst = 0;
    double *lp = malloc(sizeof(double) * L->nmuscle), *lm = malloc(sizeof(double) * L->nmuscle), kp, km;
    for (int j = 0; j < nf; j++) {
        double x0 = fac[3 + j], h = 1e-5;
        fac[3 + j] = x0 + h;
        msk_muscle_set_scaling(f->set, f->d, fac, lp, &kp, NULL, NULL);
        fac[3 + j] = x0 - h;
        msk_muscle_set_scaling(f->set, f->d, fac, lm, &km, NULL, NULL);
        fac[3 + j] = x0;
        worst = fmax(worst, fabs((kp - km) / (2 * h) - dk[j]));
        for (int i = 0; i < L->nmuscle; i++) worst = fmax(worst, fabs((lp[i] - lm[i]) / (2 * h) - dl[i * nf + j]));
    }
    printf("d lambda / ds, d k_mass / ds against central differences: max |difference| %.2e\n", worst);
    CHECK(worst < 1e-8);
    /* the grouped networks give msk_mlp_gradient's lambda = l(s, 0) / l(1, 0)
       and dlambda/ds bit for bit */
    int differ = 0;
    msk_muscle_set_scaling(f->set, f->d, fac, lam, &k, dl, dk);
    for (int i = 0; i < L->nmuscle; i++) {
        const msk_mlp *n = nets->net[i];
        double x1[MSK_MLP_MAX_IN], xs[MSK_MLP_MAX_IN], g[MSK_MLP_MAX_IN];
        int ns = n->nin - n->ncoord;
        for (int j = 0; j < n->nin; j++) {
            x1[j] = j < ns ? 1.0 : 0.0;
            xs[j] = j < ns ? fac[nets->source[i][j]] : 0.0;
        }
        double l0 = msk_mlp_value(n, x1), l = msk_mlp_gradient(n, xs, g);
        differ += lam[i] != l / l0;
        for (int j = 0; j < ns; j++) differ += dl[i * nf + nets->source[i][j] - 3] != g[j] / l0;
    }
    printf("lambda and d lambda / ds against msk_mlp_gradient one network at a time: %d differ\n", differ);
    CHECK(differ == 0);
    free(fac); free(lam); free(dl); free(dk); free(lp); free(lm);
}

/* The committed networks eight at a time (lanes in muscle order) against
 * msk_mlp_gradient one at a time, at random inputs: l and every gradient
 * entry must be the same doubles. */
static void group_check(const msf_fixture *f, const cap_networks *nets)
{
    const msk_muscle_set_layout *L = &f->L;
    test_rng r = {77};
    int differ = 0, compared = 0;
    for (int g0 = 0; g0 < L->nmuscle; g0 += MLP_GROUP_LANES) {
        int count = L->nmuscle - g0 < MLP_GROUP_LANES ? L->nmuscle - g0 : MLP_GROUP_LANES;
        mlp_group g;
        CHECK(mlp_group_init(&g, (const msk_mlp *const *)nets->net + g0, count) == MSK_OK);
        double *x = calloc((size_t)g.nin * MLP_GROUP_LANES, sizeof *x), *grad = calloc((size_t)g.nin * MLP_GROUP_LANES, sizeof *grad);
        double *work = calloc(mlp_group_work_size(&g), sizeof *work), l[MLP_GROUP_LANES];
        for (int rep = 0; rep < 5; rep++) {
            for (int lane = 0; lane < count; lane++) {
                const msk_mlp *n = nets->net[g0 + lane];
                for (int k = 0; k < n->nin; k++)
                    x[k * MLP_GROUP_LANES + lane] = k < n->nin - n->ncoord ? test_uniform(&r, 0.85, 1.15) : test_uniform(&r, -1, 1);
            }
            mlp_group_gradient(&g, x, 0, work, l, grad);
            for (int lane = 0; lane < count; lane++) {
                const msk_mlp *n = nets->net[g0 + lane];
                double xs[MSK_MLP_MAX_IN], gs[MSK_MLP_MAX_IN];
                for (int k = 0; k < n->nin; k++) xs[k] = x[k * MLP_GROUP_LANES + lane];
                double ls = msk_mlp_gradient(n, xs, gs);
                differ += ls != l[lane];
                for (int k = 0; k < n->nin; k++) differ += gs[k] != grad[k * MLP_GROUP_LANES + lane];
                compared += 1 + n->nin;
            }
        }
        free(x); free(grad); free(work);
        mlp_group_free(&g);
    }
    printf("networks eight at a time against one at a time: %d of %d values and gradient entries differ\n", differ,
           compared);
    CHECK(differ == 0);
}

/* |a - b| relative to the output's largest |value| over the states (a
 * residual or torque near 0 is the difference of terms of that size). */
static void value_paths_check(const msf_fixture *f)
{
    double worst[3];
    msf_value_paths_check(f, 24, 1e-300, worst);
    CHECK(worst[0] <= 1e-13);
    CHECK(worst[1] <= 1e-13);
}

static void jacobian_check(const msf_fixture *f)
{
    double outside, worst = msf_jacobian_check(f, 2, "networks", &outside);
    CHECK(worst < 1e-5);
    CHECK(outside < 1e-9);
}

int main(void)
{
    char model[4096];
    test_shared_path(model, sizeof model, "models/Hamner_modified.osim");
    msf_fixture f;
    cap_networks nets;
    setup(&f, &nets, model);
    scaling_check(&f, &nets);
    group_check(&f, &nets);
    value_paths_check(&f);
    jacobian_check(&f);
    msf_destroy(&f);
    cap_networks_free(&nets);
    return check_report("test_muscle_set");
}
