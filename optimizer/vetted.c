/* vetted.c - the scanner of vetted.json (vetted.h). */
#include "vetted.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct scan {
    const char *s;
    size_t pos, len;
    int depth;
} scan;

static void ws(scan *c)
{
    while (c->pos < c->len && strchr(" \t\r\n", c->s[c->pos])) c->pos++;
}

static int peek(scan *c)
{
    ws(c);
    return c->pos < c->len ? (unsigned char)c->s[c->pos] : -1;
}

static int expect(scan *c, char ch)
{
    if (peek(c) != (unsigned char)ch) return -1;
    c->pos++;
    return 0;
}

/* A string into out (NULL: skipped); simple escapes kept as the escaped
 * character, \uXXXX as '?'. Too long strings are an error. */
static int string(scan *c, char *out, size_t size)
{
    if (expect(c, '"')) return -1;
    size_t n = 0;
    while (c->pos < c->len) {
        char ch = c->s[c->pos++];
        if (ch == '"') {
            if (out) out[n] = '\0';
            return 0;
        }
        if (ch == '\\') {
            if (c->pos >= c->len) return -1;
            ch = c->s[c->pos++];
            if (ch == 'u') {
                if (c->pos + 4 > c->len) return -1;
                c->pos += 4;
                ch = '?';
            } else if (ch == 'n') ch = '\n';
            else if (ch == 't') ch = '\t';
        }
        if (out) {
            if (n + 1 >= size) return -1;
            out[n++] = ch;
        }
    }
    return -1;
}

static int skip_value(scan *c)
{
    int ch = peek(c);
    if (ch == '"') return string(c, NULL, 0);
    if (ch == '{' || ch == '[') {
        if (++c->depth > 64) return -1;
        char close = ch == '{' ? '}' : ']';
        c->pos++;
        if (peek(c) == close) {
            c->pos++;
            c->depth--;
            return 0;
        }
        for (;;) {
            if (close == '}') {
                if (string(c, NULL, 0) || expect(c, ':')) return -1;
            }
            if (skip_value(c)) return -1;
            if (peek(c) == ',') {
                c->pos++;
                continue;
            }
            if (expect(c, close)) return -1;
            c->depth--;
            return 0;
        }
    }
    /* number or literal */
    size_t start = c->pos;
    while (c->pos < c->len && (strchr("+-.eE", c->s[c->pos]) || (c->s[c->pos] >= '0' && c->s[c->pos] <= '9') ||
                               (c->s[c->pos] >= 'a' && c->s[c->pos] <= 'z')))
        c->pos++;
    return c->pos > start ? 0 : -1;
}

/* An array of objects whose string members muscle/file/sha256/reason are kept. */
static int entries(scan *c, vetted_entry **out, int *count)
{
    if (expect(c, '[')) return -1;
    int cap = 0;
    if (peek(c) == ']') {
        c->pos++;
        return 0;
    }
    for (;;) {
        if (*count == cap) {
            cap = cap ? 2 * cap : 64;
            vetted_entry *t = realloc(*out, sizeof *t * (size_t)cap);
            if (!t) return -1;
            *out = t;
        }
        vetted_entry *e = &(*out)[*count];
        memset(e, 0, sizeof *e);
        if (expect(c, '{')) return -1;
        if (peek(c) != '}')
            for (;;) {
                char key[64];
                if (string(c, key, sizeof key) || expect(c, ':')) return -1;
                char *dst = NULL;
                size_t size = 0;
                if (strcmp(key, "muscle") == 0) dst = e->muscle, size = sizeof e->muscle;
                else if (strcmp(key, "file") == 0) dst = e->file, size = sizeof e->file;
                else if (strcmp(key, "sha256") == 0) dst = e->sha256, size = sizeof e->sha256;
                else if (strcmp(key, "reason") == 0) dst = e->reason, size = sizeof e->reason;
                if (dst && peek(c) == '"') {
                    if (string(c, dst, size)) return -1;
                } else if (skip_value(c)) return -1;
                if (peek(c) == ',') {
                    c->pos++;
                    continue;
                }
                break;
            }
        if (expect(c, '}')) return -1;
        if (!e->muscle[0]) return -1;
        (*count)++;
        if (peek(c) == ',') {
            c->pos++;
            continue;
        }
        return expect(c, ']');
    }
}

int vetted_read(const char *path, vetted *v, msk_error *err)
{
    memset(v, 0, sizeof *v);
    FILE *f = fopen(path, "rb");
    if (!f)
        return msk_error_set(err, "%s: no vetted.json: run `validator run` on these weights first; "
                                  "unvetted networks are not used", path);
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len + 65536 > cap) {
            cap = 2 * cap + 65536;
            char *t = realloc(buf, cap);
            if (!t) {
                free(buf);
                fclose(f);
                return msk_error_set(err, "out of memory");
            }
            buf = t;
        }
        size_t r = fread(buf + len, 1, cap - len, f);
        len += r;
        if (r == 0) break;
    }
    fclose(f);
    scan c = {buf, 0, len, 0};
    int ok = expect(&c, '{') == 0;
    int format = 0;
    while (ok) {
        char key[64];
        if (peek(&c) == '}') break;
        if (string(&c, key, sizeof key) || expect(&c, ':')) { ok = 0; break; }
        if (strcmp(key, "format") == 0) {
            char fmt[64];
            ok = string(&c, fmt, sizeof fmt) == 0 && strcmp(fmt, "morphosim-vetted-networks") == 0;
            format = ok;
        } else if (strcmp(key, "model_sha256") == 0) {
            ok = string(&c, v->model_sha256, sizeof v->model_sha256) == 0;
        } else if (strcmp(key, "muscles") == 0) {
            ok = entries(&c, &v->muscles, &v->n) == 0;
        } else if (strcmp(key, "failed") == 0) {
            ok = entries(&c, &v->failed, &v->nfailed) == 0;
        } else {
            ok = skip_value(&c) == 0;
        }
        if (ok && peek(&c) == ',') c.pos++;
        else if (ok && peek(&c) != '}') ok = 0;
    }
    size_t at = c.pos;
    free(buf);
    if (!ok || !format) {
        vetted_free(v);
        return msk_error_set(err, "%s: not a morphosim vetted.json (at byte %zu)", path, at);
    }
    for (int i = 0; i < v->n; i++)
        if (strlen(v->muscles[i].sha256) != 64 || !v->muscles[i].file[0]) {
            msk_error_set(err, "%s: entry of %s lacks its file or SHA-256", path, v->muscles[i].muscle);
            vetted_free(v);
            return MSK_FAIL;
        }
    return MSK_OK;
}

void vetted_free(vetted *v)
{
    free(v->muscles);
    free(v->failed);
    memset(v, 0, sizeof *v);
}

const vetted_entry *vetted_find(const vetted *v, const char *muscle)
{
    for (int i = 0; i < v->n; i++)
        if (strcmp(v->muscles[i].muscle, muscle) == 0) return &v->muscles[i];
    return NULL;
}

const vetted_entry *vetted_find_failed(const vetted *v, const char *muscle)
{
    for (int i = 0; i < v->nfailed; i++)
        if (strcmp(v->failed[i].muscle, muscle) == 0) return &v->failed[i];
    return NULL;
}
