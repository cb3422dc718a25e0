/* src/engine: the shear-warp engines, their caches, fused kernels, MPI.
 *
 * What every shear-warp engine shares: per-slice geometry, the frame and
 * handler set-up, and the end of a frame (finish, warp, colour, clip). */
#ifndef SC_ENGINE_H
#define SC_ENGINE_H

#include "core/internal.h"
#include "engine/pool.h"
#include "engine/kernel.h"

struct sc_accel;
struct sc_gradients;

/* The engine classes (src/engine/registry.c lists them). */
extern const sc_engine_class sc_engine_serial_class, sc_engine_raycast_class,
    sc_engine_threads_class, sc_engine_grid_class, sc_engine_mpi_columns_class,
    sc_engine_mpi_bricks_class;

/* The options of the threaded shear-warp engines (threads, grid) and of
 * the MPI engines (per rank). */
extern const sc_param sc_engine_thread_params[], sc_engine_rank_params[];

/* Slice k (front to back) of a factorization. */
typedef struct sc_slice {
    int64_t z;             /* permuted slice index */
    float length;          /* ray length each sample stands for */
    int u0, u1, v0, v1;    /* intermediate pixels whose sample is inside */
    int64_t bx, by;        /* floor(−o(z)): voxel = pixel + b (+ weight) */
    float wx, wy;          /* frac(−o(z)): the slice's bilinear weights */
    double ox, oy;         /* o(z): pixel (u, v) samples (u − ox, v − oy, z) */
} sc_slice;

/* Fills s for slice k; returns 0 when no sample of the slice is inside. */
int sc_slice_setup(const sc_factor *f, int64_t k, sc_slice *s);

/* The pixels [*u0, *u1] of row v of slice sl whose samples lie in the
 * region r (permuted axes, sc_engine_job.pregion): narrows *u0, *u1 to
 * them through sc_region_line; 0 when none is. */
int sc_region_row(const struct sc_region *r, const sc_slice *sl, int64_t v, int *u0,
                  int *u1);

/* The span of n samples starting at intermediate pixel (u, v). */
static inline sc_span sc_slice_span(const sc_slice *s, int u, int v, int n)
{
    sc_span sp = {n, s->z, (int64_t)u + s->bx, (int64_t)v + s->by, s->wx, s->wy};
    return sp;
}

/* Collects the active handlers, checks they can run a shear-warp, fills
 * the frame for vol (strides of vol's own i,j,k layout permuted by f) and
 * calls every begin_frame. */
int sc_engine_prepare(sc_context *ctx, sc_pipeline *p, const sc_volume *vol,
                      const sc_factor *f, sc_frame *fr,
                      sc_handler *h[SC_STAGE_COUNT]);

/* Sets npix accumulators to init (in parallel when pool is non-NULL). */
void sc_acc_clear(sc_pool *pool, float *acc, int64_t npix, const float init[4]);

/* The end of a frame: integrate.finish (acc -> inter), warp (inter ->
 * out), classify.transfer for grey modes, clip to the projected box;
 * in parallel over rows when pool is non-NULL.  Adds the handler times to
 * stats when timing. */
int sc_engine_finish(sc_context *ctx, sc_pool *pool, const sc_frame *fr,
                     sc_handler *const h[SC_STAGE_COUNT], int need_rgba,
                     const float *acc, sc_image *inter, sc_image *out,
                     sc_frame_stats *stats, int timing);

/* The end of a frame on a part of the final image: the warp of the
 * window win (in: the intermediate pixels it reads, part: the final pixels
 * it makes), classify.transfer for grey modes, the clip to the projected
 * box; every pixel the same bits as sc_engine_finish's.  Adds the
 * handlers' nanoseconds to ns[stage] when ns is non-NULL. */
void sc_engine_warp_part(const sc_frame *fr, sc_handler *const h[SC_STAGE_COUNT],
                         int need_rgba, const sc_image *in, sc_image *part,
                         const sc_warp_window *win, uint64_t *ns);

/* Per-worker scratch and counters. */
typedef struct sc_worker {
    float *value, *t, *rgba, *grad;   /* one row of samples each */
    uint64_t ns[SC_STAGE_COUNT], calls[SC_STAGE_COUNT], samples;
    uint64_t skipped;                 /* samples not taken: empty bricks */
} sc_worker;

int sc_worker_init(sc_context *ctx, sc_worker *w, int width);
void sc_worker_release(sc_worker *w);
/* Adds the workers' handler times (averaged over them) and samples. */
void sc_workers_stats(const sc_worker *w, int n, sc_frame_stats *stats);

/* What runs a span: a fused kernel when there is one, else the handlers
 * resample → classify → shade → integrate. */
typedef struct sc_spanner {
    const sc_frame *fr;
    sc_handler *const *h;
    int need_rgba, need_grad, timing;
    sc_span_fn kernel;              /* NULL: the handlers */
    const void *kernel_frame;       /* its sc_kernel_frame */
} sc_spanner;

void sc_spanner_run(const sc_spanner *s, sc_worker *w, const sc_span *sp,
                    float length, float *acc);

/* The set-up the fast engines share (threads, grid, and every rank of the
 * MPI engines): factorization, the volume in the principal axis' layout
 * (the whole layout, or a rank's part of it), the handlers, the kernel or
 * handler spanner (lit kernels with their gradients, pre-integrated ea),
 * the ea termination threshold, brick visibility for this transfer
 * function, and the accumulators. */
typedef struct sc_fast_frame {
    sc_factor f;
    sc_volume view;              /* the voxels the spans read: the permuted
                                    layout (x contiguous), or a rank's part */
    int64_t org[3];              /* the view's voxel 0 in the factorization's
                                    permuted indices (0: the whole layout);
                                    spans are translated by it */
    sc_frame fr;
    sc_handler *h[SC_STAGE_COUNT];
    sc_spanner spanner;
    sc_kernel kernel;
    float stop;                  /* ea termination (2: off) */
    const uint8_t *visible;      /* per brick of the view (permuted order),
                                    NULL: no skipping */
    int64_t nb[3];
    struct sc_accel *accel;
    float *acc;                  /* inter_w × inter_h × 4, cleared */
    sc_image *inter;             /* NULL unless asked for */
} sc_fast_frame;

/* job->f is the frame's factorization (copied into ff->f).  segments: the
 * engine runs spans over the whole layout, so ea may be pre-integrated
 * (sc_kernel_setup).  The threads and grid engines: the pipeline's accel
 * state, the whole volume's layout for the axis. */
int sc_fast_frame_setup(sc_context *ctx, const sc_engine_job *job, int segments,
                        sc_fast_frame *ff);

/* The same over any view: view (dims, data in the permuted layout; its
 * vmin/vmax the whole volume's, as the transfer function sees them) whose
 * voxel 0 is the factorization's permuted voxel org; a's pool (NULL: one
 * thread), a->pre, and a->bricks when a->have_bricks (made over a volume
 * whose axis brick_perm[q] is the frame's permuted axis q; the identity for
 * bricks made over the view itself, in the view's brick grid); gradients in
 * *grad for lit ea (NULL: lit runs through the handlers).  segments: a
 * pre-integrated segment may read the slice in front of every sample the
 * engine takes (the view holds it).  inter: also make ff->inter. */
int sc_fast_frame_view(sc_context *ctx, const sc_engine_job *job, int segments,
                       struct sc_accel *a, const sc_volume *view, const int64_t org[3],
                       const int brick_perm[3], struct sc_gradients *grad, int inter,
                       sc_fast_frame *ff);
void sc_fast_frame_release(sc_fast_frame *ff);

/* The fast path's row loop, shared by the threads engine (the whole
 * layout) and the ranks of mpi-bricks (a box of it): bands of BAND rows
 * taken dynamically by the workers of ff->accel->pool; each band runs every
 * slice front to back, skipping empty bricks (ff->visible) and, for ea
 * with termination, the pixels already opaque (Lacroute's dynamic screen:
 * per band row a list of links past opaque pixels).  A worker's scratch
 * and skip lists are its own (sc_fast_team). */
typedef struct sc_fast_team {
    int n;                       /* workers: the pool's size */
    sc_worker *ws;
    int **skip;                  /* per worker: SC_FAST_BAND × (inter_w + 1) */
} sc_fast_team;

#define SC_FAST_BAND 16

/* Early termination where the pixels cannot be linked across slices (the
 * worker grid's toroidal windows, whose pixels move): the span sp over the
 * consecutive accumulators acc, run only over the pixels whose opacity is
 * still below stop, short opaque gaps bridged as in sc_fast_rows.  Changes
 * no bit: the integrators leave an opaque pixel as it is. */
void sc_fast_span_open(const sc_spanner *s, sc_worker *w, const sc_span *sp, float length,
                       float *acc, float stop);

int sc_fast_team_init(sc_context *ctx, sc_fast_team *t, const sc_fast_frame *ff);
void sc_fast_team_release(sc_fast_team *t);

/* The samples of rows [v0, v1) whose permuted voxel (the floor of the
 * sample position: pixel + b) lies in [lo, hi) on each axis (NULL: all
 * of them), clipped to the region (NULL: none).  Spans run in the view's
 * indices (translated by ff->org). */
void sc_fast_rows(const sc_fast_frame *ff, const struct sc_region *pregion,
                  const int64_t lo[3], const int64_t hi[3], int v0, int v1,
                  sc_fast_team *team);

/* Empty-space skipping along a row: starting at sample m of a row whose
 * sample 0 reads voxel xi (and xi+1) in a brick row vrow (nx voxels),
 * returns whether the run is visible and sets *m1 past the run of samples
 * whose bricks share that visibility. */
int sc_brick_run(const uint8_t *vrow, int64_t xi, int m, int n, int64_t nx,
                 int *m1);

#endif
