/* canvas.h - libmskplot's drawing primitives (internal to plots/src): the
 * few calls plot.c makes, implemented by the thin OpenCV shim plot_shim.cpp
 * (C++ behind extern "C"). Not installed with msk/plot.h: the programs see
 * only the msk_plot_* API, never OpenCV. */
#ifndef MSK_PLOT_CANVAS_H
#define MSK_PLOT_CANVAS_H

#include <stddef.h>

#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Coordinates are pixels, origin top-left, x right, y down; the drawing
 * functions never fail on their own: an OpenCV error is kept in the canvas
 * and reported by msk_canvas_encode_png. Lines and text are anti-aliased. */

typedef struct msk_canvas msk_canvas;
typedef struct msk_rgb { unsigned char r, g, b; } msk_rgb;

/* NULL when out of memory or width/height not in 1..32767. */
msk_canvas *msk_canvas_new(int width, int height, msk_rgb background);
void msk_canvas_free(msk_canvas *c);

/* Clips later polylines to [x0, x1) x [y0, y1); an empty rectangle clips to
 * the whole canvas again. Rectangles and text are not clipped. */
void msk_canvas_clip(msk_canvas *c, int x0, int y0, int x1, int y1);

/* Polyline through n points (|coordinates| beyond 1e6 are clamped);
 * thickness in px; dashed: 10 px dashes, 6 px gaps along the path. A single
 * point is a dot of radius thickness + 1. */
void msk_canvas_polyline(msk_canvas *c, int n, const double *x, const double *y, msk_rgb colour,
                         int thickness, int dashed);

/* Axis-aligned rectangle [x0, x1) x [y0, y1): filled when thickness <= 0,
 * else its outline. */
void msk_canvas_rect(msk_canvas *c, int x0, int y0, int x1, int y1, msk_rgb colour, int thickness);

/* Size of text's box (including descenders) at cap height `height` px, in
 * the regular (bold = 0, Hershey simplex) or bold (duplex) font. */
void msk_canvas_text_size(const char *text, double height, int bold, int *w, int *h);

/* Draws text with its box's top-left corner at (x, y). vertical: rotated 90
 * degrees counter-clockwise (read bottom to top); the box then is h wide and
 * w high, still with its top-left corner at (x, y). */
void msk_canvas_text(msk_canvas *c, const char *text, int x, int y, double height, int bold,
                     msk_rgb colour, int vertical);

/* The canvas as PNG bytes in *data (malloc'ed: free() it), *size bytes.
 * MSK_FAIL with a message in msg (any earlier drawing error, or OpenCV's). */
int msk_canvas_encode_png(const msk_canvas *c, unsigned char **data, size_t *size, char *msg,
                          size_t msgsize);

#ifdef __cplusplus
}
#endif
#endif
