/* Turntables (issue 14): sc_view_turntable's view is the start view with
 * the object turned about its z axis, R(start)·Rz(angle), composed here
 * independently and compared (1e-7), with the right side coming to the
 * front; its angles print with "%.6f" and parse back to the same doubles.
 * Frame patterns: what is one, what is refused (exact messages), the names.
 * WebP: a lossless still and every frame of an animation decode (libwebp's
 * own decoder, libwebpdemux) to exactly the 8-bit values of the image, at
 * the timestamps of the frame rate; a lossy one decodes close to it;
 * misuse is refused with a message. */
#include <shearcast/shearcast.h>
#include <webp/decode.h>
#include <webp/demux.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"

#define DEG (3.14159265358979323846 / 180.0)

static void matmul(const double A[9], const double B[9], double C[9])
{
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
}

static void test_views(void)
{
    static const sc_view starts[] = {
        {0, 0, 0}, {180, 90, 0}, {30, 20, 10}, {10, 89.99999, 5}, {90, 0, 90},
        {-120, -45, 170}, {0, -90, 0}};
    static const double angles[] = {0, 30, 90, 137.5, 180, 270, -45, 359, 720, 1e-3};
    sc_context ctx = {0};
    for (size_t s = 0; s < sizeof starts / sizeof starts[0]; s++)
        for (size_t a = 0; a < sizeof angles / sizeof angles[0]; a++) {
            sc_view v;
            double R0[9], R[9], want[9], t = angles[a] * DEG, err = 0;
            const double Rz[9] = {cos(t), -sin(t), 0, sin(t), cos(t), 0, 0, 0, 1};
            TU_OK(&ctx, sc_view_turntable(&ctx, &starts[s], angles[a], &v));
            sc_view_rotation(&starts[s], R0);
            matmul(R0, Rz, want);
            sc_view_rotation(&v, R);
            for (int i = 0; i < 9; i++)
                err = fmax(err, fabs(R[i] - want[i]));
            TU_CHECK(err < 1e-7, "start %g,%g,%g turned %g: %g,%g,%g is %g off", starts[s].az,
                     starts[s].el, starts[s].roll, angles[a], v.az, v.el, v.roll, err);
            TU_CHECK(v.el >= -90 && v.el <= 90 && fabs(v.az) <= 180 && fabs(v.roll) <= 180,
                     "angles %g,%g,%g outside their ranges", v.az, v.el, v.roll);
            if (fmod(angles[a], 360) == 0)
                TU_CHECK(!memcmp(&v, &starts[s], sizeof v), "turned %g: not the start view",
                         angles[a]);
            else {
                /* printed as the CLI prints it, parsed as --view parses it */
                char text[128];
                sc_view back = {0};
                snprintf(text, sizeof text, "%.6f,%.6f,%.6f", v.az, v.el, v.roll);
                TU_OK(&ctx, sc_view_parse(&ctx, text, &back));
                TU_CHECK(back.az == v.az && back.el == v.el && back.roll == v.roll,
                         "%s parses to %.17g,%.17g,%.17g, not %.17g,%.17g,%.17g", text,
                         back.az, back.el, back.roll, v.az, v.el, v.roll);
            }
        }
    /* from the front (anterior), a quarter turn brings the patient's
     * right (+x) towards the viewer (eye +z) and keeps superior up */
    sc_view ant, v;
    double R[9];
    TU_OK(&ctx, sc_view_parse(&ctx, "anterior", &ant));
    TU_OK(&ctx, sc_view_turntable(&ctx, &ant, 90, &v));
    sc_view_rotation(&v, R);
    TU_CHECK(fabs(R[6] - 1) < 1e-9 && fabs(R[5] - 1) < 1e-9,
             "anterior turned 90: right -> eye z %g (want 1), superior -> eye y %g (want 1)",
             R[6], R[5]);
    ant.pan[0] = 3;
    TU_OK(&ctx, sc_view_turntable(&ctx, &ant, 45, &v));
    TU_CHECK(v.pan[0] == 3, "the pan is not kept");
    sc_view bad = {NAN, 0, 0};
    TU_CHECK(sc_view_turntable(&ctx, &bad, 10, &v) == SC_EINVAL &&
                 strstr(ctx.msg, "not finite"), "a NaN view: '%s'", ctx.msg);
}

static void pattern_ok(const char *pattern, int k, const char *want)
{
    sc_context ctx = {0};
    int is = -1;
    char buf[64];
    TU_OK(&ctx, sc_frame_pattern(&ctx, pattern, &is));
    TU_CHECK(is == 1, "%s: not a pattern", pattern);
    TU_OK(&ctx, sc_frame_path(&ctx, pattern, k, buf, sizeof buf));
    TU_CHECK(!strcmp(buf, want), "%s frame %d: '%s', want '%s'", pattern, k, buf, want);
}

static void pattern_bad(const char *pattern, const char *tail)
{
    sc_context ctx = {0};
    int is = -1;
    char want[256];
    snprintf(want, sizeof want, "%s: %s", pattern, tail);
    TU_CHECK(sc_frame_pattern(&ctx, pattern, &is) == SC_EINVAL && is == 0,
             "%s accepted", pattern);
    TU_CHECK(!strcmp(ctx.msg, want), "message '%s'\n  expected '%s'", ctx.msg, want);
}

static void test_patterns(void)
{
    sc_context ctx = {0};
    int is = -1;
    char small[12];
    pattern_ok("frames/%03d.png", 7, "frames/007.png");
    pattern_ok("%d.webp", 1234, "1234.webp");
    pattern_ok("a%%b/%05d.jpg", 42, "a%b/00042.jpg");
    pattern_ok("f%09d.png", 3, "f000000003.png");
    TU_OK(&ctx, sc_frame_pattern(&ctx, "spin.webp", &is));
    TU_CHECK(is == 0, "spin.webp is a pattern");
    const char *conv = "a frame pattern takes one %d or %0Nd (N 1..9; %% for a %), not ";
    char t[160];
    snprintf(t, sizeof t, "%s'%%03x'", conv);
    pattern_bad("f/%03x.png", t);
    snprintf(t, sizeof t, "%s'%%s'", conv);
    pattern_bad("%s.png", t);
    snprintf(t, sizeof t, "%s'%%3d'", conv);
    pattern_bad("f%3d.png", t);
    snprintf(t, sizeof t, "%s'%%010d'", conv);
    pattern_bad("f%010d.png", t);
    snprintf(t, sizeof t, "%s'%%'", conv);
    pattern_bad("f.png%", t);
    pattern_bad("f/%d_%d.png", "more than one frame number; a frame pattern takes one %d or %0Nd");
    pattern_bad("f/100%%.png", "a frame pattern needs a %d or %0Nd for the frame number "
                               "(%% alone is a literal %)");
    TU_CHECK(sc_frame_path(&ctx, "frames/%05d.png", 1, small, sizeof small) == SC_ELIMIT,
             "a name longer than the buffer: %s", ctx.msg);
    TU_CHECK(sc_frame_path(&ctx, "spin.webp", 1, small, sizeof small) == SC_EINVAL,
             "a frame path of no pattern");
}

/* A w×h image whose 8-bit values change with seed and cover 0..255. */
static sc_image *test_image(sc_context *ctx, int w, int h, int seed)
{
    sc_image *img = NULL;
    TU_OK(ctx, sc_image_create(ctx, w, h, &img));
    if (!img)
        return NULL;
    for (int i = 0; i < 3 * w * h; i++)
        img->px[i] = (float)((i * 37 + seed * 11) % 256) / 255.0f + (i % 5 == 0 ? 0.001f : 0);
    return img;
}

/* Whether rgb (3 bytes a pixel, or 4 with alpha 255) holds img's 8-bit
 * values exactly; else the largest difference. */
static int diff_u8(const sc_image *img, const uint8_t *px, int channels)
{
    int worst = 0;
    for (int i = 0; i < img->width * img->height; i++) {
        for (int c = 0; c < 3; c++) {
            int d = abs((int)px[channels * i + c] - (int)sc_to_u8(img->px[3 * i + c]));
            worst = d > worst ? d : worst;
        }
        if (channels == 4 && px[4 * i + 3] != 255)
            worst = 256;
    }
    return worst;
}

static void test_still(void)
{
    sc_context ctx = {0};
    sc_image *img = test_image(&ctx, 37, 21, 1);
    uint8_t *data = NULL;
    size_t len = 0;
    int w = 0, h = 0;
    if (!img)
        return;
    TU_OK(&ctx, sc_webp_encode(&ctx, img, 0, &data, &len));
    uint8_t *rgb = data ? WebPDecodeRGB(data, len, &w, &h) : NULL;
    TU_CHECK(rgb && w == 37 && h == 21, "the lossless WebP does not decode (%dx%d)", w, h);
    TU_CHECK(len > 16 && !memcmp(data + 12, "VP8L", 4), "lossless is not a VP8L bitstream");
    if (rgb)
        TU_CHECK(diff_u8(img, rgb, 3) == 0, "lossless WebP differs by %d levels",
                 diff_u8(img, rgb, 3));
    WebPFree(rgb);
    free(data);
    TU_OK(&ctx, sc_webp_encode(&ctx, img, 90, &data, &len));
    TU_CHECK(data && len > 16 && !memcmp(data + 12, "VP8 ", 4), "quality 90 is not lossy VP8");
    free(data);
    TU_CHECK(sc_webp_encode(&ctx, img, 101, &data, &len) == SC_EINVAL &&
                 !strcmp(ctx.msg, "WebP: quality 101 outside 1..100 (0: lossless)"),
             "quality 101: '%s'", ctx.msg);
    sc_image_destroy(&img);
}

static void test_animation(void)
{
    enum { W = 24, H = 10, N = 4 };
    sc_context ctx = {0};
    sc_image *frames[N] = {NULL};
    sc_anim *a = NULL;
    uint8_t *data = NULL;
    size_t len = 0;
    for (int k = 0; k < N; k++)
        if (!(frames[k] = test_image(&ctx, W, H, k == 2 ? 1 : k)))   /* 2 repeats 1 */
            return;
    /* 30 frames a second: 1000/30 ms is no whole number */
    TU_OK(&ctx, sc_anim_create(&ctx, W, H, 30, 0, &a));
    for (int k = 0; a && k < N; k++)
        TU_OK(&ctx, sc_anim_add(&ctx, a, frames[k]));
    TU_CHECK(sc_anim_frames(a) == N, "%d frames added", sc_anim_frames(a));
    TU_OK(&ctx, sc_anim_encode(&ctx, a, &data, &len));
    TU_CHECK(sc_anim_add(&ctx, a, frames[0]) == SC_EINVAL, "a frame after encoding accepted");
    sc_anim_destroy(&a);
    TU_CHECK(a == NULL, "destroy leaves the pointer");

    WebPAnimDecoderOptions o;
    WebPAnimDecoderOptionsInit(&o);
    o.color_mode = MODE_RGBA;
    WebPData wd = {data, len};
    WebPAnimDecoder *dec = data ? WebPAnimDecoderNew(&wd, &o) : NULL;
    WebPAnimInfo info;
    TU_CHECK(dec && WebPAnimDecoderGetInfo(dec, &info), "the animation does not decode");
    if (dec) {
        /* frame 2 repeats frame 1: the encoder stores it once, lasting
         * both; the others end at round(1000 (k+1) / 30) */
        static const int ends[N - 1] = {33, 100, 133}, shown[N - 1] = {0, 1, 3};
        TU_CHECK(info.frame_count == N - 1 && info.loop_count == 0 && info.canvas_width == W &&
                     info.canvas_height == H, "%u frames, loop %u, %ux%u", info.frame_count,
                 info.loop_count, info.canvas_width, info.canvas_height);
        for (int k = 0; k < N - 1 && WebPAnimDecoderHasMoreFrames(dec); k++) {
            uint8_t *px;
            int ts = -1;
            TU_CHECK(WebPAnimDecoderGetNext(dec, &px, &ts), "frame %d", k);
            TU_CHECK(ts == ends[k], "frame %d ends at %d ms, want %d", k, ts, ends[k]);
            TU_CHECK(diff_u8(frames[shown[k]], px, 4) == 0, "frame %d differs by %d levels", k,
                     diff_u8(frames[shown[k]], px, 4));
        }
        WebPAnimDecoderDelete(dec);
    }
    free(data);

    /* lossy: decodes, close (two frames: one alone is stored as a still) */
    TU_OK(&ctx, sc_anim_create(&ctx, W, H, 25, 80, &a));
    TU_OK(&ctx, sc_anim_add(&ctx, a, frames[0]));
    TU_OK(&ctx, sc_anim_add(&ctx, a, frames[3]));
    TU_OK(&ctx, sc_anim_encode(&ctx, a, &data, &len));
    sc_anim_destroy(&a);
    wd = (WebPData){data, len};
    dec = data ? WebPAnimDecoderNew(&wd, &o) : NULL;
    TU_CHECK(dec != NULL, "the lossy animation does not decode");
    if (dec) {
        uint8_t *px;
        int ts = -1, worst;
        TU_CHECK(WebPAnimDecoderGetNext(dec, &px, &ts) && ts == 40, "lossy frame 0 at %d", ts);
        worst = diff_u8(frames[0], px, 4);
        TU_CHECK(worst > 0 && worst < 256, "lossy frame 0: %d levels off (lossless? opaque?)",
                 worst);
        WebPAnimDecoderDelete(dec);
    }
    free(data);

    /* misuse */
    TU_CHECK(sc_anim_create(&ctx, W, H, 0.05, 0, &a) == SC_EINVAL &&
                 !strcmp(ctx.msg, "animation: 0.05 frames a second outside 0.1..100"),
             "fps 0.05: '%s'", ctx.msg);
    TU_CHECK(sc_anim_create(&ctx, 0, H, 25, 0, &a) == SC_ELIMIT, "width 0: '%s'", ctx.msg);
    TU_OK(&ctx, sc_anim_create(&ctx, W, H, 25, 0, &a));
    TU_CHECK(sc_anim_encode(&ctx, a, &data, &len) == SC_EINVAL &&
                 !strcmp(ctx.msg, "animation: no frames"), "no frames: '%s'", ctx.msg);
    sc_image *other = test_image(&ctx, W + 1, H, 0);
    TU_CHECK(sc_anim_add(&ctx, a, other) == SC_EINVAL &&
                 !strcmp(ctx.msg, "animation: frame 0 is 25x10, the animation 24x10"),
             "another size: '%s'", ctx.msg);
    sc_image_destroy(&other);
    sc_anim_destroy(&a);
    for (int k = 0; k < N; k++)
        sc_image_destroy(&frames[k]);
}

int main(void)
{
    test_views();
    test_patterns();
    test_still();
    test_animation();
    if (tu_failures) {
        fprintf(stderr, "test_turntable: %d failures\n", tu_failures);
        return 1;
    }
    printf("test_turntable: all passed\n");
    return 0;
}
