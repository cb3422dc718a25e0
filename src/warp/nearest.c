/* warp/nearest: each final pixel takes the nearest intermediate pixel. */
#include "core/internal.h"

static void nearest_warp(const sc_handler *h, const sc_frame *f,
                         const sc_image *in, sc_image *out)
{
    const double *w = f->factor->warp;
    for (int py = 0; py < out->height; py++)
        for (int px = 0; px < out->width; px++) {
            double u = w[0] + w[1] * px + w[2] * py;
            double v = w[3] + w[4] * px + w[5] * py;
            double iu = floor(u + 0.5), iv = floor(v + 0.5);
            float *o = out->px + 3 * ((size_t)py * out->width + px);
            if (iu < 0 || iv < 0 || iu >= in->width || iv >= in->height) {
                o[0] = o[1] = o[2] = 0.0f;
                continue;
            }
            const float *s = in->px + 3 * ((size_t)iv * in->width + (size_t)iu);
            o[0] = s[0];
            o[1] = s[1];
            o[2] = s[2];
        }
}

const sc_handler_class sc_warp_nearest = {
    .name = "nearest",
    .stage = SC_WARP,
    .help = "nearest intermediate pixel: fastest, blocky when magnifying",
    .warp = nearest_warp,
};
