/* Float RGB images, the contract's 8-bit conversion and PSNR. */
#include <shearcast/image.h>
#include "core/alloc.h"

#include <math.h>
#include <stdlib.h>

int sc_image_create(sc_context *ctx, int width, int height, sc_image **out)
{
    sc_image *img;
    *out = NULL;
    if (width < 1 || width > SC_MAX_IMAGE || height < 1 ||
        height > SC_MAX_IMAGE)
        return sc_error(ctx, SC_EINVAL, "image size %dx%d, expected 1..%d per side",
                        width, height, SC_MAX_IMAGE);
    img = sc_calloc(1, sizeof *img);
    if (!img)
        return sc_error(ctx, SC_ENOMEM, "out of memory for an image");
    img->px = sc_calloc((size_t)width * (size_t)height * 3, sizeof(float));
    if (!img->px) {
        free(img);
        return sc_error(ctx, SC_ENOMEM, "out of memory for a %dx%d image",
                        width, height);
    }
    img->width = width;
    img->height = height;
    *out = img;
    return SC_OK;
}

void sc_image_destroy(sc_image **img)
{
    if (img && *img) {
        free((*img)->px);
        free(*img);
        *img = NULL;
    }
}

uint8_t sc_to_u8(float x)
{
    if (!(x > 0.0f))   /* also NaN */
        return 0;
    if (x >= 1.0f)
        return 255;
    return (uint8_t)floorf(255.0f * x + 0.5f);
}

void sc_image_to_rgb8(const sc_image *img, uint8_t *out)
{
    size_t n = (size_t)img->width * (size_t)img->height * 3;
    for (size_t i = 0; i < n; i++)
        out[i] = sc_to_u8(img->px[i]);
}

double sc_image_psnr(const sc_image *a, const sc_image *b, int levels,
                     double *frac_over, int *max_diff)
{
    size_t n = (size_t)a->width * (size_t)a->height * 3, over = 0;
    double se = 0.0;
    int worst = 0;
    if (a->width != b->width || a->height != b->height) {
        if (frac_over) *frac_over = 1.0;
        if (max_diff) *max_diff = 255;
        return 0.0;
    }
    for (size_t i = 0; i < n; i++) {
        int d = abs((int)sc_to_u8(a->px[i]) - (int)sc_to_u8(b->px[i]));
        se += (double)d * d;
        if (d > levels) over++;
        if (d > worst) worst = d;
    }
    if (frac_over) *frac_over = (double)over / (double)n;
    if (max_diff) *max_diff = worst;
    if (se == 0.0)
        return INFINITY;
    return 10.0 * log10(255.0 * 255.0 / (se / (double)n));
}
