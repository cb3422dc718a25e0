/* NIfTI-1 and NIfTI-2 reader (.nii, .nii.gz) on top of niftilib's nifti2_io.
 *
 * niftilib rejects bad headers with a NULL and nothing else (and would print
 * the reason itself), so the header is first read and checked here, field by
 * field, to give one precise message; only then is niftilib asked for the
 * image (header only) and finally for the one 3-D volume that is rendered,
 * read straight into the sc_volume's buffer.
 */
#include "io/io_internal.h"
#include <shearcast/io.h>
#include <shearcast/view.h>

#include <nifti2_io.h>

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* Fields of either header version, in native byte order and wide types. */
typedef struct hdr {
    int version;           /* 1 or 2 */
    int swapped;           /* file byte order is not the host's */
    int64_t dim[8];
    int datatype;
    double pixdim[8];
    double vox_offset;
    double scl_slope, scl_inter;
} hdr;

static int check_readable(sc_context *ctx, const char *path)
{
    struct stat st;
    FILE *f;
    if (stat(path, &st) != 0)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        strerror(errno));
    if (S_ISDIR(st.st_mode))
        return sc_error(ctx, SC_EIO, "%s: cannot read: is a directory", path);
    f = fopen(path, "rb");
    if (!f)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        strerror(errno));
    fclose(f);
    return SC_OK;
}

/* niftilib takes .nii/.nii.gz in lower or upper case only, and complains
 * on stderr about anything else; refuse those names here instead. */
static int check_extension(sc_context *ctx, const char *path)
{
    static const char *ok[] = {".nii", ".nii.gz", ".NII", ".NII.GZ"};
    size_t n = strlen(path);
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        size_t m = strlen(ok[i]);
        if (n > m && strcmp(path + n - m, ok[i]) == 0)
            return SC_OK;
    }
    return sc_error(ctx, SC_EUNSUPPORTED,
                    "%s: a NIfTI file name must end in .nii or .nii.gz (all "
                    "lower or all upper case; niftilib refuses mixed case)",
                    path);
}

/* gzip magic 1f 8b at the start. */
static int is_gzip(const char *path)
{
    unsigned char m[2] = {0, 0};
    FILE *f = fopen(path, "rb");
    size_t got;
    if (!f)
        return 0;
    got = fread(m, 1, 2, f);
    fclose(f);
    return got == 2 && m[0] == 0x1f && m[1] == 0x8b;
}

static uint32_t bswap32(uint32_t v)
{
    return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) |
           (v << 24);
}

/* Reads and byte-swaps the raw header (compressed or not). */
static int read_header(sc_context *ctx, const char *path, hdr *h)
{
    union {
        unsigned char b[sizeof(nifti_2_header)];
        nifti_1_header h1;
        nifti_2_header h2;
    } u;
    size_t got;
    int32_t szh;
    int swapped;
    znzFile zf;

    memset(&u, 0, sizeof u);
    /* zlib reads uncompressed files transparently, so compression is
     * detected by content, not by the (case-varying) extension. */
    zf = znzopen(path, "rb", 1);
    if (znz_isnull(zf))
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        errno ? strerror(errno) : "unknown error");
    got = znzread(u.b, 1, sizeof u.b, zf);
    znzclose(zf);
    /* znzread passes gzread's -1 (corrupt gzip data) on as a huge size_t. */
    if (got > sizeof u.b)
        return sc_error(ctx, SC_EFORMAT,
                        "%s: cannot read the header (corrupt gzip data?)",
                        path);

    if (got < sizeof(nifti_1_header))
        return sc_error(ctx, SC_EFORMAT,
                        "%s: %zu bytes, too short for a NIfTI header (%zu "
                        "bytes)", path, got, sizeof(nifti_1_header));
    memcpy(&szh, u.b, 4);
    if (szh == 348) {
        h->version = 1; swapped = 0;
    } else if ((int32_t)bswap32((uint32_t)szh) == 348) {
        h->version = 1; swapped = 1;
    } else if (szh == 540) {
        h->version = 2; swapped = 0;
    } else if ((int32_t)bswap32((uint32_t)szh) == 540) {
        h->version = 2; swapped = 1;
    } else {
        return sc_error(ctx, SC_EFORMAT,
                        "%s: sizeof_hdr=%ld, expected 348 (NIfTI-1) or 540 "
                        "(NIfTI-2): not a NIfTI file", path, (long)szh);
    }

    h->swapped = swapped;
    if (h->version == 2 && got < sizeof(nifti_2_header))
        return sc_error(ctx, SC_EFORMAT,
                        "%s: %zu bytes, too short for a NIfTI-2 header (%zu "
                        "bytes)", path, got, sizeof(nifti_2_header));
    if (h->version == 1) {
        nifti_1_header *p = &u.h1;
        if (swapped)
            swap_nifti_header(p, 1);
        /* Only single-file NIfTI ("n+1"); "ni1" needs a separate .img and
         * no magic at all means ANALYZE 7.5, which .nii files are not. */
        if (memcmp(p->magic, "n+1", 4) != 0)
            return sc_error(ctx, SC_EFORMAT,
                            "%s: magic is not \"n+1\": not a single-file "
                            "NIfTI-1 image", path);
        for (int a = 0; a < 8; a++) {
            h->dim[a] = p->dim[a];
            h->pixdim[a] = p->pixdim[a];
        }
        h->datatype = p->datatype;
        h->vox_offset = p->vox_offset;
        h->scl_slope = p->scl_slope;
        h->scl_inter = p->scl_inter;
    } else {
        nifti_2_header *p = &u.h2;
        if (swapped)
            swap_nifti_header(p, 2);
        if (memcmp(p->magic, "n+2", 4) != 0)
            return sc_error(ctx, SC_EFORMAT,
                            "%s: magic is not \"n+2\": not a single-file "
                            "NIfTI-2 image", path);
        for (int a = 0; a < 8; a++) {
            h->dim[a] = p->dim[a];
            h->pixdim[a] = p->pixdim[a];
        }
        h->datatype = p->datatype;
        h->vox_offset = (double)p->vox_offset;
        h->scl_slope = p->scl_slope;
        h->scl_inter = p->scl_inter;
    }
    return SC_OK;
}

static int map_datatype(int dt, sc_dtype *out)
{
    switch (dt) {
    case NIFTI_TYPE_UINT8: *out = SC_U8; return 1;
    case NIFTI_TYPE_INT8: *out = SC_I8; return 1;
    case NIFTI_TYPE_UINT16: *out = SC_U16; return 1;
    case NIFTI_TYPE_INT16: *out = SC_I16; return 1;
    case NIFTI_TYPE_INT32: *out = SC_I32; return 1;
    case NIFTI_TYPE_FLOAT32: *out = SC_F32; return 1;
    case NIFTI_TYPE_FLOAT64: *out = SC_F64; return 1;
    default: return 0;
    }
}

/* Orientation letter of the direction an index axis increases towards
 * (the nibabel/ITK "RAS" convention: +i pointing right gives 'R'). */
static char orient_letter(int code)
{
    switch (code) {
    case NIFTI_L2R: return 'R';
    case NIFTI_R2L: return 'L';
    case NIFTI_P2A: return 'A';
    case NIFTI_A2P: return 'P';
    case NIFTI_I2S: return 'S';
    case NIFTI_S2I: return 'I';
    default: return 0;
    }
}

/* The orientation code and the voxel-to-patient transform (NIfTI's
 * sform when sform_code > 0, else its qform when qform_code > 0 — niftilib
 * has made qto_xyz from the quaternion, qfac and offsets; both map to RAS
 * millimetres as sc_volume's to_patient does). */
static void set_orientation(const nifti_image *nim, sc_volume *vol)
{
    char *out = vol->orientation;
    const nifti_dmat44 *m = NULL;
    int c[3] = {0, 0, 0};
    out[0] = '\0';
    if (nim->sform_code > 0)
        m = &nim->sto_xyz;
    else if (nim->qform_code > 0)
        m = &nim->qto_xyz;
    if (!m)
        return;
    /* both given: how far apart (info says so when they disagree) */
    vol->form_gap = 0.0;
    for (int r = 0; nim->sform_code > 0 && nim->qform_code > 0 && r < 3; r++)
        for (int k = 0; k < 4; k++) {
            double d = fabs(nim->sto_xyz.m[r][k] - nim->qto_xyz.m[r][k]);
            if (!(d <= vol->form_gap))   /* NaN too: they disagree */
                vol->form_gap = isnan(d) ? INFINITY : d;
        }
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 4; k++)
            if (!isfinite(m->m[r][k]))
                return;
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 4; k++)
            vol->to_patient[4 * r + k] = m->m[r][k];
    vol->has_patient = 1;
    /* the voxels' size is the transform's (pixdim can disagree with an
     * sform): the lengths of its columns, as ITK and 3D Slicer take it */
    {
        double A[9];
        for (int r = 0; r < 3; r++)
            for (int k = 0; k < 3; k++)
                A[3 * r + k] = m->m[r][k];
        for (int a = 0; a < 3; a++) {
            double len = sc_axis_length(A, a);
            if (len > 0.0 && isfinite(len))
                vol->spacing[a] = len;
        }
    }
    snprintf(vol->patient_from, sizeof vol->patient_from, "%s",
             m == &nim->sto_xyz ? "sform" : "qform");
    nifti_dmat44_to_orientation(*m, &c[0], &c[1], &c[2]);
    for (int a = 0; a < 3; a++) {
        char l = orient_letter(c[a]);
        if (!l) {
            out[0] = '\0';
            return;
        }
        out[a] = l;
    }
    out[3] = '\0';
}

/* Reads volume `index` (bytes of vol each) of the image data into vol. */
static int read_volume(sc_context *ctx, const char *path,
                       const nifti_image *nim, int swapped, int index,
                       sc_volume *vol)
{
    size_t bytes = sc_volume_bytes(vol), done = 0;
    int64_t start = nim->iname_offset + (int64_t)index * (int64_t)bytes;
    unsigned char *dst = vol->data;
    znzFile zf = znzopen(nim->iname, "rb", 1);   /* see read_header */

    if (znz_isnull(zf))
        return sc_error(ctx, SC_EIO, "%s: cannot open the image data: %s",
                        path, errno ? strerror(errno) : "unknown error");
    if (znzseek(zf, (znz_off_t)start, SEEK_SET) < 0) {
        znzclose(zf);
        return sc_error(ctx, SC_EFORMAT, "%s: cannot seek to the voxel data "
                        "of volume %d at offset %lld: truncated file", path,
                        index, (long long)start);
    }
    /* In chunks, so that one gzread never gets more than INT_MAX. */
    while (done < bytes) {
        size_t want = bytes - done > ((size_t)1 << 30) ? (size_t)1 << 30
                                                       : bytes - done;
        size_t got = znzread(dst + done, 1, want, zf);
        if (got == 0 || got > want)   /* > : gzread's -1 cast to size_t */
            break;
        done += got;
    }
    znzclose(zf);
    if (done != bytes)
        return sc_error(ctx, SC_EFORMAT,
                        "%s: volume %d has %zu of %zu bytes of voxel data: "
                        "truncated or corrupt file", path, index, done,
                        bytes);
    if (swapped)
        sc_swap_bytes(vol->data, (size_t)sc_volume_voxels(vol),
                  sc_dtype_size(vol->type));
    return SC_OK;
}

/* Checks everything about the header that decides what is read. */
static int check_header(sc_context *ctx, const char *path, const hdr *h,
                        int volume_index, sc_dtype *type, int64_t *nvol)
{
    int64_t ndim = h->dim[0];
    int64_t total = 1;
    int esize;

    if (ndim < 1 || ndim > 7)
        return sc_error(ctx, SC_EFORMAT, "%s: dim[0]=%lld, expected 1..7",
                        path, (long long)ndim);
    for (int a = 1; a <= ndim; a++) {
        if (a <= 3 && (h->dim[a] < 1 || h->dim[a] > SC_MAX_DIM))
            return sc_error(ctx, SC_EFORMAT, "%s: dim[%d]=%lld, expected "
                            "1..%d", path, a, (long long)h->dim[a],
                            SC_MAX_DIM);
        if (h->dim[a] < 1)
            return sc_error(ctx, SC_EFORMAT, "%s: dim[%d]=%lld, expected "
                            ">= 1", path, a, (long long)h->dim[a]);
    }
    if (!map_datatype(h->datatype, type))
        return sc_error(ctx, SC_EUNSUPPORTED,
                        "%s: datatype %d (%s) is not supported (expected "
                        "uint8, int8, uint16, int16, int32, float32 or "
                        "float64)", path, h->datatype,
                        nifti_datatype_string(h->datatype));
    esize = (int)sc_dtype_size(*type);
    /* The whole file's byte count must be representable: offsets into it
     * are int64_t here and in niftilib. */
    for (int a = 1; a <= ndim; a++) {
        if (total > INT64_MAX / h->dim[a])
            goto overflow;
        total *= h->dim[a];
    }
    if (total > INT64_MAX / esize)
        goto overflow;
    for (int a = 5; a <= ndim; a++)
        if (h->dim[a] > 1)
            return sc_error(ctx, SC_EUNSUPPORTED,
                            "%s: dim[%d]=%lld: data with more than 4 "
                            "dimensions is not supported", path, a,
                            (long long)h->dim[a]);
    *nvol = ndim >= 4 ? h->dim[4] : 1;
    if (volume_index < 0 || volume_index >= *nvol)
        return sc_error(ctx, SC_EINVAL,
                        "%s: --volume %d is out of range: the file has %lld "
                        "volume%s (0..%lld)", path, volume_index,
                        (long long)*nvol, *nvol == 1 ? "" : "s",
                        (long long)(*nvol - 1));

    for (int a = 1; a <= 3; a++)
        if (a <= ndim && !isfinite(h->pixdim[a]))
            return sc_error(ctx, SC_EFORMAT,
                            "%s: pixdim[%d]=%g, expected a finite spacing",
                            path, a, h->pixdim[a]);
    {
        /* single-file NIfTI: the data cannot start inside the header */
        double lo = h->version == 1 ? 348.0 : 540.0;
        if (!isfinite(h->vox_offset) || h->vox_offset < lo ||
            h->vox_offset > 9.0e18)
            return sc_error(ctx, SC_EFORMAT, "%s: vox_offset=%g, expected a "
                            "byte offset >= %g", path, h->vox_offset, lo);
    }
    /* Contract: scaling applies when scl_slope is neither 0 nor NaN. */
    if (h->scl_slope != 0.0 && !isnan(h->scl_slope)) {
        if (isinf(h->scl_slope))
            return sc_error(ctx, SC_EFORMAT,
                            "%s: scl_slope=%g, expected a finite value", path,
                            h->scl_slope);
        if (!isfinite(h->scl_inter))
            return sc_error(ctx, SC_EFORMAT,
                            "%s: scl_inter=%g, expected a finite value (with "
                            "scl_slope=%g)", path, h->scl_inter,
                            h->scl_slope);
    }
    return SC_OK;

overflow:
    {
        char buf[256];
        size_t len = 0;
        for (int a = 1; a <= ndim && len < sizeof buf; a++)
            len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%lld",
                                    a > 1 ? "x" : "", (long long)h->dim[a]);
        return sc_error(ctx, SC_EFORMAT,
                        "%s: dims %s: the data size overflows 64 bits", path,
                        buf);
    }
}

/* Everything sc_load_nifti checks before it reads a voxel: the name, the
 * header fields, and (after sc_volume_create, in sc_load_nifti) niftilib's
 * reading of the header and, for uncompressed files, the file size.  Split
 * so that sc_nifti_probe makes the same checks with the same messages. */
static int check_file(sc_context *ctx, const char *path,
                      const sc_load_options *opts, hdr *h, sc_dtype *type,
                      int64_t *nvol, int64_t dims[3])
{
    int rc;
    /* niftilib prints its own diagnostics at the default level 1; the
     * library must stay silent, so quiet it before any niftilib call. */
    nifti_set_debug_level(0);
    if ((rc = check_extension(ctx, path)) != SC_OK)
        return rc;
    if ((rc = check_readable(ctx, path)) != SC_OK)
        return rc;
    memset(h, 0, sizeof *h);
    if ((rc = read_header(ctx, path, h)) != SC_OK)
        return rc;
    if ((rc = check_header(ctx, path, h, opts->volume_index, type,
                           nvol)) != SC_OK)
        return rc;
    for (int a = 0; a < 3; a++)
        dims[a] = a + 1 <= h->dim[0] ? h->dim[a + 1] : 1;
    return SC_OK;
}

static int open_image(sc_context *ctx, const char *path, const hdr *h,
                      sc_dtype type, const int64_t dims[3], int64_t nvol,
                      nifti_image **out, int *gz)
{
    const size_t bytes = (size_t)(dims[0] * dims[1] * dims[2]) *
                         sc_dtype_size(type);
    nifti_image *nim = nifti_image_read(path, 0);
    *out = NULL;
    if (!nim)
        return sc_error(ctx, SC_EFORMAT,
                        "%s: niftilib rejected the header (inconsistent "
                        "NIfTI fields)", path);
    if (nim->nbyper != (int)sc_dtype_size(type) || nim->nx != dims[0] ||
        nim->ny != dims[1] || nim->nz != dims[2]) {
        int rc = sc_error(ctx, SC_EFORMAT,
                          "%s: niftilib reads the header differently (dims "
                          "%lldx%lldx%lld, %d bytes per voxel)", path,
                          (long long)nim->nx, (long long)nim->ny,
                          (long long)nim->nz, nim->nbyper);
        nifti_image_free(nim);
        return rc;
    }
    /* Uncompressed: the file must hold all the data the header promises
     * (gzip'ed files are only known to be short when reading fails). */
    *gz = is_gzip(nim->iname);
    if (!*gz) {
        int64_t have = nifti_get_filesize(nim->iname);
        /* bytes * nvol <= the whole data size, checked in check_header;
         * vox_offset <= 9e18, in check_header */
        int64_t data_bytes = (int64_t)bytes * nvol;
        int64_t off = (int64_t)h->vox_offset;
        int64_t need = off > INT64_MAX - data_bytes ? INT64_MAX : off + data_bytes;
        int rc = SC_OK;
        if (off >= have)
            rc = sc_error(ctx, SC_EFORMAT, "%s: vox_offset=%.17g lies past the "
                          "end of the file (%lld bytes)", path, h->vox_offset,
                          (long long)have);
        else if (have < need)
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: file has %lld bytes, expected %lld (header "
                          "at offset %lld + %lld bytes of voxel data): "
                          "truncated", path, (long long)have,
                          (long long)need, (long long)off,
                          (long long)data_bytes);
        if (rc) {
            nifti_image_free(nim);
            return rc;
        }
    }
    /* niftilib keeps a NIfTI-1 offset in an int: one past 2 GiB wraps, and
     * it would read the data from elsewhere in the file. */
    if ((double)nim->iname_offset != floor(h->vox_offset)) {
        int rc = sc_error(ctx, SC_EFORMAT, "%s: vox_offset=%.17g: niftilib "
                          "reads the data at offset %lld instead", path,
                          h->vox_offset, (long long)nim->iname_offset);
        nifti_image_free(nim);
        return rc;
    }
    *out = nim;
    return SC_OK;
}

/* Spacing, scaling, orientation and format from the header. */
static void fill_header(const hdr *h, const nifti_image *nim, sc_volume *vol)
{
    for (int a = 0; a < 3; a++) {
        double s = a + 1 <= h->dim[0] ? fabs(h->pixdim[a + 1]) : 1.0;
        /* Contract: absolute value, 1 when 0 (or absent). */
        vol->spacing[a] = (s > 0.0 && isfinite(s)) ? s : 1.0;
    }
    if (h->scl_slope != 0.0 && !isnan(h->scl_slope)) {
        vol->slope = h->scl_slope;
        vol->inter = h->scl_inter;
    } else {
        vol->slope = 1.0;
        vol->inter = 0.0;
    }
    set_orientation(nim, vol);
    snprintf(vol->format, sizeof vol->format, "nifti%d", h->version);
}

int sc_nifti_probe(sc_context *ctx, const char *path,
                   const sc_load_options *opts, sc_volume *vol,
                   sc_nifti_layout *lay)
{
    sc_load_options def = {0};
    hdr h;
    sc_dtype type = SC_U8;
    int64_t nvol = 1, dims[3];
    nifti_image *nim = NULL;
    int rc, gz = 0;

    memset(vol, 0, sizeof *vol);
    memset(lay, 0, sizeof *lay);
    if (!opts)
        opts = &def;
    if ((rc = check_file(ctx, path, opts, &h, &type, &nvol, dims)) != SC_OK)
        return rc;
    if ((rc = open_image(ctx, path, &h, type, dims, nvol, &nim, &gz)) != SC_OK)
        return rc;
    memcpy(vol->dim, dims, sizeof vol->dim);
    vol->type = type;
    fill_header(&h, nim, vol);
    lay->gzip = gz;
    lay->swapped = h.swapped;
    lay->offset = nim->iname_offset +
                  (int64_t)opts->volume_index *
                      (int64_t)(dims[0] * dims[1] * dims[2] *
                                (int64_t)sc_dtype_size(type));
    nifti_image_free(nim);
    return SC_OK;
}

int sc_load_nifti(sc_context *ctx, const char *path,
                  const sc_load_options *opts, sc_volume **out)
{
    sc_load_options def = {0};
    hdr h;
    sc_dtype type = SC_U8;
    int64_t nvol = 1, dims[3];
    nifti_image *nim = NULL;
    sc_volume *vol = NULL;
    size_t max_bytes;
    int rc, gz = 0;

    *out = NULL;
    if (!opts)
        opts = &def;
    max_bytes = opts->max_bytes ? opts->max_bytes : sc_default_max_bytes();
    if ((rc = check_file(ctx, path, opts, &h, &type, &nvol, dims)) != SC_OK)
        return rc;
    /* Allocating first also checks the memory limit before any voxel is
     * read. */
    if ((rc = sc_volume_create(ctx, dims, type, max_bytes, &vol)) != SC_OK)
        return sc_error_prefix(ctx, path);
    if ((rc = open_image(ctx, path, &h, type, dims, nvol, &nim, &gz)) != SC_OK)
        goto fail;

    /* Only the chosen volume, read here through znzlib rather than with
     * nifti_read_collapsed_image: that one prints on short reads whatever
     * the debug level, and frees a caller's buffer when it fails. */
    if ((rc = read_volume(ctx, path, nim, h.swapped, opts->volume_index,
                          vol)) != SC_OK)
        goto fail;
    fill_header(&h, nim, vol);
    nifti_image_free(nim);
    nim = NULL;

    if ((rc = sc_volume_finish(ctx, vol, path, NULL)) != SC_OK)
        goto fail;
    *out = vol;
    return SC_OK;

fail:
    if (nim)
        nifti_image_free(nim);
    sc_volume_destroy(&vol);
    return rc;
}
