/* predict_kkt.c - where a solve's first-order optimality error sits: the
 * gradient of the Lagrangian, grad f + J^T y - z_lo + z_hi, per variable of
 * the predictive problem at x with Ipopt's multipliers (predict_run.h,
 * --kkt-report; `value` is physical (SI), x and its bounds the NLP's scaled
 * values, the derivatives w.r.t. x; `node` is the node of a state, the
 * collocation node of a slack, the interval of a control). Ipopt reports
 * only the largest entry (scaled) per iteration; naming the variables that
 * carry it says which part of the problem keeps a solve from meeting its
 * tolerance. */
#include <math.h>
#include <stdlib.h>

#include "msk/io.h"
#include "predict_internal.h"
#include "predict_run.h"

/* The variable groups of the layout, and what their components are. */
enum { G_TF, G_Q, G_QDOT, G_A, G_FT, G_ARM, G_QDDOT, G_DFT, G_RESERVE, G_FACTOR, G_VOLUME, G_ADOT, G_EARM, NGROUP };
static const char *const group_names[NGROUP] = {"tf",  "q",       "qdot",   "a",      "fT",   "a_arm", "qddot",
                                                "dfT", "reserve", "factor", "volume", "adot", "e_arm"};
enum { NAME_NONE, NAME_COORD, NAME_MUSCLE, NAME_ARM };
static const int group_naming[NGROUP] = {NAME_NONE,  NAME_COORD, NAME_COORD, NAME_MUSCLE, NAME_MUSCLE,
                                         NAME_ARM,   NAME_COORD, NAME_MUSCLE, NAME_NONE,  NAME_NONE,
                                         NAME_NONE,  NAME_MUSCLE, NAME_ARM};

/* The group of offset `off` in a node's or slack's block, whose groups
 * start at start[] (ascending, one past the last at the end). */
static int group_at(int off, const int *groups, const int *start, int *index)
{
    int k = 0;
    while (off >= start[k + 1]) k++;
    *index = off - start[k];
    return groups[k];
}

/* Group, node (states), collocation node (slacks) or interval (controls),
 * and index within the group of NLP variable j. */
static int variable_group(const predict_layout *L, int j, int *where, int *index)
{
    *where = *index = 0;
    if (j == L->tf) return G_TF;
    int off;
    if (j < L->slack0) {
        *where = (j - L->state0) / L->nstate;
        off = (j - L->state0) % L->nstate;
        static const int groups[] = {G_Q, G_QDOT, G_A, G_FT, G_ARM};
        const int start[] = {L->s_q, L->s_qd, L->s_a, L->s_ft, L->s_arm, L->nstate};
        return group_at(off, groups, start, index);
    }
    if (j < L->ctrl0) {
        *where = 1 + (j - L->slack0) / L->nslack;
        off = (j - L->slack0) % L->nslack;
        static const int groups[] = {G_QDDOT, G_DFT, G_RESERVE, G_FACTOR, G_VOLUME};
        const int start[] = {L->c_qdd, L->c_dft, L->c_res, L->c_s, L->c_v, L->nslack};
        return group_at(off, groups, start, index);
    }
    *where = (j - L->ctrl0) / L->nctrl;
    off = (j - L->ctrl0) % L->nctrl;
    *index = off - (off < L->u_earm ? L->u_adot : L->u_earm);
    return off < L->u_earm ? G_ADOT : G_EARM;
}

/* The coordinate or muscle name of a group's component, or "#index". */
static void component_name(const predict_problem *p, int group, int index, char *buf, size_t n)
{
    const msk_model *m = p->model;
    switch (group_naming[group]) {
    case NAME_COORD: snprintf(buf, n, "%s", MSK_NAME(m, m->coords[index].name)); break;
    case NAME_MUSCLE: snprintf(buf, n, "%s", MSK_NAME(m, m->muscles[index].name)); break;
    case NAME_ARM: snprintf(buf, n, "%s", MSK_NAME(m, m->coords[p->arm_coord[index]].name)); break;
    default: snprintf(buf, n, "#%d", index);
    }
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
    double worst[NGROUP];
    int worst_at[NGROUP];
    for (int k = 0; k < NGROUP; k++) worst[k] = -1.0, worst_at[k] = -1;
    if (a) {
        fprintf(f, "variable\tgroup\tnode\tcomponent\tvalue\tx\tlower\tupper\tgrad_f\tJT_y\tz_lower\tz_upper\tresidual\n");
        for (int j = 0; j < np->nx; j++) {
            if (np->x_lo[j] == np->x_hi[j]) continue; /* fixed: Ipopt drops it */
            int where, index, group = variable_group(&p->L, j, &where, &index);
            double r = grad[j] + jty[j] - d->x_lo[j] + d->x_hi[j];
            if (fabs(r) > worst[group]) worst[group] = fabs(r), worst_at[group] = j;
            char name[64];
            component_name(p, group, index, name, sizeof name);
            fprintf(f, "%d\t%s\t%d\t%s\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\n", j,
                    group_names[group], where, name, x[j] * p->scale[j], x[j], np->x_lo[j], np->x_hi[j], grad[j],
                    jty[j], d->x_lo[j], d->x_hi[j], r);
        }
        status = msk_atomic_commit(a, err);
    }
    for (int k = 0; status == MSK_OK && k < NGROUP; k++) {
        if (worst_at[k] < 0) continue;
        int where, index;
        char name[64];
        variable_group(&p->L, worst_at[k], &where, &index);
        component_name(p, k, index, name, sizeof name);
        fprintf(stderr, "optimizer predict: KKT residual, %-8s largest %.3e at node %d %s\n", group_names[k], worst[k],
                where, name);
    }
    free(grad), free(jty), free(jac);
    return status;
}
