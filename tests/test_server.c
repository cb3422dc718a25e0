/* The render server, message by message (docs/protocol.md): a real
 * server on a loopback port in this process, driven by the real WebSocket
 * client library and by raw HTTP requests.
 *
 * - hello: protocol, engines, the handler list (exactly `handlers --json`),
 *   the data directory's volumes;
 * - open (data file, demo), the volume message, the histogram (sums to the
 *   voxel count), and the still frame: PNG bytes equal to rendering the same
 *   state with the library (what shearcast render writes; cli_serve.sh checks
 *   the command itself);
 * - set: interactive JPEG then still PNG, ids and state numbers, atomicity
 *   (a bad member changes nothing), coalescing under a burst;
 * - every error code: bad_json, bad_message, unknown_type, bad_field,
 *   bad_param, too_large, not_found, forbidden (.., absolute, symlink out,
 *   a parameter naming a file), no_volume, upload, busy; the session answers
 *   a ping after each;
 * - upload in chunks with progress; oversize and overlong uploads refused;
 * - the token: missing or wrong is refused before any work (HTTP 403, no
 *   upgrade); the page loads with it and sets the cookie;
 * - 16 clients rendering at once, each its own volume and view, bounded
 *   time, no errors (and no leaks under the ASan build's LeakSanitizer);
 * - shutdown: clients get a close frame (1001), the upload directory is
 *   removed;
 * - level of detail: the rule case by case; with a 1 ms budget the
 *   interactive frames go to levels 1 and 2 at the session's size and the
 *   still frame is level 0; with none, every frame is level 0. */
#define _DEFAULT_SOURCE
#include <arpa/inet.h>
#include <dirent.h>
#include <jansson.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>
#include <shearcast/client.h>
#include <shearcast/server.h>
#include "testutil.h"
#include "server_check.h"
#include "server/internal.h"   /* sc_srv_set_member: the set table */

#define TIMEOUT 30000

typedef struct running {
    sv_running sv;         /* tests/support/server_check.h */
    char ws_bad[512];
} running;

static int start(running *r, sc_server_options *o)
{
    if (sv_start(&r->sv, o))
        return -1;
    snprintf(r->ws_bad, sizeof r->ws_bad, "ws://127.0.0.1:%d/ws?token=wrong",
             sc_server_port(r->sv.srv));
    return 0;
}

static void stop(running *r)
{
    sv_stop(&r->sv);
}

/* ---- a thin layer over the client for the checks ------------------------ */

/* Next text message (frames are returned through *frame if non-NULL,
 * else skipped).  NULL on timeout. */
static json_t *next_msg(sc_client *c, sc_client_msg *frame)
{
    for (;;) {
        sc_context ctx = {0};
        sc_client_msg m;
        if (sc_client_recv(&ctx, c, TIMEOUT, &m)) {
            fprintf(stderr, "recv: %s\n", ctx.msg);
            return NULL;
        }
        if (m.binary) {
            if (frame) {
                *frame = m;
                return json_pack("{s:s}", "type", "binary");
            }
            sc_client_msg_free(&m);
            continue;
        }
        json_t *o = json_loadb((const char *)m.data, m.len, 0, NULL);
        sc_client_msg_free(&m);
        return o;
    }
}

/* The error answering a message: checks its code and that the message
 * contains `part`. */
static void expect_error(sc_client *c, const char *label, const char *text,
                         const char *code, const char *part)
{
    json_t *o;
    if (text)
        sv_send(c, text);
    o = sv_next(c);
    TU_CHECK(o && !strcmp(sv_type(o), "error"), "%s: expected an error, got %s",
             label, sv_type(o));
    if (o && !strcmp(sv_type(o), "error")) {
        const char *got = json_string_value(json_object_get(o, "code"));
        const char *msg = json_string_value(json_object_get(o, "message"));
        TU_CHECK(got && !strcmp(got, code), "%s: code %s, expected %s (%s)", label,
                 got, code, msg);
        TU_CHECK(msg && strstr(msg, part), "%s: message '%s' lacks '%s'", label,
                 msg, part);
    }
    json_decref(o);
    /* and the session still answers */
    sv_send(c, "{\"type\":\"ping\",\"id\":\"p\"}");
    o = sv_expect(c, "pong");
    TU_CHECK(o && !strcmp(json_string_value(json_object_get(o, "id")), "p"),
             "%s: no pong after the error", label);
    json_decref(o);
}

/* A frame: its header (owned) and image bytes (in *m). */
static json_t *frame_header(sc_client_msg *m, const unsigned char **img, size_t *len)
{
    sc_context ctx = {0};
    const char *h;
    size_t hl;
    if (sc_client_frame(&ctx, m, &h, &hl, img, len))
        return NULL;
    return json_loadb(h, hl, 0, NULL);
}

/* Waits for a frame with id (and quality, if not NULL). */
static json_t *expect_frame(sc_client *c, json_int_t id, const char *quality,
                            sc_client_msg *m, const unsigned char **img, size_t *len)
{
    for (;;) {
        json_t *o = next_msg(c, m), *h;
        if (!o)
            return NULL;
        if (!strcmp(sv_type(o), "error")) {
            fprintf(stderr, "error while waiting for a frame: %s\n",
                    json_string_value(json_object_get(o, "message")));
            json_decref(o);
            return NULL;
        }
        if (strcmp(sv_type(o), "binary")) {
            json_decref(o);
            continue;
        }
        json_decref(o);
        h = frame_header(m, img, len);
        if (h && json_integer_value(json_object_get(h, "id")) == id &&
            (!quality || !strcmp(json_string_value(json_object_get(h, "quality")), quality)))
            return h;
        json_decref(h);
        sc_client_msg_free(m);
    }
}

/* ---- raw HTTP ---------------------------------------------------------- */

static int http_get(int port, const char *path, const char *cookie, char *resp,
                    size_t size)
{
    struct sockaddr_in a;
    char req[1024];
    size_t got = 0;
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || connect(fd, (struct sockaddr *)&a, sizeof a)) {
        if (fd >= 0)
            close(fd);
        return -1;
    }
    snprintf(req, sizeof req, "GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\n%s%s%s"
             "Connection: close\r\n\r\n", path, cookie ? "Cookie: " : "",
             cookie ? cookie : "", cookie ? "\r\n" : "");
    if (write(fd, req, strlen(req)) < 0) {
        close(fd);
        return -1;
    }
    for (;;) {
        ssize_t n = read(fd, resp + got, size - 1 - got);
        if (n <= 0)
            break;
        got += (size_t)n;
        if (got >= size - 1)
            break;
    }
    resp[got] = '\0';
    close(fd);
    return atoi(resp + 9);   /* "HTTP/1.1 200" */
}

/* ---- the data directory ------------------------------------------------ */

static char g_data[4096], g_raw[4200];

/* Writes text into the file g_data/name. */
static void put_text(const char *name, const char *text)
{
    char p[4400];
    FILE *f;
    snprintf(p, sizeof p, "%s/%s", g_data, name);
    if ((f = fopen(p, "wb"))) {
        fputs(text, f);
        fclose(f);
    }
}

static void make_data(void)
{
    char p[4400];
    FILE *f;
    tu_tmp_path(g_data, sizeof g_data, "server_data");
    tu_mkdir_p(g_data);
    snprintf(p, sizeof p, "%s/sub", g_data);
    tu_mkdir_p(p);
    /* a 20x18x16 uint8 ramp volume */
    snprintf(g_raw, sizeof g_raw, "%s/sub/ramp.raw", g_data);
    f = fopen(g_raw, "wb");
    for (int k = 0; k < 16; k++)
        for (int j = 0; j < 18; j++)
            for (int i = 0; i < 20; i++)
                fputc((i * 7 + j * 5 + k * 11) & 255, f);
    fclose(f);
    snprintf(p, sizeof p, "%s/escape.raw", g_data);
    unlink(p);
    TU_CHECK(symlink("/etc/passwd", p) == 0, "symlink");
    put_text("detached.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
             "data file: /etc/passwd\n\n");
    /* teem reads field names case-insensitively: so does the jail */
    put_text("upper.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 1 1\nencoding: raw\n"
             "DATA FILE: /etc/passwd\nbyte skip: 3\n\n");
    /* an upper-case suffix is a NRRD too; '..' out of the folder */
    put_text("sub/x.NHDR",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 1 1\nencoding: raw\n"
             "data file: ../../../../../../../../etc/passwd\n");
    /* detached data inside the folder is served */
    put_text("sub/ramp.NHDR",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 20 18 16\nencoding: raw\n"
             "data file: ramp.raw\n");
    /* a label table beside the ramp (FreeSurfer's form): in the open reply */
    put_text("sub/ramp.txt", "# names\n1 One 255 0 0\n7 Seventh 0 255 0\n");
    /* a header line that overflowed teem's message buffer (a crash) */
    snprintf(p, sizeof p, "%s/longline.nrrd", g_data);
    f = fopen(p, "wb");
    fputs("NRRD0004\ntype: ", f);
    for (int i = 0; i < 1000; i++)
        fputc('a', f);
    fputs("\n\n", f);
    fclose(f);
}

/* Uploads bytes as `name` and returns the answer after the progress. */
static json_t *upload_bytes(sc_client *c, const char *name, const void *data, size_t n)
{
    sc_context ctx = {0};
    char msg[512];
    json_t *o;
    snprintf(msg, sizeof msg, "{\"type\":\"upload\",\"id\":77,\"name\":\"%s\","
             "\"bytes\":%zu}", name, n);
    sv_send(c, msg);
    json_decref(sv_expect(c, "upload_ready"));
    TU_OK(&ctx, sc_client_send(&ctx, c, data, n, 1));
    while ((o = sv_next(c)) && !strcmp(sv_type(o), "progress"))
        json_decref(o);
    return o;
}

/* Checks an error message o (owned) for code and part of the text. */
static void check_error_msg(json_t *o, const char *label, const char *code,
                            const char *part)
{
    const char *got = json_string_value(json_object_get(o, "code"));
    const char *msg = json_string_value(json_object_get(o, "message"));
    TU_CHECK(o && !strcmp(sv_type(o), "error"), "%s: expected an error, got %s",
             label, sv_type(o));
    TU_CHECK(got && !strcmp(got, code), "%s: code %s, expected %s (%s)", label, got,
             code, msg);
    TU_CHECK(msg && strstr(msg, part), "%s: message '%s' lacks '%s'", label, msg, part);
    json_decref(o);
}

/* Hostile NRRD: no file outside the data folder is read, by open or
 * upload, and teem is never handed a line that crashes it. */
static void check_hostile_nrrd(running *r)
{
    sc_client *c = sv_connect(r->sv.url);
    json_t *o;
    char up[600];
    int n;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    expect_error(c, "DATA FILE", "{\"type\":\"open\",\"name\":\"upper.nrrd\"}",
                 "forbidden", "outside the data directory");
    expect_error(c, "x.NHDR ..", "{\"type\":\"open\",\"name\":\"sub/x.NHDR\"}",
                 "forbidden", "leads out of the data directory");
    expect_error(c, "long line", "{\"type\":\"open\",\"name\":\"longline.nrrd\"}",
                 "too_large", "longer than 448 bytes");
    sv_send(c, "{\"type\":\"open\",\"id\":3,\"name\":\"sub/ramp.NHDR\"}");
    o = sv_expect(c, "volume");
    TU_CHECK(o != NULL, "a detached NRRD inside the data folder opens");
    json_decref(o);
    json_decref(sv_expect(c, "histogram"));   /* the open's last text message */
    /* uploads: a header naming a file is refused, whatever the case */
    n = snprintf(up, sizeof up, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 1 1\n"
                 "encoding: raw\nDaTa FiLe: /etc/passwd\nbyte skip: 3\n\n");
    check_error_msg(upload_bytes(c, "evil.nrrd", up, (size_t)n), "upload DATA FILE",
                    "forbidden", "must hold its data");
    /* the 188-byte upload that killed the server */
    n = snprintf(up, sizeof up, "NRRD0004\ntype: %0171d\n\n", 0);
    check_error_msg(upload_bytes(c, "crash.nrrd", up, (size_t)n), "upload 188 bytes",
                    "bad_volume", "bad NRRD header");
    memset(up, 'b', sizeof up);
    n = snprintf(up, sizeof up, "NRRD0004\ntype: ");
    up[n] = 'b';   /* not snprintf's NUL */
    up[sizeof up - 3] = '\n';
    up[sizeof up - 2] = '\n';
    up[sizeof up - 1] = 'x';
    check_error_msg(upload_bytes(c, "long.nrrd", up, sizeof up), "upload long line",
                    "too_large", "longer than 448 bytes");
    expect_error(c, "after hostile uploads", "{\"type\":\"open\",\"name\":\"nosuch.nii\"}",
                 "not_found", "no such volume");
    sc_client_destroy(&c);
}

/* ---- the checks -------------------------------------------------------- */

static void check_hello(running *r)
{
    sc_context ctx = {0};
    sc_client *c = sv_connect(r->sv.url);
    json_t *h, *mine, *vols;
    char *text;
    if (!c)
        return;
    h = sv_expect(c, "hello");
    TU_CHECK(h != NULL, "no hello");
    if (h) {
        TU_CHECK(json_integer_value(json_object_get(h, "protocol")) == 1, "protocol");
        TU_OK(&ctx, sc_handlers_json(&ctx, &text));
        mine = json_loads(text, 0, NULL);
        free(text);
        TU_CHECK(json_equal(mine, json_object_get(h, "handlers")),
                 "hello.handlers differs from shearcast handlers --json");
        json_decref(mine);
        vols = json_object_get(h, "volumes");
        int found = 0, escaped = 0;
        for (size_t i = 0; i < json_array_size(vols); i++) {
            const char *n = json_string_value(json_object_get(json_array_get(vols, i), "name"));
            found |= n && !strcmp(n, "sub/ramp.raw");
            escaped |= n && !strcmp(n, "escape.raw");
        }
        TU_CHECK(found, "volumes lacks sub/ramp.raw");
        TU_CHECK(!escaped, "volumes lists a symlink out of the directory");
        TU_CHECK(json_array_size(json_object_get(h, "engines")) >= 2, "engines");
        TU_CHECK(json_is_object(json_object_get(h, "state")), "state");
        TU_CHECK(json_integer_value(json_object_get(json_object_get(h, "limits"),
                                                    "max_image")) == 4096, "limits");
    }
    json_decref(h);
    sc_client_destroy(&c);
}

/* Opens a volume and the still frame that follows; returns the frame's
 * PNG (malloc'ed). */
static void check_open_and_frame(running *r)
{
    sc_context ctx = {0};
    sc_client *c = sv_connect(r->sv.url);
    json_t *v, *hist, *h;
    sc_client_msg m;
    const unsigned char *img;
    size_t len;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    sv_send(c, "{\"type\":\"open\",\"id\":1,\"name\":\"sub/ramp.raw\","
                 "\"raw\":\"20x18x16:uint8\"}");
    v = sv_expect(c, "volume");
    TU_CHECK(v && json_integer_value(json_object_get(v, "id")) == 1, "volume id");
    TU_CHECK(v && json_integer_value(json_array_get(json_object_get(
                      json_object_get(v, "info"), "dims"), 1)) == 18, "dims");
    {
        /* the table beside it, for the browser's hover readout */
        json_t *labels = json_object_get(v, "labels"), *l1 = json_array_get(labels, 1);
        TU_CHECK(json_array_size(labels) == 2 &&
                     json_integer_value(json_object_get(l1, "value")) == 7 &&
                     !strcmp(json_string_value(json_object_get(l1, "name")), "Seventh") &&
                     json_integer_value(json_array_get(json_object_get(l1, "rgb"), 1)) == 255,
                 "labels of sub/ramp.raw from sub/ramp.txt: %s",
                 labels ? json_dumps(labels, JSON_COMPACT) : "none");
    }
    json_decref(v);
    hist = sv_expect(c, "histogram");
    if (hist) {
        json_int_t total = 0;
        json_t *counts = json_object_get(hist, "counts");
        for (size_t i = 0; i < json_array_size(counts); i++)
            total += json_integer_value(json_array_get(counts, i));
        TU_CHECK(json_array_size(counts) == 256 && total == 20 * 18 * 16,
                 "histogram: %zu bins, total %lld", json_array_size(counts),
                 (long long)total);
    }
    json_decref(hist);
    h = expect_frame(c, 1, "still", &m, &img, &len);
    TU_CHECK(h != NULL, "no still frame after open");
    json_decref(h);
    if (h)
        sc_client_msg_free(&m);

    /* a set with every kind of member: the still PNG equals the library's */
    sv_send(c, "{\"type\":\"set\",\"id\":2,\"view\":[30,20,5],\"size\":[97,64],"
                 "\"mode\":\"ea\",\"tf\":\"ramp:0.2,0.9,0.4\",\"window\":[10,240],"
                 "\"handlers\":{\"shade\":\"phong\"},\"params\":{\"ea.termination\":0.995},"
                 "\"interactive\":true,\"still_ms\":50}");
    h = expect_frame(c, 2, NULL, &m, &img, &len);
    TU_CHECK(h && !strcmp(json_string_value(json_object_get(h, "quality")), "interactive") &&
             !strcmp(json_string_value(json_object_get(h, "format")), "jpeg") &&
             len > 3 && img[0] == 0xff && img[1] == 0xd8,
             "the first frame after a set is an interactive JPEG");
    TU_CHECK(h && !strcmp(json_string_value(json_object_get(json_object_get(h, "handlers"),
                                                            "resample")), "nearest"),
             "interactive frames resample with nearest");
    TU_CHECK(h && json_is_object(json_object_get(json_object_get(h, "timings"), "handlers")),
             "frame timings");
    json_decref(h);
    if (h)
        sc_client_msg_free(&m);
    h = expect_frame(c, 2, "still", &m, &img, &len);
    TU_CHECK(h && !strcmp(json_string_value(json_object_get(h, "format")), "png") &&
             json_integer_value(json_object_get(h, "width")) == 97,
             "then a still PNG of 97 pixels' width");
    if (h) {
        sc_volume *vol = NULL;
        sc_load_options lo = {0};
        sc_image *ref = NULL;
        sc_pipeline *p = NULL;
        sc_render_options ro = {0};
        uint8_t *png = NULL;
        size_t plen = 0;
        lo.raw = "20x18x16:uint8";
        TU_OK(&ctx, sc_volume_load(&ctx, g_raw, &lo, &vol));
        TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
        TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "ea"));
        TU_OK(&ctx, sc_pipeline_apply_tf(&ctx, p, "ramp:0.2,0.9,0.4"));
        TU_OK(&ctx, sc_pipeline_set_window(&ctx, p, 10, 240));
        TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_SHADE, "phong"));
        TU_OK(&ctx, sc_pipeline_set(&ctx, p, "ea.termination", "0.995"));
        TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
        ro.engine = SC_ENGINE_THREADS;
        ro.width = 97;
        ro.height = 64;
        ro.view = (sc_view){30, 20, 5};
        if (vol && p) {
            TU_OK(&ctx, sc_render(&ctx, vol, p, &ro, &ref, NULL));
            TU_OK(&ctx, sc_png_encode(&ctx, ref, &png, &plen));
            TU_CHECK(plen == len && png && !memcmp(png, img, len),
                     "the still frame's PNG (%zu bytes) differs from the "
                     "library's render (%zu bytes)", len, plen);
        }
        free(png);
        sc_image_destroy(&ref);
        sc_pipeline_destroy(&p);
        sc_volume_destroy(&vol);
        sc_client_msg_free(&m);
    }
    json_decref(h);

    /* atomic: a good view with a bad parameter changes nothing */
    expect_error(c, "atomic set", "{\"type\":\"set\",\"id\":3,\"view\":[90,0,0],"
                 "\"params\":{\"ea.termination\":2}}", "bad_param", "out of range");
    sv_send(c, "{\"type\":\"get\",\"id\":4}");
    h = sv_expect(c, "state");
    TU_CHECK(h && json_real_value(json_array_get(json_object_get(h, "view"), 0)) == 30.0,
             "view changed by a refused set");
    TU_CHECK(h && json_real_value(json_object_get(json_object_get(h, "params"),
                                                  "ea.termination")) == 0.995,
             "ea.termination changed by a refused set");
    TU_CHECK(h && !strcmp(json_string_value(json_object_get(json_object_get(h, "handlers"),
                                                            "resample")), "bilinear"),
             "the session's resampler is back to bilinear after interactive frames");
    json_decref(h);

    /* coalescing: a burst of 30 interactive sets gives fewer frames, the
     * last of which includes the last set */
    for (int i = 0; i < 30; i++) {
        char t[160];
        snprintf(t, sizeof t, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,10,0],"
                 "\"still_ms\":5000}", 100 + i, i * 3);
        sv_send(c, t);
    }
    {
        int frames = 0;
        json_int_t last = 0;
        while (last != 129) {
            json_t *o = next_msg(c, &m);
            if (!o)
                break;
            if (!strcmp(sv_type(o), "binary")) {
                json_t *fh = frame_header(&m, &img, &len);
                frames++;
                last = json_integer_value(json_object_get(fh, "id"));
                json_decref(fh);
                sc_client_msg_free(&m);
            }
            json_decref(o);
        }
        TU_CHECK(last == 129, "the burst's last set never reached a frame");
        TU_CHECK(frames < 30, "30 sets gave %d frames: no coalescing", frames);
        printf("coalescing: 30 sets -> %d frames\n", frames);
    }
    sc_client_destroy(&c);
}

static void check_errors(running *r)
{
    sc_client *c = sv_connect(r->sv.url);
    char big[9000];
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    expect_error(c, "bad json", "{\"type\":", "bad_json", "line 1");
    expect_error(c, "not UTF-8", "{\"type\":\"ping\",\"id\":\"\xff\xfe\"}", "bad_json",
                 "decode byte");
    expect_error(c, "empty", "", "bad_json", "line");
    {
        /* balanced, 3000 deep: over jansson's depth limit, not a stack overflow */
        static char deep[6001];
        for (int i = 0; i < 3000; i++) {
            deep[i] = '[';
            deep[5999 - i] = ']';
        }
        deep[6000] = '\0';
        expect_error(c, "nested deep", deep, "bad_json", "depth");
    }
    expect_error(c, "not an object", "[1,2]", "bad_message", "object");
    expect_error(c, "type not a string", "{\"type\":5}", "bad_message", "type");
    expect_error(c, "duplicate member", "{\"type\":\"ping\",\"type\":\"ping\"}",
                 "bad_json", "duplicate");
    expect_error(c, "unknown type", "{\"type\":\"explode\"}", "unknown_type", "explode");
    expect_error(c, "bad id", "{\"type\":\"ping\",\"id\":[1]}", "bad_field", "id");
    expect_error(c, "render without volume", "{\"type\":\"render\"}", "no_volume", "no volume");
    expect_error(c, "histogram without volume", "{\"type\":\"histogram\"}", "no_volume",
                 "no volume");
    expect_error(c, "bad bins", "{\"type\":\"histogram\",\"bins\":0}", "bad_field", "bins");
    expect_error(c, "unknown set member", "{\"type\":\"set\",\"colour\":1}", "bad_field",
                 "colour");
    expect_error(c, "unknown set member: the table's list", "{\"type\":\"set\",\"colour\":1}",
                 "bad_field", "(valid: preset, view, pan, zoom, size, engine, interactive, still_ms, "
                 "jpeg_quality, frame_budget_ms, mode, tf, window, gain, handlers, params)");
    expect_error(c, "still_ms range", "{\"type\":\"set\",\"still_ms\":0}", "bad_field",
                 "set: 'still_ms' must be an integer 1..60000");
    expect_error(c, "jpeg_quality range", "{\"type\":\"set\",\"jpeg_quality\":101}",
                 "bad_field", "set: 'jpeg_quality' must be an integer 1..100");
    expect_error(c, "jpeg_quality type", "{\"type\":\"set\",\"jpeg_quality\":\"90\"}",
                 "bad_field", "jpeg_quality");
    expect_error(c, "interactive type", "{\"type\":\"set\",\"interactive\":1}", "bad_field",
                 "set: 'interactive' must be true or false");
    expect_error(c, "view type", "{\"type\":\"set\",\"view\":\"sideways\"}", "bad_field", "view");
    expect_error(c, "size", "{\"type\":\"set\",\"size\":[100000,10]}", "too_large", "4096");
    expect_error(c, "size type", "{\"type\":\"set\",\"size\":[1.5,10]}", "bad_field", "size");
    expect_error(c, "engine", "{\"type\":\"set\",\"engine\":\"warp-drive\"}", "bad_field",
                 "warp-drive");
    expect_error(c, "mpi engine", "{\"type\":\"set\",\"engine\":\"mpi-columns\"}",
                 "bad_field", "not available");
    expect_error(c, "mode", "{\"type\":\"set\",\"mode\":\"glow\"}", "bad_param", "glow");
    expect_error(c, "param type", "{\"type\":\"set\",\"params\":{\"ea.termination\":[1]}}",
                 "bad_field", "ea.termination");
    expect_error(c, "unknown param", "{\"type\":\"set\",\"params\":{\"ea.glow\":1}}",
                 "bad_param", "glow");
    expect_error(c, "param names a file",
                 "{\"type\":\"set\",\"params\":{\"lut.colormap\":\"/etc/x.json\"}}",
                 "bad_param", "names a file");
    expect_error(c, "bad inline colour map",
                 "{\"type\":\"set\",\"handlers\":{\"classify\":\"lut\"},"
                 "\"params\":{\"lut.colormap\":\"{\\\"RGBPoints\\\": 3}\"}}",
                 "bad_param", "RGBPoints");
    expect_error(c, "dot dot", "{\"type\":\"open\",\"name\":\"../etc/passwd\"}",
                 "forbidden", "..");
    expect_error(c, "absolute", "{\"type\":\"open\",\"name\":\"/etc/passwd\"}",
                 "forbidden", "relative");
    expect_error(c, "symlink out", "{\"type\":\"open\",\"name\":\"escape.raw\","
                 "\"raw\":\"2x2x2:uint8\"}", "forbidden", "out of the data");
    expect_error(c, "detached nrrd", "{\"type\":\"open\",\"name\":\"detached.nrrd\"}",
                 "forbidden", "outside the data directory");
    expect_error(c, "missing", "{\"type\":\"open\",\"name\":\"nosuch.nii\"}",
                 "not_found", "no such volume");
    expect_error(c, "bad volume", "{\"type\":\"open\",\"name\":\"sub/ramp.raw\","
                 "\"raw\":\"64x64x64:uint8\"}", "bad_volume", "sub/ramp.raw");
    expect_error(c, "open name type", "{\"type\":\"open\",\"name\":7}", "bad_field", "name");
    /* binary without an upload */
    {
        sc_context ctx = {0};
        TU_OK(&ctx, sc_client_send(&ctx, c, "abc", 3, 1));
        expect_error(c, "stray binary", NULL, "upload", "without an upload");
    }
    /* a text message over the server's 8 KiB limit */
    memset(big, ' ', sizeof big - 1);
    big[0] = '{';
    big[sizeof big - 2] = '}';
    big[sizeof big - 1] = '\0';
    expect_error(c, "oversize", big, "too_large", "limit");
    /* uploads: over the limit, more than announced, then a good one */
    expect_error(c, "upload too large", "{\"type\":\"upload\",\"name\":\"a.raw\","
                 "\"raw\":\"2x2x2:uint8\",\"bytes\":999999999}", "too_large", "limit");
    expect_error(c, "upload format", "{\"type\":\"upload\",\"name\":\"a.exe\","
                 "\"bytes\":10}", "bad_field", "unknown format: name it .nii, "
                 ".nii.gz, .nrrd, .den or .raw (with 'raw')");
    /* a detached header would name a data file that is not uploaded */
    expect_error(c, "upload .nhdr", "{\"type\":\"upload\",\"name\":\"a.NHDR\","
                 "\"bytes\":10}", "bad_field", "unknown format");
    sv_send(c, "{\"type\":\"upload\",\"id\":9,\"name\":\"a.raw\",\"raw\":\"2x2x2:uint8\","
                 "\"bytes\":8}");
    json_decref(sv_expect(c, "upload_ready"));
    {
        sc_context ctx = {0};
        TU_OK(&ctx, sc_client_send(&ctx, c, "0123456789", 10, 1));
        expect_error(c, "upload overflow", NULL, "upload", "more bytes than announced");
    }
    sc_client_destroy(&c);
}

/* Hostile input: 400 mutations of valid messages (bytes flipped, cut,
 * duplicated), then a ping: the session answers, nothing crashes (the ASan
 * build runs this too). */
static void check_mutations(running *r)
{
    static const char *const valid[] = {
        "{\"type\":\"set\",\"id\":1,\"view\":[30,20,0],\"size\":[40,30],\"mode\":\"ea\","
        "\"params\":{\"ea.termination\":0.99},\"handlers\":{\"warp\":\"nearest\"}}",
        "{\"type\":\"open\",\"id\":2,\"name\":\"demo:shepp-logan:20\"}",
        "{\"type\":\"histogram\",\"bins\":16}",
        "{\"type\":\"upload\",\"name\":\"x.raw\",\"raw\":\"2x2x2:uint8\",\"bytes\":8}",
        "{\"type\":\"render\",\"quality\":\"interactive\"}",
        "{\"type\":\"set\",\"tf\":\"ramp:0.1,0.5,0.2\",\"window\":[0,100],\"zoom\":null}",
    };
    sc_client *c = sv_connect(r->sv.url);
    unsigned seed = 12345;
    char buf[1024];
    json_t *o;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    for (int i = 0; i < 400; i++) {
        const char *v = valid[i % 6];
        size_t n = strlen(v);
        memcpy(buf, v, n + 1);
        for (int k = 0; k < 1 + i % 4 && n > 1; k++) {
            seed = seed * 1103515245u + 12345u;
            size_t at = (seed >> 8) % n;
            switch ((seed >> 4) % 4) {
            case 0: buf[at] = (char)(seed >> 16); break;       /* any byte */
            case 1: buf[at] = "{}[]\",:0-9e.tn\\"[(seed >> 16) % 15]; break;
            case 2: n = at; buf[n] = '\0'; break;                  /* cut */
            default: buf[at] = buf[(at + 1) % n]; break;
            }
        }
        sc_context ctx = {0};
        if (sc_client_send(&ctx, c, buf, strlen(buf), (i % 7) == 3)) {
            TU_CHECK(0, "mutation %d: send failed: %s", i, ctx.msg);
            break;
        }
    }
    sv_send(c, "{\"type\":\"ping\",\"id\":\"alive\"}");
    for (;;) {
        o = sv_next(c);
        if (!o || (!strcmp(sv_type(o), "pong") &&
                   !strcmp(json_string_value(json_object_get(o, "id")), "alive")))
            break;
        json_decref(o);
    }
    TU_CHECK(o != NULL, "no pong after 400 hostile messages");
    json_decref(o);
    sc_client_destroy(&c);
}

static void check_upload(running *r)
{
    sc_context ctx = {0};
    sc_client *c = sv_connect(r->sv.url);
    unsigned char vol[20 * 18 * 16];
    json_t *o;
    int progress = 0;
    FILE *f;
    if (!c)
        return;
    json_decref(sv_expect(c, "hello"));
    f = fopen(g_raw, "rb");
    TU_CHECK(f && fread(vol, 1, sizeof vol, f) == sizeof vol, "read ramp");
    if (f)
        fclose(f);
    sv_send(c, "{\"type\":\"upload\",\"id\":5,\"name\":\"mine.raw\","
                 "\"raw\":\"20x18x16:uint8\",\"bytes\":5760}");
    o = sv_expect(c, "upload_ready");
    TU_CHECK(o && json_integer_value(json_object_get(o, "chunk")) >= 1024, "chunk");
    json_decref(o);
    for (int i = 0; i < 3; i++)
        TU_OK(&ctx, sc_client_send(&ctx, c, vol + i * 1920, 1920, 1));
    for (;;) {
        o = sv_next(c);
        if (!o || strcmp(sv_type(o), "progress")) {
            break;
        }
        progress++;
        json_decref(o);
    }
    TU_CHECK(progress == 3, "%d progress messages for 3 chunks", progress);
    TU_CHECK(o && !strcmp(sv_type(o), "volume") &&
             !strcmp(json_string_value(json_object_get(o, "name")), "mine.raw"),
             "upload -> volume, got %s", sv_type(o));
    json_decref(o);
    sc_client_destroy(&c);
}

static void check_token(running *r)
{
    sc_context ctx = {0};
    sc_client *c = NULL;
    char resp[65536], path[600], cookie[300];
    int port = sc_server_port(r->sv.srv);
    const char *tok = strstr(r->sv.url, "token=") + 6;

    TU_CHECK(sc_client_connect(&ctx, r->ws_bad, 5000, &c) != SC_OK && !c,
             "a WebSocket with a wrong token was accepted");
    sc_client_destroy(&c);
    {
        char nourl[512];
        snprintf(nourl, sizeof nourl, "ws://127.0.0.1:%d/ws", port);
        TU_CHECK(sc_client_connect(&ctx, nourl, 5000, &c) != SC_OK && !c,
                 "a WebSocket without a token was accepted");
        sc_client_destroy(&c);
    }
    TU_CHECK(http_get(port, "/", NULL, resp, sizeof resp) == 403, "GET / without token: %.40s", resp);
    TU_CHECK(http_get(port, "/?token=nope", NULL, resp, sizeof resp) == 403, "wrong token");
    TU_CHECK(http_get(port, "/app.js", "shearcast_token=nope", resp, sizeof resp) == 403,
             "wrong cookie");
    snprintf(path, sizeof path, "/?token=%s", tok);
    TU_CHECK(http_get(port, path, NULL, resp, sizeof resp) == 200, "GET / with token: %.60s", resp);
    TU_CHECK(strstr(resp, "shearcast_token=") && strstr(resp, "HttpOnly"),
             "no token cookie set");
    snprintf(cookie, sizeof cookie, "shearcast_token=%s", tok);
    TU_CHECK(http_get(port, "/index.html", cookie, resp, sizeof resp) == 200,
             "GET with the cookie");
    TU_CHECK(http_get(port, "/../CMakeLists.txt", cookie, resp, sizeof resp) >= 400,
             "path traversal over HTTP");
    TU_CHECK(http_get(port, "/nosuch.js", cookie, resp, sizeof resp) == 404, "404");
}

typedef struct worker_arg {
    const char *url;
    int index;
    int failures;
    int frames;
} worker_arg;

static void *client_worker(void *p)
{
    worker_arg *w = p;
    sc_context ctx = {0};
    sc_client *c = NULL;
    char t[256];
    if (sc_client_connect(&ctx, w->url, TIMEOUT, &c)) {
        w->failures++;
        return NULL;
    }
    json_decref(sv_expect(c, "hello"));
    snprintf(t, sizeof t, "{\"type\":\"open\",\"id\":1,\"name\":\"demo:shepp-logan:%d\"}",
             24 + 4 * (w->index % 4));
    sv_send(c, t);
    for (int k = 0; k < 5; k++) {
        sc_client_msg m;
        const unsigned char *img;
        size_t len;
        snprintf(t, sizeof t, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,%d,0],"
                 "\"size\":[64,48],\"mode\":\"%s\",\"interactive\":%s}", 10 + k,
                 w->index * 17 + k * 29, k * 11, k % 2 ? "mip" : "ea",
                 k % 2 ? "true" : "false");
        if (sv_send(c, t)) {
            w->failures++;
            break;
        }
        json_t *h = expect_frame(c, 10 + k, NULL, &m, &img, &len);
        if (!h) {
            w->failures++;
            break;
        }
        w->frames++;
        json_decref(h);
        sc_client_msg_free(&m);
    }
    sc_client_destroy(&c);
    return NULL;
}

static void check_many(running *r)
{
    enum { N = 16 };
    pthread_t th[N];
    worker_arg w[N];
    double t0 = tu_ms();
    int frames = 0, failures = 0;
    for (int i = 0; i < N; i++) {
        w[i] = (worker_arg){r->sv.url, i, 0, 0};
        pthread_create(&th[i], NULL, client_worker, &w[i]);
    }
    for (int i = 0; i < N; i++) {
        pthread_join(th[i], NULL);
        frames += w[i].frames;
        failures += w[i].failures;
    }
    printf("16 clients: %d frames in %.0f ms, %d failures\n", frames, tu_ms() - t0,
           failures);
    TU_CHECK(failures == 0 && frames == N * 5, "16 clients: %d failures, %d frames",
             failures, frames);
    TU_CHECK(tu_ms() - t0 < 120000, "16 clients took %.0f ms", tu_ms() - t0);
}

/* A client that asks for big frames and never reads does not stall
 * another one: the server keeps one unsent frame per session. */
static void check_slow_client(running *r)
{
    sc_client *slow = sv_connect(r->sv.url), *fast;
    worker_arg w = {r->sv.url, 3, 0, 0};
    double t0;
    if (!slow)
        return;
    sv_send(slow, "{\"type\":\"open\",\"name\":\"demo:shepp-logan:64\"}");
    for (int i = 0; i < 60; i++) {
        char t[200];
        snprintf(t, sizeof t, "{\"type\":\"set\",\"view\":[%d,30,0],\"size\":[1024,1024],"
                 "\"interactive\":false}", i * 5);
        sv_send(slow, t);   /* and never a recv */
    }
    t0 = tu_ms();
    client_worker(&w);
    printf("slow client: the other one got %d frames in %.0f ms\n", w.frames, tu_ms() - t0);
    TU_CHECK(w.failures == 0 && w.frames == 5, "a client beside a slow one: %d "
             "failures, %d frames", w.failures, w.frames);
    TU_CHECK(tu_ms() - t0 < 60000, "a client beside a slow one took %.0f ms", tu_ms() - t0);
    fast = sv_connect(r->sv.url);   /* and the server still takes new clients */
    if (fast)
        json_decref(sv_expect(fast, "hello"));
    sc_client_destroy(&fast);
    sc_client_destroy(&slow);
}

static void check_busy_and_shutdown(void)
{
    running r;
    sc_server_options o = {0};
    sc_client *a, *b, *c;
    char tmp[4096], env[4200];
    json_t *e;
    o.max_sessions = 2;
    o.data_dir = g_data;
    tu_tmp_path(tmp, sizeof tmp, "server_tmp");
    tu_mkdir_p(tmp);
    snprintf(env, sizeof env, "%s", tmp);
    setenv("TMPDIR", env, 1);
    if (start(&r, &o))
        return;
    unsetenv("TMPDIR");
    a = sv_connect(r.sv.url);
    b = sv_connect(r.sv.url);
    c = sv_connect(r.sv.url);
    if (c) {
        e = sv_next(c);
        TU_CHECK(e && !strcmp(sv_type(e), "error") &&
                 !strcmp(json_string_value(json_object_get(e, "code")), "busy"),
                 "third session: expected busy, got %s", sv_type(e));
        json_decref(e);
        sc_client_msg m;
        sc_context ctx = {0};
        TU_CHECK(sc_client_recv(&ctx, c, 5000, &m) != SC_OK, "busy: not closed");
        sc_client_destroy(&c);
    }
    if (a)
        json_decref(sv_expect(a, "hello"));
    stop(&r);
    if (a) {
        sc_context ctx = {0};
        sc_client_msg m;
        int rc;
        while ((rc = sc_client_recv(&ctx, a, 5000, &m)) == SC_OK)
            sc_client_msg_free(&m);
        TU_CHECK(strstr(ctx.msg, "1001") != NULL, "shutdown close: %s", ctx.msg);
    }
    sc_client_destroy(&a);
    sc_client_destroy(&b);
    {
        DIR *d = opendir(tmp);
        struct dirent *de;
        int left = 0;
        while (d && (de = readdir(d)))
            left += de->d_name[0] != '.';
        if (d)
            closedir(d);
        TU_CHECK(left == 0, "%d entries left in the server's TMPDIR", left);
    }
}

/* The level-of-detail rule (docs/protocol.md, "Level of detail"), case by
 * case. */
static void check_lod_rule(void)
{
    double last[SC_LOD_MAX + 1] = {0};
    TU_CHECK(sc_srv_lod_next(0, 1, 60, 50, last) == 1 && last[0] == 60,
             "over the budget: one level coarser");
    TU_CHECK(sc_srv_lod_next(1, 0, 999, 50, last) == 1 && last[1] == 0,
             "a cold level is not measured");
    TU_CHECK(sc_srv_lod_next(1, 1, 20, 50, last) == 1 && last[1] == 20,
             "level 0 took 60 last time: stay at 1");
    last[0] = 0;
    TU_CHECK(sc_srv_lod_next(1, 1, 20, 50, last) == 1, "4 x 20 > 50: stay at 1");
    TU_CHECK(sc_srv_lod_next(1, 1, 12, 50, last) == 0, "4 x 12 < 50: finer");
    last[1] = 23;
    TU_CHECK(sc_srv_lod_next(2, 1, 15, 50, last) == 1,
             "4 x 15 > 50, but level 1 took 23 last time: finer");
    last[1] = 0;
    TU_CHECK(sc_srv_lod_next(2, 1, 15, 50, last) == 2, "4 x 15 > 50: stay at 2");
    TU_CHECK(sc_srv_lod_next(2, 1, 60, 50, last) == 2, "the coarsest level stays");
    TU_CHECK(sc_srv_lod_next(0, 1, 49, 50, last) == 0, "under the budget at 0: stay");
}

/* A server with a tiny budget: interactive frames go coarser (same size,
 * nearest resampling, the session's warp), the still frame is level 0 at
 * the same size; with the budget 0 every frame is level 0. */
static void check_lod(int budget)
{
    running r;
    sc_server_options o = {0};
    sc_client *c;
    sc_client_msg m;
    const unsigned char *img;
    size_t len;
    json_t *h;
    int levels[6], coarsest = 0;
    o.frame_budget_ms = budget;
    if (start(&r, &o))
        return;
    if (!(c = sv_connect(r.sv.url))) {
        stop(&r);
        return;
    }
    h = sv_expect(c, "hello");
    TU_CHECK(h && json_integer_value(json_object_get(json_object_get(h, "state"),
                                                     "frame_budget_ms")) == budget,
             "hello's state has the server's frame_budget_ms %d", budget);
    json_decref(h);
    /* ea + phong on a 128^3 phantom at 320x240: even level 2 (32^3) takes
     * millions of samples, well over 1 ms */
    sv_send(c, "{\"type\":\"set\",\"id\":1,\"size\":[320,240],\"mode\":\"ea\","
                 "\"tf\":\"ramp:0.1,0.9,0.5\",\"handlers\":{\"shade\":\"phong\"},"
                 "\"interactive\":false,\"still_ms\":400}");
    sv_send(c, "{\"type\":\"open\",\"id\":2,\"name\":\"demo:shepp-logan:128\"}");
    json_decref(expect_frame(c, 2, "still", &m, &img, &len));
    sc_client_msg_free(&m);
    sv_send(c, "{\"type\":\"set\",\"id\":3,\"interactive\":true}");
    for (int i = 0; i < 6; i++) {
        char t[128];
        json_int_t id = i ? 10 + i : 3;
        if (i) {
            snprintf(t, sizeof t, "{\"type\":\"set\",\"id\":%lld,\"view\":[%d,15,0]}",
                     (long long)id, 10 * i);
            sv_send(c, t);
        }
        h = expect_frame(c, id, "interactive", &m, &img, &len);
        levels[i] = h ? (int)json_integer_value(json_object_get(h, "lod")) : -1;
        TU_CHECK(h && json_is_integer(json_object_get(h, "lod")), "an interactive frame has its lod");
        TU_CHECK(h && json_integer_value(json_object_get(h, "width")) == 320 &&
                 json_integer_value(json_object_get(h, "height")) == 240,
                 "an interactive frame of level %d has the session's size", levels[i]);
        if (h && levels[i] > 0) {
            json_t *hs = json_object_get(h, "handlers");
            TU_CHECK(!strcmp(json_string_value(json_object_get(hs, "resample")), "nearest") &&
                     !strcmp(json_string_value(json_object_get(hs, "warp")), "bilinear"),
                     "a coarse frame resamples nearest and warps with the session's bilinear");
        }
        if (levels[i] > coarsest)
            coarsest = levels[i];
        json_decref(h);
        if (h)
            sc_client_msg_free(&m);
    }
    printf("frame budget %d ms: interactive levels %d %d %d %d %d %d\n", budget, levels[0],
           levels[1], levels[2], levels[3], levels[4], levels[5]);
    if (budget) {
        /* 0 (measured, over) -> 1 (cold, not measured) -> 1 (over) -> 2 ... */
        TU_CHECK(levels[0] == 0 && levels[1] == 1 && levels[2] == 1 && levels[3] == 2 &&
                 levels[4] == 2 && levels[5] == 2,
                 "with a 1 ms budget the levels are 0 1 1 2 2 2");
    } else {
        TU_CHECK(coarsest == 0, "without a budget every frame is level 0");
    }
    h = expect_frame(c, 15, "still", &m, &img, &len);
    TU_CHECK(h && json_integer_value(json_object_get(h, "lod")) == 0 &&
             json_integer_value(json_object_get(h, "width")) == 320 &&
             json_integer_value(json_object_get(h, "height")) == 240 &&
             !strcmp(json_string_value(json_object_get(json_object_get(h, "handlers"),
                                                       "warp")), "bilinear"),
             "the still frame after the drag is level 0 at the same size");
    json_decref(h);
    if (h)
        sc_client_msg_free(&m);
    /* the next drag starts where the last one ended */
    sv_send(c, "{\"type\":\"set\",\"id\":16,\"view\":[70,15,0]}");
    h = expect_frame(c, 16, "interactive", &m, &img, &len);
    TU_CHECK(h && json_integer_value(json_object_get(h, "lod")) == (budget ? 2 : 0),
             "after the still the next interactive frame keeps the level");
    json_decref(h);
    if (h)
        sc_client_msg_free(&m);
    /* the budget per session: 0 turns it off at once */
    sv_send(c, "{\"type\":\"set\",\"id\":20,\"view\":[5,5,0],\"frame_budget_ms\":0}");
    h = expect_frame(c, 20, "interactive", &m, &img, &len);
    TU_CHECK(h && json_integer_value(json_object_get(h, "lod")) == 0,
             "frame_budget_ms 0: level 0");
    json_decref(h);
    if (h)
        sc_client_msg_free(&m);
    sv_send(c, "{\"type\":\"get\",\"id\":21}");
    h = sv_expect(c, "state");
    TU_CHECK(h && json_integer_value(json_object_get(h, "frame_budget_ms")) == 0,
             "the state has the session's frame_budget_ms");
    json_decref(h);
    expect_error(c, "frame_budget_ms range", "{\"type\":\"set\",\"frame_budget_ms\":-1}",
                 "bad_field", "set: 'frame_budget_ms' must be an integer 0..60000");
    sc_client_destroy(&c);
    stop(&r);
}

/* docs/protocol.md's set section names every member of the table, in its
 * text and its example, and no other. */
static void check_set_docs(void)
{
    char path[4096], *doc, *sec, *end, *ex, *ex_end;
    const char *src = getenv("SC_SOURCE_DIR") ? getenv("SC_SOURCE_DIR") : ".";
    FILE *f;
    long n;
    snprintf(path, sizeof path, "%s/docs/protocol.md", src);
    f = fopen(path, "rb");
    TU_CHECK(f != NULL, "%s", path);
    if (!f)
        return;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    rewind(f);
    doc = calloc(1, (size_t)n + 1);
    if (doc && fread(doc, 1, (size_t)n, f) == (size_t)n &&
        (sec = strstr(doc, "### `set`")) && (end = strstr(sec + 4, "\n### ")) &&
        (ex = strstr(sec, "```json")) && (ex_end = strstr(ex + 7, "```")) && ex_end < end) {
        json_t *example;
        const char *key;
        json_t *v;
        *end = '\0';
        *ex_end = '\0';
        example = json_loads(ex + 7, 0, NULL);
        TU_CHECK(example != NULL, "the set example is not JSON");
        for (int i = 0; sc_srv_set_member(i); i++) {
            char quoted[64];
            snprintf(quoted, sizeof quoted, "`%s`", sc_srv_set_member(i));
            TU_CHECK(strstr(ex_end + 3, quoted) != NULL, "protocol.md: set: no %s", quoted);
            TU_CHECK(json_object_get(example, sc_srv_set_member(i)) != NULL,
                     "protocol.md: the set example lacks \"%s\"", sc_srv_set_member(i));
        }
        json_object_foreach(example, key, v) {
            int known = !strcmp(key, "type") || !strcmp(key, "id");
            for (int i = 0; sc_srv_set_member(i); i++)
                known |= !strcmp(key, sc_srv_set_member(i));
            TU_CHECK(known, "protocol.md: the set example has \"%s\", not a member", key);
        }
        json_decref(example);
    } else {
        TU_CHECK(0, "%s: no set section with a JSON example", path);
    }
    free(doc);
    fclose(f);
}

int main(void)
{
    running r;
    sc_server_options o = {0};
    check_set_docs();
    make_data();
    o.data_dir = g_data;
    o.max_message = 8192;
    o.max_upload = 1 << 20;
    o.still_ms = 100;
    if (start(&r, &o))
        return 1;
    check_hello(&r);
    check_open_and_frame(&r);
    check_errors(&r);
    check_upload(&r);
    check_hostile_nrrd(&r);
    check_mutations(&r);
    check_token(&r);
    check_many(&r);
    check_slow_client(&r);
    stop(&r);
    check_busy_and_shutdown();
    check_lod_rule();
    check_lod(1);
    check_lod(0);
    return tu_exit_status();
}
