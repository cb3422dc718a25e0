/* A soak client's messages through the client library (sending, awaiting
 * a reply or a frame and checking it), the probe and the capacity check. */
#define _DEFAULT_SOURCE
#include "soak.h"

const char *type_of(json_t *o)
{
    const char *t = json_string_value(json_object_get(o, "type"));
    return t ? t : "";
}

json_int_t id_of(json_t *o)
{
    json_t *v = json_object_get(o, "id");
    return json_is_integer(v) ? json_integer_value(v) : -1;
}

int send_json(soak *s, json_t *o)
{
    sc_context ctx = {0};
    char *t = json_dumps(o, JSON_COMPACT);
    int rc;
    json_decref(o);
    if (!t) {
        FAIL(s, "json_dumps");
        return -1;
    }
    if (g_verbose)
        fprintf(stderr, "client %d > %s\n", s->idx, t);
    rc = sc_client_send(&ctx, s->c, t, strlen(t), 0);
    free(t);
    if (rc)
        FAIL(s, "send: %s", ctx.msg);
    return rc ? -1 : 0;
}

/* The next message: a text message's object, or a frame's header with
 * "type": "frame" and "_magic" (0 PNG, 1 JPEG, -1 neither).  Counts frames.
 * NULL (and a failure) on a closed connection or a timeout. */
static json_t *next_msg(soak *s, int timeout_ms)
{
    sc_context ctx = {0};
    sc_client_msg m;
    json_t *o;
    if (sc_client_recv(&ctx, s->c, timeout_ms, &m)) {
        FAIL(s, "recv: %s", ctx.msg);
        return NULL;
    }
    if (m.binary) {
        const char *hd;
        const unsigned char *img;
        size_t hl, il;
        if (sc_client_frame(&ctx, &m, &hd, &hl, &img, &il)) {
            FAIL(s, "%s", ctx.msg);
            sc_client_msg_free(&m);
            return NULL;
        }
        o = json_loadb(hd, hl, 0, NULL);
        if (o) {
            int magic = il > 8 && !memcmp(img, "\x89PNG\r\n\x1a\n", 8) ? 0
                        : il > 3 && img[0] == 0xff && img[1] == 0xd8 ? 1 : -1;
            json_object_set_new(o, "_magic", json_integer(magic));
        }
        s->frames++;
    } else {
        o = json_loadb((const char *)m.data, m.len, 0, NULL);
    }
    sc_client_msg_free(&m);
    if (!o)
        FAIL(s, "a message that is not JSON");
    return o;
}

/* Waits for a message of `type` ("frame" for frames) with the id (-1:
 * any); an error with another id, or any error when type is not "error",
 * is a failure.  Returns the message (owned) or NULL. */
json_t *await(soak *s, const char *type, json_int_t id)
{
    double until = now_ms() + g_reply_ms;
    for (;;) {
        int left = (int)(until - now_ms());
        json_t *o = next_msg(s, left > 1 ? left : 1);
        if (!o)
            return NULL;
        if (!strcmp(type_of(o), "volume")) {
            json_t *d = json_object_get(json_object_get(o, "info"), "dims");
            s->nvox = (long long)json_integer_value(json_array_get(d, 0)) *
                      json_integer_value(json_array_get(d, 1)) *
                      json_integer_value(json_array_get(d, 2));
        }
        if (!strcmp(type_of(o), type) && (id < 0 || id_of(o) == id))
            return o;
        if (!strcmp(type_of(o), "error")) {
            FAIL(s, "waiting for %s %lld: error %s (id %lld): %s", type, (long long)id,
                 json_string_value(json_object_get(o, "code")), (long long)id_of(o),
                 json_string_value(json_object_get(o, "message")));
            json_decref(o);
            return NULL;
        }
        json_decref(o);
    }
}

/* Waits for the frame of request id and checks it is of the session's
 * size and of the quality (-1: either). */
int await_frame(soak *s, json_int_t id, int still)
{
    json_t *f = await(s, "frame", id);
    int ok = 0;
    if (!f)
        return -1;
    {
        int w = (int)json_integer_value(json_object_get(f, "width"));
        int h = (int)json_integer_value(json_object_get(f, "height"));
        const char *q = json_string_value(json_object_get(f, "quality"));
        int magic = (int)json_integer_value(json_object_get(f, "_magic"));
        int is_still = q && !strcmp(q, "still");
        json_t *tm = json_object_get(f, "timings");
        s->f_frame_ms = json_number_value(json_object_get(tm, "frame_ms"));
        s->f_wait_ms = json_number_value(json_object_get(tm, "wait_ms"));
        s->f_encode_ms = json_number_value(json_object_get(tm, "encode_ms"));
        snprintf(s->f_what, sizeof s->f_what, "%s %dx%d %s %s",
                 json_string_value(json_object_get(f, "engine")), w, h,
                 json_string_value(json_object_get(json_object_get(f, "handlers"), "integrate")),
                 q ? q : "?");
        if (w != s->w || h != s->h)
            FAIL(s, "frame %lld is %dx%d, the session's size is %dx%d", (long long)id,
                 w, h, s->w, s->h);
        else if (still >= 0 && is_still != still)
            FAIL(s, "frame %lld is %s, expected %s", (long long)id, q ? q : "?",
                 still ? "still" : "interactive");
        else if (magic != (is_still ? 0 : 1))
            FAIL(s, "frame %lld (%s): its image is not %s", (long long)id, q ? q : "?",
                 is_still ? "a PNG" : "a JPEG");
        else
            ok = 1;
    }
    json_decref(f);
    return ok ? 0 : -1;
}

json_t *msg_new(soak *s, const char *type, int *id)
{
    json_t *o = json_object();
    json_object_set_new(o, "type", json_string(type));
    *id = ++s->next_id;
    json_object_set_new(o, "id", json_integer(*id));
    return o;
}


/* ---- the probe -------------------------------------------------------------- */

/* One probe request: a still frame of a new view; its latency in ms, or
 * a negative number after a failure. */
double probe_once(soak *p)
{
    int id;
    json_t *o = msg_new(p, "set", &id);
    double t0;
    json_object_set_new(o, "view", json_pack("[i,i,i]", (id * 37) % 360 - 180, 20, 0));
    t0 = now_ms();
    if (send_json(p, o) || await_frame(p, id, 1))
        return -1;
    return now_ms() - t0;
}

int probe_start(soak *p)
{
    sc_context ctx = {0};
    json_t *o;
    int id;
    p->doing = "probe";
    if (sc_client_connect(&ctx, g_url, g_reply_ms, &p->c)) {
        FAIL(p, "probe connect: %s", ctx.msg);
        return -1;
    }
    if (!(o = await(p, "hello", -1)))
        return -1;
    json_decref(o);
    p->w = p->h = 96;
    o = msg_new(p, "set", &id);
    json_object_set_new(o, "size", json_pack("[i,i]", 96, 96));
    json_object_set_new(o, "mode", json_string("mip"));
    json_object_set_new(o, "interactive", json_false());
    if (send_json(p, o))
        return -1;
    o = msg_new(p, "open", &id);
    json_object_set_new(o, "name", json_string("demo:shepp-logan:64"));
    if (send_json(p, o) || !(o = await(p, "volume", id)))
        return -1;
    json_decref(o);
    return await_frame(p, id, 1);
}


/* ---- the capacity check ------------------------------------------------------ */

/* max clients at once all get hello: no session slot was lost. */
int capacity_check(int max, int *got)
{
    sc_client **cs = calloc((size_t)max, sizeof *cs);
    int ok = 0;
    if (!cs)
        return -1;
    for (int i = 0; i < max; i++) {
        sc_context ctx = {0};
        sc_client_msg m;
        json_t *o;
        if (sc_client_connect(&ctx, g_url, g_reply_ms, &cs[i])) {
            fprintf(stderr, "capacity: client %d: %s\n", i, ctx.msg);
            break;
        }
        if (sc_client_recv(&ctx, cs[i], g_reply_ms, &m)) {
            fprintf(stderr, "capacity: client %d: %s\n", i, ctx.msg);
            break;
        }
        o = m.binary ? NULL : json_loadb((const char *)m.data, m.len, 0, NULL);
        sc_client_msg_free(&m);
        if (!o || strcmp(type_of(o), "hello")) {
            fprintf(stderr, "capacity: client %d of %d got %s %s\n", i + 1, max,
                    o ? type_of(o) : "(not JSON)",
                    o ? json_string_value(json_object_get(o, "code")) : "");
            json_decref(o);
            break;
        }
        json_decref(o);
        ok++;
    }
    for (int i = 0; i < max; i++)
        sc_client_destroy(&cs[i]);
    free(cs);
    *got = ok;
    return ok == max ? 0 : -1;
}

