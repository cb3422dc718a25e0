/* classify/labels: a categorical colour map for integer label volumes
 * (atlases): each value its own colour, from a label table (labels.h) or
 * the fixed palette, with per-label visibility and opacity.
 *
 * A label map is never interpolated: the engines resample it nearest
 * (SC_HANDLER_CATEGORICAL; bilinear would make labels that are not there,
 * the stripes of issue 13), and the grey modes warp it nearest.  t is the
 * label's place in the data range, t = (v − base) / span with base the
 * smallest value and span at least SC_TF_TABLE − 1 = 4095, so that every
 * label falls on an entry of the fused kernels' tables. */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/labels.h>
#include "core/internal.h"
#include "core/alloc.h"

/* The engines' tabulated transfer function has 4096 entries (kernel.h's
 * SC_TF_TABLE): at most that many label values, base..base+4095. */
#define LABELS_SPAN 4095

typedef struct label_range { int64_t lo, hi; } label_range;
typedef struct label_alpha { int64_t value; float alpha; } label_alpha;

struct labels_priv {
    char *table, *hide, *opacities;
    double opacity;
    sc_labels *tab;            /* init: the table, or NULL (the palette) */
    label_range *hidden;       /* init: hide parsed */
    int nhidden;
    label_alpha *alphas;       /* init: opacities parsed */
    int nalphas;
    int64_t base, n;           /* frame: values base .. base+n-1 */
    float span;
    float *lut;                /* frame: rgba of each value (4 × n) */
    int64_t lut_cap;
};

static const sc_param labels_params[] = {
    {"table", "a label table: a file (ITK-SNAP, FreeSurfer, FSL .lut or .txt, mricron "
              ".txt or binary .lut) or its text; empty: the fixed palette (shearcast "
              "render and slice look for the table beside the volume)",
     SC_PARAM_STRING, offsetof(struct labels_priv, table), {.s = ""}, 0, 0,
     SC_PARAM_PATH, NULL, "Label table"},
    {"hide", "label values to hide: values and ranges, e.g. 0,5,7 or 10-20 (0, the "
             "background, by default; empty shows every label)",
     SC_PARAM_STRING, offsetof(struct labels_priv, hide), {.s = "0"}, 0, 0, 0, NULL,
     "Hidden labels"},
    {"opacity", "opacity per unit length of every shown label (1: opaque surfaces)",
     SC_PARAM_FLOAT, offsetof(struct labels_priv, opacity), {.d = 1.0}, 0.0, 1.0,
     SC_PARAM_RUNTIME, NULL, "Label opacity"},
    {"opacities", "per-label opacity instead of opacity: VALUE:OPACITY,... e.g. "
                  "17:0.2,53:0.2",
     SC_PARAM_STRING, offsetof(struct labels_priv, opacities), {.s = ""}, 0, 0, 0, NULL,
     "Per-label opacity"},
    {NULL},
};

static int parse_int(const char **s, int64_t *v)
{
    char *end;
    long long x = strtoll(*s, &end, 10);
    if (end == *s)
        return 0;
    *v = x;
    *s = end;
    return 1;
}

static int parse_hide(sc_context *ctx, struct labels_priv *p)
{
    const char *s = p->hide;
    int cap = 0;
    while (*s == ' ')
        s++;
    while (*s) {
        label_range r;
        if (!parse_int(&s, &r.lo))
            return sc_error(ctx, SC_EINVAL, "labels.hide: '%s' is not a list of label "
                            "values and ranges (e.g. 0,5,7 or 10-20)", p->hide);
        r.hi = r.lo;
        if (*s == '-' && (s++, !parse_int(&s, &r.hi)))
            return sc_error(ctx, SC_EINVAL, "labels.hide: '%s': a range needs its end "
                            "(e.g. 10-20)", p->hide);
        if (r.hi < r.lo)
            return sc_error(ctx, SC_EINVAL, "labels.hide: the range %lld-%lld runs "
                            "backwards", (long long)r.lo, (long long)r.hi);
        if (p->nhidden == cap) {
            cap = cap ? 2 * cap : 8;
            label_range *n = realloc(p->hidden, sizeof *n * (size_t)cap);
            if (!n)
                return sc_error(ctx, SC_ENOMEM, "labels.hide: out of memory");
            p->hidden = n;
        }
        p->hidden[p->nhidden++] = r;
        while (*s == ' ')
            s++;
        if (*s == ',')
            s++;
        else if (*s)
            return sc_error(ctx, SC_EINVAL, "labels.hide: '%s' is not a list of label "
                            "values and ranges (e.g. 0,5,7 or 10-20)", p->hide);
        while (*s == ' ')
            s++;
    }
    return SC_OK;
}

static int parse_opacities(sc_context *ctx, struct labels_priv *p)
{
    const char *s = p->opacities;
    int cap = 0;
    while (*s) {
        label_alpha a;
        char *end;
        while (*s == ' ')
            s++;
        if (!parse_int(&s, &a.value) || *s != ':')
            return sc_error(ctx, SC_EINVAL, "labels.opacities: '%s' is not a list of "
                            "VALUE:OPACITY (e.g. 17:0.2,53:0.2)", p->opacities);
        double x = strtod(++s, &end);
        if (end == s || !(x >= 0.0 && x <= 1.0))
            return sc_error(ctx, SC_EINVAL, "labels.opacities: the opacity of label %lld "
                            "must be a number in [0, 1]", (long long)a.value);
        a.alpha = (float)x;
        s = end;
        if (p->nalphas == cap) {
            cap = cap ? 2 * cap : 8;
            label_alpha *n = realloc(p->alphas, sizeof *n * (size_t)cap);
            if (!n)
                return sc_error(ctx, SC_ENOMEM, "labels.opacities: out of memory");
            p->alphas = n;
        }
        p->alphas[p->nalphas++] = a;
        while (*s == ' ')
            s++;
        if (*s == ',')
            s++;
        else if (*s)
            return sc_error(ctx, SC_EINVAL, "labels.opacities: '%s' is not a list of "
                            "VALUE:OPACITY (e.g. 17:0.2,53:0.2)", p->opacities);
    }
    return SC_OK;
}

static void labels_terminate(sc_handler *h)
{
    struct labels_priv *p = h->priv;
    sc_labels_destroy(&p->tab);
    free(p->hidden);
    free(p->alphas);
    free(p->lut);
    p->hidden = NULL;
    p->alphas = NULL;
    p->lut = NULL;
    p->nhidden = p->nalphas = 0;
    p->lut_cap = p->n = 0;
}

static int labels_init(sc_handler *h, sc_context *ctx)
{
    struct labels_priv *p = h->priv;
    int rc = SC_OK;
    if (p->table[0])
        rc = strchr(p->table, '\n') ? sc_labels_parse(ctx, p->table, "labels.table", &p->tab)
                                    : sc_labels_load(ctx, p->table, &p->tab);
    if (rc)
        return sc_error_prefix(ctx, "labels.table");
    if ((rc = parse_hide(ctx, p)) || (rc = parse_opacities(ctx, p)))
        return rc;
    return SC_OK;
}

static int hidden(const struct labels_priv *p, int64_t v)
{
    for (int i = 0; i < p->nhidden; i++)
        if (v >= p->hidden[i].lo && v <= p->hidden[i].hi)
            return 1;
    return 0;
}

static int labels_begin(sc_handler *h, sc_context *ctx, const sc_frame *f)
{
    struct labels_priv *p = h->priv;
    const double lo = floor(f->vol->vmin + 0.5), hi = floor(f->vol->vmax + 0.5);
    if (!(hi - lo <= LABELS_SPAN))
        return sc_error(ctx, SC_ELIMIT, "the data values run from %g to %g: a label map "
                        "holds at most %d values in a row (is this a label volume?)",
                        f->vol->vmin, f->vol->vmax, LABELS_SPAN + 1);
    p->base = (int64_t)lo;
    p->n = (int64_t)(hi - lo) + 1;
    p->span = LABELS_SPAN;
    if (p->n > p->lut_cap) {
        float *n = realloc(p->lut, sizeof(float) * 4 * (size_t)p->n);
        if (!n)
            return sc_error(ctx, SC_ENOMEM, "out of memory for %lld labels",
                            (long long)p->n);
        p->lut = n;
        p->lut_cap = p->n;
    }
    for (int64_t k = 0; k < p->n; k++) {
        const int64_t v = p->base + k;
        const sc_label *l = sc_labels_find(p->tab, v);
        float *o = p->lut + 4 * k, a = (float)p->opacity;
        if (l)
            memcpy(o, l->rgb, 3 * sizeof(float));
        else
            sc_label_palette(v, o);
        if (l)
            a *= l->alpha;
        for (int i = 0; i < p->nalphas; i++)
            if (p->alphas[i].value == v)
                a = p->alphas[i].alpha;
        if (hidden(p, v) || a <= 0.0f) {
            o[0] = o[1] = o[2] = 0.0f;
            a = 0.0f;
        }
        o[3] = a;
    }
    return SC_OK;
}

static inline int64_t label_index(const struct labels_priv *p, float x)
{
    int64_t k = (int64_t)floorf(x + 0.5f);
    return k < 0 ? 0 : k >= p->n ? p->n - 1 : k;
}

static void labels_transfer(const sc_handler *h, int n, const float *t, float *rgba)
{
    const struct labels_priv *p = h->priv;
    for (int m = 0; m < n; m++)
        memcpy(rgba + 4 * m, p->lut + 4 * label_index(p, t[m] * p->span), 4 * sizeof(float));
}

static void labels_classify(const sc_handler *h, int n, const float *value, float *t,
                            float *rgba)
{
    const struct labels_priv *p = h->priv;
    for (int m = 0; m < n; m++) {
        if (isnan(value[m])) {
            t[m] = 0.0f;
            if (rgba)
                memset(rgba + 4 * m, 0, 4 * sizeof(float));
            continue;
        }
        int64_t k = label_index(p, value[m] - (float)p->base);
        t[m] = (float)k / p->span;
        if (rgba)
            memcpy(rgba + 4 * m, p->lut + 4 * k, 4 * sizeof(float));
    }
}

static void labels_fused(const sc_handler *h, sc_fused_params *out)
{
    const struct labels_priv *p = h->priv;
    out->window.lo = (float)p->base;
    out->window.scale = 1.0f / p->span;
    out->window.step = 0;
}

const sc_handler_class sc_classify_labels = {
    .name = "labels",
    .stage = SC_CLASSIFY,
    .help = "a label map (atlas): each value its own colour from a label table or a "
            "fixed palette, resampled nearest, labels hidden or see-through one by one",
    .priv_size = sizeof(struct labels_priv),
    .params = labels_params,
    .flags = SC_HANDLER_CATEGORICAL,
    .init = labels_init,
    .terminate = labels_terminate,
    .begin_frame = labels_begin,
    .classify = labels_classify,
    .transfer = labels_transfer,
    .fused = SC_FUSED_WINDOW,
    .fused_params = labels_fused,
};
