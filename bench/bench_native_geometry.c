/* bench_native_geometry.c - time per muscle of msk_native_geometry_eval
 * (issue 16) on Hamner_modified: values only, R only (msk_muscle_set's value
 * path), first derivatives (R, dl/df), and first + second (dR/dq, dR/df,
 * what the predictive problem's Jacobian needs), averaged over all 92 muscles at random factors and poses; beside
 * it the path it replaces for one point (msk_scale + msk_geometry of the
 * whole model, divided by the muscles). Run: build/bench/bench_native_geometry
 * [REPEATS] with MSK_SHARED set (default ../shared). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "msk/kinematics.h"
#include "msk/native_geometry.h"
#include "msk/osim.h"
#include "msk/path.h"
#include "msk/scale.h"

typedef enum { VALUES, ARMS, FIRST, SECOND } order;

static double time_order(const msk_model *m, msk_native_geometry *g, const double *f, const double *q, int reps,
                         order o, double *sink)
{
    static double R[MSK_NATIVE_MAX_COORD], dl[MSK_NATIVE_MAX_DIR];
    static double dRq[MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_COORD], dRf[MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_DIR];
    double t0 = bench_now();
    for (int r = 0; r < reps; r++)
        for (int i = 0; i < m->nmuscle; i++)
            *sink += msk_native_geometry_eval(g, i, f, q, o >= ARMS ? R : NULL, o >= FIRST ? dl : NULL,
                                              o == SECOND ? dRq : NULL, o == SECOND ? dRf : NULL);
    return (bench_now() - t0) / ((double)reps * m->nmuscle);
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 20;
    const char *shared = getenv("MSK_SHARED") ? getenv("MSK_SHARED") : "../shared";
    char path[4096];
    snprintf(path, sizeof path, "%s/models/Hamner_modified.osim", shared);
    msk_error err;
    msk_model *m = msk_osim_read(path, &err);
    msk_native_geometry *g = m ? msk_native_geometry_create(m, &err) : NULL;
    if (!g) { fprintf(stderr, "bench_native_geometry: %s\n", err.message); return 1; }
    double *f = malloc(sizeof *f * 3 * (size_t)m->nbody), *q = malloc(sizeof *q * (size_t)m->ncoord), sink = 0;
    unsigned long long s = 16;
    for (int i = 0; i < 3 * m->nbody; i++) f[i] = i < 3 ? 1.0 : bench_uniform(&s, 0.8, 1.2);
    for (int k = 0; k < m->ncoord; k++) q[k] = bench_uniform(&s, -0.3, 0.3);
    double tv = time_order(m, g, f, q, reps, VALUES, &sink);
    double ta = time_order(m, g, f, q, reps, ARMS, &sink);
    double t1 = time_order(m, g, f, q, reps, FIRST, &sink);
    double t2 = time_order(m, g, f, q, reps, SECOND, &sink);
    msk_data *d = msk_data_create(m);
    double t0 = bench_now();
    for (int r = 0; r < reps; r++) {
        msk_model *sc = msk_scale(m, f, 0, &err);
        memcpy(d->q, q, sizeof *q * (size_t)m->ncoord);
        msk_geometry(sc, d);
        sink += d->length[0];
        msk_model_destroy(sc);
    }
    double ts = (bench_now() - t0) / ((double)reps * m->nmuscle);
    printf("native geometry, %d muscles x %d repeats, per muscle: values %.2f us, + R (the set's value path) %.2f us, "
           "+ dl/df %.2f us, + dR/dq, dR/df (the Jacobian path) %.2f us (all %d: %.2f ms per point)\n", m->nmuscle,
           reps, 1e6 * tv, 1e6 * ta, 1e6 * t1, 1e6 * t2, m->nmuscle, 1e3 * t2 * m->nmuscle);
    printf("baseline msk_scale + msk_geometry (values, R): %.2f us per muscle\n(checksum %g)\n", 1e6 * ts, sink);
    msk_data_destroy(d);
    msk_native_geometry_destroy(g);
    msk_model_destroy(m);
    free(f);
    free(q);
    return 0;
}
