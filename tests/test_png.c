/* PNG output and input: the 8-bit rounding rule, round trips, reading the
 * other colour types and depths, and errors that name the file. */
#include <shearcast/io.h>

#include <png.h>

#include <errno.h>
#include "testutil.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>


static char tmpdir[900];

static void tmp_path(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", tmpdir, name);
}

static int write_bytes(const char *path, const void *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    if (!fp)
        return -1;
    if (n && fwrite(data, 1, n, fp) != n) {
        fclose(fp);
        return -1;
    }
    return fclose(fp);
}

static unsigned char *read_bytes(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    unsigned char *buf;
    long len;
    if (!fp)
        return NULL;
    fseek(fp, 0, SEEK_END);
    len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    buf = malloc(len > 0 ? (size_t)len : 1);
    if (buf && fread(buf, 1, (size_t)len, fp) != (size_t)len) {
        free(buf);
        buf = NULL;
    }
    fclose(fp);
    *n = (size_t)len;
    return buf;
}

static void test_to_u8(void)
{
    TU_CHECK(sc_to_u8(0.0f) == 0, "0");
    TU_CHECK(sc_to_u8(1.0f) == 255, "1");
    TU_CHECK(sc_to_u8(-0.5f) == 0, "negative");
    TU_CHECK(sc_to_u8(7.0f) == 255, "above 1");
    TU_CHECK(sc_to_u8(NAN) == 0, "NaN");
    TU_CHECK(sc_to_u8(0.5f / 255.0f) == 1, "0.5/255 -> %d", sc_to_u8(0.5f / 255.0f));
    for (int k = 0; k < 255; k++) {
        TU_CHECK(sc_to_u8((float)k / 255.0f) == k, "%d/255 -> %d", k,
              sc_to_u8((float)k / 255.0f));
        TU_CHECK(sc_to_u8(((float)k + 0.5f) / 255.0f) == k + 1,
              "(%d+0.5)/255 -> %d, halves round up", k,
              sc_to_u8(((float)k + 0.5f) / 255.0f));
        TU_CHECK(sc_to_u8(((float)k + 0.49f) / 255.0f) == k,
              "(%d+0.49)/255 -> %d", k, sc_to_u8(((float)k + 0.49f) / 255.0f));
    }
}

/* A 13x7 image with every 8-bit level, halves, and out-of-range values. */
static sc_image *make_image(void)
{
    sc_context ctx = {0};
    sc_image *img = NULL;
    if (sc_image_create(&ctx, 13, 7, &img) != SC_OK)
        return NULL;
    for (int i = 0; i < 13 * 7 * 3; i++) {
        float v;
        switch (i % 5) {
        case 0: v = (float)(i % 256) / 255.0f; break;
        case 1: v = ((float)(i % 255) + 0.5f) / 255.0f; break;
        case 2: v = (float)i * 0.0123f; break;
        case 3: v = -0.25f; break;
        default: v = 1.5f; break;
        }
        img->px[i] = v;
    }
    return img;
}

static void test_round_trip(void)
{
    sc_context ctx = {0};
    char path[1024];
    sc_image *img = make_image(), *back = (sc_image *)&ctx;
    int rc;
    tmp_path(path, sizeof path, "roundtrip.png");
    TU_CHECK(img != NULL, "image");
    if (!img)
        return;
    rc = sc_png_write(&ctx, path, img);
    TU_CHECK(rc == SC_OK, "write: %s", ctx.msg);
    rc = sc_png_read(&ctx, path, &back);
    TU_CHECK(rc == SC_OK, "read: %s", ctx.msg);
    if (rc == SC_OK) {
        TU_CHECK(back->width == 13 && back->height == 7, "size %dx%d",
              back->width, back->height);
        for (int i = 0; i < 13 * 7 * 3; i++) {
            float want = (float)sc_to_u8(img->px[i]) / 255.0f;
            if (back->px[i] != want) {
                TU_CHECK(back->px[i] == want, "value %d: %g, expected %g", i,
                      back->px[i], want);
                break;
            }
        }
        /* Reading 8 bits back is exact: writing again gives the same file. */
        {
            char path2[1024];
            unsigned char *a, *b;
            size_t na = 0, nb = 0;
            tmp_path(path2, sizeof path2, "roundtrip2.png");
            TU_CHECK(sc_png_write(&ctx, path2, back) == SC_OK, "%s", ctx.msg);
            a = read_bytes(path, &na);
            b = read_bytes(path2, &nb);
            TU_CHECK(a && b && na == nb && memcmp(a, b, na) == 0,
                  "re-written PNG differs");
            free(a);
            free(b);
        }
        sc_image_destroy(&back);
    }
    sc_image_destroy(&img);
}

/* Writes a w x h PNG of the given colour type and depth with libpng
 * directly; sample s of pixel p is (p*7 + s*50) & 255 (or *257 for 16-bit),
 * so the expected RGB is known. */
static int write_typed_png(const char *path, int w, int h, int ctype,
                           int depth)
{
    FILE *fp = fopen(path, "wb");
    png_structp png;
    png_infop info;
    int channels = ctype == PNG_COLOR_TYPE_GRAY ? 1
                   : ctype == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
                   : ctype == PNG_COLOR_TYPE_RGB ? 3 : 4;
    int bps = depth / 8;
    unsigned char *row = malloc((size_t)w * (size_t)channels * (size_t)bps);
    if (!fp || !row) {
        if (fp) fclose(fp);
        free(row);
        return -1;
    }
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        fclose(fp);
        free(row);
        return -1;
    }
    png_init_io(png, fp);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, ctype,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < h; y++) {
        for (int x = 0; x < w; x++)
            for (int s = 0; s < channels; s++) {
                int p = y * w + x, v = (p * 7 + s * 50) & 255;
                unsigned char *d = row + ((size_t)x * (size_t)channels + (size_t)s) * (size_t)bps;
                if (bps == 1) {
                    d[0] = (unsigned char)v;
                } else {
                    /* v*257 + a low byte that strip_16 must drop */
                    d[0] = (unsigned char)v;
                    d[1] = (unsigned char)(v ^ 0x5a);
                }
            }
        png_write_row(png, row);
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    return fclose(fp);
}

static void test_typed(const char *name, int ctype, int depth)
{
    sc_context ctx = {0};
    char path[1024];
    sc_image *img = NULL;
    int channels = ctype == PNG_COLOR_TYPE_GRAY ? 1
                   : ctype == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
                   : ctype == PNG_COLOR_TYPE_RGB ? 3 : 4;
    int w = 9, h = 5, rc;
    tmp_path(path, sizeof path, name);
    TU_CHECK(write_typed_png(path, w, h, ctype, depth) == 0, "writing %s", name);
    rc = sc_png_read(&ctx, path, &img);
    TU_CHECK(rc == SC_OK, "%s: %s", name, ctx.msg);
    if (rc)
        return;
    TU_CHECK(img->width == w && img->height == h, "%s: size %dx%d", name,
          img->width, img->height);
    for (int p = 0; p < w * h; p++)
        for (int c = 0; c < 3; c++) {
            /* grey replicated into R,G,B; alpha ignored */
            int s = channels <= 2 ? 0 : c;
            float want = (float)((p * 7 + s * 50) & 255) / 255.0f;
            if (img->px[3 * p + c] != want) {
                TU_CHECK(img->px[3 * p + c] == want,
                      "%s: pixel %d channel %d: %g, expected %g", name, p, c,
                      img->px[3 * p + c], want);
                p = w * h;
                break;
            }
        }
    sc_image_destroy(&img);
}

/* A 4-bit palette image, with or without a tRNS chunk (which libpng turns
 * into alpha on expansion; the reader must drop it). */
static void test_palette(int with_trns)
{
    static const png_color pal[3] = {{255, 0, 0}, {0, 128, 255}, {7, 8, 9}};
    static const png_byte trns[3] = {0, 128, 255};
    sc_context ctx = {0};
    char path[1024];
    sc_image *img = NULL;
    png_structp png;
    png_infop info;
    unsigned char row[3];   /* 6 pixels at 4 bits */
    FILE *fp;
    int rc;

    tmp_path(path, sizeof path, with_trns ? "palette-trns.png" : "palette.png");
    fp = fopen(path, "wb");
    TU_CHECK(fp != NULL, "%s", path);
    if (!fp)
        return;
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        fclose(fp);
        TU_CHECK(0, "writing %s", path);
        return;
    }
    png_init_io(png, fp);
    png_set_IHDR(png, info, 6, 2, 4, PNG_COLOR_TYPE_PALETTE,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_PLTE(png, info, pal, 3);
    if (with_trns)
        png_set_tRNS(png, info, trns, 3, NULL);
    png_write_info(png, info);
    for (int y = 0; y < 2; y++) {
        /* pixel x has index (x + y) % 3 */
        for (int b = 0; b < 3; b++)
            row[b] = (unsigned char)((((2 * b + y) % 3) << 4) |
                                     ((2 * b + 1 + y) % 3));
        png_write_row(png, row);
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    fclose(fp);

    rc = sc_png_read(&ctx, path, &img);
    TU_CHECK(rc == SC_OK, "%s: %s", path, ctx.msg);
    if (rc)
        return;
    TU_CHECK(img->width == 6 && img->height == 2, "%s: size", path);
    for (int y = 0; y < 2; y++)
        for (int x = 0; x < 6; x++) {
            const png_color *c = &pal[(x + y) % 3];
            const float *px = img->px + 3 * (y * 6 + x);
            TU_CHECK(px[0] == c->red / 255.0f && px[1] == c->green / 255.0f &&
                      px[2] == c->blue / 255.0f,
                  "%s: pixel %d,%d = %g %g %g", path, x, y, px[0], px[1],
                  px[2]);
        }
    sc_image_destroy(&img);
}

static void expect_read_error(const char *path, int code, const char *msg)
{
    sc_context ctx = {0};
    sc_image *img = (sc_image *)&ctx;   /* must be reset to NULL */
    int rc = sc_png_read(&ctx, path, &img);
    TU_CHECK(rc == code, "%s: rc %d, expected %d (%s)", path, rc, code, ctx.msg);
    TU_CHECK(img == NULL, "%s: *out not NULL on error", path);
    TU_CHECK(strstr(ctx.msg, path) != NULL, "message '%s' does not name %s",
          ctx.msg, path);
    TU_CHECK(strstr(ctx.msg, msg) != NULL, "message '%s' lacks '%s'", ctx.msg,
          msg);
}

static void test_errors(void)
{
    sc_context ctx = {0};
    char good[1024], path[1024];
    unsigned char *bytes;
    size_t n = 0;
    sc_image *img = make_image();
    int rc;

    /* Unwritable: the directory does not exist. */
    tmp_path(path, sizeof path, "no-such-dir/out.png");
    rc = sc_png_write(&ctx, path, img);
    TU_CHECK(rc == SC_EIO, "unwritable: rc %d (%s)", rc, ctx.msg);
    TU_CHECK(strstr(ctx.msg, path) && strstr(ctx.msg, "cannot open for writing"),
          "unwritable message '%s'", ctx.msg);
    /* A directory is not writable as a file either. */
    rc = sc_png_write(&ctx, tmpdir, img);
    TU_CHECK(rc == SC_EIO, "directory: rc %d (%s)", rc, ctx.msg);
    TU_CHECK(sc_png_write(&ctx, path, NULL) == SC_EINVAL, "NULL image");

    tmp_path(path, sizeof path, "missing.png");
    remove(path);
    expect_read_error(path, SC_EIO, "cannot open");

    tmp_path(good, sizeof good, "good.png");
    TU_CHECK(sc_png_write(&ctx, good, img) == SC_OK, "%s", ctx.msg);
    bytes = read_bytes(good, &n);
    TU_CHECK(bytes && n > 60, "reading back %s", good);
    if (bytes && n > 60) {
        /* Truncated in the image data, in the header and in the
         * signature. */
        tmp_path(path, sizeof path, "truncated.png");
        write_bytes(path, bytes, n - 20);
        expect_read_error(path, SC_EFORMAT, "malformed or truncated PNG");
        write_bytes(path, bytes, 20);
        expect_read_error(path, SC_EFORMAT, "malformed or truncated PNG");
        write_bytes(path, bytes, 4);
        expect_read_error(path, SC_EFORMAT, "not a PNG file (only 4 bytes)");
        write_bytes(path, bytes, 0);
        expect_read_error(path, SC_EFORMAT, "not a PNG file (only 0 bytes)");

        /* A PNG signature followed by garbage. */
        {
            unsigned char junk[200];
            memcpy(junk, bytes, 8);
            for (int i = 8; i < 200; i++)
                junk[i] = (unsigned char)(i * 37 + 11);
            tmp_path(path, sizeof path, "garbage-after-sig.png");
            write_bytes(path, junk, sizeof junk);
            expect_read_error(path, SC_EFORMAT, "malformed or truncated PNG");
        }
        /* A corrupted IHDR CRC. */
        bytes[29] ^= 0xff;
        tmp_path(path, sizeof path, "bad-crc.png");
        write_bytes(path, bytes, n);
        expect_read_error(path, SC_EFORMAT, "malformed or truncated PNG");
    }
    free(bytes);
    /* Not a PNG at all. */
    {
        static const char text[] = "this is not a PNG image, just text\n";
        tmp_path(path, sizeof path, "garbage.png");
        write_bytes(path, text, sizeof text - 1);
        expect_read_error(path, SC_EFORMAT, "not a PNG file (bad signature)");
    }
    /* A directory: opens, but reading fails. */
    expect_read_error(tmpdir, SC_EIO, "cannot read");
    sc_image_destroy(&img);
}

int main(void)
{
    const char *env = getenv("SC_TEST_TMP");
    snprintf(tmpdir, sizeof tmpdir, "%s/png", env && *env ? env : "/tmp/shearcast-test");
    if (tu_mkdir_p(tmpdir) != 0) {
        fprintf(stderr, "test_png: cannot create %s: %s\n", tmpdir,
                strerror(errno));
        return 1;
    }
    test_to_u8();
    test_round_trip();
    test_typed("grey8.png", PNG_COLOR_TYPE_GRAY, 8);
    test_typed("greyalpha8.png", PNG_COLOR_TYPE_GRAY_ALPHA, 8);
    test_typed("rgb8.png", PNG_COLOR_TYPE_RGB, 8);
    test_typed("rgba8.png", PNG_COLOR_TYPE_RGB_ALPHA, 8);
    test_typed("grey16.png", PNG_COLOR_TYPE_GRAY, 16);
    test_typed("rgb16.png", PNG_COLOR_TYPE_RGB, 16);
    test_typed("rgba16.png", PNG_COLOR_TYPE_RGB_ALPHA, 16);
    test_palette(0);
    test_palette(1);
    test_errors();
    if (!tu_failures)
        printf("test_png: all checks passed\n");
    return tu_exit_status();
}
