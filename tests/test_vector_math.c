/* test_vector_math - the branch-free functions of core/src/vector_math.h
 * against libm, in ulp of libm's result, over the range each one states:
 * exp on [-708, 709] (0 below), expm1 and the networks' exp on [0, 40], tanh
 * on [-25, 25] (also near 0), log over positive normal doubles (and near 1),
 * sin and cos on [-2 pi, 2 pi] (absolute 1e-15 up to 1e5). Evaluated in
 * `#pragma omp simd` loops compiled with the library's hot-code flags
 * (tests/CMakeLists.txt), as muscle_point_vector.c and mlp_group.c call
 * them, and once more one value at a time. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "test_util.h"
#include "vector_math.h"

#define N 200000

typedef double (*fn)(double);

/* |y - ref| in units of the last place of ref (ref = 0: y must be 0). */
static double ulps(double y, double ref)
{
    if (ref == 0.0) return y == 0.0 ? 0.0 : INFINITY;
    double a = fabs(ref);
    return fabs(y - ref) / (nextafter(a, INFINITY) - a);
}

/* The vectorised loops (one per function: a call through a pointer would
 * not vectorise). */
#define SIMD_LOOP(name, f)                                                     \
    static void name(const double *x, double *y, int n)                       \
    {                                                                         \
        _Pragma("omp simd") for (int i = 0; i < n; i++) y[i] = f(x[i]);       \
    }
SIMD_LOOP(loop_exp, vm_exp)
SIMD_LOOP(loop_expm1, vm_expm1_nonnegative)
SIMD_LOOP(loop_exp_nonneg, vm_exp_nonnegative)
SIMD_LOOP(loop_tanh, vm_tanh)
SIMD_LOOP(loop_log, vm_log)
SIMD_LOOP(loop_sin, vm_sin)
SIMD_LOOP(loop_cos, vm_cos)

typedef void (*loop_fn)(const double *, double *, int);

/* Worst ulp (or absolute, abs_err) error of f over x against ref, in the
 * simd loop and one by one (the two must also agree bit for bit). */
static double worst_error(const char *name, loop_fn loop, fn one, fn ref, const double *x, double *y, int n,
                          int abs_err)
{
    loop(x, y, n);
    double worst = 0.0, at = 0.0;
    int same = 1;
    for (int i = 0; i < n; i++) {
        double r = ref(x[i]);
        double e = abs_err ? fabs(y[i] - r) : ulps(y[i], r);
        if (e > worst) { worst = e; at = x[i]; }
        volatile double xi = x[i];
        double yi = one(xi);
        if (yi != y[i] && !(isnan(yi) && isnan(y[i]))) same = 0;
    }
    printf("%-28s worst %s %.3g at x = %.17g%s\n", name, abs_err ? "absolute error" : "ulp", worst, at,
           same ? "" : " (simd loop and single calls differ)");
    CHECK(same);
    return worst;
}

static double one_exp(double x) { return vm_exp(x); }
static double one_expm1(double x) { return vm_expm1_nonnegative(x); }
static double one_exp_nonneg(double x) { return vm_exp_nonnegative(x); }
static double one_tanh(double x) { return vm_tanh(x); }
static double one_log(double x) { return vm_log(x); }
static double one_sin(double x) { return vm_sin(x); }
static double one_cos(double x) { return vm_cos(x); }

static void fill_uniform(test_rng *r, double *x, int n, double lo, double hi)
{
    for (int i = 0; i < n; i++) x[i] = test_uniform(r, lo, hi);
}

int main(void)
{
    double *x = malloc(sizeof *x * N), *y = malloc(sizeof *y * N);
    test_rng r = {20261217};

    fill_uniform(&r, x, N, -708.0, 709.0);
    for (int i = 0; i < 1000; i++) x[i] = test_uniform(&r, -1.0, 1.0) * pow(10.0, -i % 17);
    CHECK(worst_error("exp [-708, 709]", loop_exp, one_exp, exp, x, y, N, 0) <= 2.0);
    fill_uniform(&r, x, 1000, -1e4, -708.0001);
    CHECK(worst_error("exp below -708 (0)", loop_exp, one_exp, exp, x, y, 1000, 1) <= 3.4e-308);

    fill_uniform(&r, x, N, 0.0, 40.0);
    for (int i = 0; i < 2000; i++) x[i] = test_uniform(&r, 0.0, 1.0) * pow(10.0, -i % 20);
    CHECK(worst_error("expm1 [0, 40]", loop_expm1, one_expm1, expm1, x, y, N, 0) <= 3.0);
    CHECK(worst_error("exp (networks) [0, 40]", loop_exp_nonneg, one_exp_nonneg, exp, x, y, N, 0) <= 2.0);

    fill_uniform(&r, x, N, -25.0, 25.0);
    for (int i = 0; i < 4000; i++) x[i] = test_uniform(&r, -1.0, 1.0) * pow(10.0, -i % 20);
    CHECK(worst_error("tanh [-25, 25]", loop_tanh, one_tanh, tanh, x, y, N, 0) <= 4.0);

    for (int i = 0; i < N; i++) x[i] = pow(10.0, test_uniform(&r, -300.0, 300.0));
    for (int i = 0; i < 4000; i++) x[i] = 1.0 + test_uniform(&r, -1.0, 1.0) * pow(10.0, -i % 16);
    CHECK(worst_error("log (positive normals)", loop_log, one_log, log, x, y, N, 0) <= 2.0);

    fill_uniform(&r, x, N, -2 * TEST_PI, 2 * TEST_PI);
    for (int i = 0; i <= 16; i++) x[i] = i * TEST_PI / 4 - 2 * TEST_PI; /* quadrant boundaries */
    for (int i = 17; i < 2000; i++) x[i] = test_uniform(&r, -1.0, 1.0) * pow(10.0, -i % 20);
    CHECK(worst_error("sin [-2 pi, 2 pi]", loop_sin, one_sin, sin, x, y, N, 0) <= 2.0);
    CHECK(worst_error("cos [-2 pi, 2 pi]", loop_cos, one_cos, cos, x, y, N, 0) <= 2.0);
    fill_uniform(&r, x, N, -1e5, 1e5);
    CHECK(worst_error("sin [-1e5, 1e5]", loop_sin, one_sin, sin, x, y, N, 1) <= 1e-15);
    CHECK(worst_error("cos [-1e5, 1e5]", loop_cos, one_cos, cos, x, y, N, 1) <= 1e-15);

    /* the networks' tanh: absolute 2e-15 (it is 1 - 2/(e^2|x| + 1)) */
    fill_uniform(&r, x, N, -25.0, 25.0);
    double worst = 0.0;
    for (int i = 0; i < N; i++) worst = fmax(worst, fabs(vm_tanh_network(x[i]) - tanh(x[i])));
    printf("%-28s worst absolute error %.3g\n", "tanh (networks) [-25, 25]", worst);
    CHECK(worst <= 2e-15);

    free(x);
    free(y);
    return check_report("test_vector_math");
}
