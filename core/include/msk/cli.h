/* msk/cli.h - the command line shared by the programs:
 *
 *   PROGRAM --version | --help | COMMAND [--name value | --name=value | --flag] ...
 *
 * Each option at most once, no positional arguments; an empty value or a
 * value starting with "--" (without '=') counts as a missing value. Exit
 * status: 0 success, 1 error (the command's msk_error, one line on stderr),
 * 2 bad usage (the reason and the command's synopsis on stderr). */
#ifndef MSK_CLI_H
#define MSK_CLI_H

#include <stdint.h>
#include <stdio.h>
#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { MSK_EXIT_ERROR = 1, MSK_EXIT_USAGE = 2 };

#define MSK_CLI_BIT(o) ((uint64_t)1 << (o))
#define MSK_CLI_MAX_OPTIONS 64

typedef struct msk_cli_command {
    const char *name;
    const char *synopsis;        /* options, for the usage message          */
    uint64_t allowed, required;  /* MSK_CLI_BIT(option index) masks         */
    /* opt[i]: value of option i, "1" for a given flag, NULL if absent.
       Returns an exit status; on MSK_EXIT_ERROR err holds the message. */
    int (*run)(const char *const *opt, msk_error *err);
} msk_cli_command;

typedef struct msk_cli {
    const char *program;                /* "sampler"                      */
    int nopt;                           /* <= MSK_CLI_MAX_OPTIONS         */
    const char *const *option_names;    /* nopt: "--model", ...           */
    uint64_t flags;                     /* options that take no value     */
    const msk_cli_command *commands;
    int ncommand;
    const char *help;                   /* printed after the usage lines by
                                           --help; may be NULL            */
} msk_cli;

/* Parses argv, runs the command with stdout fully buffered, prints its error
 * as "PROGRAM COMMAND: message" and turns a failed write of stdout into an
 * error. Returns the exit status. */
int msk_cli_main(const msk_cli *cli, int argc, char **argv);

/* Usage lines of every command on f. */
void msk_cli_usage(const msk_cli *cli, FILE *f);

/* A whole number in [lo, hi] from an option's value; otherwise prints
 * "PROGRAM: NAME: 'VALUE' is not a whole number in [lo, hi]" and returns
 * MSK_EXIT_USAGE. */
int msk_cli_count(const char *program, const char *name, const char *value, double lo,
                  double hi, double *out);

#ifdef __cplusplus
}
#endif
#endif
