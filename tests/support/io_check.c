/* The volume readers' tests' support (see io_check.h). */
#include "io_check.h"
#include "testutil.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int io_checks, io_failures;

static char tmpdir[1024];

/* ---- scratch files ------------------------------------------------------ */

const char *tp(const char *name)
{
    static char bufs[8][1200];
    static int next;
    char *b = bufs[next++ & 7];
    snprintf(b, sizeof bufs[0], "%s/%s", tmpdir, name);
    return b;
}

void write_file(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL, "cannot create %s", path);
    if (!f)
        return;
    CHECK(fwrite(data, 1, n, f) == n, "cannot write %s", path);
    fclose(f);
}

void write_gz(const char *path, const void *data, size_t n)
{
    size_t gn;
    unsigned char *g = tu_gzip(data, n, &gn);
    CHECK(g != NULL, "gzip failed");
    if (g)
        write_file(path, g, gn);
    free(g);
}

/* ---- values of every type ------------------------------------------- */

const sc_dtype all_types[NTYPES] = {SC_U8, SC_I8, SC_U16, SC_I16,
                                   SC_I32, SC_F32, SC_F64};

/* Stored value of voxel i for type t, inside the type's range and with
 * both signs for signed types. */
double io_gen(sc_dtype t, size_t i)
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

void io_put(void *buf, sc_dtype t, size_t i, double v)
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

void io_swap(void *buf, size_t n, size_t es)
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
void *make_data(sc_dtype t, size_t n, double base, int swap)
{
    size_t es = sc_dtype_size(t);
    void *buf = malloc(n * es);
    for (size_t i = 0; i < n; i++)
        io_put(buf, t, i, io_gen(t, i) + base);
    if (swap)
        io_swap(buf, n, es);
    return buf;
}

/* Checks a loaded volume's dims, type and every value against gen(). */
void check_values(const char *what, const sc_volume *v,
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
                double s = io_gen(t, (size_t)idx) + base;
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

void check_spacing(const char *what, const sc_volume *v, double sx,
                          double sy, double sz)
{
    CHECK(fabs(v->spacing[0] - sx) < 1e-6 && fabs(v->spacing[1] - sy) < 1e-6 &&
              fabs(v->spacing[2] - sz) < 1e-6,
          "%s: spacing %g %g %g, expected %g %g %g", what, v->spacing[0],
          v->spacing[1], v->spacing[2], sx, sy, sz);
}

/* Loads and expects failure with `code` and a message containing the file
 * name and `sub` (and sub2 when non-NULL), on one line. */
void expect_fail_opts(const char *path, const sc_load_options *o,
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

void expect_fail(const char *path, int code, const char *sub)
{
    expect_fail_opts(path, NULL, code, sub, NULL);
}

sc_volume *load_ok(const char *path, const sc_load_options *o)
{
    sc_context ctx = {0};
    sc_volume *v = NULL;
    int rc = sc_volume_load(&ctx, path, o, &v);
    CHECK(rc == SC_OK && v, "%s: load failed: %s", path, ctx.msg);
    return rc == SC_OK ? v : NULL;
}

/* ---- the run: scratch folder and captured stderr ------------------------ */

static char errlog[1200];
static int saved_fd2 = -1;

const char *io_tmpdir(void) { return tmpdir; }

int io_begin(const char *sub)
{
    const char *env = getenv("SC_TEST_TMP");
    int fd;

    snprintf(tmpdir, sizeof tmpdir, "%s/%s", env && *env ? env : "/tmp/sc_test",
             sub);
    if (tu_mkdir_p(tmpdir) != 0) {
        printf("FAIL: cannot create %s: %s\n", tmpdir, strerror(errno));
        return 1;
    }
    setvbuf(stdout, NULL, _IONBF, 0);

    /* Libraries must never print: capture fd 2 while they run. */
    snprintf(errlog, sizeof errlog, "%s/stderr.log", tmpdir);
    fflush(stderr);
    saved_fd2 = dup(2);
    fd = open(errlog, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (saved_fd2 < 0 || fd < 0 || dup2(fd, 2) < 0) {
        printf("FAIL: cannot capture stderr in %s\n", errlog);
        return 1;
    }
    close(fd);
    printf("(stderr of the loaders goes to %s)\n", errlog);
    return 0;
}

int io_end(void)
{
    struct stat st;

    fflush(stderr);
    dup2(saved_fd2, 2);
    close(saved_fd2);
    if (stat(errlog, &st) == 0 && st.st_size > 0) {
        FILE *f = fopen(errlog, "r");
        char line[512];
        io_failures++;
        printf("FAIL: the library printed %lld bytes on stderr:\n",
               (long long)st.st_size);
        for (int i = 0; f && i < 10 && fgets(line, sizeof line, f); i++)
            printf("  | %s", line);
        if (f)
            fclose(f);
    }
    printf("%d checks, %d failures\n", io_checks, io_failures);
    return io_failures ? 1 : 0;
}
