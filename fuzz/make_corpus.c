/* Writes the fuzz targets' seed corpora: small valid inputs of every kind
 * each target reads (fuzz/README.md), made with the writers of the
 * libraries the readers use (niftilib, teem), by hand at the offsets of
 * the specifications, and from the real files Debian ships when they are
 * there (ch2.nii.gz of mricron-data, brainsmall.den of libvolpack1-dev),
 * cut down to a few KiB.
 *
 *   sc_fuzz_corpus OUTDIR [SOURCE_DIR]
 *
 * makes OUTDIR/TARGET/NAME for every target; SOURCE_DIR (the source tree)
 * adds tests/data's colour maps.  Generated, never committed: the build
 * runs it into the build folder. */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <dirent.h>
#include <unistd.h>
#include <zlib.h>
#include <nifti2_io.h>
#include <teem/nrrd.h>
#include <shearcast/shearcast.h>
#include "fuzz.h"

#define CH2 "/usr/share/mricron/templates/ch2.nii.gz"
#define BRAIN_DEN "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den"

static const char *outdir;
static int nfiles;

static void die(const char *fmt, ...)
{
    va_list ap;
    fputs("make_corpus: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(1);
}

static void mkdir_p(const char *path)
{
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s", path);
    for (char *p = tmp + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            mkdir(tmp, 0755);
            *p = '/';
        }
    if (mkdir(tmp, 0755) != 0 && errno != EEXIST)
        die("%s: %s", tmp, strerror(errno));
}

static const char *target_dir(const char *target)
{
    static char p[4096];
    snprintf(p, sizeof p, "%s/%s", outdir, target);
    mkdir_p(p);
    return p;
}

/* Writes OUTDIR/TARGET/NAME. */
static void seed(const char *target, const char *name, const void *data, size_t n)
{
    char p[8192];
    FILE *f;
    snprintf(p, sizeof p, "%s/%s", target_dir(target), name);
    f = fopen(p, "wb");
    if (!f || (n && fwrite(data, 1, n, f) != n) || fclose(f) != 0)
        die("%s: cannot write: %s", p, strerror(errno));
    nfiles++;
}

static void seed_text(const char *target, const char *name, const char *text)
{
    seed(target, name, text, strlen(text));
}

static unsigned char *read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    unsigned char *b = NULL;
    size_t len = 0, cap = 0, got;
    if (!f)
        return NULL;
    do {
        if (len == cap && !(b = realloc(b, cap = cap ? 2 * cap : 65536)))
            die("out of memory");
        got = fread(b + len, 1, cap - len, f);
        len += got;
    } while (got);
    fclose(f);
    *n = len;
    return b;
}

/* ---- voxel data ----------------------------------------------------------- */

static const sc_dtype types[] = {SC_U8, SC_I8, SC_U16, SC_I16, SC_I32, SC_F32, SC_F64};
#define NTYPES ((int)(sizeof types / sizeof types[0]))

/* n elements of type t, a smooth blob with a few awkward values, in the
 * file's byte order (swap: the other one).  malloc'ed. */
static void *make_data(sc_dtype t, size_t n, int swap)
{
    size_t es = sc_dtype_size(t);
    unsigned char *b = malloc(n * es + 1);
    for (size_t i = 0; i < n; i++) {
        double v = 50.0 + 40.0 * sin((double)i * 0.7);
        unsigned char *p = b + i * es;
        switch (t) {
        case SC_U8: { uint8_t x = (uint8_t)v; memcpy(p, &x, 1); break; }
        case SC_I8: { int8_t x = (int8_t)(v - 60); memcpy(p, &x, 1); break; }
        case SC_U16: { uint16_t x = (uint16_t)(v * 100); memcpy(p, &x, 2); break; }
        case SC_I16: { int16_t x = (int16_t)(v * 10 - 300); memcpy(p, &x, 2); break; }
        case SC_I32: { int32_t x = (int32_t)(v * 1000 - 20000); memcpy(p, &x, 4); break; }
        case SC_F32: { float x = (float)(v / 7.0); memcpy(p, &x, 4); break; }
        default: { double x = v / 3.0; memcpy(p, &x, 8); break; }
        }
        if (swap)
            for (size_t a = 0, c = es - 1; a < c; a++, c--) {
                unsigned char s = p[a];
                p[a] = p[c];
                p[c] = s;
            }
    }
    return b;
}

/* ---- NIfTI ------------------------------------------------------------------ */

static int nifti_code(sc_dtype t)
{
    static const int codes[] = {DT_UINT8, DT_INT8, DT_UINT16, DT_INT16,
                                DT_INT32, DT_FLOAT32, DT_FLOAT64};
    return codes[t];
}

static void put(unsigned char *b, size_t off, const void *v, size_t n, int swap)
{
    const unsigned char *s = v;
    for (size_t i = 0; i < n; i++)
        b[off + i] = s[swap ? n - 1 - i : i];
}
static void put_i16(unsigned char *b, size_t off, int v, int sw) { int16_t x = (int16_t)v; put(b, off, &x, 2, sw); }
static void put_i32(unsigned char *b, size_t off, int32_t v, int sw) { put(b, off, &v, 4, sw); }
static void put_i64(unsigned char *b, size_t off, int64_t v, int sw) { put(b, off, &v, 8, sw); }
static void put_f32(unsigned char *b, size_t off, double v, int sw) { float x = (float)v; put(b, off, &x, 4, sw); }
static void put_f64(unsigned char *b, size_t off, double v, int sw) { put(b, off, &v, 8, sw); }

typedef struct nii {
    int version, swap, nt, sform, qform, ext;
    sc_dtype type;
    int dim[3];
    double pixdim[3], slope, inter;
} nii;

/* A single-file NIfTI (header at the specifications' offsets, the
 * 4-byte extension flag, an optional extension, the voxels). */
static unsigned char *make_nifti_data(const nii *s, const void *vox, size_t *outn);

static unsigned char *make_nifti(const nii *s, size_t *outn)
{
    return make_nifti_data(s, NULL, outn);
}

/* The same with the given voxels (NULL: make_data's). */
static unsigned char *make_nifti_data(const nii *s, const void *vox, size_t *outn)
{
    size_t hs = s->version == 1 ? 348 : 540, off, nvox, es = sc_dtype_size(s->type);
    int sw = s->swap, nd = s->nt > 1 ? 4 : 3;
    unsigned char *b, *data;
    off = hs + 4 + (s->ext ? 32 : 0);
    nvox = (size_t)s->dim[0] * (size_t)s->dim[1] * (size_t)s->dim[2] * (size_t)(s->nt > 1 ? s->nt : 1);
    b = calloc(1, off + nvox * es);
    if (s->version == 1) {
        put_i32(b, 0, 348, sw);
        put_i16(b, 40, nd, sw);
        for (int a = 0; a < 3; a++)
            put_i16(b, 42 + 2 * (size_t)a, s->dim[a], sw);
        put_i16(b, 48, s->nt > 1 ? s->nt : 1, sw);
        for (int a = 5; a < 8; a++)
            put_i16(b, 40 + 2 * (size_t)a, 1, sw);
        put_i16(b, 70, nifti_code(s->type), sw);
        put_i16(b, 72, (int)(8 * es), sw);
        put_f32(b, 76, s->sform == 2 ? -1.0 : 1.0, sw);   /* qfac */
        for (int a = 0; a < 3; a++)
            put_f32(b, 80 + 4 * (size_t)a, s->pixdim[a], sw);
        put_f32(b, 108, (double)off, sw);
        put_f32(b, 112, s->slope, sw);
        put_f32(b, 116, s->inter, sw);
        b[123] = 10;   /* xyzt_units: mm, s */
        memcpy(b + 148, "fuzz seed", 9);
        if (s->qform) {
            put_i16(b, 252, 1, sw);
            put_f32(b, 256, 0.0, sw);   /* quatern_b */
            put_f32(b, 260, 0.0, sw);
            put_f32(b, 264, 1.0, sw);
        }
        if (s->sform) {
            double sg = s->sform == 2 ? -1.0 : 1.0;
            put_i16(b, 254, 2, sw);
            put_f32(b, 280, sg * s->pixdim[0], sw);
            put_f32(b, 296 + 4, sg * s->pixdim[1], sw);
            put_f32(b, 312 + 8, s->pixdim[2], sw);
            put_f32(b, 292, -10.0, sw);
        }
        memcpy(b + 344, "n+1", 4);
    } else {
        put_i32(b, 0, 540, sw);
        memcpy(b + 4, "n+2\0\r\n\032\n", 8);
        put_i16(b, 12, nifti_code(s->type), sw);
        put_i16(b, 14, (int)(8 * es), sw);
        put_i64(b, 16, nd, sw);
        for (int a = 0; a < 3; a++)
            put_i64(b, 24 + 8 * (size_t)a, s->dim[a], sw);
        put_i64(b, 48, s->nt > 1 ? s->nt : 1, sw);
        for (int a = 5; a < 8; a++)
            put_i64(b, 16 + 8 * (size_t)a, 1, sw);
        put_f64(b, 104, 1.0, sw);
        for (int a = 0; a < 3; a++)
            put_f64(b, 112 + 8 * (size_t)a, s->pixdim[a], sw);
        put_i64(b, 168, (int64_t)off, sw);
        put_f64(b, 176, s->slope, sw);
        put_f64(b, 184, s->inter, sw);
        memcpy(b + 240, "fuzz seed", 9);
        if (s->qform) {
            put_i32(b, 344, 1, sw);
            put_f64(b, 352 + 16, 1.0, sw);   /* quatern_d */
        }
        if (s->sform) {
            double sg = s->sform == 2 ? -1.0 : 1.0;
            put_i32(b, 348, 2, sw);
            put_f64(b, 400, sg * s->pixdim[0], sw);
            put_f64(b, 432 + 8, sg * s->pixdim[1], sw);
            put_f64(b, 464 + 16, s->pixdim[2], sw);
        }
        put_i32(b, 500, 10, sw);
    }
    if (s->ext) {
        b[hs] = 1;   /* extension flag, then esize 32, ecode 6 (comment) */
        put_i32(b, hs + 4, 32, sw);
        put_i32(b, hs + 8, 6, sw);
        memcpy(b + hs + 12, "a fuzz seed's extension", 23);
    }
    if (vox) {
        memcpy(b + off, vox, nvox * es);
    } else {
        data = make_data(s->type, nvox, sw);
        memcpy(b + off, data, nvox * es);
        free(data);
    }
    *outn = off + nvox * es;
    return b;
}

static void nifti_seeds(void)
{
    char name[128];
    int k = 0;
    for (int v = 1; v <= 2; v++)
        for (int ti = 0; ti < NTYPES; ti++) {
            nii s = {0};
            size_t n;
            unsigned char *b, *gz;
            size_t gn;
            s.version = v;
            s.type = types[ti];
            s.dim[0] = 4 + ti % 3;
            s.dim[1] = 3 + ti % 2;
            s.dim[2] = 2 + ti % 4;
            s.pixdim[0] = 1.0;
            s.pixdim[1] = ti == 3 ? -0.5 : 2.0;
            s.pixdim[2] = ti == 4 ? 0.0 : 1.5;
            s.swap = ti % 2;
            s.nt = ti == 2 || ti == 5 ? 2 : 1;
            s.sform = ti % 3;
            s.qform = ti % 2 == 0;
            s.ext = ti == 6;
            s.slope = ti == 1 || ti == 5 ? 0.5 : 0.0;
            s.inter = ti == 1 ? -3.0 : 0.0;
            b = make_nifti(&s, &n);
            snprintf(name, sizeof name, "n%d-%s%s%s.nii", v, sc_dtype_name(s.type),
                     s.swap ? "-swapped" : "", s.nt > 1 ? "-4d" : "");
            seed("nifti", name, b, n);
            /* nifti_gz: the uncompressed file (the target compresses it),
             * and a few real .nii.gz streams */
            seed("nifti_gz", name, b, n);
            if (k++ % 3 == 0) {
                gz = fuzz_gzip(b, n, &gn);
                strcat(name, ".gz");
                seed("nifti_gz", name, gz, gn);
                free(gz);
            }
            free(b);
        }
}

/* The real brain, every 9th voxel (20x24x20), written by niftilib as
 * NIfTI-1 and NIfTI-2, plain and compressed; also as raw and NRRD seeds. */
static unsigned char *ch2_small(int64_t dim[3], double sp[3])
{
    nifti_image *nim;
    unsigned char *out;
    const int step = 9;
    nifti_set_debug_level(0);
    nim = nifti_image_read(CH2, 1);
    if (!nim || nim->datatype != DT_UINT8 || nim->ndim < 3) {
        if (nim)
            nifti_image_free(nim);
        return NULL;
    }
    for (int a = 0; a < 3; a++) {
        dim[a] = (nim->dim[a + 1] + step - 1) / step;
        sp[a] = nim->pixdim[a + 1] * step;
    }
    out = malloc((size_t)(dim[0] * dim[1] * dim[2]));
    for (int64_t k = 0; k < dim[2]; k++)
        for (int64_t j = 0; j < dim[1]; j++)
            for (int64_t i = 0; i < dim[0]; i++)
                out[(k * dim[1] + j) * dim[0] + i] =
                    ((unsigned char *)nim->data)[((k * step) * nim->dim[2] + j * step) *
                                                     nim->dim[1] + i * step];
    nifti_image_free(nim);
    return out;
}

static void ch2_nifti_seeds(const unsigned char *vox, const int64_t dim[3], const double sp[3])
{
    char tmpd[] = "/tmp/sc-corpus-XXXXXX", prefix[256], path[300];
    nifti_image *nim;
    int64_t dims[8] = {3, dim[0], dim[1], dim[2], 1, 1, 1, 1};
    if (!mkdtemp(tmpd))
        die("mkdtemp: %s", strerror(errno));
    nim = nifti_make_new_nim(dims, DT_UINT8, 0);
    if (!nim)
        die("nifti_make_new_nim failed");
    for (int a = 0; a < 3; a++)
        nim->pixdim[a + 1] = sp[a];
    nim->dx = sp[0];
    nim->dy = sp[1];
    nim->dz = sp[2];
    nim->qform_code = 1;
    nim->sform_code = 2;
    nim->quatern_d = 1.0;
    nim->qfac = -1.0;
    nim->qto_xyz = nifti_quatern_to_dmat44(0, 0, 1, 0, 0, 0, sp[0], sp[1], sp[2], -1.0);
    nim->sto_xyz = nim->qto_xyz;
    nim->sto_xyz.m[0][3] = -90;
    nim->sto_xyz.m[1][3] = -126;
    nim->sto_xyz.m[2][3] = -72;
    nim->xyz_units = NIFTI_UNITS_MM;
    snprintf(nim->descrip, sizeof nim->descrip, "ch2, every 9th voxel");
    nim->data = malloc(nim->nvox);
    memcpy(nim->data, vox, nim->nvox);
    /* niftilib (3.0.1) writes NIfTI-2 only as a header/image pair: the
     * NIfTI-2 version comes from make_nifti below */
    for (int v = 1; v <= 1; v++)
        for (int gz = 0; gz <= 1; gz++) {
            unsigned char *b;
            size_t n;
            snprintf(prefix, sizeof prefix, "%s/ch2-n%d", tmpd, v);
            nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;
            if (nifti_set_filenames(nim, prefix, 0, 1))
                die("nifti_set_filenames failed");
            free(nim->fname);
            free(nim->iname);
            snprintf(path, sizeof path, "%s%s", prefix, gz ? ".nii.gz" : ".nii");
            nim->fname = strdup(path);
            nim->iname = strdup(path);
            nifti_image_write(nim);
            if (!(b = read_file(path, &n)))
                die("%s: niftilib wrote nothing", path);
            snprintf(prefix, sizeof prefix, "ch2-small-n%d.nii%s", v, gz ? ".gz" : "");
            seed(gz ? "nifti_gz" : "nifti", prefix, b, n);
            if (!gz) {
                snprintf(prefix, sizeof prefix, "ch2-small-n%d.nii", v);
                seed("nifti_gz", prefix, b, n);
            }
            free(b);
            unlink(path);
        }
    nifti_image_free(nim);
    rmdir(tmpd);
    {
        nii s = {0};
        unsigned char *b, *gz;
        size_t n, gn;
        s.version = 2;
        s.type = SC_U8;
        s.sform = 2;
        s.qform = 1;
        for (int a = 0; a < 3; a++) {
            s.dim[a] = (int)dim[a];
            s.pixdim[a] = sp[a];
        }
        b = make_nifti_data(&s, vox, &n);
        seed("nifti", "ch2-small-n2.nii", b, n);
        seed("nifti_gz", "ch2-small-n2.nii", b, n);
        gz = fuzz_gzip(b, n, &gn);
        seed("nifti_gz", "ch2-small-n2.nii.gz", gz, gn);
        free(gz);
        free(b);
    }
}

/* ---- NRRD ------------------------------------------------------------------- */

static const char *nrrd_type(sc_dtype t)
{
    static const char *n[] = {"uchar", "signed char", "ushort", "short", "int", "float", "double"};
    return n[t];
}

/* header + data (+ the detached target's NUL separator when nul is set) */
static void nrrd_seed(const char *target, const char *name, const char *hdr,
                      const void *data, size_t n, int nul)
{
    size_t hl = strlen(hdr);
    unsigned char *b = malloc(hl + 1 + n);
    memcpy(b, hdr, hl);
    if (nul)
        b[hl] = '\0';
    memcpy(b + hl + (nul ? 1 : 0), data, n);
    seed(target, name, b, hl + (nul ? 1 : 0) + n);
    free(b);
}

static size_t ascii_data(char *out, size_t cap, sc_dtype t, size_t n, int hex, const void *data)
{
    size_t used = 0, es = sc_dtype_size(t);
    const unsigned char *b = data;
    for (size_t i = 0; i < n && used + 64 < cap; i++) {
        if (hex) {
            for (size_t k = 0; k < es; k++)
                used += (size_t)snprintf(out + used, cap - used, "%02x", b[i * es + k]);
            if (i % 16 == 15)
                out[used++] = '\n';
            continue;
        }
        switch (t) {
        case SC_U8: used += (size_t)snprintf(out + used, cap - used, "%u", b[i]); break;
        case SC_I8: used += (size_t)snprintf(out + used, cap - used, "%d", (int)(int8_t)b[i]); break;
        case SC_U16: { uint16_t x; memcpy(&x, b + 2 * i, 2); used += (size_t)snprintf(out + used, cap - used, "%u", x); break; }
        case SC_I16: { int16_t x; memcpy(&x, b + 2 * i, 2); used += (size_t)snprintf(out + used, cap - used, "%d", x); break; }
        case SC_I32: { int32_t x; memcpy(&x, b + 4 * i, 4); used += (size_t)snprintf(out + used, cap - used, "%d", x); break; }
        case SC_F32: { float x; memcpy(&x, b + 4 * i, 4); used += (size_t)snprintf(out + used, cap - used, "%.9g", (double)x); break; }
        default: { double x; memcpy(&x, b + 8 * i, 8); used += (size_t)snprintf(out + used, cap - used, "%.17g", x); break; }
        }
        out[used++] = i % 8 == 7 ? '\n' : ' ';
    }
    out[used] = '\0';
    return used;
}

static void nrrd_seeds(void)
{
    static const char *extra[] = {
        "spacings: 0.5 2 nan\n",
        "space: right-anterior-superior\nspace directions: (1,0,0) (0,2,0) (0,0,0.5)\n"
        "space origin: (-10,-20,5)\nkinds: domain domain domain\n",
        "space: left-posterior-superior\nspace directions: (-1,0,0) (0,-1.5,0) (0,0,3)\n"
        "measurement frame: (1,0,0) (0,1,0) (0,0,1)\n",
        "content: fuzz\n# a comment\nkey:=value\nmin: 0\nmax: 255\nold min: -1\n",
        "axis mins: 0 0 0\naxis maxs: 3 2 1\ncenters: cell cell node\nunits: \"mm\" \"mm\" \"mm\"\n",
        "thicknesses: nan nan 2\nlabels: \"x\" \"y\" \"z\"\nsample units: HU\n",
    };
    char hdr[2048], name[128];
    static char text[65536];
    for (int ti = 0; ti < NTYPES; ti++)
        for (int mode = 0; mode < 6; mode++) {
            /* 0 raw little, 1 raw big, 2 gzip, 3 ascii, 4 hex, 5 bzip2 */
            sc_dtype t = types[ti];
            int big = mode == 1, dim = ti == 3 ? 2 : ti == 5 ? 4 : 3;
            size_t es = sc_dtype_size(t), n = 24;
            void *data = make_data(t, n, big && es > 1);
            const void *body = data;
            size_t bn = n * es;
            unsigned char *gz = NULL;
            const char *enc = mode <= 1 ? "raw" : mode == 2 ? "gzip" : mode == 3 ? "ascii"
                            : mode == 4 ? "hex" : "bzip2";
            if (mode == 5 && (ti % 3 || !nrrdEncodingBzip2->available()))
                goto next;
            snprintf(hdr, sizeof hdr, "NRRD%04d\ntype: %s\ndimension: %d\nsizes: %s\n"
                     "endian: %s\nencoding: %s\n%s\n",
                     ti % 2 ? 4 : 5, nrrd_type(t), dim,
                     dim == 2 ? "6 4" : dim == 4 ? "1 4 3 2" : "4 3 2",
                     big ? "big" : "little", enc,
                     dim == 3 ? extra[(ti + mode) % 6] : "");
            if (mode == 2) {
                gz = fuzz_gzip(data, bn, &bn);
                body = gz;
            } else if (mode == 3 || mode == 4) {
                bn = ascii_data(text, sizeof text, t, n, mode == 4, data);
                body = text;
            } else if (mode == 5) {
                /* teem writes it: bzip2 needs libbz2's own framing */
                Nrrd *nr = nrrdNew();
                NrrdIoState *nio = nrrdIoStateNew();
                char path[] = "/tmp/sc-corpus-bz2-XXXXXX";
                int fd = mkstemp(path);
                size_t fn;
                unsigned char *fb;
                if (fd < 0)
                    die("mkstemp: %s", strerror(errno));
                close(fd);
                nrrdWrap_va(nr, data, ti == 0 ? nrrdTypeUChar : nrrdTypeShort, 3,
                            (size_t)4, (size_t)3, (size_t)2);
                nio->encoding = nrrdEncodingBzip2;
                if (nrrdSave(path, nr, nio))
                    die("teem: bzip2: %s", biffGetDone(NRRD));
                fb = read_file(path, &fn);
                unlink(path);
                snprintf(name, sizeof name, "teem-bzip2-%s.nrrd", sc_dtype_name(t));
                seed("nrrd", name, fb, fn);
                free(fb);
                nrrdNix(nr);
                nrrdIoStateNix(nio);
                goto next;
            }
            snprintf(name, sizeof name, "%s-%s-%dd.nrrd", enc, sc_dtype_name(t), dim);
            if (big)
                snprintf(name, sizeof name, "raw-big-%s-%dd.nrrd", sc_dtype_name(t), dim);
            nrrd_seed("nrrd", name, hdr, body, bn, 0);
            /* detached: the same header naming d.raw, NUL, the data */
            {
                char dh[2100];
                size_t hl = strlen(hdr);
                memcpy(dh, hdr, hl - 1);   /* without the blank line */
                snprintf(dh + hl - 1, sizeof dh - (hl - 1), "data file: %sd.raw\n%s",
                         ti == 4 ? "./" : "", ti == 6 && mode == 0 ? "byte skip: -1\n" : "");
                snprintf(name, sizeof name, "%s-%s-%dd%s.nhdr", enc, sc_dtype_name(t), dim,
                         big ? "-big" : "");
                nrrd_seed("nhdr", name, dh, body, bn, 1);
            }
        next:
            free(gz);
            free(data);
        }
    /* detached specials: line skip + byte skip, a LIST, a missing file, no NUL */
    {
        unsigned char d[64];
        for (int i = 0; i < 64; i++)
            d[i] = (unsigned char)(i * 3);
        unsigned char sk[12 + 2 + 32];
        memcpy(sk, "header line\n\001\002", 14);
        memcpy(sk + 14, d, 32);
        nrrd_seed("nhdr", "skips.nhdr", "NRRD0005\ntype: uchar\ndimension: 3\nsizes: 4 4 2\n"
                  "encoding: raw\nline skip: 1\nbyte skip: 2\ndata file: d.raw\n",
                  sk, sizeof sk, 1);
        nrrd_seed("nhdr", "list.nhdr", "NRRD0005\ntype: uchar\ndimension: 3\nsizes: 4 4 2\n"
                  "encoding: raw\ndata file: LIST\nd.raw\n", d, 32, 1);
        nrrd_seed("nhdr", "format.nhdr", "NRRD0005\ntype: uchar\ndimension: 3\nsizes: 4 4 2\n"
                  "encoding: raw\ndata file: d%d.raw 0 1 1 2\n", d, 32, 1);
        seed_text("nhdr", "missing.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 2\n"
                  "encoding: raw\ndata file: d.raw\n");
        nrrd_seed("nrrd", "line-skip.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n"
                  "encoding: raw\nline skip: 0\nbyte skip: 0\n\n", d, 8, 0);
    }
}

static void ch2_other_seeds(const unsigned char *vox, const int64_t dim[3], const double sp[3])
{
    char hdr[512];
    size_t n = (size_t)(dim[0] * dim[1] * dim[2]), gn, hl;
    unsigned char *gz = fuzz_gzip(vox, n, &gn), *b;
    snprintf(hdr, sizeof hdr, "NRRD0004\n# ch2, every 9th voxel\ntype: uint8\ndimension: 3\n"
             "space: left-posterior-superior\nsizes: %lld %lld %lld\n"
             "space directions: (%g,0,0) (0,%g,0) (0,0,%g)\nkinds: domain domain domain\n"
             "endian: little\nencoding: gzip\nspace origin: (90,126,-72)\n\n",
             (long long)dim[0], (long long)dim[1], (long long)dim[2], -sp[0], -sp[1], sp[2]);
    nrrd_seed("nrrd", "ch2-small.nrrd", hdr, gz, gn, 0);
    free(gz);
    snprintf(hdr, sizeof hdr, "%lldx%lldx%lld:uint8\n", (long long)dim[0], (long long)dim[1],
             (long long)dim[2]);
    hl = strlen(hdr);
    b = malloc(hl + n);
    memcpy(b, hdr, hl);
    memcpy(b + hl, vox, n);
    seed("raw", "ch2-small.raw", b, hl + n);
    free(b);
}

/* ---- .den and raw ----------------------------------------------------------- */

static size_t make_den(unsigned char *b, int big, int nx, int ny, int nz)
{
    int16_t sh[29];
    uint32_t len = (uint32_t)(nx * ny * nz);
    memset(sh, 0, sizeof sh);
    sh[0] = 1;
    for (int a = 0; a < 3; a++) {
        int l = a == 0 ? nx : a == 1 ? ny : nz;
        sh[4 + a] = sh[13 + a] = sh[22 + a] = (int16_t)(l - 1);
        sh[7 + a] = sh[16 + a] = sh[25 + a] = (int16_t)l;
    }
    for (int i = 0; i < 29; i++) {
        uint16_t u = (uint16_t)sh[i];
        b[2 * i + (big ? 1 : 0)] = (unsigned char)(u & 0xff);
        b[2 * i + (big ? 0 : 1)] = (unsigned char)(u >> 8);
    }
    for (int k = 0; k < 4; k++)
        b[58 + (big ? 3 - k : k)] = (unsigned char)((len >> (8 * k)) & 0xff);
    return 62;
}

static void den_seeds(void)
{
    unsigned char b[62 + 512];
    size_t n;
    unsigned char *brain;
    for (int big = 0; big <= 1; big++) {
        make_den(b, big, 8, 8, 8);
        for (int i = 0; i < 512; i++)
            b[62 + i] = (unsigned char)(i * 5);
        seed("den", big ? "synthetic-big.den" : "synthetic-little.den", b, sizeof b);
    }
    make_den(b, 0, 1, 1, 1);
    b[62] = 7;
    seed("den", "one-voxel.den", b, 63);
    /* VolPack's brain: its own header with the map cut to 16x16x8 of the
     * middle (the file's byte order and extra fields kept) */
    if ((brain = read_file(BRAIN_DEN, &n)) && n > 62) {
        int be = brain[0] == 0 && brain[1] == 1;
        int d[3];
        unsigned char *out = malloc(62 + 16 * 16 * 8);
        for (int a = 0; a < 3; a++) {
            const unsigned char *p = brain + 2 * (25 + a);
            d[a] = be ? p[0] << 8 | p[1] : p[1] << 8 | p[0];
        }
        memcpy(out, brain, 62);
        for (int a = 0; a < 3; a++) {
            int l = a == 2 ? 8 : 16;
            unsigned char *p = out + 2 * (25 + a);
            p[be ? 0 : 1] = (unsigned char)(l >> 8);
            p[be ? 1 : 0] = (unsigned char)(l & 0xff);
        }
        for (int k = 0; k < 4; k++)
            out[58 + (be ? 3 - k : k)] = (unsigned char)(((16 * 16 * 8) >> (8 * k)) & 0xff);
        for (int z = 0; z < 8; z++)
            for (int y = 0; y < 16; y++)
                for (int x = 0; x < 16; x++) {
                    size_t src = 62 + ((size_t)(d[2] / 2 - 4 + z) * (size_t)d[1] +
                                       (size_t)(d[1] / 2 - 8 + y)) * (size_t)d[0] +
                                 (size_t)(d[0] / 2 - 8 + x);
                    out[62 + (z * 16 + y) * 16 + x] = src < n ? brain[src] : 0;
                }
        seed("den", "brainsmall-crop.den", out, 62 + 16 * 16 * 8);
        free(out);
    }
    free(brain);
}

static void raw_seeds(void)
{
    static const char *ends[] = {"", ":le", ":be", ":little", ":big"};
    char spec[128], name[128];
    for (int ti = 0; ti < NTYPES; ti++) {
        sc_dtype t = types[ti];
        int off = ti % 3 == 2 ? 16 : 0;
        size_t es = sc_dtype_size(t), n = 4 * 3 * 2, hl;
        void *data = make_data(t, n, ti % 2);
        unsigned char *b;
        if (off)
            snprintf(spec, sizeof spec, "4x3X2:%s%s %d\n", sc_dtype_name(t), ends[ti % 5], off);
        else
            snprintf(spec, sizeof spec, "4x3x2:%s%s\n", sc_dtype_name(t), ends[ti % 5]);
        hl = strlen(spec);
        b = calloc(1, hl + (size_t)off + n * es);
        memcpy(b, spec, hl);
        memcpy(b + hl + off, data, n * es);
        snprintf(name, sizeof name, "%s.raw", sc_dtype_name(t));
        seed("raw", name, b, hl + (size_t)off + n * es);
        free(b);
        free(data);
    }
    seed_text("raw", "short-names.raw", "2x2x1:u16:be\n\001\002\003\004\005\006\007\010");
    seed_text("raw", "one.raw", "1x1x1:i8\n\377");
}

/* ---- colour maps ------------------------------------------------------------ */

static void colormap_seeds(const char *src)
{
    char name[128];
    char *all = NULL;
    size_t alln = 0;
    for (const char *const *p = sc_colormap_presets(); *p; p++) {
        char *text = NULL;
        if (sc_colormap_preset_paraview(NULL, *p, &text))
            continue;
        snprintf(name, sizeof name, "preset-%s.json", *p);
        seed_text("colormap", name, text);
        /* every preset in one array, selected by name after a NUL */
        all = realloc(all, alln + strlen(text) + 4);
        all[alln] = alln == 0 ? '[' : ',';
        alln++;
        memcpy(all + alln, text, strlen(text));
        alln += strlen(text);
        free(text);
    }
    if (all) {
        const char *pick = sc_colormap_presets()[1] ? sc_colormap_presets()[1] : "grey";
        all = realloc(all, alln + strlen(pick) + 3);
        all[alln++] = ']';
        all[alln++] = '\0';
        memcpy(all + alln, pick, strlen(pick));
        seed("colormap", "all-presets-named.json", all, alln + strlen(pick));
        free(all);
    }
    seed_text("colormap", "minimal.json", "{\"RGBPoints\": [0, 0, 0, 0, 1, 1, 1, 1]}");
    seed_text("colormap", "points.json",
              "[{\"Name\": \"a\", \"ColorSpace\": \"RGB\", \"RGBPoints\": [-1000, 0, 0, 0, 0, "
              "0.5, 0.2, 0.1, 3000, 1, 1, 1], \"Points\": [-1000, 0, 0.5, 0, 0, 0.3, 0.5, 0, "
              "3000, 1, 0.5, 0]}, {\"Name\": \"b\", \"RGBPoints\": [0, 1, 0, 0, 1, 0, 0, 1]}]");
    seed("colormap", "named-b.json",
         "[{\"Name\": \"a\", \"RGBPoints\": [0, 0, 0, 0, 1, 1, 1, 1]}, {\"Name\": \"b\", "
         "\"RGBPoints\": [0, 1, 0, 0, 1, 0, 0, 1], \"Points\": [0, 0, 0.5, 0, 1, 1, 0.5, 0]}]\0b",
         sizeof "[{\"Name\": \"a\", \"RGBPoints\": [0, 0, 0, 0, 1, 1, 1, 1]}, {\"Name\": \"b\", "
                "\"RGBPoints\": [0, 1, 0, 0, 1, 0, 0, 1], \"Points\": [0, 0, 0.5, 0, 1, 1, 0.5, 0]}]\0b" - 1);
    if (src) {
        char dir[4096];
        DIR *d;
        struct dirent *e;
        snprintf(dir, sizeof dir, "%s/tests/data", src);
        if ((d = opendir(dir))) {
            while ((e = readdir(d))) {
                char p[8192];
                unsigned char *b;
                size_t n;
                if (strncmp(e->d_name, "cmap", 4))
                    continue;
                snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
                if ((b = read_file(p, &n))) {
                    seed("colormap", e->d_name, b, n);
                    free(b);
                }
            }
            closedir(d);
        }
    }
}

/* ---- option strings --------------------------------------------------------- */

static void options_seeds(void)
{
    char *text = NULL, line[512], name[128];
    size_t len = 0;
    int k = 0;
    /* per handler: select it, set every parameter to its default, render */
    for (const sc_handler_class *const *c = sc_handler_classes(); *c; c++, k++) {
        len = 0;
        free(text);
        text = NULL;
        snprintf(line, sizeof line, "select %s %s\n", sc_stage_name((*c)->stage), (*c)->name);
        text = realloc(text, len + strlen(line) + 1);
        memcpy(text + len, line, strlen(line) + 1);
        len += strlen(line);
        for (const sc_param *p = (*c)->params; p && p->name; p++) {
            char def[256];
            sc_param_format_default(p, def, sizeof def);
            snprintf(line, sizeof line, "set %s.%s.%s=%s\n", sc_stage_name((*c)->stage),
                     (*c)->name, p->name, def);
            text = realloc(text, len + strlen(line) + 1);
            memcpy(text + len, line, strlen(line) + 1);
            len += strlen(line);
        }
        snprintf(line, sizeof line, "engine %s\nview %d,%d,%d\nvolume %d\nrender\n",
                 k % 3 == 0 ? "serial" : k % 3 == 1 ? "threads" : "raycast",
                 10 * k, 35 - 7 * k, k, k % 3);
        text = realloc(text, len + strlen(line) + 1);
        memcpy(text + len, line, strlen(line) + 1);
        len += strlen(line);
        snprintf(name, sizeof name, "handler-%s-%s", sc_stage_name((*c)->stage), (*c)->name);
        seed_text("options", name, text);
    }
    free(text);
    seed_text("options", "tf-ramp", "tf ramp:0.1,0.9,0.5\nwindow 10,200\nmode ea\nrender\n");
    seed_text("options", "tf-preset", "tf viridis\nview 30,20,10\npan 0.5,-1\nzoom 3\n");
    seed_text("options", "tf-inline",
              "tf {\"RGBPoints\": [0, 0, 0, 0, 1, 1, 0.5, 0], \"Points\": [0, 0, 0.5, 0, 1, 1, 0.5, 0]}\n"
              "mode ea\nselect shade phong\nengine threads\n");
    seed_text("options", "view-forms", "view 90\nview 0,90\nview -45.5,30,1e2\nview 1e300,0,0\n"
              "view ,,\nview 1,2,3,4\nrender\n");
    seed_text("options", "window-gain", "window auto\nwindow -1e9,1e9\ngain 2.5\nmode xray\n"
              "size 64x64\nstep 0.05\nengine raycast\n");
    seed_text("options", "grid", "engine grid\nmode mip\nvolume 2\nset warp.bilinear.x=1\n"
              "discard\ncommit\nrender\n");
    seed_text("options", "bare-set", "mip.foo=1\nlut.colormap=hot\n=x\nnoequals\n");
    seed_text("options", "forbid", "forbid\ntf /tmp/x.json\nlut.colormap=a.json\n");
    seed_text("options", "args", "args --size=32x24 --zoom 2 --view=30,20,0 --pan -0.5,1 "
              "--engine=threads -n x --set a.b=1 --format --flag in -- --size\n"
              "args --count=0\nargs --bytes 4K --offset=1G --format json --bogus\n"
              "args --size\nargs -h\nrender\n");
}

/* ---- server messages -------------------------------------------------------- */

static void msgs(const char *name, ...)
{
    /* the fuzz_server format: messages separated by 0xFF */
    va_list ap;
    unsigned char *b = NULL;
    size_t len = 0;
    const char *m;
    int first = 1;
    va_start(ap, name);
    while ((m = va_arg(ap, const char *))) {
        size_t n = strlen(m);
        b = realloc(b, len + n + 2);
        if (!first)
            b[len++] = 0xff;
        memcpy(b + len, m, n);
        len += n;
        first = 0;
    }
    va_end(ap);
    seed("server", name, b, len);
    free(b);
}

/* A binary message "B" + bytes (the bytes must not hold 0xFF). */
static char *bin(const void *data, size_t n)
{
    char *b = malloc(n + 2);
    b[0] = 'B';
    memcpy(b + 1, data, n);
    b[n + 1] = '\0';
    for (size_t i = 0; i < n; i++)
        if (((const unsigned char *)data)[i] == 0xff || ((const unsigned char *)data)[i] == 0)
            die("server seed: an upload byte is 0x%02x", ((const unsigned char *)data)[i]);
    return b;
}

/* Session documents (fuzz_state.c): one of every member, a minimal one,
 * one with every parameter of the default pipeline, and broken ones. */
static void state_seeds(void)
{
    sc_context ctx = {0};
    sc_state *st = NULL;
    sc_pipeline *p = NULL;
    char *text = NULL;
    if (sc_state_create(&ctx, &st) || sc_pipeline_create(&ctx, &p) ||
        sc_pipeline_select(&ctx, p, SC_SHADE, "phong") ||
        sc_pipeline_set(&ctx, p, "region.clip", "0,0,1,3") || sc_pipeline_commit(&ctx, p) ||
        sc_state_set_string(&ctx, &st->volume, "demo:shepp-logan:16") ||
        sc_state_capture(&ctx, st, p) || sc_state_format(&ctx, st, NULL, &text))
        die("state seeds: %s", ctx.msg);
    seed_text("state", "captured.json", text);
    free(text);
    sc_state_destroy(&st);
    sc_pipeline_destroy(&p);
    seed_text("state", "minimal.json",
              "{\"format\": \"shearcast-session\", \"version\": 1, \"volume\": {\"path\": \"demo\"}}");
    seed_text("state", "members.json",
              "{\"format\": \"shearcast-session\", \"version\": 1,\n"
              " \"volume\": {\"path\": \"v.raw\", \"raw\": \"8x8x8:uint8\", \"raw_offset\": 4,"
              " \"index\": 0, \"series\": null, \"space\": \"voxel\"},\n"
              " \"camera\": {\"view\": [10, 20.5, -3], \"pan\": [0.25, -1], \"zoom\": 2.5},\n"
              " \"image\": {\"size\": [32, 24], \"bit_depth\": 16, \"quality\": null},\n"
              " \"engine\": {\"name\": \"raycast\", \"threads\": 2, \"ray_step\": 0.5,"
              " \"generic\": true},\n"
              " \"handlers\": {\"integrate\": \"ea\", \"classify\": \"lut\"},\n"
              " \"params\": {\"classify.lut.colormap\": \"[{\\\"RGBPoints\\\": [0,0,0,0,1,1,1,1]}]\","
              " \"integrate.ea.termination\": 1, \"classify.lut.lo\": null,"
              " \"shade.phong.two_sided\": false, \"region.crop\": \"0,3,0,3,0,3\"}}");
    seed_text("state", "future.json", "{\"format\": \"shearcast-session\", \"version\": 7}");
    seed_text("state", "truncated.json", "{\"format\": \"shearcast-session\", \"version\": 1, \"vo");
}

static void server_seeds(void)
{
    unsigned char vox[512];
    char up[256], *c1, *c2;
    char params[8192];
    size_t used = 0;
    for (int i = 0; i < 512; i++)
        vox[i] = (unsigned char)(1 + (i * 7) % 200);   /* no 0x00, no 0xFF */
    msgs("open-demo-render", "{\"type\":\"open\",\"name\":\"demo:shepp-logan:16\",\"id\":1}",
         "{\"type\":\"render\",\"quality\":\"still\",\"id\":2}", NULL);
    msgs("interactive", "{\"type\":\"open\",\"name\":\"demo:marschner-lobb:12\"}", "W",
         "{\"type\":\"set\",\"view\":[30,20,5],\"size\":[64,48],\"interactive\":true,\"id\":\"a\"}",
         "W", "{\"type\":\"set\",\"view\":[35,20],\"zoom\":2.5,\"pan\":[0.1,-0.2]}",
         "{\"type\":\"render\",\"quality\":\"interactive\"}", "W",
         "{\"type\":\"get\",\"id\":3}", "{\"type\":\"histogram\",\"bins\":16,\"id\":4}", NULL);
    msgs("set-everything", "{\"type\":\"open\",\"name\":\"demo:shepp-logan:12\"}",
         "{\"type\":\"set\",\"id\":7,\"view\":[10,20,30],\"pan\":[0,0],\"zoom\":null,"
         "\"size\":[32,32],\"engine\":\"threads\",\"interactive\":false,\"still_ms\":100,"
         "\"jpeg_quality\":50,\"mode\":\"ea\",\"tf\":\"ramp:0.2,0.8,0.6\",\"window\":[0,200],"
         "\"gain\":1.5,\"handlers\":{\"shade\":\"phong\",\"warp\":\"bilinear\"},"
         "\"params\":{\"ea.termination\":0.99}}", NULL);
    msgs("save-load", "{\"type\":\"open\",\"name\":\"v.raw\",\"raw\":\"8x8x8:uint8\"}", "W",
         "{\"type\":\"set\",\"view\":[30,20,5],\"size\":[16,16],\"mode\":\"ea\"}", "W",
         "{\"type\":\"save\",\"name\":\"s1\",\"id\":1}", "W",
         "{\"type\":\"set\",\"view\":[100,0,0]}", "W", "{\"type\":\"list\"}",
         "{\"type\":\"load\",\"name\":\"s1\",\"id\":2}", "W",
         "{\"type\":\"load\",\"name\":\"../s1\"}", "{\"type\":\"save\",\"name\":7}", NULL);
    msgs("engines", "{\"type\":\"open\",\"name\":\"demo:shepp-logan:10\"}",
         "{\"type\":\"set\",\"engine\":\"grid\",\"size\":[24,24]}", "W",
         "{\"type\":\"set\",\"engine\":\"raycast\",\"mode\":\"mip\"}", "W",
         "{\"type\":\"set\",\"engine\":\"serial\",\"tf\":\"viridis\",\"window\":null}", "W",
         "{\"type\":\"set\",\"engine\":\"mpi-columns\"}", NULL);
    /* every handler's parameters at their defaults, typed as JSON */
    used += (size_t)snprintf(params + used, sizeof params - used,
                             "{\"type\":\"set\",\"size\":[16,16],\"params\":{");
    for (const sc_handler_class *const *c = sc_handler_classes(); *c; c++)
        for (const sc_param *p = (*c)->params; p && p->name; p++) {
            char def[256];
            sc_param_format_default(p, def, sizeof def);
            if (p->type == SC_PARAM_STRING || p->type == SC_PARAM_ENUM)
                used += (size_t)snprintf(params + used, sizeof params - used, "%s\"%s.%s\":\"%s\"",
                                         params[used - 1] == '{' ? "" : ",", (*c)->name, p->name, def);
            else
                used += (size_t)snprintf(params + used, sizeof params - used, "%s\"%s.%s\":%s",
                                         params[used - 1] == '{' ? "" : ",", (*c)->name, p->name,
                                         !strcmp(def, "auto") ? "null" : def);
            if (used > sizeof params - 300)
                break;
        }
    snprintf(params + used, sizeof params - used, "}}");
    msgs("params", "{\"type\":\"open\",\"name\":\"demo:shepp-logan:8\"}", params, NULL);
    /* uploads: a raw volume in two chunks; a NIfTI; a .den; too many bytes; cancel */
    snprintf(up, sizeof up, "{\"type\":\"upload\",\"name\":\"u.raw\",\"raw\":\"8x8x8:uint8\","
             "\"bytes\":512,\"id\":\"up\"}");
    c1 = bin(vox, 256);
    c2 = bin(vox + 256, 256);
    msgs("upload-raw", up, c1, c2, "W", "{\"type\":\"set\",\"size\":[20,20]}", NULL);
    msgs("upload-overlong", up, c1, c2, c1, NULL);
    msgs("upload-cancel", up, c1, "{\"type\":\"cancel\"}", c2, "{\"type\":\"cancel\"}", NULL);
    free(c1);
    free(c2);
    {
        unsigned char den[62 + 512];
        char *c;
        make_den(den, 0, 8, 8, 8);
        /* the header's zero bytes would end the text: .den has them, so
         * the upload's bytes are the header's, sent as is: 0x00 is fine in
         * a binary message, only 0xFF separates */
        memcpy(den + 62, vox, 512);
        c = malloc(sizeof den + 2);
        c[0] = 'B';
        memcpy(c + 1, den, sizeof den);
        {
            unsigned char *b = NULL;
            size_t len = 0;
            const char *u = "{\"type\":\"upload\",\"name\":\"brain.den\",\"bytes\":574}";
            b = malloc(strlen(u) + sizeof den + 8);
            memcpy(b, u, strlen(u));
            len = strlen(u);
            b[len++] = 0xff;
            memcpy(b + len, c, sizeof den + 1);
            len += sizeof den + 1;
            seed("server", "upload-den", b, len);
            free(b);
        }
        free(c);
    }
    {
        nii s = {0};
        size_t n;
        unsigned char *b = NULL, *f;
        char hdr[200];
        size_t len;
        s.version = 1;
        s.type = SC_U8;
        s.dim[0] = 6;
        s.dim[1] = 5;
        s.dim[2] = 4;
        s.pixdim[0] = s.pixdim[1] = s.pixdim[2] = 1.0;
        f = make_nifti(&s, &n);
        for (size_t i = 352; i < n; i++)
            if (f[i] == 0xff)
                f[i] = 0xfe;
        snprintf(hdr, sizeof hdr, "{\"type\":\"upload\",\"name\":\"x.nii\",\"bytes\":%zu}", n);
        len = strlen(hdr);
        b = malloc(len + n + 8);
        memcpy(b, hdr, len);
        b[len++] = 0xff;
        b[len++] = 'B';
        memcpy(b + len, f, n);
        len += n;
        seed("server", "upload-nifti", b, len);
        free(b);
        free(f);
    }
    {
        static const char a[] = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n"
                                "encoding: ascii\n\n1 2 3 4 5 6 7 8\n";
        static const char b[] = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n"
                                "encoding: raw\ndata file: /etc/passwd\n";
        char ua[128], ub[128], ba[sizeof a + 1], bb[sizeof b + 1];
        snprintf(ua, sizeof ua, "{\"type\":\"upload\",\"name\":\"a.nrrd\",\"bytes\":%zu}",
                 sizeof a - 1);
        snprintf(ub, sizeof ub, "{\"type\":\"upload\",\"name\":\"b.nrrd\",\"bytes\":%zu}",
                 sizeof b - 1);
        snprintf(ba, sizeof ba, "B%s", a);
        snprintf(bb, sizeof bb, "B%s", b);
        msgs("upload-nrrd", ua, ba, "W", ub, bb, NULL);
    }
    msgs("data-dir", "{\"type\":\"list\",\"id\":1}",
         "{\"type\":\"open\",\"name\":\"v.raw\",\"raw\":\"8x8x8:uint8\"}", "W",
         "{\"type\":\"open\",\"name\":\"v.nrrd\"}", "W", "{\"type\":\"open\",\"name\":\"v.den\"}",
         "W", "{\"type\":\"open\",\"name\":\"sub/w.raw\",\"raw\":\"4x4x4:u8\"}",
         "{\"type\":\"open\",\"name\":\"d.nhdr\"}", "{\"type\":\"open\",\"name\":\"link.raw\"}",
         "{\"type\":\"open\",\"name\":\"../secret.raw\"}", "{\"type\":\"open\",\"name\":\"/etc/passwd\"}",
         "{\"type\":\"open\",\"name\":\"sub/../v.den\"}", NULL);
    msgs("errors", "{\"type\":\"ping\",\"id\":1}", "not json", "[1,2]", "{\"id\":[1]}",
         "{\"type\":5}", "{\"type\":\"frobnicate\"}", "{\"type\":\"render\"}",
         "{\"type\":\"histogram\",\"bins\":0}", "{\"type\":\"set\",\"bogus\":1}",
         "{\"type\":\"open\"}", "{\"type\":\"cancel\"}", "Bstray bytes",
         "{\"type\":\"set\",\"view\":\"x\",\"size\":[0,5]}", "{\"a\":1,\"a\":2}", NULL);
    msgs("flow", "{\"type\":\"open\",\"name\":\"demo:shepp-logan:24\"}", "W",
         "{\"type\":\"ack\",\"seq\":1}", "{\"type\":\"set\",\"view\":[10,0,0]}", "W",
         "{\"type\":\"set\",\"view\":[20,0,0]}", "W", "{\"type\":\"set\",\"view\":[30,0,0]}",
         "W", "{\"type\":\"set\",\"view\":[40,0,0]}", "W", "{\"type\":\"ack\",\"seq\":3}", "W",
         "{\"type\":\"ack\",\"seq\":\"x\"}", "{\"type\":\"ack\",\"seq\":1}",
         "{\"type\":\"ack\",\"seq\":99}", "{\"type\":\"ack\"}", NULL);
    msgs("slice", "{\"type\":\"slice\",\"plane\":\"axial\",\"id\":1}",
         "{\"type\":\"open\",\"name\":\"demo:shepp-logan:12\"}", "W",
         "{\"type\":\"slice\",\"plane\":\"coronal\",\"position\":0.5,\"window\":[0,200],"
         "\"resample\":\"linear\",\"neurological\":true,\"id\":2}",
         "{\"type\":\"slice\",\"plane\":\"sagittal\",\"position\":null,\"window\":null}",
         "{\"type\":\"slice\",\"plane\":\"axial\",\"position\":1e308}",
         "{\"type\":\"slice\",\"plane\":\"oblique\",\"window\":[5,1],\"zoom\":1}",
         "{\"type\":\"set\",\"view\":\"anterior\"}", "W",
         "{\"type\":\"set\",\"view\":\"front\"}", NULL);
    msgs("too-large", "{\"type\":\"open\",\"name\":\"demo\"}",
         "{\"type\":\"set\",\"size\":[5000,10]}", "{\"type\":\"upload\",\"name\":\"z.raw\","
         "\"raw\":\"1x1x1:u8\",\"bytes\":99999999}", NULL);
}

int main(int argc, char **argv)
{
    int64_t dim[3];
    double sp[3];
    unsigned char *ch2;
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: %s OUTDIR [SOURCE_DIR]\n", argv[0]);
        return 2;
    }
    outdir = argv[1];
    mkdir_p(outdir);
    nrrdStateVerboseIO = 0;
    nifti_seeds();
    if ((ch2 = ch2_small(dim, sp))) {
        ch2_nifti_seeds(ch2, dim, sp);
        ch2_other_seeds(ch2, dim, sp);
        free(ch2);
    } else {
        fprintf(stderr, "make_corpus: %s not there (mricron-data): no brain seeds\n", CH2);
    }
    nrrd_seeds();
    den_seeds();
    raw_seeds();
    colormap_seeds(argc > 2 ? argv[2] : NULL);
    options_seeds();
    state_seeds();
    server_seeds();
    printf("make_corpus: %d seed files in %s\n", nfiles, outdir);
    return 0;
}
