/* table1.h - `optimizer table1`: the paper's ten simulations (spec 7) in
 * dependency order (sim5/sim6 load the factors sim3/sim4 found, sim9/sim10
 * the volume factors of sim7/sim8), independent cases in parallel processes
 * (jobs at a time), each resumable: a case whose summary.json says
 * Solve_Succeeded or Solved_To_Acceptable_Level is kept, any other is
 * resumed from its iterate. OUT/<case>/ holds each case's predict outputs
 * and log.txt; OUT/table1.tsv and table1.md put every case beside the
 * authors' values (spec 8), with status, iterations and wall time. With
 * also_published, sim5 and sim6 are solved a second time with the factor
 * sets the authors actually loaded (OUT/sim5_published, sim6_published). */
#ifndef OPTIMIZER_TABLE1_H
#define OPTIMIZER_TABLE1_H

#include "msk/error.h"

typedef struct table1_args {
    const char *model_path, *weights_dir, *shared_dir, *out_dir;
    int mesh, jobs, max_iter, also_published;
    int report_only;                 /* --evaluate: tables and report of what is on disk, no solve */
    const char *cases;               /* --cases a,b,...: run only these (NULL: all); the table has all */
} table1_args;

int table1_run(const table1_args *a, msk_error *err);

#endif
