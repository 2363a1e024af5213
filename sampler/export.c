/* export.c - `sampler export`: one muscle's samples from a dataset as TSV,
 * input columns as `sampler eval` reads them, then its output columns. */
#include <stdlib.h>

#include "msk/dataset.h"
#include "run.h"

#define BLOCK_ROWS 4096

static void print_header(const msk_dataset_muscle *mu, FILE *out)
{
    for (int c = 0; c < mu->nin; c++) fprintf(out, "%s%s", c ? "\t" : "", mu->in_names[c]);
    for (int c = 0; c < mu->nout; c++) fprintf(out, "\t%s", mu->out_names[c]);
    fputc('\n', out);
}

static void print_rows(const msk_dataset_muscle *mu, int64_t n, const double *in, const double *outv, FILE *out)
{
    for (int64_t r = 0; r < n; r++) {
        for (int c = 0; c < mu->nin; c++) fprintf(out, "%s%.17g", c ? "\t" : "", in[r * mu->nin + c]);
        for (int c = 0; c < mu->nout; c++) fprintf(out, "\t%.17g", outv[r * mu->nout + c]);
        fputc('\n', out);
    }
}

int sampler_export(const char *data_path, const char *muscle, FILE *out, msk_error *err)
{
    msk_dataset *ds = msk_dataset_open(data_path, err);
    if (!ds) return MSK_FAIL;
    int i = msk_dataset_find_muscle(ds, muscle), status = MSK_OK;
    if (i < 0) {
        msk_dataset_close_read(ds);
        return msk_error_set(err, "%s: no muscle '%s' in this dataset", data_path, muscle);
    }
    const msk_dataset_muscle *mu = msk_dataset_muscle_info(ds, i);
    double *in = malloc(sizeof *in * BLOCK_ROWS * (size_t)mu->nin);
    double *outv = malloc(sizeof *outv * BLOCK_ROWS * (size_t)mu->nout);
    if (!in || !outv) status = msk_error_set(err, "out of memory");
    if (!status) print_header(mu, out);
    for (int64_t r = 0; r < mu->nsample && !status; r += BLOCK_ROWS) {
        int64_t n = mu->nsample - r < BLOCK_ROWS ? mu->nsample - r : BLOCK_ROWS;
        status = msk_dataset_read_rows(ds, i, r, n, in, outv, NULL, err);
        if (!status) print_rows(mu, n, in, outv, out);
    }
    free(in);
    free(outv);
    msk_dataset_close_read(ds);
    if (!status && (fflush(out) != 0 || ferror(out))) status = msk_error_set(err, "export: write error on output");
    return status;
}
