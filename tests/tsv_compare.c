/* tsv_compare - compares two numeric tables cell by cell.
 *
 *   tsv_compare ACTUAL.tsv EXPECTED.tsv TOLERANCE
 *
 * Headers must be identical (names and order) and the row counts equal. Prints
 * the largest absolute difference and where it is; exits 0 when it is at most
 * TOLERANCE, 1 otherwise, 2 on bad usage. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "msk/tsv.h"

static int same_shape(const msk_tsv *a, const msk_tsv *e)
{
    if (a->ncol != e->ncol) {
        fprintf(stderr, "%s: %d columns, %s has %d\n", a->name, a->ncol,
                e->name, e->ncol);
        return 0;
    }
    for (int j = 0; j < a->ncol; j++)
        if (strcmp(a->header[j], e->header[j]) != 0) {
            fprintf(stderr, "%s: column %d is '%s', %s has '%s'\n", a->name,
                    j + 1, a->header[j], e->name, e->header[j]);
            return 0;
        }
    if (a->nrow != e->nrow) {
        fprintf(stderr, "%s: %d rows, %s has %d\n", a->name, a->nrow, e->name,
                e->nrow);
        return 0;
    }
    return 1;
}

static int compare(const msk_tsv *a, const msk_tsv *e, double tol)
{
    double worst = 0;
    int worst_row = 0, worst_col = 0;
    msk_error err = {{0}};
    for (int r = 0; r < a->nrow; r++)
        for (int j = 0; j < a->ncol; j++) {
            double x, y;
            if (msk_tsv_number(a, r, j, &x, &err) ||
                msk_tsv_number(e, r, j, &y, &err)) {
                fprintf(stderr, "%s\n", err.message);
                return 1;
            }
            double d = fabs(x - y);
            if (d > worst) {
                worst = d;
                worst_row = r;
                worst_col = j;
            }
        }
    printf("%s: %d x %d values, max abs diff %.3g", a->name, a->nrow, a->ncol,
           worst);
    if (a->nrow > 0)
        printf(" (column %s, %s:%d)", a->header[worst_col], e->name,
               e->line[worst_row]);
    printf(", tolerance %.3g: %s\n", tol, worst <= tol ? "ok" : "FAILED");
    return worst <= tol ? 0 : 1;
}

int main(int argc, char **argv)
{
    double tol;
    if (argc != 4 || msk_parse_double(argv[3], &tol) || tol < 0) {
        fprintf(stderr, "usage: tsv_compare ACTUAL.tsv EXPECTED.tsv TOLERANCE\n");
        return 2;
    }
    msk_error err = {{0}};
    msk_tsv *a = msk_tsv_read(argv[1], &err);
    msk_tsv *e = a ? msk_tsv_read(argv[2], &err) : NULL;
    int status = 1;
    if (!a || !e)
        fprintf(stderr, "tsv_compare: %s\n", err.message);
    else if (same_shape(a, e))
        status = compare(a, e, tol);
    msk_tsv_destroy(a);
    msk_tsv_destroy(e);
    return status;
}
