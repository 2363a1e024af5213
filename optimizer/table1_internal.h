/* table1_internal.h - the ten cases of `optimizer table1` and what the
 * authors published about them (predictive-simulation.md sections 7-8),
 * shared by the runner (table1.c) and the report (table1_report.c). */
#ifndef OPTIMIZER_TABLE1_INTERNAL_H
#define OPTIMIZER_TABLE1_INTERNAL_H

#include <stdio.h>

#include "msk/model.h"
#include "predict.h"
#include "table1.h"

typedef struct table1_case {
    const char *name, *authors_case;
    predict_task task;
    int shape_free, volume_free;
    int depends;                     /* case whose result it loads, or -1     */
    const char *loads;               /* "scales.tsv" or "volumes.tsv"         */
    /* the authors' results (spec 8) */
    double v, tf, L, mass, h, bmi, kcal, wall_h;
    int iterations;
    const char *status;
    /* issue 16's surrogate check: the case `depends` re-solved on the
       native geometry, warm-started from its solution (authors' values:
       those of that case, for comparison only) */
    int native;
    /* case whose solution is the initial guess (NULL: spec 6.7's guess):
       the sprint cross-evaluations start from sim1's sprint, not from
       spec 6.7's walking-speed guess, where sim6 stalled infeasible */
    const char *guess_from;
} table1_case;

/* The ten cases in the paper's order (sim1..sim10), then sim3 and sim4
 * re-solved on the native geometry (sim3_native, sim4_native); *n
 * receives 12. */
const table1_case *table1_cases(int *n);

/* Name of the case whose solution is c's initial guess (a native re-solve:
 * the network solution it checks), or NULL for spec 6.7's guess. */
const char *table1_guess_from(const table1_case *c);

/* Factor groups of spec 6.6 (pelvis = torso = arms, femur, tibia, foot):
 * the bodies of group g, NULL-terminated. */
const char *const *table1_group_bodies(int g);
#define TABLE1_NGROUP 4

/* Directory of case `name` (with "_published" appended when published). */
void table1_case_dir(const table1_args *a, const char *name, int published, char *buf, size_t size);

/* A number of OUT/<case>/summary.json (NaN when absent) and its status
 * ("" when none). */
double table1_summary_number(const char *dir, const char *key);
void table1_summary_status(const char *dir, char *status, size_t size);
/* Iterations and seconds summed over every run of the case in dir (a
 * resumed case has several), from its log.txt's progress lines; NaN and
 * *runs = 0 without them. */
void table1_case_totals(const char *dir, double *iterations, double *seconds, int *runs);
/* 1 for a status that counts as solved (Solve_Succeeded, Solved_To_Acceptable_Level). */
int table1_finished(const char *status);
/* OUT/<case>/<file> when the case finished, else "". */
void table1_finished_file(const table1_args *a, const char *name, const char *file, char *buf, size_t size);
/* The authors' optimal volume factor of a muscle (spec 8; left = right):
 * case 18 = sim7 (marathon 0), case 17 = sim8 (marathon 1). */
double table1_authors_volume(int marathon, const char *muscle);

/* The paper's findings (its Results: +17 % sprint speed for sim3, -36 %
 * marathon energy for sim4, +9.2 % for sim7, -1.5 % for sim8, ...): each
 * case's speed or marathon kcal relative to the generic case of its task
 * (sim1 or sim2), ours from the summaries (NaN unless both cases finished)
 * beside the authors' from spec 8. */
typedef struct table1_finding {
    const char *name, *base; /* the case and the generic case it is set against */
    const char *quantity;    /* "speed" (m/s) or "marathon_kcal"                 */
    const char *what;        /* what the paper says it shows                     */
    double ours, ours_base, authors, authors_base;
    double ours_change, authors_change; /* % of the base case */
} table1_finding;
#define TABLE1_NFINDING 8
/* v printed with format f into buf, or "-" when v is not finite (a number
 * of a case not run or unfinished). */
void table1_format(char *buf, size_t size, const char *f, double v);
void table1_findings(const table1_args *a, table1_finding f[TABLE1_NFINDING]);

/* table1.html's capacity section (table1_capacity.c): joint torque
 * capacity with the paper's protocol (spec 9) of the optimised bodies
 * (sim3, sim4 and the authors' cases 12, 14; sim7, sim8 and cases 18, 17)
 * beside the generic one, from `optimizer capacity` run into
 * OUT/capacity_shape and OUT/capacity_volumes; what cannot be evaluated
 * is said on the page and on stderr. */
void table1_capacity_section(const table1_args *a, const msk_model *g, FILE *o);

/* table1.html with its figures in OUT (table1_report.c): every case beside
 * the authors', the optimal factors and volume factors beside theirs, the
 * optimised bodies drawn, the volume factors as bars, the gait of each
 * optimum against the generic one. Parts whose cases have not finished say
 * so. */
int table1_write_html(const table1_args *a, int published, msk_error *err);

#endif
