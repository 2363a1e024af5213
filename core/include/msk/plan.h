/* msk/plan.h - what `sampler run` samples (and the validator tests): number of models, the range of the
 * scale factors and how bodies share them (groups), the pose ranges and the
 * number of samples per muscle. Format: data/README.md ("Plans"). */
#ifndef MSK_PLAN_H
#define MSK_PLAN_H

#include "msk/model.h"
#include "msk/path.h"

typedef struct msk_plan {
    int nmodel;
    double factor_lo, factor_hi;
    int ngroup;
    char **group_names;      /* ngroup                                      */
    int *body_group;         /* nbody: group of each body, -1 = unscaled    */
    double *range_lo, *range_hi; /* ncoord, radians or metres               */
    unsigned char *has_range;    /* ncoord                                  */
    long samples[3];         /* per muscle with 1, 2, >= 3 coordinates      */
    msk_topology_rule topology_rule; /* `coordinate_rule ranges|default-pose` */
    char *text;              /* the effective plan, written as a plan file  */
} msk_plan;

/* The built-in plan (the paper's), then the directives of `path` if not
 * NULL: `models`, `factors` and `samples` replace the defaults, `range`
 * lines override per coordinate, and the first `group` line drops the
 * default groups. Names are resolved against the model. */
int msk_plan_load(msk_plan *plan, const char *path, const msk_model *m,
                      msk_error *err);
void msk_plan_free(msk_plan *plan);

/* Overrides the number of models (command line), keeping text in step. */
int msk_plan_set_models(msk_plan *plan, const msk_model *m, int nmodel,
                            msk_error *err);

/* Samples for a muscle spanning ncoord coordinates. */
long msk_plan_samples(const msk_plan *plan, int ncoord);

/* Ranges of the topology rule (msk_path_topology_rule): the plan's pose
 * range where it has one (p may be NULL), else the model's own range. */
void msk_plan_coordinate_ranges(const msk_plan *p, const msk_model *m, double *lo, double *hi);

/* The same with the built-in plan's `range` lines (those naming coordinates
 * of m; the built-in plan's groups need not fit m). */
void msk_plan_default_ranges(const msk_model *m, double *lo, double *hi);

/* Each muscle's coordinates (and bodies) of m by the plan's rule over its
 * ranges: what `sampler run` with this plan samples. */
int msk_plan_topology(const msk_plan *p, msk_model *m, msk_error *err);

/* The built-in plan's text. */
extern const char msk_plan_default_text[];

#endif
