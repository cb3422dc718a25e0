/* shearcast client: the paper's RaycastMaspar module from a script.  It
 * connects to a render server (or launches one and reads the URL it
 * prints), opens or uploads a volume, sets the same options as shearcast
 * render, and saves the server's still frames in the format -o names, as
 * render does (sc_image_format_of, sc_image_write): a PNG is the bytes the
 * server sent, unchanged; a JPEG or WebP is made from them.  --latency
 * measures interaction latency. */
#define _DEFAULT_SOURCE
#include <jansson.h>
#include <math.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <shearcast/client.h>
#include "cli.h"

static const char client_head[] =
    "usage: shearcast client URL|--launch COMMAND [options] -o OUT.png|OUT.jpg|OUT.webp\n"
    "\n"
    "URL is what shearcast serve printed (http://HOST:PORT/?token=T).\n"
    "The camera, image and pipeline options are shearcast render's; those\n"
    "not given keep the session's (the server's defaults).\n\n";

typedef struct client_args {
    cli_operand url;           /* URL */
    const char *cmd, *open, *up, *raw, *out;
    cli_frame f;
    int timings, latency, timeout;
    sc_write_options wopt;     /* --quality (0: not given) */
} client_args;

#define C(f) offsetof(client_args, f)
static const sc_option client_options[] = {
    {{"launch", "start the server with sh -c COMMAND (e.g. through\n"
      "ssh or mpirun), read the URL from its first line,\n"
      "stop it (SIGTERM) at the end", SC_PARAM_STRING, C(cmd)},
     .metavar = "COMMAND"},
    {{"open", "a volume of the server's data directory, or\n"
      "demo[:NAME[:N]]", SC_PARAM_STRING, C(open)}, .metavar = "NAME"},
    {{"upload", "send a local volume file (.nii .nii.gz .nrrd .den,\n"
      "or raw with --raw)", SC_PARAM_STRING, C(up)}, .metavar = "FILE"},
    {{"raw", "NXxNYxNZ:TYPE[:ENDIAN] of a raw volume", SC_PARAM_STRING, C(raw)},
     .metavar = "SPEC"},
    {{"output", "the still frame, in the format its extension\n"
      "names (.png: the server's bytes; .jpg .jpeg .webp);\n"
      "with several --view, FILE-0.EXT, FILE-1.EXT, ... or\n"
      "a frame pattern (frames/%03d.png)", SC_PARAM_STRING, C(out)},
     .metavar = "FILE", .short_name = 'o'},
    {{"quality", "JPEG quality 1..100 (default 90); WebP: lossy at\n"
      "that quality (default lossless)", SC_PARAM_INT, C(wopt.quality), {.i = 0}, 1,
      100}, .metavar = "Q"},
    {{NULL}}};
static const sc_option client_run_options[] = {
    {{"timings", "print each frame's timings (JSON, one line each)", SC_PARAM_BOOL,
      C(timings)}},
    {{"latency", "instead of saving: N camera changes, each timed\n"
      "from sending to the decoded frame, for JPEG\n"
      "(interactive) and PNG (still) frames; prints the\n"
      "median and the 95th percentile", SC_PARAM_INT, C(latency), {.i = 0}, 1,
      100000}, .metavar = "N"},
    {{"timeout", "seconds to wait for any answer (default 60)", SC_PARAM_INT,
      C(timeout), {.i = 60}, 1, 100000}, .metavar = "S"},
    {{NULL}}};

typedef struct client_run {
    sc_client *c;
    int timeout_ms;
    int next_id;
    int acks;              /* the server's hello offers flow control */
} client_run;

static int send_json(sc_context *ctx, client_run *r, json_t *o)
{
    char *t = json_dumps(o, JSON_COMPACT);
    int rc;
    json_decref(o);
    if (!t)
        return sc_error(ctx, SC_ENOMEM, "client: out of memory");
    rc = sc_client_send(ctx, r->c, t, strlen(t), 0);
    free(t);
    if (rc) {
        /* closed: an error the server sent before its close says why
         * (under MPI, "rank_lost"); the messages before it are moot */
        sc_context lc = {0};
        sc_client_msg m;
        while (!sc_client_recv(&lc, r->c, 0, &m)) {
            json_t *e = m.binary ? NULL : json_loadb((const char *)m.data, m.len, 0, NULL);
            sc_client_msg_free(&m);
            const char *type = json_string_value(json_object_get(e, "type"));
            if (type && !strcmp(type, "error")) {
                rc = sc_error(ctx, SC_EINVAL, "server: %s: %s",
                              json_string_value(json_object_get(e, "code")),
                              json_string_value(json_object_get(e, "message")));
                json_decref(e);
                break;
            }
            json_decref(e);
        }
    }
    return rc;
}

/* Acknowledges a frame that has been dealt with (docs/protocol.md, "Flow
 * control"), if the server takes acks. */
static int ack_frame(sc_context *ctx, client_run *r, json_t *hdr)
{
    json_t *seq = json_object_get(hdr, "seq");
    if (!r->acks || !json_is_integer(seq))
        return SC_OK;
    return send_json(ctx, r, json_pack("{s:s, s:O}", "type", "ack", "seq", seq));
}

/* Waits for the message that answers request id: a frame whose header has
 * that id (and, if want_still, quality "still"), or a text message of type
 * want_type with that id.  An error message with that id (or none) fails. */
static int wait_for(sc_context *ctx, client_run *r, int id, const char *want_type,
                    int want_still, sc_client_msg *out, json_t **hdr_out)
{
    for (;;) {
        sc_client_msg m;
        json_t *o, *mid;
        if (sc_client_recv(ctx, r->c, r->timeout_ms, &m))
            return ctx->code;
        if (m.binary) {
            const char *h;
            size_t hl, il;
            const unsigned char *img;
            if (sc_client_frame(ctx, &m, &h, &hl, &img, &il)) {
                sc_client_msg_free(&m);
                return ctx->code;
            }
            o = json_loadb(h, hl, 0, NULL);
            mid = o ? json_object_get(o, "id") : NULL;
            if (!want_type && o && json_integer_value(mid) == id &&
                (!want_still || !strcmp(json_string_value(json_object_get(o, "quality")), "still"))) {
                *out = m;   /* the caller acknowledges it */
                *hdr_out = o;
                return SC_OK;
            }
            sc_client_msg_free(&m);
            if (o && ack_frame(ctx, r, o)) {   /* a frame passed over is done */
                json_decref(o);
                return ctx->code;
            }
            json_decref(o);
            continue;
        }
        o = json_loadb((const char *)m.data, m.len, 0, NULL);
        sc_client_msg_free(&m);
        if (!o)
            return sc_error(ctx, SC_EFORMAT, "client: the server sent invalid JSON");
        mid = json_object_get(o, "id");
        const char *type = json_string_value(json_object_get(o, "type"));
        if (type && !strcmp(type, "error") && (!mid || json_integer_value(mid) == id)) {
            sc_error(ctx, SC_EINVAL, "server: %s: %s",
                     json_string_value(json_object_get(o, "code")),
                     json_string_value(json_object_get(o, "message")));
            json_decref(o);
            return SC_EINVAL;
        }
        if (want_type && type && !strcmp(type, want_type) &&
            (!mid || json_integer_value(mid) == id)) {
            *hdr_out = o;
            return SC_OK;
        }
        json_decref(o);
    }
}

static int upload(sc_context *ctx, client_run *r, const char *path, const char *raw)
{
    FILE *f = fopen(path, "rb");
    struct stat st;
    json_t *o, *reply = NULL;
    sc_client_msg none;
    unsigned char *buf;
    size_t chunk;
    int id = ++r->next_id, rc;
    const char *base = strrchr(path, '/');
    if (!f || fstat(fileno(f), &st) || st.st_size < 1) {
        if (f)
            fclose(f);
        return sc_error(ctx, SC_EIO, "%s: cannot read (or empty)", path);
    }
    o = json_pack("{s:s, s:i, s:s, s:I}", "type", "upload", "id", id, "name",
                  base ? base + 1 : path, "bytes", (json_int_t)st.st_size);
    if (raw)
        json_object_set_new(o, "raw", json_string(raw));
    /* no preset: the pipeline as shearcast render starts it, so the same
     * options give render's picture */
    json_object_set_new(o, "preset", json_string("defaults"));
    if ((rc = send_json(ctx, r, o)) ||
        (rc = wait_for(ctx, r, id, "upload_ready", 0, &none, &reply))) {
        fclose(f);
        return rc;
    }
    chunk = (size_t)json_integer_value(json_object_get(reply, "chunk"));
    json_decref(reply);
    if (chunk < 1 || chunk > ((size_t)64 << 20))
        chunk = (size_t)1 << 20;
    buf = malloc(chunk);
    if (!buf) {
        fclose(f);
        return sc_error(ctx, SC_ENOMEM, "client: out of memory");
    }
    for (;;) {
        size_t n = fread(buf, 1, chunk, f);
        if (!n)
            break;
        if ((rc = sc_client_send(ctx, r->c, buf, n, 1)))
            break;
    }
    free(buf);
    fclose(f);
    return rc;
}

static int launch(sc_context *ctx, const char *cmd, pid_t *pid, char *url, size_t size)
{
    int fd[2];
    FILE *in;
    if (pipe(fd))
        return sc_error(ctx, SC_EIO, "--launch: pipe failed");
    *pid = fork();
    if (*pid < 0)
        return sc_error(ctx, SC_EIO, "--launch: fork failed");
    if (*pid == 0) {
        setpgid(0, 0);
        dup2(fd[1], 1);
        close(fd[0]);
        close(fd[1]);
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);
    }
    close(fd[1]);
    in = fdopen(fd[0], "r");
    if (!in || !fgets(url, (int)size, in)) {
        if (in)
            fclose(in);
        return sc_error(ctx, SC_EIO, "--launch '%s': the command printed no URL "
                        "(did it start shearcast serve?)", cmd);
    }
    fclose(in);   /* the server's later output goes nowhere */
    url[strcspn(url, "\r\n")] = '\0';
    return SC_OK;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* One series' numbers: n samples of ms (sorted here), and every sample in
 * the order measured (order: a copy before sorting). */
static void print_series(const char *label, double *ms, const double *order, int n)
{
    printf("\"%s\": {\"n\": %d", label, n);
    if (n > 0) {
        qsort(ms, (size_t)n, sizeof(double), cmp_double);
        int p95 = (int)ceil(0.95 * n) - 1;
        printf(", \"median_ms\": %.3f, \"p95_ms\": %.3f, \"min_ms\": %.3f, "
               "\"max_ms\": %.3f",
               n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]),
               ms[p95 < 0 ? 0 : p95], ms[0], ms[n - 1]);
    }
    printf(", \"samples_ms\": [");
    for (int i = 0; i < n; i++)
        printf("%s%.3f", i ? ", " : "", order[i]);
    printf("]}");
}

/* One set per sample, timed from send to the decoded frame.  When the
 * server fails or goes away mid-way, what was measured is still printed
 * (the series so far, and "error": the message), then the error. */
static int latency(sc_context *ctx, client_run *r, int n, json_t *base)
{
    double *ms[2], *order;
    const char *label[2] = {"jpeg", "png"};
    int rc = SC_OK, k, got = 0;
    ms[0] = calloc((size_t)n, sizeof(double));
    ms[1] = calloc((size_t)n, sizeof(double));
    order = calloc((size_t)n, sizeof(double));
    if (!ms[0] || !ms[1] || !order) {
        free(ms[0]);
        free(ms[1]);
        free(order);
        return sc_error(ctx, SC_ENOMEM, "client: out of memory");
    }
    printf("{\"latency\": {");
    for (k = 0; k < 2 && !rc; k++) {
        got = 0;
        for (int i = 0; i < n + 2; i++) {   /* 2 warm-up frames */
            json_t *o = json_deep_copy(base), *hdr = NULL;
            sc_client_msg m;
            sc_image *img = NULL;
            const char *h;
            size_t hl, il;
            const unsigned char *data;
            int id = ++r->next_id;
            json_object_set_new(o, "type", json_string("set"));
            json_object_set_new(o, "id", json_integer(id));
            json_object_set_new(o, "interactive", json_boolean(k == 0));
            json_object_set_new(o, "view", json_pack("[f,f,f]", 7.0 * i, 20.0, 0.0));
            uint64_t t0 = sc_now_ns();
            if ((rc = send_json(ctx, r, o)) ||
                (rc = wait_for(ctx, r, id, NULL, k == 1, &m, &hdr)))
                break;
            rc = sc_client_frame(ctx, &m, &h, &hl, &data, &il) ||
                 sc_image_decode(ctx, data, il, &img);
            double t = (double)(sc_now_ns() - t0) / 1e6;
            sc_image_destroy(&img);
            sc_client_msg_free(&m);
            if (!rc)
                rc = ack_frame(ctx, r, hdr);
            json_decref(hdr);
            if (rc)
                break;
            if (i >= 2) {
                ms[k][got] = order[got] = t;
                got++;
            }
        }
        if (k)
            printf(", ");
        print_series(label[k], ms[k], order, got);
    }
    if (rc) {
        json_t *e = json_string(ctx->msg);
        char *text = e ? json_dumps(e, JSON_ENCODE_ANY) : NULL;
        printf(", \"error\": %s", text ? text : "\"(not UTF-8)\"");
        free(text);
        json_decref(e);
        rc = ctx->code ? ctx->code : SC_EIO;
    }
    printf("}}\n");
    fflush(stdout);
    free(ms[0]);
    free(ms[1]);
    free(order);
    return rc;
}

/* The set message of what was given (the server keeps its defaults for
 * the rest) and the views, one [az, el, roll] each. */
static int client_set(sc_context *ctx, const cli_frame *f, json_t *set, json_t *views)
{
    static const sc_stage staged[] = {SC_RESAMPLE, SC_CLASSIFY, SC_SHADE, SC_WARP};
    json_t *handlers = json_object(), *params = json_object();
    double gain;
    if (f->size[0] > 0)
        json_object_set_new(set, "size", json_pack("[i,i]", f->size[0], f->size[1]));
    if (f->ro.zoom > 0)
        json_object_set_new(set, "zoom", json_real(f->ro.zoom));
    if (!isnan(f->ro.view.pan[0]))
        json_object_set_new(set, "pan", json_pack("[f,f]", f->ro.view.pan[0],
                                                  f->ro.view.pan[1]));
    if (!isnan(f->window[0]))
        json_object_set_new(set, "window", json_pack("[f,f]", f->window[0], f->window[1]));
    if (f->select[SC_INTEGRATE])
        json_object_set_new(set, "mode", json_string(f->select[SC_INTEGRATE]));
    if (f->tf)
        json_object_set_new(set, "tf", json_string(f->tf));
    if (f->ro.engine != SC_ENGINE_COUNT)
        json_object_set_new(set, "engine", json_string(sc_engine_name(f->ro.engine)));
    if (f->gain && sc_parse_numbers(f->gain, &gain, 1) != 1) {
        json_decref(handlers);
        json_decref(params);
        return sc_error(ctx, SC_EINVAL, "--gain '%s': expected a number", f->gain);
    }
    if (f->gain)
        json_object_set_new(set, "gain", json_real(gain));
    for (size_t k = 0; k < sizeof staged / sizeof staged[0]; k++)
        if (f->select[staged[k]])
            json_object_set_new(handlers, sc_stage_name(staged[k]),
                                json_string(f->select[staged[k]]));
    if (f->crop)
        json_object_set_new(params, "region.crop", json_string(f->crop));
    if (f->clips.n) {
        char clip[2048];
        if (cli_frame_clip_text(ctx, f, clip, sizeof clip)) {
            json_decref(handlers);
            json_decref(params);
            return ctx->code;
        }
        json_object_set_new(params, "region.clip", json_string(clip));
    }
    for (int i = 0; i < f->sets.n; i++) {
        const char *v = f->sets.v[i], *eq = strchr(v, '=');
        char key[256];
        if (!eq || eq == v) {
            json_decref(handlers);
            json_decref(params);
            return sc_error(ctx, SC_EINVAL, "--set '%s': expected "
                            "HANDLER.PARAM=VALUE", v);
        }
        snprintf(key, sizeof key, "%.*s", (int)(eq - v), v);
        json_object_set_new(params, key, json_string(eq + 1));
    }
    json_object_set_new(set, "handlers", handlers);
    json_object_set_new(set, "params", params);
    if (!json_object_size(handlers))
        json_object_del(set, "handlers");
    if (!json_object_size(params))
        json_object_del(set, "params");
    for (int i = 0; i < f->views.n; i++) {
        sc_view v;
        sc_view_parse(ctx, f->views.v[i], &v);   /* checked when given */
        json_array_append_new(views, json_pack("[f,f,f]", v.az, v.el, v.roll));
    }
    return SC_OK;
}

/* Frame k's file of -o out: out itself for one view, the pattern's k-th
 * name, else out with "-K" before its extension. */
static int frame_file(sc_context *ctx, const char *out, int pattern, size_t k, size_t n,
                      char *path, size_t size)
{
    if (pattern)
        return sc_frame_path(ctx, out, (int)k, path, size);
    if (n == 1) {
        snprintf(path, size, "%s", out);
        return SC_OK;
    }
    const char *slash = strrchr(out, '/'), *dot = strrchr(slash ? slash + 1 : out, '.');
    int cut = dot ? (int)(dot - out) : (int)strlen(out);
    if ((size_t)snprintf(path, size, "%.*s-%zu%s", cut, out, k, dot ? dot : "") >= size)
        return sc_error(ctx, SC_ELIMIT, "%s: frame %zu's name longer than %zu bytes", out, k,
                        size - 1);
    return SC_OK;
}

/* The server's still (PNG bytes) as path: those bytes for a PNG, else
 * decoded and written in path's format. */
static int save_frame(sc_context *ctx, const char *path, sc_image_format fmt,
                      const sc_write_options *wopt, const unsigned char *png, size_t len)
{
    sc_image *img = NULL;
    int rc;
    if (fmt == SC_IMAGE_PNG)
        return sc_image_write_bytes(ctx, path, "PNG", png, len);
    if (sc_image_decode(ctx, png, len, &img))
        return sc_error_prefix(ctx, "client: the server's frame");
    rc = sc_image_write(ctx, path, img, wopt);
    sc_image_destroy(&img);
    return rc;
}

int cli_client(int argc, char **argv)
{
    sc_context ctx = {0};
    client_args a = {.url = {"client", "URL", NULL}};
    const sc_option_group groups[] = {
        {NULL, client_options, &a}, {NULL, cli_frame_options, &a.f},
        {NULL, client_run_options, &a}, {NULL}};
    client_run r = {NULL, 60000, 0};
    const char *url, *cmd, *open, *up, *raw, *out;
    json_t *set = json_object(), *views = json_array();
    char launched_url[1024];
    pid_t pid = -1;
    int status, timings, lat, pattern = 0;
    sc_image_format fmt = SC_IMAGE_PNG;

    if (!set || !views)
        return CLI_FAIL;
    /* the client sends only what was given: its own defaults, none for
     * the frame (the server keeps the session's) */
    cli_frame_init(&a.f);
    status = sc_option_defaults(&ctx, groups + 2) ? cli_report(&ctx)
             : cli_options_given("client", argc, argv, groups, cli_one_operand, &a.url,
                                 client_head, cli_print_engines);
    if (status != CLI_GO)
        goto out;
    status = CLI_BAD;
    url = a.url.value;
    cmd = a.cmd;
    open = a.open;
    up = a.up;
    raw = a.raw;
    out = a.out;
    timings = a.timings;
    lat = a.latency;
    r.timeout_ms = a.timeout * 1000;
    if (client_set(&ctx, &a.f, set, views))
        goto report;
    if (!url == !cmd) {
        cli_usage_error("client: give the server's URL or --launch COMMAND (one of them)");
        goto out;
    }
    if (!open == !up) {
        cli_usage_error("client: give --open NAME or --upload FILE (one of them)");
        goto out;
    }
    if (!out && !lat) {
        cli_usage_error("client: no output: give -o OUT.png (or --latency N)");
        goto out;
    }
    /* the format and the names, checked before connecting */
    if (out && (sc_image_format_of(&ctx, out, &fmt) ||
                sc_write_options_check(&ctx, out, fmt, &a.wopt) ||
                sc_frame_pattern(&ctx, out, &pattern)))
        goto report;

    if (cmd) {
        if (launch(&ctx, cmd, &pid, launched_url, sizeof launched_url))
            goto report;
        url = launched_url;
    }
    if (sc_client_connect(&ctx, url, r.timeout_ms, &r.c))
        goto report;
    {
        sc_client_msg none;
        json_t *hello = NULL;
        /* the hello (id-less) comes first */
        if (wait_for(&ctx, &r, 0, "hello", 0, &none, &hello))
            goto report;
        r.acks = json_is_true(json_object_get(json_object_get(hello, "flow"), "ack"));
        json_decref(hello);
    }
    if (up) {
        if (upload(&ctx, &r, up, raw))
            goto report;
    } else {
        json_t *o = json_pack("{s:s, s:i, s:s}", "type", "open", "id", ++r.next_id,
                              "name", open);
        if (raw)
            json_object_set_new(o, "raw", json_string(raw));
        json_object_set_new(o, "preset", json_string("defaults"));   /* as in upload */
        if (send_json(&ctx, &r, o))
            goto report;
    }
    {
        sc_client_msg none;
        json_t *vol = NULL;
        if (wait_for(&ctx, &r, r.next_id, "volume", 0, &none, &vol))
            goto report;
        json_decref(vol);
    }
    if (lat) {
        if (latency(&ctx, &r, lat, set))
            goto report;
        status = CLI_OK;
        goto out;
    }
    if (!json_array_size(views))
        json_array_append_new(views, json_pack("[f,f,f]", 0.0, 0.0, 0.0));
    for (size_t k = 0; k < json_array_size(views); k++) {
        json_t *o = json_deep_copy(set), *hdr = NULL;
        sc_client_msg m;
        const char *h;
        size_t hl, il;
        const unsigned char *img;
        char path[4096];
        int id = ++r.next_id;
        json_object_set_new(o, "type", json_string("set"));
        json_object_set_new(o, "id", json_integer(id));
        json_object_set_new(o, "interactive", json_false());
        json_object_set(o, "view", json_array_get(views, k));
        if (send_json(&ctx, &r, o) || wait_for(&ctx, &r, id, NULL, 1, &m, &hdr))
            goto report;
        sc_client_frame(&ctx, &m, &h, &hl, &img, &il);
        if (frame_file(&ctx, out, pattern, k, json_array_size(views), path, sizeof path) ||
            save_frame(&ctx, path, fmt, &a.wopt, img, il)) {
            sc_client_msg_free(&m);
            json_decref(hdr);
            goto report;
        }
        if (timings) {
            char *t = json_dumps(json_object_get(hdr, "timings"), JSON_COMPACT);
            printf("%s\n", t ? t : "{}");
            free(t);
        }
        sc_client_msg_free(&m);
        if (ack_frame(&ctx, &r, hdr)) {
            json_decref(hdr);
            goto report;
        }
        json_decref(hdr);
    }
    status = CLI_OK;
    goto out;
report:
    status = cli_report(&ctx);
out:
    sc_client_destroy(&r.c);
    if (pid > 0) {
        kill(-pid, SIGTERM);
        waitpid(pid, NULL, 0);
    }
    json_decref(set);
    json_decref(views);
    cli_frame_free(&a.f);
    return status;
}
