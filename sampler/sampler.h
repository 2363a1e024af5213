/* sampler.h - the sampler's subcommands, each callable without main(). */
#ifndef SAMPLER_H
#define SAMPLER_H

#include <stdio.h>
#include "msk/error.h"

/* Bodies, coordinates and muscles of a model, as tab-separated sections. */
int sampler_info(const char *model_path, FILE *out, msk_error *err);

/* Scales a model by a `body x y z` table; target_mass <= 0 keeps the segment
 * masses m0*|sx sy sz|. Writes the .osim to out_path, a summary to `out`. */
int sampler_scale(const char *model_path, const char *scales_path,
                  double target_mass, const char *out_path, FILE *out,
                  msk_error *err);

/* Lengths and moment arms for every row of input_path (coordinates and
 * scale.<body>.x|y|z columns). muscles: comma-separated names, or NULL for
 * all muscles in model order. */
int sampler_eval(const char *model_path, const char *input_path,
                 const char *muscles, FILE *out, msk_error *err);

#endif
