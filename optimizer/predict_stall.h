/* predict_stall.h - when phase 1 (MUMPS's pivot tolerance 1e-3) has done
 * what it can and phase 2 (1e-6) should go on (predict_run.c, README). */
#ifndef PREDICT_STALL_H
#define PREDICT_STALL_H

/* The objective has stalled: over the last STALL_WINDOW + 1 iterations it
 * spread by less than STALL_SPREAD of its size (at least 1), with the
 * constraints within STALL_INF_PR, and its lowest value there is no lower
 * than over the STALL_WINDOW + 1 before. The last condition tells the
 * sprint's oscillation at 1e-3 (no new best from iteration ~380 to 807)
 * from the marathon's slow creep (a new best in every window, and
 * Solve_Succeeded at 1e-3 after 995 iterations, where phase 2 from the
 * creep's iteration 634 crept more slowly and at 1.5x the cost per
 * iteration). Chosen on the logs of nine whole or partial solves (README):
 * the sprint's fires at iteration 380, no marathon's fires. */
#define STALL_WINDOW 30
#define STALL_SPREAD 3e-4
#define STALL_INF_PR 1e-2
#define STALL_RING (2 * (STALL_WINDOW + 1))

/* The constraints have stopped closing: inf_pr at or above STALL_INF_PR
 * over the last 2 STALL_INF_WINDOW iterations, and its lowest over the last
 * STALL_INF_WINDOW no lower than over the STALL_INF_WINDOW before. The
 * 1e-3 factorisations can leave a sprint oscillating infeasible (sim6 of
 * 2026-12-18: inf_pr between 0.07 and 9 from iteration 600 to 1069, where
 * phase 2 reached 6e-7 in 17 iterations). On the 38 phase runs of Table 1's
 * logs it fires only in sim6's two (iterations 272 and 630). */
#define STALL_INF_WINDOW 100
#define STALL_INF_RING (2 * STALL_INF_WINDOW)

typedef enum { PREDICT_GOING_ON = 0, PREDICT_OBJECTIVE_STALLED, PREDICT_CONSTRAINTS_STALLED } predict_stall_reason;

typedef struct predict_stall {
    double objective[STALL_RING]; /* rings of the last iterations' values */
    double inf_pr[STALL_INF_RING];
    int n;                        /* iterations seen */
} predict_stall;

/* Adds one iteration's objective and constraint violation; says whether
 * phase 1 should stop there, and why. */
predict_stall_reason predict_stall_update(predict_stall *s, double objective, double inf_pr);

#endif
