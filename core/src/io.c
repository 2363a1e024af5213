/* io.c - whole-file reading. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
