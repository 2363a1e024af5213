/* test_tsv.c - the strict TSV reader and number parser. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "msk/tsv.h"

static msk_tsv *from_string(const char *s, msk_error *err)
{
    return msk_tsv_read_memory(s, strlen(s), "t.tsv", err);
}

/* Reads text that must fail; returns the message. */
static const char *fails(const char *s, size_t n, msk_error *err)
{
    msk_tsv *t = msk_tsv_read_memory(s, n, "t.tsv", err);
    if (t) {
        msk_tsv_destroy(t);
        return "(read succeeded)";
    }
    return err->message;
}

static void test_parse_double(void)
{
    double v = 0;
    CHECK(msk_parse_double("1.5", &v) == MSK_OK && v == 1.5);
    CHECK(msk_parse_double("  -2e-3 ", &v) == MSK_OK && v == -2e-3);
    CHECK(msk_parse_double("+3", &v) == MSK_OK && v == 3);
    CHECK(msk_parse_double("-.5", &v) == MSK_OK && v == -0.5);
    CHECK(msk_parse_double("\t7\r\n", &v) == MSK_OK && v == 7);
    CHECK(msk_parse_double("1e-400", &v) == MSK_OK && v == 0); /* underflow */
    CHECK(msk_parse_double("0.1000000000000000055511151231257827", &v) ==
              MSK_OK && v == 0.1);
    const char *bad[] = {"", " ", "nan", "NaN", "-nan", "inf", "-inf",
                         "Infinity", "1e400", "-1e309", "1.5x", "1 2", "abc",
                         "0x10", "-0X1p3", "1,5", "--1", "e5", "."};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        v = 42;
        int status = msk_parse_double(bad[i], &v);
        if (status == MSK_OK)
            fprintf(stderr, "accepted '%s'\n", bad[i]);
        CHECK(status == MSK_FAIL && v == 42);
    }
    CHECK(msk_parse_double(NULL, &v) == MSK_FAIL);
}

static void test_basic(void)
{
    msk_error err = {{0}};
    msk_tsv *t = from_string("# comment\n\na\tb\n1\t2\n\n# x\n3\t4", &err);
    CHECK(t != NULL);
    if (!t)
        return;
    CHECK(t->ncol == 2 && t->nrow == 2);
    CHECK_STR(t->header[0], "a");
    CHECK_STR(t->header[1], "b");
    CHECK_STR(t->cells[3], "4");
    CHECK(t->line[0] == 4 && t->line[1] == 7);
    CHECK(msk_tsv_column(t, "b") == 1);
    CHECK(msk_tsv_column(t, "c") == -1);
    CHECK(msk_tsv_column(t, NULL) == -1);
    double v = 0;
    CHECK(msk_tsv_number(t, 1, 0, &v, &err) == MSK_OK && v == 3);
    CHECK(msk_tsv_number(t, 2, 0, &v, &err) == MSK_FAIL);
    CHECK(msk_tsv_number(t, 0, -1, &v, &err) == MSK_FAIL);
    CHECK_STR(t->name, "t.tsv");
    msk_tsv_destroy(t);
    msk_tsv_destroy(NULL);
}

static void test_crlf_and_spaces(void)
{
    msk_error err = {{0}};
    msk_tsv *t = from_string(" a \tb\r\n1\t 2 \r\n", &err);
    CHECK(t != NULL);
    if (!t)
        return;
    CHECK_STR(t->header[0], "a");   /* header names are trimmed */
    CHECK_STR(t->header[1], "b");   /* CR removed */
    CHECK_STR(t->cells[1], " 2 ");  /* cells are kept as written */
    double v = 0;
    CHECK(msk_tsv_number(t, 0, 1, &v, &err) == MSK_OK && v == 2);
    msk_tsv_destroy(t);

    /* Empty cells are cells. */
    t = from_string("a\tb\tc\n\t\t5\n", &err);
    CHECK(t && t->nrow == 1 && t->cells[0][0] == '\0');
    if (t) {
        CHECK(msk_tsv_number(t, 0, 0, &v, &err) == MSK_FAIL);
        CHECK_STR(err.message, "t.tsv:2: column 'a': '' is not a finite number");
    }
    msk_tsv_destroy(t);
}

static void test_errors(void)
{
    msk_error err = {{0}};
    CHECK_STR(fails("a\tb\n1\t2\n1\t2\t3\n", 14, &err),
              "t.tsv:3: expected 2 columns, found 3");
    CHECK_STR(fails("a\tb\n1\n", 6, &err), "t.tsv:2: expected 2 columns, found 1");
    CHECK_STR(fails("a\tb\n1\t2\t\n", 9, &err),
              "t.tsv:2: expected 2 columns, found 3");
    CHECK_STR(fails("", 0, &err), "t.tsv: no header row");
    CHECK_STR(fails("# only\n\n  \n", 11, &err), "t.tsv: no header row");
    CHECK_STR(fails("a\tb\ta\n", 6, &err), "t.tsv:1: duplicate column 'a'");
    CHECK_STR(fails("a\t\tb\n", 5, &err), "t.tsv:1: column 2 has an empty name");
    CHECK_STR(fails("a\tb\n1\t2\n3\0\t4\n", 13, &err), "t.tsv:3: NUL byte in text");
    CHECK_STR(fails("\0", 1, &err), "t.tsv:1: NUL byte in text");

    msk_tsv *t = from_string("x\ty\n1\tabc\n2\tnan\n3\t1e999\n4\t5 6\n", &err);
    CHECK(t != NULL);
    if (!t)
        return;
    double v;
    CHECK(msk_tsv_number(t, 0, 1, &v, &err) == MSK_FAIL);
    CHECK_STR(err.message, "t.tsv:2: column 'y': 'abc' is not a finite number");
    CHECK(msk_tsv_number(t, 1, 1, &v, &err) == MSK_FAIL);
    CHECK_STR(err.message, "t.tsv:3: column 'y': 'nan' is not a finite number");
    CHECK(msk_tsv_number(t, 2, 1, &v, &err) == MSK_FAIL);
    CHECK_STR(err.message, "t.tsv:4: column 'y': '1e999' is not a finite number");
    CHECK(msk_tsv_number(t, 3, 1, &v, &err) == MSK_FAIL);
    CHECK_STR(err.message, "t.tsv:5: column 'y': '5 6' is not a finite number");
    msk_tsv_destroy(t);
}

static void test_files(void)
{
    msk_error err = {{0}};
    CHECK(msk_tsv_read("/nonexistent/x.tsv", &err) == NULL);
    CHECK(strncmp(err.message, "/nonexistent/x.tsv: cannot open", 31) == 0);
    CHECK(msk_tsv_read(".", &err) == NULL);   /* a directory */
    CHECK(msk_tsv_read(NULL, &err) == NULL);

    const char *path = "test_tsv.tmp.tsv";
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f)
        return;
    /* Larger than the reader's first buffer, so it has to grow. */
    fputs("k\tv\n", f);
    for (int i = 0; i < 20000; i++)
        fprintf(f, "%d\t%.17g\n", i, i * 0.25);
    fclose(f);
    msk_tsv *t = msk_tsv_read(path, &err);
    CHECK(t != NULL);
    if (t) {
        CHECK(t->nrow == 20000 && t->line[19999] == 20001);
        double v = 0;
        CHECK(msk_tsv_number(t, 19999, 1, &v, &err) == MSK_OK && v == 19999 * 0.25);
        CHECK_STR(t->name, path);
    }
    msk_tsv_destroy(t);
    remove(path);
}

static void test_huge(void)
{
    msk_error err = {{0}};
    /* One 8 MB line without tabs. */
    size_t n = 8u << 20;
    char *s = malloc(n + 4);
    CHECK(s != NULL);
    if (!s)
        return;
    memset(s, '7', n);
    memcpy(s + n, "\n7\n", 3);
    msk_tsv *t = msk_tsv_read_memory(s, n + 3, "big", &err);
    CHECK(t && t->ncol == 1 && t->nrow == 1);
    msk_tsv_destroy(t);
    /* A very wide header and a long cell in a message. */
    for (size_t i = 0; i < n; i++)
        s[i] = i % 2 ? '\t' : (char)('a' + (i / 2) % 26);
    s[n - 1] = 'z';     /* no empty last name */
    t = msk_tsv_read_memory(s, n + 3, "wide", &err);
    CHECK(t == NULL);   /* 26 letters repeat: duplicate names */
    CHECK(strstr(err.message, "duplicate column") != NULL);
    memset(s, 'x', n);
    memcpy(s, "a\n", 2);
    t = msk_tsv_read_memory(s, n, "long", &err);
    CHECK(t && t->nrow == 1);
    double v;
    if (t) {
        CHECK(msk_tsv_number(t, 0, 0, &v, &err) == MSK_FAIL);
        CHECK(strlen(err.message) < 300);
    }
    msk_tsv_destroy(t);
    free(s);
}

/* Random bytes from a small alphabet that hits every branch: nothing may
 * crash, every success must be internally consistent. */
static void test_random(void)
{
    /* sizeof - 1 keeps the explicit NUL and drops the terminator. */
    static const char alphabet[] = "\t\n\r# 1.e-xa\0";
    uint64_t state = 0x9e3779b97f4a7c15u;
    char buf[96];
    for (int iter = 0; iter < 200000; iter++) {
        state = state * 6364136223846793005u + 1442695040888963407u;
        size_t n = (size_t)(state >> 58) + (size_t)(iter % 32);
        for (size_t i = 0; i < n; i++) {
            state = state * 6364136223846793005u + 1442695040888963407u;
            buf[i] = alphabet[(state >> 33) % (sizeof alphabet - 1)];
        }
        msk_error err = {{0}};
        msk_tsv *t = msk_tsv_read_memory(buf, n, "r", &err);
        if (!t) {
            CHECK(err.message[0] == 'r');
            continue;
        }
        CHECK(t->ncol >= 1 && t->nrow >= 0);
        for (int r = 0; r < t->nrow; r++)
            for (int c = 0; c < t->ncol; c++) {
                double v;
                if (msk_tsv_number(t, r, c, &v, &err) == MSK_OK)
                    CHECK(isfinite(v));
            }
        msk_tsv_destroy(t);
    }
}

int main(void)
{
    test_parse_double();
    test_basic();
    test_crlf_and_spaces();
    test_errors();
    test_files();
    test_huge();
    test_random();
    return check_report("test_tsv");
}
