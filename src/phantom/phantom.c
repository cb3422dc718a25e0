/* src/phantom: the built-in demo volumes (demo:NAME[:N]).
 *
 * Built-in demo volumes: the 3-D Shepp–Logan head and the Marschner–Lobb
 * test signal, both uint8 on n³ voxels.
 *
 * Both are defined on the cube [-1,1]³ with the corner voxel centres on the
 * cube's corners: voxel i sits at (2i-(n-1))/(n-1).  Written that way the
 * numerator is an exact integer, so voxel n-1-i is exactly the mirror image
 * of voxel i and the phantoms' symmetries hold bit for bit.
 */
#include <shearcast/io.h>
#include "core/alloc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PHANTOM_DEFAULT_N 128

static const char *const phantom_names[] = {"shepp-logan", "marschner-lobb",
                                            NULL};

const char *const *sc_phantom_names(void)
{
    return phantom_names;
}

static double coord(int64_t i, int64_t n)
{
    return (double)(2 * i - (n - 1)) / (double)(n - 1);
}

/* round(255*clamp(v,0,1)), halves up: the same rule as the image output so
 * a phantom value of 0.2 is exactly 51. */
static uint8_t quantize(double v)
{
    if (!(v > 0.0))
        return 0;
    if (v >= 1.0)
        return 255;
    return (uint8_t)floor(255.0 * v + 0.5);
}

/* ---- Shepp–Logan ------------------------------------------------------ */

typedef struct ellipsoid {
    double A;              /* additive intensity */
    double a, b, c;        /* semi-axes along x', y', z */
    double x0, y0, z0;     /* centre */
    double phi;            /* rotation about z in degrees */
} ellipsoid;

/* The ten ellipsoids of the 3-D Shepp–Logan phantom (Kak & Slaney's 3-D
 * extension of the 2-D head, axes and centres as in the widely used
 * "modified Shepp–Logan" of phantom3d) with Toft's higher-contrast
 * intensities, so the ventricles and the small tumours are visible instead
 * of differing from the brain by 1–2 %.  Summed values: outside 0, skull
 * 1.0, brain 0.2, ventricles 0.0, the small structures 0.3. */
static const ellipsoid shepp_logan[] = {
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
#define SHEPP_LOGAN_COUNT (sizeof shepp_logan / sizeof shepp_logan[0])

static void make_shepp_logan(sc_volume *vol, double *row)
{
    const int64_t n = vol->dim[0];
    const double pi = 3.14159265358979323846;
    double cs[SHEPP_LOGAN_COUNT], sn[SHEPP_LOGAN_COUNT];
    uint8_t *out = vol->data;

    for (size_t e = 0; e < SHEPP_LOGAN_COUNT; e++) {
        cs[e] = cos(shepp_logan[e].phi * pi / 180.0);
        sn[e] = sin(shepp_logan[e].phi * pi / 180.0);
    }
    for (int64_t k = 0; k < n; k++) {
        double z = coord(k, n);
        for (int64_t j = 0; j < n; j++) {
            double y = coord(j, n);
            memset(row, 0, (size_t)n * sizeof *row);
            for (size_t e = 0; e < SHEPP_LOGAN_COUNT; e++) {
                const ellipsoid *E = &shepp_logan[e];
                double dz = (z - E->z0) / E->c, rem = 1.0 - dz * dz;
                double dy = y - E->y0, ia2 = 1.0 / (E->a * E->a),
                       ib2 = 1.0 / (E->b * E->b);
                double qa, qb, qc, disc, r, ulo, uhi, flo, fhi;
                int64_t ilo, ihi;
                if (rem < 0.0)
                    continue;
                /* The row meets the ellipsoid where the quadratic in
                 * u = x-x0 is <= 0; this only bounds the loop, the exact
                 * membership test below decides each voxel, so rounding
                 * here can never change a value. */
                qa = cs[e] * cs[e] * ia2 + sn[e] * sn[e] * ib2;
                qb = 2.0 * dy * sn[e] * cs[e] * (ia2 - ib2);
                qc = dy * dy * (sn[e] * sn[e] * ia2 + cs[e] * cs[e] * ib2) -
                     rem;
                disc = qb * qb - 4.0 * qa * qc;
                if (disc < 0.0)
                    continue;
                r = sqrt(disc);
                ulo = (-qb - r) / (2.0 * qa);
                uhi = (-qb + r) / (2.0 * qa);
                flo = floor((E->x0 + ulo + 1.0) * (double)(n - 1) / 2.0) - 1.0;
                fhi = ceil((E->x0 + uhi + 1.0) * (double)(n - 1) / 2.0) + 1.0;
                if (fhi < 0.0 || flo > (double)(n - 1))
                    continue;
                ilo = flo < 0.0 ? 0 : (int64_t)flo;
                ihi = fhi > (double)(n - 1) ? n - 1 : (int64_t)fhi;
                for (int64_t i = ilo; i <= ihi; i++) {
                    double dx = coord(i, n) - E->x0;
                    double p = (dx * cs[e] + dy * sn[e]) / E->a;
                    double q = (-dx * sn[e] + dy * cs[e]) / E->b;
                    if (p * p + q * q + dz * dz <= 1.0)
                        row[i] += E->A;
                }
            }
            for (int64_t i = 0; i < n; i++)
                out[i] = quantize(row[i]);
            out += n;
        }
    }
}

/* ---- Marschner–Lobb --------------------------------------------------- */

/* rho(x,y,z) = (1 - sin(pi z/2) + alpha (1 + rho_r(sqrt(x²+y²)))) /
 *              (2 (1 + alpha)),  rho_r(r) = cos(2 pi fM cos(pi r / 2)),
 * fM = 6, alpha = 0.25 (Marschner & Lobb 1994).  The radial term depends
 * only on (x,y) and the other only on z, so both are tabulated once and a
 * voxel costs one addition. */
static int make_marschner_lobb(sc_context *ctx, sc_volume *vol)
{
    const int64_t n = vol->dim[0];
    const double pi = 3.14159265358979323846, fM = 6.0, alpha = 0.25;
    const double norm = 1.0 / (2.0 * (1.0 + alpha));
    uint8_t *out = vol->data;
    double *radial, *axial;

    radial = sc_malloc((size_t)n * (size_t)n * sizeof *radial);
    axial = sc_malloc((size_t)n * sizeof *axial);
    if (!radial || !axial) {
        free(radial);
        free(axial);
        return sc_error(ctx, SC_ENOMEM,
                        "out of memory for the marschner-lobb tables");
    }
    for (int64_t j = 0; j < n; j++) {
        double y = coord(j, n);
        for (int64_t i = 0; i < n; i++) {
            double x = coord(i, n), r = sqrt(x * x + y * y);
            radial[j * n + i] =
                alpha * (1.0 + cos(2.0 * pi * fM * cos(pi * r / 2.0)));
        }
    }
    for (int64_t k = 0; k < n; k++)
        axial[k] = 1.0 - sin(pi * coord(k, n) / 2.0);
    for (int64_t k = 0; k < n; k++)
        for (int64_t ij = 0; ij < n * n; ij++)
            *out++ = quantize((axial[k] + radial[ij]) * norm);
    free(radial);
    free(axial);
    return SC_OK;
}

/* ---- entry point ------------------------------------------------------ */

int sc_phantom_create(sc_context *ctx, const char *name, int64_t n,
                      size_t max_bytes, sc_volume **out)
{
    int64_t dim[3];
    sc_volume *vol = NULL;
    int which = -1, rc;

    *out = NULL;
    if (!name)
        name = phantom_names[0];   /* plain "demo" */
    for (int p = 0; phantom_names[p]; p++)
        if (strcmp(name, phantom_names[p]) == 0)
            which = p;
    if (which < 0)
        return sc_error(ctx, SC_EINVAL,
                        "unknown phantom '%s' (expected shepp-logan or "
                        "marschner-lobb)", name);
    if (n == 0)
        n = PHANTOM_DEFAULT_N;
    /* 1 is excluded: the coordinate map needs two voxel centres per axis. */
    if (n < 2 || n > SC_MAX_DIM)
        return sc_error(ctx, SC_EINVAL,
                        "phantom size %lld is out of range (expected 2..%d, "
                        "or 0 for %d)", (long long)n, SC_MAX_DIM,
                        PHANTOM_DEFAULT_N);
    dim[0] = dim[1] = dim[2] = n;
    rc = sc_volume_create(ctx, dim, SC_U8, max_bytes, &vol);
    if (rc)
        return rc;
    if (which == 0) {
        double *row = sc_malloc((size_t)n * sizeof *row);
        if (!row) {
            sc_volume_destroy(&vol);
            return sc_error(ctx, SC_ENOMEM,
                            "out of memory for the shepp-logan row buffer");
        }
        make_shepp_logan(vol, row);
        free(row);
    } else {
        rc = make_marschner_lobb(ctx, vol);
        if (rc) {
            sc_volume_destroy(&vol);
            return rc;
        }
    }
    if ((rc = sc_volume_finish(ctx, vol, name, "demo")) != SC_OK) {
        sc_volume_destroy(&vol);
        return rc;
    }
    *out = vol;
    return SC_OK;
}
