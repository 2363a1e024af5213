/* bench_geometry - time of one full geometry evaluation of the default model:
 * kinematics, l_mt of all 92 muscles and all 262 analytic moment arms, at one
 * pose and scale, on one core. Prints the measurement beside the issue's
 * target (<= 20 us). Also times building a scaled model (msk_scale). The
 * line starting "RESULT" is for scripts (bench/bench_arch.sh).
 * Usage: bench_geometry [MODEL.osim] [SECONDS] */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "msk/progress.h"
#include "msk/rng.h"
#include "msk/kinematics.h"
#include "msk/osim.h"
#include "msk/path.h"
#include "msk/scale.h"

#define NPOSE 1024
#define TARGET_US 20.0


int main(int argc, char **argv)
{
    const char *shared = getenv("MSK_SHARED");
    char path[4096];
    snprintf(path, sizeof path, "%s/models/Hamner_modified.osim", shared && *shared ? shared : "../shared");
    const char *model_path = argc > 1 ? argv[1] : path;
    double seconds = argc > 2 ? atof(argv[2]) : 2.0;
    msk_error err;
    msk_model *g = msk_osim_read(model_path, &err);
    if (!g) { fprintf(stderr, "bench_geometry: %s\n", err.message); return 1; }

    uint64_t draws = 0;
    double *factors = malloc(sizeof *factors * 3 * (size_t)g->nbody);
    for (int i = 0; i < 3 * g->nbody; i++) factors[i] = (0.8 + 0.4 * msk_rng_next(1, &draws));
    int nscale = 0;
    double t0 = msk_seconds();
    msk_model *s = NULL;
    while (msk_seconds() - t0 < seconds / 4 || nscale < 10) {
        msk_model_destroy(s);
        s = msk_scale(g, factors, 0.0, &err);
        nscale++;
    }
    double scale_us = (msk_seconds() - t0) / nscale * 1e6;

    double *poses = malloc(sizeof *poses * NPOSE * (size_t)s->ncoord);
    for (int p = 0; p < NPOSE; p++)
        for (int k = 0; k < s->ncoord; k++) poses[p * s->ncoord + k] = (msk_rng_next(1, &draws) - 0.5);
    msk_data *d = msk_data_create(s);
    double checksum = 0.0;
    long n = 0;
    t0 = msk_seconds();
    double elapsed;
    do {
        for (int p = 0; p < NPOSE; p++, n++) {
            memcpy(d->q, poses + p * s->ncoord, sizeof *poses * (size_t)s->ncoord);
            msk_geometry(s, d);
            checksum += d->length[p % s->nmuscle];
        }
        elapsed = msk_seconds() - t0;
    } while (elapsed < seconds);
    double us = elapsed / (double)n * 1e6;
    printf("model: %s (%d muscles, %d moment arms)\n", model_path, s->nmuscle, s->nmuscle_coord);
    printf("%-44s %10s %14s %12s\n", "measurement (1 core)", "us", "per second", "target us");
    printf("%-44s %10.2f %14.0f %12.1f\n", "full geometry evaluation (l_mt + all R)", us, 1e6 / us, TARGET_US);
    printf("%-44s %10.2f %14.0f %12s\n", "building one scaled model (msk_scale)", scale_us, 1e6 / scale_us, "-");
    printf("(%ld evaluations, checksum %.6f)\n", n, checksum);
    printf("RESULT geometry us=%.3f scale_us=%.3f target_us=%.1f\n", us, scale_us, TARGET_US);
    msk_data_destroy(d);
    msk_model_destroy(s);
    msk_model_destroy(g);
    free(poses);
    free(factors);
    return 0;
}
