/* msk/function.h - OpenSim functions used by joints and moving path points.
 *
 * Constant, LinearFunction, PolynomialFunction, SimmSpline; a MultiplierFunction
 * wrapper is folded into msk_function.scale. */
#ifndef MSK_FUNCTION_H
#define MSK_FUNCTION_H

#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Value at x; *dydx (if non-NULL) receives the first derivative. Both include
 * the multiplier scale. */
double msk_function_eval(const msk_model *m, const msk_function *f, double x,
                         double *dydx);

/* Value at x with first (*d1) and second (*d2) derivatives; d1 and d2 may be
 * NULL. All three include the multiplier scale. The value and first
 * derivative are computed exactly as msk_function_eval computes them (same
 * operations, bit-identical); the second derivative of a SimmSpline is
 * 2c + 6d dx on its interval (2c at an end knot) and 0 outside the knots,
 * where the spline continues as a straight line. */
double msk_function_eval2(const msk_model *m, const msk_function *f, double x,
                          double *d1, double *d2);

/* msk_function_eval2 plus the third derivative (*d3, may be NULL): 6d on a
 * SimmSpline interval, 0 outside the knots. The skeleton's derivatives of its
 * velocity-product terms need it (skeleton.h). */
double msk_function_eval3(const msk_model *m, const msk_function *f, double x,
                          double *d1, double *d2, double *d3);

/* Coefficients b, c, d of OpenSim's SimmSpline (Forsythe-Malcolm-Moler end
 * conditions) for knots x[n], values y[n]. Knot spacings below 1e-7 are raised
 * to 1e-7 as OpenSim does. Fails for n < 2 or decreasing knots. */
int msk_simmspline_coefficients(int n, const double *x, const double *y,
                                double *b, double *c, double *d,
                                msk_error *err);

#ifdef __cplusplus
}
#endif
#endif
