/* The fast path's row loop (src/engine/engine.h, sc_fast_rows): the
 * threads engine runs it over the whole layout, each rank of mpi-bricks
 * over its brick.
 *
 * Each band of SC_FAST_BAND intermediate rows goes through every slice
 * front to back on its own; intermediate row v of slice z reads voxel row
 * v − o_y(z), so bands need no synchronisation at all.  Empty bricks are
 * skipped, and ea rays stop once opaque (ea.termination).  Spans go
 * through the frame's spanner: a fused kernel when one exists for the
 * handlers (src/engine/kernel.h), otherwise the handlers themselves. */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include "engine/accel.h"
#include "engine/engine.h"
#include "core/alloc.h"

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

void sc_fast_span_open(const sc_spanner *s, sc_worker *w, const sc_span *sp, float length,
                       float *acc, float stop)
{
    for (int u = 0; u < sp->n;) {
        while (u < sp->n && acc[4 * (size_t)u + 3] >= stop)
            u++;
        if (u >= sp->n)
            break;
        int e = u + 1;
        for (;;) {
            while (e < sp->n && acc[4 * (size_t)e + 3] < stop)
                e++;
            /* bridge short opaque gaps, as run() above */
            int u2 = e;
            while (u2 < sp->n && acc[4 * (size_t)u2 + 3] >= stop)
                u2++;
            if (u2 >= sp->n || u2 - e > 16)
                break;
            e = u2 + 1;
        }
        sc_span part = *sp;
        part.n = e - u;
        part.xi += u;
        sc_spanner_run(s, w, &part, length, acc + 4 * (size_t)u);
        u = e;
    }
}

struct rows_job {
    const sc_fast_frame *ff;
    const struct sc_region *pregion;   /* NULL: nothing cut */
    int64_t lo[3], hi[3];              /* the samples taken (permuted voxels) */
    int v0, v1;
    atomic_int next;
    int nbands;
    sc_fast_team *team;
};

static int64_t max64(int64_t a, int64_t b) { return a > b ? a : b; }
static int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }

static void band_worker(void *arg, int wi, int nw)
{
    struct rows_job *job = arg;
    const sc_fast_frame *ff = job->ff;
    const sc_factor *f = &ff->f;
    sc_worker *w = &job->team->ws[wi];
    int *wskip = job->team->skip[wi];
    const int W = f->inter_w, term = ff->stop <= 1.0f;
    /* the view's bricks: spans and brick lookups in the view's indices */
    const int64_t nx = ff->view.dim[0], ny = ff->view.dim[1];
    int b;
    (void)nw;
    while ((b = atomic_fetch_add(&job->next, 1)) < job->nbands) {
        int v0 = job->v0 + b * SC_FAST_BAND, v1 = v0 + SC_FAST_BAND;
        if (v1 > job->v1)
            v1 = job->v1;
        if (term)
            for (int r = 0; r < SC_FAST_BAND; r++)
                for (int u = 0; u <= W; u++)
                    wskip[r * (W + 1) + u] = u;
        for (int64_t k = 0; k < f->n[2]; k++) {
            sc_slice sl;
            if (!sc_slice_setup(f, k, &sl) || sl.z < job->lo[2] || sl.z >= job->hi[2])
                continue;
            /* the pixels whose voxel u + b lies in the box */
            const int ua = (int)max64(job->lo[0] - sl.bx, sl.u0);
            const int ub = (int)min64(job->hi[0] - 1 - sl.bx, sl.u1);
            const int va = (int)max64(max64(job->lo[1] - sl.by, sl.v0), v0);
            const int vb = (int)min64(min64(job->hi[1] - 1 - sl.by, sl.v1), v1 - 1);
            if (ua > ub)
                continue;
            const int64_t bz = (sl.z - ff->org[2]) / SC_BRICK;
            for (int iv = va; iv <= vb; iv++) {
                int r = iv - v0, a = ua, e = ub;
                if (job->pregion && !sc_region_row(job->pregion, &sl, iv, &a, &e))
                    continue;
                float *arow = ff->acc + 4 * (size_t)iv * W;
                int *skip = term ? wskip + r * (W + 1) : NULL;
                if (skip && next_open(skip, arow, ff->stop, W, a) > e)
                    continue;   /* the whole row is opaque here */
                sc_span row = sc_slice_span(&sl, a, iv, e - a + 1);
                row.xi -= ff->org[0];    /* into the view */
                row.yi -= ff->org[1];
                row.z -= ff->org[2];
                /* sample m reads voxels xi+m and xi+m+1 of rows yi, yi+1:
                 * the bricks are grown by one voxel, so brick (xi+m)/B of
                 * row brick yi/B holds all of them */
                int64_t by = sc_clamp_i64(row.yi, 0, ny - 1) / SC_BRICK;
                const uint8_t *vrow = ff->visible
                    ? ff->visible + (size_t)(ff->nb[0] * (by + ff->nb[1] * bz)) : NULL;
                for (int m = 0, m1; m < row.n; m = m1) {
                    m1 = row.n;
                    if (vrow && !sc_brick_run(vrow, row.xi, m, row.n, nx, &m1)) {
                        w->skipped += (uint64_t)(m1 - m);
                        continue;
                    }
                    run(ff, w, &row, a, m, m1, sl.length, arow, skip);
                }
            }
        }
    }
}

void sc_fast_rows(const sc_fast_frame *ff, const struct sc_region *pregion,
                  const int64_t lo[3], const int64_t hi[3], int v0, int v1,
                  sc_fast_team *team)
{
    struct rows_job job;
    memset(&job, 0, sizeof job);
    job.ff = ff;
    job.pregion = pregion;
    for (int q = 0; q < 3; q++) {
        job.lo[q] = lo ? lo[q] : INT64_MIN / 4;
        job.hi[q] = hi ? hi[q] : INT64_MAX / 4;
    }
    job.v0 = v0 > 0 ? v0 : 0;
    job.v1 = v1 < ff->f.inter_h ? v1 : ff->f.inter_h;
    job.team = team;
    if (job.v1 <= job.v0)
        return;
    job.nbands = (job.v1 - job.v0 + SC_FAST_BAND - 1) / SC_FAST_BAND;
    atomic_init(&job.next, 0);
    sc_pool_run(ff->accel->pool, band_worker, &job);
}

int sc_fast_team_init(sc_context *ctx, sc_fast_team *t, const sc_fast_frame *ff)
{
    const int W = ff->f.inter_w;
    int rc;
    memset(t, 0, sizeof *t);
    t->n = ff->accel->pool ? sc_pool_size(ff->accel->pool) : 1;
    t->ws = sc_calloc((size_t)t->n, sizeof *t->ws);
    t->skip = sc_calloc((size_t)t->n, sizeof *t->skip);
    if (!t->ws || !t->skip) {
        sc_fast_team_release(t);
        return sc_error(ctx, SC_ENOMEM, "out of memory for worker state");
    }
    for (int i = 0; i < t->n; i++) {
        if ((rc = sc_worker_init(ctx, &t->ws[i], W))) {
            sc_fast_team_release(t);
            return rc;
        }
        t->skip[i] = sc_malloc(sizeof(int) * SC_FAST_BAND * ((size_t)W + 1));
        if (!t->skip[i]) {
            sc_fast_team_release(t);
            return sc_error(ctx, SC_ENOMEM, "out of memory for worker buffers");
        }
    }
    return SC_OK;
}

void sc_fast_team_release(sc_fast_team *t)
{
    for (int i = 0; t->ws && i < t->n; i++)
        sc_worker_release(&t->ws[i]);
    for (int i = 0; t->skip && i < t->n; i++)
        free(t->skip[i]);
    free(t->ws);
    free(t->skip);
    memset(t, 0, sizeof *t);
}
