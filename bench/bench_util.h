/* bench_util.h - what the C benches share: a monotonic clock and a small
 * reproducible uniform stream for their inputs. */
#ifndef MSK_BENCH_UTIL_H
#define MSK_BENCH_UTIL_H

#include <time.h>

static inline double bench_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* splitmix64: uniform in [lo, hi). */
static inline double bench_uniform(unsigned long long *s, double lo, double hi)
{
    unsigned long long z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return lo + (hi - lo) * ((double)(z >> 11) * 0x1.0p-53);
}

#endif
