/* Image files by extension (sc_image_write, `render -o`): PNG bytes equal
 * sc_png_write's, JPEG bytes equal sc_jpeg_encode's at the quality given,
 * a 16-bit grey PNG holds exactly round(65535*clamp(x,0,1)) (read back with
 * libpng), a colour image refused for 16 bits, unknown extensions and bad
 * combinations refused with exact messages and no file left behind. */
#include <shearcast/io.h>

#include <png.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "testutil.h"

static char tmpdir[900];

static void path_of(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", tmpdir, name);
}

static unsigned char *read_all(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    unsigned char *buf = NULL;
    long len;
    *n = 0;
    if (!fp)
        return NULL;
    if (fseek(fp, 0, SEEK_END) == 0 && (len = ftell(fp)) >= 0 && fseek(fp, 0, SEEK_SET) == 0 &&
        (buf = malloc((size_t)len + 1)) && fread(buf, 1, (size_t)len, fp) == (size_t)len)
        *n = (size_t)len;
    fclose(fp);
    return buf;
}

/* A grey ramp with values below 0 and above 1, and 0.5 (65535 x = 32767.5
 * exactly: halves go up). */
static sc_image *grey_image(sc_context *ctx, int w, int h)
{
    sc_image *img = NULL;
    TU_OK(ctx, sc_image_create(ctx, w, h, &img));
    if (!img)
        return NULL;
    for (int i = 0; i < w * h; i++) {
        float v = (float)(i - 7) / (float)(w * h - 20);
        if (i == 3)
            v = 0.5f;
        for (int c = 0; c < 3; c++)
            img->px[3 * i + c] = v;
    }
    return img;
}

static uint16_t expect16(float x)
{
    if (!(x > 0.0f))
        return 0;
    if (x >= 1.0f)
        return 65535;
    return (uint16_t)floor(65535.0 * (double)x + 0.5);
}

static void test_png16(void)
{
    sc_context ctx = {0};
    char path[1024];
    sc_image *img = grey_image(&ctx, 37, 23);
    sc_write_options o = {.bit_depth = 16};
    png_image pi;
    uint16_t *px;
    if (!img)
        return;
    path_of(path, sizeof path, "grey16.png");
    TU_OK(&ctx, sc_image_write(&ctx, path, img, &o));
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    TU_CHECK(png_image_begin_read_from_file(&pi, path), "%s: %s", path, pi.message);
    TU_CHECK(pi.width == 37 && pi.height == 23, "%ux%u", pi.width, pi.height);
    /* libpng's simplified API says a 16-bit grey file is linear 16-bit grey */
    TU_CHECK((pi.format & PNG_FORMAT_FLAG_LINEAR) && !(pi.format & PNG_FORMAT_FLAG_COLOR),
             "format %#x is not 16-bit grey", pi.format);
    pi.format = PNG_FORMAT_LINEAR_Y;
    px = malloc(PNG_IMAGE_SIZE(pi));
    if (px && png_image_finish_read(&pi, NULL, px, 0, NULL)) {
        int bad = 0;
        for (int i = 0; i < 37 * 23; i++)
            if (px[i] != expect16(img->px[3 * i]) && bad++ < 5)
                fprintf(stderr, "pixel %d: %u, expected %u (x = %.9g)\n", i, px[i],
                        expect16(img->px[3 * i]), img->px[3 * i]);
        TU_CHECK(bad == 0, "%d of %d 16-bit values differ from round(65535 x)", bad, 37 * 23);
        TU_CHECK(px[3] == 32768 && px[0] == 0 && px[37 * 23 - 1] == 65535,
                 "half up, clamps: %u %u %u", px[3], px[0], px[37 * 23 - 1]);
    } else {
        TU_CHECK(0, "%s: cannot read back: %s", path, pi.message);
    }
    png_image_free(&pi);
    free(px);

    /* one coloured pixel: refused, named, and no file */
    img->px[3 * 40 + 1] = 0.25f;
    path_of(path, sizeof path, "colour16.png");
    TU_CHECK(sc_image_write(&ctx, path, img, &o) == SC_EINVAL, "colour at 16 bits accepted");
    {
        char want[1400];
        snprintf(want, sizeof want, "%s: a 16-bit PNG is grey, and pixel 3,1 is not "
                 "(R, G, B = %g, 0.25, %g): 16 bits are for the grey modes (mip, xray, "
                 "minip, average without a colour map)", path, img->px[120], img->px[122]);
        TU_CHECK(!strcmp(ctx.msg, want), "message '%s'\n  expected '%s'", ctx.msg, want);
    }
    TU_CHECK(access(path, F_OK) != 0, "%s left behind", path);
    sc_image_destroy(&img);
}

/* .png at 8 bits is sc_png_write's file, .jpg/.jpeg/.JPG sc_jpeg_encode's
 * bytes at the quality asked (90 by default). */
static void test_same_bytes(void)
{
    sc_context ctx = {0};
    sc_image *img = NULL;
    char a[1024], b[1024];
    unsigned char *x, *y, *enc;
    size_t nx, ny, nenc;
    TU_OK(&ctx, sc_image_create(&ctx, 64, 48, &img));
    if (!img)
        return;
    for (int i = 0; i < 64 * 48 * 3; i++)
        img->px[i] = (float)((i * 7919) % 1000) / 999.0f;
    path_of(a, sizeof a, "a.png");
    path_of(b, sizeof b, "b.png");
    TU_OK(&ctx, sc_png_write(&ctx, a, img));
    TU_OK(&ctx, sc_image_write(&ctx, b, img, NULL));
    x = read_all(a, &nx);
    y = read_all(b, &ny);
    TU_CHECK(x && y && nx == ny && nx > 0 && !memcmp(x, y, nx), ".png: not sc_png_write's bytes");
    free(x);
    free(y);

    const struct { const char *name; int quality, expect; } jpegs[] = {
        {"d.jpg", 0, 90}, {"q40.jpeg", 40, 40}, {"q95.JPG", 95, 95}};
    size_t sizes[3] = {0};
    for (int k = 0; k < 3; k++) {
        sc_write_options o = {.quality = jpegs[k].quality};
        path_of(a, sizeof a, jpegs[k].name);
        TU_OK(&ctx, sc_image_write(&ctx, a, img, &o));
        TU_OK(&ctx, sc_jpeg_encode(&ctx, img, jpegs[k].expect, &enc, &nenc));
        x = read_all(a, &nx);
        TU_CHECK(x && nx > 3 && x[0] == 0xff && x[1] == 0xd8 && x[2] == 0xff,
                 "%s is not a JPEG", a);
        TU_CHECK(x && enc && nx == nenc && !memcmp(x, enc, nx),
                 "%s: not sc_jpeg_encode's bytes at quality %d", a, jpegs[k].expect);
        sizes[k] = nx;
        free(x);
        free(enc);
    }
    TU_CHECK(sizes[1] < sizes[0] && sizes[0] < sizes[2], "JPEG sizes by quality: %zu %zu %zu",
             sizes[1], sizes[0], sizes[2]);
    sc_image_destroy(&img);
}

static void expect_error(const sc_image *img, const char *name, sc_write_options o,
                         const char *tail)
{
    sc_context ctx = {0};
    char path[1024], want[1400];
    path_of(path, sizeof path, name);
    snprintf(want, sizeof want, "%s%s", path, tail);
    TU_CHECK(sc_image_write(&ctx, path, img, &o) == SC_EINVAL, "%s accepted", name);
    TU_CHECK(!strcmp(ctx.msg, want), "message '%s'\n  expected '%s'", ctx.msg, want);
    TU_CHECK(access(path, F_OK) != 0, "%s left behind", path);
}

static void test_errors(void)
{
    sc_context ctx = {0};
    sc_image *img = grey_image(&ctx, 8, 8);
    sc_image_format f;
    if (!img)
        return;
    expect_error(img, "x.tif", (sc_write_options){0},
                 ": unknown image format '.tif' (supported: .png, .jpg, .jpeg, .webp)");
    expect_error(img, "x.png.gz", (sc_write_options){0},
                 ": unknown image format '.gz' (supported: .png, .jpg, .jpeg, .webp)");
    expect_error(img, "noext", (sc_write_options){0},
                 ": no extension to tell the image format (supported: .png, .jpg, .jpeg, .webp)");
    expect_error(img, ".png", (sc_write_options){0},
                 ": no extension to tell the image format (supported: .png, .jpg, .jpeg, .webp)");
    expect_error(img, "x.jpg", (sc_write_options){.bit_depth = 16},
                 ": a JPEG is 8-bit; 16 bits are PNG only");
    expect_error(img, "x.png", (sc_write_options){.bit_depth = 12}, ": bit depth 12: 8 or 16");
    expect_error(img, "x.jpg", (sc_write_options){.quality = 101},
                 ": JPEG quality 101 outside 1..100");
    TU_CHECK(sc_image_format_of(&ctx, "dir.jpg/x.PNG", &f) == SC_OK && f == SC_IMAGE_PNG,
             "dir.jpg/x.PNG: %s", ctx.msg);
    TU_CHECK(sc_image_format_of(&ctx, "a/b.jpeg", &f) == SC_OK && f == SC_IMAGE_JPEG,
             "a/b.jpeg: %s", ctx.msg);
    TU_CHECK(sc_image_format_of(&ctx, "dir.png/x", &f) == SC_EINVAL,
             "dir.png/x has no extension of its own");
    sc_image_destroy(&img);
}

int main(void)
{
    const char *env = getenv("SC_TEST_TMP");
    snprintf(tmpdir, sizeof tmpdir, "%s/output", env && *env ? env : "/tmp/shearcast-test");
    if (tu_mkdir_p(tmpdir) != 0) {
        fprintf(stderr, "test_output: cannot create %s: %s\n", tmpdir, strerror(errno));
        return 1;
    }
    test_png16();
    test_same_bytes();
    test_errors();
    if (tu_failures) {
        fprintf(stderr, "test_output: %d failures\n", tu_failures);
        return 1;
    }
    printf("test_output: all passed\n");
    return 0;
}
