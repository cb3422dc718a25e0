/* classify/lut: a colour map with an opacity curve, from a built-in preset
 * or a ParaView colour-map preset JSON file, over the window. */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include "core/internal.h"
#include "core/alloc.h"

struct lut_priv {
    sc_window win;
    char *colormap;        /* preset name, path of a .json file, or the
                              preset's JSON text itself */
    char *entry;           /* preset name inside the JSON file ("" first) */
    double max_opacity;
    sc_colormap *cm;       /* loaded by init */
};

static const sc_param lut_params[] = {
    SC_WINDOW_PARAMS(struct lut_priv),
    {"colormap", "a built-in preset (grey, hot, viridis, bone, cool-warm, ct-bone, "
                 "ct-soft-tissue, ct-muscle, mr-default, mr-angio), a ParaView "
                 "preset .json file, or a ParaView preset's JSON text",
     SC_PARAM_STRING, offsetof(struct lut_priv, colormap), {.s = "grey"}, 0, 0,
     SC_PARAM_FILE, NULL,
     "Colour map"},
    {"entry", "which preset of a ParaView JSON file, by Name (empty: the first)",
     SC_PARAM_STRING, offsetof(struct lut_priv, entry), {.s = ""}, 0, 0,
     SC_PARAM_ADVANCED, NULL,
     "Preset in the file"},
    {"max_opacity", "scales the opacity curve: opacity per unit length where the "
                    "curve is 1",
     SC_PARAM_FLOAT, offsetof(struct lut_priv, max_opacity), {.d = 1.0}, 0.0, 1.0,
     SC_PARAM_RUNTIME, NULL,
     "Opacity scale"},
    {NULL},
};

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

static int lut_init(sc_handler *h, sc_context *ctx)
{
    struct lut_priv *p = h->priv;
    int rc;
    p->cm = sc_malloc(sizeof *p->cm);
    if (!p->cm)
        return sc_error(ctx, SC_ENOMEM, "lut: out of memory");
    if (p->colormap[0] == '{' || p->colormap[0] == '[')
        rc = sc_colormap_parse_paraview(ctx, p->colormap, "inline preset",
                                        p->entry[0] ? p->entry : NULL, p->cm);
    else if (ends_with(p->colormap, ".json"))
        rc = sc_colormap_load_paraview(ctx, p->colormap,
                                       p->entry[0] ? p->entry : NULL, p->cm);
    else
        rc = sc_colormap_preset(ctx, p->colormap, p->cm);
    if (rc)
        return sc_error_prefix(ctx, "lut.colormap");
    return SC_OK;
}

static void lut_terminate(sc_handler *h)
{
    struct lut_priv *p = h->priv;
    free(p->cm);
    p->cm = NULL;
}

static int lut_begin(sc_handler *h, sc_context *ctx, const sc_frame *f)
{
    struct lut_priv *p = h->priv;
    sc_window_resolve(&p->win, f->vol);
    return SC_OK;
}

static void lut_transfer(const sc_handler *h, int n, const float *t,
                         float *rgba)
{
    const struct lut_priv *p = h->priv;
    float op = (float)p->max_opacity;
    for (int m = 0; m < n; m++) {
        sc_colormap_lookup(p->cm, t[m], rgba + 4 * m);
        rgba[4 * m + 3] *= op;
    }
}

static void lut_classify(const sc_handler *h, int n, const float *value,
                         float *t, float *rgba)
{
    const struct lut_priv *p = h->priv;
    for (int m = 0; m < n; m++)
        t[m] = sc_window_apply(&p->win, value[m]);
    if (rgba)
        lut_transfer(h, n, t, rgba);
}

static void lut_fused(const sc_handler *h, sc_fused_params *out)
{
    const struct lut_priv *p = h->priv;
    out->window = sc_window_fused(&p->win);
}

const sc_handler_class sc_classify_lut = {
    .name = "lut",
    .stage = SC_CLASSIFY,
    .help = "a colour map with an opacity curve (built-in preset or ParaView "
            "JSON)",
    .priv_size = sizeof(struct lut_priv),
    .params = lut_params,
    .init = lut_init,
    .terminate = lut_terminate,
    .begin_frame = lut_begin,
    .classify = lut_classify,
    .transfer = lut_transfer,
    .fused = SC_FUSED_WINDOW,
    .fused_params = lut_fused,
};
