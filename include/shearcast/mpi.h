/* shearcast — running as MPI ranks (`mpirun -n N shearcast render ...
 * --engine mpi-columns`).  See docs/distributed.md.
 *
 * Everything here exists in every build: without MPI (SC_HAVE_MPI unset)
 * the process is rank 0 of 1, sc_mpi_init does nothing and the MPI engine
 * reports that it was not built. */
#ifndef SHEARCAST_MPI_H
#define SHEARCAST_MPI_H

#include "io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* 1 when the library was built with MPI. */
int sc_mpi_built(void);

/* Initialises MPI (MPI_Init) when the library was built with it and either
 * force is non-zero or the process was started by an MPI launcher
 * (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK in the environment); does
 * nothing otherwise, or when MPI is already initialised (then
 * sc_mpi_finalize leaves it to whoever initialised it).  Returns SC_OK or
 * SC_EINTERNAL. */
int sc_mpi_init(int *argc, char ***argv, int force);
/* MPI_Finalize, if sc_mpi_init initialised MPI. */
void sc_mpi_finalize(void);
/* Whether MPI is initialised (by sc_mpi_init or the caller). */
int sc_mpi_active(void);
/* This process' rank in MPI_COMM_WORLD and the number of ranks (0 and 1
 * when MPI is not active). */
int sc_mpi_rank(void);
int sc_mpi_size(void);

/* Collective over MPI_COMM_WORLD: agrees on a status.  Every rank passes
 * its own rc; when any is non-zero, every rank returns the code of the
 * lowest failing rank with ctx's message set to "rank R: <its message>".
 * Without MPI, returns rc. */
int sc_mpi_agree(sc_context *ctx, int rc);

/* Collective: the volume the MPI engine renders.  Rank 0 reads the file
 * (sc_volume_load); the other ranks get its header (size, type, spacing,
 * scaling, value range) with data NULL — they receive only their tiles at
 * render time.  Raw files (opts->raw) are not read here at all: every rank
 * gets the header and reads its own tile by file offset when it renders.
 * A failure on any rank is agreed (sc_mpi_agree).  Without MPI, or on one
 * rank, the same as sc_volume_load. */
int sc_mpi_volume_load(sc_context *ctx, const char *path,
                       const sc_load_options *opts, sc_volume **out);

#ifdef __cplusplus
}
#endif
#endif
