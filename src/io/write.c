/* Image files by extension: `shearcast render -o x.png | x.jpg | x.webp`,
 * `shearcast client -o`.  PNG through png.c (8-bit RGB, 16-bit grey), JPEG
 * through jpeg.c's encoder (libturbojpeg), WebP through webp.c's
 * (libwebp), written here; the numbered frames of a turntable
 * (frames/%03d.png). */
#include <shearcast/io.h>

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define SUPPORTED "supported: .png, .jpg, .jpeg, .webp"

int sc_image_format_of(sc_context *ctx, const char *path, sc_image_format *out)
{
    const char *slash, *dot;
    if (!path || !*path)
        return sc_error(ctx, SC_EINVAL, "no image file named (" SUPPORTED ")");
    slash = strrchr(path, '/');
    dot = strrchr(slash ? slash + 1 : path, '.');
    if (!dot || dot == (slash ? slash + 1 : path))
        return sc_error(ctx, SC_EINVAL, "%s: no extension to tell the image format "
                        "(" SUPPORTED ")", path);
    if (!strcasecmp(dot, ".png"))
        *out = SC_IMAGE_PNG;
    else if (!strcasecmp(dot, ".jpg") || !strcasecmp(dot, ".jpeg"))
        *out = SC_IMAGE_JPEG;
    else if (!strcasecmp(dot, ".webp"))
        *out = SC_IMAGE_WEBP;
    else
        return sc_error(ctx, SC_EINVAL, "%s: unknown image format '%s' (" SUPPORTED ")",
                        path, dot);
    return SC_OK;
}

const char *sc_image_format_name(sc_image_format f)
{
    return f == SC_IMAGE_PNG ? "PNG" : f == SC_IMAGE_JPEG ? "JPEG" : f == SC_IMAGE_WEBP ? "WebP"
                                                                                     : "?";
}

int sc_image_write_bytes(sc_context *ctx, const char *path, const char *what,
                         const uint8_t *data, size_t len)
{
    FILE *fp = fopen(path, "wb");
    int err = 0;
    if (!fp)
        return sc_error(ctx, SC_EIO, "%s: cannot open for writing: %s", path,
                        strerror(errno));
    if (fwrite(data, 1, len, fp) != len)
        err = errno ? errno : EIO;
    if (fclose(fp) != 0 && !err)
        err = errno;
    if (err) {
        remove(path);   /* half a file would look like a result */
        return sc_error(ctx, SC_EIO, "%s: cannot write %s: %s", path, what, strerror(err));
    }
    return SC_OK;
}

int sc_write_options_check(sc_context *ctx, const char *path, sc_image_format f,
                           const sc_write_options *opt)
{
    sc_write_options o = opt ? *opt : (sc_write_options){0};
    if (o.bit_depth != 0 && o.bit_depth != 8 && o.bit_depth != 16)
        return sc_error(ctx, SC_EINVAL, "%s: bit depth %d: 8 or 16", path, o.bit_depth);
    if (o.bit_depth == 16 && f != SC_IMAGE_PNG)
        return sc_error(ctx, SC_EINVAL, "%s: a %s is 8-bit; 16 bits are PNG only", path,
                        sc_image_format_name(f));
    if (o.quality != 0 && f == SC_IMAGE_PNG)
        return sc_error(ctx, SC_EINVAL, "%s: a quality is for JPEG and WebP; a PNG is "
                        "lossless", path);
    if (o.quality < 0 || o.quality > 100)
        return sc_error(ctx, SC_EINVAL, "%s: %s quality %d outside 1..100", path,
                        sc_image_format_name(f), o.quality);
    return SC_OK;
}

int sc_image_write(sc_context *ctx, const char *path, const sc_image *img,
                   const sc_write_options *opt)
{
    sc_write_options o = opt ? *opt : (sc_write_options){0};
    sc_image_format f;
    uint8_t *data;
    size_t len;
    int rc;
    if (sc_image_format_of(ctx, path, &f) || sc_write_options_check(ctx, path, f, &o))
        return ctx ? ctx->code : SC_EINVAL;
    if (f == SC_IMAGE_PNG)
        return o.bit_depth == 16 ? sc_png_write_grey16(ctx, path, img)
                                 : sc_png_write(ctx, path, img);
    if (f == SC_IMAGE_JPEG ? sc_jpeg_encode(ctx, img, o.quality ? o.quality : 90, &data, &len)
                           : sc_webp_encode(ctx, img, o.quality, &data, &len))
        return sc_error_prefix(ctx, path);
    rc = sc_image_write_bytes(ctx, path, sc_image_format_name(f), data, len);
    free(data);
    return rc;
}

/* The conversion at s (after its '%'): its length when it is "d" or "0Nd"
 * (N 1..9), else 0. */
static size_t frame_conversion(const char *s)
{
    if (s[0] == 'd')
        return 1;
    if (s[0] == '0' && s[1] >= '1' && s[1] <= '9' && s[2] == 'd')
        return 3;
    return 0;
}

int sc_frame_pattern(sc_context *ctx, const char *path, int *is_pattern)
{
    int numbers = 0;
    *is_pattern = 0;
    if (!path || !strchr(path, '%'))
        return SC_OK;
    for (const char *s = path; (s = strchr(s, '%')); ) {
        size_t n;
        if (s[1] == '%') {
            s += 2;
            continue;
        }
        n = frame_conversion(s + 1);
        if (!n) {
            /* the conversion as printf would read it: flags, width,
             * precision, length, the letter */
            size_t k = 1 + strspn(s + 1, "-+ #0123456789.hlLqjzt");
            if (s[k])
                k++;
            return sc_error(ctx, SC_EINVAL, "%s: a frame pattern takes one %%d or %%0Nd "
                            "(N 1..9; %%%% for a %%), not '%.*s'", path, (int)k, s);
        }
        if (++numbers > 1)
            return sc_error(ctx, SC_EINVAL, "%s: more than one frame number; a frame "
                            "pattern takes one %%d or %%0Nd", path);
        s += 1 + n;
    }
    if (!numbers)
        return sc_error(ctx, SC_EINVAL, "%s: a frame pattern needs a %%d or %%0Nd for the "
                        "frame number (%%%% alone is a literal %%)", path);
    *is_pattern = 1;
    return SC_OK;
}

int sc_frame_path(sc_context *ctx, const char *pattern, int k, char *buf, size_t size)
{
    int is_pattern, n;
    if (sc_frame_pattern(ctx, pattern, &is_pattern))
        return ctx ? ctx->code : SC_EINVAL;
    if (!is_pattern)
        return sc_error(ctx, SC_EINVAL, "%s: not a frame pattern (no %%d)", pattern);
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
#endif
    n = snprintf(buf, size, pattern, k);   /* checked above: one %d, %% */
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
    if (n < 0 || (size_t)n >= size)
        return sc_error(ctx, SC_ELIMIT, "%s: frame %d's name longer than %zu bytes",
                        pattern, k, size ? size - 1 : 0);
    return SC_OK;
}
