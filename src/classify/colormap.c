/* Colour maps with opacity curves: the built-in presets as control points
 * and the sampling of control points (theirs, or a ParaView preset file's
 * read by src/io/paraview.c) into the SC_COLORMAP_SIZE table of
 * colormap.h.  No JSON and no files here.
 *
 * Control points are (x, value) with x non-decreasing.  Between points the
 * value is interpolated linearly; two points at the same x make a step
 * (the right-hand value holds at the step itself); outside the points the
 * end values continue.  Colours are interpolated in RGB: ParaView's
 * Lab/Diverging interpolation would bend the ramps between control points,
 * which matters little for presets with a handful of points per unit and
 * keeps the table exactly what the points say.
 */
#include "classify/colormap_points.h"

#include <stdio.h>
#include <string.h>

/* ---- piecewise-linear sampling ---------------------------------------- */

/* Value at x of the piecewise-linear function through n points (xs[k],
 * vals[k*stride + c]).  n >= 1, xs non-decreasing. */
static double pl_eval(const double *xs, const double *vals, int stride, int c,
                      int n, double x)
{
    int lo = 0, hi = n - 1;
    if (x < xs[0])
        return vals[c];
    if (x >= xs[n - 1])
        return vals[(n - 1) * stride + c];
    /* Largest k with xs[k] <= x: then xs[k] <= x < xs[k+1], so the segment
     * has positive length even where points repeat. */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (xs[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    {
        double w = (x - xs[lo]) / (xs[lo + 1] - xs[lo]);
        double a = vals[lo * stride + c], b = vals[(lo + 1) * stride + c];
        return a + w * (b - a);
    }
}

static float clamp01(double v)
{
    return v < 0.0 ? 0.0f : v > 1.0 ? 1.0f : (float)v;
}

void sc_colormap_sample(sc_colormap *out, const char *name, double xmin,
                        double xmax, const double *cx, const double *crgb,
                        int nc, const double *ax, const double *aval, int na)
{
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    for (int e = 0; e < SC_COLORMAP_SIZE; e++) {
        double t = (double)e / (double)(SC_COLORMAP_SIZE - 1);
        /* The last entry is exactly xmax, not xmin + 1.0*(xmax-xmin)
         * rounded. */
        double x = e == SC_COLORMAP_SIZE - 1 ? xmax
                                             : xmin + t * (xmax - xmin);
        for (int c = 0; c < 3; c++)
            out->rgba[e][c] = xmin == xmax
                                  ? clamp01(crgb[c])
                                  : clamp01(pl_eval(cx, crgb, 3, c, nc, x));
        out->rgba[e][3] = na > 0 ? clamp01(pl_eval(ax, aval, 1, 0, na, x))
                                 : (float)t;
    }
}

/* ---- built-in presets ------------------------------------------------- */

typedef sc_colormap_points preset;

#define H(v) ((float)(v) / 255.0f)

static const float grey_rgb[][4] = {{0, 0, 0, 0}, {1, 1, 1, 1}};

/* matplotlib "hot": red saturates at 3/8, green at 3/4, then blue. */
static const float hot_rgb[][4] = {
    {0, 0, 0, 0}, {0.365079f, 1, 0, 0}, {0.746032f, 1, 1, 0}, {1, 1, 1, 1}};

/* matplotlib "viridis" sampled at t = k/15 (its 8-bit sRGB values). */
static const float viridis_rgb[][4] = {
    {0.0f / 15, H(0x44), H(0x01), H(0x54)},
    {1.0f / 15, H(0x48), H(0x1A), H(0x6C)},
    {2.0f / 15, H(0x47), H(0x2F), H(0x7D)},
    {3.0f / 15, H(0x41), H(0x44), H(0x87)},
    {4.0f / 15, H(0x39), H(0x56), H(0x8C)},
    {5.0f / 15, H(0x31), H(0x68), H(0x8E)},
    {6.0f / 15, H(0x2A), H(0x78), H(0x8E)},
    {7.0f / 15, H(0x23), H(0x88), H(0x8E)},
    {8.0f / 15, H(0x1F), H(0x98), H(0x8B)},
    {9.0f / 15, H(0x22), H(0xA8), H(0x84)},
    {10.0f / 15, H(0x35), H(0xB7), H(0x79)},
    {11.0f / 15, H(0x54), H(0xC5), H(0x68)},
    {12.0f / 15, H(0x7A), H(0xD1), H(0x51)},
    {13.0f / 15, H(0xA5), H(0xDB), H(0x36)},
    {14.0f / 15, H(0xD2), H(0xE2), H(0x1B)},
    {15.0f / 15, H(0xFD), H(0xE7), H(0x25)},
};

/* matplotlib "bone": piecewise linear with breaks at 0.365 and 0.746. */
static const float bone_rgb[][4] = {
    {0, 0, 0, 0},
    {0.365079f, 0.319444f, 0.319444f, 0.444444f},
    {0.746032f, 0.652778f, 0.777778f, 0.777778f},
    {1, 1, 1, 1}};

/* Moreland's smooth cool-warm diverging map at eighths of the range; dense
 * enough that RGB interpolation stays close to his Msh interpolation. */
static const float coolwarm_rgb[][4] = {
    {0.000f, H(59), H(76), H(192)},   {0.125f, H(98), H(130), H(234)},
    {0.250f, H(141), H(176), H(254)}, {0.375f, H(184), H(208), H(249)},
    {0.500f, H(221), H(221), H(221)}, {0.625f, H(245), H(196), H(173)},
    {0.750f, H(244), H(154), H(123)}, {0.875f, H(222), H(96), H(77)},
    {1.000f, H(180), H(4), H(38)}};
/* A diverging map says "far from the middle matters": the neutral middle
 * is transparent, both ends opaque. */
static const float coolwarm_op[][2] = {{0, 1}, {0.5f, 0}, {1, 1}};

/* CT presets.  Each is meant for a fixed window in Hounsfield units,
 * t = (HU - lo) / (hi - lo); the x positions below are those HU values
 * converted with the stated window. */

/* ct-bone: window [-1000, 2000] HU.  Air and fat transparent, soft tissue
 * (0..100 HU, t 0.33..0.37) a faint red haze, cancellous bone from ~300 HU
 * (t 0.433) ivory, cortical bone (>= 1000 HU, t 0.667) nearly opaque. */
static const float ctbone_rgb[][4] = {{0.0f, 0, 0, 0},
                                      {0.380f, 0.55f, 0.25f, 0.15f},
                                      {0.433f, 0.90f, 0.82f, 0.68f},
                                      {0.667f, 1.00f, 1.00f, 0.90f},
                                      {1.0f, 1, 1, 1}};
static const float ctbone_op[][2] = {
    {0.0f, 0}, {0.380f, 0}, {0.433f, 0.35f}, {0.667f, 0.8f}, {1.0f, 1}};

/* ct-soft-tissue: window [-160, 240] HU (level 40, width 400).  Fat
 * (-100 HU, t 0.15) a transparent yellow, water/fluid (0 HU, t 0.4) faint,
 * parenchyma and muscle (40..80 HU, t 0.5..0.6) red, contrast and bone
 * (>= 200 HU, t 0.9) bright. */
static const float ctsoft_rgb[][4] = {{0.00f, 0, 0, 0},
                                      {0.15f, 0.55f, 0.45f, 0.20f},
                                      {0.35f, 0.60f, 0.30f, 0.20f},
                                      {0.50f, 0.80f, 0.35f, 0.30f},
                                      {0.70f, 0.95f, 0.60f, 0.50f},
                                      {1.00f, 1.00f, 0.95f, 0.90f}};
static const float ctsoft_op[][2] = {
    {0.00f, 0}, {0.15f, 0}, {0.35f, 0.05f}, {0.50f, 0.25f}, {0.70f, 0.5f},
    {1.00f, 0.9f}};

/* ct-muscle: window [-200, 400] HU (level 100, width 600).  Fat (-50 HU,
 * t 0.25) transparent, muscle (40 HU, t 0.4) deep red, enhancing tissue
 * (100 HU, t 0.5) orange, bone (>= 250 HU, t 0.75) off-white. */
static const float ctmuscle_rgb[][4] = {{0.00f, 0, 0, 0},
                                        {0.25f, 0.50f, 0.20f, 0.15f},
                                        {0.40f, 0.75f, 0.25f, 0.20f},
                                        {0.50f, 0.90f, 0.40f, 0.30f},
                                        {0.75f, 0.95f, 0.85f, 0.75f},
                                        {1.00f, 1, 1, 1}};
static const float ctmuscle_op[][2] = {
    {0.00f, 0}, {0.25f, 0}, {0.40f, 0.4f}, {0.50f, 0.6f}, {0.75f, 0.8f},
    {1.00f, 1}};

/* MR intensities have no absolute scale: the MR presets are meant for a
 * window over the volume's own range (the classifier's auto window). */

/* mr-default: the darkest tenth (background noise) transparent, then a
 * slightly warm grey whose opacity grows with intensity. */
static const float mrdef_rgb[][4] = {{0.0f, 0, 0, 0},
                                     {0.1f, 0.10f, 0.10f, 0.10f},
                                     {0.4f, 0.55f, 0.50f, 0.45f},
                                     {0.7f, 0.85f, 0.80f, 0.75f},
                                     {1.0f, 1, 1, 1}};
static const float mrdef_op[][2] = {
    {0.0f, 0}, {0.1f, 0}, {0.4f, 0.3f}, {0.7f, 0.6f}, {1.0f, 0.8f}};

/* mr-angio: time-of-flight angiograms have bright vessels on a grey
 * background, so everything below ~35 % is hidden and the vessels go red
 * to yellow to white with a steep opacity. */
static const float mrangio_rgb[][4] = {{0.00f, 0, 0, 0},
                                       {0.35f, 0.30f, 0.00f, 0.00f},
                                       {0.55f, 0.85f, 0.15f, 0.05f},
                                       {0.80f, 1.00f, 0.70f, 0.30f},
                                       {1.00f, 1.00f, 1.00f, 0.90f}};
static const float mrangio_op[][2] = {
    {0.00f, 0}, {0.35f, 0}, {0.55f, 0.3f}, {0.80f, 0.8f}, {1.00f, 1}};

#define N(a) ((int)(sizeof(a) / sizeof((a)[0])))
#define RAMP(nm, rgb) {nm, N(rgb), 0, rgb, NULL}
#define CURVE(nm, rgb, op) {nm, N(rgb), N(op), rgb, op}

static const preset presets[] = {
    RAMP("grey", grey_rgb),
    RAMP("hot", hot_rgb),
    RAMP("viridis", viridis_rgb),
    RAMP("bone", bone_rgb),
    CURVE("cool-warm", coolwarm_rgb, coolwarm_op),
    CURVE("ct-bone", ctbone_rgb, ctbone_op),
    CURVE("ct-soft-tissue", ctsoft_rgb, ctsoft_op),
    CURVE("ct-muscle", ctmuscle_rgb, ctmuscle_op),
    CURVE("mr-default", mrdef_rgb, mrdef_op),
    CURVE("mr-angio", mrangio_rgb, mrangio_op),
};
#define PRESET_COUNT N(presets)

static const char *const preset_names[] = {
    "grey", "hot", "viridis", "bone", "cool-warm", "ct-bone",
    "ct-soft-tissue", "ct-muscle", "mr-default", "mr-angio", NULL};

const char *const *sc_colormap_presets(void)
{
    return preset_names;
}

/* The longest preset has 16 colour points; sized with room to spare. */
#define PRESET_MAX_POINTS 32

const sc_colormap_points *sc_colormap_find_preset(const char *name)
{
    for (int i = 0; name && i < PRESET_COUNT; i++)
        if (strcmp(name, presets[i].name) == 0)
            return &presets[i];
    return NULL;
}

int sc_colormap_unknown(sc_context *ctx, const char *name)
{
    char list[512];
    size_t len = 0;
    list[0] = '\0';
    for (int i = 0; i < PRESET_COUNT; i++)
        len += (size_t)snprintf(list + len, sizeof list - len, "%s%s",
                                i ? ", " : "", presets[i].name);
    return sc_error(ctx, SC_EINVAL,
                    "unknown colour map '%s' (expected one of: %s)",
                    name ? name : "(null)", list);
}

int sc_colormap_preset(sc_context *ctx, const char *name, sc_colormap *out)
{
    const preset *p = sc_colormap_find_preset(name);
    double cx[PRESET_MAX_POINTS], crgb[3 * PRESET_MAX_POINTS];
    double ax[PRESET_MAX_POINTS], aval[PRESET_MAX_POINTS];

    if (!p)
        return sc_colormap_unknown(ctx, name);
    for (int k = 0; k < p->nc; k++) {
        cx[k] = p->rgb[k][0];
        for (int c = 0; c < 3; c++)
            crgb[3 * k + c] = p->rgb[k][1 + c];
    }
    for (int k = 0; k < p->na; k++) {
        ax[k] = p->op[k][0];
        aval[k] = p->op[k][1];
    }
    sc_colormap_sample(out, p->name, 0.0, 1.0, cx, crgb, p->nc, ax, aval,
                       p->na);
    return SC_OK;
}
