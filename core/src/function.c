/* function.c - values and first and second derivatives of the OpenSim function
 * types. */
#include <math.h>
#include <stddef.h>

#include "msk/function.h"

/* OpenSim treats an abscissa this close to an end knot as that knot. */
#define SPLINE_KNOT_TOLERANCE 2e-13
/* OpenSim raises smaller knot spacings to this value. */
#define SPLINE_MIN_SPACING 1e-7

static double spacing(const double *x, int i)
{
    double h = x[i + 1] - x[i];
    return h < SPLINE_MIN_SPACING ? SPLINE_MIN_SPACING : h;
}

/* Forsythe, Malcolm & Moler's spline (as in OpenSim's SimmSpline): the end
 * conditions match the third derivative of the cubic through the end four
 * knots. The elimination order follows theirs so results agree bitwise. */
int msk_simmspline_coefficients(int n, const double *x, const double *y,
                                double *b, double *c, double *d, msk_error *err)
{
    if (n < 2) return msk_error_set(err, "SimmSpline needs at least 2 knots, got %d", n);
    for (int i = 0; i + 1 < n; i++)
        if (!(x[i + 1] >= x[i]))
            return msk_error_set(err, "SimmSpline knots must increase (x[%d] = %g, x[%d] = %g)",
                                 i, x[i], i + 1, x[i + 1]);
    if (n < 3) {
        b[0] = b[1] = (y[1] - y[0]) / spacing(x, 0);
        c[0] = c[1] = d[0] = d[1] = 0.0;
        return MSK_OK;
    }
    int last = n - 1;
    /* d holds spacings, b the diagonal, c the right-hand side (delta jumps). */
    d[0] = spacing(x, 0);
    c[1] = (y[1] - y[0]) / d[0];
    for (int i = 1; i < last; i++) {
        d[i] = spacing(x, i);
        b[i] = 2.0 * (d[i - 1] + d[i]);
        c[i + 1] = (y[i + 1] - y[i]) / d[i];
        c[i] = c[i + 1] - c[i];
    }
    b[0] = -d[0];
    b[last] = -d[n - 2];
    c[0] = 0.0;
    c[last] = 0.0;
    if (n > 3) {
        double d1 = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0]);
        double d2 = c[n - 2] / (x[n - 1] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4]);
        c[0] = d1 * d[0] * d[0] / (x[3] - x[0]);
        c[last] = -d2 * d[n - 2] * d[n - 2] / (x[n - 1] - x[n - 4]);
    }
    for (int i = 1; i <= last; i++) {
        double t = d[i - 1] / b[i - 1];
        b[i] -= t * d[i - 1];
        c[i] -= t * c[i - 1];
    }
    c[last] /= b[last];
    for (int i = last - 1; i >= 0; i--) c[i] = (c[i] - d[i] * c[i + 1]) / b[i];

    b[last] = (y[last] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[last]);
    for (int i = 0; i < last; i++) {
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
        d[i] = (c[i + 1] - c[i]) / d[i];
        c[i] = 3.0 * c[i];
    }
    c[last] = 3.0 * c[last];
    d[last] = d[n - 2];
    return MSK_OK;
}

/* Interval k with x[k] <= t <= x[k+1] (t strictly inside the knot range). */
static int spline_interval(int n, const double *x, double t)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (t < x[mid]) hi = mid;
        else lo = mid;
    }
    return lo;
}

static double spline_eval(int n, const double *p, double t, double *dydx)
{
    const double *x = p, *y = p + n, *b = p + 2 * n, *c = p + 3 * n, *d = p + 4 * n;
    int last = n - 1;
    if (t < x[0] || t > x[last]) { /* linear extrapolation with the end slope */
        int e = t < x[0] ? 0 : last;
        *dydx = b[e];
        return y[e] + (t - x[e]) * b[e];
    }
    if (fabs(t - x[0]) < SPLINE_KNOT_TOLERANCE) { *dydx = b[0]; return y[0]; }
    if (fabs(t - x[last]) < SPLINE_KNOT_TOLERANCE) { *dydx = b[last]; return y[last]; }
    int k = spline_interval(n, x, t);
    double dx = t - x[k];
    *dydx = b[k] + dx * (2.0 * c[k] + 3.0 * dx * d[k]);
    return y[k] + dx * (b[k] + dx * (c[k] + dx * d[k]));
}

static double polynomial_eval(int n, const double *c, double t, double *dydx)
{
    double v = c[0], dv = 0.0;
    for (int i = 1; i < n; i++) {
        dv = dv * t + v;
        v = v * t + c[i];
    }
    *dydx = dv;
    return v;
}

double msk_function_eval(const msk_model *m, const msk_function *f, double x,
                         double *dydx)
{
    const double *p = m->fdata + f->adr;
    double v, dv;
    switch (f->type) {
    case MSK_FN_LINEAR:
        v = p[0] * x + p[1];
        dv = p[0];
        break;
    case MSK_FN_POLYNOMIAL:
        v = polynomial_eval(f->n, p, x, &dv);
        break;
    case MSK_FN_SIMMSPLINE:
        v = spline_eval(f->n, p, x, &dv);
        break;
    case MSK_FN_CONSTANT:
    default:
        v = p[0];
        dv = 0.0;
        break;
    }
    if (dydx) *dydx = f->scale * dv;
    return f->scale * v;
}

/* ---- value and first to third derivatives ------------------------------- */
/* Same operations as spline_eval for the value and slope (bit-identical). The
 * third derivative is 6d on an interval (6d[0] at the first knot) and 0 at
 * the last knot and outside, where the spline continues as a straight line. */
static double spline_eval3(int n, const double *p, double t, double *d1, double *d2, double *d3)
{
    const double *x = p, *y = p + n, *b = p + 2 * n, *c = p + 3 * n, *d = p + 4 * n;
    int last = n - 1;
    if (t < x[0] || t > x[last]) {
        int e = t < x[0] ? 0 : last;
        *d1 = b[e];
        *d2 = *d3 = 0.0;
        return y[e] + (t - x[e]) * b[e];
    }
    if (fabs(t - x[0]) < SPLINE_KNOT_TOLERANCE) {
        *d1 = b[0]; *d2 = 2.0 * c[0]; *d3 = 6.0 * d[0];
        return y[0];
    }
    if (fabs(t - x[last]) < SPLINE_KNOT_TOLERANCE) {
        *d1 = b[last]; *d2 = 2.0 * c[last]; *d3 = 0.0;
        return y[last];
    }
    int k = spline_interval(n, x, t);
    double dx = t - x[k];
    *d1 = b[k] + dx * (2.0 * c[k] + 3.0 * dx * d[k]);
    *d2 = 2.0 * c[k] + 6.0 * dx * d[k];
    *d3 = 6.0 * d[k];
    return y[k] + dx * (b[k] + dx * (c[k] + dx * d[k]));
}

/* Horner for p, p', p'' and p''' (each update uses the lower derivative
 * before its own update). */
static double polynomial_eval3(int n, const double *c, double t, double *d1, double *d2, double *d3)
{
    double v = c[0], dv = 0.0, ddv = 0.0, dddv = 0.0;
    for (int i = 1; i < n; i++) {
        dddv = dddv * t + 3.0 * ddv;
        ddv = ddv * t + 2.0 * dv;
        dv = dv * t + v;
        v = v * t + c[i];
    }
    *d1 = dv;
    *d2 = ddv;
    *d3 = dddv;
    return v;
}

double msk_function_eval3(const msk_model *m, const msk_function *f, double x,
                          double *d1, double *d2, double *d3)
{
    const double *p = m->fdata + f->adr;
    double v, dv = 0.0, ddv = 0.0, dddv = 0.0;
    switch (f->type) {
    case MSK_FN_LINEAR:
        v = p[0] * x + p[1];
        dv = p[0];
        break;
    case MSK_FN_POLYNOMIAL:
        v = polynomial_eval3(f->n, p, x, &dv, &ddv, &dddv);
        break;
    case MSK_FN_SIMMSPLINE:
        v = spline_eval3(f->n, p, x, &dv, &ddv, &dddv);
        break;
    case MSK_FN_CONSTANT:
    default:
        v = p[0];
        break;
    }
    if (d1) *d1 = f->scale * dv;
    if (d2) *d2 = f->scale * ddv;
    if (d3) *d3 = f->scale * dddv;
    return f->scale * v;
}

double msk_function_eval2(const msk_model *m, const msk_function *f, double x,
                          double *d1, double *d2)
{
    return msk_function_eval3(m, f, x, d1, d2, NULL);
}
