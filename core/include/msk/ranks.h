/* msk/ranks.h - MPI ranks for the programs that shard work (sampler,
 * trainer). Header-only so libmsk itself does not link MPI: a program built
 * with MSK_HAVE_MPI (and MPI's include path) gets the real calls, others a
 * single rank. MPI is started only under a launcher that asks for more than
 * one rank (mpirun sets OMPI_COMM_WORLD_SIZE or PMI_SIZE), so a plain run
 * never initialises it. */
#ifndef MSK_RANKS_H
#define MSK_RANKS_H

#include <stdlib.h>
#include "msk/error.h"
#ifdef MSK_HAVE_MPI
#include <mpi.h>
#endif

static inline void msk_ranks_start(int *rank, int *nrank)
{
    *rank = 0;
    *nrank = 1;
#ifdef MSK_HAVE_MPI
    const char *n = getenv("OMPI_COMM_WORLD_SIZE");
    if (!n) n = getenv("PMI_SIZE");
    if (!n || atoi(n) < 2) return;
    int ready = 0;
    MPI_Initialized(&ready);
    if (!ready) MPI_Init(NULL, NULL);
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, nrank);
#endif
}

/* Barrier: MSK_OK only if every rank's status is MSK_OK. */
static inline int msk_ranks_agree(int nrank, int status, msk_error *err)
{
#ifdef MSK_HAVE_MPI
    if (nrank > 1) {
        int worst = 0, mine = status != MSK_OK;
        MPI_Allreduce(&mine, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
        if (worst && !status) status = msk_error_set(err, "another MPI rank failed (its message is above)");
    }
#else
    (void)nrank;
    (void)err;
#endif
    return status;
}

static inline void msk_ranks_stop(int nrank)
{
#ifdef MSK_HAVE_MPI
    if (nrank > 1) MPI_Finalize();
#else
    (void)nrank;
#endif
}

#endif
