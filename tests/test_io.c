/* Volume readers: NIfTI-1/-2, VolPack .den, raw, the dispatcher and a
 * truncation/corruption sweep of them all (NRRD's own cases are in
 * test_nrrd.c; the helpers both use in support/io_check.c).
 *
 * Every file is generated here with known values (so nothing depends on
 * niftilib or teem writing what we expect), except the two real data files
 * of Debian packages (mricron-data's ch2.nii.gz, libvolpack1-dev's
 * brainsmall.den): without them the test ends with 77 (skip), or fails
 * when CI is set.
 *
 * All output goes to stdout: stderr is captured while the bad inputs and
 * the corruption sweep run, to check that no library prints.
 */
#define _DEFAULT_SOURCE   /* realpath, symlink, mkfifo */
#include <shearcast/shearcast.h>
#include "testutil.h"
#include "io_check.h"

#include <bzlib.h>
#include <zlib.h>

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define CH2 "/usr/share/mricron/templates/ch2.nii.gz"
#define BRAINSMALL "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den"


/* ---- NIfTI ---------------------------------------------------------- */

typedef struct nii {
    int version;              /* 1 or 2 */
    int64_t dim[8];
    int datatype;
    double pixdim[4];
    double slope, inter;
    int sform;                /* 0: none; 1: identity; 2: diag(-1,-1,1) */
    int swap;                 /* write the other byte order */
    char magic_bad;
} nii;

/* NIfTI datatype codes (nifti1.h), for the hand-written headers. */
enum { DT_U8 = 2, DT_I16 = 4, DT_I32 = 8, DT_F32 = 16, DT_C64 = 32,
       DT_F64 = 64, DT_RGB = 128, DT_I8 = 256, DT_U16 = 512 };

/* Two 3x4 transforms equal element by element (-0 == 0). */
static int mat_eq(const double *a, const double *b)
{
    for (int i = 0; i < 12; i++)
        if (a[i] != b[i])
            return 0;
    return 1;
}

static int nifti_code(sc_dtype t)
{
    static const int codes[] = {DT_U8, DT_I8, DT_U16, DT_I16,
                                DT_I32, DT_F32, DT_F64};
    return codes[t];
}

/* Stores n bytes of v at b+off in the file's byte order. */
static void put_bytes(unsigned char *b, size_t off, const void *v, size_t n,
                      int swap)
{
    const unsigned char *s = v;
    for (size_t i = 0; i < n; i++)
        b[off + i] = s[swap ? n - 1 - i : i];
}
static void put_i16(unsigned char *b, size_t off, int64_t v, int swap)
{
    int16_t x = (int16_t)v;
    put_bytes(b, off, &x, 2, swap);
}
static void put_i32(unsigned char *b, size_t off, int64_t v, int swap)
{
    int32_t x = (int32_t)v;
    put_bytes(b, off, &x, 4, swap);
}
static void put_i64(unsigned char *b, size_t off, int64_t v, int swap)
{
    put_bytes(b, off, &v, 8, swap);
}
static void put_f32(unsigned char *b, size_t off, double v, int swap)
{
    float x = (float)v;
    put_bytes(b, off, &x, 4, swap);
}
static void put_f64(unsigned char *b, size_t off, double v, int swap)
{
    put_bytes(b, off, &v, 8, swap);
}

/* Header (written field by field at the offsets of the NIfTI-1/-2
 * specifications) + 4 extension bytes + data, malloc'ed. */
static unsigned char *make_nifti(const nii *s, const void *data, size_t nbytes,
                                 size_t *outn)
{
    size_t hs = s->version == 1 ? 352 : 544;
    unsigned char *b = calloc(1, hs + nbytes);
    int bitpix = 8, sw = s->swap;
    for (int t = 0; t < SC_DTYPE_COUNT; t++)
        if (nifti_code((sc_dtype)t) == s->datatype)
            bitpix = 8 * (int)sc_dtype_size((sc_dtype)t);
    if (s->version == 1) {
        put_i32(b, 0, 348, sw);
        for (int a = 0; a < 8; a++)
            put_i16(b, 40 + 2 * (size_t)a, s->dim[a], sw);
        put_i16(b, 70, s->datatype, sw);
        put_i16(b, 72, bitpix, sw);
        put_f32(b, 76, 1.0, sw);
        for (int a = 1; a < 4; a++)
            put_f32(b, 76 + 4 * (size_t)a, s->pixdim[a], sw);
        put_f32(b, 108, 352, sw);
        put_f32(b, 112, s->slope, sw);
        put_f32(b, 116, s->inter, sw);
        b[123] = 2;   /* mm */
        if (s->sform) {
            double sg = s->sform == 2 ? -1.0 : 1.0;
            put_i16(b, 254, 1, sw);
            put_f32(b, 280, sg, sw);
            put_f32(b, 296 + 4, sg, sw);
            put_f32(b, 312 + 8, 1.0, sw);
        }
        memcpy(b + 344, s->magic_bad ? "n+9" : "n+1", 4);
    } else {
        put_i32(b, 0, 540, sw);
        memcpy(b + 4, s->magic_bad ? "n+9\0\r\n\032\n" : "n+2\0\r\n\032\n", 8);
        put_i16(b, 12, s->datatype, sw);
        put_i16(b, 14, bitpix, sw);
        for (int a = 0; a < 8; a++)
            put_i64(b, 16 + 8 * (size_t)a, s->dim[a], sw);
        put_f64(b, 104, 1.0, sw);
        for (int a = 1; a < 4; a++)
            put_f64(b, 104 + 8 * (size_t)a, s->pixdim[a], sw);
        put_i64(b, 168, 544, sw);
        put_f64(b, 176, s->slope, sw);
        put_f64(b, 184, s->inter, sw);
        put_i32(b, 500, 2, sw);
        if (s->sform) {
            double sg = s->sform == 2 ? -1.0 : 1.0;
            put_i32(b, 348, 1, sw);
            put_f64(b, 400, sg, sw);
            put_f64(b, 432 + 8, sg, sw);
            put_f64(b, 464 + 16, 1.0, sw);
        }
    }
    if (nbytes)
        memcpy(b + hs, data, nbytes);
    *outn = hs + nbytes;
    return b;
}

static nii nii_default(int version, sc_dtype t)
{
    nii s;
    memset(&s, 0, sizeof s);
    s.version = version;
    s.dim[0] = 3;
    s.dim[1] = 4;
    s.dim[2] = 3;
    s.dim[3] = 2;
    for (int a = 4; a < 8; a++)
        s.dim[a] = 1;
    s.datatype = nifti_code(t);
    s.pixdim[1] = -0.5;   /* absolute value */
    s.pixdim[2] = 2.0;
    s.pixdim[3] = 0.0;    /* 0 -> 1 */
    s.slope = 0.0;        /* no scaling */
    s.inter = 0.0;
    return s;
}

/* Writes a NIfTI file (gz when the name ends in .gz) with io_gen() data of
 * the header's dims (all volumes), and returns its path. */
static const char *write_nifti(const char *name, const nii *s, sc_dtype t,
                               int gz)
{
    size_t nvox = 1, n;
    void *data;
    unsigned char *file;
    const char *path = tp(name);
    for (int a = 1; a <= s->dim[0] && a <= 4; a++)
        nvox *= (size_t)(s->dim[a] > 0 ? s->dim[a] : 0);
    if (nvox > 1000000)
        nvox = 0;
    /* volume v of a 4-D file holds io_gen() + 50*v */
    {
        size_t per = (size_t)(s->dim[1] > 0 ? s->dim[1] : 0) *
                     (size_t)(s->dim[2] > 0 ? s->dim[2] : 0) *
                     (size_t)(s->dim[0] >= 3 && s->dim[3] > 0 ? s->dim[3] : 1);
        size_t es = sc_dtype_size(t);
        data = malloc(nvox * es + 1);
        for (size_t i = 0; i < nvox; i++) {
            double val = io_gen(t, per ? i % per : 0) +
                         (per ? 50.0 * (double)(i / per) : 0);
            if (t == SC_U8)
                val = fmod(val, 256.0);   /* keep the conversion defined */
            io_put(data, t, i, val);
        }
        if (s->swap)
            io_swap(data, nvox, es);
        file = make_nifti(s, data, nvox * es, &n);
    }
    if (gz)
        write_gz(path, file, n);
    else
        write_file(path, file, n);
    free(file);
    free(data);
    return path;
}

static void test_nifti_types(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    char name[64], what[96];
    for (int version = 1; version <= 2; version++)
        for (int gz = 0; gz <= 1; gz++)
            for (int ti = 0; ti < NTYPES; ti++) {
                sc_dtype t = all_types[ti];
                nii s = nii_default(version, t);
                const char *path;
                sc_volume *v;
                snprintf(name, sizeof name, "t%d_%s.nii%s", version,
                         sc_dtype_name(t), gz ? ".gz" : "");
                path = write_nifti(name, &s, t, gz);
                snprintf(what, sizeof what, "%s", name);
                v = load_ok(path, NULL);
                if (!v)
                    continue;
                check_values(what, v, d3, t, 1.0, 0.0, 0.0);
                check_spacing(what, v, 0.5, 2.0, 1.0);
                CHECK(strcmp(v->format, version == 1 ? "nifti1" : "nifti2") ==
                          0, "%s: format '%s'", what, v->format);
                CHECK(v->slope == 1.0 && v->inter == 0.0,
                      "%s: slope %g inter %g", what, v->slope, v->inter);
                CHECK(v->orientation[0] == '\0', "%s: orientation '%s', "
                      "expected none", what, v->orientation);
                sc_volume_destroy(&v);
            }
}

static void test_nifti_features(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    sc_volume *v;
    nii s;
    const char *p;

    /* scaling: value = stored * slope + inter */
    for (int version = 1; version <= 2; version++) {
        s = nii_default(version, SC_I16);
        s.slope = 2.0;
        s.inter = -10.0;
        p = write_nifti(version == 1 ? "scale1.nii" : "scale2.nii.gz", &s,
                        SC_I16, version == 2);
        if ((v = load_ok(p, NULL))) {
            check_values("scaled", v, d3, SC_I16, 2.0, -10.0, 0.0);
            CHECK(v->type == SC_I16, "scaling must not widen the type");
            sc_volume_destroy(&v);
        }
        /* negative slope swaps the range */
        s.slope = -0.5;
        s.inter = 3.0;
        p = write_nifti("scaleneg.nii", &s, SC_I16, 0);
        if ((v = load_ok(p, NULL))) {
            check_values("negative slope", v, d3, SC_I16, -0.5, 3.0, 0.0);
            sc_volume_destroy(&v);
        }
        /* slope NaN: no scaling, whatever inter says */
        s.slope = NAN;
        s.inter = NAN;
        p = write_nifti("scalenan.nii", &s, SC_I16, 0);
        if ((v = load_ok(p, NULL))) {
            check_values("slope NaN", v, d3, SC_I16, 1.0, 0.0, 0.0);
            sc_volume_destroy(&v);
        }
        /* slope 0 with an intercept: no scaling */
        s.slope = 0.0;
        s.inter = 100.0;
        p = write_nifti("scale0.nii", &s, SC_I16, 0);
        if ((v = load_ok(p, NULL))) {
            check_values("slope 0", v, d3, SC_I16, 1.0, 0.0, 0.0);
            sc_volume_destroy(&v);
        }
    }

    /* byte-swapped (big-endian on this host) header and data */
    for (int version = 1; version <= 2; version++) {
        s = nii_default(version, SC_F32);
        s.swap = 1;
        p = write_nifti(version == 1 ? "swap1.nii" : "swap2.nii", &s,
                        SC_F32, 0);
        if ((v = load_ok(p, NULL))) {
            check_values("swapped", v, d3, SC_F32, 1.0, 0.0, 0.0);
            check_spacing("swapped", v, 0.5, 2.0, 1.0);
            sc_volume_destroy(&v);
        }
    }

    /* orientation from the sform */
    s = nii_default(1, SC_U8);
    s.sform = 1;
    p = write_nifti("ras.nii", &s, SC_U8, 0);
    if ((v = load_ok(p, NULL))) {
        CHECK(strcmp(v->orientation, "RAS") == 0, "orientation '%s', "
              "expected RAS", v->orientation);
        sc_volume_destroy(&v);
    }
    s.sform = 2;
    s.version = 2;
    p = write_nifti("lps.nii", &s, SC_U8, 0);
    if ((v = load_ok(p, NULL))) {
        CHECK(strcmp(v->orientation, "LPS") == 0, "orientation '%s', "
              "expected LPS", v->orientation);
        /* the sform is the voxel-to-patient transform, as written */
        static const double lps[12] = {-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0};
        CHECK(v->has_patient && mat_eq(v->to_patient, lps),
              "lps.nii: to_patient [%g %g %g %g / %g %g %g %g / %g %g %g %g], "
              "expected the sform diag(-1,-1,1)", v->to_patient[0], v->to_patient[1],
              v->to_patient[2], v->to_patient[3], v->to_patient[4], v->to_patient[5],
              v->to_patient[6], v->to_patient[7], v->to_patient[8], v->to_patient[9],
              v->to_patient[10], v->to_patient[11]);
        /* pixdim says 0.5 x 2 x 1, the sform 1 x 1 x 1: the transform's
         * voxel size is the one rendered, so it is the spacing */
        check_spacing("lps.nii (sform unlike pixdim)", v, 1.0, 1.0, 1.0);
        sc_volume_destroy(&v);
    }
    /* no sform, no qform: voxel space */
    s.sform = 0;
    p = write_nifti("noform.nii", &s, SC_U8, 0);
    if ((v = load_ok(p, NULL))) {
        double m[12];
        CHECK(!v->has_patient && !sc_volume_patient(v, m) && m[0] == v->spacing[0] &&
              m[5] == v->spacing[1] && m[10] == v->spacing[2] && m[3] == 0.0,
              "noform.nii: has_patient %d, expected voxel space diag(spacing)",
              v->has_patient);
        sc_volume_destroy(&v);
    }

    /* 2-D: nz = 1 */
    s = nii_default(1, SC_U16);
    s.dim[0] = 2;
    s.dim[1] = 5;
    s.dim[2] = 4;
    s.dim[3] = 1;
    p = write_nifti("flat.nii", &s, SC_U16, 0);
    if ((v = load_ok(p, NULL))) {
        static const int64_t d2[3] = {5, 4, 1};
        check_values("2-D", v, d2, SC_U16, 1.0, 0.0, 0.0);
        check_spacing("2-D", v, 0.5, 2.0, 1.0);
        sc_volume_destroy(&v);
    }

    /* 4-D: the first volume by default, --volume N otherwise */
    for (int version = 1; version <= 2; version++)
        for (int gz = 0; gz <= 1; gz++) {
            sc_load_options o = {0};
            char name[32], what[64];
            s = nii_default(version, SC_U8);
            s.dim[0] = 4;
            s.dim[4] = 3;
            snprintf(name, sizeof name, "four%d.nii%s", version,
                     gz ? ".gz" : "");
            p = write_nifti(name, &s, SC_U8, gz);
            for (int vi = 0; vi < 3; vi++) {
                o.volume_index = vi;
                snprintf(what, sizeof what, "%s volume %d", name, vi);
                if ((v = load_ok(p, vi ? &o : NULL))) {
                    /* io_gen() + 50*vi, wrapping like the uint8 store did */
                    sc_volume *w = v;
                    int bad = 0;
                    CHECK(w->dim[0] == 4 && w->dim[1] == 3 && w->dim[2] == 2,
                          "%s: dims", what);
                    for (int64_t i = 0; i < 24 && !bad; i++) {
                        double want =
                            fmod(io_gen(SC_U8, (size_t)i) + 50.0 * vi, 256.0);
                        double got = sc_volume_value(w, i % 4, (i / 4) % 3,
                                                     i / 12);
                        if (got != want) {
                            bad = 1;
                            CHECK(0, "%s: voxel %lld = %g, expected %g", what,
                                  (long long)i, got, want);
                        }
                    }
                    sc_volume_destroy(&v);
                }
            }
            o.volume_index = 3;
            expect_fail_opts(p, &o, SC_EINVAL, "--volume 3", "3 volumes");
        }
}

static void test_nifti_bad(void)
{
    nii s;
    const char *p;
    sc_load_options small = {0};
    unsigned char *file;
    size_t n;

    /* truncated data, plain and gzip'ed, NIfTI-1 and -2 */
    for (int version = 1; version <= 2; version++) {
        void *data = make_data(SC_I16, 24, 0, 0);
        char name[32];
        s = nii_default(version, SC_I16);
        file = make_nifti(&s, data, 48, &n);
        snprintf(name, sizeof name, "trunc%d.nii", version);
        p = tp(name);
        write_file(p, file, n - 10);
        expect_fail(p, SC_EFORMAT, "truncated");
        /* gzip of the truncated file: the data is short after inflating */
        snprintf(name, sizeof name, "trunc%d.nii.gz", version);
        p = tp(name);
        write_gz(p, file, n - 10);
        expect_fail(p, SC_EFORMAT, "truncated");
        /* a cut gzip stream */
        {
            size_t gn;
            unsigned char *g = tu_gzip(file, n, &gn);
            snprintf(name, sizeof name, "cutgz%d.nii.gz", version);
            p = tp(name);
            write_file(p, g, gn / 2);
            expect_fail(p, SC_EFORMAT, NULL);
            free(g);
        }
        /* header only */
        snprintf(name, sizeof name, "hdronly%d.nii", version);
        p = tp(name);
        write_file(p, file, 100);
        expect_fail(p, SC_EFORMAT, "too short");
        free(file);
        free(data);
    }

    /* bad dims, each on a file that is otherwise the default: zero and
     * negative, too many, too large, a zero 4th, a product that overflows
     * 64 bits, and 5-D */
    static const struct {
        const char *file;
        int version;
        sc_dtype type;
        int64_t dim[8];    /* 0 keeps the default, -9 writes 0 */
        int code;
        const char *msg;
    } bad_dims[] = {
        {"dim0.nii", 1, SC_U8, {0, -9}, SC_EFORMAT, "dim[1]=0, expected 1..65535"},
        {"dimneg.nii", 2, SC_U8, {0, 0, -3}, SC_EFORMAT, "dim[2]=-3, expected 1..65535"},
        {"ndim9.nii", 1, SC_U8, {9}, SC_EFORMAT, "dim[0]=9, expected 1..7"},
        {"dimbig.nii", 2, SC_U8, {0, 70000}, SC_EFORMAT, "dim[1]=70000, expected 1..65535"},
        {"dim4zero.nii", 2, SC_U8, {4, 0, 0, 0, -9}, SC_EFORMAT, "dim[4]=0"},
        {"overflow.nii", 2, SC_F64,
         {7, 65535, 65535, 65535, (int64_t)1 << 20, (int64_t)1 << 20, 1, 1}, SC_EFORMAT,
         "overflows"},
        {"five.nii", 1, SC_U8, {5, 0, 0, 0, 0, 2}, SC_EUNSUPPORTED, "dim[5]=2"},
    };
    for (size_t c = 0; c < sizeof bad_dims / sizeof bad_dims[0]; c++) {
        s = nii_default(bad_dims[c].version, bad_dims[c].type);
        for (int d = 0; d < 8; d++)
            if (bad_dims[c].dim[d])
                s.dim[d] = bad_dims[c].dim[d] == -9 ? 0 : bad_dims[c].dim[d];
        expect_fail(write_nifti(bad_dims[c].file, &s, bad_dims[c].type, 0), bad_dims[c].code,
                    bad_dims[c].msg);
    }

    /* over the memory limit (checked before reading: no data needed) */
    s = nii_default(1, SC_U16);
    s.dim[1] = s.dim[2] = s.dim[3] = 64;
    file = make_nifti(&s, NULL, 0, &n);
    p = tp("big.nii");
    write_file(p, file, n);
    free(file);
    small.max_bytes = 100000;
    expect_fail_opts(p, &small, SC_ELIMIT, "memory limit", "64x64x64");

    /* unsupported datatypes */
    s = nii_default(1, SC_U8);
    s.datatype = DT_C64;
    expect_fail(write_nifti("complex.nii", &s, SC_U8, 0), SC_EUNSUPPORTED,
                "datatype 32");
    s.datatype = DT_RGB;
    expect_fail(write_nifti("rgb.nii", &s, SC_U8, 0), SC_EUNSUPPORTED,
                "datatype 128");
    s.datatype = 12345;
    expect_fail(write_nifti("dt12345.nii", &s, SC_U8, 0), SC_EUNSUPPORTED,
                "datatype 12345");

    /* NaN / Inf spacing */
    s = nii_default(1, SC_U8);
    s.pixdim[1] = NAN;
    expect_fail(write_nifti("pixnan.nii", &s, SC_U8, 0), SC_EFORMAT,
                "pixdim[1]=nan");
    s = nii_default(2, SC_U8);
    s.pixdim[3] = -INFINITY;
    expect_fail(write_nifti("pixinf.nii", &s, SC_U8, 0), SC_EFORMAT,
                "pixdim[3]=-inf");

    /* Inf scaling */
    s = nii_default(1, SC_U8);
    s.slope = INFINITY;
    expect_fail(write_nifti("slopeinf.nii", &s, SC_U8, 0), SC_EFORMAT,
                "scl_slope=inf");
    s.slope = 1.0;
    s.inter = INFINITY;
    expect_fail(write_nifti("interinf.nii", &s, SC_U8, 0), SC_EFORMAT,
                "scl_inter=inf");
    s = nii_default(2, SC_U8);
    s.slope = 2.0;
    s.inter = NAN;
    expect_fail(write_nifti("internan.nii", &s, SC_U8, 0), SC_EFORMAT,
                "scl_inter=nan");

    /* data offset inside the header */
    {
        unsigned char *f2;
        s = nii_default(1, SC_U8);
        f2 = make_nifti(&s, "abcdefghijklmnopqrstuvwx", 24, &n);
        put_f32(f2, 108, 0.0, 0);
        p = tp("voxoff.nii");
        write_file(p, f2, n);
        free(f2);
        expect_fail(p, SC_EFORMAT, "vox_offset=0");
        /* past the end of the file: niftilib would read the last bytes
         * (and wraps offsets past 2 GiB), in .nii and .nii.gz alike */
        static const double past[] = {400.0, 2147483648.0, 1099511627776.0};
        for (int k = 0; k < 3; k++) {
            char name[64];
            f2 = make_nifti(&s, "abcdefghijklmnopqrstuvwx", 24, &n);
            put_f32(f2, 108, past[k], 0);
            snprintf(name, sizeof name, "voxpast%d.nii", k);
            p = tp(name);
            write_file(p, f2, n);
            expect_fail(p, SC_EFORMAT, "lies past the end of the file");
            if (k > 0) {
                size_t gn;
                unsigned char *g = tu_gzip(f2, n, &gn);
                snprintf(name, sizeof name, "voxpast%d.nii.gz", k);
                p = tp(name);
                write_file(p, g, gn);
                expect_fail(p, SC_EFORMAT, "vox_offset=");
                free(g);
            }
            free(f2);
        }
    }

    /* not NIfTI at all */
    s = nii_default(1, SC_U8);
    s.magic_bad = 1;
    expect_fail(write_nifti("magic.nii", &s, SC_U8, 0), SC_EFORMAT, "magic");
    s.version = 2;
    expect_fail(write_nifti("magic2.nii", &s, SC_U8, 0), SC_EFORMAT, "magic");
    {
        char junk[400];
        memset(junk, 'x', sizeof junk);
        write_file(tp("junk.nii"), junk, sizeof junk);
        expect_fail(tp("junk.nii"), SC_EFORMAT, "sizeof_hdr");
        write_file(tp("empty.nii"), junk, 0);
        expect_fail(tp("empty.nii"), SC_EFORMAT, "too short");
        write_file(tp("notgz.nii.gz"), junk, sizeof junk);
        expect_fail(tp("notgz.nii.gz"), SC_EFORMAT, NULL);
    }

    /* missing, unreadable, a directory */
    expect_fail(tp("missing.nii"), SC_EIO, "cannot open");
    expect_fail(tp("missing.nii.gz"), SC_EIO, "cannot open");
    mkdir(tp("dir.nii"), 0777);
    expect_fail(tp("dir.nii"), SC_EIO, "directory");
    if (geteuid() != 0) {   /* root reads anything */
        p = write_nifti("noperm.nii", &s, SC_U8, 0);
        chmod(p, 0);
        expect_fail(p, SC_EIO, "cannot open");
        chmod(p, 0644);
    }
}

/* ---- VolPack .den ---------------------------------------------------- */

static size_t make_den(unsigned char *b, int big, int version, int nx,
                       int ny, int nz, long map_length)
{
    int16_t sh[29];
    memset(sh, 0, sizeof sh);
    sh[0] = (int16_t)version;
    for (int a = 0; a < 3; a++) {
        int len = a == 0 ? nx : a == 1 ? ny : nz;
        sh[4 + a] = sh[13 + a] = sh[22 + a] = (int16_t)(len - 1);
        sh[7 + a] = sh[16 + a] = sh[25 + a] = (int16_t)len;
    }
    for (int i = 0; i < 29; i++) {
        uint16_t u = (uint16_t)sh[i];
        b[2 * i + (big ? 1 : 0)] = (unsigned char)(u & 0xff);
        b[2 * i + (big ? 0 : 1)] = (unsigned char)(u >> 8);
    }
    for (int k = 0; k < 4; k++)
        b[58 + (big ? 3 - k : k)] =
            (unsigned char)(((unsigned long)map_length >> (8 * k)) & 0xff);
    return 62;
}

static void test_den(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    unsigned char b[62 + 24];
    const char *p;
    sc_volume *v;
    void *data = make_data(SC_U8, 24, 0, 0);

    for (int big = 0; big <= 1; big++) {
        make_den(b, big, 1, 4, 3, 2, 24);
        memcpy(b + 62, data, 24);
        p = tp(big ? "big.den" : "little.den");
        write_file(p, b, sizeof b);
        if ((v = load_ok(p, NULL))) {
            check_values(p, v, d3, SC_U8, 1, 0, 0);
            check_spacing(p, v, 1, 1, 1);
            CHECK(strcmp(v->format, "den") == 0, "den format %s", v->format);
            sc_volume_destroy(&v);
        }
    }
    make_den(b, 0, 1, 4, 3, 2, 24);
    memcpy(b + 62, data, 24);
    p = tp("trunc.den");
    write_file(p, b, sizeof b - 1);
    expect_fail(p, SC_EFORMAT, "truncated");
    p = tp("short.den");
    write_file(p, b, 40);
    expect_fail(p, SC_EFORMAT, "too short");
    make_den(b, 0, 7, 4, 3, 2, 24);
    p = tp("version.den");
    write_file(p, b, sizeof b);
    expect_fail(p, SC_EFORMAT, "map_version");
    make_den(b, 0, 1, 4, 3, 2, 25);
    p = tp("length.den");
    write_file(p, b, sizeof b);
    expect_fail(p, SC_EFORMAT, "map_length=25, expected 24");
    make_den(b, 1, 1, 0, 3, 2, 0);
    p = tp("zero.den");
    write_file(p, b, sizeof b);
    expect_fail(p, SC_EFORMAT, "map_len[0]=0");
    make_den(b, 0, 1, 4, -3, 2, -24);
    p = tp("neg.den");
    write_file(p, b, sizeof b);
    expect_fail(p, SC_EFORMAT, "map_len[1]=-3");
    make_den(b, 0, 1, 100, 100, 100, 1000000);
    p = tp("big.den");
    write_file(p, b, 62);
    expect_fail(p, SC_EFORMAT, "truncated");
    expect_fail(tp("missing.den"), SC_EIO, "cannot open");
    free(data);
}

/* ---- raw ------------------------------------------------------------- */

static void test_raw(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    char name[64], spec[64];
    sc_load_options o = {0};
    sc_volume *v;
    const char *p;

    for (int ti = 0; ti < NTYPES; ti++)
        for (int big = 0; big <= 1; big++) {
            sc_dtype t = all_types[ti];
            size_t es = sc_dtype_size(t);
            void *data = make_data(t, 24, 0, big && es > 1);
            unsigned char *file = calloc(1, 24 * es + 16);
            memcpy(file + 16, data, 24 * es);
            snprintf(name, sizeof name, "r_%s_%s.bin", sc_dtype_name(t),
                     big ? "be" : "le");
            p = tp(name);
            write_file(p, file, 24 * es + 16);
            snprintf(spec, sizeof spec, "4x3x2:%s%s", sc_dtype_name(t),
                     big ? (ti % 2 ? ":big" : ":be")
                         : (ti % 2 ? ":little" : ""));
            o.raw = spec;
            o.raw_offset = 16;
            if ((v = load_ok(p, &o))) {
                check_values(name, v, d3, t, 1, 0, 0);
                check_spacing(name, v, 1, 1, 1);
                CHECK(strcmp(v->format, "raw") == 0, "raw format %s",
                      v->format);
                sc_volume_destroy(&v);
            }
            /* without the offset the file is 16 bytes longer than needed:
             * fine, but without an offset of 17 it is too short */
            o.raw_offset = 17;
            expect_fail_opts(p, &o, SC_EFORMAT, "file has", "expected");
            free(file);
            free(data);
        }

    /* short file: exact message */
    {
        char want[64];
        p = tp("short.raw");
        write_file(p, "0123456789", 10);
        o.raw = "2x2x2:uint16";
        o.raw_offset = 0;
        snprintf(want, sizeof want, "file has 10 bytes, expected 16");
        expect_fail_opts(p, &o, SC_EFORMAT, want, NULL);
        o.raw_offset = -1;
        expect_fail_opts(p, &o, SC_EINVAL, "--raw-offset", NULL);
        o.raw_offset = 0;
    }
    /* bad specs: named in the message, status EINVAL */
    {
        static const struct { const char *spec, *sub; } bad[] = {
            {"10x10", "expected NXxNYxNZ:TYPE"},
            {"0x1x1:uint8", "NX=0, expected 1..65535"},
            {"1x70000x1:uint8", "NY=70000, expected 1..65535"},
            {"1x1x99999999999999999999:uint8", "NZ=99999999999999999999"},
            {"10x10x10:foo", "unknown data type 'foo'"},
            {"10x10x10:uint8:middle", "unknown byte order 'middle'"},
            {"10x10x10", "data type is missing"},
            {"10x10x10:", "bad data type"},
            {"-1x1x1:uint8", "expected NXxNYxNZ"},
            {"1x1x1:uint8:le:x", "expected NXxNYxNZ"},
            {"", "expected NXxNYxNZ"},
        };
        p = tp("short.raw");
        for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            o.raw = bad[i].spec;
            expect_fail_opts(p, &o, SC_EINVAL, bad[i].sub, "--raw");
        }
    }
    /* memory limit and missing file */
    o.raw = "64x64x64:uint16";
    o.max_bytes = 100000;
    {
        unsigned char *big = calloc(1, 64 * 64 * 64 * 2);
        write_file(tp("big.raw"), big, 64 * 64 * 64 * 2);
        free(big);
    }
    expect_fail_opts(tp("big.raw"), &o, SC_ELIMIT, "memory limit", NULL);
    o.max_bytes = 0;
    o.raw = "4x3x2:uint8";
    expect_fail_opts(tp("missing.raw"), &o, SC_EIO, "cannot open", NULL);
    expect_fail_opts(io_tmpdir(), &o, SC_EIO, "directory", NULL);
    /* --raw wins over the extension */
    write_file(tp("raw.nii"), "abcdefghijklmnopqrstuvwx", 24);
    if ((v = load_ok(tp("raw.nii"), &o))) {
        CHECK(strcmp(v->format, "raw") == 0, "--raw must override .nii");
        CHECK(sc_volume_value(v, 3, 2, 1) == 'x', "raw last voxel");
        sc_volume_destroy(&v);
    }
}

/* ---- dispatcher -------------------------------------------------------- */

static void test_dispatch(void)
{
    sc_volume *v;
    sc_context ctx = {0};
    nii s = nii_default(1, SC_U8);
    const char *p;

    expect_fail(tp("volume.foo"), SC_EUNSUPPORTED, ".nii.gz");
    expect_fail(tp("volume.foo"), SC_EUNSUPPORTED, "--raw");
    expect_fail(tp("noext"), SC_EUNSUPPORTED, "unknown file type");
    CHECK(sc_volume_load(&ctx, NULL, NULL, &v) == SC_EINVAL && !v,
          "NULL path");
    /* case-insensitive extensions; opts NULL */
    p = write_nifti("UPPER.NII", &s, SC_U8, 0);
    if ((v = load_ok(p, NULL)))
        sc_volume_destroy(&v);
    p = write_nifti("UPPER.NII.GZ", &s, SC_U8, 1);
    if ((v = load_ok(p, NULL)))
        sc_volume_destroy(&v);
    /* niftilib refuses mixed case (and would print about it) */
    p = write_nifti("mixed.Nii.Gz", &s, SC_U8, 1);
    expect_fail(p, SC_EUNSUPPORTED, "mixed case");

    /* demo phantoms */
    if ((v = load_ok("demo:shepp-logan:16", NULL))) {
        CHECK(v->dim[0] == 16 && v->dim[1] == 16 && v->dim[2] == 16,
              "demo dims %lld", (long long)v->dim[0]);
        CHECK(strcmp(v->format, "demo") == 0, "demo format '%s'", v->format);
        CHECK(v->vmax > v->vmin, "demo range %g..%g", v->vmin, v->vmax);
        sc_volume_destroy(&v);
    }
    if ((v = load_ok("demo:marschner-lobb:8", NULL)))
        sc_volume_destroy(&v);
    if ((v = load_ok("demo", NULL))) {
        CHECK(v->dim[0] == 128, "plain demo dims %lld",
              (long long)v->dim[0]);
        sc_volume_destroy(&v);
    }
    expect_fail("demo:nosuch", SC_EINVAL, "nosuch");
    expect_fail("demo:shepp-logan:abc", SC_EINVAL, "abc");
    expect_fail("demo:shepp-logan:1", SC_EINVAL, NULL);
    {
        sc_load_options o = {0};
        o.max_bytes = 1000;
        expect_fail_opts("demo:shepp-logan:64", &o, SC_ELIMIT, "memory", NULL);
    }

    CHECK(sc_default_max_bytes() >= ((size_t)256 << 20),
          "default max bytes %zu", sc_default_max_bytes());
}

/* ---- never crash: every truncation and random corruption --------------- */

static uint32_t rng = 12345;
static uint32_t next_rand(void)
{
    rng = rng * 1664525u + 1013904223u;
    return rng >> 8;
}

static void sweep(const char *what, const char *name, const unsigned char *good,
                  size_t n, const sc_load_options *o)
{
    const char *p = tp(name);
    unsigned char *b = malloc(n);
    int bad_msgs = 0;
    for (size_t len = 0; len <= n + 600; len++) {
        int mode = len <= n ? 0 : 1;   /* then random corruption */
        size_t m = len <= n ? len : n;
        sc_context ctx = {0};
        sc_volume *v = NULL;
        int rc;
        memcpy(b, good, m);
        if (mode) {
            int flips = 1 + (int)(next_rand() % 4);
            for (int f = 0; f < flips; f++) {
                size_t at = next_rand() % (n < 600 ? n : 600);
                b[at] = (unsigned char)next_rand();
            }
        }
        write_file(p, b, m);
        rc = sc_volume_load(&ctx, p, o, &v);
        if (rc == SC_OK) {
            CHECK(v != NULL, "%s: OK without a volume", what);
            if (v)
                CHECK(sc_volume_validate(&ctx, v) == SC_OK, "%s: invalid "
                      "volume accepted", what);
            sc_volume_destroy(&v);
        } else if (!strstr(ctx.msg, p) || strchr(ctx.msg, '\n') ||
                   ctx.code != rc) {
            if (!bad_msgs++)
                CHECK(0, "%s: length %zu: bad message '%s'", what, m,
                      ctx.msg);
        }
    }
    free(b);
}

static void test_sweep(void)
{
    sc_load_options o = {0};
    unsigned char *file, *gz;
    size_t n, gn;
    void *data = make_data(SC_I16, 24, 0, 0);
    nii s = nii_default(1, SC_I16);
    o.max_bytes = 1 << 20;

    file = make_nifti(&s, data, 48, &n);
    sweep("nifti-1", "sweep.nii", file, n, &o);
    gz = tu_gzip(file, n, &gn);
    sweep("nifti-1 gz", "sweep.nii.gz", gz, gn, &o);
    free(gz);
    free(file);
    s = nii_default(2, SC_I16);
    file = make_nifti(&s, data, 48, &n);
    sweep("nifti-2", "sweep2.nii", file, n, &o);
    free(file);
    {
        const char *h = "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                        "spacings: 0.5 2 1\nendian: little\nencoding: raw\n\n";
        size_t hl = strlen(h);
        file = malloc(hl + 48);
        memcpy(file, h, hl);
        memcpy(file + hl, data, 48);
        sweep("nrrd", "sweep.nrrd", file, hl + 48, &o);
        free(file);
        gz = tu_gzip(data, 48, &gn);
        h = "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
            "endian: little\nencoding: gzip\n\n";
        hl = strlen(h);
        file = malloc(hl + gn);
        memcpy(file, h, hl);
        memcpy(file + hl, gz, gn);
        sweep("nrrd gz", "sweep_gz.nrrd", file, hl + gn, &o);
        free(file);
        free(gz);
    }
    {
        unsigned char b[62 + 24];
        make_den(b, 0, 1, 4, 3, 2, 24);
        memcpy(b + 62, data, 24);
        sweep("den", "sweep.den", b, sizeof b, &o);
    }
    free(data);
}

/* ---- the real data files ---------------------------------------------- */

static int test_real(void)
{
    int missing = 0;
    sc_volume *v;
    if (access(CH2, R_OK) == 0) {
        if ((v = load_ok(CH2, NULL))) {
            CHECK(v->dim[0] == 181 && v->dim[1] == 217 && v->dim[2] == 181,
                  "ch2 dims %lldx%lldx%lld", (long long)v->dim[0],
                  (long long)v->dim[1], (long long)v->dim[2]);
            CHECK(v->type == SC_U8, "ch2 type %s", sc_dtype_name(v->type));
            check_spacing("ch2", v, 1, 1, 1);
            /* the template's voxels span 0..254 (checked with Python) */
            CHECK(v->vmin == 0 && v->vmax == 254, "ch2 range %g..%g",
                  v->vmin, v->vmax);
            CHECK(strcmp(v->format, "nifti1") == 0, "ch2 format %s",
                  v->format);
            CHECK(strcmp(v->orientation, "RAS") == 0, "ch2 orientation '%s'",
                  v->orientation);
            sc_volume_destroy(&v);
        }
        /* a 4-D index past the end of a 3-D file */
        {
            sc_load_options o = {0};
            o.volume_index = 1;
            expect_fail_opts(CH2, &o, SC_EINVAL, "--volume 1", NULL);
            o.volume_index = 0;
            o.max_bytes = 1 << 20;
            expect_fail_opts(CH2, &o, SC_ELIMIT, "181x217x181", NULL);
        }
    } else {
        printf("missing %s (package mricron-data)\n", CH2);
        missing = 1;
    }
    if (access(BRAINSMALL, R_OK) == 0) {
        if ((v = load_ok(BRAINSMALL, NULL))) {
            CHECK(v->dim[0] == 128 && v->dim[1] == 128 && v->dim[2] == 84,
                  "brainsmall dims %lldx%lldx%lld", (long long)v->dim[0],
                  (long long)v->dim[1], (long long)v->dim[2]);
            CHECK(v->type == SC_U8 && v->vmax > v->vmin,
                  "brainsmall type/range");
            sc_volume_destroy(&v);
        }
    } else {
        printf("missing %s (package libvolpack1-dev)\n", BRAINSMALL);
        missing = 1;
    }
    return missing;
}

/* ---- main --------------------------------------------------------------- */

int main(void)
{
    int missing;

    if (io_begin("io") != 0)
        return 1;
    test_nifti_types();
    printf("nifti types done (%d checks, %d failures)\n", io_checks,
           io_failures);
    test_nifti_features();
    printf("nifti features done (%d checks, %d failures)\n", io_checks,
           io_failures);
    test_nifti_bad();
    printf("nifti bad inputs done (%d checks, %d failures)\n", io_checks,
           io_failures);
    test_den();
    printf("den done (%d checks, %d failures)\n", io_checks, io_failures);
    test_raw();
    printf("raw done (%d checks, %d failures)\n", io_checks, io_failures);
    test_dispatch();
    printf("dispatch done (%d checks, %d failures)\n", io_checks,
           io_failures);
    test_sweep();
    printf("truncation/corruption sweep done (%d checks, %d failures)\n",
           io_checks, io_failures);
    missing = test_real();
    printf("real data done (%d checks, %d failures)\n", io_checks,
           io_failures);
    if (io_end() != 0)
        return 1;
    if (missing) {
        if (getenv("CI")) {
            printf("FAIL: data files missing and CI is set\n");
            return 1;
        }
        printf("SKIP: data files missing\n");
        return 77;
    }
    return 0;
}
