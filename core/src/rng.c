/* rng.c - Philox4x32-10 and uniform doubles from it. */
#include "msk/rng.h"

#define PHILOX_M0 0xD2511F53u
#define PHILOX_M1 0xCD9E8D57u
#define PHILOX_W0 0x9E3779B9u
#define PHILOX_W1 0xBB67AE85u

static void mulhilo(uint32_t a, uint32_t b, uint32_t *hi, uint32_t *lo)
{
    uint64_t p = (uint64_t)a * b;
    *hi = (uint32_t)(p >> 32);
    *lo = (uint32_t)p;
}

void msk_philox4x32(const uint32_t counter[4], const uint32_t key[2], uint32_t out[4])
{
    uint32_t c0 = counter[0], c1 = counter[1], c2 = counter[2], c3 = counter[3];
    uint32_t k0 = key[0], k1 = key[1];
    for (int round = 0; round < 10; round++) {
        uint32_t hi0, lo0, hi1, lo1;
        mulhilo(PHILOX_M0, c0, &hi0, &lo0);
        mulhilo(PHILOX_M1, c2, &hi1, &lo1);
        uint32_t n0 = hi1 ^ c1 ^ k0, n2 = hi0 ^ c3 ^ k1;
        c0 = n0;
        c1 = lo1;
        c2 = n2;
        c3 = lo0;
        k0 += PHILOX_W0;
        k1 += PHILOX_W1;
    }
    out[0] = c0;
    out[1] = c1;
    out[2] = c2;
    out[3] = c3;
}

static double bits_to_unit(uint32_t hi, uint32_t lo)
{
    uint64_t v = ((uint64_t)hi << 32 | lo) >> 11;
    return (double)v * 0x1.0p-53;
}

void msk_rng_uniform(uint64_t seed, uint32_t stream, uint32_t i, uint32_t j,
                     uint32_t k, int n, double *out)
{
    const uint32_t key[2] = {(uint32_t)seed, (uint32_t)(seed >> 32)};
    for (int block = 0; 2 * block < n; block++) {
        /* The last counter word carries the stream (8 bits) and the block. */
        const uint32_t counter[4] = {i, j, k, (stream << 24) | (uint32_t)block};
        uint32_t bits[4];
        msk_philox4x32(counter, key, bits);
        out[2 * block] = bits_to_unit(bits[0], bits[1]);
        if (2 * block + 1 < n) out[2 * block + 1] = bits_to_unit(bits[2], bits[3]);
    }
}

double msk_rng_next(uint64_t seed, uint64_t *counter)
{
    uint64_t c = (*counter)++;
    double u;
    msk_rng_uniform(seed, 255, (uint32_t)(c >> 32), (uint32_t)c, 0, 1, &u);
    return u;
}
