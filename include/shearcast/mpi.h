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
 * render time.  Raw files (opts->raw) and uncompressed NIfTI files are not
 * read here at all (for NIfTI rank 0 reads only the header): every rank
 * gets the header and reads its own tile by file offset when it renders.
 * A failure on any rank is agreed (sc_mpi_agree).  Without MPI, or on one
 * rank, the same as sc_volume_load. */
int sc_mpi_volume_load(sc_context *ctx, const char *path,
                       const sc_load_options *opts, sc_volume **out);
/* The same for mpi-bricks: as sc_mpi_volume_load, except that raw and
 * uncompressed NIfTI files are read per brick (every rank its own, by file
 * offset).  sc_engine_volume_load picks the right one. */
int sc_mpi_bricks_volume_load(sc_context *ctx, const char *path,
                              const sc_load_options *opts, sc_volume **out);

/* Collective: MPI_Barrier on MPI_COMM_WORLD (nothing without MPI). */
void sc_mpi_barrier(void);

/* Deadlines (docs/distributed.md, "Deadlines").  Every MPI step of the
 * library — each collective, message and strip exchange — waits at most
 * this long (seconds, default SC_MPI_TIMEOUT_DEFAULT; 0: no deadline)
 * for the other ranks, polling with naps of up to 1 ms, not spinning.
 * When it passes, the waiting rank pings every rank, names the ones that
 * do not answer (and, for a rank on its node, whether its process is
 * stopped or gone), and the MPI runtime fails for good: that step and
 * every later one return at once, sc_render and sc_mpi_agree return
 * SC_ERANK with that message, and the job can only end — MPI_Finalize
 * would wait for the lost rank; call sc_mpi_abort.  Every rank must set
 * the same.  The deadlines need sc_mpi_init (which also sets them up
 * when the caller initialised MPI itself). */
#define SC_MPI_TIMEOUT_DEFAULT 60.0
void sc_mpi_set_timeout(double seconds);
/* Async-signal-safe: the MPI step this rank waits in (or its next) ends
 * as if its deadline had passed, after the liveness check — for a
 * SIGTERM from the launcher, which under OpenMPI means another rank
 * ended. */
void sc_mpi_interrupt(void);
/* SC_OK while every step completed; else SC_ERANK with ctx's message set
 * to "rank R: <what R waited for and which ranks did not answer>". */
int sc_mpi_failure(sc_context *ctx);
/* After a failure: 1 on the rank that should print it — the lowest rank
 * that still answered its check (rank 0 unless rank 0 is the lost one). */
int sc_mpi_failure_reporter(void);
/* Not collective: pings every other rank and waits up to seconds for
 * their answers (each rank answers while it waits in any MPI step).
 * SC_OK when all answer; else the runtime fails as at a deadline and
 * this returns SC_ERANK with the message.  SC_OK without MPI. */
int sc_mpi_check_ranks(sc_context *ctx, double seconds);
/* MPI_Abort(MPI_COMM_WORLD, code): ends every rank of the job (the way
 * out after a failure).  Returns only without MPI. */
void sc_mpi_abort(int code);

/* How mpi-columns re-tiles when the principal axis changes between frames
 * of the same volume.  TRANSPOSE (the default): one MPI_Alltoallv in which
 * each rank sends every other rank the voxels of its current columns that
 * the new tiling gives it; no file is read again.  REFETCH: every rank
 * reads its new columns from the file again (raw, uncompressed NIfTI), or
 * rank 0 cuts and sends them from its whole copy (other formats) — the
 * first frame always does this.  Every rank must set the same; for
 * measuring one against the other (shearcast bench --mpi). */
typedef enum sc_mpi_retile {
    SC_MPI_RETILE_TRANSPOSE = 0,
    SC_MPI_RETILE_REFETCH = 1
} sc_mpi_retile;
void sc_mpi_set_retile(sc_mpi_retile how);

/* How mpi-bricks composites the ranks' partial images.  DIRECT: every
 * rank sends its brick's footprint to rank 0, which folds them in depth
 * order.  SWAP: binary swap (Ma et al.) over the bricks in depth order,
 * the ranks past the largest power of two folded into their depth
 * neighbours first, then each rank's final region gathered to rank 0.
 * AUTO (the default): whichever moves fewer bytes on the critical path,
 * computed from the footprints (which every rank knows before it renders).
 * Every rank must set the same; for tests and shearcast bench --mpi. */
typedef enum sc_mpi_composite {
    SC_MPI_COMPOSITE_AUTO = 0,
    SC_MPI_COMPOSITE_DIRECT = 1,
    SC_MPI_COMPOSITE_SWAP = 2
} sc_mpi_composite;
void sc_mpi_set_composite(sc_mpi_composite how);

/* What the last mpi-bricks frame's compositing cost (on every rank; the
 * byte counts come from the plan every rank computes, so they are the
 * same everywhere).  Bytes are pixel data (16 bytes a pixel), not the
 * 16-byte footprint each rank contributes to an MPI_Allgather. */
typedef struct sc_mpi_composite_report {
    sc_mpi_composite scheme;   /* DIRECT or SWAP: what ran */
    int bricks;                /* ranks holding a brick */
    int rounds;                /* SWAP: swap rounds (log2 of the power of two) */
    uint64_t sent_bytes;       /* summed over the ranks */
    uint64_t max_sent_bytes;   /* the most one rank sent */
    uint64_t max_recv_bytes;   /* the most one rank received */
    uint64_t cost_direct;      /* the AUTO rule's critical-path bytes */
    uint64_t cost_swap;
    double ms;                 /* this rank: compositing, after its brick */
} sc_mpi_composite_report;
/* 1 after an mpi-bricks frame (fills *out), 0 when there was none. */
int sc_mpi_last_composite(sc_mpi_composite_report *out);

/* What the last frame of either MPI engine cost, per rank, gathered to
 * rank 0 inside the engine at the end of every frame (an MPI_Gather of a
 * few dozen bytes per rank).  Memory: tile_bytes is the voxel copy a rank
 * renders from (mpi-columns: its columns plus the duplicated edges;
 * mpi-bricks: its brick plus the edges; about volume/N), whole_bytes a
 * whole volume it holds besides (rank 0, for the formats it reads and
 * scatters; 0 for files read by offset).  The peak a rank reaches is in
 * docs/distributed.md, "Memory per rank". */
typedef struct sc_mpi_rank_report {
    int rank;
    int worker;                /* 1: held a tile this frame (0: an idle rank) */
    int threads;               /* threads that composited its tile */
    int64_t tile[4];           /* mpi-columns: owned permuted columns x0,
                                  x1, y0, y1; mpi-bricks: the owned brick's
                                  object x0, x1, y0, y1 */
    uint64_t tile_bytes;       /* voxel bytes of its local copy */
    uint64_t whole_bytes;      /* voxel bytes of a whole volume it also holds */
    uint64_t sent_bytes;       /* strip bytes it sent in the frame */
    double composite_ms;       /* its slices and exchanges */
    double fetch_ms;           /* re-tiling in this frame (0: copy kept) */
    long peak_rss_kib;         /* getrusage ru_maxrss: the process' peak */
    long hwm_kib;              /* VmHWM: peak since the last
                                  sc_mpi_reset_peak (−1: unknown) */
    long rss_kib;              /* VmRSS after the frame (−1: unknown) */
    /* image bytes it sent and received in the frame's compositing (the
     * reduce-scatter of mpi-columns, the swap or direct-send of
     * mpi-bricks), the warp's halo and the gather of final pixels: pixel
     * data and its row headers, not the grid's strips (sent_bytes) */
    uint64_t image_sent_bytes, image_recv_bytes;
    uint64_t samples;          /* samples it took in the frame, and */
    uint64_t skipped;          /* those it skipped in empty bricks of its
                                  own copy (empty-space skipping) */
} sc_mpi_rank_report;

typedef struct sc_mpi_frame_report {
    int ranks, px, py, threads; /* px × py: mpi-columns' grid (0: bricks) */
    int axis;                  /* object axis the slices are taken along */
    int retiled;               /* 1: the ranks (re)made their copies */
    uint64_t exchanges;        /* strip exchanges (the same on every rank) */
    uint64_t strip_bytes;      /* strip bytes sent, summed over the ranks */
    uint64_t reduce_bytes;     /* one rank's part of the reduction */
    double reduce_ms;
    uint64_t volume_bytes;     /* the whole volume's voxel bytes */
    int transposed;            /* 1: retiled by the MPI_Alltoallv
                                  transposition of the ranks' copies */
    /* the ranks' image_sent_bytes / image_recv_bytes: summed, into rank 0,
     * and the most one rank sent and received; final_bytes the final image
     * rank 0 gathers (3 floats a pixel) */
    uint64_t image_bytes, rank0_recv_bytes, max_sent_bytes, max_recv_bytes, final_bytes;
} sc_mpi_frame_report;

/* On rank 0 after a frame of either MPI engine: fills *frame (if non-NULL) and up
 * to max_ranks entries of ranks (if non-NULL); returns the number of ranks
 * of that frame, 0 when there was none (or on other ranks, or without
 * MPI). */
int sc_mpi_last_frame_report(sc_mpi_frame_report *frame, sc_mpi_rank_report *ranks,
                             int max_ranks);

/* Collective over MPI_COMM_WORLD: every rank's memory (rank, peak_rss_kib,
 * hwm_kib, rss_kib; the other fields 0) gathered to rank 0, for any
 * engine.  Returns the number of ranks on rank 0 (entries past max_ranks
 * dropped), 0 elsewhere; without MPI, this process as rank 0 of 1. */
int sc_mpi_memory_report(sc_mpi_rank_report *ranks, int max_ranks);

/* Resets this process' VmHWM (Linux: "5" into /proc/self/clear_refs), so
 * that hwm_kib measures the peak from now on; first hands freed heap
 * memory back to the system (glibc malloc_trim), so that the peak starts
 * from what the process holds, not from pages its allocator kept.  0 on
 * success, −1 where the kernel does not allow it (then hwm_kib is the
 * lifetime peak).  Works without MPI too. */
int sc_mpi_reset_peak(void);

#ifdef __cplusplus
}
#endif
#endif
