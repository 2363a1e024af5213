/* capacity_cmd.h - `optimizer capacity`: joint torque capacity of the generic
 * model and the bodies asked for (capacity.h), with the default protocol
 * (right hip, knee, ankle across the sampling ranges, De Groote 2016's
 * explicit module) and, when asked, the paper's (left side, the authors'
 * poses, the predictive simulations' muscle).
 *
 * OUT gets capacity.tsv (one row per model, protocol, coordinate, direction
 * and pose; the protocol and the number of muscles evaluated outside their
 * network's training domain in the last two columns), parameters.tsv,
 * models.tsv, skipped.tsv and one PNG per coordinate and direction
 * normalised by the generic model (capacity_<coord>_<dir>.png,
 * capacity_paper_<coord>_<dir>.png), and peaks.tsv: each model's largest
 * capacity per protocol, coordinate and direction over the poses, and its
 * ratio to the generic model's. */
#ifndef OPTIMIZER_CAPACITY_CMD_H
#define OPTIMIZER_CAPACITY_CMD_H

#include <stdio.h>

#include "msk/error.h"

/* A body to evaluate beside the generic one. */
typedef struct capacity_body {
    const char *name;
    const char *scales;               /* segment factors TSV; NULL: generic */
    const double *c_m;                /* volume factor per muscle; NULL: 1  */
} capacity_body;

typedef struct capacity_command_args {
    const char *model, *weights, *out;
    const char *scales, *volumes;     /* NULL: none                         */
    const char *muscle_parameters;    /* muscle_parameters.tsv              */
    const char *shared;               /* MSK_SHARED (the paper's bodies)    */
    int npose;                        /* per coordinate and direction       */
    int paper_bodies;                 /* --paper: uniform 0.85/1.15, sprint, marathon */
    int paper_protocol;               /* --protocol paper: its rows as well */
    int allow_extrapolation;
    const capacity_body *bodies;      /* after --scales / --volumes' body   */
    int nbodies;
    int paper_only;                   /* the paper's protocol alone         */
    FILE *summary;                    /* the summary lines; NULL: stdout    */
} capacity_command_args;

/* MSK_OK, or MSK_FAIL with err set (also when a solve did not converge). */
int capacity_command(const capacity_command_args *a, msk_error *err);

#endif
