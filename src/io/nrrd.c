/* NRRD reader (.nrrd, .nhdr with detached data) on top of teem's nrrd.
 *
 * The header is read first (nrrdIoStateSkipData) so that the dims, type and
 * memory limit are checked before anything is allocated.  Raw and gzip
 * data are then read here straight into the sc_volume from the data file
 * teem left open; other encodings are read by teem in a second pass, and
 * the buffer teem allocated is handed over to the sc_volume instead of
 * being copied (which would double the peak memory of a large volume).
 */
#include "io/io_internal.h"
#include <shearcast/io.h>

#include <teem/biff.h>
#include <teem/nrrd.h>

#include <ctype.h>
#include <errno.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

/* The first line of biff's (multi-line, nested) message, which names the
 * innermost problem last: keep the last non-empty line, trimmed. */
static void biff_line(char *out, size_t size)
{
    char *err = biffGetDone(NRRD);
    const char *best = "";
    size_t best_len = 0;
    if (err) {
        char *p = err;
        while (*p) {
            char *e = strchr(p, '\n');
            size_t len = e ? (size_t)(e - p) : strlen(p);
            /* biff indents nested messages with "[nrrd] " prefixes */
            while (len && (*p == ' ' || *p == '\t')) {
                p++;
                len--;
            }
            while (len && (p[len - 1] == ' ' || p[len - 1] == '\r'))
                len--;
            if (len) {
                best = p;
                best_len = len;
            }
            if (!e)
                break;
            p = e + 1;
        }
    }
    /* Drop teem's "[nrrd] _functionName: " prefix: users need the reason,
     * not teem's internals. */
    if (best_len > 1 && best[0] == '[') {
        const char *close = memchr(best, ']', best_len);
        if (close) {
            const char *q = close + 1;
            while (q < best + best_len && *q == ' ')
                q++;
            const char *id = q;
            while (q < best + best_len &&
                   (isalnum((unsigned char)*q) || *q == '_'))
                q++;
            if (q > id && q + 1 < best + best_len && q[0] == ':' &&
                q[1] == ' ')
                q += 2;
            else
                q = id;
            best_len -= (size_t)(q - best);
            best = q;
        }
    }
    if (best_len >= size)
        best_len = size - 1;
    memcpy(out, best, best_len);
    out[best_len] = '\0';
    for (char *q = out; *q; q++)
        if (*q == '\t')
            *q = ' ';
    free(err);
}

static int map_type(int t, sc_dtype *out)
{
    switch (t) {
    case nrrdTypeUChar: *out = SC_U8; return 1;
    case nrrdTypeChar: *out = SC_I8; return 1;
    case nrrdTypeUShort: *out = SC_U16; return 1;
    case nrrdTypeShort: *out = SC_I16; return 1;
    case nrrdTypeInt: *out = SC_I32; return 1;
    case nrrdTypeFloat: *out = SC_F32; return 1;
    case nrrdTypeDouble: *out = SC_F64; return 1;
    default: return 0;
    }
}

/* Loads the header only (skip_data; the data file is then kept open and
 * positioned at the data, in *nio_out) or everything; on failure records
 * teem's reason.  *out is a new Nrrd (NULL on failure). */
static int teem_load(sc_context *ctx, const char *path, int skip_data,
                     Nrrd **out, NrrdIoState **nio_out)
{
    NrrdIoState *nio = nrrdIoStateNew();
    Nrrd *n = nrrdNew();
    char why[512];
    int bad;

    *out = NULL;
    if (nio_out)
        *nio_out = NULL;
    if (!nio || !n) {
        if (nio)
            nrrdIoStateNix(nio);
        nrrdNix(n);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
    }
    nrrdIoStateSet(nio, nrrdIoStateSkipData, skip_data ? 1 : 0);
    nrrdIoStateSet(nio, nrrdIoStateKeepNrrdDataFileOpen, skip_data ? 1 : 0);
    bad = nrrdLoad(n, path, nio);
    if (bad) {
        nrrdIoStateNix(nio);
        biff_line(why, sizeof why);
        nrrdNuke(n);
        return sc_error(ctx, SC_EFORMAT, "%s: %s%s", path,
                        skip_data ? "bad NRRD header: "
                                  : "cannot read NRRD data: ",
                        why[0] ? why : "teem gave no reason");
    }
    if (nio_out)
        *nio_out = nio;
    else
        nrrdIoStateNix(nio);
    *out = n;
    return SC_OK;
}

static int host_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b ? airEndianLittle : airEndianBig;
}

#define IN_CHUNK ((size_t)1 << 16)

/* Inflates gzip (or zlib) data from f, concatenated members included,
 * discarding the first `skip` bytes, into dst[0..need).  Returns the bytes
 * stored; *err is 1 when zlib rejected the stream, 2 when out of memory. */
static size_t inflate_into(FILE *f, unsigned char *dst, size_t need,
                           long skip, int *err)
{
    unsigned char *in, sink[4096];
    z_stream z;
    size_t done = 0;

    *err = 0;
    memset(&z, 0, sizeof z);
    in = malloc(IN_CHUNK);
    if (!in) {
        *err = 2;
        return 0;
    }
    if (inflateInit2(&z, 15 + 32) != Z_OK) {
        free(in);
        *err = 2;
        return 0;
    }
    while (done < need) {
        uInt before;
        int zr;
        if (z.avail_in == 0) {
            size_t got = fread(in, 1, IN_CHUNK, f);
            if (got == 0)
                break;   /* end of file before all the data */
            z.next_in = in;
            z.avail_in = (uInt)got;
        }
        if (skip > 0) {
            z.next_out = sink;
            z.avail_out = (uInt)((size_t)skip < sizeof sink ? (size_t)skip
                                                            : sizeof sink);
        } else {
            z.next_out = dst + done;
            z.avail_out = (uInt)(need - done < (1u << 30) ? need - done
                                                          : (1u << 30));
        }
        before = z.avail_out;
        zr = inflate(&z, Z_NO_FLUSH);
        if (skip > 0)
            skip -= (long)(before - z.avail_out);
        else
            done += before - z.avail_out;
        if (zr == Z_STREAM_END) {
            /* another gzip member may follow */
            if (done < need && inflateReset(&z) != Z_OK) {
                *err = 1;
                break;
            }
            continue;
        }
        if (zr == Z_BUF_ERROR && z.avail_in == 0)
            continue;   /* needs more input */
        if (zr != Z_OK) {
            *err = 1;
            break;
        }
    }
    inflateEnd(&z);
    free(in);
    return done;
}

/* Reads the data of a raw or gzip NRRD from the data file teem left open
 * and positioned (line and, for raw, byte skips done).  teem's own gzip
 * reader leaks its zlib state when the data is short, so these two common
 * encodings are read here. */
static int read_data(sc_context *ctx, const char *path, NrrdIoState *nio,
                     FILE *f, sc_volume *vol)
{
    size_t bytes = sc_volume_bytes(vol), got;
    size_t esize = sc_dtype_size(vol->type);
    int corrupt = 0;

    if (nio->encoding == nrrdEncodingRaw) {
        got = fread(vol->data, 1, bytes, f);
        if (got != bytes)
            return sc_error(ctx, SC_EFORMAT,
                            "%s: cannot read NRRD data: %zu of %zu bytes of "
                            "raw data: truncated", path, got, bytes);
    } else {
        got = inflate_into(f, vol->data, bytes, nio->byteSkip, &corrupt);
        if (corrupt == 2)
            return sc_error(ctx, SC_ENOMEM, "%s: out of memory for zlib",
                            path);
        if (got != bytes)
            return sc_error(ctx, SC_EFORMAT,
                            "%s: cannot read NRRD data: %zu of %zu bytes of "
                            "gzip data%s", path, got, bytes,
                            corrupt ? ": corrupt gzip stream"
                                    : ": truncated");
    }
    if (esize > 1 && nio->endian != airEndianUnknown &&
        nio->endian != host_endian())
        sc_swap_bytes(vol->data, (size_t)sc_volume_voxels(vol), esize);
    return SC_OK;
}

/* Axis letter of the dominant component of a space direction, in the
 * NIfTI-style "RAS" code (the letter the index increases towards). */
static char dir_letter(int space, const double v[3])
{
    static const char *pos[] = {"RAS", "LAS", "LPS"};
    static const char *neg[] = {"LPI", "RPI", "RAI"};
    int s, c = 0;
    switch (space) {
    case nrrdSpaceRightAnteriorSuperior: s = 0; break;
    case nrrdSpaceLeftAnteriorSuperior: s = 1; break;
    case nrrdSpaceLeftPosteriorSuperior: s = 2; break;
    default: return 0;
    }
    for (int k = 1; k < 3; k++)
        if (fabs(v[k]) > fabs(v[c]))
            c = k;
    if (v[c] == 0.0)
        return 0;
    return v[c] > 0 ? pos[s][c] : neg[s][c];
}

int sc_load_nrrd(sc_context *ctx, const char *path,
                 const sc_load_options *opts, sc_volume **out)
{
    Nrrd *n = NULL;
    NrrdIoState *nio = NULL;
    FILE *data_file = NULL;
    sc_volume *vol = NULL;
    unsigned ax[3];
    int64_t dim[3];
    sc_dtype type;
    size_t max_bytes;
    char magic[5] = {0};
    FILE *f;
    struct stat st;
    int rc;

    *out = NULL;
    max_bytes = opts && opts->max_bytes ? opts->max_bytes
                                        : sc_default_max_bytes();
    /* teem reports progress on stderr when this is set; keep it quiet. */
    nrrdStateVerboseIO = 0;

    /* teem's nrrdLoad also reads PNG, VTK and plain-text tables; a file
     * named .nrrd/.nhdr must really be NRRD, so check the magic here (and
     * give a proper I/O error for a missing file). */
    f = fopen(path, "rb");
    if (!f)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        strerror(errno));
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        return sc_error(ctx, SC_EIO, "%s: cannot read: is a directory", path);
    }
    if (fread(magic, 1, 4, f) != 4 || memcmp(magic, "NRRD", 4) != 0) {
        fclose(f);
        return sc_error(ctx, SC_EFORMAT,
                        "%s: does not start with \"NRRD\": not a NRRD file",
                        path);
    }
    fclose(f);

    if ((rc = teem_load(ctx, path, 1, &n, &nio)) != SC_OK)
        return rc;
    /* With keepNrrdDataFileOpen teem hands the (single) data file over,
     * positioned at the data; it is ours to close. */
    data_file = nio->dataFile;
    nio->dataFile = NULL;

    if (!map_type(n->type, &type)) {
        rc = sc_error(ctx, SC_EUNSUPPORTED,
                      "%s: type %s is not supported (expected uchar, char, "
                      "ushort, short, int, float or double)", path,
                      airEnumStr(nrrdType, n->type));
        goto fail;
    }
    /* Which axes are x, y, z: 3-D as is; 2-D gets nz = 1; 4-D only with a
     * leading (component) or trailing axis of size 1. */
    if (n->dim == 3) {
        ax[0] = 0; ax[1] = 1; ax[2] = 2;
    } else if (n->dim == 2) {
        ax[0] = 0; ax[1] = 1; ax[2] = 99;
    } else if (n->dim == 4 && n->axis[0].size == 1) {
        ax[0] = 1; ax[1] = 2; ax[2] = 3;
    } else if (n->dim == 4 && n->axis[3].size == 1) {
        ax[0] = 0; ax[1] = 1; ax[2] = 2;
    } else if (n->dim == 4) {
        rc = sc_error(ctx, SC_EUNSUPPORTED,
                      "%s: dimension 4 with sizes %zu %zu %zu %zu: only a "
                      "leading or trailing axis of size 1 is supported",
                      path, n->axis[0].size, n->axis[1].size,
                      n->axis[2].size, n->axis[3].size);
        goto fail;
    } else {
        rc = sc_error(ctx, SC_EUNSUPPORTED,
                      "%s: dimension %u is not supported (expected 2, 3, or "
                      "4 with one axis of size 1)", path, n->dim);
        goto fail;
    }
    for (int a = 0; a < 3; a++) {
        size_t s = ax[a] == 99 ? 1 : n->axis[ax[a]].size;
        if (s < 1 || s > SC_MAX_DIM) {
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: sizes[%u]=%zu, expected 1..%d", path, ax[a],
                          s, SC_MAX_DIM);
            goto fail;
        }
        dim[a] = (int64_t)s;
    }
    /* The memory limit, before teem allocates the data. */
    if ((rc = sc_volume_create(ctx, dim, type, max_bytes, &vol)) != SC_OK) {
        sc_error_prefix(ctx, path);
        goto fail;
    }
    for (int a = 0; a < 3; a++) {
        double sp = NAN, vec[NRRD_SPACE_DIM_MAX];
        int status;
        if (ax[a] == 99)
            continue;
        status = nrrdSpacingCalculate(n, ax[a], &sp, vec);
        switch (status) {
        case nrrdSpacingStatusNone:
            sp = 1.0;   /* no spacing given */
            break;
        case nrrdSpacingStatusScalarNoSpace:
        case nrrdSpacingStatusScalarWithSpace:
            /* NaN is the format's own "unknown": treated like absent. */
            if (isnan(sp))
                sp = 1.0;
            break;
        case nrrdSpacingStatusDirection:
            break;
        default:
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: axis %u: spacing and space directions are "
                          "inconsistent", path, ax[a]);
            goto fail;
        }
        if (!isfinite(sp)) {
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: axis %u: spacing %g, expected a finite value",
                          path, ax[a], sp);
            goto fail;
        }
        sp = fabs(sp);
        vol->spacing[a] = sp > 0.0 ? sp : 1.0;
    }
    if (n->spaceDim == 3 && ax[2] != 99) {
        char o[4] = {0};
        for (int a = 0; a < 3; a++) {
            double v[3];
            for (int k = 0; k < 3; k++)
                v[k] = n->axis[ax[a]].spaceDirection[k];
            if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]) ||
                !(o[a] = dir_letter(n->space, v))) {
                o[0] = '\0';
                break;
            }
        }
        memcpy(vol->orientation, o, sizeof o);
    }
    nrrdNuke(n);
    n = NULL;

    if (data_file &&
        (nio->encoding == nrrdEncodingRaw ||
         (nio->encoding == nrrdEncodingGzip && nio->byteSkip >= 0 &&
          !nio->dataFSkip))) {
        rc = read_data(ctx, path, nio, data_file, vol);
        fclose(data_file);
        data_file = NULL;
        nrrdIoStateNix(nio);
        nio = NULL;
        if (rc != SC_OK)
            goto fail;
        goto done;
    }
    if (data_file) {
        fclose(data_file);
        data_file = NULL;
    }
    nrrdIoStateNix(nio);
    nio = NULL;

    /* Other encodings (ascii, hex, bzip2) and multiple data files: teem
     * reads them. */
    if ((rc = teem_load(ctx, path, 0, &n, NULL)) != SC_OK)
        goto fail;
    /* The file could have changed between the two reads. */
    if (!n->data || !map_type(n->type, &type) || type != vol->type ||
        nrrdElementNumber(n) != (size_t)sc_volume_voxels(vol) ||
        nrrdElementSize(n) != sc_dtype_size(vol->type)) {
        rc = sc_error(ctx, SC_EFORMAT, "%s: the data does not match the "
                      "header read before", path);
        goto fail;
    }
    /* Hand teem's buffer (malloc'ed by teem) to the volume; with data
     * NULL, nrrdNuke frees only teem's own fields. */
    free(vol->data);
    vol->data = n->data;
    n->data = NULL;
    nrrdNuke(n);
    n = NULL;

done:
    if ((rc = sc_volume_finish(ctx, vol, path, "nrrd")) != SC_OK)
        goto fail;
    *out = vol;
    return SC_OK;

fail:
    if (data_file)
        fclose(data_file);
    if (nio)
        nrrdIoStateNix(nio);
    if (n)
        nrrdNuke(n);
    sc_volume_destroy(&vol);
    return rc;
}
