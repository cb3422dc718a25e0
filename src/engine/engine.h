/* What every shear-warp engine shares: per-slice geometry, the frame and
 * handler set-up, and the end of a frame (finish, warp, colour, clip). */
#ifndef SC_ENGINE_H
#define SC_ENGINE_H

#include "core/internal.h"
#include "engine/pool.h"

/* Slice k (front to back) of a factorization. */
typedef struct sc_slice {
    int64_t z;             /* permuted slice index */
    float length;          /* ray length each sample stands for */
    int u0, u1, v0, v1;    /* intermediate pixels whose sample is inside */
    int64_t bx, by;        /* floor(−o(z)): voxel = pixel + b (+ weight) */
    float wx, wy;          /* frac(−o(z)): the slice's bilinear weights */
} sc_slice;

/* Fills s for slice k; returns 0 when no sample of the slice is inside. */
int sc_slice_setup(const sc_factor *f, int64_t k, sc_slice *s);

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

#endif
