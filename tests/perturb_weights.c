/* perturb_weights - multiplies one layer of a network file by a factor, as a
 * deliberately broken network for the validator's tests.
 * Usage: perturb_weights FILE.h5 LAYER(w1|w2|w3) FACTOR */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/weights.h"

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: perturb_weights FILE.h5 w1|w2|w3 FACTOR\n");
        return 2;
    }
    msk_error err;
    msk_weights_meta *meta = malloc(sizeof *meta);
    msk_mlp *n = meta ? msk_weights_load(argv[1], meta, &err) : NULL;
    if (!n) {
        fprintf(stderr, "perturb_weights: %s\n", meta ? err.message : "out of memory");
        return 1;
    }
    double factor = atof(argv[3]), *w = NULL;
    int count = 0;
    if (strcmp(argv[2], "w1") == 0) { w = n->w1; count = n->nh1 * n->nin; }
    else if (strcmp(argv[2], "w2") == 0) { w = n->w2; count = n->nh2 * n->nh1; }
    else if (strcmp(argv[2], "w3") == 0) { w = n->w3; count = n->nh2; }
    for (int i = 0; i < count; i++) w[i] *= factor;
    msk_mlp_prepare(n);
    int status = w && msk_weights_save(argv[1], n, meta, &err) == MSK_OK ? 0 : 1;
    if (status) fprintf(stderr, "perturb_weights: %s\n", w ? err.message : "unknown layer");
    msk_mlp_destroy(n);
    free(meta);
    return status;
}
