/* Colour maps with opacity curves: built-in presets and ParaView preset
 * JSON files, both reduced to piecewise-linear control points and sampled
 * into the SC_COLORMAP_SIZE table of colormap.h.
 *
 * Control points are (x, value) with x non-decreasing.  Between points the
 * value is interpolated linearly; two points at the same x make a step
 * (the right-hand value holds at the step itself); outside the points the
 * end values continue.  Colours are interpolated in RGB, whatever the
 * file's "ColorSpace" says: ParaView's Lab/Diverging interpolation would
 * bend the ramps between control points, which matters little for presets
 * with a handful of points per unit and keeps the table exactly what the
 * points say.
 */
#include <shearcast/colormap.h>
#include "core/alloc.h"

#include <jansson.h>

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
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

/* Samples the table over the data range [xmin,xmax].
 * Colour: nc points, cx[k] and crgb[3k..3k+2].  Opacity: no points (a
 * ramp 0..1 over the table) or na points ax[k], aval[k], in the same data
 * units as the colours; points beyond the range are simply not reached, so
 * they only shape the curve at the edges.  xmin == xmax gives the colour of
 * the first point (and the opacity at xmin) everywhere. */
static void sample_table(sc_colormap *out, double xmin, double xmax,
                         const double *cx, const double *crgb, int nc,
                         const double *ax, const double *aval, int na)
{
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

typedef struct preset {
    const char *name;
    int nc, na;                 /* colour points, opacity points (0: ramp) */
    const float (*rgb)[4];      /* x, r, g, b with x in [0,1] */
    const float (*op)[2];       /* x, opacity */
} preset;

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

int sc_colormap_preset(sc_context *ctx, const char *name, sc_colormap *out)
{
    const preset *p = NULL;
    double cx[PRESET_MAX_POINTS], crgb[3 * PRESET_MAX_POINTS];
    double ax[PRESET_MAX_POINTS], aval[PRESET_MAX_POINTS];

    for (int i = 0; name && i < PRESET_COUNT; i++)
        if (strcmp(name, presets[i].name) == 0)
            p = &presets[i];
    if (!p) {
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
    for (int k = 0; k < p->nc; k++) {
        cx[k] = p->rgb[k][0];
        for (int c = 0; c < 3; c++)
            crgb[3 * k + c] = p->rgb[k][1 + c];
    }
    for (int k = 0; k < p->na; k++) {
        ax[k] = p->op[k][0];
        aval[k] = p->op[k][1];
    }
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", p->name);
    sample_table(out, 0.0, 1.0, cx, crgb, p->nc, ax, aval, p->na);
    return SC_OK;
}

int sc_colormap_preset_paraview(sc_context *ctx, const char *name, char **out)
{
    const preset *p = NULL;
    json_t *o, *rgb, *op;
    *out = NULL;
    for (int i = 0; name && i < PRESET_COUNT; i++)
        if (strcmp(name, presets[i].name) == 0)
            p = &presets[i];
    if (!p) {
        sc_colormap dummy;
        return sc_colormap_preset(ctx, name, &dummy);   /* its message */
    }
    rgb = json_array();
    op = json_array();
    for (int k = 0; k < p->nc; k++)
        for (int c = 0; c < 4; c++)
            json_array_append_new(rgb, json_real(p->rgb[k][c]));
    for (int k = 0; k < (p->na ? p->na : 2); k++) {
        /* x, opacity, midpoint 0.5, sharpness 0: linear between points */
        json_array_append_new(op, json_real(p->na ? p->op[k][0] : (double)k));
        json_array_append_new(op, json_real(p->na ? p->op[k][1] : (double)k));
        json_array_append_new(op, json_real(0.5));
        json_array_append_new(op, json_real(0.0));
    }
    o = json_pack("{s:s, s:s, s:o, s:o}", "Name", p->name, "ColorSpace", "RGB",
                  "RGBPoints", rgb, "Points", op);
    *out = o ? json_dumps(o, JSON_COMPACT | JSON_PRESERVE_ORDER) : NULL;
    json_decref(o);
    if (!*out)
        return sc_error(ctx, SC_ENOMEM, "colour map %s: out of memory", name);
    return SC_OK;
}

/* ---- ParaView preset JSON --------------------------------------------- */

/* Message context "SOURCE: entry I ("NAME")" for errors about one entry. */
typedef struct entry_ctx {
    const char *source;
    size_t index;
    const char *name;      /* NULL when the entry has no string "Name" */
} entry_ctx;

#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static int entry_error(sc_context *ctx, const entry_ctx *ec, int code,
                       const char *fmt, ...)
{
    char what[SC_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (ec->name)
        return sc_error(ctx, code, "%s: entry %zu (\"%s\"): %s", ec->source,
                        ec->index, ec->name, what);
    return sc_error(ctx, code, "%s: entry %zu: %s", ec->source, ec->index,
                    what);
}

/* Reads the numeric array field `key` of obj: *n numbers into a malloc'ed
 * *vals, checked to be finite and a multiple of 4 long.  Absent: SC_OK
 * with *vals NULL and *n 0. */
static int get_numbers(sc_context *ctx, const entry_ctx *ec, json_t *obj,
                       const char *key, double **vals, size_t *n)
{
    json_t *arr = json_object_get(obj, key);
    size_t len;
    double *v;

    *vals = NULL;
    *n = 0;
    if (!arr)
        return SC_OK;
    if (!json_is_array(arr))
        return entry_error(ctx, ec, SC_EFORMAT, "%s is not an array", key);
    len = json_array_size(arr);
    if (len % 4 != 0)
        return entry_error(ctx, ec, SC_EFORMAT,
                           "%s has %zu numbers, expected a multiple of 4",
                           key, len);
    v = sc_malloc((len ? len : 1) * sizeof *v);
    if (!v)
        return entry_error(ctx, ec, SC_ENOMEM, "out of memory for %s", key);
    for (size_t i = 0; i < len; i++) {
        json_t *x = json_array_get(arr, i);
        if (!json_is_number(x)) {
            free(v);
            return entry_error(ctx, ec, SC_EFORMAT,
                               "%s[%zu] is not a number", key, i);
        }
        v[i] = json_number_value(x);
        if (!isfinite(v[i])) {
            free(v);
            return entry_error(ctx, ec, SC_EFORMAT,
                               "%s[%zu] is not a finite number", key, i);
        }
    }
    *vals = v;
    *n = len;
    return SC_OK;
}

/* Checks one entry's points and samples it into out. */
static int build_entry(sc_context *ctx, const entry_ctx *ec, json_t *obj,
                       sc_colormap *out)
{
    double *rgb = NULL, *pts = NULL, *cx = NULL, *crgb = NULL, *ax = NULL,
           *aval = NULL;
    size_t nrgb, npts, nc, na;
    double xmin, xmax;
    json_t *cs;
    int rc;

    /* ParaView names Lab, Diverging, HSV...; any string is accepted since
     * the table is interpolated in RGB regardless (see the top comment). */
    cs = json_object_get(obj, "ColorSpace");
    if (cs && !json_is_string(cs))
        return entry_error(ctx, ec, SC_EFORMAT, "ColorSpace is not a string");

    rc = get_numbers(ctx, ec, obj, "RGBPoints", &rgb, &nrgb);
    if (rc)
        return rc;
    if (!rgb) {
        rc = entry_error(ctx, ec, SC_EFORMAT,
                         json_object_get(obj, "IndexedColors")
                             ? "missing RGBPoints (indexed colour maps are "
                               "not supported)"
                             : "missing RGBPoints");
        goto done;
    }
    nc = nrgb / 4;
    if (nc < 2) {
        rc = entry_error(ctx, ec, SC_EFORMAT,
                         "RGBPoints has %zu point%s, expected at least 2", nc,
                         nc == 1 ? "" : "s");
        goto done;
    }
    for (size_t k = 0; k < nc; k++) {
        if (k > 0 && rgb[4 * k] < rgb[4 * (k - 1)]) {
            rc = entry_error(ctx, ec, SC_EFORMAT,
                             "RGBPoints x values decrease: point %zu has x "
                             "%g after %g", k, rgb[4 * k], rgb[4 * (k - 1)]);
            goto done;
        }
        for (int c = 1; c < 4; c++)
            if (rgb[4 * k + c] < 0.0 || rgb[4 * k + c] > 1.0) {
                rc = entry_error(ctx, ec, SC_EFORMAT,
                                 "RGBPoints[%zu] = %g is outside [0,1] (a "
                                 "colour component of point %zu)",
                                 4 * k + c, rgb[4 * k + c], k);
                goto done;
            }
    }
    rc = get_numbers(ctx, ec, obj, "Points", &pts, &npts);
    if (rc)
        goto done;
    na = npts / 4;
    if (pts && na < 1) {
        rc = entry_error(ctx, ec, SC_EFORMAT,
                         "Points is empty, expected at least 1 point");
        goto done;
    }
    /* Points are (x, opacity, midpoint, sharpness).  Only x and opacity
     * are used, interpolated linearly: that is exactly ParaView's curve for
     * the default midpoint 0.5 and sharpness 0, which nearly every preset
     * file uses; other values are accepted and approximated linearly. */
    for (size_t k = 0; k < na; k++) {
        if (k > 0 && pts[4 * k] < pts[4 * (k - 1)]) {
            rc = entry_error(ctx, ec, SC_EFORMAT,
                             "Points x values decrease: point %zu has x %g "
                             "after %g", k, pts[4 * k], pts[4 * (k - 1)]);
            goto done;
        }
        if (pts[4 * k + 1] < 0.0 || pts[4 * k + 1] > 1.0) {
            rc = entry_error(ctx, ec, SC_EFORMAT,
                             "Points[%zu] = %g is outside [0,1] (the opacity "
                             "of point %zu)", 4 * k + 1, pts[4 * k + 1], k);
            goto done;
        }
    }

    /* Split into the x / value arrays sample_table takes. */
    cx = sc_malloc(nc * sizeof *cx);
    crgb = sc_malloc(3 * nc * sizeof *crgb);
    ax = sc_malloc((na ? na : 1) * sizeof *ax);
    aval = sc_malloc((na ? na : 1) * sizeof *aval);
    if (!cx || !crgb || !ax || !aval) {
        rc = entry_error(ctx, ec, SC_ENOMEM, "out of memory for the points");
        goto done;
    }
    for (size_t k = 0; k < nc; k++) {
        cx[k] = rgb[4 * k];
        for (int c = 0; c < 3; c++)
            crgb[3 * k + c] = rgb[4 * k + 1 + c];
    }
    for (size_t k = 0; k < na; k++) {
        ax[k] = pts[4 * k];
        aval[k] = pts[4 * k + 1];
    }
    xmin = cx[0];
    xmax = cx[nc - 1];
    /* Point counts come from a file; int is what pl_eval indexes with. */
    if (nc > (size_t)1 << 24 || na > (size_t)1 << 24) {
        rc = entry_error(ctx, ec, SC_ELIMIT, "too many points");
        goto done;
    }
    memset(out, 0, sizeof *out);
    if (ec->name)
        snprintf(out->name, sizeof out->name, "%s", ec->name);
    else
        snprintf(out->name, sizeof out->name, "entry %zu", ec->index);
    sample_table(out, xmin, xmax, cx, crgb, (int)nc, ax, aval, (int)na);
    rc = SC_OK;
done:
    free(rgb);
    free(pts);
    free(cx);
    free(crgb);
    free(ax);
    free(aval);
    return rc;
}

static const char *entry_name(json_t *obj)
{
    json_t *n = json_is_object(obj) ? json_object_get(obj, "Name") : NULL;
    return json_is_string(n) ? json_string_value(n) : NULL;
}

static int parse_buffer(sc_context *ctx, const char *buf, size_t len,
                        const char *source, const char *name,
                        sc_colormap *out)
{
    json_error_t jerr;
    json_t *root, *obj = NULL;
    size_t count, index = 0;
    entry_ctx ec;
    int rc;

    if (!source)
        source = "(colour map)";
    root = json_loadb(buf, len, 0, &jerr);
    if (!root)
        return sc_error(ctx, SC_EFORMAT,
                        "%s: line %d, column %d: invalid JSON: %s", source,
                        jerr.line, jerr.column, jerr.text);
    if (json_is_object(root)) {
        count = 1;
    } else if (json_is_array(root)) {
        count = json_array_size(root);
    } else {
        json_decref(root);
        return sc_error(ctx, SC_EFORMAT,
                        "%s: expected an array of colour map presets or one "
                        "preset object", source);
    }
    if (count == 0) {
        json_decref(root);
        return sc_error(ctx, SC_EFORMAT, "%s: no colour map presets in the "
                        "file", source);
    }
    /* Only the selected entry is validated: a file with hundreds of presets
     * (ParaView's own) stays usable when one unrelated entry is odd. */
    for (size_t i = 0; i < count; i++) {
        json_t *e = json_is_object(root) ? root : json_array_get(root, i);
        const char *en = entry_name(e);
        if (!name || (en && strcmp(en, name) == 0)) {
            obj = e;
            index = i;
            break;
        }
    }
    if (!obj) {
        char list[600];
        size_t used = 0;
        int listed = 0;
        list[0] = '\0';
        for (size_t i = 0; i < count; i++) {
            json_t *e = json_is_object(root) ? root : json_array_get(root, i);
            const char *en = entry_name(e);
            int w;
            if (!en)
                continue;
            w = snprintf(list + used, sizeof list - used, "%s\"%s\"",
                         listed ? ", " : "", en);
            if (w < 0 || (size_t)w >= sizeof list - used - 8) {
                /* Keep the message within SC_MSG_MAX for big files. */
                snprintf(list + used, sizeof list - used, ", ...");
                break;
            }
            used += (size_t)w;
            listed++;
        }
        rc = sc_error(ctx, SC_EINVAL,
                      "%s: no colour map named \"%s\" (the file has %s)",
                      source, name, listed ? list : "no named entries");
        json_decref(root);
        return rc;
    }
    ec.source = source;
    ec.index = index;
    ec.name = entry_name(obj);
    if (!json_is_object(obj))
        rc = sc_error(ctx, SC_EFORMAT, "%s: entry %zu is not an object",
                      source, index);
    else
        rc = build_entry(ctx, &ec, obj, out);
    json_decref(root);
    return rc;
}

int sc_colormap_parse_paraview(sc_context *ctx, const char *json,
                               const char *source, const char *name,
                               sc_colormap *out)
{
    if (!json)
        return sc_error(ctx, SC_EINVAL, "%s: no JSON text",
                        source ? source : "(colour map)");
    return parse_buffer(ctx, json, strlen(json), source, name, out);
}

/* Colour map files are a few hundred KiB at most (ParaView's complete
 * preset collection is ~1 MiB); anything this large is not one. */
#define MAX_JSON_BYTES ((size_t)64 << 20)

int sc_colormap_load_paraview(sc_context *ctx, const char *path,
                              const char *name, sc_colormap *out)
{
    FILE *fp = fopen(path, "rb");
    char *buf = NULL;
    size_t len = 0, cap = 0;
    int rc;

    if (!fp)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        strerror(errno));
    /* Read by chunks rather than trusting ftell: works for pipes too. */
    for (;;) {
        size_t got;
        if (len == cap) {
            size_t ncap = cap ? 2 * cap : 65536;
            char *nb;
            if (ncap > MAX_JSON_BYTES) {
                free(buf);
                fclose(fp);
                return sc_error(ctx, SC_ELIMIT,
                                "%s: larger than %zu MiB, not a colour map "
                                "file", path, MAX_JSON_BYTES >> 20);
            }
            nb = sc_realloc(buf, ncap);
            if (!nb) {
                free(buf);
                fclose(fp);
                return sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + len, 1, cap - len, fp);
        len += got;
        if (got == 0)
            break;
    }
    if (ferror(fp)) {
        int err = errno;
        free(buf);
        fclose(fp);
        return sc_error(ctx, SC_EIO, "%s: cannot read: %s", path,
                        strerror(err));
    }
    fclose(fp);
    rc = parse_buffer(ctx, buf, len, path, name, out);
    free(buf);
    return rc;
}
