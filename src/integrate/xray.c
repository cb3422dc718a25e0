/* integrate/xray: pixel = 1 − exp(−gain·∫ t ds), s in object units. */
#include <stddef.h>
#include "core/internal.h"

struct xray_priv {
    double gain;
};

static const sc_param xray_params[] = {
    {"gain", "GAIN: attenuation per object unit at t = 1", SC_PARAM_FLOAT,
     offsetof(struct xray_priv, gain), {.d = 0.02}, 0.0, 1e6, SC_PARAM_RUNTIME, NULL,
     "Attenuation gain"},
    {NULL},
};

static void xray_integrate(const sc_handler *h, int n, const float *t,
                           const float *rgba, float length, float *acc)
{
    for (int m = 0; m < n; m++)
        acc[4 * m] += t[m] * length;
}

static void xray_finish(const sc_handler *h, int64_t n, const float *acc,
                        float *rgb)
{
    const struct xray_priv *p = h->priv;
    for (int64_t m = 0; m < n; m++) {
        float v = (float)(-expm1(-p->gain * (double)acc[4 * m]));
        rgb[3 * m] = rgb[3 * m + 1] = rgb[3 * m + 2] = v;
    }
}

const sc_handler_class sc_integrate_xray = {
    .name = "xray",
    .stage = SC_INTEGRATE,
    .help = "X-ray: 1 - exp(-gain * integral of t along the ray)",
    .priv_size = sizeof(struct xray_priv),
    .params = xray_params,
    .mode = SC_MODE_XRAY,
    .acc_init = {0, 0, 0, 0},
    .integrate = xray_integrate,
    .finish = xray_finish,
    .fused = SC_FUSED_XRAY,
};
