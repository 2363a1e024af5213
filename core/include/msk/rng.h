/* msk/rng.h - counter-based random numbers (Philox4x32-10, Salmon et al.,
 * SC'11). A draw is a pure function of (seed, stream, i, j, k, dim), so
 * results do not depend on thread count or evaluation order. */
#ifndef MSK_RNG_H
#define MSK_RNG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* One Philox4x32-10 block: 128 random bits for a 128-bit counter and a 64-bit
 * key. */
void msk_philox4x32(const uint32_t counter[4], const uint32_t key[2], uint32_t out[4]);

/* n uniform doubles in [0, 1) (53 random bits each) for dims 0..n-1 of the
 * draw (seed, stream, i, j, k). stream < 256 separates uses (factors, poses,
 * ...); i, j, k are e.g. model, muscle, sample. */
void msk_rng_uniform(uint64_t seed, uint32_t stream, uint32_t i, uint32_t j,
                     uint32_t k, int n, double *out);

/* A sequential stream for benches and tests: the uniform double of draw
 * *counter (then incremented) under seed. */
double msk_rng_next(uint64_t seed, uint64_t *counter);

#ifdef __cplusplus
}
#endif
#endif
