/* The end of an MPI frame without a rank-0 bottleneck (mpi_warp.c):
 * every rank finishes the part of the intermediate image it owns, trades
 * a one-pixel halo with the owners of its neighbouring parts, warps the
 * final pixels whose source lies in its part (sc_engine_warp_part on each
 * row's run of them), and rank 0 gathers only those final pixels.  Shared
 * by mpi-columns (its strips of the reduce-scatter) and mpi-bricks (binary
 * swap's regions, or rank 0's whole image after direct-send).  See
 * docs/distributed.md, "The distributed warp". */
#ifndef SC_MPI_WARP_H
#define SC_MPI_WARP_H

#include "engine/engine.h"
#include "engine/mpi_composite.h"

/* Image bytes (pixel data, not counts or rectangles) a rank sent and
 * received in a frame's compositing, halo and final gather. */
typedef struct sc_mpi_traffic {
    uint64_t sent, recv;
} sc_mpi_traffic;

typedef struct sc_mpi_warp {
    const sc_frame *fr;
    sc_handler *const *h;
    int need_rgba;
    const sc_mpi_rect *own;    /* per rank: the intermediate pixels it owns;
                                  together a partition of the image */
    const float *acc;          /* this rank's W × H accumulators, final in
                                  own[rank] */
    int W, H;                  /* the intermediate image */
    sc_image *out;             /* rank 0: the final image (else unused) */
    int out_w, out_h;          /* its size (every rank) */
    sc_pool *pool;             /* this rank's threads, NULL: one */
    int timing;
} sc_mpi_warp;

/* Collective: rank 0's out is the image sc_engine_finish would make from
 * the whole accumulator image, bit for bit.  Adds this rank's handler
 * times to stats and its image bytes to *tr.  Failures (memory) agreed. */
int sc_mpi_warp_run(sc_context *ctx, const sc_mpi_warp *w, sc_frame_stats *stats,
                    sc_mpi_traffic *tr);

/* The final pixels [*a, *b) of row y whose source pixel (floor of the warp
 * position, clamped to the W × H intermediate image) lies in r: a run,
 * since that position moves monotonically along a row. */
void sc_mpi_warp_row(const double warp[6], int W, int H, sc_mpi_rect r, int out_w, int y,
                     int *a, int *b);

#endif

/* mpi-columns' reduction as a reduce-scatter: every rank's acc (W × H,
 * init where it retired nothing; mine bounds what it retired) goes to the
 * owners of own[] (a partition of the image): to each, the part of each of
 * its rows inside that owner's rectangle from the first to the last
 * pixel that is not init (by bits), and each owner keeps, per pixel, the
 * value that is not init (each pixel is retired by at most one rank), in
 * its own acc.  Exact: a selection, no arithmetic.  Collective (two
 * MPI_Alltoallv: the counts, then the rows); adds the bytes to *tr;
 * failures (memory) agreed. */
int sc_mpi_scatter_retired(sc_context *ctx, float *acc, int W, int H, const float init[4],
                           sc_mpi_rect mine, const sc_mpi_rect *own, sc_mpi_traffic *tr);
