/* sampler - command line of the sampling stage.
 *
 *   sampler info  --model M.osim [--generic G.osim]
 *   sampler scale --model M.osim --scales S.tsv [--mass KG] --out scaled.osim
 *   sampler eval  --model M.osim --input IN.tsv [--muscles a,b,...] [--generic G.osim]
 *
 * --generic: take each muscle's coordinates and bodies from the generic model
 * (spec 3b) when M is a scaled model.
 *   sampler run   --model M.osim --out data/NAME.h5 [--models N] [--seed S]
 *                 [--threads N] [--muscles a,b,...] [--plan PLAN] [--resume] [--force]
 *   sampler export --data F.h5 --muscle NAME
 *
 * Exit status: 0 success, 1 error (one line on stderr), 2 bad usage or not
 * yet implemented. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/dataset.h"
#include "msk/tsv.h"
#include "run.h"
#include "sampler.h"

enum {
    OPT_MODEL, OPT_SCALES, OPT_MASS, OPT_OUT, OPT_INPUT, OPT_MUSCLES, OPT_GENERIC,
    OPT_MODELS, OPT_SEED, OPT_THREADS, OPT_PLAN, OPT_DATA, OPT_MUSCLE,
    OPT_RESUME, OPT_FORCE, /* flags: no value */
    NOPT
};
#define FLAGS (BIT(OPT_RESUME) | BIT(OPT_FORCE))
#define BIT(o) (1u << (o))

static const char *const option_names[NOPT] = {
    "--model", "--scales", "--mass", "--out", "--input", "--muscles", "--generic",
    "--models", "--seed", "--threads", "--plan", "--data", "--muscle",
    "--resume", "--force",
};

enum { EXIT_ERROR = 1, EXIT_USAGE = 2 };

typedef struct command {
    const char *name;
    const char *synopsis;       /* options, for the usage message */
    unsigned allowed, required; /* BIT(OPT_...) masks */
    /* Returns an exit status; on EXIT_ERROR err holds the message. */
    int (*run)(const char *const *opt, msk_error *err);
} command;

static int run_info(const char *const *opt, msk_error *err)
{
    return sampler_info(opt[OPT_MODEL], opt[OPT_GENERIC], stdout, err) ? EXIT_ERROR : 0;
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
    return sampler_eval(opt[OPT_MODEL], opt[OPT_GENERIC], opt[OPT_INPUT],
                        opt[OPT_MUSCLES], stdout, err) ? EXIT_ERROR : 0;
}

/* A whole number in [lo, hi] from an option value. */
static int parse_count(const char *name, const char *value, double lo, double hi, double *out)
{
    if (msk_parse_double(value, out) || *out < lo || *out > hi || *out != (double)(long long)*out) {
        fprintf(stderr, "sampler: %s: '%s' is not a whole number in [%.0f, %.0f]\n", name, value, lo, hi);
        return EXIT_USAGE;
    }
    return 0;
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

static const command commands[] = {
    {"info", "--model M.osim [--generic G.osim]", BIT(OPT_MODEL) | BIT(OPT_GENERIC),
     BIT(OPT_MODEL), run_info},
    {"scale", "--model M.osim --scales S.tsv [--mass KG] --out scaled.osim",
     BIT(OPT_MODEL) | BIT(OPT_SCALES) | BIT(OPT_MASS) | BIT(OPT_OUT),
     BIT(OPT_MODEL) | BIT(OPT_SCALES) | BIT(OPT_OUT), run_scale},
    {"eval", "--model M.osim --input IN.tsv [--muscles a,b,...] [--generic G.osim]",
     BIT(OPT_MODEL) | BIT(OPT_INPUT) | BIT(OPT_MUSCLES) | BIT(OPT_GENERIC),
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

static void usage(FILE *f)
{
    fputs("usage: sampler --version\n", f);
    for (size_t i = 0; i < NCOMMAND; i++)
        fprintf(f, "       sampler %s %s\n", commands[i].name,
                commands[i].synopsis);
}

static int usage_error(const command *c, const char *what, const char *arg)
{
    fprintf(stderr, "sampler %s: %s%s%s\n", c->name, what, arg ? " " : "",
            arg ? arg : "");
    fprintf(stderr, "usage: sampler %s %s\n", c->name, c->synopsis);
    return EXIT_USAGE;
}

static int find_option(const char *name, size_t len)
{
    for (int o = 0; o < NOPT; o++)
        if (strlen(option_names[o]) == len &&
            strncmp(option_names[o], name, len) == 0)
            return o;
    return -1;
}

/* `--name value` or `--name=value`, each option at most once, no positional
 * arguments. Returns 0 or EXIT_USAGE (after printing why). */
static int parse_options(const command *c, int argc, char **argv,
                         const char **opt)
{
    for (int i = 0; i < argc; i++) {
        const char *arg = argv[i];
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        int o = strncmp(arg, "--", 2) == 0 ? find_option(arg, len) : -1;
        if (o < 0 || !(c->allowed & BIT(o)))
            return usage_error(c, "unexpected argument", arg);
        if (opt[o])
            return usage_error(c, "option given twice:", option_names[o]);
        if (FLAGS & BIT(o)) {
            if (eq) return usage_error(c, "takes no value:", option_names[o]);
            opt[o] = "1";
            continue;
        }
        const char *value = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : NULL);
        /* An empty value or the next option is a forgotten value, not a file
           name. */
        if (!value || !*value || (!eq && strncmp(value, "--", 2) == 0))
            return usage_error(c, "missing value for", option_names[o]);
        opt[o] = value;
    }
    for (int o = 0; o < NOPT; o++)
        if ((c->required & BIT(o)) && !opt[o])
            return usage_error(c, "missing option", option_names[o]);
    return 0;
}

static const command *find_command(const char *name)
{
    for (size_t i = 0; i < NCOMMAND; i++)
        if (strcmp(commands[i].name, name) == 0)
            return &commands[i];
    return NULL;
}

int main(int argc, char **argv)
{
    msk_dataset_quiet_exit();
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("sampler (morphosim) %s\n", MSK_VERSION);
        return 0;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(stdout);
        return 0;
    }
    const command *c = find_command(argv[1]);
    if (!c) {
        fprintf(stderr, "sampler: unknown command '%s'\n", argv[1]);
        usage(stderr);
        return EXIT_USAGE;
    }
    const char *opt[NOPT] = {0};
    if (parse_options(c, argc - 2, argv + 2, opt))
        return EXIT_USAGE;

    /* Fully buffered: eval writes many short fields. */
    static char outbuf[1 << 16];
    setvbuf(stdout, outbuf, _IOFBF, sizeof outbuf);

    msk_error err = {{0}};
    int status = c->run(opt, &err);
    if (status == EXIT_ERROR)
        fprintf(stderr, "sampler %s: %s\n", c->name,
                err.message[0] ? err.message : "failed (no message)");
    /* A full disk or closed pipe must not look like success. */
    if (fflush(stdout) != 0 || ferror(stdout)) {
        if (status == 0)
            fprintf(stderr, "sampler %s: error writing standard output\n",
                    c->name);
        status = status ? status : EXIT_ERROR;
    }
    return status;
}
