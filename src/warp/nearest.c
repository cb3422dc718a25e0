/* warp/nearest: each final pixel takes the nearest intermediate pixel
 * (windows as warp/bilinear: positions and bounds of the whole images). */
#include "core/internal.h"

static void nearest_warp(const sc_handler *h, const sc_frame *f,
                         const sc_image *in, sc_image *out, const sc_warp_window *win)
{
    const double *w = f->factor->warp;
    const sc_warp_window whole = {0, 0, 0, 0, in->width, in->height};
    const sc_warp_window *ww = win ? win : &whole;
    for (int py = 0; py < out->height; py++)
        for (int px = 0; px < out->width; px++) {
            double u, v;
            sc_warp_point(w, ww->out_x + px, ww->out_y + py, &u, &v);
            double iu = floor(u + 0.5), iv = floor(v + 0.5);
            float *o = out->px + 3 * ((size_t)py * out->width + px);
            if (iu < 0 || iv < 0 || iu >= ww->inter_w || iv >= ww->inter_h) {
                o[0] = o[1] = o[2] = 0.0f;
                continue;
            }
            const float *s = in->px + 3 * ((size_t)(iv - ww->in_y) * in->width +
                                           (size_t)(iu - ww->in_x));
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
