/* The built-in phantoms: sizes, types, ranges, known values, symmetry, an
 * exhaustive check of the fast Shepp–Logan row evaluation against a naive
 * per-voxel evaluation, and the exact error messages. */
#include <shearcast/io.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"


static const double PI = 3.14159265358979323846;

static double coord(int64_t i, int64_t n)
{
    return (double)(2 * i - (n - 1)) / (double)(n - 1);
}

static int u8_of(double v)
{
    if (!(v > 0.0)) return 0;
    if (v >= 1.0) return 255;
    return (int)floor(255.0 * v + 0.5);
}

static int at(const sc_volume *v, int64_t i, int64_t j, int64_t k)
{
    return ((const uint8_t *)v->data)[i + v->dim[0] * (j + v->dim[1] * k)];
}

/* Voxel nearest to the point (x,y,z) of [-1,1]³. */
static int at_point(const sc_volume *v, double x, double y, double z)
{
    int64_t n = v->dim[0];
    int64_t i = (int64_t)floor((x + 1.0) * (double)(n - 1) / 2.0 + 0.5);
    int64_t j = (int64_t)floor((y + 1.0) * (double)(n - 1) / 2.0 + 0.5);
    int64_t k = (int64_t)floor((z + 1.0) * (double)(n - 1) / 2.0 + 0.5);
    return at(v, i, j, k);
}

/* The phantom's definition, restated: A, a, b, c, x0, y0, z0, phi. */
static const double ellipsoids[10][8] = {
    {1.0, 0.6900, 0.920, 0.810, 0.00, 0.0000, 0.00, 0.0},
    {-0.8, 0.6624, 0.874, 0.780, 0.00, -0.0184, 0.00, 0.0},
    {-0.2, 0.1100, 0.310, 0.220, 0.22, 0.0000, 0.00, -18.0},
    {-0.2, 0.1600, 0.410, 0.280, -0.22, 0.0000, 0.00, 18.0},
    {0.1, 0.2100, 0.250, 0.410, 0.00, 0.3500, -0.15, 0.0},
    {0.1, 0.0460, 0.046, 0.050, 0.00, 0.1000, 0.25, 0.0},
    {0.1, 0.0460, 0.046, 0.050, 0.00, -0.1000, 0.25, 0.0},
    {0.1, 0.0460, 0.023, 0.050, -0.08, -0.6050, 0.00, 0.0},
    {0.1, 0.0230, 0.023, 0.020, 0.00, -0.6060, 0.00, 0.0},
    {0.1, 0.0230, 0.046, 0.020, 0.06, -0.6050, 0.00, 0.0},
};

/* Every voxel against the naive sum over all ellipsoids (same arithmetic
 * as the library's membership test): catches rows or ranges the fast path
 * skips.  Returns the number of voxels that differ. */
static long naive_shepp_logan_diff(const sc_volume *v)
{
    int64_t n = v->dim[0];
    long bad = 0;
    for (int64_t k = 0; k < n; k++)
        for (int64_t j = 0; j < n; j++)
            for (int64_t i = 0; i < n; i++) {
                double sum = 0.0;
                for (int e = 0; e < 10; e++) {
                    const double *E = ellipsoids[e];
                    double cs = cos(E[7] * PI / 180.0),
                           sn = sin(E[7] * PI / 180.0);
                    double dx = coord(i, n) - E[4], dy = coord(j, n) - E[5];
                    double dz = (coord(k, n) - E[6]) / E[3];
                    double p = (dx * cs + dy * sn) / E[1];
                    double q = (-dx * sn + dy * cs) / E[2];
                    if (p * p + q * q + dz * dz <= 1.0)
                        sum += E[0];
                }
                if (u8_of(sum) != at(v, i, j, k)) {
                    if (bad < 5)
                        fprintf(stderr, "  voxel (%lld,%lld,%lld): %d, "
                                "naive %d\n", (long long)i, (long long)j,
                                (long long)k, at(v, i, j, k), u8_of(sum));
                    bad++;
                }
            }
    return bad;
}

static double marschner_lobb(double x, double y, double z)
{
    double r = sqrt(x * x + y * y);
    double rr = cos(2.0 * PI * 6.0 * cos(PI * r / 2.0));
    return (1.0 - sin(PI * z / 2.0) + 0.25 * (1.0 + rr)) / (2.0 * 1.25);
}

static void check_common(const sc_volume *v, int64_t n, const char *name)
{
    TU_CHECK(v->dim[0] == n && v->dim[1] == n && v->dim[2] == n,
          "%s %lld: dims %lldx%lldx%lld", name, (long long)n,
          (long long)v->dim[0], (long long)v->dim[1], (long long)v->dim[2]);
    TU_CHECK(v->type == SC_U8, "%s: type %s", name, sc_dtype_name(v->type));
    TU_CHECK(strcmp(v->format, "demo") == 0, "%s: format '%s'", name, v->format);
    TU_CHECK(v->spacing[0] == 1.0 && v->spacing[1] == 1.0 && v->spacing[2] == 1.0,
          "%s: spacing %g %g %g", name, v->spacing[0], v->spacing[1],
          v->spacing[2]);
    TU_CHECK(v->slope == 1.0 && v->inter == 0.0, "%s: scaling %g %g", name,
          v->slope, v->inter);
    TU_CHECK(v->vmin >= 0.0 && v->vmax <= 255.0 && v->vmin <= v->vmax,
          "%s: range %g..%g", name, v->vmin, v->vmax);
    TU_CHECK(sc_volume_validate(NULL, v) == SC_OK, "%s: validate", name);
}

/* The phantom name at n³ with the checks every phantom passes; NULL (a
 * failed check) when it cannot be made. */
static sc_volume *make_checked(const char *name, int64_t n)
{
    sc_context ctx = {0};
    sc_volume *v = NULL;
    int rc = sc_phantom_create(&ctx, name, n, 0, &v);
    TU_CHECK(rc == SC_OK, "%s %lld: rc %d: %s", name, (long long)n, rc, ctx.msg);
    if (rc)
        return NULL;
    check_common(v, n, name);
    return v;
}

static void test_shepp_logan(int64_t n)
{
    sc_volume *v = make_checked("shepp-logan", n);
    if (!v)
        return;
    /* Corners are outside the head. */
    TU_CHECK(at(v, 0, 0, 0) == 0 && at(v, n - 1, n - 1, n - 1) == 0,
          "corners %d %d", at(v, 0, 0, 0), at(v, n - 1, n - 1, n - 1));
    if (n <= 64) {
        long bad = naive_shepp_logan_diff(v);
        TU_CHECK(bad == 0, "n=%lld: %ld voxels differ from the naive sum",
              (long long)n, bad);
    }
    if (n >= 64) {
        int skull = at_point(v, 0.0, 0.89, 0.0);
        int brain = at_point(v, 0.0, -0.3, -0.5);
        int ventricle = at_point(v, 0.22, 0.0, 0.0);
        int ventricle2 = at_point(v, -0.22, 0.0, 0.0);
        int tumour = at_point(v, 0.0, 0.1, 0.25);
        TU_CHECK(skull == 255, "n=%lld: skull %d, expected 255", (long long)n,
              skull);
        TU_CHECK(brain == 51, "n=%lld: brain %d, expected 51", (long long)n,
              brain);
        TU_CHECK(skull > brain, "skull %d not brighter than brain %d", skull,
              brain);
        TU_CHECK(ventricle == 0 && ventricle2 == 0, "ventricles %d %d",
              ventricle, ventricle2);
        TU_CHECK(tumour >= 76 && tumour <= 77, "tumour %d, expected 76..77",
              tumour);
        TU_CHECK(v->vmin == 0.0 && v->vmax == 255.0, "range %g..%g", v->vmin,
              v->vmax);
    }
    /* The skull (the only voxels at 255: inside the outer ellipsoid and
     * outside the inner one) is made of ellipsoids centred in z, so it is
     * exactly mirror-symmetric in z. */
    {
        long asym = 0;
        for (int64_t k = 0; k < n; k++)
            for (int64_t j = 0; j < n; j++)
                for (int64_t i = 0; i < n; i++)
                    if ((at(v, i, j, k) == 255) !=
                        (at(v, i, j, n - 1 - k) == 255))
                        asym++;
        TU_CHECK(asym == 0, "skull not symmetric in z: %ld voxels", asym);
    }
    sc_volume_destroy(&v);
    TU_CHECK(v == NULL, "destroy did not clear the pointer");
}

static void test_marschner_lobb(int64_t n)
{
    long asym = 0, mirror = 0, off = 0;
    sc_volume *v = make_checked("marschner-lobb", n);
    if (!v)
        return;
    for (int64_t k = 0; k < n; k++)
        for (int64_t j = 0; j < n; j++)
            for (int64_t i = 0; i < n; i++) {
                int a = at(v, i, j, k);
                if (a != at(v, j, i, k)) asym++;
                if (a != at(v, n - 1 - i, j, k)) mirror++;
                if (abs(a - u8_of(marschner_lobb(coord(i, n), coord(j, n),
                                                 coord(k, n)))) > 1)
                    off++;
            }
    TU_CHECK(asym == 0, "n=%lld: %ld voxels break x<->y symmetry",
          (long long)n, asym);
    TU_CHECK(mirror == 0, "n=%lld: %ld voxels break x -> -x symmetry",
          (long long)n, mirror);
    TU_CHECK(off == 0, "n=%lld: %ld voxels differ from the formula by > 1",
          (long long)n, off);
    if (n % 2 == 1) {
        int c = at(v, n / 2, n / 2, n / 2);
        /* rho(0,0,0) = (1 + 0.25*2) / 2.5 = 0.6 */
        TU_CHECK(c == 153, "centre %d, expected 153", c);
    }
    /* z = +1, r = 0: (1 - 1 + 0.5) / 2.5 = 0.2; z = -1: (2 + 0.5)/2.5 = 1 */
    if (n % 2 == 1) {
        TU_CHECK(at(v, n / 2, n / 2, n - 1) == 51, "top %d, expected 51",
              at(v, n / 2, n / 2, n - 1));
        TU_CHECK(at(v, n / 2, n / 2, 0) == 255, "bottom %d, expected 255",
              at(v, n / 2, n / 2, 0));
    }
    if (n >= 33)
        TU_CHECK(v->vmin <= 5.0 && v->vmax >= 250.0, "n=%lld: range %g..%g",
              (long long)n, v->vmin, v->vmax);
    sc_volume_destroy(&v);
}

static void expect_error(const char *name, int64_t n, size_t max_bytes,
                         int code, const char *msg)
{
    sc_context ctx = {0};
    sc_volume *v = (sc_volume *)&ctx;   /* must be reset to NULL */
    int rc = sc_phantom_create(&ctx, name, n, max_bytes, &v);
    TU_CHECK(rc == code, "%s %lld: rc %d, expected %d (%s)", name,
          (long long)n, rc, code, ctx.msg);
    TU_CHECK(ctx.code == code, "ctx.code %d", ctx.code);
    TU_CHECK(v == NULL, "%s %lld: *out not NULL on error", name, (long long)n);
    TU_CHECK(strstr(ctx.msg, msg) != NULL, "message '%s' lacks '%s'", ctx.msg,
          msg);
}

int main(void)
{
    const char *const *names = sc_phantom_names();
    static const int64_t sizes[] = {2, 3, 33, 64, 65};

    TU_CHECK(names && names[0] && strcmp(names[0], "shepp-logan") == 0 &&
              names[1] && strcmp(names[1], "marschner-lobb") == 0 &&
              names[2] == NULL,
          "names list");
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        test_shepp_logan(sizes[s]);
        test_marschner_lobb(sizes[s]);
    }
    test_shepp_logan(128);

    /* n = 0 selects the default 128; NULL name the first phantom. */
    {
        sc_context ctx = {0};
        sc_volume *v = NULL;
        TU_CHECK(sc_phantom_create(&ctx, NULL, 0, 0, &v) == SC_OK, "%s",
              ctx.msg);
        if (v) {
            TU_CHECK(v->dim[0] == 128 && v->dim[2] == 128, "default size %lld",
                  (long long)v->dim[0]);
            sc_volume_destroy(&v);
        }
    }
    /* n = 2: the 8 voxels are the cube's corners, all outside the head. */
    {
        sc_context ctx = {0};
        sc_volume *v = NULL;
        TU_CHECK(sc_phantom_create(&ctx, "shepp-logan", 2, 0, &v) == SC_OK,
              "%s", ctx.msg);
        if (v) {
            TU_CHECK(v->vmin == 0.0 && v->vmax == 0.0, "n=2 range %g..%g",
                  v->vmin, v->vmax);
            sc_volume_destroy(&v);
        }
    }

    expect_error("nope", 64, 0, SC_EINVAL,
                 "unknown phantom 'nope' (expected shepp-logan or "
                 "marschner-lobb)");
    expect_error("", 64, 0, SC_EINVAL, "unknown phantom ''");
    expect_error("Shepp-Logan", 64, 0, SC_EINVAL, "unknown phantom");
    expect_error("shepp-logan", 1, 0, SC_EINVAL,
                 "phantom size 1 is out of range (expected 2..65535, or 0 "
                 "for 128)");
    expect_error("marschner-lobb", -4, 0, SC_EINVAL,
                 "phantom size -4 is out of range (expected 2..65535");
    expect_error("shepp-logan", 65536, 0, SC_EINVAL,
                 "phantom size 65536 is out of range");
    expect_error("shepp-logan", 64, 1000, SC_ELIMIT, "memory limit");
    expect_error("marschner-lobb", 64, 64 * 64 * 64 - 1, SC_ELIMIT,
                 "64x64x64 uint8");
    /* Exactly at the limit is fine. */
    {
        sc_context ctx = {0};
        sc_volume *v = NULL;
        TU_CHECK(sc_phantom_create(&ctx, "marschner-lobb", 64, 64 * 64 * 64,
                                &v) == SC_OK, "at the limit: %s", ctx.msg);
        sc_volume_destroy(&v);
    }

    if (!tu_failures)
        printf("test_phantom: all checks passed\n");
    return tu_exit_status();
}
