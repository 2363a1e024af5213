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
#include "msk/muscles.h"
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
    msk_muscle_point_params *point; /* generic parameters for msk_muscle_point */
} cap_model;

/* sigma: specific tensions (Pa) of the generic model's muscles; c_m NULL for
 * all 1. lambda (networks at q = 0), k_mass and the scaled parameters come
 * from core (msk/muscle_scaling.h); lambda_ref is the reference geometry's
 * l_mt(s, 0) / l_mt(1, 0) for the reference-geometry solves. */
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

/* l_mt and R = -dl_mt/dq_c of muscles mus (nmus) at pose q (ncoord): from
 * the networks (use_net; cap_network_inputs checks the domain) or from the
 * reference geometry of cm->scaled. */
int cap_pose_geometry(const msk_model *g, const cap_networks *n, const cap_model *cm, const double *q, int c,
                      const int *mus, int nmus, int use_net, double *l_mt, double *R, msk_error *err);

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

/* ---- the paper's protocol (issue 16; predictive-simulation.md 9, the
 * authors' utilities.get_max_iso_torques) -----------------------------------
 * Left hip, knee and ankle, both directions, the coordinate swept over
 * [lo, hi] with one other coordinate held, every other coordinate 0. For the
 * muscles crossing the coordinate, with the predictive simulations' muscle
 * (msk_muscle_point: a, fT, dfT/dt = 0, c_m, l_mt, v_mt = 0, lambda, k_mass):
 *
 *   variables   a_m in [0, 1], fT_m in [0, 1e4] (the authors' bounds)
 *   constraints equilibrium residual of msk_muscle_point = 0
 *   objective   minimise 1e-2 (-s sum_m R_m F_T,m + 1e-4 sum_m a_m^2)
 *
 * F_T = fT F_iso', the authors' objective (s tau + 1e-4 sum a^2 with their
 * sign s = -ours) times 1e-2, which keeps its minimiser and puts Ipopt's
 * tolerances on values of ~1-10. The authors' problem has all 92 muscles;
 * a muscle not crossing the coordinate adds no torque and its optimum is
 * a = 0 with its own equilibrium, so it is left out. The problem separates
 * per muscle: a = 1 where s R > 0 (less where the muscle's force barely
 * grows with a: the 1e-4 a^2 term), the smallest feasible a elsewhere
 * (cap_paper_oracle). */
typedef struct cap_paper_dof {
    const char *coord;                 /* the swept coordinate              */
    const char *positive, *negative;   /* names of the directions           */
    double lo_deg, hi_deg;
    const char *held;                  /* the coordinate held ...           */
    double held_deg;                   /* ... at this angle                 */
} cap_paper_dof;
extern const cap_paper_dof cap_paper_dofs[];
extern const int cap_paper_ndof;

#define CAP_PAPER_ACTIVATION_WEIGHT 1e-4
#define CAP_PAPER_OBJECTIVE_SCALE 1e-2
#define CAP_PAPER_MAX_FORCE 1e4

typedef struct cap_paper_problem {
    int n;                             /* muscles crossing the coordinate   */
    int muscle[CAP_MAX_MUSCLES];
    double l_mt[CAP_MAX_MUSCLES], R[CAP_MAX_MUSCLES];
    double lambda[CAP_MAX_MUSCLES], c_m[CAP_MAX_MUSCLES], f_iso[CAP_MAX_MUSCLES]; /* f_iso: F_iso' */
    msk_muscle_point_params p[CAP_MAX_MUSCLES];
    double k_mass, sign;
    int outside;                       /* muscles outside their domain      */
    int a_adr, ft_adr;
    int rows[2 * CAP_MAX_MUSCLES], cols[2 * CAP_MAX_MUSCLES];
} cap_paper_problem;

/* The problem of dof d at the swept angle (rad), direction sign, geometry
 * from the networks (use_net, lambda_net) or the reference geometry of
 * cm->scaled (lambda_ref). */
int cap_paper_setup(cap_paper_problem *pp, const msk_model *g, const cap_networks *n, const cap_model *cm,
                    const cap_paper_dof *d, double angle, double sign, int use_net, msk_error *err);

/* Equilibrium residual of muscle j at (a, fT); dr_da, dr_dft may be NULL. */
double cap_paper_residual(const cap_paper_problem *pp, int j, double a, double ft, double *dr_da, double *dr_dft);

int cap_paper_nlp(cap_paper_problem *pp, nlp *p, msk_error *err);

/* Joint moment s sum R F_T at x (N m, positive in direction s). */
double cap_paper_moment(const cap_paper_problem *pp, const double *x);

/* The optimum muscle by muscle: fT(a) by bisection of the residual, a from
 * the first-order condition (N m, direction s); a, ft (n each) may be NULL. */
double cap_paper_oracle(const cap_paper_problem *pp, double *a, double *ft);

int cap_paper_solve(cap_paper_problem *pp, const nlp_options *o, double *capacity, nlp_result *r, msk_error *err);

#endif
