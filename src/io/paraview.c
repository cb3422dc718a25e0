/* ParaView colour-map preset JSON: reading a preset file or text into an
 * sc_colormap (its points checked, then sampled by src/classify/colormap.c)
 * and writing a built-in preset in the same form (the server's preset list).
 *
 * Colours are interpolated in RGB whatever the file's "ColorSpace" says
 * (see src/classify/colormap.c for why).
 */
#include "classify/colormap_points.h"
#include "core/alloc.h"

#include <jansson.h>

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- writing a built-in preset ------------------------------------------ */

int sc_colormap_preset_paraview(sc_context *ctx, const char *name, char **out)
{
    const sc_colormap_points *p = sc_colormap_find_preset(name);
    json_t *o, *rgb, *op;
    *out = NULL;
    if (!p)
        return sc_colormap_unknown(ctx, name);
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

/* ---- reading a preset file ---------------------------------------------- */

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

/* Checks the n points of 4 numbers in v (the field key): x never
 * decreases and components 1..last lie in [0,1] (`what` names them). */
static int check_points(sc_context *ctx, const entry_ctx *ec, const char *key,
                        const double *v, size_t n, int last, const char *what)
{
    for (size_t k = 0; k < n; k++) {
        if (k > 0 && v[4 * k] < v[4 * (k - 1)])
            return entry_error(ctx, ec, SC_EFORMAT,
                               "%s x values decrease: point %zu has x %g "
                               "after %g", key, k, v[4 * k], v[4 * (k - 1)]);
        for (int c = 1; c <= last; c++)
            if (v[4 * k + c] < 0.0 || v[4 * k + c] > 1.0)
                return entry_error(ctx, ec, SC_EFORMAT,
                                   "%s[%zu] = %g is outside [0,1] (%s of "
                                   "point %zu)", key, 4 * k + c, v[4 * k + c],
                                   what, k);
    }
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
    char label[sizeof out->name];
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
    rc = check_points(ctx, ec, "RGBPoints", rgb, nc, 3, "a colour component");
    if (rc)
        goto done;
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
    rc = check_points(ctx, ec, "Points", pts, na, 1, "the opacity");
    if (rc)
        goto done;

    /* Split into the x / value arrays sc_colormap_sample takes. */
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
    if (ec->name)
        snprintf(label, sizeof label, "%s", ec->name);
    else
        snprintf(label, sizeof label, "entry %zu", ec->index);
    sc_colormap_sample(out, label, xmin, xmax, cx, crgb, (int)nc, ax, aval,
                       (int)na);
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
