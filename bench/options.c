/* The options of `shearcast bench` and `bench --mpi`: one table each,
 * walked by one parser (--opt value and --opt=value) and by the help. */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "suite.h"

typedef enum { OPT_FLAG, OPT_TEXT, OPT_CALL } bopt_kind;

typedef struct bopt {
    const char *name;      /* "--frames" */
    const char *alias;     /* "-h", or NULL */
    const char *arg;       /* the value's name in the help; NULL: a flag */
    bopt_kind kind;
    size_t offset;         /* in bench: OPT_FLAG's int, OPT_TEXT's const char * */
    int value;             /* OPT_FLAG: what it stores */
    int (*set)(bench *b, const char *opt, const char *v);  /* OPT_CALL; NULL: nothing */
    const char *help;      /* lines; NULL: not listed */
} bopt;

#define FLAG(name, field, v, help) {name, NULL, NULL, OPT_FLAG, offsetof(bench, field), v, NULL, help}
#define TEXT(name, arg, field, help) {name, NULL, arg, OPT_TEXT, offsetof(bench, field), 0, NULL, help}
#define CALL(name, arg, fn, help) {name, NULL, arg, OPT_CALL, 0, 0, fn, help}

typedef struct boptset {
    const bopt *opts;
    int width;             /* of the option column in the help */
    const char *head, *tail;
    const char *unknown;   /* the message, with %s for the option */
} boptset;

static int parse_int(const char *opt, const char *v, long lo, long hi, int *out)
{
    char *end;
    errno = 0;
    long n = strtol(v, &end, 10);
    if (end == v || *end || errno || n < lo || n > hi)
        return bench_fail("bench: %s '%s': expected an integer %ld..%ld", opt, v, lo, hi);
    *out = (int)n;
    return BENCH_OK;
}

static int set_help(bench *b, const char *opt, const char *v)
{
    return BENCH_HELP;
}

static int set_out(bench *b, const char *opt, const char *v)
{
    if (!*v)
        return bench_fail("bench: --out: empty folder name");
    b->outdir = v;
    return BENCH_OK;
}

static int set_frames(bench *b, const char *opt, const char *v)
{
    return parse_int(opt, v, 1, 100000, &b->frames);
}

static int set_threads_max(bench *b, const char *opt, const char *v)
{
    return parse_int(opt, v, 1, MAX_THREADS, &b->threads_max);
}

static int set_threads(bench *b, const char *opt, const char *v)
{
    return parse_int(opt, v, 1, 1024, &b->mpi_threads);
}

static int set_engines(bench *b, const char *opt, const char *v)
{
    return parse_engines(b, v);
}

static int set_size(bench *b, const char *opt, const char *v)
{
    char *x, *end;
    long w = strtol(v, &x, 10), h = 0;
    int ok = x != v && (*x == 'x' || *x == 'X');
    if (ok) {
        h = strtol(x + 1, &end, 10);
        ok = end != x + 1 && !*end && w >= 1 && h >= 1 && w <= SC_MAX_IMAGE &&
             h <= SC_MAX_IMAGE;
    }
    if (!ok)
        return bench_fail("bench: --size '%s': expected WxH, each 1..%d", v, SC_MAX_IMAGE);
    b->width = (int)w;
    b->height = (int)h;
    b->size_given = 1;
    return BENCH_OK;
}

static int set_anchor_timeout(bench *b, const char *opt, const char *v)
{
    char *end;
    double s = strtod(v, &end);
    if (end == v || *end || !isfinite(s) || s <= 0 || s > 86400)
        return bench_fail("bench: --anchor-timeout '%s': expected seconds (0..86400]", v);
    b->anchor_timeout = s;
    return BENCH_OK;
}

static int set_composite(bench *b, const char *opt, const char *v)
{
    static const struct {
        const char *name;
        sc_mpi_composite how;
    } how[] = {{"auto", SC_MPI_COMPOSITE_AUTO},
               {"direct", SC_MPI_COMPOSITE_DIRECT},
               {"swap", SC_MPI_COMPOSITE_SWAP}};
    for (size_t i = 0; i < sizeof how / sizeof how[0]; i++)
        if (!strcmp(v, how[i].name)) {
            sc_mpi_set_composite(how[i].how);
            return BENCH_OK;
        }
    return bench_fail("--mpi-composite '%s': expected auto, direct or swap", v);
}

static const bopt bench_opts[] = {
    CALL("--out", "DIR", set_out, "output folder (default out/bench)"),
    FLAG("--quick", quick, 1, "skip the 512^3 phantom"),
    FLAG("--tiny", tiny, 1, NULL),   /* hidden: 48^3 phantom only (tests) */
    CALL("--frames", "N", set_frames,
         "timed frames per run (default 10; the 512^3\n"
         "phantom and the sweep use about half)"),
    CALL("--threads-max", "N", set_threads_max, "thread counts 1..N (default: all cores)"),
    FLAG("--anchors", anchors, 1,
         "run the VolPack and VTK anchors (default when\n"
         "either is available), 3 rounds alternating with ours"),
    FLAG("--no-anchors", anchors, 0, "do not run them"),
    TEXT("--cases", "FILTER", filter,
         "only cases whose id matches: comma-separated\n"
         "patterns, each a substring or a glob with * ? [\n"
         "(ids: VOLUME/VIEW/MODE/RESAMPLE, VOLUME/sweep/MODE,\n"
         "VOLUME/VIEW/MODE/anchor; e.g. ch2-256/frontal/ea)"),
    CALL("--engines", "LIST", set_engines,
         "engines to time (default: serial and every\n"
         "threaded engine; serial runs once per case)"),
    CALL("--size", "WxH", set_size, "image size (default 512x512)"),
    CALL("--anchor-timeout", "S", set_anchor_timeout,
         "seconds before an anchor run is killed and\n"
         "reported as timeout (default 300)"),
    FLAG("--no-plot", plot, 0, "do not run bench/plot.py"),
    /* bench_main dispatches on --mpi before this table is read */
    CALL("--mpi", NULL, NULL,
         "the MPI table instead (mpirun -n N shearcast bench\n"
         "--mpi; see shearcast bench --mpi --help)"),
    {"--help", "-h", NULL, OPT_CALL, 0, 0, set_help, "this text"},
    {NULL, NULL, NULL, OPT_FLAG, 0, 0, NULL, NULL},
};

static const boptset bench_set = {
    bench_opts, 21,
    "usage: shearcast bench [options]\n"
    "\n"
    "Runs the benchmark suite: the real brain ch2.nii.gz as is and resized to\n"
    "256^3 (spacing 1), a 512^3 Shepp-Logan phantom; 512x512 images; views\n"
    "frontal 0,0,0, diagonal 45,30,0 and a sweep of 36 azimuths (256^3 brain);\n"
    "modes mip, xray, ea (" TF_SPEC ", ea.termination=0.99), each with\n"
    "nearest and bilinear resample+warp; the serial engine once and every\n"
    "threaded engine at 1..N threads.  Writes DIR/bench.json, DIR/bench.txt,\n"
    "DIR/ch2_256.raw (the anchors' volume) and, with python3-matplotlib,\n"
    "DIR/sweep.png and DIR/threads.png.  Fields: bench/README.md.\n"
    "\n",
    "\n"
    "The goals and the paths (the brain, python3, the anchors, bench/plot.py)\n"
    "are data, in bench/goals.json: read from $SC_SOURCE_DIR/bench/, else the\n"
    "source tree shearcast was built from, else DIR_OF_BINARY/bench/.\n",
    "bench: unknown option '%s' (see shearcast bench --help)",
};

static const bopt mpi_opts[] = {
    CALL("--mpi", NULL, NULL, NULL),
    CALL("--out", "DIR", set_out, "output folder (default out/bench)"),
    CALL("--frames", "N", set_frames, "timed frames per case (default 5)"),
    CALL("--threads", "N", set_threads, "threads per rank (default 1)"),
    CALL("--size", "WxH", set_size, "image size (default 512x512)"),
    TEXT("--engines", "LIST", mpi_engines, "MPI engines (default: every mpi-* engine)"),
    FLAG("--full", mpi_full, 1, "add the 512^3 phantom"),
    FLAG("--tiny", tiny, 1, "only a 48^3 phantom, 128x128, 2 frames (tests)"),
    CALL("--mpi-composite", "auto|direct|swap", set_composite,
         "mpi-bricks' compositing (default auto)"),
    {"--help", "-h", NULL, OPT_CALL, 0, 0, set_help, NULL},
    {NULL, NULL, NULL, OPT_FLAG, 0, 0, NULL, NULL},
};

static const boptset mpi_set = {
    mpi_opts, 16,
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
    "\n",
    "",
    "bench --mpi: unknown option '%s' (see shearcast bench --mpi --help)",
};

static void print_help(const boptset *set)
{
    fputs(set->head, stdout);
    for (const bopt *o = set->opts; o->name; o++) {
        char left[64];
        if (!o->help)
            continue;
        snprintf(left, sizeof left, "%s%s%s%s%s", o->alias ? o->alias : "",
                 o->alias ? ", " : "", o->name, o->arg ? " " : "", o->arg ? o->arg : "");
        printf("  %-*s%s", set->width, left, (int)strlen(left) <= set->width ? " " : "   ");
        for (const char *s = o->help;;) {
            size_t n = strcspn(s, "\n");
            printf("%.*s\n", (int)n, s);
            s += n;
            if (!*s++)
                break;
            printf("%*s", set->width + 3, "");
        }
    }
    fputs(set->tail, stdout);
}

static const bopt *find_option(const bopt *opts, const char *a, size_t n)
{
    for (const bopt *o = opts; o->name; o++)
        if ((strlen(o->name) == n && !strncmp(o->name, a, n)) ||
            (o->alias && strlen(o->alias) == n && !strncmp(o->alias, a, n)))
            return o;
    return NULL;
}

/* Walks argv[1..]: --opt VALUE, --opt=VALUE, flags. */
static int parse(bench *b, const boptset *set, int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = NULL;
        const char *eq = strncmp(a, "--", 2) ? NULL : strchr(a, '=');
        size_t n = eq ? (size_t)(eq - a) : strlen(a);
        const bopt *o = find_option(set->opts, a, n);
        int rc;
        if (!o)
            return bench_fail(set->unknown, a);
        if (o->arg && eq)
            v = eq + 1;
        else if (o->arg && i + 1 < argc)
            v = argv[++i];
        else if (o->arg)
            return bench_fail("bench: option %s needs a value", a);
        else if (eq)
            return bench_fail("bench: option %.*s takes no value", (int)n, a);
        if (o->kind == OPT_FLAG)
            *(int *)((char *)b + o->offset) = o->value;
        else if (o->kind == OPT_TEXT)
            *(const char **)((char *)b + o->offset) = v;
        else if (o->set && (rc = o->set(b, o->name, v))) {
            if (rc == BENCH_HELP)
                print_help(set);
            return rc;
        }
    }
    return BENCH_OK;
}

int bench_options(bench *b, int argc, char **argv)
{
    return parse(b, &bench_set, argc, argv);
}

int bench_mpi_options(bench *b, int argc, char **argv)
{
    return parse(b, &mpi_set, argc, argv);
}

int parse_engines(bench *b, const char *list)
{
    const char *s = list;
    b->neng = 0;
    while (*s) {
        char name[64];
        size_t n = strcspn(s, ",");
        if (n == 0 || n >= sizeof name)
            return bench_fail("bench: --engines '%s': expected comma-separated "
                              "engine names", list);
        memcpy(name, s, n);
        name[n] = 0;
        sc_engine e;
        if (sc_engine_parse(&b->ctx, name, &e)) {
            sc_error_prefix(&b->ctx, "bench: --engines");
            return bench_report(&b->ctx);
        }
        if (b->neng >= MAX_ENGINES)
            return bench_fail("bench: --engines: at most %d", MAX_ENGINES);
        b->eng[b->neng].id = e;
        b->eng[b->neng].name = sc_engine_name(e);
        b->eng[b->neng].threaded = strcmp(name, "serial") && strcmp(name, "raycast");
        b->neng++;
        s += n;
        if (*s == ',')
            s++;
    }
    if (b->neng == 0)
        return bench_fail("bench: --engines '%s': no engine", list);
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
