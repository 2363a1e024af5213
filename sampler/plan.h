/* plan.h - what `sampler run` samples: number of models, the range of the
 * scale factors and how bodies share them (groups), the pose ranges and the
 * number of samples per muscle. Format: data/README.md ("Plans"). */
#ifndef SAMPLER_PLAN_H
#define SAMPLER_PLAN_H

#include "msk/model.h"

typedef struct sampler_plan {
    int nmodel;
    double factor_lo, factor_hi;
    int ngroup;
    char **group_names;      /* ngroup                                      */
    int *body_group;         /* nbody: group of each body, -1 = unscaled    */
    double *range_lo, *range_hi; /* ncoord, radians or metres               */
    unsigned char *has_range;    /* ncoord                                  */
    long samples[3];         /* per muscle with 1, 2, >= 3 coordinates      */
    char *text;              /* the effective plan, written as a plan file  */
} sampler_plan;

/* The built-in plan (the paper's), then the directives of `path` if not
 * NULL: `models`, `factors` and `samples` replace the defaults, `range`
 * lines override per coordinate, and the first `group` line drops the
 * default groups. Names are resolved against the model. */
int sampler_plan_load(sampler_plan *plan, const char *path, const msk_model *m,
                      msk_error *err);
void sampler_plan_free(sampler_plan *plan);

/* Overrides the number of models (command line), keeping text in step. */
int sampler_plan_set_models(sampler_plan *plan, const msk_model *m, int nmodel,
                            msk_error *err);

/* Samples for a muscle spanning ncoord coordinates. */
long sampler_plan_samples(const sampler_plan *plan, int ncoord);

/* The built-in plan's text. */
extern const char sampler_default_plan[];

#endif
