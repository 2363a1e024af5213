/* msk/motion.h - OpenSim / SIMM motion files (.mot) and their splines.
 *
 * Format: header lines up to a line `endheader` (any case, surrounding white
 * space allowed), then a column header whose first name is `time`, then one
 * row of numbers per line, separated by tabs or spaces. Trailing tabs,
 * spaces and CRs, blank lines, leading padding and unknown header lines are
 * tolerated. Header keys (any case, `key=value` or `key value`):
 *   inDegrees=yes|no    units of the rotational coordinates
 *   version=N           file version (OpenSim writes 1)
 *   nRows / nr / datarows, nColumns / nc / datacolumns
 *                       informative only: the rows and columns present are
 *                       read whatever these say (no error, no message)
 *   "Angles are in degrees." / "Angles are in radians."   (old OpenSim)
 * Units when the file does not say (no inDegrees key, no "Angles are"
 * line): as OpenSim 4.x's Storage reader, a legacy file without `version`
 * (or version < 1, the SIMM form of both ../shared/motions files) named
 * *.mot is in degrees; a file with version >= 1, or not named *.mot, is in
 * radians (OpenSim's default inDegrees=no). An explicit inDegrees is always
 * obeyed (OpenSim itself ignores inDegrees=no in a legacy .mot).
 *
 * A column named like a rotational coordinate of the model given to the
 * reader is converted from degrees to radians when the file is in degrees; a
 * coordinate is rotational when one of its joint's rotation axes
 * (axes[0..2]) has it. Every other column (translations in metres,
 * `<muscle>/activation`, unknown names) is kept as it is in the file.
 *
 * Errors are one line "file:line: message": no `endheader`, no column header
 * or one not starting with `time`, duplicate column names, a row with the
 * wrong number of values, a value that is not a finite number (the message
 * names the column), time not strictly increasing, fewer than 2 rows, a NUL
 * byte, an unknown inDegrees value, time steps too small for a finite
 * spline. */
#ifndef MSK_MOTION_H
#define MSK_MOTION_H

#include <stddef.h>
#include "msk/error.h"
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct msk_motion {
    char *name;          /* file name for messages                          */
    int nrow, ncol;      /* data rows (>= 2); columns after time (>= 1)     */
    char **columns;      /* ncol names                                      */
    double *time;        /* nrow, strictly increasing                       */
    double *values;      /* nrow x ncol, row-major: values[r * ncol + c];
                            rotational coordinates in radians when read
                            with a model (see `converted`)                  */
    double *spline;      /* internal: cubic spline coefficients per column:
                            spline[((size_t)c * (nrow - 1) + i) * 4 + k],
                            value = sum_k coef_k (t - time[i])^k on
                            [time[i], time[i+1]]                            */
    int in_degrees;      /* the file's rotations are in degrees             */
    int converted;       /* rotational columns were converted to radians at
                            reading (in_degrees and a model was given)      */
} msk_motion;

/* Reads a motion file. m may be NULL: then no column is converted (values
 * exactly as in the file) and msk_motion_pose converts on the fly. */
msk_motion *msk_motion_read(const char *path, const msk_model *m,
                            msk_error *err);
/* Same from memory; `name` stands for the file in messages and decides the
 * units of a legacy file (*.mot: degrees, see above). */
msk_motion *msk_motion_read_memory(const char *buffer, size_t size,
                                   const char *name, const msk_model *m,
                                   msk_error *err);
void msk_motion_destroy(msk_motion *mo);

/* Column index by name (not `time`), -1 if absent. */
int msk_motion_column(const msk_motion *mo, const char *name);

/* time[nrow-1] - time[0]. */
double msk_motion_duration(const msk_motion *mo);

/* Value, first and second time derivative (either may be NULL) of column c
 * at time t by a C2 cubic spline through the rows (natural end conditions;
 * with 2 rows a straight line). It passes exactly through every row. t
 * outside [time[0], time[nrow-1]] clamps to the end value, with the
 * derivatives of the end polynomial at that end (natural: the second
 * derivative there is 0), so what is returned is continuous in t although
 * the first derivative outside is not the rate of the clamped value. A
 * column outside [0, ncol) or a NaN t gives NaN. */
double msk_motion_eval(const msk_motion *mo, int c, double t, double *d1,
                       double *d2);

/* All model coordinates at t in model units: q (and qdot, qddot if
 * non-NULL), m->ncoord entries each; coordinates without a column take their
 * default value and zero rates. Columns are matched by coordinate name; a
 * motion read without a model from a file in degrees is converted here
 * (rotational coordinates of m). m should have the coordinates of the model
 * the motion was read with (the same model, or a scaled copy). Nothing is
 * written when mo or m is NULL. */
void msk_motion_pose(const msk_motion *mo, const msk_model *m, double t,
                     double *q, double *qdot, double *qddot);

#ifdef __cplusplus
}
#endif
#endif
