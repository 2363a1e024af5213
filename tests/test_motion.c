/* test_motion.c - the .mot reader and its splines: both shared motions
 * (counts, units, one known cell each), the spline through every row, its
 * derivatives against finite differences and across knots, msk_motion_pose,
 * header quirks, error messages from small files in a temporary directory,
 * and truncated / mutated / huge inputs that must never crash. */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "msk/model.h"
#include "msk/motion.h"
#include "test_util.h"

#define DEG (TEST_PI / 180.0)

static char tmpdir[4096];

static const char *write_file(const char *name, const char *text, size_t n)
{
    static char path[4200];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    FILE *f = fopen(path, "wb");
    if (!f) {
        fprintf(stderr, "FAIL: cannot write %s\n", path);
        exit(1);
    }
    fwrite(text, 1, n, f);
    fclose(f);
    return path;
}

static char *read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "FAIL: cannot read %s\n", path);
        exit(1);
    }
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)size + 1);
    *n = fread(buf, 1, (size_t)size, f);
    buf[*n] = '\0';
    fclose(f);
    return buf;
}

static int is_rotational(const msk_model *m, int k)
{
    const msk_joint *j = &m->joints[m->coords[k].joint];
    for (int a = 0; a < 3; a++)
        if (j->axes[a].coord == k)
            return 1;
    return 0;
}

static double value_at(const msk_motion *mo, int r, const char *col)
{
    int c = msk_motion_column(mo, col);
    TEST_CHECK(c >= 0, "%s: no column %s", mo->name, col);
    return c >= 0 ? mo->values[(size_t)r * (size_t)mo->ncol + (size_t)c] : NAN;
}

/* Spline properties on every column of a motion. */
static void check_spline(const msk_motion *mo)
{
    int n = mo->nrow;
    double worst_knot = 0, worst_d1 = 0, worst_d2 = 0, worst_jump = 0;
    for (int c = 0; c < mo->ncol; c++) {
        double scale = 0;
        for (int r = 0; r < n; r++)
            scale = fmax(scale, fabs(mo->values[(size_t)r * mo->ncol + c]));
        for (int r = 0; r < n; r++) {
            double y = mo->values[(size_t)r * mo->ncol + c];
            double v = msk_motion_eval(mo, c, mo->time[r], NULL, NULL);
            worst_knot = fmax(worst_knot, fabs(v - y));
        }
        /* Derivatives against central differences of the spline itself,
           at points inside intervals and straddling knots. */
        const double h = 1e-6;
        for (int i = 0; i + 1 < n; i++) {
            double t0 = mo->time[i], t1 = mo->time[i + 1];
            double pts[3] = {t0 + 0.3 * (t1 - t0), t0 + 0.77 * (t1 - t0),
                             t1 - 0.1 * h};
            for (int p = 0; p < 3; p++) {
                double t = pts[p];
                if (t - h < mo->time[0] || t + h > mo->time[n - 1])
                    continue;
                double d1, d2, d1p, d1m;
                msk_motion_eval(mo, c, t, &d1, &d2);
                double fp = msk_motion_eval(mo, c, t + h, &d1p, NULL);
                double fm = msk_motion_eval(mo, c, t - h, &d1m, NULL);
                double cd1 = (fp - fm) / (2 * h);
                double cd2 = (d1p - d1m) / (2 * h);
                worst_d1 = fmax(worst_d1, fabs(d1 - cd1) / fmax(1.0, fabs(d1)));
                /* d2 has a kink at a knot: compare inside intervals only. */
                if (p < 2)
                    worst_d2 = fmax(worst_d2, fabs(d2 - cd2) / fmax(1.0, fabs(d2)));
            }
        }
        /* Continuity across every interior knot: the left polynomial at its
           end against the right one at its start. */
        for (int i = 1; i + 1 < n; i++) {
            double t = mo->time[i];
            double tl = nextafter(t, -INFINITY);
            double vl, vr, d1l, d1r, d2l, d2r;
            vl = msk_motion_eval(mo, c, tl, &d1l, &d2l);
            vr = msk_motion_eval(mo, c, t, &d1r, &d2r);
            double j = fabs(vl - vr) / fmax(1.0, scale);
            j = fmax(j, fabs(d1l - d1r) / fmax(1.0, fabs(d1r)));
            j = fmax(j, fabs(d2l - d2r) / fmax(1.0, fabs(d2r)));
            worst_jump = fmax(worst_jump, j);
        }
        /* Natural ends; clamping outside the time range. */
        double d1a, d2a, d1b, d2b, d1e, d2e;
        double first = mo->values[c], last = mo->values[(size_t)(n - 1) * mo->ncol + c];
        double va = msk_motion_eval(mo, c, mo->time[0] - 1.0, &d1a, &d2a);
        double vb = msk_motion_eval(mo, c, mo->time[n - 1] + 1.0, &d1b, &d2b);
        double ve = msk_motion_eval(mo, c, mo->time[n - 1], &d1e, &d2e);
        double d1s;
        msk_motion_eval(mo, c, mo->time[0], &d1s, NULL);
        TEST_CHECK(va == first && vb == last && ve == last,
                   "%s %s: clamped values", mo->name, mo->columns[c]);
        TEST_CHECK(d1a == d1s && d1b == d1e && d2b == d2e,
                   "%s %s: clamped rates are the end polynomial's", mo->name,
                   mo->columns[c]);
        TEST_CHECK(fabs(d2a) < 1e-9 * fmax(1, scale) && fabs(d2b) < 1e-6 * fmax(1, scale),
                   "%s %s: natural ends: %g %g", mo->name, mo->columns[c], d2a, d2b);
    }
    TEST_CHECK(worst_knot <= 1e-12, "%s: spline misses a row by %g", mo->name,
               worst_knot);
    TEST_CHECK(worst_d1 <= 1e-6, "%s: d1 vs central differences %g", mo->name,
               worst_d1);
    TEST_CHECK(worst_d2 <= 1e-6, "%s: d2 vs central differences %g", mo->name,
               worst_d2);
    TEST_CHECK(worst_jump <= 1e-9, "%s: jump across a knot %g", mo->name,
               worst_jump);
    printf("%s: rows %.1e, d1 %.1e, d2 %.1e, knot jumps %.1e\n", mo->name,
           worst_knot, worst_d1, worst_d2, worst_jump);
}

static void check_common(const msk_motion *mo, const msk_model *m)
{
    /* Every model coordinate is a column; values in model units. */
    int found = 0;
    for (int k = 0; k < m->ncoord; k++) {
        int c = msk_motion_column(mo, MSK_NAME(m, m->coords[k].name));
        if (c < 0)
            continue;
        found++;
        for (int r = 0; r < mo->nrow; r++) {
            double v = mo->values[(size_t)r * mo->ncol + c];
            /* Every joint angle of a gait cycle is within +-pi rad (the
               elbow reaches 2.0 in the sprint); values left in degrees
               would not be. */
            if (is_rotational(m, k))
                TEST_CHECK(fabs(v) < TEST_PI, "%s %s row %d: %g rad", mo->name,
                           mo->columns[c], r, v);
        }
    }
    TEST_CHECK(found == 31 && m->ncoord == 31, "%s: %d coordinates found",
               mo->name, found);
    TEST_CHECK(mo->in_degrees == 1 && mo->converted == 1, "%s: units",
               mo->name);
    for (int r = 1; r < mo->nrow; r++)
        TEST_CHECK(mo->time[r] > mo->time[r - 1], "%s: time", mo->name);
    TEST_CHECK(msk_motion_column(mo, "time") == -1, "time is not a column");
    TEST_CHECK(msk_motion_column(mo, "nope") == -1, "absent column");
    check_spline(mo);

    /* msk_motion_pose: columns through the spline, rates of the spline. */
    double *q = malloc(3 * (size_t)m->ncoord * sizeof *q);
    double *qd = q + m->ncoord, *qdd = qd + m->ncoord;
    double t = mo->time[0] + 0.37 * msk_motion_duration(mo);
    msk_motion_pose(mo, m, t, q, qd, qdd);
    for (int k = 0; k < m->ncoord; k++) {
        int c = msk_motion_column(mo, MSK_NAME(m, m->coords[k].name));
        double d1, d2, v = msk_motion_eval(mo, c, t, &d1, &d2);
        TEST_CHECK(q[k] == v && qd[k] == d1 && qdd[k] == d2, "%s pose %s",
                   mo->name, mo->columns[c]);
    }
    msk_motion_pose(mo, m, t, q, NULL, NULL);   /* rates optional */
    free(q);
}

static void test_walking(const msk_model *m)
{
    char path[4096];
    msk_error err = {{0}};
    test_shared_path(path, sizeof path, "motions/IK_average_walking_HGC_mtp.mot");
    msk_motion *mo = msk_motion_read(path, m, &err);
    TEST_CHECK(mo != NULL, "read walking: %s", err.message);
    if (!mo)
        return;
    TEST_CHECK(mo->nrow == 50 && mo->ncol == 31, "walking %d x %d", mo->nrow,
               mo->ncol);
    TEST_CHECK(mo->time[0] == 0 && mo->time[49] == 0.51709091, "walking time");
    TEST_CHECK(fabs(msk_motion_duration(mo) - 0.51709091) < 1e-15, "duration");
    /* Second row of the file: knee_angle_r -13.03249276 deg, pelvis_tx
       0.01551486 m. */
    TEST_CHECK(fabs(value_at(mo, 1, "knee_angle_r") - -13.03249276 * DEG) < 1e-15,
               "knee_angle_r row 1: %.17g", value_at(mo, 1, "knee_angle_r"));
    TEST_CHECK(value_at(mo, 1, "pelvis_tx") == 0.01551486, "pelvis_tx in metres");
    TEST_CHECK(value_at(mo, 0, "pelvis_ty") == 0.89975485, "pelvis_ty in metres");
    check_common(mo, m);

    /* The same file without a model: nothing converted, and the pose is
       converted on the fly to the same numbers. */
    msk_motion *raw = msk_motion_read(path, NULL, &err);
    TEST_CHECK(raw != NULL, "read walking without model: %s", err.message);
    if (raw) {
        TEST_CHECK(raw->in_degrees == 1 && raw->converted == 0, "raw units");
        TEST_CHECK(value_at(raw, 1, "knee_angle_r") == -13.03249276, "raw degrees");
        double q1[31], q2[31], v1[31], v2[31];
        double t = 0.123;
        msk_motion_pose(mo, m, t, q1, v1, NULL);
        msk_motion_pose(raw, m, t, q2, v2, NULL);
        double worst = 0;
        for (int k = 0; k < 31; k++)
            worst = fmax(worst, fmax(fabs(q1[k] - q2[k]),
                                     fabs(v1[k] - v2[k]) / fmax(1, fabs(v1[k]))));
        TEST_CHECK(worst < 1e-13, "pose from raw motion differs by %g", worst);
        msk_motion_destroy(raw);
    }
    msk_motion_destroy(mo);
}

static void test_sprinting(const msk_model *m)
{
    char path[4096];
    msk_error err = {{0}};
    test_shared_path(path, sizeof path, "motions/IK_average_sprinting_HGC_mtp.mot");
    msk_motion *mo = msk_motion_read(path, m, &err);
    TEST_CHECK(mo != NULL, "read sprinting: %s", err.message);
    if (!mo)
        return;
    TEST_CHECK(mo->nrow == 25 && mo->ncol == 31 + 92, "sprinting %d x %d",
               mo->nrow, mo->ncol);
    TEST_CHECK(mo->time[24] == 0.22289167, "sprinting end time");
    int nact = 0;
    for (int c = 0; c < mo->ncol; c++) {
        const char *s = mo->columns[c];
        size_t n = strlen(s);
        if (n > 11 && strcmp(s + n - 11, "/activation") == 0) {
            nact++;
            char muscle[256];
            snprintf(muscle, sizeof muscle, "%.*s", (int)(n - 11), s);
            TEST_CHECK(msk_model_muscle(m, muscle) >= 0, "muscle %s", muscle);
            for (int r = 0; r < mo->nrow; r++) {
                double a = mo->values[(size_t)r * mo->ncol + c];
                TEST_CHECK(a >= 0 && a <= 1, "%s row %d: %g", s, r, a);
            }
        }
    }
    TEST_CHECK(nact == 92, "%d activation columns", nact);
    /* Third row: hip_flexion_l 12.00666469 deg, pelvis_tx 0.13064429 m. */
    TEST_CHECK(fabs(value_at(mo, 2, "hip_flexion_l") - 12.00666469 * DEG) < 1e-15,
               "hip_flexion_l row 2");
    TEST_CHECK(value_at(mo, 2, "pelvis_tx") == 0.13064429, "pelvis_tx in metres");
    check_common(mo, m);
    msk_motion_destroy(mo);
}

/* A natural spline reproduces straight lines, and a known small case. */
static void test_spline_values(void)
{
    msk_error err = {{0}};
    const char *line =
        "endheader\ntime\ty\n0\t2\n0.1\t2.3\n0.35\t3.05\n0.4\t3.2\n1.0\t5\n";
    msk_motion *mo = msk_motion_read_memory(line, strlen(line), "line.sto", NULL, &err);
    TEST_CHECK(mo != NULL, "line: %s", err.message);
    if (mo) {
        double worst = 0;
        for (double t = -0.5; t <= 1.5; t += 0.01) {
            double d1, d2, v = msk_motion_eval(mo, 0, t, &d1, &d2);
            double tc = fmin(fmax(t, 0), 1);
            worst = fmax(worst, fabs(v - (2 + 3 * tc)));
            worst = fmax(worst, fabs(d1 - 3) + fabs(d2));
        }
        TEST_CHECK(worst < 1e-12, "straight line off by %g", worst);
        TEST_CHECK(isnan(msk_motion_eval(mo, 1, 0.5, NULL, NULL)), "bad column");
        TEST_CHECK(isnan(msk_motion_eval(mo, -1, 0.5, NULL, NULL)), "bad column");
        double d1 = 0;
        TEST_CHECK(isnan(msk_motion_eval(mo, 0, NAN, &d1, NULL)) && isnan(d1), "NaN t");
        msk_motion_destroy(mo);
    }
    /* y = 0 1 0 at t = 0 1 2: M1 = -3, y(0.5) = 0.6875, y'(0) = 1.5,
       y''(1) = -3. */
    const char *hat = "endheader\ntime y\n0 0\n1 1\n2 0\n";
    mo = msk_motion_read_memory(hat, strlen(hat), "hat.sto", NULL, &err);
    TEST_CHECK(mo != NULL, "hat: %s", err.message);
    if (mo) {
        double d1, d2;
        double v = msk_motion_eval(mo, 0, 0.5, NULL, NULL);
        TEST_CHECK(fabs(v - 0.6875) < 1e-15, "hat(0.5) = %.17g", v);
        msk_motion_eval(mo, 0, 0.0, &d1, NULL);
        TEST_CHECK(fabs(d1 - 1.5) < 1e-15, "hat'(0) = %.17g", d1);
        msk_motion_eval(mo, 0, 1.0, NULL, &d2);
        TEST_CHECK(fabs(d2 + 3) < 1e-15, "hat''(1) = %.17g", d2);
        v = msk_motion_eval(mo, 0, 1.5, &d1, NULL);
        TEST_CHECK(fabs(v - 0.6875) < 1e-15 && fabs(d1 + 1.125) < 1e-15,
                   "hat(1.5) = %.17g, %.17g", v, d1);
        msk_motion_destroy(mo);
    }
    /* Two rows: a straight line. */
    const char *two = "endheader\ntime y\n1 4\n3 0\n";
    mo = msk_motion_read_memory(two, strlen(two), "two.sto", NULL, &err);
    TEST_CHECK(mo != NULL, "two rows: %s", err.message);
    if (mo) {
        double d1, d2, v = msk_motion_eval(mo, 0, 2.5, &d1, &d2);
        TEST_CHECK(v == 1 && d1 == -2 && d2 == 0, "two rows: %g %g %g", v, d1, d2);
        TEST_CHECK(msk_motion_duration(mo) == 2, "duration");
        msk_motion_destroy(mo);
    }
}

/* Units and the harmless quirks: CRLF, trailing tabs, spaces, blank lines,
 * wrong nRows / nColumns, padding. */
static void test_header_quirks(const msk_model *m)
{
    msk_error err = {{0}};
    struct {
        const char *name, *text;
        int degrees;
    } cases[] = {
        {"legacy.mot", "name x\ndatacolumns 99\ndatarows 7\nendheader\n"
                       "time\tknee_angle_r\tpelvis_tx\n0\t90\t1\n1\t45\t2\n", 1},
        {"legacy.sto", "endheader\ntime\tknee_angle_r\tpelvis_tx\n0\t90\t1\n1\t45\t2\n", 0},
        {"v1.mot", "Coordinates\nversion=1\nnRows=2\nnColumns=3\nendheader\n"
                   "time\tknee_angle_r\tpelvis_tx\n0\t90\t1\n1\t45\t2\n", 0},
        {"v1deg.mot", "Coordinates\nversion=1\nnRows=5\nnColumns=3\ninDegrees=yes\n"
                      "endheader\ntime\tknee_angle_r\tpelvis_tx\n0\t90\t1\n1\t45\t2\n", 1},
        {"no.mot", "inDegrees=no\nendheader\n"
                   "time\tknee_angle_r\tpelvis_tx\n0\t90\t1\n1\t45\t2\n", 0},
        {"angles.mot", "version=1\nAngles are in degrees.\nendheader\n"
                       "time\tknee_angle_r\tpelvis_tx\n0\t90\t1\n1\t45\t2\n", 1},
        {"quirks.MOT", "  name q\t\t\r\nINDEGREES = YES\t\r\n\r\n  EndHeader \t\r\n\r\n"
                       "time\tknee_angle_r\tpelvis_tx\t\t\r\n"
                       "   0.0\t  90 \t 1\t\r\n\t\r\n"
                       "1   45     2    \r\n\n\n", 1},
        {"nonl.mot", "endheader\ntime knee_angle_r pelvis_tx\n0 90 1\n1 45 2", 1},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const char *path = write_file(cases[i].name, cases[i].text, strlen(cases[i].text));
        msk_motion *mo = msk_motion_read(path, m, &err);
        TEST_CHECK(mo != NULL, "%s: %s", cases[i].name, err.message);
        if (!mo)
            continue;
        double f = cases[i].degrees ? DEG : 1.0;
        TEST_CHECK(mo->nrow == 2 && mo->ncol == 2, "%s: %d x %d", cases[i].name,
                   mo->nrow, mo->ncol);
        TEST_CHECK(mo->in_degrees == cases[i].degrees, "%s: in_degrees", cases[i].name);
        TEST_CHECK(mo->nrow == 2 && value_at(mo, 0, "knee_angle_r") == 90 * f &&
                       value_at(mo, 1, "knee_angle_r") == 45 * f &&
                       value_at(mo, 1, "pelvis_tx") == 2 && mo->time[1] == 1,
                   "%s: values", cases[i].name);
        msk_motion_destroy(mo);
    }
}

/* Coordinates not in the file take their default and zero rates. */
static void test_pose_defaults(const msk_model *generic)
{
    msk_model *m = msk_model_copy(generic);
    int kr = msk_model_coordinate(m, "knee_angle_r");
    int kl = msk_model_coordinate(m, "knee_angle_l");
    int ty = msk_model_coordinate(m, "pelvis_ty");
    m->coords[kl].default_value = -0.25;
    m->coords[ty].default_value = 0.9;
    const char *text = "endheader\ntime\tknee_angle_r\tsoleus_r/activation\n"
                       "0\t-30\t0.5\n0.5\t-60\t0.7\n1\t-30\t0.2\n";
    msk_error err = {{0}};
    const char *path = write_file("pose.mot", text, strlen(text));
    msk_motion *mo = msk_motion_read(path, m, &err);
    TEST_CHECK(mo != NULL, "pose.mot: %s", err.message);
    if (mo) {
        TEST_CHECK(value_at(mo, 1, "soleus_r/activation") == 0.7, "activation kept");
        double q[31], qd[31], qdd[31];
        for (int k = 0; k < 31; k++)
            q[k] = qd[k] = qdd[k] = 99;
        msk_motion_pose(mo, m, 0.5, q, qd, qdd);
        TEST_CHECK(fabs(q[kr] - -60 * DEG) < 1e-15, "knee_angle_r %.17g", q[kr]);
        TEST_CHECK(fabs(qd[kr]) < 1e-12 && qdd[kr] != 0, "knee_angle_r rates");
        int ok = 1;
        for (int k = 0; k < 31; k++)
            if (k != kr)
                ok &= q[k] == m->coords[k].default_value && qd[k] == 0 && qdd[k] == 0;
        TEST_CHECK(ok && q[kl] == -0.25 && q[ty] == 0.9, "defaults");
        msk_motion_pose(NULL, m, 0.5, q, qd, qdd);   /* no-ops */
        msk_motion_pose(mo, NULL, 0.5, q, qd, qdd);
        msk_motion_destroy(mo);
    }
    msk_model_destroy(m);
}

/* Each bad file fails with "path:line: ..." containing `want`. */
static void test_errors(const msk_model *m)
{
    struct {
        const char *name, *text, *want;
        int line;
    } cases[] = {
        {"noend.mot", "name x\ndatarows 2\ntime\ta\n0\t1\n1\t2\n", "endheader", 5},
        {"empty.mot", "", "endheader", 1},
        {"nocols.mot", "endheader\n\n", "column header", 2},
        {"notime.mot", "endheader\nt\ta\n0\t1\n1\t2\n", "'time'", 2},
        {"onlytime.mot", "endheader\ntime\n0\n1\n", "no columns", 2},
        {"dup.mot", "endheader\ntime\ta\tb\ta\n0 1 2 3\n1 2 3 4\n", "duplicate column 'a'", 2},
        {"duptime.mot", "endheader\ntime\ta\ttime\n0 1 2\n1 2 3\n", "duplicate column 'time'", 2},
        {"ragged.mot", "endheader\ntime\ta\tb\n0\t1\t2\n1\t2\n", "2 values, expected 3", 4},
        {"long.mot", "endheader\ntime\ta\tb\n0\t1\t2\t3\n1\t2\t3\n", "4 values, expected 3", 3},
        {"abc.mot", "endheader\ntime\ta\tknee_angle_r\n0\t1\t2\n1\t2\tabc\n",
         "column 'knee_angle_r': 'abc' is not a finite number", 4},
        {"nan.mot", "endheader\ntime\ta\n0\tnan\n1\t2\n", "column 'a': 'nan'", 3},
        {"inf.mot", "endheader\ntime\ta\n0\t1\n1\t1e999\n", "column 'a'", 4},
        {"badtime.mot", "endheader\ntime\ta\n0\t1\nx\t2\n", "column 'time'", 4},
        {"decreasing.mot", "endheader\ntime\ta\n0\t1\n0.2\t2\n0.1\t3\n",
         "time 0.10000000000000001 is not after the previous row's 0.20000000000000001 (line 4)", 5},
        {"equal.mot", "endheader\ntime\ta\n0\t1\n0\t2\n", "is not after", 4},
        {"onerow.mot", "endheader\ntime\ta\n0\t1\n", "1 data row; a motion needs at least 2", 3},
        {"norows.mot", "endheader\ntime\ta\n\n", "0 data rows", 3},
        {"indeg.mot", "inDegrees=maybe\nendheader\ntime\ta\n0\t1\n1\t2\n", "inDegrees", 1},
        {"nul.mot", "endheader\ntime\ta\n0\t1\n1\t2\0x\n", "NUL byte", 4},
        {"tiny.mot", "endheader\ntime\ta\n0\t0\n4.9e-324\t1e300\n", "not finite", 4},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        size_t n = strlen(cases[i].text);
        if (strcmp(cases[i].name, "nul.mot") == 0)
            n += 3;
        const char *path = write_file(cases[i].name, cases[i].text, n);
        char prefix[4300];
        snprintf(prefix, sizeof prefix, "%s:%d: ", path, cases[i].line);
        msk_error err = {{0}};
        msk_motion *mo = msk_motion_read(path, m, &err);
        TEST_CHECK(mo == NULL, "%s: read succeeded", cases[i].name);
        msk_motion_destroy(mo);
        TEST_CHECK(strncmp(err.message, prefix, strlen(prefix)) == 0 &&
                       strstr(err.message, cases[i].want) != NULL &&
                       strchr(err.message, '\n') == NULL,
                   "%s: message '%s', want '%s...%s'", cases[i].name,
                   err.message, prefix, cases[i].want);
    }
    msk_error err = {{0}};
    char missing[4200];
    snprintf(missing, sizeof missing, "%s/missing.mot", tmpdir);
    TEST_CHECK(msk_motion_read(missing, m, &err) == NULL &&
                   strstr(err.message, "cannot open") != NULL, "missing file");
    TEST_CHECK(msk_motion_read(tmpdir, m, &err) == NULL, "a directory");
    TEST_CHECK(msk_motion_read(NULL, m, &err) == NULL, "NULL path");
    TEST_CHECK(msk_motion_read_memory(NULL, 5, "x", m, &err) == NULL, "NULL buffer");
    TEST_CHECK(msk_motion_read_memory("", 0, "x", m, NULL) == NULL, "NULL err");
    msk_motion_destroy(NULL);
    TEST_CHECK(msk_motion_column(NULL, "a") == -1 && msk_motion_duration(NULL) == 0,
               "NULL motion");
}

static void check_result(msk_motion *mo, const msk_error *err, const char *name)
{
    if (!mo) {
        TEST_CHECK(strncmp(err->message, name, strlen(name)) == 0 &&
                       strchr(err->message, '\n') == NULL,
                   "message '%s'", err->message);
        return;
    }
    TEST_CHECK(mo->nrow >= 2 && mo->ncol >= 1, "accepted a short motion");
    for (int r = 1; r < mo->nrow; r++)
        TEST_CHECK(mo->time[r] > mo->time[r - 1], "time order");
    double v = msk_motion_eval(mo, mo->ncol - 1, 0.5 * (mo->time[0] + mo->time[1]), NULL, NULL);
    TEST_CHECK(isfinite(v), "finite spline");
    msk_motion_destroy(mo);
}

/* Truncated, mutated and huge inputs: an error message or a valid motion,
 * never a crash (run this under valgrind / ASan). */
static void test_robustness(const msk_model *m)
{
    char path[4096];
    test_shared_path(path, sizeof path, "motions/IK_average_walking_HGC_mtp.mot");
    size_t n;
    char *text = read_file(path, &n);
    msk_error err;
    int accepted = 0, tried = 0;
    for (size_t cut = 0; cut <= n; cut += cut < 1200 ? 1 : 61) {
        msk_motion *mo = msk_motion_read_memory(text, cut, "cut.mot", m, &err);
        accepted += mo != NULL;
        tried++;
        check_result(mo, &err, "cut.mot");
    }
    printf("truncations: %d tried, %d accepted\n", tried, accepted);
    TEST_CHECK(accepted > 0 && accepted < tried, "truncations");

    test_rng rng = {12345};
    static const char bytes[] = "\t \n\r0123456789.-+eE=xX#\0\xff";
    char *copy = malloc(n + 1);
    for (int k = 0; k < 300; k++) {
        memcpy(copy, text, n);
        int edits = 1 + (int)test_uniform(&rng, 0, 4);
        for (int e = 0; e < edits; e++) {
            size_t at = (size_t)test_uniform(&rng, 0, (double)n);
            copy[at] = bytes[(size_t)test_uniform(&rng, 0, sizeof bytes - 1)];
        }
        msk_motion *mo = msk_motion_read_memory(copy, n, "mut.mot", m, &err);
        check_result(mo, &err, "mut.mot");
    }
    free(copy);
    free(text);

    /* Huge lines: a 4 MB header line, a 4 MB line of tabs in the data, and
       100,000 columns. */
    size_t big = 4u << 20;
    char *huge = malloc(big + 256);
    memset(huge, 'x', big);
    strcpy(huge + big, "\nendheader\ntime a\n0 1\n1 2\n");
    msk_motion *mo = msk_motion_read_memory(huge, strlen(huge), "huge.mot", m, &err);
    TEST_CHECK(mo && mo->nrow == 2, "huge header line: %s", mo ? "" : err.message);
    msk_motion_destroy(mo);
    strcpy(huge, "endheader\ntime a\n0 1\n");
    size_t len = strlen(huge);
    memset(huge + len, '\t', big);
    strcpy(huge + len + big, "1 2\n");
    mo = msk_motion_read_memory(huge, strlen(huge), "tabs.mot", m, &err);
    TEST_CHECK(mo && mo->nrow == 2, "line of tabs: %s", mo ? "" : err.message);
    msk_motion_destroy(mo);
    memset(huge, '7', big);
    huge[big] = '\0';
    mo = msk_motion_read_memory(huge, big, "digits.mot", m, &err);
    TEST_CHECK(!mo && strstr(err.message, "endheader"), "digits: %s", err.message);
    msk_motion_destroy(mo);
    free(huge);

    int ncol = 100000;
    size_t cap = (size_t)ncol * 32 + 1024, pos = 0;
    char *wide = malloc(cap);
    pos += (size_t)sprintf(wide + pos, "endheader\ntime");
    for (int c = 0; c < ncol; c++)
        pos += (size_t)sprintf(wide + pos, "\tc%d", c);
    for (int r = 0; r < 2; r++) {
        pos += (size_t)sprintf(wide + pos, "\n%d", r);
        for (int c = 0; c < ncol; c++)
            pos += (size_t)sprintf(wide + pos, "\t%d", c + r);
    }
    mo = msk_motion_read_memory(wide, pos, "wide.mot", m, &err);
    TEST_CHECK(mo && mo->ncol == ncol && msk_motion_column(mo, "c99999") == ncol - 1 &&
                   msk_motion_eval(mo, ncol - 1, 0.5, NULL, NULL) == 99999.5,
               "wide: %s", mo ? "" : err.message);
    msk_motion_destroy(mo);
    free(wide);
}

static void remove_dir(void)
{
    const char *names[] = {"legacy.mot", "legacy.sto", "v1.mot", "v1deg.mot", "no.mot",
                           "angles.mot", "quirks.MOT", "nonl.mot", "pose.mot",
                           "noend.mot", "empty.mot", "nocols.mot", "notime.mot",
                           "onlytime.mot", "dup.mot", "duptime.mot", "ragged.mot",
                           "long.mot", "abc.mot", "nan.mot", "inf.mot", "badtime.mot",
                           "decreasing.mot", "equal.mot", "onerow.mot", "norows.mot",
                           "indeg.mot", "nul.mot", "tiny.mot"};
    char path[4200];
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", tmpdir, names[i]);
        unlink(path);
    }
    if (rmdir(tmpdir) != 0)
        fprintf(stderr, "warning: %s not removed\n", tmpdir);
}

int main(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/test_motion.XXXXXX",
             base && *base ? base : "/tmp");
    if (!mkdtemp(tmpdir)) {
        fprintf(stderr, "FAIL: mkdtemp %s\n", tmpdir);
        return 1;
    }
    msk_model *m = test_read_generic();
    test_walking(m);
    test_sprinting(m);
    test_spline_values();
    test_header_quirks(m);
    test_pose_defaults(m);
    test_errors(m);
    test_robustness(m);
    msk_model_destroy(m);
    remove_dir();
    return test_finish("test_motion");
}
