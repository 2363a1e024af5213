/* predict_internal.h - the predictive problem's data shared by predict.c and
 * predict_guess.c (private to the optimizer). */
#ifndef OPTIMIZER_PREDICT_INTERNAL_H
#define OPTIMIZER_PREDICT_INTERNAL_H

#include "predict.h"

enum { ROLE_PELVIS = 0, ROLE_MUSCLE, ROLE_ARM, ROLE_MTP };

/* Radau IIA, degree 3 (spec 6.1). */
extern const double predict_tau[4];
extern const double predict_C[3][4];
extern const double predict_B[4];

#define PREDICT_NDIST 7

/* One collocation node's results (values, local Jacobian, objective term). */
typedef struct node_result {
    double *g;                       /* nrow_node path constraint values      */
    double *jac;                     /* node pattern values                   */
    double L;                        /* objective integrand at the node       */
    double *dL;                      /* nloc                                  */
    /* for reports */
    double terms[6];                 /* metabolic, activation, arm, acceleration, passive, control */
    double edot_total;               /* sum of the muscles' rates (W)         */
    double grf[12];
} node_result;

/* A periodicity row: x[end] = sign x[start] (spec 6.4). */
typedef struct periodic_row {
    int end, start;
    double sign;
} periodic_row;

/* Per-thread scratch. */
typedef struct thread_work {
    msk_skeleton_data *sd;
    msk_muscle_set_data *md;
    double *skel_out, *skel_jac;     /* skeleton outputs and dense Jacobian   */
    double *mus_x, *mus_out, *mus_jac;
    double *loc;                     /* nloc physical local values            */
    double *rowbuf;                  /* nrow_node x nloc, zero between nodes  */
    double *factors;                 /* nbody x 3: the node's body factors    */
    double *dk;                      /* 3 (nbody - 1): d k_mass / d factors   */
} thread_work;

struct predict_problem {
    predict_config cfg;
    msk_model *model;
    cap_networks nets;
    int have_nets;
    double *sigma, *slow;
    msk_passive_limit *limits;
    msk_contact_set *contact;
    msk_skeleton *sk;
    msk_muscle_set *ms;
    msk_skeleton_layout SL;
    msk_muscle_set_layout ML;
    predict_layout L;
    double *factors, *c_m;           /* nbody x 3, nmuscle                    */
    double k_mass, height;
    /* coordinates */
    int role[64];                    /* ROLE_* per coordinate                 */
    int arm_index[64];               /* -1 or 0..7                            */
    int mtp_index[64];               /* -1 or 0..1                            */
    int limited[64];                 /* has a limit torque                    */
    int arm_coord[8], mtp_coord[2];
    double q_scale[64], qd_scale[64], qdd_scale[64];
    int mirror_coord[64], antisym[64], mirror_muscle[256], mirror_arm[8];
    int tx, ty;                      /* pelvis_tx, pelvis_ty                  */
    int dist_body[PREDICT_NDIST][2]; /* pairs (b2 = -1: a one-sided toe bound) */
    /* task */
    double w_met, w_act, w_acc, w_arm, w_pas, speed;
    msk_passive_spring mtp;
    /* NLP vector */
    double *scale;                   /* nx: physical = scale x NLP value      */
    /* node pattern: local rows and columns */
    int nloc, nrow_node, node_nnz;
    int *node_row, *node_col;        /* node_nnz                              */
    int loc_q, loc_qd, loc_a, loc_ft, loc_arm, loc_qdd, loc_dft, loc_res, loc_s, loc_v, loc_adot, loc_earm;
    int volume_group[256];           /* free volume factor of each muscle     */
    int volume_slot[256];            /* its slot among the free ones          */
    double volume_total;             /* sum of the generic volumes V0         */
    int body_group[256];             /* free-factor group of each body (-1: none) */
    double generic_mass;             /* sum of the model's segment masses     */
    int *row_entry;                  /* nrow_node + 1: entries of each row    */
    /* evaluation */
    int nthread;
    thread_work *tw;
    node_result *nodes;              /* nnode (node 0 unused)                 */
    double *x_seen;                  /* the x the node results are for        */
    double *x_accepted;              /* the last x of a Jacobian: an iterate  */
    int have_results, have_jac;
    periodic_row *periodic;
    int nperiodic;
    nlp nlp;
};

/* Global index of local variable `loc` of collocation node n (1 .. 3N). */
int predict_local_global(const predict_problem *p, int n, int loc);
/* Slot of muscle i's free volume factor among the free ones (one per
 * left/right pair). */
int predict_volume_slot(const predict_problem *p, int i);
/* The body of solution x: factors (nbody x 3) and c_m (nmuscle) as the
 * problem's fixed ones, with the free ones taken from node 1 (tied at every
 * node). */
void predict_solution_body(const predict_problem *p, const double *x, double *factors, double *c_m);

/* Initial guess (spec 6.7) into x (NLP values). */
int predict_initial_guess(predict_problem *p, double *x, msk_error *err);

#endif
