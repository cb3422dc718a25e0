/* src/slice: the multiplanar reformat (sc_slice) — a plane of patient
 * space sampled through the inverse of the voxel-to-patient transform and
 * coloured by the pipeline's classifier, in the radiological layout. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/slice.h>
#include "core/internal.h"
#include "core/alloc.h"

static const char *const plane_names[SC_PLANE_COUNT] = {"axial", "coronal", "sagittal"};
/* the RAS axis of each plane's normal */
static const int plane_normal[SC_PLANE_COUNT] = {2, 1, 0};

const char *sc_plane_name(sc_plane p)
{
    return (unsigned)p < SC_PLANE_COUNT ? plane_names[p] : "?";
}

int sc_plane_parse(sc_context *ctx, const char *name, sc_plane *out)
{
    for (int p = 0; p < SC_PLANE_COUNT; p++)
        if (name && strcmp(name, plane_names[p]) == 0) {
            *out = (sc_plane)p;
            return SC_OK;
        }
    return sc_error(ctx, SC_EINVAL, "unknown plane '%s' (expected axial, coronal or "
                    "sagittal)", name ? name : "(null)");
}

void sc_slice_axes(sc_plane plane, int neurological, double col[3], double row[3])
{
    const double flip = neurological && plane != SC_PLANE_SAGITTAL ? -1.0 : 1.0;
    for (int a = 0; a < 3; a++)
        col[a] = row[a] = 0.0;
    switch (plane) {
    case SC_PLANE_CORONAL:
        col[0] = -flip;
        row[2] = -1.0;
        break;
    case SC_PLANE_SAGITTAL:
        col[1] = -1.0;
        row[2] = -1.0;
        break;
    default:   /* axial */
        col[0] = -flip;
        row[1] = -1.0;
        break;
    }
}

/* The bounding box in patient space of the voxels' edges (index -0.5 and
 * n-0.5 on each axis). */
static void patient_box(const sc_volume *vol, const double m[12], double lo[3],
                        double hi[3])
{
    for (int r = 0; r < 3; r++) {
        lo[r] = INFINITY;
        hi[r] = -INFINITY;
    }
    for (int c = 0; c < 8; c++) {
        double idx[3];
        for (int a = 0; a < 3; a++)
            idx[a] = c >> a & 1 ? (double)vol->dim[a] - 0.5 : -0.5;
        for (int r = 0; r < 3; r++) {
            double p = m[4 * r + 3];
            for (int a = 0; a < 3; a++)
                p += m[4 * r + a] * idx[a];
            lo[r] = p < lo[r] ? p : lo[r];
            hi[r] = p > hi[r] ? p : hi[r];
        }
    }
}

void sc_slice_range(const sc_volume *vol, sc_plane plane, double *lo, double *hi)
{
    double m[12], blo[3], bhi[3];
    sc_volume_patient(vol, m);
    patient_box(vol, m, blo, bhi);
    int n = plane_normal[(unsigned)plane < SC_PLANE_COUNT ? plane : 0];
    *lo = blo[n];
    *hi = bhi[n];
}

/* The inverse of the 3×3 part of m into inv (row-major); 0 when singular
 * (sc_volume_validate has refused such volumes). */
static int invert3(const double m[12], double inv[9])
{
    const double a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6],
                 g = m[8], h = m[9], k = m[10];
    const double det = a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g);
    if (!(fabs(det) > 1e-300))
        return 0;
    inv[0] = (e * k - f * h) / det;
    inv[1] = (c * h - b * k) / det;
    inv[2] = (b * f - c * e) / det;
    inv[3] = (f * g - d * k) / det;
    inv[4] = (a * k - c * g) / det;
    inv[5] = (c * d - a * f) / det;
    inv[6] = (d * h - e * g) / det;
    inv[7] = (b * g - a * h) / det;
    inv[8] = (a * e - b * d) / det;
    return 1;
}

/* The data value at continuous index x (nearest or trilinear); NaN outside
 * the voxels' edges. */
static float sample(const sc_volume *vol, const double x[3], int linear)
{
    int64_t i0[3], i1[3];
    double w[3];
    for (int a = 0; a < 3; a++) {
        const double n = (double)vol->dim[a];
        if (!(x[a] >= -0.5 && x[a] < n - 0.5))
            return NAN;
        if (!linear) {
            i0[a] = (int64_t)floor(x[a] + 0.5);
            if (i0[a] > vol->dim[a] - 1)
                i0[a] = vol->dim[a] - 1;
            continue;
        }
        double c = x[a] < 0.0 ? 0.0 : x[a] > n - 1.0 ? n - 1.0 : x[a];
        i0[a] = (int64_t)floor(c);
        i1[a] = i0[a] + 1 < vol->dim[a] ? i0[a] + 1 : i0[a];
        w[a] = c - (double)i0[a];
    }
    if (!linear)
        return (float)sc_volume_value(vol, i0[0], i0[1], i0[2]);
    double v = 0.0;
    for (int c = 0; c < 8; c++) {
        double wt = 1.0;
        int64_t id[3];
        for (int a = 0; a < 3; a++) {
            int hi = c >> a & 1;
            wt *= hi ? w[a] : 1.0 - w[a];
            id[a] = hi ? i1[a] : i0[a];
        }
        if (wt > 0.0)
            v += wt * sc_volume_value(vol, id[0], id[1], id[2]);
    }
    return (float)v;
}

/* The finest voxel spacing of transform m (mm): a slice's pixel. */
static double finest(const double m[12])
{
    double h = INFINITY;
    for (int a = 0; a < 3; a++) {
        double s = sqrt(m[a] * m[a] + m[4 + a] * m[4 + a] + m[8 + a] * m[8 + a]);
        h = s < h ? s : h;
    }
    return h;
}

/* The continuous index of patient point pt, nudged as a nearest slice
 * nudges its samples (1e-6 pixel towards +x, +y, +z). */
static void to_index(const double m[12], const double inv[9], double h, const double pt[3],
                     int nudge, double x[3])
{
    double q[3];
    for (int r = 0; r < 3; r++)
        q[r] = pt[r] + (nudge ? 1e-6 * h : 0.0) - m[4 * r + 3];
    for (int a = 0; a < 3; a++)
        x[a] = inv[3 * a] * q[0] + inv[3 * a + 1] * q[1] + inv[3 * a + 2] * q[2];
}

int sc_slice_probe(const sc_volume *vol, const double p[3], int64_t idx[3], double *value)
{
    double m[12], inv[9], x[3];
    int64_t i[3];
    if (!vol || !p)
        return 0;
    sc_volume_patient(vol, m);
    if (!invert3(m, inv))
        return 0;
    to_index(m, inv, finest(m), p, 1, x);
    for (int a = 0; a < 3; a++) {
        if (!(x[a] >= -0.5 && x[a] < (double)vol->dim[a] - 0.5))
            return 0;
        i[a] = (int64_t)floor(x[a] + 0.5);
        if (i[a] > vol->dim[a] - 1)
            i[a] = vol->dim[a] - 1;
    }
    for (int a = 0; a < 3; a++)
        idx[a] = i[a];
    *value = sc_volume_value(vol, i[0], i[1], i[2]);
    return 1;
}

/* Colours one row of values through the classifier, black where NaN. */
static void colour_row(sc_handler *cls, int n, const float *value, float *t, float *rgba,
                       float *px)
{
    cls->cls->classify(cls, n, value, t, NULL);
    if (cls->cls->transfer)
        cls->cls->transfer(cls, n, t, rgba);
    for (int m = 0; m < n; m++) {
        float *o = px + 3 * m;
        if (isnan(value[m]))
            o[0] = o[1] = o[2] = 0.0f;
        else if (cls->cls->transfer)
            memcpy(o, rgba + 4 * m, 3 * sizeof(float));
        else
            o[0] = o[1] = o[2] = t[m];
    }
}

int sc_slice_geometry_get(sc_context *ctx, const sc_volume *vol,
                          const sc_slice_options *opts, sc_slice_geometry *g)
{
    double m[12], inv[9], lo[3], hi[3], col[3], row[3], h;
    memset(g, 0, sizeof *g);
    if ((unsigned)opts->plane >= SC_PLANE_COUNT)
        return sc_error(ctx, SC_EINVAL, "slice: plane %d outside 0..2", (int)opts->plane);
    sc_volume_patient(vol, m);
    if (!invert3(m, inv))
        return sc_error(ctx, SC_EFORMAT, "slice: the voxel-to-patient transform is "
                        "not invertible");
    patient_box(vol, m, lo, hi);
    h = finest(m);
    const int na = plane_normal[opts->plane];
    double pos = isnan(opts->position) ? 0.5 * (lo[na] + hi[na]) : opts->position;
    const double eps = 1e-9 * (hi[na] - lo[na]);
    if (!(pos >= lo[na] - eps && pos <= hi[na] + eps))
        return sc_error(ctx, SC_EINVAL, "slice: position %g mm is outside the volume: "
                        "%s positions (the %c coordinate, mm) run from %g to %g",
                        pos, plane_names[opts->plane], "xyz"[na], lo[na], hi[na]);
    sc_slice_axes(opts->plane, opts->neurological, col, row);
    int ca = 0, ra = 0;
    for (int a = 0; a < 3; a++) {
        ca = col[a] != 0.0 ? a : ca;
        ra = row[a] != 0.0 ? a : ra;
    }
    /* one pixel per finest spacing, the last one reaching the box's edge
     * (a thousandth of a pixel over is the float32 of a NIfTI header: 25
     * voxels of 1.2 mm are 30.0000012 mm there, 30 in DICOM or NRRD) */
    const double wmm = hi[ca] - lo[ca], hmm = hi[ra] - lo[ra];
    const double fw = ceil(wmm / h - 1e-3), fh = ceil(hmm / h - 1e-3);
    if (!(fw <= SC_MAX_IMAGE && fh <= SC_MAX_IMAGE))
        return sc_error(ctx, SC_ELIMIT, "slice: %.0fx%.0f pixels (%g mm by %g mm at "
                        "%g mm a pixel), expected at most %d a side", fw, fh, wmm, hmm,
                        h, SC_MAX_IMAGE);
    g->width = fw < 1 ? 1 : (int)fw;
    g->height = fh < 1 ? 1 : (int)fh;
    g->position = pos;
    g->range[0] = lo[na];
    g->range[1] = hi[na];
    g->pixel_mm = h;
    for (int a = 0; a < 3; a++) {
        g->box_lo[a] = lo[a];
        g->box_hi[a] = hi[a];
        g->col[a] = col[a] * h;
        g->row[a] = row[a] * h;
    }
    g->origin[na] = pos;
    g->origin[ca] = col[ca] > 0 ? lo[ca] + 0.5 * h : hi[ca] - 0.5 * h;
    g->origin[ra] = row[ra] > 0 ? lo[ra] + 0.5 * h : hi[ra] - 0.5 * h;
    return SC_OK;
}

int sc_slice_image(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
             const sc_slice_options *opts, sc_image **out)
{
    double m[12], inv[9], col[3], row[3];
    sc_slice_geometry g;
    sc_handler *cls = sc_pipeline_active(p, SC_CLASSIFY);
    *out = NULL;
    if (!cls)
        return sc_error(ctx, SC_EINVAL, "slice: no classifier");
    int rc = sc_slice_geometry_get(ctx, vol, opts, &g);
    if (rc)
        return rc;
    sc_volume_patient(vol, m);
    invert3(m, inv);
    sc_slice_axes(opts->plane, opts->neurological, col, row);
    const int na = plane_normal[opts->plane];
    int ca = 0, ra = 0;
    for (int a = 0; a < 3; a++) {
        ca = col[a] != 0.0 ? a : ca;
        ra = row[a] != 0.0 ? a : ra;
    }
    const double *lo = g.box_lo, *hi = g.box_hi, h = g.pixel_mm, pos = g.position;
    const int w = g.width, ht = g.height;
    sc_frame fr;
    memset(&fr, 0, sizeof fr);
    fr.vol = vol;
    fr.delta = h;
    if (cls->cls->begin_frame && cls->cls->begin_frame(cls, ctx, &fr))
        return ctx->code;
    float *buf = sc_malloc(sizeof(float) * 6 * (size_t)w);
    rc = buf ? sc_image_create(ctx, w, ht, out)
                 : sc_error(ctx, SC_ENOMEM, "slice: out of memory");
    if (rc) {
        free(buf);
        return rc;
    }
    float *value = buf, *t = buf + w, *rgba = buf + 2 * w;
    for (int j = 0; j < ht; j++) {
        for (int i = 0; i < w; i++) {
            double pt[3], x[3];
            pt[na] = pos;
            pt[ca] = col[ca] > 0 ? lo[ca] + (i + 0.5) * h : hi[ca] - (i + 0.5) * h;
            pt[ra] = row[ra] > 0 ? lo[ra] + (j + 0.5) * h : hi[ra] - (j + 0.5) * h;
            /* nearest: a point halfway between two voxels (the centre of an
             * even axis) takes the one towards +x, +y, +z in patient space,
             * whichever way the file stores the axis */
            to_index(m, inv, h, pt, !opts->linear, x);
            value[i] = sample(vol, x, opts->linear);
        }
        colour_row(cls, w, value, t, rgba, (*out)->px + 3 * (size_t)j * w);
    }
    free(buf);
    return SC_OK;
}
