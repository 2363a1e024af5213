/* test_plot.c - libmskplot's PNG plots (plots/include/msk/plot.h): one of each kind
 * plus degenerate inputs, checked for PNG magic and IHDR size; unwritable
 * paths fail with an error naming them and leave no temporary file; the
 * tick and colour helpers.
 *
 * Usage: test_plot [DIR]: with DIR the PNGs are written there and kept (to
 * look at them), else into a temporary directory that is removed. */
#define _POSIX_C_SOURCE 200809L

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "msk/plot.h"

static char dir[4096];

static const char *path_of(const char *name)
{
    static char buf[8][4200];
    static int k = 0;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
    return buf[k];
}

/* 1 when path is a PNG of w x h pixels (signature, then IHDR). */
static int png_is(const char *path, int w, int h)
{
    unsigned char b[24];
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "%s: missing\n", path); return 0; }
    size_t n = fread(b, 1, sizeof b, f);
    fclose(f);
    static const unsigned char magic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (n < 24 || memcmp(b, magic, 8) != 0 || memcmp(b + 12, "IHDR", 4) != 0) {
        fprintf(stderr, "%s: not a PNG\n", path);
        return 0;
    }
    long pw = (long)b[16] << 24 | b[17] << 16 | b[18] << 8 | b[19];
    long ph = (long)b[20] << 24 | b[21] << 16 | b[22] << 8 | b[23];
    if (pw != w || ph != h) {
        fprintf(stderr, "%s: %ld x %ld px, expected %d x %d\n", path, pw, ph, w, h);
        return 0;
    }
    return 1;
}

/* Entries of dir whose name contains ".tmp." (left-over temporary files). */
static int temporaries(void)
{
    int n = 0;
    DIR *d = opendir(dir);
    if (!d) return -1;
    for (struct dirent *e; (e = readdir(d));)
        if (strstr(e->d_name, ".tmp.")) n++;
    closedir(d);
    return n;
}

static void test_helpers(void)
{
    double lo, hi, step;
    CHECK(msk_plot_nice_axis(0, 1, 5, &lo, &hi, &step) == 6);
    CHECK(lo == 0 && fabs(hi - 1) < 1e-12 && fabs(step - 0.2) < 1e-15);
    CHECK(msk_plot_nice_axis(0.13, 0.97, 5, &lo, &hi, &step) == 6);
    CHECK(fabs(lo) < 1e-12 && fabs(hi - 1) < 1e-12);
    CHECK(msk_plot_nice_axis(-0.52, 1.22, 6, &lo, &hi, &step) >= 4);
    CHECK(lo <= -0.52 && hi >= 1.22 && fabs(step - 0.5) < 1e-12);
    CHECK(msk_plot_nice_axis(3.5e-5, 4.1e-4, 5, &lo, &hi, &step) >= 3);
    CHECK(fabs(step - 1e-4) < 1e-18 && lo == 0 && fabs(hi - 5e-4) < 1e-15);
    /* Degenerate: equal values, reversed, non-finite. */
    int n = msk_plot_nice_axis(2.5, 2.5, 5, &lo, &hi, &step);
    CHECK(n >= 2 && lo < 2.5 && hi > 2.5 && step > 0);
    n = msk_plot_nice_axis(0, 0, 5, &lo, &hi, &step);
    CHECK(n >= 2 && lo < 0 && hi > 0);
    n = msk_plot_nice_axis(7, -3, 5, &lo, &hi, &step);
    CHECK(n >= 2 && lo <= -3 && hi >= 7);
    n = msk_plot_nice_axis(NAN, NAN, 5, &lo, &hi, &step);
    CHECK(n >= 2 && isfinite(lo) && isfinite(hi) && hi > lo);
    n = msk_plot_nice_axis(-INFINITY, 4, 5, &lo, &hi, &step);
    CHECK(n >= 2 && isfinite(lo) && lo < 4 && hi > 4);
    /* Steps are 1, 2, 5 x 10^k. */
    for (double raw = 1e-7; raw < 1e7; raw *= 1.37) {
        msk_plot_nice_axis(0, raw, 1, &lo, &hi, &step);
        double m = step / pow(10, floor(log10(step) + 1e-9));
        CHECK(fabs(m - 1) < 1e-9 || fabs(m - 2) < 1e-9 || fabs(m - 5) < 1e-9 || fabs(m - 10) < 1e-9);
    }
    CHECK(fabs(msk_plot_next_step(1) - 2) < 1e-12);
    CHECK(fabs(msk_plot_next_step(2e-3) - 5e-3) < 1e-15);
    CHECK(fabs(msk_plot_next_step(5e4) - 1e5) < 1e-6);

    char buf[64];
    msk_plot_format_tick(0.1 + 0.2, 0.1, 1, buf, sizeof buf);
    CHECK_STR(buf, "0.3");
    msk_plot_format_tick(-1e-17, 0.1, 1, buf, sizeof buf);
    CHECK_STR(buf, "0");
    msk_plot_format_tick(-40, 20, 100, buf, sizeof buf);
    CHECK_STR(buf, "-40");
    msk_plot_format_tick(2e-4, 1e-4, 5e-4, buf, sizeof buf);
    CHECK_STR(buf, "0.0002");
    msk_plot_format_tick(2e-6, 1e-6, 5e-6, buf, sizeof buf);
    CHECK_STR(buf, "2e-6");
    msk_plot_format_tick(1.5e6, 5e5, 3e6, buf, sizeof buf);
    CHECK_STR(buf, "1.5e6");

    unsigned char rgb[3];
    msk_plot_viridis(0, rgb);
    CHECK(rgb[0] == 68 && rgb[1] == 1 && rgb[2] == 84);
    msk_plot_viridis(1, rgb);
    CHECK(rgb[0] == 253 && rgb[1] == 231 && rgb[2] == 37);
    msk_plot_viridis(NAN, rgb);
    CHECK(rgb[0] == 68 && rgb[1] == 1 && rgb[2] == 84);
    msk_plot_viridis(7, rgb);
    CHECK(rgb[0] == 253);
    /* Perceptual: lightness (approximated by luma) rises monotonically. */
    double prev = -1;
    int monotone = 1;
    for (int i = 0; i <= 100; i++) {
        msk_plot_viridis(i / 100.0, rgb);
        double y = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2];
        if (y < prev - 0.5) monotone = 0;
        prev = y;
    }
    CHECK(monotone);
    CHECK(msk_plot_bars_width(5, 2) == 1000);
    CHECK(msk_plot_bars_width(92, 2) == 240 + 92 * 28);
    CHECK(msk_plot_bars_width(92, 1) == 240 + 92 * 18);
}

static void test_lines(void)
{
    msk_error err = {{0}};
    /* Moment arm of a knee muscle against knee angle: reference (solid) and
     * network (dashed) at three scale factors, a gap in one curve. */
    enum { N = 121 };
    static double q[N], y[6][N];
    const double scales[3] = {0.85, 1.0, 1.15};
    for (int i = 0; i < N; i++) {
        q[i] = -120 + 130.0 * i / (N - 1);
        double t = q[i] * 3.14159265358979 / 180;
        for (int s = 0; s < 3; s++) {
            y[2 * s][i] = 1000 * scales[s] * (0.035 + 0.012 * cos(t + 0.6));
            y[2 * s + 1][i] = y[2 * s][i] + 1000 * scales[s] * 0.0006 * sin(3 * t);
        }
    }
    for (int i = 50; i < 55; i++) y[3][i] = NAN; /* gap */
    msk_plot_series ser[6] = {
        {"reference, scale 0.85", N, q, y[0], 0}, {"network, scale 0.85", N, q, y[1], 1},
        {"reference, scale 1.00", N, q, y[2], 0}, {"network, scale 1.00", N, q, y[3], 1},
        {"reference, scale 1.15", N, q, y[4], 0}, {"network, scale 1.15", N, q, y[5], 1},
    };
    const char *p = path_of("lines.png");
    CHECK(msk_plot_lines(p, "bifemlh_r: knee moment arm vs knee angle", "knee_angle_r (deg)",
                         "moment arm (mm)", 6, ser, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_LINES_WIDTH, MSK_PLOT_LINES_HEIGHT));
    /* The data are drawn: six coloured curves across the plot (at least
       their length in pixels), where a plot without series has none. */
    long ink = msk_plot_png_coloured_pixels(p);
    CHECK(ink > 6 * 500);
    const char *empty_lines = path_of("lines_no_series.png");
    CHECK(msk_plot_lines(empty_lines, "no series", "x", "y", 0, NULL, &err) == MSK_OK);
    CHECK(msk_plot_png_coloured_pixels(empty_lines) == 0);
    printf("lines.png: %ld coloured pixels, without series: %ld\n", ink, msk_plot_png_coloured_pixels(empty_lines));

    /* Dynamic-audit style traces: tendon force over time, one flat series. */
    enum { T = 400 };
    static double t[T], f1[T], f2[T], f3[T];
    for (int i = 0; i < T; i++) {
        t[i] = i * 0.0025;
        f1[i] = 800 * exp(-pow((t[i] - 0.35) / 0.12, 2)) + 40;
        f2[i] = f1[i] * (1 + 0.03 * sin(20 * t[i]));
        f3[i] = 120;
    }
    msk_plot_series tr[3] = {{"OpenSim (Simbody)", T, t, f1, 0}, {"network", T, t, f2, 1},
                             {"passive floor", T, t, f3, 0}};
    p = path_of("lines_traces.png");
    CHECK(msk_plot_lines(p, "soleus_r tendon force during the dynamic audit", "time (s)", "tendon force (N)", 3,
                         tr, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_LINES_WIDTH, MSK_PLOT_LINES_HEIGHT));

    /* Degenerate: all values equal, one point, an empty series, all NaN. */
    double cx[3] = {1, 1, 1}, cy[3] = {0.25, 0.25, 0.25}, nx[2] = {NAN, 1}, ny[2] = {2, NAN};
    msk_plot_series deg[4] = {{"constant", 3, cx, cy, 0}, {"single point", 1, cx, cy, 1},
                              {"empty", 0, NULL, NULL, 0}, {"all NaN", 2, nx, ny, 0}};
    p = path_of("lines_degenerate.png");
    CHECK(msk_plot_lines(p, "degenerate", "x (m)", "y (m)", 4, deg, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_LINES_WIDTH, MSK_PLOT_LINES_HEIGHT));
    p = path_of("lines_empty.png");
    CHECK(msk_plot_lines(p, NULL, NULL, NULL, 0, NULL, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_LINES_WIDTH, MSK_PLOT_LINES_HEIGHT));
    /* Overwriting an existing PNG. */
    CHECK(msk_plot_lines(p, "again", "x", "y", 1, deg, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_LINES_WIDTH, MSK_PLOT_LINES_HEIGHT));

    /* Extremes: huge and tiny magnitudes, infinities, 10 series (palette
     * repeats), a curve crossing every corner (legend outside). */
    double ex[4] = {-1e300, 0, 1e300, INFINITY}, ey[4] = {1e300, -1e300, 1e-300, 5};
    double sx[5] = {0, 1, 0, 1, 0.5}, sy[5] = {0, 1, 1, 0, 0.5};
    double tx[2] = {1e-12, 3e-12}, ty[2] = {2e7, 2.5e7};
    msk_plot_series many[10];
    for (int k = 0; k < 10; k++) many[k] = (msk_plot_series){"corners", 5, sx, sy, k % 2};
    many[0] = (msk_plot_series){"huge", 4, ex, ey, 0};
    p = path_of("lines_extreme.png");
    CHECK(msk_plot_lines(p, "extremes", "x", "y", 10, many, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_LINES_WIDTH, MSK_PLOT_LINES_HEIGHT));
    many[0] = (msk_plot_series){"tiny x, large y", 2, tx, ty, 0};
    p = path_of("lines_scientific.png");
    CHECK(msk_plot_lines(p, "scientific ticks", "x (s)", "y (Pa)", 1, many, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_LINES_WIDTH, MSK_PLOT_LINES_HEIGHT));

    /* Bad arguments name the PNG. */
    msk_plot_series bad = {"bad", 3, NULL, cy, 0};
    CHECK(msk_plot_lines(path_of("bad.png"), "t", "x", "y", 1, &bad, &err) == MSK_FAIL);
    CHECK(strstr(err.message, "bad.png") != NULL);
    CHECK(msk_plot_lines(NULL, "t", "x", "y", 0, NULL, &err) == MSK_FAIL);
}

static void test_bars(void)
{
    msk_error err = {{0}};
    enum { M = 92 };
    static const char *const base[] = {
        "add_brev", "add_long", "add_mag1", "add_mag2", "add_mag3", "bifemlh", "bifemsh", "ext_dig",
        "ext_hal", "flex_dig", "flex_hal", "lat_gas", "med_gas", "glut_max1", "glut_max2", "glut_max3",
        "glut_med1", "glut_med2", "glut_med3", "glut_min1", "glut_min2", "glut_min3", "grac", "iliacus",
        "pect", "peri", "psoas", "quad_fem", "rect_fem", "sar", "semimem", "semiten", "soleus", "tfl",
        "tib_ant", "tib_post", "vas_int", "vas_lat", "vas_med", "per_brev", "per_long", "per_tert",
        "gem", "ercspn", "intobl", "extobl"};
    static char names[M][32];
    static const char *cats[M];
    static double v[2 * M];
    for (int i = 0; i < M; i++) {
        snprintf(names[i], sizeof names[i], "%s_%c", base[i % 46], i < 46 ? 'r' : 'l');
        cats[i] = names[i];
        v[i] = 1e-4 * (1.5 + sin(i * 0.7) + 0.02 * i);
        v[M + i] = 1e-4 * (2.2 + cos(i * 0.45));
    }
    v[M + 13] = 5.8e-4; /* one muscle above the tolerance */
    v[40] = NAN;        /* no value */
    const char *groups[2] = {"l_mt RMSE", "max moment-arm RMSE"};
    double thr[2] = {5e-4, 4.2e-4};
    const char *thr_labels[2] = {"tolerance 0.5 mm", "target 0.42 mm"};
    const char *p = path_of("bars.png");
    CHECK(msk_plot_bars(p, "Per-muscle errors, scale 1.00", "RMSE (m)", M, cats, 2, groups, v, 2, thr, thr_labels,
                        &err) == MSK_OK);
    CHECK(png_is(p, msk_plot_bars_width(M, 2), MSK_PLOT_BARS_HEIGHT));
    CHECK(msk_plot_png_coloured_pixels(p) > 183 * 100); /* 183 coloured bars */

    /* Few categories (horizontal names), negative values, no thresholds. */
    const char *few[4] = {"hip", "knee", "ankle", "subtalar"};
    double fv[4] = {0.8, -0.3, 1.4, 0.0};
    p = path_of("bars_few.png");
    CHECK(msk_plot_bars(p, "Mean signed error by joint", "error (mm)", 4, few, 1, NULL, fv, 0, NULL, NULL, &err) ==
          MSK_OK);
    CHECK(png_is(p, 1000, MSK_PLOT_BARS_HEIGHT));

    /* Degenerate: all zero, no categories. */
    double z[3] = {0, 0, 0};
    p = path_of("bars_zero.png");
    CHECK(msk_plot_bars(p, "zeros", "m", 3, few, 1, groups, z, 1, z, thr_labels, &err) == MSK_OK);
    CHECK(png_is(p, 1000, MSK_PLOT_BARS_HEIGHT));
    p = path_of("bars_empty.png");
    CHECK(msk_plot_bars(p, "nothing", "m", 0, NULL, 0, NULL, NULL, 0, NULL, NULL, &err) == MSK_OK);
    CHECK(png_is(p, 1000, MSK_PLOT_BARS_HEIGHT));
    CHECK(msk_plot_bars(path_of("bad_bars.png"), "t", "y", 3, few, 1, NULL, NULL, 0, NULL, NULL, &err) ==
          MSK_FAIL);
    CHECK(strstr(err.message, "bad_bars.png") != NULL);
}

static void test_heatmap(void)
{
    msk_error err = {{0}};
    enum { NX = 41, NY = 31 };
    static double v[NX * NY];
    for (int i = 0; i < NY; i++)
        for (int j = 0; j < NX; j++) {
            double knee = -120 + 130.0 * (j + 0.5) / NX, hip = -30 + 100.0 * (i + 0.5) / NY;
            v[i * NX + j] = 1e-4 * (1 + exp(-pow((knee + 90) / 25, 2) - pow((hip - 50) / 20, 2)) * 4 +
                                    0.3 * sin(knee / 15));
        }
    for (int j = 30; j < 36; j++) v[3 * NX + j] = NAN; /* not sampled */
    const char *p = path_of("heatmap.png");
    CHECK(msk_plot_heatmap(p, "semimem_r: l_mt error over hip and knee flexion", "knee_angle_r (deg)",
                           "hip_flexion_r (deg)", NX, NY, -120, 10, -30, 70, v, "|l_mt error| (m)", &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_HEATMAP_WIDTH, MSK_PLOT_HEATMAP_HEIGHT));
    /* Most of the plot area holds the colour map. */
    CHECK(msk_plot_png_coloured_pixels(p) > MSK_PLOT_HEATMAP_WIDTH * MSK_PLOT_HEATMAP_HEIGHT / 4);

    /* Degenerate: constant values, a single cell, reversed axis. */
    double c[6] = {3, 3, 3, 3, 3, 3};
    p = path_of("heatmap_flat.png");
    CHECK(msk_plot_heatmap(p, "constant", "x (rad)", "y (rad)", 3, 2, 1, 0, 0, 1, c, "value", &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_HEATMAP_WIDTH, MSK_PLOT_HEATMAP_HEIGHT));
    p = path_of("heatmap_one.png");
    CHECK(msk_plot_heatmap(p, NULL, NULL, NULL, 1, 1, 2, 2, 5, 5, c, NULL, &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_HEATMAP_WIDTH, MSK_PLOT_HEATMAP_HEIGHT));
    double nan4[4] = {NAN, NAN, NAN, INFINITY};
    p = path_of("heatmap_nan.png");
    CHECK(msk_plot_heatmap(p, "no values", "x", "y", 2, 2, 0, 1, 0, 1, nan4, "v", &err) == MSK_OK);
    CHECK(png_is(p, MSK_PLOT_HEATMAP_WIDTH, MSK_PLOT_HEATMAP_HEIGHT));
    CHECK(msk_plot_heatmap(path_of("bad_heat.png"), "t", "x", "y", 0, 2, 0, 1, 0, 1, c, "v", &err) == MSK_FAIL);
    CHECK(strstr(err.message, "bad_heat.png") != NULL);
    CHECK(msk_plot_heatmap(path_of("bad_heat.png"), "t", "x", "y", 1, 1, 0, NAN, 0, 1, c, "v", &err) ==
          MSK_FAIL);
    CHECK(strstr(err.message, "bad_heat.png") != NULL);
}

static void test_unwritable(void)
{
    msk_error err = {{0}};
    double x[2] = {0, 1};
    msk_plot_series s = {"s", 2, x, x, 0};
    /* A missing directory (root, too, cannot write there). */
    const char *p = "/nonexistent-morphosim-dir/plot.png";
    CHECK(msk_plot_lines(p, "t", "x", "y", 1, &s, &err) == MSK_FAIL);
    CHECK(strstr(err.message, p) != NULL);
    printf("  unwritable: %s\n", err.message);
    /* A regular file in place of the directory. */
    const char *file = path_of("not_a_dir");
    FILE *f = fopen(file, "w");
    CHECK(f != NULL);
    if (f) fclose(f);
    char under[4300];
    snprintf(under, sizeof under, "%s/plot.png", file);
    double one = 1;
    const char *cat = "a";
    CHECK(msk_plot_bars(under, "t", "y", 1, &cat, 1, NULL, &one, 0, NULL, NULL, &err) == MSK_FAIL);
    CHECK(strstr(err.message, under) != NULL);
    CHECK(msk_plot_heatmap(under, "t", "x", "y", 1, 1, 0, 1, 0, 1, &one, "v", &err) == MSK_FAIL);
    CHECK(strstr(err.message, under) != NULL);
    remove(file);
    /* A directory where the PNG should go. */
    const char *d = path_of("a_dir.png");
    CHECK(mkdir(d, 0700) == 0);
    CHECK(msk_plot_lines(d, "t", "x", "y", 1, &s, &err) == MSK_FAIL);
    CHECK(strstr(err.message, d) != NULL);
    rmdir(d);
    CHECK(temporaries() == 0);
}

int main(int argc, char **argv)
{
    int keep = argc > 1;
    if (keep) {
        snprintf(dir, sizeof dir, "%s", argv[1]);
        mkdir(dir, 0755);
    } else {
        const char *tmp = getenv("TMPDIR");
        snprintf(dir, sizeof dir, "%s/test_plot.XXXXXX", tmp && *tmp ? tmp : "/tmp");
        if (!mkdtemp(dir)) { perror("mkdtemp"); return 1; }
    }
    test_helpers();
    test_lines();
    test_bars();
    test_heatmap();
    test_unwritable();
    CHECK(temporaries() == 0);
    if (!keep) { /* remove the PNGs and the directory */
        DIR *d = opendir(dir);
        if (d) {
            for (struct dirent *e; (e = readdir(d));)
                if (e->d_name[0] != '.') remove(path_of(e->d_name));
            closedir(d);
        }
        CHECK(rmdir(dir) == 0);
    } else {
        printf("  PNGs in %s\n", dir);
    }
    return check_report("test_plot");
}
