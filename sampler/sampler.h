/* sampler.h - the sampler's subcommands, each callable without main(). */
#ifndef SAMPLER_H
#define SAMPLER_H

#include <stdio.h>
#include "msk/error.h"

#include "msk/model.h"

/* Reads model_path; with generic_path non-NULL its muscles take their
 * coordinates and bodies from that (generic) model, as spec 3b defines them,
 * instead of from the file's own moment arms (which differ once scaled);
 * with plan_path non-NULL by that plan's coordinate rule and ranges (as
 * `sampler run --plan` samples them) instead of the built-in plan's. */
msk_model *sampler_read_model(const char *model_path, const char *generic_path, const char *plan_path,
                              msk_error *err);

/* Bodies, coordinates and muscles of a model, as tab-separated sections. */
int sampler_info(const char *model_path, const char *generic_path, const char *plan_path, FILE *out,
                 msk_error *err);

/* Scales a model by a `body x y z` table; target_mass <= 0 keeps the segment
 * masses m0*|sx sy sz|. Writes the .osim to out_path, a summary to `out`. */
int sampler_scale(const char *model_path, const char *scales_path,
                  double target_mass, const char *out_path, FILE *out,
                  msk_error *err);

/* Lengths and moment arms for every row of input_path (coordinates and
 * scale.<body>.x|y|z columns). muscles: comma-separated names, or NULL for
 * all muscles in model order. Moment arms as OpenSim's computeMomentArm
 * reports them (msk_path_opensim_moment_arms), or with derivative -dl/dq,
 * the datasets' (they differ for BallJoint and FreeJoint rotations only).
 * derivatives: the native geometry (msk/native_geometry.h) with its exact
 * dl/df, dR/dq, dR/df columns (muscles only; moment arms -dl/dq). */
int sampler_eval(const char *model_path, const char *generic_path, const char *plan_path,
                 const char *input_path, const char *muscles, int derivative, int derivatives, FILE *out,
                 msk_error *err);

#endif
