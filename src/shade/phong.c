/* shade/phong: Phong lighting from the gradient of the data value,
 * computed on the fly from central differences (the volume is not moved,
 * so the neighbours are at hand — the paper's section 4).  The fast
 * engines' fused kernels compute the same from gradients encoded once per
 * volume (SC_FUSED_PHONG, src/engine/gradient.h).  Headlight by default: the light comes from the viewer,
 * turned by light_az/light_el.  The normal is −∇v/|∇v|; two-sided lighting
 * uses |n·l| so surfaces seen from inside are lit too.
 *
 * Gradient opacity (VTK's and Slicer's "gradient opacity"): with
 * gradient_hi > gradient_lo, a sample's opacity density is scaled by
 * go = clamp((|∇v|·h/(vmax − vmin) − gradient_lo)/(gradient_hi −
 * gradient_lo), 0, 1), h the smallest voxel spacing: the magnitude as the
 * fraction of the value range crossed per voxel.  The scaling is of the
 * extinction, α' = 1 − (1 − α)^go, so the same surfaces stand out at any
 * sample spacing (the ray caster at a fine step converges to it) and
 * homogeneous regions (go = 0) vanish. */
#include <stddef.h>
#include "core/internal.h"

struct phong_priv {
    double ambient, diffuse, specular, shininess;
    double light_az, light_el;
    int two_sided;
    double gradient_lo, gradient_hi;
    float l[3], hv[3];     /* eye-space light and half vector, per frame */
    float m[9];            /* gradient to eye space, per frame */
    float gnorm;           /* |e| to the fraction of the range per voxel */
};

static const sc_param phong_params[] = {
    {"ambient", "ambient coefficient", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, ambient), {.d = 0.3}, 0.0, 1.0, SC_PARAM_RUNTIME, NULL,
     "Ambient light"},
    {"diffuse", "diffuse coefficient", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, diffuse), {.d = 0.7}, 0.0, 1.0, SC_PARAM_RUNTIME, NULL,
     "Diffuse light"},
    {"specular", "specular coefficient (white highlights)", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, specular), {.d = 0.3}, 0.0, 1.0, SC_PARAM_RUNTIME, NULL,
     "Specular highlights"},
    {"shininess", "specular exponent", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, shininess), {.d = 20.0}, 1.0, 256.0,
     SC_PARAM_RUNTIME | SC_PARAM_ADVANCED, NULL,
     "Shininess"},
    {"light_az", "light direction: degrees to the right of the viewer", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, light_az), {.d = 0.0}, -180.0, 180.0, SC_PARAM_RUNTIME, NULL,
     "Light azimuth (°)"},
    {"light_el", "light direction: degrees above the viewer", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, light_el), {.d = 0.0}, -90.0, 90.0, SC_PARAM_RUNTIME, NULL,
     "Light elevation (°)"},
    {"two_sided", "light back faces too (|n·l|)", SC_PARAM_BOOL,
     offsetof(struct phong_priv, two_sided), {.i = 1}, 0, 1,
     SC_PARAM_RUNTIME | SC_PARAM_ADVANCED, NULL,
     "Light back faces"},
    {"gradient_lo", "gradient opacity: the gradient magnitude (fraction of the value "
     "range per voxel) at and below which a sample is transparent", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, gradient_lo), {.d = 0.0}, 0.0, 1.0,
     SC_PARAM_RUNTIME | SC_PARAM_ADVANCED, NULL,
     "Gradient opacity from"},
    {"gradient_hi", "gradient opacity: the magnitude at and above which a sample keeps "
     "its opacity (off while not above gradient_lo)", SC_PARAM_FLOAT,
     offsetof(struct phong_priv, gradient_hi), {.d = 0.0}, 0.0, 1.0,
     SC_PARAM_RUNTIME | SC_PARAM_ADVANCED, NULL,
     "Gradient opacity to"},
    {NULL},
};

/* |e| (value units per object unit) to the fraction of the range per
 * smallest voxel spacing. */
static double gradient_norm(const sc_volume *vol)
{
    double h = vol->spacing[0], range = vol->vmax - vol->vmin;
    for (int i = 1; i < 3; i++)
        h = vol->spacing[i] < h ? vol->spacing[i] : h;
    return range > 0 ? h / range : 0.0;
}

static int phong_begin(sc_handler *h, sc_context *ctx, const sc_frame *f)
{
    struct phong_priv *p = h->priv;
    const double d = 3.14159265358979323846 / 180.0;
    double az = p->light_az * d, el = p->light_el * d;
    double l[3] = {sin(az) * cos(el), sin(el), cos(az) * cos(el)};
    double hv[3] = {l[0], l[1], l[2] + 1.0};   /* viewer at +z */
    double hn = sqrt(hv[0] * hv[0] + hv[1] * hv[1] + hv[2] * hv[2]);
    for (int i = 0; i < 3; i++) {
        p->l[i] = (float)l[i];
        p->hv[i] = (float)(hn > 0 ? hv[i] / hn : l[i]);
    }
    for (int i = 0; i < 9; i++)
        p->m[i] = (float)f->grad_to_eye[i];
    p->gnorm = (float)gradient_norm(f->vol);
    return SC_OK;
}

/* The gradient opacity at |e|² = len2 (shade/phong's definition above). */
static float gradient_opacity(const struct phong_priv *p, float len2)
{
    const float lo = (float)p->gradient_lo;
    const float k = 1.0f / (float)(p->gradient_hi - p->gradient_lo);
    const float mag = len2 > 1e-20f ? sqrtf(len2) : 0.0f;
    float go = (mag * p->gnorm - lo) * k;
    go = go > 0.0f ? go : 0.0f;
    return go < 1.0f ? go : 1.0f;
}

static void phong_shade(const sc_handler *h, const sc_frame *f, int n,
                        const float *grad, float *rgba)
{
    const struct phong_priv *p = h->priv;
    float ka = (float)p->ambient, kd = (float)p->diffuse;
    float ks = (float)p->specular, sh = (float)p->shininess;
    const int gop = p->gradient_hi > p->gradient_lo;
    for (int m = 0; m < n; m++) {
        const float *g = grad + 3 * m;
        float *c = rgba + 4 * m;
        float e[3], len2, nl, nh, light, spec;
        if (c[3] <= 0.0f)
            continue;   /* invisible: no need to light it */
        for (int r = 0; r < 3; r++)
            e[r] = p->m[3 * r] * g[0] + p->m[3 * r + 1] * g[1] + p->m[3 * r + 2] * g[2];
        len2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        if (!(len2 > 1e-20f)) {
            /* no gradient, no surface: lit as if facing the light */
            nl = 1.0f;
            nh = 1.0f;
        } else {
            float inv = -1.0f / sqrtf(len2);
            nl = (e[0] * p->l[0] + e[1] * p->l[1] + e[2] * p->l[2]) * inv;
            nh = (e[0] * p->hv[0] + e[1] * p->hv[1] + e[2] * p->hv[2]) * inv;
            if (p->two_sided) {
                nl = fabsf(nl);
                nh = fabsf(nh);
            }
        }
        light = ka + kd * (nl > 0.0f ? nl : 0.0f);
        spec = nh > 0.0f ? ks * powf(nh, sh) : 0.0f;
        c[0] = c[0] * light + spec;
        c[1] = c[1] * light + spec;
        c[2] = c[2] * light + spec;
        if (gop) {
            const float go = gradient_opacity(p, len2);
            c[3] = go <= 0.0f ? 0.0f : c[3] >= 1.0f ? 1.0f : -expm1f(go * log1pf(-c[3]));
        }
    }
}

static void phong_fused(const sc_handler *h, sc_fused_params *out)
{
    const struct phong_priv *p = h->priv;
    out->phong.ambient = (float)p->ambient;
    out->phong.diffuse = (float)p->diffuse;
    out->phong.specular = (float)p->specular;
    out->phong.shininess = (float)p->shininess;
    for (int i = 0; i < 3; i++) {
        out->phong.l[i] = p->l[i];
        out->phong.hv[i] = p->hv[i];
    }
    out->phong.two_sided = p->two_sided;
    out->phong.gradient_opacity = p->gradient_hi > p->gradient_lo;
    out->phong.gradient_lo = (float)p->gradient_lo;
    out->phong.gradient_k = out->phong.gradient_opacity
                                ? 1.0f / (float)(p->gradient_hi - p->gradient_lo) : 0.0f;
    out->phong.gnorm = p->gnorm;
}

const sc_handler_class sc_shade_phong = {
    .name = "phong",
    .stage = SC_SHADE,
    .help = "Phong lighting from central-difference gradients (the fast engines encode them once per volume)",
    .priv_size = sizeof(struct phong_priv),
    .params = phong_params,
    .flags = SC_HANDLER_NEEDS_GRADIENT,
    .begin_frame = phong_begin,
    .shade = phong_shade,
    .fused = SC_FUSED_PHONG,
    .fused_params = phong_fused,
};
