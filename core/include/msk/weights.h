/* msk/weights.h - one trained surrogate network per file (HDF5), with what
 * it was trained on and how well it did. Format: weights/README.md. */
#ifndef MSK_WEIGHTS_H
#define MSK_WEIGHTS_H

#include <stddef.h>
#include <stdint.h>
#include "msk/error.h"
#include "msk/mlp.h"
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MSK_WEIGHTS_FORMAT "morphosim-muscle-network"
#define MSK_WEIGHTS_FORMAT_VERSION 2
#define MSK_WEIGHTS_NAME_MAX 128

typedef struct msk_weights_meta {
    char muscle[MSK_WEIGHTS_NAME_MAX];
    int nin, ncoord;
    char in_names[MSK_MLP_MAX_IN][MSK_WEIGHTS_NAME_MAX];   /* scale.<body>.x ..., coordinates */
    char out_names[MSK_MLP_MAX_IN + 1][MSK_WEIGHTS_NAME_MAX]; /* <m>.length, <m>.moment_arm.<c> */
    char program_version[32];
    char dataset_file[256];     /* the dataset's file name (for people)    */
    char dataset_sha256[65];    /* of the dataset file                     */
    char samples_sha256[65];    /* of the muscle's samples: the identity   */
                                /* (msk_dataset_samples_sha256)            */
    char model_file[256];       /* the dataset's model_file (a file name)  */
    char model_sha256[65];      /* the dataset's model_sha256              */
    /* the training domain: the range each input's samples were drawn from */
    double domain_lo[MSK_MLP_MAX_IN], domain_hi[MSK_MLP_MAX_IN];
    /* each input's value where a caller does not give it: 1 for a factor,
       the model's default value for a coordinate (/input_defaults) */
    double input_default[MSK_MLP_MAX_IN];
    /* training set-up */
    uint64_t seed;
    int epochs, batch, best_epoch;
    double learning_rate, moment_weight;
    int64_t ntrain, nval;       /* samples                                 */
    int nval_models;            /* models held out for validation          */
    /* validation metrics (held-out models), metres */
    double val_rmse_length, val_max_length;
    double val_rmse_moment[MSK_MLP_MAX_IN]; /* per coordinate             */
    double val_max_moment[MSK_MLP_MAX_IN];
    double train_rmse_length;
    double train_rmse_moment[MSK_MLP_MAX_IN];
    double train_seconds;
} msk_weights_meta;

/* Writes network and metadata to path (temporary file, then rename). */
int msk_weights_save(const char *path, const msk_mlp *n, const msk_weights_meta *meta,
                     msk_error *err);

/* Reads and checks a weights file: format and version, shapes consistent
 * with the metadata, all numbers finite (msk_mlp_check). meta may be NULL.
 * Damaged or foreign files give one line naming the file and the object. */
msk_mlp *msk_weights_load(const char *path, msk_weights_meta *meta, msk_error *err);

/* Inputs of x (meta->nin values) outside the training domain: their
 * number; *worst (if any) the one farthest outside relative to its domain's
 * width, and *by how far outside it lies (in its units). */
int msk_weights_outside(const msk_weights_meta *meta, const double *x, int *worst, double *by);

/* "scale.femur_l.x = 3 outside its domain [0.8, 1.2]" for input i at value
 * v; angles in rad. */
void msk_weights_describe_input(const msk_weights_meta *meta, int i, double v, char *buf, size_t size);

/* Where a muscle's network inputs come from (spec 3b): the factors of its
 * bodies (x, y, z each, bodies in model order) then its coordinates.
 * source[i] = body * 3 + axis for a scale factor, -1 - k for coordinate k.
 * Returns the number of inputs; names (if non-NULL) get scale.<body>.<axis>
 * and the coordinate names. */
int msk_weights_inputs(const msk_model *m, int muscle, char (*names)[MSK_WEIGHTS_NAME_MAX], int *source);

/* 1 when meta belongs to the muscle and has exactly those inputs (then
 * source is filled, MSK_MLP_MAX_IN entries at most), else 0. */
int msk_weights_match(const msk_model *m, int muscle, const msk_weights_meta *meta, int *source);

/* The network input vector from per-body factors (nbody x 3) and pose q. */
void msk_weights_gather(const int *source, int n, const double *factors, const double *q, double *x);

#ifdef __cplusplus
}
#endif
#endif
