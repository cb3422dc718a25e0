/* The distributed volume (src/engine/mpi_volume.h): what both MPI engines
 * load and how a rank gets its part of it.
 *
 *   - Raw files, uncompressed NIfTI and attached raw NRRD (rank 0 reads
 *     the header with sc_nifti_probe or sc_nrrd_probe and broadcasts it
 *     with the voxels' offset): every rank gets a header-only volume whose
 *     source says where the voxels are, and reads its own part by file
 *     offset straight into the layout the kernels read (sc_mpi_part_fetch);
 *     no rank holds more than its part (N = 1 too: one copy); the value
 *     range is an MPI_Allreduce of the parts' ranges.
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

/* Collective.  When path is a raw file (opts->raw, a spec that parses), an
 * uncompressed NIfTI file or an attached raw NRRD file, makes *out a
 * header-only volume read by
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
    } else if (path && (ends_with(path, ".nii") || ends_with(path, ".nii.gz") ||
                        ends_with(path, ".nrrd"))) {
        /* rank 0 reads the header (the serial reader's checks and
         * messages); the others get it with the voxels' offset */
        const int nrrd = ends_with(path, ".nrrd");
        struct {
            sc_mpi_header h;
            int64_t offset;
            int big, gz, whole;
        } m;
        memset(&m, 0, sizeof m);
        if (rank == 0) {
            sc_volume hv;
            int swapped = 0;
            if (nrrd) {
                sc_nrrd_layout lay;
                rc = sc_nrrd_probe(ctx, path, opts, &hv, &lay);
                m.whole = !lay.by_offset;
                m.offset = lay.offset;
                swapped = lay.swapped;
            } else {
                sc_nifti_layout lay;
                rc = sc_nifti_probe(ctx, path, opts, &hv, &lay);
                m.gz = lay.gzip;
                m.offset = lay.offset;
                swapped = lay.swapped;
            }
            if (!rc) {
                sc_mpi_header_of(&hv, &m.h);
                m.big = swapped ? !sc_host_is_big_endian() : sc_host_is_big_endian();
            }
        }
        if ((rc = sc_mpi_agree(ctx, rc)))
            return rc;
        sc_mpi_bcast(&m, sizeof m, 0);
        if (m.whole)
            return SC_OK;    /* a NRRD file not read by offset: rank 0 reads it */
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
    /* one rank under MPI too: it reads its one part by offset, so that it
     * holds one copy, not the file and its part */
    if (!sc_mpi_active())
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

/* The strides of box b's copy in the order perm (object axis perm[0]
 * fastest), per object axis, in elements. */
static void box_strides(const sc_mpi_box *b, const int perm[3], int64_t st[3])
{
    const int64_t n0 = b->hi[perm[0]] - b->lo[perm[0]], n1 = b->hi[perm[1]] - b->lo[perm[1]];
    st[perm[0]] = 1;
    st[perm[1]] = n0;
    st[perm[2]] = n0 * n1;
}

/* Puts n elements of es bytes from src (contiguous) to dst with a stride
 * of step elements. */
static void scatter_row(unsigned char *dst, int64_t step, const unsigned char *src, int64_t n,
                        size_t es)
{
#define SCATTER(T)                                                                \
    for (int64_t x = 0; x < n; x++, src += sizeof(T))                             \
        memcpy(dst + (size_t)(x * step) * sizeof(T), src, sizeof(T))
    switch (es) {
    case 1: SCATTER(uint8_t); break;
    case 2: SCATTER(uint16_t); break;
    case 4: SCATTER(uint32_t); break;
    default: SCATTER(uint64_t); break;
    }
#undef SCATTER
}

/* pread of want bytes at `at` (rows of `row` voxels from voxel vox on),
 * whole or an error naming the file, the byte and (at the end of the
 * file) this rank's first voxel it missed. */
static int read_at(sc_context *ctx, int fd, const struct sc_volume_source *src,
                   const int64_t dim[3], size_t es, off_t at, size_t want,
                   const int64_t vox[3], int64_t row, const char *part, unsigned char *to)
{
    size_t got = 0;
    while (got < want) {
        ssize_t r = pread(fd, to + got, want - got, at + (off_t)got);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            return sc_error(ctx, SC_EIO, "%s: read error at byte %lld: %s", src->path,
                            (long long)(at + (off_t)got), strerror(errno));
        if (r == 0)
            return sc_error(ctx, SC_EFORMAT, "%s: file ended at byte %lld, before "
                            "voxel (%lld,%lld,%lld) of this rank's %s "
                            "(truncated; expected %lld bytes)", src->path,
                            (long long)(at + (off_t)got),
                            (long long)(vox[0] + (int64_t)(got / es) % row),
                            (long long)(vox[1] + (int64_t)(got / es) / row), (long long)vox[2],
                            part,
                            (long long)(src->offset + dim[0] * dim[1] * dim[2] * (int64_t)es));
        got += (size_t)r;
    }
    return SC_OK;
}

static void swap_elements(unsigned char *p, size_t n, size_t es)
{
    for (size_t i = 0; i < n; i++, p += es)
        for (size_t a = 0, c = es - 1; a < c; a++, c--) {
            unsigned char t = p[a];
            p[a] = p[c];
            p[c] = t;
        }
}

/* The bounce buffer sc_mpi_part_fetch reads box b through (0: none, the
 * rows go straight into the part): object rows that lie one after the
 * other in the file (the box spans x) are read several at a time, up to
 * SC_MPI_BUFFER_BYTES; a part whose object x is not its fastest axis is
 * read a row (or those rows) at a time and scattered into place. */
static size_t read_buffer_bytes(const int64_t dim[3], size_t es, const sc_mpi_box *b,
                                const int perm[3], int64_t *rows)
{
    const int64_t bn0 = b->hi[0] - b->lo[0], bn1 = b->hi[1] - b->lo[1];
    const size_t row = (size_t)bn0 * es;
    const int contiguous = bn0 == dim[0];
    *rows = 1;
    if (contiguous) {
        int64_t r = (int64_t)(SC_MPI_BUFFER_BYTES / row);
        *rows = r < 1 ? 1 : r > bn1 ? bn1 : r;
    }
    /* the object order with whole rows: straight into the part */
    if (perm[0] == 0 && perm[1] == 1)
        return 0;
    return (size_t)*rows * row;
}

/* Box b read from the file straight into dst in the order perm: object
 * rows in file order, several at a time when they are contiguous in the
 * file, byte-swapped and scattered into place through a bounce buffer of
 * read_buffer_bytes (none for the object order). */
static int read_box(sc_context *ctx, const struct sc_volume_source *src, const int64_t dim[3],
                    size_t es, const sc_mpi_box *b, const int perm[3], const char *part,
                    void *dst)
{
    const int64_t bn[3] = {b->hi[0] - b->lo[0], b->hi[1] - b->lo[1], b->hi[2] - b->lo[2]};
    int64_t rows = 1, st[3];
    const size_t nbuf = read_buffer_bytes(dim, es, b, perm, &rows);
    const int swap = src->big != sc_host_is_big_endian() && es > 1;
    unsigned char *buf = NULL, *d = dst;
    int rc = SC_OK, fd;
    box_strides(b, perm, st);
    if (nbuf && !(buf = sc_malloc(nbuf)))
        return sc_error(ctx, SC_ENOMEM, "out of memory for a %zu-byte read buffer", nbuf);
    if ((fd = open(src->path, O_RDONLY)) < 0) {
        free(buf);
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", src->path, strerror(errno));
    }
    for (int64_t k = b->lo[2]; k < b->hi[2] && !rc; k++)
        for (int64_t j = b->lo[1]; j < b->hi[1] && !rc; j += rows) {
            const int64_t nr = b->hi[1] - j < rows ? b->hi[1] - j : rows;
            const int64_t vox[3] = {b->lo[0], j, k};
            const off_t at = (off_t)(src->offset +
                                     ((k * dim[1] + j) * dim[0] + b->lo[0]) * (int64_t)es);
            /* where voxel (lo0, j, k) goes in the part */
            unsigned char *to = d + (size_t)((j - b->lo[1]) * st[1] + (k - b->lo[2]) * st[2]) * es;
            const size_t want = (size_t)(nr * bn[0]) * es;
            if ((rc = read_at(ctx, fd, src, dim, es, at, want, vox, bn[0], part,
                                 buf ? buf : to)))
                break;
            if (swap)
                swap_elements(buf ? buf : to, (size_t)(nr * bn[0]), es);
            for (int64_t r = 0; buf && r < nr; r++)
                scatter_row(to + (size_t)(r * st[1]) * es, st[0],
                            buf + (size_t)(r * bn[0]) * es, bn[0], es);
        }
    close(fd);
    free(buf);
    return rc;
}

uint64_t sc_mpi_part_transient(const sc_volume *vol, const sc_mpi_frame_volume *fv,
                               const sc_mpi_box *b, const int perm[3])
{
    int64_t rows;
    if (!fv->raw || !vol || !vol->source)
        return 0;
    return read_buffer_bytes(fv->h.dim, sc_dtype_size((sc_dtype)fv->h.type), b, perm, &rows);
}

int sc_mpi_part_fetch(sc_context *ctx, const sc_volume *vol, const sc_mpi_frame_volume *fv,
                      const sc_mpi_box *b, const int perm[3], const sc_mpi_part_names *nm,
                      int from_file, void **dst, size_t *bytes)
{
    const size_t es = sc_dtype_size((sc_dtype)fv->h.type);
    const struct sc_volume_source *src = fv->raw ? vol->source : NULL;
    *dst = NULL;
    *bytes = (size_t)sc_mpi_box_voxels(b) * es;
    /* what this rank holds while it reads: the part and the read buffer */
    const uint64_t buf = from_file ? sc_mpi_part_transient(vol, fv, b, perm) : 0;
    if (src && src->max_bytes && *bytes + buf > src->max_bytes) {
        if (buf)
            return sc_error(ctx, SC_ELIMIT, "%s: this rank's %s %zu bytes and a read buffer "
                            "of %llu: %llu bytes, more than --max-memory %zu", src->path,
                            nm->takes, *bytes, (unsigned long long)buf,
                            (unsigned long long)(*bytes + buf), src->max_bytes);
        return sc_error(ctx, SC_ELIMIT, "%s: this rank's %s %zu bytes, more than --max-memory "
                        "%zu", src->path, nm->takes, *bytes, src->max_bytes);
    }
    if (*bytes / es > (size_t)INT32_MAX)
        return sc_error(ctx, SC_EINVAL, "a %s of %zu voxels is too large for one MPI "
                        "message: use more ranks", nm->unit, *bytes / es);
    if (!(*dst = sc_malloc(*bytes)))
        return sc_error(ctx, SC_ENOMEM, "out of memory for this rank's %zu bytes of volume "
                        "%s", *bytes, nm->part);
    if (!src || !from_file)
        return SC_OK;
    return read_box(ctx, src, fv->h.dim, es, b, perm, nm->part, *dst);
}

int64_t sc_mpi_scatter_slab(const sc_mpi_box *b, const int perm[3], size_t es, int64_t *plane,
                            int64_t *planes)
{
    const int64_t n2 = b->hi[perm[2]] - b->lo[perm[2]];
    *plane = (b->hi[perm[0]] - b->lo[perm[0]]) * (b->hi[perm[1]] - b->lo[perm[1]]);
    int64_t k = (int64_t)(SC_MPI_BUFFER_BYTES / ((size_t)*plane * es));
    *planes = k < 1 ? 1 : k > n2 ? n2 : k;
    return *planes;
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

    /* rank 0's send buffer, for the largest message (a slab of a part,
     * sc_mpi_scatter_slab), agreed before any send so that running out of
     * memory ends the frame on every rank */
    if (rank == 0) {
        for (int r = 1; r < nparts; r++) {
            int64_t planes, plane;
            box(arg, r, &b);
            size_t n = (size_t)(sc_mpi_scatter_slab(&b, perm, es, &plane, &planes) * plane) * es;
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
    const int a2 = perm[2];
    if (rank == 0) {
        /* cut and send each rank's part, one rank at a time, a slab of
         * planes of its slowest axis a message */
        for (int r = 0; r < nparts; r++) {
            int64_t planes, plane;
            box(arg, r, &b);
            if (r == 0) {
                pack_box(vol, &b, perm, own);
                continue;
            }
            sc_mpi_scatter_slab(&b, perm, es, &plane, &planes);
            sc_mpi_box s = b;
            for (int64_t z = b.lo[a2]; z < b.hi[a2]; z += planes) {
                s.lo[a2] = z;
                s.hi[a2] = z + planes < b.hi[a2] ? z + planes : b.hi[a2];
                pack_box(vol, &s, perm, buf);
                sc_mpi_send(buf, (int)sc_mpi_box_voxels(&s), es, r, tag);
            }
        }
        free(buf);
    } else if (rank < nparts) {
        int64_t planes, plane;
        box(arg, rank, &b);
        sc_mpi_scatter_slab(&b, perm, es, &plane, &planes);
        for (int64_t z = b.lo[a2]; z < b.hi[a2]; z += planes) {
            const int64_t nz = z + planes < b.hi[a2] ? planes : b.hi[a2] - z;
            sc_mpi_recv((unsigned char *)own + (size_t)((z - b.lo[a2]) * plane) * es,
                        (int)(nz * plane), es, 0, tag);
        }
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
