/* Saved sessions through the protocol (docs/protocol.md, "Saved
 * sessions"), against a real server in this process
 * (tests/support/server_check.h):
 *
 * - save writes NAME.scs.json in the data folder (the document of
 *   include/shearcast/state.h, naming the volume as the data folder does,
 *   its raw spec kept), answered by saved with the listing; hello and list
 *   list it;
 * - after the view and the handlers changed, load brings back the volume
 *   message, a state with the saved camera and parameters, and a still
 *   frame byte for byte the one before save, which is also the library's
 *   own rendering of the document (sc_state_read, sc_state_apply,
 *   sc_render, sc_png_encode: the CLI's `render --state`);
 * - hostile input: names with "..", '/', a leading dot, too long, not a
 *   string; a session that does not exist; documents that are damaged,
 *   of a later version, of the wrong types, over the size limit, over the
 *   image limit, naming a volume out of the data folder (".." and an
 *   absolute path), naming a file by a parameter, a session file that is a
 *   link out of the data folder: each one error, and the session's state
 *   unchanged after it. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <shearcast/shearcast.h>
#include "server_check.h"
#include "testutil.h"

static char g_data[4200];

static void write_file(const char *name, const char *text)
{
    char path[4400];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", g_data, name);
    if ((f = fopen(path, "wb"))) {
        fputs(text, f);
        fclose(f);
    }
}

static void make_data(void)
{
    char path[4400];
    FILE *f;
    snprintf(g_data, sizeof g_data, "%s/server_session_data", tu_tmpdir());
    tu_mkdir_p(g_data);
    snprintf(path, sizeof path, "%s/ball.raw", g_data);
    if ((f = fopen(path, "wb"))) {   /* a uint16 ball, off centre */
        for (int k = 0; k < 24; k++)
            for (int j = 0; j < 24; j++)
                for (int i = 0; i < 24; i++) {
                    int r2 = (i - 10) * (i - 10) + (j - 13) * (j - 13) + (k - 11) * (k - 11);
                    unsigned short v = (unsigned short)(r2 < 30 ? 3000 : r2 < 90 ? 600 + 40 * i : 0);
                    fwrite(&v, sizeof v, 1, f);
                }
        fclose(f);
    }
    snprintf(path, sizeof path, "%s/s1.scs.json", g_data);
    unlink(path);
}

/* The still frame answering id: its PNG bytes (caller frees), NULL if an
 * error came first. */
static unsigned char *still_png(sc_client *c, json_int_t id, size_t *len)
{
    for (;;) {
        sc_context ctx = {0};
        sc_client_msg m;
        const char *h;
        size_t hl, il;
        const unsigned char *img;
        if (sc_client_recv(&ctx, c, SV_TIMEOUT, &m)) {
            fprintf(stderr, "recv: %s\n", ctx.msg);
            return NULL;
        }
        if (!m.binary) {
            json_t *o = json_loadb((const char *)m.data, m.len, 0, NULL);
            int err = !strcmp(sv_type(o), "error");
            if (err)
                fprintf(stderr, "error while waiting for a frame: %s\n",
                        json_string_value(json_object_get(o, "message")));
            json_decref(o);
            sc_client_msg_free(&m);
            if (err)
                return NULL;
            continue;
        }
        if (!sc_client_frame(&ctx, &m, &h, &hl, &img, &il)) {
            json_t *o = json_loadb(h, hl, 0, NULL);
            int hit = json_integer_value(json_object_get(o, "id")) == id &&
                      !strcmp(json_string_value(json_object_get(o, "quality")), "still");
            json_decref(o);
            if (hit) {
                unsigned char *out = malloc(il);
                if (out)
                    memcpy(out, img, il);
                *len = il;
                sc_client_msg_free(&m);
                return out;
            }
        }
        sc_client_msg_free(&m);
    }
}

static json_t *get_state(sc_client *c)
{
    json_t *o;
    sv_send(c, "{\"type\":\"get\",\"id\":900}");
    o = sv_expect(c, "state");
    if (o)
        json_object_del(o, "id");
    return o;
}

/* Sends msg and expects one error of code whose message contains want;
 * then the state is still `before`. */
static void expect_refused(sc_client *c, const char *msg, const char *code, const char *want,
                           json_t *before)
{
    json_t *o, *after;
    sv_send(c, msg);
    o = sv_expect(c, "error");
    TU_CHECK(o && !strcmp(json_string_value(json_object_get(o, "code")), code) &&
                 strstr(json_string_value(json_object_get(o, "message")), want),
             "%s: expected %s '%s', got %s: %s", msg, code, want,
             o ? json_string_value(json_object_get(o, "code")) : "(nothing)",
             o ? json_string_value(json_object_get(o, "message")) : "");
    json_decref(o);
    after = get_state(c);
    TU_CHECK(after && before && json_equal(after, before), "%s: the state changed", msg);
    json_decref(after);
}

static int listed(json_t *list, const char *name)
{
    size_t i;
    json_t *v;
    json_array_foreach(list, i, v)
        if (!strcmp(json_string_value(json_object_get(v, "name")), name))
            return 1;
    return 0;
}

/* The library's own picture of the saved document: what render --state
 * writes (PNG bytes). */
static unsigned char *library_png(const char *doc, size_t *len)
{
    sc_context ctx = {0};
    sc_state *st = NULL;
    sc_pipeline *p = NULL;
    sc_volume *vol = NULL;
    sc_image *img = NULL;
    unsigned char *png = NULL;
    sc_load_options lo = {0};
    sc_render_options ro = {0};
    if (sc_state_read(&ctx, doc, &st) || sc_pipeline_create(&ctx, &p) ||
        sc_state_apply(&ctx, st, p, doc) || sc_pipeline_commit(&ctx, p))
        goto out;
    lo.raw = st->raw;
    ro.engine = st->engine;
    ro.width = st->width;
    ro.height = st->height;
    ro.zoom = st->zoom;
    ro.view = st->view;
    if (sc_volume_load(&ctx, st->volume, &lo, &vol) ||
        sc_render(&ctx, vol, p, &ro, &img, NULL) || sc_png_encode(&ctx, img, &png, len))
        png = NULL;
out:
    if (ctx.code)
        fprintf(stderr, "library render of %s: %s\n", doc, ctx.msg);
    sc_image_destroy(&img);
    sc_volume_destroy(&vol);
    sc_pipeline_destroy(&p);
    sc_state_destroy(&st);
    return png;
}

static void check_round_trip(sv_running *r)
{
    sc_client *c = sv_connect(r->url);
    json_t *o, *saved_state = NULL;
    unsigned char *a = NULL, *b = NULL, *l = NULL;
    size_t na = 0, nb = 0, nl = 0;
    char doc[4400];
    sc_context ctx = {0};
    sc_state *st = NULL;
    if (!c)
        return;
    o = sv_expect(c, "hello");
    TU_CHECK(o && json_is_array(json_object_get(o, "sessions")) &&
                 !listed(json_object_get(o, "sessions"), "s1"),
             "hello lists the saved sessions (none yet)");
    json_decref(o);
    sv_send(c, "{\"type\":\"open\",\"name\":\"ball.raw\",\"raw\":\"24x24x24:uint16\","
               "\"preset\":\"defaults\",\"id\":1}");
    TU_CHECK(sv_expect_still(c, 1) == 0, "the volume opens");
    sv_send(c, "{\"type\":\"set\",\"interactive\":false,\"view\":[30,20,5],\"size\":[64,48],"
               "\"pan\":[0.5,-1],\"mode\":\"ea\",\"handlers\":{\"shade\":\"phong\"},"
               "\"window\":[100,2500],\"params\":{\"phong.shininess\":9,"
               "\"ea.termination\":1,\"region.crop\":\"1,20,0,23,2,22\"},\"id\":2}");
    a = still_png(c, 2, &na);
    TU_CHECK(a != NULL, "the frame of the state to save");
    saved_state = get_state(c);
    sv_send(c, "{\"type\":\"save\",\"name\":\"s1\",\"id\":3}");
    o = sv_expect(c, "saved");
    TU_CHECK(o && !strcmp(json_string_value(json_object_get(o, "name")), "s1") &&
                 json_integer_value(json_object_get(o, "id")) == 3 &&
                 listed(json_object_get(o, "sessions"), "s1"),
             "save answers saved, with the listing");
    json_decref(o);
    snprintf(doc, sizeof doc, "%s/s1.scs.json", g_data);
    TU_OK(&ctx, sc_state_read(&ctx, doc, &st));
    if (st) {
        char want[4400], *real = realpath(g_data, NULL);
        snprintf(want, sizeof want, "%s/ball.raw", real ? real : g_data);
        free(real);
        TU_CHECK(!strcmp(st->volume, want) && st->raw && !strcmp(st->raw, "24x24x24:uint16") &&
                     st->width == 64 && st->height == 48 && st->view.az == 30 &&
                     st->select[SC_SHADE] && !strcmp(st->select[SC_SHADE], "phong"),
                 "the document: volume %s raw %s size %dx%d", st->volume,
                 st->raw ? st->raw : "-", st->width, st->height);
        sc_state_destroy(&st);
    }
    l = library_png(doc, &nl);
    TU_CHECK(l && a && nl == na && !memcmp(l, a, na),
             "the library renders the saved document as the server did (%zu, %zu bytes)", nl, na);

    sv_send(c, "{\"type\":\"list\",\"id\":4}");
    o = sv_expect(c, "volumes");
    TU_CHECK(o && listed(json_object_get(o, "sessions"), "s1") &&
                 !listed(json_object_get(o, "volumes"), "s1.scs.json"),
             "list lists the session (and not as a volume)");
    json_decref(o);

    sv_send(c, "{\"type\":\"set\",\"view\":[100,0,0],\"mode\":\"mip\",\"size\":[40,40],"
               "\"params\":{\"region.crop\":\"\"},\"id\":5}");
    b = still_png(c, 5, &nb);
    TU_CHECK(b && (nb != na || memcmp(a, b, na)), "the changed view is another picture");
    free(b);

    sv_send(c, "{\"type\":\"load\",\"name\":\"s1\",\"id\":6}");
    o = sv_expect(c, "volume");
    TU_CHECK(o && !strcmp(json_string_value(json_object_get(o, "name")), "ball.raw"),
             "load opens the saved volume");
    json_decref(o);
    o = sv_expect(c, "state");
    TU_CHECK(o && json_integer_value(json_object_get(o, "id")) == 6 &&
                 !strcmp(json_string_value(json_object_get(o, "session")), "s1"),
             "load answers with the state");
    if (o && saved_state) {
        json_object_del(o, "id");
        json_object_del(o, "session");
        TU_CHECK(json_equal(o, saved_state), "the state is the saved one, member for member");
    }
    json_decref(o);
    b = still_png(c, 6, &nb);
    TU_CHECK(b && a && nb == na && !memcmp(a, b, na),
             "the frame after load is the saved frame byte for byte");
    free(a);
    free(b);
    free(l);
    json_decref(saved_state);
    sc_client_destroy(&c);
}

static void check_hostile(sv_running *r)
{
    sc_client *c = sv_connect(r->url);
    json_t *before, *o;
    char path[4400], big[256];
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    sv_send(c, "{\"type\":\"open\",\"name\":\"ball.raw\",\"raw\":\"24x24x24:uint16\",\"id\":1}");
    TU_CHECK(sv_expect_still(c, 1) == 0, "the volume opens");
    before = get_state(c);
    expect_refused(c, "{\"type\":\"save\",\"name\":\"../x\"}", "bad_field", "'name' must be",
                   before);
    expect_refused(c, "{\"type\":\"save\",\"name\":\"a/b\"}", "bad_field", "'name'", before);
    expect_refused(c, "{\"type\":\"save\",\"name\":\".hidden\"}", "bad_field", "'name'", before);
    expect_refused(c, "{\"type\":\"save\",\"name\":7}", "bad_field", "'name'", before);
    expect_refused(c, "{\"type\":\"save\"}", "bad_field", "'name'", before);
    memset(big, 'a', 65);
    snprintf(big + 65, sizeof big - 65, "%s", "");
    {
        char m[400];
        snprintf(m, sizeof m, "{\"type\":\"load\",\"name\":\"%s\"}", big);
        expect_refused(c, m, "bad_field", "1..64 characters", before);
    }
    expect_refused(c, "{\"type\":\"load\",\"name\":\"..\"}", "bad_field", "'name'", before);
    expect_refused(c, "{\"type\":\"load\",\"name\":\"nosuch\"}", "not_found",
                   "nosuch.scs.json", before);

    write_file("trunc.scs.json", "{\"format\": \"shearcast-session\", \"version\": 1, \"vol");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"trunc\"}", "bad_param",
                   "trunc.scs.json: not a session document: line 1", before);
    write_file("v9.scs.json", "{\"format\": \"shearcast-session\", \"version\": 9, "
                              "\"volume\": {\"path\": \"ball.raw\"}}");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"v9\"}", "bad_param",
                   "v9.scs.json: version 9: a later shearcast", before);
    write_file("types.scs.json", "{\"format\": \"shearcast-session\", \"version\": 1, "
                                 "\"volume\": {\"path\": \"ball.raw\"}, \"camera\": "
                                 "{\"view\": \"anterior\"}}");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"types\"}", "bad_param",
                   "types.scs.json: camera.view: expected [az, el, roll]", before);
    write_file("up.scs.json", "{\"format\": \"shearcast-session\", \"version\": 1, "
                              "\"volume\": {\"path\": \"../ball.raw\"}}");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"up\"}", "forbidden",
                   "up.scs.json: volume.path: '../ball.raw'", before);
    write_file("abs.scs.json", "{\"format\": \"shearcast-session\", \"version\": 1, "
                               "\"volume\": {\"path\": \"/etc/passwd\"}}");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"abs\"}", "forbidden",
                   "abs.scs.json: volume.path: '/etc/passwd'", before);
    write_file("file.scs.json", "{\"format\": \"shearcast-session\", \"version\": 1, "
                                "\"volume\": {\"path\": \"ball.raw\"}, \"params\": "
                                "{\"classify.lut.colormap\": \"/etc/x.json\"}}");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"file\"}", "bad_param",
                   "names a file", before);
    write_file("wide.scs.json", "{\"format\": \"shearcast-session\", \"version\": 1, "
                                "\"volume\": {\"path\": \"ball.raw\", \"raw\": "
                                "\"24x24x24:uint16\"}, \"image\": {\"size\": [8000, 10]}}");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"wide\"}", "too_large", "image.size",
                   before);
    write_file("name.scs.json", "{\"format\": \"shearcast-session\", \"version\": 1, "
                                "\"volume\": {\"path\": \"ball.raw\"}, \"handlers\": "
                                "{\"integrate\": \"nope\"}}");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"name\"}", "bad_param",
                   "handlers.integrate: unknown handler 'nope'", before);
    /* over the size limit */
    snprintf(path, sizeof path, "%s/huge.scs.json", g_data);
    {
        FILE *f = fopen(path, "wb");
        if (f) {
            for (size_t i = 0; i < SC_STATE_MAX_BYTES + 10; i++)
                fputc(' ', f);
            fclose(f);
        }
    }
    expect_refused(c, "{\"type\":\"load\",\"name\":\"huge\"}", "too_large", "over the limit",
                   before);
    /* a link out of the data folder */
    snprintf(path, sizeof path, "%s/link.scs.json", g_data);
    unlink(path);
    TU_CHECK(symlink("/etc/hostname", path) == 0, "symlink");
    expect_refused(c, "{\"type\":\"load\",\"name\":\"link\"}", "forbidden",
                   "leads out of the data directory", before);
    sv_send(c, "{\"type\":\"list\"}");
    o = sv_expect(c, "volumes");
    TU_CHECK(o && !listed(json_object_get(o, "sessions"), "link") &&
                 listed(json_object_get(o, "sessions"), "trunc"),
             "the listing leaves the link out");
    json_decref(o);
    json_decref(before);
    sc_client_destroy(&c);
}

static void check_no_volume(sv_running *r)
{
    sc_client *c = sv_connect(r->url);
    json_t *o;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    sv_send(c, "{\"type\":\"save\",\"name\":\"empty\",\"id\":1}");
    o = sv_expect(c, "error");
    TU_CHECK(o && !strcmp(json_string_value(json_object_get(o, "code")), "no_volume"),
             "save without a volume: no_volume");
    json_decref(o);
    sc_client_destroy(&c);
}

int main(void)
{
    sv_running r;
    sc_server_options o = {0};
    make_data();
    o.data_dir = g_data;
    o.still_ms = 50;
    if (sv_start(&r, &o))
        return 1;
    check_round_trip(&r);
    check_hostile(&r);
    check_no_volume(&r);
    sv_stop(&r);
    return tu_exit_status();
}
