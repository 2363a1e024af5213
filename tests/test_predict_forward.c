/* test_predict_forward - the forward-simulation check of a predictive
 * solution (optimizer/predict_forward.h) on a small sprint problem: mesh 4,
 * tf 0.08 s, the guess's first pose at rest, varied adot and eArm per
 * interval, varied mtp reserves per collocation point.
 *  1. A trajectory consistent by construction: the forward simulation
 *     (rtol 1e-9) from x's first state under x's controls; against the raw
 *     guess it drifts by far more than 5 deg (the check sees an
 *     inconsistent x), and no muscle comes near tendon slack.
 *  2. The analytic Jacobian of the forward right-hand side against central
 *     differences (the better of two steps; their noise floor is ~1e-5, the
 *     Newton tolerance of dfT/dt through M^-1), at the first state and at
 *     node 5 (33 ms).
 *  3. That trajectory written into x (states at the nodes, qddot and dfT/dt
 *     slacks from the forward right-hand side): the NLP's own path
 *     constraints (predict.c eval_node) hold there, the equilibrium
 *     residuals and the 31 joint equations ~0: the forward model is the
 *     NLP's model (a wrong sign of the arm damping fails here).
 *  4. The check of that x (rtol 1e-6, analytic and difference-quotient
 *     Jacobians) reports a drift at integration-error level, no exceedance,
 *     a local defect ~0; the JSON report is written. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "msk/plot.h"
#include "predict_forward.h"
#include "predict_internal.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

#define DEGREES (180.0 / 3.14159265358979323846)

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Worst |analytic - central difference| / max(1, |analytic|) over the
 * Jacobian at y (interval k, time t), each entry the better of two steps
 * (1e-5 and 1e-6 times max(1, |y_j|)). */
static double jacobian_error(predict_forward_model *m, int k, double t, const double *y0)
{
    int n = predict_forward_nstate(m);
    double *J = malloc(sizeof(double) * n * n), *y = malloc(sizeof(double) * n);
    double *fp = malloc(sizeof(double) * n), *fm = malloc(sizeof(double) * n), *e = malloc(sizeof(double) * n);
    memcpy(y, y0, sizeof(double) * n);
    CHECK(predict_forward_jacobian(m, k, t, y, J) == 0);
    double worst = 0;
    int wr = -1, wc = -1;
    for (int c = 0; c < n; c++) {
        for (int r = 0; r < n; r++) e[r] = INFINITY;
        for (int s = 0; s < 2; s++) {
            double h = (s ? 1e-6 : 1e-5) * fmax(1.0, fabs(y0[c]));
            y[c] = y0[c] + h;
            int s1 = predict_forward_rhs(m, k, t, y, fp);
            y[c] = y0[c] - h;
            int s2 = predict_forward_rhs(m, k, t, y, fm);
            y[c] = y0[c];
            if (s1 || s2) {
                fprintf(stderr, "  right-hand side failed at column %d\n", c);
                CHECK(0);
                continue;
            }
            for (int r = 0; r < n; r++) {
                double num = (fp[r] - fm[r]) / (2 * h), a = J[(size_t)r * n + c];
                e[r] = fmin(e[r], fabs(a - num) / fmax(1.0, fabs(a)));
            }
        }
        for (int r = 0; r < n; r++)
            if (e[r] > worst) worst = e[r], wr = r, wc = c;
    }
    if (worst > 1e-4) fprintf(stderr, "  worst Jacobian entry: row %d col %d analytic %.10g\n", wr, wc, J[(size_t)wr * n + wc]);
    free(J); free(y); free(fp); free(fm); free(e);
    return worst;
}

/* Largest |q drift| over the coordinates, in degrees for rotations and mm
 * for translations (both as "units"). */
static double max_drift_units(const predict_forward_result *r, const predict_problem *p)
{
    double worst = 0;
    for (int c = 0; c < r->nq; c++) {
        int tr = c == p->tx || c == p->ty || !strcmp(MSK_NAME(p->model, p->model->coords[c].name), "pelvis_tz");
        worst = fmax(worst, r->q_drift[c] * (tr ? 1000.0 : DEGREES));
    }
    return worst;
}

static double max_of(const double *v, int n)
{
    double w = 0;
    for (int i = 0; i < n; i++) w = fmax(w, fabs(v[i]));
    return w;
}

int main(void)
{
    char model[4096];
    test_shared_path(model, sizeof model, "models/Hamner_modified.osim");
    predict_config c = {PREDICT_SPRINT, 4, model, getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT,
                        test_shared_dir(), NULL, NULL, NULL, 1, 0, 0.0, 0, 0};
    msk_error err;
    double t0 = seconds();
    predict_problem *p = predict_create(&c, &err);
    if (!p) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        return 1;
    }
    const nlp *np = predict_nlp(p);
    const predict_layout *L = predict_get_layout(p);
    double *x = malloc(sizeof(double) * np->nx), *xc = malloc(sizeof(double) * np->nx);
    memcpy(x, np->x0, sizeof(double) * np->nx);
    /* a shorter half cycle and controls that vary: adot, eArm per interval,
       the mtp reserves per collocation point */
    x[L->tf] = 0.08 / p->scale[L->tf];
    /* from rest: with the sprint's joint speeds the open-loop motion from the
       guess (every muscle at a = fT = 0.1) takes the left soleus and medial
       gastrocnemius through tendon slack (l_mt < l_T, cos_a = 0: the implicit
       muscle's singular point, where CVODES' steps shrink to nothing) near
       40 ms; from rest no muscle comes near it */
    for (int k = 0; k < L->nq; k++) x[L->state0 + L->s_qd + k] = 0.0;
    for (int k = 0; k < L->N; k++) {
        int b = L->ctrl0 + k * L->nctrl;
        for (int i = 0; i < L->nm; i++) x[b + L->u_adot + i] = 0.4 * sin(i + 1.7 * k) / p->scale[b + L->u_adot + i];
        for (int i = 0; i < L->narm; i++) x[b + L->u_earm + i] = 0.3 * cos(i + 0.9 * k) / p->scale[b + L->u_earm + i];
    }
    for (int n = 1; n < L->nnode; n++)
        for (int i = 0; i < L->nres; i++) {
            int g = L->slack0 + (n - 1) * L->nslack + L->c_res + i;
            x[g] = (-3.0 + 2.0 * sin(0.8 * n + i)) / p->scale[g];
        }
    printf("problem: sprint, mesh %d, %d variables (%.1f s)\n", L->N, np->nx, seconds() - t0);

    /* 1. a consistent trajectory by construction (tight tolerances) */
    predict_forward_options tight;
    predict_forward_options_default(&tight);
    tight.rtol = 1e-9;
    tight.atol = 1e-11;
    predict_forward_result ra;
    double t1 = seconds();
    CHECK(predict_forward_check_opts(p, x, &tight, &ra, &err) == MSK_OK);
    if (!ra.completed && ra.stop_muscle >= 0)
        printf("stopped: closest to tendon slack %s (cos_a %.3g, dfT/dt %.3g 1/s), largest qddot %s %.3g\n",
               MSK_NAME(p->model, p->model->muscles[ra.stop_muscle].name), ra.stop_cos, ra.stop_dft,
               MSK_NAME(p->model, p->model->coords[ra.stop_coord].name), ra.stop_qdd);
    printf("forward from the guess (rtol 1e-9): %s, %d nodes, %ld steps, %ld rhs, %ld Jacobians, %.2f s; "
           "Newton %ld solves, %ld iterations (max %d, unconverged %ld), max set residual %.1e; drift from the "
           "guess %.3g deg/mm, consistent until %.4f s (%s)\n",
           ra.completed ? "completed" : ra.message, ra.nreached, ra.stats.steps, ra.stats.rhs, ra.stats.jac,
           seconds() - t1, ra.eq_solves, ra.newton_iterations, ra.newton_max, ra.newton_unconverged,
           ra.max_set_residual, max_drift_units(&ra, p), ra.t_consistent,
           ra.first_exceeded >= 0 ? MSK_NAME(p->model, p->model->coords[ra.first_exceeded].name) : "-");
    printf("smallest cos_a at the forward nodes: %.3f (%s)\n", ra.min_cos,
           ra.min_cos_muscle >= 0 ? MSK_NAME(p->model, p->model->muscles[ra.min_cos_muscle].name) : "-");
    CHECK(ra.min_cos > 0.2);
    CHECK(ra.completed);
    CHECK(ra.nreached == L->nnode);
    CHECK(ra.newton_unconverged == 0);
    CHECK(ra.max_set_residual < 1e-10);
    /* the raw guess is not consistent: its drift must show */
    CHECK(ra.t_consistent > 0 && max_drift_units(&ra, p) > 5);

    /* 2. the Jacobian, at the first state and at node 6 (60 ms) */
    predict_forward_model *fm = predict_forward_model_create(p, x, &err);
    CHECK(fm != NULL);
    if (fm) {
        int n = predict_forward_nstate(fm);
        double *y = malloc(sizeof(double) * n);
        predict_forward_initial_state(fm, y);
        double e0 = jacobian_error(fm, 0, 0.0, y);
        double e1 = jacobian_error(fm, 1, ra.t[5], ra.y_fwd + (size_t)5 * n);
        printf("analytic Jacobian (%d x %d) against central differences: worst %.2e (first state), %.2e (t = %.3f s)\n",
               n, n, e0, e1, ra.t[5]);
        CHECK(e0 < 1e-4);
        CHECK(e1 < 1e-4);
        free(y);
        predict_forward_model_destroy(fm);
    }

    /* 3. the NLP's path constraints at the forward trajectory */
    memcpy(xc, x, sizeof(double) * np->nx);
    predict_forward_to_x(p, &ra, xc);
    double *g = malloc(sizeof(double) * np->ng);
    nlp_eval_g(np, xc, g);
    int path = -1;
    for (int b = 0; b < np->ncon; b++)
        if (!strcmp(np->con[b].name, "path")) path = b;
    CHECK(path >= 0);
    double eq = 0, joint[4] = {0, 0, 0, 0};
    for (int n = 1; path >= 0 && n < L->nnode; n++) {
        const double *gn = g + np->con[path].adr + (size_t)(n - 1) * p->nrow_node;
        eq = fmax(eq, max_of(gn, L->nm));
        for (int k = 0; k < L->nq; k++) joint[p->role[k]] = fmax(joint[p->role[k]], fabs(gn[L->nm + k]));
    }
    printf("NLP path constraints at the forward trajectory: equilibrium %.1e; joint equations: pelvis %.1e N (m), "
           "muscle joints %.1e N m, arms %.1e (/150), mtp %.1e (/60)\n",
           eq, joint[ROLE_PELVIS], joint[ROLE_MUSCLE], joint[ROLE_ARM], joint[ROLE_MTP]);
    CHECK(eq < 1e-10);
    CHECK(joint[ROLE_PELVIS] < 1e-6 && joint[ROLE_MUSCLE] < 1e-6 && joint[ROLE_ARM] < 1e-8 && joint[ROLE_MTP] < 1e-8);

    /* 4. the check on the consistent x */
    for (int dq = 0; dq < 2; dq++) {
        predict_forward_options o;
        predict_forward_options_default(&o);
        o.dq_jacobian = dq;
        predict_forward_result rb;
        double t2 = seconds();
        CHECK(predict_forward_check_opts(p, xc, &o, &rb, &err) == MSK_OK);
        double grf = max_of(rb.grf_max, 6), dqd = max_of(rb.qdd_defect, L->nq);
        printf("check of the consistent trajectory (rtol 1e-6, %s Jacobian): %s, %ld steps, %ld rhs, %ld Jacobians, "
               "%.2f s; max drift %.2e deg/mm, a %.1e, fT %.1e, GRF %.2e N (peak %.0f N); local defect qdd %.1e, "
               "dfT/dt %.1e\n",
               dq ? "difference-quotient" : "analytic", rb.completed ? "completed" : rb.message, rb.stats.steps,
               rb.stats.rhs, rb.stats.jac, seconds() - t2, max_drift_units(&rb, p), rb.a_drift, rb.ft_drift, grf,
               rb.grf_peak_col, dqd, rb.dft_defect);
        CHECK(rb.completed);
        CHECK(rb.t_consistent < 0);
        CHECK(max_drift_units(&rb, p) < 0.01);
        CHECK(rb.ft_drift < 1e-2 && rb.a_drift < 1e-10);
        CHECK(grf < 1.0);
        CHECK(dqd < 1e-6 && rb.dft_defect < 1e-9);
        if (!dq) {
            FILE *f = tmpfile();
            CHECK(f && predict_forward_write_json(&rb, p, f) == MSK_OK);
            if (f) {
                long size = ftell(f);
                CHECK(size > 1000);
                fclose(f);
            }
            if (getenv("PREDICT_FORWARD_JSON")) {
                FILE *o2 = fopen(getenv("PREDICT_FORWARD_JSON"), "w");
                if (o2) predict_forward_write_json(&rb, p, o2), fclose(o2);
            }
            /* the one call of optimizer predict: OUT/forward.json, the
               angles plot (with data) and the line for report.html */
            char dir[] = "/tmp/test_predict_forward_XXXXXX", path[64], line[1024] = "";
            if (mkdtemp(dir)) {
                CHECK(predict_forward_report(p, xc, NULL, dir, stdout, line, sizeof line, &err) == MSK_OK);
                CHECK(strstr(line, "forward check") != NULL && strstr(line, "largest drift") != NULL);
                snprintf(path, sizeof path, "%s/forward.json", dir);
                FILE *jf = fopen(path, "r");
                CHECK(jf != NULL);
                if (jf) fclose(jf);
                remove(path);
                snprintf(path, sizeof path, "%s/forward_angles.png", dir);
                CHECK(msk_plot_png_coloured_pixels(path) > 1000);
                remove(path);
                rmdir(dir);
            }
        }
        predict_forward_result_free(&rb);
    }
    predict_forward_result_free(&ra);
    free(g); free(x); free(xc);
    predict_destroy(p);
    printf("total %.1f s\n", seconds() - t0);
    return check_report("test_predict_forward");
}
