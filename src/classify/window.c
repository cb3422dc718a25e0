/* src/classify: the classifiers (window, ramp, lut) and colour-map sampling.
 *
 * classify/window: grey levels, t = window(value); for emission–absorption
 * the colour is (t,t,t) and the opacity per unit length opacity·t. */
#include <stddef.h>
#include "core/internal.h"

struct window_priv {
    sc_window win;
    double opacity;
};

static const sc_param window_params[] = {
    SC_WINDOW_PARAMS(struct window_priv),
    {"opacity", "opacity per unit length at t = 1 (ea only); grows linearly with t",
     SC_PARAM_FLOAT, offsetof(struct window_priv, opacity), {.d = 0.05}, 0.0, 1.0,
     SC_PARAM_RUNTIME, NULL,
     "Opacity"},
    {NULL},
};

static int window_begin(sc_handler *h, sc_context *ctx, const sc_frame *f)
{
    struct window_priv *p = h->priv;
    sc_window_resolve(&p->win, f->vol);
    return SC_OK;
}

static void window_transfer(const sc_handler *h, int n, const float *t,
                            float *rgba)
{
    const struct window_priv *p = h->priv;
    float op = (float)p->opacity;
    for (int m = 0; m < n; m++) {
        rgba[4 * m] = rgba[4 * m + 1] = rgba[4 * m + 2] = t[m];
        rgba[4 * m + 3] = op * t[m];
    }
}

static void window_classify(const sc_handler *h, int n, const float *value,
                            float *t, float *rgba)
{
    const struct window_priv *p = h->priv;
    for (int m = 0; m < n; m++)
        t[m] = sc_window_apply(&p->win, value[m]);
    if (rgba)
        window_transfer(h, n, t, rgba);
}

static void window_fused(const sc_handler *h, sc_fused_params *out)
{
    const struct window_priv *p = h->priv;
    out->window = sc_window_fused(&p->win);
}

const sc_handler_class sc_classify_window = {
    .name = "window",
    .stage = SC_CLASSIFY,
    .help = "grey levels through the window lo..hi",
    .priv_size = sizeof(struct window_priv),
    .params = window_params,
    .begin_frame = window_begin,
    .classify = window_classify,
    .transfer = window_transfer,
    .fused = SC_FUSED_WINDOW,
    .fused_params = window_fused,
};
