/* test_dynamics.c - the dynamic audit's integrator (validator/dynamics.h):
 * determinism, convergence to the static equilibrium at a constant pose,
 * activation time constants against an independent RK4 integration, and,
 * when a training has written networks, the audit on vas_med_l. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dynamics.h"
#include "msk/motion.h"
#include "msk/muscle.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

typedef struct test_excitation {
    int mode;                 /* 0: constant value, 1: sprint columns        */
    double value;
    const msk_motion *sprint;
    const int *column;        /* per model muscle                            */
    double scale, t0;
} test_excitation;

static double excite(void *user, int muscle, double t)
{
    const test_excitation *x = user;
    if (x->mode == 0) return x->value;
    return msk_motion_eval(x->sprint, x->column[muscle], x->sprint->time[0] + (t - x->t0) * x->scale, NULL, NULL);
}

/* da/dt transcribed again (De Groote 2016, b = 0.1). */
static double ref_rate(double e, double a)
{
    double f = 0.5 * tanh(0.1 * (e - a)), z = 0.5 + 1.5 * a;
    return ((f + 0.5) / (0.015 * z) + (0.5 - f) * z / 0.060) * (e - a);
}

/* a(t) by classical RK4 with step h from a0 under constant e. */
static double rk4(double a0, double e, double t, double h)
{
    double a = a0;
    int n = (int)llround(t / h);
    for (int i = 0; i < n; i++) {
        double k1 = ref_rate(e, a), k2 = ref_rate(e, a + 0.5 * h * k1), k3 = ref_rate(e, a + 0.5 * h * k2),
               k4 = ref_rate(e, a + h * k3);
        a += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return a;
}

/* First time the trace of muscle j crosses level (linear interpolation). */
static double crossing(const dynamics_trace *tr, int j, double level, int rising)
{
    for (int k = 1; k < tr->nsample; k++) {
        double a0 = tr->a[(size_t)(k - 1) * tr->nmuscle + j], a1 = tr->a[(size_t)k * tr->nmuscle + j];
        if (rising ? (a0 < level && a1 >= level) : (a0 > level && a1 <= level))
            return tr->time[k - 1] + (level - a0) / (a1 - a0) * (tr->time[k] - tr->time[k - 1]);
    }
    return NAN;
}

static dynamics_problem base_problem(const msk_model *g, const int *muscles, const msk_muscle_params *params,
                                     test_excitation *ex)
{
    dynamics_problem p;
    memset(&p, 0, sizeof p);
    p.model = g;
    p.nmuscle = 2;
    p.muscles = muscles;
    p.params = params;
    p.excitation = excite;
    p.excitation_user = ex;
    return p;
}

int main(void)
{
    msk_model *g = test_read_generic();
    msk_error err;
    const char *names[2] = {"vas_med_l", "soleus_l"};
    int muscles[2];
    msk_muscle_params params[2];
    for (int i = 0; i < 2; i++) {
        muscles[i] = msk_model_muscle(g, names[i]);
        if (muscles[i] < 0) {
            fprintf(stderr, "FAIL: no muscle %s\n", names[i]);
            return 1;
        }
        msk_muscle_params_from_model(g, muscles[i], &params[i]);
    }
    char walk_path[4096], sprint_path[4096], tsv_path[4096];
    test_shared_path(walk_path, sizeof walk_path, "motions/IK_average_walking_HGC_mtp.mot");
    test_shared_path(sprint_path, sizeof sprint_path, "motions/IK_average_sprinting_HGC_mtp.mot");
    test_shared_path(tsv_path, sizeof tsv_path, "reference/muscle_parameters.tsv");
    msk_motion *walk = msk_motion_read(walk_path, g, &err);
    msk_motion *sprint = walk ? msk_motion_read(sprint_path, g, &err) : NULL;
    if (!walk || !sprint) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        return 1;
    }
    int *column = calloc((size_t)g->nmuscle, sizeof *column);
    for (int i = 0; i < 2; i++) {
        char col[256];
        snprintf(col, sizeof col, "%s/activation", names[i]);
        column[muscles[i]] = msk_motion_column(sprint, col);
        TEST_CHECK(column[muscles[i]] >= 0, "column %s", col);
    }
    int coords[3] = {msk_model_coordinate(g, "hip_flexion_l"), msk_model_coordinate(g, "knee_angle_l"),
                     msk_model_coordinate(g, "ankle_angle_l")};

    /* (a) Reference geometry along the walking motion, twice: identical. */
    {
        test_excitation ex = {1, 0, sprint, column, msk_motion_duration(sprint) / msk_motion_duration(walk),
                              walk->time[0]};
        dynamics_problem p = base_problem(g, muscles, params, &ex);
        p.motion = walk;
        p.t0 = walk->time[0];
        p.t1 = walk->time[walk->nrow - 1];
        p.nsample = 101;
        p.ncoord = 3;
        p.coords = coords;
        dynamics_trace t1, t2;
        int s1 = dynamics_integrate(&p, &t1, &err);
        TEST_CHECK(s1 == MSK_OK, "walking, reference: %s", s1 ? err.message : "");
        int s2 = dynamics_integrate(&p, &t2, &err);
        TEST_CHECK(s2 == MSK_OK, "walking, reference again: %s", s2 ? err.message : "");
        if (!s1 && !s2) {
            size_t n = (size_t)t1.nsample * 2;
            TEST_CHECK(memcmp(t1.ft, t2.ft, n * sizeof *t1.ft) == 0 && memcmp(t1.a, t2.a, n * sizeof *t1.a) == 0 &&
                           memcmp(t1.moment, t2.moment, (size_t)t1.nsample * 3 * sizeof *t1.moment) == 0 &&
                           t1.stats.steps == t2.stats.steps,
                       "two runs differ");
            double fmax_ = 0;
            int sane = 1;
            for (size_t k = 0; k < n; k++) {
                sane &= isfinite(t1.ft[k]) && t1.ft[k] > -0.25 && t1.ft[k] < 5 && t1.a[k] >= 0 && t1.a[k] <= 1;
                fmax_ = fmax(fmax_, t1.force[k]);
            }
            TEST_CHECK(sane && fmax_ > 10, "walking traces implausible (largest force %g N)", fmax_);
            /* The knee moment carries vas_med_l's extension moment (positive
               knee_angle is extension in this model: r > 0 for the vasti). */
            double knee = 0;
            for (int k = 0; k < t1.nsample; k++) knee = fmax(knee, t1.moment[(size_t)k * 3 + 1]);
            TEST_CHECK(knee > 0, "knee moment of vas_med_l never positive");
            double peak[2] = {0, 0};
            for (int k = 0; k < t1.nsample; k++)
                for (int j = 0; j < 2; j++) peak[j] = fmax(peak[j], t1.force[(size_t)k * 2 + j]);
            printf("walking, reference geometry: %ld steps, %ld rhs, %ld jacobians, %.3f s; peak vas_med_l %.1f N, "
                   "soleus_l %.1f N\n",
                   t1.stats.steps, t1.stats.rhs, t1.stats.jac, t1.stats.seconds, peak[0], peak[1]);
        }
        dynamics_trace_free(&t1);
        dynamics_trace_free(&t2);
    }

    /* (b) Constant pose and excitation: F~T converges to the static
       equilibrium from a state far from it. */
    {
        double *q = calloc((size_t)g->ncoord, sizeof *q);
        for (int pose = 0; pose < 2; pose++) {
            for (int k = 0; k < g->ncoord; k++) q[k] = g->coords[k].default_value;
            if (pose == 1) {
                q[coords[1]] = -60 * TEST_PI / 180; /* knee flexed */
                q[coords[2]] = 10 * TEST_PI / 180;
            }
            test_excitation ex = {0, 0.5, NULL, NULL, 0, 0};
            dynamics_problem p = base_problem(g, muscles, params, &ex);
            p.q_const = q;
            double a0[2] = {0.05, 0.05}, ft0[2] = {0.02, 0.9};
            p.a0 = a0;
            p.ft0 = ft0;
            p.t0 = 0;
            p.t1 = 1.0;
            p.nsample = 11;
            dynamics_trace t;
            int s = dynamics_integrate(&p, &t, &err);
            TEST_CHECK(s == MSK_OK, "constant pose: %s", s ? err.message : "");
            if (s) continue;
            for (int j = 0; j < 2; j++) {
                size_t last = (size_t)(t.nsample - 1) * 2 + j;
                double l = t.l_mt[last];
                int clamped;
                double eq = msk_muscle_static_equilibrium(&params[j], 0.5, l, &clamped);
                TEST_CHECK(!clamped && fabs(t.a[last] - 0.5) < 1e-6 && fabs(t.ft[last] - eq) < 1e-5 &&
                               t.v_mt[last] == 0.0,
                           "pose %d, %s: a %.9g, F~T %.9g, static equilibrium %.9g", pose, names[j], t.a[last],
                           t.ft[last], eq);
                printf("pose %d, %s: F~T(1 s) = %.8f, static equilibrium %.8f\n", pose, names[j], t.ft[last], eq);
            }
            dynamics_trace_free(&t);
        }
        free(q);
    }

    /* (c) Activation: step up (0.05 -> 1) and down (1 -> 0.05) against RK4,
       63 % times. */
    for (int dir = 0; dir < 2; dir++) {
        double from = dir == 0 ? 0.05 : 1.0, to = dir == 0 ? 1.0 : 0.05;
        test_excitation ex = {0, to, NULL, NULL, 0, 0};
        dynamics_problem p = base_problem(g, muscles, params, &ex);
        double a0[2] = {from, from};
        p.a0 = a0;
        p.t0 = 0;
        p.t1 = 0.2;
        p.nsample = 401;
        dynamics_trace t;
        int s = dynamics_integrate(&p, &t, &err);
        TEST_CHECK(s == MSK_OK, "step: %s", s ? err.message : "");
        if (s) continue;
        double worst = 0;
        for (int k = 0; k < t.nsample; k += 10)
            worst = fmax(worst, fabs(t.a[(size_t)k * 2] - rk4(from, to, t.time[k], 1e-5)));
        TEST_CHECK(worst < 1e-5, "activation differs from RK4 by %g", worst);
        TEST_CHECK(memcmp(&t.a[0], &t.a[1], sizeof t.a[0]) == 0 && t.a[(size_t)200 * 2] == t.a[(size_t)200 * 2 + 1],
                   "activation depends on the muscle");
        double level = from + 0.632 * (to - from);
        double t63 = crossing(&t, 0, level, dir == 0);
        if (dir == 0)
            TEST_CHECK(t63 >= 0.015 && t63 <= 0.030, "63 %% rise after %.4g s, expected 15-30 ms", t63);
        else
            TEST_CHECK(t63 >= 0.015 && t63 <= 0.060, "63 %% fall after %.4g s, expected 15-60 ms", t63);
        printf("step %s: 63%% after %.2f ms (RK4 max difference %.2g)\n", dir == 0 ? "0.05 -> 1" : "1 -> 0.05",
               1e3 * t63, worst);
        dynamics_trace_free(&t);
    }

    /* (d) The audit on vas_med_l with the networks of the running training. */
    {
        const char *dir = getenv("MSK_WEIGHTS_DIR");
        if (!dir || !*dir) dir = MSK_WEIGHTS_DEFAULT;
        char probe[4200];
        snprintf(probe, sizeof probe, "%s/vas_med_l.h5", dir);
        TEST_CHECK(access(probe, R_OK) == 0, "(d): no %s (the committed networks)", probe);
        if (access(probe, R_OK) == 0) {
            dynamics_config c;
            dynamics_config_default(&c);
            c.nmodel = 1;
            c.nmotion = 2;
            c.nsample = 101;
            const char *only[2] = {"vas_med_l", "soleus_l"};
            c.nonly = 2;
            c.only = only;
            const char *motions[2] = {walk_path, sprint_path};
            dynamics_result r;
            int s = dynamics_kinematic_config(g, dir, motions, tsv_path, 7, &c, &r, &err);
            TEST_CHECK(s == MSK_OK, "dynamics_kinematic: %s", s ? err.message : "");
            if (!s) {
                int j = dynamics_compared_index(&r, muscles[0]);
                TEST_CHECK(j >= 0, "vas_med_l not compared: %s", r.muscles[muscles[0]].reason);
                const dynamics_case *cs = dynamics_get_case(&r, 0, 0);
                if (j >= 0 && cs) {
                    TEST_CHECK(isfinite(cs->force[j].rms) && isfinite(cs->force[j].max) &&
                                   cs->force[j].max >= cs->force[j].rms && fabs(cs->lambda_net[j] - 1) < 1e-12,
                               "vas_med_l statistics");
                    /* Activation does not depend on the geometry. */
                    double da = 0;
                    for (int k = 0; k < cs->ref.nsample; k++)
                        da = fmax(da, fabs(cs->ref.a[(size_t)k * r.ncompared + j] - cs->net.a[(size_t)k * r.ncompared + j]));
                    TEST_CHECK(da < 1e-4, "activation differs between the runs by %g", da);
                    /* Stated tolerances of the network against the reference
                       geometry: RMS tendon force within 1% of F_iso (the
                       validator's worst muscle, iliacus_l, is at 1.6%), every
                       joint moment within 2 N m RMS. */
                    TEST_CHECK(cs->force_rel[j].rms < 0.01, "vas_med_l: tendon force RMS difference %.3f %% of F_iso",
                               100 * cs->force_rel[j].rms);
                    for (int q = 0; q < r.ncoord; q++)
                        TEST_CHECK(cs->moment[q].rms < 2.0, "%s: moment RMS difference %.3f N m",
                                   MSK_NAME(g, g->coords[r.coords[q]].name), cs->moment[q].rms);
                    printf("(d) generic model, walking, vas_med_l: tendon force difference RMS %.3f N, max %.3f N "
                           "(%.3f %% / %.3f %% of F_iso %.0f N); activation difference %.2g\n",
                           cs->force[j].rms, cs->force[j].max, 100 * cs->force_rel[j].rms, 100 * cs->force_rel[j].max,
                           cs->f_iso[j], da);
                    for (int q = 0; q < r.ncoord; q++)
                        printf("    %s moment difference RMS %.3f N m, max %.3f N m\n",
                               MSK_NAME(g, g->coords[r.coords[q]].name), cs->moment[q].rms, cs->moment[q].max);
                }
                /* JSON and plots go through. */
                char tmp[128];
                snprintf(tmp, sizeof tmp, "/tmp/test_dynamics.%d", (int)getpid());
                mkdir(tmp, 0700);
                char json[256];
                snprintf(json, sizeof json, "%s/dynamics.json", tmp);
                FILE *f = fopen(json, "w");
                TEST_CHECK(f && dynamics_write_json(&r, f) == MSK_OK, "JSON");
                if (f) fclose(f);
                figure_list list = {0};
                int ps = dynamics_plots(&r, tmp, &list, &err);
                TEST_CHECK(ps == MSK_OK && list.n >= 4, "plots: %s (%d)", ps ? err.message : "", list.n);
                if (getenv("MSK_KEEP_OUTPUT")) {
                    printf("    output kept in %s\n", tmp);
                } else {
                    for (int k = 0; k < list.n; k++) {
                        char pth[512];
                        snprintf(pth, sizeof pth, "%s/%s", tmp, list.items[k].file);
                        remove(pth);
                    }
                    remove(json);
                    rmdir(tmp);
                }
                dynamics_free(&r);
            }
        }
    }

    /* The full audit (4 models x 2 motions x every muscle with a network)
       when MSK_DYNAMICS_FULL names an output directory: timing, JSON and
       plots for inspection; not part of the default test. */
    const char *full = getenv("MSK_DYNAMICS_FULL");
    if (full && *full) {
        const char *dir = getenv("MSK_WEIGHTS_DIR");
        if (!dir || !*dir) dir = MSK_WEIGHTS_DEFAULT;
        const char *motions[2] = {walk_path, sprint_path};
        dynamics_result r;
        mkdir(full, 0755);
        int s = dynamics_kinematic(g, dir, motions, tsv_path, 1, &r, &err);
        TEST_CHECK(s == MSK_OK, "full audit: %s", s ? err.message : "");
        if (!s) {
            char json[4200];
            snprintf(json, sizeof json, "%s/dynamics.json", full);
            FILE *f = fopen(json, "w");
            TEST_CHECK(f && dynamics_write_json(&r, f) == MSK_OK, "JSON %s", json);
            if (f) fclose(f);
            figure_list list = {0};
            int ps = dynamics_plots(&r, full, &list, &err);
            TEST_CHECK(ps == MSK_OK, "plots: %s", ps ? err.message : "");
            double worst = 0;
            int wj = -1;
            for (int j = 0; j < r.ncompared; j++)
                for (int c = 0; c < r.nmodel * DYNAMICS_NMOTION; c++)
                    if (r.cases[c].force_rel && r.cases[c].force_rel[j].max > worst) {
                        worst = r.cases[c].force_rel[j].max;
                        wj = j;
                    }
            printf("full audit: %d muscles compared, %d coordinates, %d figures, %.2f s wall; worst tendon-force "
                   "difference %.2f %% of F_iso (%s)\n",
                   r.ncompared, r.ncoord, list.n, r.seconds, 100 * worst,
                   wj >= 0 ? MSK_NAME(g, g->muscles[r.compared[wj]].name) : "-");
            for (int c = 0; c < r.nmodel * DYNAMICS_NMOTION; c++) {
                const dynamics_case *cs = &r.cases[c];
                printf("  %-13s %-9s reference %5ld steps %6ld rhs %.3f s | network %5ld steps %6ld rhs %.3f s\n",
                       r.model_names[cs->model], cs->motion ? "sprinting" : "walking", cs->ref.stats.steps,
                       cs->ref.stats.rhs, cs->ref.stats.seconds, cs->net.stats.steps, cs->net.stats.rhs,
                       cs->net.stats.seconds);
            }
            for (int j = 0; j < r.ncompared; j++)
                for (int c = 0; c < r.nmodel * DYNAMICS_NMOTION; c++)
                    if (r.cases[c].ref.guarded[j] || r.cases[c].net.guarded[j])
                        printf("  guards active: %s, %s %s: %d reference / %d network samples\n",
                               MSK_NAME(g, g->muscles[r.compared[j]].name), r.model_names[r.cases[c].model],
                               r.cases[c].motion ? "sprinting" : "walking", r.cases[c].ref.guarded[j],
                               r.cases[c].net.guarded[j]);
            dynamics_free(&r);
        }
    }

    free(column);
    msk_motion_destroy(walk);
    msk_motion_destroy(sprint);
    msk_model_destroy(g);
    return test_finish("test_dynamics");
}
