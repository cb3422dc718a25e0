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
 *   args WORD... (space-separated: a command line walked by sc_option_parse
 *   over a table with every value parser; its --size, --zoom, --view,
 *   --pan and --engine then become the frame's, as shearcast render does)
 * and any other line is taken whole as a --set argument.  The end of the
 * input is a commit and a render. */
#include <math.h>
#include <stddef.h>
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

/* The MPI engines need mpirun: the serial one instead. */
static sc_engine local_engine(sc_engine e)
{
    return sc_engine_class_get(e)->flags & SC_ENGINE_DISTRIBUTED ? SC_ENGINE_SERIAL : e;
}

/* The args line: a table with every kind of option. */
typedef struct fuzz_args {
    int size[2], count, flag, format;
    double zoom, pan[2];
    size_t bytes;
    int64_t offset;
    const char *name;
    sc_view view;
    sc_engine engine;
    sc_option_list sets;
    int operands;
} fuzz_args;

static const sc_enum_item formats[] = {{"table", "t"}, {"json", "j"}, {NULL}};

#define FA(f) offsetof(fuzz_args, f)
static const sc_option arg_table[] = {
    {{"size", "WxH", .offset = FA(size), .def.s = "16x12", .min = 1, .max = 64},
     .metavar = "WxH", .parse = sc_option_wxh},
    {{"count", "N", SC_PARAM_INT, FA(count), {.i = 1}, 1, 100}, .metavar = "N"},
    {{"flag", "a flag", SC_PARAM_BOOL, FA(flag)}},
    {{"format", "optional", SC_PARAM_ENUM, FA(format), {.i = -1}, .items = formats},
     .metavar = "[table|json]", .flags = SC_OPTION_OPTIONAL, .implicit = "table"},
    {{"zoom", "Z", .offset = FA(zoom)}, .metavar = "Z", .parse = sc_option_positive},
    {{"pan", "X,Y", .offset = FA(pan), .def.s = "0,0"}, .metavar = "X,Y",
     .parse = sc_option_pair},
    {{"bytes", "SIZE", .offset = FA(bytes), .min = 1}, .metavar = "SIZE",
     .parse = sc_option_bytes},
    {{"offset", "BYTES", .offset = FA(offset)}, .metavar = "BYTES",
     .parse = sc_option_offset},
    {{"name", "NAME", SC_PARAM_STRING, FA(name)}, .metavar = "NAME", .short_name = 'n'},
    {{"view", "AZ,EL,ROLL", .offset = FA(view)}, .metavar = "AZ,EL,ROLL",
     .parse = sc_option_view},
    {{"engine", "E", .offset = FA(engine), .def.s = "serial"}, .metavar = "E",
     .parse = sc_option_engine},
    {{"set", "H.P=V", .offset = FA(sets)}, .metavar = "H.P=V", .parse = sc_option_append},
    {{NULL}}};

static int count_operand(sc_context *ctx, void *user, const char *arg)
{
    ((fuzz_args *)user)->operands++;
    return SC_OK;
}

static int parse_args(sc_context *ctx, char *line, sc_render_options *ro)
{
    fuzz_args a = {0};
    const sc_option_group groups[] = {{NULL, arg_table, &a}, {NULL}};
    char *argv[MAX_LINES] = {"args"}, *save = NULL;
    int argc = 1, help = 0, rc;
    for (char *w = strtok_r(line, " ", &save); w && argc < MAX_LINES;
         w = strtok_r(NULL, " ", &save))
        argv[argc++] = w;
    if (sc_option_defaults(ctx, groups))
        fuzz_fail("option defaults: %s", ctx->msg);
    rc = sc_option_parse(ctx, "args", argc, argv, groups, count_operand, &a, &help);
    if (rc != SC_OK && (!ctx->code || !ctx->msg[0] || strchr(ctx->msg, '\n')))
        fuzz_fail("sc_option_parse failed (%d) without a one-line message", rc);
    if (rc == SC_OK) {
        if (a.size[0] < 1 || a.size[0] > 64 || a.size[1] < 1 || a.size[1] > 64 ||
            a.count < 1 || a.count > 100 || !(a.zoom == 0 || a.zoom > 0) ||
            !isfinite(a.pan[0]) || !isfinite(a.pan[1]) || a.offset < 0 ||
            (unsigned)a.engine >= SC_ENGINE_COUNT || a.sets.n > argc)
            fuzz_fail("sc_option_parse accepted a value outside its table's range");
        ro->width = a.size[0];
        ro->height = a.size[1];
        ro->zoom = a.zoom;
        ro->view.az = a.view.az;
        ro->view.el = a.view.el;
        ro->view.roll = a.view.roll;
        ro->view.pan[0] = a.pan[0];
        ro->view.pan[1] = a.pan[1];
        ro->engine = local_engine(a.engine);
    }
    if (help) {
        char *text = sc_option_help(groups);
        if (!text)
            fuzz_fail("sc_option_help: out of memory");
        free(text);
    }
    sc_option_list_free(&a.sets);
    return rc;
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
                ro.engine = local_engine(e);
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
        } else if (IS("args")) {
            rc = parse_args(&ctx, arg, &ro);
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
