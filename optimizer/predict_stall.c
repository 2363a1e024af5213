/* predict_stall.c - phase 1's stopping rules (predict_stall.h). */
#include <math.h>

#include "predict_stall.h"

/* lowest and highest of the n values of a ring of size `ring` that ended
   `back` iterations before the newest (the newest is at n_seen - 1) */
static void ring_range(const double *v, int ring, int n_seen, int back, int n, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int k = 0; k < n; k++) {
        double x = v[(n_seen - 1 - back - k) % ring];
        *lo = fmin(*lo, x);
        *hi = fmax(*hi, x);
    }
}

static int objective_stalled(const predict_stall *s, double objective, double inf_pr)
{
    if (s->n < STALL_RING || !(inf_pr < STALL_INF_PR)) return 0;
    double lo, hi, lo_before, hi_before;
    ring_range(s->objective, STALL_RING, s->n, 0, STALL_WINDOW + 1, &lo, &hi);
    ring_range(s->objective, STALL_RING, s->n, STALL_WINDOW + 1, STALL_WINDOW + 1, &lo_before, &hi_before);
    return hi - lo < STALL_SPREAD * fmax(1.0, fabs(objective)) && lo >= lo_before;
}

static int constraints_stalled(const predict_stall *s)
{
    if (s->n < STALL_INF_RING) return 0;
    double lo, hi, lo_before, hi_before;
    ring_range(s->inf_pr, STALL_INF_RING, s->n, 0, STALL_INF_WINDOW, &lo, &hi);
    ring_range(s->inf_pr, STALL_INF_RING, s->n, STALL_INF_WINDOW, STALL_INF_WINDOW, &lo_before, &hi_before);
    return fmin(lo, lo_before) >= STALL_INF_PR && lo >= lo_before;
}

predict_stall_reason predict_stall_update(predict_stall *s, double objective, double inf_pr)
{
    s->objective[s->n % STALL_RING] = objective;
    s->inf_pr[s->n % STALL_INF_RING] = inf_pr;
    s->n++;
    if (objective_stalled(s, objective, inf_pr)) return PREDICT_OBJECTIVE_STALLED;
    if (constraints_stalled(s)) return PREDICT_CONSTRAINTS_STALLED;
    return PREDICT_GOING_ON;
}
