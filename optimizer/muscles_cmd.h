/* muscles_cmd.h - `optimizer muscles`: the predictive simulations' muscles,
 * metabolic rates and joint torques (msk/muscles.h) on the rows of a TSV,
 * with the vetted networks of weights/NAME/ as the geometry.
 *
 * IN.tsv columns (any subset, each at most once): <coordinate>,
 * <coordinate>.speed (SI, rad), scale.<body>.x|y|z, and per muscle
 * <muscle>.activation (in [0, 1]), <muscle>.tendon_force (normalised),
 * <muscle>.tendon_force_rate (1/s), <muscle>.volume_factor. Absent columns:
 * 0 for coordinates, speeds and tendon force rates, 1 for factors and volume
 * factors, 0.1 for activations and tendon forces (the spec's initial guess).
 * A row whose network inputs leave a network's training domain is an error
 * unless allow_extrapolation. Output on `out`: a header and one row per
 * input row of every output (per muscle fiber_length, fiber_velocity,
 * tendon_force (N), equilibrium_residual, metabolic_rate (W); per coordinate
 * muscle_torque, passive_torque, total_torque; metabolic_rate), %.17g. The
 * Jacobian file: the non-zero entries of the set's sparse pattern in long
 * form `row output input value`, written whole. */
#ifndef OPTIMIZER_MUSCLES_CMD_H
#define OPTIMIZER_MUSCLES_CMD_H

#include <stdio.h>

#include "msk/error.h"

typedef struct muscles_command_args {
    const char *model, *weights, *input;
    const char *gait;                 /* sprint (default) or running        */
    const char *jacobian;             /* NULL: none                         */
    const char *muscle_parameters;    /* muscle_parameters.tsv              */
    const char *joint_limits;         /* joint_limit_torques.tsv            */
    int allow_extrapolation;
} muscles_command_args;

int muscles_command(const muscles_command_args *a, FILE *out, msk_error *err);

#endif
