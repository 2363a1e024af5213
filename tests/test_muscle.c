/* test_muscle.c - De Groote 2016 curves, activation and tendon dynamics, and
 * the scaled muscle parameters (msk/muscle.h). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "msk/muscle.h"
#include "test_util.h"

/* Independent transcriptions of the curves (log form of asinh, explicit
 * Gaussian terms), so a slip in muscle.c does not cancel out. */
static double ref_fl(double x)
{
    double t1 = (x - 1.055033428970575) / (0.162384573599574 + 0.063303448465465 * x);
    double t2 = (x - 0.716775413397760) / (-0.029947116970696 + 0.200356847296188 * x);
    double t3 = (x - 1.0) / 0.353553390593274;
    return 0.8150671134243542 * exp(-t1 * t1 / 2) + 0.433004984392647 * exp(-t2 * t2 / 2) + 0.1 * exp(-t3 * t3 / 2);
}
static double ref_fpe(double x)
{
    double off = exp(4.0 * (0.2 - 1.0) / 0.6);
    return (exp(4.0 * (x - 1.0) / 0.6) - off) / (exp(4.0) - off);
}
static double ref_fv(double v)
{
    double u = -8.149 * v - 0.374;
    return -0.3211346127989808 * log(u + sqrt(u * u + 1)) + 0.8825327733249912;
}
static double ref_ft(double l) { return 0.2 * exp(35.0 * (l - 0.995)) - 0.25; }

static double rel(double a, double b) { return fabs(a - b) / fmax(1.0, fmax(fabs(a), fabs(b))); }

static void check_derivative(const char *name, double (*f)(double, double *), double x)
{
    double h = 1e-6, d;
    f(x, &d);
    double fd = (f(x + h, NULL) - f(x - h, NULL)) / (2 * h);
    TEST_CHECK(fabs(d - fd) <= 1e-6 * fmax(1.0, fabs(d)), "%s'(%g) = %.12g, central difference %.12g", name, x, d, fd);
}
static double tendon_kt(double l, double *d) { return msk_muscle_tendon_fl(l, 35.0, d); }

static void test_curves(void)
{
    /* Anchors. */
    TEST_CHECK(fabs(msk_muscle_active_fl(1.0, NULL) - 1.0) < 1e-12, "f_L(1) = %.17g", msk_muscle_active_fl(1.0, NULL));
    TEST_CHECK(fabs(msk_muscle_fv(0.0, NULL) - 1.0) < 1e-12, "f_V(0) = %.17g", msk_muscle_fv(0.0, NULL));
    TEST_CHECK(fabs(msk_muscle_fv(-1.0, NULL)) < 1e-12, "f_V(-1) = %.17g", msk_muscle_fv(-1.0, NULL));
    TEST_CHECK(fabs(msk_muscle_fv(1.0, NULL) - 1.794) < 1e-3, "f_V(1) = %.17g", msk_muscle_fv(1.0, NULL));
    TEST_CHECK(fabs(msk_muscle_passive_fl(0.2, NULL)) < 1e-15, "f_PE(0.2) = %g", msk_muscle_passive_fl(0.2, NULL));
    TEST_CHECK(fabs(msk_muscle_passive_fl(1.6, NULL) - 1.0) < 1e-12, "f_PE(1.6) = %.17g",
               msk_muscle_passive_fl(1.6, NULL));
    /* Tendon: slack length gives the model's offset 0.2 e^0.175 - 0.25. */
    double off = 0.2 * exp(0.175) - 0.25;
    TEST_CHECK(fabs(msk_muscle_tendon_fl(1.0, 35, NULL) - off) < 1e-15 && fabs(off + 0.011749) < 1e-5,
               "f_T(1) = %.17g, offset %.17g", msk_muscle_tendon_fl(1.0, 35, NULL), off);
    TEST_CHECK(fabs(msk_muscle_tendon_fl_inverse(1.0, 35) - (log(6.25) / 35 + 0.995)) < 1e-15,
               "strain at one normalised force %.17g", msk_muscle_tendon_fl_inverse(1.0, 35) - 1);
    TEST_CHECK(isnan(msk_muscle_tendon_fl_inverse(-0.25, 35)), "f_T^-1(-c3) is NaN");

    /* Against the independent transcriptions. */
    for (double x = 0.3; x <= 1.8; x += 0.1) {
        TEST_CHECK(rel(msk_muscle_active_fl(x, NULL), ref_fl(x)) < 1e-14, "f_L(%g)", x);
        TEST_CHECK(rel(msk_muscle_passive_fl(x, NULL), ref_fpe(x)) < 1e-14, "f_PE(%g)", x);
        check_derivative("f_L", msk_muscle_active_fl, x);
        check_derivative("f_PE", msk_muscle_passive_fl, x);
    }
    for (double v = -1.0; v <= 1.0; v += 0.125) {
        TEST_CHECK(rel(msk_muscle_fv(v, NULL), ref_fv(v)) < 1e-14, "f_V(%g)", v);
        check_derivative("f_V", msk_muscle_fv, v);
    }
    for (double l = 0.98; l <= 1.06; l += 0.01) {
        TEST_CHECK(rel(msk_muscle_tendon_fl(l, 35, NULL), ref_ft(l)) < 1e-14, "f_T(%g)", l);
        check_derivative("f_T", tendon_kt, l);
    }

    /* Inverse curves round-trip. */
    for (double f = 0.0; f <= 1.79; f += 0.01) {
        double v = msk_muscle_fv_inverse(f);
        TEST_CHECK(fabs(msk_muscle_fv(v, NULL) - f) < 1e-12, "f_V(f_V^-1(%g)) = %.17g", f, msk_muscle_fv(v, NULL));
        double vg, dg;
        vg = msk_muscle_fv_inverse_guarded(f, &dg);
        TEST_CHECK(vg == v, "guarded inverse differs inside the exact range at %g", f);
        double s;
        msk_muscle_fv(v, &s);
        TEST_CHECK(fabs(dg * s - 1) < 1e-10, "dv/df_V at %g", f);
    }
    for (double v = -1.0; v <= 1.0; v += 0.1)
        TEST_CHECK(fabs(msk_muscle_fv_inverse(msk_muscle_fv(v, NULL)) - v) < 1e-12, "f_V^-1(f_V(%g))", v);
    for (double l = 0.97; l <= 1.08; l += 0.005) {
        double back = msk_muscle_tendon_fl_inverse(msk_muscle_tendon_fl(l, 35, NULL), 35);
        TEST_CHECK(fabs(back - l) < 1e-12, "f_T^-1(f_T(%g)) = %.17g", l, back);
    }
    /* Guarded inverse: continuous at its switch points, finite far out. */
    double vx = MSK_MUSCLE_FV_EXACT;
    for (int side = -1; side <= 1; side += 2) {
        double f0 = msk_muscle_fv(side * vx, NULL), e = 1e-9;
        double a = msk_muscle_fv_inverse_guarded(f0 - e, NULL), b = msk_muscle_fv_inverse_guarded(f0 + e, NULL);
        TEST_CHECK(fabs(a - b) < 1e-6 && fabs(0.5 * (a + b) - side * vx) < 1e-6, "guarded inverse jumps at %g", f0);
    }
    TEST_CHECK(isfinite(msk_muscle_fv_inverse_guarded(1e6, NULL)) && msk_muscle_fv_inverse_guarded(1e6, NULL) > 0,
               "guarded inverse at 1e6");
    TEST_CHECK(isfinite(msk_muscle_fv_inverse_guarded(-1e6, NULL)) && msk_muscle_fv_inverse_guarded(-1e6, NULL) < 0,
               "guarded inverse at -1e6");
}

static void test_activation(void)
{
    for (double a = 0.0; a <= 1.0; a += 0.25)
        TEST_CHECK(msk_muscle_activation_rate(a, a) == 0.0, "da/dt(e = a = %g) = 0", a);
    /* e = 1, a = 0: f = 0.5 tanh(0.1), z = 0.5. */
    double f = 0.5 * tanh(0.1), z = 0.5;
    double want = ((f + 0.5) / (0.015 * z) + (0.5 - f) * z / 0.06) * 1.0;
    TEST_CHECK(rel(msk_muscle_activation_rate(1.0, 0.0), want) < 1e-14, "da/dt(1, 0) = %.17g, expected %.17g",
               msk_muscle_activation_rate(1.0, 0.0), want);
    /* e = 0, a = 1: f = -0.5 tanh(0.1), z = 2. */
    f = -0.5 * tanh(0.1), z = 2.0;
    want = ((f + 0.5) / (0.015 * z) + (0.5 - f) * z / 0.06) * -1.0;
    TEST_CHECK(rel(msk_muscle_activation_rate(0.0, 1.0), want) < 1e-14, "da/dt(0, 1) = %.17g, expected %.17g",
               msk_muscle_activation_rate(0.0, 1.0), want);
    TEST_CHECK(msk_muscle_activation_rate(0.6, 0.2) > 0 && msk_muscle_activation_rate(0.2, 0.6) < 0, "signs");
}

/* dF~/dt against the equilibrium it is derived from: the fibre velocity the
 * force-velocity inversion gives must be the time derivative of the fibre
 * length as F~T and l_mt move with (dF~/dt, v_mt); and the fibre force along
 * the tendon at that velocity must equal F~T. */
static void test_tendon_dynamics(const msk_model *g)
{
    const char *names[] = {"vas_med_l", "soleus_l", "glut_max1_r", "rect_fem_l", "bifemsh_r", "tib_ant_l"};
    test_rng rng = {12345};
    int ntested = 0;
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        int i = msk_model_muscle(g, names[k]);
        TEST_CHECK(i >= 0, "muscle %s", names[k]);
        if (i < 0) continue;
        msk_muscle_params p;
        msk_muscle_params_from_model(g, i, &p);
        TEST_CHECK(p.kT == 35.0 && fabs(p.v_max - 10 * p.l_opt) < 1e-15, "%s: kT %g, v_max %g", names[k], p.kT, p.v_max);
        for (int s = 0; s < 20; s++) {
            double a = test_uniform(&rng, 0.05, 1.0);
            double ft = test_uniform(&rng, 0.05, 1.2);
            double lm_norm = test_uniform(&rng, 0.6, 1.4);
            double lt = p.l_ts * msk_muscle_tendon_fl_inverse(ft, p.kT);
            double h = p.l_opt * sin(p.alpha0), lm = lm_norm * p.l_opt;
            double l_mt = lt + sqrt(lm * lm - h * h);
            double v_mt = test_uniform(&rng, -0.5, 0.5);
            msk_muscle_info info;
            double rate = msk_muscle_tendon_force_rate(&p, a, ft, l_mt, v_mt, &info);
            TEST_CHECK(rate == info.dft_dt && isfinite(rate), "%s: rate", names[k]);
            TEST_CHECK(fabs(info.lm_norm - lm_norm) < 1e-9, "%s: fibre length %.12g, set up %.12g", names[k],
                       info.lm_norm, lm_norm);
            if (info.floored) continue; /* a guard is active: no exact equilibrium */
            ntested++;
            /* Equilibrium at the velocity found. */
            double fv = msk_muscle_fv(info.v_norm, NULL);
            double along = info.cos_alpha * (a * info.f_l * fv + info.f_pe);
            TEST_CHECK(fabs(along - ft) < 1e-10, "%s: fibre force along tendon %.15g, F~T %.15g", names[k], along, ft);
            /* Fibre velocity = d/dt of the fibre length (central difference). */
            double dt = 1e-6;
            double lp = msk_muscle_fiber_length(&p, ft + dt * rate, l_mt + dt * v_mt, NULL, NULL);
            double lmn = msk_muscle_fiber_length(&p, ft - dt * rate, l_mt - dt * v_mt, NULL, NULL);
            double fd = (lp - lmn) / (2 * dt);
            TEST_CHECK(fabs(fd - info.v_m) < 1e-6 * fmax(1e-3, fabs(info.v_m)),
                       "%s: fibre velocity %.12g, d l_M/dt by differences %.12g (a %g F %g v_mt %g)", names[k],
                       info.v_m, fd, a, ft, v_mt);
            /* msk_muscle_fiber_length_d: the same values, and its d/dF~T against
               central differences. */
            double lmd, dlm, cad, dca, cp, cm, lnp, lnm, e = 1e-6;
            msk_muscle_fiber_length_d(&p, ft, l_mt, &lmd, &dlm, &cad, &dca);
            TEST_CHECK(lmd == info.lm_norm && cad == info.cos_alpha, "%s: fibre_length_d values", names[k]);
            msk_muscle_fiber_length(&p, ft + e, l_mt, &cp, &lnp);
            msk_muscle_fiber_length(&p, ft - e, l_mt, &cm, &lnm);
            TEST_CHECK(fabs((lnp - lnm) / (2 * e) - dlm) <= 1e-6 * fmax(1.0, fabs(dlm)),
                       "%s: d l~M/dF~T %.12g, by differences %.12g", names[k], dlm, (lnp - lnm) / (2 * e));
            TEST_CHECK(fabs((cp - cm) / (2 * e) - dca) <= 1e-6 * fmax(1.0, fabs(dca)),
                       "%s: d cos(alpha)/dF~T %.12g, by differences %.12g", names[k], dca, (cp - cm) / (2 * e));
            /* Tendon velocity = l_ts d(l~T)/dt. */
            double ltp = msk_muscle_tendon_fl_inverse(ft + dt * rate, p.kT);
            double ltm = msk_muscle_tendon_fl_inverse(ft - dt * rate, p.kT);
            TEST_CHECK(fabs(p.l_ts * (ltp - ltm) / (2 * dt) - info.v_t) < 1e-6 * fmax(1e-3, fabs(info.v_t)),
                       "%s: tendon velocity", names[k]);
        }
        /* Static equilibrium: no motion at v_mt = 0. */
        for (int s = 0; s < 10; s++) {
            double a = test_uniform(&rng, 0.05, 1.0);
            double lm_norm = test_uniform(&rng, 0.7, 1.3), lt = p.l_ts * 1.02;
            double h = p.l_opt * sin(p.alpha0), lm = lm_norm * p.l_opt;
            double l_mt = lt + sqrt(lm * lm - h * h);
            int clamped = 1;
            double ft = msk_muscle_static_equilibrium(&p, a, l_mt, &clamped);
            msk_muscle_info info;
            double rate = msk_muscle_tendon_force_rate(&p, a, ft, l_mt, 0.0, &info);
            TEST_CHECK(!clamped && fabs(rate) < 1e-9 && fabs(info.v_norm) < 1e-12,
                       "%s: equilibrium F~T %.15g: rate %g, v~ %g, clamped %d", names[k], ft, rate, info.v_norm,
                       clamped);
        }
    }
    TEST_CHECK(ntested >= 40, "only %d unguarded random states", ntested);
    /* Guards: no activity, slack tendon, extreme states stay finite. */
    int i = msk_model_muscle(g, "soleus_l");
    msk_muscle_params p;
    msk_muscle_params_from_model(g, i, &p);
    double states[][4] = {{0.0, 0.5, 0.3, 0.0}, {1e-6, 3.0, 0.3, 1.0}, {0.5, -0.2499, 0.3, -1.0},
                          {0.5, -0.3, 0.1, 0.0}, {1.0, 5.0, 0.0, 5.0}};
    for (size_t s = 0; s < sizeof states / sizeof states[0]; s++) {
        msk_muscle_info info;
        double r = msk_muscle_tendon_force_rate(&p, states[s][0], states[s][1], states[s][2], states[s][3], &info);
        TEST_CHECK(isfinite(r) && info.floored, "guarded state %zu: rate %g, floored %d", s, r, info.floored);
    }
}

static void test_scaling(const msk_model *g, const double *sigma)
{
    for (int i = 0; i < g->nmuscle; i++) {
        msk_muscle_params p, s;
        msk_muscle_params_from_model(g, i, &p);
        double vol, mass;
        msk_muscle_scale_params(&p, 1.0, 1.0, 1.0, sigma[i], &s, &vol, &mass);
        TEST_CHECK(rel(s.f_iso, p.f_iso) < 1e-14 && s.l_opt == p.l_opt && s.l_ts == p.l_ts && s.v_max == p.v_max &&
                       s.alpha0 == p.alpha0 && s.kT == p.kT,
                   "%s: scale 1 changes the parameters (F_iso %.17g -> %.17g)", MSK_NAME(g, g->muscles[i].name),
                   p.f_iso, s.f_iso);
        TEST_CHECK(rel(vol, p.f_iso * p.l_opt / sigma[i]) < 1e-15 && rel(mass, 1059.7 * vol) < 1e-15, "volume, mass");
        /* lambda 1.1, k_mass 1.3, c_m 1.2: F' = k c_m F / lambda. */
        msk_muscle_scale_params(&p, 1.1, 1.3, 1.2, sigma[i], &s, &vol, &mass);
        TEST_CHECK(rel(s.f_iso, 1.3 * 1.2 * p.f_iso / 1.1) < 1e-13 && rel(s.l_opt, 1.1 * p.l_opt) < 1e-15 &&
                       rel(s.l_ts, 1.1 * p.l_ts) < 1e-15 && rel(s.v_max, 10 * s.l_opt) < 1e-14 &&
                       rel(vol, 1.3 * 1.2 * p.f_iso * p.l_opt / sigma[i]) < 1e-14,
                   "%s: scaled parameters", MSK_NAME(g, g->muscles[i].name));
    }
}

static void test_read_parameters(const msk_model *g, double *sigma)
{
    char path[4096];
    msk_error err;
    test_shared_path(path, sizeof path, "reference/muscle_parameters.tsv");
    double *slow = calloc((size_t)g->nmuscle, sizeof *slow);
    int st = msk_muscle_read_parameters(path, g, sigma, slow, NULL, &err);
    TEST_CHECK(st == MSK_OK, "%s", err.message);
    if (st) exit(test_finish("test_muscle"));
    int i = msk_model_muscle(g, "glut_med1_r"), j = msk_model_muscle(g, "soleus_l");
    TEST_CHECK(sigma[i] == 0.74455e6 && slow[i] == 0.55, "glut_med1_r: %g %g", sigma[i], slow[i]);
    TEST_CHECK(sigma[j] > 0 && slow[j] > 0.5, "soleus_l: %g %g", sigma[j], slow[j]);

    /* Broken copies: a muscle missing, a duplicate, a bad number. */
    FILE *in = fopen(path, "r");
    char *text = NULL;
    size_t n = 0;
    if (in) {
        fseek(in, 0, SEEK_END);
        n = (size_t)ftell(in);
        rewind(in);
        text = malloc(n + 1);
        n = fread(text, 1, n, in);
        text[n] = 0;
        fclose(in);
    }
    TEST_CHECK(text != NULL, "read %s", path);
    if (!text) return;
    char tmp[64];
    snprintf(tmp, sizeof tmp, "/tmp/test_muscle.%d.tsv", (int)getpid());
    const char *cut = strstr(text, "soleus_l\t");
    const char *eol = cut ? strchr(cut, '\n') : NULL;
    struct { const char *what, *expect; } cases[] = {{"missing", "no row for muscle 'soleus_l'"},
                                                      {"duplicate", "listed twice"},
                                                      {"negative", "is not positive"}};
    for (int c = 0; c < 3; c++) {
        FILE *f = fopen(tmp, "w");
        if (!f || !cut || !eol) break;
        if (c == 0) {
            fwrite(text, 1, (size_t)(cut - text), f);
            fputs(eol + 1, f);
        } else if (c == 1) {
            fputs(text, f);
            fwrite(cut, 1, (size_t)(eol - cut + 1), f);
        } else {
            fwrite(text, 1, (size_t)(cut - text), f);
            fputs("soleus_l\t-0.6\t0.8\n", f);
            fputs(eol + 1, f);
        }
        fclose(f);
        double *s2 = calloc((size_t)g->nmuscle, sizeof *s2);
        st = msk_muscle_read_parameters(tmp, g, s2, NULL, NULL, &err);
        TEST_CHECK(st == MSK_FAIL && strstr(err.message, cases[c].expect) && strstr(err.message, tmp),
                   "%s row: %s", cases[c].what, st ? err.message : "accepted");
        free(s2);
    }
    remove(tmp);
    free(text);
    free(slow);
}

int main(void)
{
    msk_model *g = test_read_generic();
    test_curves();
    test_activation();
    test_tendon_dynamics(g);
    double *sigma = calloc((size_t)g->nmuscle, sizeof *sigma);
    test_read_parameters(g, sigma);
    test_scaling(g, sigma);
    free(sigma);
    msk_model_destroy(g);
    return test_finish("test_muscle");
}
