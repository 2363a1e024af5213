/* bench_trainer - training throughput of the C trainer on one muscle of a
 * dataset (train_muscle: Sobolev loss, Adam, batch 64, 1 thread), and the time
 * of evaluating all the dataset's muscle networks (l_mt, R, dl/ds) at one
 * point with msk_mlp_geometry. bench/bench_trainer.sh puts the first beside
 * PyTorch (bench/bench_trainer.py).
 *
 * Usage: bench_trainer [--data F.h5] [--muscle M] [--epochs E] [--hidden H1,H2]
 *                      [--lambda L] [--eval-seconds S] [--no-train] [--no-eval]
 *
 * Training: ntrain = the 90 % of the muscle's samples not held out for
 * validation. Two rates are printed: "steady" = ntrain x (E - 1) over the wall
 * time from the end of epoch 1 to the end of epoch E (per-epoch work only:
 * shuffle, gather, kernel, Adam, and the validation loss train_muscle computes
 * after every epoch); "overall" = ntrain x E over train_muscle's whole time
 * (adds normalising the data once and the final double-precision error
 * metrics over all samples). The lines starting "RESULT" are for the script. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "msk/progress.h"
#include "msk/rng.h"
#include "msk/dataset.h"
#include "msk/mlp.h"
#include "msk/weights.h"
#include "train.h"

#define NPOINT 64
#define EVAL_TARGET_US 20.0


typedef struct epoch_clock {
    double first, last;  /* end of epoch 1, end of the last epoch */
    int epochs_seen;
} epoch_clock;

static void on_epoch(void *ctx, int epoch, int epochs, double train_loss, double val_loss)
{
    (void)epochs;
    (void)train_loss;
    (void)val_loss;
    epoch_clock *c = ctx;
    double t = msk_seconds();
    if (epoch == 1) c->first = t;
    c->last = t;
    c->epochs_seen = epoch;
}

static int bench_training(msk_dataset *ds, const char *muscle, int epochs, int nh1, int nh2, double lambda)
{
    msk_error err;
    int mi = msk_dataset_find_muscle(ds, muscle);
    if (mi < 0) { fprintf(stderr, "bench_trainer: no muscle %s in the dataset\n", muscle); return 1; }
    const msk_dataset_muscle *mu = msk_dataset_muscle_info(ds, mi);
    int64_t ns = mu->nsample;
    double *in = malloc(sizeof *in * (size_t)ns * (size_t)mu->nin);
    double *out = malloc(sizeof *out * (size_t)ns * (size_t)mu->nout);
    int32_t *model = malloc(sizeof *model * (size_t)ns);
    if (!in || !out || !model) { fprintf(stderr, "bench_trainer: out of memory\n"); return 1; }
    if (msk_dataset_read_rows(ds, mi, 0, ns, in, out, model, &err) != MSK_OK) {
        fprintf(stderr, "bench_trainer: %s\n", err.message);
        return 1;
    }
    train_data d = {ns, mu->nin, mu->nout - 1, in, out, model, msk_dataset_nmodel(ds)};
    train_config c = {0};
    c.epochs = epochs;
    c.batch = 64;
    train_auto_hidden(d.ncoord, &c.nh1, &c.nh2);
    if (nh1 > 0) { c.nh1 = nh1; c.nh2 = nh2; }
    c.learning_rate = 1e-3;
    c.final_lr_fraction = 0.01;
    c.moment_weight = lambda;
    c.validation_fraction = 0.1;
    c.seed = 1;
    msk_weights_meta meta;
    memset(&meta, 0, sizeof meta);
    epoch_clock clk = {0, 0, 0};
    double t0 = msk_seconds();
    msk_mlp *net = train_muscle(&d, &c, (uint32_t)mi, &meta, on_epoch, &clk, &err);
    double total = msk_seconds() - t0;
    if (!net) { fprintf(stderr, "bench_trainer: %s\n", err.message); return 1; }
    double overall = (double)meta.ntrain * epochs / total;
    double steady = epochs > 1 ? (double)meta.ntrain * (epochs - 1) / (clk.last - clk.first) : overall;
    char shape[64];
    snprintf(shape, sizeof shape, "%d-%d-%d-1", d.nin, c.nh1, c.nh2);
    printf("training %s: shape %s, %d coordinates, %lld training samples (%lld validation), %d epochs, "
           "batch %d, lambda %g, 1 thread\n",
           muscle, shape, d.ncoord, (long long)meta.ntrain, (long long)meta.nval, epochs, c.batch, lambda);
    printf("  train_muscle %.3f s: steady %.0f samples/s/core (epochs 2..%d), overall %.0f samples/s/core "
           "(incl. set-up and final metrics); val RMSE l_mt %.3g m\n",
           total, steady, epochs, overall, meta.val_rmse_length);
    printf("RESULT train muscle=%s shape=%s ncoord=%d ntrain=%lld epochs=%d seconds=%.6f steady=%.1f overall=%.1f\n",
           muscle, shape, d.ncoord, (long long)meta.ntrain, epochs, total, steady, overall);
    msk_mlp_destroy(net);
    free(in);
    free(out);
    free(model);
    return 0;
}

/* 92 networks of the default training's shapes, random weights (nn.Linear's
 * init bounds), normalisation from the muscle's first NPOINT rows, which are
 * also the evaluation points. */
static int bench_evaluator(msk_dataset *ds, double seconds)
{
    msk_error err;
    int nm = msk_dataset_nmuscle(ds);
    msk_mlp **nets = calloc((size_t)nm, sizeof *nets);
    double **pts = calloc((size_t)nm, sizeof *pts);
    if (!nets || !pts) return 1;
    uint64_t draws = 0;
    int nparam_total = 0, ncoord_total = 0;
    for (int i = 0; i < nm; i++) {
        const msk_dataset_muscle *mu = msk_dataset_muscle_info(ds, i);
        int nc = mu->nout - 1, h1, h2;
        train_auto_hidden(nc, &h1, &h2);
        nets[i] = msk_mlp_create(mu->nin, h1, h2, nc, &err);
        pts[i] = malloc(sizeof(double) * NPOINT * (size_t)mu->nin);
        if (!nets[i] || !pts[i]) { fprintf(stderr, "bench_trainer: %s\n", err.message); return 1; }
        if (msk_dataset_read_rows(ds, i, 0, NPOINT, pts[i], NULL, NULL, &err) != MSK_OK) {
            fprintf(stderr, "bench_trainer: %s\n", err.message);
            return 1;
        }
        msk_mlp *n = nets[i];
        for (int k = 0; k < n->nin; k++) {
            double s = 0, q = 0;
            for (int p = 0; p < NPOINT; p++) { s += pts[i][p * n->nin + k]; q += pts[i][p * n->nin + k] * pts[i][p * n->nin + k]; }
            double m = s / NPOINT, v = q / NPOINT - m * m;
            n->in_mean[k] = m;
            n->in_scale[k] = v > 1e-24 ? sqrt(v) : 1.0;
        }
        n->out_mean = 0.3;
        n->out_scale = 0.05;
        int np = msk_mlp_nparam(n);
        double *theta = malloc(sizeof *theta * (size_t)np), *t = theta;
        int fan[6] = {n->nin, n->nin, h1, h1, h2, h2}, cnt[6] = {h1 * n->nin, h1, h2 * h1, h2, h2, 1};
        for (int part = 0; part < 6; part++)
            for (int k = 0; k < cnt[part]; k++) *t++ = (2.0 * msk_rng_next(7, &draws) - 1.0) / sqrt((double)fan[part]);
        msk_mlp_set_params(n, theta);
        free(theta);
        nparam_total += np;
        ncoord_total += nc;
    }
    double R[MSK_MLP_MAX_IN], dls[MSK_MLP_MAX_IN], dRq[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN],
        dRs[MSK_MLP_MAX_IN * MSK_MLP_MAX_IN];
    const char *label[3] = {"l_mt only (msk_mlp_value)", "l_mt, R, dl/ds (msk_mlp_geometry)",
                            "+ dR/dq, dR/ds (second derivatives)"};
    double us[3];
    volatile double sink = 0;
    for (int mode = 0; mode < 3; mode++) {
        long count = 0;
        double acc = 0, t0 = msk_seconds(), el;
        do {
            for (int p = 0; p < NPOINT; p++, count++)
                for (int i = 0; i < nm; i++) {
                    const double *x = pts[i] + p * nets[i]->nin;
                    if (mode == 0) acc += msk_mlp_value(nets[i], x);
                    else if (mode == 1) acc += msk_mlp_geometry(nets[i], x, R, dls, NULL, NULL) + R[0] + dls[0];
                    else acc += msk_mlp_geometry(nets[i], x, R, dls, dRq, dRs) + dRq[0] + dRs[0];
                }
            el = msk_seconds() - t0;
        } while (el < seconds / 3);
        sink += acc;
        us[mode] = el / (double)count * 1e6;
    }
    (void)sink;
    printf("evaluator: %d networks (%d parameters, %d moment arms), one point, 1 core\n", nm, nparam_total,
           ncoord_total);
    for (int mode = 0; mode < 3; mode++)
        printf("  %-40s %8.2f us per full evaluation%s\n", label[mode], us[mode],
               mode == 1 ? "   (target <= 20 us)" : "");
    printf("RESULT eval networks=%d value_us=%.3f geometry_us=%.3f second_us=%.3f target_us=%.1f\n", nm, us[0], us[1],
           us[2], EVAL_TARGET_US);
    for (int i = 0; i < nm; i++) { msk_mlp_destroy(nets[i]); free(pts[i]); }
    free(nets);
    free(pts);
    return 0;
}

static int usage(void)
{
    fputs("usage: bench_trainer [--data F.h5] [--muscle M] [--epochs E] [--hidden H1,H2] [--lambda L]\n"
          "                     [--eval-seconds S] [--no-train] [--no-eval]\n", stderr);
    return 2;
}

int main(int argc, char **argv)
{
    const char *data = "data/hamner_default.h5", *muscle = "soleus_l";
    int epochs = 5, nh1 = 0, nh2 = 0, train = 1, eval = 1;
    double lambda = 1.0, eval_seconds = 3.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--no-train")) train = 0;
        else if (!strcmp(a, "--no-eval")) eval = 0;
        else if (!v) return usage();
        else if (!strcmp(a, "--data")) data = v, i++;
        else if (!strcmp(a, "--muscle")) muscle = v, i++;
        else if (!strcmp(a, "--epochs")) epochs = atoi(v), i++;
        else if (!strcmp(a, "--lambda")) lambda = atof(v), i++;
        else if (!strcmp(a, "--eval-seconds")) eval_seconds = atof(v), i++;
        else if (!strcmp(a, "--hidden")) {
            if (sscanf(v, "%d,%d", &nh1, &nh2) != 2 || nh1 < 1 || nh2 < 1) return usage();
            i++;
        } else return usage();
    }
    if (epochs < 1) return usage();
    msk_dataset_quiet_exit();
    msk_error err;
    msk_dataset *ds = msk_dataset_open(data, &err);
    if (!ds) { fprintf(stderr, "bench_trainer: %s\n", err.message); return 1; }
    int rc = 0;
    if (train) rc = bench_training(ds, muscle, epochs, nh1, nh2, lambda);
    if (!rc && eval) rc = bench_evaluator(ds, eval_seconds);
    msk_dataset_close_read(ds);
    return rc;
}
