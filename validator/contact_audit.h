/* contact_audit.h - the dynamic audit, part 3 (issue 13): the predictive
 * simulations' sprint model run forward in time with foot-ground contact,
 * reference geometry against the networks, on the generic body and on the
 * paper's two optimised bodies.
 *
 * Skeleton: core's msk_skeleton (msk/skeleton.h) of the generic model with
 * the paper's smooth shape rule (MSK_SHAPE_PAPER) under the body's factors
 * and the sprint floor (msk_contact_read, MSK_CONTACT_SPRINT,
 * contact_spheres.tsv). The pelvis is free: all 31 coordinates move. With
 * tau_ID(q, qdot, qddot) = M qddot + c - g - J^T f_contact from
 * msk_skeleton_eval and M from msk_skeleton_mass_matrix,
 *   M(q, s) qddot = tau_applied - tau_ID(q, qdot, 0, s)    (Cholesky)
 * i.e. tau_ID(q, qdot, qddot) = tau_applied: the spec's dynamics constraint
 * solved for qddot instead of imposed.
 *
 * Generalised forces applied (predictive-simulation.md section 5):
 *  - CONTACT_MUSCLE (coordinates of joint_limit_torques.tsv but mtp: hip x3,
 *    knee, ankle, subtalar per side, lumbar x3):
 *      sum_m R_mj F_T,m + tau_lim(q, qdot)     (tau_lim with its 0.1 damping);
 *  - CONTACT_MTP: tau_lim - k q - d qdot, the sprint's k = 40 N m/rad,
 *    d = 0.4 N m s/rad added to the limit torque (spec 5; the Simbody audit
 *    of skeleton.h uses the spring-damper instead). No muscle moment: the
 *    mtp moment arms of ext/flex dig/hal enter their l_mt, not the mtp balance;
 *  - CONTACT_PELVIS (the joint on ground): 0, no residual actuators;
 *  - CONTACT_ARM (every other coordinate: arm_flex/add/rot, elbow_flex per
 *    side): tau = 150 aArm - 0.1 qdot, daArm/dt = (eArm - aArm) / 0.035.
 *    eArm is a feed-forward defined here: the arm torque the sprint motion's
 *    own inverse dynamics needs on this body, as an activation, at the
 *    motion's rows t_i,
 *      a*_i = (tau_ID,arm(q_mo(t_i), qdot_mo(t_i), qddot_mo(t_i), s) + 0.1 qdot_mo) / 150,
 *    through a C2 cubic spline a*(t) (msk/motion.h's), led by the
 *    activation lag: eArm = a* + 0.035 d(a*)/dt, clamped to [-1, 1]; aArm(t0)
 *    = a*(t0). So aArm tracks a* and the arms follow the recorded swing as
 *    long as the trunk does (open loop: no feedback on the arm angles).
 *
 * Muscles: the De Groote 2016 states (a, F~T) of all muscles (msk/muscle.h,
 * explicit tendon dynamics) under the sprint motion's excitations
 * (msk/excitation.h). Parameters of the body (spec 3.2,
 * msk_muscle_scale_params): lambda = l_mt(s, q = 0) / l_mt(1, q = 0) from
 * the run's own geometry, k_mass = body_mass(s) / body_mass(1) from the
 * skeleton's output, c_m = 1, sigma from muscle_parameters.tsv. Geometry
 * (l_mt, R, v_mt = -R^T qdot): the core geometry (msk_geometry) of the
 * msk_scale'd body in the reference run, the vetted networks
 * (msk_mlp_geometry, inputs as trained: dynamics_network_load) in the network
 * run; a muscle without a loadable network uses the core geometry in both.
 *
 * States. The activations a (per muscle, De Groote 2016 activation dynamics
 * under e(t)) and aArm (under eArm(t)) depend on time alone, the same for
 * every run of a body: they are integrated once per body (CVODES BDF,
 * rtol CONTACT_DRIVE_RTOL, onto a grid CONTACT_DRIVE_STEP apart, read back
 * by cubic Hermite interpolation of values and rates, ~1e-9 off) and enter
 * the run as inputs. A run integrates
 *   y = [q (31), qdot (31), F~T per muscle]   (154 for Hamner_modified),
 * so the Newton matrices CVODES factorises are 154 x 154, not 254 x 254
 * (their dense LU is most of a run's time). Initial state: q, qdot of the
 * sprint motion's splines at t0, the pelvis raised or lowered by the body's lift (the frame
 * was recorded on the generic body: the lift puts the lowest contact sphere
 * of a scaled body as high above the floor as the generic body's; 0 for the
 * generic body); a = e(t0); F~T the static equilibrium at l_mt(q(t0)) of the
 * run's geometry; aArm = a*(t0). The same for both runs but for F~T. The
 * motion the runs are compared with carries the same lift.
 *
 * Solver: CVODES BDF (msk/ode.h), Newton with a dense direct solver and a
 * block Jacobian assembled here (CONTACT_JACOBIAN_BLOCK): the qddot rows are
 * M^-1 (d tau_applied/dx - d tau_ID/dx) with d tau_ID/d(q, qdot) the
 * skeleton's exact Jacobian at the solved qddot (so dM/dq qddot is included)
 * and d tau_applied/dx exact for the passive torques and for F~T; the
 * geometry's change with q (dl_mt/dq, dv_mt/dq, dR/dq) by forward
 * differences of the geometry, one crossed coordinate at a time; the tendon
 * force rates' partials in (F~T, l_mt, v_mt) by forward differences.
 * CVODES' own difference quotients (CONTACT_JACOBIAN_DQ) cost one
 * right-hand side per state instead.
 *
 * A run that fails (solver error, non-finite state) is not an audit error:
 * it keeps its samples up to the failure (NaN after), as in skeleton.h.
 *
 * Reported per body: per coordinate max |q_net - q_ref| (deg / mm) over the
 * common samples and over the meaningful horizon; how far the reference run
 * leaves the motion; the ground reaction forces of both runs (largest
 * difference); solver statistics and wall times. The meaningful horizon ends
 * at the first sample where the reference run's pelvis leaves the recorded
 * one by more than CONTACT_HORIZON_TRANSLATION or CONTACT_HORIZON_ROTATION:
 * beyond it the open-loop model no longer sprints (it falls), so it compares
 * the two geometries, not the motion. */
#ifndef VALIDATOR_CONTACT_AUDIT_H
#define VALIDATOR_CONTACT_AUDIT_H

#include <stddef.h>
#include <stdio.h>

#include "dynamics.h"
#include "figures.h"
#include "msk/error.h"
#include "msk/model.h"
#include "msk/skeleton.h"

#define CONTACT_NBODY 3                 /* generic, sprint-, marathon-optimised */
#define CONTACT_RUN_REFERENCE 1
#define CONTACT_RUN_NETWORK 2
#define CONTACT_ARM_GAIN 150.0          /* N m per unit arm activation (spec 5) */
#define CONTACT_ARM_TAU 0.035           /* s, arm activation time constant     */
#define CONTACT_DRIVE_STEP 1e-4          /* s, grid of the time-only states     */
#define CONTACT_DRIVE_RTOL 1e-10
#define CONTACT_DRIVE_ATOL 1e-12
#define CONTACT_HORIZON_TRANSLATION 0.05 /* m: pelvis off the motion ...        */
#define CONTACT_HORIZON_ROTATION 0.2618  /* rad (15 deg): ... or turned off it  */

typedef enum contact_kind {
    CONTACT_PELVIS = 0,   /* no actuator                                   */
    CONTACT_MUSCLE,       /* muscle moments + limit torque                 */
    CONTACT_MTP,          /* limit torque + the sprint's spring-damper     */
    CONTACT_ARM           /* torque actuator 150 aArm - 0.1 qdot           */
} contact_kind;

typedef enum contact_jacobian {
    CONTACT_JACOBIAN_BLOCK = 0,
    CONTACT_JACOBIAN_DQ
} contact_jacobian;

typedef struct contact_config {
    int nsample;                   /* output samples t0 .. t1 (default 101)  */
    double rtol, atol, max_step;   /* <= 0: 1e-6, 1e-8, 1e-3 s               */
    long max_steps;                /* per output interval (default 20000)    */
    double duration;               /* <= 0: the motion's; else t1 = t0 + it  */
    int nbody;                     /* the first 1..3 bodies (default 3)      */
    int runs;                      /* CONTACT_RUN_* bits (default both)      */
    contact_jacobian jacobian;
} contact_config;

void contact_config_default(contact_config *c);

/* Inputs; NULL paths take $MSK_SHARED (default ../shared)/reference/...:
 * contact_spheres.tsv, joint_limit_torques.tsv, muscle_parameters.tsv,
 * paper-models/sprint_optimised_segments.tsv and
 * paper-models/marathon_optimised_segments.tsv (factors[1], factors[2];
 * factors[0] is ignored: the generic body, all factors 1). */
typedef struct contact_inputs {
    const char *weights_dir;
    const char *sprint_motion;
    const char *spheres, *limits, *params;
    const char *factors[CONTACT_NBODY];
} contact_inputs;

/* 1 when m is the predictive simulations' model: it has the bodies of spec
 * 1.1 (those the factor tables and contact spheres name) and no coupled
 * coordinate. Else 0 with the reason in why: the audit is skipped (noted in
 * skeleton.json and the report), as for gait10dof18musc or Rajagopal2016. */
int contact_applies(const msk_model *m, char *why, size_t size);

/* ---- the model, usable on its own (tests) ------------------------------- */
/* What every run shares: the skeleton, motion, tables, networks and the
 * bodies (factors, scaled models, muscle parameters). Immutable once made. */
typedef struct contact_setup contact_setup;

contact_setup *contact_setup_create(const msk_model *generic, const contact_inputs *in, const contact_config *c,
                                    msk_error *err);
void contact_setup_destroy(contact_setup *s);
const msk_skeleton *contact_setup_skeleton(const contact_setup *s);
/* nbody x 3 factors of body b (row 0, ground, 1). */
const double *contact_setup_factors(const contact_setup *s, int body);
contact_kind contact_setup_kind(const contact_setup *s, int coordinate);

/* One run's ODE: body b, reference (network 0) or network geometry. Not
 * shared between threads. */
typedef struct contact_model contact_model;

contact_model *contact_model_create(const contact_setup *s, int body, int network, msk_error *err);
void contact_model_destroy(contact_model *cm);
int contact_model_size(const contact_model *cm);
/* The initial state (contact_model_size values). */
void contact_model_initial(contact_model *cm, double *y);
/* ydot = f(t, y): 0, or 1 when y is not finite or M is not positive
 * definite (CVODES then takes a smaller step). */
int contact_model_rhs(contact_model *cm, double t, const double *y, double *ydot);
/* tau_applied (ncoord) of the last contact_model_rhs. */
const double *contact_model_applied(const contact_model *cm);
/* The time-only inputs at t: muscle activations a (nmuscle), arm
 * activations (narm, arm coordinates in model order) and arm excitations
 * eArm(t); any pointer may be NULL. */
void contact_model_drive(contact_model *cm, double t, double *a, double *arm, double *arm_excitation);
/* The block Jacobian df/dy at (t, y) into J (n x n, row-major); as rhs. */
int contact_model_jacobian(contact_model *cm, double t, const double *y, double *J);

/* ---- the audit ------------------------------------------------------------ */
typedef struct contact_run {
    int requested;
    int complete;                  /* reached t1                             */
    double t_reached;
    int nvalid;                    /* samples 0 .. nvalid-1 are valid        */
    char failure[512];
    double *q;                     /* nsample x ncoord (rad, m; NaN after)   */
    double *grf;                   /* nsample x 6: right xyz, left xyz (N)   */
    int guarded;                   /* samples with a muscle guard active     */
    int outside;                   /* samples with some network's inputs
                                      outside its training domain            */
    double t_outside;              /* the first of them (NaN: none)          */
    dynamics_solver_stats stats;
} contact_run;

typedef struct contact_body {
    char name[32];                 /* "generic", "sprint-optimised", ...     */
    char key[32];                  /* "generic", "sprint_optimised", ...     */
    char factors_file[256];        /* "" for the generic body                */
    double body_mass, k_mass, height;
    double lift;                   /* m added to the pelvis height at t0     */
    contact_run ref, net;
    int ncommon;                   /* samples valid in both runs             */
    int nhorizon;                  /* samples before the reference run leaves
                                      the motion (its meaningful horizon)    */
    double t_horizon;              /* time of the last of them               */
    double *max_div;               /* ncoord: max |q_net - q_ref| (deg / mm)  */
    double *horizon_div;           /* ncoord: the same within the horizon    */
    double *motion_dev;            /* ncoord: max |q_ref - q_motion|         */
    double grf_diff[2];            /* per foot: max |GRF_net - GRF_ref| (N)  */
    double grf_diff_horizon[2];    /* the same within the horizon            */
    double grf_peak[2];            /* per foot: max |GRF_ref| (N)            */
} contact_body;

typedef struct contact_result {
    const msk_model *generic;      /* not owned                              */
    contact_config config;
    int skipped;                   /* not run: why in note                   */
    char note[512];
    char motion_name[256];
    double t0, t1, motion_duration;
    int ncoord, nmuscle, nnetwork, narm, nstate, nsphere;
    int vertical;                  /* the pelvis's vertical coordinate (-1)  */
    contact_kind *kind;            /* ncoord                                 */
    int *rotational;               /* ncoord: 1 deg, 0 mm                    */
    unsigned char *network;        /* nmuscle: 1 = network in network runs   */
    char (*reason)[256];           /* nmuscle: why not ("" if one)           */
    int nsample;
    double *time;
    double *motion_q;              /* nsample x ncoord: the recorded sprint  */
    int nbody;
    contact_body bodies[CONTACT_NBODY];
    double seconds;                /* wall time of the whole audit           */
} contact_result;

/* The audit; a model contact_applies rejects gives an empty result with
 * skipped = 1, the reason in note, and MSK_OK. */
int contact_audit(const msk_model *generic, const contact_inputs *in, const contact_config *c, contact_result *out,
                  msk_error *err);
void contact_free(contact_result *r);

/* The "contact" object of skeleton.json: configuration, modelling choices,
 * per body and coordinate divergences, GRF differences, solver statistics
 * and the traces (deg / mm, N) of both runs. */
int contact_write_json(const contact_result *r, FILE *f);

/* PNG plots into out_dir, appended to list: per body contact_angles_KEY.png
 * (right hip / knee / ankle flexion) and contact_grf_KEY.png (vertical GRF
 * of both feet), reference solid, network dashed. */
int contact_plots(const contact_result *r, const char *out_dir, figure_list *list, msk_error *err);

/* The report's paragraph and table (HTML) appended at html + strlen(html). */
void contact_html(const contact_result *r, char *html, size_t size);

#endif
