/* mlp_group.h - eight surrogate networks evaluated at once, one per vector
 * lane (private).
 *
 * The muscles' value path (muscles.c) needs l_mt and its gradient from every
 * network at every collocation point. One network at a time (mlp.c) runs
 * short loops over 8..16 units with a horizontal sum at the end; eight
 * networks side by side make every operation a whole 8-lane vector: lane l of
 * every array belongs to network l. The weights are interleaved at creation
 * and zero-padded to the group's largest shape, so padded inputs and units
 * add exact zeros (tanh 0 = 0 times a zero weight).
 *
 * Each lane performs the operations of msk_mlp_gradient (mlp.c) in the same
 * order (the same fused multiply-add chains, the same tanh, the final dot
 * product's fixed order of 8 slots), so l and the gradient are bit-identical
 * to it (tests/test_muscle_set.c checks this). */
#ifndef MSK_MLP_GROUP_H
#define MSK_MLP_GROUP_H

#include <stddef.h>

#include "msk/mlp.h"

#define MLP_GROUP_LANES 8

typedef struct mlp_group {
    int count;                 /* networks, lanes 0..count-1                  */
    int nin, nh1, nh2, nh2_pad; /* largest over the lanes; nh2_pad: to 8      */
    /* One aligned block, every entry 8 lanes: */
    double *in_mean, *in_scale; /* nin (padding: 0, 1)                        */
    double *grad_scale;         /* nin: out_scale / in_scale                   */
    double *w1;                 /* nh1 x nin: unit j, input k                  */
    double *b1;                 /* nh1                                         */
    double *w2;                 /* nh2 x nh1                                   */
    double *b2;                 /* nh2                                         */
    double *w3;                 /* nh2_pad                                     */
    double *b3, *out_mean, *out_scale; /* 1 each                              */
} mlp_group;

/* Interleaves count (1..8) networks; MSK_FAIL when out of memory. */
int mlp_group_init(mlp_group *g, const msk_mlp *const *nets, int count);
void mlp_group_free(mlp_group *g);

/* Doubles of workspace mlp_group_gradient needs. */
size_t mlp_group_work_size(const mlp_group *g);

/* l (8 lanes) at x (nin x 8; padded entries 0). */
void mlp_group_value(const mlp_group *g, const double *x, double *work, double *l);

/* l (8 lanes) and dl/dx of inputs k0..nin-1 (grad: (nin - k0) x 8) at x
 * (nin x 8; padded entries 0). */
void mlp_group_gradient(const mlp_group *g, const double *x, int k0, double *work, double *l, double *grad);

#endif
