/* WebP (libwebp): still images and animations (`shearcast render -o x.webp`,
 * `--turntable N -o spin.webp`).  Lossless by default, so every frame holds
 * the 8-bit values of the PNG exactly; a quality 1..100 asks for lossy
 * VP8 instead.  Animations go through libwebpmux's WebPAnimEncoder, which
 * stores each frame as the rectangle that changed (still lossless). */
#include <shearcast/io.h>
#include "core/alloc.h"

#include <webp/encode.h>
#include <webp/mux.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* libwebp's encoder errors (WebPEncodingError), in its order. */
static const char *encode_error(int code)
{
    static const char *const names[] = {
        "no error", "out of memory", "out of memory (bitstream)",
        "a NULL parameter", "bad configuration", "bad dimension",
        "partition 0 too big", "partition too big", "bad write",
        "file too big", "user abort"};
    return code >= 0 && code < (int)(sizeof names / sizeof names[0]) ? names[code]
                                                                     : "unknown error";
}

/* A WebP encoder configuration: lossless (quality 0) or lossy at quality. */
static int webp_config(sc_context *ctx, int quality, WebPConfig *cfg)
{
    if (quality < 0 || quality > 100)
        return sc_error(ctx, SC_EINVAL, "WebP: quality %d outside 1..100 (0: lossless)",
                        quality);
    if (!WebPConfigInit(cfg))
        return sc_error(ctx, SC_EINTERNAL, "WebP: libwebp version mismatch");
    if (quality == 0) {
        /* level 3 of 9: a 36-frame turntable of ch2 (512², mr-brain) is
         * 2.11 MB in 3.3 s of encoding at level 3, 2.51 MB at level 2,
         * 2.12 MB in 11 s at level 6 */
        if (!WebPConfigLosslessPreset(cfg, 3))
            return sc_error(ctx, SC_EINTERNAL, "WebP: no lossless preset");
        cfg->exact = 1;
    } else {
        cfg->quality = (float)quality;
    }
    return SC_OK;
}

/* img's 8-bit values as a WebPPicture (ARGB), which the caller frees. */
static int webp_picture(sc_context *ctx, const sc_image *img, WebPPicture *pic)
{
    uint8_t *rgb;
    int ok;
    if (!img || !img->px || img->width < 1 || img->height < 1)
        return sc_error(ctx, SC_EINVAL, "WebP: no image to encode");
    if (img->width > WEBP_MAX_DIMENSION || img->height > WEBP_MAX_DIMENSION)
        return sc_error(ctx, SC_ELIMIT, "WebP: %dx%d: at most %d pixels a side",
                        img->width, img->height, WEBP_MAX_DIMENSION);
    if (!WebPPictureInit(pic))
        return sc_error(ctx, SC_EINTERNAL, "WebP: libwebp version mismatch");
    rgb = sc_malloc((size_t)img->width * (size_t)img->height * 3);
    if (!rgb)
        return sc_error(ctx, SC_ENOMEM, "WebP: out of memory for %dx%d pixels",
                        img->width, img->height);
    sc_image_to_rgb8(img, rgb);
    pic->use_argb = 1;
    pic->width = img->width;
    pic->height = img->height;
    ok = WebPPictureImportRGB(pic, rgb, img->width * 3);
    free(rgb);
    if (!ok) {
        WebPPictureFree(pic);
        return sc_error(ctx, SC_ENOMEM, "WebP: out of memory for %dx%d pixels",
                        img->width, img->height);
    }
    return SC_OK;
}

int sc_webp_encode(sc_context *ctx, const sc_image *img, int quality, uint8_t **out,
                   size_t *len)
{
    WebPConfig cfg;
    WebPPicture pic;
    WebPMemoryWriter w;
    int ok;

    *out = NULL;
    *len = 0;
    if (webp_config(ctx, quality, &cfg) || webp_picture(ctx, img, &pic))
        return ctx ? ctx->code : SC_EINVAL;
    WebPMemoryWriterInit(&w);
    pic.writer = WebPMemoryWrite;
    pic.custom_ptr = &w;
    ok = WebPEncode(&cfg, &pic);
    if (!ok) {
        int code = pic.error_code;
        WebPPictureFree(&pic);
        WebPMemoryWriterClear(&w);
        return sc_error(ctx, code == VP8_ENC_ERROR_OUT_OF_MEMORY ? SC_ENOMEM : SC_EIO,
                        "WebP: cannot encode: %s", encode_error(code));
    }
    WebPPictureFree(&pic);
    /* malloc'ed memory, freed with free() as every encoded image */
    *out = sc_malloc(w.size ? w.size : 1);
    if (!*out) {
        WebPMemoryWriterClear(&w);
        return sc_error(ctx, SC_ENOMEM, "WebP: out of memory");
    }
    memcpy(*out, w.mem, w.size);
    *len = w.size;
    WebPMemoryWriterClear(&w);
    return SC_OK;
}

struct sc_anim {
    WebPAnimEncoder *enc;
    WebPConfig cfg;
    int width, height;
    double fps;
    int frames;
};

int sc_anim_create(sc_context *ctx, int width, int height, double fps, int quality,
                   sc_anim **out)
{
    WebPAnimEncoderOptions eo;
    sc_anim *a;
    *out = NULL;
    if (width < 1 || height < 1 || width > WEBP_MAX_DIMENSION || height > WEBP_MAX_DIMENSION)
        return sc_error(ctx, SC_ELIMIT, "animation: %dx%d: 1..%d pixels a side",
                        width, height, WEBP_MAX_DIMENSION);
    if (!(fps >= SC_ANIM_FPS_MIN && fps <= SC_ANIM_FPS_MAX))
        return sc_error(ctx, SC_EINVAL, "animation: %g frames a second outside %g..%g",
                        fps, (double)SC_ANIM_FPS_MIN, (double)SC_ANIM_FPS_MAX);
    a = sc_calloc(1, sizeof *a);
    if (!a)
        return sc_error(ctx, SC_ENOMEM, "animation: out of memory");
    if (webp_config(ctx, quality, &a->cfg)) {
        free(a);
        return ctx ? ctx->code : SC_EINVAL;
    }
    if (!WebPAnimEncoderOptionsInit(&eo)) {
        free(a);
        return sc_error(ctx, SC_EINTERNAL, "animation: libwebpmux version mismatch");
    }
    eo.anim_params.loop_count = 0;        /* forever, as a turntable goes */
    eo.anim_params.bgcolor = 0xff000000;  /* opaque black, the background */
    a->enc = WebPAnimEncoderNew(width, height, &eo);
    if (!a->enc) {
        free(a);
        return sc_error(ctx, SC_ENOMEM, "animation: cannot start libwebp's encoder "
                        "(%dx%d)", width, height);
    }
    a->width = width;
    a->height = height;
    a->fps = fps;
    *out = a;
    return SC_OK;
}

/* Frame k starts at round(1000·k/fps) ms, so the rate holds on average
 * where 1000/fps is not a whole number of milliseconds. */
static int timestamp_ms(const sc_anim *a, int k)
{
    return (int)llround(1000.0 * k / a->fps);
}

int sc_anim_add(sc_context *ctx, sc_anim *a, const sc_image *frame)
{
    WebPPicture pic;
    int ok;
    if (!a || !a->enc)
        return sc_error(ctx, SC_EINVAL, "animation: not open");
    if (!frame || frame->width != a->width || frame->height != a->height)
        return sc_error(ctx, SC_EINVAL, "animation: frame %d is %dx%d, the animation "
                        "%dx%d", a->frames, frame ? frame->width : 0,
                        frame ? frame->height : 0, a->width, a->height);
    if (a->frames >= SC_ANIM_MAX_FRAMES)
        return sc_error(ctx, SC_ELIMIT, "animation: more than %d frames",
                        SC_ANIM_MAX_FRAMES);
    if (webp_picture(ctx, frame, &pic))
        return ctx ? ctx->code : SC_EINVAL;
    ok = WebPAnimEncoderAdd(a->enc, &pic, timestamp_ms(a, a->frames), &a->cfg);
    WebPPictureFree(&pic);
    if (!ok)
        return sc_error(ctx, SC_EIO, "animation: frame %d: %s", a->frames,
                        WebPAnimEncoderGetError(a->enc));
    a->frames++;
    return SC_OK;
}

int sc_anim_encode(sc_context *ctx, sc_anim *a, uint8_t **out, size_t *len)
{
    WebPData data;
    *out = NULL;
    *len = 0;
    if (!a || !a->enc)
        return sc_error(ctx, SC_EINVAL, "animation: not open");
    if (a->frames == 0)
        return sc_error(ctx, SC_EINVAL, "animation: no frames");
    /* the end of the last frame: its duration */
    if (!WebPAnimEncoderAdd(a->enc, NULL, timestamp_ms(a, a->frames), NULL))
        return sc_error(ctx, SC_EIO, "animation: %s", WebPAnimEncoderGetError(a->enc));
    WebPDataInit(&data);
    if (!WebPAnimEncoderAssemble(a->enc, &data))
        return sc_error(ctx, SC_EIO, "animation: cannot assemble: %s",
                        WebPAnimEncoderGetError(a->enc));
    *out = sc_malloc(data.size ? data.size : 1);
    if (!*out) {
        WebPDataClear(&data);
        return sc_error(ctx, SC_ENOMEM, "animation: out of memory");
    }
    memcpy(*out, data.bytes, data.size);
    *len = data.size;
    WebPDataClear(&data);
    /* the encoder is spent: a second call is an error, not a second file */
    WebPAnimEncoderDelete(a->enc);
    a->enc = NULL;
    return SC_OK;
}

int sc_anim_frames(const sc_anim *a)
{
    return a ? a->frames : 0;
}

void sc_anim_destroy(sc_anim **a)
{
    if (!a || !*a)
        return;
    if ((*a)->enc)
        WebPAnimEncoderDelete((*a)->enc);
    free(*a);
    *a = NULL;
}
