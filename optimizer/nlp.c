/* nlp.c - NLP description, Ipopt driver, finite-difference check (nlp.h). */
#define _POSIX_C_SOURCE 200809L /* setenv, clock_gettime */
#include "nlp.h"
#include "mumps_order.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <IpStdCInterface.h>

void nlp_init(nlp *p) { memset(p, 0, sizeof *p); }

void nlp_free(nlp *p)
{
    free(p->x_lo);
    free(p->x_hi);
    free(p->x0);
    free(p->g_lo);
    free(p->g_hi);
    free(p->jac_row);
    free(p->jac_col);
    nlp_init(p);
}

static int grow(double **a, int n, msk_error *err)
{
    double *t = realloc(*a, sizeof *t * (size_t)(n ? n : 1));
    if (!t) return msk_error_set(err, "out of memory");
    *a = t;
    return MSK_OK;
}

static int grow_int(int **a, int n, msk_error *err)
{
    int *t = realloc(*a, sizeof *t * (size_t)(n ? n : 1));
    if (!t) return msk_error_set(err, "out of memory");
    *a = t;
    return MSK_OK;
}

int nlp_add_vars(nlp *p, const char *name, int n, const double *lo, const double *hi,
                 const double *x0, msk_error *err)
{
    if (p->nvar == NLP_MAX_BLOCKS || n < 0) {
        msk_error_set(err, "nlp: too many variable blocks (at %s)", name);
        return -1;
    }
    int adr = p->nx, nx = p->nx + n;
    if (grow(&p->x_lo, nx, err) || grow(&p->x_hi, nx, err) || grow(&p->x0, nx, err)) return -1;
    for (int i = 0; i < n; i++) {
        p->x_lo[adr + i] = lo ? lo[i] : -2e19;
        p->x_hi[adr + i] = hi ? hi[i] : 2e19;
        p->x0[adr + i] = x0 ? x0[i] : 0.0;
    }
    nlp_var_block *b = &p->var[p->nvar++];
    snprintf(b->name, sizeof b->name, "%s", name);
    b->n = n;
    b->adr = adr;
    p->nx = nx;
    return adr;
}

int nlp_add_cons(nlp *p, const char *name, int n, const double *lo, const double *hi, int nnz,
                 const int *rows, const int *cols, nlp_con_fn eval, nlp_jac_fn jac, void *ctx,
                 msk_error *err)
{
    if (p->ncon == NLP_MAX_BLOCKS || n < 0 || nnz < 0) {
        msk_error_set(err, "nlp: too many constraint blocks (at %s)", name);
        return -1;
    }
    for (int k = 0; k < nnz; k++)
        if (rows[k] < 0 || rows[k] >= n || cols[k] < 0 || cols[k] >= p->nx) {
            msk_error_set(err, "nlp: block %s: Jacobian entry %d (%d, %d) outside %d x %d", name, k,
                          rows[k], cols[k], n, p->nx);
            return -1;
        }
    int adr = p->ng, ng = p->ng + n, jadr = p->nnz, nz = p->nnz + nnz;
    if (grow(&p->g_lo, ng, err) || grow(&p->g_hi, ng, err) || grow_int(&p->jac_row, nz, err) ||
        grow_int(&p->jac_col, nz, err))
        return -1;
    for (int i = 0; i < n; i++) {
        p->g_lo[adr + i] = lo ? lo[i] : 0.0;
        p->g_hi[adr + i] = hi ? hi[i] : 0.0;
    }
    for (int k = 0; k < nnz; k++) {
        p->jac_row[jadr + k] = adr + rows[k];
        p->jac_col[jadr + k] = cols[k];
    }
    nlp_con_block *b = &p->con[p->ncon++];
    snprintf(b->name, sizeof b->name, "%s", name);
    b->n = n;
    b->adr = adr;
    b->nnz = nnz;
    b->jac_adr = jadr;
    b->eval = eval;
    b->jac = jac;
    b->ctx = ctx;
    p->ng = ng;
    p->nnz = nz;
    return adr;
}

void nlp_set_objective(nlp *p, nlp_obj_fn f, void *ctx)
{
    p->obj = f;
    p->obj_ctx = ctx;
}

void nlp_eval_g(const nlp *p, const double *x, double *g)
{
    for (int b = 0; b < p->ncon; b++) p->con[b].eval(p->con[b].ctx, x, g + p->con[b].adr);
}

void nlp_eval_jac(const nlp *p, const double *x, double *jac)
{
    for (int b = 0; b < p->ncon; b++) p->con[b].jac(p->con[b].ctx, x, jac + p->con[b].jac_adr);
}

/* ---- Ipopt callbacks ------------------------------------------------------ */
/* What the Ipopt callbacks see (user data). */
typedef struct solve_ctx {
    const nlp *p;
    const nlp_options *o;
    int iterations;
    double mu;                   /* at the last iteration */
} solve_ctx;

static Bool cb_f(Index n, Number *x, Bool new_x, Number *obj, UserDataPtr u)
{
    (void)n, (void)new_x;
    const nlp *p = ((const solve_ctx *)u)->p;
    *obj = p->obj ? p->obj(p->obj_ctx, x, NULL) : 0.0;
    return isfinite(*obj);
}

static Bool cb_grad_f(Index n, Number *x, Bool new_x, Number *grad, UserDataPtr u)
{
    (void)new_x;
    const nlp *p = ((const solve_ctx *)u)->p;
    if (p->obj) p->obj(p->obj_ctx, x, grad);
    else memset(grad, 0, sizeof *grad * (size_t)n);
    return TRUE;
}

static Bool cb_g(Index n, Number *x, Bool new_x, Index m, Number *g, UserDataPtr u)
{
    (void)n, (void)new_x;
    nlp_eval_g(((const solve_ctx *)u)->p, x, g);
    for (int i = 0; i < m; i++)
        if (!isfinite(g[i])) return FALSE;
    return TRUE;
}

static Bool cb_jac(Index n, Number *x, Bool new_x, Index m, Index nele, Index *irow, Index *jcol,
                   Number *values, UserDataPtr u)
{
    (void)n, (void)new_x, (void)m;
    const nlp *p = ((const solve_ctx *)u)->p;
    if (!values) {
        for (int k = 0; k < nele; k++) {
            irow[k] = p->jac_row[k];
            jcol[k] = p->jac_col[k];
        }
    } else {
        nlp_eval_jac(p, x, values);
    }
    return TRUE;
}

static Bool cb_h(Index n, Number *x, Bool new_x, Number obj_factor, Index m, Number *lambda,
                 Bool new_lambda, Index nele_hess, Index *irow, Index *jcol, Number *values,
                 UserDataPtr u)
{
    (void)n, (void)x, (void)new_x, (void)obj_factor, (void)m, (void)lambda, (void)new_lambda;
    (void)nele_hess, (void)irow, (void)jcol, (void)values, (void)u;
    return FALSE; /* limited-memory Hessian: never called */
}

static Bool cb_iter(Index alg_mod, Index iter, Number obj, Number inf_pr, Number inf_du, Number mu,
                    Number d_norm, Number reg, Number alpha_du, Number alpha_pr, Index ls, UserDataPtr u)
{
    (void)alg_mod, (void)d_norm, (void)reg, (void)alpha_du, (void)alpha_pr, (void)ls;
    solve_ctx *c = u;
    c->iterations = iter;
    c->mu = mu;
    if (c->o->iterate && !c->o->iterate(c->o->iterate_user, iter, obj, inf_pr, inf_du)) return FALSE;
    return TRUE;
}

/* "name=value,..." as Ipopt options: integers, numbers, else strings. */
static void add_option_list(IpoptProblem ip, const char *list)
{
    if (!list) return;
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *sv = NULL, *t = strtok_r(buf, ",", &sv); t; t = strtok_r(NULL, ",", &sv)) {
        char *eq = strchr(t, '=');
        if (!eq) continue;
        *eq = 0;
        char *end;
        long iv = strtol(eq + 1, &end, 10);
        if (!*end) AddIpoptIntOption(ip, t, (int)iv);
        else {
            double dv = strtod(eq + 1, &end);
            if (!*end) AddIpoptNumOption(ip, t, dv);
            else AddIpoptStrOption(ip, t, eq + 1);
        }
    }
}

/* A start from a saved iterate (x only): Ipopt's least-squares constraint
   multipliers as always, bound multipliers mu / slack at barrier parameter
   mu (a fresh start's unit multipliers and mu 0.1 throw a converged point
   far off), and variables and slacks at least 1e-9 inside their bounds:
   Ipopt 3.11.9's mu-based initialisation dereferences multipliers that do
   not exist yet where a slack is below its safe minimum (a segfault in
   CalculateSafeSlack, seen from an iterate with bounds active). */
static void warm_options(IpoptProblem ip, double mu)
{
    AddIpoptNumOption(ip, "mu_init", mu);
    AddIpoptStrOption(ip, "bound_mult_init_method", "mu-based");
    AddIpoptNumOption(ip, "bound_push", 1e-9);
    AddIpoptNumOption(ip, "bound_frac", 1e-9);
    AddIpoptNumOption(ip, "slack_bound_push", 1e-9);
    AddIpoptNumOption(ip, "slack_bound_frac", 1e-9);
}

/* A continued solve: x0 and the given multipliers kept as they are (Ipopt
   pushes them 1e-3 into their bounds by default), barrier parameter mu. */
static void warm_dual_options(IpoptProblem ip, double mu)
{
    AddIpoptStrOption(ip, "warm_start_init_point", "yes");
    AddIpoptNumOption(ip, "mu_init", mu);
    AddIpoptNumOption(ip, "warm_start_bound_push", 1e-9);
    AddIpoptNumOption(ip, "warm_start_bound_frac", 1e-9);
    AddIpoptNumOption(ip, "warm_start_slack_bound_push", 1e-9);
    AddIpoptNumOption(ip, "warm_start_slack_bound_frac", 1e-9);
    AddIpoptNumOption(ip, "warm_start_mult_bound_push", 1e-12);
}

int nlp_solve(const nlp *p, const nlp_options *o, double *x, nlp_result *r, msk_error *err)
{
    nlp_options def = {0};
    if (!o) o = &def;
    IpoptProblem ip = CreateIpoptProblem(p->nx, p->x_lo, p->x_hi, p->ng, p->g_lo, p->g_hi, p->nnz, 0, 0,
                                         cb_f, cb_g, cb_grad_f, cb_jac, cb_h);
    if (!ip) return msk_error_set(err, "nlp: Ipopt refused the problem (%d variables, %d constraints)", p->nx, p->ng);
    AddIpoptStrOption(ip, "hessian_approximation", "limited-memory");
    AddIpoptStrOption(ip, "linear_solver", "mumps");
    AddIpoptStrOption(ip, "mu_strategy", "adaptive");
    /* SR1 rather than BFGS updates by default: on the capacity problem (flat
     * directions where a muscle's moment arm or f_L vanishes) BFGS needed up
     * to 3000 iterations at some poses, SR1 at most ~30 (all converged). */
    AddIpoptStrOption(ip, "limited_memory_update_type", o->bfgs ? "bfgs" : "sr1");
    AddIpoptStrOption(ip, "sb", "yes");
    AddIpoptIntOption(ip, "print_level", o->print_level);
    AddIpoptIntOption(ip, "max_iter", o->max_iter > 0 ? o->max_iter : 3000);
    AddIpoptNumOption(ip, "tol", o->tol > 0 ? o->tol : 1e-8);
    if (o->constr_viol_tol > 0) AddIpoptNumOption(ip, "constr_viol_tol", o->constr_viol_tol);
    add_option_list(ip, o->ipopt_options);
    if (o->warm_mu > 0) warm_options(ip, o->warm_mu);
    if (o->duals && o->warm_duals) warm_dual_options(ip, o->duals->mu);
    add_option_list(ip, getenv("MSK_IPOPT_OPTIONS"));
    SetIntermediateCallback(ip, cb_iter);
    memcpy(x, p->x0, sizeof *x * (size_t)p->nx);
    double *g = malloc(sizeof *g * (size_t)(p->ng ? p->ng : 1));
    if (!g) {
        FreeIpoptProblem(ip);
        return msk_error_set(err, "out of memory");
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    solve_ctx ctx = {p, o, 0, 0.0};
    double obj = 0;
    /* MUMPS orders the KKT matrix with Scotch, which Debian's build runs on
       threads: two identical solves got orderings round-off apart and parted
       after about ten iterations. One Scotch thread makes each solve the
       same bytes (the ordering is done once per solve: no time lost). */
    setenv("SCOTCH_PTHREAD_NUMBER", "1", 1);
    mumps_order_set_seeds(o->ordering_seeds);
    nlp_duals *d = o->duals;
    int status = IpoptSolve(ip, x, g, &obj, d ? d->g : NULL, d ? d->x_lo : NULL, d ? d->x_hi : NULL, (UserDataPtr)&ctx);
    if (d) d->mu = ctx.mu;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    free(g);
    FreeIpoptProblem(ip);
    r->status = status;
    r->iterations = ctx.iterations;
    r->objective = obj;
    mumps_order_last(&r->ordering_seed, &r->ordering_flops);
    r->seconds = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    return MSK_OK;
}

/* ---- finite-difference check ------------------------------------------------ */
static const char *block_of(const nlp *p, int row)
{
    for (int b = 0; b < p->ncon; b++)
        if (row >= p->con[b].adr && row < p->con[b].adr + p->con[b].n) return p->con[b].name;
    return "?";
}

double nlp_check_jacobian(const nlp *p, const double *x, double tol, FILE *report)
{
    int nx = p->nx, ng = p->ng;
    double *xx = malloc(sizeof *xx * (size_t)(nx + 1));
    double *gp = malloc(sizeof *gp * (size_t)(ng + 1)), *gm = malloc(sizeof *gm * (size_t)(ng + 1));
    double *dense = calloc((size_t)(ng ? ng : 1) * (size_t)(nx ? nx : 1), sizeof *dense);
    double *jac = malloc(sizeof *jac * (size_t)(p->nnz + 1));
    double *grad = calloc((size_t)nx + 1, sizeof *grad);
    double worst = 0;
    if (!xx || !gp || !gm || !dense || !jac || !grad) {
        worst = INFINITY;
        goto done;
    }
    nlp_eval_jac(p, x, jac);
    for (int k = 0; k < p->nnz; k++) dense[(size_t)p->jac_row[k] * nx + p->jac_col[k]] += jac[k];
    if (p->obj) p->obj(p->obj_ctx, x, grad);
    memcpy(xx, x, sizeof *xx * (size_t)nx);
    for (int j = 0; j < nx; j++) {
        double h = 1e-6 * (1 + fabs(x[j]));
        xx[j] = x[j] + h;
        nlp_eval_g(p, xx, gp);
        double fp = p->obj ? p->obj(p->obj_ctx, xx, NULL) : 0;
        xx[j] = x[j] - h;
        nlp_eval_g(p, xx, gm);
        double fm = p->obj ? p->obj(p->obj_ctx, xx, NULL) : 0;
        xx[j] = x[j];
        for (int i = 0; i < ng; i++) {
            double num = (gp[i] - gm[i]) / (2 * h), ana = dense[(size_t)i * nx + j];
            double e = fabs(num - ana) / fmax(1.0, fabs(ana));
            if (!(e <= worst)) worst = e;
            if (report && !(e <= tol))
                fprintf(report, "%s row %d col %d analytic %.10g numeric %.10g\n", block_of(p, i), i, j, ana, num);
        }
        double num = (fp - fm) / (2 * h);
        double e = fabs(num - grad[j]) / fmax(1.0, fabs(grad[j]));
        if (!(e <= worst)) worst = e;
        if (report && !(e <= tol))
            fprintf(report, "objective col %d analytic %.10g numeric %.10g\n", j, grad[j], num);
    }
done:
    free(xx);
    free(gp);
    free(gm);
    free(dense);
    free(jac);
    free(grad);
    return worst;
}
