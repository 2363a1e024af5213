/* model_build.h (internal to libmsk) - growing and compiling an msk_model
 * while a reader fills it. */
#ifndef MSK_MODEL_BUILD_H
#define MSK_MODEL_BUILD_H

#include "msk/model.h"

/* Appends a name to m->names; returns its offset, or -1 when out of memory. */
int msk_model_add_name(msk_model *m, const char *s);

/* Appends a function and its data to m->functions / m->fdata and returns its
 * index (or -1 with err set). data: constant [v] (n = 1), linear [slope,
 * intercept] (n = 2), polynomial coefficients highest power first (n >= 1),
 * spline knots x (n >= 2) with values in `y` (NULL otherwise); the spline
 * coefficients are computed here. scale/has_multiplier: MultiplierFunction. */
int msk_model_add_function(msk_model *m, msk_function_type type, int n,
                           const double *data, const double *y, double scale,
                           int has_multiplier, msk_error *err);

/* Finishes a model whose reader has filled bodies (ground at index 0, with
 * its name), joints (parent_body, child_body, coord_adr/ncoord, axes, offset
 * frames), coords, points, muscles (point_adr/npoint and parameters),
 * geometry, contacts and markers: derives body parents and joints, the joint
 * order, body_coord, and the muscle topology (msk_path_topology). Fails for
 * a body with two parent joints, a body not connected to ground, or a loop. */
int msk_model_compile(msk_model *m, msk_error *err);

/* Row-major rotation from body-fixed X-Y-Z angles: Rx(o0) Ry(o1) Rz(o2). */
void msk_rotation_xyz(const double o[3], double R[9]);

#endif
