/* nlp.h - a small description of a nonlinear program for Ipopt, built to grow
 * (the capacity problem now, the predictive simulations later).
 *
 *   minimise f(x) subject to x_lo <= x <= x_hi, g_lo <= g(x) <= g_hi.
 *
 * x is a concatenation of named variable blocks, g of named constraint
 * blocks. Each constraint block declares its sparse Jacobian structure once,
 * as (row within the block, global column) pairs, and gives callbacks for its
 * values and for the Jacobian values in that order. The objective gives f and
 * the dense gradient. The Ipopt driver (C interface, MUMPS, limited-memory
 * Hessian) and a central-difference check of every derivative work on any
 * such description. */
#ifndef MSK_OPTIMIZER_NLP_H
#define MSK_OPTIMIZER_NLP_H

#include <stdio.h>

#include "msk/error.h"

#define NLP_MAX_BLOCKS 32
#define NLP_NAME_MAX 48

/* g: the block's n values; jac: its nnz Jacobian values in declared order. */
typedef void (*nlp_con_fn)(void *ctx, const double *x, double *g);
typedef void (*nlp_jac_fn)(void *ctx, const double *x, double *jac);
/* f and, when grad is non-NULL, the dense gradient (nx entries). */
typedef double (*nlp_obj_fn)(void *ctx, const double *x, double *grad);

typedef struct nlp_var_block {
    char name[NLP_NAME_MAX];
    int n, adr;                  /* x[adr .. adr + n)                       */
} nlp_var_block;

typedef struct nlp_con_block {
    char name[NLP_NAME_MAX];
    int n, adr;                  /* g[adr .. adr + n)                       */
    int nnz, jac_adr;            /* Jacobian values [jac_adr .. + nnz)      */
    nlp_con_fn eval;
    nlp_jac_fn jac;
    void *ctx;
} nlp_con_block;

typedef struct nlp {
    int nx, ng, nnz;
    double *x_lo, *x_hi, *x0;    /* nx                                      */
    double *g_lo, *g_hi;         /* ng                                      */
    int *jac_row, *jac_col;      /* nnz, global rows and columns            */
    int nvar, ncon;
    nlp_var_block var[NLP_MAX_BLOCKS];
    nlp_con_block con[NLP_MAX_BLOCKS];
    nlp_obj_fn obj;
    void *obj_ctx;
} nlp;

/* Called after every Ipopt iteration; returning 0 stops the solve
 * (User_Requested_Stop). */
typedef int (*nlp_iter_fn)(void *user, int iter, double obj, double inf_pr, double inf_du);

/* Ipopt's multipliers (constraints g: ng; lower and upper variable bounds:
 * nx each; caller's arrays) and its barrier parameter mu. */
typedef struct nlp_duals {
    double *g, *x_lo, *x_hi;
    double mu;
} nlp_duals;

typedef struct nlp_options {
    double tol;                  /* Ipopt tol (default 1e-8 when 0)         */
    double constr_viol_tol;      /* 0: Ipopt's default                      */
    int max_iter;                /* 0: 3000                                 */
    int print_level;             /* Ipopt print_level (0 silent)            */
    int bfgs;                    /* limited-memory BFGS instead of SR1      */
    /* more Ipopt options, "name=value,..." (as MSK_IPOPT_OPTIONS, which is
       applied after them); NULL: none */
    const char *ipopt_options;
    nlp_iter_fn iterate;         /* NULL: none                              */
    void *iterate_user;
    /* > 0: x0 is a saved iterate (only x: Ipopt 3.11 reports no multipliers
       during a solve); Ipopt starts at barrier parameter warm_mu with bound
       multipliers warm_mu / slack instead of a fresh start's mu 0.1 and
       unit multipliers (nlp.c warm_options) */
    double warm_mu;
    /* non-NULL: gets the multipliers and the last barrier parameter at the
       end of the solve (also when the iteration callback stopped it); with
       warm_duals, they are also the start: Ipopt's warm start from x0 and
       them at barrier parameter duals->mu (a solve continued, e.g. with
       other linear-solver options) */
    nlp_duals *duals;
    int warm_duals;
    /* > 1: MUMPS's Scotch ordering is the best of this many seeds by
       estimated flops (mumps_order.h); 0 or 1: seed 1 */
    int ordering_seeds;
} nlp_options;

typedef struct nlp_result {
    int status;                  /* Ipopt's ApplicationReturnStatus         */
    int iterations;
    double objective;
    double seconds;
    int ordering_seed;           /* the Scotch seed MUMPS's ordering used   */
    double ordering_flops;       /* MUMPS's estimated flops per factorisation */
} nlp_result;

void nlp_init(nlp *p);
void nlp_free(nlp *p);

/* Adds n variables with bounds and start (arrays of n; NULL lo/hi mean
 * unbounded, NULL x0 means 0). Returns the block's first index, -1 on error. */
int nlp_add_vars(nlp *p, const char *name, int n, const double *lo, const double *hi,
                 const double *x0, msk_error *err);

/* Adds n constraints with bounds (NULL: equality g = 0) and the Jacobian
 * structure rows[k] (0..n-1 within the block), cols[k] (global variable
 * index), k < nnz. Returns the block's first constraint index, -1 on error. */
int nlp_add_cons(nlp *p, const char *name, int n, const double *lo, const double *hi, int nnz,
                 const int *rows, const int *cols, nlp_con_fn eval, nlp_jac_fn jac, void *ctx,
                 msk_error *err);

void nlp_set_objective(nlp *p, nlp_obj_fn f, void *ctx);

/* All constraints (ng) and all Jacobian values (nnz) at x. */
void nlp_eval_g(const nlp *p, const double *x, double *g);
void nlp_eval_jac(const nlp *p, const double *x, double *jac);

/* Solves from p->x0 with Ipopt (MUMPS, limited-memory SR1 Hessian, adaptive
 * mu; the environment's MSK_IPOPT_OPTIONS="name=value,..." adds or overrides
 * Ipopt options, for experiments); x receives the solution (nx). Returns
 * MSK_OK when Ipopt ran (whatever its status, in r->status), MSK_FAIL when
 * it could not be set up. */
int nlp_solve(const nlp *p, const nlp_options *o, double *x, nlp_result *r, msk_error *err);

/* Compares the analytic Jacobian (declared nonzeros, and zero elsewhere) and
 * objective gradient at x with central differences (step h (1 + |x_j|),
 * h = 1e-6). Returns the largest error, relative to max(1, |value|); prints
 * every entry above tol as "block row col analytic numeric" to report (may be
 * NULL). */
double nlp_check_jacobian(const nlp *p, const double *x, double tol, FILE *report);

#endif
