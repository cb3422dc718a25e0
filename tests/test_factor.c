/* Unit tests of the camera and the shear-warp factorization (view.h),
 * written from the header and shared/CONTRACT.md ("View") alone.
 *
 * Every check recomputes what it needs from the contract's definitions:
 *   object point of voxel idx: p = (idx - (n-1)/2)·s
 *   eye e = R·p, R = Rz(roll)·Rx(el)·Ry(az)
 *   final pixel (px,py) is the ray e.x = (px+0.5-W/2)/zoom,
 *                                   e.y = (H/2-py-0.5)/zoom
 * and compares the factor's pieces against it.  Exit status 1 when any
 * check fails (the first 300 failures are printed). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shearcast/view.h"
#include "testutil.h"

#define PI 3.14159265358979323846

#define CHECK(...) TU_COUNT(__VA_ARGS__)

/* ---- small deterministic RNG (xorshift64*) ---- */
static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double urand(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    uint64_t r = rng_state * 0x2545F4914F6CDD1Dull;
    return (double)(r >> 11) * (1.0 / 9007199254740992.0);
}
static double urange(double a, double b) { return a + (b - a) * urand(); }

/* ---- linear algebra ---- */
static void mat_mul(const double A[9], const double B[9], double C[9])
{
    double T[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double s = 0;
            for (int k = 0; k < 3; k++)
                s += A[r * 3 + k] * B[k * 3 + c];
            T[r * 3 + c] = s;
        }
    memcpy(C, T, sizeof T);
}

static void contract_rotation(double az, double el, double roll, double R[9])
{
    double a = az * PI / 180, b = el * PI / 180, c = roll * PI / 180;
    double Ry[9] = {cos(a), 0, sin(a), 0, 1, 0, -sin(a), 0, cos(a)};
    double Rx[9] = {1, 0, 0, 0, cos(b), -sin(b), 0, sin(b), cos(b)};
    double Rz[9] = {cos(c), -sin(c), 0, sin(c), cos(c), 0, 0, 0, 1};
    double T[9];
    mat_mul(Rx, Ry, T);
    mat_mul(Rz, T, R);
}

static void contract_bounds(int64_t n, double *lo, double *hi)
{
    if (n == 1) {
        *lo = -0.5;
        *hi = 0.5;
    } else {
        *lo = 0;
        *hi = (double)(n - 1);
    }
}

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

static const char *vstr(const sc_view *v, const int64_t dim[3],
                        const double sp[3], int W, int H, double zoom)
{
    static char buf[256];
    snprintf(buf, sizeof buf,
             "view=(%.9g,%.9g,%.9g) dim=%lldx%lldx%lld sp=(%g,%g,%g) %dx%d "
             "zoom=%g",
             v->az, v->el, v->roll, (long long)dim[0], (long long)dim[1],
             (long long)dim[2], sp[0], sp[1], sp[2], W, H, zoom);
    return buf;
}

/* Eye coordinates of permuted voxel position q straight from the
 * contract. */
static void eye_direct(const double R[9], const int perm[3],
                       const int64_t dim[3], const double sp[3],
                       const double q[3], double e[3])
{
    double idx[3], p[3];
    for (int c = 0; c < 3; c++)
        idx[perm[c]] = q[c];
    for (int a = 0; a < 3; a++)
        p[a] = (idx[a] - (double)(dim[a] - 1) / 2) * sp[a];
    for (int r = 0; r < 3; r++)
        e[r] = R[r * 3 + 0] * p[0] + R[r * 3 + 1] * p[1] + R[r * 3 + 2] * p[2];
}

static double fit_zoom_reference_radius(const int64_t dim[3],
                                        const double sp[3])
{
    double s2 = 0;
    for (int a = 0; a < 3; a++) {
        double lo, hi;
        contract_bounds(dim[a], &lo, &hi);
        double ext = (hi - lo) * sp[a];
        s2 += ext * ext;
    }
    return 0.5 * sqrt(s2);
}

/* Slice order: front to back along the principal axis. */
static void check_slice_order(const sc_factor *f, const char *ctx)
{
    /* slice order */
    CHECK(f->z_step == 1 || f->z_step == -1, "%s: z_step %d", ctx, f->z_step);
    CHECK(f->z_first == (f->z_step < 0 ? f->n[2] - 1 : 0),
          "%s: z_first %lld with z_step %d and n[2]=%lld", ctx,
          (long long)f->z_first, f->z_step, (long long)f->n[2]);
    {
        /* eye z of the permuted voxel sampled by intermediate pixel (u,v)
         * in slice z must decrease from slice to slice (front to back) */
        const double *M = f->M;
        double cperm[3];
        for (int c = 0; c < 3; c++)
            cperm[c] = (double)(f->n[c] - 1) / 2;
        double u = urange(0, f->inter_w - 1), v = urange(0, f->inter_h - 1);
        double prev = INFINITY;
        int64_t nz = f->n[2];
        int64_t steps = nz < 64 ? nz : 64;
        int bad = 0;
        for (int64_t s = 0; s < steps && !bad; s++) {
            int64_t z = f->z_first + s * f->z_step;
            if (z < 0 || z >= nz) {
                bad = 1;
                tu_fail("%s: slice %lld of walk from z_first %lld step %d is "
                     "outside [0,%lld)",
                     ctx, (long long)s, (long long)f->z_first, f->z_step,
                     (long long)nz);
                break;
            }
            double q[3] = {u - sc_factor_offset_x(f, z),
                           v - sc_factor_offset_y(f, z), (double)z};
            double ez = 0;
            for (int c = 0; c < 3; c++)
                ez += M[6 + c] * (q[c] - cperm[c]);
            tu_checks++;
            if (!(ez < prev)) {
                bad = 1;
                tu_fail("%s: eye z does not decrease front to back: slice %lld "
                     "e.z=%.17g after %.17g",
                     ctx, (long long)z, ez, prev);
            }
            prev = ez;
        }
    }
}

/* Delta, and warp ∘ inv_warp = identity. */
static void check_delta_warp(const sc_factor *f, const double sp[3],
                             const char *ctx)
{
    const int *perm = f->perm;

    /* delta: object distance between samples of adjacent slices along a
     * ray: permuted step (-s_x, -s_y, 1) mapped to object space */
    {
        double stepq[3] = {-f->shear[0], -f->shear[1], 1};
        double d2 = 0;
        for (int c = 0; c < 3; c++) {
            double o = stepq[c] * sp[perm[c]];
            d2 += o * o;
        }
        double d = sqrt(d2);
        CHECK(fabs(f->delta - d) <= 1e-9 * d,
              "%s: delta %.17g, object step length %.17g", ctx, f->delta, d);
    }

    /* warp ∘ inv_warp = identity (both ways), as affine maps */
    {
        const double *w = f->warp, *iw = f->inv_warp;
        /* A = warp linear part, B = inv linear part */
        double A[4] = {w[1], w[2], w[4], w[5]};
        double B[4] = {iw[1], iw[2], iw[4], iw[5]};
        double AB[4] = {A[0] * B[0] + A[1] * B[2], A[0] * B[1] + A[1] * B[3],
                        A[2] * B[0] + A[3] * B[2], A[2] * B[1] + A[3] * B[3]};
        double tAB0 = w[0] + A[0] * iw[0] + A[1] * iw[3];
        double tAB1 = w[3] + A[2] * iw[0] + A[3] * iw[3];
        double sc = 1 + fabs(w[0]) + fabs(w[3]) + fabs(iw[0]) + fabs(iw[3]);
        CHECK(fabs(AB[0] - 1) < 1e-9 && fabs(AB[1]) < 1e-9 &&
                  fabs(AB[2]) < 1e-9 && fabs(AB[3] - 1) < 1e-9 &&
                  fabs(tAB0) < 1e-9 * sc && fabs(tAB1) < 1e-9 * sc,
              "%s: warp∘inv_warp != identity: lin (%g,%g,%g,%g) trans (%g,%g)",
              ctx, AB[0], AB[1], AB[2], AB[3], tAB0, tAB1);
    }
}

/* Every slice's footprint lies inside the intermediate image. */
static void check_footprint(const sc_factor *f, const char *ctx)
{
    /* footprint of every slice inside the intermediate image */
    CHECK(f->inter_w >= 1 && f->inter_h >= 1, "%s: intermediate %dx%d", ctx,
          f->inter_w, f->inter_h);
    {
        int bad = 0;
        double umin = INFINITY, umax = -INFINITY, vmin = INFINITY,
               vmax = -INFINITY;
        for (int64_t z = 0; z < f->n[2]; z++) {
            double ox = sc_factor_offset_x(f, z), oy = sc_factor_offset_y(f, z);
            for (int cx = 0; cx < 2; cx++)
                for (int cy = 0; cy < 2; cy++) {
                    double u = (cx ? f->hi[0] : f->lo[0]) + ox;
                    double v = (cy ? f->hi[1] : f->lo[1]) + oy;
                    if (u < umin) umin = u;
                    if (u > umax) umax = u;
                    if (v < vmin) vmin = v;
                    if (v > vmax) vmax = v;
                    if (!bad && (u < -1e-6 || u > f->inter_w - 1 + 1e-6 ||
                                 v < -1e-6 || v > f->inter_h - 1 + 1e-6)) {
                        bad = 1;
                        tu_fail("%s: slice %lld corner (%g,%g) lands at "
                             "intermediate (%.9g,%.9g), outside [0,%d]x[0,%d]",
                             ctx, (long long)z, cx ? f->hi[0] : f->lo[0],
                             cy ? f->hi[1] : f->lo[1], u, v, f->inter_w - 1,
                             f->inter_h - 1);
                    }
                }
        }
        tu_checks++;
        /* not a contract requirement: report wildly oversized buffers */
        if (f->inter_w > (umax - umin) + 6 || f->inter_h > (vmax - vmin) + 6) {
            static int warned;
            if (warned++ < 5)
                fprintf(stderr,
                        "note: %s: intermediate %dx%d for a footprint of "
                        "%.3gx%.3g\n",
                        ctx, f->inter_w, f->inter_h, umax - umin,
                        vmax - vmin);
        }
    }
}

/* Shear, inv_warp and the pixel's ray give the contract's eye point of
 * random permuted voxel positions (and of the two corners). */
static void check_recompose(const sc_factor *f, const double R[9],
                            const int64_t dim[3], const double sp[3], int W,
                            int H, double zoom, int nsamples, const char *ctx)
{
    const int *perm = f->perm;

    /* recomposition on random permuted voxel positions */
    double cperm[3];
    for (int c = 0; c < 3; c++)
        cperm[c] = (double)(f->n[c] - 1) / 2;
    double ext = 0;
    for (int a = 0; a < 3; a++)
        ext += (double)dim[a] * sp[a];
    double tol = 1e-9 * (1 + ext);
    int bad_xy = 0, bad_m = 0, bad_w = 0;
    for (int k = 0; k < nsamples; k++) {
        double q[3];
        for (int c = 0; c < 3; c++)
            q[c] = urange(f->lo[c], f->hi[c]);
        if (k == 0)
            for (int c = 0; c < 3; c++)
                q[c] = f->lo[c];
        if (k == 1)
            for (int c = 0; c < 3; c++)
                q[c] = f->hi[c];
        double e[3];
        eye_direct(R, perm, dim, sp, q, e);

        /* M·(q - c_perm) */
        double em[3];
        for (int r = 0; r < 3; r++) {
            em[r] = 0;
            for (int c = 0; c < 3; c++)
                em[r] += f->M[r * 3 + c] * (q[c] - cperm[c]);
        }
        tu_checks++;
        if (!bad_m && (fabs(em[0] - e[0]) > tol || fabs(em[1] - e[1]) > tol ||
                       fabs(em[2] - e[2]) > tol)) {
            bad_m = 1;
            tu_fail("%s: M·(q-c) at q=(%g,%g,%g) gives (%.12g,%.12g,%.12g), "
                 "contract (%.12g,%.12g,%.12g)",
                 ctx, q[0], q[1], q[2], em[0], em[1], em[2], e[0], e[1],
                 e[2]);
        }

        /* via shear, inv_warp, pixel -> ray */
        double u = q[0] + f->shear[0] * q[2] + f->trans[0];
        double v = q[1] + f->shear[1] * q[2] + f->trans[1];
        const double *iw = f->inv_warp, *w = f->warp;
        double px = iw[0] + iw[1] * u + iw[2] * v;
        double py = iw[3] + iw[4] * u + iw[5] * v;
        double ex = (px + 0.5 - W / 2.0) / zoom;
        double ey = (H / 2.0 - py - 0.5) / zoom;
        tu_checks++;
        if (!bad_xy && (fabs(ex - e[0]) > tol || fabs(ey - e[1]) > tol)) {
            bad_xy = 1;
            tu_fail("%s: q=(%g,%g,%g) -> inter (%.9g,%.9g) -> pixel "
                 "(%.9g,%.9g) -> eye (%.12g,%.12g); contract eye "
                 "(%.12g,%.12g)",
                 ctx, q[0], q[1], q[2], u, v, px, py, ex, ey, e[0], e[1]);
        }
        /* and the forward warp maps the pixel back */
        double u2 = w[0] + w[1] * px + w[2] * py;
        double v2 = w[3] + w[4] * px + w[5] * py;
        double wt = 1e-9 * (1 + fabs(u) + fabs(v));
        tu_checks++;
        if (!bad_w && (fabs(u2 - u) > wt || fabs(v2 - v) > wt)) {
            bad_w = 1;
            tu_fail("%s: warp(inv_warp(%.9g,%.9g)) = (%.9g,%.9g)", ctx, u, v,
                 u2, v2);
        }
    }
}

/* The full set of structural checks on one factorization.  zoom_req is the
 * zoom asked for (<= 0: fit). */
static int check_factor(const sc_factor *f, const int64_t dim[3],
                        const double sp[3], const sc_view *view, int W,
                        int H, double zoom_req, int nsamples)
{
    int f0 = tu_failures;
    const char *ctx = vstr(view, dim, sp, W, H, zoom_req);
    double R[9];
    contract_rotation(view->az, view->el, view->roll, R);

    /* every double field finite */
    CHECK(all_finite(f->lo, 3) && all_finite(f->hi, 3) &&
              all_finite(f->R, 9) && all_finite(f->M, 9) &&
              all_finite(f->shear, 2) && all_finite(f->trans, 2) &&
              isfinite(f->delta) && all_finite(f->warp, 6) &&
              all_finite(f->inv_warp, 6) && all_finite(f->grad_to_eye, 9) &&
              isfinite(f->zoom),
          "%s: non-finite field in factor", ctx);

    /* axis and cyclic permutation */
    CHECK(f->axis >= 0 && f->axis <= 2, "%s: axis %d", ctx, f->axis);
    if (f->axis < 0 || f->axis > 2)
        return 1;
    CHECK(f->perm[2] == f->axis && f->perm[0] == (f->axis + 1) % 3 &&
              f->perm[1] == (f->axis + 2) % 3,
          "%s: perm (%d,%d,%d) is not the cyclic permutation ending in axis "
          "%d",
          ctx, f->perm[0], f->perm[1], f->perm[2], f->axis);
    for (int c = 0; c < 3; c++)
        if (f->perm[c] < 0 || f->perm[c] > 2)
            return 1;
    const int *perm = f->perm;

    /* permuted dims and bounds */
    for (int c = 0; c < 3; c++) {
        double lo, hi;
        CHECK(f->n[c] == dim[perm[c]], "%s: n[%d]=%lld, dim[perm]=%lld", ctx,
              c, (long long)f->n[c], (long long)dim[perm[c]]);
        sc_axis_bounds(f->n[c], &lo, &hi);
        CHECK(f->lo[c] == lo && f->hi[c] == hi,
              "%s: lo/hi[%d]=(%g,%g), sc_axis_bounds gives (%g,%g)", ctx, c,
              f->lo[c], f->hi[c], lo, hi);
    }

    /* image and zoom */
    CHECK(f->width == W && f->height == H, "%s: image %dx%d stored as %dx%d",
          ctx, W, H, f->width, f->height);
    double zoom = zoom_req > 0 ? zoom_req : sc_fit_zoom(dim, sp, W, H);
    CHECK(fabs(f->zoom - zoom) <= 1e-12 * zoom,
          "%s: zoom %.17g, expected %.17g", ctx, f->zoom, zoom);

    /* R, M, grad_to_eye */
    for (int k = 0; k < 9; k++)
        CHECK(fabs(f->R[k] - R[k]) <= 1e-12, "%s: R[%d]=%.17g, contract %.17g",
              ctx, k, f->R[k], R[k]);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double m = R[r * 3 + perm[c]] * sp[perm[c]];
            double g = R[r * 3 + perm[c]] / sp[perm[c]];
            CHECK(fabs(f->M[r * 3 + c] - m) <= 1e-12 * (1 + fabs(m)),
                  "%s: M[%d][%d]=%.17g, R·diag(s)·P gives %.17g", ctx, r, c,
                  f->M[r * 3 + c], m);
            CHECK(fabs(f->grad_to_eye[r * 3 + c] - g) <= 1e-12 * (1 + fabs(g)),
                  "%s: grad_to_eye[%d][%d]=%.17g, R·diag(1/s)·P gives %.17g",
                  ctx, r, c, f->grad_to_eye[r * 3 + c], g);
        }

    /* principal axis: the largest |view direction / spacing| (the view
     * direction in object space is R's third row) */
    double dv[3], dmax = 0;
    for (int a = 0; a < 3; a++) {
        dv[a] = fabs(R[6 + a]) / sp[a];
        if (dv[a] > dmax)
            dmax = dv[a];
    }
    CHECK(dv[f->axis] >= dmax * (1 - 1e-9),
          "%s: axis %d has |d/s|=%.17g but the largest is %.17g (|d/s| = "
          "%g,%g,%g)",
          ctx, f->axis, dv[f->axis], dmax, dv[0], dv[1], dv[2]);

    /* shear: |s| <= 1 and it solves M2·s = m3 (eye xy independent of z
     * along an intermediate pixel's ray) */
    CHECK(fabs(f->shear[0]) <= 1 + 1e-9 && fabs(f->shear[1]) <= 1 + 1e-9,
          "%s: |shear| > 1: (%.17g, %.17g)", ctx, f->shear[0], f->shear[1]);
    {
        const double *M = f->M;
        double scale = fabs(M[2]) + fabs(M[5]) + fabs(M[0]) + fabs(M[1]) +
                       fabs(M[3]) + fabs(M[4]);
        double r0 = M[0] * f->shear[0] + M[1] * f->shear[1] - M[2];
        double r1 = M[3] * f->shear[0] + M[4] * f->shear[1] - M[5];
        CHECK(fabs(r0) <= 1e-9 * scale && fabs(r1) <= 1e-9 * scale,
              "%s: shear (%.17g,%.17g) does not solve M2·s = m3: residual "
              "(%g,%g)",
              ctx, f->shear[0], f->shear[1], r0, r1);
    }

    check_slice_order(f, ctx);
    check_delta_warp(f, sp, ctx);
    check_footprint(f, ctx);
    check_recompose(f, R, dim, sp, W, H, zoom, nsamples, ctx);
    return tu_failures != f0;
}

/* ------------------------------------------------------------------ */

static void test_rotation(void)
{
    sc_view views[600];
    int nv = 0;
    views[nv++] = (sc_view){0, 0, 0};
    views[nv++] = (sc_view){90, 0, 0};
    views[nv++] = (sc_view){0, 90, 0};
    views[nv++] = (sc_view){0, 0, 90};
    views[nv++] = (sc_view){30, 20, 10};
    views[nv++] = (sc_view){-123.4, 77.7, 301};
    while (nv < 600)
        views[nv++] = (sc_view){urange(-400, 400), urange(-200, 200),
                                urange(-400, 400)};
    for (int k = 0; k < nv; k++) {
        double R[9], C[9];
        sc_view_rotation(&views[k], R);
        contract_rotation(views[k].az, views[k].el, views[k].roll, C);
        for (int i = 0; i < 9; i++)
            CHECK(fabs(R[i] - C[i]) <= 1e-12,
                  "rotation (%g,%g,%g): R[%d]=%.17g, Rz·Rx·Ry gives %.17g",
                  views[k].az, views[k].el, views[k].roll, i, R[i], C[i]);
        /* orthonormal, det +1 */
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) {
                double d = 0;
                for (int m = 0; m < 3; m++)
                    d += R[r * 3 + m] * R[c * 3 + m];
                CHECK(fabs(d - (r == c)) <= 1e-12,
                      "rotation (%g,%g,%g) not orthonormal: (R·Rt)[%d][%d]=%.17g",
                      views[k].az, views[k].el, views[k].roll, r, c, d);
            }
        double det = R[0] * (R[4] * R[8] - R[5] * R[7]) -
                     R[1] * (R[3] * R[8] - R[5] * R[6]) +
                     R[2] * (R[3] * R[7] - R[4] * R[6]);
        CHECK(fabs(det - 1) <= 1e-12, "rotation (%g,%g,%g): det %.17g",
              views[k].az, views[k].el, views[k].roll, det);
    }
    /* the contract's sentence: view 0,0,0 shows +i right, +j up, looking
     * down k (identity) */
    double R[9];
    sc_view_rotation(&(sc_view){0, 0, 0}, R);
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int i = 0; i < 9; i++)
        CHECK(R[i] == I[i], "rotation (0,0,0) is not the identity: R[%d]=%g", i,
              R[i]);
    /* sign conventions spelled out: az 90 maps +k (p=(0,0,1)) to eye +x;
     * el 90 maps +k to eye -y (Rx row 1 = (0, cos, -sin)); roll 90 maps
     * +i to eye +y */
    sc_view_rotation(&(sc_view){90, 0, 0}, R);
    CHECK(fabs(R[2] - 1) < 1e-12, "az 90: e.x of +k is %g, expected 1", R[2]);
    sc_view_rotation(&(sc_view){0, 90, 0}, R);
    CHECK(fabs(R[5] + 1) < 1e-12, "el 90: e.y of +k is %g, expected -1", R[5]);
    sc_view_rotation(&(sc_view){0, 0, 90}, R);
    CHECK(fabs(R[3] - 1) < 1e-12, "roll 90: e.y of +i is %g, expected 1", R[3]);
}

static void test_axis_bounds(void)
{
    double lo, hi;
    sc_axis_bounds(1, &lo, &hi);
    CHECK(lo == -0.5 && hi == 0.5, "sc_axis_bounds(1) = [%g,%g]", lo, hi);
    sc_axis_bounds(2, &lo, &hi);
    CHECK(lo == 0 && hi == 1, "sc_axis_bounds(2) = [%g,%g]", lo, hi);
    sc_axis_bounds(181, &lo, &hi);
    CHECK(lo == 0 && hi == 180, "sc_axis_bounds(181) = [%g,%g]", lo, hi);
}

typedef struct cfg {
    int64_t dim[3];
    double sp[3];
    int W, H;
    double zoom;
} cfg;

static const cfg configs[] = {
    {{64, 64, 64}, {1, 1, 1}, 256, 256, 0},
    {{31, 47, 19}, {1, 1, 1}, 200, 120, 0},
    {{32, 32, 32}, {1, 1, 2.5}, 128, 128, 0},
    {{33, 20, 41}, {0.7, 1.3, 0.9}, 97, 151, 2.25},
    {{181, 217, 181}, {1, 1, 1}, 256, 256, 0},
    {{168, 206, 128}, {1.2, 0.9375, 0.9375}, 300, 200, 1.1},
    {{9, 8, 7}, {2, 0.5, 1}, 33, 77, 0},
    {{1, 50, 50}, {1, 1, 1}, 64, 64, 0},
    {{50, 1, 50}, {1, 2, 1}, 64, 80, 0},
    {{50, 50, 1}, {1, 1, 3}, 90, 64, 0},
    {{1, 1, 40}, {1, 1, 1}, 64, 64, 0},
    {{1, 1, 1}, {1, 1, 1}, 16, 16, 0},
    {{2, 3, 1}, {1, 1, 1}, 5, 7, 3.5},
};
#define NCONFIG ((int)(sizeof configs / sizeof configs[0]))

static void test_recompose(void)
{
    int nfac = 0;
    for (int ci = 0; ci < NCONFIG; ci++) {
        const cfg *c = &configs[ci];
        for (int k = 0; k < 300; k++) {
            sc_view v = {urange(-360, 360), urange(-180, 180),
                         urange(-360, 360)};
            if (k % 5 == 1)
                v.el = urange(-45, 45);
            sc_context ctx = {0};
            sc_factor f;
            memset(&f, 0xA5, sizeof f);
            int rc = sc_factorize(&ctx, c->dim, c->sp, &v, c->W, c->H, c->zoom,
                                  &f);
            CHECK(rc == SC_OK, "sc_factorize %s: rc %d (%s)",
                  vstr(&v, c->dim, c->sp, c->W, c->H, c->zoom), rc, ctx.msg);
            if (rc != SC_OK)
                continue;
            nfac++;
            check_factor(&f, c->dim, c->sp, &v, c->W, c->H, c->zoom, 40);
        }
    }
    printf("recompose: %d factorizations checked\n", nfac);
}

/* The paper's eq. (2) on the z axis.
 *
 * Eq. (1) requires the top two rows of W·S to equal those of R:
 *   W·S = [[w11, w12, w11·s_x + w12·s_y], [w21, w22, w21·s_x + w22·s_y]]
 * so w11=a, w12=b, w21=d, w22=e and
 *   a·s_x + b·s_y = c,   d·s_x + e·s_y = f.
 * Cramer's rule: s_x = (c·e − b·f)/(a·e − b·d), s_y = (a·f − d·c)/(a·e − b·d).
 * The paper prints s_y exactly so, but s_x = (f·b − e·c)/(a·e − b·d), which is
 * the negative: a typo in the paper (checked numerically below). */
static void test_paper_eq2(void)
{
    const int64_t dim[3] = {40, 40, 40};
    const double sp[3] = {1, 1, 1};
    int n = 0, typo_shown = 0;
    for (int k = 0; k < 500; k++) {
        sc_view v = {urange(-40, 40), urange(-40, 40), urange(-180, 180)};
        /* keep the view strictly z-principal: |g|,|h| < |i| */
        double R[9];
        contract_rotation(v.az, v.el, v.roll, R);
        if (!(fabs(R[6]) < fabs(R[8]) * 0.999 && fabs(R[7]) < fabs(R[8]) * 0.999))
            continue;
        if (k % 2)
            v.az += 180; /* looking from behind: still axis z, reversed */
        contract_rotation(v.az, v.el, v.roll, R);
        double a = R[0], b = R[1], c = R[2], d = R[3], e = R[4], ff = R[5];
        double den = a * e - b * d;
        double sx = (c * e - b * ff) / den;
        double sy = (a * ff - d * c) / den;
        double sx_paper = (ff * b - e * c) / den;
        /* our algebra solves eq. (1) */
        CHECK(fabs(a * sx + b * sy - c) < 1e-12 && fabs(d * sx + e * sy - ff) < 1e-12,
              "eq. (1) algebra: a·sx+b·sy-c=%g, d·sx+e·sy-f=%g",
              a * sx + b * sy - c, d * sx + e * sy - ff);
        if (!typo_shown && fabs(c) > 0.1) {
            typo_shown = 1;
            printf("paper eq. (2) typo: view (%.3g,%.3g,%.3g): printed "
                   "s_x=(fb-ec)/(ae-bd)=%.6g gives a·s_x+b·s_y-c=%.3g; "
                   "(ce-bf)/(ae-bd)=%.6g gives %.3g\n",
                   v.az, v.el, v.roll, sx_paper, a * sx_paper + b * sy - c, sx,
                   a * sx + b * sy - c);
        }
        sc_context ctx = {0};
        sc_factor f;
        int rc = sc_factorize(&ctx, dim, sp, &v, 128, 128, 0, &f);
        CHECK(rc == SC_OK, "eq2: sc_factorize (%g,%g,%g) rc %d (%s)", v.az,
              v.el, v.roll, rc, ctx.msg);
        if (rc != SC_OK)
            continue;
        n++;
        CHECK(f.axis == 2 && f.perm[0] == 0 && f.perm[1] == 1 && f.perm[2] == 2,
              "eq2: view (%g,%g,%g) z-principal but axis %d perm (%d,%d,%d)",
              v.az, v.el, v.roll, f.axis, f.perm[0], f.perm[1], f.perm[2]);
        CHECK(fabs(f.shear[0] - sx) < 1e-12 && fabs(f.shear[1] - sy) < 1e-12,
              "eq2: view (%g,%g,%g): shear (%.17g,%.17g), eq. (2) "
              "(%.17g,%.17g) [paper's printed s_x: %.17g]",
              v.az, v.el, v.roll, f.shear[0], f.shear[1], sx, sy, sx_paper);
        CHECK(fabs(den) > 0, "eq2: ae-bd = 0 for a z-principal view");
    }
    printf("eq2: %d z-principal views checked\n", n);
}

static int factor_of(const int64_t dim[3], const double sp[3], sc_view v,
                     sc_factor *f)
{
    sc_context ctx = {0};
    int rc = sc_factorize(&ctx, dim, sp, &v, 128, 128, 0, f);
    CHECK(rc == SC_OK, "sc_factorize (%g,%g,%g) rc %d (%s)", v.az, v.el, v.roll,
          rc, ctx.msg);
    if (rc == SC_OK)
        check_factor(f, dim, sp, &v, 128, 128, 0, 20);
    return rc;
}

static void expect_axis(const int64_t dim[3], const double sp[3], sc_view v,
                        int axis)
{
    sc_factor f;
    if (factor_of(dim, sp, v, &f) != SC_OK)
        return;
    CHECK(f.axis == axis,
          "view (%.9g,%.9g,%.9g) sp=(%g,%g,%g): axis %d, expected %d", v.az,
          v.el, v.roll, sp[0], sp[1], sp[2], f.axis, axis);
}

static void test_axis_switch(void)
{
    const int64_t dim[3] = {32, 32, 32};
    const double unit[3] = {1, 1, 1};
    /* R's third row (the view direction in object space):
     *   az only:  Ry row 2 = (-sin az, 0, cos az)
     *   el only:  Rx row 2 = (0, sin el, cos el)
     * so |cos| vs |sin| decides: 45° is the switch in both. */
    expect_axis(dim, unit, (sc_view){44.9, 0, 0}, 2);
    expect_axis(dim, unit, (sc_view){45.1, 0, 0}, 0);
    expect_axis(dim, unit, (sc_view){-44.9, 0, 0}, 2);
    expect_axis(dim, unit, (sc_view){-45.1, 0, 0}, 0);
    expect_axis(dim, unit, (sc_view){134.9, 0, 0}, 0);
    expect_axis(dim, unit, (sc_view){135.1, 0, 0}, 2);
    expect_axis(dim, unit, (sc_view){0, 44.9, 0}, 2);
    expect_axis(dim, unit, (sc_view){0, 45.1, 0}, 1);
    expect_axis(dim, unit, (sc_view){0, -45.1, 0}, 1);
    expect_axis(dim, unit, (sc_view){90, 0, 0}, 0);
    expect_axis(dim, unit, (sc_view){0, 90, 0}, 1);
    expect_axis(dim, unit, (sc_view){0, -90, 0}, 1);
    expect_axis(dim, unit, (sc_view){270, 0, 0}, 0);
    expect_axis(dim, unit, (sc_view){180, 0, 0}, 2);
    /* roll does not change the view direction */
    expect_axis(dim, unit, (sc_view){44.9, 0, 77}, 2);
    expect_axis(dim, unit, (sc_view){45.1, 0, -133}, 0);
    expect_axis(dim, unit, (sc_view){0, 45.1, 200}, 1);

    /* front-to-back direction flips from az 0 to az 180 (and 90 / 270) */
    {
        sc_factor f0, f180;
        if (factor_of(dim, unit, (sc_view){0, 0, 0}, &f0) == SC_OK &&
            factor_of(dim, unit, (sc_view){180, 0, 0}, &f180) == SC_OK) {
            /* az 0: e.z = p.z, front is k = n-1 */
            CHECK(f0.z_first == 31 && f0.z_step == -1,
                  "az 0: z_first %lld z_step %d, expected 31,-1",
                  (long long)f0.z_first, f0.z_step);
            CHECK(f180.z_first == 0 && f180.z_step == 1,
                  "az 180: z_first %lld z_step %d, expected 0,+1",
                  (long long)f180.z_first, f180.z_step);
        }
        sc_factor f90, f270;
        if (factor_of(dim, unit, (sc_view){90, 0, 0}, &f90) == SC_OK &&
            factor_of(dim, unit, (sc_view){270, 0, 0}, &f270) == SC_OK) {
            /* az 90: e.z = -p.x (Ry row 2 = (-1,0,0)): front is i = 0 */
            CHECK(f90.z_first == 0 && f90.z_step == 1,
                  "az 90: z_first %lld z_step %d, expected 0,+1",
                  (long long)f90.z_first, f90.z_step);
            CHECK(f270.z_first == 31 && f270.z_step == -1,
                  "az 270: z_first %lld z_step %d, expected 31,-1",
                  (long long)f270.z_first, f270.z_step);
        }
        sc_factor fe;
        if (factor_of(dim, unit, (sc_view){0, 90, 0}, &fe) == SC_OK)
            /* el 90: e.z = p.y (Rx row 2 = (0,1,0)): front is j = n-1 */
            CHECK(fe.z_first == 31 && fe.z_step == -1,
                  "el 90: z_first %lld z_step %d, expected 31,-1",
                  (long long)fe.z_first, fe.z_step);
    }

    /* Anisotropic spacing.  The principal axis maximises |d_a|/s_a (the ray
     * direction in voxel index units).  For az only, |sin az|/sx against
     * |cos az|/sz: the switch is at tan θ = sx/sz. */
    {
        const double sp[3] = {1, 1, 2};
        double th = atan(1.0 / 2.0) * 180 / PI; /* 26.565° */
        expect_axis(dim, sp, (sc_view){th - 0.1, 0, 0}, 2);
        expect_axis(dim, sp, (sc_view){th + 0.1, 0, 0}, 0);
        expect_axis(dim, sp, (sc_view){44.9, 0, 0}, 0);
        /* el: |sin el|/sy against |cos el|/sz: tan θ = sy/sz */
        expect_axis(dim, sp, (sc_view){0, th - 0.1, 0}, 2);
        expect_axis(dim, sp, (sc_view){0, th + 0.1, 0}, 1);
    }
    {
        const double sp[3] = {3, 1, 1};
        double th = atan(3.0) * 180 / PI; /* 71.565° */
        expect_axis(dim, sp, (sc_view){th - 0.1, 0, 0}, 2);
        expect_axis(dim, sp, (sc_view){th + 0.1, 0, 0}, 0);
        expect_axis(dim, sp, (sc_view){60, 0, 0}, 2);
    }
}

static void test_degenerate(void)
{
    static const double A[] = {0,   45,   90,  135, 180, 270, -45,
                               1e-12, -90, 225, 315, 360, -1e-12, 89.9999999};
    const int na = (int)(sizeof A / sizeof A[0]);
    int n = 0;
    static const cfg dcfg[] = {
        {{32, 32, 32}, {1, 1, 1}, 64, 64, 0},
        {{17, 9, 25}, {1, 1, 2.5}, 50, 70, 0},
        {{1, 20, 20}, {1, 1, 1}, 40, 40, 0},
        {{20, 20, 1}, {1, 1, 1}, 40, 40, 0},
    };
    for (int ci = 0; ci < 4; ci++) {
        const cfg *c = &dcfg[ci];
        for (int i = 0; i < na; i++)
            for (int j = 0; j < na; j++)
                for (int k = 0; k < na; k++) {
                    sc_view v = {A[i], A[j], A[k]};
                    sc_context ctx = {0};
                    sc_factor f;
                    int rc = sc_factorize(&ctx, c->dim, c->sp, &v, c->W, c->H,
                                          c->zoom, &f);
                    CHECK(rc == SC_OK, "degenerate %s: rc %d (%s)",
                          vstr(&v, c->dim, c->sp, c->W, c->H, c->zoom), rc,
                          ctx.msg);
                    if (rc != SC_OK)
                        continue;
                    n++;
                    check_factor(&f, c->dim, c->sp, &v, c->W, c->H, c->zoom, 8);
                }
        /* el = 90 with any az */
        for (int k = 0; k < 100; k++) {
            sc_view v = {urange(-360, 360), k % 2 ? 90 : -90,
                         k % 3 ? 0 : urange(-180, 180)};
            sc_context ctx = {0};
            sc_factor f;
            int rc = sc_factorize(&ctx, c->dim, c->sp, &v, c->W, c->H, c->zoom,
                                  &f);
            CHECK(rc == SC_OK, "el=±90 %s: rc %d (%s)",
                  vstr(&v, c->dim, c->sp, c->W, c->H, c->zoom), rc, ctx.msg);
            if (rc != SC_OK)
                continue;
            n++;
            check_factor(&f, c->dim, c->sp, &v, c->W, c->H, c->zoom, 8);
        }
    }
    printf("degenerate: %d factorizations checked\n", n);
}

static void expect_einval(const char *what, const int64_t dim[3],
                          const double sp[3], sc_view v, int W, int H,
                          double zoom)
{
    sc_context ctx = {0};
    sc_factor f;
    int rc = sc_factorize(&ctx, dim, sp, &v, W, H, zoom, &f);
    CHECK(rc == SC_EINVAL && ctx.code == SC_EINVAL && ctx.msg[0],
          "%s: rc %d ctx.code %d msg '%s', expected SC_EINVAL with a message",
          what, rc, ctx.code, ctx.msg);
    printf("  %-22s -> rc %d: %s\n", what, rc, ctx.msg);
}

static void test_errors(void)
{
    const int64_t dim[3] = {16, 16, 16};
    const double sp[3] = {1, 1, 1};
    printf("error messages:\n");
    expect_einval("az NaN", dim, sp, (sc_view){NAN, 0, 0}, 64, 64, 0);
    expect_einval("el NaN", dim, sp, (sc_view){0, NAN, 0}, 64, 64, 0);
    expect_einval("roll NaN", dim, sp, (sc_view){0, 0, NAN}, 64, 64, 0);
    expect_einval("az Inf", dim, sp, (sc_view){INFINITY, 0, 0}, 64, 64, 0);
    expect_einval("el -Inf", dim, sp, (sc_view){0, -INFINITY, 0}, 64, 64, 0);
    expect_einval("roll Inf", dim, sp, (sc_view){0, 0, INFINITY}, 64, 64, 0);
    expect_einval("width 0", dim, sp, (sc_view){0, 0, 0}, 0, 64, 0);
    expect_einval("height 0", dim, sp, (sc_view){0, 0, 0}, 64, 0, 0);
    expect_einval("width -5", dim, sp, (sc_view){0, 0, 0}, -5, 64, 0);
    expect_einval("height -1", dim, sp, (sc_view){0, 0, 0}, 64, -1, 0);
    for (int a = 0; a < 3; a++) {
        double s[3] = {1, 1, 1};
        char what[64];
        s[a] = 0;
        snprintf(what, sizeof what, "spacing[%d] 0", a);
        expect_einval(what, dim, s, (sc_view){10, 20, 30}, 64, 64, 0);
        s[a] = NAN;
        snprintf(what, sizeof what, "spacing[%d] NaN", a);
        expect_einval(what, dim, s, (sc_view){10, 20, 30}, 64, 64, 0);
        s[a] = INFINITY;
        snprintf(what, sizeof what, "spacing[%d] Inf", a);
        expect_einval(what, dim, s, (sc_view){10, 20, 30}, 64, 64, 0);
    }
    /* not promised by the header in so many words ("bad sizes"), so only
     * "some error": a dimension of 0 */
    {
        int64_t d0[3] = {16, 0, 16};
        sc_context ctx = {0};
        sc_factor f;
        int rc = sc_factorize(&ctx, d0, sp, &(sc_view){0, 0, 0}, 64, 64, 0, &f);
        CHECK(rc != SC_OK, "dim[1]=0: rc %d, expected an error", rc);
        printf("  %-22s -> rc %d: %s\n", "dim[1] 0", rc, ctx.msg);
    }
    /* unspecified: print what happens */
    {
        double sn[3] = {1, -1, 1};
        sc_context ctx = {0};
        sc_factor f;
        int rc = sc_factorize(&ctx, dim, sn, &(sc_view){0, 0, 0}, 64, 64, 0, &f);
        printf("  %-22s -> rc %d: %s (unspecified)\n", "spacing[1] -1", rc,
               ctx.msg);
        ctx = (sc_context){0};
        rc = sc_factorize(&ctx, dim, sp, &(sc_view){0, 0, 0}, 64, 64, NAN, &f);
        printf("  %-22s -> rc %d: %s (unspecified)\n", "zoom NaN", rc, ctx.msg);
        if (rc == SC_OK)
            CHECK(isfinite(f.zoom) && f.zoom > 0,
                  "zoom NaN accepted but factor zoom %g", f.zoom);
    }

    /* zoom <= 0 selects sc_fit_zoom */
    const double zs[] = {0, -1, -1e300};
    for (int k = 0; k < 3; k++) {
        const int64_t d2[3] = {30, 40, 50};
        const double s2[3] = {1, 2, 0.5};
        sc_context ctx = {0};
        sc_factor f;
        int rc = sc_factorize(&ctx, d2, s2, &(sc_view){10, 20, 30}, 120, 90,
                              zs[k], &f);
        CHECK(rc == SC_OK, "zoom %g: rc %d (%s)", zs[k], rc, ctx.msg);
        if (rc == SC_OK) {
            double z = sc_fit_zoom(d2, s2, 120, 90);
            CHECK(f.zoom == z, "zoom %g: factor zoom %.17g, sc_fit_zoom %.17g",
                  zs[k], f.zoom, z);
        }
    }
}

static void test_single_slices(void)
{
    static const int64_t dims[][3] = {{1, 1, 1},  {1, 64, 64}, {64, 1, 64},
                                      {64, 64, 1}, {1, 1, 64}, {64, 1, 1},
                                      {1, 64, 1}};
    const double sps[][3] = {{1, 1, 1}, {0.5, 2, 3}};
    int n = 0;
    for (int di = 0; di < 7; di++)
        for (int si = 0; si < 2; si++)
            for (int k = 0; k < 120; k++) {
                sc_view v;
                if (k < 20) {
                    static const double S[] = {0, 90, 180, 270, 45, -90};
                    v = (sc_view){S[k % 6], S[(k / 6) % 6], S[(k / 3) % 6]};
                } else {
                    v = (sc_view){urange(-360, 360), urange(-180, 180),
                                  urange(-360, 360)};
                }
                sc_context ctx = {0};
                sc_factor f;
                int rc = sc_factorize(&ctx, dims[di], sps[si], &v, 48, 40, 0,
                                      &f);
                CHECK(rc == SC_OK, "slab %s: rc %d (%s)",
                      vstr(&v, dims[di], sps[si], 48, 40, 0), rc, ctx.msg);
                if (rc != SC_OK)
                    continue;
                n++;
                check_factor(&f, dims[di], sps[si], &v, 48, 40, 0, 12);
            }
    printf("slabs: %d factorizations checked\n", n);
}

static void test_fit_zoom(void)
{
    static const cfg fc[] = {
        {{64, 64, 64}, {1, 1, 1}, 256, 256, 0},
        {{181, 217, 181}, {1, 1, 1}, 256, 256, 0},
        {{168, 206, 128}, {1.2, 0.9375, 0.9375}, 300, 200, 0},
        {{10, 200, 3}, {1, 1, 4}, 64, 512, 0},
        {{1, 50, 50}, {1, 1, 1}, 100, 100, 0},
        {{1, 1, 1}, {2, 3, 4}, 17, 9, 0},
        {{1000, 2, 2}, {0.1, 1, 1}, 640, 480, 0},
    };
    for (int ci = 0; ci < (int)(sizeof fc / sizeof fc[0]); ci++) {
        const cfg *c = &fc[ci];
        double z = sc_fit_zoom(c->dim, c->sp, c->W, c->H);
        double r = fit_zoom_reference_radius(c->dim, c->sp);
        double half = (c->W < c->H ? c->W : c->H) / 2.0;
        printf("fit_zoom dim=%lldx%lldx%lld sp=(%g,%g,%g) %dx%d: zoom %.9g "
               "(sphere radius %.6g px, half image %.6g px)\n",
               (long long)c->dim[0], (long long)c->dim[1], (long long)c->dim[2],
               c->sp[0], c->sp[1], c->sp[2], c->W, c->H, z, z * r, half);
        CHECK(isfinite(z) && z > 0, "fit_zoom: %g", z);
        if (!(isfinite(z) && z > 0))
            continue;
        CHECK(z * r <= half * (1 + 1e-12),
              "fit_zoom: bounding sphere radius %.17g px exceeds half image "
              "%.17g",
              z * r, half);
        CHECK(z * r >= half * 0.5,
              "fit_zoom: bounding sphere radius %.17g px is less than half of "
              "the half image %.17g (zoom far too small)",
              z * r, half);
        for (int k = 0; k < 100; k++) {
            sc_view v = {urange(-360, 360), urange(-180, 180),
                         urange(-360, 360)};
            double R[9];
            contract_rotation(v.az, v.el, v.roll, R);
            for (int corner = 0; corner < 8; corner++) {
                double p[3];
                for (int a = 0; a < 3; a++) {
                    double lo, hi;
                    contract_bounds(c->dim[a], &lo, &hi);
                    double idx = (corner >> a) & 1 ? hi : lo;
                    p[a] = (idx - (double)(c->dim[a] - 1) / 2) * c->sp[a];
                }
                double ex = R[0] * p[0] + R[1] * p[1] + R[2] * p[2];
                double ey = R[3] * p[0] + R[4] * p[1] + R[5] * p[2];
                /* pixel coordinate (centre of pixel 0 at 0): inside means
                 * in [-0.5, W-0.5] */
                double px = ex * z + c->W / 2.0 - 0.5;
                double py = c->H / 2.0 - 0.5 - ey * z;
                CHECK(px >= -0.5 - 1e-9 && px <= c->W - 0.5 + 1e-9 &&
                          py >= -0.5 - 1e-9 && py <= c->H - 0.5 + 1e-9,
                      "fit_zoom view (%g,%g,%g): corner %d projects to pixel "
                      "(%g,%g) outside %dx%d",
                      v.az, v.el, v.roll, corner, px, py, c->W, c->H);
            }
        }
    }
}

static void test_view_parse(void)
{
    struct {
        const char *text;
        double az, el, roll;
    } good[] = {
        {"30", 30, 0, 0},
        {"30,20", 30, 20, 0},
        {"30,20,10", 30, 20, 10},
        {"-45.5,0.25,1e2", -45.5, 0.25, 100},
        {"0,0,0", 0, 0, 0},
    };
    for (int k = 0; k < (int)(sizeof good / sizeof good[0]); k++) {
        sc_context ctx = {0};
        sc_view v = {-1, -1, -1};
        int rc = sc_view_parse(&ctx, good[k].text, &v);
        CHECK(rc == SC_OK && v.az == good[k].az && v.el == good[k].el &&
                  v.roll == good[k].roll,
              "sc_view_parse(\"%s\"): rc %d (%s) -> (%g,%g,%g), expected "
              "(%g,%g,%g)",
              good[k].text, rc, ctx.msg, v.az, v.el, v.roll, good[k].az,
              good[k].el, good[k].roll);
    }
    const char *bad[] = {"", "a,b", "1,2,3,4", "nan", "30,nan", "inf",
                         "30x"};
    printf("sc_view_parse errors:\n");
    for (int k = 0; k < (int)(sizeof bad / sizeof bad[0]); k++) {
        sc_context ctx = {0};
        sc_view v;
        int rc = sc_view_parse(&ctx, bad[k], &v);
        /* the brief names the first four; the rest are the same kind of bad
         * text (non-finite, empty field, trailing junk) */
        CHECK(rc == SC_EINVAL && ctx.msg[0],
              "sc_view_parse(\"%s\"): rc %d (%s), expected SC_EINVAL", bad[k],
              rc, ctx.msg);
        printf("  \"%s\" -> rc %d: %s\n", bad[k], rc, ctx.msg);
    }
    /* whitespace and empty fields: unspecified, print only */
    const char *odd[] = {" 30 , 20 ", "1,,2", "1,2,"};
    for (int k = 0; k < 3; k++) {
        sc_context ctx = {0};
        sc_view v = {0, 0, 0};
        int rc = sc_view_parse(&ctx, odd[k], &v);
        printf("  \"%s\" -> rc %d (%g,%g,%g) %s (unspecified)\n", odd[k], rc,
               v.az, v.el, v.roll, ctx.msg);
    }
}

int main(void)
{
    test_rotation();
    test_axis_bounds();
    test_recompose();
    test_paper_eq2();
    test_axis_switch();
    test_degenerate();
    test_errors();
    test_single_slices();
    test_fit_zoom();
    test_view_parse();
    printf("test_factor: %d checks, %d failed\n", tu_checks, tu_failures);
    return tu_failures ? 1 : 0;
}
