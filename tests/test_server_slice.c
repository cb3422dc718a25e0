/* The server's slices and named views (issue 13, the browser's anatomy),
 * against a real server in this process (tests/support/server_check.h):
 *
 * - hello's views are the library's named-view table (sc_view_parse of
 *   each sc_view_name) and its planes the slice layout (sc_slice_axes);
 * - set's view takes a named view (state.view is its angles) and refuses
 *   any other string;
 * - the volume message says the space (patient for an LPS NIfTI, voxel for
 *   a phantom);
 * - slice: for every plane, radiological and neurological, nearest and
 *   linear, the reply's PNG is byte for byte sc_slice_image's with that
 *   window, and its geometry is sc_slice_geometry_get's; every pixel of
 *   the axial, coronal and sagittal slices shows the voxel that the
 *   header's origin, col and row put there, found through the test's own
 *   inverse of the file's LPS transform;
 * - probe: at the centre of every pixel of the nearest radiological slices
 *   the voxel (index and value) that pixel shows, past the volume's edges
 *   inside false; every refused probe one error naming the member;
 * - classify "labels": the session's label colours and hidden labels, the
 *   library's slice through --tf labels byte for byte;
 * - every refused slice is one error naming the member (plane, position,
 *   window, resample, neurological, an unknown member), a position outside
 *   the volume names the range, a slice over 4096 pixels a side is
 *   too_large, a slice before any volume is no_volume; the session answers
 *   a ping after each. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "server_check.h"
#include "testutil.h"

static char g_data[4200];

enum { NX = 6, NY = 8, NZ = 5 };
/* the LPS file: x = 2.5 - i, y = 3.5 - j, z = k - 2 (mm) */
static const double LPS[12] = {-1, 0, 0, 2.5, 0, -1, 0, 3.5, 0, 0, 1, -2};

static int voxel(int i, int j, int k) { return 10 + i + NX * (j + NY * k); }

static void put16(unsigned char *b, size_t o, int v)
{
    int16_t x = (int16_t)v;
    memcpy(b + o, &x, 2);
}

static void putf(unsigned char *b, size_t o, double v)
{
    float x = (float)v;
    memcpy(b + o, &x, 4);
}

/* An int16 NIfTI-1 of n[3] voxels (spacing 1) with sform srow (NULL: none),
 * voxel (i, j, k) holding value(i, j, k). */
static void write_nii(const char *path, const int n[3], const double *srow,
                      int (*value)(int, int, int))
{
    unsigned char h[352] = {0};
    int32_t hs = 348;
    FILE *f = fopen(path, "wb");
    memcpy(h, &hs, 4);
    put16(h, 40, 3);
    for (int a = 0; a < 3; a++)
        put16(h, 42 + 2 * (size_t)a, n[a]);
    for (int a = 3; a < 7; a++)
        put16(h, 42 + 2 * (size_t)a, 1);
    put16(h, 70, 4);   /* int16 */
    put16(h, 72, 16);
    for (int a = 0; a <= 3; a++)
        putf(h, 76 + 4 * (size_t)a, 1.0);
    putf(h, 108, 352);
    if (srow) {
        put16(h, 254, 1);
        for (int q = 0; q < 12; q++)
            putf(h, 280 + 4 * (size_t)q, srow[q]);
    }
    memcpy(h + 344, "n+1", 4);
    TU_CHECK(f != NULL, "cannot write %s", path);
    if (!f)
        return;
    fwrite(h, 1, sizeof h, f);
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                int16_t v = (int16_t)value(i, j, k);
                fwrite(&v, 2, 1, f);
            }
    fclose(f);
}

static int one(int i, int j, int k) { return 1 + i % 7 + j + k; }

static void make_data(void)
{
    char path[4400];
    const int n[3] = {NX, NY, NZ}, wide[3] = {4097, 1, 1};
    snprintf(g_data, sizeof g_data, "%s/server_slice_data", tu_tmpdir());
    tu_mkdir_p(g_data);
    snprintf(path, sizeof path, "%s/lps.nii", g_data);
    write_nii(path, n, LPS, voxel);
    /* axial slice 4097 x 1 pixels: over the server's 4096 */
    snprintf(path, sizeof path, "%s/wide.nii", g_data);
    write_nii(path, wide, NULL, one);
}

/* After a refused message: exactly one error, then nothing until the pong. */
static void one_error(sc_client *c, const char *label, const char *text, const char *code,
                      const char *part)
{
    json_t *o;
    sv_send(c, text);
    o = sv_next(c);
    TU_CHECK(o && !strcmp(sv_type(o), "error"), "%s: expected an error, got %s", label,
             sv_type(o));
    if (o && !strcmp(sv_type(o), "error")) {
        const char *got = json_string_value(json_object_get(o, "code"));
        const char *msg = json_string_value(json_object_get(o, "message"));
        TU_CHECK(got && !strcmp(got, code), "%s: code %s, expected %s (%s)", label, got,
                 code, msg);
        TU_CHECK(msg && strstr(msg, part), "%s: message '%s' lacks '%s'", label, msg, part);
    }
    json_decref(o);
    sv_send(c, "{\"type\":\"ping\",\"id\":\"p\"}");
    o = sv_next(c);
    TU_CHECK(o && !strcmp(sv_type(o), "pong"), "%s: then %s, expected only the pong",
             label, sv_type(o));
    json_decref(o);
}

/* The slice reply with id: its header (owned) and PNG (malloc'ed in *png);
 * NULL after an error message (printed) or a timeout. */
static json_t *expect_slice(sc_client *c, int id, uint8_t **png, size_t *len)
{
    *png = NULL;
    *len = 0;
    for (;;) {
        sc_context ctx = {0};
        sc_client_msg m;
        if (sc_client_recv(&ctx, c, SV_TIMEOUT, &m)) {
            fprintf(stderr, "recv: %s\n", ctx.msg);
            return NULL;
        }
        if (!m.binary) {
            json_t *o = json_loadb((const char *)m.data, m.len, 0, NULL);
            sc_client_msg_free(&m);
            if (!strcmp(sv_type(o), "error")) {
                fprintf(stderr, "error while waiting for slice %d: %s\n", id,
                        json_string_value(json_object_get(o, "message")));
                json_decref(o);
                return NULL;
            }
            json_decref(o);
            continue;
        }
        const char *h;
        size_t hl, il;
        const unsigned char *img;
        json_t *hdr = NULL;
        if (!sc_client_frame(&ctx, &m, &h, &hl, &img, &il))
            hdr = json_loadb(h, hl, 0, NULL);
        if (hdr && !strcmp(sv_type(hdr), "slice") &&
            json_integer_value(json_object_get(hdr, "id")) == id) {
            *png = malloc(il);
            memcpy(*png, img, il);
            *len = il;
            sc_client_msg_free(&m);
            return hdr;
        }
        json_decref(hdr);
        sc_client_msg_free(&m);
    }
}

static double num(json_t *o, const char *key, int i)
{
    json_t *v = json_object_get(o, key);
    if (i >= 0)
        v = json_array_get(v, (size_t)i);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

static void check_hello(json_t *hello)
{
    json_t *views = json_object_get(hello, "views"), *planes = json_object_get(hello, "planes");
    int n = 0;
    for (int i = 0; sc_view_name(i); i++, n++) {
        sc_view v = {0};
        json_t *e = json_array_get(views, (size_t)i);
        sc_view_parse(NULL, sc_view_name(i), &v);
        TU_CHECK(e && !strcmp(json_string_value(json_object_get(e, "name")), sc_view_name(i)),
                 "hello.views[%d] is %s", i, sc_view_name(i));
        TU_CHECK(num(e, "view", 0) == v.az && num(e, "view", 1) == v.el &&
                 num(e, "view", 2) == v.roll, "hello.views %s: the library's angles %g,%g,%g",
                 sc_view_name(i), v.az, v.el, v.roll);
    }
    TU_CHECK(n == 6 && json_array_size(views) == 6, "six named views, hello has %zu",
             json_array_size(views));
    TU_CHECK(json_array_size(planes) == SC_PLANE_COUNT, "hello.planes: %zu",
             json_array_size(planes));
    for (int p = 0; p < SC_PLANE_COUNT; p++) {
        double col[3], row[3];
        json_t *e = json_array_get(planes, (size_t)p);
        sc_slice_axes((sc_plane)p, 0, col, row);
        TU_CHECK(e && !strcmp(json_string_value(json_object_get(e, "name")),
                              sc_plane_name((sc_plane)p)), "hello.planes[%d]", p);
        for (int a = 0; a < 3; a++)
            TU_CHECK(num(e, "col", a) == col[a] && num(e, "row", a) == row[a],
                     "hello.planes %s: axis %d", sc_plane_name((sc_plane)p), a);
    }
}

static void check_named_view(sc_client *c)
{
    json_t *o;
    sv_send(c, "{\"type\":\"set\",\"id\":20,\"view\":\"anterior\",\"interactive\":false}");
    sv_expect_still(c, 20);
    sv_send(c, "{\"type\":\"get\",\"id\":21}");
    o = sv_expect(c, "state");
    TU_CHECK(o && num(o, "view", 0) == 180 && num(o, "view", 1) == 90 && num(o, "view", 2) == 0,
             "set view \"anterior\": state.view is 180, 90, 0 (got %g, %g, %g)",
             num(o, "view", 0), num(o, "view", 1), num(o, "view", 2));
    json_decref(o);
    one_error(c, "view by an unknown name", "{\"type\":\"set\",\"view\":\"front\"}",
              "bad_field", "not a named view");
    one_error(c, "view as angles in a string", "{\"type\":\"set\",\"view\":\"30,20,0\"}",
              "bad_field", "not a named view");
}

/* A slice through the server and through the library, compared. */
/* A probe at pt answers inside `in`, and then index (i, j, k) and value. */
static int probe_is(sc_client *c, const double pt[3], int in, int i, int j, int k, int value)
{
    char text[256];
    snprintf(text, sizeof text, "{\"type\":\"probe\",\"id\":\"q\",\"point\":[%.17g,%.17g,%.17g]}",
             pt[0], pt[1], pt[2]);
    sv_send(c, text);
    json_t *o = sv_expect(c, "probe");
    int ok = o && json_is_boolean(json_object_get(o, "inside")) &&
             json_is_true(json_object_get(o, "inside")) == in &&
             !strcmp(json_string_value(json_object_get(o, "id")), "q");
    if (ok && in)
        ok = num(o, "index", 0) == i && num(o, "index", 1) == j && num(o, "index", 2) == k &&
             num(o, "value", -1) == value;
    else if (ok)
        ok = json_is_null(json_object_get(o, "index")) && json_is_null(json_object_get(o, "value"));
    json_decref(o);
    return ok;
}

static void check_slice(sc_client *c, const sc_volume *vol, sc_plane plane, double position,
                        int neuro, int linear, int id)
{
    char text[512], pos[64];
    uint8_t *png = NULL, *want = NULL;
    size_t len = 0, wlen = 0;
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    sc_slice_options so = {plane, position, linear, neuro};
    sc_slice_geometry g;
    const char *label = sc_plane_name(plane);
    json_t *h;

    if (isnan(position))
        snprintf(pos, sizeof pos, "null");
    else
        snprintf(pos, sizeof pos, "%.17g", position);
    snprintf(text, sizeof text, "{\"type\":\"slice\",\"id\":%d,\"plane\":\"%s\",\"position\":%s,"
             "\"window\":[0,255],\"neurological\":%s,\"resample\":\"%s\"}", id, label, pos,
             neuro ? "true" : "false", linear ? "linear" : "nearest");
    sv_send(c, text);
    h = expect_slice(c, id, &png, &len);
    TU_CHECK(h != NULL, "%s: a slice reply", text);
    if (!h)
        return;
    TU_OK(&ctx, sc_slice_geometry_get(&ctx, vol, &so, &g));
    ctx.code = SC_OK;
    TU_CHECK(!strcmp(json_string_value(json_object_get(h, "plane")), label) &&
             !strcmp(json_string_value(json_object_get(h, "space")), "patient") &&
             !strcmp(json_string_value(json_object_get(h, "format")), "png"),
             "%s: plane, space and format in the header", text);
    TU_CHECK(num(h, "width", -1) == g.width && num(h, "height", -1) == g.height &&
             num(h, "position", -1) == g.position && num(h, "pixel_mm", -1) == g.pixel_mm &&
             num(h, "range", 0) == g.range[0] && num(h, "range", 1) == g.range[1] &&
             num(h, "window", 0) == 0 && num(h, "window", 1) == 255,
             "%s: size %gx%g, position %g, range %g..%g (the library's %dx%d, %g, %g..%g)",
             text, num(h, "width", -1), num(h, "height", -1), num(h, "position", -1),
             num(h, "range", 0), num(h, "range", 1), g.width, g.height, g.position,
             g.range[0], g.range[1]);
    for (int a = 0; a < 3; a++)
        TU_CHECK(num(h, "origin", a) == g.origin[a] && num(h, "col", a) == g.col[a] &&
                 num(h, "row", a) == g.row[a], "%s: the geometry's axis %d", text, a);
    /* the PNG is the library's, byte for byte */
    int rc = sc_pipeline_create(&ctx, &p) || sc_pipeline_set_window(&ctx, p, 0, 255) ||
             sc_pipeline_commit(&ctx, p) || sc_slice_image(&ctx, vol, p, &so, &img) ||
             sc_png_encode(&ctx, img, &want, &wlen);
    TU_CHECK(!rc, "%s: the library's slice: %s", text, ctx.msg);
    if (!rc)
        TU_CHECK(len == wlen && !memcmp(png, want, len), "%s: the PNG (%zu bytes) is "
                 "sc_slice_image's (%zu bytes)", text, len, wlen);
    /* nearest: every pixel shows the voxel the header's geometry puts there
     * (the test's own inverse of the LPS transform), and a probe at its
     * centre names that voxel (radiological only: the points are the same) */
    int probe = !linear && !neuro;
    for (int v = 0; img && !linear && v < img->height; v++)
        for (int u = 0; u < img->width; u++) {
            double pt[3];
            for (int a = 0; a < 3; a++)
                pt[a] = num(h, "origin", a) + u * num(h, "col", a) + v * num(h, "row", a);
            /* x = 2.5 - i, y = 3.5 - j, z = k - 2; halfway goes towards +x, +y, +z */
            const int i = (int)floor(2.5 - pt[0] + 0.5 - 1e-6),
                      j = (int)floor(3.5 - pt[1] + 0.5 - 1e-6),
                      k = (int)floor(pt[2] + 2 + 0.5 + 1e-6);
            const float got = img->px[3 * ((size_t)v * img->width + u)] * 255.0f;
            const int in = i >= 0 && i < NX && j >= 0 && j < NY && k >= 0 && k < NZ;
            const int expect = in ? voxel(i, j, k) : 0;
            if (probe && !probe_is(c, pt, in, i, j, k, expect)) {
                TU_CHECK(0, "%s: the probe at pixel (%d, %d), (%g, %g, %g) mm, is not the "
                         "voxel (%d, %d, %d) = %d", text, u, v, pt[0], pt[1], pt[2], i, j, k,
                         expect);
                probe = 0;
            }
            if (fabsf(got - (float)expect) > 0.01f) {
                TU_CHECK(0, "%s: pixel (%d, %d) at (%g, %g, %g) mm is %g, the voxel "
                         "(%d, %d, %d) there holds %d", text, u, v, pt[0], pt[1], pt[2],
                         got, i, j, k, expect);
                u = img->width;
                v = img->height;
            }
        }
    json_decref(h);
    free(png);
    free(want);
    sc_image_destroy(&img);
    sc_pipeline_destroy(&p);
}

/* classify "labels": the session's labels classifier colours the slice
 * (its hidden labels too), byte for byte the library's slice through a
 * pipeline with --tf labels and the same labels.hide. */
static void check_label_slice(sc_client *c, const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    uint8_t *png = NULL, *want = NULL;
    size_t len = 0, wlen = 0;
    sc_slice_options so = {SC_PLANE_CORONAL, NAN, 0, 0};
    sv_send(c, "{\"type\":\"set\",\"id\":350,\"params\":{\"labels.hide\":\"0,20-40\"}}");
    sv_expect_still(c, 350);
    sv_send(c, "{\"type\":\"slice\",\"id\":351,\"plane\":\"coronal\",\"classify\":\"labels\"}");
    json_t *h = expect_slice(c, 351, &png, &len);
    TU_CHECK(h && !strcmp(json_string_value(json_object_get(h, "classify")), "labels"),
             "the labels slice's header says classify labels");
    int rc = sc_pipeline_create(&ctx, &p) || sc_pipeline_apply_tf(&ctx, p, "labels") ||
             sc_pipeline_set(&ctx, p, "labels.hide", "0,20-40") || sc_pipeline_commit(&ctx, p) ||
             sc_slice_image(&ctx, vol, p, &so, &img) || sc_png_encode(&ctx, img, &want, &wlen);
    TU_CHECK(!rc, "the library's labels slice: %s", ctx.msg);
    TU_CHECK(h && !rc && len == wlen && !memcmp(png, want, len), "the labels slice (%zu bytes) "
             "is sc_slice_image's through --tf labels with labels.hide=0,20-40 (%zu bytes)",
             len, wlen);
    /* and not the grey one */
    int grey = 0, hidden = 0;
    for (int i = 0; img && i < img->width * img->height; i++) {
        const float *px = img->px + 3 * i;
        grey += px[0] == px[1] && px[1] == px[2] && px[0] > 0;
        hidden += px[0] == 0 && px[1] == 0 && px[2] == 0;
    }
    TU_CHECK(img && grey < img->width * img->height / 2 && hidden > 0 &&
             hidden < img->width * img->height, "the labels slice is coloured (%d grey pixels, "
             "%d black ones of %d)", grey, hidden, img ? img->width * img->height : 0);
    json_decref(h);
    free(png);
    free(want);
    sc_image_destroy(&img);
    sc_pipeline_destroy(&p);
}

static void check_slice_errors(sc_client *c)
{
    static const struct {
        const char *label, *msg, *code, *part;
    } bad[] = {
        {"no plane", "{\"type\":\"slice\"}", "bad_field", "'plane'"},
        {"unknown plane", "{\"type\":\"slice\",\"plane\":\"oblique\"}", "bad_field", "'plane'"},
        {"plane not a string", "{\"type\":\"slice\",\"plane\":1}", "bad_field", "'plane'"},
        {"position a string", "{\"type\":\"slice\",\"plane\":\"axial\",\"position\":\"0\"}",
         "bad_field", "'position'"},
        {"position outside", "{\"type\":\"slice\",\"plane\":\"axial\",\"position\":100}",
         "bad_field", "run from -2.5 to 2.5"},
        {"position outside, sagittal",
         "{\"type\":\"slice\",\"plane\":\"sagittal\",\"position\":-3.5}", "bad_field",
         "run from -3 to 3"},
        {"window of one", "{\"type\":\"slice\",\"plane\":\"axial\",\"window\":[1]}",
         "bad_field", "'window'"},
        {"window reversed", "{\"type\":\"slice\",\"plane\":\"axial\",\"window\":[5,1]}",
         "bad_field", "lo <= hi"},
        {"window of strings", "{\"type\":\"slice\",\"plane\":\"axial\",\"window\":[\"a\",1]}",
         "bad_field", "'window'"},
        {"resample", "{\"type\":\"slice\",\"plane\":\"axial\",\"resample\":\"cubic\"}",
         "bad_field", "'resample'"},
        {"neurological", "{\"type\":\"slice\",\"plane\":\"axial\",\"neurological\":1}",
         "bad_field", "'neurological'"},
        {"unknown member", "{\"type\":\"slice\",\"plane\":\"axial\",\"zoom\":2}", "bad_field",
         "unknown member 'zoom'"},
        {"classify", "{\"type\":\"slice\",\"plane\":\"axial\",\"classify\":\"lut\"}",
         "bad_field", "'classify' must be \"window\""},
        {"probe without a point", "{\"type\":\"probe\"}", "bad_field", "'point' must be"},
        {"probe of two numbers", "{\"type\":\"probe\",\"point\":[1,2]}", "bad_field",
         "'point' must be [x, y, z]"},
        {"probe of a string", "{\"type\":\"probe\",\"point\":[1,\"2\",3]}", "bad_field",
         "three finite numbers"},
        {"probe, unknown member", "{\"type\":\"probe\",\"point\":[0,0,0],\"plane\":1}",
         "bad_field", "probe: unknown member 'plane'"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        one_error(c, bad[i].label, bad[i].msg, bad[i].code, bad[i].part);
}

int main(void)
{
    sv_running r;
    sc_server_options o = {0};
    sc_client *c;
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    json_t *m;
    char path[4400];

    make_data();
    o.data_dir = g_data;
    if (sv_start(&r, &o))
        return 1;
    c = sv_connect(r.url);
    if (!c) {
        sv_stop(&r);
        return tu_exit_status();
    }
    m = sv_expect(c, "hello");
    TU_CHECK(m != NULL, "hello");
    if (m)
        check_hello(m);
    json_decref(m);

    one_error(c, "slice before a volume", "{\"type\":\"slice\",\"plane\":\"axial\",\"id\":1}",
              "no_volume", "no volume");
    one_error(c, "probe before a volume", "{\"type\":\"probe\",\"point\":[0,0,0]}",
              "no_volume", "probe: no volume is open");

    /* a phantom has no orientation: voxel space */
    sv_send(c, "{\"type\":\"open\",\"name\":\"demo:shepp-logan:16\",\"id\":2}");
    m = sv_expect(c, "volume");
    TU_CHECK(m && !strcmp(json_string_value(json_object_get(m, "space")), "voxel"),
             "the phantom's volume message says voxel space");
    json_decref(m);

    sv_send(c, "{\"type\":\"open\",\"name\":\"lps.nii\",\"id\":3,\"preset\":\"defaults\"}");
    m = sv_expect(c, "volume");
    TU_CHECK(m && !strcmp(json_string_value(json_object_get(m, "space")), "patient"),
             "the LPS file's volume message says patient space");
    {
        json_t *tp = json_object_get(json_object_get(m, "info"), "to_patient");
        int same = json_array_size(tp) == 3;
        for (int rr = 0; same && rr < 3; rr++)
            for (int cc = 0; cc < 4; cc++)
                same &= json_number_value(json_array_get(json_array_get(tp, (size_t)rr),
                                                         (size_t)cc)) == LPS[4 * rr + cc];
        TU_CHECK(same, "info.to_patient is the file's LPS sform");
        TU_CHECK(!strcmp(json_string_value(json_object_get(json_object_get(m, "info"),
                                                           "orientation")), "LPS"),
                 "info.orientation is LPS");
    }
    json_decref(m);
    sv_expect_still(c, 3);

    check_named_view(c);

    snprintf(path, sizeof path, "%s/lps.nii", g_data);
    TU_OK(&ctx, sc_volume_load(&ctx, path, NULL, &vol));
    if (vol) {
        int id = 100;
        for (int p = 0; p < SC_PLANE_COUNT; p++) {
            check_slice(c, vol, (sc_plane)p, NAN, 0, 0, id++);
            check_slice(c, vol, (sc_plane)p, NAN, 1, 0, id++);
            check_slice(c, vol, (sc_plane)p, NAN, 0, 1, id++);
        }
        check_slice(c, vol, SC_PLANE_AXIAL, 0.0, 0, 0, id++);
        check_slice(c, vol, SC_PLANE_AXIAL, -2.5, 0, 0, id++);   /* the edge */
        check_slice(c, vol, SC_PLANE_CORONAL, 1.25, 0, 0, id++);
        check_slice(c, vol, SC_PLANE_SAGITTAL, -2.9, 0, 1, id++);
        check_label_slice(c, vol);
    }
    sc_volume_destroy(&vol);
    {
        /* past the voxels' edges (x runs from -3 to 3 mm): nothing there */
        const double out[3] = {3.01, 0, 0}, edge[3] = {2.99, 3.49, -2.49};
        TU_CHECK(probe_is(c, out, 0, 0, 0, 0, 0), "a probe at x = 3.01 mm is outside");
        TU_CHECK(probe_is(c, edge, 1, 0, 0, 0, voxel(0, 0, 0)), "a probe at (2.99, 3.49, "
                 "-2.49) mm is voxel (0, 0, 0)");
    }
    check_slice_errors(c);

    /* the window by default: the data range, said in the header */
    {
        uint8_t *png;
        size_t len;
        sv_send(c, "{\"type\":\"slice\",\"plane\":\"coronal\",\"id\":300}");
        m = expect_slice(c, 300, &png, &len);
        TU_CHECK(m && num(m, "window", 0) == voxel(0, 0, 0) &&
                 num(m, "window", 1) == voxel(NX - 1, NY - 1, NZ - 1),
                 "no window: the data range %d..%d (got %g..%g)", voxel(0, 0, 0),
                 voxel(NX - 1, NY - 1, NZ - 1), num(m, "window", 0), num(m, "window", 1));
        json_decref(m);
        free(png);
    }

    sv_send(c, "{\"type\":\"open\",\"name\":\"wide.nii\",\"id\":4}");
    m = sv_expect(c, "volume");
    json_decref(m);
    sv_expect_still(c, 4);
    one_error(c, "a slice over 4096 pixels", "{\"type\":\"slice\",\"plane\":\"axial\"}",
              "too_large", "4097x1 pixels");

    sc_client_destroy(&c);
    sv_stop(&r);
    return tu_exit_status();
}
