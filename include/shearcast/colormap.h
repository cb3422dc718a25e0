/* shearcast — colour maps with opacity curves (the `lut` classifier).
 *
 * A colour map is sampled into a table of SC_COLORMAP_SIZE entries over
 * t in [0,1]: entry e holds the colour (r,g,b in [0,1]) and the opacity
 * curve value (a in [0,1]) at t = e/(SC_COLORMAP_SIZE-1).  Lookups
 * interpolate linearly between entries.
 */
#ifndef SHEARCAST_COLORMAP_H
#define SHEARCAST_COLORMAP_H

#include "error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SC_COLORMAP_SIZE 1024

typedef struct sc_colormap {
    char name[64];
    float rgba[SC_COLORMAP_SIZE][4];
} sc_colormap;

/* NULL-terminated list of built-in preset names: at least "grey", "hot",
 * "viridis", "bone", plus CT/MR presets.  Each has a colour ramp and a
 * default opacity curve. */
const char *const *sc_colormap_presets(void);

/* Fills *out from a built-in preset.  SC_EINVAL listing the names. */
int sc_colormap_preset(sc_context *ctx, const char *name, sc_colormap *out);

/* A built-in preset as ParaView colour-map preset JSON (one object with
 * Name, ColorSpace, RGBPoints and Points), which sc_colormap_parse_paraview
 * reads back into the same table.  *out is malloc'ed. */
int sc_colormap_preset_paraview(sc_context *ctx, const char *name, char **out);

/* Reads a ParaView colour-map preset JSON file: an array of objects (or one
 * object) with "RGBPoints" [x,r,g,b,...] and optional opacity "Points"
 * [x,a,mid,sharp,...].  `name` selects an entry by "Name" (NULL: first).
 * The x values are mapped to t in [0,1] by the RGBPoints range; without
 * "Points" the opacity is a ramp from 0 to 1.  Errors name the file, the
 * entry and the field. */
int sc_colormap_load_paraview(sc_context *ctx, const char *path,
                              const char *name, sc_colormap *out);

/* Same, from JSON text in memory (source names it in messages). */
int sc_colormap_parse_paraview(sc_context *ctx, const char *json,
                               const char *source, const char *name,
                               sc_colormap *out);

/* Colour and opacity at t (clamped to [0,1]), interpolated. */
static inline void sc_colormap_lookup(const sc_colormap *cm, float t,
                                      float rgba[4])
{
    float x, w;
    int i;
    if (!(t > 0.0f)) t = 0.0f;   /* also NaN */
    if (t > 1.0f) t = 1.0f;
    x = t * (float)(SC_COLORMAP_SIZE - 1);
    i = (int)x;
    if (i >= SC_COLORMAP_SIZE - 1) i = SC_COLORMAP_SIZE - 2;
    w = x - (float)i;
    for (int c = 0; c < 4; c++)
        rgba[c] = cm->rgba[i][c] + w * (cm->rgba[i + 1][c] - cm->rgba[i][c]);
}

#ifdef __cplusplus
}
#endif
#endif
