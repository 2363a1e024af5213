/* test_muscle_point - one muscle of the predictive simulations
 * (msk_muscle_point, spec 3.3 and 4):
 *  - every derivative (5 outputs x 8 inputs) against central differences on
 *    random states: shortening and lengthening, low and high activation;
 *  - states built backwards from the fibre (lMn, vMn, a -> fT, l_mt, v_mt)
 *    have a zero equilibrium residual;
 *  - a uniformly scaled body (lambda = s, k_mass = s^3) has F_iso' = s^2 F_iso;
 *  - the metabolic model's branches: the smooth 1 W/kg floor at low
 *    activation, no negative work and no net negative heat when lengthening;
 *  - each term against the formula written out here independently. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "msk/muscles.h"
#include "test_util.h"

/* soleus-like parameters (F_iso, l_opt, l_ts, pennation), 0.6 MPa, 80 % slow twitch */
static const msk_muscle_point_params soleus = {3549.0, 0.05, 0.25, 0.4363323, 0.6e6, 0.8,
                                               3549.0 * 0.05 / 0.6e6};

static void random_inputs(test_rng *r, double *in)
{
    in[MSK_MP_ACTIVATION] = test_uniform(r, 0.05, 1.0);
    in[MSK_MP_TENDON_FORCE] = test_uniform(r, 0.05, 1.5);
    in[MSK_MP_TENDON_FORCE_RATE] = test_uniform(r, -20, 20);
    in[MSK_MP_VOLUME] = test_uniform(r, 1.0, 1.2);
    in[MSK_MP_LAMBDA] = test_uniform(r, 0.85, 1.15);
    in[MSK_MP_LENGTH] = in[MSK_MP_LAMBDA] * test_uniform(r, 0.27, 0.33);
    in[MSK_MP_VELOCITY] = test_uniform(r, -0.6, 0.6);
    in[MSK_MP_KMASS] = test_uniform(r, 0.7, 1.2);
}

/* Central differences at relative steps 1e-3 .. 1e-6, the closest to the
 * derivative (truncation error wins at large steps, round-off at small);
 * error |J - FD| / max(|J|, |FD|, 1e-2): the rate is a difference of terms of
 * up to ~100 W (and 0 where the negative heat is cut), so differences of
 * derivatives below 1e-8 W per unit are round-off. */
static void derivatives(void)
{
    test_rng r = {5};
    double worst = 0;
    int wo = 0, wi = 0;
    for (int n = 0; n < 200; n++) {
        double in[MSK_MUSCLE_POINT_NIN], out[MSK_MUSCLE_POINT_NOUT], jac[MSK_MUSCLE_POINT_NOUT * MSK_MUSCLE_POINT_NIN];
        random_inputs(&r, in);
        msk_muscle_point(&soleus, in, out, jac, NULL);
        for (int i = 0; i < MSK_MUSCLE_POINT_NIN; i++) {
            double best[MSK_MUSCLE_POINT_NOUT], x0 = in[i];
            for (int o = 0; o < MSK_MUSCLE_POINT_NOUT; o++) best[o] = INFINITY;
            for (double step = 1e-3; step > 1e-7; step /= 10) {
                double h = step * fmax(1.0, fabs(x0)), op[MSK_MUSCLE_POINT_NOUT], om[MSK_MUSCLE_POINT_NOUT];
                in[i] = x0 + h;
                msk_muscle_point(&soleus, in, op, NULL, NULL);
                in[i] = x0 - h;
                msk_muscle_point(&soleus, in, om, NULL, NULL);
                in[i] = x0;
                for (int o = 0; o < MSK_MUSCLE_POINT_NOUT; o++) {
                    double fd = (op[o] - om[o]) / (2 * h), J = jac[o * MSK_MUSCLE_POINT_NIN + i];
                    best[o] = fmin(best[o], fabs(J - fd) / fmax(fmax(fabs(J), fabs(fd)), 1e-2));
                }
            }
            for (int o = 0; o < MSK_MUSCLE_POINT_NOUT; o++) {
                if (best[o] > worst) { worst = best[o]; wo = o; wi = i; }
            }
        }
    }
    printf("derivatives of 5 outputs x 8 inputs, 200 states: worst relative error %.2e (output %d, input %d)\n",
           worst, wo, wi);
    CHECK(worst < 1e-6);
}

/* lMn, vMn, a -> fT (equilibrium), then l_mt and v_mt that put the fibre
 * there: the residual must vanish. */
static void equilibrium(void)
{
    test_rng r = {6};
    double worst = 0;
    for (int n = 0; n < 100; n++) {
        double lam = test_uniform(&r, 0.85, 1.15), a = test_uniform(&r, 0.05, 1), lmn = test_uniform(&r, 0.6, 1.4);
        double vmn = test_uniform(&r, -0.5, 0.5), dft = test_uniform(&r, -10, 10);
        double lopt = lam * soleus.l_opt, lts = lam * soleus.l_ts, vmax = 10 * lopt;
        double in[MSK_MUSCLE_POINT_NIN] = {a, 0, dft, 1.0, 0, 0, lam, 1.0}, out[MSK_MUSCLE_POINT_NOUT];
        msk_muscle_point_terms t;
        /* the curves at (lMn, vMn) from a first evaluation with any state */
        double lm = lmn * lopt, w = lopt * sin(soleus.alpha0), cos_a = sqrt(lm * lm - w * w) / lm;
        in[MSK_MP_TENDON_FORCE] = 0.5;
        in[MSK_MP_LENGTH] = lts * (log(5 * 0.75) / 35 + 0.995) + lm * cos_a;
        in[MSK_MP_VELOCITY] = 0; /* set below */
        msk_muscle_point(&soleus, in, out, NULL, &t);
        double ft = 0;
        for (int it = 0; it < 60; it++) { /* fixed point: fT = (fact + fpas) cos_a at that fibre state */
            double ltn = log(5 * (ft + 0.25)) / 35 + 0.995, vt = lts * dft / (7 * exp(35 * (ltn - 0.995)));
            in[MSK_MP_TENDON_FORCE] = ft;
            in[MSK_MP_LENGTH] = lts * ltn + lm * cos_a;
            in[MSK_MP_VELOCITY] = vmn * vmax / cos_a + vt;
            msk_muscle_point(&soleus, in, out, NULL, &t);
            ft = (t.fact + t.fpas) * t.cos_a;
        }
        in[MSK_MP_TENDON_FORCE] = ft;
        double ltn = log(5 * (ft + 0.25)) / 35 + 0.995, vt = lts * dft / (7 * exp(35 * (ltn - 0.995)));
        in[MSK_MP_LENGTH] = lts * ltn + lm * cos_a;
        in[MSK_MP_VELOCITY] = vmn * vmax / cos_a + vt;
        msk_muscle_point(&soleus, in, out, NULL, &t);
        worst = fmax(worst, fabs(out[MSK_MP_RESIDUAL]));
        CHECK(fabs(t.lmn - lmn) < 1e-9 && fabs(t.vmn - vmn) < 1e-9);
    }
    printf("equilibrium residual at 100 states built from the fibre: max |residual| %.2e\n", worst);
    CHECK(worst < 1e-12);
}

static void uniform_scaling(void)
{
    double worst = 0;
    for (double s = 0.8; s <= 1.2001; s += 0.1) {
        double in[MSK_MUSCLE_POINT_NIN] = {0.5, 0.5, 0, 1.0, 0.3 * s, 0, s, s * s * s}, out[MSK_MUSCLE_POINT_NOUT];
        msk_muscle_point_terms t;
        msk_muscle_point(&soleus, in, out, NULL, &t);
        worst = fmax(worst, fabs(t.f_iso / (s * s * soleus.f_iso) - 1));
    }
    printf("uniform s in 0.8..1.2 (lambda = s, k_mass = s^3): max |F_iso' / (s^2 F_iso) - 1| %.2e\n", worst);
    CHECK(worst < 1e-14);
}

static void metabolic_branches(void)
{
    /* very low activation (below the OCP's 0.05), isometric: the raw heat rate is below
       1 W/kg and the floor lifts it to 1 */
    double in[MSK_MUSCLE_POINT_NIN] = {0.005, 0.05, 0, 1.0, 0.30, 0, 1.0, 1.0}, out[MSK_MUSCLE_POINT_NOUT];
    msk_muscle_point_terms t;
    msk_muscle_point(&soleus, in, out, NULL, &t);
    double raw = (t.activation_heat + t.maintenance_heat + t.shortening_heat) / t.mass;
    printf("floor: raw heat %.4f W/kg -> h %.6f W/kg (rate %.4f W, mass %.4f kg)\n", raw, t.h, t.rate, t.mass);
    CHECK(raw < 1.0 && t.h > raw && fabs(t.h - 1.0) < 2e-3);
    /* fast lengthening at full activation: no negative work, no net negative heat */
    double len[MSK_MUSCLE_POINT_NIN] = {1.0, 1.0, 0, 1.0, 0.30, 1.5, 1.0, 1.0};
    msk_muscle_point(&soleus, len, out, NULL, &t);
    double e0 = t.activation_heat + t.maintenance_heat + t.shortening_heat + t.work;
    printf("lengthening (vM %.3f m/s): work %.3e W, activation + maintenance + shortening + work %.4f W, rate %.4f W\n",
           t.vm, t.work, e0, t.rate);
    CHECK(t.vm > 0 && fabs(t.work) < 1e-6 * t.activation_heat && e0 >= -1e-9 && t.rate > 0);
    /* shortening: positive work */
    double sh[MSK_MUSCLE_POINT_NIN] = {1.0, 0.5, 0, 1.0, 0.30, -0.3, 1.0, 1.0};
    msk_muscle_point(&soleus, sh, out, NULL, &t);
    printf("shortening (vM %.3f m/s): work %.3f W, shortening heat %.3f W\n", t.vm, t.work, t.shortening_heat);
    CHECK(t.vm < 0 && t.work > 0 && t.shortening_heat > 0);
}

/* Every term against spec 3.3 and 4 written out again, plainly. */
static void terms_by_formula(void)
{
    double a = 0.7, ft = 0.6, dft = 3.0, cm = 1.1, lmt = 0.31, vmt = -0.2, lam = 1.05, km = 1.02;
    double in[MSK_MUSCLE_POINT_NIN] = {a, ft, dft, cm, lmt, vmt, lam, km}, out[MSK_MUSCLE_POINT_NOUT];
    msk_muscle_point_terms t;
    msk_muscle_point(&soleus, in, out, NULL, &t);
    const msk_muscle_point_params *p = &soleus;
    double lopt = lam * p->l_opt, lts = lam * p->l_ts, vmax = 10 * lopt, fiso = p->f_iso * km * cm / lam;
    double ltn = log(5 * (ft + 0.25)) / 35 + 0.995, lt = lts * ltn, w = lopt * sin(p->alpha0);
    double lm = sqrt((lmt - lt) * (lmt - lt) + w * w), lmn = lm / lopt, ca = (lmt - lt) / lm;
    double vt = lts * dft / (0.2 * 35 * exp(35 * (ltn - 0.995))), vm = (vmt - vt) * ca, vmn = vm / vmax;
    double fl = 0.814483478343008 * exp(-0.5 * pow(lmn - 1.05503342897057, 2) /
                                        pow(0.162384573599574 + 0.0633034484654646 * lmn, 2)) +
                0.433004984392647 * exp(-0.5 * pow(lmn - 0.716775413397760, 2) /
                                        pow(-0.0299471169706956 + 0.200356847296188 * lmn, 2)) +
                0.1 * exp(-0.5 * pow(lmn - 1.0, 2) / pow(0.5 * sqrt(0.5), 2));
    double z = -8.14915604347525 * vmn - 0.374121508647863;
    double fv = -0.318323436899127 * log(z + sqrt(z * z + 1)) + 0.885644059915004;
    double fpas = (exp(4 * (lmn - 1) / 0.6) - 1 + 0.995172050006169) / 53.5981500331442;
    double fact = a * fl * fv + 0.01 * vmn, res = (fact + fpas) * ca - ft;
    double mass = 1059.7 * km * cm * p->volume, r = p->slow_twitch;
    double us = r * sin(TEST_PI * a / 2), uf = (1 - r) * (1 - cos(TEST_PI * a / 2));
    double A = mass * (40 * us + 133 * uf), M = mass * lmn * (74 * us + 111 * uf);
    double Fa = fact * fiso, Ft = Fa + fpas * fiso, pp = 0.5 + 0.5 * tanh(10 * vm), Fi = a * fiso * fl;
    double al = (0.16 * Fi + 0.18 * Ft) * (1 - pp) + 0.157 * Ft * pp, S = -al * vm, W = -Fa * vm * (1 - pp);
    double E0 = A + M + S + W;
    S -= E0 * (0.5 + 0.5 * tanh(-10 * E0));
    double h = (A + M + S) / mass;
    h += (1 - h) * (0.5 + 0.5 * tanh(10 * (1 - h)));
    double edot = h * mass + W;
    static const char *const names[] = {
        "lTn = ln(5 (fT + 0.25))/35 + 0.995", "lM = sqrt((l_mt - lT)^2 + (l_opt' sin a0)^2)",
        "cos_a = (l_mt - lT)/lM", "vT = l_ts' dfT/(7 exp(35 (lTn - 0.995)))", "vM = (v_mt - vT) cos_a",
        "fl (three Gaussians of lMn)", "fv = -0.3183 asinh(-8.149 vMn - 0.3741) + 0.8856",
        "fpas = (exp(4 (lMn - 1)/0.6) - 0.00483)/53.598", "fact = a fl fv + 0.01 vMn",
        "residual = (fact + fpas) cos_a - fT", "F_T = fT F_iso', F_iso' = F_iso k_mass c_m/lambda",
        "A = m (40 uS + 133 uF)", "M = m lMn (74 uS + 111 uF)", "S = -al vM, less E0 if E0 < 0",
        "W = -F_act vM (1 - p)", "h = floor((A + M + S)/m)", "Edot = h m + W"};
    double pairs[][2] = {{t.ltn, ltn}, {t.lm, lm}, {t.cos_a, ca}, {t.vt, vt}, {t.vm, vm}, {t.fl, fl}, {t.fv, fv},
                         {t.fpas, fpas}, {t.fact, fact}, {t.residual, res}, {t.tendon_force, ft * fiso},
                         {t.activation_heat, A}, {t.maintenance_heat, M}, {t.shortening_heat, S}, {t.work, W},
                         {t.h, h}, {t.rate, edot}, {out[MSK_MP_METABOLIC_RATE], edot}, {out[MSK_MP_RESIDUAL], res}};
    double worst = 0;
    printf("a %.2f, fT %.2f, dfT %.1f /s, c_m %.2f, l_mt %.2f m, v_mt %.2f m/s, lambda %.2f, k_mass %.2f:\n", a, ft,
           dft, cm, lmt, vmt, lam, km);
    printf("| term | msk_muscle_point | written out again |\n|---|---|---|\n");
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        worst = fmax(worst, fabs(pairs[i][0] - pairs[i][1]) / fmax(1.0, fabs(pairs[i][1])));
        if (i < sizeof names / sizeof names[0])
            printf("| %s | %.12g | %.12g |\n", names[i], pairs[i][0], pairs[i][1]);
    }
    printf("%zu terms against the formulas written out again: max relative difference %.2e\n",
           sizeof pairs / sizeof pairs[0], worst);
    CHECK(worst < 1e-13);
}

int main(void)
{
    derivatives();
    equilibrium();
    uniform_scaling();
    metabolic_branches();
    terms_by_formula();
    return check_report("test_muscle_point");
}
