/* src/warp: the warps (bilinear, nearest): intermediate to final image.
 *
 * warp/bilinear: bilinear interpolation of the intermediate image; pixels
 * outside it read as black.  Each row is walked with the interior part
 * (all four neighbours inside) taken without bounds checks.  The image may
 * be a window of both (sc_warp_window): positions are computed in the
 * whole images' coordinates, bounds are the whole intermediate image's,
 * and only the reads are relative to the window `in`. */
#include "core/internal.h"

static void sample(const sc_image *in, const sc_warp_window *w, double u, double v,
                   float *o)
{
    double u0 = floor(u), v0 = floor(v);
    float wu = (float)(u - u0), wv = (float)(v - v0);
    float px[4][3];
    for (int k = 0; k < 4; k++) {
        double x = u0 + (k & 1), y = v0 + (k >> 1);
        if (x < 0 || y < 0 || x >= w->inter_w || y >= w->inter_h) {
            px[k][0] = px[k][1] = px[k][2] = 0.0f;
        } else {
            const float *s = in->px + 3 * ((size_t)(y - w->in_y) * in->width +
                                           (size_t)(x - w->in_x));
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
                          const sc_image *in, sc_image *out, const sc_warp_window *win)
{
    const double *w = f->factor->warp;
    const sc_warp_window whole = {0, 0, 0, 0, in->width, in->height};
    const sc_warp_window *ww = win ? win : &whole;
    const size_t iw = (size_t)in->width;
    const int IW = ww->inter_w, IH = ww->inter_h;
    for (int py = 0; py < out->height; py++) {
        float *orow = out->px + 3 * (size_t)py * out->width;
        for (int px = 0; px < out->width; px++) {
            double u, v;
            sc_warp_point(w, ww->out_x + px, ww->out_y + py, &u, &v);
            double u0 = floor(u), v0 = floor(v);
            float *o = orow + 3 * px;
            if (u0 >= 0 && v0 >= 0 && u0 < IW - 1 && v0 < IH - 1) {
                /* interior: the same arithmetic as sample(), no checks */
                float wu = (float)(u - u0), wv = (float)(v - v0);
                const float *a = in->px + 3 * ((size_t)(v0 - ww->in_y) * iw +
                                               (size_t)(u0 - ww->in_x));
                const float *c = a + 3 * iw;
                for (int k = 0; k < 3; k++) {
                    float top = a[k] + wu * (a[3 + k] - a[k]);
                    float bot = c[k] + wu * (c[3 + k] - c[k]);
                    o[k] = top + wv * (bot - top);
                }
            } else if (u0 < -1 || v0 < -1 || u0 >= IW || v0 >= IH) {
                o[0] = o[1] = o[2] = 0.0f;   /* all four neighbours outside */
            } else {
                sample(in, ww, u, v, o);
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
