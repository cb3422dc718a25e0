/* shearcast — rendering presets: one name for a whole look.
 *
 * A preset (3D Slicer's volume-rendering presets are the model) sets the
 * integration mode, the lighting, the classifier with its colour map and
 * opacity, and the window in one step: "ct-bone", "mr-brain", ... .  The
 * table lives here once; `shearcast render --preset`, the server's `set`
 * member `preset`, its `hello` (render_presets) and the page's menu all
 * read it.  Everything a preset does not name (resampling, warp, the
 * engine, the camera, other parameters) stays as it is.
 */
#ifndef SHEARCAST_PRESET_H
#define SHEARCAST_PRESET_H

#include "render.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sc_preset_window {
    SC_PRESET_WINDOW_FIXED = 0,  /* window[] are data values (CT: HU) */
    SC_PRESET_WINDOW_PERCENTILE, /* window[] are percentiles (0..100) of
                                    the volume's data values */
    SC_PRESET_WINDOW_RANGE       /* the data range (the classifiers' auto) */
} sc_preset_window;

typedef struct sc_preset {
    const char *name;          /* "ct-bone": [a-z0-9-] */
    const char *label;         /* "CT bone": for menus */
    const char *help;          /* one sentence */
    const char *modality;      /* "ct", "mr" or "any": the data it suits */
    const char *mode;          /* integrate handler */
    const char *shade;         /* shade handler */
    const char *classify;      /* classifier */
    const char *colormap;      /* lut.colormap (a built-in colour map), or
                                  NULL when classify is not lut */
    sc_preset_window window_kind;
    double window[2];
    const char *const *params; /* more "HANDLER.PARAM=VALUE" (the opacity),
                                  NULL-terminated; may be NULL */
} sc_preset;

/* The presets, ended by an entry whose name is NULL. */
const sc_preset *sc_presets(void);
/* A preset by name; NULL if none. */
const sc_preset *sc_preset_find(const char *name);
/* The same, SC_EINVAL "unknown preset 'x' (valid: ...)" if none. */
int sc_preset_lookup(sc_context *ctx, const char *name, const sc_preset **out);

/* The window a preset gives for vol: fixed values, percentiles of vol's
 * data values (sc_volume_percentiles, rounded to a multiple of
 * 10^(floor(log10(max - min)) - 3): four significant digits of the range),
 * or NaN, NaN (auto: the data range), which is
 * also the answer for percentiles when vol is NULL or holds no voxels
 * (an MPI rank's header). */
int sc_preset_window_of(sc_context *ctx, const sc_preset *pr, const sc_volume *vol,
                        double *lo, double *hi);

/* Stages a preset on p, like sc_pipeline_select and sc_pipeline_set
 * (applied by sc_pipeline_commit, all or nothing): the mode, the shade,
 * the classifier, lut.colormap, the window on every classifier
 * (sc_pipeline_set_window) and the preset's params, in that order, so
 * options staged afterwards win.  vol gives a percentile window (NULL:
 * auto).  SC_EINVAL for an unknown name, listing the valid ones. */
int sc_pipeline_apply_preset(sc_context *ctx, sc_pipeline *p, const char *name,
                             const sc_volume *vol);

/* The `shearcast render` options that give the same picture as the
 * preset on vol, "--mode ea --shade phong ... --window LO,HI --set ..."
 * (the window as %.17g, or left out when auto), into buf (truncated to
 * size). */
int sc_preset_options(sc_context *ctx, const sc_preset *pr, const sc_volume *vol,
                      char *buf, size_t size);

/* The preset a volume opens in: "ct-bone" when its data values look like
 * Hounsfield units (min <= -500 and max >= 1000: air and bone), else
 * "mr-brain". */
const char *sc_preset_for_volume(const sc_volume *vol);

/* Data values at percentiles q[0..n-1] (each 0..100) of vol's finite
 * data values, from its histogram over SC_HISTOGRAM_MAX_BINS bins with
 * linear interpolation inside a bin (so within (max-min)/4096 of the exact
 * order statistic). */
int sc_volume_percentiles(sc_context *ctx, const sc_volume *vol, int n,
                          const double *q, double *out);

#ifdef __cplusplus
}
#endif
#endif
