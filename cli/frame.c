/* The options shearcast render and shearcast client share (the camera, the
 * image size, the pipeline's shorthands) and the engines' own options:
 * one table each, so both commands parse and check them alike. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "cli.h"

/* --view is repeatable (the client saves one image per view); each is
 * checked when given. */
static int view_list(sc_context *ctx, const sc_option *o, const char *label,
                     const char *text, void *field)
{
    sc_view v;
    if (sc_view_parse(ctx, text, &v))
        return ctx->code;
    return sc_option_append(ctx, o, label, text, field);
}

/* --crop and --clip: checked when given, as region.crop and one plane of
 * region.clip (the count of planes when they are joined). */
static int crop_option(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field)
{
    (void)o;
    if (sc_region_parse_check(ctx, "crop", text))
        return sc_error_prefix(ctx, label);
    *(const char **)field = text;
    return SC_OK;
}

static int clip_option(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field)
{
    if (strchr(text, ';'))
        return sc_error(ctx, SC_EINVAL, "%s '%s': one plane NX,NY,NZ,D per --clip", label,
                        text);
    if (sc_region_parse_check(ctx, "clip", text))
        return sc_error_prefix(ctx, label);
    return sc_option_append(ctx, o, label, text, field);
}

static const sc_enum_item spaces[] = {
    {"patient", "the file's patient space (RAS millimetres)"},
    {"voxel", "voxel index space times the spacing"},
    {NULL}};

#define F(f) offsetof(cli_frame, f)
const sc_option cli_frame_options[] = {
    {{"size", "image size (default 512x512)", .offset = F(size), .def.s = "512x512",
      .min = 1, .max = SC_MAX_IMAGE}, .metavar = "WxH", .parse = sc_option_wxh},
    {{"zoom", "pixels per object unit (default: fit the volume's\n"
      "bounding sphere, the same for every view)", .offset = F(ro.zoom)},
     .metavar = "Z", .parse = sc_option_positive},
    {{"view", "degrees (default 0,0,0: +i right, +j up), or a\n"
      "named view in patient space: anterior, posterior, left,\n"
      "right, superior, inferior", .offset = F(views)},
     .metavar = "AZ,EL,ROLL|NAME", .parse = view_list},
    {{"space", "patient (default: the file's orientation, RAS mm;\n"
      "voxel space for a file without one) or voxel (index\n"
      "axes times the spacing, ignoring the orientation)", SC_PARAM_ENUM,
      F(ro.space), {.i = SC_SPACE_PATIENT}, .items = spaces},
     .metavar = "patient|voxel"},
    {{"pan", "the eye-space point (object units) at the image\n"
      "centre (default 0,0: the volume's centre)", .offset = F(ro.view.pan),
      .def.s = "0,0"}, .metavar = "X,Y", .parse = sc_option_pair},
    {{"mode", "integration: mip (default), xray, ea, minip, average",
      SC_PARAM_STRING, F(select[SC_INTEGRATE])}, .metavar = "M"},
    {{"window", "data values mapped to t = 0 and 1 (default: data range)",
      .offset = F(window)}, .metavar = "LO,HI", .parse = sc_option_pair},
    {{"gain", "xray attenuation per object unit (default 0.02)", SC_PARAM_STRING,
      F(gain)}, .metavar = "G"},
    {{"tf", "ea transfer function: ramp:T0,T1,AMAX, a preset name\n"
      "(grey, hot, viridis, bone, ...) or FILE.json\n"
      "(ParaView colour-map preset); labels, labels:TABLE,\n"
      "FILE.lut or FILE.txt for a label map (rendering.md)", SC_PARAM_STRING, F(tf)},
     .metavar = "SPEC"},
    {{"resample", "slice resampling (default bilinear)", SC_PARAM_STRING,
      F(select[SC_RESAMPLE])}, .metavar = "nearest|bilinear"},
    {{"warp", "final 2-D warp (default bilinear)", SC_PARAM_STRING,
      F(select[SC_WARP])}, .metavar = "nearest|bilinear"},
    {{"shade", "lighting for ea (default none)", SC_PARAM_STRING,
      F(select[SC_SHADE])}, .metavar = "none|phong"},
    {{"classify", "classifier: window (default), ramp, lut", SC_PARAM_STRING,
      F(select[SC_CLASSIFY])}, .metavar = "C"},
    {{"crop", "render only voxel index ranges I0..I1, J0..J1,\n"
      "K0..K1 (inclusive; region.crop)", .offset = F(crop)},
     .metavar = "I0,I1,J0,J1,K0,K1", .parse = crop_option},
    {{"clip", "keep the points p (patient mm) with n.p <= D\n"
      "(repeatable, up to 6 planes; region.clip)", .offset = F(clips)},
     .metavar = "NX,NY,NZ,D", .parse = clip_option},
    {{"set", "set any handler parameter (repeatable; see\n"
      "shearcast handlers)", .offset = F(sets)}, .metavar = "H.P=V",
     .parse = sc_option_append},
    {{"engine", "rendering engine (default threads; see below)",
      .offset = F(ro.engine), .def.s = "threads"}, .metavar = "E",
     .parse = sc_option_engine},
    {{NULL}}};

static const sc_enum_item composites[] = {
    {"auto", "whichever moves fewer bytes on the critical path"},
    {"direct", "direct-send to rank 0"},
    {"swap", "binary swap"},
    {NULL}};

/* --mpi-composite: a process-wide setting of the mpi-bricks engine
 * (sc_mpi_set_composite), not a render option. */
const sc_option cli_composite_options[] = {
    {{"mpi-composite", "mpi-bricks: composite the bricks by\n"
      "direct-send to rank 0 or binary swap (default auto:\n"
      "whichever moves fewer bytes on the critical path)", SC_PARAM_ENUM,
      F(composite), {.i = -1}, .items = composites},
     .metavar = "auto|direct|swap"},
    {{"mpi-timeout", "under mpirun: the longest any MPI step waits for\n"
      "the other ranks (seconds, default 60; 0: for ever);\n"
      "then the job ends naming the rank that did not\n"
      "answer (docs/distributed.md, Deadlines)", SC_PARAM_FLOAT, F(mpi_timeout),
      {.d = SC_MPI_TIMEOUT_DEFAULT}, 0, 86400}, .metavar = "SECONDS"},
    {{NULL}}};

const sc_option cli_mpi_timeout_option[] = {
    {{"mpi-timeout", "under mpirun: the longest a frame's MPI step waits\n"
      "for the other ranks (seconds, default 60; 0: for\n"
      "ever); then every client gets an error naming the\n"
      "rank that did not answer and the job ends", SC_PARAM_FLOAT, 0,
      {.d = SC_MPI_TIMEOUT_DEFAULT}, 0, 86400}, .metavar = "SECONDS"},
    {{NULL}}};

/* The engines' own options, walked out of their classes' parameter
 * tables (over sc_render_options): one option per name ("ray_step" is
 * --ray-step) with the class's type, default and range, its help each
 * distinct help prefixed by the engines that read it. */
#define MAX_ENGINE_OPTIONS 8
#define MAX_HELPS 4
static struct engine_option {
    char name[32], help[512];
    struct { const char *text; char engines[96]; } helps[MAX_HELPS];
    int nhelps;
} engine_meta[MAX_ENGINE_OPTIONS];
static sc_option engine_options[MAX_ENGINE_OPTIONS + 1];

static void add_engine_param(int *n, const sc_engine_class *c, const sc_param *p)
{
    struct engine_option *m;
    char name[32];
    int k, h;
    snprintf(name, sizeof name, "%s", p->name);
    for (char *q = name; *q; q++)
        if (*q == '_')
            *q = '-';
    for (k = 0; k < *n && strcmp(engine_meta[k].name, name); k++)
        ;
    if (k == MAX_ENGINE_OPTIONS)
        return;   /* tests/test_engine_table.c keeps the classes below it */
    m = &engine_meta[k];
    if (k == *n) {
        (*n)++;
        memcpy(m->name, name, sizeof name);
        engine_options[k].p = *p;
        engine_options[k].p.name = m->name;
        engine_options[k].p.help = m->help;
        engine_options[k].p.offset += offsetof(cli_frame, ro);
        engine_options[k].metavar = p->type == SC_PARAM_BOOL  ? NULL
                                    : p->type == SC_PARAM_INT ? "N"
                                                              : "X";
    }
    for (h = 0; h < m->nhelps && strcmp(m->helps[h].text, p->help); h++)
        ;
    if (h == MAX_HELPS)
        return;
    if (h == m->nhelps)
        m->helps[m->nhelps++].text = p->help;
    size_t len = strlen(m->helps[h].engines);
    snprintf(m->helps[h].engines + len, sizeof m->helps[h].engines - len, "%s%s",
             len ? ", " : "", c->name);
}

const sc_option *cli_engine_options(void)
{
    int n = 0;
    if (engine_options[0].p.name)
        return engine_options;
    for (int e = 0; e < SC_ENGINE_COUNT; e++) {
        const sc_engine_class *c = sc_engine_class_get((sc_engine)e);
        for (const sc_param *p = c->params; p && p->name; p++)
            add_engine_param(&n, c, p);
    }
    for (int k = 0; k < n; k++) {
        struct engine_option *m = &engine_meta[k];
        char help[sizeof m->help];   /* built apart: the parts live in engine_meta too */
        size_t len = 0;
        help[0] = '\0';
        for (int h = 0; h < m->nhelps && len < sizeof help; h++)
            len += (size_t)snprintf(help + len, sizeof help - len, "%s%s: %s",
                                    h ? "\n" : "", m->helps[h].engines, m->helps[h].text);
        memcpy(m->help, help, sizeof help);
    }
    return engine_options;
}

void cli_print_engines(void)
{
    printf("\nengines:\n");
    for (int e = 0; e < SC_ENGINE_COUNT; e++)
        printf("  %-11s %s\n", sc_engine_name((sc_engine)e),
               sc_engine_help((sc_engine)e));
}

void cli_frame_init(cli_frame *f)
{
    *f = (cli_frame){.window = {NAN, NAN}, .composite = -1,
                     .mpi_timeout = SC_MPI_TIMEOUT_DEFAULT};
    f->ro.engine = SC_ENGINE_COUNT;
    f->ro.view.pan[0] = f->ro.view.pan[1] = NAN;
}

void cli_frame_free(cli_frame *f)
{
    sc_option_list_free(&f->views);
    sc_option_list_free(&f->sets);
    sc_option_list_free(&f->clips);
}

int cli_frame_clip_text(sc_context *ctx, const cli_frame *f, char *buf, size_t size)
{
    size_t len = 0;
    buf[0] = '\0';
    for (int i = 0; i < f->clips.n; i++)
        len += (size_t)snprintf(buf + len, len < size ? size - len : 0, "%s%s", i ? ";" : "",
                                f->clips.v[i]);
    if (len >= size)
        return sc_error(ctx, SC_EINVAL, "--clip: the planes are too long");
    if (sc_region_parse_check(ctx, "clip", buf))
        return sc_error_prefix(ctx, "--clip");
    return SC_OK;
}

int cli_frame_pipeline(sc_context *ctx, sc_pipeline *p, const cli_frame *f)
{
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (f->select[s] && sc_pipeline_select(ctx, p, (sc_stage)s, f->select[s]))
            return ctx->code;
    if (f->tf && sc_pipeline_apply_tf(ctx, p, f->tf))
        return sc_error_prefix(ctx, "--tf");
    if (!isnan(f->window[0]) &&
        sc_pipeline_set_window(ctx, p, f->window[0], f->window[1]))
        return sc_error_prefix(ctx, "--window");
    if (f->gain && sc_pipeline_set(ctx, p, "xray.gain", f->gain))
        return sc_error_prefix(ctx, "--gain");
    if (f->crop && sc_pipeline_set(ctx, p, "region.crop", f->crop))
        return sc_error_prefix(ctx, "--crop");
    if (f->clips.n) {
        char clip[2048];
        if (cli_frame_clip_text(ctx, f, clip, sizeof clip) ||
            sc_pipeline_set(ctx, p, "region.clip", clip))
            return ctx->code;
    }
    for (int i = 0; i < f->sets.n; i++)
        if (sc_pipeline_set_arg(ctx, p, f->sets.v[i]))
            return sc_error_prefix(ctx, "--set");
    return SC_OK;
}

int cli_labels_beside(sc_context *ctx, sc_pipeline *p, const char *volume_path)
{
    sc_handler *h = sc_pipeline_active(p, SC_CLASSIFY);
    char table[4096], path[4096];
    const sc_param *q = h ? sc_param_find(h->cls->params, "table") : NULL;
    if (!h || strcmp(h->cls->name, "labels") || !q)
        return SC_OK;
    sc_param_format(q, h->priv, table, sizeof table);
    if (table[0] || !volume_path || !sc_labels_beside(volume_path, path, sizeof path))
        return SC_OK;
    if (sc_pipeline_set(ctx, p, "labels.table", path) || sc_pipeline_commit(ctx, p))
        return sc_error_prefix(ctx, "--tf labels");
    return SC_OK;
}
