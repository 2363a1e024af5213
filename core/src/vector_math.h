/* vector_math.h - branch-free exp, expm1, log, sin, cos and tanh for loops
 * that vectorise (private).
 *
 * libm's functions are calls with branches inside, so a loop that calls
 * them stays scalar; these are straight-line arithmetic (integer exponent
 * tricks, Taylor polynomials, selects), so `#pragma omp simd` loops over
 * muscles or network units vectorise with them, and every lane computes the
 * same operations whatever the vector width. Accuracy: a few ulp over the
 * ranges each function states (tests/test_vector_math.c checks them against
 * libm). Exponents go through int32: double <-> int32 conversions are vector
 * instructions from SSE2 on, double <-> int64 ones only with AVX-512DQ. */
#ifndef MSK_VECTOR_MATH_H
#define MSK_VECTOR_MATH_H

#include <math.h>
#include <stdint.h>
#include <string.h>

/* Always inlined: a call left in a loop keeps it scalar. */
#define VM_INLINE static inline __attribute__((always_inline))

#define VM_LOG2E 1.4426950408889634
#define VM_LN2_HI 6.93147180369123816490e-01
#define VM_LN2_LO 1.90821492927058770002e-10

/* 2^k for -1022 <= k <= 1023, from the exponent bits. */
VM_INLINE double vm_pow2i(int32_t k)
{
    int64_t bits = ((int64_t)k + 1023) << 52;
    double s;
    memcpy(&s, &bits, sizeof s);
    return s;
}

/* e^r - 1 for |r| <= ln2/2: Taylor to degree 13 (the next term is below
 * 1.2e-17 r). Horner written out: a loop here would keep the caller from
 * vectorising. */
VM_INLINE double vm_expm1_reduced(double r)
{
    double p = 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    return p * r;
}

/* exp(x) for 0 <= x <= 40 as 2^k e^r, |r| <= ln2/2, Taylor to degree 13
 * (1 ulp; 12 ulp near 40 under MSK_FAST_FLAGS, whose reassociation folds
 * the two-part reduction). The networks' tanh (mlp.c, mlp_group.c, both
 * MSK_FAST_FLAGS) uses it: both evaluators must keep these exact operations
 * to give the same bits, so it stays apart from vm_exp. */
VM_INLINE double vm_exp_nonnegative(double x)
{
    int32_t k = (int32_t)(x * VM_LOG2E + 0.5);
    double kf = (double)k;
    double r = (x - kf * VM_LN2_HI) - kf * VM_LN2_LO;
    double p = 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    return p * vm_pow2i(k);
}

/* The networks' tanh, to ~2e-15 absolute; beyond |x| = 20 it is 1 in double
 * anyway. The clamp 2 min(|x|, 20) is written as arithmetic: a comparison
 * would stay a branch outside a simd loop (fmin needs finite-math) and keep
 * the loops scalar. */
VM_INLINE double vm_tanh_network(double x)
{
    double ax = fabs(x);
    double e = vm_exp_nonnegative(ax + 20.0 - fabs(ax - 20.0));
    return copysign(1.0 - 2.0 / (e + 1.0), x);
}

/* The bits of a double and back (memcpy: free after optimisation). */
VM_INLINE int64_t vm_bits(double x)
{
    int64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

VM_INLINE double vm_from_bits(int64_t b)
{
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* All ones for a true condition, else 0; vm_blend picks a where the mask is
 * set, else b. Bit operations, not a ?: : GCC turns a ?: into branches and
 * threads the code behind them into copies, which if-conversion cannot undo,
 * and the loop stays scalar. */
VM_INLINE int64_t vm_mask(int cond) { return -(int64_t)cond; }
VM_INLINE double vm_blend(int64_t mask, double a, double b)
{
    return vm_from_bits((vm_bits(a) & mask) | (vm_bits(b) & ~mask));
}

/* Rounds to the nearest integer (halves away from 0) through int32: |x| < 2^31. */
VM_INLINE int32_t vm_round_int(double x) { return (int32_t)(x + copysign(0.5, x)); }

/* exp(x) for any x: arguments are clamped to [-708, 709] (e^709 is near the
 * largest double), and below -708 the result is 0 (the true value is below
 * 3.3e-308 there). NaN stays NaN. */
VM_INLINE double vm_exp(double x)
{
    int64_t low = vm_mask(x < -708.0);
    double xc = vm_blend(low, -708.0, vm_blend(vm_mask(x > 709.0), 709.0, x));
    int32_t k = vm_round_int(xc * VM_LOG2E);
    double kf = (double)k;
    double r = (xc - kf * VM_LN2_HI) - kf * VM_LN2_LO;
    double e = (vm_expm1_reduced(r) + 1.0) * vm_pow2i(k);
    return vm_blend(low, 0.0, e);
}

/* e^x - 1 for 0 <= x <= 40 (relative error a few ulp, also near 0):
 * 2^k (e^r - 1) + (2^k - 1), both terms of one sign for k >= 1. */
VM_INLINE double vm_expm1_nonnegative(double x)
{
    int32_t k = (int32_t)(x * VM_LOG2E + 0.5);
    double kf = (double)k;
    double r = (x - kf * VM_LN2_HI) - kf * VM_LN2_LO;
    double s = vm_pow2i(k);
    return s * vm_expm1_reduced(r) + (s - 1.0);
}

/* tanh(x) for any x, a few ulp relative (also near 0, unlike
 * vm_tanh_network): expm1(2|x|) / (expm1(2|x|) + 2), |x| clamped to 20
 * (tanh is 1 in double beyond). */
VM_INLINE double vm_tanh(double x)
{
    double ax = fabs(x);
    double e = vm_expm1_nonnegative(vm_blend(vm_mask(ax > 20.0), 40.0, 2.0 * ax));
    return copysign(e / (e + 2.0), x);
}

/* log(x) for positive normal x: x = 2^e m, m in [sqrt(1/2), sqrt(2)), log m =
 * 2 atanh(s), s = (m - 1)/(m + 1), |s| <= 0.1716, odd series to s^19 (the
 * next term is below 1e-17 s). The exponent e comes from the bits; the
 * int64 -> int32 narrowing keeps the conversion to double a 32-bit one. */
VM_INLINE double vm_log(double x)
{
    const int64_t sqrt_half_bits = 0x3fe6a09e667f3bcdLL;
    int64_t bits = vm_bits(x);
    int64_t e = (bits - sqrt_half_bits) >> 52;
    double m = vm_from_bits(bits - (int64_t)((uint64_t)e << 52));
    double ef = (double)(int32_t)e;
    double f = m - 1.0;
    double s = f / (m + 1.0), s2 = s * s;
    double p = 1.0 / 19.0;
    p = p * s2 + 1.0 / 17.0;
    p = p * s2 + 1.0 / 15.0;
    p = p * s2 + 1.0 / 13.0;
    p = p * s2 + 1.0 / 11.0;
    p = p * s2 + 1.0 / 9.0;
    p = p * s2 + 1.0 / 7.0;
    p = p * s2 + 1.0 / 5.0;
    p = p * s2 + 1.0 / 3.0;
    double twos = 2.0 * s;
    return ef * VM_LN2_HI + (twos + (twos * s2 * p + ef * VM_LN2_LO));
}

/* sin and cos of |r| <= pi/4: Taylor to r^15 and r^16 (the next terms are
 * below 5e-17). */
VM_INLINE double vm_sin_reduced(double r)
{
    double r2 = r * r;
    double p = -1.0 / 1307674368000.0;
    p = p * r2 + 1.0 / 6227020800.0;
    p = p * r2 - 1.0 / 39916800.0;
    p = p * r2 + 1.0 / 362880.0;
    p = p * r2 - 1.0 / 5040.0;
    p = p * r2 + 1.0 / 120.0;
    p = p * r2 - 1.0 / 6.0;
    return r + r * r2 * p;
}

VM_INLINE double vm_cos_reduced(double r)
{
    double r2 = r * r;
    double p = 1.0 / 20922789888000.0;
    p = p * r2 - 1.0 / 87178291200.0;
    p = p * r2 + 1.0 / 479001600.0;
    p = p * r2 - 1.0 / 3628800.0;
    p = p * r2 + 1.0 / 40320.0;
    p = p * r2 - 1.0 / 720.0;
    p = p * r2 + 1.0 / 24.0;
    p = p * r2 - 0.5;
    return 1.0 + r2 * p;
}

/* x = n pi/2 + r, |r| <= pi/4, for |x| <= 1e5: pi/2 in three parts of 33
 * bits and a tail (fdlibm's), so n times each part is exact; the tail keeps
 * the few ulp next to the zeros (sin(-2 pi) is 2.4e-16). */
VM_INLINE double vm_reduce_half_pi(double x, int32_t *n)
{
    const double two_over_pi = 6.36619772367581382433e-01, pio2_1 = 1.57079632673412561417e+00,
                 pio2_2 = 6.07710050630396597660e-11, pio2_3 = 2.02226624871116645580e-21,
                 pio2_3t = 8.47842766036889956997e-32;
    int32_t k = vm_round_int(x * two_over_pi);
    double kf = (double)k;
    *n = k;
    return (((x - kf * pio2_1) - kf * pio2_2) - kf * pio2_3) - kf * pio2_3t;
}

/* sin x, cos x for |x| <= 1e5: the quadrant n mod 4 picks +-sin r or +-cos r. */
VM_INLINE double vm_sin(double x)
{
    int32_t n;
    double r = vm_reduce_half_pi(x, &n);
    double s = vm_sin_reduced(r), c = vm_cos_reduced(r);
    double v = vm_blend(vm_mask(n & 1), c, s);
    return vm_blend(vm_mask((n >> 1) & 1), -v, v);
}

VM_INLINE double vm_cos(double x)
{
    int32_t n;
    double r = vm_reduce_half_pi(x, &n);
    double s = vm_sin_reduced(r), c = vm_cos_reduced(r);
    double v = vm_blend(vm_mask(n & 1), s, c);
    return vm_blend(vm_mask(((n + 1) >> 1) & 1), -v, v);
}

#endif
