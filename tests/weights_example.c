/* weights_example - writes a random network file (msk_weights_save) and
 * prints reference evaluations for tests/weights_readme.sh, which checks the
 * numpy snippet of weights/README.md against them.
 * Usage: weights_example OUT.h5
 * Output: one line per point, tab-separated: the inputs x (nin), then l_mt,
 * then the moment arms R = -dl/dq (ncoord), from msk_mlp_gradient. */
#include <stdio.h>
#include <stdlib.h>

#include "msk/weights.h"
#include "test_util.h"

#define NIN 8
#define NCOORD 3
#define NPOINT 50

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: weights_example OUT.h5\n");
        return 2;
    }
    msk_error err;
    msk_mlp *n = msk_mlp_create(NIN, 16, 11, NCOORD, &err);
    if (!n) {
        fprintf(stderr, "weights_example: %s\n", err.message);
        return 1;
    }
    test_rng rng = {2024};
    int np = msk_mlp_nparam(n);
    double *theta = malloc(sizeof *theta * (size_t)np);
    for (int i = 0; i < np; i++)
        theta[i] = test_uniform(&rng, -1.5, 1.5);
    msk_mlp_set_params(n, theta);
    free(theta);
    for (int i = 0; i < NIN; i++) {
        n->in_mean[i] = i < NIN - NCOORD ? 1.0 : test_uniform(&rng, -0.5, 0.5);
        n->in_scale[i] = i < NIN - NCOORD ? 0.1 : test_uniform(&rng, 0.4, 0.9);
    }
    n->out_mean = 0.25;
    n->out_scale = 0.04;

    msk_weights_meta *meta = calloc(1, sizeof *meta);
    snprintf(meta->muscle, sizeof meta->muscle, "example_l");
    meta->nin = NIN;
    meta->ncoord = NCOORD;
    for (int i = 0; i < NIN - NCOORD; i++)
        snprintf(meta->in_names[i], MSK_WEIGHTS_NAME_MAX, "scale.body%d.%c", i / 3,
                 "xyz"[i % 3]);
    for (int k = 0; k < NCOORD; k++)
        snprintf(meta->in_names[NIN - NCOORD + k], MSK_WEIGHTS_NAME_MAX, "angle_%d", k);
    snprintf(meta->out_names[0], MSK_WEIGHTS_NAME_MAX, "example_l.length");
    for (int k = 0; k < NCOORD; k++)
        snprintf(meta->out_names[1 + k], MSK_WEIGHTS_NAME_MAX, "example_l.moment_arm.angle_%d",
                 k);
    snprintf(meta->program_version, sizeof meta->program_version, "%s", MSK_VERSION);
    int rc = msk_weights_save(argv[1], n, meta, &err);
    free(meta);
    if (rc) {
        fprintf(stderr, "weights_example: %s\n", err.message);
        msk_mlp_destroy(n);
        return 1;
    }
    for (int p = 0; p < NPOINT; p++) {
        double x[NIN], g[NIN];
        for (int i = 0; i < NIN; i++)
            x[i] = n->in_mean[i] + n->in_scale[i] * test_uniform(&rng, -2.0, 2.0);
        double l = msk_mlp_gradient(n, x, g);
        for (int i = 0; i < NIN; i++)
            printf("%.17g\t", x[i]);
        printf("%.17g", l);
        for (int k = 0; k < NCOORD; k++)
            printf("\t%.17g", -g[NIN - NCOORD + k]);
        printf("\n");
    }
    msk_mlp_destroy(n);
    return 0;
}
