/* Volume readers: NIfTI-1/-2, NRRD, VolPack .den, raw and the dispatcher.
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

static int checks, failures;

#define CHECK(cond, ...)                                                     \
    do {                                                                     \
        checks++;                                                            \
        if (!(cond)) {                                                       \
            failures++;                                                      \
            printf("FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);           \
            printf(__VA_ARGS__);                                             \
            putchar('\n');                                                   \
            fflush(stdout);                                                  \
        }                                                                    \
    } while (0)

static char tmpdir[1024];

/* ---- scratch files ------------------------------------------------------ */

static int mkdir_p(const char *path)
{
    char buf[1024];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf)
        return -1;
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++)
        if (buf[i] == '/' || buf[i] == '\0') {
            char c = buf[i];
            buf[i] = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST)
                return -1;
            buf[i] = c;
        }
    return 0;
}

/* A path in the scratch directory; rotating buffers so a few can be live. */
static const char *tp(const char *name)
{
    static char bufs[8][1200];
    static int next;
    char *b = bufs[next++ & 7];
    snprintf(b, sizeof bufs[0], "%s/%s", tmpdir, name);
    return b;
}

static void write_file(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL, "cannot create %s", path);
    if (!f)
        return;
    CHECK(fwrite(data, 1, n, f) == n, "cannot write %s", path);
    fclose(f);
}

static void write_gz(const char *path, const void *data, size_t n)
{
    size_t gn;
    unsigned char *g = tu_gzip(data, n, &gn);
    CHECK(g != NULL, "gzip failed");
    if (g)
        write_file(path, g, gn);
    free(g);
}

/* ---- values of every type ------------------------------------------- */

static const sc_dtype all_types[] = {SC_U8, SC_I8, SC_U16, SC_I16,
                                     SC_I32, SC_F32, SC_F64};
#define NTYPES 7

/* Stored value of voxel i for type t, inside the type's range and with
 * both signs for signed types. */
static double gen(sc_dtype t, size_t i)
{
    switch (t) {
    case SC_U8: return (double)((i * 37 + 5) % 256);
    case SC_I8: return (double)((int)((i * 37) % 256) - 128);
    case SC_U16: return (double)((i * 2731 + 7) % 65536);
    case SC_I16: return (double)((int)((i * 2731) % 65536) - 32768);
    case SC_I32: return (double)((int64_t)i * 123456789 - 1500000000);
    case SC_F32: return (double)i * 0.5 - 3.25;
    case SC_F64: return (double)i / 3.0 - 2.0;
    default: return 0.0;
    }
}

static void put(void *buf, sc_dtype t, size_t i, double v)
{
    switch (t) {
    case SC_U8: ((uint8_t *)buf)[i] = (uint8_t)v; break;
    case SC_I8: ((int8_t *)buf)[i] = (int8_t)v; break;
    case SC_U16: ((uint16_t *)buf)[i] = (uint16_t)v; break;
    case SC_I16: ((int16_t *)buf)[i] = (int16_t)v; break;
    case SC_I32: ((int32_t *)buf)[i] = (int32_t)v; break;
    case SC_F32: ((float *)buf)[i] = (float)v; break;
    case SC_F64: ((double *)buf)[i] = v; break;
    default: break;
    }
}

static void swap_elems(void *buf, size_t n, size_t es)
{
    unsigned char *p = buf;
    for (size_t i = 0; i < n; i++, p += es)
        for (size_t a = 0, b = es - 1; a < b; a++, b--) {
            unsigned char c = p[a];
            p[a] = p[b];
            p[b] = c;
        }
}

/* n voxels of type t from gen(), optionally offset by `base` per voxel
 * (4-D volumes), byte-swapped when `swap`. */
static void *make_data(sc_dtype t, size_t n, double base, int swap)
{
    size_t es = sc_dtype_size(t);
    void *buf = malloc(n * es);
    for (size_t i = 0; i < n; i++)
        put(buf, t, i, gen(t, i) + base);
    if (swap)
        swap_elems(buf, n, es);
    return buf;
}

/* Checks a loaded volume's dims, type and every value against gen(). */
static void check_values(const char *what, const sc_volume *v,
                         const int64_t dim[3], sc_dtype t, double slope,
                         double inter, double base)
{
    double lo = INFINITY, hi = -INFINITY;
    int bad = 0;
    CHECK(v->dim[0] == dim[0] && v->dim[1] == dim[1] && v->dim[2] == dim[2],
          "%s: dims %lldx%lldx%lld", what, (long long)v->dim[0],
          (long long)v->dim[1], (long long)v->dim[2]);
    CHECK(v->type == t, "%s: type %s, expected %s", what,
          sc_dtype_name(v->type), sc_dtype_name(t));
    if (v->dim[0] != dim[0] || v->dim[1] != dim[1] || v->dim[2] != dim[2] ||
        v->type != t)
        return;
    for (int64_t k = 0, idx = 0; k < dim[2]; k++)
        for (int64_t j = 0; j < dim[1]; j++)
            for (int64_t i = 0; i < dim[0]; i++, idx++) {
                double s = gen(t, (size_t)idx) + base;
                double want, got;
                if (t == SC_F32)
                    s = (float)s;
                want = s * slope + inter;
                got = sc_volume_value(v, i, j, k);
                if (fabs(got - want) > 1e-9 * (1 + fabs(want)) && !bad++)
                    CHECK(0, "%s: voxel (%lld,%lld,%lld) = %.17g, expected "
                          "%.17g", what, (long long)i, (long long)j,
                          (long long)k, got, want);
                if (want < lo) lo = want;
                if (want > hi) hi = want;
            }
    CHECK(fabs(v->vmin - lo) <= 1e-9 * (1 + fabs(lo)) &&
              fabs(v->vmax - hi) <= 1e-9 * (1 + fabs(hi)),
          "%s: range %.17g..%.17g, expected %.17g..%.17g", what, v->vmin,
          v->vmax, lo, hi);
}

static void check_spacing(const char *what, const sc_volume *v, double sx,
                          double sy, double sz)
{
    CHECK(fabs(v->spacing[0] - sx) < 1e-6 && fabs(v->spacing[1] - sy) < 1e-6 &&
              fabs(v->spacing[2] - sz) < 1e-6,
          "%s: spacing %g %g %g, expected %g %g %g", what, v->spacing[0],
          v->spacing[1], v->spacing[2], sx, sy, sz);
}

/* Loads and expects failure with `code` and a message containing the file
 * name and `sub` (and sub2 when non-NULL), on one line. */
static void expect_fail_opts(const char *path, const sc_load_options *o,
                             int code, const char *sub, const char *sub2)
{
    sc_context ctx = {0};
    sc_volume *v = (sc_volume *)&ctx;   /* must be set to NULL */
    int rc = sc_volume_load(&ctx, path, o, &v);
    const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    CHECK(rc == code, "%s: status %d (%s), expected %d (%s): %s", base, rc,
          sc_strerror(rc), code, sc_strerror(code), ctx.msg);
    CHECK(ctx.code == rc, "%s: ctx.code %d, returned %d", base, ctx.code, rc);
    CHECK(v == NULL, "%s: *out not NULL on failure", base);
    if (rc == SC_OK && v && v != (sc_volume *)&ctx)
        sc_volume_destroy(&v);
    CHECK(strstr(ctx.msg, path) != NULL, "%s: message does not name the "
          "file: '%s'", base, ctx.msg);
    CHECK(!sub || strstr(ctx.msg, sub) != NULL, "%s: message '%s' lacks "
          "'%s'", base, ctx.msg, sub);
    CHECK(!sub2 || strstr(ctx.msg, sub2) != NULL, "%s: message '%s' lacks "
          "'%s'", base, ctx.msg, sub2);
    CHECK(strchr(ctx.msg, '\n') == NULL, "%s: message has a newline: '%s'",
          base, ctx.msg);
}

static void expect_fail(const char *path, int code, const char *sub)
{
    expect_fail_opts(path, NULL, code, sub, NULL);
}

static sc_volume *load_ok(const char *path, const sc_load_options *o)
{
    sc_context ctx = {0};
    sc_volume *v = NULL;
    int rc = sc_volume_load(&ctx, path, o, &v);
    CHECK(rc == SC_OK && v, "%s: load failed: %s", path, ctx.msg);
    return rc == SC_OK ? v : NULL;
}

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

/* Writes a NIfTI file (gz when the name ends in .gz) with gen() data of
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
    /* volume v of a 4-D file holds gen() + 50*v */
    {
        size_t per = (size_t)(s->dim[1] > 0 ? s->dim[1] : 0) *
                     (size_t)(s->dim[2] > 0 ? s->dim[2] : 0) *
                     (size_t)(s->dim[0] >= 3 && s->dim[3] > 0 ? s->dim[3] : 1);
        size_t es = sc_dtype_size(t);
        data = malloc(nvox * es + 1);
        for (size_t i = 0; i < nvox; i++) {
            double val = gen(t, per ? i % per : 0) +
                         (per ? 50.0 * (double)(i / per) : 0);
            if (t == SC_U8)
                val = fmod(val, 256.0);   /* keep the conversion defined */
            put(data, t, i, val);
        }
        if (s->swap)
            swap_elems(data, nvox, es);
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
                    /* gen() + 50*vi, wrapping like the uint8 store did */
                    sc_volume *w = v;
                    int bad = 0;
                    CHECK(w->dim[0] == 4 && w->dim[1] == 3 && w->dim[2] == 2,
                          "%s: dims", what);
                    for (int64_t i = 0; i < 24 && !bad; i++) {
                        double want =
                            fmod(gen(SC_U8, (size_t)i) + 50.0 * vi, 256.0);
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

    /* zero and negative dims */
    s = nii_default(1, SC_U8);
    s.dim[1] = 0;
    expect_fail(write_nifti("dim0.nii", &s, SC_U8, 0), SC_EFORMAT,
                "dim[1]=0, expected 1..65535");
    s = nii_default(2, SC_U8);
    s.dim[2] = -3;
    expect_fail(write_nifti("dimneg.nii", &s, SC_U8, 0), SC_EFORMAT,
                "dim[2]=-3, expected 1..65535");
    s = nii_default(1, SC_U8);
    s.dim[0] = 9;
    expect_fail(write_nifti("ndim9.nii", &s, SC_U8, 0), SC_EFORMAT,
                "dim[0]=9, expected 1..7");
    s = nii_default(2, SC_U8);
    s.dim[1] = 70000;
    expect_fail(write_nifti("dimbig.nii", &s, SC_U8, 0), SC_EFORMAT,
                "dim[1]=70000, expected 1..65535");
    s = nii_default(2, SC_U8);
    s.dim[0] = 4;
    s.dim[4] = 0;
    expect_fail(write_nifti("dim4zero.nii", &s, SC_U8, 0), SC_EFORMAT,
                "dim[4]=0");
    /* dims whose product overflows 64 bits */
    s = nii_default(2, SC_F64);
    s.dim[0] = 7;
    s.dim[1] = s.dim[2] = s.dim[3] = 65535;
    s.dim[4] = s.dim[5] = (int64_t)1 << 20;
    s.dim[6] = s.dim[7] = 1;
    expect_fail(write_nifti("overflow.nii", &s, SC_F64, 0), SC_EFORMAT,
                "overflows");
    /* 5-D */
    s = nii_default(1, SC_U8);
    s.dim[0] = 5;
    s.dim[5] = 2;
    expect_fail(write_nifti("five.nii", &s, SC_U8, 0), SC_EUNSUPPORTED,
                "dim[5]=2");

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

/* ---- NRRD ---------------------------------------------------------- */

static const char *nrrd_type_name(sc_dtype t)
{
    static const char *names[] = {"uint8", "int8", "uint16", "int16",
                                  "int32", "float", "double"};
    return names[t];
}

/* Writes "header\n\n" + data (gzip'ed for encoding gzip) and returns the
 * path. */
static const char *write_nrrd(const char *name, const char *header,
                              const void *data, size_t n, int gz)
{
    const char *path = tp(name);
    size_t hl = strlen(header), gn = n;
    unsigned char *g = gz ? tu_gzip(data, n, &gn) : NULL;
    unsigned char *b = malloc(hl + gn + 1);
    memcpy(b, header, hl);
    if (gn)
        memcpy(b + hl, gz ? g : data, gn);
    write_file(path, b, hl + gn);
    free(b);
    free(g);
    return path;
}

static void test_nrrd(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    char hdr[1024], name[64];
    sc_volume *v;
    const char *p;

    for (int ti = 0; ti < NTYPES; ti++)
        for (int mode = 0; mode < 4; mode++) {
            /* mode 0: raw little, 1: raw big, 2: gzip, 3: detached .nhdr */
            sc_dtype t = all_types[ti];
            size_t es = sc_dtype_size(t);
            void *data = make_data(t, 24, 0, mode == 1 && es > 1);
            snprintf(hdr, sizeof hdr,
                     "NRRD0004\n# test\ntype: %s\ndimension: 3\n"
                     "sizes: 4 3 2\nspacings: 0.5 2 nan\nendian: %s\n"
                     "encoding: %s\n%s%s%s\n",
                     nrrd_type_name(t), mode == 1 ? "big" : "little",
                     mode == 2 ? "gzip" : "raw",
                     mode == 3 ? "data file: " : "",
                     mode == 3 ? sc_dtype_name(t) : "",
                     mode == 3 ? "_detached.raw\n" : "");
            if (mode == 3) {
                char dn[64];
                snprintf(dn, sizeof dn, "%s_detached.raw", sc_dtype_name(t));
                write_file(tp(dn), data, 24 * es);
                snprintf(name, sizeof name, "n_%s.nhdr", sc_dtype_name(t));
                /* detached header: no blank line + data */
                hdr[strlen(hdr) - 1] = '\0';
                p = write_nrrd(name, hdr, NULL, 0, 0);
            } else {
                snprintf(name, sizeof name, "n%d_%s.nrrd", mode,
                         sc_dtype_name(t));
                p = write_nrrd(name, hdr, data, 24 * es, mode == 2);
            }
            if ((v = load_ok(p, NULL))) {
                check_values(name, v, d3, t, 1.0, 0.0, 0.0);
                check_spacing(name, v, 0.5, 2.0, 1.0);
                CHECK(strcmp(v->format, "nrrd") == 0, "%s: format %s", name,
                      v->format);
                sc_volume_destroy(&v);
            }
            free(data);
        }

    /* space directions give the spacing (vector length) and orientation */
    {
        void *data = make_data(SC_I16, 24, 0, 0);
        p = write_nrrd("dirs.nrrd",
                       "NRRD0005\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                       "space: right-anterior-superior\n"
                       "space directions: (0.5,0,0) (0,-2,0) (0,0.6,-0.8)\n"
                       "space origin: (0,0,0)\n"
                       "endian: little\nencoding: raw\n\n",
                       data, 48, 0);
        if ((v = load_ok(p, NULL))) {
            check_values("dirs", v, d3, SC_I16, 1, 0, 0);
            check_spacing("dirs", v, 0.5, 2.0, 1.0);
            CHECK(strcmp(v->orientation, "RPI") == 0, "dirs: orientation "
                  "'%s', expected RPI", v->orientation);
            sc_volume_destroy(&v);
        }
        /* 2-D and 4-D with a leading axis of 1 */
        p = write_nrrd("flat.nrrd",
                       "NRRD0004\ntype: short\ndimension: 2\nsizes: 6 4\n"
                       "endian: little\nencoding: raw\n\n", data, 48, 0);
        if ((v = load_ok(p, NULL))) {
            static const int64_t d2[3] = {6, 4, 1};
            check_values("2-D nrrd", v, d2, SC_I16, 1, 0, 0);
            sc_volume_destroy(&v);
        }
        p = write_nrrd("comp.nrrd",
                       "NRRD0004\ntype: short\ndimension: 4\nsizes: 1 4 3 2\n"
                       "spacings: nan 1 1 3\nendian: little\nencoding: raw\n"
                       "\n", data, 48, 0);
        if ((v = load_ok(p, NULL))) {
            check_values("4-D nrrd", v, d3, SC_I16, 1, 0, 0);
            check_spacing("4-D nrrd", v, 1, 1, 3);
            sc_volume_destroy(&v);
        }

        /* encodings and skips: ascii (read by teem), line/byte skip of a
         * detached file, byte skip inside gzip, byte skip -1 */
        {
            char h[2048];
            size_t len = (size_t)snprintf(h, sizeof h,
                "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                "encoding: ascii\n\n");
            for (int i = 0; i < 24; i++)
                len += (size_t)snprintf(h + len, sizeof h - len, "%d%c",
                                        (int)gen(SC_I16, (size_t)i),
                                        i % 4 == 3 ? '\n' : ' ');
            p = write_nrrd("ascii.nrrd", h, NULL, 0, 0);
            if ((v = load_ok(p, NULL))) {
                check_values("ascii", v, d3, SC_I16, 1, 0, 0);
                sc_volume_destroy(&v);
            }
        }
        {
            unsigned char buf[16 + 48 + 8];
            memcpy(buf, "skip this line\nABCD", 19);
            memcpy(buf + 19, data, 48);
            write_file(tp("skip.raw"), buf, 19 + 48);
            p = write_nrrd("skip.nhdr",
                           "NRRD0004\ntype: short\ndimension: 3\n"
                           "sizes: 4 3 2\nendian: little\nencoding: raw\n"
                           "line skip: 1\nbyte skip: 4\n"
                           "data file: skip.raw\n", NULL, 0, 0);
            if ((v = load_ok(p, NULL))) {
                check_values("line/byte skip", v, d3, SC_I16, 1, 0, 0);
                sc_volume_destroy(&v);
            }
            memcpy(buf, "0123456789", 10);
            memcpy(buf + 10, data, 48);
            write_file(tp("skipend.raw"), buf, 58);
            p = write_nrrd("skipend.nhdr",
                           "NRRD0004\ntype: short\ndimension: 3\n"
                           "sizes: 4 3 2\nendian: little\nencoding: raw\n"
                           "byte skip: -1\ndata file: skipend.raw\n", NULL,
                           0, 0);
            if ((v = load_ok(p, NULL))) {
                check_values("byte skip -1", v, d3, SC_I16, 1, 0, 0);
                sc_volume_destroy(&v);
            }
            memcpy(buf, "xy", 2);
            memcpy(buf + 2, data, 48);
            p = write_nrrd("gzskip.nrrd",
                           "NRRD0004\ntype: short\ndimension: 3\n"
                           "sizes: 4 3 2\nendian: little\nencoding: gzip\n"
                           "byte skip: 2\n\n", buf, 50, 1);
            if ((v = load_ok(p, NULL))) {
                check_values("gzip byte skip", v, d3, SC_I16, 1, 0, 0);
                sc_volume_destroy(&v);
            }
        }
        /* two concatenated gzip members */
        {
            size_t g1n, g2n;
            const char *h = "NRRD0004\ntype: short\ndimension: 3\n"
                            "sizes: 4 3 2\nendian: little\nencoding: gzip\n\n";
            unsigned char *g1 = tu_gzip(data, 20, &g1n);
            unsigned char *g2 = tu_gzip((unsigned char *)data + 20, 28, &g2n);
            unsigned char *b = malloc(strlen(h) + g1n + g2n);
            memcpy(b, h, strlen(h));
            memcpy(b + strlen(h), g1, g1n);
            memcpy(b + strlen(h) + g1n, g2, g2n);
            p = tp("members.nrrd");
            write_file(p, b, strlen(h) + g1n + g2n);
            if ((v = load_ok(p, NULL))) {
                check_values("gzip members", v, d3, SC_I16, 1, 0, 0);
                sc_volume_destroy(&v);
            }
            free(b);
            free(g1);
            free(g2);
        }
        /* bad ascii data: teem's reader reports it */
        p = write_nrrd("badascii.nrrd",
                       "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                       "encoding: ascii\n\n1 2 3 x\n", NULL, 0, 0);
        expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
        /* corrupt gzip: a valid member header, then a deflate block of
         * the reserved type 3 */
        {
            static const unsigned char bad[] = {
                0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 0x07, 'g', 'a', 'r',
                'b', 'a', 'g', 'e'};
            const char *h = "NRRD0004\ntype: short\ndimension: 3\n"
                            "sizes: 4 3 2\nendian: little\nencoding: gzip\n\n";
            p = write_nrrd("corruptgz.nrrd", h, bad, sizeof bad, 0);
            expect_fail(p, SC_EFORMAT, "gzip data: corrupt stream");
        }

        /* bad: truncated raw, gzip and detached data */
        p = write_nrrd("trunc.nrrd",
                       "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                       "endian: little\nencoding: raw\n\n", data, 47, 0);
        expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
        {
            size_t gn;
            unsigned char *g = tu_gzip(data, 48, &gn);
            const char *h = "NRRD0004\ntype: short\ndimension: 3\n"
                            "sizes: 4 3 2\nendian: little\nencoding: gzip\n\n";
            unsigned char *b = malloc(strlen(h) + gn);
            memcpy(b, h, strlen(h));
            memcpy(b + strlen(h), g, gn);
            p = tp("truncgz.nrrd");
            write_file(p, b, strlen(h) + gn / 2);
            expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
            free(b);
            free(g);
            /* gzip of too little data */
            p = write_nrrd("shortgz.nrrd", h, data, 40, 1);
            expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
        }
        write_file(tp("short_detached.raw"), data, 30);
        p = write_nrrd("truncdet.nhdr",
                       "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                       "endian: little\nencoding: raw\n"
                       "data file: short_detached.raw\n", NULL, 0, 0);
        expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
        p = write_nrrd("nodet.nhdr",
                       "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                       "endian: little\nencoding: raw\n"
                       "data file: no_such_file.raw\n", NULL, 0, 0);
        expect_fail(p, SC_EIO, "cannot open data file 'no_such_file.raw'");
        free(data);
    }

    /* bad headers */
    p = write_nrrd("size0.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
                   "sizes: 0 3 2\nencoding: raw\n\n", "abc", 3, 0);
    expect_fail(p, SC_EFORMAT, "bad NRRD header");
    p = write_nrrd("sizeneg.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
                   "sizes: -4 3 2\nencoding: raw\n\n", "abc", 3, 0);
    expect_fail(p, SC_EFORMAT, "bad NRRD header");
    p = write_nrrd("sizebig.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
                   "sizes: 70000 1 1\nencoding: raw\n\n", "abc", 3, 0);
    expect_fail(p, SC_EFORMAT, "sizes[0]=70000, expected 1..65535");
    p = write_nrrd("overflow.nrrd", "NRRD0004\ntype: double\ndimension: 3\n"
                   "sizes: 4294967296 4294967296 4294967296\nencoding: raw\n"
                   "\n", "abc", 3, 0);
    expect_fail(p, SC_EFORMAT, NULL);
    p = write_nrrd("uint.nrrd", "NRRD0004\ntype: uint32\ndimension: 3\n"
                   "sizes: 1 1 1\nendian: little\nencoding: raw\n\n", "abcd",
                   4, 0);
    expect_fail(p, SC_EUNSUPPORTED, "unsigned int");
    p = write_nrrd("badtype.nrrd", "NRRD0004\ntype: quux\ndimension: 3\n"
                   "sizes: 1 1 1\nencoding: raw\n\n", "a", 1, 0);
    expect_fail(p, SC_EFORMAT, "bad NRRD header");
    p = write_nrrd("d5.nrrd", "NRRD0004\ntype: uint8\ndimension: 5\n"
                   "sizes: 1 1 1 1 1\nencoding: raw\n\n", "a", 1, 0);
    expect_fail(p, SC_EUNSUPPORTED, "dimension 5");
    p = write_nrrd("d4.nrrd", "NRRD0004\ntype: uint8\ndimension: 4\n"
                   "sizes: 2 1 1 2\nencoding: raw\n\n", "abcd", 4, 0);
    expect_fail(p, SC_EUNSUPPORTED, "sizes 2 1 1 2");
    p = write_nrrd("d1.nrrd", "NRRD0004\ntype: uint8\ndimension: 1\n"
                   "sizes: 4\nencoding: raw\n\n", "abcd", 4, 0);
    expect_fail(p, SC_EUNSUPPORTED, "dimension 1");
    p = write_nrrd("spinf.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
                   "sizes: 1 1 1\nspacings: 1 inf 1\nencoding: raw\n\n", "a",
                   1, 0);
    expect_fail(p, SC_EFORMAT, NULL);
    p = write_nrrd("dirinf.nrrd", "NRRD0005\ntype: uint8\ndimension: 3\n"
                   "sizes: 1 1 1\nspace: RAS\n"
                   "space directions: (1,0,0) (0,inf,0) (0,0,1)\n"
                   "encoding: raw\n\n", "a", 1, 0);
    expect_fail(p, SC_EFORMAT, NULL);
    p = write_nrrd("big.nrrd", "NRRD0004\ntype: uint16\ndimension: 3\n"
                   "sizes: 64 64 64\nendian: little\nencoding: raw\n\n", "a",
                   1, 0);
    {
        sc_load_options o = {0};
        o.max_bytes = 100000;
        expect_fail_opts(p, &o, SC_ELIMIT, "memory limit", NULL);
    }
    p = write_nrrd("notnrrd.nrrd", "P5\n2 2\n255\n", "abcd", 4, 0);
    expect_fail(p, SC_EFORMAT, "not a NRRD file");
    expect_fail(tp("missing.nrrd"), SC_EIO, "cannot open");
    expect_fail(tp("missing.nhdr"), SC_EIO, "cannot open");
}

/* ---- hostile NRRD: the header screen and the data-file jail ------------ */

/* A header + data under the jail folder tmpdir/jail (or anywhere). */
static const char *jail_file(const char *name, const char *text, size_t n)
{
    const char *p = tp(name);
    write_file(p, text, n);
    return p;
}

static void test_nrrd_hostile(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    char root[PATH_MAX], jail[1200], *big;
    const char *p;
    sc_load_options jo = {0}, up = {0};
    sc_volume *v;
    size_t n;
    void *data = make_data(SC_I16, 24, 0, 0);
    const char *h16 = "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                      "endian: little\nencoding: raw\n";

    snprintf(jail, sizeof jail, "%s/jail", tmpdir);
    mkdir_p(jail);
    if (!realpath(jail, root)) {
        CHECK(0, "realpath %s: %s", jail, strerror(errno));
        free(data);
        return;
    }
    jo.data_root = root;
    up.attached_only = 1;
    write_file(tp("jail/in.raw"), data, 48);
    write_file(tp("outside.raw"), data, 48);
    write_file(tp("secret.txt"), "0123456789abcdefghijklmnopqrstuvwxyz0123456789ab", 48);

    /* inside the jail: a detached header and its data load */
    {
        char h[512];
        snprintf(h, sizeof h, "%sdata file: in.raw\n", h16);
        p = jail_file("jail/ok.nhdr", h, strlen(h));
        if ((v = load_ok(p, &jo))) {
            check_values("jailed detached", v, d3, SC_I16, 1, 0, 0);
            sc_volume_destroy(&v);
        }
        /* ... but not as an upload */
        expect_fail_opts(p, &up, SC_EFORBIDDEN, "an uploaded NRRD must hold "
                         "its data", NULL);
        /* a subfolder's file, named relatively, is inside */
        mkdir_p(tp("jail/sub"));
        snprintf(h, sizeof h, "%sdata file: ../in.raw\n", h16);
        p = jail_file("jail/sub/up.nhdr", h, strlen(h));
        if ((v = load_ok(p, &jo)))
            sc_volume_destroy(&v);
    }
    /* every way out: teem's field names are case-insensitive, so is the
     * suffix; absolute names, '..', a link out, '-' */
    {
        static const char *const outs[][2] = {
            {"DATA FILE: /etc/passwd\nbyte skip: 3\n", "an absolute path"},
            {"Data File: ../outside.raw\n", "leads out of the data directory"},
            {"datafile: ../outside.raw\n", "leads out of the data directory"},
            {"data file: link.raw\n", "leads out of the data directory"},
            {"data file: -\n", "standard input"},
            {"data file: LIST\nin.raw\n", "several data files"},
            {"data file: SKIPLIST 1\n0 in.raw\n", "several data files"},
            {"data file: in%03d.raw 1 2 1\n", "several data files"},
            {"data file: /%s%s%s%n %d 1 1 1\n", NULL},
        };
        char h[1024], name[64];
        if (symlink(tp("outside.raw"), tp("jail/link.raw")) != 0 && errno != EEXIST)
            CHECK(0, "symlink: %s", strerror(errno));
        for (size_t i = 0; i < sizeof outs / sizeof outs[0]; i++) {
            snprintf(h, sizeof h, "NRRD0004\ntype: uchar\ndimension: 3\n"
                     "sizes: 4 3 2\nencoding: raw\n%s", outs[i][0]);
            snprintf(name, sizeof name, "jail/out%zu.%s", i, i % 2 ? "NHDR" : "nrrd");
            p = jail_file(name, h, strlen(h));
            expect_fail_opts(p, &jo, SC_EFORBIDDEN, outs[i][1], "line 6");
            expect_fail_opts(p, &up, SC_EFORBIDDEN, "must hold its data", NULL);
        }
        /* without a jail (the command line) the user's own files are read,
         * but never several files, nor standard input */
        p = tp("jail/out0.nrrd");
        if ((v = load_ok(p, NULL)))
            sc_volume_destroy(&v);
        expect_fail(tp("jail/out4.nrrd"), SC_EUNSUPPORTED, "standard input");
        expect_fail(tp("jail/out5.NHDR"), SC_EUNSUPPORTED, "several data files");
        expect_fail(tp("jail/out7.NHDR"), SC_EUNSUPPORTED, "several data files");
        /* teem takes this for one file name: no printf format is used */
        expect_fail(tp("jail/out8.nrrd"), SC_EIO, "cannot open data file");
    }
    /* 4100 comment lines before the data file field: still seen */
    {
        size_t cap = 4200 * 16 + 512;
        big = malloc(cap);
        n = (size_t)snprintf(big, cap, "%s", "NRRD0004\n");
        for (int i = 0; i < 4100; i++)
            n += (size_t)snprintf(big + n, cap - n, "# comment %d\n", i);
        n += (size_t)snprintf(big + n, cap - n, "type: uchar\ndimension: 3\n"
                              "sizes: 4 1 1\nencoding: raw\nbyte skip: 3\n"
                              "data file: /etc/passwd\n");
        p = jail_file("jail/long.nrrd", big, n);
        expect_fail_opts(p, &jo, SC_EFORBIDDEN, "an absolute path", "line 4107");
        free(big);
    }
    /* a FIFO as the data file: refused at once, no hang */
    {
        char h[512];
        unlink(tp("jail/fifo.raw"));
        if (mkfifo(tp("jail/fifo.raw"), 0600) == 0) {
            snprintf(h, sizeof h, "%sdata file: fifo.raw\n", h16);
            p = jail_file("jail/fifo.nhdr", h, strlen(h));
            expect_fail_opts(p, &jo, SC_EIO, "not a regular file", NULL);
            expect_fail(p, SC_EIO, "not a regular file");
        }
    }
    /* the screen: long lines (teem's message buffer), binary bytes where
     * the blank line is missing, a header without end, oversized headers */
    {
        static const char *const fields[] = {
            "type: ", "dimension: ", "sizes: ", "spacings: ", "encoding: ",
            "space: ", "space directions: ", "endian: ", "kinds: ", "# ",
            "key:=", "data file: ", "content: ", "line skip: ", "byte skip: ",
            "space origin: ", "measurement frame: ", "centers: ", "labels: ",
            "units: ", "thicknesses: ", "axis mins: ", "old min: ", "bogus: "};
        char name[64];
        size_t cap = 8192;
        big = malloc(cap);
        for (size_t f = 0; f < sizeof fields / sizeof fields[0]; f++)
            for (int len = 400; len <= 1200; len += 400) {
                /* a value of len letters: the line is over the limit from 448 */
                size_t fl = strlen(fields[f]);
                n = (size_t)snprintf(big, cap, "NRRD0005\ndimension: 3\n%s", fields[f]);
                memset(big + n, len % 800 ? 'a' : '(', (size_t)len);
                n += (size_t)len;
                n += (size_t)snprintf(big + n, cap - n, "\ntype: uchar\n"
                                      "sizes: 1 1 1\nencoding: raw\n\nx");
                snprintf(name, sizeof name, "long%zu_%d.nrrd", f, len);
                p = jail_file(name, big, n);
                if (fl + (size_t)len > SC_NRRD_LINE_MAX)
                    expect_fail(p, SC_ELIMIT, "line 3 is longer than 448 bytes");
                else {
                    /* teem may reject it, but with a message, not a crash */
                    sc_context c = {0};
                    v = NULL;
                    if (sc_volume_load(&c, p, NULL, &v) == SC_OK)
                        sc_volume_destroy(&v);
                    CHECK(strchr(c.msg, '\n') == NULL, "%s: '%s'", name, c.msg);
                }
            }
        /* exactly the limit is fine */
        n = (size_t)snprintf(big, cap, "NRRD0004\n#");
        memset(big + n, 'c', SC_NRRD_LINE_MAX - 1);
        n += SC_NRRD_LINE_MAX - 1;
        n += (size_t)snprintf(big + n, cap - n, "\n%s\n", h16 + 9);
        memcpy(big + n, data, 48);
        p = jail_file("limit.nrrd", big, n + 48);
        if ((v = load_ok(p, NULL))) {
            check_values("448-byte line", v, d3, SC_I16, 1, 0, 0);
            sc_volume_destroy(&v);
        }
        /* no blank line: the voxel bytes become "header lines" */
        n = (size_t)snprintf(big, cap, "%s", h16);
        memcpy(big + n, data, 48);
        p = jail_file("noblank.nrrd", big, n + 48);
        expect_fail(p, SC_EFORMAT, "is the blank line before the data missing");
        /* the header ends with the file and names no data file */
        p = jail_file("noend.nrrd", h16, strlen(h16));
        expect_fail(p, SC_EFORMAT, "names no data file");
        /* a NUL inside a line */
        p = jail_file("nul.nrrd", "NRRD0004\ntype: uch\0ar\n\n", 23);
        expect_fail(p, SC_EFORMAT, "holds the byte 0x00");
        /* CR line ends, as teem takes them */
        n = (size_t)snprintf(big, cap, "NRRD0004\r\ntype: short\rdimension: 3\r\n"
                             "sizes: 4 3 2\nendian: little\r\nencoding: raw\r\n\r\n");
        memcpy(big + n, data, 48);
        p = jail_file("crlf.nrrd", big, n + 48);
        if ((v = load_ok(p, NULL))) {
            check_values("CR line ends", v, d3, SC_I16, 1, 0, 0);
            sc_volume_destroy(&v);
        }
        /* two data file fields */
        n = (size_t)snprintf(big, cap, "%sdata file: in.raw\nDATAFILE: in.raw\n", h16);
        p = jail_file("jail/two.nhdr", big, n);
        expect_fail_opts(p, &jo, SC_EFORMAT, "a second data file field", NULL);
        free(big);
        /* over a megabyte of header */
        cap = SC_NRRD_HEADER_MAX + 4096;
        big = malloc(cap);
        n = (size_t)snprintf(big, cap, "NRRD0004\n");
        while (n < (size_t)SC_NRRD_HEADER_MAX + 100)
            n += (size_t)snprintf(big + n, cap - n, "# %60d\n", 0);
        p = jail_file("huge.nrrd", big, n);
        expect_fail(p, SC_ELIMIT, "longer than 1048576 bytes");
        free(big);
    }
    /* ascii and hex data are read by our code: a long ascii token (teem's
     * reader fscanf's it into a 1 KiB buffer) is an error */
    {
        char h[4096];
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: short\ndimension: 3\n"
                             "sizes: 4 3 2\nencoding: ascii\n\n1 2 ");
        memset(h + n, '7', 2000);
        n += 2000;
        p = jail_file("asciilong.nrrd", h, n);
        expect_fail(p, SC_EFORMAT, "longer than 64 characters");
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: uchar\ndimension: 3\n"
                             "sizes: 4 3 2\nencoding: ascii\n\n1,2,3 4\n%s",
                             "5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 300");
        p = jail_file("asciirange.nrrd", h, n);
        expect_fail(p, SC_EFORMAT, "value 23 '300' is not a uint8");
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: short\ndimension: 3\n"
                             "sizes: 4 3 2\nendian: big\nencoding: hex\n\n");
        for (int i = 0; i < 24; i++) {
            uint16_t x = (uint16_t)((int16_t *)data)[i];
            n += (size_t)snprintf(h + n, sizeof h - n, "%02X%02x%s", x >> 8,
                                  x & 255, i % 5 == 4 ? "\n" : " ");
        }
        p = jail_file("hex.nrrd", h, n);
        if ((v = load_ok(p, NULL))) {
            check_values("hex", v, d3, SC_I16, 1, 0, 0);
            sc_volume_destroy(&v);
        }
        h[n - 3] = 'g';
        p = jail_file("badhex.nrrd", h, n);
        expect_fail(p, SC_EFORMAT, "byte 0x67 in hex data");
        p = jail_file("shorthex.nrrd", h, n - 10);
        expect_fail(p, SC_EFORMAT, "of 48 bytes of hex data: truncated");
    }
    /* per-axis fields before "dimension" (teem's parsers leak then) */
    p = jail_file("order.nrrd", "NRRD0004\ncenterings: cell\ndimension: 3\n\n", 40);
    expect_fail(p, SC_EFORMAT, "line 2: 'centerings' before 'dimension'");
    p = jail_file("order2.nrrd", "NRRD0005\ndimension: 3\nspace origin: (0,0,0)\n"
                  "space: RAS\n\n", 56);
    expect_fail(p, SC_EFORMAT, "line 3: 'space origin' before 'space'");
    /* bzip2, read with libbz2: two streams, a byte skip, then corrupt and
     * truncated streams (teem's reader leaked 3.6 MB on a corrupt one) */
    {
        char src[64], h[1024];
        unsigned int bl1 = 600, bl2 = 600;
        char b1[600], b2[600];
        memcpy(src, "zz", 2);
        memcpy(src + 2, data, 48);
        CHECK(BZ2_bzBuffToBuffCompress(b1, &bl1, src, 20, 9, 0, 0) == BZ_OK &&
              BZ2_bzBuffToBuffCompress(b2, &bl2, src + 20, 30, 9, 0, 0) == BZ_OK,
              "bzip2 compress");
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: short\ndimension: 3\n"
                             "sizes: 4 3 2\nendian: little\nencoding: bzip2\n"
                             "byte skip: 2\n\n");
        memcpy(h + n, b1, bl1);
        memcpy(h + n + bl1, b2, bl2);
        p = jail_file("bz.nrrd", h, n + bl1 + bl2);
        if ((v = load_ok(p, NULL))) {
            check_values("bzip2", v, d3, SC_I16, 1, 0, 0);
            sc_volume_destroy(&v);
        }
        h[n + bl1 / 2] ^= 0x55;
        p = jail_file("badbz.nrrd", h, n + bl1 + bl2);
        expect_fail(p, SC_EFORMAT, "bzip2 data: corrupt stream");
        h[n + bl1 / 2] ^= 0x55;
        p = jail_file("shortbz.nrrd", h, n + bl1);
        expect_fail(p, SC_EFORMAT, "bzip2 data: truncated");
    }
    /* a header error after the data file field leaks nothing (ASan) */
    {
        const char *late = "NRRD0004\ndata file: in.raw\ntype: short\n"
                           "dimension: 3\nsizes: 4 x 2\nencoding: raw\n";
        p = jail_file("jail/late.nhdr", late, strlen(late));
    }
    expect_fail_opts(p, &jo, SC_EFORMAT, "bad NRRD header", NULL);
    free(data);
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
    expect_fail_opts(tmpdir, &o, SC_EIO, "directory", NULL);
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
    const char *env = getenv("SC_TEST_TMP");
    char errlog[1200];
    int saved, fd, missing;
    struct stat st;

    snprintf(tmpdir, sizeof tmpdir, "%s/io", env && *env ? env : "/tmp/sc_test");
    if (mkdir_p(tmpdir) != 0) {
        printf("FAIL: cannot create %s: %s\n", tmpdir, strerror(errno));
        return 1;
    }
    setvbuf(stdout, NULL, _IONBF, 0);

    /* Libraries must never print: capture fd 2 while they run. */
    snprintf(errlog, sizeof errlog, "%s/stderr.log", tmpdir);
    fflush(stderr);
    saved = dup(2);
    fd = open(errlog, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (saved < 0 || fd < 0 || dup2(fd, 2) < 0) {
        printf("FAIL: cannot capture stderr in %s\n", errlog);
        return 1;
    }
    close(fd);
    printf("(stderr of the loaders goes to %s)\n", errlog);

    test_nifti_types();
    printf("nifti types done (%d checks, %d failures)\n", checks, failures);
    test_nifti_features();
    printf("nifti features done (%d checks, %d failures)\n", checks, failures);
    test_nifti_bad();
    printf("nifti bad inputs done (%d checks, %d failures)\n", checks,
           failures);
    test_nrrd();
    printf("nrrd done (%d checks, %d failures)\n", checks, failures);
    test_nrrd_hostile();
    printf("hostile nrrd done (%d checks, %d failures)\n", checks, failures);
    test_den();
    printf("den done (%d checks, %d failures)\n", checks, failures);
    test_raw();
    printf("raw done (%d checks, %d failures)\n", checks, failures);
    test_dispatch();
    printf("dispatch done (%d checks, %d failures)\n", checks, failures);
    test_sweep();
    printf("truncation/corruption sweep done (%d checks, %d failures)\n",
           checks, failures);
    missing = test_real();
    printf("real data done (%d checks, %d failures)\n", checks, failures);

    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    if (stat(errlog, &st) == 0 && st.st_size > 0) {
        FILE *f = fopen(errlog, "r");
        char line[512];
        failures++;
        printf("FAIL: the library printed %lld bytes on stderr:\n",
               (long long)st.st_size);
        for (int i = 0; f && i < 10 && fgets(line, sizeof line, f); i++)
            printf("  | %s", line);
        if (f)
            fclose(f);
    }

    printf("%d checks, %d failures\n", checks, failures);
    if (failures)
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
