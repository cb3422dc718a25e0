/* The pipeline as a user sees it: handlers switched at run time on one
 * pipeline give the same images as fresh pipelines; the grey modes go
 * through the lut classifier's colours; per-handler timings are counted;
 * VolPack's example brain renders; a commit that fails (a colour map that
 * does not exist) changes nothing: the same image as before, every
 * handler and parameter as it was. */
#include <math.h>
#include <unistd.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"

#define DEN "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den"

static int render(sc_context *ctx, sc_pipeline *p, const sc_volume *vol,
                  sc_image **img, sc_frame_stats *st, int timings)
{
    sc_render_options ro = {0};
    ro.engine = SC_ENGINE_SERIAL;
    ro.width = 96;
    ro.height = 80;
    ro.view.az = 25;
    ro.view.el = 15;
    ro.timings = timings;
    return sc_render(ctx, vol, p, &ro, img, st);
}

static int identical(const sc_image *a, const sc_image *b)
{
    return a->width == b->width && a->height == b->height &&
           !memcmp(a->px, b->px, sizeof(float) * 3 * (size_t)a->width * a->height);
}

static void test_switching(const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL, *fresh = NULL;
    sc_image *mip1 = NULL, *ea = NULL, *mip2 = NULL, *ref = NULL;
    sc_frame_stats st;

    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, render(&ctx, p, vol, &mip1, &st, 0));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "ea"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, "ramp"));
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "ramp.max_opacity", "0.2"));
    TU_OK(&ctx, render(&ctx, p, vol, &ea, &st, 0));
    TU_CHECK(!identical(mip1, ea), "switching mip -> ea did not change the image");

    /* the same ea state built from scratch gives the same image */
    TU_OK(&ctx, sc_pipeline_create(&ctx, &fresh));
    TU_OK(&ctx, sc_pipeline_select(&ctx, fresh, SC_INTEGRATE, "ea"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, fresh, SC_CLASSIFY, "ramp"));
    TU_OK(&ctx, sc_pipeline_set(&ctx, fresh, "ramp.max_opacity", "0.2"));
    TU_OK(&ctx, render(&ctx, fresh, vol, &ref, &st, 0));
    TU_CHECK(identical(ea, ref), "run-time switch differs from a fresh pipeline");

    /* back to mip: bit-identical to the first frame */
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "mip"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, "window"));
    TU_OK(&ctx, render(&ctx, p, vol, &mip2, &st, 0));
    TU_CHECK(identical(mip1, mip2), "mip after a round trip through ea differs");

    /* a bad staged value is refused at once and changes nothing */
    TU_CHECK(sc_pipeline_set(&ctx, p, "xray.gain", "-3") == SC_EINVAL,
             "negative gain accepted");
    TU_CHECK(strstr(ctx.msg, "xray.gain") != NULL, "message: %s", ctx.msg);
    TU_OK(&ctx, render(&ctx, p, vol, &mip2, &st, 0));
    TU_CHECK(identical(mip1, mip2), "a refused set changed the image");

    /* a non-runtime parameter that fails at commit leaves a usable pipeline */
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "lut.colormap", "no-such-map"));
    TU_CHECK(sc_pipeline_commit(&ctx, p) == SC_EINVAL,
             "unknown colour map accepted at commit");
    TU_CHECK(strstr(ctx.msg, "no-such-map") != NULL, "message: %s", ctx.msg);
    TU_OK(&ctx, render(&ctx, p, vol, &mip2, &st, 0));
    TU_CHECK(identical(mip1, mip2), "pipeline unusable after a failed commit");

    sc_image_destroy(&mip1);
    sc_image_destroy(&mip2);
    sc_image_destroy(&ea);
    sc_image_destroy(&ref);
    sc_pipeline_destroy(&p);
    sc_pipeline_destroy(&fresh);
}

static void test_colorize(const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *grey = NULL, *lut = NULL;
    sc_frame_stats st;
    sc_colormap hot;
    int coloured = 0;

    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, render(&ctx, p, vol, &grey, &st, 0));
    /* grey preset: the identity, so the same picture within a level */
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, "lut"));
    TU_OK(&ctx, render(&ctx, p, vol, &lut, &st, 0));
    {
        tu_diff d = tu_image_diff(lut, grey, 1, NULL);
        TU_CHECK(d.max_diff <= 1, "mip via lut grey differs by %d levels", d.max_diff);
    }
    /* hot: every pixel is hot(its grey value), to the table's
     * interpolation (a level). */
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "lut.colormap", "hot"));
    TU_OK(&ctx, render(&ctx, p, vol, &lut, &st, 0));
    TU_OK(&ctx, sc_colormap_preset(&ctx, "hot", &hot));
    {
        int worst = 0;
        for (int i = 0; i < grey->width * grey->height; i++) {
            float c[4];
            sc_colormap_lookup(&hot, grey->px[3 * i], c);
            for (int k = 0; k < 3; k++) {
                int d = abs((int)sc_to_u8(c[k]) - (int)sc_to_u8(lut->px[3 * i + k]));
                if (d > worst) worst = d;
            }
            if (sc_to_u8(lut->px[3 * i]) != sc_to_u8(lut->px[3 * i + 2]))
                coloured++;
        }
        TU_CHECK(coloured > grey->width * grey->height / 10,
                 "mip through hot is not coloured (%d pixels)", coloured);
        printf("mip through 'hot': %d coloured pixels, worst %d levels from hot(grey)\n",
               coloured, worst);
        TU_CHECK(worst <= 1, "mip through hot is %d levels from hot(mip)", worst);
    }
    /* viridis(0) is purple, but a ray that misses the volume stays black */
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "lut.colormap", "viridis"));
    TU_OK(&ctx, render(&ctx, p, vol, &lut, &st, 0));
    TU_CHECK(lut->px[0] == 0 && lut->px[1] == 0 && lut->px[2] == 0,
             "corner pixel (a miss) is %g,%g,%g, not black", lut->px[0],
             lut->px[1], lut->px[2]);
    sc_image_destroy(&grey);
    sc_image_destroy(&lut);
    sc_pipeline_destroy(&p);
}

static void test_timings(const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    sc_frame_stats st;
    double sum = 0;

    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, render(&ctx, p, vol, &img, &st, 1));
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        sum += st.stage_ms[s];
    TU_CHECK(st.stage_calls[SC_RESAMPLE] > 0 && st.stage_calls[SC_INTEGRATE] > 0 &&
                 st.stage_calls[SC_WARP] == 1,
             "calls resample %llu integrate %llu warp %llu",
             (unsigned long long)st.stage_calls[SC_RESAMPLE],
             (unsigned long long)st.stage_calls[SC_INTEGRATE],
             (unsigned long long)st.stage_calls[SC_WARP]);
    TU_CHECK(st.stage_ms[SC_RESAMPLE] > 0 && sum + st.setup_ms <= st.frame_ms + 1e-6,
             "stage sum %.3f + setup %.3f vs frame %.3f ms", sum, st.setup_ms,
             st.frame_ms);
    TU_CHECK(st.samples > 0, "no samples counted");
    TU_CHECK(sc_pipeline_active(p, SC_RESAMPLE)->calls ==
                 st.stage_calls[SC_RESAMPLE],
             "instance counters not updated");
    /* without --timings no handler is timed */
    TU_OK(&ctx, render(&ctx, p, vol, &img, &st, 0));
    TU_CHECK(st.stage_calls[SC_RESAMPLE] == 0, "timed without timings");
    sc_image_destroy(&img);
    sc_pipeline_destroy(&p);
}

static void test_den(void)
{
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    sc_frame_stats st;
    if (access(DEN, R_OK) != 0) {
        TU_CHECK(!tu_env_flag("CI"), "%s missing under CI (libvolpack1-dev)", DEN);
        printf("skip: %s missing\n", DEN);
        return;
    }
    TU_OK(&ctx, sc_volume_load(&ctx, DEN, NULL, &vol));
    if (!vol)
        return;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, render(&ctx, p, vol, &img, &st, 0));
    if (img) {
        double nb = tu_nonblack_fraction(img);
        char path[512];
        printf("brainsmall.den: %lldx%lldx%lld, %.1f %% of the image non-black\n",
               (long long)vol->dim[0], (long long)vol->dim[1],
               (long long)vol->dim[2], 100 * nb);
        TU_CHECK(nb > 0.15 && nb < 0.95, "den brain covers %.3f of the image", nb);
        tu_tmp_path(path, sizeof path, "brainsmall_mip.png");
        TU_OK(&ctx, sc_png_write(&ctx, path, img));
    }
    sc_image_destroy(&img);
    sc_pipeline_destroy(&p);
    sc_volume_destroy(&vol);
}

/* One pipeline, a volume destroyed and another made (malloc often gives
 * the new voxels the old address): the engine's caches (brick min/max,
 * layouts) must notice, so the frame equals a fresh pipeline's. */
static void test_volume_reuse(void)
{
    const int64_t dim[3] = {40, 36, 32};
    sc_context ctx = {0};
    sc_pipeline *p = NULL, *fresh = NULL;
    sc_render_options ro = {0};
    sc_image *a = NULL, *b = NULL;
    int same_address = 0;
    ro.engine = SC_ENGINE_THREADS;
    ro.width = 64;
    ro.height = 64;
    ro.view = (sc_view){30, 20, 0};
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    for (int round = 0; round < 4 && p; round++) {
        sc_volume *v = NULL;
        const void *old = NULL;
        TU_OK(&ctx, sc_volume_create(&ctx, dim, SC_U8, 0, &v));
        if (!v)
            break;
        /* round 0: one bright block; then a block elsewhere */
        for (int64_t k = 8; k < 16; k++)
            for (int64_t j = 8; j < 16; j++)
                for (int64_t i = 0; i < 10; i++) {
                    int64_t x = round % 2 ? 29 + i : i + 2;
                    ((uint8_t *)v->data)[(k * dim[1] + j) * dim[0] + x] = 200;
                }
        sc_volume_update_range(v);
        old = v->data;
        TU_OK(&ctx, sc_render(&ctx, v, p, &ro, &a, NULL));
        TU_OK(&ctx, sc_pipeline_create(&ctx, &fresh));
        TU_OK(&ctx, sc_render(&ctx, v, fresh, &ro, &b, NULL));
        sc_pipeline_destroy(&fresh);
        if (a && b) {
            tu_diff d = tu_image_diff(a, b, 0, NULL);
            TU_CHECK(d.max_diff == 0, "round %d: a reused pipeline renders a new "
                     "volume differently (max diff %d)", round, d.max_diff);
        }
        sc_volume_destroy(&v);
        {
            sc_volume *probe = NULL;
            TU_OK(&ctx, sc_volume_create(&ctx, dim, SC_U8, 0, &probe));
            same_address += probe && probe->data == old;
            sc_volume_destroy(&probe);
        }
    }
    printf("volume reuse: the voxels got the old address again %d of 4 times\n",
           same_address);
    sc_image_destroy(&a);
    sc_image_destroy(&b);
    sc_pipeline_destroy(&p);
}

static const char *lut_colormap(sc_pipeline *p)
{
    sc_handler *h = sc_pipeline_handler(p, SC_CLASSIFY, "lut");
    const sc_param *q = h ? sc_param_find(h->cls->params, "colormap") : NULL;
    return q ? *(char **)((char *)h->priv + q->offset) : "(none)";
}

static double lut_lo(sc_pipeline *p)
{
    sc_handler *h = sc_pipeline_handler(p, SC_CLASSIFY, "lut");
    const sc_param *q = h ? sc_param_find(h->cls->params, "lo") : NULL;
    return q ? *(double *)((char *)h->priv + q->offset) : NAN;
}

/* Issue 15: bone and a window, then a commit with a colour map that does
 * not exist (found only when lut initialises) next to valid changes. */
static void test_atomic_commit(const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL, *copy = NULL;
    sc_image *before = NULL, *after = NULL;
    sc_frame_stats st;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, sc_pipeline_create(&ctx, &copy));
    if (!p || !copy)
        return;
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "ea"));
    TU_OK(&ctx, sc_pipeline_apply_tf(&ctx, p, "bone"));
    TU_OK(&ctx, sc_pipeline_set_window(&ctx, p, 40, 110));
    TU_OK(&ctx, render(&ctx, p, vol, &before, &st, 0));

    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_SHADE, "phong"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "mip"));
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "lut.max_opacity", "0.25"));
    TU_OK(&ctx, sc_pipeline_set_window(&ctx, p, 0, 255));
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "lut.colormap", "no-such-map"));
    TU_CHECK(sc_pipeline_commit(&ctx, p) == SC_EINVAL &&
                 strstr(ctx.msg, "lut.colormap") && strstr(ctx.msg, "no-such-map"),
             "the commit of an unknown colour map: %s", ctx.msg);
    TU_CHECK(!strcmp(lut_colormap(p), "bone"), "lut.colormap is now '%s', not bone",
             lut_colormap(p));
    TU_CHECK(lut_lo(p) == 40, "lut.lo is now %g, not 40", lut_lo(p));
    TU_CHECK(!strcmp(sc_pipeline_active(p, SC_INTEGRATE)->cls->name, "ea") &&
                 !strcmp(sc_pipeline_active(p, SC_SHADE)->cls->name, "none"),
             "handlers switched by a failed commit");
    ctx = (sc_context){0};
    TU_OK(&ctx, render(&ctx, p, vol, &after, &st, 0));
    TU_CHECK(before && after && identical(before, after),
             "the image after a failed commit differs from the one before");
    /* and sc_pipeline_copy commits the same way: a copy of p is p */
    TU_OK(&ctx, sc_pipeline_copy(&ctx, copy, p));
    TU_CHECK(!strcmp(lut_colormap(copy), "bone") && lut_lo(copy) == 40,
             "the copy: %s, lo %g", lut_colormap(copy), lut_lo(copy));
    sc_image_destroy(&after);
    TU_OK(&ctx, render(&ctx, copy, vol, &after, &st, 0));
    TU_CHECK(before && after && identical(before, after), "the copy renders differently");
    sc_image_destroy(&before);
    sc_image_destroy(&after);
    sc_pipeline_destroy(&p);
    sc_pipeline_destroy(&copy);
}

int main(void)
{
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    TU_OK(&ctx, sc_phantom_create(&ctx, "shepp-logan", 48, 0, &vol));
    if (vol) {
        test_switching(vol);
        test_colorize(vol);
        test_timings(vol);
        test_atomic_commit(vol);
    }
    test_den();
    test_volume_reuse();
    sc_volume_destroy(&vol);
    printf("%d failure(s)\n", tu_failures);
    return tu_exit_status();
}
