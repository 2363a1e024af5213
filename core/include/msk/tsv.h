/* msk/tsv.h - tab-separated tables with a header row, as strings, with the
 * file, line and column of every cell for error messages. */
#ifndef MSK_TSV_H
#define MSK_TSV_H

#include <stddef.h>
#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct msk_tsv {
    char *name;          /* file name for messages                          */
    int ncol, nrow;      /* columns (from the header), data rows            */
    char **header;       /* ncol                                            */
    char **cells;        /* nrow x ncol                                     */
    int *line;           /* nrow: 1-based line of each data row             */
    char *text;          /* owned buffer the strings point into             */
} msk_tsv;

/* Reads a table; blank lines and lines starting with '#' are skipped. Every
 * row must have exactly ncol cells. */
msk_tsv *msk_tsv_read(const char *path, msk_error *err);
msk_tsv *msk_tsv_read_memory(const char *buffer, size_t size, const char *name,
                             msk_error *err);
void msk_tsv_destroy(msk_tsv *t);

/* Column index by header name, or -1. */
int msk_tsv_column(const msk_tsv *t, const char *name);

/* Finite number in cell (row, col); error "file:line: column 'h': ..." for
 * empty, non-numeric, trailing garbage, NaN or infinite values. */
int msk_tsv_number(const msk_tsv *t, int row, int col, double *value,
                   msk_error *err);

/* Strict parse of a whole string as a finite double (shared with osim.c). */
int msk_parse_double(const char *s, double *value);

#ifdef __cplusplus
}
#endif
#endif
