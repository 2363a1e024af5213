/* capacity_cmd.c - `optimizer capacity` (capacity_cmd.h). */
#include "capacity_cmd.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "capacity.h"
#include "msk/osim.h"
#include "msk/plan.h"
#include "msk/plot.h"
#include "msk/scale.h"

#define PI 3.14159265358979323846
#define MAX_MODELS 12
#define MAX_DOFS 8

enum { PROTOCOL_DEFAULT, PROTOCOL_PAPER, NPROTOCOL };
static const char *const protocol_names[NPROTOCOL] = {"default", "paper"};

typedef struct row {
    int model, protocol, dof, dir, pose;
    double angle, net, ref, oracle;
    int status, iterations, ref_status, ref_iterations, outside;
    double seconds;
} row;

typedef struct solve_stats {
    long nsolve;
    int nfail;
    double worst_oracle, seconds;
    long outside;
} solve_stats;

typedef struct run {
    const capacity_command_args *a;
    msk_model *g;
    cap_networks nets;
    msk_plan plan;
    int have_plan, nmodel;
    cap_model models[MAX_MODELS];
    double *sigma;
    int p0, p1;                         /* protocols p0 <= p < p1          */
    FILE *out;                          /* the summary lines               */
    int dof_ok[NPROTOCOL][MAX_DOFS], dof_coord[NPROTOCOL][MAX_DOFS];
    row *rows;
    size_t nrow;
    solve_stats stats[NPROTOCOL];
} run;

/* ---- the protocols' degrees of freedom ------------------------------------- */
static int ndof(int protocol) { return protocol == PROTOCOL_PAPER ? cap_paper_ndof : cap_ndof; }
static const char *dof_coord(int protocol, int k)
{
    return protocol == PROTOCOL_PAPER ? cap_paper_dofs[k].coord : cap_dofs[k].coord;
}
static const char *dof_direction(int protocol, int k, int dir)
{
    if (protocol == PROTOCOL_PAPER) return dir == 0 ? cap_paper_dofs[k].positive : cap_paper_dofs[k].negative;
    return dir == 0 ? cap_dofs[k].positive : cap_dofs[k].negative;
}

/* ---- files --------------------------------------------------------------------- */
static int mkdir_p(const char *path, msk_error *err)
{
    char buf[4096];
    if (strlen(path) >= sizeof buf) return msk_error_set(err, "%s: path too long", path);
    strcpy(buf, path);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            if (mkdir(buf, 0777) && errno != EEXIST) return msk_error_set(err, "%s: cannot create: %s", buf, strerror(errno));
            *p = '/';
        }
    if (mkdir(buf, 0777) && errno != EEXIST) return msk_error_set(err, "%s: cannot create: %s", buf, strerror(errno));
    return MSK_OK;
}

static FILE *open_out(const run *r, const char *name, char *path, size_t size, msk_error *err)
{
    snprintf(path, size, "%s/%s", r->a->out, name);
    FILE *f = fopen(path, "w");
    if (!f) msk_error_set(err, "%s: cannot write", path);
    return f;
}

static int close_out(FILE *f, const char *path, msk_error *err)
{
    return fclose(f) ? msk_error_set(err, "%s: cannot write", path) : MSK_OK;
}

/* "dir/sprint_optimised_segments.tsv" -> "sprint_optimised_segments". */
static void stem(const char *path, char *out, size_t size)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(out, size, "%s", b);
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = '\0';
}

/* ---- inputs and models ------------------------------------------------------------ */
static int load_inputs(run *r, msk_error *err)
{
    const capacity_command_args *a = r->a;
    if (!(r->g = msk_osim_read(a->model, err))) return MSK_FAIL;
    msk_model *g = r->g;
    r->sigma = malloc(sizeof *r->sigma * (size_t)g->nmuscle);
    unsigned char *defaulted = malloc((size_t)g->nmuscle + 1);
    if (!r->sigma || !defaulted) {
        free(defaulted);
        return msk_error_set(err, "out of memory");
    }
    if (msk_muscle_read_parameters(a->muscle_parameters, g, r->sigma, NULL, defaulted, err)) {
        free(defaulted);
        return MSK_FAIL;
    }
    char note[2048];
    if (msk_muscle_defaults_note(g, defaulted, a->muscle_parameters, note, sizeof note))
        fprintf(stderr, "optimizer capacity: warning: %s\n", note);
    free(defaulted);
    if (cap_networks_load(&r->nets, g, a->model, a->weights, err)) return MSK_FAIL;
    r->nets.allow_extrapolation = a->allow_extrapolation;
    if (msk_plan_load(&r->plan, NULL, g, err)) return MSK_FAIL;
    r->have_plan = 1;
    return MSK_OK;
}

static int add_model(run *r, const char *name, const double *factors, const double *c_m, msk_error *err)
{
    if (r->nmodel == MAX_MODELS) return msk_error_set(err, "more than %d models", MAX_MODELS);
    if (cap_model_build(&r->models[r->nmodel], r->g, &r->nets, name, factors, c_m, r->sigma, err)) return MSK_FAIL;
    r->nmodel++;
    return MSK_OK;
}

/* The paper's: uniform 0.85 / 1.15 (pelvis and up, ground kept), the sprint-
 * and marathon-optimised segments of $MSK_SHARED/reference/paper-models. */
static int add_paper_bodies(run *r, double *factors, msk_error *err)
{
    const msk_model *g = r->g;
    static const double uniform[2] = {0.85, 1.15};
    for (int u = 0; u < 2; u++) {
        for (int i = 0; i < 3 * g->nbody; i++) factors[i] = i < 3 ? 1.0 : uniform[u];
        char name[64];
        snprintf(name, sizeof name, "uniform_%.2f", uniform[u]);
        if (add_model(r, name, factors, NULL, err)) return MSK_FAIL;
    }
    static const char *const files[2] = {"sprint_optimised_segments", "marathon_optimised_segments"};
    for (int k = 0; k < 2; k++) {
        char file[4096];
        snprintf(file, sizeof file, "%s/reference/paper-models/%s.tsv", r->a->shared, files[k]);
        if (msk_scale_read_tsv(g, file, factors, err) ||
            add_model(r, k ? "marathon_optimised" : "sprint_optimised", factors, NULL, err))
            return MSK_FAIL;
    }
    return MSK_OK;
}

/* generic first (the normalisation), then --paper's, then --scales / --volumes,
 * then the bodies the caller adds */
static int build_models(run *r, msk_error *err)
{
    const capacity_command_args *a = r->a;
    const msk_model *g = r->g;
    double *factors = malloc(sizeof *factors * (size_t)g->nbody * 3);
    double *c_m = malloc(sizeof *c_m * (size_t)g->nmuscle);
    int status = MSK_FAIL;
    if (!factors || !c_m) {
        msk_error_set(err, "out of memory");
        goto done;
    }
    if (a->volumes && cap_read_volumes(g, a->volumes, c_m, err)) goto done;
    for (int i = 0; i < 3 * g->nbody; i++) factors[i] = 1.0;
    if (add_model(r, "generic", factors, NULL, err)) goto done;
    if (a->paper_bodies && add_paper_bodies(r, factors, err)) goto done;
    if (a->scales || a->volumes) {
        char name[64] = "generic";
        if (a->scales) {
            if (msk_scale_read_tsv(g, a->scales, factors, err)) goto done;
            stem(a->scales, name, 48);
        } else {
            for (int i = 0; i < 3 * g->nbody; i++) factors[i] = 1.0;
        }
        if (a->volumes) strcat(name, "+volumes");
        if (add_model(r, name, factors, a->volumes ? c_m : NULL, err)) goto done;
    }
    for (int b = 0; b < a->nbodies; b++) {
        const capacity_body *body = &a->bodies[b];
        for (int i = 0; i < 3 * g->nbody; i++) factors[i] = 1.0;
        if (body->scales && msk_scale_read_tsv(g, body->scales, factors, err)) goto done;
        if (add_model(r, body->name, factors, body->c_m, err)) goto done;
    }
    status = MSK_OK;
done:
    free(factors);
    free(c_m);
    return status;
}

/* ---- which joints can be evaluated (skipped.tsv) --------------------------------- */
static void skip(FILE *f, int *ok, const char *coord, const char *why, const char *said)
{
    *ok = 0;
    fprintf(f, "%s\t-\t%s\n", coord, why);
    fprintf(stderr, "optimizer capacity: %s skipped: %s\n", coord, said);
}

static void check_dof(run *r, FILE *f, int protocol, int k)
{
    const msk_model *g = r->g;
    const char *coord = dof_coord(protocol, k);
    int *ok = &r->dof_ok[protocol][k], c = msk_model_coordinate(g, coord);
    r->dof_coord[protocol][k] = c;
    *ok = 1;
    if (c < 0) return skip(f, ok, coord, "no such coordinate in the model", "no such coordinate");
    if (protocol == PROTOCOL_PAPER && msk_model_coordinate(g, cap_paper_dofs[k].held) < 0)
        return skip(f, ok, coord, "the held coordinate is not in the model", "no such held coordinate");
    int mus[CAP_MAX_MUSCLES];
    int n = cap_crossing(g, c, mus, CAP_MAX_MUSCLES);
    if (n == 0) {
        const char *why = g->coords[c].locked ? "the coordinate is locked" : "no muscle crosses it";
        return skip(f, ok, coord, why, why);
    }
    for (int j = 0; j < n && j < CAP_MAX_MUSCLES; j++)
        if (!r->nets.net[mus[j]]) {
            const char *mn = MSK_NAME(g, g->muscles[mus[j]].name);
            *ok = 0;
            fprintf(f, "%s\t%s\t%s\n", coord, mn, r->nets.reason[mus[j]]);
            fprintf(stderr, "optimizer capacity: %s not evaluated: muscle %s %s\n", coord, mn, r->nets.reason[mus[j]]);
        }
}

static int check_dofs(run *r, msk_error *err)
{
    char path[4400];
    FILE *f = open_out(r, "skipped.tsv", path, sizeof path, err);
    if (!f) return MSK_FAIL;
    fputs("coordinate\tmuscle\treason\n", f);
    for (int p = r->p0; p < r->p1; p++)
        for (int k = 0; k < ndof(p); k++) check_dof(r, f, p, k);
    return close_out(f, path, err);
}

/* ---- solves ------------------------------------------------------------------------ */
static void count(solve_stats *s, const nlp_result *res)
{
    s->nsolve++;
    s->seconds += res->seconds;
    if (res->status != 0 && res->status != 1) s->nfail++;
}

static void count_oracle(solve_stats *s, const row *w)
{
    double e = fabs(w->net - w->oracle) / fmax(1.0, fabs(w->oracle));
    if (e > s->worst_oracle) s->worst_oracle = e;
    s->outside += w->outside;
}

static int solve_default(run *r, const cap_model *cm, int c, double q, double sign, row *w, msk_error *err)
{
    nlp_options o = {.tol = 1e-8};
    cap_problem cp;
    nlp_result res;
    long before = *r->nets.nextrapolated;
    if (cap_problem_setup(&cp, r->g, &r->nets, cm, c, q, sign, 1, err)) return MSK_FAIL;
    w->outside = (int)(*r->nets.nextrapolated - before);
    w->oracle = cap_oracle(&cp, NULL, NULL);
    int status = cap_solve(&cp, &o, &w->net, &res, err);
    cap_problem_free(&cp);
    if (status) return MSK_FAIL;
    w->status = res.status;
    w->iterations = res.iterations;
    w->seconds = res.seconds;
    count(&r->stats[PROTOCOL_DEFAULT], &res);
    count_oracle(&r->stats[PROTOCOL_DEFAULT], w);
    if (cap_problem_setup(&cp, r->g, &r->nets, cm, c, q, sign, 0, err)) return MSK_FAIL;
    status = cap_solve(&cp, &o, &w->ref, &res, err);
    cap_problem_free(&cp);
    if (status) return MSK_FAIL;
    w->ref_status = res.status;
    w->ref_iterations = res.iterations;
    count(&r->stats[PROTOCOL_DEFAULT], &res);
    return MSK_OK;
}

static int solve_paper(run *r, const cap_model *cm, int k, double q, double sign, row *w, msk_error *err)
{
    nlp_options o = {.tol = 1e-8};
    cap_paper_problem pp;
    nlp_result res;
    const cap_paper_dof *d = &cap_paper_dofs[k];
    if (cap_paper_setup(&pp, r->g, &r->nets, cm, d, q, sign, 1, err)) return MSK_FAIL;
    w->outside = pp.outside;
    w->oracle = cap_paper_oracle(&pp, NULL, NULL);
    if (cap_paper_solve(&pp, &o, &w->net, &res, err)) return MSK_FAIL;
    w->status = res.status;
    w->iterations = res.iterations;
    w->seconds = res.seconds;
    count(&r->stats[PROTOCOL_PAPER], &res);
    count_oracle(&r->stats[PROTOCOL_PAPER], w);
    if (cap_paper_setup(&pp, r->g, &r->nets, cm, d, q, sign, 0, err) || cap_paper_solve(&pp, &o, &w->ref, &res, err))
        return MSK_FAIL;
    w->ref_status = res.status;
    w->ref_iterations = res.iterations;
    count(&r->stats[PROTOCOL_PAPER], &res);
    return MSK_OK;
}

/* Swept range of dof k (rad): the plan's sampling range (default protocol)
 * or the paper's. */
static void dof_range(const run *r, int protocol, int k, double *lo, double *hi)
{
    if (protocol == PROTOCOL_PAPER) {
        *lo = cap_paper_dofs[k].lo_deg * PI / 180;
        *hi = cap_paper_dofs[k].hi_deg * PI / 180;
        return;
    }
    int c = r->dof_coord[protocol][k];
    *lo = r->plan.has_range[c] ? r->plan.range_lo[c] : r->g->coords[c].range[0];
    *hi = r->plan.has_range[c] ? r->plan.range_hi[c] : r->g->coords[c].range[1];
}

/* Rows model by model, each with the same protocols, joints and poses, so
 * that row i's generic row is i % (nrow / nmodel). */
static int solve_all(run *r, msk_error *err)
{
    int npose = r->a->npose;
    r->rows = calloc((size_t)r->nmodel * NPROTOCOL * MAX_DOFS * 2 * (size_t)npose, sizeof *r->rows);
    if (!r->rows) return msk_error_set(err, "out of memory");
    for (int mi = 0; mi < r->nmodel; mi++)
        for (int p = r->p0; p < r->p1; p++)
            for (int k = 0; k < ndof(p); k++) {
                if (!r->dof_ok[p][k]) continue;
                double lo, hi;
                dof_range(r, p, k, &lo, &hi);
                for (int dir = 0; dir < 2; dir++)
                    for (int i = 0; i < npose; i++) {
                        row *w = &r->rows[r->nrow++];
                        double q = lo + (hi - lo) * i / (npose - 1), sign = dir == 0 ? 1.0 : -1.0;
                        *w = (row){mi, p, k, dir, i, q * 180 / PI, NAN, NAN, NAN, 0, 0, 0, 0, 0, 0};
                        int st = p == PROTOCOL_PAPER ? solve_paper(r, &r->models[mi], k, q, sign, w, err)
                                                     : solve_default(r, &r->models[mi], r->dof_coord[p][k], q, sign, w,
                                                                     err);
                        if (st) return MSK_FAIL;
                    }
            }
    return MSK_OK;
}

/* ---- tables ------------------------------------------------------------------------ */
static int write_capacity(const run *r, msk_error *err)
{
    char path[4400];
    FILE *f = open_out(r, "capacity.tsv", path, sizeof path, err);
    if (!f) return MSK_FAIL;
    fputs("model\tcoordinate\tdirection\tpose_deg\tcapacity_network_Nm\tcapacity_reference_Nm\t"
          "capacity_closed_form_Nm\tnormalised_network\tnormalised_reference\tipopt_status\titerations\t"
          "solve_ms\tipopt_status_reference\titerations_reference\tprotocol\tmuscles_outside_domain\n", f);
    size_t per_model = r->nrow / (size_t)r->nmodel;
    for (size_t i = 0; i < r->nrow; i++) {
        const row *w = &r->rows[i], *gen = &r->rows[i % per_model];
        fprintf(f, "%s\t%s\t%s\t%.6g\t%.10g\t%.10g\t%.10g\t%.8g\t%.8g\t%d\t%d\t%.4g\t%d\t%d\t%s\t%d\n",
                r->models[w->model].name, dof_coord(w->protocol, w->dof), dof_direction(w->protocol, w->dof, w->dir),
                w->angle, w->net, w->ref, w->oracle, w->net / gen->net, w->ref / gen->ref, w->status, w->iterations,
                1e3 * w->seconds, w->ref_status, w->ref_iterations, protocol_names[w->protocol], w->outside);
    }
    return close_out(f, path, err);
}

static int write_parameters(const run *r, msk_error *err)
{
    char path[4400];
    FILE *f = open_out(r, "parameters.tsv", path, sizeof path, err);
    if (!f) return MSK_FAIL;
    fputs("model\tmuscle\tlambda_network\tlambda_reference\tvolume_factor\tl_opt_m\tl_ts_m\tv_max_m_s\tvolume_m3\t"
          "f_iso_N\tmass_kg\n", f);
    for (int mi = 0; mi < r->nmodel; mi++)
        for (int i = 0; i < r->g->nmuscle; i++) {
            const cap_model *cm = &r->models[mi];
            const msk_muscle_params *p = &cm->p_net[i];
            fprintf(f, "%s\t%s\t%.10g\t%.10g\t%.6g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\n", cm->name,
                    MSK_NAME(r->g, r->g->muscles[i].name), cm->lambda_net[i], cm->lambda_ref[i], cm->c_m[i], p->l_opt,
                    p->l_ts, p->v_max, cm->volume[i], p->f_iso, cm->mass[i]);
        }
    if (close_out(f, path, err)) return MSK_FAIL;
    if (!(f = open_out(r, "models.tsv", path, sizeof path, err))) return MSK_FAIL;
    fputs("model\tbody_mass_kg\tk_mass\theight_m\tbmi_kg_m2\n", f);
    for (int mi = 0; mi < r->nmodel; mi++)
        fprintf(f, "%s\t%.8g\t%.8g\t%.8g\t%.8g\n", r->models[mi].name, r->models[mi].body_mass, r->models[mi].k_mass,
                r->models[mi].height, r->models[mi].bmi);
    return close_out(f, path, err);
}

/* ---- summary and plots --------------------------------------------------------------- */
static void print_protocol_stats(const run *r, int p)
{
    const solve_stats *s = &r->stats[p];
    if (p == PROTOCOL_DEFAULT) fprintf(r->out, "models: %d, ", r->nmodel);
    else fprintf(r->out, "%s protocol: ", protocol_names[p]);
    fprintf(r->out, "solves: %ld (%.3f s in Ipopt, %.2f ms each), not converged: %d, "
            "largest |Ipopt - closed form| / max(1, |closed form|): %.2e, muscle evaluations outside their "
            "training domain: %ld\n",
            s->nsolve, s->seconds, s->nsolve ? 1e3 * s->seconds / (double)s->nsolve : 0.0,
            s->nfail, s->worst_oracle, s->outside);
}

/* One line of the summary and one series of the plot: model mi's rows of
 * (protocol, k, dir), normalised by the generic model's. */
static void summarise_series(const run *r, int mi, int protocol, int k, int dir, double *xs, double *ys)
{
    size_t per_model = r->nrow / (size_t)r->nmodel;
    double sn = 0, sr = 0, worst = 0, peak = 0;
    int cnt = 0;
    for (size_t i = 0; i < r->nrow; i++) {
        const row *w = &r->rows[i];
        if (w->model == mi && w->protocol == protocol && w->dof == k && w->dir == dir) peak = fmax(peak, fabs(w->ref));
    }
    for (size_t i = 0; i < r->nrow; i++) {
        const row *w = &r->rows[i], *gen = &r->rows[i % per_model];
        if (w->model != mi || w->protocol != protocol || w->dof != k || w->dir != dir) continue;
        xs[w->pose] = w->angle;
        ys[w->pose] = w->net / gen->net;
        sn += w->net / gen->net;
        sr += w->ref / gen->ref;
        double e = fabs(w->net - w->ref) / peak;
        if (e > worst) worst = e;
        cnt++;
    }
    fprintf(r->out, "%s\t%s\t%s\t%.4f\t%.4f\t%.4f\n", r->models[mi].name, dof_coord(protocol, k),
           dof_direction(protocol, k, dir), sn / cnt, sr / cnt, worst);
}

static int plot_dof(const run *r, int protocol, int k, int dir, double *xs, double *ys, msk_error *err)
{
    int npose = r->a->npose;
    msk_plot_series series[MAX_MODELS];
    for (int mi = 0; mi < r->nmodel; mi++) {
        summarise_series(r, mi, protocol, k, dir, xs + mi * npose, ys + mi * npose);
        series[mi] = (msk_plot_series){r->models[mi].name, npose, xs + mi * npose, ys + mi * npose, 0};
    }
    const char *coord = dof_coord(protocol, k), *dname = dof_direction(protocol, k, dir);
    int paper = protocol == PROTOCOL_PAPER;
    char png[4400], title[256], xlabel[160];
    snprintf(png, sizeof png, "%s/capacity_%s%s_%s.png", r->a->out, paper ? "paper_" : "", coord, dname);
    snprintf(title, sizeof title, "%s %s capacity, normalised by the generic model (networks%s)", coord, dname,
             paper ? ", the paper's protocol" : "");
    if (paper)
        snprintf(xlabel, sizeof xlabel, "%s (deg), %s at %g deg", coord, cap_paper_dofs[k].held,
                 cap_paper_dofs[k].held_deg);
    else
        snprintf(xlabel, sizeof xlabel, "%s (deg)", coord);
    return msk_plot_lines(png, title, xlabel, "capacity / generic capacity", r->nmodel, series, err);
}

/* Largest |capacity| over the poses of model mi's rows of (protocol, k, dir). */
static void series_peak(const run *r, int mi, int protocol, int k, int dir, double *net, double *ref, int *outside)
{
    *net = *ref = 0;
    *outside = 0;
    for (size_t i = 0; i < r->nrow; i++) {
        const row *w = &r->rows[i];
        if (w->model != mi || w->protocol != protocol || w->dof != k || w->dir != dir) continue;
        *net = fmax(*net, fabs(w->net));
        *ref = fmax(*ref, fabs(w->ref));
        *outside += w->outside;
    }
}

static int write_peaks(const run *r, msk_error *err)
{
    char path[4400];
    FILE *f = open_out(r, "peaks.tsv", path, sizeof path, err);
    if (!f) return MSK_FAIL;
    fputs("model\tprotocol\tcoordinate\tdirection\tpeak_network_Nm\tpeak_reference_Nm\tpeak_over_generic_network\t"
          "peak_over_generic_reference\tmuscles_outside_domain\n", f);
    for (int mi = 0; mi < r->nmodel; mi++)
        for (int p = r->p0; p < r->p1; p++)
            for (int k = 0; k < ndof(p); k++)
                for (int dir = 0; dir < 2 && r->dof_ok[p][k]; dir++) {
                    double net, ref, gnet, gref;
                    int outside, gout;
                    series_peak(r, mi, p, k, dir, &net, &ref, &outside);
                    series_peak(r, 0, p, k, dir, &gnet, &gref, &gout);
                    fprintf(f, "%s\t%s\t%s\t%s\t%.10g\t%.10g\t%.8g\t%.8g\t%d\n", r->models[mi].name, protocol_names[p],
                            dof_coord(p, k), dof_direction(p, k, dir), net, ref, net / gnet, ref / gref, outside);
                }
    return close_out(f, path, err);
}

static int summarise(const run *r, msk_error *err)
{
    if (*r->nets.nextrapolated)
        fprintf(stderr, "optimizer capacity: warning: %ld network evaluations outside their training domain "
                        "(--allow-extrapolation)\n", *r->nets.nextrapolated);
    for (int p = r->p0; p < r->p1; p++) print_protocol_stats(r, p);
    fprintf(r->out, "model\tcoordinate\tdirection\tmean_normalised_network\tmean_normalised_reference\tmax_abs_net_minus_ref_over_peak\n");
    size_t n = (size_t)r->a->npose * (size_t)r->nmodel;
    double *xs = malloc(sizeof *xs * n), *ys = malloc(sizeof *ys * n);
    int status = xs && ys ? MSK_OK : msk_error_set(err, "out of memory");
    for (int p = r->p0; p < r->p1 && !status; p++)
        for (int k = 0; k < ndof(p) && !status; k++)
            for (int dir = 0; dir < 2 && !status && r->dof_ok[p][k]; dir++) status = plot_dof(r, p, k, dir, xs, ys, err);
    free(xs);
    free(ys);
    return status;
}

static void run_free(run *r)
{
    free(r->rows);
    for (int i = 0; i < r->nmodel; i++) cap_model_free(&r->models[i]);
    if (r->have_plan) msk_plan_free(&r->plan);
    cap_networks_free(&r->nets);
    free(r->sigma);
    msk_model_destroy(r->g);
}

int capacity_command(const capacity_command_args *a, msk_error *err)
{
    run r;
    memset(&r, 0, sizeof r);
    r.a = a;
    r.p0 = a->paper_only ? PROTOCOL_PAPER : PROTOCOL_DEFAULT;
    r.p1 = a->paper_protocol || a->paper_only ? NPROTOCOL : PROTOCOL_PAPER;
    r.out = a->summary ? a->summary : stdout;
    int status = MSK_FAIL;
    if (load_inputs(&r, err) || build_models(&r, err) || mkdir_p(a->out, err) || check_dofs(&r, err) ||
        solve_all(&r, err) || write_capacity(&r, err) || write_parameters(&r, err) || write_peaks(&r, err) ||
        summarise(&r, err))
        goto done;
    int nfail = r.stats[0].nfail + r.stats[1].nfail;
    long nsolve = r.stats[0].nsolve + r.stats[1].nsolve;
    if (nfail) {
        msk_error_set(err, "%d of %ld Ipopt solves did not converge (see ipopt_status in %s/capacity.tsv)", nfail,
                      nsolve, a->out);
        goto done;
    }
    status = MSK_OK;
done:
    run_free(&r);
    return status;
}
