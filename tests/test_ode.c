/* test_ode.c - the CVODES wrapper (msk/ode.h) on a stiff linear system with a
 * closed-form solution: NB blocks of the muscles' shape (lower-triangular
 * 2 x 2, y0' = -a y0, y1' = b y0 - c y1, c up to 1e4 1/s):
 * (a) dense with difference quotients, banded with the analytic Jacobian
 *     and banded with difference quotients all meet the exact solution at
 *     the output times; the user Jacobian is called and counted;
 * (b) the stop time: f is never evaluated beyond it; max_step bounds the
 *     step count from below;
 * (c) two identical runs agree bit for bit;
 * (d) a right-hand side that fails for good gives a one-line error naming
 *     the time and CVODES' flag; bad sizes are refused at creation. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "msk/ode.h"
#include "test_util.h"

#define NB 3
#define N (2 * NB)

typedef struct blocks {
    double a[NB], b[NB], c[NB];
    double t_max;            /* largest t f was evaluated at              */
    double fail_after;       /* f returns -1 beyond this time (0: never)  */
    int jacobians;           /* calls of the analytic Jacobian            */
} blocks;

static int rhs(double t, const double *y, double *ydot, void *user)
{
    blocks *B = user;
    if (t > B->t_max) B->t_max = t;
    if (B->fail_after > 0 && t > B->fail_after) return -1;
    for (int i = 0; i < NB; i++) {
        ydot[2 * i] = -B->a[i] * y[2 * i];
        ydot[2 * i + 1] = B->b[i] * y[2 * i] - B->c[i] * y[2 * i + 1];
    }
    return 0;
}

static int jacobian(double t, const double *y, const double *fy, msk_ode_matrix *J, void *user)
{
    (void)t, (void)y, (void)fy;
    blocks *B = user;
    B->jacobians++;
    for (int i = 0; i < NB; i++) {
        msk_ode_matrix_set(J, 2 * i, 2 * i, -B->a[i]);
        msk_ode_matrix_set(J, 2 * i + 1, 2 * i, B->b[i]);
        msk_ode_matrix_set(J, 2 * i + 1, 2 * i + 1, -B->c[i]);
    }
    return 0;
}

static const double Y0[N] = {1.0, 0.5, 2.0, -1.0, 0.3, 0.0};

/* y(t) in closed form. */
static void exact(const blocks *B, double t, double *y)
{
    for (int i = 0; i < NB; i++) {
        double a = B->a[i], b = B->b[i], c = B->c[i], u0 = Y0[2 * i], v0 = Y0[2 * i + 1];
        y[2 * i] = u0 * exp(-a * t);
        y[2 * i + 1] = v0 * exp(-c * t) + b * u0 * (exp(-a * t) - exp(-c * t)) / (c - a);
    }
}

static blocks make_blocks(void)
{
    blocks B = {{2.0, 50.0, 1.0}, {3.0, -20.0, 100.0}, {1e4, 5.0, 300.0}, 0, 0, 0};
    return B;
}

/* Integrates over [0, 1] with outputs every 0.1 s; the largest error
 * relative to max(|y|, 1e-3) (NAN on failure), the stats and the final
 * state. */
static double run(blocks *B, const msk_ode_options *o, msk_ode_stats *st, double *y_end)
{
    msk_error err;
    msk_ode *ode = msk_ode_create(N, 0.0, Y0, rhs, B, o, &err);
    TEST_CHECK(ode, "create: %s", ode ? "" : err.message);
    if (!ode) return NAN;
    double worst = 0;
    for (int k = 1; k <= 10; k++) {
        double t = 0.1 * k, y[N];
        if (msk_ode_advance(ode, t, NULL, &err)) {
            TEST_CHECK(0, "advance to %g: %s", t, err.message);
            worst = NAN;
            break;
        }
        exact(B, t, y);
        const double *s = msk_ode_state(ode);
        for (int i = 0; i < N; i++) worst = fmax(worst, fabs(s[i] - y[i]) / fmax(fabs(y[i]), 1e-3));
        if (k == 10 && y_end) memcpy(y_end, s, sizeof y);
    }
    msk_ode_get_stats(ode, st);
    msk_ode_destroy(ode);
    return worst;
}

static void test_solvers(void)
{
    msk_ode_options o;
    msk_ode_options_default(&o);
    o.rtol = 1e-9;
    o.atol = 1e-12;
    const char *names[3] = {"dense, difference quotients", "band, analytic Jacobian", "band, difference quotients"};
    for (int s = 0; s < 3; s++) {
        o.linear_solver = s ? MSK_ODE_BAND : MSK_ODE_DENSE;
        o.lower = o.upper = s ? 1 : 0;
        o.jacobian = s == 1 ? jacobian : NULL;
        blocks B = make_blocks();
        msk_ode_stats st;
        double e = run(&B, &o, &st, NULL);
        printf("(a) %-28s: worst relative error %.3g, %ld steps, %ld rhs, %ld Jacobians (%d analytic)\n", names[s], e,
               st.steps, st.rhs, st.jac, B.jacobians);
        TEST_CHECK(e < 1e-5, "%s: error %.3g", names[s], e);
        TEST_CHECK(st.steps > 10 && st.jac > 0 && st.lin_setups > 0, "%s: stats %ld steps, %ld Jacobians", names[s],
                   st.steps, st.jac);
        TEST_CHECK((s == 1) == (B.jacobians > 0) && (s != 1 || B.jacobians == st.jac),
                   "%s: %d analytic Jacobians, %ld counted", names[s], B.jacobians, st.jac);
    }
}

static void test_stop_and_step(void)
{
    msk_ode_options o;
    msk_ode_options_default(&o);
    o.t_stop = 0.55;
    blocks B = make_blocks();
    msk_error err;
    msk_ode *ode = msk_ode_create(N, 0.0, Y0, rhs, &B, &o, &err);
    TEST_CHECK(ode, "create: %s", ode ? "" : err.message);
    if (!ode) return;
    double reached = 0;
    TEST_CHECK(msk_ode_advance(ode, 0.5, &reached, &err) == MSK_OK && reached == 0.5, "advance to 0.5: %g", reached);
    TEST_CHECK(msk_ode_advance(ode, 0.55, &reached, &err) == MSK_OK && reached == 0.55, "advance to 0.55: %g", reached);
    printf("(b) stop time 0.55 s: f evaluated up to t = %.17g\n", B.t_max);
    TEST_CHECK(B.t_max <= 0.55, "f evaluated at %.17g, beyond the stop time", B.t_max);
    msk_ode_destroy(ode);

    msk_ode_options_default(&o);
    o.max_step = 1e-2;
    msk_ode_stats st;
    B = make_blocks();
    run(&B, &o, &st, NULL);
    TEST_CHECK(st.steps >= 100, "max step 1e-2 over 1 s: only %ld steps", st.steps);
}

static void test_repeatable(void)
{
    msk_ode_options o;
    msk_ode_options_default(&o);
    o.linear_solver = MSK_ODE_BAND;
    o.lower = o.upper = 1;
    o.jacobian = jacobian;
    double y1[N], y2[N];
    msk_ode_stats s1, s2;
    blocks B1 = make_blocks(), B2 = make_blocks();
    run(&B1, &o, &s1, y1);
    run(&B2, &o, &s2, y2);
    TEST_CHECK(memcmp(y1, y2, sizeof y1) == 0 && s1.steps == s2.steps && s1.rhs == s2.rhs, "two runs differ");
}

static void test_failures_reported(void)
{
    msk_ode_options o;
    msk_ode_options_default(&o);
    blocks B = make_blocks();
    B.fail_after = 0.3;
    msk_error err;
    msk_ode *ode = msk_ode_create(N, 0.0, Y0, rhs, &B, &o, &err);
    TEST_CHECK(ode, "create: %s", ode ? "" : err.message);
    if (!ode) return;
    double reached = -1;
    int st = msk_ode_advance(ode, 1.0, &reached, &err);
    printf("(d) failing right-hand side: %s\n", st ? err.message : "(no error)");
    TEST_CHECK(st == MSK_FAIL && strstr(err.message, "CVODES failed at t = ") && strstr(err.message, "CV_RHSFUNC_FAIL"),
               "failure message: %s", st ? err.message : "none");
    TEST_CHECK(reached > 0 && reached <= 0.3 + 1e-9, "failure reached t = %g", reached);
    msk_ode_destroy(ode);
    TEST_CHECK(!msk_ode_create(0, 0.0, Y0, rhs, &B, &o, &err) && strstr(err.message, "CVODES set-up failed: 0 states"),
               "0 states: %s", err.message);
    o.rtol = -1;
    TEST_CHECK(!msk_ode_create(N, 0.0, Y0, rhs, &B, &o, &err) && strstr(err.message, "CVODES set-up failed"),
               "negative rtol accepted");
    printf("(d) negative rtol: %s\n", err.message);
    msk_ode_destroy(NULL);
}

int main(void)
{
    test_solvers();
    test_stop_and_step();
    test_repeatable();
    test_failures_reported();
    return test_finish("test_ode");
}
