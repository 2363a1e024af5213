#define _POSIX_C_SOURCE 200809L
/* io.c - whole-file reading and files written whole (temporary, then renamed). */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "msk/io.h"

char *msk_read_file(const char *path, size_t *size, msk_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        msk_error_set(err, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap)
            break;
        char *nbuf = cap <= SIZE_MAX / 2 ? realloc(buf, cap * 2) : NULL;
        if (!nbuf) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = nbuf;
        cap *= 2;
    }
    if (!buf) {
        msk_error_set(err, "%s: out of memory", path);
    } else if (ferror(f)) {
        msk_error_set(err, "%s: read error: %s", path, strerror(errno));
        free(buf);
        buf = NULL;
    }
    fclose(f);
    if (buf) buf[n] = '\0'; /* the loop above always leaves room */
    *size = n;
    return buf;
}

const char *msk_file_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash && slash[1] ? slash + 1 : path;
}

struct msk_atomic_file {
    FILE *f;
    char *path, *tmp;
};

msk_atomic_file *msk_atomic_open(const char *path, FILE **f, msk_error *err)
{
    msk_atomic_file *a = calloc(1, sizeof *a);
    size_t n = strlen(path);
    if (a) a->path = malloc(n + 1);
    if (a) a->tmp = malloc(n + 32);
    if (!a || !a->path || !a->tmp) {
        if (a) { free(a->path); free(a->tmp); free(a); }
        msk_error_set(err, "out of memory");
        return NULL;
    }
    memcpy(a->path, path, n + 1);
    snprintf(a->tmp, n + 32, "%s.tmp.%ld", path, (long)getpid());
    if (!(a->f = fopen(a->tmp, "w"))) {
        msk_error_set(err, "%s: cannot create: %s", a->tmp, strerror(errno));
        free(a->path); free(a->tmp); free(a);
        return NULL;
    }
    *f = a->f;
    return a;
}

static void atomic_free(msk_atomic_file *a)
{
    free(a->path);
    free(a->tmp);
    free(a);
}

int msk_atomic_commit(msk_atomic_file *a, msk_error *err)
{
    int bad = ferror(a->f);
    bad |= fclose(a->f) != 0;
    int status = MSK_OK;
    if (bad) status = msk_error_set(err, "%s: write failed", a->tmp);
    else if (rename(a->tmp, a->path) != 0)
        status = msk_error_set(err, "%s: cannot rename to %s: %s", a->tmp, a->path, strerror(errno));
    if (status) remove(a->tmp);
    atomic_free(a);
    return status;
}

void msk_atomic_abort(msk_atomic_file *a)
{
    if (!a) return;
    fclose(a->f);
    remove(a->tmp);
    atomic_free(a);
}
