/* What a soak client does: random valid sets, bursts, refused sets,
 * renders, opens, uploads, queries, cancels and disconnects of every kind;
 * and the readers that never read. */
#define _DEFAULT_SOURCE
#include "soak.h"

static const char *const k_modes[] = {"mip", "xray", "ea", "minip", "average"};
static const char *const k_presets[] = {"grey", "hot", "bone", "viridis"};
static const char *const k_volumes[] = {
    "demo:shepp-logan:32", "demo:shepp-logan:48", "demo:shepp-logan:64",
    "demo:shepp-logan:64", "demo:marschner-lobb:32", "demo:marschner-lobb:41",
    "demo:shepp-logan:40", "demo"};

/* Random valid members of a set; updates the tracked size and mode. */
static void random_set(soak *s, json_t *o)
{
    uint64_t *r = &s->rng;
    if (chance(r, 75))
        json_object_set_new(o, "view", json_pack("[f,f,f]", rreal(r, -180, 180),
                                                 rreal(r, -90, 90), rreal(r, -180, 180)));
    if (chance(r, 10))
        json_object_set_new(o, "pan", json_pack("[f,f]", rreal(r, -8, 8), rreal(r, -8, 8)));
    if (chance(r, 10))
        json_object_set_new(o, "zoom", chance(r, 40) ? json_null()
                                                     : json_real(rreal(r, 0.3, 3)));
    if (chance(r, 30)) {
        s->w = rint_in(r, 64, 128);
        s->h = rint_in(r, 64, 128);
        json_object_set_new(o, "size", json_pack("[i,i]", s->w, s->h));
    }
    if (chance(r, 25))
        json_object_set_new(o, "mode", json_string(pick(r, k_modes, 5)));
    if (chance(r, 10)) {
        char tf[96];
        if (chance(r, 50)) {
            snprintf(tf, sizeof tf, "ramp:%.3f,%.3f,%.3f", rreal(r, 0, 0.45),
                     rreal(r, 0.55, 1), rreal(r, 0.1, 1));
            json_object_set_new(o, "tf", json_string(tf));
        } else {
            json_object_set_new(o, "tf", json_string(pick(r, k_presets, 4)));
        }
    }
    if (chance(r, 10)) {
        if (chance(r, 30)) {
            json_object_set_new(o, "window", json_null());
        } else {
            double lo = rreal(r, 0, 150);
            json_object_set_new(o, "window", json_pack("[f,f]", lo, lo + rreal(r, 10, 100)));
        }
    }
    if (chance(r, 5))
        json_object_set_new(o, "gain", json_real(rreal(r, 0.001, 0.1)));
    if (chance(r, 15)) {
        static const char *const rs[] = {"bilinear", "nearest"};
        static const char *const cl[] = {"window", "ramp", "lut"};
        static const char *const sh[] = {"none", "phong"};
        json_t *hd = json_object();
        if (chance(r, 50))
            json_object_set_new(hd, "resample", json_string(pick(r, rs, 2)));
        if (chance(r, 50))
            json_object_set_new(hd, "classify", json_string(pick(r, cl, 3)));
        if (chance(r, 50))
            json_object_set_new(hd, "shade", json_string(pick(r, sh, 2)));
        if (chance(r, 30))
            json_object_set_new(hd, "warp", json_string(pick(r, rs, 2)));
        if (chance(r, 20))
            json_object_set_new(hd, "integrate", json_string(pick(r, k_modes, 5)));
        json_object_set_new(o, "handlers", hd);
    }
    if (chance(r, 15)) {
        json_t *p = json_object();
        switch (rint_in(r, 0, 7)) {
        case 0: json_object_set_new(p, "ea.termination", json_real(rreal(r, 0.99, 1))); break;
        case 1:
            json_object_set_new(p, "phong.ambient", json_real(rreal(r, 0, 1)));
            json_object_set_new(p, "phong.shininess", json_real(rreal(r, 1, 256)));
            json_object_set_new(p, "phong.two_sided", json_boolean(chance(r, 50)));
            break;
        case 2:
            json_object_set_new(p, "phong.light_az", json_real(rreal(r, -180, 180)));
            json_object_set_new(p, "phong.light_el", json_real(rreal(r, -90, 90)));
            break;
        case 3: json_object_set_new(p, "window.opacity", json_real(rreal(r, 0, 1))); break;
        case 4:
            json_object_set_new(p, "ramp.t0", json_real(rreal(r, 0, 0.45)));
            json_object_set_new(p, "ramp.t1", json_real(rreal(r, 0.55, 1)));
            json_object_set_new(p, "ramp.max_opacity", json_real(rreal(r, 0.05, 1)));
            break;
        case 5: json_object_set_new(p, "lut.colormap", json_string(pick(r, k_presets, 4))); break;
        case 6: json_object_set_new(p, "xray.gain", json_real(rreal(r, 0.001, 0.1))); break;
        default:
            json_object_set_new(p, "window.lo", json_null());
            json_object_set_new(p, "window.hi", json_null());
            break;
        }
        json_object_set_new(o, "params", p);
    }
    if (chance(r, 6)) {
        int e = rint_in(r, 0, 19);
        json_object_set_new(o, "engine", json_string(e < 13 ? "threads" : e < 16 ? "serial"
                                                     : e < 19 ? "grid" : "raycast"));
    }
    if (chance(r, 60)) {
        s->interactive = chance(r, 50);
        json_object_set_new(o, "interactive", json_boolean(s->interactive));
    }
    if (chance(r, 20))
        json_object_set_new(o, "still_ms", json_integer(rint_in(r, 10, 300)));
    if (chance(r, 10))
        json_object_set_new(o, "jpeg_quality", json_integer(rint_in(r, 20, 95)));
}

/* Connects, sets a small size and opens a volume (its still frame). */
static int session_start(soak *s)
{
    sc_context ctx = {0};
    json_t *o;
    int id;
    s->sessions++;
    if (sc_client_connect(&ctx, g_url, g_reply_ms, &s->c)) {
        FAIL(s, "connect: %s", ctx.msg);
        return -1;
    }
    if (!(o = await(s, "hello", -1)))
        return -1;
    json_decref(o);
    s->w = rint_in(&s->rng, 64, 128);
    s->h = rint_in(&s->rng, 64, 128);
    s->interactive = chance(&s->rng, 50);
    o = msg_new(s, "set", &id);
    json_object_set_new(o, "size", json_pack("[i,i]", s->w, s->h));
    json_object_set_new(o, "interactive", json_boolean(s->interactive));
    json_object_set_new(o, "still_ms", json_integer(rint_in(&s->rng, 10, 300)));
    if (send_json(s, o))   /* no volume yet: no frame, no reply */
        return -1;
    o = msg_new(s, "open", &id);
    json_object_set_new(o, "name", json_string(pick(&s->rng, k_volumes, 8)));
    if (send_json(s, o))
        return -1;
    if (!(o = await(s, "volume", id)))
        return -1;
    json_decref(o);
    return await_frame(s, id, 1);
}

static void session_end(soak *s)
{
    sc_client_destroy(&s->c);
}

static int act_set(soak *s)
{
    int id;
    json_t *o = msg_new(s, "set", &id);
    double t0;
    random_set(s, o);
    t0 = now_ms();
    if (send_json(s, o) || await_frame(s, id, !s->interactive))
        return -1;
    t0 = now_ms() - t0;
    add_sample(&s->lat, t0);
    if (t0 > s->max_lat) {
        s->max_lat = t0;
        snprintf(s->max_what, sizeof s->max_what, "client %d set %d: %s, waited %.1f ms "
                 "for a worker, rendered in %.1f ms, encoded in %.1f ms", s->idx, id,
                 s->f_what, s->f_wait_ms, s->f_frame_ms, s->f_encode_ms);
    }
    return 0;
}

/* Several sets at once: they coalesce; the frame of the last one comes. */
static int act_burst(soak *s)
{
    int id = 0, n = rint_in(&s->rng, 2, 8);
    for (int i = 0; i < n; i++) {
        json_t *o = msg_new(s, "set", &id);
        random_set(s, o);
        if (send_json(s, o))
            return -1;
    }
    /* the quality: the highest any of them asked for (a still if one of
     * them said interactive: false) */
    return await_frame(s, id, -1);
}

/* A set that is refused as a whole: its error, with its id. */
static int act_bad_set(soak *s)
{
    static const struct { const char *member, *json, *code; } bad[] = {
        {"size", "[5000, 64]", "too_large"},
        {"params", "{\"ea.termination\": 2}", "bad_param"},
        {"mode", "\"glow\"", "bad_param"},
        {"view", "\"sideways\"", "bad_field"},   /* "left" is a named view */
        {"colour", "1", "bad_field"},
        {"still_ms", "0", "bad_field"},
        {"handlers", "{\"shade\": \"toon\"}", "bad_param"},
        {"window", "[1, \"x\"]", "bad_field"},
    };
    int k = rint_in(&s->rng, 0, 7), id;
    int w = s->w, h = s->h, inter = s->interactive;
    json_t *o = msg_new(s, "set", &id), *e;
    const char *code;
    random_set(s, o);   /* good members beside the bad one change nothing */
    s->w = w;
    s->h = h;
    s->interactive = inter;
    json_object_set_new(o, bad[k].member, json_loads(bad[k].json, JSON_DECODE_ANY, NULL));
    if (send_json(s, o) || !(e = await(s, "error", id)))
        return -1;
    code = json_string_value(json_object_get(e, "code"));
    if (!code || strcmp(code, bad[k].code))
        FAIL(s, "set %s: %s: error %s, expected %s (%s)", bad[k].member, bad[k].json,
             code ? code : "?", bad[k].code, json_string_value(json_object_get(e, "message")));
    json_decref(e);
    return s->failed ? -1 : 0;
}

static int act_render(soak *s)
{
    int id, still = chance(&s->rng, 50);
    json_t *o = msg_new(s, "render", &id);
    json_object_set_new(o, "quality", json_string(still ? "still" : "interactive"));
    if (send_json(s, o))
        return -1;
    return await_frame(s, id, still);
}

static int act_open(soak *s)
{
    int id;
    json_t *o = msg_new(s, "open", &id);
    json_object_set_new(o, "name", json_string(pick(&s->rng, k_volumes, 8)));
    if (send_json(s, o) || !(o = await(s, "volume", id)))
        return -1;
    json_decref(o);
    return await_frame(s, id, 1);
}

/* Announces an upload of a random small raw volume; fills *data, *n. */
static int upload_begin(soak *s, unsigned char **data, size_t *n, int *idp)
{
    int nx = rint_in(&s->rng, 4, 32), ny = rint_in(&s->rng, 4, 32), nz = rint_in(&s->rng, 4, 32);
    char raw[64], name[64];
    json_t *o;
    *n = (size_t)nx * ny * nz;
    if (!(*data = malloc(*n))) {
        FAIL(s, "out of memory");
        return -1;
    }
    for (size_t i = 0; i < *n; i++)
        (*data)[i] = (unsigned char)(((i % nx) * 7 + (i / nx % ny) * 5 + (i / nx / ny) * 3) ^
                                     (rnd(&s->rng) & 15));
    snprintf(raw, sizeof raw, "%dx%dx%d:uint8", nx, ny, nz);
    snprintf(name, sizeof name, "soak-%d-%d.raw", s->idx, s->next_id + 1);
    o = msg_new(s, "upload", idp);
    json_object_set_new(o, "name", json_string(name));
    json_object_set_new(o, "raw", json_string(raw));
    json_object_set_new(o, "bytes", json_integer((json_int_t)*n));
    return send_json(s, o);
}

static int send_bytes(soak *s, const unsigned char *p, size_t n)
{
    sc_context ctx = {0};
    if (sc_client_send(&ctx, s->c, p, n, 1)) {
        FAIL(s, "send binary: %s", ctx.msg);
        return -1;
    }
    return 0;
}

static int act_upload(soak *s)
{
    unsigned char *data = NULL;
    size_t n, done = 0;
    int id, rc = -1;
    json_t *o;
    if (upload_begin(s, &data, &n, &id) || !(o = await(s, "upload_ready", id)))
        goto out;
    json_decref(o);
    while (done < n) {
        size_t k = n - done;
        if (chance(&s->rng, 60) && k > 1)
            k = (size_t)rint_in(&s->rng, 1, (int)k);
        if (send_bytes(s, data + done, k))
            goto out;
        done += k;
    }
    if (!(o = await(s, "volume", id)))
        goto out;
    if (s->nvox != (long long)n)
        FAIL(s, "upload of %zu voxels: the volume has %lld", n, s->nvox);
    json_decref(o);
    rc = s->failed ? -1 : await_frame(s, id, 1);
out:
    free(data);
    return rc;
}

/* histogram (sums to the voxels), get (the size set), ping. */
static int act_query(soak *s)
{
    int id, k = rint_in(&s->rng, 0, 2);
    json_t *o;
    if (k == 0) {
        int bins = rint_in(&s->rng, 1, 4096);
        long long total = 0;
        json_t *counts;
        o = msg_new(s, "histogram", &id);
        json_object_set_new(o, "bins", json_integer(bins));
        if (send_json(s, o) || !(o = await(s, "histogram", id)))
            return -1;
        counts = json_object_get(o, "counts");
        for (size_t i = 0; i < json_array_size(counts); i++)
            total += json_integer_value(json_array_get(counts, i));
        if ((int)json_array_size(counts) != bins || total != s->nvox)
            FAIL(s, "histogram: %zu bins (asked %d), total %lld (voxels %lld)",
                 json_array_size(counts), bins, total, s->nvox);
    } else if (k == 1) {
        json_t *sz;
        if (send_json(s, msg_new(s, "get", &id)) || !(o = await(s, "state", id)))
            return -1;
        sz = json_object_get(o, "size");
        if (json_integer_value(json_array_get(sz, 0)) != s->w ||
            json_integer_value(json_array_get(sz, 1)) != s->h)
            FAIL(s, "state: size [%lld, %lld], set [%d, %d]",
                 (long long)json_integer_value(json_array_get(sz, 0)),
                 (long long)json_integer_value(json_array_get(sz, 1)), s->w, s->h);
    } else {
        if (send_json(s, msg_new(s, "ping", &id)) || !(o = await(s, "pong", id)))
            return -1;
    }
    json_decref(o);
    return s->failed ? -1 : 0;
}

/* An upload cancelled half way; the session goes on (a ping). */
static int act_cancel(soak *s)
{
    unsigned char *data = NULL;
    size_t n;
    int id, rc = -1;
    json_t *o;
    if (upload_begin(s, &data, &n, &id) || !(o = await(s, "upload_ready", id)))
        goto out;
    json_decref(o);
    if (n > 1 && send_bytes(s, data, (size_t)rint_in(&s->rng, 1, (int)n - 1)))
        goto out;
    o = json_object();
    json_object_set_new(o, "type", json_string("cancel"));
    if (send_json(s, o) || send_json(s, msg_new(s, "ping", &id)) ||
        !(o = await(s, "pong", id)))
        goto out;
    json_decref(o);
    rc = 0;
out:
    free(data);
    return rc;
}

/* The client library closes in the middle of an upload; a new session. */
static int act_drop_upload(soak *s)
{
    unsigned char *data = NULL;
    size_t n;
    int id, rc = -1;
    if (upload_begin(s, &data, &n, &id))
        goto out;
    if (chance(&s->rng, 70)) {
        json_t *o = await(s, "upload_ready", id);
        if (!o)
            goto out;
        json_decref(o);
        if (n > 1 && send_bytes(s, data, (size_t)rint_in(&s->rng, 1, (int)n - 1)))
            goto out;
    }
    session_end(s);
    rc = session_start(s);
out:
    free(data);
    return rc;
}

/* The client library closes while its frame renders (or is sent). */
static int act_drop_frame(soak *s)
{
    int id;
    json_t *o = msg_new(s, "set", &id);
    random_set(s, o);
    if (chance(&s->rng, 30)) {   /* a slower frame */
        json_object_set_new(o, "engine", json_string(chance(&s->rng, 30) ? "raycast" : "serial"));
        json_object_set_new(o, "mode", json_string("ea"));
        json_object_set_new(o, "handlers", json_pack("{s:s}", "shade", "phong"));
    }
    if (send_json(s, o))
        return -1;
    sleep_ms(rint_in(&s->rng, 0, 3) == 0 ? 0 : rint_in(&s->rng, 0, 12));
    session_end(s);
    return session_start(s);
}

/* A raw connection cut (a reset or a FIN) in the middle of a binary
 * WebSocket frame of an upload. */
static int act_raw_drop_upload(soak *s)
{
    char t[256];
    unsigned char data[8192];
    int fd = raw_open(chance(&s->rng, 50) ? 1024 : 0), nx = rint_in(&s->rng, 8, 20);
    size_t n = (size_t)nx * nx * nx, part;
    if (fd < 0) {
        FAIL(s, "raw connect failed");
        return -1;
    }
    if (chance(&s->rng, 50) && raw_wait_101(fd)) {
        FAIL(s, "raw upgrade refused");
        raw_close(fd, 1);
        return -1;
    }
    for (size_t i = 0; i < n; i++)
        data[i] = (unsigned char)(i * 13);
    snprintf(t, sizeof t, "{\"type\":\"upload\",\"id\":1,\"name\":\"raw%d.raw\","
             "\"raw\":\"%dx%dx%d:uint8\",\"bytes\":%zu}", s->idx, nx, nx, nx, n);
    part = (size_t)rint_in(&s->rng, 0, (int)n - 1);
    /* a whole first chunk sometimes, then a frame cut short */
    if (ws_text(fd, t, &s->rng) ||
        (chance(&s->rng, 40) && part > 0 && ws_send(fd, 2, data, part / 2, part / 2, &s->rng)) ||
        ws_send(fd, 2, data, n - part / 2, (size_t)rint_in(&s->rng, 0, (int)(n - part / 2) - 1),
                &s->rng)) {
        /* the server may have cut it already: not a failure */
    }
    sleep_ms(rint_in(&s->rng, 0, 5));
    raw_close(fd, chance(&s->rng, 70));
    return 0;
}

/* A raw connection with a small receive buffer, reset while the frame is
 * being sent: it reads the stream up to the frame and part of it. */
static int act_raw_drop_frame(soak *s)
{
    char t[256];
    int reads = chance(&s->rng, 60);
    /* 1 KiB: the kernel's window is then below what loopback TCP sends
     * promptly (seconds for the hello), so that one never reads */
    int fd = raw_open(reads ? (chance(&s->rng, 50) ? 2048 : 0) : 1024), op;
    uint64_t len;
    if (fd < 0) {
        FAIL(s, "raw connect failed");
        return -1;
    }
    snprintf(t, sizeof t, "{\"type\":\"set\",\"size\":[%d,%d],\"interactive\":false,"
             "\"mode\":\"%s\"}", rint_in(&s->rng, 96, 128), rint_in(&s->rng, 96, 128),
             pick(&s->rng, k_modes, 5));
    if (raw_wait_101(fd) || ws_text(fd, t, &s->rng)) {
        FAIL(s, "raw upgrade or send failed");
        raw_close(fd, 1);
        return -1;
    }
    snprintf(t, sizeof t, "{\"type\":\"open\",\"id\":2,\"name\":\"%s\"}",
             pick(&s->rng, k_volumes, 7));
    ws_text(fd, t, &s->rng);
    if (reads) {
        /* read to the first binary frame, then part of it */
        for (;;) {
            if (ws_header(fd, &op, &len)) {
                FAIL(s, "raw: the stream ended before a frame");
                raw_close(fd, 1);
                return -1;
            }
            if (op == 2) {
                ws_skip(fd, (uint64_t)rint_in(&s->rng, 0, (int)(len > 1 ? len - 1 : 0)));
                break;
            }
            if (ws_skip(fd, len))
                break;
        }
    } else {
        /* the hello, the volume and the frame wait in the server */
        sleep_ms(rint_in(&s->rng, 0, 40));
    }
    raw_close(fd, chance(&s->rng, 80));
    return 0;
}

const soak_action k_actions[] = {
    {52, "set", act_set},
    {60, "burst", act_burst},
    {64, "refused set", act_bad_set},
    {70, "render", act_render},
    {74, "open", act_open},
    {77, "upload", act_upload},
    {83, "query", act_query},
    {85, "cancel", act_cancel},
    {88, "drop upload", act_drop_upload},
    {92, "drop frame", act_drop_frame},
    {95, "raw drop upload", act_raw_drop_upload},
    {100, "raw drop frame", act_raw_drop_frame},
};
_Static_assert(sizeof k_actions / sizeof k_actions[0] == N_ACTIONS,
               "N_ACTIONS counts k_actions");

void *soak_main(void *arg)
{
    soak *s = arg;
    s->doing = "start";
    if (!session_start(s))
        while (s->frames < g_frames && !s->failed && !atomic_load(&g_stop)) {
            int r = rint_in(&s->rng, 0, 99), rc;
            double t0 = now_ms();
            s->actions++;
            int k = 0;
            while (r >= k_actions[k].upto)
                k++;
            s->doing = k_actions[k].name;
            s->n_kind[k]++;
            rc = k_actions[k].run(s);
            s->ms_kind[k] += now_ms() - t0;
            if (rc)
                break;
            r = rint_in(&s->rng, 0, 99);
            sleep_ms(r < 70 ? rint_in(&s->rng, 0, 5) : r < 95 ? rint_in(&s->rng, 5, 40)
                                                             : rint_in(&s->rng, 150, 350));
        }
    s->doing = "done";
    session_end(s);
    atomic_fetch_sub(&g_active, 1);
    return NULL;
}


/* ---- readers that never read ---------------------------------------------- */

void *reader_main(void *arg)
{
    reader *r = arg;
    char t[256];
    if (r->raw) {
        /* tiny receive buffer; reads only the upgrade's answer */
        int fd = raw_open(1024);
        if (fd < 0 || raw_wait_101(fd)) {
            r->cut = 1;
            if (fd >= 0)
                close(fd);
            return NULL;
        }
        ws_text(fd, "{\"type\":\"set\",\"size\":[128,128],\"interactive\":false}", &r->rng);
        ws_text(fd, "{\"type\":\"open\",\"name\":\"demo:shepp-logan:64\"}", &r->rng);
        for (int i = 0; !atomic_load(&g_stop); i++) {
            if (i % 20 == 9)
                snprintf(t, sizeof t, "{\"type\":\"histogram\",\"bins\":4096}");
            else if (i % 20 == 19)
                snprintf(t, sizeof t, "{\"type\":\"get\"}");
            else
                snprintf(t, sizeof t, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,%d,0]}",
                         i, rint_in(&r->rng, -180, 180), rint_in(&r->rng, -90, 90));
            if (ws_text(fd, t, &r->rng)) {
                r->cut = 1;
                break;
            }
            r->sent++;
            sleep_ms(15);
        }
        while (!atomic_load(&g_stop))
            sleep_ms(20);
        raw_close(fd, 1);
    } else {
        /* the client library, which reads only while it sends: 150
         * requests, then it stops servicing the connection altogether */
        sc_context ctx = {0};
        sc_client *c = NULL;
        if (sc_client_connect(&ctx, g_url, g_reply_ms, &c)) {
            r->cut = 1;
            return NULL;
        }
        for (int i = 0; i < 150 && !atomic_load(&g_stop); i++) {
            if (i == 0)
                    snprintf(t, sizeof t, "{\"type\":\"set\",\"size\":[128,128],"
                         "\"interactive\":false}");
            else if (i == 1)
                snprintf(t, sizeof t, "{\"type\":\"open\",\"name\":\"demo:shepp-logan:48\"}");
            else if (i % 10 == 0)
                snprintf(t, sizeof t, "{\"type\":\"histogram\",\"bins\":4096}");
            else
                snprintf(t, sizeof t, "{\"type\":\"set\",\"view\":[%d,%d,0]}",
                         rint_in(&r->rng, -180, 180), rint_in(&r->rng, -90, 90));
            if (sc_client_send(&ctx, c, t, strlen(t), 0)) {
                r->cut = 1;
                break;
            }
            r->sent++;
        }
        while (!atomic_load(&g_stop))
            sleep_ms(20);
        sc_client_destroy(&c);
    }
    return NULL;
}

