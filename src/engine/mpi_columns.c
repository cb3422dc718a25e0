/* The MPI columns engine: the paper's worker grid (src/engine/grid.c) with
 * one MPI rank per worker, on a periodic torus of ranks
 * (src/engine/comm_mpi.c, through the runtime's grid).  See
 * docs/distributed.md.
 *
 * Ranks form the px × py grid of sc_grid_shape over the permuted (x, y)
 * plane of the frame's principal axis.  Rank w owns the voxel columns of
 * its tile [x0, x1) × [y0, y1) through all slices and holds only them plus
 * the edges that bilinear samples and central differences read: a local
 * copy of [x0−1, x1+2) × [y0−1, y1+2) × all z clamped to the volume, in
 * the permuted layout, with its own dims.  Spans are translated to local
 * indices; inside the copy every read is one the serial engine makes, and
 * the copy ends exactly where the volume does only at the volume's edge,
 * so clamping there is the serial engine's and the image is bit for bit
 * the same.
 *
 * The copy comes from the distributed volume (src/engine/mpi_volume.c):
 * read by offset from the file by every rank, or cut out of rank 0's whole
 * copy and sent; when only the principal axis or the grid changed, the
 * ranks transpose the copies they hold among themselves (one
 * MPI_Alltoallv, below) instead.  Retired rays go into a rank-local
 * intermediate accumulator image (each intermediate pixel is retired by
 * exactly one rank), reduce-scattered into N strips of rows, each rank
 * keeping per pixel of its strip the value that is not the integrator's
 * initial one; every rank then finishes its strip, warps the final
 * pixels whose source lies in it and rank 0 gathers those
 * (src/engine/mpi_warp.c).  Errors on any rank are agreed
 * (sc_mpi_agree) so that every rank returns the same status and rank 0 has
 * the failing rank's message. */
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "engine/comm.h"
#include "engine/engine.h"
#include "engine/mpi_engine.h"
#include "engine/mpi_runtime.h"
#include "engine/mpi_volume.h"
#include "engine/mpi_warp.h"
#include "core/alloc.h"

static const sc_mpi_part_names names = {"columns", "columns take", "tile", "columns",
                                        "volume columns"};

/* ---- this rank's tile, kept across frames --------------------------- */

typedef struct tile_cache {
    int valid;
    uint64_t key[6];             /* rank 0's volume identity, perm, grid */
    int perm[3];                 /* the frame's permutation, */
    int64_t n[3];                /* its permuted volume dims */
    int px, py;                  /* and grid */
    int transposed;              /* 1: made by the MPI_Alltoallv transposition */
    int64_t lx0, ly0, ln[3];     /* the local copy: origin and dims */
    void *data;
    double vmin, vmax;           /* the volume's range (raw: allreduced) */
    double fetch_ms;             /* what making it cost */
    unsigned long long bytes;    /* voxel bytes this rank received or read */
} tile_cache;

/* What the engine keeps in a pipeline across frames (its state slot). */
typedef struct columns_state {
    sc_mpi_engine_state base;    /* the frame's volume, this rank's threads,
                                    the last frame's report */
    tile_cache tile;
} columns_state;

static void columns_state_free(void *p)
{
    columns_state *st = p;
    if (!st)
        return;
    free(st->tile.data);
    sc_mpi_engine_state_release(&st->base);
    free(st);
}

/* ---- re-tiling on an axis change: MPI_Alltoallv ---------------------- */

static sc_mpi_retile g_retile = SC_MPI_RETILE_TRANSPOSE;

void sc_mpi_set_retile(sc_mpi_retile how)
{
    g_retile = how;
}

/* Rank r's columns under the tiling (n, perm, px, py): the owned ones
 * (held = 0: they partition the volume) or the held copy with its edges. */
static int tile_box(const int64_t n[3], const int perm[3], int px, int py, int r, int held,
                    sc_mpi_box *o)
{
    sc_factor tf;
    sc_grid_tile t;
    if (r >= px * py)
        return 0;
    memset(&tf, 0, sizeof tf);
    memcpy(tf.n, n, sizeof tf.n);
    sc_grid_tile_bounds(&tf, px, py, r, &t);
    int64_t a[3] = {t.x0 < 0 ? 0 : t.x0, t.y0 < 0 ? 0 : t.y0, 0}, b[3] = {t.x1, t.y1, n[2]};
    if (held) {
        a[0] = t.x0 - 1 > 0 ? t.x0 - 1 : 0;
        a[1] = t.y0 - 1 > 0 ? t.y0 - 1 : 0;
        b[0] = t.x1 + 2 < n[0] ? t.x1 + 2 : n[0];
        b[1] = t.y1 + 2 < n[1] ? t.y1 + 2 : n[1];
    }
    for (int q = 0; q < 3; q++) {
        o->lo[perm[q]] = a[q];
        o->hi[perm[q]] = b[q];
    }
    return 1;
}

/* Voxels in a ∩ b (into *o); 0 when empty. */
static int64_t box_meet(const sc_mpi_box *a, const sc_mpi_box *b, sc_mpi_box *o)
{
    int64_t n = 1;
    for (int q = 0; q < 3; q++) {
        o->lo[q] = a->lo[q] > b->lo[q] ? a->lo[q] : b->lo[q];
        o->hi[q] = a->hi[q] < b->hi[q] ? a->hi[q] : b->hi[q];
        if (o->hi[q] <= o->lo[q])
            return 0;
        n *= o->hi[q] - o->lo[q];
    }
    return n;
}

/* Copies the box m out of the old copy t (its layout: t->perm, origin
 * lx0, ly0, dims ln) in the order of the permutation pn (x fastest), as the
 * receiver lays it out: row (y, z) of the box to dst + (y·dy + z·dz)·es,
 * relative to the box's corner (dy = 0: rows one after the other, for a
 * send buffer). */
static void pack_meet(const tile_cache *t, const int pn[3], const sc_mpi_box *m, size_t es,
                      unsigned char *dst, int64_t dy, int64_t dz)
{
    unsigned char *const base = dst;
    const int64_t so[3] = {1, t->ln[0], t->ln[0] * t->ln[1]}, oo[3] = {t->lx0, t->ly0, 0};
    int64_t st[3], org[3];          /* per object axis */
    for (int q = 0; q < 3; q++) {
        st[t->perm[q]] = so[q];
        org[t->perm[q]] = oo[q];
    }
    const int a0 = pn[0], a1 = pn[1], a2 = pn[2];
    const int64_t nx = m->hi[a0] - m->lo[a0], sx = st[a0];
    const unsigned char *src = t->data;
    for (int64_t z = m->lo[a2]; z < m->hi[a2]; z++)
        for (int64_t y = m->lo[a1]; y < m->hi[a1]; y++) {
            if (dy)
                dst = base + (size_t)((y - m->lo[a1]) * dy + (z - m->lo[a2]) * dz) * es;
            const unsigned char *row = src + (size_t)((z - org[a2]) * st[a2] +
                                                      (y - org[a1]) * st[a1] +
                                                      (m->lo[a0] - org[a0]) * sx) * es;
            if (sx == 1) {
                memcpy(dst, row, (size_t)nx * es);
                dst += (size_t)nx * es;
                continue;
            }
#define GATHER(T)                                                                 \
    for (int64_t x = 0; x < nx; x++, dst += sizeof(T))                            \
        memcpy(dst, row + (size_t)(x * sx) * sizeof(T), sizeof(T))
            switch (es) {
            case 1: GATHER(uint8_t); break;
            case 2: GATHER(uint16_t); break;
            case 4: GATHER(uint32_t); break;
            default: GATHER(uint64_t); break;
            }
#undef GATHER
        }
}

/* The most this rank holds while transpose_tile runs, in bytes: the old
 * copy, the new one and the send buffer while it packs, then the new copy
 * and both buffers (the old one freed). */
static uint64_t transpose_need(const tile_cache *old, const sc_factor *f, int px, int py,
                               size_t es)
{
    const int rank = sc_mpi_rank(), size = sc_mpi_size();
    sc_mpi_box mine_old, mine_new, b, m;
    const int was = tile_box(old->n, old->perm, old->px, old->py, rank, 0, &mine_old);
    const int is = tile_box(f->n, f->perm, px, py, rank, 1, &mine_new);
    int64_t ns = 0, nr = 0;
    for (int r = 0; r < size; r++) {
        if (r == rank)
            continue;
        if (was && tile_box(f->n, f->perm, px, py, r, 1, &b))
            ns += box_meet(&mine_old, &b, &m);
        if (is && tile_box(old->n, old->perm, old->px, old->py, r, 0, &b))
            nr += box_meet(&b, &mine_new, &m);
    }
    const int64_t nold = old->ln[0] * old->ln[1] * old->ln[2];
    const int64_t nnew = is ? sc_mpi_box_voxels(&mine_new) : 0;
    const int64_t a = nold + nnew + ns, c = nnew + ns + nr;
    return (uint64_t)(a > c ? a : c) * es;
}

/* The new copy *nt (geometry and data buffer set, layout f->perm) made
 * from the old copies of every rank by one MPI_Alltoallv: rank r sends
 * rank r' the voxels it OWNED under the old tiling (the owned columns
 * partition the volume, so each voxel comes from exactly one rank) that
 * r' HOLDS under the new one, edges included, already in r''s order.
 * Frees old->data.  Collective; failures are agreed by the caller. */
static int transpose_tile(sc_context *ctx, tile_cache *old, tile_cache *nt,
                          const sc_factor *f, int px, int py, size_t es)
{
    const int rank = sc_mpi_rank(), size = sc_mpi_size();
    int *cnt = sc_calloc((size_t)size * 4, sizeof *cnt), rc = SC_OK;
    unsigned char *sbuf = NULL, *rbuf = NULL;
    sc_mpi_box mine_old, mine_new, b, m;
    const int was = tile_box(old->n, old->perm, old->px, old->py, rank, 0, &mine_old);
    const int is = tile_box(f->n, f->perm, px, py, rank, 1, &mine_new);
    int64_t ns = 0, nr = 0;

    if (!cnt)
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the transposition's counts");
    int *scount = cnt, *sdisp = cnt + size, *rcount = cnt + 2 * size, *rdisp = cnt + 3 * size;
    int64_t nself = 0;   /* what stays on this rank: copied, not sent */
    for (int r = 0; !rc && r < size; r++) {
        int64_t k = was && tile_box(f->n, f->perm, px, py, r, 1, &b) ? box_meet(&mine_old, &b, &m)
                                                                      : 0;
        if (r == rank) {
            nself = k;
            k = 0;
        }
        sdisp[r] = (int)ns;
        scount[r] = (int)k;
        ns += k;
        k = is && r != rank && tile_box(old->n, old->perm, old->px, old->py, r, 0, &b)
                ? box_meet(&b, &mine_new, &m) : 0;
        rdisp[r] = (int)nr;
        rcount[r] = (int)k;
        nr += k;
    }
    if (!rc && is && nr + nself != nt->ln[0] * nt->ln[1] * nt->ln[2])
        rc = sc_error(ctx, SC_EINTERNAL, "engine mpi-columns: the transposition covers %lld "
                      "of this rank's %lld voxels (a bug)", (long long)(nr + nself),
                      (long long)(nt->ln[0] * nt->ln[1] * nt->ln[2]));
    /* the send buffer now, the receive buffer after the old copy is freed
     * (transpose_need) */
    if (!rc && ns && !(sbuf = sc_malloc((size_t)ns * es)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory (%lld bytes) transposing this rank's "
                      "volume columns", (long long)(ns * (int64_t)es));
    const int64_t ln0 = nt->ln[0], ln01 = nt->ln[0] * nt->ln[1];
    const int64_t org[3] = {nt->lx0, nt->ly0, 0};
    const int a0 = f->perm[0], a1 = f->perm[1], a2 = f->perm[2];
    for (int r = 0; !rc && was && r < size; r++) {
        if ((r != rank && !scount[r]) || (r == rank && !nself) ||
            !tile_box(f->n, f->perm, px, py, r, 1, &b) || !box_meet(&mine_old, &b, &m))
            continue;
        if (r != rank)
            pack_meet(old, f->perm, &m, es, sbuf + (size_t)sdisp[r] * es, 0, 0);
        else     /* straight into the new copy */
            pack_meet(old, f->perm, &m, es,
                      (unsigned char *)nt->data +
                          (size_t)((m.lo[a2] - org[2]) * ln01 + (m.lo[a1] - org[1]) * ln0 +
                                   (m.lo[a0] - org[0])) * es, ln0, ln01);
    }
    free(old->data);
    old->data = NULL;
    if (!rc && nr && !(rbuf = sc_malloc((size_t)nr * es)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory (%lld bytes) transposing this rank's "
                      "volume columns", (long long)(nr * (int64_t)es));
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    sc_mpi_runtime()->alltoallv(sbuf, scount, sdisp, rbuf, rcount, rdisp, es);
    /* each block is a box of the new copy in its own order: rows along x */
    for (int r = 0; is && r < size; r++) {
        if (!rcount[r] || !tile_box(old->n, old->perm, old->px, old->py, r, 0, &b) ||
            !box_meet(&b, &mine_new, &m))
            continue;
        const size_t row = (size_t)(m.hi[a0] - m.lo[a0]) * es;
        const unsigned char *src = rbuf + (size_t)rdisp[r] * es;
        unsigned char *dst = nt->data;
        for (int64_t z = m.lo[a2]; z < m.hi[a2]; z++)
            for (int64_t y = m.lo[a1]; y < m.hi[a1]; y++, src += row)
                memcpy(dst + (size_t)((z - org[2]) * ln01 + (y - org[1]) * ln0 +
                                      (m.lo[a0] - org[0])) * es, src, row);
    }
done:
    free(sbuf);
    free(rbuf);
    free(cnt);
    return rc;
}

/* The held columns of rank r under the tiling of arg (the parts rank 0
 * cuts). */
struct tiling {
    const sc_factor *f;
    int px, py;
};

static void held_box(void *arg, int r, sc_mpi_box *b)
{
    const struct tiling *t = arg;
    tile_box(t->f->n, t->f->perm, t->px, t->py, r, 1, b);
}

/* Makes st->tile hold this rank's copy for the grid (collective). */
static int fetch_tile(sc_context *ctx, columns_state *st, const sc_volume *vol,
                      const sc_mpi_frame_volume *fv, const uint64_t key[6],
                      const sc_factor *f, int px, int py)
{
    const int rank = sc_mpi_rank(), ntiles = px * py;
    const size_t es = sc_dtype_size((sc_dtype)fv->h.type);
    uint64_t t0 = sc_now_ns();
    tile_cache *nt = &st->tile;
    int rc = SC_OK;

    /* the same volume with another axis or grid: transpose the copies the
     * ranks hold.  Only when every rank holds the same old tiling: the
     * caches live in pipelines, and under serve rank 0 has one per session
     * while the other ranks have one, so their histories can differ (the
     * send and receive counts would not match) */
    tile_cache old = *nt;
    int tr = g_retile == SC_MPI_RETILE_TRANSPOSE && old.valid &&
             !memcmp(old.key, key, 3 * sizeof key[0]);
    uint64_t held[2][6];
    for (int q = 0; q < 6; q++)
        held[0][q] = held[1][q] = old.valid ? old.key[q] : UINT64_MAX;
    sc_mpi_allreduce(held[0], 6, SC_MPI_U64, SC_MPI_MIN);
    sc_mpi_allreduce(held[1], 6, SC_MPI_U64, SC_MPI_MAX);
    tr = tr && !memcmp(held[0], held[1], sizeof held[0]);
    /* and only when every rank's transposition fits --max-memory (it
     * holds up to three copies a while, transpose_need): else every rank
     * fetches afresh, holding one */
    const size_t limit = vol && vol->source ? vol->source->max_bytes : 0;
    if (tr && limit && transpose_need(&old, f, px, py, es) > limit)
        tr = 0;
    sc_mpi_allreduce(&tr, 1, SC_MPI_INT, SC_MPI_MIN);
    if (!tr) {
        free(old.data);
        old.data = NULL;
    }
    memset(nt, 0, sizeof *nt);
    if (rank < ntiles) {
        sc_mpi_box b;
        size_t bytes = 0;
        tile_box(f->n, f->perm, px, py, rank, 1, &b);
        nt->lx0 = b.lo[f->perm[0]];
        nt->ly0 = b.lo[f->perm[1]];
        for (int q = 0; q < 3; q++)
            nt->ln[q] = b.hi[f->perm[q]] - b.lo[f->perm[q]];
        rc = sc_mpi_part_fetch(ctx, vol, fv, &b, f->perm, &names, !tr, &nt->data, &bytes);
        nt->bytes = bytes;
    }
    if ((rc = sc_mpi_agree(ctx, rc))) {
        free(old.data);
        goto fail;
    }
    if (tr) {
        nt->vmin = old.vmin;
        nt->vmax = old.vmax;
        nt->transposed = 1;
        if ((rc = transpose_tile(ctx, &old, nt, f, px, py, es)))
            goto fail;
    } else if (fv->raw) {
        sc_mpi_data_range(rank < ntiles ? nt->data : NULL, (sc_dtype)fv->h.type,
                          nt->ln[0] * nt->ln[1] * nt->ln[2], fv->h.slope, fv->h.inter,
                          &nt->vmin, &nt->vmax);
    } else {
        struct tiling t = {f, px, py};
        nt->vmin = fv->h.vmin;
        nt->vmax = fv->h.vmax;
        if ((rc = sc_mpi_part_scatter(ctx, vol, fv, ntiles, held_box, &t, f->perm, &names,
                                      nt->data, nt->bytes, 100)))
            goto fail;
    }
    memcpy(nt->key, key, sizeof nt->key);
    memcpy(nt->perm, f->perm, sizeof nt->perm);
    memcpy(nt->n, f->n, sizeof nt->n);
    nt->px = px;
    nt->py = py;
    nt->valid = 1;
    nt->fetch_ms = (double)(sc_now_ns() - t0) * 1e-6;
    return SC_OK;
fail:
    free(nt->data);
    memset(nt, 0, sizeof *nt);
    return rc;
}

/* ---- the engine ------------------------------------------------------ */

/* One frame of this rank: its copy seen as a volume through the fast
 * path (the handlers, what runs a span, empty-space skipping over the
 * copy's own bricks, the accumulators), its tile of the grid. */
typedef struct columns_frame {
    sc_fast_frame l;           /* the frame over the local copy */
    sc_grid g;
    sc_grid_tile tile;
    sc_mpi_rect *strips;       /* every rank's rows of the intermediate image */
    float *acc;                /* l's */
    int64_t npix;
    sc_worker *wks;            /* one per thread of pool */
    sc_pool *pool;             /* this rank's threads, NULL: one */
    int nthreads, worker;
} columns_frame;

/* The intermediate pixels the rays of tile t can be retired at: pixel u
 * samples permuted column u − o_x(z) in slice z, and a ray is in t's window
 * while that column is in t (o linear in z: its extremes are the end
 * slices), with two pixels to spare each side for the floors. */
static sc_mpi_rect retired_bounds(const sc_factor *f, const sc_grid_tile *t)
{
    const int64_t zl = f->n[2] - 1;
    const double ox0 = sc_factor_offset_x(f, 0), ox1 = sc_factor_offset_x(f, zl);
    const double oy0 = sc_factor_offset_y(f, 0), oy1 = sc_factor_offset_y(f, zl);
    double u0 = (double)t->x0 + floor(ox0 < ox1 ? ox0 : ox1) - 2;
    double u1 = (double)t->x1 + ceil(ox0 > ox1 ? ox0 : ox1) + 2;
    double v0 = (double)t->y0 + floor(oy0 < oy1 ? oy0 : oy1) - 2;
    double v1 = (double)t->y1 + ceil(oy0 > oy1 ? oy0 : oy1) + 2;
    sc_mpi_rect r = {u0 < 0 ? 0 : u0 > f->inter_w ? f->inter_w : (int)u0,
                     v0 < 0 ? 0 : v0 > f->inter_h ? f->inter_h : (int)v0,
                     u1 < 0 ? 0 : u1 > f->inter_w ? f->inter_w : (int)u1,
                     v1 < 0 ? 0 : v1 > f->inter_h ? f->inter_h : (int)v1};
    return r;
}

/* Everything the frame allocates, then the grid's communicator; failures
 * agreed (collective).  fresh: the copy is new this frame. */
static int frame_setup(sc_context *ctx, columns_state *st, const sc_engine_job *job,
                       int fresh, const sc_mpi_header *hd, int px, int py, columns_frame *cf)
{
    const sc_render_options *opt = job->opt;
    const sc_factor *f = job->f;
    const int rank = sc_mpi_rank();
    const tile_cache *tc = &st->tile;
    sc_volume lv;
    int64_t org[3] = {0, 0, 0};
    int rc;

    cf->worker = rank < px * py;
    cf->nthreads = opt->threads > 0 ? opt->threads : 1;
    memset(&lv, 0, sizeof lv);
    sc_mpi_header_to(hd, &lv);
    lv.vmin = tc->vmin;
    lv.vmax = tc->vmax;
    if (cf->worker) {
        lv.data = tc->data;
        memcpy(lv.dim, tc->ln, sizeof lv.dim);
        org[0] = tc->lx0;
        org[1] = tc->ly0;
    } else {
        static const unsigned char none[8];   /* an idle rank reads nothing */
        lv.data = (void *)none;
        lv.dim[0] = lv.dim[1] = lv.dim[2] = 1;
    }
    cf->npix = (int64_t)f->inter_w * f->inter_h;
    rc = sc_mpi_rank_pool(ctx, &st->base, cf->nthreads, &cf->pool);
    /* no intermediate sc_image: every rank finishes and warps its strip of
     * the float accumulator (mpi_warp.c) */
    if (!rc)
        rc = sc_mpi_fast_setup(ctx, job, &st->base, &lv, org, cf->worker, fresh, 0, 0, &cf->l);
    cf->acc = cf->l.acc;
    if (!rc && !(cf->strips = sc_calloc((size_t)sc_mpi_size(), sizeof *cf->strips)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the ranks' strips");
    if (!rc)
        rc = sc_mpi_report_room(ctx, &st->base);
    if (!rc) {
        sc_grid *g = &cf->g;
        g->f = f;
        g->spanner = &cf->l.spanner;
        g->visible = cf->l.visible;    /* the copy's own bricks, local indices */
        memcpy(g->nb, cf->l.nb, sizeof g->nb);
        g->stop = cf->l.stop;
        g->vn[0] = lv.dim[0];
        g->vn[1] = lv.dim[1];
        g->init = cf->l.h[SC_INTEGRATE]->cls->acc_init;
        g->acc = cf->acc;
        g->px = px;
        g->py = py;
        g->maxp = sc_grid_max_strip(f, px, py);
        if (cf->worker) {
            sc_grid_tile_bounds(f, px, py, rank, &cf->tile);
            cf->tile.lx = tc->lx0;
            cf->tile.ly = tc->ly0;
            rc = sc_grid_tile_alloc(ctx, &cf->tile, g->maxp);
            if (!rc && cf->pool) {
                if (!(cf->wks = sc_calloc((size_t)cf->nthreads, sizeof *cf->wks)))
                    rc = sc_error(ctx, SC_ENOMEM, "out of memory for this rank's threads");
                for (int q = 0; !rc && q < cf->nthreads; q++)
                    rc = sc_worker_init(ctx, &cf->wks[q], cf->tile.tw);
            }
        }
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;
    /* collective over the world; idle ranks get no communicator */
    rc = sc_mpi_runtime()->grid(ctx, px, py, cf->g.maxp, &cf->g.comm);
    return sc_mpi_agree(ctx, rc);
}

static void frame_release(columns_frame *cf)
{
    if (cf->g.comm)
        cf->g.comm->ops->destroy(cf->g.comm);
    sc_grid_tile_free(&cf->tile);
    for (int q = 0; cf->wks && q < cf->nthreads; q++)
        sc_worker_release(&cf->wks[q]);
    free(cf->wks);
    sc_fast_frame_release(&cf->l);   /* acc too */
    free(cf->strips);
}

/* What each rank holds and spent, to rank 0 (sc_mpi_last_frame_report);
 * collective. */
static void frame_report(columns_state *st, const columns_frame *cf, const sc_factor *f,
                         const sc_volume *vol, int fetched, double comp_ms, double red_ms,
                         uint64_t strip_bytes, const sc_mpi_traffic *tr)
{
    const tile_cache *tc = &st->tile;
    const sc_mpi_frame_volume *fv = &st->base.fv;
    const int rank = sc_mpi_rank(), nr = sc_mpi_size();
    const size_t es = sc_dtype_size((sc_dtype)fv->h.type);
    const uint64_t whole = (uint64_t)(fv->h.dim[0] * fv->h.dim[1] * fv->h.dim[2]) * es;
    const sc_grid_tile *t = &cf->tile;
    sc_mpi_rank_report me;
    sc_mpi_frame_report fr;
    memset(&me, 0, sizeof me);
    me.worker = cf->worker;
    me.threads = cf->pool ? cf->nthreads : 1;
    me.tile[0] = t->x0 < 0 ? 0 : t->x0;
    me.tile[1] = t->x1;
    me.tile[2] = t->y0 < 0 ? 0 : t->y0;
    me.tile[3] = t->y1;
    me.tile_bytes = cf->worker ? tc->bytes : 0;
    me.whole_bytes = rank == 0 && !fv->raw && vol && vol->data ? whole : 0;
    me.sent_bytes = cf->g.comm ? cf->g.comm->bytes_sent : 0;
    me.composite_ms = comp_ms;
    me.fetch_ms = fetched ? tc->fetch_ms : 0.0;
    me.image_sent_bytes = tr->sent;
    me.image_recv_bytes = tr->recv;
    memset(&fr, 0, sizeof fr);
    fr.ranks = nr;
    fr.px = cf->g.px;
    fr.py = cf->g.py;
    fr.threads = me.threads;
    fr.axis = f->perm[2];
    fr.retiled = fetched;
    fr.transposed = fetched && tc->transposed;
    fr.exchanges = cf->g.comm ? cf->g.comm->exchanges : 0;
    fr.strip_bytes = strip_bytes;
    fr.reduce_bytes = tr->sent;   /* this (rank 0's) part of the reduce-scatter etc. */
    fr.reduce_ms = red_ms;
    fr.final_bytes = 12 * (uint64_t)f->width * (uint64_t)f->height;
    fr.volume_bytes = whole;
    sc_mpi_report_gather(&st->base, &me, &fr);
}

/* The geometry hook: rank 0's volume header on every rank (sc_render
 * factors the view with it), kept in the pipeline for render. */
static int columns_geometry(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                            sc_volume *header)
{
    return sc_mpi_engine_geometry(ctx, &sc_engine_mpi_columns_class, sizeof(columns_state),
                                  "sc_mpi_volume_load", "", vol, p, header);
}

static int columns_render(sc_context *ctx, const sc_engine_job *job)
{
    const sc_render_options *opt = job->opt;
    const sc_factor *f = job->f;       /* the whole volume's, the same on every rank */
    sc_frame_stats *stats = job->stats;
    uint64_t t_setup = sc_now_ns();
    columns_state *st = sc_mpi_engine_state_of(job->p, &sc_engine_mpi_columns_class);
    columns_frame cf;
    int rc = SC_OK, px = 1, py = 1;
    uint64_t key[6];

    memset(&cf, 0, sizeof cf);
    const int rank = sc_mpi_rank();

    /* 1. the grid, the same on every rank */
    sc_grid_shape(sc_mpi_size(), f->n[0], f->n[1], &px, &py);
    memcpy(key, st->base.fv.key, sizeof st->base.fv.key);
    key[3] = (uint64_t)(f->perm[0] | f->perm[1] << 2 | f->perm[2] << 4);
    key[4] = (uint64_t)px;
    key[5] = (uint64_t)py;

    /* 2. this rank's columns: kept until the volume, the axis or the grid
     * changes.  Agreed: the ranks' pipelines need not have the same
     * history (a server's sessions on rank 0, one pipeline on the others) */
    int fetched = !st->tile.valid || memcmp(st->tile.key, key, sizeof key);
    sc_mpi_allreduce(&fetched, 1, SC_MPI_INT, SC_MPI_MAX);
    if (fetched && (rc = fetch_tile(ctx, st, job->vol, &st->base.fv, key, f, px, py)))
        return rc;

    /* 3. the frame over the local copy */
    if ((rc = frame_setup(ctx, st, job, fetched, &st->base.fv.h, px, py, &cf)))
        goto done;
    cf.g.pregion = job->pregion;   /* the region kept, global permuted axes */
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    /* 4. composite this rank's columns, handing strips to the neighbours */
    uint64_t t_comp = sc_now_ns();
    if (cf.worker && (rc = cf.pool ? sc_grid_tile_run_team(&cf.g, &cf.tile, rank, cf.pool,
                                                           cf.wks)
                                   : sc_grid_tile_run(&cf.g, &cf.tile, rank)) == SC_EINTERNAL)
        sc_error(ctx, rc, "engine mpi-columns: a hand-over between ranks did not match "
                 "(a bug)");
    double comp_ms = (double)(sc_now_ns() - t_comp) * 1e-6;
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;

    /* 5. the retired rays reduce-scattered into strips of rows; each rank
     * finishes and warps its strip, rank 0 gathers the final pixels */
    uint64_t t_red = sc_now_ns();
    const int size = sc_mpi_size(), W = f->inter_w, H = f->inter_h;
    sc_mpi_traffic tr = {0, 0};
    for (int q = 0; q < size; q++)
        cf.strips[q] = (sc_mpi_rect){0, (int)((int64_t)H * q / size), W,
                                     (int)((int64_t)H * (q + 1) / size)};
    rc = sc_mpi_scatter_retired(ctx, cf.acc, W, H, cf.l.h[SC_INTEGRATE]->cls->acc_init,
                                cf.worker ? retired_bounds(f, &cf.tile)
                                          : (sc_mpi_rect){0, 0, 0, 0},
                                cf.strips, &tr);
    double red_ms = (double)(sc_now_ns() - t_red) * 1e-6;
    if (rc)
        goto done;
    if (cf.worker)
        sc_workers_stats(cf.pool ? cf.wks : &cf.tile.wk, cf.pool ? cf.nthreads : 1, stats);
    st->base.samples = stats->samples;
    st->base.skipped = stats->skipped;
    const sc_mpi_warp wj = {&cf.l.fr, cf.l.h, cf.l.spanner.need_rgba, cf.strips, cf.acc, W, H,
                            rank == 0 ? job->out : NULL, f->width, f->height, cf.pool,
                            opt->timings};
    if ((rc = sc_mpi_warp_run(ctx, &wj, stats, &tr)))
        goto done;
    uint64_t mine[5] = {cf.g.comm ? cf.g.comm->bytes_sent : 0, stats->samples,
                        cf.worker ? st->tile.bytes : 0, tr.sent, stats->skipped}, sum[5];
    sc_mpi_reduce(mine, sum, 5, SC_MPI_U64, SC_MPI_SUM, 0);
    frame_report(st, &cf, f, job->vol, fetched, comp_ms, red_ms, sum[0], &tr);
    if (rank == 0) {
        stats->samples = sum[1];
        stats->skipped = sum[4];
        /* what the frame sent: strips between ranks, the reduce-scatter,
         * the halo and the final pixels */
        stats->comm_bytes = sum[0] + sum[3];
        stats->comm_ms = red_ms + (fetched ? st->tile.fetch_ms : 0.0);
    }
    rc = sc_mpi_agree(ctx, rc);
done:
    frame_release(&cf);
    return rc;
}

const sc_engine_class sc_engine_mpi_columns_class = {
    .name = "mpi-columns",
    .help = "the worker grid on MPI ranks (mpirun -n N): each rank holds only its volume columns",
    .id = SC_ENGINE_MPI_COLUMNS,
    .flags = SC_ENGINE_SHEAR_WARP | SC_ENGINE_DISTRIBUTED | SC_ENGINE_THREADED,
    .params = sc_engine_rank_params,
    .load = sc_mpi_volume_load,
    .geometry = columns_geometry,
    .render = columns_render,
    .state_free = columns_state_free,
};
