/* msk/plot.h - libmskplot (plots/), the PNG plots shared by the validator
 * and the optimizer: line plots, bar charts and heatmaps with titles, axis
 * labels, nice ticks, grid lines and legends.
 *
 * The layout (axes, ticks, scaling, legends, colour maps) is C (plot.c); the
 * pixels are drawn by a thin OpenCV shim (plot_shim.cpp, C++ behind
 * extern "C"), whose primitives are private to the library (src/canvas.h):
 * callers see only this C API and link OpenCV through libmskplot.
 *
 * Every msk_plot_* function returns MSK_OK or MSK_FAIL with an msk_error that
 * names the PNG path. A PNG is written to "<png>.tmp.<pid>", synced, then
 * renamed over png, so png is either the old file or the complete new one.
 * Strings are drawn with OpenCV's Hershey fonts: ASCII only (other bytes show
 * as '?'); NULL strings are drawn as empty. Non-finite data (NaN, +-Inf) are
 * skipped: gaps in lines, no bar, grey heatmap cells. */
#ifndef MSK_PLOT_H
#define MSK_PLOT_H

#include <stddef.h>

#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One curve: n points (x[i], y[i]); n may be 0 (x, y then may be NULL).
 * A NULL or empty label keeps the series out of the legend. */
typedef struct msk_plot_series {
    const char *label;
    int n;
    const double *x, *y;
    int dashed;
} msk_plot_series;

/* Canvas sizes (pixels). */
enum {
    MSK_PLOT_LINES_WIDTH = 1000,
    MSK_PLOT_LINES_HEIGHT = 600,
    MSK_PLOT_BARS_MIN_WIDTH = 1000,
    MSK_PLOT_BARS_HEIGHT = 600,
    MSK_PLOT_HEATMAP_WIDTH = 1000,
    MSK_PLOT_HEATMAP_HEIGHT = 700
};

/* Line plot, 1000 x 600 px. Series i is drawn in colour i of a fixed
 * colour-blind-safe palette (Okabe-Ito, 8 colours, then repeated), 2 px,
 * dashed when series[i].dashed; a run of points that all fall on one pixel
 * (e.g. a single finite point between NaNs) is a dot. The x axis spans the
 * finite data, the y axis the data plus 3 % either side (not across 0), both
 * widened to nice ticks. The legend box goes in the plot corner that hides no data, else to
 * the right of the plot. nseries may be 0. */
int msk_plot_lines(const char *png, const char *title, const char *xlabel, const char *ylabel,
                   int nseries, const msk_plot_series *series, msk_error *err);

/* Width of msk_plot_bars' canvas for ncat categories of ngroup bars:
 * max(1000, 240 + ncat * max(18, 14 * ngroup)), at most 32767 (bars then get
 * narrower); its height is 600. */
int msk_plot_bars_width(int ncat, int ngroup);

/* Bar chart: ncat categories along x, ngroup bars per category;
 * values[g * ncat + c] is the bar of group g in category c (ngroup x ncat,
 * row-major). Category names are written horizontally when they all fit under
 * their bars, else vertically (bottom to top), shortened with ".." beyond
 * 180 px. nthreshold horizontal dashed lines at thresholds[t], labelled
 * threshold_labels[t] (may be NULL) in the legend, which sits in a row between
 * the title and the plot. The y axis always includes 0 and the thresholds,
 * with 4 % headroom beyond the largest |value|.
 * categories and group_labels may be NULL (no names / no legend entries). */
int msk_plot_bars(const char *png, const char *title, const char *ylabel, int ncat, const char *const *categories,
                  int ngroup, const char *const *group_labels, const double *values,
                  int nthreshold, const double *thresholds, const char *const *threshold_labels, msk_error *err);

/* Heatmap, 1000 x 700 px: values[i * nx + j] (ny x nx, row-major, row 0 at
 * y0, column 0 at x0) as cells tiling [x0,x1] x [y0,y1] (the grid's outer
 * edges, like matplotlib's imshow extent: cell (i, j) spans
 * x0 + j (x1-x0)/nx .. x0 + (j+1) (x1-x0)/nx). Colours: viridis from the
 * smallest finite value (dark blue) to the largest (yellow); non-finite cells
 * grey. A colour bar on the right carries colorbar_label and ticks. The axes
 * span exactly the extent (x1 < x0 or y1 < y0 reverse an axis; x0 == x1 is
 * widened). */
int msk_plot_heatmap(const char *png, const char *title, const char *xlabel, const char *ylabel,
                     int nx, int ny, double x0, double x1, double y0, double y1, const double *values,
                     const char *colorbar_label, msk_error *err);

/* ---- Layout helpers (plot.c), public for the tests. ---- */

/* Nice axis for data in [lo, hi] with about `target` intervals: a step of
 * 1, 2 or 5 x 10^k and the range widened to multiples of it. Degenerate input
 * (lo == hi, non-finite, lo > hi) gives a sensible non-empty range. Returns
 * the number of ticks, *axis_lo + i * *step for i = 0 .. n-1. */
int msk_plot_nice_axis(double lo, double hi, int target, double *axis_lo, double *axis_hi,
                       double *step);

/* The nice step after `step` (1 -> 2 -> 5 -> 10 x 10^k). */
double msk_plot_next_step(double step);

/* Tick label of v on an axis of nice step `step` whose largest |tick| is
 * maxabs: as many decimals as the step needs ("0.25" is never asked for:
 * steps are 1/2/5 x 10^k), "0" for zero, scientific ("1.5e-6") when the
 * ticks are below 1e-5 or above 1e6. */
void msk_plot_format_tick(double v, double step, double maxabs, char *buf, size_t size);

/* Colour of t in [0, 1] (clamped; NaN gives 0) on a viridis-like map,
 * interpolated between 11 samples of matplotlib's viridis. */
void msk_plot_viridis(double t, unsigned char rgb[3]);

/* Pixels of a PNG file whose channels differ by more than 64 (coloured,
 * not black, white or grey: the data of a plot, not its frame and text);
 * -1 if the file cannot be read. For tests that a plot shows its data. */
long msk_plot_png_coloured_pixels(const char *path);

#ifdef __cplusplus
}
#endif
#endif
