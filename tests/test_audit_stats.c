/* test_audit_stats.c - the validator's error statistics on constructed
 * error vectors with known answers: RMSE, max, p95, p99 (nearest rank
 * below), share under 1 mm, and samples near a switch counted apart. */
#include <math.h>
#include <stdlib.h>

#include "audit.h"
#include "check.h"

#define N 200

static int close_to(double got, double want) { return fabs(got - want) <= 1e-6 * fmax(1.0, fabs(want)); }

int main(void)
{
    float e[N], work[N];
    unsigned char flag[N] = {0};
    /* |e_i| = 0.02 mm * (i + 1), i < 100, with alternating signs; the next 100
       samples are near a switch and carry 10 mm each. */
    for (int i = 0; i < 100; i++) e[i] = (float)((i % 2 ? -1 : 1) * 0.02e-3 * (i + 1));
    for (int i = 100; i < N; i++) {
        e[i] = 10e-3f;
        flag[i] = 1;
    }
    audit_stats st;
    audit_statistics(e, flag, N, work, &st);
    double sum2 = 0;
    for (int i = 1; i <= 100; i++) sum2 += (0.02e-3 * i) * (0.02e-3 * i);
    CHECK(st.n == 100);
    CHECK(close_to(st.rmse, sqrt(sum2 / 100))); /* 1.1604 mm */
    CHECK(close_to(st.max, 2.0e-3));
    /* sorted |e|: 0.02 (i + 1) mm; p95 at index floor(0.95 * 99) = 94, p99 at 98 */
    CHECK(close_to(st.p95, 0.02e-3 * 95));
    CHECK(close_to(st.p99, 0.02e-3 * 99));
    CHECK(close_to(st.share_under_1mm, 0.49)); /* 0.02 .. 0.98 mm */
    CHECK(st.n_switch == 100);
    CHECK(close_to(st.rmse_switch, 10e-3) && close_to(st.max_switch, 10e-3));

    /* No flags: the switch samples count with the rest. */
    unsigned char none[N] = {0};
    audit_statistics(e, none, N, work, &st);
    CHECK(st.n == N && st.n_switch == 0);
    CHECK(close_to(st.rmse, sqrt((sum2 + 100 * 1e-4) / N)));
    CHECK(close_to(st.max, 10e-3) && close_to(st.p95, 10e-3));
    CHECK(close_to(st.share_under_1mm, 0.245));

    /* All flagged: no ordinary samples, zero statistics. */
    unsigned char all[N];
    for (int i = 0; i < N; i++) all[i] = 1;
    audit_statistics(e, all, N, work, &st);
    CHECK(st.n == 0 && st.rmse == 0 && st.p99 == 0 && st.n_switch == N);
    return check_report("test_audit_stats");
}
