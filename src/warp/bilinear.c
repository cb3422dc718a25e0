/* warp/bilinear: bilinear interpolation of the intermediate image; pixels
 * outside it read as black. */
#include "core/internal.h"

static const float black[3] = {0, 0, 0};

static const float *at(const sc_image *in, double x, double y)
{
    if (x < 0 || y < 0 || x >= in->width || y >= in->height)
        return black;
    return in->px + 3 * ((size_t)y * in->width + (size_t)x);
}

static void bilinear_warp(const sc_handler *h, const sc_frame *f,
                          const sc_image *in, sc_image *out)
{
    const double *w = f->factor->warp;
    for (int py = 0; py < out->height; py++)
        for (int px = 0; px < out->width; px++) {
            double u = w[0] + w[1] * px + w[2] * py;
            double v = w[3] + w[4] * px + w[5] * py;
            double u0 = floor(u), v0 = floor(v);
            float wu = (float)(u - u0), wv = (float)(v - v0);
            const float *a = at(in, u0, v0), *b = at(in, u0 + 1, v0);
            const float *c = at(in, u0, v0 + 1), *d = at(in, u0 + 1, v0 + 1);
            float *o = out->px + 3 * ((size_t)py * out->width + px);
            for (int k = 0; k < 3; k++) {
                float top = a[k] + wu * (b[k] - a[k]);
                float bot = c[k] + wu * (d[k] - c[k]);
                o[k] = top + wv * (bot - top);
            }
        }
}

const sc_handler_class sc_warp_bilinear = {
    .name = "bilinear",
    .stage = SC_WARP,
    .help = "bilinear interpolation of the intermediate image",
    .warp = bilinear_warp,
};
