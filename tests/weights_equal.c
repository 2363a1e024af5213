/* weights_equal A.h5 B.h5 [--network-only] - are two weight files the same
 * network? Exact: every parameter and normalisation value bit for bit
 * (msk_mlp_get_params and memcmp), and, unless --network-only, every
 * metadata field (names, records, domain, metrics) except train_seconds, the
 * wall-clock time of the training. Exit 0 equal, 1 different (the first
 * difference on stdout), 2 usage or a file that does not load. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/weights.h"

static int same_doubles(const char *what, const double *a, const double *b, int n)
{
    for (int i = 0; i < n; i++)
        if (memcmp(&a[i], &b[i], sizeof *a) != 0) {
            printf("%s[%d]: %.17g != %.17g\n", what, i, a[i], b[i]);
            return 0;
        }
    return 1;
}

int main(int argc, char **argv)
{
    int network_only = argc == 4 && strcmp(argv[3], "--network-only") == 0;
    if (argc != 3 && !network_only) {
        fprintf(stderr, "usage: weights_equal A.h5 B.h5 [--network-only]\n");
        return 2;
    }
    msk_weights_meta *ma = calloc(1, sizeof *ma), *mb = calloc(1, sizeof *mb);
    msk_error err;
    msk_mlp *a = ma ? msk_weights_load(argv[1], ma, &err) : NULL;
    if (!a) { fprintf(stderr, "%s\n", err.message); return 2; }
    msk_mlp *b = mb ? msk_weights_load(argv[2], mb, &err) : NULL;
    if (!b) { fprintf(stderr, "%s\n", err.message); return 2; }
    int same = a->nin == b->nin && a->nh1 == b->nh1 && a->nh2 == b->nh2 && a->ncoord == b->ncoord;
    if (!same) printf("shape %d-%d-%d (%d coordinates) != %d-%d-%d (%d)\n", a->nin, a->nh1, a->nh2, a->ncoord,
                      b->nin, b->nh1, b->nh2, b->ncoord);
    if (same) {
        int np = msk_mlp_nparam(a);
        double *pa = malloc(sizeof *pa * (size_t)np), *pb = malloc(sizeof *pb * (size_t)np);
        msk_mlp_get_params(a, pa);
        msk_mlp_get_params(b, pb);
        double na[2] = {a->out_mean, a->out_scale}, nb[2] = {b->out_mean, b->out_scale};
        same = same_doubles("parameter", pa, pb, np) && same_doubles("in_mean", a->in_mean, b->in_mean, a->nin) &&
               same_doubles("in_scale", a->in_scale, b->in_scale, a->nin) &&
               same_doubles("out_mean, out_scale", na, nb, 2);
        free(pa);
        free(pb);
    }
    if (same && !network_only) {
        ma->train_seconds = mb->train_seconds = 0.0; /* the one field allowed to differ */
        /* The loader zero-fills every field beyond its content, so whole
           structs compare; name the first differing field group. */
        if (memcmp(ma, mb, sizeof *ma) != 0) {
            same = 0;
            if (strcmp(ma->dataset_file, mb->dataset_file) || strcmp(ma->dataset_sha256, mb->dataset_sha256) ||
                strcmp(ma->samples_sha256, mb->samples_sha256) || strcmp(ma->model_file, mb->model_file) ||
                strcmp(ma->model_sha256, mb->model_sha256))
                printf("records differ (dataset_file %s / %s)\n", ma->dataset_file, mb->dataset_file);
            else
                printf("metadata differ (names, domain, settings or metrics)\n");
        }
    }
    msk_mlp_destroy(a);
    msk_mlp_destroy(b);
    free(ma);
    free(mb);
    return same ? 0 : 1;
}
