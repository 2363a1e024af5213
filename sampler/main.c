/* sampler - command line of the sampling stage.
 *
 *   sampler info  --model M.osim [--generic G.osim] [--plan PLAN]
 *   sampler scale --model M.osim --scales S.tsv [--mass KG] --out scaled.osim
 *   sampler eval  --model M.osim --input IN.tsv [--muscles a,b,...] [--generic G.osim] [--plan PLAN]
 *                 [--moment-arms opensim|derivative] [--derivatives]
 *
 * --generic: take each muscle's coordinates and bodies from the generic model
 * (spec 3b) when M is a scaled model; --plan: by that plan's coordinate rule
 * and ranges (data/README.md, "Plans"), as `sampler run --plan` does.
 * eval --muscles may also name path forces (PathActuator, PathSpring, ...:
 * the `path_forces` section of info); without it eval prints muscles only.
 * eval --derivatives: the native geometry (msk/native_geometry.h) with its
 * exact dl/df, dR/dq and dR/df columns (muscles only; moment arms -dl/dq).
 *   sampler run   --model M.osim --out data/NAME.h5 [--models N] [--seed S]
 *                 [--threads N] [--muscles a,b,...] [--plan PLAN] [--resume] [--force]
 *   sampler export --data F.h5 --muscle NAME
 *
 * Exit status: 0 success, 1 error (one line on stderr), 2 bad usage or not
 * yet implemented. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/cli.h"
#include "msk/dataset.h"
#include "msk/tsv.h"
#include "run.h"
#include "sampler.h"

enum {
    OPT_MODEL, OPT_SCALES, OPT_MASS, OPT_OUT, OPT_INPUT, OPT_MUSCLES, OPT_GENERIC,
    OPT_MODELS, OPT_SEED, OPT_THREADS, OPT_PLAN, OPT_DATA, OPT_MUSCLE, OPT_MOMENT_ARMS,
    OPT_RESUME, OPT_FORCE, OPT_DERIVATIVES, /* flags: no value */
    NOPT
};
#define BIT(o) MSK_CLI_BIT(o)
#define FLAGS (BIT(OPT_RESUME) | BIT(OPT_FORCE) | BIT(OPT_DERIVATIVES))

static const char *const option_names[NOPT] = {
    "--model", "--scales", "--mass", "--out", "--input", "--muscles", "--generic",
    "--models", "--seed", "--threads", "--plan", "--data", "--muscle", "--moment-arms",
    "--resume", "--force", "--derivatives",
};

enum { EXIT_ERROR = MSK_EXIT_ERROR, EXIT_USAGE = MSK_EXIT_USAGE };

static int run_info(const char *const *opt, msk_error *err)
{
    return sampler_info(opt[OPT_MODEL], opt[OPT_GENERIC], opt[OPT_PLAN], stdout, err) ? EXIT_ERROR : 0;
}

static int run_scale(const char *const *opt, msk_error *err)
{
    double mass = 0;
    if (opt[OPT_MASS] &&
        (msk_parse_double(opt[OPT_MASS], &mass) || !(mass > 0))) {
        fprintf(stderr, "sampler scale: --mass: '%s' is not a positive number\n",
                opt[OPT_MASS]);
        return EXIT_USAGE;
    }
    return sampler_scale(opt[OPT_MODEL], opt[OPT_SCALES], mass, opt[OPT_OUT],
                         stdout, err) ? EXIT_ERROR : 0;
}

static int run_eval(const char *const *opt, msk_error *err)
{
    int derivatives = opt[OPT_DERIVATIVES] != NULL;
    const char *kind = opt[OPT_MOMENT_ARMS] ? opt[OPT_MOMENT_ARMS] : derivatives ? "derivative" : "opensim";
    if (strcmp(kind, "opensim") != 0 && strcmp(kind, "derivative") != 0) {
        fprintf(stderr, "sampler eval: --moment-arms: '%s' is not 'opensim' or 'derivative'\n", kind);
        return EXIT_USAGE;
    }
    if (derivatives && strcmp(kind, "derivative") != 0) {
        fprintf(stderr, "sampler eval: --derivatives gives moment arms as -dl/dq (--moment-arms derivative)\n");
        return EXIT_USAGE;
    }
    return sampler_eval(opt[OPT_MODEL], opt[OPT_GENERIC], opt[OPT_PLAN], opt[OPT_INPUT], opt[OPT_MUSCLES],
                        strcmp(kind, "derivative") == 0, derivatives, stdout, err) ? EXIT_ERROR : 0;
}

/* A whole number in [lo, hi] from an option value. */
static int parse_count(const char *name, const char *value, double lo, double hi, double *out)
{
    return msk_cli_count("sampler", name, value, lo, hi, out);
}

static int run_run(const char *const *opt, msk_error *err)
{
    run_options o = {opt[OPT_MODEL], opt[OPT_OUT], opt[OPT_PLAN], opt[OPT_MUSCLES], 0, 0, 1,
                     opt[OPT_RESUME] != NULL, opt[OPT_FORCE] != NULL};
    double v;
    if (opt[OPT_MODELS]) {
        if (parse_count("--models", opt[OPT_MODELS], 1, 1e6, &v)) return EXIT_USAGE;
        o.nmodel = (int)v;
    }
    if (opt[OPT_THREADS]) {
        if (parse_count("--threads", opt[OPT_THREADS], 1, 1024, &v)) return EXIT_USAGE;
        o.threads = (int)v;
    }
    if (opt[OPT_SEED]) {
        if (parse_count("--seed", opt[OPT_SEED], 0, 9007199254740992.0, &v)) return EXIT_USAGE;
        o.seed = (uint64_t)v;
    }
    return sampler_run(&o, err) ? EXIT_ERROR : 0;
}

static int run_export(const char *const *opt, msk_error *err)
{
    return sampler_export(opt[OPT_DATA], opt[OPT_MUSCLE], stdout, err) ? EXIT_ERROR : 0;
}

static const msk_cli_command commands[] = {
    {"info", "--model M.osim [--generic G.osim] [--plan PLAN]", BIT(OPT_MODEL) | BIT(OPT_GENERIC) | BIT(OPT_PLAN),
     BIT(OPT_MODEL), run_info},
    {"scale", "--model M.osim --scales S.tsv [--mass KG] --out scaled.osim",
     BIT(OPT_MODEL) | BIT(OPT_SCALES) | BIT(OPT_MASS) | BIT(OPT_OUT),
     BIT(OPT_MODEL) | BIT(OPT_SCALES) | BIT(OPT_OUT), run_scale},
    {"eval", "--model M.osim --input IN.tsv [--muscles a,b,...] [--generic G.osim] [--plan PLAN] "
             "[--moment-arms opensim|derivative] [--derivatives]",
     BIT(OPT_MODEL) | BIT(OPT_INPUT) | BIT(OPT_MUSCLES) | BIT(OPT_GENERIC) | BIT(OPT_PLAN) | BIT(OPT_MOMENT_ARMS) |
         BIT(OPT_DERIVATIVES),
     BIT(OPT_MODEL) | BIT(OPT_INPUT), run_eval},
    {"run",
     "--model M.osim --out data/NAME.h5 [--models N] [--seed S] [--threads N] [--muscles a,b,...] "
     "[--plan PLAN] [--resume] [--force]",
     BIT(OPT_MODEL) | BIT(OPT_OUT) | BIT(OPT_MODELS) | BIT(OPT_SEED) | BIT(OPT_THREADS) |
         BIT(OPT_MUSCLES) | BIT(OPT_PLAN) | BIT(OPT_RESUME) | BIT(OPT_FORCE),
     BIT(OPT_MODEL) | BIT(OPT_OUT), run_run},
    {"export", "--data F.h5 --muscle NAME", BIT(OPT_DATA) | BIT(OPT_MUSCLE),
     BIT(OPT_DATA) | BIT(OPT_MUSCLE), run_export},
};
#define NCOMMAND (sizeof commands / sizeof commands[0])

static const msk_cli cli = {"sampler", NOPT, option_names, FLAGS, commands, (int)NCOMMAND, NULL};

int main(int argc, char **argv)
{
    msk_dataset_quiet_exit();
    return msk_cli_main(&cli, argc, argv);
}
