/* test_predict_stall.c - phase 1's stopping rules (optimizer/predict_stall.h)
 * on made-up iteration histories: each rule fires where it should and
 * not where the solve is still getting somewhere. */
#include <math.h>

#include "check.h"
#include "predict_stall.h"

/* The first iteration (0-based) at which a history stops phase 1, or -1
   within n iterations; *why gets the reason. */
static int first_stop(int n, double (*objective)(int), double (*inf_pr)(int), predict_stall_reason *why)
{
    predict_stall s = {0};
    for (int k = 0; k < n; k++)
        if ((*why = predict_stall_update(&s, objective(k), inf_pr(k))) != PREDICT_GOING_ON) return k;
    return -1;
}

static double falling(int k) { return -5.0 - 1e-3 * k; }           /* a new best every iteration */
static double flat_after_50(int k) { return k < 50 ? -k : -50.0; }  /* stalls from iteration 50 */
static double feasible(int k) { (void)k; return 1e-4; }
/* sim6's phase 1: inf_pr between 0.5 and 5, never lower */
static double oscillating(int k) { return k % 2 ? 5.0 : 0.5; }
/* the same, still closing: a new lowest value in every window */
static double oscillating_closing(int k) { return oscillating(k) * pow(0.999, k); }
/* infeasible and falling below STALL_INF_PR at iteration 150 */
static double reaching_feasible(int k) { return k < 150 ? 1.0 : 1e-3; }

int main(void)
{
    predict_stall_reason why;
    /* the objective rule: a flat feasible objective stops phase 1 once both
       windows are full of it, a feasible creep never */
    int k = first_stop(1000, flat_after_50, feasible, &why);
    CHECK(k == 50 + STALL_WINDOW + 1 && why == PREDICT_OBJECTIVE_STALLED);
    CHECK(first_stop(1000, falling, feasible, &why) == -1);
    /* ... and not while the constraints are open */
    CHECK(first_stop(STALL_INF_RING - 1, flat_after_50, oscillating, &why) == -1);
    /* the constraint rule: infeasible with no new lowest inf_pr over two
       windows stops phase 1 as soon as both are full */
    k = first_stop(1000, falling, oscillating, &why);
    CHECK(k == STALL_INF_RING - 1 && why == PREDICT_CONSTRAINTS_STALLED);
    /* not while inf_pr still reaches new lows, nor once it is feasible */
    CHECK(first_stop(1000, falling, oscillating_closing, &why) == -1);
    CHECK(first_stop(1000, falling, reaching_feasible, &why) == -1);
    return check_report("test_predict_stall");
}
