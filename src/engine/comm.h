/* The hand-over between the workers of the grid engine: px × py workers on
 * a torus (the MasPar's XNet), each talking to its eight neighbours.  One
 * small interface with a shared-memory implementation (threads: mailboxes
 * and a barrier); the MPI engine implements the same operations on a
 * torus of MPI ranks (neighbours computed, messages under the MPI step
 * deadline). */
#ifndef SC_COMM_H
#define SC_COMM_H

#include "core/internal.h"
#include "engine/engine.h"

/* Directions d = (dx+1) + 3·(dy+1), dx, dy in {−1, 0, 1}; 4 is "here". */
#define SC_DIRS 9
static inline int sc_dir(int dx, int dy) { return (dx + 1) + 3 * (dy + 1); }

/* Accumulator pixels (4 floats each) in the order both sides agree on. */
typedef struct sc_strip {
    int count;
    float *px;
} sc_strip;

typedef struct sc_comm sc_comm;

typedef struct sc_comm_ops {
    /* Collective over all workers: worker w sends send[d] to its torus
     * neighbour in direction d and receives in recv[d] what the neighbour
     * in direction d sent towards it (recv[d].px points into storage owned
     * by the communicator, valid until the next exchange).  Returns
     * SC_OK or an error code. */
    int (*exchange)(sc_comm *c, int worker, const sc_strip send[SC_DIRS],
                    sc_strip recv[SC_DIRS]);
    void (*destroy)(sc_comm *c);
} sc_comm_ops;

struct sc_comm {
    const sc_comm_ops *ops;
    int px, py;                 /* the grid */
    uint64_t bytes_sent;        /* strip bytes this worker sent, and */
    uint64_t exchanges;         /* exchanges, since it was made (MPI) */
};

/* Worker index of the torus neighbour of worker w in direction (dx, dy). */
static inline int sc_comm_neighbour(const sc_comm *c, int w, int dx, int dy)
{
    int i = w % c->px, j = w / c->px;
    i = (i + dx + c->px) % c->px;
    j = (j + dy + c->py) % c->py;
    return i + c->px * j;
}

/* Shared memory: px·py worker threads; strips of at most max_pixels. */
int sc_comm_shm_create(sc_context *ctx, int px, int py, int max_pixels,
                       sc_comm **out);

/* MPI (comm_mpi.c, only in a build with MPI; reached through the
 * runtime's grid, src/engine/mpi_runtime.h): this rank is worker `rank` of
 * the px × py torus of the first px·py ranks of MPI_COMM_WORLD (not a
 * collective: nobody waits in it); ranks at or past px·py get none (*out
 * = NULL, SC_OK).  Strips of at
 * most max_pixels. */
int sc_comm_mpi_create(sc_context *ctx, int px, int py, int max_pixels, sc_comm **out);

/* The per-worker half of the grid engine, shared by the threaded grid
 * (src/engine/grid.c, one tile per thread) and the MPI columns engine
 * (src/engine/mpi.c, one tile per rank). */
typedef struct sc_grid_tile {
    int64_t x0, x1, y0, y1;     /* permuted voxel columns owned (x0, y0 may
                                   be −1: the first tile takes the rounding
                                   sample below 0) */
    int tw, th;                 /* window size = tile size */
    int64_t lx, ly;             /* subtracted from a span's voxel x and y
                                   before it runs: 0 when the frame sees
                                   the whole layout, the origin of the
                                   rank's local copy under MPI */
    float *win;                 /* th × tw × 4 */
    float *send;                /* SC_DIRS strips of up to maxp pixels */
    sc_worker wk;
} sc_grid_tile;

typedef struct sc_grid {
    const sc_factor *f;          /* the global factorization */
    const sc_spanner *spanner;   /* runs a span (local indices) */
    const uint8_t *visible;      /* brick visibility over the bricks of
                                    what the spans read (the whole layout,
                                    or a rank's copy: then in its local
                                    indices), NULL: no skipping */
    int64_t nb[3];
    int64_t vn[2];               /* x, y dims of what the spans read */
    float stop;                  /* ea termination (sc_fast_frame's; 2 or
                                    0 (unset): off) */
    const struct sc_region *pregion;   /* the region kept (global permuted
                                          axes), NULL: nothing cut */
    const float *init;           /* the integrator's acc_init */
    float *acc;                  /* inter_w × inter_h × 4: retired rays */
    sc_comm *comm;
    int px, py, maxp;
} sc_grid;

/* px × py = workers (or fewer when the volume is thinner than that), the
 * longer side of the slice split more often. */
void sc_grid_shape(int workers, int64_t n0, int64_t n1, int *px, int *py);
/* The columns of worker w (lx = ly = 0, no buffers). */
void sc_grid_tile_bounds(const sc_factor *f, int px, int py, int w,
                         sc_grid_tile *t);
/* The largest strip any worker of the grid can send (pixels). */
int sc_grid_max_strip(const sc_factor *f, int px, int py);
int sc_grid_tile_alloc(sc_context *ctx, sc_grid_tile *t, int maxp);
void sc_grid_tile_free(sc_grid_tile *t);
/* All slices of one worker's tile: composites, exchanges at every shift
 * (a collective: every worker of the grid must call it), writes retired
 * and final rays into g->acc.  Returns SC_OK, SC_EINTERNAL when a
 * hand-over did not match (a bug) or the comm's error; on an error it
 * still takes part in every exchange, so the others never wait. */
int sc_grid_tile_run(const sc_grid *g, sc_grid_tile *t, int w);
/* The same with the worker's tile split over the threads of pool (the
 * hybrid ranks × threads of the MPI engine): thread q composites band q of
 * the window's rows with scratch wks[q] (sc_pool_size(pool) workers, each
 * of width t->tw); thread 0 — the caller of sc_pool_run, so MPI sees one
 * thread (MPI_THREAD_FUNNELED) — does every exchange, between two pool
 * barriers.  Bit for bit sc_grid_tile_run.  pool NULL or of one worker:
 * sc_grid_tile_run with wks[0] (or t->wk when wks is NULL). */
int sc_grid_tile_run_team(const sc_grid *g, sc_grid_tile *t, int w, sc_pool *pool,
                          sc_worker *wks);

#endif
