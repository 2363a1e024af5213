/* test_excitation.c - excitations from a motion (msk/excitation.h) and the
 * specific tensions the dynamic stages read (msk_muscle_read_sigma):
 * (a) the sprint motion has a column for each of Hamner_modified's 92
 *     muscles; the excitation is the column's spline, clamped to [0, 1],
 *     held beyond the motion;
 * (b) a motion with one activation column, outside [0, 1]: the others are
 *     counted and take MSK_EXCITATION_DEFAULT, the values are clamped;
 * (c) sigma equals msk_muscle_read_parameters' for the shared table; a
 *     muscle the table lacks takes the default; a bad table fails naming
 *     file and line. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "msk/excitation.h"
#include "msk/muscle.h"
#include "test_util.h"

static double clamp01(double e)
{
    return e < 0 ? 0 : (e > 1 ? 1 : e);
}

static void test_sprint(const msk_model *g)
{
    char path[4096];
    test_shared_path(path, sizeof path, "motions/IK_average_sprinting_HGC_mtp.mot");
    msk_error err;
    msk_motion *mo = msk_motion_read(path, g, &err);
    TEST_CHECK(mo, "%s", mo ? "" : err.message);
    if (!mo) return;
    int *column = malloc(sizeof *column * (size_t)g->nmuscle);
    int missing = msk_excitation_columns(mo, g, column, "test_excitation");
    TEST_CHECK(missing == 0, "%d muscles without an excitation column", missing);
    int i = msk_model_muscle(g, "soleus_l");
    TEST_CHECK(column[i] == msk_motion_column(mo, "soleus_l/activation"), "soleus_l column %d", column[i]);
    double t_end = mo->time[mo->nrow - 1], worst = 0;
    for (int k = 0; k <= 100; k++) {
        double t = mo->time[0] + (t_end - mo->time[0]) * k / 100.0;
        for (int m = 0; m < g->nmuscle; m++) {
            double e = msk_excitation_eval(mo, column[m], t);
            worst = fmax(worst, fabs(e - clamp01(msk_motion_eval(mo, column[m], t, NULL, NULL))));
            TEST_CHECK(e >= 0 && e <= 1, "excitation %g outside [0, 1]", e);
        }
    }
    TEST_CHECK(worst == 0, "excitation differs from the clamped spline by %g", worst);
    TEST_CHECK(msk_excitation_eval(mo, column[i], t_end + 1.0) == msk_excitation_eval(mo, column[i], t_end),
               "not held beyond the motion");
    TEST_CHECK(msk_excitation_eval(mo, -1, 0.1) == MSK_EXCITATION_DEFAULT, "column -1 is not the default");
    free(column);
    msk_motion_destroy(mo);
}

static void test_one_column(const msk_model *g)
{
    static const char text[] = "test\nendheader\ntime\tvas_med_l/activation\n0\t-0.5\n0.1\t0.5\n0.2\t1.5\n";
    msk_error err;
    msk_motion *mo = msk_motion_read_memory(text, sizeof text - 1, "one.sto", g, &err);
    TEST_CHECK(mo, "%s", mo ? "" : err.message);
    if (!mo) return;
    int *column = malloc(sizeof *column * (size_t)g->nmuscle);
    int missing = msk_excitation_columns(mo, g, column, NULL);
    int v = msk_model_muscle(g, "vas_med_l"), s = msk_model_muscle(g, "soleus_l");
    TEST_CHECK(missing == g->nmuscle - 1 && column[v] == 0 && column[s] == -1, "%d missing, columns %d %d", missing,
               column[v], column[s]);
    TEST_CHECK(msk_excitation_eval(mo, column[v], 0.0) == 0.0 && msk_excitation_eval(mo, column[v], 0.2) == 1.0 &&
                   msk_excitation_eval(mo, column[v], 0.1) == 0.5,
               "clamping: %g %g %g", msk_excitation_eval(mo, column[v], 0.0), msk_excitation_eval(mo, column[v], 0.1),
               msk_excitation_eval(mo, column[v], 0.2));
    TEST_CHECK(msk_excitation_eval(mo, column[s], 0.1) == MSK_EXCITATION_DEFAULT, "soleus_l not the default");
    free(column);
    msk_motion_destroy(mo);
}

static void test_sigma(const msk_model *g)
{
    char path[4096];
    test_shared_path(path, sizeof path, "reference/muscle_parameters.tsv");
    int n = g->nmuscle;
    double *s1 = malloc(sizeof *s1 * (size_t)n), *s2 = malloc(sizeof *s2 * (size_t)n);
    msk_error err;
    int st1 = msk_muscle_read_sigma(path, g, s1, "test_excitation", &err);
    int st2 = msk_muscle_read_parameters(path, g, s2, NULL, NULL, &err);
    TEST_CHECK(st1 == MSK_OK && st2 == MSK_OK && memcmp(s1, s2, sizeof *s1 * (size_t)n) == 0,
               "msk_muscle_read_sigma differs from msk_muscle_read_parameters");
    char tmp[64];
    snprintf(tmp, sizeof tmp, "/tmp/test_excitation.%d.tsv", (int)getpid());
    FILE *f = fopen(tmp, "w");
    if (f) {
        fputs("muscle\tspecific_tension_MPa\tslow_twitch_ratio\nsoleus_l\t0.3\t0.8\n", f);
        fclose(f);
    }
    int st = msk_muscle_read_sigma(tmp, g, s1, NULL, &err);
    int sol = msk_model_muscle(g, "soleus_l"), vas = msk_model_muscle(g, "vas_med_l");
    TEST_CHECK(st == MSK_OK && s1[sol] == 0.3e6 && s1[vas] == MSK_MUSCLE_DEFAULT_SIGMA, "defaults: %g %g", s1[sol],
               s1[vas]);
    f = fopen(tmp, "w");
    if (f) {
        fputs("muscle\tspecific_tension_MPa\tslow_twitch_ratio\nsoleus_l\t-1\t0.8\n", f);
        fclose(f);
    }
    st = msk_muscle_read_sigma(tmp, g, s1, NULL, &err);
    TEST_CHECK(st == MSK_FAIL && strstr(err.message, tmp) && strstr(err.message, ":2: column 'specific_tension_MPa'"),
               "bad table: %s", st ? err.message : "accepted");
    remove(tmp);
    free(s1);
    free(s2);
}

int main(void)
{
    msk_model *g = test_read_generic();
    test_sprint(g);
    test_one_column(g);
    test_sigma(g);
    msk_model_destroy(g);
    return test_finish("test_excitation");
}
