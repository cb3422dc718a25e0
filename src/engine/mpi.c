/* The MPI columns engine: the paper's worker grid (src/engine/grid.c) with
 * one MPI rank per worker, on a periodic Cartesian communicator
 * (src/engine/comm_mpi.c).  See docs/distributed.md.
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
 * Loading (sc_mpi_volume_load):
 *   - raw files and uncompressed NIfTI (rank 0 reads the header and
 *     broadcasts it with the voxels' offset: sc_mpi_offset_load): every
 *     rank reads its own tile by file offset (pread per voxel row of the
 *     tile); no rank ever holds the whole volume; the value range is an
 *     MPI_Allreduce of the tiles' ranges;
 *   - every other format: rank 0 reads the whole file (for .nii.gz that is
 *     the one decompression) and keeps it; each frame whose principal axis
 *     or grid differs from the last, rank 0 cuts and sends every rank its
 *     tile (point-to-point, one message per rank).
 * Retired rays go into a rank-local intermediate accumulator image (each
 * intermediate pixel is retired by exactly one rank), reduced to rank 0
 * with an operation that keeps the value that is not the integrator's
 * initial one; rank 0 finishes, warps and clips (sc_engine_finish).
 * Errors on any rank are agreed (sc_mpi_agree) so that every rank returns
 * the same status and rank 0 has the failing rank's message. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include "engine/accel.h"
#include "engine/comm.h"
#include "engine/engine.h"
#include "engine/mpi_internal.h"
#include "engine/mpi_runtime.h"
#include "core/alloc.h"

/* The last frame's report (rank 0: every rank's entry). */
static sc_mpi_frame_report g_frame;
static sc_mpi_rank_report *g_ranks;
static int g_nranks;

int sc_mpi_last_frame_report(sc_mpi_frame_report *frame, sc_mpi_rank_report *ranks,
                             int max_ranks)
{
    if (!g_nranks)
        return 0;
    if (frame)
        *frame = g_frame;
    for (int r = 0; ranks && r < g_nranks && r < max_ranks; r++)
        ranks[r] = g_ranks[r];
    return g_nranks;
}

/* Threads of this rank (kept across frames; --threads per rank). */
static sc_pool *g_pool;

int sc_mpi_pool(sc_context *ctx, int nthreads, sc_pool **out)
{
    *out = NULL;
    if (nthreads <= 1)
        return SC_OK;
    if (!g_pool || sc_pool_size(g_pool) != nthreads) {
        sc_pool_destroy(&g_pool);
        int rc = sc_pool_create(ctx, nthreads, &g_pool);
        if (rc)
            return rc;
    }
    *out = g_pool;
    return SC_OK;
}

/* ---- the volume: header on every rank, data where it lives ---------- */

void sc_mpi_header_of(const sc_volume *v, sc_mpi_header *h)
{
    memset(h, 0, sizeof *h);
    memcpy(h->dim, v->dim, sizeof h->dim);
    h->type = (int)v->type;
    memcpy(h->spacing, v->spacing, sizeof h->spacing);
    h->slope = v->slope;
    h->inter = v->inter;
    h->vmin = v->vmin;
    h->vmax = v->vmax;
    memcpy(h->orientation, v->orientation, sizeof h->orientation);
    memcpy(h->format, v->format, sizeof h->format);
}

void sc_mpi_header_to(const sc_mpi_header *h, sc_volume *v)
{
    memcpy(v->dim, h->dim, sizeof v->dim);
    v->type = (sc_dtype)h->type;
    memcpy(v->spacing, h->spacing, sizeof v->spacing);
    v->slope = h->slope;
    v->inter = h->inter;
    v->vmin = h->vmin;
    v->vmax = h->vmax;
    memcpy(v->orientation, h->orientation, sizeof v->orientation);
    memcpy(v->format, h->format, sizeof v->format);
    v->orientation[sizeof v->orientation - 1] = '\0';
    v->format[sizeof v->format - 1] = '\0';
}

/* The file each rank reads its tile of by offset (the header-only volume
 * it was loaded as: one at a time). */
static sc_mpi_source g_raw;

int sc_mpi_frame_volume(sc_context *ctx, const char *engine, const char *loader,
                        const char *hint, const sc_volume *vol, const sc_mpi_source *src,
                        sc_mpi_header *hd, uint64_t key[3], int *raw)
{
    int rc = SC_OK;
    *raw = 0;
    if (sc_mpi_rank() == 0) {
        *raw = vol && src->vol == vol && !vol->data;
        if (!vol || (!*raw && !vol->data))
            rc = sc_error(ctx, SC_EINVAL, "engine %s: rank 0 has no volume data%s", engine,
                          hint);
        else
            sc_mpi_header_of(vol, hd);
        key[0] = vol ? vol->serial : 0;   /* not the address: it recurs */
        key[1] = (uint64_t)(uintptr_t)(vol ? vol->data : NULL);
        key[2] = (uint64_t)*raw;
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;
    sc_mpi_bcast(hd, sizeof *hd, 0);
    sc_mpi_bcast(key, 3 * sizeof key[0], 0);
    sc_mpi_bcast(raw, sizeof *raw, 0);
    if (*raw && src->vol != vol)
        rc = sc_error(ctx, SC_EINVAL, "engine %s: this rank did not load the raw file (%s on "
                      "every rank)", engine, loader);
    return sc_mpi_agree(ctx, rc);
}

/* "NXxNYxNZ:TYPE[:ENDIAN]"; 0 when it does not parse (sc_load_raw then
 * reports the problem in its own words). */
int sc_mpi_parse_raw(const char *spec, int64_t dim[3], sc_dtype *type, int *big)
{
    long long a, b, c;
    char tname[32] = "", ename[16] = "";
    int n = sscanf(spec, "%lld%*[xX]%lld%*[xX]%lld:%31[^:]:%15s", &a, &b, &c, tname, ename);
    if (n < 4 || a < 1 || b < 1 || c < 1 || a > SC_MAX_DIM || b > SC_MAX_DIM || c > SC_MAX_DIM)
        return 0;
    if (sc_dtype_parse(NULL, tname, type))
        return 0;
    *big = 0;
    if (n == 5) {
        if (!strcasecmp(ename, "be") || !strcasecmp(ename, "big"))
            *big = 1;
        else if (strcasecmp(ename, "le") && strcasecmp(ename, "little"))
            return 0;
    }
    dim[0] = a;
    dim[1] = b;
    dim[2] = c;
    return 1;
}

void sc_mpi_source_clear(sc_mpi_source *src)
{
    free(src->path);
    memset(src, 0, sizeof *src);
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

int sc_mpi_offset_load(sc_context *ctx, const char *path, const sc_load_options *opts,
                       sc_mpi_source *src, sc_volume **out, int *gz, uint64_t *vol_bytes)
{
    int64_t dim[3];
    sc_dtype type;
    int big = 0, rc = SC_OK, rank = sc_mpi_rank();
    int64_t offset = 0;
    sc_mpi_header h;
    sc_volume *v = NULL;
    char *p = NULL;

    *out = NULL;
    *gz = 0;
    *vol_bytes = 0;
    memset(&h, 0, sizeof h);
    if (opts && opts->raw) {
        if (opts->raw_offset < 0 || !sc_mpi_parse_raw(opts->raw, dim, &type, &big))
            return SC_OK;    /* sc_load_raw on rank 0 says what is wrong */
        memcpy(h.dim, dim, sizeof h.dim);
        offset = opts->raw_offset;
        h.type = (int)type;
        h.spacing[0] = h.spacing[1] = h.spacing[2] = 1.0;
        h.slope = 1.0;
        snprintf(h.format, sizeof h.format, "raw");
    } else if (path && (ends_with(path, ".nii") || ends_with(path, ".nii.gz"))) {
        /* rank 0 reads the header (the serial reader's checks and
         * messages); the others get it with the voxels' offset */
        struct {
            sc_mpi_header h;
            int64_t offset;
            int big, gz;
        } m;
        memset(&m, 0, sizeof m);
        if (rank == 0) {
            sc_volume hv;
            sc_nifti_layout lay;
            rc = sc_nifti_probe(ctx, path, opts, &hv, &lay);
            if (!rc) {
                sc_mpi_header_of(&hv, &m.h);
                m.offset = lay.offset;
                m.big = lay.swapped ? !sc_host_is_big_endian() : sc_host_is_big_endian();
                m.gz = lay.gzip;
            }
        }
        if ((rc = sc_mpi_agree(ctx, rc)))
            return rc;
        sc_mpi_bcast(&m, sizeof m, 0);
        if (m.gz) {
            *gz = 1;
            *vol_bytes = (uint64_t)(m.h.dim[0] * m.h.dim[1] * m.h.dim[2]) *
                         sc_dtype_size((sc_dtype)m.h.type);
            return SC_OK;
        }
        h = m.h;
        big = m.big;
        offset = m.offset;
    } else {
        return SC_OK;
    }
    v = sc_calloc(1, sizeof *v);
    p = sc_strdup(path);
    if (!v || !p) {
        rc = sc_error(ctx, SC_ENOMEM, "out of memory");
    } else {
        int fd = open(path, O_RDONLY);
        if (fd < 0)
            rc = sc_error(ctx, SC_EIO, "%s: cannot open: %s", path, strerror(errno));
        else
            close(fd);
        sc_mpi_header_to(&h, v);
        v->serial = sc_volume_new_serial();
    }
    if ((rc = sc_mpi_agree(ctx, rc))) {
        free(v);
        free(p);
        return rc;
    }
    sc_mpi_source_clear(src);
    src->vol = v;
    src->path = p;
    src->offset = offset;
    src->big = big;
    src->max_bytes = opts && opts->max_bytes ? opts->max_bytes : sc_default_max_bytes();
    *out = v;
    return SC_OK;
}

/* What rank 0 may hold for the formats it reads whole (--max-memory). */
static struct {
    char path[256];
    size_t max_bytes;
} g_whole;

int sc_mpi_whole_fits(sc_context *ctx, uint64_t whole, uint64_t own, uint64_t buf,
                      const char *part)
{
    if (!g_whole.max_bytes || whole + own + buf <= g_whole.max_bytes)
        return SC_OK;
    return sc_error(ctx, SC_ELIMIT, "%s: rank 0 holds the whole volume (%llu bytes) to send "
                    "the ranks their %s, plus its own (%llu) and a send buffer (%llu): "
                    "%llu bytes, more than --max-memory %zu (raw or uncompressed .nii files "
                    "are read by every rank by offset instead)", g_whole.path,
                    (unsigned long long)whole, part, (unsigned long long)own,
                    (unsigned long long)buf, (unsigned long long)(whole + own + buf),
                    g_whole.max_bytes);
}

int sc_mpi_rank0_load(sc_context *ctx, const char *path, const sc_load_options *opts,
                      int gz, uint64_t gz_bytes, sc_volume **out)
{
    int rank = sc_mpi_rank(), rc = SC_OK;
    sc_volume *v = NULL;
    sc_mpi_header h;

    *out = NULL;
    snprintf(g_whole.path, sizeof g_whole.path, "%s", path ? path : "");
    g_whole.max_bytes = opts && opts->max_bytes ? opts->max_bytes : sc_default_max_bytes();
    /* a gzip'd NIfTI file cannot be read by offset: rank 0 decompresses it
     * once and holds it; refused before decompressing when it cannot fit */
    if (gz && gz_bytes > g_whole.max_bytes) {
        if (rank == 0)
            rc = sc_error(ctx, SC_ELIMIT, "%s: gzip'd, so rank 0 would decompress and hold "
                          "the whole volume: %llu bytes, more than --max-memory %zu "
                          "(gunzip it: every rank then reads only its own part by offset)",
                          path, (unsigned long long)gz_bytes, g_whole.max_bytes);
        return sc_mpi_agree(ctx, rc);
    }
    /* rank 0 reads; the others get the header */
    if (rank == 0)
        rc = sc_volume_load(ctx, path, opts, &v);
    if ((rc = sc_mpi_agree(ctx, rc))) {
        sc_volume_destroy(&v);
        return rc;
    }
    if (rank == 0)
        sc_mpi_header_of(v, &h);
    sc_mpi_bcast(&h, sizeof h, 0);
    if (rank != 0) {
        v = sc_calloc(1, sizeof *v);
        if (v) {
            sc_mpi_header_to(&h, v);
            v->serial = sc_volume_new_serial();
        } else
            rc = sc_error(ctx, SC_ENOMEM, "out of memory");
    }
    if ((rc = sc_mpi_agree(ctx, rc))) {
        sc_volume_destroy(&v);
        return rc;
    }
    *out = v;
    return SC_OK;
}

int sc_mpi_volume_load(sc_context *ctx, const char *path,
                       const sc_load_options *opts, sc_volume **out)
{
    *out = NULL;
    if (!sc_mpi_active() || sc_mpi_size() == 1)
        return sc_volume_load(ctx, path, opts, out);
    int rc, gz = 0;
    uint64_t gz_bytes = 0;
    /* raw and uncompressed NIfTI: every rank reads its own tile later */
    if ((rc = sc_mpi_offset_load(ctx, path, opts, &g_raw, out, &gz, &gz_bytes)) || *out)
        return rc;
    return sc_mpi_rank0_load(ctx, path, opts, gz, gz_bytes, out);
}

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

static tile_cache g_tile;

/* The permuted box [x0,x1) × [y0,y1) × [0,n2) of vol's (object-order)
 * data into dst (x fastest). */
static void pack_box(const sc_volume *vol, const sc_factor *f, int64_t x0, int64_t x1,
                     int64_t y0, int64_t y1, void *dst)
{
    const size_t es = sc_dtype_size(vol->type);
    const int64_t so[3] = {1, vol->dim[0], vol->dim[0] * vol->dim[1]};
    const int64_t s0 = so[f->perm[0]], s1 = so[f->perm[1]], s2 = so[f->perm[2]];
    const unsigned char *src = vol->data;
    unsigned char *d = dst;
    for (int64_t z = 0; z < f->n[2]; z++)
        for (int64_t y = y0; y < y1; y++) {
            const unsigned char *row = src + (size_t)(y * s1 + z * s2) * es;
            if (s0 == 1) {
                memcpy(d, row + (size_t)x0 * es, (size_t)(x1 - x0) * es);
                d += (size_t)(x1 - x0) * es;
            } else {
                for (int64_t x = x0; x < x1; x++, d += es)
                    memcpy(d, row + (size_t)(x * s0) * es, es);
            }
        }
}

/* Reads the permuted box from the raw file: one pread per run of
 * consecutive file bytes (an object row inside the box). */
static int read_box(sc_context *ctx, const sc_factor *f, const int64_t dim[3], sc_dtype type,
                    int64_t x0, int64_t x1, int64_t y0, int64_t y1, void *dst)
{
    const size_t es = sc_dtype_size(type);
    int64_t lo[3], hi[3];          /* the box in object coordinates */
    const int64_t plo[3] = {x0, y0, 0}, phi[3] = {x1, y1, f->n[2]};
    for (int q = 0; q < 3; q++) {
        lo[f->perm[q]] = plo[q];
        hi[f->perm[q]] = phi[q];
    }
    const int64_t bn[3] = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
    unsigned char *box = sc_malloc((size_t)(bn[0] * bn[1] * bn[2]) * es);
    int fd = open(g_raw.path, O_RDONLY), rc = SC_OK;
    if (!box || fd < 0) {
        rc = !box ? sc_error(ctx, SC_ENOMEM, "out of memory for a tile")
                  : sc_error(ctx, SC_EIO, "%s: cannot open: %s", g_raw.path, strerror(errno));
        goto done;
    }
    for (int64_t k = lo[2]; k < hi[2]; k++)
        for (int64_t j = lo[1]; j < hi[1]; j++) {
            size_t want = (size_t)bn[0] * es, got = 0;
            off_t at = (off_t)(g_raw.offset +
                               (int64_t)(((k * dim[1] + j) * dim[0] + lo[0]) * (int64_t)es));
            unsigned char *to = box + (size_t)(((k - lo[2]) * bn[1] + (j - lo[1])) * bn[0]) * es;
            while (got < want) {
                ssize_t r = pread(fd, to + got, want - got, at + (off_t)got);
                if (r < 0 && errno == EINTR)
                    continue;
                if (r < 0) {
                    rc = sc_error(ctx, SC_EIO, "%s: read error at byte %lld: %s", g_raw.path,
                                  (long long)(at + (off_t)got), strerror(errno));
                    goto done;
                }
                if (r == 0) {
                    rc = sc_error(ctx, SC_EFORMAT, "%s: file ended at byte %lld, before "
                                  "voxel (%lld,%lld,%lld) of this rank's columns "
                                  "(truncated; expected %lld bytes)", g_raw.path,
                                  (long long)(at + (off_t)got), (long long)lo[0],
                                  (long long)j, (long long)k,
                                  (long long)(g_raw.offset +
                                              dim[0] * dim[1] * dim[2] * (int64_t)es));
                    goto done;
                }
                got += (size_t)r;
            }
        }
    if (g_raw.big != sc_host_is_big_endian() && es > 1) {
        unsigned char *p = box;
        for (size_t i = 0, n = (size_t)(bn[0] * bn[1] * bn[2]); i < n; i++, p += es)
            for (size_t a = 0, b = es - 1; a < b; a++, b--) {
                unsigned char t = p[a];
                p[a] = p[b];
                p[b] = t;
            }
    }
    /* object-order box -> permuted local layout */
    {
        sc_volume bv;
        sc_factor bf = *f;
        memset(&bv, 0, sizeof bv);
        bv.dim[0] = bn[0];
        bv.dim[1] = bn[1];
        bv.dim[2] = bn[2];
        bv.type = type;
        bv.data = box;
        for (int q = 0; q < 3; q++)
            bf.n[q] = bn[f->perm[q]];
        pack_box(&bv, &bf, 0, x1 - x0, 0, y1 - y0, dst);
    }
done:
    if (fd >= 0)
        close(fd);
    free(box);
    return rc;
}

void sc_mpi_data_range(const void *data, sc_dtype type, int64_t n, double slope,
                       double inter, double *vmin, double *vmax)
{
    double lo = INFINITY, hi = -INFINITY, r[2];
    if (data) {
        sc_volume v;
        memset(&v, 0, sizeof v);
        v.type = type;
        v.data = (void *)data;
        for (int64_t i = 0; i < n; i++) {
            double x = sc_stored(&v, i);
            if (isfinite(x)) {
                if (x < lo) lo = x;
                if (x > hi) hi = x;
            }
        }
    }
    r[0] = lo;     /* min and −max in one reduction */
    r[1] = -hi;
    sc_mpi_allreduce(r, 2, SC_MPI_DOUBLE, SC_MPI_MIN);
    lo = r[0];
    hi = -r[1];
    if (lo > hi)
        lo = hi = 0.0;   /* no finite voxel anywhere */
    lo = lo * slope + inter;
    hi = hi * slope + inter;
    *vmin = lo < hi ? lo : hi;   /* a negative slope swaps them */
    *vmax = lo < hi ? hi : lo;
}

/* ---- re-tiling on an axis change: MPI_Alltoallv ---------------------- */

static sc_mpi_retile g_retile = SC_MPI_RETILE_TRANSPOSE;

void sc_mpi_set_retile(sc_mpi_retile how)
{
    g_retile = how;
}

/* A box of voxels in object axes, [lo, hi). */
typedef struct obox {
    int64_t lo[3], hi[3];
} obox;

/* Rank r's columns under the tiling (n, perm, px, py): the owned ones
 * (held = 0: they partition the volume) or the held copy with its edges. */
static int tile_box(const int64_t n[3], const int perm[3], int px, int py, int r, int held,
                    obox *o)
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
static int64_t box_meet(const obox *a, const obox *b, obox *o)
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
static void pack_meet(const tile_cache *t, const int pn[3], const obox *m, size_t es,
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

/* The new copy g_tile (geometry and data buffer set, layout f->perm) made
 * from the old copies of every rank by one MPI_Alltoallv: rank r sends
 * rank r' the voxels it OWNED under the old tiling (the owned columns
 * partition the volume, so each voxel comes from exactly one rank) that
 * r' HOLDS under the new one, edges included, already in r''s order.
 * Frees old->data.  Collective; failures are agreed by the caller. */
static int transpose_tile(sc_context *ctx, tile_cache *old, const sc_factor *f, int px,
                          int py, size_t es)
{
    const int rank = sc_mpi_rank(), size = sc_mpi_size();
    int *cnt = sc_calloc((size_t)size * 4, sizeof *cnt), rc = SC_OK;
    unsigned char *sbuf = NULL, *rbuf = NULL;
    obox mine_old, mine_new, b, m;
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
    if (!rc && is && nr + nself != g_tile.ln[0] * g_tile.ln[1] * g_tile.ln[2])
        rc = sc_error(ctx, SC_EINTERNAL, "engine mpi-columns: the transposition covers %lld "
                      "of this rank's %lld voxels (a bug)", (long long)(nr + nself),
                      (long long)(g_tile.ln[0] * g_tile.ln[1] * g_tile.ln[2]));
    if (!rc && ((ns && !(sbuf = sc_malloc((size_t)ns * es))) ||
                (nr && !(rbuf = sc_malloc((size_t)nr * es)))))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory (%lld + %lld bytes) transposing this "
                      "rank's volume columns", (long long)(ns * (int64_t)es),
                      (long long)(nr * (int64_t)es));
    const int64_t ln0 = g_tile.ln[0], ln01 = g_tile.ln[0] * g_tile.ln[1];
    const int64_t org[3] = {g_tile.lx0, g_tile.ly0, 0};
    const int a0 = f->perm[0], a1 = f->perm[1], a2 = f->perm[2];
    for (int r = 0; !rc && was && r < size; r++) {
        if ((r != rank && !scount[r]) || (r == rank && !nself) ||
            !tile_box(f->n, f->perm, px, py, r, 1, &b) || !box_meet(&mine_old, &b, &m))
            continue;
        if (r != rank)
            pack_meet(old, f->perm, &m, es, sbuf + (size_t)sdisp[r] * es, 0, 0);
        else     /* straight into the new copy */
            pack_meet(old, f->perm, &m, es,
                      (unsigned char *)g_tile.data +
                          (size_t)((m.lo[a2] - org[2]) * ln01 + (m.lo[a1] - org[1]) * ln0 +
                                   (m.lo[a0] - org[0])) * es, ln0, ln01);
    }
    free(old->data);
    old->data = NULL;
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
        unsigned char *dst = g_tile.data;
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

/* Makes g_tile hold this rank's copy for the grid (collective). */
static int fetch_tile(sc_context *ctx, const sc_volume *vol, const sc_mpi_header *h, int raw,
                      const uint64_t key[6], const sc_factor *f, int px, int py)
{
    const int rank = sc_mpi_rank(), ntiles = px * py;
    const size_t es = sc_dtype_size((sc_dtype)h->type);
    uint64_t t0 = sc_now_ns();
    int rc = SC_OK;

    /* the same volume with another axis or grid: transpose the copies the
     * ranks hold (every rank decides alike; agreed to be sure) */
    tile_cache old = g_tile;
    int tr = g_retile == SC_MPI_RETILE_TRANSPOSE && old.valid &&
             !memcmp(old.key, key, 3 * sizeof key[0]);
    sc_mpi_allreduce(&tr, 1, SC_MPI_INT, SC_MPI_MIN);
    if (!tr) {
        free(old.data);
        old.data = NULL;
    }
    memset(&g_tile, 0, sizeof g_tile);
    if (rank < ntiles) {
        sc_grid_tile t;
        sc_grid_tile_bounds(f, px, py, rank, &t);
        g_tile.lx0 = t.x0 - 1 > 0 ? t.x0 - 1 : 0;
        g_tile.ly0 = t.y0 - 1 > 0 ? t.y0 - 1 : 0;
        int64_t lx1 = t.x1 + 2 < f->n[0] ? t.x1 + 2 : f->n[0];
        int64_t ly1 = t.y1 + 2 < f->n[1] ? t.y1 + 2 : f->n[1];
        g_tile.ln[0] = lx1 - g_tile.lx0;
        g_tile.ln[1] = ly1 - g_tile.ly0;
        g_tile.ln[2] = f->n[2];
        size_t bytes = (size_t)(g_tile.ln[0] * g_tile.ln[1] * g_tile.ln[2]) * es;
        if (raw && g_raw.max_bytes && bytes > g_raw.max_bytes)
            rc = sc_error(ctx, SC_ELIMIT, "%s: this rank's columns take %zu bytes, more "
                          "than --max-memory %zu", g_raw.path, bytes, g_raw.max_bytes);
        else if (bytes / es > (size_t)INT32_MAX)
            rc = sc_error(ctx, SC_EINVAL, "a tile of %zu voxels is too large for one "
                          "MPI message: use more ranks", bytes / es);
        else if (!(g_tile.data = sc_malloc(bytes)))
            rc = sc_error(ctx, SC_ENOMEM, "out of memory for this rank's %zu bytes of "
                          "volume columns", bytes);
        else if (raw && !tr)
            rc = read_box(ctx, f, h->dim, (sc_dtype)h->type, g_tile.lx0, lx1, g_tile.ly0, ly1,
                          g_tile.data);
        g_tile.bytes = bytes;
    }
    if ((rc = sc_mpi_agree(ctx, rc))) {
        free(old.data);
        goto fail;
    }
    if (tr) {
        g_tile.vmin = old.vmin;
        g_tile.vmax = old.vmax;
        g_tile.transposed = 1;
        if ((rc = transpose_tile(ctx, &old, f, px, py, es)))
            goto fail;
    } else if (raw) {
        sc_mpi_data_range(rank < ntiles ? g_tile.data : NULL, (sc_dtype)h->type,
                          g_tile.ln[0] * g_tile.ln[1] * g_tile.ln[2], h->slope, h->inter,
                          &g_tile.vmin, &g_tile.vmax);
    } else {
        g_tile.vmin = h->vmin;
        g_tile.vmax = h->vmax;
        /* rank 0's buffer for the largest tile, agreed before any send so
         * that running out of memory ends the frame on every rank */
        void *buf = NULL;
        size_t cap = 0;
        if (rank == 0) {
            for (int r = 1; r < ntiles; r++) {
                sc_grid_tile t;
                sc_grid_tile_bounds(f, px, py, r, &t);
                int64_t ax = t.x0 - 1 > 0 ? t.x0 - 1 : 0, ay = t.y0 - 1 > 0 ? t.y0 - 1 : 0;
                int64_t bx = t.x1 + 2 < f->n[0] ? t.x1 + 2 : f->n[0];
                int64_t by = t.y1 + 2 < f->n[1] ? t.y1 + 2 : f->n[1];
                size_t n = (size_t)((bx - ax) * (by - ay) * f->n[2]) * es;
                if (n > cap)
                    cap = n;
            }
            rc = sc_mpi_whole_fits(ctx, (uint64_t)(h->dim[0] * h->dim[1] * h->dim[2]) * es,
                                   g_tile.bytes, cap, "columns");
            if (!rc && cap && !(buf = sc_malloc(cap)))
                rc = sc_error(ctx, SC_ENOMEM, "out of memory (%zu bytes) cutting the "
                              "ranks' volume columns", cap);
        }
        if ((rc = sc_mpi_agree(ctx, rc)))
            goto fail;
        if (rank == 0) {
            /* cut and send each rank's columns, one rank at a time */
            for (int r = 0; r < ntiles; r++) {
                sc_grid_tile t;
                sc_grid_tile_bounds(f, px, py, r, &t);
                int64_t ax = t.x0 - 1 > 0 ? t.x0 - 1 : 0, ay = t.y0 - 1 > 0 ? t.y0 - 1 : 0;
                int64_t bx = t.x1 + 2 < f->n[0] ? t.x1 + 2 : f->n[0];
                int64_t by = t.y1 + 2 < f->n[1] ? t.y1 + 2 : f->n[1];
                size_t n = (size_t)((bx - ax) * (by - ay) * f->n[2]);
                if (r == 0) {
                    pack_box(vol, f, ax, bx, ay, by, g_tile.data);
                    continue;
                }
                pack_box(vol, f, ax, bx, ay, by, buf);
                sc_mpi_send(buf, (int)n, es, r, 100);
            }
            free(buf);
        } else if (rank < ntiles) {
            sc_mpi_recv(g_tile.data, (int)(g_tile.bytes / es), es, 0, 100);
        }
    }
    memcpy(g_tile.key, key, sizeof g_tile.key);
    memcpy(g_tile.perm, f->perm, sizeof g_tile.perm);
    memcpy(g_tile.n, f->n, sizeof g_tile.n);
    g_tile.px = px;
    g_tile.py = py;
    g_tile.valid = 1;
    g_tile.fetch_ms = (double)(sc_now_ns() - t0) * 1e-6;
    return SC_OK;
fail:
    free(g_tile.data);
    memset(&g_tile, 0, sizeof g_tile);
    return rc;
}

/* ---- the engine ------------------------------------------------------ */

static int mpi_columns_render_(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                          const sc_render_options *opt, sc_image *out,
                          sc_frame_stats *stats)
{
    uint64_t t_setup = sc_now_ns();
    sc_factor f;
    sc_frame fr;
    sc_handler *h[SC_STAGE_COUNT];
    sc_spanner sp;
    sc_kernel kernel;
    sc_grid g;
    sc_grid_tile tile;
    sc_volume lv;
    sc_image *inter = NULL;
    float *acc = NULL;
    sc_worker *wks = NULL;
    sc_pool *pool = NULL;      /* this rank's threads, NULL: one */
    int nthreads = opt->threads > 0 ? opt->threads : 1;
    sc_mpi_header hd;
    int rc = SC_OK, px = 1, py = 1, raw = 0;
    uint64_t key[6];

    memset(&kernel, 0, sizeof kernel);
    memset(&g, 0, sizeof g);
    memset(&tile, 0, sizeof tile);
    memset(&hd, 0, sizeof hd);
    if ((rc = sc_mpi_engine_check(ctx, "mpi-columns")))
        return rc;
    const int rank = sc_mpi_rank();

    /* 1. rank 0's volume: header, identity, where the data comes from */
    if ((rc = sc_mpi_frame_volume(ctx, "mpi-columns", "sc_mpi_volume_load", "", vol, &g_raw,
                                  &hd, key, &raw)))
        return rc;

    /* 2. the same factorization and grid on every rank */
    rc = sc_factorize(ctx, hd.dim, hd.spacing, &opt->view, opt->width, opt->height, opt->zoom,
                      &f);
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;
    sc_grid_shape(sc_mpi_size(), f.n[0], f.n[1], &px, &py);
    key[3] = (uint64_t)(f.perm[0] | f.perm[1] << 2 | f.perm[2] << 4);
    key[4] = (uint64_t)px;
    key[5] = (uint64_t)py;

    /* 3. this rank's columns: kept until the axis or the grid changes */
    double fetch_ms = 0.0;
    int fetched = 0;
    if (!g_tile.valid || memcmp(g_tile.key, key, sizeof key)) {
        if ((rc = fetch_tile(ctx, vol, &hd, raw, key, &f, px, py)))
            return rc;
        fetch_ms = g_tile.fetch_ms;
        fetched = 1;
    }

    /* 4. the frame over the local copy */
    const int ntiles = px * py, worker = rank < ntiles;
    memset(&lv, 0, sizeof lv);
    sc_mpi_header_to(&hd, &lv);
    lv.vmin = g_tile.vmin;
    lv.vmax = g_tile.vmax;
    if (worker) {
        lv.data = g_tile.data;
        memcpy(lv.dim, g_tile.ln, sizeof lv.dim);
    } else {
        static const unsigned char none[8];   /* an idle rank reads nothing */
        lv.data = (void *)none;
        lv.dim[0] = lv.dim[1] = lv.dim[2] = 1;
    }
    rc = sc_engine_prepare(ctx, p, &lv, &f, &fr, h);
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
        float stop = 2.0f;
        if (h[SC_INTEGRATE]->cls->mode == SC_MODE_EA) {
            double term = sc_param_get_float(h[SC_INTEGRATE]->cls->params,
                                             h[SC_INTEGRATE]->priv, "termination", 1.0);
            if (term < 1.0)
                stop = (float)term;
        }
        if (!opt->generic) {
            int k = sc_kernel_setup(&kernel, sc_isa_best(), &fr, h, sp.need_grad, stop);
            if (k < 0)
                rc = sc_error(ctx, SC_ENOMEM, "out of memory for the transfer-function table");
            else if (k > 0) {
                sp.kernel = kernel.span;
                sp.kernel_frame = &kernel.kf;
            }
        }
    }
    int64_t npix = (int64_t)f.inter_w * f.inter_h;
    if (!rc && !(acc = sc_malloc(sizeof(float) * 4 * (size_t)npix)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for a %dx%d intermediate image",
                      f.inter_w, f.inter_h);
    if (!rc && rank == 0)
        rc = sc_image_create(ctx, f.inter_w, f.inter_h, &inter);
    if (!rc && rank == 0 && g_nranks != sc_mpi_size()) {
        /* room for the report (before the agreement, so that a failure
         * ends the frame on every rank) */
        free(g_ranks);
        g_nranks = 0;
        if (!(g_ranks = sc_calloc((size_t)sc_mpi_size(), sizeof *g_ranks)))
            rc = sc_error(ctx, SC_ENOMEM, "out of memory for the ranks' report");
    }
    if (!rc)
        rc = sc_mpi_pool(ctx, nthreads, &pool);
    if (!rc) {
        sc_acc_clear(pool, acc, npix, h[SC_INTEGRATE]->cls->acc_init);
        g.f = &f;
        g.spanner = &sp;
        g.visible = NULL;     /* no empty-space skipping yet: it changes no bit */
        g.init = h[SC_INTEGRATE]->cls->acc_init;
        g.acc = acc;
        g.px = px;
        g.py = py;
        g.maxp = sc_grid_max_strip(&f, px, py);
        if (worker) {
            sc_grid_tile_bounds(&f, px, py, rank, &tile);
            tile.lx = g_tile.lx0;
            tile.ly = g_tile.ly0;
            rc = sc_grid_tile_alloc(ctx, &tile, g.maxp);
            if (!rc && pool) {
                if (!(wks = sc_calloc((size_t)nthreads, sizeof *wks)))
                    rc = sc_error(ctx, SC_ENOMEM, "out of memory for this rank's threads");
                for (int q = 0; !rc && q < nthreads; q++)
                    rc = sc_worker_init(ctx, &wks[q], tile.tw);
            }
        }
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    /* collective over world; idle ranks get no communicator */
    rc = sc_mpi_runtime()->grid(ctx, px, py, g.maxp, &g.comm);
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    /* 5. composite this rank's columns, handing strips to the neighbours */
    uint64_t t_comp = sc_now_ns();
    if (worker && (rc = pool ? sc_grid_tile_run_team(&g, &tile, rank, pool, wks)
                             : sc_grid_tile_run(&g, &tile, rank)) == SC_EINTERNAL)
        sc_error(ctx, rc, "engine mpi-columns: a hand-over between ranks did not match "
                 "(a bug)");
    double comp_ms = (double)(sc_now_ns() - t_comp) * 1e-6;
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;

    /* 6. the retired rays to rank 0 */
    uint64_t t_red = sc_now_ns();
    sc_mpi_runtime()->reduce_retired(acc, npix, h[SC_INTEGRATE]->cls->acc_init);
    double red_ms = (double)(sc_now_ns() - t_red) * 1e-6;
    if (worker)
        sc_workers_stats(pool ? wks : &tile.wk, pool ? nthreads : 1, stats);
    const uint64_t sent = g.comm ? g.comm->bytes_sent : 0;
    uint64_t mine[3] = {sent, stats->samples, worker ? g_tile.bytes : 0}, sum[3];
    sc_mpi_reduce(mine, sum, 3, SC_MPI_U64, SC_MPI_SUM, 0);

    /* what each rank holds and spent, to rank 0 (sc_mpi_last_frame_report) */
    {
        const int nr = sc_mpi_size();
        const size_t es = sc_dtype_size((sc_dtype)hd.type);
        const uint64_t whole = (uint64_t)(hd.dim[0] * hd.dim[1] * hd.dim[2]) * es;
        sc_mpi_rank_report me;
        memset(&me, 0, sizeof me);
        me.rank = rank;
        me.worker = worker;
        me.threads = pool ? nthreads : 1;
        me.tile[0] = tile.x0 < 0 ? 0 : tile.x0;
        me.tile[1] = tile.x1;
        me.tile[2] = tile.y0 < 0 ? 0 : tile.y0;
        me.tile[3] = tile.y1;
        me.tile_bytes = worker ? g_tile.bytes : 0;
        me.whole_bytes = rank == 0 && !raw && vol && vol->data ? whole : 0;
        me.sent_bytes = sent;
        me.composite_ms = comp_ms;
        me.fetch_ms = fetched ? fetch_ms : 0.0;
        sc_mpi_proc_memory(&me.peak_rss_kib, &me.hwm_kib, &me.rss_kib);
        sc_mpi_gather(&me, sizeof me, rank == 0 ? (void *)g_ranks : NULL, 0);
        if (rank == 0) {
            g_nranks = nr;
            memset(&g_frame, 0, sizeof g_frame);
            g_frame.ranks = nr;
            g_frame.px = px;
            g_frame.py = py;
            g_frame.threads = me.threads;
            g_frame.axis = f.perm[2];
            g_frame.retiled = fetched;
            g_frame.transposed = fetched && g_tile.transposed;
            g_frame.exchanges = g.comm ? g.comm->exchanges : 0;
            g_frame.strip_bytes = sum[0];
            g_frame.reduce_bytes = (uint64_t)npix * 16;
            g_frame.reduce_ms = red_ms;
            g_frame.volume_bytes = whole;
        }
    }

    /* 7. rank 0 finishes, warps and clips */
    if (rank == 0) {
        stats->samples = sum[1];
        rc = sc_engine_finish(ctx, pool, &fr, h, sp.need_rgba, acc, inter, out, stats,
                              opt->timings);
        /* what the frame sent: strips between ranks and the reduction */
        stats->comm_bytes = sum[0] + (uint64_t)(npix * 16) * (uint64_t)(sc_mpi_size() - 1);
        stats->comm_ms = red_ms + (fetched ? fetch_ms : 0.0);
    }
    rc = sc_mpi_agree(ctx, rc);
done:
    if (g.comm)
        g.comm->ops->destroy(g.comm);
    sc_grid_tile_free(&tile);
    for (int q = 0; wks && q < nthreads; q++)
        sc_worker_release(&wks[q]);
    free(wks);
    sc_kernel_release(&kernel);
    free(acc);
    sc_image_destroy(&inter);
    return rc;
}

static int mpi_columns_render(sc_context *ctx, const sc_engine_job *job)
{
    return mpi_columns_render_(ctx, job->vol, job->p, job->opt, job->out, job->stats);
}

const sc_engine_class sc_engine_mpi_columns_class = {
    .name = "mpi-columns",
    .help = "the worker grid on MPI ranks (mpirun -n N): each rank holds only its volume columns",
    .id = SC_ENGINE_MPI_COLUMNS,
    .flags = SC_ENGINE_DISTRIBUTED | SC_ENGINE_THREADED,
    .params = sc_engine_rank_params,
    .load = sc_mpi_volume_load,
    .render = mpi_columns_render,
};
