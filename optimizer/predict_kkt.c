/* predict_kkt.c - where a solve's first-order optimality error sits: the
 * gradient of the Lagrangian, grad f + J^T y - z_lo + z_hi, per variable of
 * the predictive problem at x with Ipopt's multipliers (predict_run.h,
 * --kkt-report; `value` is physical (SI), x and its bounds the NLP's
 * scaled values, the derivatives w.r.t. x). Ipopt reports only the largest entry (scaled) per iteration;
 * naming the variables that carry it says which part of the problem keeps a
 * solve from meeting its tolerance. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/io.h"
#include "predict_internal.h"
#include "predict_run.h"

/* Group, node (or interval) and component of NLP variable j. */
static void variable_name(const predict_problem *p, int j, const char **group, int *where, const char **comp,
                          int *index)
{
    const predict_layout *L = &p->L;
    const msk_model *m = p->model;
    *where = 0;
    *index = 0;
    *comp = "";
    if (j == L->tf) {
        *group = "tf";
        return;
    }
    int off;
    if (j < L->slack0) {
        *where = (j - L->state0) / L->nstate;
        off = (j - L->state0) % L->nstate;
        if (off < L->s_qd) *group = "q", *index = off - L->s_q;
        else if (off < L->s_a) *group = "qdot", *index = off - L->s_qd;
        else if (off < L->s_ft) *group = "a", *index = off - L->s_a;
        else if (off < L->s_arm) *group = "fT", *index = off - L->s_ft;
        else *group = "a_arm", *index = off - L->s_arm;
    } else if (j < L->ctrl0) {
        *where = 1 + (j - L->slack0) / L->nslack;
        off = (j - L->slack0) % L->nslack;
        if (off < L->c_dft) *group = "qddot", *index = off - L->c_qdd;
        else if (off < L->c_res) *group = "dfT", *index = off - L->c_dft;
        else if (off < L->c_s) *group = "reserve", *index = off - L->c_res;
        else if (off < L->c_v) *group = "factor", *index = off - L->c_s;
        else *group = "volume", *index = off - L->c_v;
    } else {
        *where = (j - L->ctrl0) / L->nctrl;
        off = (j - L->ctrl0) % L->nctrl;
        if (off < L->u_earm) *group = "adot", *index = off - L->u_adot;
        else *group = "e_arm", *index = off - L->u_earm;
    }
    const char *g = *group;
    if (!strcmp(g, "q") || !strcmp(g, "qdot") || !strcmp(g, "qddot"))
        *comp = MSK_NAME(m, m->coords[*index].name);
    else if (!strcmp(g, "a") || !strcmp(g, "fT") || !strcmp(g, "dfT") || !strcmp(g, "adot"))
        *comp = MSK_NAME(m, m->muscles[*index].name);
    else if (!strcmp(g, "a_arm") || !strcmp(g, "e_arm"))
        *comp = MSK_NAME(m, m->coords[p->arm_coord[*index]].name);
}

/* Largest |residual| per group, for the summary. */
#define KKT_GROUPS 16
typedef struct group_max {
    const char *group;
    double worst;
    int at;
} group_max;

static void note_group(group_max *gm, int *ng, const char *group, double r, int j)
{
    int k = 0;
    while (k < *ng && strcmp(gm[k].group, group)) k++;
    if (k == *ng) {
        if (*ng == KKT_GROUPS) return;
        gm[(*ng)++] = (group_max){group, -1.0, -1};
    }
    if (fabs(r) > gm[k].worst) gm[k].worst = fabs(r), gm[k].at = j;
}

int predict_kkt_report(predict_problem *p, const double *x, const nlp_duals *d, const char *path, msk_error *err)
{
    nlp *np = &p->nlp;
    double *grad = calloc((size_t)np->nx, sizeof(double)), *jty = calloc((size_t)np->nx, sizeof(double));
    double *jac = malloc(sizeof(double) * (size_t)(np->nnz + 1));
    if (!grad || !jty || !jac) {
        free(grad), free(jty), free(jac);
        return msk_error_set(err, "out of memory");
    }
    np->obj(np->obj_ctx, x, grad);
    nlp_eval_jac(np, x, jac);
    for (int k = 0; k < np->nnz; k++) jty[np->jac_col[k]] += jac[k] * d->g[np->jac_row[k]];
    FILE *f;
    msk_atomic_file *a = msk_atomic_open(path, &f, err);
    int status = a ? MSK_OK : MSK_FAIL;
    group_max gm[KKT_GROUPS];
    int ng = 0;
    if (a) {
        fprintf(f, "variable\tgroup\tnode\tcomponent\tvalue\tx\tlower\tupper\tgrad_f\tJT_y\tz_lower\tz_upper\tresidual\n");
        for (int j = 0; j < np->nx; j++) {
            if (np->x_lo[j] == np->x_hi[j]) continue; /* fixed: Ipopt drops it */
            const char *group, *comp;
            int where, index;
            variable_name(p, j, &group, &where, &comp, &index);
            double r = grad[j] + jty[j] - d->x_lo[j] + d->x_hi[j];
            note_group(gm, &ng, group, r, j);
            char name[64];
            if (comp[0]) snprintf(name, sizeof name, "%s", comp);
            else snprintf(name, sizeof name, "#%d", index);
            fprintf(f, "%d\t%s\t%d\t%s\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\n", j, group, where,
                    name, x[j] * p->scale[j], x[j], np->x_lo[j], np->x_hi[j], grad[j], jty[j], d->x_lo[j], d->x_hi[j], r);
        }
        status = msk_atomic_commit(a, err);
    }
    for (int k = 0; status == MSK_OK && k < ng; k++) {
        const char *group, *comp;
        int where, index;
        variable_name(p, gm[k].at, &group, &where, &comp, &index);
        fprintf(stderr, "optimizer predict: KKT residual, %-8s largest %.3e at node %d %s\n", gm[k].group, gm[k].worst,
                where, comp);
    }
    free(grad), free(jty), free(jac);
    return status;
}
