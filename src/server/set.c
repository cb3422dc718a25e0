/* The protocol's set message (docs/protocol.md): its members are one
 * table, walked to check a message's shape in the service thread and to
 * apply it, atomically, in a render worker. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "server/internal.h"

static int number_array(json_t *a, double *out, int min, int max)
{
    size_t n;
    if (!json_is_array(a) || (n = json_array_size(a)) < (size_t)min ||
        n > (size_t)max)
        return -1;
    for (size_t i = 0; i < n; i++) {
        json_t *x = json_array_get(a, i);
        if (!json_is_number(x) || !isfinite(json_number_value(x)))
            return -1;
        out[i] = json_number_value(x);
    }
    return 0;
}

/* ---- set: its members, one table ---------------------------------------
 * A set is checked against the session's state copied into a set_state,
 * member by member in the table's order (the render command's order for
 * the pipeline's shorthands, then handlers, then params), and kept only
 * if every member passed.  Each member's apply returns SET_OK, SET_SENT
 * (its bad_field or too_large error went out) or SET_REFUSED (the
 * pipeline's message is in ctx: bad_param). */
typedef struct set_state {
    sc_render_options ro;
    int interactive, still_ms, jpeg_quality, frame_budget_ms;
    const char *preset;
} set_state;

enum { SET_OK = 0, SET_SENT = -1, SET_REFUSED = -2 };

typedef int (*set_apply)(session *s, set_state *st, sc_context *ctx, json_t *v,
                         json_t *id);

typedef struct set_member {
    sc_param p;        /* name: the JSON member; help: what it is; BOOL and
                          INT members without apply: offset into set_state
                          and the range, checked by the generic walk */
    set_apply apply;   /* NULL: a plain BOOL or INT */
} set_member;

/* First in the table: the other members change what it set. */
static int set_preset(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    if (!json_is_string(v)) {
        sc_srv_send_error(s, "bad_field", id, "set: 'preset' must be a string "
                          "(a name of hello's render_presets)");
        return SET_SENT;
    }
    if (sc_pipeline_apply_preset(ctx, s->pipe, json_string_value(v),
                                 s->vol ? s->vol->vol : NULL)) {
        sc_error_prefix(ctx, "preset");
        return SET_REFUSED;
    }
    st->preset = sc_preset_find(json_string_value(v))->name;
    return SET_OK;
}

static int set_view(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    double d[3] = {0, 0, 0};
    if (json_is_string(v)) {   /* a named view: sc_view_parse's table */
        sc_view nv = {0};
        int named = 0;
        for (int i = 0; sc_view_name(i); i++)
            named |= !strcmp(json_string_value(v), sc_view_name(i));
        if (!named || sc_view_parse(NULL, json_string_value(v), &nv)) {
            sc_srv_send_error(s, "bad_field", id, "set: 'view' \"%.64s\" is not a "
                              "named view (anterior, posterior, left, right, superior, "
                              "inferior: hello's views)", json_string_value(v));
            return SET_SENT;
        }
        d[0] = nv.az;
        d[1] = nv.el;
        d[2] = nv.roll;
    } else if (number_array(v, d, 1, 3)) {
        sc_srv_send_error(s, "bad_field", id, "set: 'view' must be [az, el, "
                          "roll] in degrees (finite numbers) or a named view");
        return SET_SENT;
    }
    st->ro.view.az = d[0];
    st->ro.view.el = d[1];
    st->ro.view.roll = d[2];
    return SET_OK;
}

static int set_pan(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    double d[2];
    if (number_array(v, d, 2, 2) || fabs(d[0]) > 1e9 || fabs(d[1]) > 1e9) {
        sc_srv_send_error(s, "bad_field", id, "set: 'pan' must be [x, y], "
                          "object units (finite numbers within +-1e9)");
        return SET_SENT;
    }
    st->ro.view.pan[0] = d[0];
    st->ro.view.pan[1] = d[1];
    return SET_OK;
}

static int set_zoom(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    if (json_is_null(v)) {
        st->ro.zoom = 0;
    } else if (!json_is_number(v) || !isfinite(json_number_value(v)) ||
               json_number_value(v) < 0 || json_number_value(v) > 1e6) {
        sc_srv_send_error(s, "bad_field", id, "set: 'zoom' must be null (fit) "
                          "or a number 0..1e6 (pixels per object unit)");
        return SET_SENT;
    } else {
        st->ro.zoom = json_number_value(v);
    }
    return SET_OK;
}

static int set_size(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    double d[2];
    if (number_array(v, d, 2, 2) || d[0] != floor(d[0]) || d[1] != floor(d[1]) ||
        d[0] < 1 || d[1] < 1) {
        sc_srv_send_error(s, "bad_field", id, "set: 'size' must be [w, h], "
                          "integers >= 1");
        return SET_SENT;
    }
    if (d[0] > SC_SERVER_MAX_IMAGE || d[1] > SC_SERVER_MAX_IMAGE) {
        sc_srv_send_error(s, "too_large", id, "set: size %gx%g: over the "
                          "limit of %d per side", d[0], d[1], SC_SERVER_MAX_IMAGE);
        return SET_SENT;
    }
    st->ro.width = (int)d[0];
    st->ro.height = (int)d[1];
    return SET_OK;
}

static int set_engine(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    if (!json_is_string(v) || sc_engine_parse(ctx, json_string_value(v),
                                              &st->ro.engine)) {
        sc_srv_send_error(s, "bad_field", id, "set: 'engine': %s",
                          json_is_string(v) ? ctx->msg : "must be a string");
        return SET_SENT;
    }
    if (!sc_srv_engine_allowed(s->srv, st->ro.engine)) {
        char names[160];
        sc_engine_list(0, SC_ENGINE_DISTRIBUTED, names, sizeof names);
        sc_srv_send_error(s, "bad_field", id, "set: engine %s is not "
                          "available in this server (valid: %s)",
                          sc_engine_name(st->ro.engine),
                          s->srv->opt.mpi ? sc_engine_name(s->srv->opt.engine) : names);
        return SET_SENT;
    }
    return SET_OK;
}

/* A member whose value is a string, sent as bad_field otherwise. */
static const char *string_member(session *s, const char *name, json_t *v, json_t *id)
{
    if (!json_is_string(v))
        sc_srv_send_error(s, "bad_field", id, "set: '%s' must be a string", name);
    return json_string_value(v);
}

static int set_mode(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    const char *t = string_member(s, "mode", v, id);
    if (!t)
        return SET_SENT;
    return sc_pipeline_select(ctx, s->pipe, SC_INTEGRATE, t) ? SET_REFUSED : SET_OK;
}

static int set_tf(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    const char *t = string_member(s, "tf", v, id);
    if (!t)
        return SET_SENT;
    if (sc_pipeline_apply_tf(ctx, s->pipe, t)) {
        sc_error_prefix(ctx, "tf");
        return SET_REFUSED;
    }
    return SET_OK;
}

static int set_window(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    double d[2] = {NAN, NAN};   /* null: auto, the data range */
    if (!json_is_null(v) && number_array(v, d, 2, 2)) {
        sc_srv_send_error(s, "bad_field", id, "set: 'window' must be [lo, hi] "
                          "(finite numbers) or null (the data range)");
        return SET_SENT;
    }
    return sc_pipeline_set_window(ctx, s->pipe, d[0], d[1]) ? SET_REFUSED : SET_OK;
}

static int set_gain(session *s, set_state *st, sc_context *ctx, json_t *v, json_t *id)
{
    char buf[64];
    const char *t;
    if (!json_is_number(v) || sc_srv_param_text(v, buf, sizeof buf, &t)) {
        sc_srv_send_error(s, "bad_field", id, "set: 'gain' must be a number");
        return SET_SENT;
    }
    return sc_pipeline_set(ctx, s->pipe, "xray.gain", t) ? SET_REFUSED : SET_OK;
}

/* handlers and params: an object of named values, refused as bad_field
 * with its shape otherwise. */
static int is_object(session *s, json_t *v, json_t *id, const char *name,
                     const char *shape)
{
    if (json_is_object(v))
        return 1;
    sc_srv_send_error(s, "bad_field", id, "set: '%s' must be an object %s", name,
                      shape);
    return 0;
}

static int set_handlers(session *s, set_state *st, sc_context *ctx, json_t *v,
                        json_t *id)
{
    const char *key;
    json_t *h;
    if (!is_object(s, v, id, "handlers", "{stage: handler}"))
        return SET_SENT;
    json_object_foreach(v, key, h) {
        int stage = -1;
        for (int i = 0; i < SC_STAGE_COUNT; i++)
            if (!strcmp(key, sc_stage_name((sc_stage)i)))
                stage = i;
        if (stage < 0) {
            sc_srv_send_error(s, "bad_field", id, "set: handlers: unknown "
                              "stage '%s' (valid: resample, classify, "
                              "shade, integrate, warp)", key);
            return SET_SENT;
        }
        if (!json_is_string(h)) {
            sc_srv_send_error(s, "bad_field", id, "set: handlers.%s must be "
                              "a string", key);
            return SET_SENT;
        }
        if (sc_pipeline_select(ctx, s->pipe, (sc_stage)stage, json_string_value(h)))
            return SET_REFUSED;
    }
    return SET_OK;
}

static int set_params(session *s, set_state *st, sc_context *ctx, json_t *v,
                      json_t *id)
{
    const char *key;
    json_t *p;
    if (!is_object(s, v, id, "params", "{\"HANDLER.PARAM\": value}"))
        return SET_SENT;
    json_object_foreach(v, key, p) {
        char buf[64];
        const char *t;
        if (sc_srv_param_text(p, buf, sizeof buf, &t)) {
            sc_srv_send_error(s, "bad_field", id, "set: params.%s must be a "
                              "number, boolean, string or null", key);
            return SET_SENT;
        }
        if (sc_pipeline_set(ctx, s->pipe, key, t))
            return SET_REFUSED;
    }
    return SET_OK;
}

#define ST(f) offsetof(set_state, f)
static const set_member set_members[] = {
    {{"preset", "a rendering preset (hello's render_presets), applied first"},
     set_preset},
    {{"view", "[az, el, roll] in degrees, or a named view"}, set_view},
    {{"pan", "[x, y]: the eye-space point at the image centre"}, set_pan},
    {{"zoom", "pixels per object unit; null or 0: fit"}, set_zoom},
    {{"size", "[w, h], each 1 ... limits.max_image"}, set_size},
    {{"engine", "the session's engine"}, set_engine},
    {{"interactive", "interactive frames, then a still one", SC_PARAM_BOOL,
      ST(interactive)}},
    {{"still_ms", "quiet time before the still frame", SC_PARAM_INT, ST(still_ms),
      {.i = 250}, 1, 60000}},
    {{"jpeg_quality", "quality of the interactive frames", SC_PARAM_INT,
      ST(jpeg_quality), {.i = 85}, 1, 100}},
    {{"frame_budget_ms", "interactive frames' time budget (level of detail); 0: none",
      SC_PARAM_INT, ST(frame_budget_ms), {.i = 50}, 0, 60000}},
    {{"mode", "integration handler (--mode)"}, set_mode},
    {{"tf", "transfer function (--tf)"}, set_tf},
    {{"window", "[lo, hi] or null: the data range (--window)"}, set_window},
    {{"gain", "xray.gain (--gain)"}, set_gain},
    {{"handlers", "{stage: handler}"}, set_handlers},
    {{"params", "{\"HANDLER.PARAM\": value}"}, set_params},
    {{NULL}}};

const char *sc_srv_set_member(int i)
{
    return i >= 0 && i < (int)(sizeof set_members / sizeof set_members[0])
               ? set_members[i].p.name : NULL;
}

/* The plain members: a JSON boolean, or a JSON integer in the range. */
static int set_plain(session *s, const set_member *m, set_state *st, json_t *v,
                     json_t *id)
{
    int *field = (int *)((char *)st + m->p.offset);
    if (m->p.type == SC_PARAM_BOOL && json_is_boolean(v)) {
        *field = json_is_true(v);
        return SET_OK;
    }
    if (m->p.type == SC_PARAM_INT && json_is_integer(v) &&
        json_integer_value(v) >= m->p.min && json_integer_value(v) <= m->p.max) {
        *field = (int)json_integer_value(v);
        return SET_OK;
    }
    if (m->p.type == SC_PARAM_BOOL)
        sc_srv_send_error(s, "bad_field", id, "set: '%s' must be true or false",
                          m->p.name);
    else
        sc_srv_send_error(s, "bad_field", id, "set: '%s' must be an integer "
                          "%.0f..%.0f", m->p.name, m->p.min, m->p.max);
    return SET_SENT;
}

/* Applies a set atomically: returns 1 when applied, 0 after an error. */
int sc_session_apply_set(session *s, json_t *msg)
{
    sc_context ctx = {0};
    json_t *id = json_object_get(msg, "id");
    set_state st = {s->ro, s->interactive, s->still_ms, s->jpeg_quality,
                    s->frame_budget_ms, s->preset};
    int rc = SET_OK;

    for (const set_member *m = set_members; m->p.name && rc == SET_OK; m++) {
        json_t *v = json_object_get(msg, m->p.name);
        if (v)
            rc = m->apply ? m->apply(s, &st, &ctx, v, id) : set_plain(s, m, &st, v, id);
    }
    if (rc == SET_OK && sc_pipeline_commit(&ctx, s->pipe))
        rc = SET_REFUSED;
    if (rc != SET_OK) {
        if (rc == SET_REFUSED)
            sc_srv_send_error(s, "bad_param", id, "%s", ctx.msg);
        sc_pipeline_discard(s->pipe);
        return 0;
    }
    s->ro = st.ro;
    s->interactive = st.interactive;
    s->still_ms = st.still_ms;
    s->jpeg_quality = st.jpeg_quality;
    if (st.frame_budget_ms != s->frame_budget_ms)
        s->lod = 0;   /* a new budget: measure again from full resolution */
    s->frame_budget_ms = st.frame_budget_ms;
    s->preset = st.preset;
    return 1;
}

static int is_set_member(const char *key)
{
    if (!strcmp(key, "type") || !strcmp(key, "id"))
        return 1;
    for (int i = 0; sc_srv_set_member(i); i++)
        if (!strcmp(key, sc_srv_set_member(i)))
            return 1;
    return 0;
}

/* The shape of a set: members known (the table's).  Values are checked by
 * the worker (the pipeline's own checks). */
int sc_srv_check_set(session *s, json_t *msg, json_t *id)
{
    const char *key;
    json_t *v;
    json_object_foreach(msg, key, v) {
        if (!is_set_member(key)) {
            char valid[512];
            size_t len = 0;
            valid[0] = '\0';
            for (int i = 0; sc_srv_set_member(i) && len < sizeof valid; i++)
                len += (size_t)snprintf(valid + len, sizeof valid - len, "%s%s",
                                        i ? ", " : "", sc_srv_set_member(i));
            sc_srv_send_error(s, "bad_field", id, "set: unknown member '%s' "
                              "(valid: %s)", key, valid);
            return -1;
        }
    }
    return 0;
}

