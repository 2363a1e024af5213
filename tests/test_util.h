/* test_util.h - small helpers shared by the C tests: where the shared data
 * lives, a reproducible random stream, and failure reporting. */
#ifndef MSK_TEST_UTIL_H
#define MSK_TEST_UTIL_H

#include <math.h>

#define TEST_PI 3.14159265358979323846
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/model.h"
#include "msk/osim.h"

/* MSK_SHARED from the environment, else the path CMake compiled in. */
static inline const char *test_shared_dir(void)
{
    const char *env = getenv("MSK_SHARED");
    if (env && *env) return env;
#ifdef MSK_SHARED_DEFAULT
    return MSK_SHARED_DEFAULT;
#else
    return "../shared";
#endif
}

static inline void test_shared_path(char *out, size_t size, const char *rel)
{
    snprintf(out, size, "%s/%s", test_shared_dir(), rel);
}

/* Reads the generic model or exits with the reader's message. */
static inline msk_model *test_read_generic(void)
{
    char path[4096];
    msk_error err;
    test_shared_path(path, sizeof path, "models/Hamner_modified.osim");
    msk_model *m = msk_osim_read(path, &err);
    if (!m) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    return m;
}

/* splitmix64: tiny, reproducible, good enough for test inputs. */
typedef struct test_rng { uint64_t state; } test_rng;

static inline double test_uniform(test_rng *r, double lo, double hi)
{
    uint64_t z = (r->state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return lo + (hi - lo) * ((double)(z >> 11) * 0x1.0p-53);
}

/* Running ranges of the reference implementation (radians); other
 * coordinates stay at their default. */
static inline int test_running_range(const char *coord, double *lo, double *hi)
{
    static const struct { const char *prefix; double lo, hi; } ranges[] = {
        {"hip_flexion", -30, 70},   {"hip_adduction", -20, 20}, {"hip_rotation", -20, 35},
        {"knee_angle", -120, 10},   {"ankle_angle", -50, 50},   {"subtalar_angle", -35, 35},
        {"mtp_angle", -10, 60},     {"lumbar_extension", -45, 45},
        {"lumbar_bending", -45, 45}, {"lumbar_rotation", -45, 45},
    };
    for (size_t i = 0; i < sizeof ranges / sizeof ranges[0]; i++)
        if (strncmp(coord, ranges[i].prefix, strlen(ranges[i].prefix)) == 0) {
            *lo = ranges[i].lo * TEST_PI / 180.0;
            *hi = ranges[i].hi * TEST_PI / 180.0;
            return 1;
        }
    return 0;
}

static int test_failures = 0;

#define TEST_CHECK(cond, ...)                            \
    do {                                                 \
        if (!(cond)) {                                   \
            test_failures++;                             \
            if (test_failures <= 20) {                   \
                fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); \
                fprintf(stderr, __VA_ARGS__);            \
                fputc('\n', stderr);                     \
            }                                            \
        }                                                \
    } while (0)

static inline int test_finish(const char *name)
{
    if (test_failures) {
        fprintf(stderr, "%s: %d failure(s)\n", name, test_failures);
        return 1;
    }
    printf("%s: ok\n", name);
    return 0;
}

#endif
