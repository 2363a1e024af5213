/* trainer.h - the trainer's subcommands, each callable without main(). */
#ifndef TRAINER_H
#define TRAINER_H

#include <stdint.h>
#include <stdio.h>
#include "msk/error.h"

typedef struct trainer_run_options {
    const char *data_path;    /* data/NAME.h5                              */
    const char *out_dir;      /* weights/NAME/ (created if missing)        */
    const char *muscles;      /* comma-separated, NULL: all of the dataset */
    int epochs, batch;
    int nh1, nh2;             /* hidden widths; 0: auto per muscle         */
    int threads;              /* > 0 sets the OpenMP thread count          */
    uint64_t seed;
    double learning_rate, moment_weight;
    int resume, force;
} trainer_run_options;

/* Trains one network per selected muscle of the dataset into
 * OUT/<muscle>.h5, then writes OUT/training.json and OUT/training.tsv. */
int trainer_run(const trainer_run_options *o, msk_error *err);

/* The networks' l_mt and moment arms for every row of input_path, in the
 * format of `sampler eval`. muscles: comma-separated, or NULL for every
 * network of the directory (order of its training.tsv, then by name). */
int trainer_eval(const char *weights_dir, const char *input_path, const char *muscles, int strict,
                 FILE *out, msk_error *err);

/* FNV-1a (32 bit) of a muscle's name: its random stream in training, so a
 * network does not depend on which other muscles are trained with it. */
uint32_t trainer_muscle_stream(const char *name);

/* "DIR/NAME.h5" (one slash between), malloc'ed; NULL when out of memory. */
char *trainer_weights_path(const char *dir, const char *muscle);

#endif
