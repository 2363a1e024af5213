/* test_train_kernel.c - the trainer's minibatch gradient (built here in
 * double) against central differences of its loss, and its loss against
 * msk_mlp on the same network: value, derivative targets, partial batches. */
#define KERNEL_REAL double
#define KERNEL_EXACT_TANH
#include "../trainer/kernel.c"

#include "msk/mlp.h"
#include "test_util.h"

static double reference_loss(const kernel_shape *s, const double *theta, int n, const double *z,
                             const double *t, const double *g, double lambda)
{
    msk_mlp *net = msk_mlp_create(s->nin, s->nh1, s->nh2, 0, NULL);
    msk_mlp_set_params(net, theta);
    double loss = 0.0, grad[MSK_MLP_MAX_IN];
    for (int b = 0; b < n; b++) {
        double y = msk_mlp_gradient(net, z + b * s->nin, grad);
        loss += (y - t[b]) * (y - t[b]);
        for (int k = 0; k < s->nc; k++) {
            double r = grad[s->coord[k]] - g[b * s->nc + k];
            loss += lambda / s->nc * r * r;
        }
    }
    msk_mlp_destroy(net);
    return loss / n;
}

static void check_shape(test_rng *rng, int nin, int nh1, int nh2, int nc, int batch, int n)
{
    int coord[8];
    for (int k = 0; k < nc; k++) coord[k] = nin - nc + k;
    kernel_shape s = {nin, nh1, nh2, nc, coord, batch};
    kernel_work *w = kernel_work_create(&s);
    int np = kernel_nparam(&s);
    double *theta = malloc(sizeof *theta * np), *grad = malloc(sizeof *grad * np);
    double *z = malloc(sizeof *z * n * nin), *t = malloc(sizeof *t * n), *g = malloc(sizeof *g * n * (nc + 1));
    for (int i = 0; i < np; i++) theta[i] = test_uniform(rng, -0.8, 0.8);
    for (int i = 0; i < n * nin; i++) z[i] = test_uniform(rng, -1.7, 1.7);
    for (int i = 0; i < n; i++) t[i] = test_uniform(rng, -1, 1);
    for (int i = 0; i < n * nc; i++) g[i] = test_uniform(rng, -1, 1);
    kernel_load(w, n, z, t, g);
    double lambda = 0.7, loss = kernel_loss(w, theta, lambda, grad);
    double ref = reference_loss(&s, theta, n, z, t, g, lambda);
    TEST_CHECK(fabs(loss - ref) < 1e-12 * (1 + ref), "loss %.15g vs msk_mlp %.15g", loss, ref);
    double worst = 0;
    for (int i = 0; i < np; i++) {
        double keep = theta[i], h = 1e-6;
        theta[i] = keep + h;
        double lp = kernel_loss(w, theta, lambda, NULL);
        theta[i] = keep - h;
        double lm = kernel_loss(w, theta, lambda, NULL);
        theta[i] = keep;
        double fd = (lp - lm) / (2 * h), err = fabs(fd - grad[i]);
        if (err > worst) worst = err;
        TEST_CHECK(err < 1e-7 * (1 + fabs(fd)), "shape %d-%d-%d nc %d: parameter %d: gradient %.12g, difference %.12g",
                   nin, nh1, nh2, nc, i, grad[i], fd);
    }
    printf("shape %d-%d-%d, %d derivative targets, %d of %d samples: loss %.6f, max gradient error %.2g\n",
           nin, nh1, nh2, nc, n, batch, loss, worst);
    free(theta); free(grad); free(z); free(t); free(g);
    kernel_work_destroy(w);
}

int main(void)
{
    test_rng rng = {5};
    check_shape(&rng, 7, 8, 8, 1, 16, 16);
    check_shape(&rng, 8, 12, 12, 2, 64, 37);
    check_shape(&rng, 9, 16, 16, 3, 64, 64);
    check_shape(&rng, 12, 16, 8, 4, 8, 5);
    check_shape(&rng, 3, 4, 5, 0, 8, 8);
    return test_finish("test_train_kernel");
}
