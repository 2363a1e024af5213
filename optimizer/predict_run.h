/* predict_run.h - `optimizer predict`: one predictive simulation solved and
 * written to a folder.
 *
 * OUT/ gets iterate.bin (the current iterate and the solve's phase, every 10
 * iterations and at the end; --resume starts from it in that phase), solution.bin, summary.json (task, status,
 * iterations, wall time, speed, final time, step length and frequency, body
 * mass, height, BMI, metabolic energy per half cycle and kcal for a
 * marathon, objective terms), motion.mot (the full gait cycle: the half
 * cycle and its mirror, degrees), grf.mot (ground reaction forces as an
 * OpenSim external-loads file), states.sto (activations and normalised
 * tendon forces), forward.json (the solution integrated forward with CVODES
 * from its first state under its controls, and how far it drifts from the
 * collocation trajectory: predict_forward.h), report.html with its plots.
 * Progress on stderr, one line per Ipopt iteration. */
#ifndef OPTIMIZER_PREDICT_RUN_H
#define OPTIMIZER_PREDICT_RUN_H

#include "msk/error.h"
#include "nlp.h"
#include "predict.h"

typedef struct predict_run_args {
    predict_config cfg;
    const char *out_dir;
    int max_iter;                    /* 0: no limit but Ipopt's 100000        */
    int resume;
    /* no solve: the outputs of the starting point (--guess SOLUTION or the
       --resume iterate), e.g. the report of a saved solution */
    int evaluate_only;
    /* no phase 1: MUMPS's pivot tolerance 1e-6 throughout (predict_run.c
       predict_solve) */
    int one_phase;
    /* non-NULL: at the end of the solve, the gradient of the Lagrangian
       per variable with Ipopt's multipliers into this TSV, and its largest
       entry per variable group on stderr (predict_kkt.c) */
    const char *kkt_report;
    /* the forward check's wall-clock budget (s); 0: its default, 120 */
    double forward_seconds;
} predict_run_args;

int predict_run(const predict_run_args *a, msk_error *err);

/* Ipopt's options of a predictive simulation: the authors' (spec 6.8) with
 * MUMPS's pivot tolerance held at 1e-6 (phase 2) or 1e-3 (phase 1: until
 * the objective stalls, predict_run.c), max_iter (0: 100000) iterations,
 * and, when warm (a start from a saved iterate or solution), the warm start
 * of nlp_options.warm_mu. No iteration callback. */
nlp_options predict_solver_options(int max_iter, int warm, int phase);

/* The KKT report of predict_run_args.kkt_report: x and its multipliers d. */
int predict_kkt_report(predict_problem *p, const double *x, const nlp_duals *d, const char *path, msk_error *err);

/* motion.mot, grf.mot, states.sto of solution x into out_dir. */
int predict_write_outputs(predict_problem *p, const double *x, const char *out_dir, msk_error *err);

/* report.html and its PNG plots (angles beside the initial guess, GRF,
 * activations, metabolic power) of solution x into out_dir, with the
 * forward check's summary line and forward_angles.png (forward NULL: no
 * such section). */
int predict_write_report(predict_problem *p, const double *x, const predict_summary *s, const char *status,
                         const char *forward, const char *out_dir, msk_error *err);

#endif
