/* capacity.h - joint torque capacity of scaled models (issue 6; the paper's
 * Figs 2F and 3C), on the NLP layer of nlp.h.
 *
 * For one coordinate c at one pose (c = q_c, all other coordinates 0) and one
 * direction s = +-1, the muscles crossing c (c among their muscle
 * coordinates) give the NLP
 *
 *   variables   a_m in [0, 1], F~T_m in [f_T(0.9), 5]
 *   constraints F~T_m - cos(alpha_m) (a_m f_L(l~M_m) f_V(0) + f_PE(l~M_m)) = 0
 *               (static De Groote 2016 equilibrium: zero fibre velocity,
 *               l_M and alpha from l_mt and l~T = f_T^-1(F~T), kT = 35)
 *   objective   minimise -s sum_m R_m F_iso_m F~T_m
 *
 * with l_mt and R = -dl_mt/dq either from the networks (R their exact
 * derivative) or from the reference geometry (core path.h on the scaled
 * model). Other joints' moments are free, so the optimum is known in closed
 * form: a_m = 1 where s R_m > 0, a_m = 0 elsewhere, F~T_m the static
 * equilibrium there (msk_muscle_static_equilibrium) - the test oracle. */
#ifndef MSK_OPTIMIZER_CAPACITY_H
#define MSK_OPTIMIZER_CAPACITY_H

#include <stdio.h>

#include "msk/mlp.h"
#include "msk/model.h"
#include "msk/muscle.h"
#include "msk/weights.h"
#include "nlp.h"
#include "vetted.h"

/* ---- vetted networks of a model ---------------------------------------- */
typedef struct cap_networks {
    int nmuscle;
    msk_mlp **net;          /* nmuscle; NULL when not vetted                */
    int **source;           /* per muscle and input: body*3+axis, or -1-c  */
    char (*reason)[256];    /* why a muscle has no network                  */
    msk_weights_meta **meta; /* nmuscle: of each network (its domain)       */
    int allow_extrapolation; /* inputs outside a domain: warn, not refuse   */
    long *nextrapolated;     /* network evaluations outside their domain    */
} cap_networks;

/* Reads DIR/vetted.json and loads every vetted network of the model's
 * muscles whose file has the vetted SHA-256. A weights file that differs from
 * its vetted SHA-256 is an error naming the muscle; a missing vetted.json is an
 * error; vetted.json made for another model (model_sha256) is an error.
 * Unvetted muscles get net NULL and a reason. */
int cap_networks_load(cap_networks *n, const msk_model *g, const char *model_path, const char *dir,
                      msk_error *err);
void cap_networks_free(cap_networks *n);

/* Network inputs of muscle i for factors f (nbody x 3) and pose q (ncoord),
 * checked against the network's training domain: outside it, an error
 * naming the model (what), muscle, input, value and domain, unless
 * n->allow_extrapolation (then counted in *n->nextrapolated). */
int cap_network_inputs(const cap_networks *n, int i, const double *f, const double *q, double *x, const char *what,
                       msk_error *err);

/* ---- a scaled model and its muscle parameters (muscle_params.c) --------- */
typedef struct cap_model {
    char name[64];
    double *factors;             /* nbody x 3                               */
    msk_model *scaled;           /* msk_scale(generic, factors), masses unnormalised */
    double body_mass, k_mass, height, bmi;
    double *c_m;                 /* nmuscle volume factors (1: untrained)   */
    double *lambda_net, *lambda_ref; /* NaN where no network                */
    msk_muscle_params *p_net, *p_ref;
    double *volume, *mass;       /* from the network parameters (ref where none) */
} cap_model;

/* sigma: specific tensions (Pa) of the generic model's muscles; c_m NULL for
 * all 1. */
int cap_model_build(cap_model *cm, const msk_model *g, const cap_networks *n, const char *name,
                    const double *factors, const double *c_m, const double *sigma, msk_error *err);
void cap_model_free(cap_model *cm);

/* Height (1.30 x (y of humerus_r origin - y of toes_r origin) at the default
 * pose) of a model. */
double cap_height(const msk_model *m);

/* `muscle factor` rows (header) into c_m (nmuscle, filled with 1 first). */
int cap_read_volumes(const msk_model *g, const char *path, double *c_m, msk_error *err);

/* ---- one capacity problem ------------------------------------------------ */
#define CAP_MAX_MUSCLES 128

typedef struct cap_problem {
    int n;                       /* muscles crossing the coordinate         */
    int muscle[CAP_MAX_MUSCLES];
    double l_mt[CAP_MAX_MUSCLES], R[CAP_MAX_MUSCLES];
    msk_muscle_params p[CAP_MAX_MUSCLES];
    double sign;                 /* +1: positive direction of q            */
    double fv0;
    int a_adr, ft_adr;           /* variable blocks                         */
    int *rows, *cols;            /* Jacobian structure (2 n)                */
} cap_problem;

/* Muscles of g crossing coordinate c (indices into out, at most max). */
int cap_crossing(const msk_model *g, int c, int *out, int max);

/* Geometry and parameters for coordinate c at q_c = value: from the
 * networks (use_net) or from the reference geometry of cm->scaled. */
int cap_problem_setup(cap_problem *cp, const msk_model *g, const cap_networks *n, const cap_model *cm,
                      int c, double value, double sign, int use_net, msk_error *err);

/* The NLP of the problem (cp must outlive p). */
int cap_problem_nlp(cap_problem *cp, nlp *p, msk_error *err);
void cap_problem_free(cap_problem *cp);

/* Joint moment s sum R F_iso F~T at x (N m, positive in direction s). */
double cap_moment(const cap_problem *cp, const double *x);

/* Closed-form optimum (N m, in direction s); a and ft (n each, may be NULL)
 * receive it. */
double cap_oracle(const cap_problem *cp, double *a, double *ft);

/* Solves with Ipopt: capacity (N m, direction s), result. */
int cap_solve(cap_problem *cp, const nlp_options *o, double *capacity, nlp_result *r, msk_error *err);

/* ---- the degrees of freedom evaluated ------------------------------------ */
typedef struct cap_dof {
    const char *coord;
    const char *positive, *negative;   /* names of the directions           */
} cap_dof;
extern const cap_dof cap_dofs[];
extern const int cap_ndof;

#endif
