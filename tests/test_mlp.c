/* test_mlp.c - the surrogate evaluator: gradient and Hessian against central
 * differences of the value and of the gradient, the geometry view (R =
 * -dl/dq, dl/ds, dR/dq, dR/ds) against them, and parameter round trips. */
#include "msk/mlp.h"
#include "test_util.h"

#define STEP 1e-5

static msk_mlp *random_network(test_rng *rng, int nin, int nh1, int nh2, int ncoord)
{
    msk_error err;
    msk_mlp *n = msk_mlp_create(nin, nh1, nh2, ncoord, &err);
    if (!n) { fprintf(stderr, "FAIL: %s\n", err.message); exit(1); }
    int np = msk_mlp_nparam(n);
    double *theta = malloc(sizeof *theta * (size_t)np);
    for (int i = 0; i < np; i++) theta[i] = test_uniform(rng, -1.0, 1.0);
    msk_mlp_set_params(n, theta);
    free(theta);
    for (int i = 0; i < nin; i++) {
        n->in_mean[i] = test_uniform(rng, -0.5, 1.0);
        n->in_scale[i] = test_uniform(rng, 0.1, 0.7);
    }
    n->out_mean = 0.2;
    n->out_scale = 0.03;
    return n;
}

static void check_derivatives(const msk_mlp *n, const double *x0, double *worst_g, double *worst_h)
{
    int nin = n->nin;
    double x[MSK_MLP_MAX_IN], g[MSK_MLP_MAX_IN], gp[MSK_MLP_MAX_IN], gm[MSK_MLP_MAX_IN];
    double *h = malloc(sizeof *h * (size_t)(nin * nin));
    memcpy(x, x0, sizeof(double) * (size_t)nin);
    double l = msk_mlp_hessian(n, x, g, h);
    TEST_CHECK(fabs(l - msk_mlp_value(n, x)) < 1e-15, "hessian and value disagree on l");
    for (int k = 0; k < nin; k++) {
        x[k] = x0[k] + STEP;
        double lp = msk_mlp_gradient(n, x, gp);
        x[k] = x0[k] - STEP;
        double lm = msk_mlp_gradient(n, x, gm);
        x[k] = x0[k];
        double fd = (lp - lm) / (2 * STEP), eg = fabs(fd - g[k]);
        if (eg > *worst_g) *worst_g = eg;
        TEST_CHECK(eg < 1e-8, "gradient %d: analytic %.12g, difference %.12g", k, g[k], fd);
        for (int c = 0; c < nin; c++) {
            double fdh = (gp[c] - gm[c]) / (2 * STEP), eh = fabs(fdh - h[c * nin + k]);
            if (eh > *worst_h) *worst_h = eh;
            TEST_CHECK(eh < 1e-6, "hessian (%d,%d): analytic %.12g, difference %.12g", c, k, h[c * nin + k], fdh);
        }
    }
    free(h);
}

static void check_geometry_view(const msk_mlp *n, const double *x)
{
    int nin = n->nin, nc = n->ncoord, ns = nin - nc;
    double g[MSK_MLP_MAX_IN], h[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN];
    double R[MSK_MLP_MAX_IN], dls[MSK_MLP_MAX_IN], dRq[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN], dRs[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN];
    double l = msk_mlp_hessian(n, x, g, h);
    double lg = msk_mlp_geometry(n, x, R, dls, dRq, dRs);
    TEST_CHECK(l == lg, "geometry l differs");
    for (int k = 0; k < nc; k++) {
        TEST_CHECK(R[k] == -g[ns + k], "R[%d] != -dl/dq", k);
        /* the geometry builds only the coordinate rows, in another order:
           equal to rounding */
        for (int c = 0; c < nc; c++) {
            double e = -h[(ns + k) * nin + ns + c];
            TEST_CHECK(fabs(dRq[k * nc + c] - e) <= 1e-12 * (1 + fabs(e)), "dR/dq %.17g vs %.17g", dRq[k * nc + c], e);
        }
        for (int s = 0; s < ns; s++) {
            double e = -h[(ns + k) * nin + s];
            TEST_CHECK(fabs(dRs[k * ns + s] - e) <= 1e-12 * (1 + fabs(e)), "dR/ds %.17g vs %.17g", dRs[k * ns + s], e);
        }
    }
    for (int s = 0; s < ns; s++) TEST_CHECK(dls[s] == g[s], "dl/ds[%d]", s);
}

int main(void)
{
    test_rng rng = {2024};
    static const int shapes[][4] = {{7, 8, 8, 1}, {8, 12, 12, 2}, {12, 16, 16, 3}, {15, 16, 8, 6}, {3, 1, 1, 3}};
    double worst_g = 0, worst_h = 0;
    for (size_t s = 0; s < sizeof shapes / sizeof shapes[0]; s++) {
        msk_mlp *n = random_network(&rng, shapes[s][0], shapes[s][1], shapes[s][2], shapes[s][3]);
        msk_error err;
        TEST_CHECK(msk_mlp_check(n, &err) == MSK_OK, "check: %s", err.message);
        for (int trial = 0; trial < 5; trial++) {
            double x[MSK_MLP_MAX_IN];
            for (int i = 0; i < n->nin; i++) x[i] = test_uniform(&rng, -1.0, 1.5);
            check_derivatives(n, x, &worst_g, &worst_h);
            check_geometry_view(n, x);
        }
        msk_mlp *c = msk_mlp_copy(n);
        double x[MSK_MLP_MAX_IN] = {0.3, -0.2, 0.9};
        TEST_CHECK(c && msk_mlp_value(c, x) == msk_mlp_value(n, x), "copy differs");
        n->w2[0] = NAN;
        TEST_CHECK(msk_mlp_check(n, &err) == MSK_FAIL && strstr(err.message, "w2"), "NaN weight not refused");
        msk_mlp_destroy(c);
        msk_mlp_destroy(n);
    }
    msk_error err;
    TEST_CHECK(msk_mlp_create(0, 8, 8, 0, &err) == NULL, "zero inputs accepted");
    TEST_CHECK(msk_mlp_create(5, 8, 8, 6, &err) == NULL, "more coordinates than inputs accepted");
    printf("max |gradient - central difference| %.3g, max |Hessian - difference of gradients| %.3g\n", worst_g, worst_h);
    return test_finish("test_mlp");
}
