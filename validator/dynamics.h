/* dynamics.h - the dynamic audit, part 1 (issue 5): kinematically driven
 * muscle-tendon dynamics with the reference geometry and with the networks.
 *
 * For the generic model, uniform 0.85 and 1.15 and one random model (every
 * factor U(0.8, 1.2), Philox stream DYNAMICS_STREAM_MODEL of the seed), both
 * motions of ../shared/motions are played (their C2 splines give q and qdot)
 * and the De Groote 2016 states (a, F~T) of the muscles are integrated
 * (msk/muscle.h; CVODES through msk/ode.h: BDF, Newton with a banded
 * direct solver on the 2 x 2 lower-triangular block of each muscle, analytic
 * sparsity and a per-muscle difference Jacobian). Twice: l_mt, v_mt = -R^T qdot and R from
 * the core geometry of the scaled model (msk_geometry), and from the
 * networks (msk_mlp_geometry). Muscle parameters are the paper's
 * (msk_muscle_scale_params): lambda from the same geometry source at the
 * default pose (q = 0), k_mass = sum sx sy sz m_i / sum m_i (unnormalised
 * segment masses), c_m = 1, sigma from muscle_parameters.tsv
 * (msk_muscle_read_sigma).
 *
 * Excitations: the sprint motion's `<muscle>/activation` columns, clamped to
 * [0, 1] (msk/excitation.h). Both motions are half gait cycles, so the pattern is time-normalised
 * to each motion: e(t) = act(t_s0 + (t - t0) T_sprint / T_motion) (the sprint
 * motion plays it as is; the walking motion stretches it over its 0.517 s).
 * Initial state: a = e(t0); F~T the static equilibrium (fibre at rest) at
 * l_mt(q(t0)) (msk_muscle_static_equilibrium).
 *
 * Only muscles with a network <weights_dir>/<muscle>.h5 whose inputs are the
 * muscle's bodies' factors then its coordinates (as the static audit) are
 * compared; both runs integrate exactly that set. Joint moments are the sums
 * of R F_T over the compared muscles. */
#ifndef VALIDATOR_DYNAMICS_H
#define VALIDATOR_DYNAMICS_H

#include <stdint.h>
#include <stdio.h>

#include "figures.h"
#include "msk/kinematics.h"
#include "msk/mlp.h"
#include "msk/weights.h"
#include "msk/model.h"
#include "msk/motion.h"
#include "msk/muscle.h"
#include "msk/ode.h"

#define DYNAMICS_NMODEL 4
#define DYNAMICS_NMOTION 2
#define DYNAMICS_STREAM_MODEL 41

/* ---- the integrator, usable on its own (tests, later stages) ------------ */

/* A muscle's network with its input mapping: source[i] >= 0 is the factor
 * index body * 3 + axis, else coordinate -1 - source[i]. */
typedef struct dynamics_network {
    msk_mlp *net;
    int *source;
    msk_weights_meta *meta;   /* its training domain                    */
} dynamics_network;

/* l_mt (returned), the moment arms R (the muscle's coordinates) and v_mt of
 * model muscle `muscle`: from the core geometry in d (msk_geometry already
 * run at q, qdot) when nw is NULL, else from the network at (factors, q)
 * with v_mt = -R^T qdot. */
double dynamics_muscle_geometry(const msk_model *m, const msk_data *d, const dynamics_network *nw,
                                const double *factors, const double *q, const double *qdot, int muscle, double *R,
                                double *v_mt);

/* 1 when the network's inputs at (factors, q) lie outside its training
 * domain. */
int dynamics_network_outside(const dynamics_network *n, const double *factors, const double *q);

/* l_mt of every muscle of model s at q = 0 from the core geometry (l:
 * s->nmuscle values); MSK_FAIL when out of memory. */
int dynamics_lengths_at_zero(const msk_model *s, double *l);

/* l_mt of the network at the factors and q = 0 (every coordinate input 0),
 * the numerator or denominator of the paper's lambda (spec 3.2). */
double dynamics_network_length_at_zero(const dynamics_network *nw, const double *factors);

/* Excitation of model muscle `muscle` at time t. */
typedef double (*dynamics_excitation_fn)(void *user, int muscle, double t);

typedef struct dynamics_problem {
    const msk_model *model;          /* the scaled model (reference geometry,
                                        coordinates, muscle topology)        */
    const double *factors;           /* nbody x 3 (network inputs)           */
    int nmuscle;                     /* muscles integrated                   */
    const int *muscles;              /* their model indices                  */
    const msk_muscle_params *params; /* per integrated muscle                */
    /* Geometry source: NULL = reference; else per integrated muscle. */
    const dynamics_network *networks;
    /* Kinematics: the motion (splined q, qdot), or NULL for the constant
       pose q_const (qdot = 0; NULL = default pose). */
    const msk_motion *motion;
    const double *q_const;
    dynamics_excitation_fn excitation;
    void *excitation_user;
    /* Initial state per integrated muscle; NULL: a = e(t0), F~T static
       equilibrium. */
    const double *a0, *ft0;
    double t0, t1;
    int nsample;                     /* output times t0 .. t1, >= 2          */
    double rtol, atol, max_step;     /* <= 0: 1e-6, 1e-8, 1e-3 s             */
    /* Coordinates whose joint moments are summed (model indices). */
    int ncoord;
    const int *coords;
} dynamics_problem;

typedef struct dynamics_solver_stats {
    long steps, rhs, jac, lin_setups, err_fails, conv_fails;
    double seconds;
} dynamics_solver_stats;

/* The counters of a finished run (msk_ode_get_stats), seconds left as they
 * are; rhs includes the linear solver's right-hand-side evaluations. */
void dynamics_collect_stats(const msk_ode *ode, dynamics_solver_stats *st);

typedef struct dynamics_trace {
    int nsample, nmuscle, ncoord;
    double *time;                    /* nsample                              */
    double *a, *ft;                  /* nsample x nmuscle: states            */
    double *force;                   /* nsample x nmuscle: F_T = F~T F_iso (N) */
    double *l_mt, *v_mt;             /* nsample x nmuscle: the geometry used */
    double *moment;                  /* nsample x ncoord: sum R F_T (N m)    */
    int floored;                     /* samples at which a guard was active  */
    int *guarded;                    /* nmuscle: samples at which a guard of
                                        that muscle was active (muscle.h)    */
    dynamics_solver_stats stats;
} dynamics_trace;

int dynamics_integrate(const dynamics_problem *p, dynamics_trace *out, msk_error *err);
void dynamics_trace_free(dynamics_trace *t);

/* Loads <dir>/<muscle>.h5 and checks its inputs against the muscle's bodies
 * and coordinates. Returns 1 with *out filled, 0 with reason when the file
 * is absent, does not load or its inputs differ (a skipped muscle). */
int dynamics_network_load(const msk_model *generic, int muscle, const char *dir, dynamics_network *out,
                          char *reason, size_t reason_size);
void dynamics_network_free(dynamics_network *n);

/* ---- the audit ----------------------------------------------------------- */
typedef struct dynamics_stats {
    double rms, max;
} dynamics_stats;

typedef struct dynamics_config {
    int nmodel;                      /* 1..4 first models (default 4)        */
    int nmotion;                     /* 1..2 first motions (default 2)       */
    int nsample;                     /* per motion (default 200)             */
    double rtol, atol, max_step;     /* defaults 1e-6, 1e-8, 1e-3 s          */
    int nonly;                       /* > 0: only these muscles (names)      */
    const char *const *only;
} dynamics_config;

/* Defaults as documented above. */
void dynamics_config_default(dynamics_config *c);

typedef struct dynamics_case {
    int model, motion;
    dynamics_trace ref, net;         /* muscles: the compared set, in order  */
    dynamics_stats *force;           /* per compared muscle: |F_net - F_ref| (N) */
    dynamics_stats *force_rel;       /* the same / F_iso' of the model (reference run) */
    dynamics_stats *moment;          /* per compared coordinate (N m)        */
    double *f_iso;                   /* per compared muscle: F_iso' (reference lambda) */
    double *lambda_ref, *lambda_net; /* per compared muscle                  */
} dynamics_case;

typedef struct dynamics_muscle {
    int muscle;                      /* model index                          */
    int compared;
    char reason[512];                /* why not compared                     */
} dynamics_muscle;

typedef struct dynamics_result {
    int nmuscle;                     /* model muscles                        */
    dynamics_muscle *muscles;
    int ncompared;
    int *compared;                   /* model muscle indices                 */
    int ncoord;
    int *coords;                     /* compared coordinates (model order)   */
    int nmodel, nmotion;
    char model_names[DYNAMICS_NMODEL][32];
    double *factors;                 /* nmodel x nbody x 3                   */
    double k_mass[DYNAMICS_NMODEL];
    char motion_names[DYNAMICS_NMOTION][256];
    double motion_duration[DYNAMICS_NMOTION];
    dynamics_case cases[DYNAMICS_NMODEL * DYNAMICS_NMOTION]; /* model-major */
    dynamics_config config;
    uint64_t seed;
    double seconds;                  /* wall time of the whole run           */
    const msk_model *generic;        /* for names (not owned)                */
} dynamics_result;

/* The audit with the default configuration. motion_paths: walking, sprint
 * (the sprint motion supplies the excitations). */
int dynamics_kinematic(const msk_model *generic, const char *weights_dir, const char *const *motion_paths,
                       const char *muscle_parameters_tsv, uint64_t seed, dynamics_result *out, msk_error *err);
int dynamics_kinematic_config(const msk_model *generic, const char *weights_dir, const char *const *motion_paths,
                              const char *muscle_parameters_tsv, uint64_t seed, const dynamics_config *c,
                              dynamics_result *out, msk_error *err);
void dynamics_free(dynamics_result *r);

/* Case of (model, motion), or NULL. */
const dynamics_case *dynamics_get_case(const dynamics_result *r, int model, int motion);
/* Index of a model muscle in the compared set, -1 if not compared. */
int dynamics_compared_index(const dynamics_result *r, int muscle);

/* Summary as one JSON object: configuration and constants, models, skipped
 * muscles, per muscle and per coordinate statistics for every case, solver
 * statistics, and traces of the plotted muscles and coordinates of the
 * generic model. */
int dynamics_write_json(const dynamics_result *r, FILE *f);

/* PNG plots into out_dir (dynamics_*.png), appended to list (file names
 * relative to out_dir): per-muscle and per-coordinate RMS differences for
 * every model and motion, and tendon-force and hip / knee / ankle moment
 * traces (reference solid, network dashed) of the generic model. */
int dynamics_plots(const dynamics_result *r, const char *out_dir, figure_list *list, msk_error *err);

#endif
