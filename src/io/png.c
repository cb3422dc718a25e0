/* PNG output and input with libpng.
 *
 * libpng reports errors by calling an error callback that must not return;
 * its default prints to stderr and longjmps.  The library must never print,
 * so both callbacks are replaced: errors are recorded in a png_state and
 * longjmp back to the setjmp in the caller, warnings are recorded and
 * otherwise ignored.  Everything that has to be freed on the error path is
 * held in volatile locals set before (or tracked across) the setjmp.
 */
#include <shearcast/io.h>
#include "core/alloc.h"

#include <png.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct png_state {
    char msg[256];         /* libpng's last error message */
    char warning[256];     /* libpng's last warning (kept for debugging) */
} png_state;

static void on_error(png_structp png, png_const_charp msg)
{
    png_state *st = png_get_error_ptr(png);
    if (st)
        snprintf(st->msg, sizeof st->msg, "%s", msg ? msg : "unknown error");
    png_longjmp(png, 1);
}

static void on_warning(png_structp png, png_const_charp msg)
{
    png_state *st = png_get_error_ptr(png);
    if (st)
        snprintf(st->warning, sizeof st->warning, "%s",
                 msg ? msg : "unknown warning");
}

/* A growing buffer for encoding into memory. */
typedef struct membuf {
    uint8_t *data;
    size_t len, cap;
    int failed;
} membuf;

static void mem_write(png_structp png, png_bytep data, png_size_t n)
{
    membuf *mb = png_get_io_ptr(png);
    if (mb->failed)
        return;
    if (sc_reserve(&mb->data, &mb->cap, mb->len + n, 65536)) {
        mb->failed = 1;
        return;
    }
    memcpy(mb->data + mb->len, data, n);
    mb->len += n;
}

static void mem_flush(png_structp png)
{
    (void)png;
}

/* 16-bit: round(65535*clamp(x,0,1)), halves up (sc_to_u8's rule). */
static uint16_t to_u16(float x)
{
    if (!(x > 0.0f))   /* also NaN */
        return 0;
    if (x >= 1.0f)
        return 65535;
    return (uint16_t)floor(65535.0 * (double)x + 0.5);
}

/* Encodes img into fp or, when fp is NULL, into mb: 8-bit RGB, or with
 * grey16 16-bit grey (the red channel, round(65535*clamp(x,0,1)) with
 * halves up; the caller checked that R = G = B).  what names the
 * destination in messages. */
static int encode(sc_context *ctx, const char *what, const sc_image *img,
                  FILE *fp, membuf *mb, int grey16)
{
    png_state st = {{0}, {0}};
    png_structp png = NULL;
    png_infop info = NULL;
    uint8_t *row;
    int failed;

    if (!img || !img->px || img->width < 1 || img->height < 1)
        return sc_error(ctx, SC_EINVAL, "%s: no image to write", what);
    /* One row at a time: a full 8-bit copy of a 16k x 16k image would be
     * 768 MiB for nothing. */
    row = sc_malloc((size_t)img->width * 3);   /* also 2 bytes per grey16 pixel */
    if (!row)
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory for a PNG row",
                        what);
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, on_error,
                                  on_warning);
    if (png)
        info = png_create_info_struct(png);
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        free(row);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory in libpng", what);
    }
    /* png, info, fp, mb and row are not modified after setjmp, so they need
     * not be volatile. */
    if (setjmp(png_jmpbuf(png))) {
        failed = 1;
    } else {
        if (fp)
            png_init_io(png, fp);
        else
            png_set_write_fn(png, mb, mem_write, mem_flush);
        png_set_IHDR(png, info, (png_uint_32)img->width,
                     (png_uint_32)img->height, grey16 ? 16 : 8,
                     grey16 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                     PNG_FILTER_TYPE_DEFAULT);
        png_write_info(png, info);
        for (int y = 0; y < img->height; y++) {
            const float *src = img->px + (size_t)y * (size_t)img->width * 3;
            if (grey16) {
                for (size_t x = 0; x < (size_t)img->width; x++) {
                    uint16_t v = to_u16(src[3 * x]);
                    row[2 * x] = (uint8_t)(v >> 8);   /* PNG is big-endian */
                    row[2 * x + 1] = (uint8_t)(v & 0xff);
                }
            } else {
                for (size_t i = 0; i < (size_t)img->width * 3; i++)
                    row[i] = sc_to_u8(src[i]);
            }
            png_write_row(png, row);
        }
        png_write_end(png, NULL);
        failed = 0;
    }
    png_destroy_write_struct(&png, &info);
    free(row);
    if (failed)
        return sc_error(ctx, SC_EIO, "%s: cannot write PNG: %s", what, st.msg);
    if (mb && mb->failed)
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory for the PNG", what);
    return SC_OK;
}

int sc_png_encode(sc_context *ctx, const sc_image *img, uint8_t **out,
                  size_t *len)
{
    membuf mb = {0};
    *out = NULL;
    *len = 0;
    if (encode(ctx, "(PNG in memory)", img, NULL, &mb, 0)) {
        free(mb.data);
        return ctx ? ctx->code : SC_EIO;
    }
    *out = mb.data;
    *len = mb.len;
    return SC_OK;
}

static int write_file(sc_context *ctx, const char *path, const sc_image *img, int grey16)
{
    FILE *fp;
    int werr;

    if (!path || !img || !img->px || img->width < 1 || img->height < 1)
        return sc_error(ctx, SC_EINVAL, "%s: no image to write",
                        path ? path : "(null)");
    fp = fopen(path, "wb");
    if (!fp) {
        int err = errno;
        return sc_error(ctx, SC_EIO, "%s: cannot open for writing: %s", path,
                        strerror(err));
    }
    if (encode(ctx, path, img, fp, NULL, grey16)) {
        fclose(fp);
        /* A half-written PNG would look like a result; remove it. */
        remove(path);
        return ctx ? ctx->code : SC_EIO;
    }
    /* Buffered data reaches the disk only at fclose: a full disk shows up
     * here, not in libpng. */
    werr = ferror(fp) ? EIO : 0;
    if (fclose(fp) != 0)
        werr = errno;
    if (werr) {
        remove(path);
        return sc_error(ctx, SC_EIO, "%s: cannot write PNG: %s", path,
                        strerror(werr));
    }
    return SC_OK;
}

int sc_png_write(sc_context *ctx, const char *path, const sc_image *img)
{
    return write_file(ctx, path, img, 0);
}

int sc_png_write_grey16(sc_context *ctx, const char *path, const sc_image *img)
{
    if (img && img->px)
        for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; i++) {
            const float *c = img->px + 3 * i;
            if (c[0] != c[1] || c[0] != c[2])
                return sc_error(ctx, SC_EINVAL, "%s: a 16-bit PNG is grey, and pixel "
                                "%zu,%zu is not (R, G, B = %g, %g, %g): 16 bits are for "
                                "the grey modes (mip, xray, minip, average without a "
                                "colour map)", path ? path : "(null)",
                                i % (size_t)img->width, i / (size_t)img->width,
                                c[0], c[1], c[2]);
        }
    return write_file(ctx, path, img, 1);
}

int sc_png_read(sc_context *ctx, const char *path, sc_image **out)
{
    png_state st = {{0}, {0}};
    png_structp png = NULL;
    png_infop info = NULL;
    unsigned char sig[8];
    size_t got;
    FILE *fp;
    /* Set after setjmp and freed on the longjmp path: must be volatile. */
    png_bytep *volatile rows = NULL;
    unsigned char *volatile pixels = NULL;
    sc_image *volatile img = NULL;
    volatile int rc = SC_OK;

    *out = NULL;
    fp = fopen(path, "rb");
    if (!fp) {
        int err = errno;
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        strerror(err));
    }
    got = fread(sig, 1, sizeof sig, fp);
    if (got != sizeof sig || png_sig_cmp(sig, 0, sizeof sig)) {
        int io = ferror(fp), err = errno;
        fclose(fp);
        if (io)
            return sc_error(ctx, SC_EIO, "%s: cannot read: %s", path,
                            strerror(err));
        if (got != sizeof sig)
            return sc_error(ctx, SC_EFORMAT,
                            "%s: not a PNG file (only %zu bytes)", path, got);
        return sc_error(ctx, SC_EFORMAT,
                        "%s: not a PNG file (bad signature)", path);
    }
    png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &st, on_error,
                                 on_warning);
    if (png)
        info = png_create_info_struct(png);
    if (!png || !info) {
        png_destroy_read_struct(&png, &info, NULL);
        fclose(fp);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory in libpng", path);
    }
    if (setjmp(png_jmpbuf(png))) {
        /* A short read is libpng's "Read Error"; only ferror tells a real
         * I/O failure from a truncated file. */
        if (ferror(fp))
            rc = sc_error(ctx, SC_EIO, "%s: cannot read: %s", path, st.msg);
        else
            rc = sc_error(ctx, SC_EFORMAT, "%s: malformed or truncated PNG: %s",
                          path, st.msg);
    } else {
        png_uint_32 w, h;
        int depth, ctype;
        size_t rowbytes;

        png_init_io(png, fp);
        png_set_sig_bytes(png, sizeof sig);
        /* Refuse absurd headers before libpng allocates for them. */
        png_set_user_limits(png, SC_MAX_IMAGE, SC_MAX_IMAGE);
        png_read_info(png, info);
        png_get_IHDR(png, info, &w, &h, &depth, &ctype, NULL, NULL, NULL);
        /* Normalise every colour type to 8-bit RGB: alpha carries no
         * information for the image comparisons this reader serves. */
        if (depth == 16)
            png_set_strip_16(png);
        if (ctype == PNG_COLOR_TYPE_PALETTE)
            png_set_palette_to_rgb(png);
        if (ctype == PNG_COLOR_TYPE_GRAY && depth < 8)
            png_set_expand_gray_1_2_4_to_8(png);
        if (ctype == PNG_COLOR_TYPE_GRAY || ctype == PNG_COLOR_TYPE_GRAY_ALPHA)
            png_set_gray_to_rgb(png);
        /* A tRNS chunk becomes an alpha channel during expansion; strip
         * that too. */
        if ((ctype & PNG_COLOR_MASK_ALPHA) ||
            png_get_valid(png, info, PNG_INFO_tRNS))
            png_set_strip_alpha(png);
        png_set_interlace_handling(png);
        png_read_update_info(png, info);
        rowbytes = png_get_rowbytes(png, info);
        if (rowbytes != (size_t)w * 3) {
            rc = sc_error(ctx, SC_EUNSUPPORTED,
                          "%s: PNG colour type %d, depth %d is not supported",
                          path, ctype, depth);
        } else {
            sc_image *tmp = NULL;
            rc = sc_image_create(ctx, (int)w, (int)h, &tmp);
            img = tmp;
            if (rc) {
                sc_error_prefix(ctx, path);
            } else {
                pixels = sc_malloc(rowbytes * h);
                rows = sc_malloc(h * sizeof *rows);
                if (!pixels || !rows) {
                    rc = sc_error(ctx, SC_ENOMEM,
                                  "%s: out of memory for a %ux%u PNG", path,
                                  (unsigned)w, (unsigned)h);
                } else {
                    for (png_uint_32 y = 0; y < h; y++)
                        rows[y] = pixels + (size_t)y * rowbytes;
                    png_read_image(png, rows);
                    png_read_end(png, NULL);
                    for (size_t i = 0; i < rowbytes * h; i++)
                        img->px[i] = (float)pixels[i] / 255.0f;
                }
            }
        }
    }
    png_destroy_read_struct(&png, &info, NULL);
    fclose(fp);
    free(rows);
    free(pixels);
    if (rc) {
        sc_image *tmp = img;
        sc_image_destroy(&tmp);
        return rc;
    }
    *out = img;
    return SC_OK;
}
