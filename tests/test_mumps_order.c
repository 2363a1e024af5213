/* test_mumps_order - MUMPS's ordering as the best of several Scotch seeds
 * (optimizer/mumps_order.h).
 * 1. The choice, on a stand-in for MUMPS whose estimated flops are drawn
 *    from Scotch's seeded generator (so every seed gives its own number):
 *    with k seeds (Scotch's 1, 2, 4, ...) the analysis left in place is the one of the fewest
 *    flops among those seeds (the stand-in's last call is that seed's, its
 *    RINFOG(1) is the minimum of the seeds' own numbers), for every k.
 * 2. Real MUMPS through dmumps_c, on a saddle-point matrix shaped like a
 *    collocation KKT system (a chain of coupled blocks, the last coupled to
 *    the first, constraint rows with zero diagonal, one row on every
 *    block): analyses are repeatable (the same seed and flops again), never
 *    worse with more seeds, and the factorisation solves the system. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <dmumps_c.h>
#include <scotch/scotch.h>

#include "check.h"
#include "mumps_order.h"

enum { NBLOCK = 120, NV = 60, NC = 40, NSEED = 8 };

typedef struct {
    int n, nz;
    MUMPS_INT *irn, *jcn;
    double *a;
} triplets;

static uint32_t lcg(uint32_t *s) { return (*s = *s * 1664525u + 1013904223u) >> 8; } /* no short low-bit cycles */

static void add(triplets *t, int i, int j, double v)
{
    t->irn[t->nz] = i + 1, t->jcn[t->nz] = j + 1, t->a[t->nz++] = v;
}

/* Blocks of NV variables (diagonal 4 plus a band), NC constraints each on 6
 * variables of its block and of the next one, and a last row on a variable
 * of every block: lower triangle, 1-based. */
static void build(triplets *t)
{
    int nvar = NBLOCK * NV;
    t->n = nvar + NBLOCK * NC + 1;
    size_t cap = (size_t)NBLOCK * (NV * 3 + NC * 6 + 1);
    t->irn = malloc(sizeof *t->irn * cap), t->jcn = malloc(sizeof *t->jcn * cap), t->a = malloc(sizeof *t->a * cap);
    t->nz = 0;
    uint32_t s = 12345;
    for (int v = 0; v < nvar; v++) {
        add(t, v, v, 4.0);
        if (v % NV) add(t, v, v - 1, -1.0);
        if (v % NV > 4) add(t, v, v - 5, 0.5);
    }
    for (int b = 0; b < NBLOCK; b++)
        for (int c = 0; c < NC; c++) {
            int row = nvar + b * NC + c;
            for (int e = 0; e < 6; e++) {
                int blk = (b + (e >= 4)) % NBLOCK; /* the last block couples to the first: periodicity */
                add(t, row, blk * NV + (int)(lcg(&s) % NV), 0.5 + (double)(lcg(&s) % 1000) / 1000.0);
            }
        }
    for (int b = 0; b < NBLOCK; b++) add(t, t->n - 1, b * NV, 1.0); /* one row on every block, as tf's column */
}

static void mumps_init(DMUMPS_STRUC_C *id, const triplets *t)
{
    id->job = -1, id->par = 1, id->sym = 2, id->comm_fortran = -987654;
    dmumps_c(id);
    id->icntl[0] = id->icntl[1] = id->icntl[2] = id->icntl[3] = 0; /* silent */
    id->icntl[6] = 7;   /* automatic ordering: Scotch */
    id->icntl[13] = 1000; /* workspace margin (%), as Ipopt sets it */
    id->n = t->n, id->nz = t->nz, id->irn = t->irn, id->jcn = t->jcn, id->a = t->a;
}

/* The stand-in: estimated flops 1000 + a draw from Scotch's generator as
 * the seed left it; the draws are remembered in call order. */
static double fake_flops[64];
static int fake_calls;
static void fake_mumps(DMUMPS_STRUC_C *id)
{
    id->info[0] = 0;
    id->rinfog[0] = 1000.0 + (double)SCOTCH_randomVal(100000);
    if (fake_calls < 64) fake_flops[fake_calls] = id->rinfog[0];
    fake_calls++;
}

static void check_choice(void)
{
    DMUMPS_STRUC_C id = {0};
    id.job = 1, id.icntl[6] = 7;
    double own[NSEED + 1]; /* each seed's own flops */
    for (int k = 1; k <= NSEED; k++) {
        mumps_order_set_seeds(k);
        fake_calls = 0;
        mumps_order_analyse(&id, fake_mumps);
        own[k] = fake_flops[k - 1];
        double best = own[1];
        int best_seed = 1;
        for (int j = 2; j <= k; j++)
            if (own[j] < best) best = own[j], best_seed = j;
        int seed;
        double flops;
        mumps_order_last(&seed, &flops);
        CHECK(seed == (best_seed == 1 ? 1 : 2 * (best_seed - 1)) && flops == best && id.rinfog[0] == best);
        CHECK(fake_calls == k + (best_seed != k)); /* the best one analysed again unless it was the last */
    }
    int distinct = 0;
    for (int j = 2; j <= NSEED; j++) distinct += own[j] != own[1];
    CHECK(distinct == NSEED - 1); /* every seed tried draws its own */
    /* another ordering than Scotch's: one analysis */
    id.icntl[6] = 0;
    fake_calls = 0;
    mumps_order_analyse(&id, fake_mumps);
    CHECK(fake_calls == 1);
    printf("stand-in: the seeds' own flops");
    for (int k = 1; k <= NSEED; k++) printf(" %.0f", own[k]);
    printf("; the best of each prefix chosen, analysed last\n");
}

int main(void)
{
    check_choice();
    triplets t;
    build(&t);
    DMUMPS_STRUC_C id = {0};
    mumps_init(&id, &t);
    double flops[NSEED + 1], previous = INFINITY;
    int seed[NSEED + 1];
    for (int k = 1; k <= NSEED; k++) {
        mumps_order_set_seeds(k);
        id.job = 1;
        dmumps_c(&id);
        CHECK(id.info[0] == 0);
        mumps_order_last(&seed[k], &flops[k]);
        CHECK(id.rinfog[0] == flops[k]);
        CHECK(seed[k] >= 1 && seed[k] <= k);
        CHECK(flops[k] <= previous);
        previous = flops[k];
    }
    printf("estimated flops per factorisation, best of seeds 1..k:");
    for (int k = 1; k <= NSEED; k++) printf(" %.4g (seed %d)", flops[k], seed[k]);
    printf("\n");
    /* the same seeds again: the same ordering */
    mumps_order_set_seeds(NSEED);
    id.job = 1;
    dmumps_c(&id);
    int again;
    double again_flops;
    mumps_order_last(&again, &again_flops);
    CHECK(again == seed[NSEED] && again_flops == flops[NSEED]);
    /* factorise and solve A x = b: the residual (the constraint rows may be
       dependent, so x is checked through A x, not against a known x) */
    id.job = 2;
    dmumps_c(&id);
    if (id.info[0]) printf("factorisation: INFO(1) %d INFO(2) %d\n", id.info[0], id.info[1]);
    CHECK(id.info[0] == 0);
    double *b = malloc(sizeof *b * (size_t)t.n), *x = malloc(sizeof *x * (size_t)t.n);
    for (int i = 0; i < t.n; i++) b[i] = x[i] = 1.0 + (double)(i % 7);
    id.rhs = x, id.nrhs = 1, id.lrhs = t.n, id.job = 3;
    dmumps_c(&id);
    CHECK(id.info[0] == 0);
    for (int e = 0; e < t.nz; e++) {
        int i = t.irn[e] - 1, j = t.jcn[e] - 1;
        b[i] -= t.a[e] * x[j];
        if (i != j) b[j] -= t.a[e] * x[i];
    }
    double res = 0;
    for (int i = 0; i < t.n; i++) res = fmax(res, fabs(b[i]));
    printf("A x = b with the chosen ordering: max |A x - b| %.2e (|b| <= 7)\n", res);
    CHECK(res < 1e-8);
    free(b);
    free(x);
    id.job = -2;
    dmumps_c(&id);
    free(t.irn), free(t.jcn), free(t.a);
    return check_report("test_mumps_order");
}
