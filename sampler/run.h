/* run.h - `sampler run`: geometry samples of many scaled models into HDF5,
 * and `sampler export` of one muscle's samples as TSV. */
#ifndef SAMPLER_RUN_H
#define SAMPLER_RUN_H

#include <stdint.h>
#include <stdio.h>
#include "msk/error.h"

typedef struct run_options {
    const char *model_path;
    const char *out_path;
    const char *plan_path;   /* NULL: built-in plan                     */
    const char *muscles;     /* comma-separated, NULL: all              */
    int nmodel;              /* > 0 overrides the plan                  */
    int threads;             /* > 0 sets the OpenMP thread count        */
    uint64_t seed;
    int resume, force;
} run_options;

int sampler_run(const run_options *o, msk_error *err);

/* Writes the samples of one muscle as TSV: the input columns as `sampler
 * eval` reads them, then the output columns as it prints them. */
int sampler_export(const char *data_path, const char *muscle, FILE *out, msk_error *err);

#endif
