/* report.h - what the validator writes: weights/NAME/vetted.json (the
 * networks later stages may use), reports/NAME/summary.json, audit.tsv and
 * index.html. */
#ifndef VALIDATOR_REPORT_H
#define VALIDATOR_REPORT_H

#include "audit.h"
#include "figures.h"
#include "msk/model.h"

typedef struct report_context {
    const msk_model *model;
    const char *model_path;
    char model_sha256[65];
    const char *weights_dir;
    const char *out_dir;
    const audit_config *config;
    const audit_result *audit;
    const figure_list *figures;    /* plots to show, may be NULL          */
    const char *dynamics_html;     /* paragraph on the dynamic audit, or NULL */
    const char *skeleton_html;     /* paragraph on the skeleton audit (skeleton.h), or NULL */
} report_context;

int report_vetted(const report_context *c, msk_error *err);
int report_summary(const report_context *c, msk_error *err);
int report_html(const report_context *c, msk_error *err);

/* Writes path through a temporary file and rename; writer returns 0 or -1. */
int report_write_file(const char *path, int (*writer)(const report_context *, FILE *),
                      const report_context *c, msk_error *err);

#endif
