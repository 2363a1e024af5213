/* predict_forward.c - a predictive solution integrated forward with CVODES
 * under its own controls, and its drift from the collocation trajectory
 * (predict_forward.h). */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "msk/io.h"
#include "msk/json.h"
#include "msk/mlp.h"
#include "msk/plot.h"
#include "predict_forward.h"
#include "predict_internal.h"

#define RAD2DEG (180.0 / 3.14159265358979323846)
#define TAU_ARM 0.035
#define ARM_GAIN 150.0
#define ARM_DAMPING 0.1
#define NEWTON_MAX 100

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* One muscle's network inputs and point parameters, as the muscle set has
 * them (core/src/muscles.c: factors first, then the coordinates). */
typedef struct fwd_muscle {
    const msk_mlp *net;
    int nin, nfactor, ncm;
    double x[MSK_MLP_MAX_IN];        /* the factor inputs, fixed             */
    int coord[MSK_MLP_MAX_IN];       /* coordinate of input nfactor + j      */
    msk_muscle_point_params par;
} fwd_muscle;

struct predict_forward_model {
    predict_problem *p;
    int n, N;
    double tf, h;
    double *y0;                      /* node 0, physical                     */
    double *adot, *earm;             /* N x nm, N x narm                     */
    double *res;                     /* nnode x nres (node 0 := node 1)      */
    double *factors, *c_m;           /* the solution's body: nbody x 3, nm   */
    double *lambda, k_mass;
    fwd_muscle *mus;
    double *l_mt, *v_mt, *dft_last;  /* nm                                   */
    msk_skeleton_data *sd;
    msk_muscle_set_data *md;
    double *skel_out, *skel_jac, *chol, *zero, *mus_x, *mus_out, *mus_jac;
    double *ytmp, *D, *G, *Jd, *col;
    int k;                           /* interval of the CVODES callbacks     */
    double deadline;                 /* monotonic seconds; 0: none           */
    int out_of_time;
    /* counters */
    long eq_solves, newton_iterations, newton_unconverged;
    int newton_max;
    double max_set_residual;
};

static double phys(const predict_problem *p, const double *x, int i) { return x[i] * p->scale[i]; }

static double node_time(const predict_problem *p, int n, double tf)
{
    if (n == p->L.nnode - 1) return tf;
    return tf / p->L.N * (n / 3 + predict_tau[n % 3]);
}

/* ---- set-up ---------------------------------------------------------------- */
void predict_forward_model_destroy(predict_forward_model *m)
{
    if (!m) return;
    free(m->y0); free(m->adot); free(m->earm); free(m->res); free(m->factors); free(m->c_m); free(m->lambda);
    free(m->mus);
    free(m->l_mt); free(m->v_mt); free(m->dft_last);
    msk_skeleton_data_destroy(m->sd);
    msk_muscle_set_data_destroy(m->md);
    free(m->skel_out); free(m->skel_jac); free(m->chol); free(m->zero); free(m->mus_x); free(m->mus_out);
    free(m->mus_jac); free(m->ytmp); free(m->D); free(m->G); free(m->Jd); free(m->col);
    free(m);
}

predict_forward_model *predict_forward_model_create(predict_problem *p, const double *x, msk_error *err)
{
    const predict_layout *L = &p->L;
    const msk_model *mo = p->model;
    if (mo->ncoupler > 0) {
        msk_error_set(err, "forward check: the model has %d coordinate couplers (not supported: the mass matrix is "
                      "singular in their dependent coordinates)", mo->ncoupler);
        return NULL;
    }
    predict_forward_model *m = calloc(1, sizeof *m);
    if (!m) { msk_error_set(err, "out of memory"); return NULL; }
    m->p = p;
    m->n = L->nstate;
    m->N = L->N;
    m->tf = phys(p, x, L->tf);
    m->h = m->tf / L->N;
    int n = m->n, nq = L->nq, nm = L->nm;
    m->y0 = malloc(sizeof(double) * n);
    m->adot = malloc(sizeof(double) * ((size_t)L->N * nm + 1));
    m->earm = malloc(sizeof(double) * ((size_t)L->N * L->narm + 1));
    m->res = calloc((size_t)L->nnode * L->nres + 1, sizeof(double));
    m->factors = malloc(sizeof(double) * 3 * (size_t)mo->nbody);
    m->c_m = malloc(sizeof(double) * nm);
    m->lambda = malloc(sizeof(double) * nm);
    m->mus = calloc((size_t)nm, sizeof *m->mus);
    m->l_mt = malloc(sizeof(double) * nm);
    m->v_mt = malloc(sizeof(double) * nm);
    m->dft_last = calloc((size_t)nm, sizeof(double));
    m->sd = msk_skeleton_data_create(p->sk);
    m->md = msk_muscle_set_data_create(p->ms);
    m->skel_out = malloc(sizeof(double) * p->SL.noutput);
    m->skel_jac = malloc(sizeof(double) * (size_t)p->SL.noutput * p->SL.ninput);
    m->chol = malloc(sizeof(double) * nq * nq);
    m->zero = calloc((size_t)nq, sizeof(double));
    m->mus_x = malloc(sizeof(double) * p->ML.ninput);
    m->mus_out = malloc(sizeof(double) * p->ML.noutput);
    m->mus_jac = malloc(sizeof(double) * (p->ML.nnz + 1));
    m->ytmp = malloc(sizeof(double) * n);
    m->D = malloc(sizeof(double) * (size_t)nm * n);
    m->G = malloc(sizeof(double) * (size_t)nq * n);
    m->Jd = malloc(sizeof(double) * (size_t)n * n);
    m->col = malloc(sizeof(double) * nq);
    if (!m->y0 || !m->adot || !m->earm || !m->res || !m->factors || !m->c_m || !m->lambda || !m->mus || !m->l_mt || !m->v_mt ||
        !m->dft_last || !m->sd || !m->md || !m->skel_out || !m->skel_jac || !m->chol || !m->zero || !m->mus_x ||
        !m->mus_out || !m->mus_jac || !m->ytmp || !m->D || !m->G || !m->Jd || !m->col) {
        predict_forward_model_destroy(m);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    for (int c = 0; c < n; c++) m->y0[c] = phys(p, x, L->state0 + c);
    for (int k = 0; k < L->N; k++) {
        int b = L->ctrl0 + k * L->nctrl;
        for (int i = 0; i < nm; i++) m->adot[k * nm + i] = phys(p, x, b + L->u_adot + i);
        for (int i = 0; i < L->narm; i++) m->earm[k * L->narm + i] = phys(p, x, b + L->u_earm + i);
    }
    for (int nd = 1; nd < L->nnode; nd++)
        for (int i = 0; i < L->nres; i++) m->res[nd * L->nres + i] = phys(p, x, L->slack0 + (nd - 1) * L->nslack + L->c_res + i);
    for (int i = 0; i < L->nres; i++) m->res[i] = m->res[L->nres + i];
    /* with free factors or volumes the solution's own (node 1's), else the
       generic body would be integrated under the optimised body's controls */
    predict_solution_body(p, x, m->factors, m->c_m);
    msk_muscle_set_scaling(p->ms, m->md, m->factors, m->lambda, &m->k_mass, NULL, NULL);
    for (int i = 0; i < nm; i++) {
        fwd_muscle *f = &m->mus[i];
        const msk_muscle *mm = &mo->muscles[i];
        f->net = p->nets.net[i];
        f->nin = f->net->nin;
        f->ncm = f->net->ncoord;
        f->nfactor = f->nin - f->ncm;
        for (int k = 0; k < f->nin; k++) {
            int src = p->nets.source[i][k];
            if (k < f->nfactor) f->x[k] = m->factors[src];
            else f->coord[k - f->nfactor] = -1 - src;
        }
        f->par = (msk_muscle_point_params){mm->f_iso, mm->l_opt, mm->l_ts, mm->pennation, p->sigma[i], p->slow[i],
                                           mm->f_iso * mm->l_opt / p->sigma[i]};
    }
    return m;
}

int predict_forward_nstate(const predict_forward_model *m) { return m->n; }
void predict_forward_initial_state(const predict_forward_model *m, double *y0) { memcpy(y0, m->y0, sizeof(double) * m->n); }

/* ---- pieces of the right-hand side ------------------------------------------- */
/* The mtp reserves at t in interval k: linear through the values at the
 * collocation times (mesh point k carries node 3k's; node 0 node 1's). */
static void reserve_at(const predict_forward_model *m, int k, double t, double *r)
{
    int nres = m->p->L.nres;
    if (!nres) return;
    double tn[4];
    for (int j = 0; j < 4; j++) tn[j] = m->h * (k + predict_tau[j]);
    if (k == m->N - 1) tn[3] = m->tf;
    double tt = fmin(tn[3], fmax(tn[0], t));
    int j = 0;
    while (j < 2 && tt > tn[j + 1]) j++;
    double w = tn[j + 1] > tn[j] ? (tt - tn[j]) / (tn[j + 1] - tn[j]) : 0.0;
    const double *r0 = m->res + (3 * k + j) * nres, *r1 = m->res + (3 * k + j + 1) * nres;
    for (int i = 0; i < nres; i++) r[i] = r0[i] + w * (r1[i] - r0[i]);
}

/* dfT/dt of muscle i: the root of the equilibrium residual, strictly
 * decreasing in dfT/dt. Newton inside a bracket that every evaluation
 * narrows: bisection when Newton leaves it or does not halve its step
 * (rtsafe, Numerical Recipes), steps of at most 10 (1 + |d|)
 * while it is open on one side, back towards the last finite point when
 * the residual is not finite. */
static double solve_rate(predict_forward_model *m, int i, double a, double ft, double cm)
{
    const fwd_muscle *f = &m->mus[i];
    double in[MSK_MUSCLE_POINT_NIN] = {a, ft, 0.0, cm, m->l_mt[i], m->v_mt[i], m->lambda[i], m->k_mass};
    double out[MSK_MUSCLE_POINT_NOUT], jac[MSK_MUSCLE_POINT_NOUT * MSK_MUSCLE_POINT_NIN];
    double d = isfinite(m->dft_last[i]) ? m->dft_last[i] : 0.0, lo = -INFINITY, hi = INFINITY, good = NAN;
    double step_old = INFINITY;
    int it, converged = 0;
    for (it = 1; it <= NEWTON_MAX; it++) {
        in[MSK_MP_TENDON_FORCE_RATE] = d;
        msk_muscle_point(&f->par, in, out, jac, NULL);
        double r = out[MSK_MP_RESIDUAL], s = jac[MSK_MP_RESIDUAL * MSK_MUSCLE_POINT_NIN + MSK_MP_TENDON_FORCE_RATE];
        if (!isfinite(r)) {
            if (isfinite(good)) d = 0.5 * (d + good);
            else if (d != 0.0) d = 0.0;
            else break;
            continue;
        }
        good = d;
        if (r == 0.0) { converged = 1; break; }
        if (r > 0) lo = d;
        else hi = d;
        double dn = s < 0.0 && isfinite(s) ? d - r / s : NAN;
        /* rtsafe's rule: bisect also when Newton does not halve the step */
        int slow = isfinite(lo) && isfinite(hi) && fabs(2.0 * r) > fabs(step_old * s);
        if (slow || !(dn > lo && dn < hi)) {
            if (isfinite(lo) && isfinite(hi)) dn = 0.5 * (lo + hi);
            else if (isfinite(lo)) dn = lo + 10.0 * (1.0 + fabs(lo));
            else dn = hi - 10.0 * (1.0 + fabs(hi));
        }
        double cap = 10.0 * (1.0 + fabs(d));
        if (!(isfinite(lo) && isfinite(hi)) && fabs(dn - d) > cap) dn = d + (dn > d ? cap : -cap);
        double step = dn - d;
        step_old = step;
        d = dn;
        if (fabs(step) <= 1e-13 * (1.0 + fabs(d)) || (hi - lo) <= 1e-13 * (1.0 + fabs(d))) { converged = 1; break; }
    }
    if (it > NEWTON_MAX) it = NEWTON_MAX;
    m->eq_solves++;
    m->newton_iterations += it;
    if (it > m->newton_max) m->newton_max = it;
    if (!converged) {
        m->newton_unconverged++;
        return NAN;
    }
    m->dft_last[i] = d;
    return d;
}

/* In-place Cholesky of the n x n SPD matrix A (lower triangle); 0 or -1. */
static int cholesky(double *A, int n)
{
    for (int j = 0; j < n; j++) {
        double s = A[j * n + j];
        for (int k = 0; k < j; k++) s -= A[j * n + k] * A[j * n + k];
        if (!(s > 0.0)) return -1;
        double d = sqrt(s);
        A[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double v = A[i * n + j];
            for (int k = 0; k < j; k++) v -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = v / d;
        }
    }
    return 0;
}

static void cholesky_solve(const double *Lc, int n, double *b)
{
    for (int i = 0; i < n; i++) {
        double v = b[i];
        for (int k = 0; k < i; k++) v -= Lc[i * n + k] * b[k];
        b[i] = v / Lc[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double v = b[i];
        for (int k = i + 1; k < n; k++) v -= Lc[k * n + i] * b[k];
        b[i] = v / Lc[i * n + i];
    }
}

/* The state index of a muscle-set input column, or -1 (dfT/dt, factors,
 * volume factors). */
static int set_input_state(const predict_problem *p, int col)
{
    const msk_muscle_set_layout *M = &p->ML;
    const predict_layout *L = &p->L;
    if (col < M->qdot) return L->s_q + col - M->q;
    if (col < M->scale) return L->s_qd + col - M->qdot;
    if (col < M->activation) return -1;
    if (col < M->tendon_force) return L->s_a + col - M->activation;
    if (col < M->tendon_force_rate) return L->s_ft + col - M->tendon_force;
    return -1;
}

int predict_forward_rhs(predict_forward_model *m, int k, double t, const double *y, double *ydot)
{
    predict_problem *p = m->p;
    const predict_layout *L = &p->L;
    const msk_muscle_set_layout *M = &p->ML;
    const msk_skeleton_layout *S = &p->SL;
    int nq = L->nq, nm = L->nm;
    for (int c = 0; c < m->n; c++)
        if (!isfinite(y[c])) return 1;
    const double *q = y + L->s_q, *qd = y + L->s_qd, *a = y + L->s_a, *ft = y + L->s_ft, *arm = y + L->s_arm;
    /* geometry of every muscle, as the set evaluates it */
    for (int i = 0; i < nm; i++) {
        fwd_muscle *f = &m->mus[i];
        double R[MSK_MLP_MAX_IN], dl[MSK_MLP_MAX_IN];
        for (int j = 0; j < f->ncm; j++) f->x[f->nfactor + j] = q[f->coord[j]];
        m->l_mt[i] = msk_mlp_geometry(f->net, f->x, R, dl, NULL, NULL);
        double v = 0.0;
        for (int j = 0; j < f->ncm; j++) v -= R[j] * qd[f->coord[j]];
        m->v_mt[i] = v;
    }
    double *dft = ydot + L->s_ft;
    for (int i = 0; i < nm; i++) {
        dft[i] = solve_rate(m, i, a[i], ft[i], m->c_m[i]);
        if (!isfinite(dft[i])) return 1;
    }
    /* the muscle set at the roots: torques (and its residuals, a check) */
    double *mx = m->mus_x;
    memcpy(mx + M->q, q, sizeof(double) * nq);
    memcpy(mx + M->qdot, qd, sizeof(double) * nq);
    memcpy(mx + M->scale, m->factors + 3, sizeof(double) * 3 * (p->model->nbody - 1));
    memcpy(mx + M->activation, a, sizeof(double) * nm);
    memcpy(mx + M->tendon_force, ft, sizeof(double) * nm);
    memcpy(mx + M->tendon_force_rate, dft, sizeof(double) * nm);
    memcpy(mx + M->volume, m->c_m, sizeof(double) * nm);
    msk_muscle_set_eval(p->ms, m->md, mx, m->mus_out, NULL);
    const double *mo = m->mus_out;
    for (int i = 0; i < nm; i++) {
        double r = fabs(mo[M->muscle + i * MSK_MUSCLE_POINT_NOUT + MSK_MP_RESIDUAL]);
        if (r > m->max_set_residual) m->max_set_residual = r;
    }
    /* skeleton: M qdd = tau_applied - tau_ID(q, qd, 0) */
    msk_skeleton_eval(p->sk, m->sd, q, qd, m->zero, m->factors, m->skel_out, NULL);
    msk_skeleton_mass_matrix(p->sk, m->sd, q, m->factors, m->chol);
    if (cholesky(m->chol, nq)) return 1;
    double res[2] = {0, 0};
    reserve_at(m, k, t, res);
    double *qdd = ydot + L->s_qd;
    for (int c = 0; c < nq; c++) {
        double tau = 0.0;
        switch (p->role[c]) {
        case ROLE_PELVIS: break;
        case ROLE_MUSCLE: tau = mo[M->total_torque + c]; break;
        case ROLE_ARM: tau = ARM_GAIN * arm[p->arm_index[c]] - ARM_DAMPING * qd[c]; break;
        case ROLE_MTP: tau = mo[M->total_torque + c] + (L->nres ? res[p->mtp_index[c]] : 0.0); break;
        }
        qdd[c] = tau - m->skel_out[S->tau + c];
    }
    cholesky_solve(m->chol, nq, qdd);
    memcpy(ydot + L->s_q, qd, sizeof(double) * nq);
    for (int i = 0; i < nm; i++) ydot[L->s_a + i] = m->adot[k * nm + i];
    for (int i = 0; i < L->narm; i++) ydot[L->s_arm + i] = (m->earm[k * L->narm + i] - arm[i]) / TAU_ARM;
    for (int c = 0; c < m->n; c++)
        if (!isfinite(ydot[c])) return 1;
    return 0;
}

int predict_forward_jacobian(predict_forward_model *m, int k, double t, const double *y, double *J)
{
    predict_problem *p = m->p;
    const predict_layout *L = &p->L;
    const msk_muscle_set_layout *M = &p->ML;
    const msk_skeleton_layout *S = &p->SL;
    int n = m->n, nq = L->nq, nm = L->nm;
    int s = predict_forward_rhs(m, k, t, y, m->ytmp);
    if (s) return s;
    const double *q = y + L->s_q, *qd = y + L->s_qd, *qdd = m->ytmp + L->s_qd;
    msk_muscle_set_eval(p->ms, m->md, m->mus_x, m->mus_out, m->mus_jac);
    msk_skeleton_eval(p->sk, m->sd, q, qd, qdd, m->factors, m->skel_out, m->skel_jac);
    const int *rows = msk_muscle_set_pattern_rows(p->ms), *cols = msk_muscle_set_pattern_cols(p->ms);
    /* D = d (dfT/dt) / dy: -(d res_i / dy) / (d res_i / d dfT_i) */
    memset(m->D, 0, sizeof(double) * (size_t)nm * n);
    double diag[256];
    for (int i = 0; i < nm; i++) diag[i] = 0.0;
    for (int e = 0; e < M->nnz; e++) {
        int r = rows[e];
        if (r >= M->muscle_torque || r % MSK_MUSCLE_POINT_NOUT != MSK_MP_RESIDUAL) continue;
        int i = (r - M->muscle) / MSK_MUSCLE_POINT_NOUT;
        if (cols[e] == M->tendon_force_rate + i) diag[i] = m->mus_jac[e];
    }
    for (int e = 0; e < M->nnz; e++) {
        int r = rows[e];
        if (r >= M->muscle_torque || r % MSK_MUSCLE_POINT_NOUT != MSK_MP_RESIDUAL) continue;
        int i = (r - M->muscle) / MSK_MUSCLE_POINT_NOUT, st = set_input_state(p, cols[e]);
        if (st >= 0 && diag[i] != 0.0) m->D[(size_t)i * n + st] -= m->mus_jac[e] / diag[i];
    }
    /* G = d (tau_ID - tau_applied) / dy at the current qddot */
    memset(m->G, 0, sizeof(double) * (size_t)nq * n);
    for (int c = 0; c < nq; c++) {
        const double *row = m->skel_jac + (size_t)(S->tau + c) * S->ninput;
        double *g = m->G + (size_t)c * n;
        for (int l = 0; l < nq; l++) {
            g[L->s_q + l] += row[S->q + l];
            g[L->s_qd + l] += row[S->qdot + l];
        }
        if (p->role[c] == ROLE_ARM) {
            g[L->s_arm + p->arm_index[c]] -= ARM_GAIN;
            g[L->s_qd + c] += ARM_DAMPING;
        }
    }
    for (int e = 0; e < M->nnz; e++) {
        int r = rows[e];
        if (r < M->total_torque || r >= M->total_torque + nq) continue;
        int c = r - M->total_torque;
        if (p->role[c] != ROLE_MUSCLE && p->role[c] != ROLE_MTP) continue;
        double *g = m->G + (size_t)c * n, v = m->mus_jac[e];
        int st = set_input_state(p, cols[e]);
        if (st >= 0) g[st] -= v;
        else if (cols[e] >= M->tendon_force_rate && cols[e] < M->volume) {
            const double *d = m->D + (size_t)(cols[e] - M->tendon_force_rate) * n;
            for (int j = 0; j < n; j++) g[j] -= v * d[j];
        }
    }
    memset(J, 0, sizeof(double) * (size_t)n * n);
    for (int j = 0; j < n; j++) {
        int any = 0;
        for (int c = 0; c < nq; c++) any |= (m->col[c] = m->G[(size_t)c * n + j]) != 0.0;
        if (!any) continue;
        cholesky_solve(m->chol, nq, m->col);
        for (int c = 0; c < nq; c++) J[(size_t)(L->s_qd + c) * n + j] = -m->col[c];
    }
    for (int c = 0; c < nq; c++) J[(size_t)(L->s_q + c) * n + L->s_qd + c] = 1.0;
    for (int i = 0; i < nm; i++) memcpy(J + (size_t)(L->s_ft + i) * n, m->D + (size_t)i * n, sizeof(double) * n);
    for (int i = 0; i < L->narm; i++) J[(size_t)(L->s_arm + i) * n + L->s_arm + i] = -1.0 / TAU_ARM;
    for (size_t e = 0; e < (size_t)n * n; e++)
        if (!isfinite(J[e])) return 1;
    return 0;
}

/* ---- CVODES callbacks ------------------------------------------------------------ */
static double monotonic_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int rhs_cb(double t, const double *y, double *ydot, void *user)
{
    predict_forward_model *m = user;
    if (m->deadline > 0 && monotonic_seconds() > m->deadline) {
        m->out_of_time = 1;
        return -1; /* stops CVODES */
    }
    return predict_forward_rhs(m, m->k, t, y, ydot);
}

static int jac_cb(double t, const double *y, const double *fy, msk_ode_matrix *J, void *user)
{
    (void)fy;
    predict_forward_model *m = user;
    int s = predict_forward_jacobian(m, m->k, t, y, m->Jd);
    if (s) return s;
    for (int r = 0; r < m->n; r++)
        for (int c = 0; c < m->n; c++) {
            double v = m->Jd[(size_t)r * m->n + c];
            if (v != 0.0) msk_ode_matrix_set(J, r, c, v);
        }
    return 0;
}

/* ---- the check ----------------------------------------------------------------------- */
void predict_forward_options_default(predict_forward_options *o)
{
    memset(o, 0, sizeof *o);
    o->rtol = 1e-6;
    o->atol = 1e-8;
    o->max_steps = 100000;
    o->threshold_rotation = 5.0 / RAD2DEG;
    o->threshold_translation = 0.05;
    o->max_seconds = 120.0;
}


void predict_forward_result_free(predict_forward_result *r)
{
    if (!r) return;
    free(r->t); free(r->y_fwd); free(r->y_col); free(r->qdd_fwd); free(r->dft_fwd); free(r->grf_fwd);
    free(r->grf_col); free(r->q_drift); free(r->q_drift_t); free(r->q_exceed_t); free(r->q_final);
    free(r->qd_drift); free(r->qdd_defect);
    memset(r, 0, sizeof *r);
}

/* 1 for a coordinate no joint rotates about (a translation). */
static int is_translation(const msk_model *mo, int k)
{
    const msk_joint *j = &mo->joints[mo->coords[k].joint];
    for (int a = 0; a < 3; a++)
        if (j->axes[a].coord == k) return 0;
    return 1;
}

static void node_grf(predict_forward_model *m, const double *y, double *grf)
{
    predict_problem *p = m->p;
    msk_skeleton_eval(p->sk, m->sd, y + p->L.s_q, y + p->L.s_qd, m->zero, m->factors, m->skel_out, NULL);
    memcpy(grf, m->skel_out + p->SL.grf, sizeof(double) * 6);
}

static void summarise(predict_forward_model *m, predict_forward_result *r)
{
    predict_problem *p = m->p;
    const predict_layout *L = &p->L;
    int nq = L->nq, ns = L->nstate, nr = r->nreached;
    r->t_consistent = -1;
    r->first_exceeded = -1;
    for (int c = 0; c < nq; c++) {
        double thr = is_translation(p->model, c) ? r->opt.threshold_translation : r->opt.threshold_rotation;
        r->q_drift[c] = r->qd_drift[c] = 0.0;
        r->q_drift_t[c] = 0.0;
        r->q_exceed_t[c] = -1.0;
        double prev = 0.0;
        for (int n = 0; n < nr; n++) {
            double d = r->y_fwd[(size_t)n * ns + L->s_q + c] - r->y_col[(size_t)n * ns + L->s_q + c];
            double dd = fabs(r->y_fwd[(size_t)n * ns + L->s_qd + c] - r->y_col[(size_t)n * ns + L->s_qd + c]);
            if (fabs(d) > r->q_drift[c]) r->q_drift[c] = fabs(d), r->q_drift_t[c] = r->t[n];
            if (dd > r->qd_drift[c]) r->qd_drift[c] = dd;
            if (r->q_exceed_t[c] < 0 && fabs(d) > thr) {
                double t = r->t[n];
                if (n > 0) t = r->t[n - 1] + (thr - prev) / (fabs(d) - prev) * (r->t[n] - r->t[n - 1]);
                r->q_exceed_t[c] = t;
                if (r->t_consistent < 0 || t < r->t_consistent) r->t_consistent = t, r->first_exceeded = c;
            }
            prev = fabs(d);
            r->q_final[c] = d;
        }
    }
    r->a_drift = r->ft_drift = r->arm_drift = 0.0;
    r->a_drift_muscle = r->ft_drift_muscle = -1;
    for (int n = 0; n < nr; n++) {
        const double *yf = r->y_fwd + (size_t)n * ns, *yc = r->y_col + (size_t)n * ns;
        for (int i = 0; i < L->nm; i++) {
            double da = fabs(yf[L->s_a + i] - yc[L->s_a + i]), df = fabs(yf[L->s_ft + i] - yc[L->s_ft + i]);
            if (da > r->a_drift) r->a_drift = da, r->a_drift_muscle = i;
            if (df > r->ft_drift) r->ft_drift = df, r->ft_drift_muscle = i;
        }
        for (int i = 0; i < L->narm; i++) r->arm_drift = fmax(r->arm_drift, fabs(yf[L->s_arm + i] - yc[L->s_arm + i]));
    }
    r->grf_peak_col = 0.0;
    for (int e = 0; e < 6; e++) r->grf_max[e] = r->grf_rms[e] = 0.0;
    for (int n = 0; n < L->nnode; n++)
        r->grf_peak_col = fmax(r->grf_peak_col, fmax(r->grf_col[n * 6 + 1], r->grf_col[n * 6 + 4]));
    for (int n = 0; n < nr; n++)
        for (int e = 0; e < 6; e++) {
            double d = r->grf_fwd[n * 6 + e] - r->grf_col[n * 6 + e];
            r->grf_max[e] = fmax(r->grf_max[e], fabs(d));
            r->grf_rms[e] += d * d;
        }
    for (int e = 0; e < 6; e++) r->grf_rms[e] = nr ? sqrt(r->grf_rms[e] / nr) : 0.0;
}

static int alloc_result(predict_forward_result *r, const predict_layout *L)
{
    size_t nn = (size_t)L->nnode;
    r->t = malloc(sizeof(double) * nn);
    r->y_fwd = malloc(sizeof(double) * nn * L->nstate);
    r->y_col = malloc(sizeof(double) * nn * L->nstate);
    r->qdd_fwd = malloc(sizeof(double) * nn * L->nq);
    r->dft_fwd = malloc(sizeof(double) * nn * L->nm);
    r->grf_fwd = malloc(sizeof(double) * nn * 6);
    r->grf_col = malloc(sizeof(double) * nn * 6);
    r->q_drift = malloc(sizeof(double) * L->nq);
    r->q_drift_t = malloc(sizeof(double) * L->nq);
    r->q_exceed_t = malloc(sizeof(double) * L->nq);
    r->q_final = calloc((size_t)L->nq, sizeof(double));
    r->qd_drift = malloc(sizeof(double) * L->nq);
    r->qdd_defect = calloc((size_t)L->nq, sizeof(double));
    if (!r->t || !r->y_fwd || !r->y_col || !r->qdd_fwd || !r->dft_fwd || !r->grf_fwd || !r->grf_col || !r->q_drift ||
        !r->q_drift_t || !r->q_exceed_t || !r->q_final || !r->qd_drift || !r->qdd_defect)
        return MSK_FAIL;
    for (size_t i = 0; i < nn * L->nstate; i++) r->y_fwd[i] = NAN;
    for (size_t i = 0; i < nn * L->nq; i++) r->qdd_fwd[i] = NAN;
    for (size_t i = 0; i < nn * L->nm; i++) r->dft_fwd[i] = NAN;
    for (size_t i = 0; i < nn * 6; i++) r->grf_fwd[i] = NAN;
    return MSK_OK;
}

/* The forward right-hand side at node n's state y (interval k) into the
 * result's qdd / dfT rows. */
static void node_rates(predict_forward_model *m, int k, double t, const double *y, double *qdd, double *dft)
{
    const predict_layout *L = &m->p->L;
    double *yd = m->ytmp;
    if (predict_forward_rhs(m, k, t, y, yd)) {
        for (int c = 0; c < L->nq; c++) qdd[c] = NAN;
        for (int i = 0; i < L->nm; i++) dft[i] = NAN;
        return;
    }
    memcpy(qdd, yd + L->s_qd, sizeof(double) * L->nq);
    memcpy(dft, yd + L->s_ft, sizeof(double) * L->nm);
}

/* The smallest |cos_a| over the muscles at y with rates dft (after a
 * right-hand side at y: l_mt, v_mt are y's); its muscle in *which. */
static double min_cos_alpha(const predict_forward_model *m, const double *y, const double *dft, int *which)
{
    const predict_layout *L = &m->p->L;
    double best = INFINITY, cos_best = NAN;
    for (int i = 0; i < L->nm; i++) {
        double in[MSK_MUSCLE_POINT_NIN] = {y[L->s_a + i], y[L->s_ft + i], dft[i], m->c_m[i], m->l_mt[i], m->v_mt[i],
                                           m->lambda[i], m->k_mass};
        double out[MSK_MUSCLE_POINT_NOUT];
        msk_muscle_point_terms tm;
        msk_muscle_point(&m->mus[i].par, in, out, NULL, &tm);
        if (fabs(tm.cos_a) < best) best = fabs(tm.cos_a), cos_best = tm.cos_a, *which = i;
    }
    return cos_best;
}

/* The forward node state y (right-hand side just evaluated there) into the
 * smallest cos_a. */
static void track_cos(const predict_forward_model *m, predict_forward_result *r, const double *y, const double *dft)
{
    int i = -1;
    if (!isfinite(dft[0])) return;
    double c = min_cos_alpha(m, y, dft, &i);
    if (i >= 0 && fabs(c) < fabs(r->min_cos)) r->min_cos = c, r->min_cos_muscle = i;
}

/* Where the integration stopped (y: the last state CVODES accepted). */
static void stop_diagnosis(predict_forward_model *m, int k, double t, const double *y, predict_forward_result *r)
{
    const predict_layout *L = &m->p->L;
    double *yd = m->ytmp;
    if (predict_forward_rhs(m, k, t, y, yd)) return;
    r->stop_cos = min_cos_alpha(m, y, yd + L->s_ft, &r->stop_muscle);
    r->stop_dft = yd[L->s_ft + r->stop_muscle];
    r->stop_coord = 0;
    for (int c = 1; c < L->nq; c++)
        if (fabs(yd[L->s_qd + c]) > fabs(yd[L->s_qd + r->stop_coord])) r->stop_coord = c;
    r->stop_qdd = yd[L->s_qd + r->stop_coord];
}

int predict_forward_check_opts(predict_problem *p, const double *x, const predict_forward_options *o,
                               predict_forward_result *r, msk_error *err)
{
    double t0 = now();
    const predict_layout *L = &p->L;
    memset(r, 0, sizeof *r);
    predict_forward_options def;
    if (!o) predict_forward_options_default(&def), o = &def;
    r->opt = *o;
    r->stop_muscle = r->stop_coord = -1;
    r->nnode = L->nnode, r->nstate = L->nstate, r->nq = L->nq, r->nm = L->nm, r->narm = L->narm, r->nres = L->nres;
    if (alloc_result(r, L)) {
        predict_forward_result_free(r);
        return msk_error_set(err, "out of memory");
    }
    predict_forward_model *m = predict_forward_model_create(p, x, err);
    if (!m) {
        predict_forward_result_free(r);
        return MSK_FAIL;
    }
    int n = m->n, nq = L->nq, nm = L->nm;
    r->tf = m->tf;
    r->body_weight = 75.2 * m->k_mass * 9.80665;
    for (int nd = 0; nd < L->nnode; nd++) {
        r->t[nd] = node_time(p, nd, m->tf);
        for (int c = 0; c < n; c++) r->y_col[(size_t)nd * n + c] = phys(p, x, L->state0 + nd * n + c);
        node_grf(m, r->y_col + (size_t)nd * n, r->grf_col + nd * 6);
    }
    /* the local defect at the collocation states */
    for (int nd = 1; nd < L->nnode; nd++) {
        double qdd[64], dft[256];
        node_rates(m, (nd - 1) / 3, r->t[nd], r->y_col + (size_t)nd * n, qdd, dft);
        int b = L->slack0 + (nd - 1) * L->nslack;
        for (int c = 0; c < nq; c++) {
            double d = fabs(qdd[c] - phys(p, x, b + L->c_qdd + c));
            r->qdd_defect[c] = isnan(d) || isnan(r->qdd_defect[c]) ? NAN : fmax(r->qdd_defect[c], d);
        }
        for (int i = 0; i < nm; i++) {
            double d = fabs(dft[i] - phys(p, x, b + L->c_dft + i));
            r->dft_defect = isnan(d) || isnan(r->dft_defect) ? NAN : fmax(r->dft_defect, d);
        }
    }
    for (int i = 0; i < nm; i++) m->dft_last[i] = 0.0;
    /* the integration, interval by interval */
    double *y = malloc(sizeof(double) * n);
    if (!y) {
        predict_forward_model_destroy(m);
        predict_forward_result_free(r);
        return msk_error_set(err, "out of memory");
    }
    memcpy(y, m->y0, sizeof(double) * n);
    memcpy(r->y_fwd, y, sizeof(double) * n);
    node_grf(m, y, r->grf_fwd);
    node_rates(m, 0, 0.0, y, r->qdd_fwd, r->dft_fwd);
    r->min_cos = INFINITY;
    r->min_cos_muscle = -1;
    track_cos(m, r, y, r->dft_fwd);
    r->nreached = 1;
    r->completed = 1;
    r->t_reached = 0.0;
    msk_ode_options oo;
    msk_ode_options_default(&oo);
    oo.rtol = o->rtol;
    oo.atol = o->atol;
    oo.max_step = o->max_step;
    oo.max_steps = o->max_steps;
    oo.jacobian = o->dq_jacobian ? NULL : jac_cb;
    m->deadline = o->max_seconds > 0 ? monotonic_seconds() + o->max_seconds : 0.0;
    m->out_of_time = 0;
    for (int k = 0; k < L->N && r->completed; k++) {
        m->k = k;
        oo.t_stop = r->t[3 * k + 3];
        msk_error e2;
        msk_ode *ode = msk_ode_create(n, r->t[3 * k], y, rhs_cb, m, &oo, &e2);
        if (!ode) {
            snprintf(r->message, sizeof r->message, "%.500s", e2.message);
            r->completed = 0;
            break;
        }
        for (int j = 1; j <= 3; j++) {
            int nd = 3 * k + j;
            double tr = 0;
            if (msk_ode_advance(ode, r->t[nd], &tr, &e2)) {
                if (m->out_of_time)
                    snprintf(r->message, sizeof r->message, "the check's time budget (%g s) ran out", o->max_seconds);
                else
                    snprintf(r->message, sizeof r->message, "%.500s", e2.message);
                r->completed = 0;
                r->t_reached = tr;
                stop_diagnosis(m, k, tr, msk_ode_state(ode), r);
                break;
            }
            const double *ys = msk_ode_state(ode);
            memcpy(r->y_fwd + (size_t)nd * n, ys, sizeof(double) * n);
            r->nreached = nd + 1;
            r->t_reached = r->t[nd];
        }
        msk_ode_stats st;
        msk_ode_get_stats(ode, &st);
        r->stats.steps += st.steps, r->stats.rhs += st.rhs, r->stats.jac += st.jac;
        r->stats.lin_setups += st.lin_setups, r->stats.err_fails += st.err_fails, r->stats.conv_fails += st.conv_fails;
        memcpy(y, msk_ode_state(ode), sizeof(double) * n);
        msk_ode_destroy(ode);
        for (int j = 1; j <= 3; j++) {
            int nd = 3 * k + j;
            if (nd >= r->nreached) break;
            node_grf(m, r->y_fwd + (size_t)nd * n, r->grf_fwd + nd * 6);
            node_rates(m, k, r->t[nd], r->y_fwd + (size_t)nd * n, r->qdd_fwd + (size_t)nd * nq, r->dft_fwd + (size_t)nd * nm);
            track_cos(m, r, r->y_fwd + (size_t)nd * n, r->dft_fwd + (size_t)nd * nm);
        }
    }
    free(y);
    r->eq_solves = m->eq_solves;
    r->newton_iterations = m->newton_iterations;
    r->newton_unconverged = m->newton_unconverged;
    r->newton_max = m->newton_max;
    r->max_set_residual = m->max_set_residual;
    summarise(m, r);
    predict_forward_model_destroy(m);
    r->seconds = now() - t0;
    return MSK_OK;
}

int predict_forward_check(predict_problem *p, const double *x, predict_forward_result *out, msk_error *err)
{
    return predict_forward_check_opts(p, x, NULL, out, err);
}

void predict_forward_to_x(const predict_problem *p, const predict_forward_result *r, double *x)
{
    const predict_layout *L = &p->L;
    for (int nd = 0; nd < r->nreached; nd++)
        for (int c = 0; c < L->nstate; c++) {
            int g = L->state0 + nd * L->nstate + c;
            x[g] = r->y_fwd[(size_t)nd * L->nstate + c] / p->scale[g];
        }
    for (int nd = 1; nd < r->nreached; nd++) {
        int b = L->slack0 + (nd - 1) * L->nslack;
        for (int c = 0; c < L->nq; c++) x[b + L->c_qdd + c] = r->qdd_fwd[(size_t)nd * L->nq + c] / p->scale[b + L->c_qdd + c];
        for (int i = 0; i < L->nm; i++) x[b + L->c_dft + i] = r->dft_fwd[(size_t)nd * L->nm + i] / p->scale[b + L->c_dft + i];
    }
}

/* ---- JSON ------------------------------------------------------------------------ */
static void jnum(FILE *f, double v) { msk_json_number(f, v); }

int predict_forward_write_json(const predict_forward_result *r, const predict_problem *p, FILE *f)
{
    const predict_layout *L = &p->L;
    const msk_model *mo = p->model;
    int ns = L->nstate;
    static const char *const grf_names[6] = {"r.x", "r.y", "r.z", "l.x", "l.y", "l.z"};
    fprintf(f, "{\n  \"task\": \"%s\",\n  \"mesh\": %d,\n  \"final_time\": ",
            p->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon", L->N);
    jnum(f, r->tf);
    fprintf(f, ",\n  \"completed\": %s,\n  \"time_reached\": ", r->completed ? "true" : "false");
    jnum(f, r->t_reached);
    fprintf(f, ",\n  \"nodes_reached\": %d,\n  \"nodes\": %d,\n  \"message\": ", r->nreached, r->nnode);
    msk_json_string(f, r->message);
    if (r->stop_muscle >= 0) {
        fprintf(f, ",\n  \"stopped_at\": {\"muscle_closest_to_tendon_slack\": ");
        msk_json_string(f, MSK_NAME(mo, mo->muscles[r->stop_muscle].name));
        fprintf(f, ", \"cos_pennation\": ");
        jnum(f, r->stop_cos);
        fprintf(f, ", \"tendon_force_rate_per_s\": ");
        jnum(f, r->stop_dft);
        fprintf(f, ", \"largest_acceleration_coordinate\": ");
        msk_json_string(f, MSK_NAME(mo, mo->coords[r->stop_coord].name));
        fprintf(f, ", \"acceleration\": ");
        jnum(f, r->stop_qdd);
        fprintf(f, "}");
    }
    fprintf(f, ",\n  \"integrator\": {\"method\": \"CVODES BDF, dense\", \"rtol\": ");
    jnum(f, r->opt.rtol);
    fprintf(f, ", \"atol\": ");
    jnum(f, r->opt.atol);
    fprintf(f, ", \"jacobian\": \"%s\", \"restarted_at_mesh_points\": true},\n",
            r->opt.dq_jacobian ? "difference quotients" : "analytic");
    fprintf(f, "  \"reserve\": \"%s\",\n", L->nres ? "piecewise linear through the collocation-point values" : "none");
    fprintf(f, "  \"thresholds\": {\"rotation_deg\": ");
    jnum(f, r->opt.threshold_rotation * RAD2DEG);
    fprintf(f, ", \"translation_mm\": ");
    jnum(f, r->opt.threshold_translation * 1000);
    fprintf(f, "},\n  \"consistent_until_s\": ");
    if (r->t_consistent >= 0) jnum(f, r->t_consistent);
    else fprintf(f, "null");
    fprintf(f, ",\n  \"first_exceeded\": ");
    if (r->first_exceeded >= 0) msk_json_string(f, MSK_NAME(mo, mo->coords[r->first_exceeded].name));
    else fprintf(f, "null");
    fprintf(f, ",\n  \"coordinates\": [\n");
    for (int c = 0; c < L->nq; c++) {
        int tr = is_translation(mo, c);
        double u = tr ? 1000.0 : RAD2DEG;
        fprintf(f, "    {\"name\": ");
        msk_json_string(f, MSK_NAME(mo, mo->coords[c].name));
        fprintf(f, ", \"unit\": \"%s\", \"max_drift\": ", tr ? "mm" : "deg");
        jnum(f, r->q_drift[c] * u);
        fprintf(f, ", \"at_s\": ");
        jnum(f, r->q_drift_t[c]);
        fprintf(f, ", \"exceeds_at_s\": ");
        if (r->q_exceed_t[c] >= 0) jnum(f, r->q_exceed_t[c]);
        else fprintf(f, "null");
        fprintf(f, ", \"final_drift\": ");
        jnum(f, r->q_final[c] * u);
        fprintf(f, ", \"max_speed_drift_per_s\": ");
        jnum(f, r->qd_drift[c] * u);
        fprintf(f, ", \"local_acceleration_defect_per_s2\": ");
        jnum(f, r->qdd_defect[c] * u);
        fprintf(f, "}%s\n", c + 1 < L->nq ? "," : "");
    }
    fprintf(f, "  ],\n  \"muscles\": {\"max_activation_drift\": ");
    jnum(f, r->a_drift);
    fprintf(f, ", \"activation_muscle\": ");
    if (r->a_drift_muscle >= 0) msk_json_string(f, MSK_NAME(mo, mo->muscles[r->a_drift_muscle].name));
    else fprintf(f, "null");
    fprintf(f, ", \"max_tendon_force_drift\": ");
    jnum(f, r->ft_drift);
    fprintf(f, ", \"tendon_force_muscle\": ");
    if (r->ft_drift_muscle >= 0) msk_json_string(f, MSK_NAME(mo, mo->muscles[r->ft_drift_muscle].name));
    else fprintf(f, "null");
    fprintf(f, ", \"min_cos_pennation\": ");
    jnum(f, r->min_cos);
    fprintf(f, ", \"min_cos_pennation_muscle\": ");
    if (r->min_cos_muscle >= 0) msk_json_string(f, MSK_NAME(mo, mo->muscles[r->min_cos_muscle].name));
    else fprintf(f, "null");
    fprintf(f, ", \"local_tendon_force_rate_defect_per_s\": ");
    jnum(f, r->dft_defect);
    fprintf(f, "},\n  \"arms\": {\"max_activation_drift\": ");
    jnum(f, r->arm_drift);
    fprintf(f, "},\n  \"grf\": {\"components\": [");
    for (int e = 0; e < 6; e++) fprintf(f, "\"%s\"%s", grf_names[e], e < 5 ? ", " : "");
    fprintf(f, "], \"max_abs_difference_N\": [");
    for (int e = 0; e < 6; e++) jnum(f, r->grf_max[e]), fprintf(f, "%s", e < 5 ? ", " : "");
    fprintf(f, "], \"rms_difference_N\": [");
    for (int e = 0; e < 6; e++) jnum(f, r->grf_rms[e]), fprintf(f, "%s", e < 5 ? ", " : "");
    fprintf(f, "], \"peak_vertical_collocation_N\": ");
    jnum(f, r->grf_peak_col);
    fprintf(f, ", \"body_weight_N\": ");
    jnum(f, r->body_weight);
    fprintf(f, "},\n  \"per_node\": {\"t\": [");
    for (int n = 0; n < r->nreached; n++) jnum(f, r->t[n]), fprintf(f, "%s", n + 1 < r->nreached ? ", " : "");
    fprintf(f, "],\n    \"max_rotation_drift_deg\": [");
    for (int n = 0; n < r->nreached; n++) {
        double v = 0;
        for (int c = 0; c < L->nq; c++)
            if (!is_translation(mo, c))
                v = fmax(v, fabs(r->y_fwd[(size_t)n * ns + L->s_q + c] - r->y_col[(size_t)n * ns + L->s_q + c]));
        jnum(f, v * RAD2DEG), fprintf(f, "%s", n + 1 < r->nreached ? ", " : "");
    }
    fprintf(f, "],\n    \"max_translation_drift_mm\": [");
    for (int n = 0; n < r->nreached; n++) {
        double v = 0;
        for (int c = 0; c < L->nq; c++)
            if (is_translation(mo, c))
                v = fmax(v, fabs(r->y_fwd[(size_t)n * ns + L->s_q + c] - r->y_col[(size_t)n * ns + L->s_q + c]));
        jnum(f, v * 1000), fprintf(f, "%s", n + 1 < r->nreached ? ", " : "");
    }
    fprintf(f, "],\n    \"vertical_grf_difference_N\": [");
    for (int n = 0; n < r->nreached; n++) {
        double v = fmax(fabs(r->grf_fwd[n * 6 + 1] - r->grf_col[n * 6 + 1]), fabs(r->grf_fwd[n * 6 + 4] - r->grf_col[n * 6 + 4]));
        jnum(f, v), fprintf(f, "%s", n + 1 < r->nreached ? ", " : "");
    }
    fprintf(f, "]},\n  \"solver\": {\"steps\": %ld, \"rhs\": %ld, \"jacobians\": %ld, \"linear_setups\": %ld, "
               "\"error_test_failures\": %ld, \"convergence_failures\": %ld,\n",
            r->stats.steps, r->stats.rhs, r->stats.jac, r->stats.lin_setups, r->stats.err_fails, r->stats.conv_fails);
    fprintf(f, "    \"equilibrium_solves\": %ld, \"newton_iterations\": %ld, \"newton_max_iterations\": %d, "
               "\"newton_unconverged\": %ld, \"max_set_residual\": ",
            r->eq_solves, r->newton_iterations, r->newton_max, r->newton_unconverged);
    jnum(f, r->max_set_residual);
    fprintf(f, ", \"seconds\": ");
    jnum(f, r->seconds);
    fprintf(f, "}\n}\n");
    return ferror(f) ? MSK_FAIL : MSK_OK;
}

/* Hip, knee and ankle (right) forward (solid) beside the collocation
 * trajectory (dashed) over the half cycle, in degrees. */
static int forward_angles_plot(const predict_forward_result *r, const predict_problem *p, const char *out_dir,
                               msk_error *err)
{
    static const char *const names[3] = {"hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
    int n = r->nnode;
    double *buf = malloc(sizeof(double) * (size_t)n * 7);
    if (!buf) return msk_error_set(err, "out of memory");
    double *pct = buf;
    for (int k = 0; k < n; k++) pct[k] = 100.0 * r->t[k] / r->tf;
    msk_plot_series s[6];
    char labels[6][64];
    int ns = 0;
    for (int j = 0; j < 3; j++) {
        int c = msk_model_coordinate(p->model, names[j]);
        if (c < 0) continue;
        double *fwd = buf + (size_t)n * (1 + ns), *col = fwd + n; /* after pct, two series per angle */
        for (int k = 0; k < n; k++) {
            fwd[k] = r->y_fwd[(size_t)k * r->nstate + c] * RAD2DEG;
            col[k] = r->y_col[(size_t)k * r->nstate + c] * RAD2DEG;
        }
        snprintf(labels[ns], sizeof labels[ns], "%s forward", names[j]);
        s[ns] = (msk_plot_series){labels[ns], n, pct, fwd, 0};
        ns++;
        snprintf(labels[ns], sizeof labels[ns], "%s collocation", names[j]);
        s[ns] = (msk_plot_series){labels[ns], n, pct, col, 1};
        ns++;
    }
    char png[4200];
    snprintf(png, sizeof png, "%s/forward_angles.png", out_dir);
    int st = msk_plot_lines(png, "forward simulation (solid) against the collocation trajectory (dashed)",
                            "half gait cycle (%)", "angle (deg)", ns, s, err);
    free(buf);
    return st;
}

int predict_forward_report(predict_problem *p, const double *x, const predict_forward_options *o, const char *out_dir,
                           FILE *log, char *summary, size_t size, msk_error *err)
{
    predict_forward_result r;
    if (predict_forward_check_opts(p, x, o, &r, err)) return MSK_FAIL;
    char path[4096];
    snprintf(path, sizeof path, "%s/forward.json", out_dir);
    FILE *f;
    msk_atomic_file *a = msk_atomic_open(path, &f, err);
    int status = a ? MSK_OK : MSK_FAIL;
    if (a && predict_forward_write_json(&r, p, f)) {
        msk_atomic_abort(a);
        status = msk_error_set(err, "%s: write error", path);
    } else if (a)
        status = msk_atomic_commit(a, err);
    if (status == MSK_OK) status = forward_angles_plot(&r, p, out_dir, err);
    const msk_model *mo = p->model;
    double rot = 0, tr = 0;
    for (int c = 0; c < r.nq; c++) {
        if (is_translation(mo, c)) tr = fmax(tr, r.q_drift[c]);
        else rot = fmax(rot, r.q_drift[c]);
    }
    char line[1024], tail[256];
    if (r.first_exceeded >= 0)
        snprintf(tail, sizeof tail, "%s exceeds %g deg / %g mm at %.4f s", MSK_NAME(mo, mo->coords[r.first_exceeded].name),
                 r.opt.threshold_rotation * RAD2DEG, r.opt.threshold_translation * 1000, r.t_consistent);
    else
        snprintf(tail, sizeof tail, "within %g deg / %g mm throughout", r.opt.threshold_rotation * RAD2DEG,
                 r.opt.threshold_translation * 1000);
    char why[600] = "";
    if (!r.completed && r.message[0]) snprintf(why, sizeof why, " (%s)", r.message);
    snprintf(line, sizeof line, "forward check (CVODES from node 0 under the solution's controls): %s at %.4f of "
                                "%.4f s%s; largest drift %.3g deg, %.3g mm; %s; %ld steps, %.1f s",
             r.completed ? "integrated" : "stopped", r.t_reached, r.tf, why, rot * RAD2DEG, tr * 1000, tail,
             r.stats.steps, r.seconds);
    if (summary && size) snprintf(summary, size, "%s", line);
    if (log) fprintf(log, "optimizer predict: %s -> %s\n", line, path);
    predict_forward_result_free(&r);
    return status;
}
