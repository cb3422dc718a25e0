/* Rendering presets (include/shearcast/preset.h): the table, and staging
 * one on a pipeline through the pipeline's own calls. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <shearcast/preset.h>
#include "core/internal.h"

/* The opacities are per object unit (a millimetre for most clinical
 * volumes): the colour maps' curves reach 1 only at the top of their
 * window, so these scale what a surface lets through. */
static const char *const mr_brain_params[] = {"lut.max_opacity=0.15", NULL};
static const char *const ct_bone_params[] = {"lut.max_opacity=0.5", NULL};
static const char *const ct_soft_params[] = {"lut.max_opacity=0.1", NULL};
static const char *const xray_params[] = {"xray.gain=0.02", NULL};

static const sc_preset presets[] = {
    {"mr-brain", "MR brain", "lit emission-absorption of an MR head: the "
     "background hidden, tissue a warm grey, the window from the 1st to the "
     "99.5th percentile of the data", "mr", "ea", "phong", "lut", "mr-default",
     SC_PRESET_WINDOW_PERCENTILE, {1, 99.5}, mr_brain_params},
    {"ct-bone", "CT bone", "lit emission-absorption of a CT: air and soft "
     "tissue see-through, bone ivory (window -1000..2000 HU)", "ct", "ea",
     "phong", "lut", "ct-bone", SC_PRESET_WINDOW_FIXED, {-1000, 2000},
     ct_bone_params},
    {"ct-soft", "CT soft tissue", "lit emission-absorption of a CT: fat "
     "faint, muscle and organs red, contrast and bone bright (window "
     "-160..240 HU, level 40 width 400)", "ct", "ea", "phong", "lut",
     "ct-soft-tissue", SC_PRESET_WINDOW_FIXED, {-160, 240}, ct_soft_params},
    {"mip-angio", "MIP angio", "maximum intensity projection for "
     "angiograms: the dimmer half of the data black, vessels red to white "
     "(window from the 50th to the 99.9th percentile)", "any", "mip", "none",
     "lut", "mr-angio", SC_PRESET_WINDOW_PERCENTILE, {50, 99.9}, NULL},
    {"xray", "X-ray", "a radiograph: the integral of the windowed value "
     "along each ray over the data range", "any", "xray", "none", "window",
     NULL, SC_PRESET_WINDOW_RANGE, {0, 0}, xray_params},
    {NULL}};

const sc_preset *sc_presets(void)
{
    return presets;
}

const sc_preset *sc_preset_find(const char *name)
{
    for (const sc_preset *p = presets; name && p->name; p++)
        if (!strcmp(p->name, name))
            return p;
    return NULL;
}

int sc_preset_window_of(sc_context *ctx, const sc_preset *pr, const sc_volume *vol,
                        double *lo, double *hi)
{
    *lo = *hi = NAN;
    switch (pr->window_kind) {
    case SC_PRESET_WINDOW_FIXED:
        *lo = pr->window[0];
        *hi = pr->window[1];
        return SC_OK;
    case SC_PRESET_WINDOW_PERCENTILE: {
        double w[2];
        int rc;
        if (!vol || !vol->data)
            return SC_OK;
        if ((rc = sc_volume_percentiles(ctx, vol, 2, pr->window, w)))
            return rc;
        /* rounded to a quantum of about 1/1000 to 1/10000 of the range
         * (the histogram's bins are 1/4096): numbers a person can read and
         * type, 0 .. 178 for ch2 rather than 0.0014906 .. 178.00478 */
        {
            double range = vol->vmax - vol->vmin;
            double q = range > 0 && isfinite(range) ? pow(10, floor(log10(range)) - 3) : 0;
            if (q > 0) {
                w[0] = floor(w[0] / q + 0.5) * q;
                w[1] = floor(w[1] / q + 0.5) * q;
            }
        }
        if (w[1] > w[0]) {   /* a constant volume keeps the auto window */
            *lo = w[0];
            *hi = w[1];
        }
        return SC_OK;
    }
    case SC_PRESET_WINDOW_RANGE:
        return SC_OK;
    }
    return SC_OK;
}

int sc_preset_lookup(sc_context *ctx, const char *name, const sc_preset **out)
{
    char names[256];
    size_t len = 0;
    if ((*out = sc_preset_find(name)))
        return SC_OK;
    names[0] = '\0';
    for (const sc_preset *p = presets; p->name && len < sizeof names; p++)
        len += (size_t)snprintf(names + len, sizeof names - len, "%s%s",
                                p == presets ? "" : ", ", p->name);
    return sc_error(ctx, SC_EINVAL, "unknown preset '%s' (valid: %s)",
                    name ? name : "(null)", names);
}

int sc_pipeline_apply_preset(sc_context *ctx, sc_pipeline *p, const char *name,
                             const sc_volume *vol)
{
    const sc_preset *pr;
    double lo, hi;
    int rc;
    if ((rc = sc_preset_lookup(ctx, name, &pr)) ||
        (rc = sc_pipeline_select(ctx, p, SC_INTEGRATE, pr->mode)) ||
        (rc = sc_pipeline_select(ctx, p, SC_SHADE, pr->shade)) ||
        (rc = sc_pipeline_select(ctx, p, SC_CLASSIFY, pr->classify)) ||
        (pr->colormap && (rc = sc_pipeline_set(ctx, p, "lut.colormap", pr->colormap))) ||
        (rc = sc_preset_window_of(ctx, pr, vol, &lo, &hi)) ||
        (rc = sc_pipeline_set_window(ctx, p, lo, hi)))
        return rc;
    for (const char *const *s = pr->params; s && *s; s++)
        if ((rc = sc_pipeline_set_arg(ctx, p, *s)))
            return rc;
    return SC_OK;
}

int sc_preset_options(sc_context *ctx, const sc_preset *pr, const sc_volume *vol,
                      char *buf, size_t size)
{
    double lo, hi;
    size_t len;
    int rc = sc_preset_window_of(ctx, pr, vol, &lo, &hi);
    if (rc)
        return rc;
    len = (size_t)snprintf(buf, size, "--mode %s --shade %s --classify %s", pr->mode,
                           pr->shade, pr->classify);
    if (pr->colormap && len < size)
        len += (size_t)snprintf(buf + len, size - len, " --tf %s", pr->colormap);
    if (!isnan(lo) && len < size)
        len += (size_t)snprintf(buf + len, size - len, " --window %.17g,%.17g", lo, hi);
    for (const char *const *s = pr->params; s && *s && len < size; s++)
        len += (size_t)snprintf(buf + len, size - len, " --set %s", *s);
    return SC_OK;
}

const char *sc_preset_for_volume(const sc_volume *vol)
{
    return vol && vol->vmin <= -500 && vol->vmax >= 1000 ? "ct-bone" : "mr-brain";
}
