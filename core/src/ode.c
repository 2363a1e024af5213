/* ode.c - the CVODES integrator of msk/ode.h (SUNDIALS 6.4: context, serial
 * N_Vector, BDF, Newton, dense or banded direct linear solver). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "msk/ode.h"

struct msk_ode_matrix {
    SUNMatrix A;
    int band;
};

struct msk_ode {
    int n;
    SUNContext ctx;
    N_Vector y;                  /* the state CVODES integrates in place    */
    msk_ode_matrix J;
    SUNLinearSolver LS;
    void *mem;                   /* CVODES                                  */
    msk_ode_rhs_fn rhs;
    msk_ode_jacobian_fn jacobian;
    void *user;
    char message[512];           /* CVODES' last message, for errors        */
};

void msk_ode_options_default(msk_ode_options *o)
{
    memset(o, 0, sizeof *o);
    o->linear_solver = MSK_ODE_DENSE;
    o->rtol = 1e-6;
    o->atol = 1e-8;
    o->max_steps = 1000000;
}

/* ---- CVODES callbacks: unwrap the vectors for the user's functions ------- */
static int rhs_trampoline(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    msk_ode *ode = data;
    return ode->rhs((double)t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), ode->user);
}

static int jacobian_trampoline(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix A, void *data, N_Vector tmp1,
                               N_Vector tmp2, N_Vector tmp3)
{
    (void)tmp1, (void)tmp2, (void)tmp3;
    msk_ode *ode = data;
    ode->J.A = A;
    SUNMatZero(A);
    return ode->jacobian((double)t, N_VGetArrayPointer(y), N_VGetArrayPointer(fy), &ode->J, ode->user);
}

static void error_handler(int code, const char *module, const char *function, char *msg, void *data)
{
    msk_ode *ode = data;
    snprintf(ode->message, sizeof ode->message, "%s %s (%d): %s", module, function, code, msg);
}

void msk_ode_matrix_set(msk_ode_matrix *J, int row, int col, double value)
{
    if (J->band) SM_ELEMENT_B(J->A, row, col) = value;
    else SM_ELEMENT_D(J->A, row, col) = value;
}

/* ---- set-up ------------------------------------------------------------------ */
/* Matrix and linear solver of the kind o asks for. */
static int create_linear_solver(msk_ode *ode, const msk_ode_options *o)
{
    ode->J.band = o->linear_solver == MSK_ODE_BAND;
    if (ode->J.band) {
        ode->J.A = SUNBandMatrix(ode->n, o->upper, o->lower, ode->ctx);
        ode->LS = ode->J.A ? SUNLinSol_Band(ode->y, ode->J.A, ode->ctx) : NULL;
    } else {
        ode->J.A = SUNDenseMatrix(ode->n, ode->n, ode->ctx);
        ode->LS = ode->J.A ? SUNLinSol_Dense(ode->y, ode->J.A, ode->ctx) : NULL;
    }
    return ode->LS ? MSK_OK : MSK_FAIL;
}

/* Every CVODES option; nonzero when one is refused. */
static int configure(msk_ode *ode, double t0, const msk_ode_options *o)
{
    void *mem = ode->mem;
    return CVodeSetErrHandlerFn(mem, error_handler, ode) || CVodeInit(mem, rhs_trampoline, t0, ode->y) ||
           CVodeSetUserData(mem, ode) || CVodeSStolerances(mem, o->rtol, o->atol) ||
           CVodeSetLinearSolver(mem, ode->LS, ode->J.A) ||
           (o->jacobian && CVodeSetJacFn(mem, jacobian_trampoline)) ||
           CVodeSetMaxNumSteps(mem, o->max_steps) || (o->max_step > 0 && CVodeSetMaxStep(mem, o->max_step)) ||
           (o->t_stop > t0 && CVodeSetStopTime(mem, o->t_stop));
}

msk_ode *msk_ode_create(int n, double t0, const double *y0, msk_ode_rhs_fn rhs, void *user,
                        const msk_ode_options *o, msk_error *err)
{
    if (n < 1 || !rhs) {
        msk_error_set(err, "CVODES set-up failed: %d states%s", n, rhs ? "" : ", no right-hand side");
        return NULL;
    }
    msk_ode *ode = calloc(1, sizeof *ode);
    if (!ode) {
        msk_error_set(err, "CVODES set-up failed: out of memory");
        return NULL;
    }
    ode->n = n;
    ode->rhs = rhs;
    ode->jacobian = o->jacobian;
    ode->user = user;
    if (SUNContext_Create(NULL, &ode->ctx) || !(ode->y = N_VNew_Serial(n, ode->ctx))) {
        msk_error_set(err, "CVODES set-up failed: SUNDIALS context or vector of %d states", n);
        msk_ode_destroy(ode);
        return NULL;
    }
    memcpy(N_VGetArrayPointer(ode->y), y0, sizeof *y0 * (size_t)n);
    ode->mem = CVodeCreate(CV_BDF, ode->ctx);
    if (!ode->mem || create_linear_solver(ode, o) || configure(ode, t0, o)) {
        msk_error_set(err, "CVODES set-up failed%s%s", ode->message[0] ? ": " : "", ode->message);
        msk_ode_destroy(ode);
        return NULL;
    }
    return ode;
}

void msk_ode_destroy(msk_ode *ode)
{
    if (!ode) return;
    if (ode->mem) CVodeFree(&ode->mem);
    if (ode->LS) SUNLinSolFree(ode->LS);
    if (ode->J.A) SUNMatDestroy(ode->J.A);
    if (ode->y) N_VDestroy(ode->y);
    if (ode->ctx) SUNContext_Free(&ode->ctx);
    free(ode);
}

/* ---- integration -------------------------------------------------------------- */
int msk_ode_advance(msk_ode *ode, double t_out, double *t_reached, msk_error *err)
{
    sunrealtype t = 0;
    int flag = CVode(ode->mem, t_out, ode->y, &t, CV_NORMAL);
    if (t_reached) *t_reached = (double)t;
    if (flag >= 0) return MSK_OK;
    char *name = CVodeGetReturnFlagName(flag);
    msk_error_set(err, "CVODES failed at t = %.6g s: %s%s%s", (double)t, name ? name : "?",
                  ode->message[0] ? ": " : "", ode->message);
    free(name);
    return MSK_FAIL;
}

const double *msk_ode_state(const msk_ode *ode)
{
    return N_VGetArrayPointer(ode->y);
}

void msk_ode_get_stats(const msk_ode *ode, msk_ode_stats *st)
{
    void *mem = ode->mem;
    long v;
    CVodeGetNumSteps(mem, &v), st->steps = v;
    CVodeGetNumRhsEvals(mem, &v), st->rhs = v;
    if (CVodeGetNumLinRhsEvals(mem, &v) == CV_SUCCESS) st->rhs += v;
    CVodeGetNumJacEvals(mem, &v), st->jac = v;
    CVodeGetNumLinSolvSetups(mem, &v), st->lin_setups = v;
    CVodeGetNumErrTestFails(mem, &v), st->err_fails = v;
    CVodeGetNumNonlinSolvConvFails(mem, &v), st->conv_fails = v;
}
