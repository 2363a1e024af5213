/* msk/muscle.h - De Groote et al. 2016 Hill-type muscle with normalised
 * tendon force as state (explicit formulation), activation dynamics, and the
 * muscle parameters of a scaled model (paper, reference-implementation.md).
 *
 * Curves (normalised quantities carry a tilde in the comments):
 *   active force-length   f_L(l~) = sum_j b1j exp(-(l~ - b2j)^2 / (2 (b3j + b4j l~)^2))
 *   passive force-length  f_PE(l~) = (exp(kPE (l~ - 1)/e0) - P0) / (exp(kPE) - P0),
 *                         P0 = exp(kPE (0.2 - 1)/e0), kPE = 4, e0 = 0.6
 *                         (zero at l~ = 0.2, one at l~ = 1 + e0)
 *   force-velocity        f_V(v~) = d1 asinh(d2 v~ + d3) + d4,  v~ = v_M / v_max
 *   tendon force-length   f_T(l~T) = c1 exp(kT (l~T - c2)) - c3,
 *                         c1 = 0.2, c2 = 0.995, c3 = 0.25, kT = 35
 * b11..b43, d1..d4: opensim-core DeGrooteFregly2016Muscle.h (b11 chosen there
 * so that f_L(1) = 1, d1 and d4 so that f_V(-1) = 0 and f_V(0) = 1). The
 * tendon constants are De Groote 2016's (and the paper authors'), not
 * OpenSim's c2 = 1, c3 = 0.2: f_T(1) = 0.2 exp(0.175) - 0.25 = -0.01175, the
 * model's offset at slack length. The passive curve is OpenSim's form; the
 * authors' muscleModels.py divides by exp(kPE) - 1 instead (1.8 % larger
 * passive forces) and adds 0.01 v~ of fibre damping, which the explicit form
 * here does not have.
 *
 * Activation dynamics (De Groote 2016, smooth form, as OpenSim):
 *   f = 0.5 tanh(b (e - a)), z = 0.5 + 1.5 a, b = 0.1,
 *   da/dt = [(f + 0.5) / (tau_a z) + (0.5 - f) z / tau_d] (e - a),
 *   tau_a = 15 ms, tau_d = 60 ms.
 *
 * Tendon dynamics, explicit (De Groote 2016 formulation with F~T as state):
 *   l~T = f_T^-1(F~T), l_T = l_ts l~T, fibre at constant height
 *   h = l_opt sin(alpha0): l_M = sqrt((l_mt - l_T)^2 + h^2), cos(alpha) =
 *   (l_mt - l_T) / l_M; f_V = (F~T / cos(alpha) - f_PE) / max(a f_L,
 *   MSK_MUSCLE_MIN_ACTIVE); v~ = f_V^-1; v_M = v~ v_max;
 *   v_T = v_mt - v_M / cos(alpha); dF~T/dt = f_T'(l~T) v_T / l_ts.
 * Guards, all outside the physiological range so they do not change a normal
 * motion: a f_L is floored at MSK_MUSCLE_MIN_ACTIVE (no division by zero when
 * the muscle is off or its fibre far off the plateau); f_V^-1 is exact for v~
 * in [-MSK_MUSCLE_FV_EXACT, MSK_MUSCLE_FV_EXACT] and continued by its tangent
 * line beyond (C1, so a Newton iterate far outside cannot overflow sinh);
 * F~T + c3 is floored at 1e-9 in f_T^-1 (F~T -> -c3 is a barrier of the exact
 * dynamics anyway: f_T' = kT (F~T + c3)); the fibre length along the tendon
 * is floored at 1e-3 l_opt.
 *
 * Units SI, angles in radians. */
#ifndef MSK_MUSCLE_H
#define MSK_MUSCLE_H

#include <stddef.h>

#include "msk/error.h"
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MSK_MUSCLE_KT 35.0             /* tendon stiffness, all muscles     */
#define MSK_MUSCLE_TAU_ACT 0.015       /* activation time constant (s)      */
#define MSK_MUSCLE_TAU_DEACT 0.060     /* deactivation time constant (s)    */
#define MSK_MUSCLE_ACT_SMOOTHING 0.1   /* b of tanh(b (e - a))              */
#define MSK_MUSCLE_MIN_ACTIVE 1e-3     /* floor on a f_L in the f_V solve   */
#define MSK_MUSCLE_FV_EXACT 2.0        /* |v~| where f_V^-1 turns linear    */
#define MSK_MUSCLE_VMAX_NORM 10.0      /* v_max = 10 l_opt per second       */
#define MSK_MUSCLE_DENSITY 1059.7      /* kg/m^3                            */
#define MSK_MUSCLE_MAX_FORCE 5.0       /* upper end of F~T (OpenSim's bound) */

/* Tendon curve constants (De Groote 2016). */
#define MSK_MUSCLE_TENDON_C1 0.2
#define MSK_MUSCLE_TENDON_C2 0.995
#define MSK_MUSCLE_TENDON_C3 0.25

typedef struct msk_muscle_params {
    double f_iso;    /* maximal isometric force (N)                       */
    double l_opt;    /* optimal fibre length (m)                          */
    double l_ts;     /* tendon slack length (m)                           */
    double alpha0;   /* pennation at optimal fibre length (rad)           */
    double v_max;    /* maximal contraction velocity (m/s)                */
    double kT;       /* tendon stiffness (MSK_MUSCLE_KT)                  */
} msk_muscle_params;

/* Parameters of model muscle i as in the model file: f_iso, l_opt, l_ts,
 * pennation, v_max = model v_max (l_opt/s) x l_opt, kT = MSK_MUSCLE_KT. */
void msk_muscle_params_from_model(const msk_model *m, int i, msk_muscle_params *p);

/* ---- curves; d (may be NULL) receives the derivative ------------------- */
double msk_muscle_active_fl(double lm_norm, double *d);
double msk_muscle_passive_fl(double lm_norm, double *d);
double msk_muscle_fv(double v_norm, double *d);
/* Exact inverse of msk_muscle_fv. */
double msk_muscle_fv_inverse(double f_v);
/* The guarded inverse used by the dynamics (tangent line beyond
 * +-MSK_MUSCLE_FV_EXACT); d receives dv~/df_V. */
double msk_muscle_fv_inverse_guarded(double f_v, double *d);
double msk_muscle_tendon_fl(double lt_norm, double kT, double *d);
/* Exact inverse of msk_muscle_tendon_fl (NaN for F~T <= -c3). */
double msk_muscle_tendon_fl_inverse(double ft_norm, double kT);

/* da/dt with b = MSK_MUSCLE_ACT_SMOOTHING (0.1, De Groote 2016 and
 * OpenSim's default). With b = 0.1, f stays within +-0.05 and activation and
 * deactivation run at almost the same speed (opensim-core issue #3990; PR
 * #4007 made b a property and recommends 10): the _smooth variant takes b. */
double msk_muscle_activation_rate(double excitation, double activation);
double msk_muscle_activation_rate_smooth(double excitation, double activation, double b);

/* Everything the explicit tendon dynamics computes on the way. */
typedef struct msk_muscle_info {
    double lt_norm, l_t;        /* tendon                                  */
    double l_m, lm_norm;        /* fibre                                   */
    double cos_alpha;
    double f_l, f_pe, f_v;      /* f_v: the multiplier equilibrium needs   */
    double v_norm, v_m;         /* fibre velocity (normalised, m/s)        */
    double v_t;                 /* tendon lengthening velocity (m/s)       */
    double dft_dt;              /* dF~T/dt (1/s)                           */
    double tendon_force;        /* F~T f_iso (N)                           */
    int floored;                /* a guard was active (see the top)        */
} msk_muscle_info;

/* Fibre length and cos(alpha) for normalised tendon force ft at l_mt
 * (lm_norm may be NULL). */
double msk_muscle_fiber_length(const msk_muscle_params *p, double ft, double l_mt,
                               double *cos_alpha, double *lm_norm);
/* Normalised fibre length and cos(alpha) at (ft, l_mt) with their
 * derivatives w.r.t. ft (those of the floored value where a floor is
 * active: zero). */
void msk_muscle_fiber_length_d(const msk_muscle_params *p, double ft, double l_mt, double *lm_norm,
                               double *dlm_dft, double *cos_alpha, double *dcos_dft);

/* dF~T/dt of the explicit formulation at (a, F~T, l_mt, v_mt); info may be
 * NULL. */
double msk_muscle_tendon_force_rate(const msk_muscle_params *p, double activation, double ft,
                                    double l_mt, double v_mt, msk_muscle_info *info);

/* Static equilibrium: the F~T at which the fibre does not move (v~ = 0,
 * f_V = f_V(0)) at (a, l_mt), i.e. F~T = cos(alpha) (a f_L f_V(0) + f_PE), by
 * bisection on [f_T(0.9), MSK_MUSCLE_MAX_FORCE] to machine precision. Returns
 * the end of that interval when no root lies inside (*clamped = 1; may be
 * NULL). */
double msk_muscle_static_equilibrium(const msk_muscle_params *p, double activation, double l_mt,
                                     int *clamped);

/* ---- parameters of a scaled model (paper; their casadiFunctions.py) ----
 * lambda = l_mt(s, q0) / l_mt(1, q0) of the muscle; k_mass = sum sx sy sz m_i
 * / sum m_i over the unscaled segment masses; c_m the volume factor (1: no
 * strength training); sigma the specific tension (Pa).
 *   l_opt' = lambda l_opt, l_ts' = lambda l_ts, v_max' = lambda v_max
 *   (= 10 l_opt' for the Hamner model), V = F_iso l_opt / sigma,
 *   V' = k_mass c_m V, F_iso' = sigma V' / l_opt', mass = 1059.7 V'.
 * alpha0 and kT are kept. volume and mass may be NULL. */
void msk_muscle_scale_params(const msk_muscle_params *generic, double lambda, double k_mass,
                             double c_m, double sigma, msk_muscle_params *scaled,
                             double *volume, double *mass);

/* Defaults for a muscle the parameter table does not list: 0.6 MPa
 * (60 N/cm^2, the value OpenSim's models commonly assume) and half slow
 * twitch fibres. */
#define MSK_MUSCLE_DEFAULT_SIGMA 0.6e6
#define MSK_MUSCLE_DEFAULT_SLOW_TWITCH 0.5

/* Reads `muscle  specific_tension_MPa  slow_twitch_ratio` (header row,
 * tab-separated, ../shared/reference/muscle_parameters.tsv) for every muscle
 * of m: sigma[i] in Pa (the file's MPa x 1e6), slow_twitch[i] in 0..1 (either
 * array may be NULL). Rows for muscles not in m are ignored; a duplicate row,
 * a non-positive tension or a ratio outside [0, 1] is an error naming file
 * and line. A model muscle missing from the file takes the defaults above
 * and is flagged in defaulted[i] (nmuscle entries); with defaulted NULL it
 * is an error naming the muscle. */
int msk_muscle_read_parameters(const char *path, const msk_model *m, double *sigma,
                               double *slow_twitch, unsigned char *defaulted, msk_error *err);

/* "N muscles not in FILE take the default specific tension 0.6 MPa and
 * slow-twitch ratio 0.5: a, b, ..." into buf (one line, cut to size), or ""
 * when none is defaulted; returns the number defaulted. */
int msk_muscle_defaults_note(const msk_model *m, const unsigned char *defaulted, const char *path, char *buf,
                             size_t size);

/* The specific tensions sigma[i] (Pa) of m's muscles from the table at path
 * (msk_muscle_read_parameters); muscles it lacks take the default and,
 * unless who is NULL, are named in one warning line on stderr,
 * "WHO: warning: " + msk_muscle_defaults_note. */
int msk_muscle_read_sigma(const char *path, const msk_model *m, double *sigma, const char *who, msk_error *err);

#ifdef __cplusplus
}
#endif
#endif
