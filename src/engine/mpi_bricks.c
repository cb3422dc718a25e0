/* The MPI bricks engine: sort-last shear-warp (issue 4, item 2).  See
 * docs/distributed.md, "Sort-last: mpi-bricks".
 *
 * The object index space (i, j, k) is split into a p0 × p1 × p2 grid of
 * bricks, one per rank, the shape chosen so that the bricks are near cubic
 * (least brick surface; ranks past the largest product that fits the
 * volume stay idle).  Bricks do not depend on the view, but the fused
 * kernels read x contiguously, so a rank holds its brick in the layout of
 * the frame's permutation, and only that one copy: a change of principal
 * axis frees it and fetches the brick again straight into the new layout
 * (read by offset, or sent by rank 0).  Each rank holds its brick plus the
 * voxels the resampler and central differences read past it: [lo−1, hi+2)
 * on every axis, clamped to the volume.
 *
 * sc_render factors the view of the WHOLE volume once (the geometry hook
 * gives every rank rank 0's header, so the sc_factor is the same on every
 * rank); each rank runs the ordinary shear-warp of its brick only: for
 * each slice z of the brick (front to back), each intermediate row whose
 * voxel row y = v + b_y falls in the brick, the pixels whose voxel x = u +
 * b_x falls in the brick (ownership by the floor of the sample position,
 * as the worker grid's tiles: the first brick on an axis also takes index
 * −1, the last one everything past its end), through the same spanner
 * (fused kernel or handlers) as mpi-columns.  So every sample of the
 * serial engine is taken by exactly one rank, with the same bits, into
 * that rank's full-size intermediate accumulator image (initialised to the
 * integrator's acc_init).
 *
 * Compositing (src/engine/mpi_composite.c): direct-send to rank 0 or
 * binary swap, chosen by sc_mpi_set_composite (the default picks by
 * bytes), over the bricks in depth order.  Depth order: along one ray the
 * slice index moves monotonically, and with it the sample's x and y (x = u
 * − o_x(z)), so the brick coordinates (c_x, c_y, c_z) of the samples along
 * any ray are monotone with fixed directions d_q (d_z = z_step, d_x =
 * −sign(o_x(z_back) − o_x(z_front)), likewise d_y; 0 when the ray never
 * moves on that axis). Brick B follows brick A on some ray only if
 * d_q·(c_B − c_A) ≥ 0 on every axis with one strict, hence key = Σ d_q·c_q
 * is strictly larger for B: sorting by key is a depth order consistent
 * with every ray.  Bricks a ray misses contribute acc_init, which every
 * fold leaves unchanged exactly.
 *
 * The brick comes from the distributed volume (src/engine/mpi_volume.c):
 * raw and uncompressed NIfTI files are read per brick by every rank (pread
 * per object row, no rank holds the whole volume; the value range is an
 * MPI_Allreduce); every other format is read by rank 0, which keeps the
 * whole volume and sends each rank its brick (cached while the volume,
 * the rank count and the principal axis stay).  Errors on any rank are agreed (sc_mpi_agree). */
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "engine/engine.h"
#include "engine/mpi_composite.h"
#include "engine/mpi_warp.h"
#include "engine/mpi_engine.h"
#include "engine/mpi_runtime.h"
#include "engine/mpi_volume.h"
#include "core/alloc.h"

static const sc_mpi_part_names names = {"brick", "brick takes", "brick", "bricks", "bricks"};

/* ---- the brick grid -------------------------------------------------- */

/* p[0] × p[1] × p[2] bricks (each p[q] <= dim[q]) for at most `ranks`:
 * the largest count that fits, the least total brick surface. */
static void brick_shape(int ranks, const int64_t dim[3], int p[3])
{
    p[0] = p[1] = p[2] = 1;
    for (int b = ranks; b >= 1; b--) {
        double best = -1.0;
        for (int a = 1; a <= b; a++) {
            if (b % a || a > dim[0])
                continue;
            for (int c = 1; c <= b / a; c++) {
                if ((b / a) % c || c > dim[1])
                    continue;
                int e = b / a / c;
                if (e > dim[2])
                    continue;
                double s0 = (double)dim[0] / a, s1 = (double)dim[1] / c, s2 = (double)dim[2] / e;
                double cost = s0 * s1 + s1 * s2 + s0 * s2;
                if (best < 0 || cost < best - 1e-9) {
                    best = cost;
                    p[0] = a;
                    p[1] = c;
                    p[2] = e;
                }
            }
        }
        if (best >= 0)
            return;
    }
}

typedef struct brick {
    int c[3];                 /* brick coordinates in object axes */
    int64_t lo[3], hi[3];     /* owned voxels (object axes) */
    int64_t hlo[3], hn[3];    /* the held copy: origin and dims */
} brick;

static void brick_bounds(const int64_t dim[3], const int p[3], int b, brick *k)
{
    k->c[0] = b % p[0];
    k->c[1] = (b / p[0]) % p[1];
    k->c[2] = b / (p[0] * p[1]);
    for (int q = 0; q < 3; q++) {
        k->lo[q] = dim[q] * k->c[q] / p[q];
        k->hi[q] = dim[q] * (k->c[q] + 1) / p[q];
        k->hlo[q] = k->lo[q] - 1 > 0 ? k->lo[q] - 1 : 0;
        int64_t h1 = k->hi[q] + 2 < dim[q] ? k->hi[q] + 2 : dim[q];
        k->hn[q] = h1 - k->hlo[q];
    }
}

/* ---- this rank's brick, kept across frames -------------------------- */

typedef struct brick_cache {
    int valid;
    uint64_t key[7];          /* rank 0's volume identity, the grid, perm */
    brick b;
    void *data;               /* the held brick in the permuted layout of
                                 perm (x contiguous, as the fused kernels
                                 read it): the one copy a rank holds */
    int perm[3];
    double vmin, vmax;
    double fetch_ms;
    unsigned long long bytes;
} brick_cache;

/* What the engine keeps in a pipeline across frames (its state slot). */
typedef struct bricks_state {
    sc_mpi_engine_state base; /* the frame's volume, this rank's threads */
    brick_cache brick;
    sc_mpi_composite_report report;   /* the last frame's compositing */
} bricks_state;

/* The state whose report sc_mpi_last_composite returns: the last one
 * written (the public call has no pipeline); cleared when it is freed. */
static const bricks_state *g_last;

int sc_mpi_last_composite(sc_mpi_composite_report *out)
{
    if (g_last && out)
        *out = g_last->report;
    return g_last != NULL;
}

static void brick_cache_clear(brick_cache *bc)
{
    free(bc->data);
    memset(bc, 0, sizeof *bc);
}

static void bricks_state_free(void *p)
{
    bricks_state *st = p;
    if (!st)
        return;
    if (g_last == st)
        g_last = NULL;
    brick_cache_clear(&st->brick);
    sc_mpi_engine_state_release(&st->base);
    free(st);
}

/* The held box of brick r of the grid arg (the parts rank 0 cuts). */
struct brick_grid {
    const int64_t *dim;
    const int *p;
};

static void held_box(void *arg, int r, sc_mpi_box *b)
{
    const struct brick_grid *g = arg;
    brick k;
    brick_bounds(g->dim, g->p, r, &k);
    for (int q = 0; q < 3; q++) {
        b->lo[q] = k.hlo[q];
        b->hi[q] = k.hlo[q] + k.hn[q];
    }
}

/* Makes st->brick hold this rank's brick in the layout of the
 * permutation perm (collective): read straight into it by offset, or cut
 * in it by rank 0 and sent.  The old brick is freed first, so a rank never
 * holds two. */
static int fetch_brick(sc_context *ctx, bricks_state *st, const sc_volume *vol,
                       const sc_mpi_frame_volume *fv, const uint64_t key[7], const int p[3],
                       const int perm[3])
{
    const int rank = sc_mpi_rank(), nb = p[0] * p[1] * p[2];
    struct brick_grid grid = {fv->h.dim, p};
    brick_cache *bc = &st->brick;
    uint64_t t0 = sc_now_ns();
    int rc = SC_OK;

    brick_cache_clear(bc);
    if (rank < nb) {
        sc_mpi_box b;
        size_t bytes = 0;
        brick_bounds(fv->h.dim, p, rank, &bc->b);
        held_box(&grid, rank, &b);
        rc = sc_mpi_part_fetch(ctx, vol, fv, &b, perm, &names, 1, &bc->data, &bytes);
        bc->bytes = bytes;
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto fail;
    if (fv->raw) {
        const int64_t *hn = bc->b.hn;
        sc_mpi_data_range(rank < nb ? bc->data : NULL, (sc_dtype)fv->h.type,
                          hn[0] * hn[1] * hn[2], fv->h.slope, fv->h.inter, &bc->vmin,
                          &bc->vmax);
    } else {
        bc->vmin = fv->h.vmin;
        bc->vmax = fv->h.vmax;
        if ((rc = sc_mpi_part_scatter(ctx, vol, fv, nb, held_box, &grid, perm, &names,
                                      bc->data, bc->bytes, 200)))
            goto fail;
    }
    memcpy(bc->key, key, sizeof bc->key);
    memcpy(bc->perm, perm, sizeof bc->perm);
    bc->valid = 1;
    bc->fetch_ms = (double)(sc_now_ns() - t0) * 1e-6;
    return SC_OK;
fail:
    brick_cache_clear(bc);
    return rc;
}

static int sgn_d(double a)
{
    return a > 1e-12 ? 1 : a < -1e-12 ? -1 : 0;
}

static int cmp_order(const void *a, const void *b)
{
    const sc_mpi_depth *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return x->b < y->b ? -1 : x->b > y->b;
}

/* ---- the engine ------------------------------------------------------ */

/* One frame of this rank: its brick seen as a volume through the fast
 * path of the threads engine (the handlers, what runs a span, empty-space
 * skipping over the brick's own bricks, ea termination, the accumulators),
 * the compositing. */
typedef struct bricks_frame {
    sc_fast_frame l;           /* the frame over the brick */
    sc_volume lv;              /* the brick as a volume */
    sc_fast_team team;         /* one worker per thread */
    sc_pool *pool;             /* this rank's threads, NULL: one */
    int nthreads, worker;
    int64_t lo[3], hi[3], lorg[3];   /* owned samples, the copy's origin
                                        (permuted axes) */
    float *acc;                /* l's */
    sc_mpi_depth *order;
    sc_mpi_rect *foot;         /* every rank's footprint */
    sc_mpi_rect *own;          /* every rank's part of the composite */
    sc_mpi_compositor comp;
} bricks_frame;

/* This rank's brick as the frame's volume, in the permuted layout, and
 * the samples it owns. */
static void frame_volume(bricks_frame *bf, const brick_cache *bc, const sc_mpi_header *hd,
                         const sc_factor *f, const int pg[3])
{
    const brick *bk = &bc->b;
    memset(&bf->lv, 0, sizeof bf->lv);
    sc_mpi_header_to(hd, &bf->lv);
    bf->lv.vmin = bc->vmin;
    bf->lv.vmax = bc->vmax;
    if (!bf->worker) {
        static const unsigned char none[8];   /* an idle rank reads nothing */
        bf->lv.data = (void *)none;
        bf->lv.dim[0] = bf->lv.dim[1] = bf->lv.dim[2] = 1;
        return;
    }
    bf->lv.data = bc->data;
    for (int q = 0; q < 3; q++) {
        int a = f->perm[q];
        bf->lv.dim[q] = bk->hn[a];
        bf->lorg[q] = bk->hlo[a];
        /* owned by the floor of the sample position; the edge bricks take
         * everything past the volume's edge */
        bf->lo[q] = bk->c[a] == 0 && q < 2 ? INT64_MIN / 4 : bk->lo[a];
        bf->hi[q] = bk->c[a] == pg[a] - 1 && q < 2 ? INT64_MAX / 4 : bk->hi[a];
    }
}

/* What the frame allocates before it samples; failures agreed.  fresh:
 * the brick is new this frame. */
static int frame_setup(sc_context *ctx, bricks_state *st, const sc_engine_job *job, int fresh,
                       int nb, bricks_frame *bf)
{
    const int size = sc_mpi_size();
    int rc = sc_mpi_rank_pool(ctx, &st->base, bf->nthreads, &bf->pool);
    if (!rc && !bf->pool)
        bf->nthreads = 1;
    /* no intermediate sc_image: every rank finishes and warps its own
     * part of the float accumulator (mpi_warp.c) */
    if (!rc)
        rc = sc_mpi_fast_setup(ctx, job, &st->base, &bf->lv, bf->lorg, bf->worker, fresh, 1, 0,
                               &bf->l);
    bf->acc = bf->l.acc;
    if (!rc && (!(bf->order = sc_calloc((size_t)nb, sizeof *bf->order)) ||
                !(bf->foot = sc_calloc((size_t)size, sizeof *bf->foot)) ||
                !(bf->own = sc_calloc((size_t)size, sizeof *bf->own))))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the compositing plan");
    if (!rc)
        rc = sc_mpi_report_room(ctx, &st->base);
    if (!rc && bf->worker)
        rc = sc_fast_team_init(ctx, &bf->team, &bf->l);
    return sc_mpi_agree(ctx, rc);
}

static void frame_release(bricks_frame *bf)
{
    sc_fast_team_release(&bf->team);
    sc_fast_frame_release(&bf->l);   /* acc and inter too */
    free(bf->order);
    free(bf->foot);
    free(bf->own);
    sc_mpi_composite_end(&bf->comp);
}

/* The pixels this rank's brick touches (the same slice loop that bounds
 * its samples), known before anything is sampled. */
static sc_mpi_rect footprint(const sc_factor *f, const int64_t lo[3], const int64_t hi[3])
{
    int bu0 = f->inter_w, bu1 = -1, bv0 = f->inter_h, bv1 = -1;
    sc_mpi_rect mine = {0, 0, 0, 0};
    for (int64_t k = 0; k < f->n[2]; k++) {
        sc_slice sl;
        if (!sc_slice_setup(f, k, &sl) || sl.z < lo[2] || sl.z >= hi[2])
            continue;
        int64_t ua = lo[0] - sl.bx > sl.u0 ? lo[0] - sl.bx : sl.u0;
        int64_t ub = hi[0] - 1 - sl.bx < sl.u1 ? hi[0] - 1 - sl.bx : sl.u1;
        int64_t va = lo[1] - sl.by > sl.v0 ? lo[1] - sl.by : sl.v0;
        int64_t vb = hi[1] - 1 - sl.by < sl.v1 ? hi[1] - 1 - sl.by : sl.v1;
        if (ua > ub || va > vb)
            continue;
        if (ua < bu0) bu0 = (int)ua;
        if (ub > bu1) bu1 = (int)ub;
        if (va < bv0) bv0 = (int)va;
        if (vb > bv1) bv1 = (int)vb;
    }
    if (bu1 >= bu0 && bv1 >= bv0)
        mine = (sc_mpi_rect){bu0, bv0, bu1 + 1, bv1 + 1};
    return mine;
}

/* The bricks' depth order for f (see the top of this file), the same on
 * every rank. */
static void depth_order(const sc_factor *f, const int64_t dim[3], const int pg[3], int nb,
                        sc_mpi_depth *order)
{
    int d[3];
    const int64_t zb = f->z_first + (f->n[2] - 1) * f->z_step;
    d[0] = -sgn_d(sc_factor_offset_x(f, zb) - sc_factor_offset_x(f, f->z_first));
    d[1] = -sgn_d(sc_factor_offset_y(f, zb) - sc_factor_offset_y(f, f->z_first));
    d[2] = f->z_step;
    for (int b = 0; b < nb; b++) {
        brick k;
        brick_bounds(dim, pg, b, &k);
        order[b].b = b;
        order[b].key = 0;
        for (int q = 0; q < 3; q++)
            order[b].key += d[q] * k.c[f->perm[q]];
    }
    qsort(order, (size_t)nb, sizeof *order, cmp_order);
}

/* What each rank holds and spent, to rank 0 (sc_mpi_last_frame_report,
 * as mpi-columns); collective. */
static void frame_report(bricks_state *st, const bricks_frame *bf, const sc_factor *f,
                         const sc_volume *vol, int fetched, double comp_ms,
                         uint64_t sent, const sc_mpi_traffic *tr)
{
    const sc_mpi_frame_volume *fv = &st->base.fv;
    const brick_cache *bc = &st->brick;
    const size_t es = sc_dtype_size((sc_dtype)fv->h.type);
    const uint64_t whole = (uint64_t)(fv->h.dim[0] * fv->h.dim[1] * fv->h.dim[2]) * es;
    const int rank = sc_mpi_rank();
    sc_mpi_rank_report me;
    sc_mpi_frame_report fr;
    memset(&me, 0, sizeof me);
    me.worker = bf->worker;
    me.threads = bf->nthreads;
    if (bf->worker) {      /* the owned brick's object x and y */
        me.tile[0] = bc->b.lo[0];
        me.tile[1] = bc->b.hi[0];
        me.tile[2] = bc->b.lo[1];
        me.tile[3] = bc->b.hi[1];
    }
    me.tile_bytes = bf->worker ? bc->bytes : 0;
    me.whole_bytes = rank == 0 && !fv->raw && vol && vol->data ? whole : 0;
    me.sent_bytes = sent;
    me.image_sent_bytes = tr->sent;
    me.image_recv_bytes = tr->recv;
    me.composite_ms = comp_ms;
    me.fetch_ms = fetched ? bc->fetch_ms : 0.0;
    memset(&fr, 0, sizeof fr);
    fr.ranks = sc_mpi_size();
    fr.threads = bf->nthreads;
    fr.axis = f->perm[2];
    fr.retiled = fetched;
    fr.volume_bytes = whole;
    fr.final_bytes = 12 * (uint64_t)f->width * (uint64_t)f->height;
    sc_mpi_report_gather(&st->base, &me, &fr);
}

/* The geometry hook: rank 0's volume header on every rank (sc_render
 * factors the whole volume's view with it, the same sc_factor on every
 * rank), kept in the pipeline for render. */
static int bricks_geometry(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                           sc_volume *header)
{
    return sc_mpi_engine_geometry(ctx, &sc_engine_mpi_bricks_class, sizeof(bricks_state),
                                  "sc_mpi_bricks_volume_load",
                                  " (raw files: load with sc_mpi_bricks_volume_load)", vol, p,
                                  header);
}

static int bricks_render(sc_context *ctx, const sc_engine_job *job)
{
    const sc_render_options *opt = job->opt;
    const sc_factor *f = job->f;       /* the whole volume's, the same on every rank */
    sc_frame_stats *stats = job->stats;
    uint64_t t_setup = sc_now_ns();
    bricks_state *st = sc_mpi_engine_state_of(job->p, &sc_engine_mpi_bricks_class);
    const sc_mpi_frame_volume *fv = &st->base.fv;
    bricks_frame bf;
    int rc = SC_OK, pg[3] = {1, 1, 1};
    uint64_t key[7] = {0};

    memset(&bf, 0, sizeof bf);
    bf.nthreads = opt->threads > 0 ? opt->threads : 1;
    const int rank = sc_mpi_rank(), size = sc_mpi_size();

    /* 1. this rank's brick, in the layout of the frame's permutation:
     * kept while the volume, the rank count and the principal axis stay.
     * Agreed: the ranks' pipelines need not have the same history (a
     * server's sessions on rank 0, one pipeline on the others) */
    brick_shape(size, fv->h.dim, pg);
    memcpy(key, fv->key, sizeof fv->key);
    key[3] = (uint64_t)pg[0];
    key[4] = (uint64_t)pg[1];
    key[5] = (uint64_t)pg[2];
    key[6] = (uint64_t)(f->perm[0] | f->perm[1] << 2 | f->perm[2] << 4);
    const int nb = pg[0] * pg[1] * pg[2];
    bf.worker = rank < nb;
    int fetched = !st->brick.valid || memcmp(st->brick.key, key, sizeof key);
    sc_mpi_allreduce(&fetched, 1, SC_MPI_INT, SC_MPI_MAX);
    if (fetched && (rc = fetch_brick(ctx, st, job->vol, fv, key, pg, f->perm)))
        return rc;

    /* 2. the frame over the local copy, in the permuted layout */
    frame_volume(&bf, &st->brick, &fv->h, f, pg);
    if ((rc = frame_setup(ctx, st, job, fetched, nb, &bf)))
        goto done;

    /* 3. the plan: every brick's footprint, the bricks' depth order, the
     * scheme and its buffers */
    sc_mpi_rect mine = bf.worker ? footprint(f, bf.lo, bf.hi) : (sc_mpi_rect){0, 0, 0, 0};
    sc_mpi_runtime()->allgather(&mine, sizeof mine, bf.foot);
    depth_order(f, fv->h.dim, pg, nb, bf.order);
    bf.comp.nb = nb;
    bf.comp.order = bf.order;
    bf.comp.foot = bf.foot;
    bf.comp.W = f->inter_w;
    bf.comp.H = f->inter_h;
    bf.comp.out_w = f->width;
    bf.comp.out_h = f->height;
    bf.comp.mode = bf.l.h[SC_INTEGRATE]->cls->mode;
    bf.comp.stop = bf.l.stop;
    rc = sc_mpi_composite_begin(ctx, &bf.comp);
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    const float *init = bf.l.h[SC_INTEGRATE]->cls->acc_init;   /* acc is clear */
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    /* 4. the brick's samples, slice by slice front to back */
    if (bf.worker)
        sc_fast_rows(&bf.l, job->pregion, bf.lo, bf.hi, mine.y0, mine.y1, &bf.team);

    /* 5. the partial images composited: on rank 0 (direct-send) or in
     * regions of every participant (binary swap) */
    uint64_t t_comp = sc_now_ns(), sent = 0;
    sc_mpi_composite_run(&bf.comp, init, bf.acc, mine, &sent);
    double comp_ms = (double)(sc_now_ns() - t_comp) * 1e-6;
    if (bf.worker)
        sc_workers_stats(bf.team.ws, bf.team.n, stats);
    st->base.samples = stats->samples;
    st->base.skipped = stats->skipped;
    sc_mpi_traffic tr = {sent, rank < nb ? 16 * (uint64_t)bf.comp.brecv[rank] : 0};

    /* 6. each rank finishes and warps its part, rank 0 gathers the final
     * pixels (with direct-send: rank 0 holds it all, warps it all) */
    sc_mpi_composite_owned(&bf.comp, size, bf.own);
    const sc_mpi_warp wj = {&bf.l.fr, bf.l.h, bf.l.spanner.need_rgba, bf.own,
                            bf.comp.swap || rank != 0 ? bf.acc : bf.comp.res, f->inter_w,
                            f->inter_h, rank == 0 ? job->out : NULL, f->width, f->height,
                            bf.pool, opt->timings};
    if ((rc = sc_mpi_warp_run(ctx, &wj, stats, &tr)))
        goto done;
    uint64_t part[5] = {sent, stats->samples, bf.worker ? st->brick.bytes : 0, tr.sent,
                        stats->skipped}, sum[5];
    sc_mpi_reduce(part, sum, 5, SC_MPI_U64, SC_MPI_SUM, 0);
    sc_mpi_composite_record(&bf.comp, comp_ms, &st->report);
    g_last = st;
    frame_report(st, &bf, f, job->vol, fetched, comp_ms, sent, &tr);
    if (rank == 0) {
        stats->samples = sum[1];
        stats->skipped = sum[4];
        stats->comm_bytes = sum[3] + (fetched && !fv->raw ? sum[2] - st->brick.bytes : 0);
        stats->comm_ms = comp_ms + (fetched ? st->brick.fetch_ms : 0.0);
    }
    rc = sc_mpi_agree(ctx, rc);
done:
    frame_release(&bf);
    return rc;
}

const sc_engine_class sc_engine_mpi_bricks_class = {
    .name = "mpi-bricks",
    .help = "sort-last on MPI ranks (mpirun -n N): volume bricks, partial images composited in depth order",
    .id = SC_ENGINE_MPI_BRICKS,
    .flags = SC_ENGINE_SHEAR_WARP | SC_ENGINE_DISTRIBUTED | SC_ENGINE_THREADED,
    .params = sc_engine_rank_params,
    .load = sc_mpi_bricks_volume_load,
    .geometry = bricks_geometry,
    .render = bricks_render,
    .state_free = bricks_state_free,
};
