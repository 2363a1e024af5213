/* msk/dataset.h - the HDF5 file of geometry samples that `sampler run` writes
 * and the trainer and validator read. Schema: data/README.md.
 *
 * Serial libhdf5: one msk_dataset must only be used from one thread at a
 * time, and HDF5 calls of the whole process should come from one thread.
 * Objects are created with time tracking off so equal content gives equal
 * bytes. */
#ifndef MSK_DATASET_H
#define MSK_DATASET_H

#include <stdint.h>
#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MSK_DATASET_FORMAT "morphosim-geometry-samples"
#define MSK_DATASET_FORMAT_VERSION 2

typedef struct msk_dataset msk_dataset;

/* What the whole file records once. */
typedef struct msk_dataset_header {
    const char *program_version;
    const char *model_file;      /* the model's file name (no directories)  */
    const char *model_sha256;    /* hex digest of the model file's bytes    */
    const char *plan;            /* the plan's full text                    */
    uint64_t seed;
    int nmodel;
    int ngroup;                  /* factor groups, plan order               */
    const char *const *group_names;
    int nbody;                   /* model bodies incl. ground               */
    const char *const *body_names;
    const int *body_group;       /* nbody: group of each body, -1 = none    */
    const double *factors;       /* nmodel x (3 ngroup): <group>.x|y|z      */
} msk_dataset_header;

/* One muscle's group. Inputs: the factors of its bodies (x, y, z each,
 * bodies in model order) then its coordinates; outputs: l_mt then its
 * moment arms in coordinate order. */
typedef struct msk_dataset_muscle {
    const char *name;
    int64_t nsample;
    int nin, nout;
    const char *const *in_names;   /* scale.<body>.x|y|z ..., <coordinate>  */
    const char *const *in_units;   /* "1", "rad" or "m"                      */
    const char *const *out_names;  /* <m>.length, <m>.moment_arm.<coord>    */
    const double *default_length;  /* nmodel: l_mt at the default pose      */
    const double *domain_lo;       /* nin: the range each input was drawn   */
    const double *domain_hi;       /*      from (factors, pose ranges)      */
    const double *input_default;   /* nin: 1 for a factor, the coordinate's
                                      default value (NULL when writing: 1 and
                                      0; files without it read so)          */
} msk_dataset_muscle;

/* Programs that may be handed damaged files call this first: libhdf5 1.10
 * leaks on metadata checksum failures and then prints "infinite loop closing
 * library" at exit (HDF5 bug #3790); skipping its atexit clean-up keeps the
 * one-line error. Open files must be closed explicitly (they are). */
void msk_dataset_quiet_exit(void);

/* ---- writing ------------------------------------------------------------ */
/* Creates (truncates) path and writes the header objects. */
msk_dataset *msk_dataset_create(const char *path, const msk_dataset_header *h,
                                msk_error *err);
/* Adds a muscle group with datasets sized nsample; returns its index. */
int msk_dataset_add_muscle(msk_dataset *ds, const msk_dataset_muscle *mu,
                           msk_error *err);
/* Rows [row0, row0 + nrow) of a muscle: inputs nrow x nin, outputs
 * nrow x nout, model index per row. */
int msk_dataset_write_rows(msk_dataset *ds, int muscle, int64_t row0,
                           int64_t nrow, const double *inputs,
                           const double *outputs, const int32_t *model,
                           msk_error *err);
/* Closes; fails if the file could not be completed (e.g. disk full). */
int msk_dataset_close(msk_dataset *ds, msk_error *err);

/* ---- reading ------------------------------------------------------------ */
/* Opens and validates a file (format, version, shapes of every object);
 * foreign or damaged files are refused with a message naming the file and
 * the object. */
msk_dataset *msk_dataset_open(const char *path, msk_error *err);
int msk_dataset_nmuscle(const msk_dataset *ds);
int msk_dataset_find_muscle(const msk_dataset *ds, const char *name);
int msk_dataset_nmodel(const msk_dataset *ds);
uint64_t msk_dataset_seed(const msk_dataset *ds);
/* Header strings (valid until close): "program_version", "model_file",
 * "model_sha256", "plan". NULL if absent. */
const char *msk_dataset_attribute(const msk_dataset *ds, const char *name);
/* Description of muscle i (pointers valid until close; default_length too). */
const msk_dataset_muscle *msk_dataset_muscle_info(const msk_dataset *ds, int i);
/* Factor matrix nmodel x 3 ngroup and its column names (valid until close). */
const double *msk_dataset_factors(const msk_dataset *ds, int *ncol,
                                  const char *const **col_names);
/* Reads rows of muscle i into caller buffers (any may be NULL). */
int msk_dataset_read_rows(msk_dataset *ds, int muscle, int64_t row0,
                          int64_t nrow, double *inputs, double *outputs,
                          int32_t *model, msk_error *err);
/* The identity of muscle i's samples: SHA-256 over the number of models,
 * the muscle's name, column names and units, domain and every row (inputs,
 * outputs, model index; little-endian). Equal for equal samples whatever
 * the file's other muscles, header or path; reads all of the muscle's rows. */
int msk_dataset_samples_sha256(msk_dataset *ds, int muscle, char hex[65], msk_error *err);
void msk_dataset_close_read(msk_dataset *ds);

#ifdef __cplusplus
}
#endif
#endif
