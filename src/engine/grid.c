/* The worker-grid shear-warp engine: the paper's section 4 on threads.
 *
 * Workers form a px × py grid over the permuted (x, y) voxel plane; worker
 * (i, j) owns the voxel columns [X_i, X_i+1) × [Y_j, Y_j+1) through all
 * slices (plus the duplicated edge column and row that bilinear sampling
 * reads: on shared memory a view into the one layout, under MPI a copy)
 * and never moves them.  It holds the partial pixels of the rays that are
 * inside its tile at the current slice: intermediate pixel u samples slice
 * z at voxel u + b_x(z) (b = floor(−o(z))), so the worker's window is
 * [X_i − b_x, X_i+1 − b_x) × [Y_j − b_y, Y_j+1 − b_y), the size of its
 * tile, kept in a toroidal buffer (pixel u in slot u mod width).  When the
 * shear moves b between slices, the window shifts by a column and/or a
 * row: the pixels leaving it — a column, a row and their corner, the
 * paper's three shift areas — go to the neighbour that now owns them, in
 * one of eight directions, through the communication interface
 * (src/engine/comm.h), and the same slots take the pixels arriving from the
 * opposite neighbours.  A ray leaving the grid at its edge is finished:
 * the worker writes it to the intermediate image (a strip that would wrap
 * around the torus carries only finished rays); a ray entering at the edge
 * starts empty.  After the last slice every worker writes its window out,
 * and the frame ends as in every engine (finish, warp, clip). */
#include <stdlib.h>
#include <string.h>
#include "engine/accel.h"
#include "engine/comm.h"
#include "engine/engine.h"
#include "core/alloc.h"

typedef sc_grid_tile tile;

struct grid_job {
    sc_grid g;
    tile *tiles;
    int failed;
};

static int mod(int64_t a, int m)
{
    int r = (int)(a % m);
    return r < 0 ? r + m : r;
}

static float *slot(const tile *t, int64_t u, int64_t v)
{
    return t->win + 4 * ((size_t)mod(v, t->th) * t->tw + (size_t)mod(u, t->tw));
}

/* A finished ray: into the intermediate accumulators (if it is one of
 * their pixels). */
static void retire(const sc_grid *g, int64_t u, int64_t v, const float *p)
{
    if (u >= 0 && v >= 0 && u < g->f->inter_w && v < g->f->inter_h)
        memcpy(g->acc + 4 * ((size_t)v * g->f->inter_w + (size_t)u), p, 4 * sizeof(float));
}

static int sgn(int64_t a)
{
    return (a > 0) - (a < 0);
}

/* One slice through this worker's window: each row's pixels inside both
 * the window and the slice's footprint, split where the toroidal buffer
 * wraps and where bricks are empty. */
static void slice_tile(const sc_grid *g, tile *t, const sc_slice *sl, sc_worker *wk, int r0,
                       int r1)
{
    int64_t ou = t->x0 - sl->bx, ov = t->y0 - sl->by;
    int64_t ua = ou > sl->u0 ? ou : sl->u0, ub = ou + t->tw - 1 < sl->u1 ? ou + t->tw - 1 : sl->u1;
    /* the window's rows r0 .. r1−1 (one band of a rank's threads) */
    int64_t va = ov + r0 > sl->v0 ? ov + r0 : sl->v0;
    int64_t vb = ov + r1 - 1 < sl->v1 ? ov + r1 - 1 : sl->v1;
    int64_t bz = sl->z / SC_BRICK;
    for (int64_t v = va; v <= vb; v++) {
        int ra = (int)ua, rb = (int)ub;
        if (ua > ub || (g->pregion && !sc_region_row(g->pregion, sl, v, &ra, &rb)))
            continue;
        for (int64_t a = ra; a <= rb;) {
            /* up to the wrap of the buffer */
            int64_t e = a + (t->tw - mod(a, t->tw)) - 1;
            if (e > rb)
                e = rb;
            sc_span row = sc_slice_span(sl, (int)a, (int)v, (int)(e - a + 1));
            float *acc = slot(t, a, v);
            row.xi -= t->lx;     /* into the worker's copy */
            row.yi -= t->ly;
            int64_t by = sc_clamp_i64(row.yi, 0, g->vn[1] - 1) / SC_BRICK;
            const uint8_t *vrow = g->visible
                ? g->visible + (size_t)(g->nb[0] * (by + g->nb[1] * bz)) : NULL;
            for (int m = 0, m1; m < row.n; m = m1) {
                m1 = row.n;
                if (vrow && !sc_brick_run(vrow, row.xi, m, row.n, g->vn[0], &m1)) {
                    wk->skipped += (uint64_t)(m1 - m);
                    continue;
                }
                sc_span sp = row;
                sp.n = m1 - m;
                sp.xi += m;
                if (g->stop > 0.0f && g->stop <= 1.0f)   /* rays stop once opaque */
                    sc_fast_span_open(g->spanner, wk, &sp, sl->length, acc + 4 * (size_t)m,
                                      g->stop);
                else
                    sc_spanner_run(g->spanner, wk, &sp, sl->length, acc + 4 * (size_t)m);
            }
            a = e + 1;
        }
    }
}

/* The window moves from origin (ou, ov) by (−dx, −dy): hand the leaving
 * pixels to their new owners and take the arriving ones. */
static int shift(const sc_grid *g, tile *t, int w, int64_t ou, int64_t ov, int64_t dx,
                 int64_t dy)
{
    const int i = w % g->px, j = w / g->px;
    const int64_t nu = ou - dx, nv = ov - dy;     /* the new origin */
    sc_strip send[SC_DIRS], recv[SC_DIRS];
    int taken[SC_DIRS] = {0}, rc;

    for (int d = 0; d < SC_DIRS; d++) {
        send[d].count = 0;
        send[d].px = t->send + (size_t)d * g->maxp * 4;
    }
    /* leaving: old window minus new, in v-major, u order */
    for (int64_t v = ov; v < ov + t->th; v++)
        for (int64_t u = ou; u < ou + t->tw; u++) {
            int hx = (u < nu || u >= nu + t->tw) ? sgn(dx) : 0;
            int hy = (v < nv || v >= nv + t->th) ? sgn(dy) : 0;
            if (!hx && !hy)
                continue;
            const float *p = slot(t, u, v);
            if (i + hx < 0 || i + hx >= g->px || j + hy < 0 || j + hy >= g->py) {
                retire(g, u, v, p);      /* it leaves the grid: finished */
            } else {
                sc_strip *s = &send[sc_dir(hx, hy)];
                memcpy(s->px + 4 * (size_t)s->count++, p, 4 * sizeof(float));
            }
        }
    if ((rc = g->comm->ops->exchange(g->comm, w, send, recv)))
        return rc;
    /* arriving: new window minus old, in the same order as the senders */
    for (int64_t v = nv; v < nv + t->th; v++)
        for (int64_t u = nu; u < nu + t->tw; u++) {
            int fx = (u < ou || u >= ou + t->tw) ? -sgn(dx) : 0;
            int fy = (v < ov || v >= ov + t->th) ? -sgn(dy) : 0;
            if (!fx && !fy)
                continue;
            float *p = slot(t, u, v);
            if (i + fx < 0 || i + fx >= g->px || j + fy < 0 || j + fy >= g->py) {
                memcpy(p, g->init, 4 * sizeof(float));   /* a ray entering the grid */
            } else {
                int d = sc_dir(fx, fy);
                if (taken[d] >= recv[d].count)
                    return SC_EINTERNAL;
                memcpy(p, recv[d].px + 4 * (size_t)taken[d]++, 4 * sizeof(float));
            }
        }
    for (int d = 0; d < SC_DIRS; d++)
        if (taken[d] != recv[d].count)
            return SC_EINTERNAL;
    return SC_OK;
}

/* Thread q of n of the worker's team (n = 1: the worker alone) composites
 * the window's rows [th·q/n, th·(q+1)/n) with scratch wk; thread 0 does
 * every exchange, between two barriers of the pool (pool NULL when n = 1).
 * Between exchanges the window does not move, so the bands stay each
 * thread's own, and every pixel sees the same operations in the same order
 * as with one thread. */
static int tile_part(const sc_grid *g, tile *t, int w, sc_worker *wk, int q, int n,
                     sc_pool *pool)
{
    const sc_factor *f = g->f;
    const int r0 = (int)((int64_t)t->th * q / n), r1 = (int)((int64_t)t->th * (q + 1) / n);
    int rc = SC_OK;
    if (q == 0)
        for (size_t i = 0; i < (size_t)t->tw * t->th; i++)
            memcpy(t->win + 4 * i, g->init, 4 * sizeof(float));
    if (pool)
        sc_pool_barrier(pool);
    sc_slice sl, next;
    sc_slice_setup(f, 0, &sl);
    for (int64_t k = 0; k < f->n[2]; k++) {
        if (sl.u0 <= sl.u1 && sl.v0 <= sl.v1 && r0 < r1)
            slice_tile(g, t, &sl, wk, r0, r1);
        if (k + 1 == f->n[2])
            break;
        sc_slice_setup(f, k + 1, &next);
        /* every worker sees the same b, so all exchange at the same slices.
         * |shear| <= 1 moves b by at most one voxel per slice, but a shear
         * of 1 plus an ulp (a view on a 45-degree diagonal: az 135) can
         * make floor(-o(z)) jump by 2 and then stand still: the window
         * moves one column and one row at a time, the strips stay within
         * their size (sc_grid_max_strip) */
        for (int64_t bx = sl.bx, by = sl.by; bx != next.bx || by != next.by;) {
            int64_t dx = sgn(next.bx - bx), dy = sgn(next.by - by);
            if (pool)
                sc_pool_barrier(pool);
            if (q == 0) {
                int r = shift(g, t, w, t->x0 - bx, t->y0 - by, dx, dy);
                if (r && !rc)
                    rc = r;
            }
            if (pool)
                sc_pool_barrier(pool);
            bx += dx;
            by += dy;
        }
        sl = next;
    }
    /* the rays still in the window are finished too (each band its own) */
    for (int64_t v = t->y0 - sl.by + r0; v < t->y0 - sl.by + r1; v++)
        for (int64_t u = t->x0 - sl.bx; u < t->x0 - sl.bx + t->tw; u++)
            retire(g, u, v, slot(t, u, v));
    return rc;
}

int sc_grid_tile_run(const sc_grid *g, sc_grid_tile *t, int w)
{
    return tile_part(g, t, w, &t->wk, 0, 1, NULL);
}

struct team_job {
    const sc_grid *g;
    sc_grid_tile *t;
    int w, rc;
    sc_worker *wks;
    sc_pool *pool;
};

static void team_worker(void *arg, int q, int n)
{
    struct team_job *job = arg;
    int rc = tile_part(job->g, job->t, job->w, &job->wks[q], q, n, job->pool);
    if (q == 0)
        job->rc = rc;   /* only thread 0 exchanges, so only it can fail */
}

int sc_grid_tile_run_team(const sc_grid *g, sc_grid_tile *t, int w, sc_pool *pool,
                          sc_worker *wks)
{
    if (!pool || sc_pool_size(pool) == 1)
        return tile_part(g, t, w, wks ? &wks[0] : &t->wk, 0, 1, NULL);
    struct team_job job = {g, t, w, SC_OK, wks, pool};
    sc_pool_run(pool, team_worker, &job);
    return job.rc;
}

static void grid_worker(void *arg, int w, int nw)
{
    struct grid_job *job = arg;
    (void)nw;
    if (w >= job->g.px * job->g.py)
        return;   /* more threads than tiles */
    if (sc_grid_tile_run(&job->g, &job->tiles[w], w))
        job->failed = 1;
}

void sc_grid_shape(int workers, int64_t n0, int64_t n1, int *px, int *py)
{
    int best = 1;
    for (int d = 1; d * d <= workers; d++)
        if (workers % d == 0)
            best = d;
    int a = workers / best, b = best;   /* a >= b */
    if (n0 >= n1) { *px = a; *py = b; } else { *px = b; *py = a; }
    while (*px > n0) (*px)--;
    while (*py > n1) (*py)--;
    if (*px < 1) *px = 1;
    if (*py < 1) *py = 1;
}

void sc_grid_tile_bounds(const sc_factor *f, int px, int py, int w, sc_grid_tile *t)
{
    int i = w % px, j = w / px;
    memset(t, 0, sizeof *t);
    t->x0 = f->n[0] * i / px;
    t->x1 = f->n[0] * (i + 1) / px;
    t->y0 = f->n[1] * j / py;
    t->y1 = f->n[1] * (j + 1) / py;
    /* a sample a rounding error below 0 (or inside a slab's lower half)
     * reads voxel −1 clamped to 0: the first tile takes it */
    if (i == 0) t->x0 = -1;
    if (j == 0) t->y0 = -1;
    t->tw = (int)(t->x1 - t->x0);
    t->th = (int)(t->y1 - t->y0);
}

int sc_grid_max_strip(const sc_factor *f, int px, int py)
{
    int maxp = 1;
    for (int w = 0; w < px * py; w++) {
        sc_grid_tile t;
        sc_grid_tile_bounds(f, px, py, w, &t);
        int m = t.tw > t.th ? t.tw : t.th;
        if (m + 1 > maxp)
            maxp = m + 1;
    }
    return maxp;
}

int sc_grid_tile_alloc(sc_context *ctx, sc_grid_tile *t, int maxp)
{
    t->win = sc_malloc(sizeof(float) * 4 * (size_t)t->tw * t->th);
    t->send = sc_malloc(sizeof(float) * 4 * SC_DIRS * (size_t)maxp);
    if (!t->win || !t->send)
        return sc_error(ctx, SC_ENOMEM, "out of memory for a worker's window");
    return sc_worker_init(ctx, &t->wk, t->tw);
}

void sc_grid_tile_free(sc_grid_tile *t)
{
    free(t->win);
    free(t->send);
    t->win = t->send = NULL;
    sc_worker_release(&t->wk);
}

static int grid_render(sc_context *ctx, const sc_engine_job *ej)
{
    sc_frame_stats *stats = ej->stats;
    uint64_t t_setup = sc_now_ns();
    sc_fast_frame ff;
    struct grid_job job;
    int rc, nw = 0, ntiles = 0;

    memset(&job, 0, sizeof job);
    if ((rc = sc_fast_frame_setup(ctx, ej, 0, &ff)))
        goto done;
    nw = sc_pool_size(ff.accel->pool);
    job.g.f = &ff.f;
    job.g.spanner = &ff.spanner;
    job.g.visible = ff.visible;
    job.g.pregion = ej->pregion;
    memcpy(job.g.nb, ff.nb, sizeof job.g.nb);
    job.g.stop = ff.stop;
    job.g.vn[0] = ff.view.dim[0];
    job.g.vn[1] = ff.view.dim[1];
    job.g.init = ff.h[SC_INTEGRATE]->cls->acc_init;
    job.g.acc = ff.acc;
    sc_grid_shape(nw, ff.f.n[0], ff.f.n[1], &job.g.px, &job.g.py);
    ntiles = job.g.px * job.g.py;
    job.g.maxp = sc_grid_max_strip(&ff.f, job.g.px, job.g.py);
    job.tiles = ntiles > 0 ? sc_calloc((size_t)ntiles, sizeof *job.tiles) : NULL;
    if (!job.tiles) {
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the worker grid");
        goto done;
    }
    for (int w = 0; w < ntiles; w++)
        sc_grid_tile_bounds(&ff.f, job.g.px, job.g.py, w, &job.tiles[w]);
    for (int w = 0; w < ntiles; w++)
        if ((rc = sc_grid_tile_alloc(ctx, &job.tiles[w], job.g.maxp)))
            goto done;
    if ((rc = sc_comm_shm_create(ctx, job.g.px, job.g.py, job.g.maxp, &job.g.comm)))
        goto done;
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    sc_pool_run(ff.accel->pool, grid_worker, &job);
    if (job.failed) {
        rc = sc_error(ctx, SC_EINTERNAL, "grid engine: a hand-over between workers "
                      "did not match (a bug)");
        goto done;
    }
    for (int w = 0; w < ntiles; w++)
        sc_workers_stats(&job.tiles[w].wk, 1, stats);
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        stats->stage_ms[s] /= ntiles;
    rc = sc_engine_finish(ctx, ff.accel->pool, &ff.fr, ff.h, ff.spanner.need_rgba,
                          ff.acc, ff.inter, ej->out, stats, ej->opt->timings);
done:
    for (int w = 0; job.tiles && w < ntiles; w++)
        sc_grid_tile_free(&job.tiles[w]);
    free(job.tiles);
    if (job.g.comm)
        job.g.comm->ops->destroy(job.g.comm);
    sc_fast_frame_release(&ff);
    return rc;
}

const sc_engine_class sc_engine_grid_class = {
    .name = "grid",
    .help = "the paper's worker grid: fixed volume tiles, intermediate strips handed to 8 neighbours",
    .id = SC_ENGINE_GRID,
    .flags = SC_ENGINE_SHEAR_WARP | SC_ENGINE_THREADED,
    .params = sc_engine_thread_params,
    .render = grid_render,
};
