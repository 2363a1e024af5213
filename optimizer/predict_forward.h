/* predict_forward.h - a predictive solution checked by forward simulation
 * (issue 15): the skeleton, muscles and contact of the problem integrated
 * with CVODES (msk/ode.h: BDF, dense) from the solution's first state (node
 * 0: q, qdot, a, fT, aArm) under the solution's controls, and its drift from
 * the collocation trajectory over the half cycle.
 *
 * The model is the NLP's own (predict.c eval_node): the problem's skeleton
 * (paper shape rule, its contact set), muscle set (networks, sigma, slow
 * twitch, limit torques, the gait's mtp spring-damper), on the solution's
 * body: its factors and c_m (predict_solution_body: the problem's fixed
 * ones, or x's free ones).
 * State y = [q (31), qdot (31), a (92), fT (92), aArm (8)], SI units, and
 *   dq/dt    = qdot
 *   dqdot/dt = qddot from M(q) qddot = tau_applied - tau_ID(q, qdot, 0)
 *              (tau_ID: msk_skeleton_eval, contact included; M:
 *              msk_skeleton_mass_matrix; Cholesky), tau_applied as the NLP's
 *              joint equations impose it (spec 5): pelvis 0; muscle joints
 *              the muscle set's total_torque (sum R F_T + tau_lim); mtp
 *              total_torque (tau_lim + spring-damper) + res(t); arms
 *              150 aArm - 0.1 qdot
 *   da/dt    = adot_k            (the interval's control, constant in it)
 *   dfT/dt   = the root of the equilibrium residual (MSK_MP_RESIDUAL of
 *              msk_muscle_point) at (a, fT, l_mt, v_mt): its slope in
 *              dfT/dt is -(a fl fv' + 0.01) cos_a^2 (dvT/d dfT) / v_max' < 0
 *              for a > 0 (the 0.01 vMn fibre damping keeps it away from 0
 *              except at cos_a = 0), so one root; Newton with the point's
 *              tangent derivative inside a bracket that every iterate
 *              narrows (bisection when Newton leaves it or does not halve
 *              its step, rtsafe's rule: plain Newton oscillates on the
 *              asinh-shaped force-velocity curve), from the last root of
 *              that muscle, to |step| <= 1e-13 (1 + |dfT/dt|); an
 *              unconverged root is a right-hand side failure (CVODES
 *              retries with a smaller step). At cos_a = 0 (l_mt = l_T, the
 *              fibre perpendicular: tendon slack) the slope vanishes and
 *              d (dfT/dt) / d fT ~ -1/cos_a^2: the implicit model's
 *              singular point, an open-loop motion that reaches it stops
 *              there (stop_muscle)
 *   daArm/dt = (eArm_k - aArm) / 0.035
 * l_mt, v_mt = -R^T qdot of each muscle come from its vetted network exactly
 * as the muscle set evaluates them (same inputs, msk_mlp_geometry), lambda
 * and k_mass from msk_muscle_set_scaling; every right-hand side also
 * evaluates the muscle set itself at the root (its torques drive the
 * skeleton) and records the largest equilibrium residual it reports
 * (max_set_residual: the two evaluations agree when it is ~1e-13).
 *
 * The mtp reserve (sprint) is a per-collocation-point variable of the NLP;
 * here res(t) is piecewise linear through its values at the 3N collocation
 * times (constant on [0, tau_1 h], before the first point), so it is the
 * NLP's value at every collocation point, where the NLP imposes the joint
 * equations, and continuous in time.
 *
 * adot and eArm jump at mesh points, so each interval is integrated by its
 * own CVODES run (stop time at the interval's end, restarted from the state
 * reached); outputs at the 3N + 1 node times. The Jacobian given to CVODES
 * is analytic by default: d qddot / dy = -M^-1 d(tau_ID - tau_applied)/dy
 * (the skeleton's forward-mode Jacobian at the current qddot, the muscle
 * set's sparse one), d (dfT/dt) / dy = -(d res / dy) / (d res / d dfT) by
 * the implicit function theorem; CVODES' difference quotients on request.
 *
 * An open-loop simulation of running diverges (it has no feedback); the
 * report says how long the collocation solution is dynamically consistent:
 * per coordinate the largest |q_forward - q_collocation| and the first time
 * it exceeds a threshold (5 deg rotations, 50 mm translations by default;
 * linear between nodes), ground reaction force differences, the local
 * defect (the forward qddot and dfT/dt at the collocation states against
 * the NLP's slack values) and the solver's counters. */
#ifndef OPTIMIZER_PREDICT_FORWARD_H
#define OPTIMIZER_PREDICT_FORWARD_H

#include <stdio.h>

#include "msk/error.h"
#include "msk/ode.h"
#include "predict.h"

typedef struct predict_forward_options {
    double rtol, atol;              /* CVODES tolerances (1e-6, 1e-8)        */
    double max_step;                /* > 0: largest step (s); 0: none        */
    long max_steps;                 /* steps per output node (100000)        */
    int dq_jacobian;                /* 1: CVODES' difference quotients       */
    double threshold_rotation;      /* rad (5 deg)                           */
    double threshold_translation;   /* m (0.05)                              */
    /* wall-clock budget of the whole integration (s; 0: none; default 120):
       a converged solution integrates in seconds, a far-off iterate (a run
       stopped after a few iterations) can make CVODES crawl for hours; the
       integration then stops, and the report says so */
    double max_seconds;
} predict_forward_options;

void predict_forward_options_default(predict_forward_options *o);

typedef struct predict_forward_result {
    int nnode, nstate, nq, nm, narm, nres;
    double tf;
    predict_forward_options opt;
    double *t;                      /* nnode node times                      */
    double *y_fwd, *y_col;          /* nnode x nstate, physical; y_fwd NaN
                                       beyond the nodes reached              */
    double *qdd_fwd, *dft_fwd;      /* nnode x nq, nnode x nm: the forward
                                       right-hand side at the forward states
                                       (node 0: interval 0's)                */
    double *grf_fwd, *grf_col;      /* nnode x 6: grf_r[3], grf_l[3] (N)     */
    int nreached;                   /* nodes reached (node 0 always)         */
    int completed;                  /* integrated to tf                      */
    double t_reached;
    char message[512];              /* why it stopped early ("" if it did not) */
    /* Where it stopped early: the muscle closest to tendon slack (smallest
       |cos_a|, its cos_a and dfT/dt) and the coordinate with the largest
       |qddot| at the last state CVODES accepted (-1 if it did not stop).
       l_mt - l_T -> 0 (cos_a -> 0) is the implicit muscle's singular point:
       d (dfT/dt) / d fT ~ -1 / cos_a^2, a stiffness that goes to infinity,
       where CVODES' steps shrink to nothing. */
    int stop_muscle, stop_coord;
    double stop_cos, stop_dft, stop_qdd;
    /* the smallest cos_a of any muscle at the forward nodes, and its muscle */
    double min_cos;
    int min_cos_muscle;
    /* drift over the nodes reached */
    double *q_drift, *q_drift_t;    /* nq: max |q_fwd - q_col| (rad or m), its time */
    double *q_exceed_t;             /* nq: first time above the threshold, -1: never */
    double *q_final;                /* nq: q_fwd - q_col at the last node reached */
    double *qd_drift;               /* nq: max |qdot_fwd - qdot_col|         */
    double t_consistent;            /* first exceedance of any coordinate, -1: none */
    int first_exceeded;             /* its coordinate, -1                    */
    double a_drift, ft_drift, arm_drift;  /* max over muscles / arms and nodes */
    int a_drift_muscle, ft_drift_muscle;
    double grf_max[6], grf_rms[6];  /* |grf_fwd - grf_col| over the nodes (N) */
    double grf_peak_col;            /* max vertical force of the collocation (N) */
    double body_weight;             /* 75.2 k_mass g (N)                     */
    /* local defect at the collocation states, nodes 1 .. 3N */
    double *qdd_defect;             /* nq: max |qdd_fwd(x_n) - qdd_n| (rad/s^2 or m/s^2) */
    double dft_defect;              /* max |dfT/dt_fwd(x_n) - dfT/dt_n| (1/s) */
    /* solver */
    msk_ode_stats stats;            /* summed over the intervals             */
    long eq_solves, newton_iterations, newton_unconverged;
    int newton_max;
    double max_set_residual;        /* largest |muscle set residual| at a root */
    double seconds;
} predict_forward_result;

/* Integrates forward from x's node 0 under x's controls (x: NLP vector,
 * scaled as predict.h's) with the default options and fills out (free it
 * with predict_forward_result_free). An integration that stops early (the
 * solver fails once the open-loop motion has diverged) is a result, not an
 * error: out->completed = 0, out->message says why, the drift covers the
 * nodes reached. MSK_FAIL only for set-up failures (memory, a model with
 * couplers). */
int predict_forward_check(predict_problem *p, const double *x, predict_forward_result *out, msk_error *err);
/* The same with options o (NULL: predict_forward_options_default's). */
int predict_forward_check_opts(predict_problem *p, const double *x, const predict_forward_options *o,
                               predict_forward_result *out, msk_error *err);
void predict_forward_result_free(predict_forward_result *r);

/* The report as JSON (thresholds, per coordinate drift in deg or mm, muscles,
 * ground reaction forces, local defect, per-node maxima, solver counters).
 * Returns MSK_OK, MSK_FAIL on a write error. */
int predict_forward_write_json(const predict_forward_result *r, const predict_problem *p, FILE *f);

/* What `optimizer predict` does after writing a solution: the check of x
 * with options o (NULL: the defaults), OUT_DIR/forward.json written whole (msk_atomic),
 * OUT_DIR/forward_angles.png (hip, knee and ankle forward beside the
 * collocation trajectory), the summary line into summary (size bytes, for
 * report.html; may be NULL) and to log (NULL: none). MSK_FAIL only when the
 * check could not be set up or a file not written; an integration that
 * stopped early is in the report. */
int predict_forward_report(predict_problem *p, const double *x, const predict_forward_options *o, const char *out_dir,
                           FILE *log, char *summary, size_t size, msk_error *err);

/* x with the forward trajectory written in: states at the nodes reached,
 * qddot and dfT/dt slacks at the collocation nodes from the forward
 * right-hand side (tf, reserves and controls kept). A dynamically
 * consistent trajectory by construction (tests). */
void predict_forward_to_x(const predict_problem *p, const predict_forward_result *r, double *x);

/* ---- the right-hand side itself (tests, tools) ---------------------------- */
typedef struct predict_forward_model predict_forward_model;
predict_forward_model *predict_forward_model_create(predict_problem *p, const double *x, msk_error *err);
void predict_forward_model_destroy(predict_forward_model *m);
int predict_forward_nstate(const predict_forward_model *m);
/* y0 = x's node 0 (physical). */
void predict_forward_initial_state(const predict_forward_model *m, double *y0);
/* ydot at (t, y) with interval k's controls; 0, > 0 when not finite. */
int predict_forward_rhs(predict_forward_model *m, int k, double t, const double *y, double *ydot);
/* The analytic Jacobian d ydot / dy (nstate x nstate, row-major). */
int predict_forward_jacobian(predict_forward_model *m, int k, double t, const double *y, double *J);

#endif
