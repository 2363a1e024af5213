/* msk/ode.h - a small CVODES (SUNDIALS 6) integrator for stiff systems
 * y' = f(t, y): BDF, Newton iterations with a direct linear solver (dense,
 * or banded for block-diagonal muscle states), scalar tolerances, a maximal
 * step, an optional user Jacobian, output at the times the caller asks for,
 * and the solver's counters. One object per integration, explicit
 * create / destroy, as SUNDIALS' own; no SUNDIALS type appears here, so
 * callers need neither its headers nor its libraries (core links it).
 *
 * Use:
 *   msk_ode_options o;  msk_ode_options_default(&o);  o.t_stop = t1; ...
 *   msk_ode *ode = msk_ode_create(n, t0, y0, rhs, user, &o, err);
 *   for each output time t: msk_ode_advance(ode, t, &t_reached, err),
 *                           then read msk_ode_state(ode)
 *   msk_ode_get_stats(ode, &st);  msk_ode_destroy(ode); */
#ifndef MSK_ODE_H
#define MSK_ODE_H

#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct msk_ode msk_ode;
/* The Jacobian being assembled (opaque; see msk_ode_matrix_set). */
typedef struct msk_ode_matrix msk_ode_matrix;

/* ydot = f(t, y). Returns 0; > 0 for a recoverable failure (something not
 * finite: CVODES retries with a smaller step); < 0 to stop the integration. */
typedef int (*msk_ode_rhs_fn)(double t, const double *y, double *ydot, void *user);

/* df/dy at (t, y), fy = f(t, y): J is zero on entry, set its non-zero
 * entries with msk_ode_matrix_set (inside the band for MSK_ODE_BAND).
 * Returns as msk_ode_rhs_fn. */
typedef int (*msk_ode_jacobian_fn)(double t, const double *y, const double *fy, msk_ode_matrix *J,
                                   void *user);

typedef enum msk_ode_linear_solver {
    MSK_ODE_DENSE = 0,  /* n x n dense LU                                       */
    MSK_ODE_BAND = 1    /* banded LU, half-bandwidths lower / upper             */
} msk_ode_linear_solver;

typedef struct msk_ode_options {
    msk_ode_linear_solver linear_solver;
    int lower, upper;               /* MSK_ODE_BAND: half-bandwidths            */
    double rtol, atol;              /* relative, absolute tolerance             */
    double max_step;                /* > 0: largest step; else CVODES' (none)   */
    long max_steps;                 /* steps allowed per msk_ode_advance        */
    double t_stop;                  /* > t0: never step beyond it (the inputs
                                       may end there); else no stop time       */
    msk_ode_jacobian_fn jacobian;   /* NULL: CVODES' difference quotients       */
} msk_ode_options;

/* Dense, rtol 1e-6, atol 1e-8, no step limit, 1,000,000 steps, no stop
 * time, difference-quotient Jacobian. */
void msk_ode_options_default(msk_ode_options *o);

/* Counters of the integration so far; rhs includes the right-hand sides
 * the difference-quotient Jacobian evaluates. */
typedef struct msk_ode_stats {
    long steps, rhs, jac, lin_setups, err_fails, conv_fails;
} msk_ode_stats;

/* An integrator of n states from y0 at t0 (y0 is copied). rhs and jacobian
 * get `user`. NULL with err set ("CVODES set-up failed: ...") on failure. */
msk_ode *msk_ode_create(int n, double t0, const double *y0, msk_ode_rhs_fn rhs, void *user,
                        const msk_ode_options *o, msk_error *err);
void msk_ode_destroy(msk_ode *ode);

/* Integrates to t_out (CVODES' normal mode: the state interpolated at t_out).
 * On failure MSK_FAIL with "CVODES failed at t = T s: CV_FLAG: message" in
 * err; *t_reached (may be NULL) is where the solver got to either way. */
int msk_ode_advance(msk_ode *ode, double t_out, double *t_reached, msk_error *err);

/* The current state (n values), valid until the next msk_ode_advance or
 * msk_ode_destroy. */
const double *msk_ode_state(const msk_ode *ode);

void msk_ode_get_stats(const msk_ode *ode, msk_ode_stats *st);

/* J(row, col) = value. */
void msk_ode_matrix_set(msk_ode_matrix *J, int row, int col, double value);

#ifdef __cplusplus
}
#endif
#endif
