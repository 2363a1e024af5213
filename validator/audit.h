/* audit.h - the static audit: every network against the core geometry on
 * models and poses it has never seen, per muscle and coordinate. */
#ifndef VALIDATOR_AUDIT_H
#define VALIDATOR_AUDIT_H

#include <stdint.h>
#include "msk/mlp.h"
#include "msk/model.h"
#include "msk/weights.h"

/* Error statistics of one output (l_mt or one moment arm), metres. Samples
 * within 1 degree of a conditional path point's switch are counted apart:
 * the path jumps there and a smooth network cannot follow. */
typedef struct audit_stats {
    int64_t n;
    double rmse, max, p95, p99, share_under_1mm;
    int64_t n_switch;
    double rmse_switch, max_switch;
} audit_stats;

/* Statistics of n errors e (m; |e| is used) with flag[i] != 0 marking
 * samples near a switch, which go to the *_switch fields only: RMSE, max,
 * p95 and p99 (nearest rank below: the sorted |e| at index
 * floor(q (m - 1)) of the m unflagged samples) and the share below 1 mm.
 * work holds n floats. */
void audit_statistics(const float *e, const unsigned char *flag, int64_t n, float *work, audit_stats *st);

typedef struct audit_muscle {
    int muscle;                    /* index in the model                  */
    int have_network;
    char weights_path[4096];
    char weights_sha256[65];
    msk_mlp *net;
    msk_weights_meta meta;
    int *source;                   /* per input: factor (b*3+axis) or -1-k for coordinate k */
    audit_stats length;            /* random poses and motion poses        */
    audit_stats moment[MSK_MLP_MAX_IN];
    audit_stats length_motion;     /* along the motions only               */
    audit_stats moment_motion[MSK_MLP_MAX_IN];
    double mirror_length, mirror_moment; /* max |net - twin net at mirrored inputs| */
    /* test samples with an input outside the network's training domain */
    int64_t outside, outside_motion;  /* all samples, the motion rows alone */
    int64_t outside_by_input[MSK_MLP_MAX_IN]; /* how often each input was the worst one */
    int twin;                      /* index into the audit list, -1 none  */
    int pass;
    char reason[512];
} audit_muscle;

typedef struct audit_config {
    int test_models;               /* random models (another seed)        */
    uint64_t seed;
    int poses_per_model;
    double length_threshold, moment_threshold; /* RMSE limits, metres     */
    int nmotion;                   /* .mot files whose rows are test poses */
    const char *const *motions;
} audit_config;

typedef struct audit_result {
    int nmuscle;
    audit_muscle *muscles;         /* model order                          */
    int nmodel;                    /* test models used                     */
    int64_t samples;               /* per muscle: poses x models + motion rows x motion models */
    int64_t motion_samples;        /* of which along the motions           */
    double seconds;
} audit_result;

/* Loads weights_dir/<muscle>.h5 for every muscle of the model (a missing or
 * damaged file fails the whole run only when it cannot be read at all: it is
 * an error naming the file), checks each network's inputs against the
 * muscle's spec 3b definition, then evaluates on the test set. */
int audit_run(const msk_model *generic, const char *weights_dir, const audit_config *c,
              audit_result *r, msk_error *err);
void audit_free(audit_result *r);

/* Test samples outside their network's training domain, over all muscles:
 * all of them, those along the motions, and how many muscles have any. */
void audit_outside_totals(const audit_result *r, int64_t *all, int64_t *motion, int *muscles);

#endif
