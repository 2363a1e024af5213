/* skeleton.h - the dynamic audit, part 2 (issue 5): forward dynamics of the
 * skeleton under its muscles, with the reference geometry and with the
 * networks, and how far the joint angles drift apart.
 *
 * The generic model as a Simbody system (simbody_shim.h) with the pelvis
 * welded to ground at the sprint motion's first-frame pelvis pose; the other
 * 25 coordinates (legs, lumbar, arms) are free. From the sprint motion's
 * first state (q, qdot of its C2 splines at t0) the skeleton and the De
 * Groote 2016 states (a, F~T) of all 92 muscles (msk/muscle.h) are integrated
 * together under the motion's `<muscle>/activation` excitations
 * (msk/excitation.h: clamped to [0, 1], held at the last row beyond the
 * motion):
 *   states  y = [q_free, qdot_free, (a, F~T) per muscle]  (50 + 184 = 234)
 *   qddot   = Simbody forward dynamics (gravity m->gravity) under
 *   tau_k   = sum_m R_mk F_T,m + tau_passive,k(q_k, qdot_k)
 * with F_T = F~T F_iso and, per muscle, l_mt, R and v_mt = -R^T qdot from
 * the run's geometry source: the core geometry (msk_geometry) in the
 * reference run; the network (msk_mlp_geometry) in the network run, except
 * for muscles without a loadable network (dynamics_network_load), which use
 * the core geometry in both runs and are listed. Muscle parameters are those
 * of the kinematic audit (dynamics.h) for the generic model: lambda = 1,
 * k_mass = 1, c_m = 1, sigma from muscle_parameters.tsv.
 *
 * Passive joint torques (reference-implementation.md; msk/passive.h):
 *  - the coordinates of joint_limit_torques.tsv except mtp:
 *      tau = k1 exp(k2 (q - theta_upper)) + k3 exp(k4 (q - theta_lower)) - 0.1 qdot;
 *  - mtp_angle_r / _l (also in the TSV): the sprint's mtp spring-damper
 *    INSTEAD of the limit torque and of the 0.1 damping:
 *      tau = -40 q - 0.4 qdot (N m/rad, N m s/rad);
 *  - every other free coordinate (the arms: no muscle crosses them, and they
 *    are not in the TSV): tau = -0.1 qdot. The arms are not welded (the shim
 *    welds only the joints on ground): they swing under gravity and damping,
 *    identically in both runs but for the coupling through the trunk.
 *
 * Initial state: q, qdot of the free coordinates from the motion at t0;
 * a = e(t0); F~T the static equilibrium at l_mt(q(t0)) of the run's own
 * geometry (msk_muscle_static_equilibrium), as in the kinematic audit.
 *
 * Solver: CVODES BDF through msk/ode.h, Newton with a dense direct solver
 * and CVODES' own difference-quotient Jacobian, rtol 1e-6, atol 1e-8, max
 * step 1e-3 s.
 * A run that fails (solver error, non-finite state) is not an audit error:
 * it keeps its samples up to the failure (NaN after), its t_reached and the
 * solver's message; the divergence is taken over the samples both runs have.
 *
 * Divergence: per free coordinate max_t |q_net(t) - q_ref(t)| over the
 * output samples, and at the last common sample; rotational coordinates in
 * degrees (with the pelvis welded every free coordinate of Hamner_modified is
 * rotational; a translational one would be reported in mm). */
#ifndef VALIDATOR_SKELETON_H
#define VALIDATOR_SKELETON_H

#include <stdio.h>

#include "dynamics.h"
#include "figures.h"
#include "msk/error.h"
#include "msk/model.h"

#define SKELETON_RUN_REFERENCE 1
#define SKELETON_RUN_NETWORK 2

typedef struct skeleton_config {
    int nsample;                   /* output samples t0 .. t1 (default 101)   */
    double rtol, atol, max_step;   /* <= 0: 1e-6, 1e-8, 1e-3 s               */
    int runs;                      /* SKELETON_RUN_* bits (default both)     */
    /* Test switch: no muscle force at all. Excitations 0, a and F~T start at
       0 and their rates are 0, so F_T = 0 throughout: the skeleton moves
       under gravity and the passive torques alone. */
    int zero_muscles;
} skeleton_config;

void skeleton_config_default(skeleton_config *c);

typedef struct skeleton_run {
    int requested;                 /* this run was asked for                 */
    int complete;                  /* reached t1                             */
    double t_reached;              /* last sample time reached               */
    int nvalid;                    /* samples 0 .. nvalid-1 are valid        */
    char failure[512];             /* why it stopped early ("" if complete)  */
    double *q, *qdot;              /* nsample x nfree (rad, rad/s; NaN after
                                      a failure)                             */
    double *a, *ft;                /* nsample x nmuscle                      */
    int guarded;                   /* samples at which a muscle guard was
                                      active (msk/muscle.h)                  */
    int outside;                   /* samples at which some network's inputs
                                      left its training domain (network run) */
    dynamics_solver_stats stats;   /* steps, rhs (incl. Jacobian), jac, ...,
                                      wall seconds of this run               */
} skeleton_run;

typedef struct skeleton_result {
    const msk_model *generic;      /* not owned                              */
    skeleton_config config;
    char motion_name[256];
    double t0, t1;                 /* integrated interval                    */
    double motion_duration;
    int nfree;
    int *free_coords;              /* nfree model coordinate indices         */
    int *rotational;               /* nfree: 1 rotational (deg), 0 mm        */
    double *q_fixed;               /* ncoord: the welded pelvis pose (and the
                                      whole first frame)                     */
    int nmuscle;
    int nnetwork;                  /* muscles with surrogate geometry        */
    unsigned char *network;        /* nmuscle: 1 = network in the network run */
    char (*reason)[256];           /* nmuscle: why no network ("" if one)    */
    int nsample;
    double *time;                  /* nsample                                */
    skeleton_run ref, net;
    int ncommon;                   /* samples valid in both runs             */
    double *max_div;               /* nfree: max |q_net - q_ref| (deg / mm)  */
    double *final_div;             /* nfree: at sample ncommon - 1           */
    double *div_time;              /* nsample: max over the rotational free
                                      coordinates of |dq| (deg), NaN beyond
                                      ncommon                                 */
    double *motion_dev;            /* nfree: max over the reference run's valid
                                      samples of |q_ref - q_motion| (deg / mm):
                                      how far the open-loop simulation (no
                                      ground contact, pelvis welded) leaves the
                                      recorded sprint, for scale               */
    double seconds;                /* wall time of the whole audit           */
} skeleton_result;

/* The audit with the default configuration on the generic model.
 * duration <= 0: the motion's duration; otherwise t1 = t0 + duration. */
int skeleton_audit(const msk_model *generic, const char *weights_dir, const char *sprint_motion,
                   const char *joint_limits_tsv, const char *muscle_parameters_tsv, double duration,
                   skeleton_result *out, msk_error *err);
int skeleton_audit_config(const msk_model *generic, const char *weights_dir, const char *sprint_motion,
                          const char *joint_limits_tsv, const char *muscle_parameters_tsv, double duration,
                          const skeleton_config *c, skeleton_result *out, msk_error *err);
void skeleton_free(skeleton_result *r);

/* Index of model coordinate k among the free coordinates, or -1. */
int skeleton_free_index(const skeleton_result *r, int k);

/* skeleton.json: configuration, modelling choices, pelvis pose, muscles
 * without networks, per-coordinate divergence, solver statistics and the
 * traces (deg) of every free coordinate in both runs. */
int skeleton_write_json(const skeleton_result *r, FILE *f);
/* The same with the contact audit's object (contact_audit.h) as key
 * "contact" (contact NULL: none). */
struct contact_result;
int skeleton_write_json_with(const skeleton_result *r, const struct contact_result *contact, FILE *f);

/* PNG plots into out_dir, appended to list: skeleton_angles_r.png and
 * skeleton_angles_l.png (hip / knee / ankle flexion, reference solid,
 * network dashed) and skeleton_divergence.png (max over coordinates of
 * |dq| in deg against time). */
int skeleton_plots(const skeleton_result *r, const char *out_dir, figure_list *list, msk_error *err);

/* What the validator calls: the audit (default configuration, the motion's
 * duration) on the generic model and the contact audit (contact_audit.h,
 * default configuration: three bodies), out_dir/skeleton.json (the contact
 * audit under "contact"), the plots of both, and their paragraphs (HTML) for
 * the report in html. joint_limits_tsv and
 * muscle_parameters_tsv may be NULL for $MSK_SHARED/reference/... (default
 * ../shared). */
int skeleton_report(const msk_model *generic, const char *weights_dir, const char *sprint_motion,
                    const char *joint_limits_tsv, const char *muscle_parameters_tsv, const char *out_dir,
                    figure_list *list, char *html, size_t html_size, msk_error *err);

#endif
