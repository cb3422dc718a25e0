/* The threaded shear-warp engine: bands of intermediate-image rows taken
 * dynamically by the workers of the pipeline's pool.
 *
 * Each band goes through every slice front to back on its own; intermediate
 * row v of slice z reads voxel row v − o_y(z), so bands need no
 * synchronisation at all.  The volume is read in the layout of the
 * principal axis (permuted x contiguous), empty bricks are skipped, and ea
 * rays stop once opaque (ea.termination).  Spans go through a fused kernel
 * when one exists for the handlers (src/engine/kernel.h), otherwise through
 * the handlers themselves; either way the image equals the serial
 * engine's (bit for bit where the arithmetic is the same, see
 * docs/performance.md). */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include "engine/accel.h"
#include "engine/engine.h"
#include "core/alloc.h"

#define BAND_ROWS 16

struct job {
    sc_fast_frame *ff;
    const struct sc_region *pregion;   /* NULL: nothing cut */
    atomic_int next;
    int nbands;
    sc_worker *ws;               /* per worker */
    int **skip;                  /* per worker: BAND_ROWS × (W+1) */
};

/* Early ray termination (Lacroute's dynamic screen): skip[u] == u for a
 * pixel not known to be opaque, else a link towards the next such pixel,
 * compressed as it is followed; a pixel found opaque (alpha >= stop) on
 * the way is linked past then.  skip[W] == W ends every row. */
static int next_open(int *skip, const float *arow, float stop, int W, int u)
{
    int r = u;
    for (;;) {
        while (skip[r] != r)
            r = skip[r];
        if (r == W || arow[4 * (size_t)r + 3] < stop)
            break;
        skip[r] = r + 1;     /* became opaque since we last looked */
        r++;
    }
    while (skip[u] != u && skip[u] != r) {
        int nx = skip[u];
        skip[u] = r;
        u = nx;
    }
    return r;
}

/* Samples [m, m1) of a row (pixel a + m on), only the pixels still open
 * when skip is non-NULL. */
static void run(const sc_fast_frame *ff, sc_worker *w, const sc_span *row, int a,
                int m, int m1, float length, float *arow, int *skip)
{
    if (!skip) {
        sc_span sp = *row;
        sp.n = m1 - m;
        sp.xi += m;
        sc_spanner_run(&ff->spanner, w, &sp, length, arow + 4 * (size_t)(a + m));
        return;
    }
    const int W = ff->f.inter_w;
    const float stop = ff->stop;
    for (int u = a + m, uend = a + m1; u < uend;) {
        u = next_open(skip, arow, stop, W, u);
        if (u >= uend)
            break;
        int e = u + 1;
        for (;;) {
            while (e < uend && skip[e] == e && arow[4 * (size_t)e + 3] < stop)
                e++;
            /* bridge short opaque gaps: one longer span costs less than
             * several calls (the integrator skips opaque pixels anyway) */
            int u2 = e < uend ? next_open(skip, arow, stop, W, e) : uend;
            if (u2 >= uend || u2 - e > 16)
                break;
            e = u2 + 1;
        }
        run(ff, w, row, a, u - a, e - a, length, arow, NULL);
        u = e;
    }
}

static void band_worker(void *arg, int wi, int nw)
{
    struct job *job = arg;
    const sc_fast_frame *ff = job->ff;
    const sc_factor *f = &ff->f;
    sc_worker *w = &job->ws[wi];
    int *wskip = job->skip[wi];
    const int W = f->inter_w, term = ff->stop <= 1.0f;
    int b;
    (void)nw;
    while ((b = atomic_fetch_add(&job->next, 1)) < job->nbands) {
        int v0 = b * BAND_ROWS, v1 = v0 + BAND_ROWS;
        if (v1 > f->inter_h)
            v1 = f->inter_h;
        if (term)
            for (int r = 0; r < BAND_ROWS; r++)
                for (int u = 0; u <= W; u++)
                    wskip[r * (W + 1) + u] = u;
        for (int64_t k = 0; k < f->n[2]; k++) {
            sc_slice sl;
            if (!sc_slice_setup(f, k, &sl))
                continue;
            int va = sl.v0 > v0 ? sl.v0 : v0, vb = sl.v1 < v1 - 1 ? sl.v1 : v1 - 1;
            int64_t bz = sl.z / SC_BRICK;
            for (int iv = va; iv <= vb; iv++) {
                int r = iv - v0, a = sl.u0, e = sl.u1;
                if (job->pregion && !sc_region_row(job->pregion, &sl, iv, &a, &e))
                    continue;
                float *arow = ff->acc + 4 * (size_t)iv * W;
                int *skip = term ? wskip + r * (W + 1) : NULL;
                if (skip && next_open(skip, arow, ff->stop, W, a) > e)
                    continue;   /* the whole row is opaque here */
                sc_span row = sc_slice_span(&sl, a, iv, e - a + 1);
                /* sample m reads voxels xi+m and xi+m+1 of rows yi, yi+1:
                 * the bricks are grown by one voxel, so brick (xi+m)/B of
                 * row brick yi/B holds all of them */
                int64_t by = sc_clamp_i64(row.yi, 0, f->n[1] - 1) / SC_BRICK;
                const uint8_t *vrow = ff->visible
                    ? ff->visible + (size_t)(ff->nb[0] * (by + ff->nb[1] * bz)) : NULL;
                for (int m = 0, m1; m < row.n; m = m1) {
                    m1 = row.n;
                    if (vrow && !sc_brick_run(vrow, row.xi, m, row.n, f->n[0], &m1))
                        continue;
                    run(ff, w, &row, a, m, m1, sl.length, arow, skip);
                }
            }
        }
    }
}

static int threads_render(sc_context *ctx, const sc_engine_job *ej)
{
    sc_frame_stats *stats = ej->stats;
    uint64_t t_setup = sc_now_ns();
    sc_fast_frame ff;
    struct job job;
    int rc, nw = 0;

    memset(&job, 0, sizeof job);
    if ((rc = sc_fast_frame_setup(ctx, ej, 1, &ff)))
        goto done;
    nw = sc_pool_size(ff.accel->pool);
    job.ff = &ff;
    job.pregion = ej->pregion;
    job.ws = sc_calloc((size_t)nw, sizeof *job.ws);
    job.skip = sc_calloc((size_t)nw, sizeof *job.skip);
    if (!job.ws || !job.skip) {
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for worker state");
        goto done;
    }
    for (int i = 0; i < nw; i++) {
        if ((rc = sc_worker_init(ctx, &job.ws[i], ff.f.inter_w)))
            goto done;
        job.skip[i] = sc_malloc(sizeof(int) * BAND_ROWS * ((size_t)ff.f.inter_w + 1));
        if (!job.skip[i]) {
            rc = sc_error(ctx, SC_ENOMEM, "out of memory for worker buffers");
            goto done;
        }
    }
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    job.nbands = (ff.f.inter_h + BAND_ROWS - 1) / BAND_ROWS;
    atomic_init(&job.next, 0);
    sc_pool_run(ff.accel->pool, band_worker, &job);
    sc_workers_stats(job.ws, nw, stats);
    rc = sc_engine_finish(ctx, ff.accel->pool, &ff.fr, ff.h, ff.spanner.need_rgba,
                          ff.acc, ff.inter, ej->out, stats, ej->opt->timings);
done:
    for (int i = 0; job.ws && i < nw; i++)
        sc_worker_release(&job.ws[i]);
    for (int i = 0; job.skip && i < nw; i++)
        free(job.skip[i]);
    free(job.ws);
    free(job.skip);
    sc_fast_frame_release(&ff);
    return rc;
}

const sc_engine_class sc_engine_threads_class = {
    .name = "threads",
    .help = "shear-warp on all cores: bands of rows, fused SIMD kernels, empty-space skipping (default)",
    .id = SC_ENGINE_THREADS,
    .flags = SC_ENGINE_SHEAR_WARP | SC_ENGINE_THREADED,
    .params = sc_engine_thread_params,
    .render = threads_render,
};
