/* figures.h - the report's plots (PNG, libmskplot): per-muscle error
 * bars, l_mt and moment arm against a joint angle (reference vs network) at
 * uniform scales 0.85 / 1.0 / 1.15, and error heatmaps over two coordinates
 * for the worst muscles. */
#ifndef VALIDATOR_FIGURES_H
#define VALIDATOR_FIGURES_H

#include "audit.h"

#define FIGURES_MAX 64

typedef struct figure {
    char file[256];            /* relative to the report directory */
    char caption[512];
} figure;

typedef struct figure_list {
    int n;
    figure items[FIGURES_MAX];
} figure_list;

int figures_write(const msk_model *generic, const audit_result *r, const audit_config *c,
                  const char *out_dir, figure_list *list, msk_error *err);

#endif
