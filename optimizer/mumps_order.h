/* mumps_order - MUMPS's fill-reducing ordering, chosen among Scotch seeds.
 *
 * Ipopt calls MUMPS's dmumps_c; the optimizer defines dmumps_c itself
 * (the executable's symbol comes first) and hands every call on to
 * MUMPS's. Around the analysis it runs Scotch with K seeds (1, 2, 4, 6, ...) and keeps
 * the ordering MUMPS estimates the fewest factorisation flops for: the
 * orderings of one KKT structure differ by up to a third in flops between
 * seeds (README), and every iteration's factorisation pays for it. Each
 * analysis starts from a seeded Scotch, so a solve's bytes do not depend
 * on what ran before it in the process. */
#ifndef MSK_OPTIMIZER_MUMPS_ORDER_H
#define MSK_OPTIMIZER_MUMPS_ORDER_H

/* Number of seeds tried at the next analyses (1: seed 1 only, as Scotch
 * starts);
 * process-wide, because Ipopt's calls into MUMPS carry no user pointer:
 * nlp_solve sets it before each solve (solves are not run concurrently). */
void mumps_order_set_seeds(int seeds);

#include <dmumps_c.h>

/* One analysis (id->job 1) through the MUMPS entry point `mumps`: Scotch
 * seeds (as many as set), the fewest estimated flops (RINFOG(1)) kept
 * and that seed's analysis left in id. dmumps_c calls it with MUMPS's own
 * entry; a test may pass another. */
typedef void mumps_order_entry(DMUMPS_STRUC_C *id);
void mumps_order_analyse(DMUMPS_STRUC_C *id, mumps_order_entry *mumps);

/* What the last analysis chose: the Scotch seed and MUMPS's estimated flops of
 * one factorisation with it (0 before any analysis). */
void mumps_order_last(int *seed, double *flops);

#endif
