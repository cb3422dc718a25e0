/* src/warp: the warps (bilinear, nearest): intermediate to final image.
 *
 * warp/bilinear: bilinear interpolation of the intermediate image; pixels
 * outside it read as black.  Each row is walked with the interior part
 * (all four neighbours inside) taken without bounds checks. */
#include "core/internal.h"

static void sample(const sc_image *in, double u, double v, float *o)
{
    double u0 = floor(u), v0 = floor(v);
    float wu = (float)(u - u0), wv = (float)(v - v0);
    float px[4][3];
    for (int k = 0; k < 4; k++) {
        double x = u0 + (k & 1), y = v0 + (k >> 1);
        if (x < 0 || y < 0 || x >= in->width || y >= in->height) {
            px[k][0] = px[k][1] = px[k][2] = 0.0f;
        } else {
            const float *s = in->px + 3 * ((size_t)y * in->width + (size_t)x);
            px[k][0] = s[0];
            px[k][1] = s[1];
            px[k][2] = s[2];
        }
    }
    for (int c = 0; c < 3; c++) {
        float top = px[0][c] + wu * (px[1][c] - px[0][c]);
        float bot = px[2][c] + wu * (px[3][c] - px[2][c]);
        o[c] = top + wv * (bot - top);
    }
}

static void bilinear_warp(const sc_handler *h, const sc_frame *f,
                          const sc_image *in, sc_image *out)
{
    const double *w = f->factor->warp;
    const size_t iw = (size_t)in->width;
    for (int py = 0; py < out->height; py++) {
        float *orow = out->px + 3 * (size_t)py * out->width;
        for (int px = 0; px < out->width; px++) {
            double u = w[0] + w[1] * px + w[2] * py;
            double v = w[3] + w[4] * px + w[5] * py;
            double u0 = floor(u), v0 = floor(v);
            float *o = orow + 3 * px;
            if (u0 >= 0 && v0 >= 0 && u0 < in->width - 1 && v0 < in->height - 1) {
                /* interior: the same arithmetic as sample(), no checks */
                float wu = (float)(u - u0), wv = (float)(v - v0);
                const float *a = in->px + 3 * ((size_t)v0 * iw + (size_t)u0);
                const float *c = a + 3 * iw;
                for (int k = 0; k < 3; k++) {
                    float top = a[k] + wu * (a[3 + k] - a[k]);
                    float bot = c[k] + wu * (c[3 + k] - c[k]);
                    o[k] = top + wv * (bot - top);
                }
            } else if (u0 < -1 || v0 < -1 || u0 >= in->width || v0 >= in->height) {
                o[0] = o[1] = o[2] = 0.0f;   /* all four neighbours outside */
            } else {
                sample(in, u, v, o);
            }
        }
    }
}

const sc_handler_class sc_warp_bilinear = {
    .name = "bilinear",
    .stage = SC_WARP,
    .help = "bilinear interpolation of the intermediate image",
    .warp = bilinear_warp,
};
