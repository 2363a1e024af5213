/* predict.h - the paper's predictive sprint and marathon simulations by
 * direct collocation (predictive-simulation.md section 6), on the core
 * skeleton (msk/skeleton.h) and muscles (msk/muscles.h) with the vetted
 * networks.
 *
 * Half a gait cycle, N intervals of h = tf / N, Radau collocation of degree 3
 * (points tau = 0, 0.155, 0.645, 1), states q, qdot (31 each), a, fT (92
 * each), aArm (8) at the 3N + 1 nodes (node 3k is mesh point k, nodes 3k + 1,
 * 3k + 2 the interior collocation points; node 3k + 3 is both the interval's
 * last collocation point and mesh point k + 1, which is the authors'
 * continuity constraint x_(k+1)0 = x_k3 solved for one variable), slack
 * controls qdd (31), dfT/dt (92) and, in the sprint, the mtp reserves (2)
 * at the 3N collocation nodes, and per interval adot (92) and eArm (8); tf.
 * Every variable is scaled (NLP value = physical / scale, spec 6.2); q
 * bounds are the spec's intersected with the networks' training domains.
 * Constraints per interval and collocation point: the collocation equations
 * of every state (divided as in spec 6.1); per collocation node the 92
 * equilibrium residuals, the 31 joint equations (spec 5: pelvis tau = 0,
 * muscle joints tau - (sum R F_T + tau_lim) = 0, arms tau/150 - (aArm -
 * 0.1 qdot/150) = 0, mtp tau/60 - (res + tau_lim - k q - d qdot)/60 = 0),
 * the activation-dynamics bounds (2 x 92) and 7 distance constraints; the
 * periodicity of spec 6.4 and the speed (marathon v = 3.33, sprint v >= 7.5).
 * Objective spec 6.5 (marathon J/D, sprint (J/D - 100 v^2)/1000). Exact
 * first derivatives throughout (the skeleton's forward-mode Jacobian, the
 * muscle set's sparse one, the collocation's linear algebra); Ipopt with a
 * limited-memory Hessian. */
#ifndef OPTIMIZER_PREDICT_H
#define OPTIMIZER_PREDICT_H

#include <stdio.h>

#include "capacity.h"
#include "msk/contact.h"
#include "msk/muscles.h"
#include "msk/skeleton.h"
#include "nlp.h"

typedef enum predict_task { PREDICT_SPRINT = 0, PREDICT_MARATHON } predict_task;

/* spec 6.7's initial guess, in $shared/motions/ */
#define PREDICT_DEFAULT_GUESS "IK_average_sprinting_HGC_mtp.mot"

typedef struct predict_config {
    predict_task task;
    int mesh;                        /* N (default 50)                        */
    const char *model_path, *weights_dir, *shared_dir;
    const char *guess_motion;        /* NULL: $shared/motions/PREDICT_DEFAULT_GUESS */
    const double *factors;           /* nbody x 3 (NULL: all 1)               */
    const double *c_m;               /* nmuscle volume factors (NULL: all 1)  */
    int threads;                     /* OpenMP threads for the points (0: default) */
    /* spec 6.6: 12 free factors (pelvis = torso = arms, femur, tibia, foot;
       x y z each, left = right) as variables at every collocation point,
       tied, in [0.8, 1.2], with the height fixed (height; 0: 1.81 m for the
       sprint, 1.76 m for the marathon) and the BMI in [17.5, 25.5] */
    int shape_free;
    double height;
    /* spec 6.6 "strength training": c_m in [1, 1.2] per muscle pair (right =
       left twin) as variables at every collocation point, tied, with the
       total volume sum k_mass c_m V0 / sum V0 in [0.95, 1.05] */
    int volume_free;
    /* issue 16's surrogate check: the scaled model's exact geometry
       (msk/native_geometry.h) in place of the networks; the q bounds stay
       the networks' (the same problem, another geometry) */
    int native_geometry;
} predict_config;

#define PREDICT_NSTATE_MAX 256

/* Where a node's or an interval's variables start in x, per group. */
typedef struct predict_layout {
    int N, nnode;                    /* nnode = 3N + 1                        */
    int nq, nm, narm, nres;          /* 31, 92, 8, 2 (sprint) or 0            */
    int nstate, nslack, nctrl;       /* per node / per collocation node / per interval */
    int tf;                          /* index of tf                           */
    int state0, slack0, ctrl0;       /* first state, slack, control variable  */
    /* offsets inside a node's states: q, qd, a, ft, aarm; slack: qdd, dft, res;
       interval controls: adot, earm */
    int s_q, s_qd, s_a, s_ft, s_arm;
    int c_qdd, c_dft, c_res, c_s, c_v;
    int nfree;                       /* free factors per collocation node (12 or 0) */
    int nvol;                        /* free volume factors per node (pairs or 0)    */
    int u_adot, u_earm;
    int nx;
} predict_layout;

typedef struct predict_problem predict_problem;

/* Reads the model, the vetted networks, the tables of $shared/reference,
 * builds the skeleton, the muscle set, the bounds, scales and the initial
 * guess, and the NLP (constraint blocks and objective). */
predict_problem *predict_create(const predict_config *c, msk_error *err);
void predict_destroy(predict_problem *p);

const nlp *predict_nlp(const predict_problem *p);
const predict_layout *predict_get_layout(const predict_problem *p);

/* Physical value of variable i of the NLP vector x (scale applied). */
double predict_physical(const predict_problem *p, const double *x, int i);

/* The last iterate Ipopt accepted (where it last asked for a Jacobian). */
const double *predict_accepted(const predict_problem *p);

/* Quantities of a solution x for reports: speed D / tf (m/s), tf, step
 * length D, body mass 75.2 k_mass, the objective's terms (spec 6.5), the
 * metabolic energy per half cycle (J) and kcal for a marathon (spec 4), the
 * total muscle volume against the generic one. */
typedef struct predict_summary {
    double speed, tf, step_length, frequency, body_mass, height, bmi;
    double objective, J, J_metabolic, J_activation, J_arm, J_acceleration, J_passive, J_control;
    double energy_muscle, energy_basal, kcal, kcal_muscle;
    double volume_ratio;             /* sum k_mass c_m V0 / sum V0 (spec 6.6) */
} predict_summary;
void predict_summarise(predict_problem *p, const double *x, predict_summary *s);

#endif
