/* integrate/ea: emission–absorption, front to back.  A sample that stands
 * for a ray segment of length Δ has α = 1 − (1 − α₁)^Δ (the opacity
 * correction for the real sample spacing); C += (1−A)·α·c, A += (1−A)·α. */
#include <stddef.h>
#include "core/internal.h"

struct ea_priv {
    double termination;
    int sampling;
};

static const sc_enum_item ea_samplings[] = {
    {"preintegrated", "each pair of consecutive slices is one ray segment whose colour "
                      "and opacity come from a table over (front, back) values, the "
                      "transfer function integrated between them (Engel et al. 2001): "
                      "thin shells and sharp ramps are not missed (unlit, threads "
                      "engine; lit ea samples once per slice)"},
    {"slice", "one sample per slice, as the paper and VolPack (the serial, raycast, grid "
              "and MPI engines and the handlers always do this)"},
    {NULL, NULL},
};

static const sc_param ea_params[] = {
    {"termination", "early ray termination once the accumulated opacity reaches "
                    "this (1: off; the default 0.99 leaves out at most 1 % of a "
                    "pixel's light: on ch2 with the presets at most 3 of 255 levels, "
                    "PSNR >= 53 dB against 1)",
     SC_PARAM_FLOAT, offsetof(struct ea_priv, termination), {.d = 0.99}, 0.99, 1.0,
     SC_PARAM_RUNTIME | SC_PARAM_ADVANCED, NULL,
     "Early ray termination"},
    {"sampling", "how the ray between slices is integrated", SC_PARAM_ENUM,
     offsetof(struct ea_priv, sampling), {.i = 0}, 0, 1,
     SC_PARAM_RUNTIME | SC_PARAM_ADVANCED, ea_samplings,
     "Sampling between slices"},
    {NULL},
};

static void ea_integrate(const sc_handler *h, int n, const float *t,
                         const float *rgba, float length, float *acc)
{
    const struct ea_priv *p = h->priv;
    float stop = p->termination < 1.0 ? (float)p->termination : 2.0f;
    for (int m = 0; m < n; m++) {
        const float *c = rgba + 4 * m;
        float *a = acc + 4 * m;
        float a1 = c[3], alpha, w;
        if (!(a1 > 0.0f) || a[3] >= stop)
            continue;
        alpha = a1 >= 1.0f ? 1.0f : -expm1f(length * log1pf(-a1));
        w = (1.0f - a[3]) * alpha;
        a[0] += w * c[0];
        a[1] += w * c[1];
        a[2] += w * c[2];
        a[3] += w;
    }
}

static void ea_finish(const sc_handler *h, int64_t n, const float *acc,
                      float *rgb)
{
    for (int64_t m = 0; m < n; m++) {
        rgb[3 * m] = acc[4 * m];
        rgb[3 * m + 1] = acc[4 * m + 1];
        rgb[3 * m + 2] = acc[4 * m + 2];
    }
}

static void ea_fused(const sc_handler *h, sc_fused_params *out)
{
    const struct ea_priv *p = h->priv;
    out->ea.preintegrated = p->sampling == 0;
}

const sc_handler_class sc_integrate_ea = {
    .name = "ea",
    .stage = SC_INTEGRATE,
    .help = "emission-absorption: front-to-back compositing of the classified "
            "colour and opacity",
    .priv_size = sizeof(struct ea_priv),
    .params = ea_params,
    .mode = SC_MODE_EA,
    .flags = SC_HANDLER_NEEDS_RGBA,
    .acc_init = {0, 0, 0, 0},
    .integrate = ea_integrate,
    .finish = ea_finish,
    .fused = SC_FUSED_EA,
    .fused_params = ea_fused,
};
