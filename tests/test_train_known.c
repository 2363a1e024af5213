/* test_train_known.c - the trainer learns a small known smooth function of
 * two scale factors and two coordinates to a tight tolerance, with moment
 * arms that are its derivative; and training is deterministic. */
#include "msk/mlp.h"
#include "test_util.h"
#include "train.h"

/* l(s1, s2, q1, q2) and its derivatives w.r.t. q (R = -dl/dq). */
static double known(const double *x, double *R)
{
    double s1 = x[0], s2 = x[1], q1 = x[2], q2 = x[3];
    R[0] = -(-0.03 * s1 * sin(q1) + 0.004 * q2);
    R[1] = -(0.02 * s2 * cos(q2) + 0.004 * q1);
    return 0.25 * s1 + 0.03 * s1 * cos(q1) + 0.02 * s2 * sin(q2) + 0.004 * q1 * q2;
}

int main(void)
{
    enum { NMODEL = 40, PER_MODEL = 150, N = NMODEL * PER_MODEL, NIN = 4, NC = 2 };
    double *in = malloc(sizeof *in * N * NIN), *out = malloc(sizeof *out * N * (1 + NC));
    int32_t *model = malloc(sizeof *model * N);
    test_rng rng = {77};
    for (int m = 0; m < NMODEL; m++) {
        double s1 = test_uniform(&rng, 0.8, 1.2), s2 = test_uniform(&rng, 0.8, 1.2);
        for (int k = 0; k < PER_MODEL; k++) {
            int r = m * PER_MODEL + k;
            double *x = in + r * NIN, R[NC];
            x[0] = s1;
            x[1] = s2;
            x[2] = test_uniform(&rng, -1.0, 1.0);
            x[3] = test_uniform(&rng, -1.5, 0.5);
            out[r * 3] = known(x, R);
            out[r * 3 + 1] = R[0];
            out[r * 3 + 2] = R[1];
            model[r] = m;
        }
    }
    train_data d = {N, NIN, NC, in, out, model, NMODEL};
    train_config c = {2000, 64, 16, 16, 3e-3, 0.01, 1.0, 0.1, 5};
    msk_weights_meta meta, again;
    msk_error err;
    msk_mlp *net = train_muscle(&d, &c, 3, &meta, NULL, NULL, &err);
    TEST_CHECK(net != NULL, "train: %s", err.message);
    if (!net) return test_finish("test_train_known");
    /* Fresh points, not seen in training. */
    double worst_l = 0, worst_r = 0;
    for (int t = 0; t < 2000; t++) {
        double x[NIN] = {test_uniform(&rng, 0.8, 1.2), test_uniform(&rng, 0.8, 1.2),
                         test_uniform(&rng, -1.0, 1.0), test_uniform(&rng, -1.5, 0.5)};
        double R[NC], Rn[NC];
        double l = known(x, R), ln = msk_mlp_geometry(net, x, Rn, NULL, NULL, NULL);
        worst_l = fmax(worst_l, fabs(l - ln));
        for (int k = 0; k < NC; k++) worst_r = fmax(worst_r, fabs(R[k] - Rn[k]));
    }
    printf("known function (l range ~0.1 m): validation RMSE l %.2g m, moment arms %.2g %.2g m; "
           "max error on fresh points l %.2g m, moment arm %.2g m\n",
           meta.val_rmse_length, meta.val_rmse_moment[0], meta.val_rmse_moment[1], worst_l, worst_r);
    /* Tight on held-out models (l varies by ~0.1 m); looser on fresh factor
       pairs between the 36 training models'. */
    TEST_CHECK(meta.val_rmse_length < 3e-5, "validation RMSE of l %.3g m", meta.val_rmse_length);
    TEST_CHECK(meta.val_rmse_moment[0] < 1e-4 && meta.val_rmse_moment[1] < 1e-4, "validation RMSE of R %.3g %.3g m",
               meta.val_rmse_moment[0], meta.val_rmse_moment[1]);
    TEST_CHECK(worst_l < 3e-4, "length error %.3g m", worst_l);
    TEST_CHECK(worst_r < 1e-3, "moment arm error %.3g m", worst_r);
    TEST_CHECK(meta.nval_models == 4 && meta.ntrain == 36 * PER_MODEL, "split: %d models, %lld rows",
               meta.nval_models, (long long)meta.ntrain);
    /* Deterministic: the same call gives the same network. */
    c.epochs = 20;
    msk_mlp *a = train_muscle(&d, &c, 3, &meta, NULL, NULL, &err);
    msk_mlp *b = train_muscle(&d, &c, 3, &again, NULL, NULL, &err);
    double pa[4096], pb[4096];
    msk_mlp_get_params(a, pa);
    msk_mlp_get_params(b, pb);
    TEST_CHECK(memcmp(pa, pb, sizeof(double) * (size_t)msk_mlp_nparam(a)) == 0, "training is not deterministic");
    msk_mlp_destroy(a);
    msk_mlp_destroy(b);
    msk_mlp_destroy(net);
    free(in);
    free(out);
    free(model);
    return test_finish("test_train_known");
}
