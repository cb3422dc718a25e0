/* JPEG encoding (libturbojpeg) for interactive frames, and decoding of
 * in-memory JPEG/PNG frames (libturbojpeg, libpng's simplified API) for the
 * client library and the tests. */
#include <shearcast/io.h>
#include "core/alloc.h"

#include <png.h>
#include <turbojpeg.h>

#include <stdlib.h>
#include <string.h>

int sc_jpeg_encode(sc_context *ctx, const sc_image *img, int quality,
                   uint8_t **out, size_t *len)
{
    tjhandle tj;
    uint8_t *rgb, *jpeg = NULL;
    unsigned long size = 0;
    size_t n;
    int rc;

    *out = NULL;
    *len = 0;
    if (!img || !img->px || img->width < 1 || img->height < 1)
        return sc_error(ctx, SC_EINVAL, "JPEG: no image to encode");
    if (quality < 1 || quality > 100)
        return sc_error(ctx, SC_EINVAL, "JPEG: quality %d outside 1..100",
                        quality);
    n = (size_t)img->width * (size_t)img->height * 3;
    rgb = sc_malloc(n);
    if (!rgb)
        return sc_error(ctx, SC_ENOMEM, "JPEG: out of memory for %dx%d pixels",
                        img->width, img->height);
    sc_image_to_rgb8(img, rgb);
    tj = tjInitCompress();
    if (!tj) {
        free(rgb);
        return sc_error(ctx, SC_ENOMEM, "JPEG: cannot start libturbojpeg");
    }
    rc = tjCompress2(tj, rgb, img->width, 0, img->height, TJPF_RGB, &jpeg,
                     &size, quality >= 90 ? TJSAMP_444 : TJSAMP_420, quality,
                     TJFLAG_ACCURATEDCT);
    free(rgb);
    if (rc != 0) {
        int err = sc_error(ctx, SC_EIO, "JPEG: cannot encode: %s",
                           tjGetErrorStr2(tj));
        tjFree(jpeg);
        tjDestroy(tj);
        return err;
    }
    tjDestroy(tj);
    /* Hand out malloc'ed memory, so callers free() every encoded image the
     * same way. */
    *out = sc_malloc(size);
    if (!*out) {
        tjFree(jpeg);
        return sc_error(ctx, SC_ENOMEM, "JPEG: out of memory");
    }
    memcpy(*out, jpeg, size);
    *len = size;
    tjFree(jpeg);
    return SC_OK;
}

static int from_rgb8(sc_context *ctx, const uint8_t *rgb, int w, int h,
                     sc_image **out)
{
    sc_image *img;
    if (sc_image_create(ctx, w, h, &img))
        return ctx ? ctx->code : SC_EINVAL;
    for (size_t i = 0; i < (size_t)w * (size_t)h * 3; i++)
        img->px[i] = (float)rgb[i] / 255.0f;
    *out = img;
    return SC_OK;
}

static int decode_jpeg(sc_context *ctx, const uint8_t *data, size_t len,
                       sc_image **out)
{
    tjhandle tj = tjInitDecompress();
    int w, h, sub, cs, rc;
    uint8_t *rgb;
    if (!tj)
        return sc_error(ctx, SC_ENOMEM, "JPEG: cannot start libturbojpeg");
    if (tjDecompressHeader3(tj, data, (unsigned long)len, &w, &h, &sub, &cs)) {
        rc = sc_error(ctx, SC_EFORMAT, "JPEG: bad header: %s",
                      tjGetErrorStr2(tj));
        tjDestroy(tj);
        return rc;
    }
    if (w < 1 || h < 1 || w > SC_MAX_IMAGE || h > SC_MAX_IMAGE) {
        tjDestroy(tj);
        return sc_error(ctx, SC_EFORMAT, "JPEG: size %dx%d outside 1..%d", w,
                        h, SC_MAX_IMAGE);
    }
    rgb = sc_malloc((size_t)w * (size_t)h * 3);
    if (!rgb) {
        tjDestroy(tj);
        return sc_error(ctx, SC_ENOMEM, "JPEG: out of memory");
    }
    if (tjDecompress2(tj, data, (unsigned long)len, rgb, w, 0, h, TJPF_RGB,
                      TJFLAG_ACCURATEDCT)) {
        rc = sc_error(ctx, SC_EFORMAT, "JPEG: cannot decode: %s",
                      tjGetErrorStr2(tj));
    } else {
        rc = from_rgb8(ctx, rgb, w, h, out);
    }
    free(rgb);
    tjDestroy(tj);
    return rc;
}

static int decode_png(sc_context *ctx, const uint8_t *data, size_t len,
                      sc_image **out)
{
    png_image pi;
    uint8_t *rgb;
    int rc;
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&pi, data, len))
        return sc_error(ctx, SC_EFORMAT, "PNG: %s", pi.message);
    if (pi.width < 1 || pi.height < 1 || pi.width > SC_MAX_IMAGE ||
        pi.height > SC_MAX_IMAGE) {
        png_image_free(&pi);
        return sc_error(ctx, SC_EFORMAT, "PNG: size %ux%u outside 1..%d",
                        pi.width, pi.height, SC_MAX_IMAGE);
    }
    pi.format = PNG_FORMAT_RGB;
    rgb = sc_malloc(PNG_IMAGE_SIZE(pi));
    if (!rgb) {
        png_image_free(&pi);
        return sc_error(ctx, SC_ENOMEM, "PNG: out of memory");
    }
    if (!png_image_finish_read(&pi, NULL, rgb, 0, NULL))
        rc = sc_error(ctx, SC_EFORMAT, "PNG: %s", pi.message);
    else
        rc = from_rgb8(ctx, rgb, (int)pi.width, (int)pi.height, out);
    free(rgb);
    png_image_free(&pi);
    return rc;
}

int sc_image_decode(sc_context *ctx, const uint8_t *data, size_t len,
                    sc_image **out)
{
    static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    *out = NULL;
    if (len >= 8 && !memcmp(data, png_sig, 8))
        return decode_png(ctx, data, len, out);
    if (len >= 3 && data[0] == 0xff && data[1] == 0xd8 && data[2] == 0xff)
        return decode_jpeg(ctx, data, len, out);
    return sc_error(ctx, SC_EFORMAT, "image: neither PNG nor JPEG (%zu bytes)",
                    len);
}
