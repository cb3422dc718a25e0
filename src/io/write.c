/* Image files by extension: `shearcast render -o x.png | x.jpg`.  PNG
 * through png.c (8-bit RGB, 16-bit grey), JPEG through jpeg.c's encoder
 * (libturbojpeg), written here. */
#include <shearcast/io.h>

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define SUPPORTED "supported: .png, .jpg, .jpeg"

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
    else
        return sc_error(ctx, SC_EINVAL, "%s: unknown image format '%s' (" SUPPORTED ")",
                        path, dot);
    return SC_OK;
}

static int write_bytes(sc_context *ctx, const char *path, const uint8_t *data, size_t len)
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
        remove(path);   /* half a JPEG would look like a result */
        return sc_error(ctx, SC_EIO, "%s: cannot write JPEG: %s", path, strerror(err));
    }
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
    if (sc_image_format_of(ctx, path, &f))
        return ctx ? ctx->code : SC_EINVAL;
    if (o.bit_depth == 0)
        o.bit_depth = 8;
    if (o.bit_depth != 8 && o.bit_depth != 16)
        return sc_error(ctx, SC_EINVAL, "%s: bit depth %d: 8 or 16", path, o.bit_depth);
    if (o.quality == 0)
        o.quality = 90;
    if (o.quality < 1 || o.quality > 100)
        return sc_error(ctx, SC_EINVAL, "%s: JPEG quality %d outside 1..100", path,
                        o.quality);
    if (f == SC_IMAGE_PNG)
        return o.bit_depth == 16 ? sc_png_write_grey16(ctx, path, img)
                                 : sc_png_write(ctx, path, img);
    if (o.bit_depth == 16)
        return sc_error(ctx, SC_EINVAL, "%s: a JPEG is 8-bit; 16 bits are PNG only", path);
    if (sc_jpeg_encode(ctx, img, o.quality, &data, &len))
        return sc_error_prefix(ctx, path);
    rc = write_bytes(ctx, path, data, len);
    free(data);
    return rc;
}
