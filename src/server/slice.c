/* The protocol's slice message (docs/protocol.md, `slice`): its shape,
 * checked in the service thread, and its answer, a PNG of sc_slice_image
 * made by a render worker; and the probe message, the voxel a nearest
 * slice shows at a point (a page's hover readout of values and labels). */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "server/internal.h"
#include "core/alloc.h"

void sc_srv_put_u32le(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16);
    p[3] = (unsigned char)(v >> 24);
}

/* The members of a slice message (docs/protocol.md, `slice`). */
static const char *const slice_members[] = {"type", "id", "plane", "position", "window",
                                            "resample", "neurological", "classify", NULL};

/* A slice message's shape (the position's range needs the volume: the
 * worker checks it).  0 ok, -1 after the error went out. */
int sc_srv_check_slice(session *s, json_t *msg, json_t *id)
{
    sc_context ctx = {0};
    sc_plane plane;
    const char *key;
    json_t *v;
    json_object_foreach(msg, key, v) {
        int known = 0;
        for (int i = 0; slice_members[i]; i++)
            known |= !strcmp(key, slice_members[i]);
        if (!known) {
            sc_srv_send_error(s, "bad_field", id, "slice: unknown member '%.64s' (valid: "
                              "plane, position, window, resample, neurological, classify)",
                              key);
            return -1;
        }
    }
    v = json_object_get(msg, "plane");
    if (!json_is_string(v) || sc_plane_parse(&ctx, json_string_value(v), &plane)) {
        sc_srv_send_error(s, "bad_field", id, "slice: 'plane' must be \"axial\", "
                          "\"coronal\" or \"sagittal\"");
        return -1;
    }
    v = json_object_get(msg, "position");
    if (v && !json_is_null(v) && !(json_is_number(v) && isfinite(json_number_value(v)))) {
        sc_srv_send_error(s, "bad_field", id, "slice: 'position' must be a finite "
                          "number (mm along the plane's normal) or null (the centre)");
        return -1;
    }
    v = json_object_get(msg, "window");
    if (v && !json_is_null(v)) {
        json_t *lo = json_array_get(v, 0), *hi = json_array_get(v, 1);
        if (!json_is_array(v) || json_array_size(v) != 2 || !json_is_number(lo) ||
            !json_is_number(hi) || !isfinite(json_number_value(lo)) ||
            !isfinite(json_number_value(hi)) ||
            json_number_value(lo) > json_number_value(hi)) {
            sc_srv_send_error(s, "bad_field", id, "slice: 'window' must be [lo, hi] "
                              "(finite numbers, lo <= hi) or null (the data range)");
            return -1;
        }
    }
    v = json_object_get(msg, "resample");
    if (v && !(json_is_string(v) && (!strcmp(json_string_value(v), "nearest") ||
                                     !strcmp(json_string_value(v), "linear")))) {
        sc_srv_send_error(s, "bad_field", id, "slice: 'resample' must be \"nearest\" "
                          "or \"linear\"");
        return -1;
    }
    v = json_object_get(msg, "neurological");
    if (v && !json_is_boolean(v)) {
        sc_srv_send_error(s, "bad_field", id, "slice: 'neurological' must be true or "
                          "false");
        return -1;
    }
    v = json_object_get(msg, "classify");
    if (v && !(json_is_string(v) && (!strcmp(json_string_value(v), "window") ||
                                     !strcmp(json_string_value(v), "labels")))) {
        sc_srv_send_error(s, "bad_field", id, "slice: 'classify' must be \"window\" "
                          "(grey, the slice's own window) or \"labels\" (the session's "
                          "label colours)");
        return -1;
    }
    return 0;
}

/* The slice's own pipeline: a grey window (lo, hi; NaN: the data range),
 * or for classify "labels" a copy of the session's with its labels
 * classifier active (its table, hidden labels and opacities). */
static int slice_pipeline(sc_context *ctx, session *s, int labels, double lo, double hi,
                          sc_pipeline **p)
{
    if (sc_pipeline_create(ctx, p))
        return ctx->code;
    if (labels ? sc_pipeline_copy(ctx, *p, s->pipe) ||
                     sc_pipeline_select(ctx, *p, SC_CLASSIFY, "labels") ||
                     sc_pipeline_commit(ctx, *p)
               : sc_pipeline_set_window(ctx, *p, lo, hi) || sc_pipeline_commit(ctx, *p))
        return ctx->code;
    return SC_OK;
}

/* A slice of the session's volume (docs/protocol.md, `slice`): a binary
 * SCF1 message, header type "slice", the PNG of sc_slice_image coloured by
 * a grey window of its own or the session's label colours (the session's
 * pipeline is not touched). */
void sc_srv_send_slice(session *s, json_t *msg, json_t *id)
{
    sc_context ctx = {0};
    const sc_volume *vol = sc_srv_whole_volume(s, id, "slice");
    sc_slice_options so = {0};
    sc_slice_geometry g;
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    uint8_t *png = NULL;
    size_t len = 0;
    json_t *pos = json_object_get(msg, "position"), *win = json_object_get(msg, "window");
    json_t *res = json_object_get(msg, "resample"), *hdr;
    json_t *cls = json_object_get(msg, "classify");
    const int labels = cls && !strcmp(json_string_value(cls), "labels");
    double lo = NAN, hi = NAN;
    char *htext = NULL;
    uint64_t t0 = sc_now_ns();

    if (!vol)
        return;
    sc_plane_parse(&ctx, json_string_value(json_object_get(msg, "plane")), &so.plane);
    so.position = pos && json_is_number(pos) ? json_number_value(pos) : NAN;
    so.linear = res && !strcmp(json_string_value(res), "linear");
    so.neurological = json_is_true(json_object_get(msg, "neurological"));
    if (win && json_is_array(win)) {
        lo = json_number_value(json_array_get(win, 0));
        hi = json_number_value(json_array_get(win, 1));
    }
    if (sc_slice_geometry_get(&ctx, vol, &so, &g)) {
        sc_srv_send_error(s, ctx.code == SC_ELIMIT ? "too_large" : "bad_field", id,
                          "%s", ctx.msg);
        return;
    }
    if (g.width > SC_SERVER_MAX_IMAGE || g.height > SC_SERVER_MAX_IMAGE) {
        sc_srv_send_error(s, "too_large", id, "slice: %dx%d pixels (%g mm a pixel), "
                          "over the server's limit of %d a side (hello's max_image)",
                          g.width, g.height, g.pixel_mm, SC_SERVER_MAX_IMAGE);
        return;
    }
    if (slice_pipeline(&ctx, s, labels, lo, hi, &p) ||
        sc_slice_image(&ctx, vol, p, &so, &img) || sc_png_encode(&ctx, img, &png, &len)) {
        sc_srv_send_error(s, ctx.code == SC_ENOMEM ? "internal" : "render", id,
                          "slice: %s", ctx.msg);
        goto out;
    }
    if (len > SC_SLICE_MAX_BYTES) {
        sc_srv_send_error(s, "too_large", id, "slice: its PNG is %zu bytes, over the "
                          "limit of %zu bytes for a slice", len, SC_SLICE_MAX_BYTES);
        goto out;
    }
    /* the window used: the data range for null */
    hdr = json_pack("{s:s, s:O?, s:s, s:s, s:f, s:[f,f], s:[f,f], s:s, s:b, s:s, "
                    "s:i, s:i, s:f, s:[f,f,f], s:[f,f,f], s:[f,f,f], s:s, s:f, s:I, s:s}",
                    "type", "slice", "id", id, "plane", sc_plane_name(so.plane),
                    "space", vol->has_patient ? "patient" : "voxel",
                    "position", g.position, "range", g.range[0], g.range[1],
                    "window", isnan(lo) ? vol->vmin : lo, isnan(hi) ? vol->vmax : hi,
                    "resample", so.linear ? "linear" : "nearest",
                    "neurological", so.neurological, "format", "png",
                    "width", g.width, "height", g.height, "pixel_mm", g.pixel_mm,
                    "origin", g.origin[0], g.origin[1], g.origin[2],
                    "col", g.col[0], g.col[1], g.col[2],
                    "row", g.row[0], g.row[1], g.row[2],
                    "volume", s->vol_name ? s->vol_name : "",
                    "ms", (double)(sc_now_ns() - t0) / 1e6, "bytes", (json_int_t)len,
                    "classify", labels ? "labels" : "window");
    htext = hdr ? json_dumps(hdr, JSON_COMPACT) : NULL;
    json_decref(hdr);
    if (!htext) {
        sc_srv_send_error(s, "internal", id, "slice: out of memory");
        goto out;
    }
    {
        size_t hl = strlen(htext);
        sc_msg *m = sc_srv_msg_new(NULL, 8 + hl + len, 1);
        if (m) {
            unsigned char *b = m->buf + LWS_PRE;
            memcpy(b, "SCF1", 4);
            sc_srv_put_u32le(b + 4, (uint32_t)hl);
            memcpy(b + 8, htext, hl);
            memcpy(b + 8 + hl, png, len);
            sc_srv_queue_msg(s, m);   /* a reply, not a frame: no seq, no ack */
        } else {
            sc_srv_send_error(s, "internal", id, "slice: out of memory");
        }
    }
out:
    free(htext);
    free(png);
    sc_image_destroy(&img);
    sc_pipeline_destroy(&p);
}

/* A probe message's shape (docs/protocol.md, `probe`): 0, or -1 after the
 * error went out. */
int sc_srv_check_probe(session *s, json_t *msg, json_t *id)
{
    const char *key;
    json_t *v;
    json_object_foreach(msg, key, v) {
        if (strcmp(key, "type") && strcmp(key, "id") && strcmp(key, "point")) {
            sc_srv_send_error(s, "bad_field", id, "probe: unknown member '%.64s' (valid: "
                              "point)", key);
            return -1;
        }
    }
    v = json_object_get(msg, "point");
    int ok = json_is_array(v) && json_array_size(v) == 3;
    for (size_t a = 0; ok && a < 3; a++) {
        json_t *c = json_array_get(v, a);
        ok = json_is_number(c) && isfinite(json_number_value(c));
    }
    if (!ok) {
        sc_srv_send_error(s, "bad_field", id, "probe: 'point' must be [x, y, z], three "
                          "finite numbers (patient mm, the slices' coordinates)");
        return -1;
    }
    return 0;
}

/* The voxel under the point: {"type": "probe", "id", "point", "inside",
 * "index": [i, j, k] or null, "value": number or null}. */
void sc_srv_send_probe(session *s, json_t *msg, json_t *id)
{
    const sc_volume *vol = sc_srv_whole_volume(s, id, "probe");
    json_t *pt = json_object_get(msg, "point");
    double p[3], value = 0.0;
    int64_t idx[3];
    if (!vol)
        return;
    for (int a = 0; a < 3; a++)
        p[a] = json_number_value(json_array_get(pt, (size_t)a));
    if (sc_slice_probe(vol, p, idx, &value))
        sc_srv_send_json(s, json_pack("{s:s, s:O?, s:[f,f,f], s:b, s:[I,I,I], s:f, s:s}",
                                      "type", "probe", "id", id, "point", p[0], p[1], p[2],
                                      "inside", 1, "index", (json_int_t)idx[0],
                                      (json_int_t)idx[1], (json_int_t)idx[2], "value", value,
                                      "volume", s->vol_name ? s->vol_name : ""));
    else
        sc_srv_send_json(s, json_pack("{s:s, s:O?, s:[f,f,f], s:b, s:n, s:n, s:s}",
                                      "type", "probe", "id", id, "point", p[0], p[1], p[2],
                                      "inside", 0, "index", "value",
                                      "volume", s->vol_name ? s->vol_name : ""));
}
