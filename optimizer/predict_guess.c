/* predict_guess.c - the initial guess of the predictive simulations (spec
 * 6.7): the sprint motion low-pass filtered (2nd-order Butterworth at 6 Hz,
 * forwards and backwards, odd padding of 6 samples), q, qdot and qddot from
 * its cubic splines at the samples, linearly interpolated to the N + 1 mesh
 * times over the file's span, pelvis_tx from 0; collocation points take
 * their interval's first mesh value; muscles a = fT = 0.1, adot = dfT/dt =
 * 0.01, arms 0.1, reserves 0, tf = 0.595 s (the authors' table value). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/motion.h"
#include "predict_internal.h"

#define PAD 6
#define PI 3.14159265358979323846

/* 2nd-order Butterworth low-pass, bilinear transform with pre-warping
 * (scipy.signal.butter(2, fc / (fs / 2))). */
static void butterworth2(double fc, double fs, double b[3], double a[3])
{
    double K = tan(PI * fc / fs), n = 1 + sqrt(2.0) * K + K * K;
    b[0] = K * K / n;
    b[1] = 2 * b[0];
    b[2] = b[0];
    a[0] = 1.0;
    a[1] = 2 * (K * K - 1) / n;
    a[2] = (1 - sqrt(2.0) * K + K * K) / n;
}

/* Direct form II transposed, starting from the steady state of x[0]
 * (scipy's lfilter_zi scaled by the first sample). */
static void filter_once(const double b[3], const double a[3], const double *x, double *y, int n)
{
    double z0 = (b[1] - a[1] + b[2] - a[2]) * x[0], z1 = (b[2] - a[2]) * x[0];
    for (int i = 0; i < n; i++) {
        double v = b[0] * x[i] + z0;
        z0 = b[1] * x[i] - a[1] * v + z1;
        z1 = b[2] * x[i] - a[2] * v;
        y[i] = v;
    }
}

/* Zero-phase filtering with odd extension (scipy.signal.filtfilt). */
static int filtfilt(const double b[3], const double a[3], const double *x, double *out, int n)
{
    int pad = n - 1 < PAD ? n - 1 : PAD, m = n + 2 * pad;
    double *e = malloc(sizeof(double) * m), *y = malloc(sizeof(double) * m);
    if (!e || !y) { free(e); free(y); return MSK_FAIL; }
    for (int i = 0; i < pad; i++) {
        e[i] = 2 * x[0] - x[pad - i];
        e[n + pad + i] = 2 * x[n - 1] - x[n - 2 - i];
    }
    memcpy(e + pad, x, sizeof(double) * n);
    filter_once(b, a, e, y, m);
    for (int i = 0; i < m / 2; i++) { double t = y[i]; y[i] = y[m - 1 - i]; y[m - 1 - i] = t; }
    filter_once(b, a, y, e, m);
    for (int i = 0; i < n; i++) out[i] = e[m - 1 - pad - i];
    free(e);
    free(y);
    return MSK_OK;
}

/* The motion's coordinate columns filtered, as a motion (radians) with
 * splines. */
static msk_motion *filtered_motion(const predict_problem *p, const msk_motion *mo, msk_error *err)
{
    const msk_model *m = p->model;
    int n = mo->nrow;
    double dt = (mo->time[n - 1] - mo->time[0]) / (n - 1), b[3], a[3];
    butterworth2(6.0, 1.0 / dt, b, a);
    size_t cap = (size_t)(n + 8) * (size_t)(m->ncoord + 1) * 32 + 4096, len = 0;
    char *text = malloc(cap);
    double *col = malloc(sizeof(double) * n), *f = malloc(sizeof(double) * (size_t)n * m->ncoord);
    if (!text || !col || !f) { free(text); free(col); free(f); msk_error_set(err, "out of memory"); return NULL; }
    for (int k = 0; k < m->ncoord; k++) {
        int c = msk_motion_column(mo, MSK_NAME(m, m->coords[k].name));
        if (c < 0) {
            free(text); free(col); free(f);
            msk_error_set(err, "%s: no column for coordinate %s (the initial guess needs every coordinate)", mo->name,
                          MSK_NAME(m, m->coords[k].name));
            return NULL;
        }
        for (int r = 0; r < n; r++) col[r] = mo->values[(size_t)r * mo->ncol + c];
        if (filtfilt(b, a, col, f + (size_t)k * n, n)) {
            free(text); free(col); free(f);
            msk_error_set(err, "out of memory");
            return NULL;
        }
    }
    len += (size_t)snprintf(text + len, cap - len, "filtered\nversion=1\ninDegrees=no\nendheader\ntime");
    for (int k = 0; k < m->ncoord; k++) len += (size_t)snprintf(text + len, cap - len, "\t%s", MSK_NAME(m, m->coords[k].name));
    for (int r = 0; r < n; r++) {
        len += (size_t)snprintf(text + len, cap - len, "\n%.17g", mo->time[r]);
        for (int k = 0; k < m->ncoord; k++) len += (size_t)snprintf(text + len, cap - len, "\t%.17g", f[(size_t)k * n + r]);
    }
    len += (size_t)snprintf(text + len, cap - len, "\n");
    msk_motion *out = msk_motion_read_memory(text, len, "filtered guess", NULL, err);
    free(text); free(col); free(f);
    return out;
}

/* q, qdot, qddot (ncoord each) at time t: the splines at the samples,
 * linearly interpolated between them. */
static void guess_at(const msk_motion *fm, int ncoord, double t, double *q, double *qd, double *qdd)
{
    int n = fm->nrow, i = 0;
    while (i + 2 < n && fm->time[i + 1] <= t) i++;
    double w = (t - fm->time[i]) / (fm->time[i + 1] - fm->time[i]);
    w = fmin(1.0, fmax(0.0, w));
    for (int k = 0; k < ncoord; k++) {
        double d1a, d2a, d1b, d2b;
        double va = msk_motion_eval(fm, k, fm->time[i], &d1a, &d2a);
        double vb = msk_motion_eval(fm, k, fm->time[i + 1], &d1b, &d2b);
        q[k] = va + w * (vb - va);
        qd[k] = d1a + w * (d1b - d1a);
        qdd[k] = d2a + w * (d2b - d2a);
    }
}

int predict_initial_guess(predict_problem *p, double *x, msk_error *err)
{
    const predict_layout *L = &p->L;
    char path[4096];
    if (p->cfg.guess_motion) snprintf(path, sizeof path, "%s", p->cfg.guess_motion);
    else snprintf(path, sizeof path, "%s/motions/" PREDICT_DEFAULT_GUESS, p->cfg.shared_dir);
    msk_motion *mo = msk_motion_read(path, p->model, err);
    if (!mo) return MSK_FAIL;
    msk_motion *fm = filtered_motion(p, mo, err);
    if (!fm) { msk_motion_destroy(mo); return MSK_FAIL; }
    int nq = L->nq;
    double *q = malloc(sizeof(double) * nq * (L->N + 1)), *qd = malloc(sizeof(double) * nq * (L->N + 1));
    double *qdd = malloc(sizeof(double) * nq * (L->N + 1));
    if (!q || !qd || !qdd) {
        free(q); free(qd); free(qdd);
        msk_motion_destroy(fm); msk_motion_destroy(mo);
        return msk_error_set(err, "out of memory");
    }
    double t0 = fm->time[0], t1 = fm->time[fm->nrow - 1];
    for (int k = 0; k <= L->N; k++)
        guess_at(fm, nq, t0 + (t1 - t0) * k / L->N, q + k * nq, qd + k * nq, qdd + k * nq);
    double tx0 = q[p->tx];
    for (int k = 0; k <= L->N; k++) q[k * nq + p->tx] -= tx0;
    double phys_tf = 0.595;
    x[L->tf] = phys_tf / p->scale[L->tf];
    for (int n = 0; n < L->nnode; n++) {
        int mesh = n / 3; /* interior points take their interval's first mesh point */
        int b = L->state0 + n * L->nstate;
        for (int k = 0; k < nq; k++) {
            x[b + L->s_q + k] = q[mesh * nq + k] / p->scale[b + L->s_q + k];
            x[b + L->s_qd + k] = qd[mesh * nq + k] / p->scale[b + L->s_qd + k];
        }
        for (int i = 0; i < L->nm; i++) {
            x[b + L->s_a + i] = 0.1 / p->scale[b + L->s_a + i];
            x[b + L->s_ft + i] = 0.1 / p->scale[b + L->s_ft + i];
        }
        for (int i = 0; i < L->narm; i++) x[b + L->s_arm + i] = 0.1 / p->scale[b + L->s_arm + i];
    }
    for (int n = 1; n < L->nnode; n++) {
        int mesh = (n - 1) / 3, b = L->slack0 + (n - 1) * L->nslack;
        for (int k = 0; k < nq; k++) x[b + L->c_qdd + k] = qdd[mesh * nq + k] / p->scale[b + L->c_qdd + k];
        for (int i = 0; i < L->nm; i++) x[b + L->c_dft + i] = 0.01 / p->scale[b + L->c_dft + i];
        for (int i = 0; i < L->nres; i++) x[b + L->c_res + i] = 0.0;
        for (int f = 0; f < L->nfree + L->nvol; f++) x[b + L->c_s + f] = 1.0 / p->scale[b + L->c_s + f];
    }
    for (int k = 0; k < L->N; k++) {
        int b = L->ctrl0 + k * L->nctrl;
        for (int i = 0; i < L->nm; i++) x[b + L->u_adot + i] = 0.01 / p->scale[b + L->u_adot + i];
        for (int i = 0; i < L->narm; i++) x[b + L->u_earm + i] = 0.1 / p->scale[b + L->u_earm + i];
    }
    free(q); free(qd); free(qdd);
    msk_motion_destroy(fm);
    msk_motion_destroy(mo);
    return MSK_OK;
}
