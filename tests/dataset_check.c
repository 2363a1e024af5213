/* dataset_check - checks a `sampler run` file: every input within its
 * bounds (factors in [0.8, 1.2], coordinates in the running ranges of the
 * reference implementation), model indices in contiguous blocks, positive
 * default lengths, and uniformity (chi-square, 10 bins) of the factor matrix
 * and of every coordinate column.
 * Usage: dataset_check FILE.h5 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/dataset.h"
#include "test_util.h"

#define BINS 10
/* chi-square 99.99% quantile for 9 degrees of freedom */
#define CHI2_LIMIT 33.7

static double chi_square(const long *count, long n)
{
    double expected = (double)n / BINS, chi2 = 0.0;
    for (int b = 0; b < BINS; b++) chi2 += (count[b] - expected) * (count[b] - expected) / expected;
    return chi2;
}

static void bin(long *count, double v, double lo, double hi)
{
    int b = (int)((v - lo) / (hi - lo) * BINS);
    count[b < 0 ? 0 : (b >= BINS ? BINS - 1 : b)]++;
}

static void check_factors(const msk_dataset *ds)
{
    int ncol;
    const char *const *names;
    const double *f = msk_dataset_factors(ds, &ncol, &names);
    int nm = msk_dataset_nmodel(ds);
    long count[BINS] = {0};
    for (long i = 0; i < (long)nm * ncol; i++) {
        TEST_CHECK(f[i] >= 0.8 && f[i] <= 1.2, "factor %s of model %ld = %g", names[i % ncol], i / ncol, f[i]);
        bin(count, f[i], 0.8, 1.2);
    }
    double chi2 = chi_square(count, (long)nm * ncol);
    printf("factors: %d models x %d columns in [0.8, 1.2], chi-square %.1f (limit %.1f)\n", nm, ncol, chi2, CHI2_LIMIT);
    TEST_CHECK(chi2 < CHI2_LIMIT, "factor matrix not uniform: chi-square %.1f", chi2);
}

static void check_muscle(msk_dataset *ds, int i)
{
    const msk_dataset_muscle *mu = msk_dataset_muscle_info(ds, i);
    int nm = msk_dataset_nmodel(ds);
    double *in = malloc(sizeof *in * (size_t)(mu->nsample * mu->nin));
    double *out = malloc(sizeof *out * (size_t)(mu->nsample * mu->nout));
    int32_t *model = malloc(sizeof *model * (size_t)mu->nsample);
    msk_error err;
    TEST_CHECK(msk_dataset_read_rows(ds, i, 0, mu->nsample, in, out, model, &err) == 0, "read: %s", err.message);
    for (int64_t r = 0; r < mu->nsample; r++) {
        TEST_CHECK(model[r] >= 0 && model[r] < nm && (r == 0 || model[r] >= model[r - 1]),
                   "%s row %ld: model index %d out of order", mu->name, (long)r, model[r]);
        TEST_CHECK(out[r * mu->nout] > 0.0, "%s row %ld: length %g", mu->name, (long)r, out[r * mu->nout]);
    }
    for (int m = 0; m < nm; m++)
        TEST_CHECK(mu->default_length[m] > 0.0, "%s: default length of model %d is %g", mu->name, m, mu->default_length[m]);
    for (int c = 0; c < mu->nin; c++) {
        double lo = 0.8, hi = 1.2;
        int is_factor = strncmp(mu->in_names[c], "scale.", 6) == 0;
        if (!is_factor && !test_running_range(mu->in_names[c], &lo, &hi)) {
            TEST_CHECK(0, "%s: no running range for column %s", mu->name, mu->in_names[c]);
            continue;
        }
        long count[BINS] = {0};
        for (int64_t r = 0; r < mu->nsample; r++) {
            double v = in[r * mu->nin + c];
            TEST_CHECK(v >= lo && v <= hi, "%s row %ld: %s = %g outside [%g, %g]", mu->name, (long)r,
                       mu->in_names[c], v, lo, hi);
            bin(count, v, lo, hi);
        }
        if (is_factor) continue; /* one value per model: tested on the matrix */
        double chi2 = chi_square(count, (long)mu->nsample);
        printf("%s %s: %ld samples in [%.4f, %.4f], chi-square %.1f\n", mu->name, mu->in_names[c],
               (long)mu->nsample, lo, hi, chi2);
        TEST_CHECK(chi2 < CHI2_LIMIT, "%s %s not uniform: chi-square %.1f", mu->name, mu->in_names[c], chi2);
    }
    free(in);
    free(out);
    free(model);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: dataset_check FILE.h5\n");
        return 2;
    }
    msk_error err;
    msk_dataset *ds = msk_dataset_open(argv[1], &err);
    if (!ds) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        return 1;
    }
    check_factors(ds);
    for (int i = 0; i < msk_dataset_nmuscle(ds); i++) check_muscle(ds, i);
    msk_dataset_close_read(ds);
    return test_finish("dataset_check");
}
