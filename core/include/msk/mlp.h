/* msk/mlp.h - the per-muscle surrogate network and its evaluator.
 *
 * l_mt(x) = out_mean + out_scale * y(z),  z = (x - in_mean) / in_scale,
 * y = w3 . tanh(W2 tanh(W1 z + b1) + b2) + b3.
 * x holds the factors of the muscle's bodies (x, y, z each, bodies in model
 * order) then its coordinates (the last ncoord inputs). Moment arms are the
 * network's own derivative, R = -dl_mt/dq, so l_mt, R and v_mt = -R^T qdot
 * are consistent by construction. Weights are row-major: W1 is nh1 x nin,
 * W2 nh2 x nh1. */
#ifndef MSK_MLP_H
#define MSK_MLP_H

#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MSK_MLP_MAX_IN 64
#define MSK_MLP_MAX_HIDDEN 256

typedef struct msk_mlp {
    int nin, nh1, nh2;
    int ncoord;              /* trailing inputs that are coordinates        */
    double *in_mean, *in_scale; /* nin                                      */
    double out_mean, out_scale;
    double *w1, *b1;         /* nh1 x nin, nh1                              */
    double *w2, *b2;         /* nh2 x nh1, nh2                              */
    double *w3, b3;          /* nh2                                         */
    /* Derived by msk_mlp_prepare (msk_mlp_set_params calls it): the weights
     * zero-padded to whole vectors, in the layouts the evaluator streams. */
    int nin_pad, nh1_pad, nh2_pad;
    double *packed;
} msk_mlp;

/* Allocates a network of the given shape (weights zero, normalisation
 * identity); NULL with err set for shapes outside the limits. */
msk_mlp *msk_mlp_create(int nin, int nh1, int nh2, int ncoord, msk_error *err);
msk_mlp *msk_mlp_copy(const msk_mlp *n);
void msk_mlp_destroy(msk_mlp *n);

/* Number of trainable parameters and their flat order: W1, b1, W2, b2, w3,
 * b3 (the order of msk_mlp_get/set_params and of the trainer's Adam state). */
int msk_mlp_nparam(const msk_mlp *n);
void msk_mlp_get_params(const msk_mlp *n, double *theta);
void msk_mlp_set_params(msk_mlp *n, const double *theta);

/* Refreshes the evaluator's packed copy after w1..b3 were written directly
 * (msk_mlp_set_params does this itself). The normalisation fields are read
 * as they are. */
void msk_mlp_prepare(msk_mlp *n);

/* Fails (naming the field) for a non-finite weight or normalisation, or a
 * non-positive scale. */
int msk_mlp_check(const msk_mlp *n, msk_error *err);

/* l_mt at x. */
double msk_mlp_value(const msk_mlp *n, const double *x);

/* l_mt and its gradient dl/dx (nin entries; may be NULL). */
double msk_mlp_gradient(const msk_mlp *n, const double *x, double *grad);

/* l_mt, gradient and Hessian d2l/dx2 (nin x nin, row-major, symmetric). */
double msk_mlp_hessian(const msk_mlp *n, const double *x, double *grad, double *hess);

/* Geometry in the terms of the optimizer, from one evaluation: l_mt, moment
 * arms R (ncoord), dl/ds (nin - ncoord), and if non-NULL the second
 * derivatives dR/dq (ncoord x ncoord) and dR/ds (ncoord x (nin - ncoord)). */
double msk_mlp_geometry(const msk_mlp *n, const double *x, double *moment_arms,
                        double *dl_ds, double *dR_dq, double *dR_ds);

#ifdef __cplusplus
}
#endif
#endif
