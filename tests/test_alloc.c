/* Allocation failure: the N-th allocation of the library fails
 * (sc_alloc_fail_at, src/core/alloc.c), for every N over
 *  - loads of each format (NIfTI, NIfTI gz, NRRD raw/gzip/ascii, .den, raw,
 *    a phantom),
 *  - a render with every shear-warp engine and the ray caster, in each of
 *    mip / ea+phong, and a pipeline's handler and parameter changes,
 *  - a PNG and a JPEG encoding,
 *  - the level of detail: a downsampled copy and a coarse render through
 *    a pipeline of its own (sc_pipeline_copy),
 *  - one server session without a network (src/server/offline.c): hello,
 *    open, sets, a render, a histogram, an upload, a bad message.
 * Each failure must be an error with a message (the function returns
 * non-zero, *out stays NULL), leak nothing (the ASan build's
 * LeakSanitizer checks at exit), and leave the context usable: the same
 * pipeline then renders the same bytes as a render that never failed.
 * N runs until the operation needs no more allocations than N - 1. */
#define _GNU_SOURCE   /* memmem */
#include <shearcast/shearcast.h>
#include "core/alloc.h"
#include "server/internal.h"
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N_MAX 100000   /* a walk that never ends is a failure */

static void write_bytes(const char *path, const void *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    TU_CHECK(f && fwrite(b, 1, n, f) == n, "cannot write %s", path);
    if (f)
        fclose(f);
}

/* Writes the header text, then n bytes of data, into path. */
static void write_headed(const char *path, const char *hdr, const void *data,
                         size_t n)
{
    size_t hl = strlen(hdr);
    unsigned char *b = malloc(hl + n);
    memcpy(b, hdr, hl);
    memcpy(b + hl, data, n);
    write_bytes(path, b, hl + n);
    free(b);
}

/* Walks N over one load. Returns the allocations a good load makes. */
static long walk_load(const char *label, const char *path, const sc_load_options *o)
{
    sc_context ctx = {0};
    sc_volume *v = NULL;
    long n, made = 0;
    for (n = 1; n < N_MAX; n++) {
        int rc;
        sc_alloc_fail_at(n);
        rc = sc_volume_load(&ctx, path, o, &v);
        made = sc_alloc_fail_at(0);
        if (rc == SC_OK) {
            TU_CHECK(v != NULL, "%s: OK without a volume", label);
            sc_volume_destroy(&v);
            if (made < n)
                break;   /* the N-th allocation never came: all passed */
            TU_CHECK(0, "%s: allocation %ld failed but the load succeeded", label, n);
            continue;
        }
        TU_CHECK(v == NULL, "%s: N=%ld: *out set on failure", label, n);
        TU_CHECK(ctx.msg[0] && ctx.code == rc, "%s: N=%ld: failure %d without a "
                 "message", label, n, rc);
        sc_error_clear(&ctx);
    }
    TU_CHECK(n < N_MAX, "%s: the walk did not end", label);
    /* the context stays usable */
    TU_CHECK(sc_volume_load(&ctx, path, o, &v) == SC_OK, "%s: after the walk: %s",
             label, ctx.msg);
    sc_volume_destroy(&v);
    printf("  load %-12s %4ld allocations, each failure an error\n", label, n - 1);
    return n - 1;
}

static int same_image(const sc_image *a, const sc_image *b)
{
    return a && b && a->width == b->width && a->height == b->height &&
           !memcmp(a->px, b->px, sizeof(float) * 3 * (size_t)a->width * a->height);
}

/* Walks N over a render with a fresh pipeline for spec; the reference is a
 * render that never failed. */
static void walk_render(const char *label, const sc_volume *vol,
                        const tu_render_spec *spec)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *ref = NULL, *img = NULL;
    sc_render_options ro = {0};
    long n;
    int failures = 0;

    if (tu_render(&ctx, vol, spec, &ref, NULL) != SC_OK) {
        TU_CHECK(0, "%s: reference render: %s", label, ctx.msg);
        return;
    }
    ro.engine = spec->engine;
    ro.width = spec->width;
    ro.height = spec->height;
    ro.view = spec->view;
    ro.threads = 2;
    for (n = 1; n < N_MAX; n++) {
        int rc;
        long made;
        if (!p && tu_pipeline(&ctx, spec, &p) != SC_OK) {
            TU_CHECK(0, "%s: pipeline: %s", label, ctx.msg);
            break;
        }
        sc_alloc_fail_at(n);
        rc = sc_render(&ctx, vol, p, &ro, &img, NULL);
        made = sc_alloc_fail_at(0);
        if (rc == SC_OK && made < n)
            break;
        if (rc == SC_OK) {
            TU_CHECK(0, "%s: allocation %ld failed but the render succeeded", label, n);
            continue;
        }
        failures++;
        TU_CHECK(ctx.msg[0] && ctx.code == rc, "%s: N=%ld: failure %d without a "
                 "message", label, n, rc);
        sc_error_clear(&ctx);
        /* the same pipeline renders the same picture right after */
        rc = sc_render(&ctx, vol, p, &ro, &img, NULL);
        TU_CHECK(rc == SC_OK && same_image(img, ref), "%s: N=%ld: the render "
                 "after the failure differs (%s)", label, n, rc ? ctx.msg : "pixels");
        /* a new pipeline for the next N: its caches start empty again */
        sc_pipeline_destroy(&p);
        sc_image_destroy(&img);
    }
    TU_CHECK(n < N_MAX, "%s: the walk did not end", label);
    TU_CHECK(same_image(img, ref), "%s: the last render differs", label);
    printf("  render %-22s %4ld allocations, %d failures handled\n", label, n - 1,
           failures);
    sc_pipeline_destroy(&p);
    sc_image_destroy(&img);
    sc_image_destroy(&ref);
}

/* Walks N over building a pipeline (handlers, parameters, a preset, the
 * commit): each failure is an error with a message and leaks nothing. */
static void walk_pipeline(void)
{
    static const char *const args[] = {"phong.specular=0.4", "lut.colormap=bone",
                                       "ea.termination=0.995", NULL};
    long n;
    for (n = 1; n < N_MAX; n++) {
        sc_context ctx = {0};
        sc_pipeline *p = NULL;
        int rc = SC_OK;
        long made;
        sc_alloc_fail_at(n);
        rc = sc_pipeline_create(&ctx, &p);
        if (rc == SC_OK)
            rc = sc_pipeline_select(&ctx, p, SC_INTEGRATE, "ea");
        if (rc == SC_OK)
            rc = sc_pipeline_select(&ctx, p, SC_SHADE, "phong");
        if (rc == SC_OK)
            rc = sc_pipeline_select(&ctx, p, SC_CLASSIFY, "lut");
        for (int i = 0; rc == SC_OK && args[i]; i++)
            rc = sc_pipeline_set_arg(&ctx, p, args[i]);
        if (rc == SC_OK)
            rc = sc_pipeline_apply_tf(&ctx, p, "mr-default");
        if (rc == SC_OK)
            rc = sc_pipeline_commit(&ctx, p);
        made = sc_alloc_fail_at(0);
        if (rc != SC_OK)
            TU_CHECK(ctx.msg[0], "pipeline N=%ld: failure %d without a message", n, rc);
        TU_CHECK(rc != SC_OK || p, "pipeline N=%ld: OK without a pipeline", n);
        if (rc == SC_OK)
            TU_CHECK(made < n, "pipeline: allocation %ld failed unnoticed", n);
        sc_pipeline_destroy(&p);
        if (rc == SC_OK && made < n)
            break;
    }
    TU_CHECK(n < N_MAX, "pipeline: the walk did not end");
    printf("  pipeline edits   %4ld allocations\n", n - 1);
}

/* Walks N over a saved session (include/shearcast/state.h): capturing a
 * pipeline, the document, parsing it back and staging it on a pipeline;
 * the document of the walk's end is the one a never failing walk makes. */
static void walk_state(void)
{
    sc_context ctx = {0};
    sc_pipeline *src = NULL;
    char *want = NULL;
    long n;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &src));
    TU_OK(&ctx, sc_pipeline_select(&ctx, src, SC_SHADE, "phong"));
    TU_OK(&ctx, sc_pipeline_set_arg(&ctx, src, "region.crop=1,10,0,9,2,8"));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, src));
    for (n = 1; n < N_MAX; n++) {
        sc_state *st = NULL, *back = NULL;
        sc_pipeline *dst = NULL;
        char *text = NULL, *again = NULL;
        long made;
        int rc;
        sc_error_clear(&ctx);
        sc_alloc_fail_at(n);
        rc = sc_state_create(&ctx, &st);
        if (rc == SC_OK)
            rc = sc_state_set_string(&ctx, &st->volume, "demo:shepp-logan:24");
        if (rc == SC_OK)
            rc = sc_state_capture(&ctx, st, src);
        if (rc == SC_OK)
            rc = sc_state_format(&ctx, st, NULL, &text);
        if (rc == SC_OK)
            rc = sc_state_parse(&ctx, "s.json", text, strlen(text), NULL, &back);
        if (rc == SC_OK)
            rc = sc_pipeline_create(&ctx, &dst);
        if (rc == SC_OK)
            rc = sc_state_apply(&ctx, back, dst, "s.json");
        if (rc == SC_OK)
            rc = sc_pipeline_commit(&ctx, dst);
        if (rc == SC_OK)
            rc = sc_state_capture(&ctx, back, dst);
        if (rc == SC_OK)
            rc = sc_state_format(&ctx, back, NULL, &again);
        made = sc_alloc_fail_at(0);
        if (rc != SC_OK)
            TU_CHECK(ctx.msg[0], "state N=%ld: failure %d without a message", n, rc);
        else
            TU_CHECK(!strcmp(text, again), "state: the document read back and saved "
                     "again differs");
        if (!want && rc == SC_OK && made < n)
            want = again, again = NULL;
        free(text);
        free(again);
        sc_state_destroy(&st);
        sc_state_destroy(&back);
        sc_pipeline_destroy(&dst);
        if (rc == SC_OK && made < n)
            break;
    }
    TU_CHECK(n < N_MAX, "state: the walk did not end");
    TU_CHECK(want && strstr(want, "\"region.crop\": \"1,10,0,9,2,8\""),
             "state: the document lacks the crop");
    free(want);
    sc_pipeline_destroy(&src);
    printf("  saved session    %4ld allocations\n", n - 1);
}

/* Walks N over the level of detail: sc_volume_downsample, a pipeline for
 * the copy and sc_render_coarse (which copies p into it); the reference is
 * the same never failing. */
static void walk_coarse(const sc_volume *vol)
{
    static const char *const params[] = {"ea.termination=0.995", NULL};
    tu_render_spec spec = {.engine = SC_ENGINE_THREADS, .mode = "ea", .shade = "phong",
                           .params = params, .view = {30, 20, 0}, .width = 40, .height = 32};
    sc_context ctx = {0};
    sc_pipeline *p = NULL, *pc = NULL;
    sc_volume *d = NULL;
    sc_image *ref = NULL, *img = NULL;
    sc_render_options ro = {0};
    long n;
    int failures = 0;
    ro.engine = spec.engine;
    ro.width = spec.width;
    ro.height = spec.height;
    ro.view = spec.view;
    ro.threads = 2;
    if (tu_pipeline(&ctx, &spec, &p) || sc_volume_downsample(&ctx, vol, 0, &d) ||
        sc_pipeline_create(&ctx, &pc) ||
        sc_render_coarse(&ctx, vol, d, p, pc, &ro, &ref, NULL)) {
        TU_CHECK(0, "coarse: reference: %s", ctx.msg);
        goto out;
    }
    sc_volume_destroy(&d);
    sc_pipeline_destroy(&pc);
    for (n = 1; n < N_MAX; n++) {
        long made;
        int rc;
        sc_alloc_fail_at(n);
        rc = sc_volume_downsample(&ctx, vol, 0, &d);
        if (rc == SC_OK)
            rc = sc_pipeline_create(&ctx, &pc);
        if (rc == SC_OK)
            rc = sc_render_coarse(&ctx, vol, d, p, pc, &ro, &img, NULL);
        made = sc_alloc_fail_at(0);
        if (rc == SC_OK && made < n)
            break;
        if (rc == SC_OK) {
            TU_CHECK(0, "coarse: allocation %ld failed but the render succeeded", n);
        } else {
            failures++;
            TU_CHECK(ctx.msg[0] && ctx.code == rc, "coarse: N=%ld: failure %d without "
                     "a message", n, rc);
            sc_error_clear(&ctx);
        }
        sc_volume_destroy(&d);
        sc_pipeline_destroy(&pc);
        sc_image_destroy(&img);
    }
    TU_CHECK(n < N_MAX, "coarse: the walk did not end");
    TU_CHECK(same_image(img, ref), "coarse: the last render differs");
    printf("  coarse render    %4ld allocations, %d failures handled\n", n - 1, failures);
out:
    sc_volume_destroy(&d);
    sc_pipeline_destroy(&pc);
    sc_pipeline_destroy(&p);
    sc_image_destroy(&img);
    sc_image_destroy(&ref);
}

static void walk_encode(const sc_volume *vol)
{
    tu_render_spec spec = {0};
    sc_context ctx = {0};
    sc_image *img = NULL;
    spec.engine = SC_ENGINE_SERIAL;
    spec.width = spec.height = 48;
    if (tu_render(&ctx, vol, &spec, &img, NULL) != SC_OK)
        return;
    for (int kind = 0; kind < 2; kind++) {
        long n;
        for (n = 1; n < N_MAX; n++) {
            uint8_t *out = NULL;
            size_t len = 0;
            int rc;
            long made;
            sc_alloc_fail_at(n);
            rc = kind ? sc_jpeg_encode(&ctx, img, 80, &out, &len)
                      : sc_png_encode(&ctx, img, &out, &len);
            made = sc_alloc_fail_at(0);
            if (rc != SC_OK) {
                TU_CHECK(!out && ctx.msg[0], "%s N=%ld: failure without a message "
                         "or with output", kind ? "jpeg" : "png", n);
                sc_error_clear(&ctx);
            }
            free(out);
            if (rc == SC_OK && made < n)
                break;
        }
        printf("  encode %-4s        %4ld allocations\n", kind ? "jpeg" : "png", n - 1);
    }
    sc_image_destroy(&img);
}

/* One session's conversation; returns the number of frames and errors it
 * got (every message is freed). */
static void session_run(sc_server *srv, int *frames, int *errors)
{
    static const char *const msgs[] = {
        "{\"type\":\"set\",\"size\":[40,32]}",
        "{\"type\":\"open\",\"id\":1,\"name\":\"demo:shepp-logan:24\"}",
        "{\"type\":\"set\",\"id\":2,\"view\":[30,20,0],\"mode\":\"ea\","
        "\"tf\":\"mr-default\",\"handlers\":{\"shade\":\"phong\"}}",
        "{\"type\":\"render\",\"id\":3}",
        "{\"type\":\"histogram\",\"id\":4,\"bins\":64}",
        "{\"type\":\"get\",\"id\":5}",
        "{\"type\":\"set\",\"id\":6,\"mode\":\"glow\"}",
        "{\"type\":\"upload\",\"id\":7,\"name\":\"u.raw\",\"raw\":\"4x4x4:uint8\","
        "\"bytes\":64}",
        NULL};
    unsigned char vox[64];
    session *se = sc_srv_offline_session(srv);
    sc_msg *m;
    *frames = *errors = 0;
    if (!se)
        return;
    for (int i = 0; i < 64; i++)
        vox[i] = (unsigned char)(i * 3);
    for (int i = 0; msgs[i]; i++) {
        sc_srv_offline_text(se, msgs[i], strlen(msgs[i]));
        if (i == 1 || i == 3)
            sc_srv_offline_work(srv, 1);
    }
    sc_srv_offline_binary(se, vox, sizeof vox);
    sc_srv_offline_work(srv, 1);
    while ((m = sc_srv_offline_next(se))) {
        if (getenv("SC_ALLOC_VERBOSE"))
            printf("    %s %.*s\n", m->binary ? "binary" : "text",
                   m->binary ? 0 : (int)(m->len > 160 ? 160 : m->len),
                   (const char *)m->buf + LWS_PRE);
        if (m->binary)
            (*frames)++;
        else if (memmem(m->buf + LWS_PRE, m->len, "\"type\":\"error\"",
                        strlen("\"type\":\"error\"")))
            (*errors)++;
        free(m);
    }
    sc_srv_offline_close(se);
}

/* Walks N over a server and one session: a failure may cost a reply or a
 * frame (the client gets an error or nothing), never a crash or a leak,
 * and the server then serves a new session in full. */
static void walk_session(void)
{
    sc_server_options o = {0};
    int good_frames, good_errors;
    long n;
    o.max_upload = 1 << 20;
    o.max_volume = 16 << 20;
    o.still_ms = 0;
    o.workers = 1;
    {
        sc_context ctx = {0};
        sc_server *srv = NULL;
        TU_OK(&ctx, sc_srv_offline_create(&ctx, &o, &srv));
        if (!srv)
            return;
        session_run(srv, &good_frames, &good_errors);
        sc_server_destroy(&srv);
    }
    /* the newest frame only (latest wins), the one refused set */
    TU_CHECK(good_frames == 1 && good_errors == 1, "session: %d frames and %d "
             "errors without failures (expected 1 and 1)", good_frames, good_errors);
    for (n = 1; n < N_MAX; n++) {
        sc_context ctx = {0};
        sc_server *srv = NULL;
        int frames = 0, errors = 0, rc;
        long made;
        sc_alloc_fail_at(n);
        rc = sc_srv_offline_create(&ctx, &o, &srv);
        if (rc == SC_OK)
            session_run(srv, &frames, &errors);
        made = sc_alloc_fail_at(0);
        if (rc != SC_OK) {
            TU_CHECK(!srv && ctx.msg[0], "session N=%ld: create failed without a "
                     "message or left a server", n);
            continue;
        }
        /* the same server, nothing failing: a new session gets everything */
        session_run(srv, &frames, &errors);
        TU_CHECK(frames == good_frames && errors == good_errors, "session N=%ld: "
                 "after the failure a new session got %d frames, %d errors (expected "
                 "%d, %d)", n, frames, errors, good_frames, good_errors);
        sc_server_destroy(&srv);
        if (made < n)
            break;
    }
    TU_CHECK(n < N_MAX, "session: the walk did not end");
    printf("  server session   %4ld allocations, each failure survived\n", n - 1);
}

int main(void)
{
    char dir[4096], p[4200];
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    sc_load_options o = {0};

    tu_tmp_path(dir, sizeof dir, "alloc");
    tu_mkdir_p(dir);
    o.max_bytes = 64 << 20;

    /* Files of each format, from the library's own phantom. */
    TU_OK(&ctx, sc_phantom_create(&ctx, "shepp-logan", 24, 0, &vol));
    {
        size_t nb = sc_volume_bytes(vol);
        const unsigned char *d = vol->data;
        unsigned char *b = malloc(nb + 1024);
        /* NRRD raw, ascii; raw */
        snprintf(p, sizeof p, "%s/v.nrrd", dir);
        write_headed(p, "NRRD0004\ntype: uchar\ndimension: 3\n"
                     "sizes: 24 24 24\nspacings: 1 1 2\nencoding: raw\n\n", d, nb);
        walk_load("nrrd raw", p, &o);
        {
            size_t at = (size_t)snprintf((char *)b, nb + 1024, "NRRD0004\ntype: uchar\n"
                                         "dimension: 3\nsizes: 4 3 2\nencoding: ascii\n\n");
            for (int i = 0; i < 24; i++)
                at += (size_t)snprintf((char *)b + at, 8, "%d ", d[i]);
            snprintf(p, sizeof p, "%s/a.nrrd", dir);
            write_bytes(p, b, at);
            walk_load("nrrd ascii", p, &o);
        }
        {
            size_t gl;
            unsigned char *g = tu_gzip(d, nb, &gl);
            snprintf(p, sizeof p, "%s/g.nrrd", dir);
            write_headed(p, "NRRD0004\ntype: uchar\ndimension: 3\n"
                         "sizes: 24 24 24\nencoding: gzip\n\n", g, gl);
            walk_load("nrrd gzip", p, &o);
            free(g);
        }
        snprintf(p, sizeof p, "%s/v.raw", dir);
        write_bytes(p, d, nb);
        o.raw = "24x24x24:uint8";
        walk_load("raw", p, &o);
        o.raw = NULL;
        free(b);
    }
    walk_load("phantom", "demo:shepp-logan:24", &o);
    if (tu_brain_path()) {
        walk_load("nifti gz", tu_brain_path(), NULL);
    }
    {
        const char *den = "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den";
        FILE *f = fopen(den, "rb");
        if (f) {
            fclose(f);
            walk_load("den", den, &o);
        }
    }

    walk_pipeline();
    walk_state();
    {
        static const sc_engine engines[] = {SC_ENGINE_SERIAL, SC_ENGINE_THREADS,
                                            SC_ENGINE_GRID, SC_ENGINE_RAYCAST};
        for (size_t e = 0; e < sizeof engines / sizeof engines[0]; e++)
            for (int m = 0; m < 2; m++) {
                tu_render_spec spec = {0};
                char label[64];
                spec.engine = engines[e];
                spec.width = spec.height = 40;
                spec.view.az = 30;
                spec.view.el = 20;
                spec.mode = m ? "ea" : "mip";
                spec.shade = m ? "phong" : NULL;
                snprintf(label, sizeof label, "%s %s", sc_engine_name(engines[e]),
                         m ? "ea+phong" : "mip");
                walk_render(label, vol, &spec);
            }
    }
    walk_encode(vol);
    walk_coarse(vol);
    walk_session();
    sc_volume_destroy(&vol);
    return tu_exit_status();
}
