/* test_skeleton.c - the skeleton audit (validator/skeleton.h): forward
 * dynamics of the Simbody skeleton (pelvis welded) with all muscles.
 *
 * (a) two reference runs are bit-identical;
 * (b) without muscle force (the zero_muscles switch) the integrated motion
 *     equals an independent fixed-step RK4 integration of
 *     msk_simbody_accelerations under gravity and the passive torques
 *     (transcribed again here from reference-implementation.md) over 10 ms,
 *     to 1e-6 rad;
 * (c) with the committed networks (weights/Hamner_modified) both runs reach
 *     the end of the motion (0.223 s) and the joint-angle divergence is
 *     finite; it is printed. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "msk/motion.h"
#include "msk/tsv.h"
#include "simbody_shim.h"
#include "skeleton.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

static char sprint_path[4096], limits_path[4096], params_path[4096];

static double seconds_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- (a) ------------------------------------------------------------------ */
static int same_array(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, sizeof *a * n) == 0;
}

static void test_deterministic(const msk_model *g)
{
    skeleton_config c;
    skeleton_config_default(&c);
    c.runs = SKELETON_RUN_REFERENCE;
    c.nsample = 21;
    skeleton_result r1, r2;
    msk_error err;
    double t = seconds_now();
    int s1 = skeleton_audit_config(g, MSK_WEIGHTS_DEFAULT, sprint_path, limits_path, params_path, 0.05, &c, &r1, &err);
    TEST_CHECK(s1 == MSK_OK, "reference run 1: %s", err.message);
    int s2 = skeleton_audit_config(g, MSK_WEIGHTS_DEFAULT, sprint_path, limits_path, params_path, 0.05, &c, &r2, &err);
    TEST_CHECK(s2 == MSK_OK, "reference run 2: %s", err.message);
    if (s1 || s2) {
        if (!s1) skeleton_free(&r1);
        if (!s2) skeleton_free(&r2);
        return;
    }
    printf("(a) two reference runs over 0.05 s: %.2f s, %ld steps each\n", seconds_now() - t, r1.ref.stats.steps);
    TEST_CHECK(r1.ref.complete && r2.ref.complete, "reference runs incomplete: %s / %s", r1.ref.failure,
               r2.ref.failure);
    TEST_CHECK(!r1.net.requested, "network run not requested but run");
    size_t nq = (size_t)r1.nsample * r1.nfree, nm = (size_t)r1.nsample * r1.nmuscle;
    TEST_CHECK(same_array(r1.ref.q, r2.ref.q, nq) && same_array(r1.ref.qdot, r2.ref.qdot, nq),
               "skeleton states differ between two identical runs");
    TEST_CHECK(same_array(r1.ref.a, r2.ref.a, nm) && same_array(r1.ref.ft, r2.ref.ft, nm),
               "muscle states differ between two identical runs");
    TEST_CHECK(r1.ref.stats.steps == r2.ref.stats.steps && r1.ref.stats.rhs == r2.ref.stats.rhs,
               "solver statistics differ: %ld/%ld steps", r1.ref.stats.steps, r2.ref.stats.steps);
    int finite = 1;
    for (size_t i = 0; i < nq; i++) finite &= isfinite(r1.ref.q[i]) != 0;
    TEST_CHECK(finite, "non-finite reference angles");
    TEST_CHECK(r1.nfree == 25, "%d free coordinates, 25 expected", r1.nfree);
    skeleton_free(&r1);
    skeleton_free(&r2);
}

/* ---- (b) ------------------------------------------------------------------ */
typedef struct passive_ref {
    int kind[64];                   /* 0 damping, 1 limit, 2 mtp             */
    double p[64][6];
} passive_ref;

static void read_passive(const msk_model *g, passive_ref *P)
{
    memset(P, 0, sizeof *P);
    msk_error err;
    msk_tsv *t = msk_tsv_read(limits_path, &err);
    if (!t) {
        TEST_CHECK(0, "%s", err.message);
        return;
    }
    for (int r = 0; r < t->nrow; r++) {
        int k = msk_model_coordinate(g, t->cells[(size_t)r * t->ncol]);
        TEST_CHECK(k >= 0 && k < 64, "unknown coordinate in %s", limits_path);
        if (k < 0 || k >= 64) continue;
        for (int c = 0; c < 6; c++) msk_tsv_number(t, r, c + 1, &P->p[k][c], &err);
        P->kind[k] = 1;
    }
    msk_tsv_destroy(t);
    for (int k = 0; k < g->ncoord; k++)
        if (strstr(MSK_NAME(g, g->coords[k].name), "mtp")) P->kind[k] = 2;
}

/* columns: k1 k2 k3 k4 theta_lower theta_upper */
static double passive(const passive_ref *P, int k, double q, double qd)
{
    const double *p = P->p[k];
    if (P->kind[k] == 2) return -40.0 * q - 0.4 * qd;
    if (P->kind[k] == 1) return p[0] * exp(p[1] * (q - p[5])) + p[2] * exp(p[3] * (q - p[4])) - 0.1 * qd;
    return -0.1 * qd;
}

typedef struct rk_sys {
    const msk_model *m;
    msk_simbody *s;
    const passive_ref *P;
    const unsigned char *free_;
    const double *q_fixed;
    double *q, *qd, *tau, *qdd;
} rk_sys;

/* x = [q (ncoord), qdot (ncoord)] of the model; welded entries stay fixed. */
static void deriv(rk_sys *S, const double *x, double *dx)
{
    int n = S->m->ncoord;
    for (int k = 0; k < n; k++) {
        S->q[k] = S->free_[k] ? x[k] : S->q_fixed[k];
        S->qd[k] = S->free_[k] ? x[n + k] : 0.0;
        S->tau[k] = S->free_[k] ? passive(S->P, k, S->q[k], S->qd[k]) : 0.0;
    }
    msk_error err;
    int st = msk_simbody_accelerations(S->s, S->q, S->qd, S->tau, S->qdd, &err);
    TEST_CHECK(st == MSK_OK, "accelerations: %s", err.message);
    for (int k = 0; k < n; k++) {
        dx[k] = S->free_[k] ? S->qd[k] : 0.0;
        dx[n + k] = S->free_[k] ? S->qdd[k] : 0.0;
    }
}

static void test_rk4(const msk_model *g)
{
    skeleton_config c;
    skeleton_config_default(&c);
    c.runs = SKELETON_RUN_REFERENCE;
    c.zero_muscles = 1;
    c.nsample = 11;
    c.rtol = 1e-11;
    c.atol = 1e-13;
    const double T = 0.01;
    skeleton_result r;
    msk_error err;
    if (skeleton_audit_config(g, MSK_WEIGHTS_DEFAULT, sprint_path, limits_path, params_path, T, &c, &r, &err)) {
        TEST_CHECK(0, "zero-muscle run: %s", err.message);
        return;
    }
    TEST_CHECK(r.ref.complete, "zero-muscle run incomplete: %s", r.ref.failure);
    int n = g->ncoord;
    int mfree = 0;
    for (int i = 0; i < r.nsample * r.nmuscle; i++) mfree |= r.ref.ft[i] != 0.0 || r.ref.a[i] != 0.0;
    TEST_CHECK(!mfree, "muscle states not zero with zero_muscles");

    /* Independent set-up: first frame of the motion, pelvis welded there. */
    msk_motion *mo = msk_motion_read(sprint_path, g, &err);
    TEST_CHECK(mo, "%s", err.message);
    if (!mo) {
        skeleton_free(&r);
        return;
    }
    double *q0 = calloc((size_t)n, sizeof *q0), *qd0 = calloc((size_t)n, sizeof *qd0);
    msk_motion_pose(mo, g, mo->time[0], q0, qd0, NULL);
    unsigned char free_[64] = {0};
    for (int k = 0; k < n; k++) free_[k] = g->joints[g->coords[k].joint].parent_body != 0;
    msk_simbody *s = msk_simbody_create(g, 1, q0, &err);
    TEST_CHECK(s, "create: %s", err.message);
    passive_ref P;
    read_passive(g, &P);
    double *x = calloc(2 * (size_t)n, sizeof *x), *k1 = calloc(2 * (size_t)n, sizeof *k1),
           *k2 = calloc(2 * (size_t)n, sizeof *k2), *k3 = calloc(2 * (size_t)n, sizeof *k3),
           *k4 = calloc(2 * (size_t)n, sizeof *k4), *tmp = calloc(2 * (size_t)n, sizeof *tmp);
    double *wq = calloc((size_t)n, sizeof *wq), *wqd = calloc((size_t)n, sizeof *wqd),
           *wt = calloc((size_t)n, sizeof *wt), *wqdd = calloc((size_t)n, sizeof *wqdd);
    rk_sys S = {g, s, &P, free_, q0, wq, wqd, wt, wqdd};
    for (int k = 0; k < n; k++) {
        x[k] = q0[k];
        x[n + k] = free_[k] ? qd0[k] : 0.0;
    }
    const int steps_per_sample = 100; /* h = 1e-5 s */
    const double h = T / (r.nsample - 1) / steps_per_sample;
    double max_q = 0, max_qd = 0, moved = 0;
    for (int smp = 0; s && smp < r.nsample; smp++) {
        if (smp > 0)
            for (int st = 0; st < steps_per_sample; st++) {
                int nn = 2 * n;
                deriv(&S, x, k1);
                for (int i = 0; i < nn; i++) tmp[i] = x[i] + 0.5 * h * k1[i];
                deriv(&S, tmp, k2);
                for (int i = 0; i < nn; i++) tmp[i] = x[i] + 0.5 * h * k2[i];
                deriv(&S, tmp, k3);
                for (int i = 0; i < nn; i++) tmp[i] = x[i] + h * k3[i];
                deriv(&S, tmp, k4);
                for (int i = 0; i < nn; i++) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
            }
        for (int f = 0; f < r.nfree; f++) {
            int k = r.free_coords[f];
            max_q = fmax(max_q, fabs(r.ref.q[(size_t)smp * r.nfree + f] - x[k]));
            max_qd = fmax(max_qd, fabs(r.ref.qdot[(size_t)smp * r.nfree + f] - x[n + k]));
            if (smp == r.nsample - 1) moved = fmax(moved, fabs(x[k] - q0[k]));
        }
    }
    printf("(b) zero muscle force, 10 ms: max |q_cvodes - q_rk4| = %.3g rad, |qdot| diff %.3g rad/s "
           "(largest excursion %.3g rad)\n",
           max_q, max_qd, moved);
    TEST_CHECK(max_q <= 1e-6, "q differs from RK4 by %.3g rad", max_q);
    TEST_CHECK(max_qd <= 1e-4, "qdot differs from RK4 by %.3g rad/s", max_qd);
    TEST_CHECK(moved > 1e-3, "the skeleton hardly moved (%.3g rad): nothing was tested", moved);
    msk_simbody_destroy(s);
    msk_motion_destroy(mo);
    free(q0), free(qd0), free(x), free(k1), free(k2), free(k3), free(k4), free(tmp);
    free(wq), free(wqd), free(wt), free(wqdd);
    skeleton_free(&r);
}

/* ---- (c) ------------------------------------------------------------------ */
static void test_networks(const msk_model *g)
{
    skeleton_config c;
    skeleton_config_default(&c);
    skeleton_result r;
    msk_error err;
    double t = seconds_now();
    /* duration 0: the whole motion (0.223 s) */
    if (skeleton_audit_config(g, MSK_WEIGHTS_DEFAULT, sprint_path, limits_path, params_path, 0.0, &c, &r, &err)) {
        TEST_CHECK(0, "audit with networks: %s", err.message);
        return;
    }
    printf("(c) reference + network runs over %.2f s: %.2f s wall (ref %ld steps %.2f s, net %ld steps %.2f s); "
           "%d of %d muscles with networks\n",
           r.t1 - r.t0, seconds_now() - t, r.ref.stats.steps, r.ref.stats.seconds, r.net.stats.steps, r.net.stats.seconds,
           r.nnetwork, r.nmuscle);
    TEST_CHECK(r.nnetwork > 0, "no network loaded from %s", MSK_WEIGHTS_DEFAULT);
    TEST_CHECK(r.ref.complete, "reference run incomplete: %s", r.ref.failure);
    TEST_CHECK(r.net.complete, "network run incomplete: %s", r.net.failure);
    TEST_CHECK(r.ncommon == r.nsample, "%d common samples of %d", r.ncommon, r.nsample);
    double worst = 0;
    for (int u = 0; u < r.nfree; u++) {
        TEST_CHECK(isfinite(r.max_div[u]) && isfinite(r.final_div[u]), "non-finite divergence for %s",
                   MSK_NAME(g, g->coords[r.free_coords[u]].name));
        worst = fmax(worst, r.max_div[u]);
        printf("    %-18s max %.4f deg, at %.2f s %.4f deg\n", MSK_NAME(g, g->coords[r.free_coords[u]].name),
               r.max_div[u], r.t1, r.final_div[u]);
    }
    for (int k = 0; k < r.ncommon; k++) TEST_CHECK(isfinite(r.div_time[k]), "divergence trace not finite at %d", k);
    TEST_CHECK(worst > 0, "networks and reference gave identical motions");
    /* Stated tolerance: network and reference geometry keep every joint
       within 3 degrees over the whole sprint half cycle (measured 1.4). */
    TEST_CHECK(worst < 3.0, "joint angles diverge by %.2f deg (tolerance 3)", worst);
    FILE *f = tmpfile();
    TEST_CHECK(f && skeleton_write_json(&r, f) == MSK_OK, "skeleton_write_json failed");
    if (f) fclose(f);
    skeleton_free(&r);
}

int main(void)
{
    test_shared_path(sprint_path, sizeof sprint_path, "motions/IK_average_sprinting_HGC_mtp.mot");
    test_shared_path(limits_path, sizeof limits_path, "reference/joint_limit_torques.tsv");
    test_shared_path(params_path, sizeof params_path, "reference/muscle_parameters.tsv");
    msk_model *g = test_read_generic();
    test_deterministic(g);
    test_rk4(g);
    test_networks(g);
    msk_model_destroy(g);
    return test_finish("test_skeleton");
}
