/* table_io.h - the TSV side of the check commands (`optimizer dynamics`,
 * `optimizer muscles`): input columns matched to a function's named inputs,
 * headers, rows of %.17g, and Jacobians in long form. */
#ifndef OPTIMIZER_TABLE_IO_H
#define OPTIMIZER_TABLE_IO_H

#include <stdio.h>

#include "msk/error.h"
#include "msk/tsv.h"

/* Name of input or output i of a function (ctx: the compiled function). */
typedef void (*table_name_fn)(const void *ctx, int i, char *buf, size_t size);

/* input[c] = the index of column c's name among the n names; an unknown
 * column is an error "FILE:1: unknown column 'X' (expected)". */
int table_map_columns(const msk_tsv *t, int n, table_name_fn name, const void *ctx, const char *expected,
                      int *input, msk_error *err);

/* Header line of the n names; a row of n values (%.17g). */
void table_write_header(FILE *f, int n, table_name_fn name, const void *ctx);
void table_write_row(FILE *f, int n, const double *v);

/* Long-form Jacobian lines `row output input value` (row from 1) of the
 * non-zero entries: dense (rows == NULL: noutput x ninput row-major) or
 * sparse (nnz entries at rows[e], cols[e]). */
void table_write_jacobian(FILE *f, int row, int noutput, int ninput, const int *rows, const int *cols, int nnz,
                          const double *jac, table_name_fn out_name, table_name_fn in_name, const void *ctx);

/* The Jacobian file, written whole (msk/io.h), with its header line; NULL
 * with err set when it cannot be created. */
struct msk_atomic_file *table_open_jacobian(const char *path, FILE **f, msk_error *err);

#endif
