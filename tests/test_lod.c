/* Level of detail (the render server's interactive frames under a budget):
 *
 * - sc_volume_downsample: dims ceil(n/2), every voxel the mean of its
 *   2×2×2 block (the voxels that exist at odd dims; integers rounded half
 *   up, floats over their finite values), spacing doubled except on
 *   1-voxel axes, type, slope, inter and the value range kept; twice gives
 *   the quarter level;
 * - sc_pipeline_copy: the copy has the source's handlers and parameters
 *   and renders the same bytes; a second copy re-initialises nothing;
 * - sc_render_coarse: the same image size and camera as the full render,
 *   the brightness kept (auto window over the same range), and the picture
 *   where the full one is: the centroid of an off-centre blob on an odd
 *   grid within 0.35 pixel (xray, grey: a black background, so the blob
 *   and not the box decides), where the uncorrected render is more off. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"

static double block_mean(const sc_volume *v, int64_t i, int64_t j, int64_t k, int *count)
{
    double sum = 0;
    int n = 0;
    for (int64_t z = 2 * k; z < 2 * k + 2 && z < v->dim[2]; z++)
        for (int64_t y = 2 * j; y < 2 * j + 2 && y < v->dim[1]; y++)
            for (int64_t x = 2 * i; x < 2 * i + 2 && x < v->dim[0]; x++) {
                double s = 0;
                switch (v->type) {
                case SC_U8: s = ((uint8_t *)v->data)[x + v->dim[0] * (y + v->dim[1] * z)]; break;
                case SC_I16: s = ((int16_t *)v->data)[x + v->dim[0] * (y + v->dim[1] * z)]; break;
                case SC_F32: s = ((float *)v->data)[x + v->dim[0] * (y + v->dim[1] * z)]; break;
                default: break;
                }
                if (isfinite(s)) {
                    sum += s;
                    n++;
                }
            }
    *count = n;
    return n ? sum / n : NAN;
}

static double stored(const sc_volume *v, int64_t idx)
{
    switch (v->type) {
    case SC_U8: return ((uint8_t *)v->data)[idx];
    case SC_I16: return ((int16_t *)v->data)[idx];
    case SC_F32: return ((float *)v->data)[idx];
    default: return NAN;
    }
}

/* Every voxel of d against the means of v's blocks. */
static void check_downsample(const char *label, const sc_volume *v)
{
    sc_context ctx = {0};
    sc_volume *d = NULL;
    int bad = 0;
    TU_OK(&ctx, sc_volume_downsample(&ctx, v, 0, &d));
    if (!d)
        return;
    for (int a = 0; a < 3; a++) {
        TU_CHECK(d->dim[a] == (v->dim[a] + 1) / 2, "%s: dim[%d] %lld of %lld", label, a,
                 (long long)d->dim[a], (long long)v->dim[a]);
        double want = v->dim[a] > 1 ? 2 * v->spacing[a] : v->spacing[a];
        TU_CHECK(d->spacing[a] == want, "%s: spacing[%d] %g, want %g", label, a,
                 d->spacing[a], want);
    }
    TU_CHECK(d->type == v->type && d->slope == v->slope && d->inter == v->inter,
             "%s: type, slope, inter kept", label);
    TU_CHECK(d->vmin == v->vmin && d->vmax == v->vmax, "%s: range %g..%g, want %g..%g",
             label, d->vmin, d->vmax, v->vmin, v->vmax);
    TU_CHECK(d->serial != 0 && d->serial != v->serial, "%s: a volume of its own", label);
    for (int64_t k = 0; k < d->dim[2]; k++)
        for (int64_t j = 0; j < d->dim[1]; j++)
            for (int64_t i = 0; i < d->dim[0]; i++) {
                int n;
                double m = block_mean(v, i, j, k, &n);
                double want = v->type == SC_F32 ? (double)(float)m : floor(m + 0.5);
                double got = stored(d, i + d->dim[0] * (j + d->dim[1] * k));
                if (!(got == want || (isnan(got) && isnan(want))) && bad++ < 5)
                    TU_CHECK(0, "%s: voxel (%lld,%lld,%lld) = %g, want %g (mean of %d)",
                             label, (long long)i, (long long)j, (long long)k, got, want, n);
            }
    sc_volume_destroy(&d);
}

static void test_downsample(void)
{
    sc_context ctx = {0};
    sc_volume *v = NULL, *d = NULL, *q = NULL;
    /* u8, odd x, even y, a 1-voxel z; values chosen so means end in .5 */
    TU_OK(&ctx, sc_volume_create(&ctx, (int64_t[3]){5, 4, 1}, SC_U8, 0, &v));
    if (v) {
        uint8_t *p = v->data;
        for (int i = 0; i < 20; i++)
            p[i] = (uint8_t)(i * 13 % 251);
        v->spacing[0] = 0.5;
        v->spacing[1] = 1.5;
        v->spacing[2] = 3;
        sc_volume_update_range(v);
        check_downsample("u8 5x4x1", v);
        /* exact values: block (0,0) = mean(0, 13, 65, 78) = 39 */
        TU_OK(&ctx, sc_volume_downsample(&ctx, v, 0, &d));
        TU_CHECK(d && ((uint8_t *)d->data)[0] == 39, "u8 block (0,0): %d, want 39",
                 d ? ((uint8_t *)d->data)[0] : -1);
        /* the odd column: block (2,0) = mean(52, 117) = 84.5 -> 85 */
        TU_CHECK(d && ((uint8_t *)d->data)[2] == 85, "u8 block (2,0): %d, want 85",
                 d ? ((uint8_t *)d->data)[2] : -1);
        TU_CHECK(d && d->dim[2] == 1 && d->spacing[2] == 3, "a 1-voxel axis stays, its slab too");
        /* twice: the quarter level */
        if (d) {
            TU_OK(&ctx, sc_volume_downsample(&ctx, d, 0, &q));
            TU_CHECK(q && q->dim[0] == 2 && q->dim[1] == 1 && q->dim[2] == 1 &&
                     q->spacing[0] == 2 && q->spacing[1] == 6,
                     "quarter level: dims %lldx%lldx%lld spacing %g,%g", q ? (long long)q->dim[0] : 0,
                     q ? (long long)q->dim[1] : 0, q ? (long long)q->dim[2] : 0,
                     q ? q->spacing[0] : 0, q ? q->spacing[1] : 0);
        }
        sc_volume_destroy(&q);
        sc_volume_destroy(&d);
        sc_volume_destroy(&v);
    }
    /* i16 with negative values and a scaling, odd on every axis */
    TU_OK(&ctx, sc_volume_create(&ctx, (int64_t[3]){7, 3, 5}, SC_I16, 0, &v));
    if (v) {
        int16_t *p = v->data;
        for (int i = 0; i < 7 * 3 * 5; i++)
            p[i] = (int16_t)((i * 7919) % 2001 - 1000);
        v->slope = -0.25;
        v->inter = 7;
        sc_volume_update_range(v);
        check_downsample("i16 7x3x5 scaled", v);
        sc_volume_destroy(&v);
    }
    /* f32 with NaN and infinity: the mean of the finite ones */
    TU_OK(&ctx, sc_volume_create(&ctx, (int64_t[3]){4, 4, 3}, SC_F32, 0, &v));
    if (v) {
        float *p = v->data;
        for (int i = 0; i < 48; i++)
            p[i] = (float)(i * 0.37 - 5);
        p[0] = NAN;
        p[5] = INFINITY;
        p[47] = NAN;
        sc_volume_update_range(v);
        check_downsample("f32 4x4x3 with NaN", v);
        sc_volume_destroy(&v);
    }
    /* a single voxel, and a 2-voxel axis becoming one */
    TU_OK(&ctx, sc_volume_create(&ctx, (int64_t[3]){1, 1, 1}, SC_U8, 0, &v));
    if (v) {
        ((uint8_t *)v->data)[0] = 200;
        sc_volume_update_range(v);
        check_downsample("u8 1x1x1", v);
        sc_volume_destroy(&v);
    }
    TU_OK(&ctx, sc_volume_create(&ctx, (int64_t[3]){2, 1, 3}, SC_U8, 0, &v));
    if (v) {
        for (int i = 0; i < 6; i++)
            ((uint8_t *)v->data)[i] = (uint8_t)(40 * i + 1);
        sc_volume_update_range(v);
        check_downsample("u8 2x1x3", v);
        sc_volume_destroy(&v);
    }
    /* a limit is a clear error */
    TU_OK(&ctx, sc_volume_create(&ctx, (int64_t[3]){64, 64, 64}, SC_U8, 0, &v));
    if (v) {
        int rc = sc_volume_downsample(&ctx, v, 1000, &d);
        TU_CHECK(rc == SC_ELIMIT && d == NULL, "over max_bytes: %s (%s)", sc_strerror(rc), ctx.msg);
        sc_volume_destroy(&v);
    }
}

/* The centroid (x, y) of the image's brightness. */
static void centroid(const sc_image *img, double *cx, double *cy)
{
    double sx = 0, sy = 0, s = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const float *p = img->px + 3 * ((size_t)y * img->width + x);
            double w = p[0] + p[1] + p[2];
            sx += w * x;
            sy += w * y;
            s += w;
        }
    *cx = s > 0 ? sx / s : NAN;
    *cy = s > 0 ? sy / s : NAN;
}

static void test_render_coarse(void)
{
    sc_context ctx = {0};
    sc_volume *v = NULL, *d = NULL;
    sc_pipeline *p = NULL, *pc = NULL, *px = NULL;
    sc_image *full = NULL, *coarse = NULL, *copied = NULL;
    sc_render_options ro = {0};
    /* an off-centre blob on an odd grid, so the box filter shifts it */
    TU_OK(&ctx, sc_volume_create(&ctx, (int64_t[3]){41, 37, 33}, SC_U8, 0, &v));
    if (!v)
        return;
    for (int64_t k = 0; k < 33; k++)
        for (int64_t j = 0; j < 37; j++)
            for (int64_t i = 0; i < 41; i++) {
                double r2 = (i - 27.0) * (i - 27.0) + (j - 12.0) * (j - 12.0) +
                            (k - 20.0) * (k - 20.0);
                ((uint8_t *)v->data)[i + 41 * (j + 37 * k)] = (uint8_t)(250 * exp(-r2 / 30.0));
            }
    sc_volume_update_range(v);
    TU_OK(&ctx, sc_volume_downsample(&ctx, v, 0, &d));
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, sc_pipeline_create(&ctx, &pc));
    TU_OK(&ctx, sc_pipeline_create(&ctx, &px));
    if (!d || !p || !pc || !px)
        goto out;
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "xray"));
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "xray.gain", "0.05"));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    ro.engine = SC_ENGINE_THREADS;
    ro.threads = 2;
    ro.width = 160;
    ro.height = 120;
    ro.view = (sc_view){35, -20, 10, {0, 0}};

    /* the copy renders the same bytes, through its own caches */
    TU_OK(&ctx, sc_pipeline_copy(&ctx, px, p));
    TU_OK(&ctx, sc_render(&ctx, v, p, &ro, &full, NULL));
    TU_OK(&ctx, sc_render(&ctx, v, px, &ro, &copied, NULL));
    TU_CHECK(full && copied && !memcmp(full->px, copied->px,
                                       sizeof(float) * 3 * (size_t)ro.width * (size_t)ro.height),
             "a copied pipeline renders the same image");
    TU_CHECK(!strcmp(sc_pipeline_active(px, SC_INTEGRATE)->cls->name, "xray"),
             "the copy has the source's handlers");
    {
        /* a colour map (a non-runtime parameter: the handler re-initialises
         * once), then the same again: nothing to do */
        sc_pipeline *q = NULL;
        sc_handler *h;
        TU_OK(&ctx, sc_pipeline_create(&ctx, &q));
        if (q) {
            TU_OK(&ctx, sc_pipeline_apply_tf(&ctx, q, "viridis"));
            TU_OK(&ctx, sc_pipeline_commit(&ctx, q));
            TU_OK(&ctx, sc_pipeline_copy(&ctx, px, q));
            h = sc_pipeline_active(px, SC_CLASSIFY);
            TU_CHECK(h && !strcmp(h->cls->name, "lut"), "the copy selects lut");
            char buf[64] = "";
            if (h)
                sc_param_format(sc_param_find(h->cls->params, "colormap"), h->priv, buf, sizeof buf);
            TU_CHECK(!strcmp(buf, "viridis"), "the copy's colour map: '%s'", buf);
            TU_OK(&ctx, sc_pipeline_copy(&ctx, px, q));
            TU_CHECK(h && h->initialised, "copying again keeps the handler");
            sc_pipeline_destroy(&q);
        }
    }

    TU_OK(&ctx, sc_render_coarse(&ctx, v, d, p, pc, &ro, &coarse, NULL));
    if (full && coarse) {
        double fx, fy, cx, cy, ux, uy;
        TU_CHECK(coarse->width == full->width && coarse->height == full->height,
                 "the coarse image has the full size");
        centroid(full, &fx, &fy);
        centroid(coarse, &cx, &cy);
        double off = hypot(cx - fx, cy - fy);
        printf("centroid: full (%.2f, %.2f), coarse (%.2f, %.2f): %.3f px\n", fx, fy, cx, cy, off);
        TU_CHECK(off < 0.35, "the coarse picture is %.3f px from the full one", off);
        /* without the correction (the coarse volume as it is, at full's zoom) */
        {
            sc_render_options o = ro;
            sc_image *raw = NULL;
            o.zoom = sc_fit_zoom(v->dim, v->spacing, ro.width, ro.height);
            TU_OK(&ctx, sc_render(&ctx, d, pc, &o, &raw, NULL));
            if (raw) {
                centroid(raw, &ux, &uy);
                printf("uncorrected: %.3f px\n", hypot(ux - fx, uy - fy));
                TU_CHECK(hypot(ux - fx, uy - fy) > off + 0.2,
                         "the correction helps: %.3f px without, %.3f with",
                         hypot(ux - fx, uy - fy), off);
            }
            sc_image_destroy(&raw);
        }
        tu_diff df = tu_image_diff(coarse, full, 16, NULL);
        printf("coarse vs full: %.1f dB, %.2f %% off by > 16 levels\n", df.psnr, 100 * df.frac_over);
        TU_CHECK(df.psnr > 25, "the coarse picture is the full one, blurred: %.1f dB", df.psnr);
    }
    /* the same pipeline for both volumes is refused (the caches) */
    TU_CHECK(sc_render_coarse(&ctx, v, d, p, p, &ro, &coarse, NULL) == SC_EINVAL,
             "one pipeline for both is refused");
out:
    sc_image_destroy(&full);
    sc_image_destroy(&coarse);
    sc_image_destroy(&copied);
    sc_pipeline_destroy(&p);
    sc_pipeline_destroy(&pc);
    sc_pipeline_destroy(&px);
    sc_volume_destroy(&d);
    sc_volume_destroy(&v);
}

int main(void)
{
    test_downsample();
    test_render_coarse();
    return tu_exit_status();
}
