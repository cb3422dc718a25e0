/* Colour maps as control points (src/classify/colormap.c), shared with
 * the ParaView preset reader and writer (src/io/paraview.c): the built-in
 * presets' points and the sampling of points into an sc_colormap table. */
#ifndef SC_COLORMAP_POINTS_H
#define SC_COLORMAP_POINTS_H

#include <shearcast/colormap.h>

/* A built-in preset: x in [0,1] for both colour and opacity points. */
typedef struct sc_colormap_points {
    const char *name;
    int nc, na;                 /* colour points, opacity points (0: ramp) */
    const float (*rgb)[4];      /* x, r, g, b */
    const float (*op)[2];       /* x, opacity */
} sc_colormap_points;

/* The built-in preset called name, or NULL (also for a NULL name). */
const sc_colormap_points *sc_colormap_find_preset(const char *name);

/* SC_EINVAL "unknown colour map 'NAME' (expected one of: ...)". */
int sc_colormap_unknown(sc_context *ctx, const char *name);

/* Clears *out, names it and samples the table over the data range
 * [xmin,xmax].  Colour: nc >= 1 points, cx[k] and crgb[3k..3k+2].
 * Opacity: no points (na 0: a ramp 0..1 over the table) or na points
 * ax[k], aval[k], in the same data units as the colours; points beyond the
 * range are simply not reached, so they only shape the curve at the edges.
 * xmin == xmax gives the colour of the first point (and the opacity at
 * xmin) everywhere.  Both x arrays are non-decreasing. */
void sc_colormap_sample(sc_colormap *out, const char *name, double xmin,
                        double xmax, const double *cx, const double *crgb,
                        int nc, const double *ax, const double *aval, int na);

#endif
