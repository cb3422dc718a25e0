/* The MPI bricks engine: sort-last shear-warp (issue 4, item 2).  See
 * docs/distributed.md, "Sort-last: mpi-bricks".
 *
 * The object index space (i, j, k) is split into a p0 × p1 × p2 grid of
 * bricks, one per rank, the shape chosen so that the bricks are near cubic
 * (least brick surface; ranks past the largest product that fits the
 * volume stay idle).  Bricks never move: they do not depend on the view, so
 * a change of principal axis costs no communication, only a local
 * re-layout of the rank's own brick (the fused kernels read x
 * contiguously).  Each rank holds its brick plus the voxels the resampler
 * and central differences read past it: [lo−1, hi+2) on every axis,
 * clamped to the volume.
 *
 * Every rank factorizes the WHOLE volume (the same sc_factor on every
 * rank) and runs the ordinary shear-warp of its brick only: for each slice
 * z of the brick (front to back), each intermediate row whose voxel row
 * y = v + b_y falls in the brick, the pixels whose voxel x = u + b_x falls
 * in the brick (ownership by the floor of the sample position, as the
 * worker grid's tiles: the first brick on an axis also takes index −1, the
 * last one everything past its end), through the same spanner (fused
 * kernel or handlers) as mpi-columns.  So every sample of the serial
 * engine is taken by exactly one rank, with the same bits, into that
 * rank's full-size intermediate accumulator image (initialised to the
 * integrator's acc_init).
 *
 * Compositing, direct-send to rank 0 (or binary swap: see swap_plan and
 * sc_mpi_set_composite; the default picks by bytes): every rank sends the bounding
 * rectangle of the pixels it touched; rank 0 receives them one brick at a
 * time in depth order and folds them into one accumulator image: `over`
 * (premultiplied, front to back) for ea, max for mip, min (and the
 * "ray met the volume" flag: max) for minip, sum for xray and average
 * (both channels).  Depth order: along one ray the slice index moves
 * monotonically, and with it the sample's x and y (x = u − o_x(z)), so the
 * brick coordinates (c_x, c_y, c_z) of the samples along any ray are
 * monotone with fixed directions d_q (d_z = z_step, d_x = −sign(o_x(z_back)
 * − o_x(z_front)), likewise d_y; 0 when the ray never moves on that axis).
 * Brick B follows brick A on some ray only if d_q·(c_B − c_A) ≥ 0 on every
 * axis with one strict, hence key = Σ d_q·c_q is strictly larger for B:
 * sorting by key is a depth order consistent with every ray.  Bricks a ray
 * misses contribute acc_init, which every fold leaves unchanged exactly.
 *
 * Loading (sc_mpi_bricks_volume_load): raw files are read per brick by
 * every rank (pread per object row, no rank holds the whole volume; the
 * value range is an MPI_Allreduce); every other format is read by rank 0
 * (sc_mpi_volume_load), which keeps the whole volume and sends each rank
 * its brick once (cached while the volume and rank count stay).
 * Errors on any rank are agreed (sc_mpi_agree). */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include "engine/engine.h"
#include "engine/mpi_internal.h"
#include "engine/mpi_runtime.h"
#include "core/alloc.h"

/* ---- raw files: every rank reads its own brick ---------------------- */

static sc_mpi_source g_src;

/* Raw and uncompressed NIfTI files: every rank reads its own brick by
 * offset (sc_mpi_offset_load); every other format: sc_mpi_volume_load. */
int sc_mpi_bricks_volume_load(sc_context *ctx, const char *path,
                              const struct sc_load_options *opts, sc_volume **out)
{
    int gz = 0, rc;
    uint64_t gz_bytes = 0;
    *out = NULL;
    if (!sc_mpi_active() || sc_mpi_size() == 1)
        return sc_mpi_volume_load(ctx, path, opts, out);
    if ((rc = sc_mpi_offset_load(ctx, path, opts, &g_src, out, &gz, &gz_bytes)) || *out)
        return rc;
    return sc_mpi_rank0_load(ctx, path, opts, gz, gz_bytes, out);
}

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
    uint64_t key[6];          /* rank 0's volume identity, the grid */
    brick b;
    void *data;               /* object order (i fastest), b.hn */
    void *pdata;              /* permuted layout of pkey (may be data) */
    int pkey;                 /* perm of pdata, −1: none */
    double vmin, vmax;
    double fetch_ms;
    unsigned long long bytes;
} brick_cache;

static brick_cache g_brick = {.pkey = -1};

static void brick_cache_clear(void)
{
    if (g_brick.pdata != g_brick.data)
        free(g_brick.pdata);
    free(g_brick.data);
    memset(&g_brick, 0, sizeof g_brick);
    g_brick.pkey = -1;
}

/* The object box hlo + [0, hn) of a whole volume (object order) into dst. */
static void pack_obj_box(const sc_volume *vol, const brick *k, void *dst)
{
    const size_t es = sc_dtype_size(vol->type);
    const unsigned char *src = vol->data;
    unsigned char *d = dst;
    for (int64_t z = 0; z < k->hn[2]; z++)
        for (int64_t y = 0; y < k->hn[1]; y++) {
            size_t at = (size_t)(((k->hlo[2] + z) * vol->dim[1] + k->hlo[1] + y) * vol->dim[0] +
                                 k->hlo[0]) * es;
            memcpy(d, src + at, (size_t)k->hn[0] * es);
            d += (size_t)k->hn[0] * es;
        }
}

/* Reads the brick's held box from the raw file, one pread per object row. */
static int read_brick(sc_context *ctx, const int64_t dim[3], sc_dtype type, const brick *k,
                      void *dst)
{
    const size_t es = sc_dtype_size(type);
    int rc = SC_OK, fd = open(g_src.path, O_RDONLY);
    if (fd < 0)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", g_src.path, strerror(errno));
    unsigned char *to = dst;
    for (int64_t z = k->hlo[2]; z < k->hlo[2] + k->hn[2]; z++)
        for (int64_t y = k->hlo[1]; y < k->hlo[1] + k->hn[1]; y++) {
            size_t want = (size_t)k->hn[0] * es, got = 0;
            off_t at = (off_t)(g_src.offset + ((z * dim[1] + y) * dim[0] + k->hlo[0]) *
                                                  (int64_t)es);
            while (got < want) {
                ssize_t r = pread(fd, to + got, want - got, at + (off_t)got);
                if (r < 0 && errno == EINTR)
                    continue;
                if (r < 0) {
                    rc = sc_error(ctx, SC_EIO, "%s: read error at byte %lld: %s", g_src.path,
                                  (long long)(at + (off_t)got), strerror(errno));
                    goto done;
                }
                if (r == 0) {
                    rc = sc_error(ctx, SC_EFORMAT, "%s: file ended at byte %lld, before "
                                  "voxel (%lld,%lld,%lld) of this rank's brick "
                                  "(truncated; expected %lld bytes)", g_src.path,
                                  (long long)(at + (off_t)got), (long long)k->hlo[0],
                                  (long long)y, (long long)z,
                                  (long long)(g_src.offset +
                                              dim[0] * dim[1] * dim[2] * (int64_t)es));
                    goto done;
                }
                got += (size_t)r;
            }
            to += want;
        }
    if (g_src.big != sc_host_is_big_endian() && es > 1) {
        unsigned char *p = dst;
        for (size_t i = 0, n = (size_t)(k->hn[0] * k->hn[1] * k->hn[2]); i < n; i++, p += es)
            for (size_t a = 0, b = es - 1; a < b; a++, b--) {
                unsigned char t = p[a];
                p[a] = p[b];
                p[b] = t;
            }
    }
done:
    close(fd);
    return rc;
}

/* Makes g_brick hold this rank's brick (collective). */
static int fetch_brick(sc_context *ctx, const sc_volume *vol, const sc_mpi_header *h, int raw,
                       const uint64_t key[6], const int p[3])
{
    const int rank = sc_mpi_rank(), nb = p[0] * p[1] * p[2];
    const size_t es = sc_dtype_size((sc_dtype)h->type);
    uint64_t t0 = sc_now_ns();
    int rc = SC_OK;

    brick_cache_clear();
    if (rank < nb) {
        brick_bounds(h->dim, p, rank, &g_brick.b);
        const int64_t *hn = g_brick.b.hn;
        size_t bytes = (size_t)(hn[0] * hn[1] * hn[2]) * es;
        if (raw && g_src.max_bytes && bytes > g_src.max_bytes)
            rc = sc_error(ctx, SC_ELIMIT, "%s: this rank's brick takes %zu bytes, more "
                          "than --max-memory %zu", g_src.path, bytes, g_src.max_bytes);
        else if (bytes / es > (size_t)INT32_MAX)
            rc = sc_error(ctx, SC_EINVAL, "a brick of %zu voxels is too large for one "
                          "MPI message: use more ranks", bytes / es);
        else if (!(g_brick.data = sc_malloc(bytes)))
            rc = sc_error(ctx, SC_ENOMEM, "out of memory for this rank's %zu bytes of "
                          "volume brick", bytes);
        else if (raw)
            rc = read_brick(ctx, h->dim, (sc_dtype)h->type, &g_brick.b, g_brick.data);
        g_brick.bytes = bytes;
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto fail;
    if (raw) {
        const int64_t *hn = g_brick.b.hn;
        sc_mpi_data_range(rank < nb ? g_brick.data : NULL, (sc_dtype)h->type,
                          hn[0] * hn[1] * hn[2], h->slope, h->inter, &g_brick.vmin,
                          &g_brick.vmax);
    } else {
        g_brick.vmin = h->vmin;
        g_brick.vmax = h->vmax;
        void *buf = NULL;
        size_t cap = 0;
        if (rank == 0) {
            for (int r = 1; r < nb; r++) {
                brick k;
                brick_bounds(h->dim, p, r, &k);
                size_t n = (size_t)(k.hn[0] * k.hn[1] * k.hn[2]) * es;
                if (n > cap)
                    cap = n;
            }
            rc = sc_mpi_whole_fits(ctx, (uint64_t)(h->dim[0] * h->dim[1] * h->dim[2]) * es,
                                   g_brick.bytes, cap, "bricks");
            if (!rc && cap && !(buf = sc_malloc(cap)))
                rc = sc_error(ctx, SC_ENOMEM, "out of memory (%zu bytes) cutting the "
                              "ranks' bricks", cap);
        }
        if ((rc = sc_mpi_agree(ctx, rc)))
            goto fail;
        if (rank == 0) {
            for (int r = 0; r < nb; r++) {
                brick k;
                brick_bounds(h->dim, p, r, &k);
                if (r == 0) {
                    pack_obj_box(vol, &k, g_brick.data);
                    continue;
                }
                pack_obj_box(vol, &k, buf);
                sc_mpi_send(buf, (int)(k.hn[0] * k.hn[1] * k.hn[2]), es, r, 200);
            }
            free(buf);
        } else if (rank < nb) {
            sc_mpi_recv(g_brick.data, (int)(g_brick.bytes / es), es, 0, 200);
        }
    }
    memcpy(g_brick.key, key, sizeof g_brick.key);
    g_brick.valid = 1;
    g_brick.fetch_ms = (double)(sc_now_ns() - t0) * 1e-6;
    return SC_OK;
fail:
    brick_cache_clear();
    return rc;
}

/* The held brick in the permuted layout of f (x contiguous, as the fused
 * kernels read it): a local re-layout, no communication. */
static int brick_layout(sc_context *ctx, const sc_factor *f, sc_dtype type)
{
    const int pk = f->perm[0] | f->perm[1] << 2 | f->perm[2] << 4;
    if (g_brick.pkey == pk)
        return SC_OK;
    if (g_brick.pdata != g_brick.data)
        free(g_brick.pdata);
    g_brick.pdata = NULL;
    g_brick.pkey = -1;
    if (f->perm[0] == 0 && f->perm[1] == 1 && f->perm[2] == 2) {
        g_brick.pdata = g_brick.data;
    } else {
        const size_t es = sc_dtype_size(type);
        const int64_t *hn = g_brick.b.hn;
        const int64_t so[3] = {1, hn[0], hn[0] * hn[1]};
        const int64_t n0 = hn[f->perm[0]], n1 = hn[f->perm[1]], n2 = hn[f->perm[2]];
        const int64_t s0 = so[f->perm[0]], s1 = so[f->perm[1]], s2 = so[f->perm[2]];
        unsigned char *d = sc_malloc((size_t)(n0 * n1 * n2) * es);
        const unsigned char *src = g_brick.data;
        if (!d)
            return sc_error(ctx, SC_ENOMEM, "out of memory re-laying this rank's brick");
        g_brick.pdata = d;
        for (int64_t z = 0; z < n2; z++)
            for (int64_t y = 0; y < n1; y++)
                for (int64_t x = 0; x < n0; x++, d += es)
                    memcpy(d, src + (size_t)(x * s0 + y * s1 + z * s2) * es, es);
    }
    g_brick.pkey = pk;
    return SC_OK;
}

/* ---- compositing ------------------------------------------------------ */

/* Folds the partial p (back) into r (front) for n pixels. */
static void fold(sc_mode mode, float stop, int64_t n, float *r, const float *p)
{
    for (int64_t i = 0; i < n; i++, r += 4, p += 4) {
        switch (mode) {
        case SC_MODE_EA: {
            if (r[3] >= stop)
                break;               /* the serial ray terminated here */
            float t = 1.0f - r[3];
            r[0] += t * p[0];
            r[1] += t * p[1];
            r[2] += t * p[2];
            r[3] += t * p[3];
            break;
        }
        case SC_MODE_MIP:
            if (p[0] > r[0])
                r[0] = p[0];
            break;
        case SC_MODE_MINIP:
            if (p[0] < r[0])
                r[0] = p[0];
            if (p[1] > r[1])
                r[1] = p[1];
            break;
        default:                     /* xray, average: sums */
            r[0] += p[0];
            r[1] += p[1];
            r[2] += p[2];
            r[3] += p[3];
        }
    }
}

static int sgn_d(double a)
{
    return a > 1e-12 ? 1 : a < -1e-12 ? -1 : 0;
}

struct order_item {
    int key, b;
};

static int cmp_order(const void *a, const void *b)
{
    const struct order_item *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return x->b < y->b ? -1 : x->b > y->b;
}

/* One rank's brick over its threads: every thread runs every slice of the
 * brick but only the intermediate rows v with v mod T = q, so each pixel
 * sees the same samples in the same order as with one thread and no
 * thread waits for another. */
struct brick_job {
    const sc_factor *f;
    sc_spanner *sp;
    sc_worker *wks;
    float *acc;
    const int64_t *lo, *hi, *lorg;
};

static void brick_rows(const struct brick_job *j, int q, int nq)
{
    const sc_factor *f = j->f;
    sc_worker *wk = &j->wks[q];
    for (int64_t k = 0; k < f->n[2]; k++) {
        sc_slice sl;
        if (!sc_slice_setup(f, k, &sl) || sl.z < j->lo[2] || sl.z >= j->hi[2])
            continue;
        int64_t ua = j->lo[0] - sl.bx > sl.u0 ? j->lo[0] - sl.bx : sl.u0;
        int64_t ub = j->hi[0] - 1 - sl.bx < sl.u1 ? j->hi[0] - 1 - sl.bx : sl.u1;
        int64_t va = j->lo[1] - sl.by > sl.v0 ? j->lo[1] - sl.by : sl.v0;
        int64_t vb = j->hi[1] - 1 - sl.by < sl.v1 ? j->hi[1] - 1 - sl.by : sl.v1;
        if (ua > ub || va > vb)
            continue;
        int64_t v0 = va + ((q - va % nq) % nq + nq) % nq;    /* first v ≡ q */
        for (int64_t v = v0; v <= vb; v += nq) {
            sc_span s = sc_slice_span(&sl, (int)ua, (int)v, (int)(ub - ua + 1));
            s.xi -= j->lorg[0];      /* into this rank's copy */
            s.yi -= j->lorg[1];
            s.z -= j->lorg[2];
            sc_spanner_run(j->sp, wk, &s, sl.length,
                           j->acc + 4 * ((size_t)v * f->inter_w + (size_t)ua));
        }
    }
}

static void brick_worker(void *arg, int q, int n)
{
    brick_rows(arg, q, n);
}


/* ---- compositing plans: direct-send and binary swap ------------------ */

static sc_mpi_composite g_composite = SC_MPI_COMPOSITE_AUTO;
static sc_mpi_composite_report g_report;
static int g_report_valid;

void sc_mpi_set_composite(sc_mpi_composite how)
{
    g_composite = how;
}

int sc_mpi_last_composite(sc_mpi_composite_report *out)
{
    if (g_report_valid && out)
        *out = g_report;
    return g_report_valid;
}

/* Collective, once per process: whether any node runs more ranks than it
 * has cores (MPI_COMM_TYPE_SHARED groups the ranks of one node). */
static int oversubscribed(void)
{
    static int known = -1;
    if (known < 0) {
        long cores = sysconf(_SC_NPROCESSORS_ONLN);
        int over = cores > 0 && sc_mpi_runtime()->node_ranks() > cores;
        sc_mpi_allreduce(&over, 1, SC_MPI_INT, SC_MPI_MAX);
        known = over;
    }
    return known;
}

/* A rectangle of intermediate pixels, [x0, x1) × [y0, y1). */
typedef struct crect {
    int x0, y0, x1, y1;
} crect;

static int rempty(crect r)
{
    return r.x1 <= r.x0 || r.y1 <= r.y0;
}

static int64_t rarea(crect r)
{
    return rempty(r) ? 0 : (int64_t)(r.x1 - r.x0) * (r.y1 - r.y0);
}

static crect rmeet(crect a, crect b)
{
    crect r = {a.x0 > b.x0 ? a.x0 : b.x0, a.y0 > b.y0 ? a.y0 : b.y0,
               a.x1 < b.x1 ? a.x1 : b.x1, a.y1 < b.y1 ? a.y1 : b.y1};
    if (rempty(r))
        r.x0 = r.y0 = r.x1 = r.y1 = 0;
    return r;
}

static crect rjoin(crect a, crect b)
{
    if (rempty(a))
        return b;
    if (rempty(b))
        return a;
    crect r = {a.x0 < b.x0 ? a.x0 : b.x0, a.y0 < b.y0 ? a.y0 : b.y0,
               a.x1 > b.x1 ? a.x1 : b.x1, a.y1 > b.y1 ? a.y1 : b.y1};
    return r;
}

/* Binary swap over nb bricks in depth order ord[0..nb) with footprints
 * foot[brick].  P = the largest power of two <= nb; the first e = nb − P
 * pairs of depth neighbours (positions 2i, 2i+1) are folded first (2i+1
 * sends its footprint to 2i), so the P participants v = 0..P−1 hold
 * contiguous runs of the depth order.  In round r, v and v ^ 2^r hold the
 * same region (the whole image halved r times, across its longer side
 * each time); the one with bit r clear keeps the first half and is in
 * front.  t[r·P + v]: the pixels participant v holds that are not
 * acc_init (a bounding rectangle) before round r; t[rounds·P + v] is what
 * it sends rank 0 at the end.  Every rank computes the same plan. */
typedef struct swap_plan {
    int P, e, rounds;
    int *vb;                  /* participant v's brick (= rank) */
    crect *t;
} swap_plan;

static void plan_free(swap_plan *s)
{
    free(s->vb);
    free(s->t);
    memset(s, 0, sizeof *s);
}

/* The region participant v holds after `r` rounds, and the halves it
 * splits into in round r (keep: v's, give: its partner's). */
static crect swap_region(const swap_plan *s, int W, int H, int v, int r, crect *keep,
                         crect *give)
{
    crect R = {0, 0, W, H};
    for (int q = 0; q <= r && q < s->rounds; q++) {
        crect a = R, b = R;
        if (R.x1 - R.x0 >= R.y1 - R.y0)
            a.x1 = b.x0 = R.x0 + (R.x1 - R.x0) / 2;
        else
            a.y1 = b.y0 = R.y0 + (R.y1 - R.y0) / 2;
        int low = !((v >> q) & 1);
        if (q == r) {
            if (keep)
                *keep = low ? a : b;
            if (give)
                *give = low ? b : a;
            return R;
        }
        R = low ? a : b;
    }
    return R;
}

static int plan_make(swap_plan *s, int nb, const struct order_item *ord, const crect *foot,
                     int W, int H)
{
    memset(s, 0, sizeof *s);
    int P = 1, rounds = 0;
    while (P * 2 <= nb) {
        P *= 2;
        rounds++;
    }
    s->P = P;
    s->e = nb - P;
    s->rounds = rounds;
    if (!(s->vb = sc_malloc(sizeof *s->vb * (size_t)P)) ||
        !(s->t = sc_malloc(sizeof *s->t * (size_t)P * (size_t)(rounds + 1)))) {
        plan_free(s);
        return -1;
    }
    for (int v = 0; v < P; v++) {
        if (v < s->e) {
            s->vb[v] = ord[2 * v].b;
            s->t[v] = rjoin(foot[ord[2 * v].b], foot[ord[2 * v + 1].b]);
        } else {
            s->vb[v] = ord[v + s->e].b;
            s->t[v] = foot[ord[v + s->e].b];
        }
    }
    for (int r = 0; r < rounds; r++)
        for (int v = 0; v < P; v++) {
            crect keep;
            swap_region(s, W, H, v, r, &keep, NULL);
            const crect *t = s->t + (size_t)r * P;
            s->t[(size_t)(r + 1) * P + v] = rjoin(rmeet(t[v], keep),
                                                  rmeet(t[v ^ (1 << r)], keep));
        }
    return 0;
}

/* Per-rank pixels sent and received by both schemes, and their
 * critical paths (the AUTO rule): direct-send, everything rank 0
 * receives (and folds, one brick after another); binary swap, the
 * largest fold of the first step, plus each round's largest receive,
 * plus what rank 0 gathers at the end. */
static void plan_cost(const swap_plan *s, int nb, const struct order_item *ord,
                      const crect *foot, int W, int H, int swap, int64_t *sent,
                      int64_t *recv, int64_t *cost_direct, int64_t *cost_swap)
{
    int64_t cd = 0, cs = 0, m;
    for (int b = 1; b < nb; b++)
        cd += rarea(foot[b]);
    *cost_direct = cd;
    for (int b = 0; b < nb; b++)
        sent[b] = recv[b] = 0;
    if (!swap)
        for (int b = 1; b < nb; b++) {
            sent[b] = rarea(foot[b]);
            recv[0] += sent[b];
        }
    m = 0;
    for (int i = 0; i < s->e; i++) {
        int64_t a = rarea(foot[ord[2 * i + 1].b]);
        if (swap) {
            sent[ord[2 * i + 1].b] += a;
            recv[ord[2 * i].b] += a;
        }
        m = a > m ? a : m;
    }
    cs = m;
    for (int r = 0; r < s->rounds; r++) {
        m = 0;
        for (int v = 0; v < s->P; v++) {
            crect give;
            swap_region(s, W, H, v, r, NULL, &give);
            int64_t a = rarea(rmeet(s->t[(size_t)r * s->P + v], give));
            if (swap) {
                sent[s->vb[v]] += a;
                recv[s->vb[v ^ (1 << r)]] += a;
            }
            m = a > m ? a : m;
        }
        cs += m;
    }
    for (int v = 0; v < s->P; v++)
        if (s->vb[v] != 0) {
            int64_t a = rarea(s->t[(size_t)s->rounds * s->P + v]);
            if (swap) {
                sent[s->vb[v]] += a;
                recv[0] += a;
            }
            cs += a;
        }
    *cost_swap = cs;
}

/* How a received chunk of rows meets this rank's pixels. */
enum { X_BEHIND, X_FRONT, X_COPY };

/* One step between this rank and its peers: sends the rows of `out` (a
 * rectangle of acc, row length W) to peer_out and receives the rows of
 * `in` from peer_in (−1: none), in chunks of whole rows of at most cap
 * pixels (the k-th chunk of each side in one MPI_Sendrecv; both sides
 * know both rectangles, so they agree on the number of messages).  Each
 * received chunk is folded behind acc's pixels (X_BEHIND: this rank is in
 * front), in front of them (X_FRONT), or copied into dst (X_COPY). */
static void xfer(int tag, int peer_out, crect out, int peer_in, crect in,
                 float *acc, float *dst, int W, float *sbuf, float *rbuf, int64_t cap,
                 int how, sc_mode mode, float stop, unsigned long long *sent)
{
    const int wo = out.x1 - out.x0, wi = in.x1 - in.x0;
    const int ho = peer_out >= 0 && !rempty(out) ? out.y1 - out.y0 : 0;
    const int hi = peer_in >= 0 && !rempty(in) ? in.y1 - in.y0 : 0;
    const int ro = ho ? (int)(cap / wo > 0 ? cap / wo : 1) : 1;
    const int ri = hi ? (int)(cap / wi > 0 ? cap / wi : 1) : 1;
    const int no = (ho + ro - 1) / ro, ni = (hi + ri - 1) / ri, n = no > ni ? no : ni;
    for (int k = 0; k < n; k++) {
        int so = 0, si = 0;
        if (k < no) {
            int r0 = k * ro, nr = ho - r0 < ro ? ho - r0 : ro;
            for (int r = 0; r < nr; r++)   /* memmove: direct-send packs in acc */
                memmove(sbuf + 4 * (size_t)r * wo,
                       acc + 4 * ((size_t)(out.y0 + r0 + r) * W + (size_t)out.x0),
                       sizeof(float) * 4 * (size_t)wo);
            so = nr * wo * 4;
            *sent += (unsigned long long)so * sizeof(float);
        }
        if (k < ni) {
            int r0 = k * ri, nr = hi - r0 < ri ? hi - r0 : ri;
            si = nr * wi * 4;
        }
        if (so && si)
            sc_mpi_runtime()->sendrecv(sbuf, so, peer_out, rbuf, si, peer_in, tag,
                                       sizeof(float));
        else if (so)
            sc_mpi_send(sbuf, so, sizeof(float), peer_out, tag);
        else if (si)
            sc_mpi_recv(rbuf, si, sizeof(float), peer_in, tag);
        if (!si)
            continue;
        const int r0 = k * ri, nr = si / (wi * 4);
        for (int r = 0; r < nr; r++) {
            float *got = rbuf + 4 * (size_t)r * wi;
            size_t at = 4 * ((size_t)(in.y0 + r0 + r) * W + (size_t)in.x0);
            if (how == X_COPY) {
                memcpy(dst + at, got, sizeof(float) * 4 * (size_t)wi);
            } else if (how == X_BEHIND) {
                fold(mode, stop, wi, acc + at, got);
            } else {
                fold(mode, stop, wi, got, acc + at);
                memcpy(acc + at, got, sizeof(float) * 4 * (size_t)wi);
            }
        }
    }
}


/* ---- the engine ------------------------------------------------------ */

static int mpi_bricks_render_(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                         const sc_render_options *opt, sc_image *out,
                         sc_frame_stats *stats)
{
    uint64_t t_setup = sc_now_ns();
    sc_factor f;
    sc_frame fr;
    sc_handler *h[SC_STAGE_COUNT];
    sc_spanner sp;
    sc_kernel kernel;
    sc_worker wk1, *wks = &wk1;
    sc_pool *pool = NULL;      /* this rank's threads, NULL: one */
    int nthreads = opt->threads > 0 ? opt->threads : 1;
    sc_volume lv;
    sc_image *inter = NULL;
    float *acc = NULL, *res = NULL, *tmp = NULL;
    sc_mpi_header hd;
    int rc = SC_OK, raw = 0, pg[3] = {1, 1, 1};
    uint64_t key[6] = {0};
    struct order_item *order = NULL;
    crect *foot = NULL;              /* every rank's footprint */
    float *sbuf = NULL;              /* binary swap: send buffer */
    int64_t *bsent = NULL, *brecv = NULL;
    swap_plan plan;
    memset(&plan, 0, sizeof plan);

    memset(&kernel, 0, sizeof kernel);
    memset(&wk1, 0, sizeof wk1);
    memset(&hd, 0, sizeof hd);
    if ((rc = sc_mpi_engine_check(ctx, "mpi-bricks")))
        return rc;
    const int rank = sc_mpi_rank(), size = sc_mpi_size();

    /* 1. rank 0's volume: header, identity, where the data comes from */
    if ((rc = sc_mpi_frame_volume(ctx, "mpi-bricks", "sc_mpi_bricks_volume_load",
                                  " (raw files: load with sc_mpi_bricks_volume_load)", vol,
                                  &g_src, &hd, key, &raw)))
        return rc;

    /* 2. the global factorization, the same on every rank */
    rc = sc_factorize(ctx, hd.dim, hd.spacing, &opt->view, opt->width, opt->height, opt->zoom,
                      &f);
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;

    /* 3. this rank's brick: fixed while the volume and the rank count stay */
    brick_shape(size, hd.dim, pg);
    key[3] = (uint64_t)pg[0];
    key[4] = (uint64_t)pg[1];
    key[5] = (uint64_t)pg[2];
    const int nb = pg[0] * pg[1] * pg[2], worker = rank < nb;
    double fetch_ms = 0.0;
    int fetched = 0;
    if (!g_brick.valid || memcmp(g_brick.key, key, sizeof key)) {
        if ((rc = fetch_brick(ctx, vol, &hd, raw, key, pg)))
            return rc;
        fetch_ms = g_brick.fetch_ms;
        fetched = 1;
    }
    if (worker)
        rc = brick_layout(ctx, &f, (sc_dtype)hd.type);
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;

    /* 4. the frame over the local copy, in the permuted layout */
    const brick *bk = &g_brick.b;
    int64_t lo[3] = {0}, hi[3] = {0}, lorg[3] = {0};
    memset(&lv, 0, sizeof lv);
    sc_mpi_header_to(&hd, &lv);
    lv.vmin = g_brick.vmin;
    lv.vmax = g_brick.vmax;
    if (worker) {
        lv.data = g_brick.pdata;
        for (int q = 0; q < 3; q++) {
            int a = f.perm[q];
            lv.dim[q] = bk->hn[a];
            lorg[q] = bk->hlo[a];
            /* owned by the floor of the sample position; the edge bricks
             * take everything past the volume's edge */
            lo[q] = bk->c[a] == 0 && q < 2 ? INT64_MIN / 4 : bk->lo[a];
            hi[q] = bk->c[a] == pg[a] - 1 && q < 2 ? INT64_MAX / 4 : bk->hi[a];
        }
    } else {
        static const unsigned char none[8];
        lv.data = (void *)none;
        lv.dim[0] = lv.dim[1] = lv.dim[2] = 1;
    }
    rc = sc_engine_prepare(ctx, p, &lv, &f, &fr, h);
    float stop = 2.0f;
    if (!rc) {
        fr.n[0] = lv.dim[0];
        fr.n[1] = lv.dim[1];
        fr.n[2] = lv.dim[2];
        fr.stride[0] = 1;
        fr.stride[1] = lv.dim[0];
        fr.stride[2] = lv.dim[0] * lv.dim[1];
        memset(&sp, 0, sizeof sp);
        sp.fr = &fr;
        sp.h = h;
        sp.need_rgba = (h[SC_INTEGRATE]->cls->flags & SC_HANDLER_NEEDS_RGBA) != 0;
        sp.need_grad = sp.need_rgba && h[SC_SHADE]->cls->shade &&
                       (h[SC_SHADE]->cls->flags & SC_HANDLER_NEEDS_GRADIENT);
        sp.timing = opt->timings;
        if (h[SC_INTEGRATE]->cls->mode == SC_MODE_EA) {
            double term = sc_param_get_float(h[SC_INTEGRATE]->cls->params,
                                             h[SC_INTEGRATE]->priv, "termination", 1.0);
            if (term < 1.0)
                stop = (float)term;
        }
        if (h[SC_INTEGRATE]->cls->mode == SC_MODE_OTHER)
            rc = sc_error(ctx, SC_EINVAL, "engine mpi-bricks: integrator '%s' has no "
                          "compositing rule (ea, mip, minip, xray, average)",
                          h[SC_INTEGRATE]->cls->name);
        if (!rc && !opt->generic) {
            int k = sc_kernel_setup(&kernel, sc_isa_best(), &fr, h, sp.need_grad, stop);
            if (k < 0)
                rc = sc_error(ctx, SC_ENOMEM, "out of memory for the transfer-function table");
            else if (k > 0) {
                sp.kernel = kernel.span;
                sp.kernel_frame = &kernel.kf;
            }
        }
    }
    const int64_t npix = (int64_t)f.inter_w * f.inter_h;
    const int W = f.inter_w, H = f.inter_h;
    if (!rc && !(acc = sc_malloc(sizeof(float) * 4 * (size_t)npix)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for a %dx%d intermediate image",
                      f.inter_w, f.inter_h);
    if (!rc && (!(order = sc_calloc((size_t)nb, sizeof *order)) ||
                !(foot = sc_calloc((size_t)size, sizeof *foot))))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the compositing plan");
    if (!rc && rank == 0)
        rc = sc_image_create(ctx, f.inter_w, f.inter_h, &inter);
    if (!rc)
        rc = sc_mpi_pool(ctx, nthreads, &pool);
    if (!rc && !pool)
        nthreads = 1;
    if (!rc && pool && !(wks = sc_calloc((size_t)nthreads, sizeof *wks))) {
        wks = &wk1;
        nthreads = 1;
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for this rank's threads");
    }
    for (int q = 0; !rc && worker && q < nthreads; q++)
        rc = sc_worker_init(ctx, &wks[q], f.inter_w);
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;

    /* 5. the plan: every brick's footprint (the pixels it touches, known
     * before anything is sampled), the bricks' depth order (see the top of
     * this file), the scheme and its buffers */
    crect mine = {0, 0, 0, 0};
    if (worker) {
        int bu0 = f.inter_w, bu1 = -1, bv0 = f.inter_h, bv1 = -1;
        for (int64_t k = 0; k < f.n[2]; k++) {
            sc_slice sl;
            if (!sc_slice_setup(&f, k, &sl) || sl.z < lo[2] || sl.z >= hi[2])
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
            mine = (crect){bu0, bv0, bu1 + 1, bv1 + 1};
    }
    sc_mpi_runtime()->allgather(&mine, sizeof mine, foot);
    {
        int d[3];
        const int64_t zb = f.z_first + (f.n[2] - 1) * f.z_step;
        d[0] = -sgn_d(sc_factor_offset_x(&f, zb) - sc_factor_offset_x(&f, f.z_first));
        d[1] = -sgn_d(sc_factor_offset_y(&f, zb) - sc_factor_offset_y(&f, f.z_first));
        d[2] = f.z_step;
        for (int b = 0; b < nb; b++) {
            brick k;
            brick_bounds(hd.dim, pg, b, &k);
            order[b].b = b;
            order[b].key = 0;
            for (int q = 0; q < 3; q++)
                order[b].key += d[q] * k.c[f.perm[q]];
        }
        qsort(order, (size_t)nb, sizeof *order, cmp_order);
    }
    int64_t cost_d = 0, cost_s = 0;
    if (!(bsent = sc_calloc((size_t)nb, sizeof *bsent)) ||
        !(brecv = sc_calloc((size_t)nb, sizeof *brecv)) ||
        plan_make(&plan, nb, order, foot, W, H))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the compositing plan");
    int swap = 0;
    if (!rc) {
        plan_cost(&plan, nb, order, foot, W, H, 0, bsent, brecv, &cost_d, &cost_s);
        /* AUTO: with a core per rank, the scheme with fewer bytes on its
         * critical path; on a node with more ranks than cores the ranks'
         * work is serialised anyway and the total counts, which is always
         * direct-send's (every footprint pixel moves once) */
        int64_t ts = 0;
        if (g_composite == SC_MPI_COMPOSITE_AUTO && oversubscribed()) {
            plan_cost(&plan, nb, order, foot, W, H, 1, bsent, brecv, &cost_d, &cost_s);
            for (int b = 0; b < nb; b++)
                ts += bsent[b];
            cost_s = ts;     /* direct: its total is its critical path */
            plan_cost(&plan, nb, order, foot, W, H, 0, bsent, brecv, &cost_d, &ts);
        }
        swap = nb > 1 && (g_composite == SC_MPI_COMPOSITE_SWAP ||
                          (g_composite == SC_MPI_COMPOSITE_AUTO && cost_s < cost_d));
        if (swap)
            plan_cost(&plan, nb, order, foot, W, H, 1, bsent, brecv, &cost_d, &cost_s);
    }
    /* buffers: direct-send, rank 0 folds into res what it receives in tmp
     * (the whole image); binary swap, every brick's rank a send and a
     * receive buffer of at most half the image (the first round's
     * region), rank 0 also res */
    int64_t cap = swap ? ((int64_t)(W > H ? (W + 1) / 2 : W) * (W > H ? H : (H + 1) / 2)) +
                             W + H : npix;
    if (cap > (1 << 24))
        cap = 1 << 24;
    if (!rc && rank == 0 && !(res = sc_malloc(sizeof(float) * 4 * (size_t)npix)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory compositing a %dx%d intermediate "
                      "image", f.inter_w, f.inter_h);
    if (!rc && (swap ? worker : rank == 0) && !(tmp = sc_malloc(sizeof(float) * 4 * (size_t)cap)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory compositing a %dx%d intermediate "
                      "image", f.inter_w, f.inter_h);
    if (!rc && swap && worker && !(sbuf = sc_malloc(sizeof(float) * 4 * (size_t)cap)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the binary-swap buffers of a "
                      "%dx%d intermediate image", f.inter_w, f.inter_h);
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    const float *init = h[SC_INTEGRATE]->cls->acc_init;
    const sc_mode mode = h[SC_INTEGRATE]->cls->mode;
    sc_acc_clear(pool, acc, npix, init);
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    /* 6. the brick's samples, slice by slice front to back */
    if (worker) {
        struct brick_job job = {&f, &sp, wks, acc, lo, hi, lorg};
        if (pool)
            sc_pool_run(pool, brick_worker, &job);
        else
            brick_rows(&job, 0, 1);
    }

    uint64_t t_comp = sc_now_ns();
    unsigned long long sent = 0;
    if (rank == 0)
        sc_acc_clear(NULL, res, npix, init);
    if (!swap) {
        /* 7a. direct-send: each brick's footprint to rank 0, folded there
         * in depth order */
        if (rank != 0 && worker)
            xfer(202, 0, mine, -1, mine, acc, NULL, W, acc, NULL, cap, X_COPY, mode,
                 stop, &sent);
        else if (rank == 0)
            for (int i = 0; i < nb; i++) {
                const int b = order[i].b;
                if (b == 0) {
                    for (int r = mine.y0; r < mine.y1; r++) {
                        size_t at = 4 * ((size_t)r * W + (size_t)mine.x0);
                        fold(mode, stop, mine.x1 - mine.x0, res + at, acc + at);
                    }
                    continue;
                }
                xfer(202, -1, foot[b], b, foot[b], res, NULL, W, NULL, tmp, cap,
                     X_BEHIND, mode, stop, &sent);
            }
    } else if (worker) {
        /* 7b. binary swap (the plan above): fold the extra ranks into
         * their depth neighbours, swap halves log2 P times, gather the
         * regions on rank 0 */
        int pos = 0;
        while (order[pos].b != rank)
            pos++;
        int v = -1;
        if (pos < 2 * plan.e) {
            if (pos % 2)
                xfer(210, order[pos - 1].b, mine, -1, mine, acc, NULL, W, sbuf, tmp, cap,
                     X_BEHIND, mode, stop, &sent);
            else {
                v = pos / 2;
                const int from = order[pos + 1].b;
                xfer(210, -1, mine, from, foot[from], acc, NULL, W, sbuf, tmp, cap,
                     X_BEHIND, mode, stop, &sent);
            }
        } else {
            v = pos - plan.e;
        }
        for (int r = 0; v >= 0 && r < plan.rounds; r++) {
            const int u = v ^ (1 << r), peer = plan.vb[u];
            crect keep, give;
            swap_region(&plan, W, H, v, r, &keep, &give);
            const crect *t = plan.t + (size_t)r * plan.P;
            xfer(211 + r, peer, rmeet(t[v], give), peer, rmeet(t[u], keep), acc, NULL,
                 W, sbuf, tmp, cap, (v >> r) & 1 ? X_FRONT : X_BEHIND, mode, stop, &sent);
        }
        const crect *fin = plan.t + (size_t)plan.rounds * plan.P;
        if (v >= 0 && rank != 0)
            xfer(250, 0, fin[v], -1, fin[v], acc, NULL, W, sbuf, tmp, cap, X_COPY, mode,
                 stop, &sent);
        if (rank == 0)
            for (int u = 0; u < plan.P; u++) {
                if (plan.vb[u] == 0) {
                    for (int r = fin[u].y0; r < fin[u].y1; r++) {
                        size_t at = 4 * ((size_t)r * W + (size_t)fin[u].x0);
                        memcpy(res + at, acc + at,
                               sizeof(float) * 4 * (size_t)(fin[u].x1 - fin[u].x0));
                    }
                    continue;
                }
                xfer(250, -1, fin[u], plan.vb[u], fin[u], acc, res, W, sbuf, tmp, cap,
                     X_COPY, mode, stop, &sent);
            }
    }
    double comp_ms = (double)(sc_now_ns() - t_comp) * 1e-6;
    if (worker)
        sc_workers_stats(wks, nthreads, stats);
    uint64_t part[3] = {sent, stats->samples, worker ? g_brick.bytes : 0}, sum[3];
    sc_mpi_reduce(part, sum, 3, SC_MPI_U64, SC_MPI_SUM, 0);
    memset(&g_report, 0, sizeof g_report);
    g_report.scheme = swap ? SC_MPI_COMPOSITE_SWAP : SC_MPI_COMPOSITE_DIRECT;
    g_report.bricks = nb;
    g_report.rounds = swap ? plan.rounds : 0;
    for (int b = 0; b < nb; b++) {
        uint64_t sb = 16 * (uint64_t)bsent[b], rb = 16 * (uint64_t)brecv[b];
        g_report.sent_bytes += sb;
        if (sb > g_report.max_sent_bytes)
            g_report.max_sent_bytes = sb;
        if (rb > g_report.max_recv_bytes)
            g_report.max_recv_bytes = rb;
    }
    g_report.cost_direct = 16 * (uint64_t)cost_d;
    g_report.cost_swap = 16 * (uint64_t)cost_s;
    g_report.ms = comp_ms;
    g_report_valid = 1;

    /* 7. rank 0 finishes, warps and clips */
    if (rank == 0) {
        stats->samples = sum[1];
        rc = sc_engine_finish(ctx, pool, &fr, h, sp.need_rgba, res, inter, out, stats,
                              opt->timings);
        stats->comm_bytes = sum[0] + (fetched && !raw ? sum[2] - g_brick.bytes : 0);
        stats->comm_ms = comp_ms + (fetched ? fetch_ms : 0.0);
    }
    rc = sc_mpi_agree(ctx, rc);
done:
    for (int q = 0; q < nthreads; q++)
        sc_worker_release(&wks[q]);
    if (wks != &wk1)
        free(wks);
    sc_kernel_release(&kernel);
    free(acc);
    free(res);
    free(tmp);
    free(order);
    free(foot);
    free(sbuf);
    free(bsent);
    free(brecv);
    plan_free(&plan);
    sc_image_destroy(&inter);
    return rc;
}

static int mpi_bricks_render(sc_context *ctx, const sc_engine_job *job)
{
    return mpi_bricks_render_(ctx, job->vol, job->p, job->opt, job->out, job->stats);
}

const sc_engine_class sc_engine_mpi_bricks_class = {
    .name = "mpi-bricks",
    .help = "sort-last on MPI ranks (mpirun -n N): volume bricks, partial images composited in depth order",
    .id = SC_ENGINE_MPI_BRICKS,
    .flags = SC_ENGINE_DISTRIBUTED | SC_ENGINE_THREADED,
    .params = sc_engine_rank_params,
    .load = sc_mpi_bricks_volume_load,
    .render = mpi_bricks_render,
};
