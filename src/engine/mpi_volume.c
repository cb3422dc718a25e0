/* The distributed volume (src/engine/mpi_volume.h): what both MPI engines
 * load and how a rank gets its part of it.
 *
 *   - Raw files and uncompressed NIfTI (rank 0 reads the header with
 *     sc_nifti_probe and broadcasts it with the voxels' offset): every
 *     rank gets a header-only volume whose source says where the voxels
 *     are, and reads its own part by file offset (pread per object row of
 *     the part); no rank ever holds the whole volume; the value range is an
 *     MPI_Allreduce of the parts' ranges.
 *   - Every other format: rank 0 reads the whole file (for .nii.gz that is
 *     the one decompression) and keeps it; the other ranks get its header.
 *     When the engine needs new parts, rank 0 cuts every rank's part out of
 *     its copy and sends it (one message per rank).
 * Failures on any rank are agreed (sc_mpi_agree). */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include "engine/mpi_runtime.h"
#include "engine/mpi_volume.h"
#include "core/alloc.h"

/* The fields a header carries, copied the same way in both directions. */
#define HEADER_COPY(to, from)                                                 \
    do {                                                                      \
        memcpy((to)->dim, (from)->dim, sizeof (to)->dim);                     \
        memcpy((to)->spacing, (from)->spacing, sizeof (to)->spacing);         \
        (to)->slope = (from)->slope;                                          \
        (to)->inter = (from)->inter;                                          \
        (to)->vmin = (from)->vmin;                                            \
        (to)->vmax = (from)->vmax;                                            \
        memcpy((to)->orientation, (from)->orientation, sizeof (to)->orientation); \
        memcpy((to)->format, (from)->format, sizeof (to)->format);            \
        memcpy((to)->to_patient, (from)->to_patient, sizeof (to)->to_patient); \
        (to)->has_patient = (from)->has_patient;                              \
        memcpy((to)->patient_from, (from)->patient_from, sizeof (to)->patient_from); \
        (to)->form_gap = (from)->form_gap;                                    \
    } while (0)

void sc_mpi_header_of(const sc_volume *v, sc_mpi_header *h)
{
    memset(h, 0, sizeof *h);
    HEADER_COPY(h, v);
    h->type = (int)v->type;
}

void sc_mpi_header_to(const sc_mpi_header *h, sc_volume *v)
{
    HEADER_COPY(v, h);
    v->type = (sc_dtype)h->type;
    v->orientation[sizeof v->orientation - 1] = '\0';
    v->format[sizeof v->format - 1] = '\0';
}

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

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

static size_t max_bytes_of(const sc_load_options *opts)
{
    return opts && opts->max_bytes ? opts->max_bytes : sc_default_max_bytes();
}

static struct sc_volume_source *source_new(const char *path)
{
    const char *p = path ? path : "";
    struct sc_volume_source *s = sc_calloc(1, sizeof *s + strlen(p) + 1);
    if (s)
        memcpy(s->path, p, strlen(p) + 1);
    return s;
}

/* ---- loading ---------------------------------------------------------- */

/* Collective.  When path is a raw file (opts->raw, a spec that parses) or
 * an uncompressed NIfTI file, makes *out a header-only volume read by
 * offset and returns SC_OK; every rank checks that it can open the file.
 * Returns SC_OK with *out NULL when the file is neither (then rank 0 reads
 * it whole), *gz set for a gzip'd NIfTI file (*vol_bytes: its
 * decompressed size).  Failures are agreed. */
static int offset_load(sc_context *ctx, const char *path, const sc_load_options *opts,
                       sc_volume **out, int *gz, uint64_t *vol_bytes)
{
    int64_t dim[3];
    sc_dtype type;
    int big = 0, rc = SC_OK, rank = sc_mpi_rank();
    int64_t offset = 0;
    sc_mpi_header h;
    sc_volume *v = NULL;
    struct sc_volume_source *src = NULL;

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
    src = source_new(path);
    if (!v || !src) {
        rc = sc_error(ctx, SC_ENOMEM, "out of memory");
    } else {
        int fd = open(path, O_RDONLY);
        if (fd < 0)
            rc = sc_error(ctx, SC_EIO, "%s: cannot open: %s", path, strerror(errno));
        else
            close(fd);
        sc_mpi_header_to(&h, v);
        v->serial = sc_volume_new_serial();
        src->by_offset = 1;
        src->offset = offset;
        src->big = big;
        src->max_bytes = max_bytes_of(opts);
        v->source = src;
        src = NULL;
    }
    free(src);
    if ((rc = sc_mpi_agree(ctx, rc))) {
        sc_volume_destroy(&v);
        return rc;
    }
    *out = v;
    return SC_OK;
}

/* Collective: rank 0 reads the whole file (sc_volume_load) and keeps it,
 * the other ranks get its header.  A gzip'd NIfTI file whose decompressed
 * size exceeds --max-memory is refused before it is decompressed. */
static int rank0_load(sc_context *ctx, const char *path, const sc_load_options *opts,
                      int gz, uint64_t gz_bytes, sc_volume **out)
{
    int rank = sc_mpi_rank(), rc = SC_OK;
    const size_t max_bytes = max_bytes_of(opts);
    sc_volume *v = NULL;
    sc_mpi_header h;

    *out = NULL;
    /* a gzip'd NIfTI file cannot be read by offset: rank 0 decompresses it
     * once and holds it; refused before decompressing when it cannot fit */
    if (gz && gz_bytes > max_bytes) {
        if (rank == 0)
            rc = sc_error(ctx, SC_ELIMIT, "%s: gzip'd, so rank 0 would decompress and hold "
                          "the whole volume: %llu bytes, more than --max-memory %zu "
                          "(gunzip it: every rank then reads only its own part by offset)",
                          path, (unsigned long long)gz_bytes, max_bytes);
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
    /* what rank 0 may hold while it cuts the parts (sc_mpi_part_scatter) */
    if (v && !(v->source = source_new(path)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory");
    else if (v)
        v->source->max_bytes = max_bytes;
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
    /* raw and uncompressed NIfTI: every rank reads its own part later */
    if ((rc = offset_load(ctx, path, opts, out, &gz, &gz_bytes)) || *out)
        return rc;
    return rank0_load(ctx, path, opts, gz, gz_bytes, out);
}

/* The same volume for both engines: the parts are the engine's business,
 * the file is the volume's (vol->source). */
int sc_mpi_bricks_volume_load(sc_context *ctx, const char *path,
                              const sc_load_options *opts, sc_volume **out)
{
    return sc_mpi_volume_load(ctx, path, opts, out);
}

/* ---- a frame's volume -------------------------------------------------- */

static int by_offset(const sc_volume *vol)
{
    return vol && vol->source && vol->source->by_offset && !vol->data;
}

int sc_mpi_frame_volume_get(sc_context *ctx, const char *engine, const char *loader,
                            const char *hint, const sc_volume *vol,
                            sc_mpi_frame_volume *fv)
{
    int rc = SC_OK;
    memset(fv, 0, sizeof *fv);
    if (sc_mpi_rank() == 0) {
        fv->raw = by_offset(vol);
        if (!vol || (!fv->raw && !vol->data))
            rc = sc_error(ctx, SC_EINVAL, "engine %s: rank 0 has no volume data%s", engine,
                          hint);
        else
            sc_mpi_header_of(vol, &fv->h);
        fv->key[0] = vol ? vol->serial : 0;   /* not the address: it recurs */
        fv->key[1] = (uint64_t)(uintptr_t)(vol ? vol->data : NULL);
        fv->key[2] = (uint64_t)fv->raw;
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;
    sc_mpi_bcast(fv, sizeof *fv, 0);
    if (fv->raw && !by_offset(vol))
        rc = sc_error(ctx, SC_EINVAL, "engine %s: this rank did not load the raw file (%s on "
                      "every rank)", engine, loader);
    return sc_mpi_agree(ctx, rc);
}

/* ---- a rank's part ----------------------------------------------------- */

/* Box b of vol's (object-order) data into dst in the order perm (object
 * axis perm[0] fastest). */
static void pack_box(const sc_volume *vol, const sc_mpi_box *b, const int perm[3], void *dst)
{
    const size_t es = sc_dtype_size(vol->type);
    const int64_t so[3] = {1, vol->dim[0], vol->dim[0] * vol->dim[1]};
    const int a0 = perm[0], a1 = perm[1], a2 = perm[2];
    const int64_t s0 = so[a0], s1 = so[a1], s2 = so[a2];
    const unsigned char *src = vol->data;
    unsigned char *d = dst;
    for (int64_t z = b->lo[a2]; z < b->hi[a2]; z++)
        for (int64_t y = b->lo[a1]; y < b->hi[a1]; y++) {
            const unsigned char *row = src + (size_t)(y * s1 + z * s2) * es;
            if (s0 == 1) {
                memcpy(d, row + (size_t)b->lo[a0] * es, (size_t)(b->hi[a0] - b->lo[a0]) * es);
                d += (size_t)(b->hi[a0] - b->lo[a0]) * es;
            } else {
                for (int64_t x = b->lo[a0]; x < b->hi[a0]; x++, d += es)
                    memcpy(d, row + (size_t)(x * s0) * es, es);
            }
        }
}

static int is_identity(const int perm[3])
{
    return perm[0] == 0 && perm[1] == 1 && perm[2] == 2;
}

/* Reads box b (object order) from the file: one pread per object row,
 * byte-swapped to the host's order. */
static int read_obj_box(sc_context *ctx, const struct sc_volume_source *src,
                        const int64_t dim[3], size_t es, const sc_mpi_box *b,
                        const char *part, unsigned char *dst)
{
    int rc = SC_OK, fd = open(src->path, O_RDONLY);
    const int64_t bn[3] = {b->hi[0] - b->lo[0], b->hi[1] - b->lo[1], b->hi[2] - b->lo[2]};
    if (fd < 0)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", src->path, strerror(errno));
    unsigned char *to = dst;
    for (int64_t k = b->lo[2]; k < b->hi[2]; k++)
        for (int64_t j = b->lo[1]; j < b->hi[1]; j++) {
            size_t want = (size_t)bn[0] * es, got = 0;
            off_t at = (off_t)(src->offset + ((k * dim[1] + j) * dim[0] + b->lo[0]) *
                                                 (int64_t)es);
            while (got < want) {
                ssize_t r = pread(fd, to + got, want - got, at + (off_t)got);
                if (r < 0 && errno == EINTR)
                    continue;
                if (r < 0) {
                    rc = sc_error(ctx, SC_EIO, "%s: read error at byte %lld: %s", src->path,
                                  (long long)(at + (off_t)got), strerror(errno));
                    goto done;
                }
                if (r == 0) {
                    rc = sc_error(ctx, SC_EFORMAT, "%s: file ended at byte %lld, before "
                                  "voxel (%lld,%lld,%lld) of this rank's %s "
                                  "(truncated; expected %lld bytes)", src->path,
                                  (long long)(at + (off_t)got), (long long)b->lo[0],
                                  (long long)j, (long long)k, part,
                                  (long long)(src->offset +
                                              dim[0] * dim[1] * dim[2] * (int64_t)es));
                    goto done;
                }
                got += (size_t)r;
            }
            to += want;
        }
    if (src->big != sc_host_is_big_endian() && es > 1) {
        unsigned char *p = dst;
        for (size_t i = 0, n = (size_t)(bn[0] * bn[1] * bn[2]); i < n; i++, p += es)
            for (size_t a = 0, c = es - 1; a < c; a++, c--) {
                unsigned char t = p[a];
                p[a] = p[c];
                p[c] = t;
            }
    }
done:
    close(fd);
    return rc;
}

/* Box b read from the file into dst in the order perm: straight in for
 * the object order, else through an object-order copy. */
static int read_box(sc_context *ctx, const sc_volume *vol, const sc_mpi_header *h,
                    const sc_mpi_box *b, const int perm[3], const char *part,
                    const char *unit, void *dst)
{
    const size_t es = sc_dtype_size((sc_dtype)h->type);
    if (is_identity(perm))
        return read_obj_box(ctx, vol->source, h->dim, es, b, part, dst);
    unsigned char *box = sc_malloc((size_t)sc_mpi_box_voxels(b) * es);
    if (!box)
        return sc_error(ctx, SC_ENOMEM, "out of memory for a %s", unit);
    int rc = read_obj_box(ctx, vol->source, h->dim, es, b, part, box);
    if (!rc) {
        /* object-order box -> the permuted layout */
        sc_volume bv;
        sc_mpi_box all;
        memset(&bv, 0, sizeof bv);
        for (int q = 0; q < 3; q++) {
            bv.dim[q] = b->hi[q] - b->lo[q];
            all.lo[q] = 0;
            all.hi[q] = bv.dim[q];
        }
        bv.type = (sc_dtype)h->type;
        bv.data = box;
        pack_box(&bv, &all, perm, dst);
    }
    free(box);
    return rc;
}

int sc_mpi_part_fetch(sc_context *ctx, const sc_volume *vol, const sc_mpi_frame_volume *fv,
                      const sc_mpi_box *b, const int perm[3], const sc_mpi_part_names *nm,
                      int from_file, void **dst, size_t *bytes)
{
    const size_t es = sc_dtype_size((sc_dtype)fv->h.type);
    const struct sc_volume_source *src = fv->raw ? vol->source : NULL;
    *dst = NULL;
    *bytes = (size_t)sc_mpi_box_voxels(b) * es;
    if (src && src->max_bytes && *bytes > src->max_bytes)
        return sc_error(ctx, SC_ELIMIT, "%s: this rank's %s %zu bytes, more than --max-memory "
                        "%zu", src->path, nm->takes, *bytes, src->max_bytes);
    if (*bytes / es > (size_t)INT32_MAX)
        return sc_error(ctx, SC_EINVAL, "a %s of %zu voxels is too large for one MPI "
                        "message: use more ranks", nm->unit, *bytes / es);
    if (!(*dst = sc_malloc(*bytes)))
        return sc_error(ctx, SC_ENOMEM, "out of memory for this rank's %zu bytes of volume "
                        "%s", *bytes, nm->part);
    if (!src || !from_file)
        return SC_OK;
    return read_box(ctx, vol, &fv->h, b, perm, nm->part, nm->unit, *dst);
}

/* On rank 0, before it sends the parts: its whole volume, its own part and
 * the send buffer must fit --max-memory. */
static int whole_fits(sc_context *ctx, const sc_volume *vol, uint64_t whole, uint64_t own,
                      uint64_t buf, const char *parts)
{
    const struct sc_volume_source *s = vol->source;
    if (!s || !s->max_bytes || whole + own + buf <= s->max_bytes)
        return SC_OK;
    return sc_error(ctx, SC_ELIMIT, "%s: rank 0 holds the whole volume (%llu bytes) to send "
                    "the ranks their %s, plus its own (%llu) and a send buffer (%llu): "
                    "%llu bytes, more than --max-memory %zu (raw or uncompressed .nii files "
                    "are read by every rank by offset instead)", s->path,
                    (unsigned long long)whole, parts, (unsigned long long)own,
                    (unsigned long long)buf, (unsigned long long)(whole + own + buf),
                    s->max_bytes);
}

int sc_mpi_part_scatter(sc_context *ctx, const sc_volume *vol, const sc_mpi_frame_volume *fv,
                        int nparts, void (*box)(void *arg, int r, sc_mpi_box *b), void *arg,
                        const int perm[3], const sc_mpi_part_names *nm, void *own,
                        size_t own_bytes, int tag)
{
    const int rank = sc_mpi_rank();
    const size_t es = sc_dtype_size((sc_dtype)fv->h.type);
    const int64_t *dim = fv->h.dim;
    void *buf = NULL;
    size_t cap = 0;
    sc_mpi_box b;
    int rc = SC_OK;

    /* rank 0's buffer for the largest part, agreed before any send so that
     * running out of memory ends the frame on every rank */
    if (rank == 0) {
        for (int r = 1; r < nparts; r++) {
            box(arg, r, &b);
            size_t n = (size_t)sc_mpi_box_voxels(&b) * es;
            if (n > cap)
                cap = n;
        }
        rc = whole_fits(ctx, vol, (uint64_t)(dim[0] * dim[1] * dim[2]) * es, own_bytes, cap,
                        nm->parts);
        if (!rc && cap && !(buf = sc_malloc(cap)))
            rc = sc_error(ctx, SC_ENOMEM, "out of memory (%zu bytes) cutting the ranks' %s",
                          cap, nm->cut);
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;
    if (rank == 0) {
        /* cut and send each rank's part, one rank at a time */
        for (int r = 0; r < nparts; r++) {
            box(arg, r, &b);
            pack_box(vol, &b, perm, r == 0 ? own : buf);
            if (r != 0)
                sc_mpi_send(buf, (int)sc_mpi_box_voxels(&b), es, r, tag);
        }
        free(buf);
    } else if (rank < nparts) {
        sc_mpi_recv(own, (int)(own_bytes / es), es, 0, tag);
    }
    return SC_OK;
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
