/* dynamics_cmd.h - `optimizer dynamics`: the skeleton's inverse dynamics
 * (msk/skeleton.h) on the rows of a TSV, the dynamics counterpart of
 * `sampler eval`, so that independent tools (OpenSim) can check it.
 *
 * IN.tsv columns: <coordinate>, <coordinate>.speed, <coordinate>.acceleration
 * (SI, rad) and scale.<body>.x|y|z (bodies of the model); a missing column is
 * 0, a missing factor 1, any other column an error naming it. Output on `out`:
 * a header, then one row per input row (%.17g) of every skeleton output in
 * layout order (tau, grf.r/l, grm.r/l, body origins, body_mass, height).
 * The Jacobian file (long form, written whole): `row output input value`,
 * row counted from 1, one line per non-zero entry (entries not listed are 0). */
#ifndef OPTIMIZER_DYNAMICS_CMD_H
#define OPTIMIZER_DYNAMICS_CMD_H

#include <stdio.h>

#include "msk/error.h"

typedef struct dynamics_command_args {
    const char *model, *input;
    const char *contact;     /* none (default), sprint, running          */
    const char *shape;       /* scaletool (default), paper               */
    const char *jacobian;    /* NULL: none                               */
    const char *spheres;     /* contact_spheres.tsv                      */
} dynamics_command_args;

int dynamics_command(const dynamics_command_args *a, FILE *out, msk_error *err);

#endif
