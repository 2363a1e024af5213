/* mumps_order - MUMPS's ordering, the best of several Scotch seeds (header). */
#define _GNU_SOURCE
#include "mumps_order.h"

#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <scotch/scotch.h>

static int order_seeds = 1;
static int last_seed;
static double last_flops;

void mumps_order_set_seeds(int seeds) { order_seeds = seeds > 1 ? seeds : 1; }

void mumps_order_last(int *seed, double *flops)
{
    *seed = last_seed;
    *flops = last_flops;
}

static mumps_order_entry *mumps_library(void)
{
    static mumps_order_entry *entry;
    if (!entry) *(void **)&entry = dlsym(RTLD_NEXT, "dmumps_c");
    return entry;
}

/* The k-th seed tried: 1 (Scotch's own start), then 2, 4, 6, ...: seeds 2j
 * and 2j + 1 gave the same orderings (measured on the sprint's KKT). */
static int scotch_seed(int k) { return k == 1 ? 1 : 2 * (k - 1); }

static void analyse(mumps_order_entry *mumps, DMUMPS_STRUC_C *id, int k)
{
    SCOTCH_randomSeed(scotch_seed(k));
    SCOTCH_randomReset();
    mumps(id);
}

/* ICNTL(7): 3 is Scotch, 7 MUMPS's automatic choice (Scotch here). */
static int orders_with_scotch(const DMUMPS_STRUC_C *id) { return id->icntl[6] == 3 || id->icntl[6] == 7; }

void dmumps_c(DMUMPS_STRUC_C *id)
{
    mumps_order_entry *mumps = mumps_library();
    if (!mumps) { /* no shared MUMPS to hand on to: fail the call as MUMPS would */
        fprintf(stderr, "optimizer: MUMPS's dmumps_c not found (%s)\n", dlerror());
        id->info[0] = id->infog[0] = -999;
        return;
    }
    if (id->job != 1) {
        mumps(id);
        return;
    }
    mumps_order_analyse(id, mumps);
}

void mumps_order_analyse(DMUMPS_STRUC_C *id, mumps_order_entry *mumps)
{
    int best = 1, seeds = orders_with_scotch(id) ? order_seeds : 1;
    double best_flops = 0.0;
    for (int seed = 1; seed <= seeds; seed++) {
        analyse(mumps, id, seed);
        if (id->info[0] < 0) return;
        if (seed == 1 || id->rinfog[0] < best_flops) best = seed, best_flops = id->rinfog[0];
    }
    if (best != seeds) analyse(mumps, id, best);
    last_seed = scotch_seed(best);
    last_flops = id->rinfog[0];
}
