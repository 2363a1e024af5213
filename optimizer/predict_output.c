/* predict_output.c - a predictive solution as OpenSim files: the full gait
 * cycle (the half cycle and its left-right mirror) as motion.mot (degrees),
 * the ground reaction forces as an external-loads grf.mot, and the muscle
 * states as states.sto (predict_run.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/io.h"
#include "predict_internal.h"
#include "predict_run.h"

#define RAD2DEG (180.0 / 3.14159265358979323846)

static double phys(const predict_problem *p, const double *x, int i) { return x[i] * p->scale[i]; }
static int svar(const predict_problem *p, int node, int comp) { return p->L.state0 + node * p->L.nstate + comp; }

/* Time of node n (3N + 1 nodes over the half cycle). */
static double node_time(const predict_problem *p, int n, double tf)
{
    int k = n / 3, j = n % 3;
    if (n == p->L.nnode - 1) return tf;
    return tf / p->L.N * (k + predict_tau[j]);
}

/* Row r of the full cycle: nodes 0 .. nnode-1, then the mirrored nodes
 * 1 .. nnode-1 (node 0 of the mirror is the last node). */
static void cycle_row(const predict_problem *p, const double *x, int r, double *t, int *node, int *mirrored)
{
    int nn = p->L.nnode;
    double tf = phys(p, x, p->L.tf);
    *mirrored = r >= nn;
    *node = *mirrored ? r - nn + 1 : r;
    *t = node_time(p, *node, tf) + (*mirrored ? tf : 0.0);
}

static void mot_header(FILE *f, const char *name, int nrow, int ncol, int degrees)
{
    fprintf(f, "%s\nversion=1\nnRows=%d\nnColumns=%d\ninDegrees=%s\nendheader\n", name, nrow, ncol,
            degrees ? "yes" : "no");
}

/* A coordinate's value in the mirrored half: its mirror's (negated for the
 * antisymmetric ones), pelvis_tx advanced by the step. */
static double mirrored_coordinate(const predict_problem *p, const double *x, int node, int k, int comp0, double step)
{
    int mk = p->antisym[k] ? k : p->mirror_coord[k];
    double v = phys(p, x, svar(p, node, comp0 + mk));
    if (p->antisym[k]) v = -v;
    if (k == p->tx && comp0 == p->L.s_q) v += step;
    return v;
}

static int write_motion(predict_problem *p, const double *x, const char *path, msk_error *err)
{
    const msk_model *m = p->model;
    int nrow = 2 * p->L.nnode - 1;
    double step = phys(p, x, svar(p, p->L.nnode - 1, p->L.s_q + p->tx)) - phys(p, x, svar(p, 0, p->L.s_q + p->tx));
    FILE *f;
    msk_atomic_file *a = msk_atomic_open(path, &f, err);
    if (!a) return MSK_FAIL;
    mot_header(f, "predicted gait cycle", nrow, m->ncoord + 1, 1);
    fprintf(f, "time");
    for (int k = 0; k < m->ncoord; k++) fprintf(f, "\t%s", MSK_NAME(m, m->coords[k].name));
    fputc('\n', f);
    for (int r = 0; r < nrow; r++) {
        double t;
        int node, mir;
        cycle_row(p, x, r, &t, &node, &mir);
        fprintf(f, "%.8f", t);
        for (int k = 0; k < m->ncoord; k++) {
            double v = mir ? mirrored_coordinate(p, x, node, k, p->L.s_q, step) : phys(p, x, svar(p, node, p->L.s_q + k));
            int deg = strcmp(msk_coordinate_unit(m, k), "rad") == 0;
            fprintf(f, "\t%.10g", deg ? v * RAD2DEG : v);
        }
        fputc('\n', f);
    }
    return msk_atomic_commit(a, err);
}

/* Force, centre of pressure on y = 0 and free moment about y from a foot's
 * force F and moment M about the ground origin (p x F + T e_y = M). */
static void centre_of_pressure(const double F[3], const double M[3], double cop[3], double *T)
{
    cop[0] = cop[1] = cop[2] = 0.0;
    *T = 0.0;
    if (fabs(F[1]) < 1e-3) return;
    cop[0] = M[2] / F[1];
    cop[2] = -M[0] / F[1];
    *T = M[1] - (cop[2] * F[0] - cop[0] * F[2]);
}

static int write_grf(predict_problem *p, const double *x, const char *path, msk_error *err)
{
    int nrow = 2 * p->L.nnode - 1;
    double step = phys(p, x, svar(p, p->L.nnode - 1, p->L.s_q + p->tx)) - phys(p, x, svar(p, 0, p->L.s_q + p->tx));
    FILE *f;
    msk_atomic_file *a = msk_atomic_open(path, &f, err);
    if (!a) return MSK_FAIL;
    mot_header(f, "predicted ground reaction forces", nrow, 19, 0);
    fprintf(f, "time");
    for (int s = 0; s < 2; s++) {
        const char *side = s ? "l" : "r";
        fprintf(f, "\tground_force_%s_vx\tground_force_%s_vy\tground_force_%s_vz\tground_force_%s_px\tground_force_%s_py"
                   "\tground_force_%s_pz\tground_torque_%s_x\tground_torque_%s_y\tground_torque_%s_z",
                side, side, side, side, side, side, side, side, side);
    }
    fputc('\n', f);
    for (int r = 0; r < nrow; r++) {
        double t;
        int node, mir;
        cycle_row(p, x, r, &t, &node, &mir);
        const double *grf = p->nodes[node > 0 ? node : 1].grf; /* node 0: its neighbour's (no path evaluation) */
        fprintf(f, "%.8f", t);
        for (int s = 0; s < 2; s++) {
            int src = mir ? 1 - s : s;   /* the mirror: the other foot's, z negated */
            double F[3], M[3], cop[3], T;
            for (int e = 0; e < 3; e++) {
                F[e] = grf[3 * src + e];
                M[e] = grf[6 + 3 * src + e];
            }
            if (mir) { F[2] = -F[2]; M[0] = -M[0]; M[1] = -M[1]; }
            centre_of_pressure(F, M, cop, &T);
            if (mir) cop[0] += step;
            fprintf(f, "\t%.8g\t%.8g\t%.8g\t%.8g\t%.8g\t%.8g\t0\t%.8g\t0", F[0], F[1], F[2], cop[0], cop[1], cop[2], T);
        }
        fputc('\n', f);
    }
    return msk_atomic_commit(a, err);
}

static int write_states(predict_problem *p, const double *x, const char *path, msk_error *err)
{
    const msk_model *m = p->model;
    int nrow = 2 * p->L.nnode - 1;
    FILE *f;
    msk_atomic_file *a = msk_atomic_open(path, &f, err);
    if (!a) return MSK_FAIL;
    mot_header(f, "predicted muscle states", nrow, 2 * m->nmuscle + 1, 0);
    fprintf(f, "time");
    for (int i = 0; i < m->nmuscle; i++) fprintf(f, "\t%s/activation", MSK_NAME(m, m->muscles[i].name));
    for (int i = 0; i < m->nmuscle; i++) fprintf(f, "\t%s/normalized_tendon_force", MSK_NAME(m, m->muscles[i].name));
    fputc('\n', f);
    for (int r = 0; r < nrow; r++) {
        double t;
        int node, mir;
        cycle_row(p, x, r, &t, &node, &mir);
        fprintf(f, "%.8f", t);
        for (int g = 0; g < 2; g++)
            for (int i = 0; i < m->nmuscle; i++) {
                int src = mir ? p->mirror_muscle[i] : i;
                fprintf(f, "\t%.8g", phys(p, x, svar(p, node, (g ? p->L.s_ft : p->L.s_a) + src)));
            }
        fputc('\n', f);
    }
    return msk_atomic_commit(a, err);
}

/* The free factors of node 1 as a `body x y z` table (msk_scale_read_tsv),
 * and the free volume factors as `muscle factor` (cap_read_volumes): what a
 * later case loads. */
static int write_free_variables(predict_problem *p, const double *x, const char *out_dir, msk_error *err)
{
    const msk_model *m = p->model;
    const predict_layout *L = &p->L;
    char path[4096];
    double *factors = malloc(sizeof(double) * (3 * (size_t)m->nbody + (size_t)m->nmuscle));
    if (!factors) return msk_error_set(err, "out of memory");
    double *c_m = factors + 3 * m->nbody;
    predict_solution_body(p, x, factors, c_m);
    int st = MSK_OK;
    if (L->nfree) {
        snprintf(path, sizeof path, "%s/scales.tsv", out_dir);
        FILE *f;
        msk_atomic_file *a = msk_atomic_open(path, &f, err);
        if (!a) st = MSK_FAIL;
        else {
            fprintf(f, "body\tx\ty\tz\n");
            for (int b = 1; b < m->nbody; b++) {
                if (p->body_group[b] < 0) continue;
                fprintf(f, "%s", MSK_NAME(m, m->bodies[b].name));
                for (int ax = 0; ax < 3; ax++) fprintf(f, "\t%.10g", factors[3 * b + ax]);
                fputc('\n', f);
            }
            st = msk_atomic_commit(a, err);
        }
    }
    if (st == MSK_OK && L->nvol) {
        snprintf(path, sizeof path, "%s/volumes.tsv", out_dir);
        FILE *f;
        msk_atomic_file *a = msk_atomic_open(path, &f, err);
        if (!a) st = MSK_FAIL;
        else {
            fprintf(f, "muscle\tfactor\n");
            for (int i = 0; i < m->nmuscle; i++) fprintf(f, "%s\t%.10g\n", MSK_NAME(m, m->muscles[i].name), c_m[i]);
            st = msk_atomic_commit(a, err);
        }
    }
    free(factors);
    return st;
}

int predict_write_outputs(predict_problem *p, const double *x, const char *out_dir, msk_error *err)
{
    char path[4096];
    if (write_free_variables(p, x, out_dir, err)) return MSK_FAIL;
    snprintf(path, sizeof path, "%s/motion.mot", out_dir);
    if (write_motion(p, x, path, err)) return MSK_FAIL;
    snprintf(path, sizeof path, "%s/grf.mot", out_dir);
    if (write_grf(p, x, path, err)) return MSK_FAIL;
    snprintf(path, sizeof path, "%s/states.sto", out_dir);
    return write_states(p, x, path, err);
}
