/* osim_compare - compares the numbers a scaled .osim carries with a reference
 * (e.g. OpenSim's ScaleTool output), element by element: masses, mass
 * centres, inertias, offset-frame translations, path-point locations,
 * MultiplierFunction scales, optimal fiber and tendon slack lengths. Pass when
 * |a - b| <= tol * max(|a|, |b|) + 1e-15 for every number (spec 3b).
 * Usage: osim_compare ACTUAL.osim REFERENCE.osim TOL */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/model.h"
#include "msk/osim.h"

typedef struct tally { const char *what; long count; double worst; long bad; } tally;

static double tol;

static void compare_numbers(tally *t, const double *a, const double *b, int n, const char *where)
{
    for (int i = 0; i < n; i++) {
        double d = fabs(a[i] - b[i]);
        double rel = d / (fmax(fabs(a[i]), fabs(b[i])) + 1e-300);
        t->count++;
        if (d > tol * fmax(fabs(a[i]), fabs(b[i])) + 1e-15) {
            if (t->bad++ < 10)
                fprintf(stderr, "FAIL %s %s[%d]: %.17g vs %.17g\n", t->what, where, i, a[i], b[i]);
        }
        if (d > 1e-15 && rel > t->worst) t->worst = rel;
    }
}

static int structure_matches(const msk_model *a, const msk_model *b)
{
    if (a->nbody != b->nbody || a->njoint != b->njoint || a->npoint != b->npoint ||
        a->nmuscle != b->nmuscle || a->nfunction != b->nfunction || a->nmarker != b->nmarker) {
        fprintf(stderr, "FAIL: different structure (bodies %d/%d, joints %d/%d, points %d/%d, "
                "muscles %d/%d, functions %d/%d)\n", a->nbody, b->nbody, a->njoint, b->njoint,
                a->npoint, b->npoint, a->nmuscle, b->nmuscle, a->nfunction, b->nfunction);
        return 0;
    }
    for (int i = 0; i < a->nbody; i++)
        if (strcmp(MSK_NAME(a, a->bodies[i].name), MSK_NAME(b, b->bodies[i].name))) return 0;
    for (int i = 0; i < a->nmuscle; i++)
        if (strcmp(MSK_NAME(a, a->muscles[i].name), MSK_NAME(b, b->muscles[i].name))) return 0;
    return 1;
}

static void compare_functions(const msk_model *a, const msk_model *b, tally *t, long *flag_mismatch)
{
    for (int i = 0; i < a->nfunction; i++) {
        const msk_function *fa = &a->functions[i], *fb = &b->functions[i];
        if (fa->has_multiplier != fb->has_multiplier || fa->type != fb->type) {
            if ((*flag_mismatch)++ < 10)
                fprintf(stderr, "FAIL function %d: MultiplierFunction %d vs %d\n", i,
                        fa->has_multiplier, fb->has_multiplier);
            continue;
        }
        if (fa->has_multiplier) compare_numbers(t, &fa->scale, &fb->scale, 1, "function");
    }
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: osim_compare ACTUAL.osim REFERENCE.osim TOL\n");
        return 2;
    }
    tol = strtod(argv[3], NULL);
    msk_error err;
    msk_model *a = msk_osim_read(argv[1], &err);
    if (!a) { fprintf(stderr, "FAIL: %s\n", err.message); return 1; }
    msk_model *b = msk_osim_read(argv[2], &err);
    if (!b) { fprintf(stderr, "FAIL: %s\n", err.message); msk_model_destroy(a); return 1; }
    if (!structure_matches(a, b)) return 1;

    tally mass = {"mass", 0, 0, 0}, com = {"mass_center", 0, 0, 0}, inertia = {"inertia", 0, 0, 0},
          offset = {"offset translation", 0, 0, 0},
          loc = {"path point location", 0, 0, 0}, scale = {"MultiplierFunction scale", 0, 0, 0},
          lopt = {"optimal_fiber_length", 0, 0, 0}, lts = {"tendon_slack_length", 0, 0, 0},
          marker = {"marker", 0, 0, 0};
    for (int i = 1; i < a->nbody; i++) {
        const char *n = MSK_NAME(a, a->bodies[i].name);
        compare_numbers(&mass, &a->bodies[i].mass, &b->bodies[i].mass, 1, n);
        compare_numbers(&com, a->bodies[i].com, b->bodies[i].com, 3, n);
        compare_numbers(&inertia, a->bodies[i].inertia, b->bodies[i].inertia, 6, n);
    }
    for (int j = 0; j < a->njoint; j++) {
        const char *n = MSK_NAME(a, a->joints[j].name);
        compare_numbers(&offset, a->joints[j].parent_pos, b->joints[j].parent_pos, 3, n);
        compare_numbers(&offset, a->joints[j].child_pos, b->joints[j].child_pos, 3, n);
    }
    for (int p = 0; p < a->npoint; p++)
        if (a->points[p].type != MSK_POINT_MOVING)
            compare_numbers(&loc, a->points[p].loc, b->points[p].loc, 3, MSK_NAME(a, a->points[p].name));
    for (int k = 0; k < a->nmarker; k++)
        compare_numbers(&marker, a->markers[k].loc, b->markers[k].loc, 3, MSK_NAME(a, a->markers[k].name));
    long flag_mismatch = 0;
    compare_functions(a, b, &scale, &flag_mismatch);
    for (int i = 0; i < a->nmuscle; i++) {
        const char *n = MSK_NAME(a, a->muscles[i].name);
        compare_numbers(&lopt, &a->muscles[i].l_opt, &b->muscles[i].l_opt, 1, n);
        compare_numbers(&lts, &a->muscles[i].l_ts, &b->muscles[i].l_ts, 1, n);
    }
    tally *all[] = {&mass, &com, &inertia, &offset, &loc, &scale, &lopt, &lts, &marker};
    long bad = flag_mismatch;
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) {
        printf("%-26s %6ld numbers, max relative difference %.3g%s\n", all[i]->what, all[i]->count,
               all[i]->worst, all[i]->bad ? "  FAIL" : "");
        bad += all[i]->bad;
    }
    msk_model_destroy(a);
    msk_model_destroy(b);
    if (bad) { fprintf(stderr, "FAIL: %ld numbers differ by more than %g relative\n", bad, tol); return 1; }
    printf("all numbers within %g relative\n", tol);
    return 0;
}
