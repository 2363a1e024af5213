/* kernel.h - loss and gradient of one minibatch for the Sobolev-trained
 * surrogate (value and input-derivative targets), in `kernel_real` (float in
 * the trainer; the tests also build it with double to check the gradient
 * against finite differences).
 *
 * Network on normalised data: y = w3 . tanh(W2 tanh(W1 z + b1) + b2) + b3.
 * Loss per sample: (y - t)^2 + (lambda / nc) sum_k (dy/dz_{c_k} - g_k)^2,
 * averaged over the batch. Layouts are feature-major with the batch inner
 * (columns), so every inner loop runs over contiguous samples. */
#ifndef TRAINER_KERNEL_H
#define TRAINER_KERNEL_H

#include <stdint.h>

#ifndef KERNEL_REAL
#define KERNEL_REAL float
#endif
typedef KERNEL_REAL kernel_real;

typedef struct kernel_shape {
    int nin, nh1, nh2;
    int nc;                  /* derivative targets: inputs coord[0..nc)    */
    const int *coord;        /* input index of each target                 */
    int batch;               /* columns per channel (capacity)             */
} kernel_shape;

/* Parameter offsets in the flat vector (same order as msk_mlp_get_params). */
typedef struct kernel_params {
    kernel_real *w1, *b1, *w2, *b2, *w3, *b3;
} kernel_params;

typedef struct kernel_work kernel_work;

kernel_work *kernel_work_create(const kernel_shape *s);
void kernel_work_destroy(kernel_work *w);

int kernel_nparam(const kernel_shape *s);
kernel_params kernel_split(const kernel_shape *s, kernel_real *theta);

/* Loads n samples (n <= batch): z rows (n x nin, row-major), value targets
 * t (n), derivative targets g (n x nc). */
void kernel_load(kernel_work *w, int n, const kernel_real *z, const kernel_real *t,
                 const kernel_real *g);

/* Same for rows idx[0..n) of whole-set arrays z (rows of nin), t, g (rows of
 * nc): gathers straight into the batch layout. */
void kernel_load_rows(kernel_work *w, int n, const int64_t *idx, const kernel_real *z,
                      const kernel_real *t, const kernel_real *g);

/* Mean loss of the loaded samples; with grad non-NULL also its gradient
 * (nparam, overwritten). lambda: weight of the derivative term. */
double kernel_loss(kernel_work *w, const kernel_real *theta, double lambda,
                   kernel_real *grad);

#endif
