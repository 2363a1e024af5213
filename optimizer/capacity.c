/* capacity.c - the joint torque capacity problem (capacity.h). */
#include "capacity.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/sha256.h"
#include "msk/weights.h"

const cap_dof cap_dofs[] = {
    {"hip_flexion_r", "flexion", "extension"},
    {"knee_angle_r", "extension", "flexion"},
    {"ankle_angle_r", "dorsiflexion", "plantarflexion"},
};
const int cap_ndof = (int)(sizeof cap_dofs / sizeof cap_dofs[0]);

/* ---- networks ------------------------------------------------------------ */
int cap_networks_load(cap_networks *n, const msk_model *g, const char *model_path, const char *dir,
                      msk_error *err)
{
    memset(n, 0, sizeof *n);
    char path[4096];
    snprintf(path, sizeof path, "%s/vetted.json", dir);
    vetted v;
    if (vetted_read(path, &v, err)) return MSK_FAIL;
    if (model_path && v.model_sha256[0]) {
        char sha[65];
        if (msk_sha256_file(model_path, sha, err)) {
            vetted_free(&v);
            return MSK_FAIL;
        }
        if (strcmp(sha, v.model_sha256) != 0) {
            msk_error_set(err, "%s: vetted for another model (model_sha256 %.12s..., %s has %.12s...)", path,
                          v.model_sha256, model_path, sha);
            vetted_free(&v);
            return MSK_FAIL;
        }
    }
    n->nmuscle = g->nmuscle;
    n->net = calloc((size_t)g->nmuscle, sizeof *n->net);
    n->source = calloc((size_t)g->nmuscle, sizeof *n->source);
    n->reason = calloc((size_t)g->nmuscle, sizeof *n->reason);
    n->meta = calloc((size_t)g->nmuscle, sizeof *n->meta);
    n->nextrapolated = calloc(1, sizeof *n->nextrapolated);
    if (!n->net || !n->source || !n->reason || !n->meta || !n->nextrapolated) {
        vetted_free(&v);
        cap_networks_free(n);
        return msk_error_set(err, "out of memory");
    }
    int source[MSK_MLP_MAX_IN * 4];
    for (int i = 0; i < g->nmuscle; i++) {
        const char *name = MSK_NAME(g, g->muscles[i].name);
        const vetted_entry *e = vetted_find(&v, name);
        if (!e) {
            const vetted_entry *f = vetted_find_failed(&v, name);
            snprintf(n->reason[i], sizeof n->reason[i], "%s", f ? "failed the validator's audit" : "not in vetted.json");
            continue;
        }
        if (strchr(e->file, '/')) {
            msk_error_set(err, "%s: muscle %s: file '%s' is not in the weights directory", path, name, e->file);
            goto fail;
        }
        char file[4400], sha[65];
        snprintf(file, sizeof file, "%s/%s", dir, e->file);
        if (msk_sha256_file(file, sha, err)) goto fail;
        if (strcmp(sha, e->sha256) != 0) {
            msk_error_set(err, "muscle %s: refusing altered weights: %s has SHA-256 %.16s..., vetted.json lists %.16s...",
                          name, file, sha, e->sha256);
            goto fail;
        }
        msk_weights_meta *meta = malloc(sizeof *meta);
        if (!meta) {
            msk_error_set(err, "out of memory");
            goto fail;
        }
        n->meta[i] = meta;
        n->net[i] = msk_weights_load(file, meta, err);
        if (!n->net[i]) goto fail;
        int nin = n->net[i]->nin;
        int same = msk_weights_match(g, i, meta, source) && nin == meta->nin;
        if (!same) {
            msk_error_set(err, "muscle %s: %s: the network's inputs differ from the muscle's bodies and coordinates",
                          name, file);
            goto fail;
        }
        n->source[i] = malloc(sizeof *n->source[i] * (size_t)nin);
        if (!n->source[i]) {
            msk_error_set(err, "out of memory");
            goto fail;
        }
        memcpy(n->source[i], source, sizeof *source * (size_t)nin);
    }
    vetted_free(&v);
    return MSK_OK;
fail:
    vetted_free(&v);
    cap_networks_free(n);
    return MSK_FAIL;
}

void cap_networks_free(cap_networks *n)
{
    for (int i = 0; i < n->nmuscle; i++) {
        if (n->net) msk_mlp_destroy(n->net[i]);
        if (n->source) free(n->source[i]);
        if (n->meta) free(n->meta[i]);
    }
    free(n->net);
    free(n->source);
    free(n->meta);
    free(n->nextrapolated);
    free(n->reason);
    memset(n, 0, sizeof *n);
}

int cap_network_inputs(const cap_networks *n, int i, const double *f, const double *q, double *x, const char *what,
                       msk_error *err)
{
    msk_weights_gather(n->source[i], n->net[i]->nin, f, q, x);
    int worst;
    if (!msk_weights_outside(n->meta[i], x, &worst, NULL)) return MSK_OK;
    if (n->allow_extrapolation) {
        ++*n->nextrapolated;
        return MSK_OK;
    }
    char text[512];
    msk_weights_describe_input(n->meta[i], worst, x[worst], text, sizeof text);
    return msk_error_set(err, "%s: muscle %s: %s, where its network was not trained (--allow-extrapolation uses it "
                              "anyway)", what, n->meta[i]->muscle, text);
}

/* ---- the problem ------------------------------------------------------------ */
int cap_crossing(const msk_model *g, int c, int *out, int max)
{
    int n = 0;
    for (int i = 0; i < g->nmuscle; i++) {
        const msk_muscle *mu = &g->muscles[i];
        for (int k = 0; k < mu->ncoord; k++)
            if (g->muscle_coords[mu->coord_adr + k] == c) {
                if (n < max) out[n] = i;
                n++;
                break;
            }
    }
    return n;
}

int cap_pose_geometry(const msk_model *g, const cap_networks *n, const cap_model *cm, const double *q, int c,
                      const int *mus, int nmus, int use_net, double *l_mt, double *R, msk_error *err)
{
    msk_data *d = NULL;
    if (!use_net) {
        if (!(d = msk_data_create(cm->scaled))) return msk_error_set(err, "out of memory");
        memcpy(d->q, q, sizeof *q * (size_t)g->ncoord);
        msk_kinematics(cm->scaled, d);
    }
    int status = MSK_OK;
    for (int j = 0; j < nmus; j++) {
        int i = mus[j];
        if (!use_net) {
            l_mt[j] = msk_path_length(cm->scaled, d, i, 1, &c, &R[j]);
            continue;
        }
        if (!n || !n->net[i]) {
            status = msk_error_set(err, "muscle %s has no vetted network", MSK_NAME(g, g->muscles[i].name));
            break;
        }
        double x[MSK_MLP_MAX_IN], r[MSK_MLP_MAX_IN];
        if ((status = cap_network_inputs(n, i, cm->factors, q, x, cm->name, err))) break;
        l_mt[j] = msk_mlp_geometry(n->net[i], x, r, NULL, NULL, NULL);
        const msk_muscle *mu = &g->muscles[i];
        for (int k = 0; k < mu->ncoord; k++)
            if (g->muscle_coords[mu->coord_adr + k] == c) R[j] = r[k];
    }
    msk_data_destroy(d);
    return status;
}

int cap_problem_setup(cap_problem *cp, const msk_model *g, const cap_networks *n, const cap_model *cm,
                      int c, double value, double sign, int use_net, msk_error *err)
{
    memset(cp, 0, sizeof *cp);
    cp->n = cap_crossing(g, c, cp->muscle, CAP_MAX_MUSCLES);
    if (cp->n > CAP_MAX_MUSCLES) return msk_error_set(err, "more than %d muscles cross %s", CAP_MAX_MUSCLES, MSK_NAME(g, g->coords[c].name));
    cp->sign = sign;
    cp->fv0 = msk_muscle_fv(0.0, NULL);
    double *q = calloc((size_t)g->ncoord, sizeof *q);
    if (!q) return msk_error_set(err, "out of memory");
    q[c] = value;
    int status = cap_pose_geometry(g, n, cm, q, c, cp->muscle, cp->n, use_net, cp->l_mt, cp->R, err);
    for (int j = 0; j < cp->n && !status; j++) cp->p[j] = (use_net ? cm->p_net : cm->p_ref)[cp->muscle[j]];
    free(q);
    return status;
}

static void eq_eval(void *ctx, const double *x, double *g)
{
    const cap_problem *cp = ctx;
    for (int j = 0; j < cp->n; j++) {
        double a = x[cp->a_adr + j], ft = x[cp->ft_adr + j], lm, dlm, ca, dca;
        msk_muscle_fiber_length_d(&cp->p[j], ft, cp->l_mt[j], &lm, &dlm, &ca, &dca);
        g[j] = ft - ca * (a * msk_muscle_active_fl(lm, NULL) * cp->fv0 + msk_muscle_passive_fl(lm, NULL));
    }
}

static void eq_jac(void *ctx, const double *x, double *jac)
{
    const cap_problem *cp = ctx;
    for (int j = 0; j < cp->n; j++) {
        double a = x[cp->a_adr + j], ft = x[cp->ft_adr + j], lm, dlm, ca, dca, dfl, dpe;
        msk_muscle_fiber_length_d(&cp->p[j], ft, cp->l_mt[j], &lm, &dlm, &ca, &dca);
        double fl = msk_muscle_active_fl(lm, &dfl), pe = msk_muscle_passive_fl(lm, &dpe);
        double inner = a * fl * cp->fv0 + pe;
        jac[2 * j] = -ca * fl * cp->fv0;                                       /* d/da  */
        jac[2 * j + 1] = 1 - dca * inner - ca * (a * dfl * cp->fv0 + dpe) * dlm; /* d/dft */
    }
}

static double objective(void *ctx, const double *x, double *grad)
{
    const cap_problem *cp = ctx;
    /* scaled by 1/100 N m: Ipopt's tolerances then act on ~1-10 */
    double f = 0;
    for (int j = 0; j < cp->n; j++) {
        double w = -cp->sign * cp->R[j] * cp->p[j].f_iso * 1e-2;
        f += w * x[cp->ft_adr + j];
        if (grad) {
            grad[cp->a_adr + j] = 0;
            grad[cp->ft_adr + j] = w;
        }
    }
    return f;
}

int cap_problem_nlp(cap_problem *cp, nlp *p, msk_error *err)
{
    int n = cp->n;
    double *buf = malloc(sizeof *buf * (size_t)(5 * n + 1));
    free(cp->rows);
    free(cp->cols);
    cp->rows = malloc(sizeof *cp->rows * (size_t)(2 * n + 1));
    cp->cols = malloc(sizeof *cp->cols * (size_t)(2 * n + 1));
    if (!buf || !cp->rows || !cp->cols) {
        free(buf);
        return msk_error_set(err, "out of memory");
    }
    double *lo = buf, *hi = buf + n, *a0 = buf + 2 * n, *f0 = buf + 3 * n, *flo = buf + 4 * n;
    for (int j = 0; j < n; j++) {
        lo[j] = 0;
        hi[j] = 1;
        a0[j] = 0.5;
        f0[j] = msk_muscle_static_equilibrium(&cp->p[j], 0.5, cp->l_mt[j], NULL);
        flo[j] = msk_muscle_tendon_fl(0.9, cp->p[j].kT, NULL);
        hi[j] = 1;
    }
    nlp_init(p);
    cp->a_adr = nlp_add_vars(p, "activation", n, lo, hi, a0, err);
    for (int j = 0; j < n; j++) hi[j] = MSK_MUSCLE_MAX_FORCE;
    cp->ft_adr = nlp_add_vars(p, "tendon_force", n, flo, hi, f0, err);
    free(buf);
    if (cp->a_adr < 0 || cp->ft_adr < 0) return MSK_FAIL;
    for (int j = 0; j < n; j++) {
        cp->rows[2 * j] = cp->rows[2 * j + 1] = j;
        cp->cols[2 * j] = cp->a_adr + j;
        cp->cols[2 * j + 1] = cp->ft_adr + j;
    }
    if (nlp_add_cons(p, "static_equilibrium", n, NULL, NULL, 2 * n, cp->rows, cp->cols, eq_eval, eq_jac, cp, err) < 0)
        return MSK_FAIL;
    nlp_set_objective(p, objective, cp);
    return MSK_OK;
}

void cap_problem_free(cap_problem *cp)
{
    free(cp->rows);
    free(cp->cols);
    cp->rows = cp->cols = NULL;
}

double cap_moment(const cap_problem *cp, const double *x)
{
    double m = 0;
    for (int j = 0; j < cp->n; j++) m += cp->R[j] * cp->p[j].f_iso * x[cp->ft_adr + j];
    return cp->sign * m;
}

double cap_oracle(const cap_problem *cp, double *a, double *ft)
{
    double m = 0;
    for (int j = 0; j < cp->n; j++) {
        double aj = cp->sign * cp->R[j] > 0 ? 1.0 : 0.0;
        double f = msk_muscle_static_equilibrium(&cp->p[j], aj, cp->l_mt[j], NULL);
        if (a) a[j] = aj;
        if (ft) ft[j] = f;
        m += cp->R[j] * cp->p[j].f_iso * f;
    }
    return cp->sign * m;
}

int cap_solve(cap_problem *cp, const nlp_options *o, double *capacity, nlp_result *r, msk_error *err)
{
    nlp p;
    if (cap_problem_nlp(cp, &p, err)) {
        nlp_free(&p);
        return MSK_FAIL;
    }
    double *x = malloc(sizeof *x * (size_t)(p.nx + 1));
    int status = x ? nlp_solve(&p, o, x, r, err) : msk_error_set(err, "out of memory");
    if (!status) *capacity = cap_moment(cp, x);
    free(x);
    nlp_free(&p);
    return status;
}
