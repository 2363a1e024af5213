/* trainer - command line of the training stage.
 *
 *   trainer run  --data data/NAME.h5 --out weights/NAME/ [--muscles a,b,...]
 *                [--epochs 1000] [--batch 64] [--hidden auto|N,N] [--threads N]
 *                [--seed S] [--lr 1e-3] [--moment-weight 1] [--resume] [--force]
 *   trainer eval --weights weights/NAME/ --input IN.tsv [--muscles a,b,...] [--strict]
 *
 * Exit status: 0 success, 1 error (one line on stderr), 2 bad usage. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/cli.h"
#include "msk/dataset.h"
#include "msk/mlp.h"
#include "msk/tsv.h"
#include "trainer.h"

enum {
    OPT_DATA, OPT_OUT, OPT_MUSCLES, OPT_EPOCHS, OPT_BATCH, OPT_HIDDEN, OPT_THREADS, OPT_SEED,
    OPT_LR, OPT_MOMENT_WEIGHT, OPT_WEIGHTS, OPT_INPUT,
    OPT_RESUME, OPT_FORCE, OPT_STRICT, /* flags: no value */
    NOPT
};
#define BIT(o) MSK_CLI_BIT(o)
#define FLAGS (BIT(OPT_RESUME) | BIT(OPT_FORCE) | BIT(OPT_STRICT))

static const char *const option_names[NOPT] = {
    "--data", "--out", "--muscles", "--epochs", "--batch", "--hidden", "--threads", "--seed",
    "--lr", "--moment-weight", "--weights", "--input", "--resume", "--force", "--strict",
};

/* "auto" (0, 0), "N,N" or "N" (both layers N). */
static int parse_hidden(const char *value, int *nh1, int *nh2)
{
    *nh1 = *nh2 = 0;
    if (strcmp(value, "auto") == 0) return 0;
    char buf[64];
    const char *comma = strchr(value, ',');
    int ok = strlen(value) < sizeof buf;
    double a = 0, b = 0;
    if (ok) {
        strcpy(buf, value);
        if (comma) buf[comma - value] = '\0';
        ok = msk_parse_double(buf, &a) == 0 && (!comma || msk_parse_double(comma + 1, &b) == 0);
        if (!comma) b = a;
    }
    ok = ok && a >= 1 && b >= 1 && a <= MSK_MLP_MAX_HIDDEN && b <= MSK_MLP_MAX_HIDDEN && a == (int)a &&
         b == (int)b;
    if (!ok) {
        fprintf(stderr, "trainer: --hidden: '%s' is not 'auto' or two widths N,N in [1, %d]\n", value,
                MSK_MLP_MAX_HIDDEN);
        return MSK_EXIT_USAGE;
    }
    *nh1 = (int)a;
    *nh2 = (int)b;
    return 0;
}

/* A finite number > 0 (or >= 0 with zero_ok). */
static int parse_real(const char *name, const char *value, int zero_ok, double *out)
{
    if (msk_parse_double(value, out) || !(*out > 0 || (zero_ok && *out == 0))) {
        fprintf(stderr, "trainer: %s: '%s' is not a %s number\n", name, value,
                zero_ok ? "non-negative" : "positive");
        return MSK_EXIT_USAGE;
    }
    return 0;
}

static int run_run(const char *const *opt, msk_error *err)
{
    trainer_run_options o = {opt[OPT_DATA], opt[OPT_OUT], opt[OPT_MUSCLES], 1000, 64, 0, 0, 0, 1,
                             1e-3, 1.0, opt[OPT_RESUME] != NULL, opt[OPT_FORCE] != NULL};
    double v;
    if (opt[OPT_EPOCHS]) {
        if (msk_cli_count("trainer", "--epochs", opt[OPT_EPOCHS], 1, 1e7, &v)) return MSK_EXIT_USAGE;
        o.epochs = (int)v;
    }
    if (opt[OPT_BATCH]) {
        if (msk_cli_count("trainer", "--batch", opt[OPT_BATCH], 1, 1e6, &v)) return MSK_EXIT_USAGE;
        o.batch = (int)v;
    }
    if (opt[OPT_THREADS]) {
        if (msk_cli_count("trainer", "--threads", opt[OPT_THREADS], 1, 1024, &v)) return MSK_EXIT_USAGE;
        o.threads = (int)v;
    }
    if (opt[OPT_SEED]) {
        if (msk_cli_count("trainer", "--seed", opt[OPT_SEED], 0, 9007199254740992.0, &v)) return MSK_EXIT_USAGE;
        o.seed = (uint64_t)v;
    }
    if (opt[OPT_HIDDEN] && parse_hidden(opt[OPT_HIDDEN], &o.nh1, &o.nh2)) return MSK_EXIT_USAGE;
    if (opt[OPT_LR] && parse_real("--lr", opt[OPT_LR], 0, &o.learning_rate)) return MSK_EXIT_USAGE;
    if (opt[OPT_MOMENT_WEIGHT] && parse_real("--moment-weight", opt[OPT_MOMENT_WEIGHT], 1, &o.moment_weight))
        return MSK_EXIT_USAGE;
    return trainer_run(&o, err) ? MSK_EXIT_ERROR : 0;
}

static int run_eval(const char *const *opt, msk_error *err)
{
    return trainer_eval(opt[OPT_WEIGHTS], opt[OPT_INPUT], opt[OPT_MUSCLES], opt[OPT_STRICT] != NULL, stdout, err) ? MSK_EXIT_ERROR : 0;
}

static const msk_cli_command commands[] = {
    {"run",
     "--data data/NAME.h5 --out weights/NAME/ [--muscles a,b,...] [--epochs 1000] [--batch 64] "
     "[--hidden auto|N,N] [--threads N] [--seed S] [--lr 1e-3] [--moment-weight 1] [--resume] [--force]",
     BIT(OPT_DATA) | BIT(OPT_OUT) | BIT(OPT_MUSCLES) | BIT(OPT_EPOCHS) | BIT(OPT_BATCH) | BIT(OPT_HIDDEN) |
         BIT(OPT_THREADS) | BIT(OPT_SEED) | BIT(OPT_LR) | BIT(OPT_MOMENT_WEIGHT) | BIT(OPT_RESUME) |
         BIT(OPT_FORCE),
     BIT(OPT_DATA) | BIT(OPT_OUT), run_run},
    {"eval",
     "--weights weights/NAME/ --input IN.tsv [--muscles a,b,...] [--strict]",
     BIT(OPT_WEIGHTS) | BIT(OPT_INPUT) | BIT(OPT_MUSCLES) | BIT(OPT_STRICT), BIT(OPT_WEIGHTS) | BIT(OPT_INPUT), run_eval},
};

static const char help[] =
    "\n"
    "run:  one network per muscle of the dataset (all, or --muscles) into OUT/<muscle>.h5,\n"
    "      then OUT/training.json and OUT/training.tsv. Existing weights are kept with\n"
    "      --resume when made from the same samples and settings (others are retrained),\n"
    "      overwritten with --force, and an error otherwise. --hidden auto: 8/12/16 units\n"
    "      for 1/2/>=3 coordinates. Results do not depend on --threads.\n"
    "eval: l_mt and moment arms of the networks (--muscles, or every OUT/*.h5 in the order\n"
    "      of OUT/training.tsv, then by name) in the format of sampler eval. IN.tsv: as for\n"
    "      sampler eval, columns are coordinates of the networks and scale.<body>.x|y|z;\n"
    "      a missing coordinate takes the model's default value (recorded with each network),\n"
    "      a missing factor is 1. Rows with an input outside\n"
    "      a network's training domain (recorded in its file) are counted on stderr with the\n"
    "      worst input; --strict makes that an error (exit 1).\n";

static const msk_cli cli = {"trainer", NOPT, option_names, FLAGS, commands,
                            (int)(sizeof commands / sizeof commands[0]), help};

int main(int argc, char **argv)
{
    msk_dataset_quiet_exit();
    return msk_cli_main(&cli, argc, argv);
}
