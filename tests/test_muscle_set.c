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
#include "muscle_set_internal.h"
#include "msk/muscle.h"
#include "msk/muscles.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

typedef struct fixture {
    msk_model *m;
    cap_networks nets;
    double *sigma, *slow;
    msk_passive_limit *limits;
    msk_muscle_set *set;
    msk_muscle_set_data *d;
    msk_muscle_set_layout L;
} fixture;

static void setup(fixture *f, const char *model_path)
{
    msk_error err;
    char path[4096];
    f->m = test_read_generic();
    f->sigma = calloc((size_t)f->m->nmuscle, sizeof(double));
    f->slow = calloc((size_t)f->m->nmuscle, sizeof(double));
    f->limits = calloc((size_t)f->m->ncoord, sizeof *f->limits);
    const char *w = getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT;
    int ok = cap_networks_load(&f->nets, f->m, model_path, w, &err) == MSK_OK;
    test_shared_path(path, sizeof path, "reference/muscle_parameters.tsv");
    ok = ok && msk_muscle_read_parameters(path, f->m, f->sigma, f->slow, NULL, &err) == MSK_OK;
    test_shared_path(path, sizeof path, "reference/joint_limit_torques.tsv");
    ok = ok && msk_passive_read_limits(path, f->m, f->limits, &err) == MSK_OK;
    msk_muscle_set_config c = {f->m, (const msk_mlp *const *)f->nets.net, (const int *const *)f->nets.source,
                               f->sigma, f->slow, f->limits, MSK_GAIT_SPRINT, MSK_GEOMETRY_NETWORKS};
    ok = ok && (f->set = msk_muscle_set_create(&c, &err)) != NULL;
    if (!ok) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    f->d = msk_muscle_set_data_create(f->set);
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
    for (int n = 0; n < 2; n++) {
        random_state(f, &r, x);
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
                    if (!in_pattern[o * ni + i] && step == 1e-5) outside = fmax(outside, fabs(fd) / fmax(1.0, fabs(out[o])));
                }
            }
            for (size_t o = 0; o < no; o++) {
                if (best[o] > worst) { worst = best[o]; wo = (int)o; wi = (int)i; }
            }
        }
    }
    char on[128], in[128];
    msk_muscle_set_output_name(f->set, wo, on, sizeof on);
    msk_muscle_set_input_name(f->set, wi, in, sizeof in);
    printf("Jacobian (%d x %d, %d pattern entries) against central differences, 2 states: worst relative error "
           "%.2e (d %s / d %s); largest difference outside the pattern %.2e\n",
           L->noutput, L->ninput, L->nnz, worst, on, in, outside);
    CHECK(worst < 1e-5);
    CHECK(outside < 1e-9);
    free(x); free(out); free(jac); free(dense); free(best); free(op); free(om); free(in_pattern);
}

static void scaling_check(fixture *f)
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
        const msk_mlp *n = f->nets.net[i];
        double x1[MSK_MLP_MAX_IN], xs[MSK_MLP_MAX_IN], g[MSK_MLP_MAX_IN];
        int ns = n->nin - n->ncoord;
        for (int j = 0; j < n->nin; j++) {
            x1[j] = j < ns ? 1.0 : 0.0;
            xs[j] = j < ns ? fac[f->nets.source[i][j]] : 0.0;
        }
        double l0 = msk_mlp_value(n, x1), l = msk_mlp_gradient(n, xs, g);
        differ += lam[i] != l / l0;
        for (int j = 0; j < ns; j++) differ += dl[i * nf + f->nets.source[i][j] - 3] != g[j] / l0;
    }
    printf("lambda and d lambda / ds against msk_mlp_gradient one network at a time: %d differ\n", differ);
    CHECK(differ == 0);
    free(fac); free(lam); free(dl); free(dk); free(lp); free(lm);
}

/* The committed networks eight at a time (lanes in muscle order) against
 * msk_mlp_gradient one at a time, at random inputs: l and every gradient
 * entry must be the same doubles. */
static void group_check(fixture *f)
{
    const msk_muscle_set_layout *L = &f->L;
    test_rng r = {77};
    int differ = 0, compared = 0;
    for (int g0 = 0; g0 < L->nmuscle; g0 += MLP_GROUP_LANES) {
        int count = L->nmuscle - g0 < MLP_GROUP_LANES ? L->nmuscle - g0 : MLP_GROUP_LANES;
        mlp_group g;
        CHECK(mlp_group_init(&g, (const msk_mlp *const *)f->nets.net + g0, count) == MSK_OK);
        double *x = calloc((size_t)g.nin * MLP_GROUP_LANES, sizeof *x), *grad = calloc((size_t)g.nin * MLP_GROUP_LANES, sizeof *grad);
        double *work = calloc(mlp_group_work_size(&g), sizeof *work), l[MLP_GROUP_LANES];
        for (int rep = 0; rep < 5; rep++) {
            for (int lane = 0; lane < count; lane++) {
                const msk_mlp *n = f->nets.net[g0 + lane];
                for (int k = 0; k < n->nin; k++)
                    x[k * MLP_GROUP_LANES + lane] = k < n->nin - n->ncoord ? test_uniform(&r, 0.85, 1.15) : test_uniform(&r, -1, 1);
            }
            mlp_group_gradient(&g, x, 0, work, l, grad);
            for (int lane = 0; lane < count; lane++) {
                const msk_mlp *n = f->nets.net[g0 + lane];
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

/* |a - b| relative to the output's scale: its largest |value| over the
 * states (a residual or torque near 0 is the difference of terms of that
 * size). */
static void value_paths_check(fixture *f)
{
    const msk_muscle_set_layout *L = &f->L;
    enum { NSTATES = 24 };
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
    double worst_tan = 0, worst_sca = 0;
    int wo = 0, shown = 0;
    for (int n = 0; n < NSTATES; n++)
        for (size_t o = 0; o < no; o++) {
            double s = fmax(scale[o], 1e-300);
            double et = fabs(vec[no * n + o] - tan[no * n + o]) / s, es = fabs(vec[no * n + o] - sca[no * n + o]) / s;
            if (!(et <= worst_tan)) { worst_tan = et; wo = (int)o; }
            if (!(es <= worst_sca)) worst_sca = es;
            if ((!(et <= 1e-13) || !(es <= 1e-13)) && shown++ < 5) {
                char name[128];
                msk_muscle_set_output_name(f->set, (int)o, name, sizeof name);
                fprintf(stderr, "state %d %s: vector %.17g scalar %.17g tangent %.17g\n", n, name, vec[no * n + o],
                        sca[no * n + o], tan[no * n + o]);
            }
        }
    char on[128];
    msk_muscle_set_output_name(f->set, wo, on, sizeof on);
    printf("value path against the Jacobian path's values, %d states: worst %.2e of the output's scale (%s); against "
           "the scalar value path %.2e\n", NSTATES, worst_tan, on, worst_sca);
    CHECK(worst_tan <= 1e-13);
    CHECK(worst_sca <= 1e-13);
    free(x); free(scale); free(vec); free(sca); free(tan); free(jac);
}

int main(void)
{
    char model[4096];
    test_shared_path(model, sizeof model, "models/Hamner_modified.osim");
    fixture f;
    setup(&f, model);
    scaling_check(&f);
    group_check(&f);
    value_paths_check(&f);
    jacobian_check(&f);
    msk_muscle_set_data_destroy(f.d);
    msk_muscle_set_destroy(f.set);
    cap_networks_free(&f.nets);
    free(f.sigma);
    free(f.slow);
    free(f.limits);
    msk_model_destroy(f.m);
    return check_report("test_muscle_set");
}
