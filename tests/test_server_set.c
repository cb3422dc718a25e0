/* The server's set is atomic for every kind of member, and the rendering
 * presets through the protocol (issue 15), against a real server in this
 * process (tests/support/server_check.h):
 *
 * - a valid set of every member kind; then, for every kind, a set with a
 *   valid change of every member and one invalid member of that kind
 *   (plain integers and booleans, a float, enum, bool and string handler
 *   parameter, a colour map that exists only as a name, a bad inline
 *   colour map, a handler switch, mode, tf, window, gain, engine, size,
 *   view, pan, zoom, preset): exactly one error, and `get` returns the
 *   state of before, member for member; the demo opens lit (mr-brain);
 * - `preset` sets the mode, shade, classifier, colour map, opacity and
 *   window, answered by a state; members of the same set win over it;
 * - opening ch2 (MR) gives mr-brain with the library's percentile window,
 *   a CT-range int16 volume gives ct-bone (HU window); `preset` of open:
 *   null keeps, "defaults" resets, a bad name or type is refused. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include "server_check.h"
#include "testutil.h"

static char g_data[4200];
static int g_have_ch2;

static void make_data(void)
{
    char path[4400];
    FILE *f;
    snprintf(g_data, sizeof g_data, "%s/server_set_data", tu_tmpdir());
    tu_mkdir_p(g_data);
    /* a CT-like volume: int16 HU from air (-1024) to bone (1500) */
    snprintf(path, sizeof path, "%s/ct.raw", g_data);
    if ((f = fopen(path, "wb"))) {
        for (int i = 0; i < 24 * 20 * 16; i++) {
            short v = (short)(-1024 + (i * 2524) / (24 * 20 * 16 - 1));
            fwrite(&v, sizeof v, 1, f);
        }
        fclose(f);
    }
    /* ch2, copied: a link out of the data directory is refused */
    {
        const char *src = "/usr/share/mricron/templates/ch2.nii.gz";
        FILE *in = fopen(src, "rb");
        char buf[65536];
        size_t n;
        snprintf(path, sizeof path, "%s/ch2.nii.gz", g_data);
        if (in && (f = fopen(path, "wb"))) {
            while ((n = fread(buf, 1, sizeof buf, in)) > 0)
                fwrite(buf, 1, n, f);
            fclose(f);
            g_have_ch2 = 1;
        }
        if (in)
            fclose(in);
    }
}

static json_t *get_state(sc_client *c, int id)
{
    char t[64];
    json_t *o;
    snprintf(t, sizeof t, "{\"type\":\"get\",\"id\":%d}", id);
    sv_send(c, t);
    o = sv_expect(c, "state");
    if (o)
        json_object_del(o, "id");
    return o;
}

static const char *param_str(json_t *state, const char *key)
{
    return json_string_value(json_object_get(json_object_get(state, "params"), key));
}

static double param_num(json_t *state, const char *key)
{
    json_t *v = json_object_get(json_object_get(state, "params"), key);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

static const char *handler(json_t *state, const char *stage)
{
    return json_string_value(json_object_get(json_object_get(state, "handlers"), stage));
}

/* The valid state every case starts from and a valid change of every
 * member (each different from it). */
static const char base_set[] =
    "{\"type\":\"set\",\"id\":1,\"view\":[30,20,5],\"pan\":[0.5,-0.5],\"zoom\":2,"
    "\"size\":[64,48],\"engine\":\"threads\",\"interactive\":false,\"still_ms\":40,"
    "\"jpeg_quality\":80,\"frame_budget_ms\":50,\"mode\":\"ea\",\"tf\":\"bone\","
    "\"window\":[40,110],\"gain\":0.02,\"handlers\":{\"shade\":\"phong\"},"
    "\"params\":{\"ea.termination\":0.99,\"ea.sampling\":\"slice\","
    "\"phong.two_sided\":true,\"lut.max_opacity\":0.4}}";
static const char changes[] =
    "\"preset\":\"ct-soft\",\"view\":[10,0,0],\"pan\":[1,2],\"zoom\":3,\"size\":[70,50],"
    "\"engine\":\"serial\",\"interactive\":true,\"still_ms\":77,\"jpeg_quality\":60,"
    "\"frame_budget_ms\":0,\"mode\":\"mip\",\"tf\":\"hot\",\"window\":[1,2],\"gain\":0.5,"
    "\"handlers\":{\"resample\":\"nearest\",\"shade\":\"none\"},"
    "\"params\":{\"ea.termination\":0.995,\"ea.sampling\":\"preintegrated\","
    "\"phong.two_sided\":false,\"lut.max_opacity\":0.3";

/* One invalid member per kind: what it replaces of `changes` is inside
 * params (params_bad) or a member of its own (bad), the code and a part
 * of the message. */
static const struct bad_case {
    const char *kind, *params_bad, *bad, *code, *part;
} bad_cases[] = {
    {"int member", NULL, "\"still_ms\":0", "bad_field", "still_ms"},
    {"bool member", NULL, "\"interactive\":1", "bad_field", "interactive"},
    {"float parameter", "\"ea.termination\":2", NULL, "bad_param", "out of range"},
    {"enum parameter", "\"ea.sampling\":\"cubic\"", NULL, "bad_param", "cubic"},
    {"bool parameter", "\"phong.two_sided\":\"maybe\"", NULL, "bad_param", "two_sided"},
    {"string parameter (colour map)", "\"lut.colormap\":\"no-such-map\"", NULL,
     "bad_param", "no-such-map"},
    {"inline colour map", "\"lut.colormap\":\"{\\\"RGBPoints\\\": 3}\"", NULL,
     "bad_param", "RGBPoints"},
    {"unknown parameter", "\"ea.glow\":1", NULL, "bad_param", "glow"},
    {"handler switch", NULL, "\"handlers\":{\"shade\":\"glossy\"}", "bad_param", "glossy"},
    {"mode", NULL, "\"mode\":\"glow\"", "bad_param", "glow"},
    {"tf", NULL, "\"tf\":\"no-such-map\"", "bad_param", "no-such-map"},
    {"window", NULL, "\"window\":[1]", "bad_field", "window"},
    {"gain", NULL, "\"gain\":\"x\"", "bad_field", "gain"},
    {"engine", NULL, "\"engine\":\"warp-drive\"", "bad_field", "warp-drive"},
    {"size", NULL, "\"size\":[0,5]", "bad_field", "size"},
    {"size over the limit", NULL, "\"size\":[100000,10]", "too_large", "4096"},
    {"view", NULL, "\"view\":\"sideways\"", "bad_field", "view"},
    {"pan", NULL, "\"pan\":[1]", "bad_field", "pan"},
    {"zoom", NULL, "\"zoom\":-1", "bad_field", "zoom"},
    {"preset", NULL, "\"preset\":\"no-such-preset\"", "bad_param", "no-such-preset"},
};

/* After a refused message: exactly one error, then nothing until the pong. */
static void one_error(sc_client *c, const char *kind, const char *code, const char *part)
{
    json_t *o = sv_next(c);
    TU_CHECK(o && !strcmp(sv_type(o), "error"), "%s: expected an error, got %s", kind,
             sv_type(o));
    if (o && !strcmp(sv_type(o), "error")) {
        const char *got = json_string_value(json_object_get(o, "code"));
        const char *msg = json_string_value(json_object_get(o, "message"));
        TU_CHECK(got && !strcmp(got, code), "%s: code %s, expected %s (%s)", kind, got,
                 code, msg);
        TU_CHECK(msg && strstr(msg, part), "%s: message '%s' lacks '%s'", kind, msg, part);
    }
    json_decref(o);
    sv_send(c, "{\"type\":\"ping\",\"id\":\"p\"}");
    o = sv_next(c);
    TU_CHECK(o && !strcmp(sv_type(o), "pong"), "%s: after the error came %s, not the pong "
             "(%s)", kind, sv_type(o),
             o ? json_string_value(json_object_get(o, "message")) : "");
    json_decref(o);
}

static void check_atomic(sv_running *r)
{
    sc_client *c = sv_connect(r->url);
    json_t *before;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    sv_send(c, "{\"type\":\"open\",\"id\":0,\"name\":\"demo:shepp-logan:24\"}");
    before = sv_expect(c, "volume");
    {
        /* the demo opens lit (mr-brain), not as the default white MIP */
        json_t *st = before ? json_object_get(before, "state") : NULL;
        TU_CHECK(st && !strcmp(json_string_value(json_object_get(st, "preset")), "mr-brain") &&
                     !strcmp(handler(st, "integrate"), "ea") && !strcmp(handler(st, "shade"), "phong"),
                 "the demo opens in %s", st ? json_dumps(st, JSON_SORT_KEYS) : "(no state)");
    }
    json_decref(before);
    sv_send(c, base_set);
    TU_CHECK(sv_expect_still(c, 1) == 0, "no still frame after the valid set");
    before = get_state(c, 2);
    TU_CHECK(before && !strcmp(param_str(before, "lut.colormap"), "bone") &&
                 param_num(before, "lut.lo") == 40 && !strcmp(handler(before, "shade"), "phong"),
             "the valid set: lut.colormap %s, lut.lo %g", param_str(before, "lut.colormap"),
             param_num(before, "lut.lo"));
    for (size_t k = 0; before && k < sizeof bad_cases / sizeof bad_cases[0]; k++) {
        const struct bad_case *b = &bad_cases[k];
        char msg[2048];
        json_t *after;
        snprintf(msg, sizeof msg, "{\"type\":\"set\",\"id\":%d,%s%s%s}%s%s}", 10 + (int)k,
                 changes, b->params_bad ? "," : "", b->params_bad ? b->params_bad : "",
                 b->bad ? "," : "", b->bad ? b->bad : "");
        /* the server refuses a member given twice: parsed here, where the
         * later (the bad one) wins, and sent once */
        {
            json_t *o = json_loads(msg, 0, NULL);
            char *text = o ? json_dumps(o, 0) : NULL;
            TU_CHECK(text != NULL, "%s: the test's message is not JSON: %s", b->kind, msg);
            snprintf(msg, sizeof msg, "%s", text ? text : "");
            free(text);
            json_decref(o);
        }
        sv_send(c, msg);
        one_error(c, b->kind, b->code, b->part);
        after = get_state(c, 100 + (int)k);
        TU_CHECK(after && json_equal(before, after), "%s: the state changed under a "
                 "refused set:\n  before %s\n  after  %s", b->kind,
                 json_dumps(before, JSON_SORT_KEYS), json_dumps(after, JSON_SORT_KEYS));
        json_decref(after);
    }
    printf("atomic set: %zu kinds of bad member, each one error and no change\n",
           sizeof bad_cases / sizeof bad_cases[0]);
    json_decref(before);
    sc_client_destroy(&c);
}

static void check_preset_set(sv_running *r)
{
    sc_client *c = sv_connect(r->url);
    json_t *st, *h;
    if (!c)
        return;
    h = sv_expect(c, "hello");
    {
        json_t *list = json_object_get(h, "render_presets");
        size_t n = 0;
        for (const sc_preset *p = sc_presets(); p->name; p++, n++) {
            json_t *e = json_array_get(list, n);
            TU_CHECK(e && !strcmp(json_string_value(json_object_get(e, "name")), p->name) &&
                         !strcmp(json_string_value(json_object_get(e, "label")), p->label),
                     "hello.render_presets[%zu] is not %s", n, p->name);
        }
        TU_CHECK(json_array_size(list) == n && n >= 5, "hello lists %zu presets, the "
                 "library %zu", json_array_size(list), n);
    }
    json_decref(h);
    sv_send(c, "{\"type\":\"open\",\"id\":1,\"name\":\"demo:shepp-logan:24\",\"preset\":null}");
    st = sv_expect(c, "volume");
    TU_CHECK(st && !strcmp(handler(json_object_get(st, "state"), "integrate"), "mip") &&
                 json_is_null(json_object_get(json_object_get(st, "state"), "preset")),
             "open with preset null kept the fresh session's mip");
    json_decref(st);
    sv_send(c, "{\"type\":\"set\",\"id\":2,\"interactive\":false,\"preset\":\"ct-bone\"}");
    st = sv_expect(c, "state");
    TU_CHECK(st && json_integer_value(json_object_get(st, "id")) == 2, "the state answers "
             "the set with preset");
    TU_CHECK(st && !strcmp(json_string_value(json_object_get(st, "preset")), "ct-bone") &&
                 !strcmp(handler(st, "integrate"), "ea") && !strcmp(handler(st, "shade"), "phong") &&
                 !strcmp(handler(st, "classify"), "lut") &&
                 !strcmp(param_str(st, "lut.colormap"), "ct-bone") &&
                 param_num(st, "lut.lo") == -1000 && param_num(st, "lut.hi") == 2000 &&
                 param_num(st, "window.lo") == -1000 && param_num(st, "lut.max_opacity") == 0.5,
             "preset ct-bone: %s", json_dumps(st, JSON_SORT_KEYS));
    json_decref(st);
    TU_CHECK(sv_expect_still(c, 2) == 0, "no still frame after the preset");
    /* the other members of the same set win over the preset */
    sv_send(c, "{\"type\":\"set\",\"id\":3,\"preset\":\"mip-angio\",\"window\":[5,50],"
               "\"params\":{\"lut.colormap\":\"hot\"}}");
    st = sv_expect(c, "state");
    TU_CHECK(st && !strcmp(handler(st, "integrate"), "mip") && !strcmp(handler(st, "shade"), "none") &&
                 param_num(st, "lut.lo") == 5 && param_num(st, "lut.hi") == 50 &&
                 !strcmp(param_str(st, "lut.colormap"), "hot") &&
                 !strcmp(json_string_value(json_object_get(st, "preset")), "mip-angio"),
             "mip-angio with window and colour map: %s", json_dumps(st, JSON_SORT_KEYS));
    json_decref(st);
    sv_send(c, "{\"type\":\"set\",\"id\":4,\"preset\":7}");
    one_error(c, "preset type", "bad_field", "preset");
    sv_send(c, "{\"type\":\"open\",\"name\":\"demo\",\"preset\":\"glossy\"}");
    one_error(c, "open: unknown preset", "bad_param", "unknown preset 'glossy' (valid: mr-brain");
    sv_send(c, "{\"type\":\"open\",\"name\":\"demo\",\"preset\":[1]}");
    one_error(c, "open: preset type", "bad_field", "preset");
    sv_send(c, "{\"type\":\"upload\",\"name\":\"x.nii\",\"bytes\":10,\"preset\":\"glossy\"}");
    one_error(c, "upload: unknown preset", "bad_param", "glossy");
    /* "defaults": every handler and parameter back at its default */
    sv_send(c, "{\"type\":\"open\",\"id\":5,\"name\":\"demo:shepp-logan:24\",\"preset\":\"defaults\"}");
    st = sv_expect(c, "volume");
    h = st ? json_object_get(st, "state") : NULL;
    TU_CHECK(h && !strcmp(handler(h, "integrate"), "mip") && !strcmp(handler(h, "classify"), "window") &&
                 !strcmp(param_str(h, "lut.colormap"), "grey") &&
                 json_is_null(json_object_get(json_object_get(h, "params"), "lut.lo")) &&
                 json_is_null(json_object_get(h, "preset")),
             "open with preset defaults: %s", json_dumps(h, JSON_SORT_KEYS));
    json_decref(st);
    sc_client_destroy(&c);
}

/* Opening a volume without preset: the one its data suits. */
static void check_open_auto(sv_running *r)
{
    sc_client *c = sv_connect(r->url);
    json_t *v, *st;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    sv_send(c, "{\"type\":\"open\",\"id\":1,\"name\":\"ct.raw\",\"raw\":\"24x20x16:int16\"}");
    v = sv_expect(c, "volume");
    st = v ? json_object_get(v, "state") : NULL;
    TU_CHECK(st && !strcmp(json_string_value(json_object_get(st, "preset")), "ct-bone") &&
                 !strcmp(handler(st, "integrate"), "ea") && !strcmp(handler(st, "shade"), "phong") &&
                 param_num(st, "lut.lo") == -1000 && param_num(st, "lut.hi") == 2000,
             "a CT-range volume opens in ct-bone: %s", json_dumps(st, JSON_SORT_KEYS));
    json_decref(v);
    TU_CHECK(sv_expect_still(c, 1) == 0, "no still frame after opening the CT");
    if (g_have_ch2) {
        sc_context ctx = {0};
        sc_volume *vol = NULL;
        double lo = NAN, hi = NAN;
        char path[4400];
        snprintf(path, sizeof path, "%s/ch2.nii.gz", g_data);
        TU_OK(&ctx, sc_volume_load(&ctx, path, NULL, &vol));
        if (vol)
            TU_OK(&ctx, sc_preset_window_of(&ctx, sc_preset_find("mr-brain"), vol, &lo, &hi));
        sc_volume_destroy(&vol);
        sv_send(c, "{\"type\":\"open\",\"id\":2,\"name\":\"ch2.nii.gz\"}");
        v = sv_expect(c, "volume");
        st = v ? json_object_get(v, "state") : NULL;
        TU_CHECK(st && !strcmp(json_string_value(json_object_get(st, "preset")), "mr-brain") &&
                     !strcmp(handler(st, "integrate"), "ea") &&
                     !strcmp(param_str(st, "lut.colormap"), "mr-default") &&
                     param_num(st, "lut.lo") == lo && param_num(st, "lut.hi") == hi &&
                     hi > lo && hi < 254,
                 "ch2 (MR) opens in mr-brain with the window %g..%g of its data: %s", lo, hi,
                 json_dumps(st, JSON_SORT_KEYS));
        printf("ch2 opens in mr-brain, window %.6g..%.6g\n", lo, hi);
        json_decref(v);
    } else {
        printf("skip: ch2 (the MR open) missing\n");
        TU_CHECK(!getenv("CI"), "ch2 missing under CI");
    }
    sc_client_destroy(&c);
}

/* A crop and a clip plane set on one volume do not follow the session to
 * the next one: its indices and millimetres are the old volume's. */
static void check_open_uncut(sv_running *r)
{
    sc_client *c = sv_connect(r->url);
    json_t *v, *st;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    sv_send(c, "{\"type\":\"open\",\"id\":1,\"name\":\"ct.raw\",\"raw\":\"24x20x16:int16\"}");
    json_decref(sv_expect(c, "volume"));
    TU_CHECK(sv_expect_still(c, 1) == 0, "no still frame after opening the CT");
    sv_send(c, "{\"type\":\"set\",\"id\":2,\"params\":{\"region.crop\":\"2,20,1,18,0,15\","
               "\"region.clip\":\"0,0,1,3\"}}");
    st = get_state(c, 3);
    TU_CHECK(st && !strcmp(param_str(st, "region.crop"), "2,20,1,18,0,15") &&
                 !strcmp(param_str(st, "region.clip"), "0,0,1,3"),
             "the crop and the clip plane are set: %s", st ? json_dumps(st, 0) : "no state");
    json_decref(st);
    sv_send(c, "{\"type\":\"open\",\"id\":4,\"name\":\"demo:marschner-lobb:12\"}");
    v = sv_expect(c, "volume");
    st = v ? json_object_get(v, "state") : NULL;
    TU_CHECK(st && !strcmp(param_str(st, "region.crop"), "") &&
                 !strcmp(param_str(st, "region.clip"), ""),
             "a 12^3 volume opens uncut after a crop to 2..20 of a 24x20x16 one: %s",
             st ? json_dumps(st, 0) : "no volume reply");
    json_decref(v);
    TU_CHECK(sv_expect_still(c, 4) == 0, "no still frame of the new volume (the old crop "
             "would be past its dims)");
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
    check_atomic(&r);
    check_preset_set(&r);
    check_open_auto(&r);
    check_open_uncut(&r);
    sv_stop(&r);
    return tu_exit_status();
}
