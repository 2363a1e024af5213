/* test_passive.c - passive joint torques (msk/passive.h):
 * (a) the shared joint_limit_torques.tsv maps onto Hamner_modified's 17
 *     coordinates with the numbers of the file;
 * (b) values against the formula written out by hand with the table's
 *     numbers (knee_angle_r), the mtp spring-dampers and the damping;
 * (c) every derivative against central differences over each coordinate's
 *     range and beyond, for several velocities (worst relative error
 *     printed);
 * (d) bad tables: one-line errors naming file, line and field; rows for
 *     coordinates the model lacks are ignored. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "msk/passive.h"
#include "test_util.h"

/* |a - b| relative to max(|b|, 1): derivatives near zero are compared in
 * absolute terms (N m/rad, N m s/rad). */
static double rel_error(double a, double b)
{
    return fabs(a - b) / fmax(fabs(b), 1.0);
}

/* ---- (a) ------------------------------------------------------------------ */
static void test_table(const msk_model *g, const char *path, msk_passive_limit *limit)
{
    msk_error err;
    int st = msk_passive_read_limits(path, g, limit, &err);
    TEST_CHECK(st == MSK_OK, "%s", err.message);
    if (st) return;
    int rows = 0;
    for (int k = 0; k < g->ncoord; k++) rows += limit[k].line > 0;
    TEST_CHECK(rows == 17, "%d coordinates with a limit row, 17 expected", rows);
    int knee = msk_model_coordinate(g, "knee_angle_r");
    const msk_passive_limit *L = &limit[knee];
    TEST_CHECK(L->line == 5 && L->k1 == -6.09 && L->k2 == 33.94 && L->k3 == 11.03 && L->k4 == -11.33 &&
                   L->theta_lower == -2.4 && L->theta_upper == 0.13,
               "knee_angle_r row: line %d, %g %g %g %g %g %g", L->line, L->k1, L->k2, L->k3, L->k4, L->theta_lower,
               L->theta_upper);
    int pelvis = msk_model_coordinate(g, "pelvis_tilt"), arm = msk_model_coordinate(g, "arm_flex_r");
    TEST_CHECK(limit[pelvis].line == 0 && limit[arm].line == 0, "pelvis_tilt / arm_flex_r have a limit row");
}

/* ---- (b) ------------------------------------------------------------------ */
static void test_by_hand(const msk_model *g, const msk_passive_limit *limit)
{
    const msk_passive_limit *L = &limit[msk_model_coordinate(g, "knee_angle_r")];
    /* Beyond the upper limit (q = 0.3 > 0.13) and inside the range, moving. */
    const double q[2] = {0.3, -1.0}, qdot[2] = {1.5, -0.7};
    for (int i = 0; i < 2; i++) {
        double tau_hand = -6.09 * exp(33.94 * (q[i] - 0.13)) + 11.03 * exp(-11.33 * (q[i] + 2.4)) - 0.1 * qdot[i];
        double dq_hand = -6.09 * 33.94 * exp(33.94 * (q[i] - 0.13)) + 11.03 * -11.33 * exp(-11.33 * (q[i] + 2.4));
        double dq, dqd;
        double tau = msk_passive_limit_torque(L, q[i], qdot[i], &dq, &dqd);
        printf("(b) knee_angle_r at q = %g rad, qdot = %g rad/s: tau = %.12g N m (by hand %.12g), "
               "dtau/dq = %.12g N m/rad (by hand %.12g)\n",
               q[i], qdot[i], tau, tau_hand, dq, dq_hand);
        TEST_CHECK(fabs(tau - tau_hand) <= 1e-12 * fmax(1.0, fabs(tau_hand)), "tau %.17g, by hand %.17g", tau, tau_hand);
        TEST_CHECK(fabs(dq - dq_hand) <= 1e-12 * fmax(1.0, fabs(dq_hand)), "dtau/dq %.17g, by hand %.17g", dq, dq_hand);
        TEST_CHECK(dqd == -0.1, "dtau/dqdot %g, -0.1 expected", dqd);
    }
    msk_passive_spring sprint = msk_passive_mtp_spring(MSK_GAIT_SPRINT);
    msk_passive_spring marathon = msk_passive_mtp_spring(MSK_GAIT_MARATHON);
    TEST_CHECK(sprint.stiffness == 40 && sprint.damping == 0.4, "sprint mtp %g / %g", sprint.stiffness, sprint.damping);
    TEST_CHECK(marathon.stiffness == 25 && marathon.damping == 1.9, "marathon mtp %g / %g", marathon.stiffness,
               marathon.damping);
    double dq, dqd;
    double tau = msk_passive_spring_torque(&sprint, 0.2, -3.0, &dq, &dqd);
    TEST_CHECK(tau == -40 * 0.2 - 0.4 * -3.0 && dq == -40 && dqd == -0.4, "sprint mtp: %g, %g, %g", tau, dq, dqd);
    tau = msk_passive_spring_torque(&marathon, 0.2, -3.0, &dq, &dqd);
    TEST_CHECK(tau == -25 * 0.2 - 1.9 * -3.0 && dq == -25 && dqd == -1.9, "marathon mtp: %g, %g, %g", tau, dq, dqd);
    tau = msk_passive_damping_torque(2.0, &dq, &dqd);
    TEST_CHECK(tau == -0.2 && dq == 0 && dqd == -0.1, "damping: %g, %g, %g", tau, dq, dqd);
    TEST_CHECK(msk_passive_is_mtp("mtp_angle_r") && msk_passive_is_mtp("mtp_angle_l") &&
                   !msk_passive_is_mtp("ankle_angle_r") && !msk_passive_is_mtp("mtp"),
               "msk_passive_is_mtp");
    /* The optional outputs may be NULL. */
    TEST_CHECK(msk_passive_limit_torque(L, 0.3, 1.5, NULL, NULL) == msk_passive_limit_torque(L, 0.3, 1.5, &dq, &dqd),
               "limit torque depends on its derivative pointers");
}

/* ---- (c) ------------------------------------------------------------------ */
typedef double (*torque_fn)(const void *what, double q, double qdot, double *dq, double *dqd);

static double limit_fn(const void *L, double q, double qdot, double *dq, double *dqd)
{
    return msk_passive_limit_torque(L, q, qdot, dq, dqd);
}
static double spring_fn(const void *s, double q, double qdot, double *dq, double *dqd)
{
    return msk_passive_spring_torque(s, q, qdot, dq, dqd);
}
static double damping_fn(const void *unused, double q, double qdot, double *dq, double *dqd)
{
    (void)unused, (void)q;
    return msk_passive_damping_torque(qdot, dq, dqd);
}

/* Worst relative error of both derivatives of f over q in [lo, hi] and
 * three velocities. The qdot step is larger: tau is linear in qdot (no
 * truncation error), and beyond the limits tau reaches 1e5 N m, whose
 * rounding a 1e-6 step would divide into a 1e-5 error. */
static double worst_derivative_error(torque_fn f, const void *what, double lo, double hi)
{
    const double h = 1e-6, h_qd = 1e-3, qdots[3] = {-3.0, 0.0, 2.0};
    double worst = 0;
    for (int i = 0; i <= 60; i++) {
        double q = lo + (hi - lo) * i / 60.0;
        for (int v = 0; v < 3; v++) {
            double qd = qdots[v], dq, dqd;
            f(what, q, qd, &dq, &dqd);
            double fd_q = (f(what, q + h, qd, NULL, NULL) - f(what, q - h, qd, NULL, NULL)) / (2 * h);
            double fd_qd = (f(what, q, qd + h_qd, NULL, NULL) - f(what, q, qd - h_qd, NULL, NULL)) / (2 * h_qd);
            worst = fmax(worst, fmax(rel_error(dq, fd_q), rel_error(dqd, fd_qd)));
        }
    }
    return worst;
}

static void test_derivatives(const msk_model *g, const msk_passive_limit *limit)
{
    double worst = 0;
    const char *worst_name = "";
    for (int k = 0; k < g->ncoord; k++) {
        const msk_passive_limit *L = &limit[k];
        if (!L->line) continue;
        /* The range and 0.2 rad beyond it on both sides, where the
           exponentials are steep. */
        double e = worst_derivative_error(limit_fn, L, L->theta_lower - 0.2, L->theta_upper + 0.2);
        if (e > worst) worst = e, worst_name = MSK_NAME(g, g->coords[k].name);
    }
    msk_passive_spring springs[2] = {msk_passive_mtp_spring(MSK_GAIT_SPRINT), msk_passive_mtp_spring(MSK_GAIT_MARATHON)};
    double e_spring = fmax(worst_derivative_error(spring_fn, &springs[0], -0.5, 1.2),
                           worst_derivative_error(spring_fn, &springs[1], -0.5, 1.2));
    double e_damping = worst_derivative_error(damping_fn, NULL, -2.0, 2.0);
    printf("(c) derivatives vs central differences (h = 1e-6 rad, 1e-3 rad/s; relative to max(|d|, 1)): limit "
           "torques %.3g "
           "(worst %s), mtp springs %.3g, damping %.3g\n",
           worst, worst_name, e_spring, e_damping);
    TEST_CHECK(worst < 1e-6, "limit-torque derivative off by %.3g (relative) for %s", worst, worst_name);
    TEST_CHECK(e_spring < 1e-6 && e_damping < 1e-6, "spring %.3g / damping %.3g derivative off", e_spring, e_damping);
}

/* ---- (d) ------------------------------------------------------------------ */
static void test_bad_tables(const msk_model *g, msk_passive_limit *limit)
{
    static const char header[] = "coordinate\tk1\tk2\tk3\tk4\ttheta_lower\ttheta_upper\n";
    static const char knee[] = "knee_angle_r\t-6.09\t33.94\t11.03\t-11.33\t-2.4\t0.13\n";
    static const struct {
        const char *text, *expect;
    } cases[] = {
        {"coordinate\tk1\tk2\tk3\tk4\ttheta_lower\nknee_angle_r\t1\t1\t1\t1\t0\n", ": header: no column 'theta_upper'"},
        {"%s%s%s", ":3: second row for 'knee_angle_r' (first on line 2)"},
        {"%sknee_angle_r\t-6.09\tx\t11.03\t-11.33\t-2.4\t0.13\n", ":2: column 'k2'"},
        {"%sknee_angle_r\t-6.09\t33.94\t11.03\t-11.33\t0.13\t-2.4\n", ":2: theta_lower 0.13 is not below theta_upper -2.4"},
    };
    char path[64];
    snprintf(path, sizeof path, "/tmp/test_passive.%d.tsv", (int)getpid());
    msk_error err;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        FILE *f = fopen(path, "w");
        if (!f) {
            TEST_CHECK(0, "cannot write %s", path);
            return;
        }
        fprintf(f, cases[c].text, header, knee, knee);
        fclose(f);
        int st = msk_passive_read_limits(path, g, limit, &err);
        TEST_CHECK(st == MSK_FAIL && strstr(err.message, path) && strstr(err.message, cases[c].expect),
                   "case %zu: status %d, message '%s', expected '%s'", c, st, st ? err.message : "", cases[c].expect);
    }
    /* Another model's coordinate is ignored; the columns may come in any order. */
    FILE *f = fopen(path, "w");
    if (f) {
        fputs("theta_upper\tk1\tk2\tk3\tk4\ttheta_lower\tcoordinate\n0.13\t-6.09\t33.94\t11.03\t-11.33\t-2.4\t"
              "knee_angle_r\n1\t1\t1\t1\t1\t0\tno_such_coordinate\n",
              f);
        fclose(f);
    }
    int st = msk_passive_read_limits(path, g, limit, &err);
    TEST_CHECK(st == MSK_OK, "reordered columns, foreign coordinate: %s", st ? err.message : "");
    int rows = 0;
    for (int k = 0; k < g->ncoord && !st; k++) rows += limit[k].line > 0;
    int knee_k = msk_model_coordinate(g, "knee_angle_r");
    TEST_CHECK(!st && rows == 1 && limit[knee_k].line == 2 && limit[knee_k].theta_upper == 0.13 && limit[knee_k].k1 == -6.09,
               "reordered table: %d rows, knee line %d", rows, limit[knee_k].line);
    remove(path);
}

int main(void)
{
    msk_model *g = test_read_generic();
    char path[4096];
    test_shared_path(path, sizeof path, "reference/joint_limit_torques.tsv");
    msk_passive_limit *limit = calloc((size_t)g->ncoord, sizeof *limit);
    test_table(g, path, limit);
    test_by_hand(g, limit);
    test_derivatives(g, limit);
    test_bad_tables(g, limit);
    free(limit);
    msk_model_destroy(g);
    return test_finish("test_passive");
}
