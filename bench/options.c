/* The options of `shearcast bench` and `bench --mpi`: one sc_option table
 * each (include/shearcast/option.h), parsed by sc_option_parse and listed
 * by sc_option_help like every other command's.  The defaults stay where
 * each mode sets up its state (main.c, mpi.c); the tables carry the names,
 * types, ranges and help. */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include <shearcast/option.h>
#include "suite.h"

#define B(f) offsetof(bench, f)

/* --engines LIST into b->eng; errors name the option by label. */
static int engines_set(sc_context *ctx, bench *b, const char *label,
                       const char *list)
{
    const char *s = list;
    b->neng = 0;
    while (*s) {
        char name[64];
        size_t n = strcspn(s, ",");
        if (n == 0 || n >= sizeof name)
            return sc_error(ctx, SC_EINVAL, "%s '%s': expected comma-separated "
                            "engine names", label, list);
        memcpy(name, s, n);
        name[n] = 0;
        sc_engine e;
        if (sc_engine_parse(ctx, name, &e))
            return sc_error_prefix(ctx, label);
        if (b->neng >= MAX_ENGINES)
            return sc_error(ctx, SC_EINVAL, "%s: at most %d", label, MAX_ENGINES);
        b->eng[b->neng].id = e;
        b->eng[b->neng].name = sc_engine_name(e);
        b->eng[b->neng].threaded = strcmp(name, "serial") && strcmp(name, "raycast");
        b->neng++;
        s += n;
        if (*s == ',')
            s++;
    }
    if (b->neng == 0)
        return sc_error(ctx, SC_EINVAL, "%s '%s': no engine", label, list);
    return SC_OK;
}

/* Value parsers.  Those that fill more than one field have offset 0: their
 * field is the bench itself. */

static int set_engines(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field)
{
    return engines_set(ctx, field, label, text);
}

static int set_size(sc_context *ctx, const sc_option *o, const char *label,
                    const char *text, void *field)
{
    bench *b = field;
    int wh[2];
    if (sc_option_wxh(ctx, o, label, text, wh))
        return ctx->code;
    b->width = wh[0];
    b->height = wh[1];
    b->size_given = 1;
    return SC_OK;
}

/* Seconds in (0, p.max]. */
static int set_seconds(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field)
{
    double s;
    if (sc_option_positive(ctx, o, label, text, &s) || s > o->p.max)
        return sc_error(ctx, SC_EINVAL, "%s '%s': expected seconds (0..%.0f]",
                        label, text, o->p.max);
    *(double *)field = s;
    return SC_OK;
}

/* o's text parsed as an int-valued sc_param type (BOOL, ENUM: p.items)
 * into *out. */
static int parse_int_as(sc_context *ctx, const sc_option *o, const char *label,
                        sc_param_type type, const char *text, int *out)
{
    sc_param p = o->p;
    p.type = type;
    p.offset = 0;
    return sc_param_parse_as(ctx, label, &p, text, out);
}

/* --no-X: a flag that stores the negation of its bool into an int. */
static int set_negated(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field)
{
    int on;
    if (parse_int_as(ctx, o, label, SC_PARAM_BOOL, text, &on))
        return ctx->code;
    *(int *)field = !on;
    return SC_OK;
}

/* --mpi-composite: one of p.items, in sc_mpi_composite's order. */
static int set_composite(sc_context *ctx, const sc_option *o, const char *label,
                         const char *text, void *field)
{
    int how;
    if (parse_int_as(ctx, o, label, SC_PARAM_ENUM, text, &how))
        return ctx->code;
    sc_mpi_set_composite((sc_mpi_composite)how);
    return SC_OK;
}

/* --mpi: bench_main dispatches on it before any table is read. */
static int set_nothing(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field)
{
    return SC_OK;
}

/* The help's own entry: sc_option_parse takes -h and --help before the
 * tables, so only "--help=VALUE" gets here. */
static int set_help(sc_context *ctx, const sc_option *o, const char *label,
                    const char *text, void *field)
{
    return sc_error(ctx, SC_EINVAL, "%s takes no value", label);
}

static const sc_enum_item composites[] = {
    {"auto", "whichever moves fewer bytes on the critical path"},
    {"direct", "direct-send to rank 0"},
    {"swap", "binary swap"},
    {NULL}};

static const sc_option bench_table[] = {
    {{"out", "output folder (default out/bench)", SC_PARAM_STRING, B(outdir)},
     .metavar = "DIR"},
    {{"quick", "skip the 512^3 phantom", SC_PARAM_BOOL, B(quick)}},
    {{"tiny", "48^3 phantom only (tests)", SC_PARAM_BOOL, B(tiny),
      .flags = SC_PARAM_ADVANCED}},
    {{"frames", "timed frames per run (default 10; the 512^3\n"
      "phantom and the sweep use about half)", SC_PARAM_INT, B(frames), {0}, 1,
      100000}, .metavar = "N"},
    {{"threads-max", "thread counts 1..N (default: all cores)", SC_PARAM_INT,
      B(threads_max), {0}, 1, MAX_THREADS}, .metavar = "N"},
    {{"anchors", "run the VolPack and VTK anchors (default when\n"
      "either is available), 3 rounds alternating with ours", SC_PARAM_BOOL,
      B(anchors)}},
    {{"no-anchors", "do not run them", .offset = B(anchors)}, .parse = set_negated},
    {{"cases", "only cases whose id matches: comma-separated\n"
      "patterns, each a substring or a glob with * ? [\n"
      "(ids: VOLUME/VIEW/MODE/RESAMPLE, VOLUME/sweep/MODE,\n"
      "VOLUME/VIEW/MODE/anchor; e.g. ch2-256/frontal/ea)", SC_PARAM_STRING,
      B(filter)}, .metavar = "FILTER"},
    {{"engines", "engines to time (default: serial and every\n"
      "threaded engine; serial runs once per case)"}, .metavar = "LIST",
     .parse = set_engines},
    {{"size", "image size (default 512x512)", .min = 1, .max = SC_MAX_IMAGE},
     .metavar = "WxH", .parse = set_size},
    {{"anchor-timeout", "seconds before an anchor run is killed and\n"
      "reported as timeout (default 300)", .offset = B(anchor_timeout),
      .max = 86400}, .metavar = "S", .parse = set_seconds},
    {{"no-plot", "do not run bench/plot.py", .offset = B(plot)},
     .parse = set_negated},
    {{"mpi", "the MPI table instead (mpirun -n N shearcast bench\n"
      "--mpi; see shearcast bench --mpi --help)"}, .parse = set_nothing},
    {{"help", "this text"}, .short_name = 'h', .parse = set_help},
    {{NULL}}};

static const char bench_head[] =
    "usage: shearcast bench [options]\n"
    "\n"
    "Runs the benchmark suite: the real brain ch2.nii.gz as is and resized to\n"
    "256^3 (spacing 1), a 512^3 Shepp-Logan phantom; 512x512 images; views\n"
    "frontal 0,0,0, diagonal 45,30,0 and a sweep of 36 azimuths (256^3 brain);\n"
    "modes mip, xray, ea (" TF_SPEC ", ea.termination=0.99), each with\n"
    "nearest and bilinear resample+warp; on the brain, bilinear only, ea-lit\n"
    "(ea with shade phong), ea-mr (" TF_PRESET "), ea-mr-lit and ea-iso\n"
    "(" TF_ISO "); the serial engine once and every threaded engine at\n"
    "1..N threads.  Writes DIR/bench.json, DIR/bench.txt,\n"
    "DIR/ch2_256.raw (the anchors' volume) and, with python3-matplotlib,\n"
    "DIR/sweep.png and DIR/threads.png.  Fields: bench/README.md.\n"
    "\n";

static const char bench_tail[] =
    "\n"
    "The goals and the paths (the brain, python3, the anchors, bench/plot.py)\n"
    "are data, in bench/goals.json: read from $SC_SOURCE_DIR/bench/, else the\n"
    "source tree shearcast was built from, else DIR_OF_BINARY/bench/.\n";

static const sc_option mpi_table[] = {
    {{"mpi", "this mode", .flags = SC_PARAM_ADVANCED}, .parse = set_nothing},
    {{"out", "output folder (default out/bench)", SC_PARAM_STRING, B(outdir)},
     .metavar = "DIR"},
    {{"frames", "timed frames per case (default 5)", SC_PARAM_INT, B(frames),
      {0}, 1, 100000}, .metavar = "N"},
    {{"threads", "threads per rank (default 1)", SC_PARAM_INT, B(mpi_threads),
      {0}, 1, 1024}, .metavar = "N"},
    {{"size", "image size (default 512x512)", .min = 1, .max = SC_MAX_IMAGE},
     .metavar = "WxH", .parse = set_size},
    {{"engines", "MPI engines (default: every mpi-* engine)", SC_PARAM_STRING,
      B(mpi_engines)}, .metavar = "LIST"},
    {{"full", "add the 512^3 phantom", SC_PARAM_BOOL, B(mpi_full)}},
    {{"tiny", "only a 48^3 phantom, 128x128, 2 frames (tests)", SC_PARAM_BOOL,
      B(tiny)}},
    {{"mpi-composite", "mpi-bricks' compositing (default auto)",
      .items = composites}, .metavar = "auto|direct|swap", .parse = set_composite},
    {{NULL}}};

static const char mpi_head[] =
    "usage: mpirun -n N shearcast bench --mpi [options]\n"
    "\n"
    "The paper's table 1 for this machine: the MPI engines (default every\n"
    "mpi-* engine) at the N ranks it runs with, on the brain ch2 resized to\n"
    "256^3 and 128^3 (spacing 1; with --full also a 512^3 Shepp-Logan\n"
    "phantom), 512x512, frontal 0,0,0 and diagonal 45,30,0, mip and ea,\n"
    "bilinear.  Rank 0 makes each volume and writes it as a raw file; every\n"
    "rank then reads only its own columns by file offset.  Per case: ms per\n"
    "frame (median, min over F frames after a warm-up), bytes sent per frame,\n"
    "strip exchanges, and per rank the voxel bytes held and the peak RSS\n"
    "(VmHWM since the volume was loaded; getrusage's lifetime peak too); per\n"
    "volume the cost of re-tiling when the principal axis changes.  Rank 0\n"
    "prints the table and writes DIR/bench-mpi-N.json.  Run it for N = 1, 2, 4\n"
    "and compare the files.  With more ranks than cores (mpirun\n"
    "--oversubscribe) the times are communication and oversubscription cost,\n"
    "not speed-ups.\n"
    "\n";

/* One mode's options into b: BENCH_OK, BENCH_HELP after printing the help,
 * or the exit status after printing the error (one line, "bench: ..."). */
static int parse(bench *b, const char *cmd, const sc_option *table,
                 const char *head, const char *tail, int argc, char **argv)
{
    const sc_option_group groups[] = {{NULL, table, b}, {NULL}};
    size_t n = strlen(cmd);
    int help = 0;
    char *text;
    if (sc_option_parse(&b->ctx, cmd, argc, argv, groups, NULL, NULL, &help)) {
        if (strncmp(b->ctx.msg, cmd, n) || b->ctx.msg[n] != ':')
            sc_error_prefix(&b->ctx, cmd);
        return bench_report(&b->ctx);
    }
    if (!help)
        return BENCH_OK;
    if (!(text = sc_option_help(groups))) {
        sc_error(&b->ctx, SC_ENOMEM, "%s: out of memory", cmd);
        return bench_report(&b->ctx);
    }
    fputs(head, stdout);
    fputs(text, stdout);
    fputs(tail, stdout);
    free(text);
    return BENCH_HELP;
}

int bench_options(bench *b, int argc, char **argv)
{
    return parse(b, "bench", bench_table, bench_head, bench_tail, argc, argv);
}

int bench_mpi_options(bench *b, int argc, char **argv)
{
    return parse(b, "bench --mpi", mpi_table, mpi_head, "", argc, argv);
}

int parse_engines(bench *b, const char *list)
{
    if (engines_set(&b->ctx, b, "--engines", list)) {
        sc_error_prefix(&b->ctx, "bench");
        return bench_report(&b->ctx);
    }
    return BENCH_OK;
}
/* Every engine that `keep` accepts, threaded unless it is serial. */
static void engines_where(bench *b, int (*keep)(const char *name))
{
    b->neng = 0;
    for (int e = 0; e < SC_ENGINE_COUNT && b->neng < MAX_ENGINES; e++) {
        const char *name = sc_engine_name((sc_engine)e);
        if (!keep(name))
            continue;
        b->eng[b->neng].id = (sc_engine)e;
        b->eng[b->neng].name = name;
        b->eng[b->neng].threaded = strcmp(name, "serial") != 0;
        b->neng++;
    }
}

/* Not the reference ray caster, not the MPI engines (mpi*: they need
 * mpirun and sc_mpi_init). */
static int is_plain(const char *name)
{
    return strcmp(name, "raycast") && strncmp(name, "mpi", 3);
}

static int is_mpi(const char *name)
{
    return !strncmp(name, "mpi-", 4);
}

void default_engines(bench *b)
{
    engines_where(b, is_plain);
}

void default_mpi_engines(bench *b)
{
    engines_where(b, is_mpi);
}
