/* The option strings of `shearcast render` as the library parses them:
 * --set (sc_pipeline_set_arg), --tf (sc_pipeline_apply_tf), --view
 * (sc_view_parse), --pan and --window (sc_parse_numbers), --gain, --mode
 * and the handler selections, --engine (sc_engine_parse); then the
 * pipeline is committed and a small frame rendered, so values that parse
 * reach the handlers and engines.
 *
 * The input is lines, at most 64 of them, "WORD ARGUMENT":
 *   set H.P=V | tf SPEC | view AZ,EL,ROLL | pan X,Y | window LO,HI|auto
 *   gain G | mode NAME | select STAGE NAME | engine NAME | size WxH (1..64)
 *   zoom Z | step S (ray step, >= 0.01) | volume 0|1|2 | forbid (as the
 *   server: no file names) | commit | discard | render
 * and any other line is taken whole as a --set argument.  The end of the
 * input is a commit and a render. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/shearcast.h>
#include "fuzz.h"

#define MAX_LINES 64

static sc_volume *vols[3];

static void make_volumes(void)
{
    sc_context ctx = {0};
    const int64_t d[3] = {6, 5, 4};
    float *f;
    if (vols[0])
        return;
    if (sc_phantom_create(&ctx, "shepp-logan", 10, 0, &vols[0]) ||
        sc_phantom_create(&ctx, "marschner-lobb", 8, 0, &vols[1]) ||
        sc_volume_create(&ctx, d, SC_F32, 0, &vols[2]))
        fuzz_fail("volumes: %s", ctx.msg);
    /* awkward values and spacing: NaN, infinities, huge, tiny */
    f = vols[2]->data;
    for (int i = 0; i < 120; i++)
        f[i] = (float)(i % 7) * 0.5f - 1.0f;
    f[3] = NAN;
    f[17] = INFINITY;
    f[40] = -INFINITY;
    f[55] = 3e38f;
    f[70] = -1e-38f;
    vols[2]->spacing[0] = 1e-3;
    vols[2]->spacing[1] = 1e3;
    vols[2]->spacing[2] = 1.0;
    sc_volume_update_range(vols[2]);
}

static int stage_of(const char *name)
{
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (!strcmp(name, sc_stage_name((sc_stage)s)))
            return s;
    return -1;
}

static void need_message(const sc_context *ctx, int rc, const char *what)
{
    if (rc != SC_OK && (!ctx->code || !ctx->msg[0]))
        fuzz_fail("%s failed (%d) without a code and a message", what, rc);
}

static void render(sc_pipeline *p, const sc_volume *vol,
                   const sc_render_options *ro)
{
    sc_context ctx = {0};
    sc_image *img = NULL;
    int rc = sc_pipeline_commit(&ctx, p);
    need_message(&ctx, rc, "commit");
    if (rc)
        return;
    rc = sc_render(&ctx, vol, p, ro, &img, NULL);
    need_message(&ctx, rc, "render");
    if (fuzz_verbose())
        fprintf(stderr, "fuzz: render: %s\n", rc ? ctx.msg : "ok");
    if (rc == SC_OK) {
        uint8_t *png = NULL;
        size_t len;
        if (sc_png_encode(&ctx, img, &png, &len))
            fuzz_fail("png: %s", ctx.msg);
        free(png);
    }
    sc_image_destroy(&img);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_render_options ro = {0};
    const sc_volume *vol;
    char *text = fuzz_strndup(data, size), *line = text;
    int nlines = 0;

    make_volumes();
    vol = vols[0];
    if (sc_pipeline_create(&ctx, &p))
        fuzz_fail("sc_pipeline_create: %s", ctx.msg);
    ro.engine = SC_ENGINE_SERIAL;
    ro.width = 16;
    ro.height = 12;
    ro.threads = 2;
    while (line && nlines++ < MAX_LINES) {
        char *next = strchr(line, '\n'), *arg;
        int rc = SC_OK;
        const char *what = line;
        if (next)
            *next++ = '\0';
        memset(&ctx, 0, sizeof ctx);
        arg = strchr(line, ' ');
        arg = arg ? arg + 1 : line + strlen(line);
#define IS(w) (!strncmp(line, w " ", sizeof w) || !strcmp(line, w))
        if (!line[0]) {
            /* an empty line: nothing */
        } else if (IS("set")) {
            rc = sc_pipeline_set_arg(&ctx, p, arg);
        } else if (IS("tf")) {
            rc = sc_pipeline_apply_tf(&ctx, p, arg);
        } else if (IS("view")) {
            sc_view v = ro.view;
            rc = sc_view_parse(&ctx, arg, &v);
            if (rc == SC_OK) {
                if (!isfinite(v.az) || !isfinite(v.el) || !isfinite(v.roll))
                    fuzz_fail("view '%s' parsed to a non-finite angle", arg);
                ro.view.az = v.az;
                ro.view.el = v.el;
                ro.view.roll = v.roll;
            }
        } else if (IS("pan")) {
            double v[2];
            if (sc_parse_numbers(arg, v, 2) == 2) {
                ro.view.pan[0] = v[0];
                ro.view.pan[1] = v[1];
            }
        } else if (IS("window")) {
            double v[2] = {NAN, NAN};
            if (!strcmp(arg, "auto") || sc_parse_numbers(arg, v, 2) == 2)
                rc = sc_pipeline_set_window(&ctx, p, v[0], v[1]);
        } else if (IS("gain")) {
            rc = sc_pipeline_set(&ctx, p, "xray.gain", arg);
        } else if (IS("mode")) {
            rc = sc_pipeline_select(&ctx, p, SC_INTEGRATE, arg);
        } else if (IS("select")) {
            char *sp = strchr(arg, ' ');
            int st;
            if (sp) {
                *sp = '\0';
                if ((st = stage_of(arg)) >= 0)
                    rc = sc_pipeline_select(&ctx, p, (sc_stage)st, sp + 1);
            }
        } else if (IS("engine")) {
            sc_engine e;
            rc = sc_engine_parse(&ctx, arg, &e);
            if (rc == SC_OK) {
                if ((unsigned)e >= SC_ENGINE_COUNT)
                    fuzz_fail("engine '%s' parsed to %d", arg, (int)e);
                /* the MPI engines need mpirun: the serial one instead */
                ro.engine = sc_engine_class_get(e)->flags & SC_ENGINE_DISTRIBUTED
                                ? SC_ENGINE_SERIAL : e;
            }
        } else if (IS("size")) {
            int w, h;
            if (sscanf(arg, "%dx%d", &w, &h) == 2 && w >= 1 && w <= 64 &&
                h >= 1 && h <= 64) {
                ro.width = w;
                ro.height = h;
            }
        } else if (IS("zoom")) {
            double z = strtod(arg, NULL);
            if (isfinite(z))
                ro.zoom = z;
        } else if (IS("step")) {
            double s = strtod(arg, NULL);
            if (isfinite(s) && s >= 0.01)
                ro.ray_step = s;
        } else if (IS("volume")) {
            vol = vols[(unsigned)atoi(arg) % 3];
            sc_pipeline_drop_cache(p);
        } else if (IS("forbid")) {
            sc_pipeline_forbid_files(p, 1);
        } else if (IS("commit")) {
            rc = sc_pipeline_commit(&ctx, p);
        } else if (IS("discard")) {
            sc_pipeline_discard(p);
        } else if (IS("render")) {
            render(p, vol, &ro);
        } else {
            rc = sc_pipeline_set_arg(&ctx, p, line);
        }
#undef IS
        need_message(&ctx, rc, what);
        if (fuzz_verbose() && rc)
            fprintf(stderr, "fuzz: %s: %s\n", what, ctx.msg);
        line = next;
    }
    render(p, vol, &ro);
    sc_pipeline_destroy(&p);
    free(text);
    return 0;
}
