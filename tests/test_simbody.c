/* test_simbody.c - the Simbody system of the validator (validator/simbody_shim.h)
 * against the core.
 *
 * Kinematics: at 20 random poses of the generic model and of a randomly scaled
 * one, every body position equals msk_kinematics to 1e-12 m and every rotation
 * element to 1e-12. Dynamics, with the mass matrix M and the gravity forces G
 * built independently from the core's coordinate twists: M (qddot(tau) -
 * qddot(0)) = tau, M qddot(0) = G at rest, qddot linear in tau, and the energy
 * (from the core) conserved while integrating Simbody's accelerations; with the
 * pelvis welded and free. Inverse dynamics and mass matrix (the oracle for the
 * native inverse dynamics): M symmetric and positive definite, equal to the
 * core's, forward dynamics undoing the inverse dynamics, tau(qddot) - tau(0) =
 * M qddot, gravity forces equal to the core's, and the weight on pelvis_ty at
 * the all-zero state. Errors come back as messages, never as crashes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/function.h"
#include "msk/kinematics.h"
#include "msk/scale.h"
#include "simbody_shim.h"
#include "test_util.h"

#define NPOSE 20

/* Translational coordinate: drives no rotation axis of its joint. */
static int is_translation(const msk_model *m, int k)
{
    const msk_joint *jt = &m->joints[m->coords[k].joint];
    for (int i = 0; i < 3; i++)
        if (jt->axes[i].coord == k) return 0;
    return 1;
}

/* Coordinates of joints whose parent is ground (welded by fix_pelvis). */
static int is_pelvis(const msk_model *m, int k)
{
    return m->joints[m->coords[k].joint].parent_body == 0;
}

static void random_pose(const msk_model *m, test_rng *rng, double *q)
{
    for (int k = 0; k < m->ncoord; k++)
        q[k] = is_translation(m, k) ? test_uniform(rng, -0.3, 0.3) : test_uniform(rng, -0.5, 0.5);
}

/* ---- kinematics ---------------------------------------------------------- */
static void check_kinematics(const msk_model *m, test_rng *rng, const char *label)
{
    msk_error err;
    msk_simbody *s = msk_simbody_create(m, 0, NULL, &err);
    TEST_CHECK(s, "%s: create: %s", label, err.message);
    if (!s) return;
    TEST_CHECK(msk_simbody_num_mobilities(s) == m->ncoord, "%s: %d mobilities for %d coordinates",
               label, msk_simbody_num_mobilities(s), m->ncoord);
    msk_data *d = msk_data_create(m);
    double *pos = malloc(sizeof *pos * 3 * (size_t)m->nbody);
    double *rot = malloc(sizeof *rot * 9 * (size_t)m->nbody);
    double max_pos = 0.0, max_rot = 0.0, max_pos_fixed = 0.0;
    for (int t = 0; t < NPOSE; t++) {
        random_pose(m, rng, d->q);
        msk_kinematics(m, d);
        if (msk_simbody_body_poses(s, d->q, pos, rot, &err)) {
            TEST_CHECK(0, "%s: body poses: %s", label, err.message);
            break;
        }
        for (int b = 0; b < m->nbody; b++) {
            for (int e = 0; e < 3; e++)
                max_pos = fmax(max_pos, fabs(pos[3 * b + e] - d->body_pos[3 * b + e]));
            for (int e = 0; e < 9; e++)
                max_rot = fmax(max_rot, fabs(rot[9 * b + e] - d->body_rot[9 * b + e]));
        }
        /* The same pose with the pelvis welded where q puts it. */
        if (t < 3) {
            msk_simbody *f = msk_simbody_create(m, 1, d->q, &err);
            TEST_CHECK(f, "%s: create (fixed pelvis): %s", label, err.message);
            if (f && msk_simbody_body_poses(f, d->q, pos, rot, &err) == MSK_OK)
                for (int b = 0; b < 3 * m->nbody; b++)
                    max_pos_fixed = fmax(max_pos_fixed, fabs(pos[b] - d->body_pos[b]));
            msk_simbody_destroy(f);
        }
    }
    printf("%s: %d poses, max |position - core| = %.3g m, max |rotation - core| = %.3g, "
           "welded pelvis %.3g m\n", label, NPOSE, max_pos, max_rot, max_pos_fixed);
    TEST_CHECK(max_pos <= 1e-12, "%s: body positions differ from the core by %.3g m", label, max_pos);
    TEST_CHECK(max_rot <= 1e-12, "%s: body rotations differ from the core by %.3g", label, max_rot);
    TEST_CHECK(max_pos_fixed <= 1e-12, "%s: welded pelvis: positions differ by %.3g m", label,
               max_pos_fixed);
    free(pos);
    free(rot);
    msk_data_destroy(d);
    msk_simbody_destroy(s);
}

/* ---- dynamics from the core ------------------------------------------------ */
/* Mass matrix (ncoord x ncoord), generalised gravity forces and energies at
 * d->q, d->qdot, from the core's twists: a point p fixed on a body that
 * coordinate k moves has dp/dq_k = v_k + w_k x p. Only coordinates with
 * free[k] count. */
typedef struct core_dynamics {
    double *M, *G;
    double kinetic, potential;
} core_dynamics;

static void cross3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static void core_dynamics_eval(const msk_model *m, msk_data *d, const unsigned char *free_coord,
                               const double *inertia, core_dynamics *cd)
{
    int n = m->ncoord;
    msk_kinematics(m, d);
    memset(cd->M, 0, sizeof *cd->M * (size_t)n * (size_t)n);
    memset(cd->G, 0, sizeof *cd->G * (size_t)n);
    cd->potential = 0.0;
    double *vc = malloc(sizeof *vc * 3 * (size_t)n); /* COM velocity per unit qdot_k */
    double *wc = malloc(sizeof *wc * 3 * (size_t)n);
    for (int b = 1; b < m->nbody; b++) {
        const msk_body *bd = &m->bodies[b];
        const double *R = d->body_rot + 9 * b;
        double c[3];
        msk_body_point(d, b, bd->com, c);
        for (int e = 0; e < 3; e++) cd->potential -= bd->mass * m->gravity[e] * c[e];
        /* Central inertia in ground: R I R^T. */
        const double *J = inertia + 6 * b;
        double I[9] = {J[0], J[3], J[4], J[3], J[1], J[5], J[4], J[5], J[2]};
        double RI[9], IG[9];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                RI[3 * i + j] = 0.0;
                for (int e = 0; e < 3; e++) RI[3 * i + j] += R[3 * i + e] * I[3 * e + j];
            }
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                IG[3 * i + j] = 0.0;
                for (int e = 0; e < 3; e++) IG[3 * i + j] += RI[3 * i + e] * R[3 * j + e];
            }
        for (int k = 0; k < n; k++) {
            int moves = free_coord[k] && m->body_coord[b * n + k];
            double wxc[3];
            cross3(d->coord_w + 3 * k, c, wxc);
            for (int e = 0; e < 3; e++) {
                vc[3 * k + e] = moves ? d->coord_v[3 * k + e] + wxc[e] : 0.0;
                wc[3 * k + e] = moves ? d->coord_w[3 * k + e] : 0.0;
            }
            for (int e = 0; e < 3; e++) cd->G[k] += bd->mass * m->gravity[e] * vc[3 * k + e];
        }
        for (int k = 0; k < n; k++)
            for (int l = 0; l < n; l++) {
                double mv = 0.0, iw = 0.0;
                for (int e = 0; e < 3; e++) {
                    mv += vc[3 * k + e] * vc[3 * l + e];
                    for (int f = 0; f < 3; f++) iw += wc[3 * k + e] * IG[3 * e + f] * wc[3 * l + f];
                }
                cd->M[k * n + l] += bd->mass * mv + iw;
            }
    }
    cd->kinetic = 0.0;
    for (int k = 0; k < n; k++)
        for (int l = 0; l < n; l++) cd->kinetic += 0.5 * d->qdot[k] * cd->M[k * n + l] * d->qdot[l];
    free(vc);
    free(wc);
}

/* max_k |(M a)_k - rhs_k| over free coordinates, relative to max |rhs|. */
static double residual(const msk_model *m, const double *M, const double *a, const double *rhs,
                       const unsigned char *free_coord)
{
    int n = m->ncoord;
    double worst = 0.0, scale = 0.0;
    for (int k = 0; k < n; k++) {
        if (!free_coord[k]) continue;
        double r = -rhs[k];
        for (int l = 0; l < n; l++) r += M[k * n + l] * a[l];
        worst = fmax(worst, fabs(r));
        scale = fmax(scale, fabs(rhs[k]));
    }
    return worst / (scale > 0.0 ? scale : 1.0);
}

/* RK4 with Simbody's accelerations; returns the largest |E - E0| / (KE0 + |PE0|)
 * (energies from the core) over nstep steps of dt, or -1 on failure. */
static double energy_drift(const msk_model *m, msk_simbody *s, msk_data *d,
                           const unsigned char *free_coord, const double *inertia,
                           core_dynamics *cd, int nstep, double dt, double *ke0)
{
    int n = m->ncoord;
    msk_error err;
    double *q = malloc(sizeof *q * 5 * (size_t)n);
    double *u = q + n, *tq = q + 2 * n, *tu = q + 3 * n, *acc = q + 4 * n;
    double *dq = calloc(4 * (size_t)n, sizeof *dq), *du = calloc(4 * (size_t)n, sizeof *du);
    memcpy(q, d->q, sizeof *q * (size_t)n);
    memcpy(u, d->qdot, sizeof *u * (size_t)n);
    core_dynamics_eval(m, d, free_coord, inertia, cd);
    double e0 = cd->kinetic + cd->potential, scale = cd->kinetic + fabs(cd->potential), worst = 0.0;
    *ke0 = cd->kinetic;
    static const double stage_c[4] = {0.0, 0.5, 0.5, 1.0};
    for (int step = 0; step < nstep && worst >= 0.0; step++) {
        for (int st = 0; st < 4; st++) {
            for (int k = 0; k < n; k++) {
                double h = st ? stage_c[st] * dt : 0.0;
                tq[k] = q[k] + (st ? h * dq[(st - 1) * n + k] : 0.0);
                tu[k] = u[k] + (st ? h * du[(st - 1) * n + k] : 0.0);
            }
            if (msk_simbody_accelerations(s, tq, tu, NULL, acc, &err)) {
                TEST_CHECK(0, "accelerations: %s", err.message);
                worst = -1.0;
                break;
            }
            for (int k = 0; k < n; k++) {
                dq[st * n + k] = free_coord[k] ? tu[k] : 0.0;
                du[st * n + k] = acc[k];
            }
        }
        if (worst < 0.0) break;
        for (int k = 0; k < n; k++) {
            q[k] += dt / 6.0 * (dq[k] + 2.0 * dq[n + k] + 2.0 * dq[2 * n + k] + dq[3 * n + k]);
            u[k] += dt / 6.0 * (du[k] + 2.0 * du[n + k] + 2.0 * du[2 * n + k] + du[3 * n + k]);
        }
        memcpy(d->q, q, sizeof *q * (size_t)n);
        memcpy(d->qdot, u, sizeof *u * (size_t)n);
        core_dynamics_eval(m, d, free_coord, inertia, cd);
        worst = fmax(worst, fabs(cd->kinetic + cd->potential - e0) / scale);
    }
    free(q);
    free(dq);
    free(du);
    return worst;
}

static void check_dynamics(const msk_model *m, test_rng *rng, int fix_pelvis, const char *label)
{
    int n = m->ncoord;
    msk_error err;
    msk_data *d = msk_data_create(m);
    unsigned char *free_coord = malloc((size_t)n);
    int nfree = 0;
    for (int k = 0; k < n; k++) {
        free_coord[k] = !(fix_pelvis && is_pelvis(m, k));
        nfree += free_coord[k];
    }
    core_dynamics cd = {malloc(sizeof(double) * (size_t)n * (size_t)n), malloc(sizeof(double) * (size_t)n),
                        0.0, 0.0};
    double *a0 = malloc(sizeof(double) * 8 * (size_t)n);
    double *inertia = calloc(6 * (size_t)m->nbody, sizeof *inertia);
    double *a1 = a0 + n, *a2 = a0 + 2 * n, *a12 = a0 + 3 * n, *tau1 = a0 + 4 * n, *tau2 = a0 + 5 * n,
           *tau12 = a0 + 6 * n, *diff = a0 + 7 * n;

    /* Default pose, at rest, no forces: finite, zero for welded coordinates. */
    msk_simbody *s = msk_simbody_create(m, fix_pelvis, d->q, &err);
    TEST_CHECK(s, "%s: create: %s", label, err.message);
    if (!s) goto done;
    TEST_CHECK(msk_simbody_num_mobilities(s) == nfree, "%s: %d mobilities, expected %d", label,
               msk_simbody_num_mobilities(s), nfree);
    /* The dynamics from the core use the inertias Simbody uses (see
       check_inertias for which differ from the model's). */
    for (int b = 1; b < m->nbody; b++) msk_simbody_body_inertia(s, b, inertia + 6 * b);
    if (msk_simbody_accelerations(s, d->q, d->qdot, NULL, a0, &err)) {
        TEST_CHECK(0, "%s: accelerations: %s", label, err.message);
        goto done;
    }
    int finite = 1, welded_zero = 1;
    for (int k = 0; k < n; k++) {
        if (!isfinite(a0[k])) finite = 0;
        if (!free_coord[k] && a0[k] != 0.0) welded_zero = 0;
    }
    TEST_CHECK(finite, "%s: qddot at the default pose is not finite", label);
    TEST_CHECK(welded_zero, "%s: welded coordinates have qddot != 0", label);

    /* Random poses at rest: M (qddot(tau) - qddot(0)) = tau, M qddot(0) = G,
       and qddot(tau1 + tau2) - qddot(0) = the sum of the two responses. With
       velocities: the responses to tau are the same (M^-1 tau). */
    double worst_tau = 0.0, worst_grav = 0.0, worst_lin = 0.0, worst_vel = 0.0;
    for (int t = 0; t < 5; t++) {
        random_pose(m, rng, d->q);
        for (int k = 0; k < n; k++) {
            d->qdot[k] = 0.0;
            tau1[k] = test_uniform(rng, -50.0, 50.0);
            tau2[k] = test_uniform(rng, -50.0, 50.0);
            tau12[k] = tau1[k] + tau2[k];
        }
        msk_simbody_destroy(s);
        s = msk_simbody_create(m, fix_pelvis, d->q, &err);
        TEST_CHECK(s, "%s: create: %s", label, err.message);
        if (!s) goto done;
        core_dynamics_eval(m, d, free_coord, inertia, &cd);
        if (msk_simbody_accelerations(s, d->q, d->qdot, NULL, a0, &err) ||
            msk_simbody_accelerations(s, d->q, d->qdot, tau1, a1, &err) ||
            msk_simbody_accelerations(s, d->q, d->qdot, tau2, a2, &err) ||
            msk_simbody_accelerations(s, d->q, d->qdot, tau12, a12, &err)) {
            TEST_CHECK(0, "%s: accelerations: %s", label, err.message);
            goto done;
        }
        for (int k = 0; k < n; k++) diff[k] = a1[k] - a0[k];
        worst_tau = fmax(worst_tau, residual(m, cd.M, diff, tau1, free_coord));
        worst_grav = fmax(worst_grav, residual(m, cd.M, a0, cd.G, free_coord));
        double scale = 0.0, lin = 0.0;
        for (int k = 0; k < n; k++) {
            double sum = (a1[k] - a0[k]) + (a2[k] - a0[k]);
            scale = fmax(scale, fabs(sum));
            lin = fmax(lin, fabs(a12[k] - a0[k] - sum));
        }
        worst_lin = fmax(worst_lin, lin / scale);
        /* Same pose with velocities: qddot(tau1) - qddot(0) unchanged. */
        for (int k = 0; k < n; k++) d->qdot[k] = test_uniform(rng, -2.0, 2.0);
        if (msk_simbody_accelerations(s, d->q, d->qdot, NULL, a0, &err) ||
            msk_simbody_accelerations(s, d->q, d->qdot, tau1, a2, &err)) {
            TEST_CHECK(0, "%s: accelerations: %s", label, err.message);
            goto done;
        }
        double vel = 0.0;
        scale = 0.0;
        for (int k = 0; k < n; k++) {
            vel = fmax(vel, fabs((a2[k] - a0[k]) - diff[k]));
            scale = fmax(scale, fabs(diff[k]));
        }
        worst_vel = fmax(worst_vel, vel / scale);
    }
    printf("%s: relative residuals: M (qddot(tau) - qddot(0)) - tau %.3g, M qddot(0) - G %.3g, "
           "linearity %.3g, with velocities %.3g\n", label, worst_tau, worst_grav, worst_lin, worst_vel);
    TEST_CHECK(worst_tau <= 1e-9, "%s: M (qddot(tau) - qddot(0)) != tau (%.3g)", label, worst_tau);
    TEST_CHECK(worst_grav <= 1e-9, "%s: M qddot(0) != G (%.3g)", label, worst_grav);
    TEST_CHECK(worst_lin <= 1e-9, "%s: qddot is not linear in tau (%.3g)", label, worst_lin);
    TEST_CHECK(worst_vel <= 1e-9, "%s: response to tau depends on velocity (%.3g)", label, worst_vel);

    /* Energy: 20 ms of RK4 (dt 0.1 ms) from a random pose and velocity. */
    random_pose(m, rng, d->q);
    for (int k = 0; k < n; k++) d->qdot[k] = free_coord[k] ? test_uniform(rng, -2.0, 2.0) : 0.0;
    msk_simbody_destroy(s);
    s = msk_simbody_create(m, fix_pelvis, d->q, &err);
    TEST_CHECK(s, "%s: create: %s", label, err.message);
    if (!s) goto done;
    double ke0 = 0.0;
    double drift = energy_drift(m, s, d, free_coord, inertia, &cd, 200, 1e-4, &ke0);
    printf("%s: energy over 20 ms (RK4, dt 0.1 ms, KE0 %.3g J): max relative drift %.3g\n", label,
           ke0, drift);
    TEST_CHECK(drift >= 0.0 && drift <= 1e-9, "%s: energy drift %.3g", label, drift);

done:
    msk_simbody_destroy(s);
    free(inertia);
    free(a0);
    free(cd.M);
    free(cd.G);
    free(free_coord);
    msk_data_destroy(d);
}

/* ---- inverse dynamics and mass matrix ---------------------------------------- */
/* Cholesky of the free coordinates' block of M (row-major ncoord x ncoord);
 * returns the smallest pivot (<= 0: not positive definite). */
static double cholesky_min_pivot(const msk_model *m, const double *M, const unsigned char *free_coord)
{
    int n = m->ncoord, nf = 0;
    int *idx = malloc(sizeof *idx * (size_t)n);
    for (int k = 0; k < n; k++)
        if (free_coord[k]) idx[nf++] = k;
    double *L = calloc((size_t)nf * (size_t)nf, sizeof *L), min_pivot = INFINITY;
    for (int j = 0; j < nf && min_pivot > 0.0; j++) {
        double d = M[idx[j] * n + idx[j]];
        for (int e = 0; e < j; e++) d -= L[j * nf + e] * L[j * nf + e];
        min_pivot = fmin(min_pivot, d);
        if (!(d > 0.0)) break;
        L[j * nf + j] = sqrt(d);
        for (int i = j + 1; i < nf; i++) {
            double v = M[idx[i] * n + idx[j]];
            for (int e = 0; e < j; e++) v -= L[i * nf + e] * L[j * nf + e];
            L[i * nf + j] = v / L[j * nf + j];
        }
    }
    free(L);
    free(idx);
    return min_pivot;
}

/* msk_simbody_mass_matrix and msk_simbody_inverse_dynamics at random states:
 * M symmetric (1e-12 relative) and positive definite (Cholesky); inverse
 * dynamics undone by forward dynamics (qddot back to 1e-8 relative);
 * tau(qddot) - tau(0) = M qddot (1e-9); M and the gravity forces tau(q, 0, 0)
 * = -G equal to those built from the core's twists (1e-9); welded coordinates
 * 0 in M and tau. With the pelvis free, at the all-zero state the pelvis_ty
 * force carries the weight: total mass * |g| (1e-9). */
static void check_inverse_dynamics(const msk_model *m, test_rng *rng, int fix_pelvis, const char *label)
{
    int n = m->ncoord;
    msk_error err;
    msk_data *d = msk_data_create(m);
    unsigned char *free_coord = malloc((size_t)n);
    for (int k = 0; k < n; k++) free_coord[k] = !(fix_pelvis && is_pelvis(m, k));
    double *M = malloc(sizeof *M * (size_t)n * (size_t)n);
    core_dynamics cd = {malloc(sizeof(double) * (size_t)n * (size_t)n), malloc(sizeof(double) * (size_t)n),
                        0.0, 0.0};
    double *inertia = calloc(6 * (size_t)m->nbody, sizeof *inertia);
    double *qdd = malloc(sizeof(double) * 6 * (size_t)n);
    double *tau = qdd + n, *tau0 = qdd + 2 * n, *back = qdd + 3 * n, *zero = qdd + 4 * n, *mq = qdd + 5 * n;
    memset(zero, 0, sizeof *zero * (size_t)n);
    double worst_sym = 0.0, min_pivot = INFINITY, worst_back = 0.0, worst_mq = 0.0, worst_core_m = 0.0,
           worst_core_g = 0.0;
    int welded_zero = 1;

    msk_simbody *s = NULL;
    for (int t = 0; t < 5; t++) {
        random_pose(m, rng, d->q);
        for (int k = 0; k < n; k++) {
            d->qdot[k] = test_uniform(rng, -2.0, 2.0);
            qdd[k] = test_uniform(rng, -10.0, 10.0);
        }
        msk_simbody_destroy(s);
        s = msk_simbody_create(m, fix_pelvis, d->q, &err);
        TEST_CHECK(s, "%s: create: %s", label, err.message);
        if (!s) goto done;
        for (int b = 1; b < m->nbody; b++) msk_simbody_body_inertia(s, b, inertia + 6 * b);
        if (msk_simbody_mass_matrix(s, d->q, M, &err) ||
            msk_simbody_inverse_dynamics(s, d->q, d->qdot, qdd, tau, &err) ||
            msk_simbody_inverse_dynamics(s, d->q, d->qdot, zero, tau0, &err) ||
            msk_simbody_accelerations(s, d->q, d->qdot, tau, back, &err)) {
            TEST_CHECK(0, "%s: %s", label, err.message);
            goto done;
        }
        /* (a) symmetric, positive definite */
        double mmax = 0.0, asym = 0.0;
        for (int k = 0; k < n * n; k++) mmax = fmax(mmax, fabs(M[k]));
        for (int k = 0; k < n; k++)
            for (int l = 0; l < n; l++) asym = fmax(asym, fabs(M[k * n + l] - M[l * n + k]));
        worst_sym = fmax(worst_sym, asym / mmax);
        min_pivot = fmin(min_pivot, cholesky_min_pivot(m, M, free_coord));
        /* (b) forward dynamics returns qddot */
        double err_back = 0.0, scale = 0.0;
        for (int k = 0; k < n; k++) {
            if (!free_coord[k]) continue;
            err_back = fmax(err_back, fabs(back[k] - qdd[k]));
            scale = fmax(scale, fabs(qdd[k]));
        }
        worst_back = fmax(worst_back, err_back / scale);
        /* (c) tau(qddot) - tau(0) = M qddot */
        double err_mq = 0.0;
        scale = 0.0;
        for (int k = 0; k < n; k++) {
            mq[k] = 0.0;
            for (int l = 0; l < n; l++) mq[k] += M[k * n + l] * (free_coord[l] ? qdd[l] : 0.0);
            err_mq = fmax(err_mq, fabs(tau[k] - tau0[k] - mq[k]));
            scale = fmax(scale, fabs(mq[k]));
        }
        worst_mq = fmax(worst_mq, err_mq / scale);
        /* welded coordinates: 0 in M and tau */
        for (int k = 0; k < n; k++) {
            if (free_coord[k]) continue;
            if (tau[k] != 0.0 || tau0[k] != 0.0) welded_zero = 0;
            for (int l = 0; l < n; l++)
                if (M[k * n + l] != 0.0 || M[l * n + k] != 0.0) welded_zero = 0;
        }
        /* M and the gravity forces from the core's twists (at rest:
           tau(q, 0, 0) = -G) */
        core_dynamics_eval(m, d, free_coord, inertia, &cd);
        if (msk_simbody_inverse_dynamics(s, d->q, zero, zero, tau0, &err)) {
            TEST_CHECK(0, "%s: %s", label, err.message);
            goto done;
        }
        double dm = 0.0, cm = 0.0, dg = 0.0, cg = 0.0;
        for (int k = 0; k < n * n; k++) {
            dm = fmax(dm, fabs(M[k] - cd.M[k]));
            cm = fmax(cm, fabs(cd.M[k]));
        }
        for (int k = 0; k < n; k++) {
            dg = fmax(dg, fabs(tau0[k] + cd.G[k]));
            cg = fmax(cg, fabs(cd.G[k]));
        }
        worst_core_m = fmax(worst_core_m, dm / cm);
        worst_core_g = fmax(worst_core_g, dg / cg);
    }
    printf("%s: 5 states: |M - M^T| %.3g relative, smallest Cholesky pivot %.3g; qddot back from "
           "forward dynamics %.3g; tau(qddot) - tau(0) - M qddot %.3g; M - core %.3g, gravity - core %.3g\n",
           label, worst_sym, min_pivot, worst_back, worst_mq, worst_core_m, worst_core_g);
    TEST_CHECK(worst_sym <= 1e-12, "%s: M not symmetric (%.3g)", label, worst_sym);
    TEST_CHECK(min_pivot > 0.0, "%s: M not positive definite (pivot %.3g)", label, min_pivot);
    TEST_CHECK(worst_back <= 1e-8, "%s: forward dynamics of tau gives qddot off by %.3g", label, worst_back);
    TEST_CHECK(worst_mq <= 1e-9, "%s: tau(qddot) - tau(0) != M qddot (%.3g)", label, worst_mq);
    TEST_CHECK(worst_core_m <= 1e-9, "%s: M differs from the core's by %.3g", label, worst_core_m);
    TEST_CHECK(worst_core_g <= 1e-9, "%s: gravity forces differ from the core's by %.3g", label, worst_core_g);
    TEST_CHECK(welded_zero, "%s: welded coordinates not 0 in M or tau", label);

    if (!fix_pelvis) {
        /* All-zero state: the pelvis_ty force is the weight (the shim keeps
           the model's masses). */
        double total = 0.0, g = sqrt(m->gravity[0] * m->gravity[0] + m->gravity[1] * m->gravity[1] +
                                     m->gravity[2] * m->gravity[2]);
        for (int b = 1; b < m->nbody; b++) total += m->bodies[b].mass;
        int ty = msk_model_coordinate(m, "pelvis_ty");
        TEST_CHECK(ty >= 0, "%s: no pelvis_ty", label);
        if (ty >= 0 && msk_simbody_inverse_dynamics(s, zero, zero, zero, tau, &err) == MSK_OK) {
            double rel = fabs(tau[ty] - total * g) / (total * g);
            printf("%s: all-zero state: pelvis_ty force %.9g N, total mass %.6g kg * |g| %.6g = %.9g N "
                   "(relative %.3g)\n", label, tau[ty], total, g, total * g, rel);
            TEST_CHECK(rel <= 1e-9, "%s: pelvis_ty force %.9g N, weight %.9g N", label, tau[ty], total * g);
        } else if (ty >= 0) {
            TEST_CHECK(0, "%s: %s", label, err.message);
        }
    }

done:
    msk_simbody_destroy(s);
    free(qdd);
    free(inertia);
    free(cd.M);
    free(cd.G);
    free(M);
    free(free_coord);
    msk_data_destroy(d);
}

/* ---- inertias ------------------------------------------------------------- */
/* Simbody gets the model's central inertias bitwise, except those violating
 * the triangle inequality (generic Hamner: the toes), which become the nearest
 * physical inertia (Frobenius norm): largest moment = sum of the others. */
static void check_inertias(const msk_model *m, const char *label, int expect_adjusted)
{
    msk_error err;
    msk_simbody *s = msk_simbody_create(m, 0, NULL, &err);
    TEST_CHECK(s, "%s: create: %s", label, err.message);
    if (!s) return;
    int nadjusted = 0;
    for (int b = 1; b < m->nbody; b++) {
        double I[6];
        const double *I0 = m->bodies[b].inertia;
        int r = msk_simbody_body_inertia(s, b, I);
        if (r == 0) {
            TEST_CHECK(memcmp(I, I0, sizeof I) == 0, "%s: %s: inertia changed", label,
                       MSK_NAME(m, m->bodies[b].name));
            continue;
        }
        TEST_CHECK(r == 1, "%s: body_inertia(%d) = %d", label, b, r);
        nadjusted++;
        /* Nearest physical inertia (these are diagonal): each moment moves by a
           third of the excess, towards the triangle boundary. */
        double t0 = I0[0] + I0[1] + I0[2], t = I[0] + I[1] + I[2];
        double big0 = fmax(I0[0], fmax(I0[1], I0[2])), big = fmax(I[0], fmax(I[1], I[2]));
        double excess = 2.0 * big0 - t0, dist = 0.0;
        for (int e = 0; e < 6; e++) dist += (I[e] - I0[e]) * (I[e] - I0[e]) * (e < 3 ? 1.0 : 2.0);
        TEST_CHECK(fabs(2.0 * big - t) <= 1e-12 * t, "%s: %s: not on the triangle boundary", label,
                   MSK_NAME(m, m->bodies[b].name));
        TEST_CHECK(fabs(sqrt(dist) - excess / sqrt(3.0)) <= 1e-12 * t0,
                   "%s: %s: moved %.3g, not excess / sqrt(3) = %.3g", label,
                   MSK_NAME(m, m->bodies[b].name), sqrt(dist), excess / sqrt(3.0));
        printf("%s: %s: central inertia %g %g %g made physical: %.6g %.6g %.6g (products %g %g %g)\n",
               label, MSK_NAME(m, m->bodies[b].name), I0[0], I0[1], I0[2], I[0], I[1], I[2], I[3],
               I[4], I[5]);
    }
    if (expect_adjusted >= 0)
        TEST_CHECK(nadjusted == expect_adjusted, "%s: %d inertias adjusted, expected %d", label,
                   nadjusted, expect_adjusted);
    TEST_CHECK(msk_simbody_body_inertia(s, m->nbody, (double[6]){0}) == -1, "bad index accepted");
    msk_simbody_destroy(s);
}

/* A rotated non-physical inertia (with products) becomes the rotated nearest
 * physical one. */
static void check_rotated_inertia(const msk_model *m, test_rng *rng)
{
    msk_model *c = msk_model_copy(m);
    int toes = msk_model_body(c, "toes_r");
    double ax[3] = {test_uniform(rng, -1, 1), test_uniform(rng, -1, 1), test_uniform(rng, -1, 1)};
    double len = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]), ang = test_uniform(rng, 0.3, 2.5);
    for (int e = 0; e < 3; e++) ax[e] /= len;
    double co = cos(ang), si = sin(ang), t = 1.0 - co, R[9] = {
        t * ax[0] * ax[0] + co,         t * ax[0] * ax[1] - si * ax[2], t * ax[0] * ax[2] + si * ax[1],
        t * ax[0] * ax[1] + si * ax[2], t * ax[1] * ax[1] + co,         t * ax[1] * ax[2] - si * ax[0],
        t * ax[0] * ax[2] - si * ax[1], t * ax[1] * ax[2] + si * ax[0], t * ax[2] * ax[2] + co};
    const double raw[3] = {1e-4, 2e-4, 1e-3}, fixed[3] = {1e-4 + 7e-4 / 3, 2e-4 + 7e-4 / 3, 1e-3 - 7e-4 / 3};
    double A[9], B[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            A[3 * i + j] = B[3 * i + j] = 0.0;
            for (int e = 0; e < 3; e++) {
                A[3 * i + j] += R[3 * i + e] * raw[e] * R[3 * j + e];
                B[3 * i + j] += R[3 * i + e] * fixed[e] * R[3 * j + e];
            }
        }
    double *I0 = c->bodies[toes].inertia;
    I0[0] = A[0], I0[1] = A[4], I0[2] = A[8], I0[3] = A[1], I0[4] = A[2], I0[5] = A[5];
    double want[6] = {B[0], B[4], B[8], B[1], B[2], B[5]}, got[6], worst = 0.0;
    msk_error err;
    msk_simbody *s = msk_simbody_create(c, 0, NULL, &err);
    TEST_CHECK(s, "rotated inertia: create: %s", err.message);
    if (s) {
        TEST_CHECK(msk_simbody_body_inertia(s, toes, got) == 1, "rotated inertia not adjusted");
        for (int e = 0; e < 6; e++) worst = fmax(worst, fabs(got[e] - want[e]));
        printf("rotated non-physical inertia: max |made physical - expected| = %.3g\n", worst);
        TEST_CHECK(worst <= 1e-17, "rotated inertia: off by %.3g", worst);
    }
    msk_simbody_destroy(s);
    msk_model_destroy(c);
}

/* ---- msk_function_eval2 ------------------------------------------------------ */
/* Value and slope bitwise those of msk_function_eval; the second derivative
 * against central differences of the slope, for every function of the model
 * (joints and moving path points) inside and outside the spline knots. */
static void check_eval2(const msk_model *m, test_rng *rng, const char *label)
{
    double worst_d2 = 0.0;
    int bitwise = 1, nspline = 0;
    for (int i = 0; i < m->nfunction; i++) {
        const msk_function *f = &m->functions[i];
        nspline += f->type == MSK_FN_SIMMSPLINE;
        for (int t = 0; t < 50; t++) {
            double x = t == 0 ? 0.0 : test_uniform(rng, -3.0, 3.0), d1, d2, s1, h = 1e-5;
            double v = msk_function_eval2(m, f, x, &d1, &d2), w = msk_function_eval(m, f, x, &s1);
            if (memcmp(&v, &w, sizeof v) || memcmp(&d1, &s1, sizeof d1)) bitwise = 0;
            if (f->type == MSK_FN_SIMMSPLINE) {
                /* stay within one interval or one extrapolated side */
                const double *k = m->fdata + f->adr;
                int near = 0;
                for (int j = 0; j < f->n; j++)
                    if (fabs(x - k[j]) < 2 * h) near = 1;
                if (near) continue;
            }
            double up, dn;
            msk_function_eval(m, f, x + h, &up);
            msk_function_eval(m, f, x - h, &dn);
            double fd = (up - dn) / (2 * h);
            worst_d2 = fmax(worst_d2, fabs(fd - d2) / fmax(1.0, fabs(d2)));
        }
        double d1, d2;
        msk_function_eval2(m, f, 0.0, NULL, NULL); /* NULL derivatives allowed */
        msk_function_eval2(m, f, 1.0, &d1, &d2);
    }
    printf("%s: msk_function_eval2 on %d functions (%d splines): value and slope bitwise %s, "
           "max |d2 - central difference| %.3g\n", label, m->nfunction, nspline, bitwise ? "equal" : "DIFFERENT",
           worst_d2);
    TEST_CHECK(bitwise, "%s: msk_function_eval2 differs from msk_function_eval", label);
    TEST_CHECK(worst_d2 <= 1e-6, "%s: second derivatives off by %.3g", label, worst_d2);
}

/* ---- errors: messages, never crashes ----------------------------------------- */
static void check_errors(const msk_model *m)
{
    msk_error err;
    msk_data *d = msk_data_create(m);
    double *acc = calloc((size_t)m->ncoord, sizeof *acc);
    msk_simbody *s = msk_simbody_create(m, 1, NULL, &err);
    TEST_CHECK(s, "create: %s", err.message);
    if (s) {
        d->q[m->ncoord - 1] = NAN;
        err.message[0] = '\0';
        TEST_CHECK(msk_simbody_accelerations(s, d->q, d->qdot, NULL, acc, &err) == MSK_FAIL &&
                       strstr(err.message, "not finite"),
                   "NaN q accepted (%s)", err.message);
        double *M = malloc(sizeof *M * (size_t)m->ncoord * (size_t)m->ncoord);
        err.message[0] = '\0';
        TEST_CHECK(msk_simbody_mass_matrix(s, d->q, M, &err) == MSK_FAIL && strstr(err.message, "not finite"),
                   "mass matrix: NaN q accepted (%s)", err.message);
        d->q[m->ncoord - 1] = 0.0;
        d->qdot[0] = NAN;
        err.message[0] = '\0';
        TEST_CHECK(msk_simbody_inverse_dynamics(s, d->q, d->qdot, acc, M, &err) == MSK_FAIL &&
                       strstr(err.message, "not finite"),
                   "inverse dynamics: NaN qdot accepted (%s)", err.message);
        free(M);
    }
    msk_simbody_destroy(s);

    /* Two rotation axes of the hip both about z: refused by the shim. */
    msk_model *bad = msk_model_copy(m);
    int hip = msk_model_joint(bad, "hip_r");
    memcpy(bad->joints[hip].axes[1].axis, bad->joints[hip].axes[0].axis, sizeof(double) * 3);
    err.message[0] = '\0';
    s = msk_simbody_create(bad, 0, NULL, &err);
    TEST_CHECK(!s && strstr(err.message, "hip_r"), "parallel axes accepted (%s)", err.message);
    msk_simbody_destroy(s);
    printf("error: %s\n", err.message);
    msk_model_destroy(bad);

    /* A negative moment of inertia: Simbody throws, the shim reports it. */
    bad = msk_model_copy(m);
    int femur = msk_model_body(bad, "femur_r");
    bad->bodies[femur].inertia[0] = -1.0;
    err.message[0] = '\0';
    s = msk_simbody_create(bad, 0, NULL, &err);
    TEST_CHECK(!s && strlen(err.message) > 0 && !strchr(err.message, '\n'),
               "bad inertia accepted or message not one line (%s)", err.message);
    msk_simbody_destroy(s);
    printf("error: %s\n", err.message);
    msk_model_destroy(bad);
    free(acc);
    msk_data_destroy(d);
}

int main(void)
{
    msk_model *m = test_read_generic();
    test_rng rng = {20261212};
    msk_error err;

    check_kinematics(m, &rng, "generic");

    double *factors = malloc(sizeof *factors * 3 * (size_t)m->nbody);
    for (int i = 0; i < 3 * m->nbody; i++) factors[i] = test_uniform(&rng, 0.8, 1.2);
    msk_model *scaled = msk_scale(m, factors, 0.0, &err);
    if (!scaled) {
        fprintf(stderr, "FAIL: scale: %s\n", err.message);
        return 1;
    }
    check_kinematics(scaled, &rng, "scaled");

    check_eval2(m, &rng, "generic");
    check_eval2(scaled, &rng, "scaled");
    check_inertias(m, "generic", 2); /* toes_r, toes_l */
    check_rotated_inertia(m, &rng);
    check_inertias(scaled, "scaled", -1);
    check_dynamics(m, &rng, 1, "generic, pelvis welded");
    check_dynamics(m, &rng, 0, "generic, pelvis free");
    check_dynamics(scaled, &rng, 1, "scaled, pelvis welded");
    check_inverse_dynamics(m, &rng, 0, "inverse dynamics, generic, pelvis free");
    check_inverse_dynamics(m, &rng, 1, "inverse dynamics, generic, pelvis welded");
    check_errors(m);

    free(factors);
    msk_model_destroy(scaled);
    msk_model_destroy(m);
    return test_finish("test_simbody");
}
