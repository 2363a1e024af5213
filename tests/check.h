/* check.h - minimal assertions for the C tests: every failed check prints
 * file:line and the expression, and the test exits non-zero at the end. */
#ifndef MSK_TEST_CHECK_H
#define MSK_TEST_CHECK_H

#include <stdio.h>
#include <string.h>

static int check_failures = 0;
static int check_count = 0;

#define CHECK(cond)                                                         \
    do {                                                                    \
        check_count++;                                                      \
        if (!(cond)) {                                                      \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, \
                    #cond);                                                 \
            check_failures++;                                               \
        }                                                                   \
    } while (0)

/* String equality with both values shown on failure. */
#define CHECK_STR(a, b)                                                     \
    do {                                                                    \
        const char *check_a_ = (a), *check_b_ = (b);                        \
        check_count++;                                                      \
        if (!check_a_ || !check_b_ || strcmp(check_a_, check_b_) != 0) {    \
            fprintf(stderr, "%s:%d: check failed: %s == %s\n  got:      "  \
                    "%s\n  expected: %s\n", __FILE__, __LINE__, #a, #b,      \
                    check_a_ ? check_a_ : "(null)",                         \
                    check_b_ ? check_b_ : "(null)");                        \
            check_failures++;                                               \
        }                                                                   \
    } while (0)

static int check_report(const char *name)
{
    printf("%s: %d checks, %d failed\n", name, check_count, check_failures);
    return check_failures ? 1 : 0;
}

#endif
