/* optimizer - uses the vetted networks for optimisation problems (issue 6).
 *
 *   optimizer capacity --model M.osim --weights weights/NAME/ [--scales S.tsv]
 *                      [--volumes V.tsv] [--paper] [--poses 20]
 *                      [--muscle-parameters F.tsv] --out reports/NAME/capacity/
 *
 * Joint torque capacity (capacity.h) of hip, knee and ankle (right side) in
 * both directions at --poses poses across each coordinate's sampling range,
 * for the generic model and the models asked for, from the networks (Ipopt),
 * from the reference geometry (Ipopt) and in closed form; normalised by the
 * generic model. OUT gets capacity.tsv, parameters.tsv, models.tsv,
 * skipped.tsv and one PNG per coordinate and direction. Exit 0 on success,
 * 1 on error (including an Ipopt solve that did not converge), 2 bad usage. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "capacity.h"
#include "dynamics_cmd.h"
#include "muscles_cmd.h"
#include "predict_run.h"
#include "table1.h"
#include "msk/cli.h"
#include "msk/osim.h"
#include "msk/plan.h"
#include "msk/plot.h"
#include "msk/scale.h"

#define PI 3.14159265358979323846

enum {
    OPT_MODEL, OPT_WEIGHTS, OPT_SCALES, OPT_VOLUMES, OPT_OUT, OPT_POSES, OPT_MUSCLE_PARAMETERS,
    OPT_INPUT, OPT_CONTACT, OPT_SHAPE, OPT_JACOBIAN, OPT_SPHERES, OPT_GAIT, OPT_JOINT_LIMITS,
    OPT_TASK, OPT_MESH, OPT_GUESS, OPT_THREADS, OPT_MAX_ITER, OPT_JOBS, OPT_RESUME, OPT_ALSO_PUBLISHED, OPT_EVALUATE,
    OPT_PAPER, OPT_ALLOW_EXTRAPOLATION, /* flags */
    NOPT
};
#define BIT(o) MSK_CLI_BIT(o)

static const char *const option_names[NOPT] = {
    "--model", "--weights", "--scales", "--volumes", "--out", "--poses", "--muscle-parameters",
    "--input", "--contact", "--shape", "--jacobian", "--spheres", "--gait", "--joint-limits",
    "--task", "--mesh", "--guess", "--threads", "--max-iter", "--jobs", "--resume", "--also-published-factors",
    "--evaluate",
    "--paper", "--allow-extrapolation",
};

static const char *shared_dir(void)
{
    const char *s = getenv("MSK_SHARED");
    return s && *s ? s : "../shared";
}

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

/* "dir/sprint_optimised_segments.tsv" -> "sprint_optimised_segments". */
static void stem(const char *path, char *out, size_t size)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(out, size, "%s", b);
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = '\0';
}

typedef struct row {
    int model, dof, dir, pose;
    double angle, net, ref, oracle;
    int status, iterations, ref_status, ref_iterations;
    double seconds;
} row;

static int run_capacity(const char *const *opt, msk_error *err)
{
    int npose = 20;
    if (opt[OPT_POSES]) {
        double v;
        if (msk_cli_count("optimizer", "--poses", opt[OPT_POSES], 2, 1000, &v)) return MSK_EXIT_USAGE;
        npose = (int)v;
    }
    int status = MSK_EXIT_ERROR;
    msk_model *g = NULL;
    cap_networks nets = {0};
    msk_plan plan = {0};
    int have_plan = 0, nmodel = 0;
    cap_model models[8];
    double *sigma = NULL, *factors = NULL, *c_m = NULL;
    row *rows = NULL;
    FILE *f = NULL;
    char path[4400];

    if (!(g = msk_osim_read(opt[OPT_MODEL], err))) goto done;
    char params_path[4096];
    snprintf(params_path, sizeof params_path, "%s/reference/muscle_parameters.tsv", shared_dir());
    sigma = malloc(sizeof *sigma * (size_t)g->nmuscle);
    factors = malloc(sizeof *factors * (size_t)g->nbody * 3);
    c_m = malloc(sizeof *c_m * (size_t)g->nmuscle);
    if (!sigma || !factors || !c_m) {
        msk_error_set(err, "out of memory");
        goto done;
    }
    const char *params = opt[OPT_MUSCLE_PARAMETERS] ? opt[OPT_MUSCLE_PARAMETERS] : params_path;
    unsigned char *defaulted = malloc((size_t)g->nmuscle + 1);
    if (!defaulted || msk_muscle_read_parameters(params, g, sigma, NULL, defaulted, err)) {
        if (!defaulted) msk_error_set(err, "out of memory");
        free(defaulted);
        goto done;
    }
    char note[2048];
    if (msk_muscle_defaults_note(g, defaulted, params, note, sizeof note))
        fprintf(stderr, "optimizer capacity: warning: %s\n", note);
    free(defaulted);
    if (cap_networks_load(&nets, g, opt[OPT_MODEL], opt[OPT_WEIGHTS], err)) goto done;
    nets.allow_extrapolation = opt[OPT_ALLOW_EXTRAPOLATION] != NULL;
    if (msk_plan_load(&plan, NULL, g, err)) goto done;
    have_plan = 1;
    if (opt[OPT_VOLUMES] && cap_read_volumes(g, opt[OPT_VOLUMES], c_m, err)) goto done;

    /* the models: generic first (the normalisation), then --paper's, then --scales / --volumes */
    for (int i = 0; i < 3 * g->nbody; i++) factors[i] = 1.0;
    if (cap_model_build(&models[nmodel], g, &nets, "generic", factors, NULL, sigma, err)) goto done;
    nmodel++;
    if (opt[OPT_PAPER]) {
        static const double uniform[2] = {0.85, 1.15};
        for (int u = 0; u < 2; u++) {
            for (int i = 0; i < 3 * g->nbody; i++) factors[i] = i < 3 ? 1.0 : uniform[u];
            char name[64];
            snprintf(name, sizeof name, "uniform_%.2f", uniform[u]);
            if (cap_model_build(&models[nmodel], g, &nets, name, factors, NULL, sigma, err)) goto done;
            nmodel++;
        }
        static const char *const files[2] = {"sprint_optimised_segments", "marathon_optimised_segments"};
        for (int k = 0; k < 2; k++) {
            char file[4096];
            snprintf(file, sizeof file, "%s/reference/paper-models/%s.tsv", shared_dir(), files[k]);
            if (msk_scale_read_tsv(g, file, factors, err)) goto done;
            if (cap_model_build(&models[nmodel], g, &nets, k ? "marathon_optimised" : "sprint_optimised", factors,
                                NULL, sigma, err))
                goto done;
            nmodel++;
        }
    }
    if (opt[OPT_SCALES] || opt[OPT_VOLUMES]) {
        char name[64] = "generic";
        if (opt[OPT_SCALES]) {
            if (msk_scale_read_tsv(g, opt[OPT_SCALES], factors, err)) goto done;
            stem(opt[OPT_SCALES], name, 48);
        } else {
            for (int i = 0; i < 3 * g->nbody; i++) factors[i] = 1.0;
        }
        if (opt[OPT_VOLUMES]) strcat(name, "+volumes");
        if (cap_model_build(&models[nmodel], g, &nets, name, factors, opt[OPT_VOLUMES] ? c_m : NULL, sigma, err))
            goto done;
        nmodel++;
    }
    if (mkdir_p(opt[OPT_OUT], err)) goto done;

    /* which joints can be evaluated */
    int dof_ok[8], dof_coord[8], nmus = 0;
    snprintf(path, sizeof path, "%s/skipped.tsv", opt[OPT_OUT]);
    if (!(f = fopen(path, "w"))) {
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    fputs("coordinate\tmuscle\treason\n", f);
    for (int k = 0; k < cap_ndof; k++) {
        dof_coord[k] = msk_model_coordinate(g, cap_dofs[k].coord);
        dof_ok[k] = dof_coord[k] >= 0;
        if (!dof_ok[k]) {
            fprintf(f, "%s\t-\tno such coordinate in the model\n", cap_dofs[k].coord);
            fprintf(stderr, "optimizer capacity: %s skipped: no such coordinate\n", cap_dofs[k].coord);
            continue;
        }
        int mus[CAP_MAX_MUSCLES];
        int n = cap_crossing(g, dof_coord[k], mus, CAP_MAX_MUSCLES);
        if (n == 0) {
            const char *why = g->coords[dof_coord[k]].locked ? "the coordinate is locked" : "no muscle crosses it";
            dof_ok[k] = 0;
            fprintf(f, "%s\t-\t%s\n", cap_dofs[k].coord, why);
            fprintf(stderr, "optimizer capacity: %s skipped: %s\n", cap_dofs[k].coord, why);
            continue;
        }
        for (int j = 0; j < n && j < CAP_MAX_MUSCLES; j++)
            if (!nets.net[mus[j]]) {
                dof_ok[k] = 0;
                const char *mn = MSK_NAME(g, g->muscles[mus[j]].name);
                fprintf(f, "%s\t%s\t%s\n", cap_dofs[k].coord, mn, nets.reason[mus[j]]);
                fprintf(stderr, "optimizer capacity: %s not evaluated: muscle %s %s\n", cap_dofs[k].coord, mn,
                        nets.reason[mus[j]]);
            }
        nmus += n;
    }
    (void)nmus;
    if (fclose(f)) {
        f = NULL;
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    f = NULL;

    /* solves */
    size_t nrow = (size_t)nmodel * (size_t)cap_ndof * 2 * (size_t)npose;
    rows = calloc(nrow, sizeof *rows);
    if (!rows) {
        msk_error_set(err, "out of memory");
        goto done;
    }
    nlp_options o = {.tol = 1e-8};
    size_t r = 0;
    int nfail = 0;
    double worst_oracle = 0, total_seconds = 0;
    long nsolve = 0;
    for (int mi = 0; mi < nmodel; mi++)
        for (int k = 0; k < cap_ndof; k++) {
            if (!dof_ok[k]) continue;
            int c = dof_coord[k];
            double lo = plan.has_range[c] ? plan.range_lo[c] : g->coords[c].range[0];
            double hi = plan.has_range[c] ? plan.range_hi[c] : g->coords[c].range[1];
            for (int dir = 0; dir < 2; dir++)
                for (int p = 0; p < npose; p++) {
                    row *w = &rows[r++];
                    double q = lo + (hi - lo) * p / (npose - 1);
                    *w = (row){mi, k, dir, p, q * 180 / PI, NAN, NAN, NAN, 0, 0, 0, 0, 0};
                    double sign = dir == 0 ? 1.0 : -1.0;
                    cap_problem cp;
                    nlp_result res;
                    if (cap_problem_setup(&cp, g, &nets, &models[mi], c, q, sign, 1, err)) goto done;
                    w->oracle = cap_oracle(&cp, NULL, NULL);
                    if (cap_solve(&cp, &o, &w->net, &res, err)) {
                        cap_problem_free(&cp);
                        goto done;
                    }
                    cap_problem_free(&cp);
                    w->status = res.status;
                    w->iterations = res.iterations;
                    w->seconds = res.seconds;
                    total_seconds += res.seconds;
                    nsolve++;
                    if (res.status != 0 && res.status != 1) nfail++;
                    double e = fabs(w->net - w->oracle) / fmax(1.0, fabs(w->oracle));
                    if (e > worst_oracle) worst_oracle = e;
                    if (cap_problem_setup(&cp, g, &nets, &models[mi], c, q, sign, 0, err)) goto done;
                    if (cap_solve(&cp, &o, &w->ref, &res, err)) {
                        cap_problem_free(&cp);
                        goto done;
                    }
                    cap_problem_free(&cp);
                    w->ref_status = res.status;
                    w->ref_iterations = res.iterations;
                    total_seconds += res.seconds;
                    nsolve++;
                    if (res.status != 0 && res.status != 1) nfail++;
                }
        }
    nrow = r;

    /* capacity.tsv */
    snprintf(path, sizeof path, "%s/capacity.tsv", opt[OPT_OUT]);
    if (!(f = fopen(path, "w"))) {
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    fputs("model\tcoordinate\tdirection\tpose_deg\tcapacity_network_Nm\tcapacity_reference_Nm\t"
          "capacity_closed_form_Nm\tnormalised_network\tnormalised_reference\tipopt_status\titerations\t"
          "solve_ms\tipopt_status_reference\titerations_reference\n", f);
    /* generic rows come first, in the same order for every model */
    size_t per_model = nrow / (size_t)nmodel;
    for (size_t i = 0; i < nrow; i++) {
        const row *w = &rows[i], *gen = &rows[i % per_model];
        fprintf(f, "%s\t%s\t%s\t%.6g\t%.10g\t%.10g\t%.10g\t%.8g\t%.8g\t%d\t%d\t%.4g\t%d\t%d\n", models[w->model].name,
                cap_dofs[w->dof].coord, w->dir == 0 ? cap_dofs[w->dof].positive : cap_dofs[w->dof].negative, w->angle,
                w->net, w->ref, w->oracle, w->net / gen->net, w->ref / gen->ref, w->status, w->iterations,
                1e3 * w->seconds, w->ref_status, w->ref_iterations);
    }
    if (fclose(f)) {
        f = NULL;
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    f = NULL;

    /* parameters.tsv and models.tsv */
    snprintf(path, sizeof path, "%s/parameters.tsv", opt[OPT_OUT]);
    if (!(f = fopen(path, "w"))) {
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    fputs("model\tmuscle\tlambda_network\tlambda_reference\tvolume_factor\tl_opt_m\tl_ts_m\tv_max_m_s\tvolume_m3\t"
          "f_iso_N\tmass_kg\n", f);
    for (int mi = 0; mi < nmodel; mi++)
        for (int i = 0; i < g->nmuscle; i++) {
            const cap_model *cm = &models[mi];
            const msk_muscle_params *p = &cm->p_net[i];
            fprintf(f, "%s\t%s\t%.10g\t%.10g\t%.6g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\t%.10g\n", cm->name,
                    MSK_NAME(g, g->muscles[i].name), cm->lambda_net[i], cm->lambda_ref[i], cm->c_m[i], p->l_opt,
                    p->l_ts, p->v_max, cm->volume[i], p->f_iso, cm->mass[i]);
        }
    if (fclose(f)) {
        f = NULL;
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    snprintf(path, sizeof path, "%s/models.tsv", opt[OPT_OUT]);
    if (!(f = fopen(path, "w"))) {
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    fputs("model\tbody_mass_kg\tk_mass\theight_m\tbmi_kg_m2\n", f);
    for (int mi = 0; mi < nmodel; mi++)
        fprintf(f, "%s\t%.8g\t%.8g\t%.8g\t%.8g\n", models[mi].name, models[mi].body_mass, models[mi].k_mass,
                models[mi].height, models[mi].bmi);
    if (fclose(f)) {
        f = NULL;
        msk_error_set(err, "%s: cannot write", path);
        goto done;
    }
    f = NULL;

    /* plots and the summary */
    if (*nets.nextrapolated)
        fprintf(stderr, "optimizer capacity: warning: %ld network evaluations outside their training domain "
                        "(--allow-extrapolation)\n", *nets.nextrapolated);
    printf("models: %d, solves: %ld (%.3f s in Ipopt, %.2f ms each), not converged: %d, "
           "largest |Ipopt - closed form| / max(1, |closed form|): %.2e\n",
           nmodel, nsolve, total_seconds, nsolve ? 1e3 * total_seconds / (double)nsolve : 0.0, nfail, worst_oracle);
    printf("model\tcoordinate\tdirection\tmean_normalised_network\tmean_normalised_reference\tmax_abs_net_minus_ref_over_peak\n");
    double *xs = malloc(sizeof *xs * (size_t)npose * (size_t)nmodel);
    double *ys = malloc(sizeof *ys * (size_t)npose * (size_t)nmodel);
    if (!xs || !ys) {
        free(xs);
        free(ys);
        msk_error_set(err, "out of memory");
        goto done;
    }
    for (int k = 0; k < cap_ndof; k++) {
        if (!dof_ok[k]) continue;
        for (int dir = 0; dir < 2; dir++) {
            msk_plot_series series[8];
            int ns = 0;
            for (int mi = 0; mi < nmodel; mi++) {
                double sn = 0, sr = 0, worst = 0, peak = 0;
                int cnt = 0;
                for (size_t i = 0; i < nrow; i++)
                    if (rows[i].model == mi && rows[i].dof == k && rows[i].dir == dir) peak = fmax(peak, fabs(rows[i].ref));
                for (size_t i = 0; i < nrow; i++) {
                    const row *w = &rows[i], *gen = &rows[i % per_model];
                    if (w->model != mi || w->dof != k || w->dir != dir) continue;
                    xs[mi * npose + w->pose] = w->angle;
                    ys[mi * npose + w->pose] = w->net / gen->net;
                    sn += w->net / gen->net;
                    sr += w->ref / gen->ref;
                    double e = fabs(w->net - w->ref) / peak;
                    if (e > worst) worst = e;
                    cnt++;
                }
                printf("%s\t%s\t%s\t%.4f\t%.4f\t%.4f\n", models[mi].name, cap_dofs[k].coord,
                       dir == 0 ? cap_dofs[k].positive : cap_dofs[k].negative, sn / cnt, sr / cnt, worst);
                series[ns++] = (msk_plot_series){models[mi].name, npose, xs + mi * npose, ys + mi * npose, 0};
            }
            const char *dname = dir == 0 ? cap_dofs[k].positive : cap_dofs[k].negative;
            char png[4400], title[256], xlabel[128];
            snprintf(png, sizeof png, "%s/capacity_%s_%s.png", opt[OPT_OUT], cap_dofs[k].coord, dname);
            snprintf(title, sizeof title, "%s %s capacity, normalised by the generic model (networks)",
                     cap_dofs[k].coord, dname);
            snprintf(xlabel, sizeof xlabel, "%s (deg)", cap_dofs[k].coord);
            if (msk_plot_lines(png, title, xlabel, "capacity / generic capacity", ns, series, err)) {
                free(xs);
                free(ys);
                goto done;
            }
        }
    }
    free(xs);
    free(ys);
    if (nfail) {
        msk_error_set(err, "%d of %ld Ipopt solves did not converge (see ipopt_status in %s/capacity.tsv)", nfail,
                      nsolve, opt[OPT_OUT]);
        goto done;
    }
    status = 0;
done:
    if (f) fclose(f);
    free(rows);
    for (int i = 0; i < nmodel; i++) cap_model_free(&models[i]);
    if (have_plan) msk_plan_free(&plan);
    cap_networks_free(&nets);
    free(sigma);
    free(factors);
    free(c_m);
    msk_model_destroy(g);
    return status;
}

static int run_dynamics(const char *const *opt, msk_error *err)
{
    char spheres[4096];
    snprintf(spheres, sizeof spheres, "%s/reference/contact_spheres.tsv", shared_dir());
    dynamics_command_args a = {opt[OPT_MODEL], opt[OPT_INPUT], opt[OPT_CONTACT], opt[OPT_SHAPE],
                               opt[OPT_JACOBIAN], opt[OPT_SPHERES] ? opt[OPT_SPHERES] : spheres};
    return dynamics_command(&a, stdout, err) ? MSK_EXIT_ERROR : 0;
}

static int run_muscles(const char *const *opt, msk_error *err)
{
    char params[4096], limits[4096];
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", shared_dir());
    snprintf(limits, sizeof limits, "%s/reference/joint_limit_torques.tsv", shared_dir());
    muscles_command_args a = {opt[OPT_MODEL], opt[OPT_WEIGHTS], opt[OPT_INPUT], opt[OPT_GAIT], opt[OPT_JACOBIAN],
                              opt[OPT_MUSCLE_PARAMETERS] ? opt[OPT_MUSCLE_PARAMETERS] : params,
                              opt[OPT_JOINT_LIMITS] ? opt[OPT_JOINT_LIMITS] : limits,
                              opt[OPT_ALLOW_EXTRAPOLATION] != NULL};
    return muscles_command(&a, stdout, err) ? MSK_EXIT_ERROR : 0;
}

static int run_predict(const char *const *opt, msk_error *err)
{
    msk_model *g = msk_osim_read(opt[OPT_MODEL], err);
    if (!g) return MSK_EXIT_ERROR;
    predict_run_args a = {{PREDICT_SPRINT, 50, opt[OPT_MODEL], opt[OPT_WEIGHTS], shared_dir(), opt[OPT_GUESS], NULL,
                           NULL, 0, 0, 0.0, 0},
                          opt[OPT_OUT], 0, opt[OPT_RESUME] != NULL, opt[OPT_EVALUATE] != NULL};
    double *factors = NULL, *c_m = NULL, v;
    int status = MSK_EXIT_ERROR;
    if (!strcmp(opt[OPT_TASK], "marathon")) a.cfg.task = PREDICT_MARATHON;
    else if (strcmp(opt[OPT_TASK], "sprint")) {
        msk_error_set(err, "--task: '%s' is not sprint or marathon", opt[OPT_TASK]);
        goto done;
    }
    if (opt[OPT_SHAPE] && strcmp(opt[OPT_SHAPE], "free")) {
        msk_error_set(err, "--shape: '%s' is not free (the body's factors as variables, spec 6.6)", opt[OPT_SHAPE]);
        goto done;
    }
    a.cfg.shape_free = opt[OPT_SHAPE] != NULL;
    if (opt[OPT_MESH] && (status = msk_cli_count("optimizer predict", "--mesh", opt[OPT_MESH], 1, 1000, &v))) goto done;
    if (opt[OPT_MESH]) a.cfg.mesh = (int)v;
    if (opt[OPT_THREADS] && (status = msk_cli_count("optimizer predict", "--threads", opt[OPT_THREADS], 1, 1024, &v)))
        goto done;
    if (opt[OPT_THREADS]) a.cfg.threads = (int)v;
    if (opt[OPT_MAX_ITER] && (status = msk_cli_count("optimizer predict", "--max-iter", opt[OPT_MAX_ITER], 1, 1e7, &v)))
        goto done;
    if (opt[OPT_MAX_ITER]) a.max_iter = (int)v;
    status = MSK_EXIT_ERROR;
    if (opt[OPT_SCALES]) {
        if (!(factors = malloc(sizeof *factors * 3 * (size_t)g->nbody)) ||
            msk_scale_read_tsv(g, opt[OPT_SCALES], factors, err))
            goto done;
        a.cfg.factors = factors;
    }
    a.cfg.volume_free = opt[OPT_VOLUMES] && !strcmp(opt[OPT_VOLUMES], "free");
    if (opt[OPT_VOLUMES] && !a.cfg.volume_free) {
        if (!(c_m = malloc(sizeof *c_m * (size_t)g->nmuscle)) || cap_read_volumes(g, opt[OPT_VOLUMES], c_m, err))
            goto done;
        a.cfg.c_m = c_m;
    }
    status = predict_run(&a, err) ? MSK_EXIT_ERROR : 0;
done:
    free(factors);
    free(c_m);
    msk_model_destroy(g);
    return status;
}

static int run_table1(const char *const *opt, msk_error *err)
{
    table1_args a = {opt[OPT_MODEL], opt[OPT_WEIGHTS], shared_dir(), opt[OPT_OUT], 50, 2, 0,
                     opt[OPT_ALSO_PUBLISHED] != NULL, 0};
    double v;
    int st;
    if (opt[OPT_MESH] && (st = msk_cli_count("optimizer table1", "--mesh", opt[OPT_MESH], 1, 1000, &v))) return st;
    if (opt[OPT_MESH]) a.mesh = (int)v;
    if (opt[OPT_JOBS] && (st = msk_cli_count("optimizer table1", "--jobs", opt[OPT_JOBS], 1, 64, &v))) return st;
    if (opt[OPT_JOBS]) a.jobs = (int)v;
    if (opt[OPT_MAX_ITER] && (st = msk_cli_count("optimizer table1", "--max-iter", opt[OPT_MAX_ITER], 1, 1e7, &v)))
        return st;
    if (opt[OPT_MAX_ITER]) a.max_iter = (int)v;
    a.report_only = opt[OPT_EVALUATE] != NULL;
    return table1_run(&a, err) ? MSK_EXIT_ERROR : 0;
}

static const msk_cli_command commands[] = {
    {"capacity",
     "--model M.osim --weights weights/NAME/ [--scales S.tsv] [--volumes V.tsv] [--paper] [--poses 20] "
     "[--muscle-parameters F.tsv] [--allow-extrapolation] --out reports/NAME/capacity/",
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_SCALES) | BIT(OPT_VOLUMES) | BIT(OPT_OUT) | BIT(OPT_POSES) |
         BIT(OPT_MUSCLE_PARAMETERS) | BIT(OPT_PAPER) | BIT(OPT_ALLOW_EXTRAPOLATION),
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT), run_capacity},
    {"dynamics",
     "--model M.osim --input IN.tsv [--contact none|sprint|running] [--shape scaletool|paper] "
     "[--jacobian J.tsv] [--spheres S.tsv]",
     BIT(OPT_MODEL) | BIT(OPT_INPUT) | BIT(OPT_CONTACT) | BIT(OPT_SHAPE) | BIT(OPT_JACOBIAN) | BIT(OPT_SPHERES),
     BIT(OPT_MODEL) | BIT(OPT_INPUT), run_dynamics},
    {"muscles",
     "--model M.osim --weights weights/NAME/ --input IN.tsv [--gait sprint|running] [--jacobian J.tsv] "
     "[--muscle-parameters F.tsv] [--joint-limits F.tsv] [--allow-extrapolation]",
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_INPUT) | BIT(OPT_GAIT) | BIT(OPT_JACOBIAN) |
         BIT(OPT_MUSCLE_PARAMETERS) | BIT(OPT_JOINT_LIMITS) | BIT(OPT_ALLOW_EXTRAPOLATION),
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_INPUT), run_muscles},
    {"predict",
     "--task sprint|marathon --model M.osim --weights weights/NAME/ [--scales S.tsv] [--volumes V.tsv|free] "
     "[--shape free] [--mesh 50] [--guess MOTION.mot|SOLUTION] [--threads N] [--max-iter K] [--resume] [--evaluate] "
     "--out reports/NAME/predict/CASE/",
     BIT(OPT_TASK) | BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_SCALES) | BIT(OPT_VOLUMES) | BIT(OPT_SHAPE) | BIT(OPT_MESH) |
         BIT(OPT_GUESS) | BIT(OPT_THREADS) | BIT(OPT_MAX_ITER) | BIT(OPT_RESUME) | BIT(OPT_EVALUATE) | BIT(OPT_OUT),
     BIT(OPT_TASK) | BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT), run_predict},
    {"table1",
     "--model M.osim --weights weights/NAME/ [--mesh 50] [--jobs 2] [--max-iter K] [--also-published-factors] "
     "[--evaluate] --out reports/NAME/table1/",
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_MESH) | BIT(OPT_JOBS) | BIT(OPT_MAX_ITER) | BIT(OPT_ALSO_PUBLISHED) |
         BIT(OPT_EVALUATE) | BIT(OPT_OUT),
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT), run_table1},
};

int main(int argc, char **argv)
{
    static const msk_cli cli = {
        "optimizer", NOPT, option_names, BIT(OPT_PAPER) | BIT(OPT_ALLOW_EXTRAPOLATION) | BIT(OPT_RESUME) |
                                                BIT(OPT_ALSO_PUBLISHED) | BIT(OPT_EVALUATE), commands, 5,
        "capacity: maximal isometric hip, knee and ankle moments (both directions, --poses poses across the "
        "sampling range) from the vetted networks (Ipopt), the reference geometry (Ipopt) and in closed form; "
        "--paper adds uniform 0.85 / 1.15 and the paper's sprint- and marathon-optimised segment factors "
        "(from $MSK_SHARED/reference/paper-models). A model or pose outside a network's training domain is "
        "refused, naming it, unless --allow-extrapolation.\n"
        "dynamics: the skeleton's inverse dynamics with foot-ground contact (msk/skeleton.h) on every row of "
        "IN.tsv: generalised forces, ground reaction forces and moments per foot, body origins, body mass and "
        "height, %.17g, on stdout; --jacobian writes every non-zero derivative (row output input value). "
        "Spheres from $MSK_SHARED/reference/contact_spheres.tsv unless --spheres.\n"
        "muscles: the predictive simulations' muscles on every row of IN.tsv with the vetted networks as "
        "geometry: per muscle fibre length and velocity, tendon force, equilibrium residual and metabolic rate "
        "(De Groote 2016 implicit, smoothed Bhargava 2004), per coordinate muscle, passive and total torques; "
        "--jacobian writes every non-zero derivative. --gait picks the mtp spring-damper.\n"
        "predict: the paper's predictive sprint or marathon (half gait cycle, Radau collocation, Ipopt) on the "
        "vetted networks; OUT gets summary.json, motion.mot, grf.mot, states.sto and iterate.bin (saved every "
        "10 iterations; --resume continues from it).\n"
        "table1: the paper's ten simulations in dependency order, two processes at a time, each resumable; "
        "table1.tsv, table1.md and table1.html (with figures) beside the authors' values (--evaluate: only "
        "the tables of what is on disk, no solve).\n"};
    return msk_cli_main(&cli, argc, argv);
}
