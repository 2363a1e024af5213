/* train.h - fitting one muscle's surrogate network (Sobolev loss, Adam). */
#ifndef TRAINER_TRAIN_H
#define TRAINER_TRAIN_H

#include <stdint.h>
#include "msk/error.h"
#include "msk/mlp.h"
#include "msk/weights.h"

typedef struct train_config {
    int epochs;                 /* 1000                                      */
    int batch;                  /* 64                                        */
    int nh1, nh2;               /* hidden layer widths                       */
    double learning_rate;       /* Adam step size at the start, 1e-3         */
    double final_lr_fraction;   /* cosine decay over the last half to this   */
    double moment_weight;       /* weight of the moment-arm MSE (normalised) */
    double validation_fraction; /* share of whole models held out, 0.1       */
    uint64_t seed;
} train_config;

/* One muscle's samples (from the dataset). */
typedef struct train_data {
    int64_t nsample;
    int nin, ncoord;            /* the last ncoord inputs are coordinates    */
    const double *inputs;       /* nsample x nin                             */
    const double *outputs;      /* nsample x (1 + ncoord): l_mt, moment arms */
    const int32_t *model;       /* nsample: model index, contiguous blocks   */
    int nmodel;
} train_data;

/* Called after every epoch (from the training thread). */
typedef void (*train_progress_fn)(void *ctx, int epoch, int epochs, double train_loss,
                                  double val_loss);

/* Trains one network. Deterministic given data, config and stream (use the
 * muscle's index in the model, so results do not depend on which muscles
 * are trained together or on thread count). Fills the training part of meta
 * (seed .. train_seconds); names and hashes are the caller's. */
msk_mlp *train_muscle(const train_data *d, const train_config *c, uint32_t stream,
                      msk_weights_meta *meta, train_progress_fn progress, void *ctx,
                      msk_error *err);

/* The paper's widths: 8 / 12 / 16 units for 1 / 2 / >= 3 coordinates. */
void train_auto_hidden(int ncoord, int *nh1, int *nh2);

#endif
