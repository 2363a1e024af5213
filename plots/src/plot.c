/* plot.c - layout of libmskplot's plots (msk/plot.h): axes with nice ticks,
 * scaling, legends, colour maps; pixels through the OpenCV shim
 * (plot_shim.cpp, canvas.h). */
#define _POSIX_C_SOURCE 200809L

#include "msk/plot.h"

#include "canvas.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- Style ---- */

enum { PAD = 12, TICK_LEN = 5, SAMPLE_W = 34, BAR_LABEL_MAX = 180 };
#define TITLE_SIZE 20.0
#define LABEL_SIZE 15.0
#define TICK_SIZE 12.0
#define LEGEND_SIZE 13.0

static const msk_rgb WHITE = {255, 255, 255};
static const msk_rgb INK = {25, 25, 25};
static const msk_rgb FRAME = {70, 70, 70};
static const msk_rgb GRID = {222, 222, 222};
static const msk_rgb LEGEND_EDGE = {150, 150, 150};
static const msk_rgb MISSING = {175, 175, 175};

/* Okabe & Ito (2008), colour-blind safe; yellow last (weak on white). */
static const msk_rgb PALETTE[8] = {
    {0, 114, 178},   /* blue */
    {213, 94, 0},    /* vermillion */
    {0, 158, 115},   /* bluish green */
    {204, 121, 167}, /* reddish purple */
    {230, 159, 0},   /* orange */
    {86, 180, 233},  /* sky blue */
    {0, 0, 0},       /* black */
    {240, 228, 66},  /* yellow */
};

static msk_rgb palette(int i) { return PALETTE[(unsigned)i % 8u]; }

/* ---- Colour map ---- */

/* matplotlib's viridis at 0, 0.1, ..., 1. */
static const unsigned char VIRIDIS[11][3] = {
    {68, 1, 84},    {72, 36, 117},  {65, 68, 135},  {53, 95, 141},
    {42, 120, 142}, {33, 145, 140}, {34, 168, 132}, {68, 191, 112},
    {122, 209, 81}, {189, 223, 38}, {253, 231, 37},
};

void msk_plot_viridis(double t, unsigned char rgb[3])
{
    if (!(t > 0)) t = 0; /* also NaN */
    if (t > 1) t = 1;
    double s = t * 10.0;
    int i = (int)s;
    if (i >= 10) i = 9;
    double f = s - i;
    for (int k = 0; k < 3; k++)
        rgb[k] = (unsigned char)lround(VIRIDIS[i][k] + f * (VIRIDIS[i + 1][k] - VIRIDIS[i][k]));
}

static msk_rgb viridis(double t)
{
    unsigned char c[3];
    msk_plot_viridis(t, c);
    msk_rgb r = {c[0], c[1], c[2]};
    return r;
}

/* ---- Ticks ---- */

/* Makes [lo, hi] finite, ordered and not degenerate. */
static void sane_range(double *lo, double *hi)
{
    double a = *lo, b = *hi;
    if (!isfinite(a) && !isfinite(b)) a = 0, b = 1;
    else if (!isfinite(a)) a = b;
    else if (!isfinite(b)) b = a;
    if (a > b) { double t = a; a = b; b = t; }
    if (a < -1e300) a = -1e300;
    if (b > 1e300) b = 1e300;
    double m = fmax(fabs(a), fabs(b));
    if (b - a <= m * 1e-9 || b - a < 1e-290) {
        double c = 0.5 * (a + b);
        double d = fabs(c) < 1e-290 ? 1.0 : fabs(c) * 0.1;
        a = c - d;
        b = c + d;
    }
    *lo = a;
    *hi = b;
}

static double nice_step(double raw)
{
    if (!(raw > 0) || !isfinite(raw)) return 1.0;
    double k = floor(log10(raw));
    double mag = pow(10.0, k);
    double norm = raw / mag;
    double m = norm <= 1.000001 ? 1 : norm <= 2.000001 ? 2 : norm <= 5.000001 ? 5 : 10;
    return m * mag;
}

double msk_plot_next_step(double step)
{
    if (!(step > 0) || !isfinite(step)) return 1.0;
    double k = floor(log10(step) + 1e-9);
    double mag = pow(10.0, k);
    long m = lround(step / mag);
    return (m <= 1 ? 2 : m <= 2 ? 5 : 10) * mag;
}

typedef struct axis {
    double lo, hi;   /* range shown */
    double step, k0; /* ticks (k0 + i) * step, i < n */
    int n;
    int reversed;    /* hi on the left / at the bottom */
} axis;

static double tick_value(const axis *a, int i)
{
    double v = (a->k0 + i) * a->step;
    return fabs(v) < a->step * 1e-6 ? 0.0 : v;
}

static double axis_maxabs(const axis *a)
{
    if (a->n < 1) return a->step;
    return fmax(fabs(tick_value(a, 0)), fabs(tick_value(a, a->n - 1)));
}

/* Ticks every `step` on [lo, hi]; expand widens the range to multiples of it. */
static void set_ticks(axis *a, double lo, double hi, double step, int expand)
{
    a->step = step;
    if (expand) {
        a->lo = floor(lo / step + 1e-9) * step;
        a->hi = ceil(hi / step - 1e-9) * step;
        if (!(a->hi > a->lo)) a->hi = a->lo + step;
    } else {
        a->lo = lo;
        a->hi = hi;
    }
    a->k0 = ceil(a->lo / step - 1e-9);
    double kn = floor(a->hi / step + 1e-9);
    double n = kn - a->k0 + 1;
    a->n = n < 0 ? 0 : n > 1000 ? 1000 : (int)n;
}

int msk_plot_nice_axis(double lo, double hi, int target, double *axis_lo, double *axis_hi,
                       double *step)
{
    axis a;
    memset(&a, 0, sizeof a);
    sane_range(&lo, &hi);
    if (target < 1) target = 1;
    set_ticks(&a, lo, hi, nice_step((hi - lo) / target), 1);
    if (axis_lo) *axis_lo = a.lo;
    if (axis_hi) *axis_hi = a.hi;
    if (step) *step = a.step;
    return a.n;
}

void msk_plot_format_tick(double v, double step, double maxabs, char *buf, size_t size)
{
    if (!buf || !size) return;
    if (!isfinite(v)) { snprintf(buf, size, "%s", isnan(v) ? "nan" : v > 0 ? "inf" : "-inf"); return; }
    if (!(step > 0) || !isfinite(step)) { snprintf(buf, size, "%g", v); return; }
    if (fabs(v) < step * 1e-6) { snprintf(buf, size, "0"); return; }
    maxabs = fmax(fmax(maxabs, fabs(v)), step);
    int k = (int)floor(log10(step) + 1e-9);
    int e = (int)floor(log10(maxabs) + 1e-9);
    if (k < -5 || e >= 6) {
        int d = e - k > 0 ? e - k : 0;
        if (d > 15) d = 15;
        snprintf(buf, size, "%.*fe%d", d, v / pow(10.0, e), e);
    } else {
        snprintf(buf, size, "%.*f", k < 0 ? -k : 0, v);
    }
}

static void tick_label(const axis *a, int i, char *buf, size_t size)
{
    msk_plot_format_tick(tick_value(a, i), a->step, axis_maxabs(a), buf, size);
}

/* ---- Text ---- */

static int empty(const char *s) { return !s || !*s; }

static int text_w(const char *s, double size, int bold)
{
    int w, h;
    msk_canvas_text_size(s, size, bold, &w, &h);
    return w;
}

static int text_h(double size, int bold)
{
    int w, h;
    msk_canvas_text_size("Ag", size, bold, &w, &h);
    return h;
}

static int cap(double size) { return (int)lround(size) + 1; }

enum { LEFT, CENTRE, RIGHT };   /* horizontal anchors */
enum { TOP, MIDDLE, BOTTOM };   /* vertical anchors: MIDDLE centres the capitals */

static void text_at(msk_canvas *c, const char *s, double x, double y, double size, int bold,
                    msk_rgb col, int ha, int va)
{
    if (empty(s)) return;
    int w, h;
    msk_canvas_text_size(s, size, bold, &w, &h);
    double left = ha == LEFT ? x : ha == CENTRE ? x - w / 2.0 : x - w;
    double top = va == TOP ? y : va == MIDDLE ? y - cap(size) / 2.0 : y - h;
    msk_canvas_text(c, s, (int)lround(left), (int)lround(top), size, bold, col, 0);
}

/* Largest size <= size at which s is at most maxw wide (not below 9 px). */
static double fit_size(const char *s, double size, int bold, int maxw)
{
    while (size > 9 && text_w(s, size, bold) > maxw) size -= 1;
    return size;
}

/* ---- Frame and axes ---- */

/* Plot area: columns left..right, rows top..bottom (inclusive). */
typedef struct frame { int left, top, right, bottom; } frame;

static double clamp_px(double p) { return p < -1e6 ? -1e6 : p > 1e6 ? 1e6 : p; }

static double xpix(const frame *f, const axis *a, double v)
{
    double t = (v - a->lo) / (a->hi - a->lo);
    if (a->reversed) t = 1 - t;
    return clamp_px(f->left + t * (f->right - f->left));
}

static double ypix(const frame *f, const axis *a, double v)
{
    double t = (v - a->lo) / (a->hi - a->lo);
    if (a->reversed) t = 1 - t;
    return clamp_px(f->bottom - t * (f->bottom - f->top));
}

static int max_tick_w(const axis *a)
{
    int w = 0;
    char buf[64];
    for (int i = 0; i < a->n; i++) {
        tick_label(a, i, buf, sizeof buf);
        int t = text_w(buf, TICK_SIZE, 0);
        if (t > w) w = t;
    }
    return w;
}

/* Ticks for [lo, hi] over `pixels`: about one per 80 px (x) or 55 px (y),
 * fewer when the labels would touch. expand: widen to the ticks; else the
 * range is exact and the ticks lie inside it. */
static void choose_ticks(axis *a, double lo, double hi, int pixels, int horizontal, int expand)
{
    int reversed = a->reversed;
    sane_range(&lo, &hi);
    if (pixels < 20) pixels = 20;
    int target = pixels / (horizontal ? 80 : 55);
    if (target < 2) target = 2;
    if (target > 12) target = 12;
    double step = nice_step((hi - lo) / target);
    for (int iter = 0; iter < 40; iter++) {
        set_ticks(a, lo, hi, step, expand);
        a->reversed = reversed;
        double spacing = pixels * step / (a->hi - a->lo);
        double need = horizontal ? max_tick_w(a) + 14 : text_h(TICK_SIZE, 0) + 8;
        if (spacing >= need) break;
        double next = msk_plot_next_step(step);
        if (!expand) { /* keep at least two ticks inside */
            axis t = *a;
            set_ticks(&t, lo, hi, next, 0);
            if (t.n < 2) break;
        }
        step = next;
    }
    a->reversed = reversed;
}

/* Rows of the plot area below the title and above the x ticks and label. */
static void frame_rows(int H, const char *title, double title_size, const char *xlabel, int extra_top,
                       frame *f)
{
    f->top = PAD + (empty(title) ? 6 : text_h(title_size, 1) + 14) + extra_top;
    f->bottom = H - 1 - PAD - (empty(xlabel) ? 0 : text_h(LABEL_SIZE, 0) + 6) - text_h(TICK_SIZE, 0) -
                TICK_LEN - 5;
}

/* Title size that fits the canvas width. */
static double title_size_for(const char *title, int W)
{
    return empty(title) ? TITLE_SIZE : fit_size(title, TITLE_SIZE, 1, W - 2 * PAD);
}

/* Columns of the plot area and both axes. The frame ends at most at
 * right_max and leaves the last x tick label on the canvas. */
static void layout_xy(int W, const char *ylabel, double xlo, double xhi, double ylo, double yhi,
                      int expand, int right_max, frame *f, axis *ax, axis *ay)
{
    choose_ticks(ay, ylo, yhi, f->bottom - f->top, 0, expand);
    f->left = PAD + (empty(ylabel) ? 0 : text_h(LABEL_SIZE, 0) + 10) + max_tick_w(ay) + TICK_LEN + 5;
    f->right = right_max;
    for (int pass = 0; pass < 3; pass++) {
        choose_ticks(ax, xlo, xhi, f->right - f->left, 1, expand);
        if (ax->n < 1) break;
        char buf[64];
        double last = -1e9;
        int lastw = 0;
        for (int i = 0; i < ax->n; i++) { /* the rightmost label */
            double p = xpix(f, ax, tick_value(ax, i));
            if (p > last) {
                last = p;
                tick_label(ax, i, buf, sizeof buf);
                lastw = text_w(buf, TICK_SIZE, 0);
            }
        }
        int over = (int)ceil(last + lastw / 2.0 - (W - 4));
        if (over <= 0) break;
        f->right -= over;
    }
}

static void draw_grid(msk_canvas *c, const frame *f, const axis *ax, const axis *ay)
{
    if (ax)
        for (int i = 0; i < ax->n; i++) {
            int x = (int)lround(xpix(f, ax, tick_value(ax, i)));
            if (x > f->left && x < f->right) msk_canvas_rect(c, x, f->top, x + 1, f->bottom, GRID, 0);
        }
    if (ay)
        for (int i = 0; i < ay->n; i++) {
            int y = (int)lround(ypix(f, ay, tick_value(ay, i)));
            if (y > f->top && y < f->bottom) msk_canvas_rect(c, f->left, y, f->right, y + 1, GRID, 0);
        }
}

/* Frame, tick marks and tick labels (ax may be NULL: no x ticks). */
static void draw_axes(msk_canvas *c, const frame *f, const axis *ax, const axis *ay)
{
    char buf[64];
    msk_canvas_rect(c, f->left, f->top, f->right + 1, f->bottom + 1, FRAME, 1);
    if (ax)
        for (int i = 0; i < ax->n; i++) {
            int x = (int)lround(xpix(f, ax, tick_value(ax, i)));
            msk_canvas_rect(c, x, f->bottom + 1, x + 1, f->bottom + 1 + TICK_LEN, FRAME, 0);
            tick_label(ax, i, buf, sizeof buf);
            text_at(c, buf, x, f->bottom + TICK_LEN + 5, TICK_SIZE, 0, INK, CENTRE, TOP);
        }
    for (int i = 0; i < ay->n; i++) {
        int y = (int)lround(ypix(f, ay, tick_value(ay, i)));
        msk_canvas_rect(c, f->left - TICK_LEN, y, f->left, y + 1, FRAME, 0);
        tick_label(ay, i, buf, sizeof buf);
        text_at(c, buf, f->left - TICK_LEN - 4, y, TICK_SIZE, 0, INK, RIGHT, MIDDLE);
    }
}

/* Start of a w-long text centred on [lo, hi], kept within [PAD, limit - PAD]. */
static double centred_start(double lo, double hi, int w, int limit)
{
    double x = (lo + hi) / 2.0 - w / 2.0;
    if (x + w > limit - PAD) x = limit - PAD - w;
    if (x < PAD) x = PAD;
    return x;
}

/* Title centred over the frame (kept on the canvas), x label under the
 * ticks, y label vertical at the left edge. */
static void draw_labels(msk_canvas *c, int W, int H, const frame *f, const char *title, double title_size,
                        const char *xlabel, const char *ylabel)
{
    if (!empty(title)) {
        double x = centred_start(f->left, f->right, text_w(title, title_size, 1), W);
        text_at(c, title, x, PAD, title_size, 1, INK, LEFT, TOP);
    }
    if (!empty(xlabel)) {
        double size = fit_size(xlabel, LABEL_SIZE, 0, W - 2 * PAD);
        double x = centred_start(f->left, f->right, text_w(xlabel, size, 0), W);
        text_at(c, xlabel, x, H - PAD, size, 0, INK, LEFT, BOTTOM);
    }
    if (!empty(ylabel)) {
        double size = fit_size(ylabel, LABEL_SIZE, 0, H - 2 * PAD);
        double y = centred_start(f->top, f->bottom, text_w(ylabel, size, 0), H);
        msk_canvas_text(c, ylabel, PAD, (int)lround(y), size, 0, INK, 1);
    }
}

/* ---- Legends ---- */

enum { KEY_LINE, KEY_DASHED, KEY_BOX };
typedef struct entry { const char *label; msk_rgb colour; int kind; } entry;

static int legend_row(void) { return text_h(LEGEND_SIZE, 0) + 6; }

static void draw_key(msk_canvas *c, const entry *e, int x, int yc)
{
    if (e->kind == KEY_BOX) {
        msk_canvas_rect(c, x + 8, yc - 6, x + SAMPLE_W - 8, yc + 7, e->colour, 0);
    } else {
        double px[2] = {x, x + SAMPLE_W}, py[2] = {yc + 0.5, yc + 0.5};
        msk_canvas_polyline(c, 2, px, py, e->colour, 2, e->kind == KEY_DASHED);
    }
    text_at(c, e->label, x + SAMPLE_W + 8, yc, LEGEND_SIZE, 0, INK, LEFT, MIDDLE);
}

/* One entry per row. */
static void legend_box_size(const entry *e, int n, int *w, int *h)
{
    int maxw = 0;
    for (int i = 0; i < n; i++) {
        int t = text_w(e[i].label, LEGEND_SIZE, 0);
        if (t > maxw) maxw = t;
    }
    *w = 10 + SAMPLE_W + 8 + maxw + 10;
    *h = n * legend_row() + 10;
}

static void draw_legend_box(msk_canvas *c, const entry *e, int n, int x, int y)
{
    int w, h;
    legend_box_size(e, n, &w, &h);
    msk_canvas_rect(c, x, y, x + w, y + h, WHITE, 0);
    msk_canvas_rect(c, x, y, x + w, y + h, LEGEND_EDGE, 1);
    int row = legend_row();
    for (int i = 0; i < n; i++) draw_key(c, &e[i], x + 10, y + 5 + i * row + row / 2);
}

/* Entries side by side, wrapped at maxw; *rows rows. Positions in ex
 * (relative to the box's left edge, per row in ey). */
static int item_w(const entry *e) { return SAMPLE_W + 8 + text_w(e->label, LEGEND_SIZE, 0) + 20; }

static void legend_rows_size(const entry *e, int n, int maxw, int *w, int *h)
{
    int rows = n ? 1 : 0, x = 0, widest = 0;
    for (int i = 0; i < n; i++) {
        int iw = item_w(&e[i]);
        if (x > 0 && x + iw > maxw - 20) { rows++; x = 0; }
        x += iw;
        if (x > widest) widest = x;
    }
    *w = widest + 10;
    *h = rows * legend_row() + 10;
}

static void draw_legend_rows(msk_canvas *c, const entry *e, int n, int maxw, int x, int y)
{
    int w, h;
    legend_rows_size(e, n, maxw, &w, &h);
    msk_canvas_rect(c, x, y, x + w, y + h, WHITE, 0);
    msk_canvas_rect(c, x, y, x + w, y + h, LEGEND_EDGE, 1);
    int row = legend_row(), cx = 0, r = 0;
    for (int i = 0; i < n; i++) {
        int iw = item_w(&e[i]);
        if (cx > 0 && cx + iw > maxw - 20) { r++; cx = 0; }
        draw_key(c, &e[i], x + 10 + cx, y + 5 + r * row + row / 2);
        cx += iw;
    }
}

/* ---- Output ---- */

/* Encodes c and writes it to png through png.tmp.<pid>, synced and renamed. */
static int write_png(const msk_canvas *c, const char *png, msk_error *err)
{
    struct stat st;
    if (stat(png, &st) == 0 && !S_ISREG(st.st_mode))
        return msk_error_set(err, "%s: exists and is not a regular file", png);
    unsigned char *data = NULL;
    size_t size = 0;
    char msg[512];
    if (msk_canvas_encode_png(c, &data, &size, msg, sizeof msg) != MSK_OK)
        return msk_error_set(err, "%s: cannot draw: %s", png, msg);
    size_t len = strlen(png) + 32;
    char *tmp = malloc(len);
    if (!tmp) { free(data); return msk_error_set(err, "%s: out of memory", png); }
    snprintf(tmp, len, "%s.tmp.%ld", png, (long)getpid());
    int rc = MSK_OK;
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        rc = msk_error_set(err, "%s: cannot create %s: %s", png, tmp, strerror(errno));
    } else {
        int e = 0;
        if (fwrite(data, 1, size, f) != size) e = errno ? errno : EIO;
        if (!e && fflush(f) != 0) e = errno ? errno : EIO;
        if (!e && fsync(fileno(f)) != 0 && errno != EINVAL && errno != EROFS) e = errno;
        if (fclose(f) != 0 && !e) e = errno ? errno : EIO;
        if (e) rc = msk_error_set(err, "%s: cannot write %s: %s", png, tmp, strerror(e));
        else if (rename(tmp, png) != 0)
            rc = msk_error_set(err, "%s: cannot rename %s to it: %s", png, tmp, strerror(errno));
        if (rc) remove(tmp);
    }
    free(tmp);
    free(data);
    return rc;
}

static msk_canvas *new_canvas(const char *png, int W, int H, msk_error *err)
{
    msk_canvas *c = msk_canvas_new(W, H, WHITE);
    if (!c) msk_error_set(err, "%s: cannot make a %d x %d canvas (out of memory?)", png, W, H);
    return c;
}

/* ---- Line plots ---- */

static int finite2(double x, double y) { return isfinite(x) && isfinite(y); }

/* Samples of the drawn curves (every ~3 px) inside the box [x0,x1] x [y0,y1]. */
static long hits(const frame *f, const axis *ax, const axis *ay, int ns, const msk_plot_series *s,
                 double x0, double y0, double x1, double y1)
{
    long n = 0;
    for (int k = 0; k < ns; k++) {
        double px = 0, py = 0;
        int have = 0;
        for (int i = 0; i < s[k].n; i++) {
            if (!finite2(s[k].x[i], s[k].y[i])) { have = 0; continue; }
            double qx = xpix(f, ax, s[k].x[i]), qy = ypix(f, ay, s[k].y[i]);
            if (!have) { px = qx; py = qy; }
            double len = hypot(qx - px, qy - py);
            int m = (int)fmin(ceil(len / 3.0), 4000);
            for (int j = 0; j <= m; j++) {
                double t = m ? (double)j / m : 1.0;
                double sx = px + t * (qx - px), sy = py + t * (qy - py);
                if (sx >= x0 && sx <= x1 && sy >= y0 && sy <= y1) n++;
            }
            px = qx;
            py = qy;
            have = 1;
        }
    }
    return n;
}

int msk_plot_lines(const char *png, const char *title, const char *xlabel, const char *ylabel,
                   int nseries, const msk_plot_series *series, msk_error *err)
{
    if (empty(png)) return msk_error_set(err, "msk_plot_lines: no PNG path");
    if (nseries < 0 || (nseries > 0 && !series))
        return msk_error_set(err, "%s: %d series%s", png, nseries, nseries > 0 ? " but no array" : "");
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    int nleg = 0;
    for (int k = 0; k < nseries; k++) {
        const msk_plot_series *s = &series[k];
        if (s->n < 0 || (s->n > 0 && (!s->x || !s->y)))
            return msk_error_set(err, "%s: series %d (%s): %d points without x or y", png, k,
                                 empty(s->label) ? "no label" : s->label, s->n);
        for (int i = 0; i < s->n; i++)
            if (finite2(s->x[i], s->y[i])) {
                xlo = fmin(xlo, s->x[i]);
                xhi = fmax(xhi, s->x[i]);
                ylo = fmin(ylo, s->y[i]);
                yhi = fmax(yhi, s->y[i]);
            }
        if (!empty(s->label)) nleg++;
    }
    entry *leg = calloc(nleg ? (size_t)nleg : 1, sizeof *leg);
    if (!leg) return msk_error_set(err, "%s: out of memory", png);
    for (int k = 0, j = 0; k < nseries; k++)
        if (!empty(series[k].label))
            leg[j++] = (entry){series[k].label, palette(k), series[k].dashed ? KEY_DASHED : KEY_LINE};

    if (yhi > ylo) { /* curves off the frame, but never across 0 */
        double pad = 0.03 * (yhi - ylo);
        ylo = ylo >= 0 && ylo - pad < 0 ? 0 : ylo - pad;
        yhi = yhi <= 0 && yhi + pad > 0 ? 0 : yhi + pad;
    }
    const int W = MSK_PLOT_LINES_WIDTH, H = MSK_PLOT_LINES_HEIGHT;
    double tsize = title_size_for(title, W);
    frame f;
    axis ax, ay;
    memset(&ax, 0, sizeof ax);
    memset(&ay, 0, sizeof ay);
    frame_rows(H, title, tsize, xlabel, 0, &f);
    layout_xy(W, ylabel, xlo, xhi, ylo, yhi, 1, W - 30, &f, &ax, &ay);

    /* Legend: the first corner (top right, top left, bottom right, bottom
     * left) that hides no curve, else right of the plot. */
    int lw = 0, lh = 0, lx = 0, ly = 0;
    if (nleg) {
        legend_box_size(leg, nleg, &lw, &lh);
        const int inset = 10;
        int cand[4][2] = {{f.right - inset - lw, f.top + inset}, {f.left + inset, f.top + inset},
                          {f.right - inset - lw, f.bottom - inset - lh}, {f.left + inset, f.bottom - inset - lh}};
        int found = 0;
        if (lw + 2 * inset < f.right - f.left && lh + 2 * inset < f.bottom - f.top)
            for (int k = 0; k < 4 && !found; k++)
                if (hits(&f, &ax, &ay, nseries, series, cand[k][0] - 4, cand[k][1] - 4, cand[k][0] + lw + 4,
                         cand[k][1] + lh + 4) == 0) {
                    lx = cand[k][0];
                    ly = cand[k][1];
                    found = 1;
                }
        if (!found) {
            lx = W - PAD - lw;
            ly = f.top;
            frame_rows(H, title, tsize, xlabel, 0, &f);
            layout_xy(W, ylabel, xlo, xhi, ylo, yhi, 1, lx - 24, &f, &ax, &ay);
        }
    }

    msk_canvas *c = new_canvas(png, W, H, err);
    if (!c) { free(leg); return MSK_FAIL; }
    int rc = MSK_OK;
    draw_grid(c, &f, &ax, &ay);
    msk_canvas_clip(c, f.left, f.top, f.right + 1, f.bottom + 1);
    for (int k = 0; k < nseries && rc == MSK_OK; k++) {
        const msk_plot_series *s = &series[k];
        if (s->n < 1) continue;
        double *px = malloc((size_t)s->n * sizeof *px), *py = malloc((size_t)s->n * sizeof *py);
        if (!px || !py) {
            rc = msk_error_set(err, "%s: out of memory", png);
        } else {
            int m = 0;
            for (int i = 0; i <= s->n; i++) { /* runs of finite points */
                if (i < s->n && finite2(s->x[i], s->y[i])) {
                    px[m] = xpix(&f, &ax, s->x[i]);
                    py[m] = ypix(&f, &ay, s->y[i]);
                    m++;
                } else if (m) {
                    int same = 1; /* all on one pixel: a dot */
                    for (int j = 1; j < m && same; j++)
                        same = fabs(px[j] - px[0]) < 0.5 && fabs(py[j] - py[0]) < 0.5;
                    msk_canvas_polyline(c, same ? 1 : m, px, py, palette(k), 2, s->dashed);
                    m = 0;
                }
            }
        }
        free(px);
        free(py);
    }
    msk_canvas_clip(c, 0, 0, 0, 0);
    draw_axes(c, &f, &ax, &ay);
    draw_labels(c, W, H, &f, title, tsize, xlabel, ylabel);
    if (nleg) draw_legend_box(c, leg, nleg, lx, ly);
    if (rc == MSK_OK) rc = write_png(c, png, err);
    msk_canvas_free(c);
    free(leg);
    return rc;
}

/* ---- Bar charts ---- */

int msk_plot_bars_width(int ncat, int ngroup)
{
    if (ncat < 0) ncat = 0;
    if (ngroup < 0) ngroup = 0;
    long pitch = 14L * ngroup > 18 ? 14L * ngroup : 18;
    long w = 240 + (long)ncat * pitch;
    if (w > 32767) w = 32767;
    return w > MSK_PLOT_BARS_MIN_WIDTH ? (int)w : MSK_PLOT_BARS_MIN_WIDTH;
}

/* s shortened with ".." to at most maxw px at size. */
static void shorten(const char *s, double size, int maxw, char *out, size_t outsize)
{
    snprintf(out, outsize, "%s", s ? s : "");
    if (text_w(out, size, 0) <= maxw) return;
    for (size_t n = strlen(out); n > 0; n--) {
        if (n - 1 + 3 > outsize) continue;
        memcpy(out + n - 1, "..", 3);
        if (text_w(out, size, 0) <= maxw) return;
    }
}

int msk_plot_bars(const char *png, const char *title, const char *ylabel, int ncat, const char *const *categories,
                  int ngroup, const char *const *group_labels, const double *values,
                  int nthreshold, const double *thresholds, const char *const *threshold_labels, msk_error *err)
{
    if (empty(png)) return msk_error_set(err, "msk_plot_bars: no PNG path");
    if (ncat < 0 || ngroup < 0 || nthreshold < 0)
        return msk_error_set(err, "%s: negative count (%d categories, %d groups, %d thresholds)", png, ncat,
                             ngroup, nthreshold);
    if (ncat > 0 && ngroup > 0 && !values) return msk_error_set(err, "%s: no values", png);
    if (nthreshold > 0 && !thresholds) return msk_error_set(err, "%s: no threshold values", png);

    const int W = msk_plot_bars_width(ncat, ngroup), H = MSK_PLOT_BARS_HEIGHT;
    double ylo = 0, yhi = 0;
    for (long i = 0; i < (long)ncat * ngroup; i++)
        if (isfinite(values[i])) { ylo = fmin(ylo, values[i]); yhi = fmax(yhi, values[i]); }
    for (int t = 0; t < nthreshold; t++)
        if (isfinite(thresholds[t])) { ylo = fmin(ylo, thresholds[t]); yhi = fmax(yhi, thresholds[t]); }
    if (ylo == 0 && yhi == 0) yhi = 1;
    double span = yhi - ylo; /* headroom: bars and lines off the frame */
    if (yhi > 0) yhi += 0.04 * span;
    if (ylo < 0) ylo -= 0.04 * span;

    entry *leg = calloc((size_t)ngroup + (size_t)nthreshold + 1, sizeof *leg);
    if (!leg) return msk_error_set(err, "%s: out of memory", png);
    int nleg = 0;
    for (int g = 0; g < ngroup; g++)
        if (group_labels && !empty(group_labels[g])) leg[nleg++] = (entry){group_labels[g], palette(g), KEY_BOX};
    for (int t = 0; t < nthreshold; t++)
        if (threshold_labels && !empty(threshold_labels[t]))
            leg[nleg++] = (entry){threshold_labels[t], palette(ngroup + t), KEY_DASHED};

    double tsize = title_size_for(title, W);
    int legw = 0, legh = 0, legmax = W - 2 * PAD;
    if (nleg) legend_rows_size(leg, nleg, legmax, &legw, &legh);

    /* Category names: horizontal when all fit under their bars (pitch
     * estimated from the width's 240 px margin), else vertical. */
    double pitch_est = ncat ? (double)(W - 240 + 100) / ncat : 0;
    double csize = TICK_SIZE;
    int vertical = 0, longest = 0;
    for (int i = 0; i < ncat; i++) {
        int w = text_w(categories ? categories[i] : NULL, csize, 0);
        if (w > longest) longest = w;
    }
    if (ncat && longest > pitch_est - 6) {
        vertical = 1;
        while (csize > 8 && text_h(csize, 0) > pitch_est - 3) csize -= 1;
        longest = 0;
        for (int i = 0; i < ncat; i++) {
            int w = text_w(categories ? categories[i] : NULL, csize, 0);
            if (w > longest) longest = w;
        }
        if (longest > BAR_LABEL_MAX) longest = BAR_LABEL_MAX;
    }
    int label_area = !ncat || !categories ? 0 : vertical ? longest : text_h(csize, 0);

    frame f;
    axis ay;
    memset(&ay, 0, sizeof ay);
    f.top = PAD + (empty(title) ? 6 : text_h(tsize, 1) + 14) + (nleg ? legh + 12 : 0);
    f.bottom = H - 1 - PAD - label_area - TICK_LEN - 6;
    choose_ticks(&ay, ylo, yhi, f.bottom - f.top, 0, 1);
    f.left = PAD + (empty(ylabel) ? 0 : text_h(LABEL_SIZE, 0) + 10) + max_tick_w(&ay) + TICK_LEN + 5;
    f.right = W - 1 - 20;
    double pitch = ncat ? (double)(f.right - f.left) / ncat : 0;

    msk_canvas *c = new_canvas(png, W, H, err);
    if (!c) { free(leg); return MSK_FAIL; }
    draw_grid(c, &f, NULL, &ay);
    double y0 = ypix(&f, &ay, 0.0);
    for (int g = 0; g < ngroup; g++)
        for (int i = 0; i < ncat; i++) {
            double v = values[(long)g * ncat + i];
            if (!isfinite(v)) continue;
            double bw = 0.8 * pitch / ngroup;
            double xa = f.left + i * pitch + 0.1 * pitch + g * bw;
            int x0 = (int)lround(xa), x1 = (int)lround(xa + bw);
            if (x1 <= x0) x1 = x0 + 1;
            int ya = (int)lround(y0), yb = (int)lround(ypix(&f, &ay, v));
            if (ya == yb) yb = v >= 0 ? ya - 1 : ya + 1; /* a visible sliver */
            msk_canvas_rect(c, x0, ya < yb ? ya : yb, x1, ya < yb ? yb : ya, palette(g), 0);
        }
    msk_canvas_clip(c, f.left, f.top, f.right + 1, f.bottom + 1);
    for (int t = 0; t < nthreshold; t++) {
        if (!isfinite(thresholds[t])) continue;
        double y = ypix(&f, &ay, thresholds[t]) + 0.5;
        double px[2] = {f.left, f.right}, py[2] = {y, y};
        msk_canvas_polyline(c, 2, px, py, palette(ngroup + t), 2, 1);
    }
    msk_canvas_clip(c, 0, 0, 0, 0);
    if (ylo < 0) msk_canvas_rect(c, f.left, (int)lround(y0), f.right, (int)lround(y0) + 1, FRAME, 0);
    draw_axes(c, &f, NULL, &ay);
    for (int i = 0; i < ncat; i++) {
        int xc = (int)lround(f.left + (i + 0.5) * pitch);
        msk_canvas_rect(c, xc, f.bottom + 1, xc + 1, f.bottom + 1 + TICK_LEN, FRAME, 0);
        if (!categories || empty(categories[i])) continue;
        char name[256];
        if (vertical) {
            shorten(categories[i], csize, BAR_LABEL_MAX, name, sizeof name);
            msk_canvas_text(c, name, (int)lround(xc - cap(csize) / 2.0), f.bottom + TICK_LEN + 5, csize, 0, INK,
                            1);
        } else {
            text_at(c, categories[i], xc, f.bottom + TICK_LEN + 5, csize, 0, INK, CENTRE, TOP);
        }
    }
    draw_labels(c, W, H, &f, title, tsize, NULL, ylabel);
    if (nleg) {
        int x = (f.left + f.right) / 2 - legw / 2;
        if (x + legw > W - PAD) x = W - PAD - legw;
        if (x < PAD) x = PAD;
        draw_legend_rows(c, leg, nleg, legmax, x, f.top - legh - 10);
    }
    int rc = write_png(c, png, err);
    msk_canvas_free(c);
    free(leg);
    return rc;
}

/* ---- Heatmaps ---- */

int msk_plot_heatmap(const char *png, const char *title, const char *xlabel, const char *ylabel,
                     int nx, int ny, double x0, double x1, double y0, double y1, const double *values,
                     const char *colorbar_label, msk_error *err)
{
    if (empty(png)) return msk_error_set(err, "msk_plot_heatmap: no PNG path");
    if (nx < 1 || ny < 1 || !values)
        return msk_error_set(err, "%s: heatmap of %d x %d values%s", png, ny, nx, values ? "" : " (none given)");
    if (!isfinite(x0) || !isfinite(x1) || !isfinite(y0) || !isfinite(y1))
        return msk_error_set(err, "%s: heatmap extent [%g, %g] x [%g, %g] is not finite", png, x0, x1, y0, y1);
    /* x0 == x1 (or y0 == y1): the cells get a widened extent, order kept. */
    double ea = x0, eb = x1;
    sane_range(&ea, &eb);
    if (x1 < x0) { x0 = eb; x1 = ea; } else { x0 = ea; x1 = eb; }
    ea = y0, eb = y1;
    sane_range(&ea, &eb);
    if (y1 < y0) { y0 = eb; y1 = ea; } else { y0 = ea; y1 = eb; }
    const int W = MSK_PLOT_HEATMAP_WIDTH, H = MSK_PLOT_HEATMAP_HEIGHT;
    double vmin = INFINITY, vmax = -INFINITY;
    int missing = 0;
    for (long i = 0; i < (long)nx * ny; i++)
        if (isfinite(values[i])) { vmin = fmin(vmin, values[i]); vmax = fmax(vmax, values[i]); }
        else missing = 1;
    double clo = vmin, chi = vmax; /* the colour bar's range */
    /* Constant data: a widened range, so one colour from the middle of the map. */
    sane_range(&clo, &chi);

    double tsize = title_size_for(title, W);
    frame f;
    axis ax, ay, acb;
    memset(&ax, 0, sizeof ax);
    memset(&ay, 0, sizeof ay);
    memset(&acb, 0, sizeof acb);
    frame_rows(H, title, tsize, xlabel, 0, &f);
    choose_ticks(&acb, clo, chi, f.bottom - f.top, 0, 0);
    const int cb_gap = 22, cb_w = 22;
    int cb_right = cb_w + TICK_LEN + 4 + max_tick_w(&acb) + (empty(colorbar_label) ? 0 : 12 + text_h(LABEL_SIZE, 0));
    if (missing) {
        int nw = 22 + text_w("no value", TICK_SIZE, 0);
        if (nw > cb_right) cb_right = nw;
    }
    int right_max = W - 1 - PAD - cb_right - cb_gap;
    ax.reversed = x1 < x0;
    ay.reversed = y1 < y0;
    layout_xy(W, ylabel, fmin(x0, x1), fmax(x0, x1), fmin(y0, y1), fmax(y0, y1), 0, right_max, &f, &ax, &ay);

    msk_canvas *c = new_canvas(png, W, H, err);
    if (!c) return MSK_FAIL;
    /* Cells: edges rounded to pixels so neighbours tile without gaps. */
    for (int i = 0; i < ny; i++) {
        int ya = (int)lround(ypix(&f, &ay, y0 + (y1 - y0) * i / ny));
        int yb = (int)lround(ypix(&f, &ay, y0 + (y1 - y0) * (i + 1) / ny));
        if (ya > yb) { int t = ya; ya = yb; yb = t; }
        if (yb == ya) yb = ya + 1;
        for (int j = 0; j < nx; j++) {
            int xa = (int)lround(xpix(&f, &ax, x0 + (x1 - x0) * j / nx));
            int xb = (int)lround(xpix(&f, &ax, x0 + (x1 - x0) * (j + 1) / nx));
            if (xa > xb) { int t = xa; xa = xb; xb = t; }
            if (xb == xa) xb = xa + 1;
            double v = values[(long)i * nx + j];
            msk_rgb col = isfinite(v) ? viridis((v - clo) / (chi - clo)) : MISSING;
            msk_canvas_rect(c, xa, ya, xb + 1, yb + 1, col, 0);
        }
    }
    draw_axes(c, &f, &ax, &ay);
    draw_labels(c, W, H, &f, title, tsize, xlabel, ylabel);

    /* Colour bar: one row per pixel, ticks and label to its right. */
    frame cb = {f.right + cb_gap, f.top, f.right + cb_gap + cb_w - 1, f.bottom};
    for (int y = cb.top; y <= cb.bottom; y++) {
        double t = (double)(cb.bottom - y) / (cb.bottom - cb.top);
        msk_canvas_rect(c, cb.left, y, cb.right + 1, y + 1, viridis(t), 0);
    }
    msk_canvas_rect(c, cb.left, cb.top, cb.right + 1, cb.bottom + 1, FRAME, 1);
    char buf[64];
    for (int i = 0; i < acb.n; i++) {
        int y = (int)lround(ypix(&cb, &acb, tick_value(&acb, i)));
        msk_canvas_rect(c, cb.right + 1, y, cb.right + 1 + TICK_LEN, y + 1, FRAME, 0);
        tick_label(&acb, i, buf, sizeof buf);
        text_at(c, buf, cb.right + TICK_LEN + 4, y, TICK_SIZE, 0, INK, LEFT, MIDDLE);
    }
    if (!empty(colorbar_label)) {
        double size = fit_size(colorbar_label, LABEL_SIZE, 0, H - 2 * PAD);
        int w = text_w(colorbar_label, size, 0);
        double y = (cb.top + cb.bottom) / 2.0 - w / 2.0;
        if (y + w > H - PAD) y = H - PAD - w;
        if (y < PAD) y = PAD;
        msk_canvas_text(c, colorbar_label, W - PAD - text_h(size, 0), (int)lround(y), size, 0, INK, 1);
    }
    if (missing) {
        int y = f.bottom + TICK_LEN + 6;
        msk_canvas_rect(c, cb.left, y, cb.left + 14, y + 14, MISSING, 0);
        text_at(c, "no value", cb.left + 20, y + 7, TICK_SIZE, 0, INK, LEFT, MIDDLE);
    }
    int rc = write_png(c, png, err);
    msk_canvas_free(c);
    return rc;
}
