/* classify/ramp: the contract's ramp transfer function for ea:
 * colour (t,t,t), opacity per unit length AMAX·clamp((t−T0)/(T1−T0),0,1),
 * a step at T0 when T1 = T0. */
#include <stddef.h>
#include "core/internal.h"

struct ramp_priv {
    sc_window win;
    double t0, t1, amax;
};

static const sc_param ramp_params[] = {
    SC_WINDOW_PARAMS(struct ramp_priv),
    {"t0", "T0: t below which the opacity is 0", SC_PARAM_FLOAT,
     offsetof(struct ramp_priv, t0), {.d = 0.2}, 0.0, 1.0, SC_PARAM_RUNTIME, NULL,
     "Ramp start (t)"},
    {"t1", "T1: t above which the opacity is max_opacity", SC_PARAM_FLOAT,
     offsetof(struct ramp_priv, t1), {.d = 0.8}, 0.0, 1.0, SC_PARAM_RUNTIME, NULL,
     "Ramp end (t)"},
    {"max_opacity", "AMAX: opacity per unit length at t >= T1", SC_PARAM_FLOAT,
     offsetof(struct ramp_priv, amax), {.d = 1.0}, 0.0, 1.0, SC_PARAM_RUNTIME, NULL,
     "Maximum opacity"},
    {NULL},
};

static int ramp_begin(sc_handler *h, sc_context *ctx, const sc_frame *f)
{
    struct ramp_priv *p = h->priv;
    sc_window_resolve(&p->win, f->vol);
    return SC_OK;
}

static void ramp_transfer(const sc_handler *h, int n, const float *t,
                          float *rgba)
{
    const struct ramp_priv *p = h->priv;
    float t0 = (float)p->t0, amax = (float)p->amax;
    int step = p->t1 <= p->t0;
    float inv = step ? 0.0f : (float)(1.0 / (p->t1 - p->t0));
    for (int m = 0; m < n; m++) {
        float a = step ? (t[m] >= t0 ? 1.0f : 0.0f)
                       : sc_clamp01((t[m] - t0) * inv);
        rgba[4 * m] = rgba[4 * m + 1] = rgba[4 * m + 2] = t[m];
        rgba[4 * m + 3] = amax * a;
    }
}

static void ramp_classify(const sc_handler *h, int n, const float *value,
                          float *t, float *rgba)
{
    const struct ramp_priv *p = h->priv;
    for (int m = 0; m < n; m++)
        t[m] = sc_window_apply(&p->win, value[m]);
    if (rgba)
        ramp_transfer(h, n, t, rgba);
}

static void ramp_fused(const sc_handler *h, sc_fused_params *out)
{
    const struct ramp_priv *p = h->priv;
    out->window = sc_window_fused(&p->win);
}

const sc_handler_class sc_classify_ramp = {
    .name = "ramp",
    .stage = SC_CLASSIFY,
    .help = "grey colour with an opacity ramp from T0 to T1 (the contract's "
            "ramp:T0,T1,AMAX)",
    .priv_size = sizeof(struct ramp_priv),
    .params = ramp_params,
    .begin_frame = ramp_begin,
    .classify = ramp_classify,
    .transfer = ramp_transfer,
    .fused = SC_FUSED_WINDOW,
    .fused_params = ramp_fused,
};
