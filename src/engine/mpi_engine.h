/* What the two MPI engines (mpi_columns.c, mpi_bricks.c) share around a
 * frame: the start of their state in the pipeline, the geometry hook, this
 * rank's threads, and the frame over a rank's local copy of the volume. */
#ifndef SC_MPI_ENGINE_H
#define SC_MPI_ENGINE_H

#include <shearcast/mpi.h>
#include "engine/engine.h"
#include "engine/mpi_volume.h"
#include "engine/accel.h"
#include "engine/gradient.h"

/* The first member of each MPI engine's state (its pipeline slot, made by
 * sc_mpi_engine_geometry, zeroed). */
typedef struct sc_mpi_engine_state {
    sc_mpi_frame_volume fv;    /* this frame's volume (the geometry hook) */
    sc_pool *pool;             /* this rank's threads (--threads per rank) */
    sc_accel fast;             /* the fast path's caches over this rank's
                                  copy: its bricks' min/max, their
                                  visibility, its encoded gradients (lit),
                                  the pre-integration table; fast.pool is
                                  pool, borrowed */
    uint64_t samples, skipped; /* this rank's in the frame (its report) */
    sc_mpi_frame_report frame; /* rank 0: the last frame's report, */
    sc_mpi_rank_report *ranks; /* with every rank's entry */
    int nranks;
} sc_mpi_engine_state;

/* The geometry hook of both: checks that the engine can run (built, MPI
 * initialised), makes the engine's state of state_size bytes on first use,
 * and learns rank 0's volume (sc_mpi_frame_volume_get, with loader and
 * hint for its messages) into it; header gets its header (no data).
 * Collective; failures agreed. */
int sc_mpi_engine_geometry(sc_context *ctx, const sc_engine_class *c, size_t state_size,
                           const char *loader, const char *hint, const sc_volume *vol,
                           sc_pipeline *p, sc_volume *header);

/* The engine's state in p (made by its geometry hook). */
static inline void *sc_mpi_engine_state_of(sc_pipeline *p, const sc_engine_class *c)
{
    return *sc_pipeline_engine_state(p, c);
}

void sc_mpi_engine_state_release(sc_mpi_engine_state *st);

/* Rank 0: room in st for every rank's report (before the frame's
 * agreement, so that a failure ends the frame on every rank); SC_OK
 * elsewhere. */
int sc_mpi_report_room(sc_context *ctx, sc_mpi_engine_state *st);

/* Collective: this rank's entry me (its memory filled in here) gathered to
 * rank 0 into st with the frame's report fr (rank 0's), which
 * sc_mpi_last_frame_report then returns.  Both engines call it at the end
 * of every frame. */
void sc_mpi_report_gather(sc_mpi_engine_state *st, sc_mpi_rank_report *me,
                          const sc_mpi_frame_report *fr);

/* This rank's pool of nthreads (kept in st across frames); *out NULL for
 * one thread. */
int sc_mpi_rank_pool(sc_context *ctx, sc_mpi_engine_state *st, int nthreads, sc_pool **out);

/* One frame over a rank's local copy through the fast path of the threads
 * engine (sc_fast_frame_view): the copy lv (its data in the frame's
 * permuted layout, its dims; vmin/vmax the whole volume's) whose voxel 0
 * is the factorization's permuted voxel org.  Empty-space skipping from
 * the min/max of the copy's own bricks (made again when fresh: the copy
 * changed), lit ea with the copy's gradients, pre-integrated ea where the
 * copy holds every front sample (sc_mpi_segments_fit), ea termination;
 * worker 0: an idle rank (no copy) reads nothing.  sort_last: the
 * integrator needs a compositing rule (mpi-bricks); inter: also make the
 * intermediate image (rank 0).  Not collective. */
int sc_mpi_fast_setup(sc_context *ctx, const sc_engine_job *job, sc_mpi_engine_state *st,
                      const sc_volume *lv, const int64_t org[3], int worker, int fresh,
                      int sort_last, int inter, sc_fast_frame *ff);

/* Whether pre-integrated segments may run on a rank's copy for f: the
 * copies hold one voxel before and two past a rank's owned samples, so a
 * front sample (the same ray on the slice before) must be at most one
 * voxel away on x and y; a shear of 1 plus an ulp can make floor(−o(z))
 * jump by 2 between two slices (grid.c), then each slice samples once. */
int sc_mpi_segments_fit(const sc_factor *f);

#endif
