/* What the two MPI engines (mpi_columns.c, mpi_bricks.c) share around a
 * frame: the start of their state in the pipeline, the geometry hook, this
 * rank's threads, and the frame over a rank's local copy of the volume. */
#ifndef SC_MPI_ENGINE_H
#define SC_MPI_ENGINE_H

#include <shearcast/mpi.h>
#include "engine/engine.h"
#include "engine/mpi_volume.h"
#include "engine/gradient.h"

/* The first member of each MPI engine's state (its pipeline slot, made by
 * sc_mpi_engine_geometry, zeroed). */
typedef struct sc_mpi_engine_state {
    sc_mpi_frame_volume fv;    /* this frame's volume (the geometry hook) */
    sc_pool *pool;             /* this rank's threads (--threads per rank) */
    sc_gradients grad;         /* the local copy's encoded gradients (lit) */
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

/* One frame over a rank's local copy lv: the handlers prepared for it, the
 * frame's dims and strides the copy's own, what runs a span (the fused
 * kernel unless opt->generic), the ea termination. */
typedef struct sc_mpi_local {
    sc_volume lv;
    sc_frame fr;
    sc_handler *h[SC_STAGE_COUNT];
    sc_spanner sp;
    sc_kernel kernel;
    float stop;                /* ea termination (2: none) */
} sc_mpi_local;

/* Fills l for lv (set by the caller) and f; sort_last: the integrator
 * needs a compositing rule (mpi-bricks); st keeps the local copy's
 * gradients for the lit kernel.  Not collective. */
int sc_mpi_local_setup(sc_context *ctx, sc_pipeline *p, const sc_render_options *opt,
                       const sc_factor *f, int sort_last, sc_mpi_engine_state *st,
                       sc_mpi_local *l);

#endif
