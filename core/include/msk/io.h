/* msk/io.h - reading a whole file, shared by the text readers. */
#ifndef MSK_IO_H
#define MSK_IO_H

#include <stddef.h>
#include <stdio.h>
#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The file's bytes plus a terminating NUL (not counted in *size); works for
 * pipes too, since it does not rely on the file's size. NULL with err set
 * ("path: cannot open: ...", read error, out of memory). Caller frees. */
char *msk_read_file(const char *path, size_t *size, msk_error *err);

/* The last component of a path ("a/b/M.osim" -> "M.osim"): what files
 * record of the files they were made from, for people; identity is by
 * content (SHA-256), never by the path string. */
const char *msk_file_name(const char *path);

/* A file written whole or not at all: written to PATH.tmp.PID, renamed to
 * PATH by commit (which reports a failed write), removed by abort, so a
 * killed run never leaves a half-written PATH. */
typedef struct msk_atomic_file msk_atomic_file;
msk_atomic_file *msk_atomic_open(const char *path, FILE **f, msk_error *err);
int msk_atomic_commit(msk_atomic_file *a, msk_error *err);
void msk_atomic_abort(msk_atomic_file *a);

#ifdef __cplusplus
}
#endif
#endif
