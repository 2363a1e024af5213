/* motion.c - OpenSim / SIMM .mot motion files and their cubic splines (see
 * msk/motion.h).
 *
 * The whole file is read into one buffer and split in place (white space
 * overwritten with NULs), so a NUL byte in the input is refused: it would
 * silently cut a value. Nothing is printed; every failure is one message. */
#include "msk/io.h"
#include "msk/motion.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/tsv.h"

#define MOTION_PI 3.14159265358979323846

/* ---- small text helpers ------------------------------------------------- */

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

static int lower(int c)
{
    return c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c;
}

/* Case-insensitive equality of s[0..n) with the NUL-terminated word. */
static int equal_nocase(const char *s, size_t n, const char *word)
{
    size_t w = strlen(word);
    if (n != w)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (lower((unsigned char)s[i]) != lower((unsigned char)word[i]))
            return 0;
    return 1;
}

static int starts_nocase(const char *s, size_t n, const char *word)
{
    size_t w = strlen(word);
    return n >= w && equal_nocase(s, w, word);
}

static char *dup_string(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = malloc(n);
    if (p)
        memcpy(p, s, n);
    return p;
}

/* Tokens of a NUL-terminated line separated by runs of white space. */
static size_t count_tokens(const char *s)
{
    size_t n = 0;
    while (*s) {
        while (is_space(*s))
            s++;
        if (!*s)
            break;
        n++;
        while (*s && !is_space(*s))
            s++;
    }
    return n;
}

/* Next token of *s, NUL-terminated in place; NULL at the end of the line. */
static char *next_token(char **s)
{
    char *p = *s;
    while (is_space(*p))
        p++;
    if (!*p) {
        *s = p;
        return NULL;
    }
    char *tok = p;
    while (*p && !is_space(*p))
        p++;
    if (*p)
        *p++ = '\0';
    *s = p;
    return tok;
}

static int line_of_offset(const char *text, size_t off)
{
    int line = 1;
    for (size_t i = 0; i < off; i++)
        if (text[i] == '\n' && line < INT_MAX)
            line++;
    return line;
}

/* ---- model helpers ------------------------------------------------------ */

/* A coordinate is rotational when a rotation axis of its joint has it. */
static int coord_is_rotational(const msk_model *m, int k)
{
    if (!m || k < 0 || k >= m->ncoord)
        return 0;
    int j = m->coords[k].joint;
    if (j < 0 || j >= m->njoint)
        return 0;
    for (int a = 0; a < 3; a++)
        if (m->joints[j].axes[a].coord == k)
            return 1;
    return 0;
}

/* ---- destruction, access ------------------------------------------------ */

void msk_motion_destroy(msk_motion *mo)
{
    if (!mo)
        return;
    if (mo->columns)
        for (int c = 0; c < mo->ncol; c++)
            free(mo->columns[c]);
    free(mo->columns);
    free(mo->name);
    free(mo->time);
    free(mo->values);
    free(mo->spline);
    free(mo);
}

int msk_motion_column(const msk_motion *mo, const char *name)
{
    if (!mo || !name || !mo->columns)
        return -1;
    for (int c = 0; c < mo->ncol; c++)
        if (strcmp(mo->columns[c], name) == 0)
            return c;
    return -1;
}

double msk_motion_duration(const msk_motion *mo)
{
    if (!mo || mo->nrow < 1 || !mo->time)
        return 0.0;
    return mo->time[mo->nrow - 1] - mo->time[0];
}

/* ---- parsing ------------------------------------------------------------ */

typedef struct parser {
    msk_motion *mo;
    const char *name;
    int version;            /* `version` key; 0 when absent               */
    int degrees;            /* -1 unknown, 0 radians, 1 degrees            */
    size_t cap;             /* rows allocated                              */
    int *lines;             /* line of every row                           */
    double *row;            /* ncol + 1 scratch values                     */
} parser;

/* Header line (trimmed, non-empty): the keys that matter; anything else is
 * ignored. Returns MSK_FAIL only for an inDegrees value that is neither yes
 * nor no. */
static int header_line(parser *p, const char *s, size_t n, int line,
                       msk_error *err)
{
    size_t k = 0;
    while (k < n && s[k] != ' ' && s[k] != '\t' && s[k] != '=')
        k++;
    size_t r = k;
    while (r < n && (s[r] == ' ' || s[r] == '\t' || s[r] == '='))
        r++;
    const char *rest = s + r;
    size_t nrest = n - r;
    if (equal_nocase(s, k, "inDegrees")) {
        if (equal_nocase(rest, nrest, "yes") || equal_nocase(rest, nrest, "y") ||
            equal_nocase(rest, nrest, "true"))
            p->degrees = 1;
        else if (equal_nocase(rest, nrest, "no") ||
                 equal_nocase(rest, nrest, "n") ||
                 equal_nocase(rest, nrest, "false"))
            p->degrees = 0;
        else
            return msk_error_set(err,
                                 "%s:%d: inDegrees must be yes or no, not "
                                 "'%.40s%s'",
                                 p->name, line, rest, nrest > 40 ? "..." : "");
    } else if (equal_nocase(s, k, "version")) {
        /* Loose, like OpenSim's atoi: a bad version is not worth an error. */
        char buf[16];
        size_t m = nrest < sizeof buf - 1 ? nrest : sizeof buf - 1;
        memcpy(buf, rest, m);
        buf[m] = '\0';
        long v = strtol(buf, NULL, 10);
        p->version = v > INT_MAX ? INT_MAX : v < INT_MIN ? INT_MIN : (int)v;
    } else if (starts_nocase(s, n, "Angles are in degrees")) {
        if (p->degrees < 0)
            p->degrees = 1;
    } else if (starts_nocase(s, n, "Angles are in radians")) {
        if (p->degrees < 0)
            p->degrees = 0;
    }
    /* nRows / nColumns / datarows / datacolumns / name / range / ...: the
       rows and columns present are what counts. */
    return MSK_OK;
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Column header: `time` then at least one distinct name. */
static int column_line(parser *p, char *s, int line, msk_error *err)
{
    msk_motion *mo = p->mo;
    size_t n = count_tokens(s);
    char *first = next_token(&s);
    if (!first || !equal_nocase(first, strlen(first), "time"))
        return msk_error_set(err,
                             "%s:%d: the column header after 'endheader' must "
                             "start with 'time', not '%.80s'",
                             p->name, line, first ? first : "");
    if (n < 2)
        return msk_error_set(err, "%s:%d: no columns after 'time'", p->name,
                             line);
    if (n - 1 > (size_t)INT_MAX / 2)
        return msk_error_set(err, "%s:%d: too many columns", p->name, line);
    mo->columns = calloc(n - 1, sizeof *mo->columns);
    p->row = malloc(n * sizeof *p->row);
    if (!mo->columns || !p->row)
        return msk_error_set(err, "%s: out of memory", p->name);
    mo->ncol = (int)(n - 1);
    for (int c = 0; c < mo->ncol; c++) {
        const char *tok = next_token(&s);
        if (!(mo->columns[c] = dup_string(tok)))
            return msk_error_set(err, "%s: out of memory", p->name);
        if (equal_nocase(tok, strlen(tok), "time"))
            return msk_error_set(err, "%s:%d: duplicate column '%.200s'",
                                 p->name, line, tok);
    }
    /* Sorting a copy keeps this O(n log n) for absurdly wide headers. */
    char **sorted = malloc((size_t)mo->ncol * sizeof *sorted);
    if (!sorted)
        return msk_error_set(err, "%s: out of memory", p->name);
    memcpy(sorted, mo->columns, (size_t)mo->ncol * sizeof *sorted);
    qsort(sorted, (size_t)mo->ncol, sizeof *sorted, compare_names);
    int status = MSK_OK;
    for (int c = 1; c < mo->ncol; c++)
        if (strcmp(sorted[c - 1], sorted[c]) == 0) {
            status = msk_error_set(err, "%s:%d: duplicate column '%.200s'",
                                   p->name, line, sorted[c]);
            break;
        }
    free(sorted);
    return status;
}

static int grow_rows(parser *p, msk_error *err)
{
    msk_motion *mo = p->mo;
    if ((size_t)mo->nrow < p->cap)
        return MSK_OK;
    if (mo->nrow == INT_MAX)
        return msk_error_set(err, "%s: too many rows", p->name);
    size_t ncap = p->cap ? p->cap * 2 : 64;
    if (ncap > (size_t)INT_MAX)
        ncap = (size_t)INT_MAX;
    if (ncap > SIZE_MAX / sizeof(double) / (size_t)mo->ncol)
        return msk_error_set(err, "%s: out of memory", p->name);
    double *time = realloc(mo->time, ncap * sizeof *time);
    if (!time)
        return msk_error_set(err, "%s: out of memory", p->name);
    mo->time = time;
    double *values = realloc(mo->values, ncap * (size_t)mo->ncol * sizeof *values);
    if (!values)
        return msk_error_set(err, "%s: out of memory", p->name);
    mo->values = values;
    int *lines = realloc(p->lines, ncap * sizeof *lines);
    if (!lines)
        return msk_error_set(err, "%s: out of memory", p->name);
    p->lines = lines;
    p->cap = ncap;
    return MSK_OK;
}

static int data_line(parser *p, char *s, int line, msk_error *err)
{
    msk_motion *mo = p->mo;
    size_t n = count_tokens(s);
    if (n != (size_t)mo->ncol + 1)
        return msk_error_set(err,
                             "%s:%d: %zu values, expected %d (time and %d "
                             "columns)",
                             p->name, line, n, mo->ncol + 1, mo->ncol);
    for (int c = 0; c <= mo->ncol; c++) {
        const char *tok = next_token(&s);
        if (msk_parse_double(tok, &p->row[c]) != MSK_OK)
            return msk_error_set(err,
                                 "%s:%d: column '%.200s': '%.80s%s' is not a "
                                 "finite number",
                                 p->name, line,
                                 c == 0 ? "time" : mo->columns[c - 1], tok,
                                 strlen(tok) > 80 ? "..." : "");
    }
    if (mo->nrow > 0 && !(p->row[0] > mo->time[mo->nrow - 1]))
        return msk_error_set(err,
                             "%s:%d: time %.17g is not after the previous "
                             "row's %.17g (line %d)",
                             p->name, line, p->row[0], mo->time[mo->nrow - 1],
                             p->lines[mo->nrow - 1]);
    if (grow_rows(p, err))
        return MSK_FAIL;
    mo->time[mo->nrow] = p->row[0];
    memcpy(mo->values + (size_t)mo->nrow * (size_t)mo->ncol, p->row + 1,
           (size_t)mo->ncol * sizeof *p->row);
    p->lines[mo->nrow] = line;
    mo->nrow++;
    return MSK_OK;
}

static int name_is_mot(const char *name)
{
    size_t n = strlen(name);
    return n >= 4 && equal_nocase(name + n - 4, 4, ".mot");
}

enum { IN_HEADER, IN_COLUMNS, IN_DATA };

static int parse_text(parser *p, char *text, size_t size, msk_error *err)
{
    const char *nul = memchr(text, '\0', size);
    if (nul)
        return msk_error_set(err, "%s:%d: NUL byte in text", p->name,
                             line_of_offset(text, (size_t)(nul - text)));
    int state = IN_HEADER;
    int line = 0;
    size_t pos = 0;
    while (pos < size) {
        if (line == INT_MAX)
            return msk_error_set(err, "%s: too many lines", p->name);
        line++;
        char *s = text + pos;
        char *nl = memchr(s, '\n', size - pos);
        size_t len = nl ? (size_t)(nl - s) : size - pos;
        pos += len + (nl != NULL);
        s[len] = '\0';               /* the newline, or the final NUL */
        /* Trim: leading and trailing blanks, tabs and CR are never content. */
        while (len > 0 && is_space(s[len - 1]))
            s[--len] = '\0';
        while (is_space(*s)) {
            s++;
            len--;
        }
        if (len == 0)
            continue;
        if (state == IN_HEADER) {
            if (equal_nocase(s, len, "endheader"))
                state = IN_COLUMNS;
            else if (header_line(p, s, len, line, err))
                return MSK_FAIL;
        } else if (state == IN_COLUMNS) {
            if (column_line(p, s, line, err))
                return MSK_FAIL;
            state = IN_DATA;
        } else if (data_line(p, s, line, err)) {
            return MSK_FAIL;
        }
    }
    if (line < 1)
        line = 1;
    if (state == IN_HEADER)
        return msk_error_set(err, "%s:%d: end of file before 'endheader'",
                             p->name, line);
    if (state == IN_COLUMNS)
        return msk_error_set(err,
                             "%s:%d: end of file before the column header "
                             "(time ...)",
                             p->name, line);
    if (p->mo->nrow < 2)
        return msk_error_set(err,
                             "%s:%d: %d data row%s; a motion needs at least 2",
                             p->name, p->mo->nrow ? p->lines[0] : line,
                             p->mo->nrow, p->mo->nrow == 1 ? "" : "s");
    return MSK_OK;
}

/* ---- splines ------------------------------------------------------------ */

/* Natural cubic spline of every column: second derivatives M at the knots
 * from the tridiagonal system (Thomas algorithm; the matrix is strictly
 * diagonally dominant), then power-form coefficients per interval. */
static int build_splines(parser *p, msk_error *err)
{
    msk_motion *mo = p->mo;
    size_t n = (size_t)mo->nrow, nc = (size_t)mo->ncol;
    size_t nseg = n - 1;
    if (nseg > SIZE_MAX / 4 / sizeof(double) / nc)
        return msk_error_set(err, "%s: out of memory", p->name);
    mo->spline = malloc(nc * nseg * 4 * sizeof *mo->spline);
    double *M = malloc(n * sizeof *M);
    double *diag = malloc(n * sizeof *diag);   /* eliminated diagonal */
    double *h = malloc(nseg * sizeof *h);
    if (!mo->spline || !M || !diag || !h) {
        free(M);
        free(diag);
        free(h);
        return msk_error_set(err, "%s: out of memory", p->name);
    }
    const double *t = mo->time;
    for (size_t i = 0; i < nseg; i++)
        h[i] = t[i + 1] - t[i];
    /* Forward elimination of the matrix once (it depends on time only). */
    for (size_t i = 1; i + 1 < n; i++) {
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        if (i > 1)
            diag[i] -= h[i - 1] * h[i - 1] / diag[i - 1];
    }
    int status = MSK_OK;
    for (size_t c = 0; c < nc && status == MSK_OK; c++) {
        const double *y = mo->values + c;   /* stride nc */
        M[0] = M[n - 1] = 0.0;
        for (size_t i = 1; i + 1 < n; i++) {
            double rhs = 6.0 * ((y[(i + 1) * nc] - y[i * nc]) / h[i] -
                                (y[i * nc] - y[(i - 1) * nc]) / h[i - 1]);
            if (i > 1)
                rhs -= h[i - 1] / diag[i - 1] * M[i - 1];
            M[i] = rhs;                     /* forward-substituted rhs */
        }
        for (size_t i = n - 2; i >= 1; i--) {
            M[i] = (M[i] - h[i] * M[i + 1]) / diag[i];
            if (i == 1)
                break;
        }
        double *coef = mo->spline + c * nseg * 4;
        for (size_t i = 0; i < nseg; i++) {
            double y0 = y[i * nc], y1 = y[(i + 1) * nc];
            double *k = coef + i * 4;
            k[0] = y0;
            k[1] = (y1 - y0) / h[i] - h[i] * (2.0 * M[i] + M[i + 1]) / 6.0;
            k[2] = 0.5 * M[i];
            k[3] = (M[i + 1] - M[i]) / (6.0 * h[i]);
            if (!isfinite(k[1]) || !isfinite(k[2]) || !isfinite(k[3])) {
                status = msk_error_set(
                    err,
                    "%s:%d: column '%.200s': the spline is not finite (time "
                    "step %.3g too small for the values)",
                    p->name, p->lines[i + 1], mo->columns[c], h[i]);
                break;
            }
        }
    }
    free(M);
    free(diag);
    free(h);
    return status;
}

/* ---- reading ------------------------------------------------------------ */

static int finish(parser *p, const msk_model *m)
{
    msk_motion *mo = p->mo;
    if (p->degrees >= 0)
        mo->in_degrees = p->degrees;
    else
        mo->in_degrees = p->version < 1 && name_is_mot(p->name);
    mo->converted = 0;
    if (mo->in_degrees && m) {
        for (int c = 0; c < mo->ncol; c++) {
            if (!coord_is_rotational(m, msk_model_coordinate(m, mo->columns[c])))
                continue;
            for (int r = 0; r < mo->nrow; r++)
                mo->values[(size_t)r * (size_t)mo->ncol + (size_t)c] *=
                    MOTION_PI / 180.0;
        }
        mo->converted = 1;
    }
    return MSK_OK;
}

msk_motion *msk_motion_read_memory(const char *buffer, size_t size,
                                   const char *name, const msk_model *m,
                                   msk_error *err)
{
    if (!name)
        name = "<memory>";
    if (!buffer && size > 0) {
        msk_error_set(err, "%s: no data", name);
        return NULL;
    }
    if (size >= (size_t)INT_MAX) {
        msk_error_set(err, "%s: file too large for a motion", name);
        return NULL;
    }
    parser p = {0};
    p.degrees = -1;
    p.mo = calloc(1, sizeof *p.mo);
    char *text = malloc(size + 1);
    if (!p.mo || !text || !(p.mo->name = dup_string(name))) {
        msk_error_set(err, "%s: out of memory", name);
        free(text);
        msk_motion_destroy(p.mo);
        return NULL;
    }
    p.name = p.mo->name;
    if (size > 0)
        memcpy(text, buffer, size);
    text[size] = '\0';
    int status = parse_text(&p, text, size, err);
    if (status == MSK_OK)
        status = finish(&p, m);
    if (status == MSK_OK)
        status = build_splines(&p, err);
    free(text);
    free(p.lines);
    free(p.row);
    if (status != MSK_OK) {
        msk_motion_destroy(p.mo);
        return NULL;
    }
    return p.mo;
}


msk_motion *msk_motion_read(const char *path, const msk_model *m,
                            msk_error *err)
{
    if (!path) {
        msk_error_set(err, "no file name given");
        return NULL;
    }
    size_t size = 0;
    char *buf = msk_read_file(path, &size, err);
    if (!buf)
        return NULL;
    msk_motion *mo = msk_motion_read_memory(buf, size, path, m, err);
    free(buf);
    return mo;
}

/* ---- evaluation --------------------------------------------------------- */

double msk_motion_eval(const msk_motion *mo, int c, double t, double *d1,
                       double *d2)
{
    if (!mo || c < 0 || c >= mo->ncol || mo->nrow < 2 || !mo->spline ||
        isnan(t)) {
        if (d1)
            *d1 = NAN;
        if (d2)
            *d2 = NAN;
        return NAN;
    }
    size_t n = (size_t)mo->nrow, nseg = n - 1, nc = (size_t)mo->ncol;
    const double *time = mo->time;
    const double *coef = mo->spline + (size_t)c * nseg * 4;
    size_t i;
    double dt, value;
    int clamped = 0;
    if (t >= time[n - 1]) {
        /* The last row exactly; rates of the last polynomial at its end. */
        i = nseg - 1;
        dt = time[n - 1] - time[n - 2];
        value = mo->values[(n - 1) * nc + (size_t)c];
        clamped = 1;
    } else if (t <= time[0]) {
        i = 0;
        dt = 0.0;
        value = mo->values[(size_t)c];
        clamped = 1;
    } else {
        /* time[lo] <= t < time[hi] */
        size_t lo = 0, hi = n - 1;
        while (hi - lo > 1) {
            size_t mid = lo + (hi - lo) / 2;
            if (time[mid] <= t)
                lo = mid;
            else
                hi = mid;
        }
        i = lo;
        dt = t - time[i];
        value = 0.0;
    }
    const double *k = coef + i * 4;
    if (!clamped)
        value = k[0] + dt * (k[1] + dt * (k[2] + dt * k[3]));
    if (d1)
        *d1 = k[1] + dt * (2.0 * k[2] + dt * 3.0 * k[3]);
    if (d2)
        *d2 = 2.0 * k[2] + 6.0 * k[3] * dt;
    return value;
}

void msk_motion_pose(const msk_motion *mo, const msk_model *m, double t,
                     double *q, double *qdot, double *qddot)
{
    if (!mo || !m)
        return;
    for (int k = 0; k < m->ncoord; k++) {
        int c = msk_motion_column(mo, MSK_NAME(m, m->coords[k].name));
        if (c < 0) {
            if (q)
                q[k] = m->coords[k].default_value;
            if (qdot)
                qdot[k] = 0.0;
            if (qddot)
                qddot[k] = 0.0;
            continue;
        }
        double d1 = 0.0, d2 = 0.0;
        double v = msk_motion_eval(mo, c, t, qdot ? &d1 : NULL,
                                   qddot ? &d2 : NULL);
        double f = mo->in_degrees && !mo->converted && coord_is_rotational(m, k)
                       ? MOTION_PI / 180.0
                       : 1.0;
        if (q)
            q[k] = f * v;
        if (qdot)
            qdot[k] = f * d1;
        if (qddot)
            qddot[k] = f * d2;
    }
}
