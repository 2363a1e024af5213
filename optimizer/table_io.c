/* table_io.c - TSV columns, rows and long-form Jacobians (table_io.h). */
#include <string.h>

#include "msk/io.h"
#include "table_io.h"

int table_map_columns(const msk_tsv *t, int n, table_name_fn name, const void *ctx, const char *expected,
                      int *input, msk_error *err)
{
    char buf[256];
    for (int c = 0; c < t->ncol; c++) {
        input[c] = -1;
        for (int i = 0; i < n && input[c] < 0; i++) {
            name(ctx, i, buf, sizeof buf);
            if (!strcmp(buf, t->header[c])) input[c] = i;
        }
        if (input[c] < 0)
            return msk_error_set(err, "%s:1: unknown column '%s' (expected %s)", t->name, t->header[c], expected);
    }
    return MSK_OK;
}

void table_write_header(FILE *f, int n, table_name_fn name, const void *ctx)
{
    char buf[256];
    for (int i = 0; i < n; i++) {
        name(ctx, i, buf, sizeof buf);
        fprintf(f, "%s%s", i ? "\t" : "", buf);
    }
    fputc('\n', f);
}

void table_write_row(FILE *f, int n, const double *v)
{
    for (int i = 0; i < n; i++) fprintf(f, "%s%.17g", i ? "\t" : "", v[i]);
    fputc('\n', f);
}

static void jacobian_line(FILE *f, int row, int o, int i, double v, table_name_fn out_name, table_name_fn in_name,
                          const void *ctx)
{
    char on[256], in[256];
    out_name(ctx, o, on, sizeof on);
    in_name(ctx, i, in, sizeof in);
    fprintf(f, "%d\t%s\t%s\t%.17g\n", row + 1, on, in, v);
}

void table_write_jacobian(FILE *f, int row, int noutput, int ninput, const int *rows, const int *cols, int nnz,
                          const double *jac, table_name_fn out_name, table_name_fn in_name, const void *ctx)
{
    if (rows) {
        for (int e = 0; e < nnz; e++)
            if (jac[e] != 0.0) jacobian_line(f, row, rows[e], cols[e], jac[e], out_name, in_name, ctx);
        return;
    }
    for (int o = 0; o < noutput; o++)
        for (int i = 0; i < ninput; i++) {
            double v = jac[(size_t)o * ninput + i];
            if (v != 0.0) jacobian_line(f, row, o, i, v, out_name, in_name, ctx);
        }
}

msk_atomic_file *table_open_jacobian(const char *path, FILE **f, msk_error *err)
{
    msk_atomic_file *a = msk_atomic_open(path, f, err);
    if (a) fprintf(*f, "row\toutput\tinput\tvalue\n");
    return a;
}
