/* muscle.c - De Groote 2016 muscle-tendon dynamics, activation dynamics and
 * scaled muscle parameters (msk/muscle.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/muscle.h"
#include "msk/tsv.h"

/* Active force-length: three Gaussian-like terms (b1j, b2j, b3j, b4j). */
static const double FL[3][4] = {
    {0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465},
    {0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188},
    {0.1, 1.0, 0.353553390593274, 0.0},
};
/* Passive force-length. */
#define KPE 4.0
#define E0 0.6
#define LM_MIN 0.2
/* Force-velocity. */
#define D1 (-0.3211346127989808)
#define D2 (-8.149)
#define D3 (-0.374)
#define D4 0.8825327733249912

#define C1 MSK_MUSCLE_TENDON_C1
#define C2 MSK_MUSCLE_TENDON_C2
#define C3 MSK_MUSCLE_TENDON_C3
#define TENDON_FLOOR 1e-9        /* on F~T + c3                            */
#define FIBER_FLOOR 1e-3         /* on (l_mt - l_T) / l_opt                */

void msk_muscle_params_from_model(const msk_model *m, int i, msk_muscle_params *p)
{
    const msk_muscle *mu = &m->muscles[i];
    p->f_iso = mu->f_iso;
    p->l_opt = mu->l_opt;
    p->l_ts = mu->l_ts;
    p->alpha0 = mu->pennation;
    p->v_max = mu->v_max * mu->l_opt;
    p->kT = MSK_MUSCLE_KT;
}

/* ---- curves ------------------------------------------------------------- */
double msk_muscle_active_fl(double x, double *d)
{
    double f = 0, df = 0;
    for (int j = 0; j < 3; j++) {
        double b1 = FL[j][0], b2 = FL[j][1], b3 = FL[j][2], b4 = FL[j][3];
        double den = b3 + b4 * x;
        double u = (x - b2) / den;
        double g = b1 * exp(-0.5 * u * u);
        f += g;
        df += -g * u * (b3 + b2 * b4) / (den * den); /* du/dx = (b3 + b2 b4) / den^2 */
    }
    if (d) *d = df;
    return f;
}

double msk_muscle_passive_fl(double x, double *d)
{
    double p0 = exp(KPE * (LM_MIN - 1.0) / E0);
    double den = exp(KPE) - p0;
    double e = exp(KPE * (x - 1.0) / E0);
    if (d) *d = KPE / E0 * e / den;
    return (e - p0) / den;
}

double msk_muscle_fv(double v, double *d)
{
    double u = D2 * v + D3;
    if (d) *d = D1 * D2 / sqrt(u * u + 1.0);
    return D1 * asinh(u) + D4;
}

double msk_muscle_fv_inverse(double f)
{
    return (sinh((f - D4) / D1) - D3) / D2;
}

double msk_muscle_fv_inverse_guarded(double f, double *d)
{
    const double vx = MSK_MUSCLE_FV_EXACT;
    double f_hi = msk_muscle_fv(vx, NULL), f_lo = msk_muscle_fv(-vx, NULL);
    if (f > f_hi || f < f_lo) {
        double v0 = f > f_hi ? vx : -vx, f0 = f > f_hi ? f_hi : f_lo, s;
        msk_muscle_fv(v0, &s);
        if (d) *d = 1.0 / s;
        return v0 + (f - f0) / s;
    }
    if (d) *d = cosh((f - D4) / D1) / (D1 * D2);
    return msk_muscle_fv_inverse(f);
}

double msk_muscle_tendon_fl(double lt, double kT, double *d)
{
    double e = C1 * exp(kT * (lt - C2));
    if (d) *d = kT * e;
    return e - C3;
}

double msk_muscle_tendon_fl_inverse(double ft, double kT)
{
    if (!(ft + C3 > 0)) return NAN;
    return log((ft + C3) / C1) / kT + C2;
}

/* ---- activation ---------------------------------------------------------- */
double msk_muscle_activation_rate(double e, double a)
{
    return msk_muscle_activation_rate_smooth(e, a, MSK_MUSCLE_ACT_SMOOTHING);
}

double msk_muscle_activation_rate_smooth(double e, double a, double b)
{
    double f = 0.5 * tanh(b * (e - a));
    double z = 0.5 + 1.5 * a;
    double rate = (f + 0.5) / (MSK_MUSCLE_TAU_ACT * z) + (0.5 - f) * z / MSK_MUSCLE_TAU_DEACT;
    return rate * (e - a);
}

/* ---- tendon dynamics ------------------------------------------------------ */
/* Tendon length (normalised) with the floor on F~T + c3; *floored set. */
static double tendon_length(const msk_muscle_params *p, double ft, int *floored)
{
    double s = ft + C3;
    if (!(s > TENDON_FLOOR)) {
        s = TENDON_FLOOR;
        *floored = 1;
    }
    return log(s / C1) / p->kT + C2;
}

static double fiber(const msk_muscle_params *p, double lt_norm, double l_mt, double *cos_alpha, int *floored)
{
    double h = p->l_opt * sin(p->alpha0);
    double w = l_mt - p->l_ts * lt_norm;
    if (!(w > FIBER_FLOOR * p->l_opt)) {
        w = FIBER_FLOOR * p->l_opt;
        *floored = 1;
    }
    double lm = sqrt(w * w + h * h);
    *cos_alpha = w / lm;
    return lm;
}

double msk_muscle_fiber_length(const msk_muscle_params *p, double ft, double l_mt, double *cos_alpha,
                               double *lm_norm)
{
    int floored = 0;
    double c;
    double lm = fiber(p, tendon_length(p, ft, &floored), l_mt, &c, &floored);
    if (cos_alpha) *cos_alpha = c;
    if (lm_norm) *lm_norm = lm / p->l_opt;
    return lm;
}

void msk_muscle_fiber_length_d(const msk_muscle_params *p, double ft, double l_mt, double *lm_norm,
                               double *dlm_dft, double *cos_alpha, double *dcos_dft)
{
    int floored = 0;
    double lt_norm = tendon_length(p, ft, &floored);
    double dlt = floored ? 0.0 : p->l_ts / (p->kT * (ft + C3)); /* d l_T / d F~T */
    floored = 0;
    double c, l = fiber(p, lt_norm, l_mt, &c, &floored);
    double w = floored ? FIBER_FLOOR * p->l_opt : l_mt - p->l_ts * lt_norm; /* fiber()'s */
    double dw = floored ? 0.0 : -dlt, dl = w * dw / l;
    *lm_norm = l / p->l_opt;
    *dlm_dft = dl / p->l_opt;
    *cos_alpha = c;
    *dcos_dft = (dw * l - w * dl) / (l * l);
}

double msk_muscle_tendon_force_rate(const msk_muscle_params *p, double a, double ft, double l_mt, double v_mt,
                                    msk_muscle_info *info)
{
    msk_muscle_info local;
    msk_muscle_info *I = info ? info : &local;
    I->floored = 0;
    I->lt_norm = tendon_length(p, ft, &I->floored);
    I->l_t = p->l_ts * I->lt_norm;
    I->l_m = fiber(p, I->lt_norm, l_mt, &I->cos_alpha, &I->floored);
    I->lm_norm = I->l_m / p->l_opt;
    I->f_l = msk_muscle_active_fl(I->lm_norm, NULL);
    I->f_pe = msk_muscle_passive_fl(I->lm_norm, NULL);
    double act = a * I->f_l;
    if (!(act > MSK_MUSCLE_MIN_ACTIVE)) {
        act = MSK_MUSCLE_MIN_ACTIVE;
        I->floored = 1;
    }
    I->f_v = (ft / I->cos_alpha - I->f_pe) / act;
    double vx = MSK_MUSCLE_FV_EXACT;
    if (I->f_v > msk_muscle_fv(vx, NULL) || I->f_v < msk_muscle_fv(-vx, NULL)) I->floored = 1;
    I->v_norm = msk_muscle_fv_inverse_guarded(I->f_v, NULL);
    I->v_m = I->v_norm * p->v_max;
    I->v_t = v_mt - I->v_m / I->cos_alpha;
    /* f_T'(l~T) = kT (F~T + c3) on the exact curve; from l~T so the floor
       carries through consistently. */
    double dft;
    msk_muscle_tendon_fl(I->lt_norm, p->kT, &dft);
    I->dft_dt = dft * I->v_t / p->l_ts;
    I->tendon_force = ft * p->f_iso;
    return I->dft_dt;
}

/* cos(alpha) (a f_L f_V(0) + f_PE) - F~T at F~T = ft. */
static double equilibrium_residual(const msk_muscle_params *p, double a, double l_mt, double ft, double fv0)
{
    int floored = 0;
    double c;
    double lm = fiber(p, tendon_length(p, ft, &floored), l_mt, &c, &floored) / p->l_opt;
    return c * (a * msk_muscle_active_fl(lm, NULL) * fv0 + msk_muscle_passive_fl(lm, NULL)) - ft;
}

double msk_muscle_static_equilibrium(const msk_muscle_params *p, double a, double l_mt, int *clamped)
{
    double fv0 = msk_muscle_fv(0.0, NULL);
    double lo = msk_muscle_tendon_fl(0.9, p->kT, NULL), hi = MSK_MUSCLE_MAX_FORCE;
    double g_lo = equilibrium_residual(p, a, l_mt, lo, fv0);
    double g_hi = equilibrium_residual(p, a, l_mt, hi, fv0);
    if (clamped) *clamped = 0;
    if (!(g_lo > 0) || !(g_hi < 0)) {
        if (clamped) *clamped = 1;
        return g_hi >= 0 ? hi : lo;
    }
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        if (equilibrium_residual(p, a, l_mt, mid, fv0) > 0) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* ---- scaled parameters ------------------------------------------------------ */
void msk_muscle_scale_params(const msk_muscle_params *g, double lambda, double k_mass, double c_m, double sigma,
                             msk_muscle_params *s, double *volume, double *mass)
{
    msk_muscle_params out = *g;
    out.l_opt = lambda * g->l_opt;
    out.l_ts = lambda * g->l_ts;
    out.v_max = lambda * g->v_max;
    double v = g->f_iso * g->l_opt / sigma;
    double v_scaled = k_mass * c_m * v;
    out.f_iso = sigma * v_scaled / out.l_opt;
    *s = out;
    if (volume) *volume = v_scaled;
    if (mass) *mass = MSK_MUSCLE_DENSITY * v_scaled;
}

int msk_muscle_read_parameters(const char *path, const msk_model *m, double *sigma, double *slow_twitch,
                               unsigned char *defaulted, msk_error *err)
{
    msk_tsv *t = msk_tsv_read(path, err);
    if (!t) return MSK_FAIL;
    int status = MSK_FAIL;
    int *row_of = malloc(sizeof *row_of * (size_t)(m->nmuscle > 0 ? m->nmuscle : 1));
    int c_name = msk_tsv_column(t, "muscle");
    int c_sigma = msk_tsv_column(t, "specific_tension_MPa");
    int c_slow = msk_tsv_column(t, "slow_twitch_ratio");
    if (!row_of) {
        msk_error_set(err, "out of memory");
        goto done;
    }
    if (c_name < 0 || c_sigma < 0 || c_slow < 0) {
        msk_error_set(err, "%s:1: expected columns muscle, specific_tension_MPa, slow_twitch_ratio", path);
        goto done;
    }
    for (int i = 0; i < m->nmuscle; i++) row_of[i] = -1;
    for (int r = 0; r < t->nrow; r++) {
        const char *name = t->cells[(size_t)r * t->ncol + c_name];
        int i = msk_model_muscle(m, name);
        if (i < 0) continue;
        if (row_of[i] >= 0) {
            msk_error_set(err, "%s:%d: muscle '%s' listed twice (first on line %d)", path, t->line[r], name,
                          t->line[row_of[i]]);
            goto done;
        }
        row_of[i] = r;
        double s, st;
        if (msk_tsv_number(t, r, c_sigma, &s, err) || msk_tsv_number(t, r, c_slow, &st, err)) goto done;
        if (!(s > 0)) {
            msk_error_set(err, "%s:%d: column 'specific_tension_MPa': %g is not positive", path, t->line[r], s);
            goto done;
        }
        if (!(st >= 0 && st <= 1)) {
            msk_error_set(err, "%s:%d: column 'slow_twitch_ratio': %g is outside [0, 1]", path, t->line[r], st);
            goto done;
        }
        if (sigma) sigma[i] = s * 1e6;
        if (slow_twitch) slow_twitch[i] = st;
    }
    for (int i = 0; i < m->nmuscle; i++) {
        if (defaulted) defaulted[i] = row_of[i] < 0;
        if (row_of[i] >= 0) continue;
        if (!defaulted) {
            msk_error_set(err, "%s: no row for muscle '%s'", path, MSK_NAME(m, m->muscles[i].name));
            goto done;
        }
        if (sigma) sigma[i] = MSK_MUSCLE_DEFAULT_SIGMA;
        if (slow_twitch) slow_twitch[i] = MSK_MUSCLE_DEFAULT_SLOW_TWITCH;
    }
    status = MSK_OK;
done:
    free(row_of);
    msk_tsv_destroy(t);
    return status;
}

int msk_muscle_defaults_note(const msk_model *m, const unsigned char *defaulted, const char *path, char *buf,
                             size_t size)
{
    int n = 0;
    for (int i = 0; i < m->nmuscle; i++) n += defaulted[i] != 0;
    buf[0] = '\0';
    if (!n) return 0;
    size_t used = (size_t)snprintf(buf, size, "%d muscles not in %s take the default specific tension %g MPa and "
                                   "slow-twitch ratio %g:", n, path, MSK_MUSCLE_DEFAULT_SIGMA * 1e-6,
                                   MSK_MUSCLE_DEFAULT_SLOW_TWITCH);
    for (int i = 0, k = 0; i < m->nmuscle && used < size; i++)
        if (defaulted[i]) used += (size_t)snprintf(buf + used, size - used, "%s %s", k++ ? "," : "",
                                                   MSK_NAME(m, m->muscles[i].name));
    return n;
}

int msk_muscle_read_sigma(const char *path, const msk_model *m, double *sigma, const char *who, msk_error *err)
{
    unsigned char *defaulted = malloc((size_t)m->nmuscle + 1);
    if (!defaulted) return msk_error_set(err, "out of memory");
    int status = msk_muscle_read_parameters(path, m, sigma, NULL, defaulted, err);
    char note[2048];
    if (!status && who && msk_muscle_defaults_note(m, defaulted, path, note, sizeof note))
        fprintf(stderr, "%s: warning: %s\n", who, note);
    free(defaulted);
    return status;
}
