/* cli.c - the programs' shared command line (msk/cli.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/cli.h"
#include "msk/tsv.h"

void msk_cli_usage(const msk_cli *cli, FILE *f)
{
    fprintf(f, "usage: %s --version\n", cli->program);
    for (int i = 0; i < cli->ncommand; i++)
        fprintf(f, "       %s %s %s\n", cli->program, cli->commands[i].name,
                cli->commands[i].synopsis);
}

static int usage_error(const msk_cli *cli, const msk_cli_command *c, const char *what,
                       const char *arg)
{
    fprintf(stderr, "%s %s: %s%s%s\n", cli->program, c->name, what, arg ? " " : "",
            arg ? arg : "");
    fprintf(stderr, "usage: %s %s %s\n", cli->program, c->name, c->synopsis);
    return MSK_EXIT_USAGE;
}

static int find_option(const msk_cli *cli, const char *name, size_t len)
{
    for (int o = 0; o < cli->nopt; o++)
        if (strlen(cli->option_names[o]) == len &&
            strncmp(cli->option_names[o], name, len) == 0)
            return o;
    return -1;
}

/* `--name value` or `--name=value`, each option at most once, no positional
 * arguments. Returns 0 or MSK_EXIT_USAGE (after printing why). */
static int parse_options(const msk_cli *cli, const msk_cli_command *c, int argc, char **argv,
                         const char **opt)
{
    for (int i = 0; i < argc; i++) {
        const char *arg = argv[i];
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        int o = strncmp(arg, "--", 2) == 0 ? find_option(cli, arg, len) : -1;
        if (o < 0 || !(c->allowed & MSK_CLI_BIT(o)))
            return usage_error(cli, c, "unexpected argument", arg);
        if (opt[o])
            return usage_error(cli, c, "option given twice:", cli->option_names[o]);
        if (cli->flags & MSK_CLI_BIT(o)) {
            if (eq) return usage_error(cli, c, "takes no value:", cli->option_names[o]);
            opt[o] = "1";
            continue;
        }
        const char *value = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : NULL);
        /* An empty value or the next option is a forgotten value, not a file
           name. */
        if (!value || !*value || (!eq && strncmp(value, "--", 2) == 0))
            return usage_error(cli, c, "missing value for", cli->option_names[o]);
        opt[o] = value;
    }
    for (int o = 0; o < cli->nopt; o++)
        if ((c->required & MSK_CLI_BIT(o)) && !opt[o])
            return usage_error(cli, c, "missing option", cli->option_names[o]);
    return 0;
}

int msk_cli_count(const char *program, const char *name, const char *value, double lo,
                  double hi, double *out)
{
    if (msk_parse_double(value, out) || *out < lo || *out > hi ||
        *out != (double)(long long)*out) {
        fprintf(stderr, "%s: %s: '%s' is not a whole number in [%.0f, %.0f]\n", program, name,
                value, lo, hi);
        return MSK_EXIT_USAGE;
    }
    return 0;
}

int msk_cli_main(const msk_cli *cli, int argc, char **argv)
{
    if (argc < 2) {
        msk_cli_usage(cli, stderr);
        return MSK_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("%s (morphosim) %s\n", cli->program, MSK_VERSION);
        return fflush(stdout) == 0 ? 0 : MSK_EXIT_ERROR;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        msk_cli_usage(cli, stdout);
        size_t n = cli->help ? strlen(cli->help) : 0;
        if (n) fputs(cli->help, stdout);
        if (n && cli->help[n - 1] != '\n') fputc('\n', stdout); /* never run into the prompt */
        return fflush(stdout) == 0 ? 0 : MSK_EXIT_ERROR;
    }
    const msk_cli_command *c = NULL;
    for (int i = 0; i < cli->ncommand && !c; i++)
        if (strcmp(cli->commands[i].name, argv[1]) == 0) c = &cli->commands[i];
    if (!c) {
        fprintf(stderr, "%s: unknown command '%s'\n", cli->program, argv[1]);
        msk_cli_usage(cli, stderr);
        return MSK_EXIT_USAGE;
    }
    const char *opt[MSK_CLI_MAX_OPTIONS] = {0};
    if (cli->nopt > MSK_CLI_MAX_OPTIONS) {
        fprintf(stderr, "%s: too many options defined\n", cli->program);
        return MSK_EXIT_ERROR;
    }
    if (parse_options(cli, c, argc - 2, argv + 2, opt))
        return MSK_EXIT_USAGE;

    /* Fully buffered: eval commands write many short fields. */
    static char outbuf[1 << 16];
    setvbuf(stdout, outbuf, _IOFBF, sizeof outbuf);

    msk_error err = {{0}};
    int status = c->run(opt, &err);
    if (status == MSK_EXIT_ERROR)
        fprintf(stderr, "%s %s: %s\n", cli->program, c->name,
                err.message[0] ? err.message : "failed (no message)");
    /* A full disk or closed pipe must not look like success. */
    if (fflush(stdout) != 0 || ferror(stdout)) {
        if (status == 0)
            fprintf(stderr, "%s %s: error writing standard output\n", cli->program, c->name);
        status = status ? status : MSK_EXIT_ERROR;
    }
    return status;
}
