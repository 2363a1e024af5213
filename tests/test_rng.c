/* test_rng.c - Philox4x32-10 against the Random123 known-answer vectors,
 * order independence, uniformity of msk_rng_uniform (chi-square on 64 bins),
 * and SHA-256 against FIPS 180-4 examples. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "msk/rng.h"
#include "msk/sha256.h"
#include "test_util.h"

static void known_answers(void)
{
    static const uint32_t vectors[3][10] = {
        {0, 0, 0, 0, 0, 0, 0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8},
        {0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff,
         0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd},
        {0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344, 0xa4093822, 0x299f31d0,
         0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1},
    };
    for (int v = 0; v < 3; v++) {
        uint32_t out[4];
        msk_philox4x32(vectors[v], vectors[v] + 4, out);
        TEST_CHECK(memcmp(out, vectors[v] + 6, sizeof out) == 0, "Philox known answer %d", v);
    }
}

static void uniformity(void)
{
    enum { BINS = 64, DRAWS = 640000 };
    long count[BINS] = {0};
    double draw[3];
    for (uint32_t s = 0; s < DRAWS / 3; s++) {
        msk_rng_uniform(12345, 1, 7, s / 1000, s % 1000, 3, draw);
        for (int d = 0; d < 3; d++) {
            TEST_CHECK(draw[d] >= 0.0 && draw[d] < 1.0, "draw out of [0,1): %g", draw[d]);
            count[(int)(draw[d] * BINS)]++;
        }
    }
    double expected = (double)(DRAWS / 3 * 3) / BINS, chi2 = 0.0;
    for (int b = 0; b < BINS; b++) chi2 += (count[b] - expected) * (count[b] - expected) / expected;
    /* 63 degrees of freedom: the 99.9% quantile is 103.4. */
    printf("chi-square over %d bins: %.1f (99.9%% quantile 103.4)\n", BINS, chi2);
    TEST_CHECK(chi2 < 103.4, "not uniform: chi-square %.1f", chi2);
}

static void independence_of_order(void)
{
    double a[5], b[5], c[2];
    msk_rng_uniform(1, 2, 3, 4, 5, 5, a);
    msk_rng_uniform(1, 2, 3, 4, 5, 2, c); /* a shorter draw is a prefix */
    msk_rng_uniform(1, 2, 3, 4, 5, 5, b);
    TEST_CHECK(memcmp(a, b, sizeof a) == 0 && memcmp(a, c, sizeof c) == 0, "draws depend on history");
    msk_rng_uniform(1, 3, 3, 4, 5, 2, c);
    TEST_CHECK(c[0] != a[0], "streams collide");
}

static void sha256_vectors(void)
{
    char hex[65];
    msk_sha256_hex("abc", 3, hex);
    TEST_CHECK(strcmp(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad") == 0, "sha256(abc) = %s", hex);
    msk_sha256_hex("", 0, hex);
    TEST_CHECK(strcmp(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855") == 0, "sha256('') = %s", hex);
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    msk_sha256_hex(two, strlen(two), hex);
    TEST_CHECK(strcmp(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1") == 0, "sha256(448 bits) = %s", hex);
}

int main(void)
{
    known_answers();
    uniformity();
    independence_of_order();
    sha256_vectors();
    return test_finish("test_rng");
}
