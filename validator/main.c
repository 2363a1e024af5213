/* validator - decides, muscle by muscle, which networks later stages may use.
 *
 *   validator run --model M.osim --weights weights/NAME/ --out reports/NAME/
 *                 [--test-models 200] [--poses 60] [--seed S] [--threads N]
 *                 [--thresholds length=2,moment=3] [--motions A.mot,B.mot|none]
 *                 [--allow-partial]
 *
 * The static audit (audit.c) scores every network against the core geometry
 * on models and poses never used in training; passing networks are listed
 * with their SHA-256 in weights/NAME/vetted.json; reports/NAME/ gets
 * summary.json, audit.tsv and index.html. Exit status 0 when every muscle
 * passes (or --allow-partial), 1 otherwise or on error, 2 bad usage. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "audit.h"
#include "dynamics.h"
#include "skeleton.h" /* skeleton audit (dynamic audit part 2) */
#include "figures.h"
#include "msk/cli.h"
#include "msk/dataset.h"
#include "msk/osim.h"
#include "msk/sha256.h"
#include "msk/tsv.h"
#include "report.h"

enum {
    OPT_MODEL, OPT_WEIGHTS, OPT_OUT, OPT_TEST_MODELS, OPT_POSES, OPT_SEED, OPT_THREADS, OPT_THRESHOLDS,
    OPT_MOTIONS, OPT_MUSCLE_PARAMETERS, OPT_ALLOW_PARTIAL, /* flag */
    NOPT
};
#define BIT(o) MSK_CLI_BIT(o)

static const char *const option_names[NOPT] = {
    "--model", "--weights", "--out", "--test-models", "--poses", "--seed", "--threads", "--thresholds",
    "--motions", "--muscle-parameters", "--allow-partial",
};

/* "length=2,moment=3" in millimetres (either part may be left out). */
static int parse_thresholds(const char *value, audit_config *c)
{
    char buf[256];
    if (strlen(value) >= sizeof buf) return -1;
    strcpy(buf, value);
    for (char *save = NULL, *part = strtok_r(buf, ",", &save); part; part = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(part, '=');
        double v;
        if (!eq || msk_parse_double(eq + 1, &v) || !(v > 0)) return -1;
        *eq = '\0';
        if (strcmp(part, "length") == 0) c->length_threshold = v * 1e-3;
        else if (strcmp(part, "moment") == 0) c->moment_threshold = v * 1e-3;
        else return -1;
    }
    return 0;
}

/* --motions A.mot,B.mot ("none" for none); default: both shared motions. */
static int parse_motions(const char *value, audit_config *c)
{
    static char buf[8192];
    static const char *list[8];
    static char defaults[2][4096];
    c->nmotion = 0;
    c->motions = list;
    if (!value) {
        const char *shared = getenv("MSK_SHARED");
        shared = shared && *shared ? shared : "../shared";
        snprintf(defaults[0], sizeof defaults[0], "%s/motions/IK_average_walking_HGC_mtp.mot", shared);
        snprintf(defaults[1], sizeof defaults[1], "%s/motions/IK_average_sprinting_HGC_mtp.mot", shared);
        list[0] = defaults[0];
        list[1] = defaults[1];
        c->nmotion = 2;
        return 0;
    }
    if (strcmp(value, "none") == 0) return 0;
    if (strlen(value) >= sizeof buf) return -1;
    strcpy(buf, value);
    for (char *save = NULL, *p = strtok_r(buf, ",", &save); p; p = strtok_r(NULL, ",", &save)) {
        if (c->nmotion == 8) return -1;
        list[c->nmotion++] = p;
    }
    return 0;
}

static int parse_config(const char *const *opt, audit_config *c)
{
    *c = (audit_config){200, 2, 60, 2e-3, 3e-3, 0, NULL};
    if (parse_motions(opt[OPT_MOTIONS], c)) {
        fprintf(stderr, "validator: --motions: at most 8 comma-separated .mot files, or none\n");
        return MSK_EXIT_USAGE;
    }
    double v;
    if (opt[OPT_TEST_MODELS]) {
        if (msk_cli_count("validator", "--test-models", opt[OPT_TEST_MODELS], 0, 100000, &v)) return MSK_EXIT_USAGE;
        c->test_models = (int)v;
    }
    if (opt[OPT_POSES]) {
        if (msk_cli_count("validator", "--poses", opt[OPT_POSES], 1, 100000, &v)) return MSK_EXIT_USAGE;
        c->poses_per_model = (int)v;
    }
    if (opt[OPT_SEED]) {
        if (msk_cli_count("validator", "--seed", opt[OPT_SEED], 0, 9007199254740992.0, &v)) return MSK_EXIT_USAGE;
        c->seed = (uint64_t)v;
    }
    if (opt[OPT_THREADS]) {
        if (msk_cli_count("validator", "--threads", opt[OPT_THREADS], 1, 1024, &v)) return MSK_EXIT_USAGE;
#ifdef _OPENMP
        omp_set_num_threads((int)v);
#endif
    }
    if (opt[OPT_THRESHOLDS] && parse_thresholds(opt[OPT_THRESHOLDS], c)) {
        fprintf(stderr, "validator: --thresholds: '%s' is not length=MM,moment=MM\n", opt[OPT_THRESHOLDS]);
        return MSK_EXIT_USAGE;
    }
    return 0;
}

/* The kinematically driven dynamic audit (needs walking and sprint motions):
 * dynamics.json, its plots, and a paragraph for the report. */
static int dynamic_audit(const msk_model *m, const char *const *opt, const audit_config *config, figure_list *figures,
                         char *html, size_t size, msk_error *err)
{
    html[0] = '\0';
    if (config->nmotion < 2) return MSK_OK;
    char params[4096];
    const char *shared = getenv("MSK_SHARED");
    snprintf(params, sizeof params, "%s/reference/muscle_parameters.tsv", shared && *shared ? shared : "../shared");
    dynamics_result d;
    if (dynamics_kinematic(m, opt[OPT_WEIGHTS], config->motions, opt[OPT_MUSCLE_PARAMETERS] ? opt[OPT_MUSCLE_PARAMETERS] : params,
                           config->seed, &d, err))
        return MSK_FAIL;
    char path[4200];
    snprintf(path, sizeof path, "%s/dynamics.json", opt[OPT_OUT]);
    FILE *f = fopen(path, "w");
    int status = f && dynamics_write_json(&d, f) == 0 ? MSK_OK : msk_error_set(err, "%s: cannot write", path);
    if (f && fclose(f) != 0) status = msk_error_set(err, "%s: cannot write", path);
    if (!status) status = dynamics_plots(&d, opt[OPT_OUT], figures, err);
    double worst = 0, worst_moment = 0;
    int worst_muscle = -1, worst_coord = -1;
    for (int c = 0; c < d.nmodel * d.nmotion; c++) {
        const dynamics_case *dc = &d.cases[c];
        for (int i = 0; i < d.ncompared; i++)
            if (dc->force_rel[i].rms > worst) { worst = dc->force_rel[i].rms; worst_muscle = d.compared[i]; }
        for (int k = 0; k < d.ncoord; k++)
            if (dc->moment[k].rms > worst_moment) { worst_moment = dc->moment[k].rms; worst_coord = d.coords[k]; }
    }
    snprintf(html, size,
             "<h2>Dynamic audit (kinematically driven)</h2>\n<p>De Groote 2016 muscle-tendon dynamics of %d muscles "
             "integrated with CVODES (BDF) along both motions for %d models, once with the core geometry and once with "
             "the networks (%.1f s). Largest RMS difference of tendon force: %.2f%% of F_iso' (%s); of joint moment: "
             "%.2f N m (%s). Details in <code>dynamics.json</code> and the plots below.</p>\n",
             d.ncompared, d.nmodel, d.seconds, 100 * worst, worst_muscle >= 0 ? MSK_NAME(m, m->muscles[worst_muscle].name) : "-",
             worst_moment, worst_coord >= 0 ? MSK_NAME(m, m->coords[worst_coord].name) : "-");
    dynamics_free(&d);
    return status;
}

static void print_outcome(const report_context *rc)
{
    const audit_result *r = rc->audit;
    int passed = 0;
    for (int i = 0; i < r->nmuscle; i++) passed += r->muscles[i].pass;
    fprintf(stderr, "validator: %d of %d muscles pass (%lld samples each, %.1f s); vetted list in %s/vetted.json\n",
            passed, r->nmuscle, (long long)r->samples, r->seconds, rc->weights_dir);
    int64_t outside, motion;
    int muscles;
    audit_outside_totals(r, &outside, &motion, &muscles);
    if (outside)
        fprintf(stderr, "validator: %lld test samples of %d muscles lie outside their network's training domain "
                        "(%lld along the motions; audit.tsv, column outside_domain)\n",
                (long long)outside, muscles, (long long)motion);
    for (int i = 0; i < r->nmuscle; i++)
        if (!r->muscles[i].pass)
            fprintf(stderr, "validator: FAILED %s: %s\n", MSK_NAME(rc->model, rc->model->muscles[r->muscles[i].muscle].name),
                    r->muscles[i].reason);
}

static int run_run(const char *const *opt, msk_error *err)
{
    audit_config config;
    int usage = parse_config(opt, &config);
    if (usage) return usage;
    msk_model *m = msk_osim_read(opt[OPT_MODEL], err);
    if (!m) return MSK_EXIT_ERROR;
    audit_result r;
    static figure_list figures;
    static char dynamics_html[4096];
    report_context rc = {m, opt[OPT_MODEL], "", opt[OPT_WEIGHTS], opt[OPT_OUT], &config, &r, &figures, dynamics_html, NULL};
    int status = msk_sha256_file(opt[OPT_MODEL], rc.model_sha256, err);
    if (!status) status = audit_run(m, opt[OPT_WEIGHTS], &config, &r, err);
    if (!status) status = report_vetted(&rc, err);
    if (!status) status = report_summary(&rc, err);
    if (!status) status = figures_write(m, &r, &config, opt[OPT_OUT], &figures, err);
    if (!status) status = dynamic_audit(m, opt, &config, &figures, dynamics_html, sizeof dynamics_html, err);
    /* ---- skeleton audit (dynamic audit part 2, skeleton.h): skeleton.json, its plots and a
     * paragraph after the dynamic audit's; needs the sprint motion (second of --motions). ---- */
    static char skeleton_html[65536]; /* with the contact audit's tables */
    skeleton_html[0] = '\0';
    rc.skeleton_html = skeleton_html;
    if (!status && config.nmotion >= 2)
        status = skeleton_report(m, opt[OPT_WEIGHTS], config.motions[1], NULL, opt[OPT_MUSCLE_PARAMETERS], opt[OPT_OUT],
                                 &figures, skeleton_html, sizeof skeleton_html, err);
    /* ---- end of the skeleton audit ---- */
    if (!status) status = report_html(&rc, err);
    int all_pass = 1;
    if (!status) {
        print_outcome(&rc);
        for (int i = 0; i < r.nmuscle; i++) all_pass &= r.muscles[i].pass;
    }
    audit_free(&r);
    msk_model_destroy(m);
    if (status) return MSK_EXIT_ERROR;
    if (!all_pass && !opt[OPT_ALLOW_PARTIAL]) {
        msk_error_set(err, "some muscles failed (listed above; see %s/index.html); --allow-partial accepts that",
                      opt[OPT_OUT]);
        return MSK_EXIT_ERROR;
    }
    return 0;
}

static const msk_cli_command commands[] = {
    {"run",
     "--model M.osim --weights weights/NAME/ --out reports/NAME/ [--test-models 200] [--poses 60] [--seed S] "
     "[--threads N] [--thresholds length=2,moment=3] [--motions WALK.mot,SPRINT.mot|none] "
     "[--muscle-parameters F.tsv] [--allow-partial]",
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT) | BIT(OPT_TEST_MODELS) | BIT(OPT_POSES) | BIT(OPT_SEED) |
         BIT(OPT_THREADS) | BIT(OPT_THRESHOLDS) | BIT(OPT_MOTIONS) | BIT(OPT_MUSCLE_PARAMETERS) |
         BIT(OPT_ALLOW_PARTIAL),
     BIT(OPT_MODEL) | BIT(OPT_WEIGHTS) | BIT(OPT_OUT), run_run},
};

int main(int argc, char **argv)
{
    msk_dataset_quiet_exit();
    static const msk_cli cli = {"validator", NOPT, option_names, BIT(OPT_ALLOW_PARTIAL), commands, 1,
                                "run: static audit of every muscle's network against the core geometry on fresh "
                                "models and poses; thresholds in mm on the RMSE of l_mt and of each moment arm.\n"};
    return msk_cli_main(&cli, argc, argv);
}
