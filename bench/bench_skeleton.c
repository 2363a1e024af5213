/* bench_skeleton - time per collocation point of the skeleton (msk/skeleton.h:
 * inverse dynamics of Hamner_modified with the sprint floor's 12 contact
 * spheres, paper shape rule): all 105 outputs, and the outputs with the full
 * 105 x 153 Jacobian, beside Simbody 3.7's inverse dynamics of the same
 * state (the validator's shim, no contact: its baseline) and the authors'
 * 2.0-3.2 s per constraint Jacobian of their whole problem (150 points).
 * One thread; best of 5 rounds of N evaluations over 64 random states.
 * Usage: bench_skeleton [N] (MSK_SHARED for the model). Targets (issue 13):
 * <= 5 us value, <= 100 us value + Jacobian. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_util.h"

#include "msk/contact.h"
#include "msk/osim.h"
#include "msk/skeleton.h"
#include "simbody_shim.h"

#define NSTATE 64

typedef struct states {
    int nc, nb;
    double *q, *qd, *qdd, *f;
} states;

typedef void (*kernel)(void *ctx, const states *s, int i);

/* Best of 5 rounds of n calls, microseconds per call. */
static double time_us(kernel k, void *ctx, const states *s, int n)
{
    double best = INFINITY;
    for (int round = 0; round < 5; round++) {
        double t0 = bench_now();
        for (int i = 0; i < n; i++) k(ctx, s, i % NSTATE);
        best = fmin(best, (bench_now() - t0) / n);
    }
    return 1e6 * best;
}

typedef struct skel_ctx {
    msk_skeleton *sk;
    msk_skeleton_data *d;
    double *out, *jac;
    msk_simbody *sb;
    double *tau;
} skel_ctx;

static void value(void *c, const states *s, int i)
{
    skel_ctx *x = c;
    msk_skeleton_eval(x->sk, x->d, s->q + i * s->nc, s->qd + i * s->nc, s->qdd + i * s->nc, s->f + i * 3 * s->nb,
                      x->out, NULL);
}

static void value_jacobian(void *c, const states *s, int i)
{
    skel_ctx *x = c;
    msk_skeleton_eval(x->sk, x->d, s->q + i * s->nc, s->qd + i * s->nc, s->qdd + i * s->nc, s->f + i * 3 * s->nb,
                      x->out, x->jac);
}

static void simbody(void *c, const states *s, int i)
{
    skel_ctx *x = c;
    msk_error err;
    msk_simbody_inverse_dynamics(x->sb, s->q + i * s->nc, s->qd + i * s->nc, s->qdd + i * s->nc, x->tau, &err);
}

int main(int argc, char **argv)
{
    const char *shared = getenv("MSK_SHARED") && *getenv("MSK_SHARED") ? getenv("MSK_SHARED") : "../shared";
    int n = argc > 1 ? atoi(argv[1]) : 20000;
    char path[4096], spheres[4096];
    snprintf(path, sizeof path, "%s/models/Hamner_modified.osim", shared);
    snprintf(spheres, sizeof spheres, "%s/reference/contact_spheres.tsv", shared);
    msk_error err;
    msk_model *m = msk_osim_read(path, &err);
    msk_contact_set *c = m ? msk_contact_read(m, spheres, MSK_CONTACT_SPRINT, &err) : NULL;
    skel_ctx x = {0};
    if (c) x.sk = msk_skeleton_create(m, MSK_SHAPE_PAPER, c, &err);
    if (x.sk) x.sb = msk_simbody_create(m, 0, NULL, &err);
    if (!x.sb) {
        fprintf(stderr, "bench_skeleton: %s\n", err.message);
        return 1;
    }
    msk_skeleton_layout L;
    msk_skeleton_get_layout(x.sk, &L);
    x.d = msk_skeleton_data_create(x.sk);
    x.out = malloc(sizeof(double) * L.noutput);
    x.jac = malloc(sizeof(double) * L.noutput * L.ninput);
    x.tau = malloc(sizeof(double) * L.ncoord);
    states s = {L.ncoord, L.nbody, NULL, NULL, NULL, NULL};
    s.q = malloc(sizeof(double) * NSTATE * s.nc);
    s.qd = malloc(sizeof(double) * NSTATE * s.nc);
    s.qdd = malloc(sizeof(double) * NSTATE * s.nc);
    s.f = malloc(sizeof(double) * NSTATE * 3 * s.nb);
    unsigned long long seed = 1;
    for (int i = 0; i < NSTATE * s.nc; i++) {
        s.q[i] = bench_uniform(&seed, -0.5, 0.5);
        s.qd[i] = bench_uniform(&seed, -3, 3);
        s.qdd[i] = bench_uniform(&seed, -50, 50);
    }
    /* pelvis_ty near the floor so that both feet are in contact or close */
    for (int i = 0; i < NSTATE; i++) s.q[i * s.nc + 4] = bench_uniform(&seed, 0.85, 0.95);
    for (int i = 0; i < NSTATE * 3 * s.nb; i++) s.f[i] = bench_uniform(&seed, 0.8, 1.2);
    double tv = time_us(value, &x, &s, n), tj = time_us(value_jacobian, &x, &s, n / 10 + 1);
    double ts = time_us(simbody, &x, &s, n);
    /* one body for all points (a fixed-shape problem): the height is reused */
    for (int i = 1; i < NSTATE; i++) memcpy(s.f + i * 3 * s.nb, s.f, sizeof(double) * 3 * s.nb);
    double tv1 = time_us(value, &x, &s, n), tj1 = time_us(value_jacobian, &x, &s, n / 10 + 1);
    printf("Hamner_modified, sprint contact (12 spheres), paper shape rule; 1 thread, best of 5\n");
    printf("what\tus_per_point\tbaseline\n");
    printf("skeleton value (%d outputs), other factors at every point\t%.2f\ttarget 5 us; Simbody 3.7 inverse "
           "dynamics (no contact, tau only) %.2f us\n", L.noutput, tv, ts);
    printf("skeleton value, one body for all points\t%.2f\ttarget 5 us\n", tv1);
    printf("skeleton value + Jacobian (%d x %d), other factors at every point\t%.2f\ttarget 100 us; authors: "
           "2.0-3.2 s per Jacobian of 150 points = %.0f-%.0f us per point\n", L.noutput, L.ninput, tj,
           2.0e6 / 150, 3.2e6 / 150);
    printf("skeleton value + Jacobian, one body for all points\t%.2f\ttarget 100 us\n", tj1);
    return 0;
}
