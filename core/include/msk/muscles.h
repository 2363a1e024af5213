/* msk/muscles.h - the muscles of the predictive simulations at one
 * collocation point, with exact first derivatives (predictive-simulation.md
 * sections 3-5, as the authors coded them).
 *
 * One muscle (msk_muscle_point): De Groote 2016's implicit form with the
 * normalised tendon force fT as state and dfT/dt as control, from
 *   inputs  a, fT, dfT/dt, c_m (volume factor), l_mt, v_mt, lambda, k_mass
 *   params  l_opt' = lambda l_opt, l_ts' = lambda l_ts, v_max' = 10 l_opt',
 *           F_iso' = F_iso k_mass c_m / lambda (= 1e6 sigma V' / l_opt',
 *           V' = k_mass c_m V0, V0 = F_iso l_opt / sigma), kT = 35
 *   tendon  lTn = ln(5 (fT + 0.25)) / 35 + 0.995, lT = l_ts' lTn,
 *           vT = l_ts' dfT / (7 exp(35 (lTn - 0.995)))
 *   fibre   lM = sqrt((l_mt - lT)^2 + (l_opt' sin alpha0)^2), lMn = lM / l_opt',
 *           cos_a = (l_mt - lT) / lM, vM = (v_mt - vT) cos_a, vMn = vM / v_max'
 *   curves  fl (three Gaussians), fv = -0.3183 asinh(-8.149 vMn - 0.3741)
 *           + 0.8856, fpas = (exp(4 (lMn - 1)/0.6) - 1 + 0.99517) / 53.598,
 *           fact = a fl fv + 0.01 vMn (the fibre damping)
 *   outputs lM, vM, F_T = fT F_iso', the equilibrium residual
 *           (fact + fpas) cos_a - fT, and the metabolic rate Edot (W) of the
 *           smoothed Bhargava 2004 model (spec 4: activation as excitation,
 *           muscle mass 1059.7 V', smoothing 10, no net negative heat, a
 *           smooth 1 W/kg floor, positive work only).
 * Its derivatives w.r.t. the eight inputs come from the same equations
 * (core/src/muscle_point.h, dual numbers).
 *
 * The set (msk_muscle_set): every muscle of a model with its vetted network
 * (l_mt and R = -dl_mt/dq from one evaluation, v_mt = -R^T qdot; inputs in
 * the order the network was trained on) or, with MSK_GEOMETRY_NATIVE, the
 * scaled model's exact geometry (msk/native_geometry.h), lambda = l_mt(s, 0) / l_mt(1, 0)
 * from the same network, k_mass = sum m0 sx sy sz / sum m0, and the joint
 * torques of spec 5: per coordinate the muscle torque sum R F_T, the passive
 * torque (joint-limit torque with its 0.1 damping where the table has the
 * coordinate; the mtp spring-damper of the gait added at mtp) and their sum,
 * where the mtp's muscle moment arms are left out (spec 3.1, 5). Inputs and
 * outputs of msk_muscle_set_eval, and the Jacobian as a sparse pattern fixed
 * at creation, are in msk_muscle_set_layout. */
#ifndef MSK_MUSCLES_H
#define MSK_MUSCLES_H

#include <stddef.h>

#include "msk/error.h"
#include "msk/mlp.h"
#include "msk/model.h"
#include "msk/passive.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- one muscle ------------------------------------------------------------ */
enum {
    MSK_MP_ACTIVATION = 0, MSK_MP_TENDON_FORCE, MSK_MP_TENDON_FORCE_RATE, MSK_MP_VOLUME,
    MSK_MP_LENGTH, MSK_MP_VELOCITY, MSK_MP_LAMBDA, MSK_MP_KMASS,
    MSK_MUSCLE_POINT_NIN
};
enum {
    MSK_MP_FIBER_LENGTH = 0, MSK_MP_FIBER_VELOCITY, MSK_MP_FORCE, MSK_MP_RESIDUAL, MSK_MP_METABOLIC_RATE,
    MSK_MUSCLE_POINT_NOUT
};

typedef struct msk_muscle_point_params {
    double f_iso, l_opt, l_ts, alpha0;   /* generic model's (N, m, m, rad)   */
    double sigma;                        /* specific tension (Pa)            */
    double slow_twitch;                  /* ratio 0..1                       */
    double volume;                       /* V0 = f_iso l_opt / sigma (m^3)   */
} msk_muscle_point_params;

/* Every intermediate term, for checks by hand (README). */
typedef struct msk_muscle_point_terms {
    double lambda, l_opt, l_ts, v_max, f_iso;
    double ltn, lt, lm, lmn, cos_a, vt, vm, vmn;
    double fl, fv, fpas, fact, residual, tendon_force;
    double mass, us, uf, activation_heat, maintenance_heat, shortening_heat, work, h, rate;
} msk_muscle_point_terms;

/* Outputs (MSK_MUSCLE_POINT_NOUT) at the inputs (MSK_MUSCLE_POINT_NIN);
 * jac (NOUT x NIN, row-major) and terms may be NULL. */
void msk_muscle_point(const msk_muscle_point_params *p, const double *in, double *out, double *jac,
                      msk_muscle_point_terms *terms);

/* ---- all muscles of a model ----------------------------------------------- */
/* Where the set's l_mt, R = -dl_mt/dq and their derivatives come from. */
typedef enum msk_geometry_source {
    MSK_GEOMETRY_NETWORKS = 0,  /* the vetted networks (nets, sources)         */
    /* The scaled model's exact geometry from the generic model
       (msk/native_geometry.h: exact first and second derivatives, no
       networks; issue 16). Inputs per muscle: the factors of its bodies
       (m->muscle_bodies, ground left out) and its coordinates
       (m->muscle_coords); the model's other coordinates are held at their
       default values, as the networks were sampled, so that l_mt depends
       on the declared inputs only. lambda = l_mt(s, 0) / l_mt(1, 0) of the
       same geometry. nets and sources are not read (may be NULL). */
    MSK_GEOMETRY_NATIVE
} msk_geometry_source;

typedef struct msk_muscle_set_config {
    const msk_model *model;              /* generic model (kept by pointer)  */
    const msk_mlp *const *nets;          /* nmuscle networks, none NULL      */
    /* per muscle and network input: factor index b * 3 + axis (>= 0), or
       -1 - coordinate */
    const int *const *sources;
    const double *sigma, *slow_twitch;   /* nmuscle (Pa, 0..1)               */
    const msk_passive_limit *limits;     /* ncoord (line 0: no limit torque) */
    msk_gait gait;                       /* the mtp spring-damper            */
    msk_geometry_source geometry;        /* 0: the networks                  */
} msk_muscle_set_config;

typedef struct msk_muscle_set msk_muscle_set;
typedef struct msk_muscle_set_data msk_muscle_set_data;

msk_muscle_set *msk_muscle_set_create(const msk_muscle_set_config *c, msk_error *err);
void msk_muscle_set_destroy(msk_muscle_set *s);

typedef struct msk_muscle_set_layout {
    int ncoord, nbody, nmuscle;
    int ninput, noutput;
    /* inputs */
    int q, qdot, scale;                  /* ncoord, ncoord, 3 (nbody - 1)    */
    int activation, tendon_force, tendon_force_rate, volume; /* nmuscle each */
    /* outputs */
    int muscle;                          /* nmuscle x MSK_MUSCLE_POINT_NOUT  */
    int muscle_torque, passive_torque, total_torque;  /* ncoord each         */
    int metabolic_rate;                  /* sum over the muscles (W)         */
    int nnz;                             /* Jacobian entries (pattern)       */
} msk_muscle_set_layout;
void msk_muscle_set_get_layout(const msk_muscle_set *s, msk_muscle_set_layout *l);

/* The Jacobian's pattern: rows[i], cols[i] of entry i (layout.nnz), rows
 * in increasing order. */
const int *msk_muscle_set_pattern_rows(const msk_muscle_set *s);
const int *msk_muscle_set_pattern_cols(const msk_muscle_set *s);

/* Column names of `optimizer muscles` ("hip_flexion_r", "..._r.speed",
 * "scale.femur_r.x", "soleus_r.activation", "soleus_r.tendon_force",
 * "soleus_r.tendon_force_rate", "soleus_r.volume_factor"; outputs
 * "soleus_r.fiber_length", ".fiber_velocity", ".tendon_force",
 * ".equilibrium_residual", ".metabolic_rate", "<coordinate>.muscle_torque",
 * ".passive_torque", ".total_torque", "metabolic_rate"). */
void msk_muscle_set_input_name(const msk_muscle_set *s, int i, char *buf, size_t size);
void msk_muscle_set_output_name(const msk_muscle_set *s, int i, char *buf, size_t size);

msk_muscle_set_data *msk_muscle_set_data_create(const msk_muscle_set *s);
void msk_muscle_set_data_destroy(msk_muscle_set_data *d);

/* All outputs at the inputs x (layout.ninput; factors of bodies 1..), and,
 * when jac is not NULL, the Jacobian's values in pattern order. No
 * allocation. */
void msk_muscle_set_eval(const msk_muscle_set *s, msk_muscle_set_data *d, const double *x, double *out,
                         double *jac);

/* lambda of every muscle (nmuscle) and k_mass for body factors f (nbody x 3,
 * row 0 ignored); dlambda (nmuscle x 3 (nbody - 1)) and dk (3 (nbody - 1))
 * may be NULL. */
void msk_muscle_set_scaling(const msk_muscle_set *s, msk_muscle_set_data *d, const double *factors,
                            double *lambda, double *k_mass, double *dlambda, double *dk);

#ifdef __cplusplus
}
#endif
#endif
