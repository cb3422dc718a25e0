/* Sub-pixel geometry of both engines against the contract's formulas.
 *
 * 1. A 3×3×3 block of 255 in a 33×29×25 zero volume with spacing
 *    (1, 1.5, 2), centred on voxel (22, 8, 16), i.e. at object point
 *    p = ((22-16)·1, (8-14)·1.5, (16-12)·2) = (6, -9, 8).  Rendered with
 *    mip at several views (W×H = 160×144, zoom 2.5 px per object unit), the
 *    intensity-weighted centroid of the image must sit at the projection of
 *    p: e = R·p, column X = W/2 + zoom·e.x, row Y = H/2 − zoom·e.y (pixel
 *    (u,v) covers [u,u+1)×[v,v+1), its ray at its centre).  The block and
 *    its trilinear blur are point-symmetric about p, so are their mip
 *    images about the projection.  Tolerance: 0.1 pixel for the ray
 *    caster (measured: <= 0.02), 0.25 pixel for bilinear shear-warp
 *    (measured: <= 0.11; its resample and warp blur, but should not
 *    shift).  Both are well under the half pixel of the classic
 *    pixel-centre bugs (u vs u+0.5, W/2 vs (W-1)/2), which this catches.
 * 2. Orientation at view 0,0,0: a block at large i lies in the right half,
 *    one at large j in the top half.
 * 3. A single slice (nz = 1) renders non-black in both engines at four
 *    views (two nearly edge-on), and at view 0,0,0 through the slab of
 *    thickness sz its X-ray is 1 − exp(−gain·t·sz) and its ea with a step
 *    opacity AMAX is 1 − (1 − AMAX)^sz (ray caster within 0.01, shear-warp
 *    within 0.03).
 */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define W 160
#define H 144
#define ZOOM 2.5
#define TOL_RAYCAST 0.1   /* pixels */
#define TOL_SERIAL 0.25

static int make_block_volume(sc_context *ctx, const int64_t dim[3],
                             const double sp[3], const int64_t c[3], int half,
                             sc_volume **out)
{
    int st = sc_volume_create(ctx, dim, SC_U8, 0, out);
    uint8_t *d;
    if (st != SC_OK)
        return st;
    d = (*out)->data;
    for (int64_t k = c[2] - half; k <= c[2] + half; k++)
        for (int64_t j = c[1] - half; j <= c[1] + half; j++)
            for (int64_t i = c[0] - half; i <= c[0] + half; i++)
                if (i >= 0 && j >= 0 && k >= 0 && i < dim[0] && j < dim[1] &&
                    k < dim[2])
                    d[i + dim[0] * (j + dim[1] * k)] = 255;
    for (int a = 0; a < 3; a++)
        (*out)->spacing[a] = sp[a];
    sc_volume_update_range(*out);
    return SC_OK;
}

/* Projected centre of voxel c (continuous pixel coordinates). */
static void project(const sc_volume *vol, const sc_view *view, double zoom,
                    int w, int h, const int64_t c[3], double *X, double *Y)
{
    double R[9], p[3], e[3];
    sc_view_rotation(view, R);
    for (int a = 0; a < 3; a++)
        p[a] = ((double)c[a] - 0.5 * (double)(vol->dim[a] - 1)) *
               vol->spacing[a];
    for (int r = 0; r < 3; r++)
        e[r] = R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2];
    *X = 0.5 * w + zoom * e[0];
    *Y = 0.5 * h - zoom * e[1];
}

static sc_image *render(sc_context *ctx, const sc_volume *vol, sc_engine eng,
                        const char *mode, const sc_view *view, double zoom,
                        const char *const *kv)
{
    tu_render_spec rs;
    sc_image *img = NULL;
    memset(&rs, 0, sizeof rs);
    rs.engine = eng;
    rs.mode = mode;
    rs.classify = "window";
    if (eng == SC_ENGINE_SERIAL) {
        rs.resample = "bilinear";
        rs.warp = "bilinear";
    }
    rs.params = kv;
    rs.view = *view;
    rs.width = W;
    rs.height = H;
    rs.zoom = zoom;
    TU_OK(ctx, tu_render(ctx, vol, &rs, &img, NULL));
    return img;
}

static void centroid_tests(sc_context *ctx)
{
    static const sc_view views[] = {
        {0, 0, 0},    {30, 0, 0},   {45, 0, 0},    {89, 0, 0},
        {90, 0, 0},   {20, 70, 0},  {30, 20, 40},  {-60, -35, 10},
        {135, 10, 0}, {180, 0, 0},  {200, 45, -70}, {10, -89, 0},
    };
    const int64_t dim[3] = {33, 29, 25}, c[3] = {22, 8, 16};
    const double sp[3] = {1.0, 1.5, 2.0};
    sc_volume *vol = NULL;
    double worst[2] = {0.0, 0.0};

    TU_OK(ctx, make_block_volume(ctx, dim, sp, c, 1, &vol));
    if (!vol)
        return;
    printf("block centroid vs projected centre (pixels):\n");
    printf("  %-14s %8s %8s   %-18s %-18s\n", "view", "X", "Y",
           "raycast dX,dY", "serial dX,dY");
    for (size_t vi = 0; vi < sizeof views / sizeof views[0]; vi++) {
        double X, Y, d[2][2];
        char vname[64];
        snprintf(vname, sizeof vname, "%g,%g,%g", views[vi].az, views[vi].el,
                 views[vi].roll);
        project(vol, &views[vi], ZOOM, W, H, c, &X, &Y);
        for (int e = 0; e < 2; e++) {
            sc_engine eng = e ? SC_ENGINE_SERIAL : SC_ENGINE_RAYCAST;
            double tol = e ? TOL_SERIAL : TOL_RAYCAST, cx, cy, wsum, dist;
            sc_image *img = render(ctx, vol, eng, "mip", &views[vi], ZOOM, NULL);
            d[e][0] = d[e][1] = NAN;
            if (!img)
                continue;
            wsum = tu_centroid(img, &cx, &cy);
            TU_CHECK(wsum > 0.0, "%s %s: black image", sc_engine_name(eng),
                     vname);
            d[e][0] = cx - X;
            d[e][1] = cy - Y;
            dist = hypot(d[e][0], d[e][1]);
            if (dist > worst[e]) worst[e] = dist;
            TU_CHECK(dist <= tol,
                     "%s view %s: centroid (%.3f, %.3f), expected (%.3f, "
                     "%.3f): off by %.3f px (tolerance %.2f)",
                     sc_engine_name(eng), vname, cx, cy, X, Y, dist, tol);
            if (!(dist <= tol)) {
                char name[128];
                snprintf(name, sizeof name, "geometry_%s_%s.png",
                         sc_engine_name(eng), vname);
                char path[1024];
                tu_tmp_path(path, sizeof path, name);
                if (sc_png_write(ctx, path, img) == SC_OK)
                    printf("    wrote %s\n", path);
            }
            sc_image_destroy(&img);
        }
        printf("  %-14s %8.3f %8.3f   %+7.3f,%+7.3f    %+7.3f,%+7.3f\n",
               vname, X, Y, d[0][0], d[0][1], d[1][0], d[1][1]);
    }
    printf("  worst: raycast %.3f px (tol %.2f), serial %.3f px (tol %.2f)\n",
           worst[0], TOL_RAYCAST, worst[1], TOL_SERIAL);
    sc_volume_destroy(&vol);
}

static void orientation_tests(sc_context *ctx)
{
    const int64_t dim[3] = {33, 29, 25};
    const double sp[3] = {1.0, 1.5, 2.0};
    const int64_t at_i[3] = {28, 14, 12}, at_j[3] = {16, 24, 12};
    const sc_view front = {0, 0, 0};
    sc_volume *vi = NULL, *vj = NULL;

    TU_OK(ctx, make_block_volume(ctx, dim, sp, at_i, 1, &vi));
    TU_OK(ctx, make_block_volume(ctx, dim, sp, at_j, 1, &vj));
    if (!vi || !vj)
        goto done;
    for (int e = 0; e < 2; e++) {
        sc_engine eng = e ? SC_ENGINE_SERIAL : SC_ENGINE_RAYCAST;
        sc_image *a = render(ctx, vi, eng, "mip", &front, 0.0, NULL);
        sc_image *b = render(ctx, vj, eng, "mip", &front, 0.0, NULL);
        double cx, cy;
        if (a && tu_centroid(a, &cx, &cy) > 0.0) {
            printf("%s: block at +i: centroid (%.2f, %.2f) of %dx%d\n",
                   sc_engine_name(eng), cx, cy, W, H);
            TU_CHECK(cx > 0.5 * W + 10 && fabs(cy - 0.5 * H) < 2.0,
                     "%s: a block at +i must appear right of centre, got "
                     "(%.2f, %.2f)", sc_engine_name(eng), cx, cy);
        } else {
            TU_CHECK(0, "%s: +i block image black or missing",
                     sc_engine_name(eng));
        }
        if (b && tu_centroid(b, &cx, &cy) > 0.0) {
            printf("%s: block at +j: centroid (%.2f, %.2f)\n",
                   sc_engine_name(eng), cx, cy);
            TU_CHECK(cy < 0.5 * H - 10 && fabs(cx - 0.5 * W) < 2.0,
                     "%s: a block at +j must appear above the centre, got "
                     "(%.2f, %.2f)", sc_engine_name(eng), cx, cy);
        } else {
            TU_CHECK(0, "%s: +j block image black or missing",
                     sc_engine_name(eng));
        }
        sc_image_destroy(&a);
        sc_image_destroy(&b);
    }
done:
    sc_volume_destroy(&vi);
    sc_volume_destroy(&vj);
}

/* The block's centre (object (0,0,0): the pixel centre of (W/2, H/2))
 * against the slab's value; frees img. */
static void check_block(sc_image *img, sc_engine eng, const char *mode, const char *what,
                        const char *formula, double expect, double tol)
{
    float got = img->px[3 * ((size_t)(img->height / 2) * img->width + img->width / 2)];
    printf("nz=1 %s %s at the block: %.4f, expected %.4f\n", sc_engine_name(eng), mode,
           got, expect);
    TU_CHECK(fabs(got - expect) <= tol, "%s: slab %s %.4f, expected %s = %.4f "
             "(tolerance %.2f)", sc_engine_name(eng), what, got, formula, expect, tol);
    sc_image_destroy(&img);
}

/* --pan (sc_view.pan): the image centre looks at eye point (px, py), so
 * the picture moves by (−zoom·px, +zoom·py) pixels, in every engine. */
static void pan_tests(sc_context *ctx)
{
    const int64_t dim[3] = {33, 29, 25}, c[3] = {18, 12, 14};
    const double sp[3] = {1.0, 1.5, 2.0}, zoom = 2.5;
    static const sc_view views[] = {{0, 0, 0}, {30, 20, 40}, {100, -30, 0}};
    const double pan[2] = {4.2, -3.1};
    const sc_engine engines[] = {SC_ENGINE_RAYCAST, SC_ENGINE_SERIAL, SC_ENGINE_THREADS};
    sc_volume *vol = NULL;
    TU_OK(ctx, make_block_volume(ctx, dim, sp, c, 2, &vol));
    if (!vol)
        return;
    for (size_t v = 0; v < sizeof views / sizeof views[0]; v++)
        for (int e = 0; e < 3; e++) {
            sc_view moved = views[v];
            double x0, y0, x1, y1, tol = e ? TOL_SERIAL : TOL_RAYCAST;
            moved.pan[0] = pan[0];
            moved.pan[1] = pan[1];
            sc_image *a = render(ctx, vol, engines[e], "mip", &views[v], zoom, NULL);
            sc_image *b = render(ctx, vol, engines[e], "mip", &moved, zoom, NULL);
            if (a && b && tu_centroid(a, &x0, &y0) > 0 && tu_centroid(b, &x1, &y1) > 0) {
                double dx = x1 - x0 + zoom * pan[0], dy = y1 - y0 - zoom * pan[1];
                printf("pan %s view %g,%g,%g: moved by %+.3f,%+.3f px (error %.3f,%.3f)\n",
                       sc_engine_name(engines[e]), views[v].az, views[v].el,
                       views[v].roll, x1 - x0, y1 - y0, dx, dy);
                TU_CHECK(fabs(dx) < tol && fabs(dy) < tol, "%s: pan moved the "
                         "picture by %.3f,%.3f px, expected %.3f,%.3f",
                         sc_engine_name(engines[e]), x1 - x0, y1 - y0,
                         -zoom * pan[0], zoom * pan[1]);
            } else {
                TU_CHECK(0, "pan: %s image black or missing", sc_engine_name(engines[e]));
            }
            sc_image_destroy(&a);
            sc_image_destroy(&b);
        }
    {
        sc_factor f;
        sc_view bad = {0, 0, 0};
        bad.pan[0] = NAN;
        TU_CHECK(sc_factorize(ctx, dim, sp, &bad, W, H, zoom, &f) == SC_EINVAL &&
                 strstr(ctx->msg, "pan"), "a NaN pan: %s", ctx->msg);
        sc_error_clear(ctx);
    }
    sc_volume_destroy(&vol);
}

static void slab_tests(sc_context *ctx)
{
    const int64_t dim[3] = {33, 29, 1}, c[3] = {16, 14, 0};
    const double sp[3] = {1.0, 1.5, 2.0};
    static const sc_view views[] = {{0, 0, 0}, {30, 20, 0}, {80, 0, 0},
                                    {0, 90, 0}};
    const char *const xray_kv[] = {"xray.gain=0.5", NULL};
    sc_volume *vol = NULL;

    /* a 5×5 block so the centre pixel is flat in the data */
    TU_OK(ctx, make_block_volume(ctx, dim, sp, c, 2, &vol));
    if (!vol)
        return;
    for (size_t vi = 0; vi < sizeof views / sizeof views[0]; vi++)
        for (int e = 0; e < 2; e++) {
            sc_engine eng = e ? SC_ENGINE_SERIAL : SC_ENGINE_RAYCAST;
            sc_image *img = render(ctx, vol, eng, "mip", &views[vi], 0.0, NULL);
            double f = img ? tu_nonblack_fraction(img) : 0.0;
            printf("nz=1 %s view %g,%g,%g mip: %.2f %% of pixels lit\n",
                   sc_engine_name(eng), views[vi].az, views[vi].el,
                   views[vi].roll, 100.0 * f);
            /* at 80,0,0 and 0,90,0 the slab is seen (nearly) edge-on:
             * thin, but lit */
            TU_CHECK(f > 0.0, "%s: single slice at view %g,%g,%g renders "
                     "black", sc_engine_name(eng), views[vi].az,
                     views[vi].el, views[vi].roll);
            sc_image_destroy(&img);
        }

    /* ea through the slab at 0,0,0: t = 1 at the block, a step classifier
     * at 0.5 gives α₁ = AMAX = 0.3 over the slab's length sz, so
     * C = 1 − (1 − 0.3)^sz (the opacity correction for the length). */
    {
        const sc_view front = {0, 0, 0};
        const char *const ea_kv[] = {"ramp.t0=0.5", "ramp.t1=0.5",
                                     "ramp.max_opacity=0.3", NULL};
        double expect = 1.0 - pow(1.0 - 0.3, sp[2]);
        for (int e = 0; e < 2; e++) {
            sc_engine eng = e ? SC_ENGINE_SERIAL : SC_ENGINE_RAYCAST;
            double tol = e ? 0.03 : 0.01;
            tu_render_spec rs;
            sc_image *img = NULL;
            memset(&rs, 0, sizeof rs);
            rs.engine = eng;
            rs.mode = "ea";
            rs.classify = "ramp";
            rs.params = ea_kv;
            rs.view = front;
            rs.width = W;
            rs.height = H;
            rs.zoom = ZOOM;
            TU_OK(ctx, tu_render(ctx, vol, &rs, &img, NULL));
            if (!img)
                continue;
            check_block(img, eng, "ea", "ea", "1-(1-amax)^sz", expect, tol);
        }
    }

    /* X-ray through the slab at 0,0,0: ∫ t ds = 1 · sz at the block. */
    {
        const sc_view front = {0, 0, 0};
        double expect = 1.0 - exp(-0.5 * 1.0 * sp[2]);
        for (int e = 0; e < 2; e++) {
            sc_engine eng = e ? SC_ENGINE_SERIAL : SC_ENGINE_RAYCAST;
            double tol = e ? 0.03 : 0.01;
            sc_image *img = render(ctx, vol, eng, "xray", &front, ZOOM,
                                   xray_kv);
            if (!img)
                continue;
            check_block(img, eng, "xray", "X-ray", "1-exp(-gain*sz)", expect, tol);
        }
    }
    sc_volume_destroy(&vol);
}

int main(void)
{
    sc_context ctx = {0};
    double t0 = tu_ms();
    centroid_tests(&ctx);
    orientation_tests(&ctx);
    pan_tests(&ctx);
    slab_tests(&ctx);
    printf("time: %.2f s\n", (tu_ms() - t0) * 1e-3);
    return tu_exit_status();
}
