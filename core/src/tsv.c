/* tsv.c - strict tab-separated tables with a header row (see msk/tsv.h).
 *
 * The whole file is read into one buffer; tabs and line ends are overwritten
 * with NULs so every cell is a C string inside msk_tsv.text. Because of that a
 * NUL byte in the input would silently cut a cell, so it is refused. */
#include "msk/io.h"
#include "msk/tsv.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- numbers ------------------------------------------------------------ */

static int is_space(char c)
{
    /* Explicit set rather than isspace(): independent of the locale and safe
       for negative char values. */
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' ||
           c == '\f';
}

int msk_parse_double(const char *s, double *value)
{
    if (!s)
        return MSK_FAIL;
    while (is_space(*s))
        s++;
    const char *digits = s + (*s == '+' || *s == '-');
    /* strtod would take hexadecimal; no OpenSim or TSV writer emits it, so
       such text is more likely a mistake than a number. */
    if (digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X'))
        return MSK_FAIL;
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s)
        return MSK_FAIL;          /* empty or not a number at all */
    while (is_space(*end))
        end++;
    if (*end != '\0')
        return MSK_FAIL;          /* trailing garbage */
    if (!isfinite(v))
        return MSK_FAIL;          /* nan, inf, or overflow to inf */
    /* errno == ERANGE with a finite value is underflow: the value (0 or a
       subnormal) is the nearest double, so it is accepted. */
    if (value)
        *value = v;
    return MSK_OK;
}

/* ---- reading ------------------------------------------------------------ */

void msk_tsv_destroy(msk_tsv *t)
{
    if (!t)
        return;
    free(t->name);
    free(t->header);
    free(t->cells);
    free(t->line);
    free(t->text);
    free(t);
}

static char *dup_string(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = malloc(n);
    if (p)
        memcpy(p, s, n);
    return p;
}

/* Cells in a line of `len` bytes: tabs + 1. */
static size_t count_cells(const char *s, size_t len)
{
    size_t n = 1;
    for (size_t i = 0; i < len; i++)
        n += s[i] == '\t';
    return n;
}

/* Splits a NUL-terminated line in place at its tabs into out[0..n). */
static void split_cells(char *s, char **out)
{
    size_t k = 0;
    out[k++] = s;
    for (; *s; s++) {
        if (*s == '\t') {
            *s = '\0';
            out[k++] = s + 1;
        }
    }
}

static int is_blank(const char *s, size_t len)
{
    for (size_t i = 0; i < len; i++)
        if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r')
            return 0;
    return 1;
}

static char *trim_spaces(char *s)
{
    while (*s == ' ')
        s++;
    size_t n = strlen(s);
    while (n > 0 && s[n - 1] == ' ')
        s[--n] = '\0';
    return s;
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Header names must be non-empty and distinct; sorting a copy keeps this
 * O(n log n) even for absurdly wide headers. */
static int check_header(msk_tsv *t, int line, msk_error *err)
{
    for (int j = 0; j < t->ncol; j++) {
        t->header[j] = trim_spaces(t->header[j]);
        if (t->header[j][0] == '\0')
            return msk_error_set(err, "%s:%d: column %d has an empty name",
                                 t->name, line, j + 1);
    }
    char **sorted = malloc((size_t)t->ncol * sizeof *sorted);
    if (!sorted)
        return msk_error_set(err, "%s: out of memory", t->name);
    memcpy(sorted, t->header, (size_t)t->ncol * sizeof *sorted);
    qsort(sorted, (size_t)t->ncol, sizeof *sorted, compare_names);
    int status = MSK_OK;
    for (int j = 1; j < t->ncol; j++) {
        if (strcmp(sorted[j - 1], sorted[j]) == 0) {
            status = msk_error_set(err, "%s:%d: duplicate column '%.200s'",
                                   t->name, line, sorted[j]);
            break;
        }
    }
    free(sorted);
    return status;
}

/* Makes room for one more data row. */
static int grow_rows(msk_tsv *t, size_t *cap, msk_error *err)
{
    if ((size_t)t->nrow < *cap)
        return MSK_OK;
    if (t->nrow == INT_MAX)
        return msk_error_set(err, "%s: too many rows", t->name);
    size_t ncap = *cap ? *cap * 2 : 64;
    if (ncap > (size_t)INT_MAX)
        ncap = (size_t)INT_MAX;
    if (ncap > SIZE_MAX / sizeof(char *) / (size_t)t->ncol)
        return msk_error_set(err, "%s: out of memory", t->name);
    char **cells = realloc(t->cells, ncap * (size_t)t->ncol * sizeof *cells);
    if (!cells)
        return msk_error_set(err, "%s: out of memory", t->name);
    t->cells = cells;
    int *line = realloc(t->line, ncap * sizeof *line);
    if (!line)
        return msk_error_set(err, "%s: out of memory", t->name);
    t->line = line;
    *cap = ncap;
    return MSK_OK;
}

/* Handles one line (already NUL-terminated, CR removed): header or row. */
static int add_line(msk_tsv *t, char *s, size_t len, int line, size_t *cap,
                    msk_error *err)
{
    size_t n = count_cells(s, len);
    if (!t->header) {
        if (n > (size_t)INT_MAX)
            return msk_error_set(err, "%s:%d: too many columns", t->name, line);
        t->ncol = (int)n;
        t->header = malloc(n * sizeof *t->header);
        if (!t->header)
            return msk_error_set(err, "%s: out of memory", t->name);
        split_cells(s, t->header);
        return check_header(t, line, err);
    }
    if (n != (size_t)t->ncol)
        return msk_error_set(err, "%s:%d: expected %d columns, found %zu",
                             t->name, line, t->ncol, n);
    if (grow_rows(t, cap, err))
        return MSK_FAIL;
    split_cells(s, t->cells + (size_t)t->nrow * (size_t)t->ncol);
    t->line[t->nrow++] = line;
    return MSK_OK;
}

static int line_of_offset(const char *text, size_t off)
{
    int line = 1;
    for (size_t i = 0; i < off; i++)
        if (text[i] == '\n' && line < INT_MAX)
            line++;
    return line;
}

static int parse_text(msk_tsv *t, size_t size, msk_error *err)
{
    char *text = t->text;
    const char *nul = memchr(text, '\0', size);
    if (nul)
        return msk_error_set(err, "%s:%d: NUL byte in text", t->name,
                             line_of_offset(text, (size_t)(nul - text)));
    size_t cap = 0;
    int line = 0;
    size_t pos = 0;
    while (pos < size) {
        if (line == INT_MAX)
            return msk_error_set(err, "%s: too many lines", t->name);
        line++;
        char *s = text + pos;
        char *nl = memchr(s, '\n', size - pos);
        size_t len = nl ? (size_t)(nl - s) : size - pos;
        pos += len + (nl != NULL);
        s[len] = '\0';               /* the newline, or the final NUL */
        if (len > 0 && s[len - 1] == '\r')
            s[--len] = '\0';         /* CRLF files */
        if (is_blank(s, len) || s[0] == '#')
            continue;
        if (add_line(t, s, len, line, &cap, err))
            return MSK_FAIL;
    }
    if (!t->header)
        return msk_error_set(err, "%s: no header row", t->name);
    return MSK_OK;
}

msk_tsv *msk_tsv_read_memory(const char *buffer, size_t size, const char *name,
                             msk_error *err)
{
    if (!name)
        name = "<memory>";
    if (!buffer && size > 0) {
        msk_error_set(err, "%s: no data", name);
        return NULL;
    }
    msk_tsv *t = calloc(1, sizeof *t);
    if (!t || size == SIZE_MAX || !(t->name = dup_string(name)) ||
        !(t->text = malloc(size + 1))) {
        msk_error_set(err, "%s: out of memory", name);
        msk_tsv_destroy(t);
        return NULL;
    }
    if (size > 0)
        memcpy(t->text, buffer, size);
    t->text[size] = '\0';
    if (parse_text(t, size, err)) {
        msk_tsv_destroy(t);
        return NULL;
    }
    return t;
}


msk_tsv *msk_tsv_read(const char *path, msk_error *err)
{
    if (!path) {
        msk_error_set(err, "no file name given");
        return NULL;
    }
    size_t size = 0;
    char *buf = msk_read_file(path, &size, err);
    if (!buf)
        return NULL;
    msk_tsv *t = msk_tsv_read_memory(buf, size, path, err);
    free(buf);
    return t;
}

/* ---- access ------------------------------------------------------------- */

int msk_tsv_column(const msk_tsv *t, const char *name)
{
    if (!t || !name)
        return -1;
    for (int j = 0; j < t->ncol; j++)
        if (strcmp(t->header[j], name) == 0)
            return j;
    return -1;
}

int msk_tsv_number(const msk_tsv *t, int row, int col, double *value,
                   msk_error *err)
{
    if (!t || row < 0 || row >= t->nrow || col < 0 || col >= t->ncol)
        return msk_error_set(err, "%s: cell (%d, %d) out of range",
                             t ? t->name : "<table>", row, col);
    const char *text = t->cells[(size_t)row * (size_t)t->ncol + (size_t)col];
    if (msk_parse_double(text, value) == MSK_OK)
        return MSK_OK;
    /* Long cells are cut so the message stays one readable line. */
    return msk_error_set(err,
                         "%s:%d: column '%.200s': '%.80s%s' is not a finite number",
                         t->name, t->line[row], t->header[col], text,
                         strlen(text) > 80 ? "..." : "");
}
