/* shearcast bench: the reproducible benchmark suite (issue 3, item 6-7).
 *
 * Volumes (the real brain ch2 as is, it resized to 256³ with spacing 1, a
 * 512³ Shepp–Logan phantom), views (frontal, diagonal, a sweep of 36
 * azimuths), modes (mip, xray, ea; nearest and bilinear resample + warp),
 * engines (serial once, every threaded engine at 1..N threads), all through
 * the public API.  Per run: median/min/max/IQR of ms per frame over F frames
 * (after one warm-up frame, handler clocks off), samples per second, and for
 * ea the time from a transfer-function change to the next finished frame;
 * per-handler medians (the paper's table 2) from further frames with the
 * clocks on.  The anchors (bench/anchors/: VolPack, VTK) run alternately
 * with ours, 3 rounds per case.  Prints tables, writes DIR/bench.json and
 * DIR/bench.txt, and runs bench/plot.py for DIR/sweep.png and
 * DIR/threads.png.  bench/README.md describes every field. */
#include <errno.h>
#include <fcntl.h>
#include <fnmatch.h>
#include <jansson.h>
#include <limits.h>
#include <math.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include "cli.h"

extern char **environ;

#define BENCH_SCHEMA "shearcast-bench/1"
#define MAX_THREADS 256
#define MAX_ENGINES 16
#define ROUNDS 3
#define CH2_PATH "/usr/share/mricron/templates/ch2.nii.gz"
#define PYTHON "/usr/bin/python3"
/* VolPack's opacity ramp, 0 below 40 and 1 above 200 on 0..255, per voxel
 * length (bench/anchors/README.md). */
#define TF_T0 0.156863
#define TF_T1 0.784314
#define TF_AMAX 1.0
#define TF_SPEC "ramp:0.156863,0.784314,1"
#define TF_STEP 0.0005  /* ramp.t0 change per TF-change frame */
#define ERT 0.99        /* ea.termination, VolPack's VP_MAX_RAY_OPACITY */

static const char bench_help[] =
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
    "\n"
    "  --out DIR             output folder (default out/bench)\n"
    "  --quick               skip the 512^3 phantom\n"
    "  --frames N            timed frames per run (default 10; the 512^3\n"
    "                        phantom and the sweep use about half)\n"
    "  --threads-max N       thread counts 1..N (default: all cores)\n"
    "  --anchors             run the VolPack and VTK anchors (default when\n"
    "                        either is available), 3 rounds alternating with ours\n"
    "  --no-anchors          do not run them\n"
    "  --cases FILTER        only cases whose id matches: comma-separated\n"
    "                        patterns, each a substring or a glob with * ? [\n"
    "                        (ids: VOLUME/VIEW/MODE/RESAMPLE, VOLUME/sweep/MODE,\n"
    "                        VOLUME/VIEW/MODE/anchor; e.g. ch2-256/frontal/ea)\n"
    "  --engines LIST        engines to time (default: serial and every\n"
    "                        threaded engine; serial runs once per case)\n"
    "  --size WxH            image size (default 512x512)\n"
    "  --anchor-timeout S    seconds before an anchor run counts as missing\n"
    "                        (default 300)\n"
    "  --no-plot             do not run bench/plot.py\n"
    "  --mpi                 the MPI table instead (mpirun -n N shearcast bench\n"
    "                        --mpi; see shearcast bench --mpi --help)\n"
    "  -h, --help            this text\n"
    "\n"
    "The anchors are found next to the binary: DIR_OF_BINARY/bench/volpack_anchor\n"
    "and $SC_SOURCE_DIR/bench/anchors/vtk_anchor.py, else\n"
    "DIR_OF_BINARY/../bench/anchors/vtk_anchor.py (bench/plot.py likewise).\n";

/* ------------------------------------------------------------------ */
/* Statistics                                                          */

typedef struct bstats {
    int n;
    double med, min, max, q1, q3;
} bstats;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Quantile p of sorted v (linear interpolation between order statistics). */
static double quantile(const double *v, int n, double p)
{
    double h = (n - 1) * p;
    int lo = (int)floor(h);
    if (lo >= n - 1)
        return v[n - 1];
    return v[lo] + (h - lo) * (v[lo + 1] - v[lo]);
}

static bstats stats_of(double *v, int n)
{
    bstats s = {0};
    s.n = n;
    if (n < 1) {
        s.med = s.min = s.max = s.q1 = s.q3 = NAN;
        return s;
    }
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    s.min = v[0];
    s.max = v[n - 1];
    s.med = quantile(v, n, 0.5);
    s.q1 = quantile(v, n, 0.25);
    s.q3 = quantile(v, n, 0.75);
    return s;
}

static double median_of(double *v, int n)
{
    return n > 0 ? stats_of(v, n).med : NAN;
}

/* ------------------------------------------------------------------ */
/* JSON helpers: non-finite numbers become null.                       */

static json_t *jnum(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

static json_t *jstats(const bstats *s)
{
    json_t *o = json_object();
    json_object_set_new(o, "median", jnum(s->med));
    json_object_set_new(o, "min", jnum(s->min));
    json_object_set_new(o, "max", jnum(s->max));
    json_object_set_new(o, "q1", jnum(s->q1));
    json_object_set_new(o, "q3", jnum(s->q3));
    json_object_set_new(o, "iqr", jnum(s->q3 - s->q1));
    json_object_set_new(o, "n", json_integer(s->n));
    return o;
}

static json_t *jview(const sc_view *v)
{
    return json_pack("[f,f,f]", v->az, v->el, v->roll);
}

/* ------------------------------------------------------------------ */
/* The suite's state                                                   */

typedef struct bengine {
    sc_engine id;
    const char *name;
    int threaded;          /* runs at 1..N threads; else once */
} bengine;

typedef struct bvol {
    const char *name;      /* case-id prefix */
    const char *what;      /* description */
    sc_volume *vol;        /* borrowed */
    int frames;            /* timed frames per run */
    int handlers;          /* per-handler breakdown for frontal/diagonal */
    int sweep;             /* 36-azimuth sweep */
    int anchors;           /* the anchors run on this volume */
    int headline;          /* the ea termination=1 case */
} bvol;

typedef struct bmode {
    const char *name;      /* in case ids */
    const char *integrate; /* handler */
    int ea;
    double termination;
} bmode;

static const bmode bmodes[] = {
    {"mip", "mip", 0, 1.0},
    {"xray", "xray", 0, 1.0},
    {"ea", "ea", 1, ERT},
};
static const bmode bmode_t1 = {"ea-t1", "ea", 1, 1.0};

typedef struct bviewdef {
    const char *name;
    sc_view view;
} bviewdef;

static const bviewdef bviews[] = {
    {"frontal", {0, 0, 0}},
    {"diagonal", {45, 30, 0}},
};

static const char *const bresample[] = {"nearest", "bilinear"};

typedef struct bench {
    /* options */
    const char *outdir;
    int quick, tiny, frames, threads_max, anchors, plot, width, height;
    int anchors_explicit;
    double anchor_timeout;
    const char *filter;
    bengine eng[MAX_ENGINES];
    int neng;
    /* state */
    sc_context ctx;
    sc_image *img;
    FILE *txt;             /* DIR/bench.txt: a copy of the console */
    json_t *root, *jcases, *jsweep, *janchors;
    char exe_dir[PATH_MAX];
    char volpack[PATH_MAX + 64], vtk[PATH_MAX + 64], plot_py[PATH_MAX + 64];
    char raw256[PATH_MAX + 64];
    int have_volpack, have_vtk;
    /* headline numbers for the summary (NaN when not measured) */
    double head_ms[2][2][3];   /* [view][ea?][serial, 1 thread, N threads] */
    double head_tf[2][3];      /* ea TF change [view][serial, 1, N] */
    double head_min[2][2];     /* fastest frame at N threads [view][ea?] */
    double head_t1_ms[2];      /* frontal ea termination=1 [1 thread, N] */
    double head_t1_ert[2];     /* the same case at 0.99 */
    double ratio_vp[2], ratio_vtk[2][2], ratio_tf_vp[2]; /* [view][mode] */
    double sweep_ratio[2];     /* max/min over azimuths, [ea, mip], N threads */
} bench;

/* Prints to stdout and DIR/bench.txt. */
static void say(bench *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void say(bench *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    fflush(stdout);
    if (b->txt) {
        va_start(ap, fmt);
        vfprintf(b->txt, fmt, ap);
        va_end(ap);
        fflush(b->txt);
    }
}

/* Comma-separated patterns: a glob when it has * ? [, else a substring. */
static int case_wanted(const bench *b, const char *id)
{
    if (!b->filter || !*b->filter)
        return 1;
    const char *s = b->filter;
    while (*s) {
        char pat[256];
        size_t n = strcspn(s, ",");
        if (n > 0 && n < sizeof pat) {
            memcpy(pat, s, n);
            pat[n] = 0;
            if (strpbrk(pat, "*?[") ? !fnmatch(pat, id, 0) : strstr(id, pat) != NULL)
                return 1;
        }
        s += n;
        if (*s == ',')
            s++;
    }
    return 0;
}

static int mkdir_p(const char *path)
{
    char tmp[PATH_MAX];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof tmp)
        return -1;
    memcpy(tmp, path, n + 1);
    for (char *p = tmp + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = 0;
        if (mkdir(tmp, 0777) && errno != EEXIST)
            return -1;
        *p = '/';
    }
    if (mkdir(tmp, 0777) && errno != EEXIST)
        return -1;
    struct stat st;
    return stat(tmp, &st) == 0 && S_ISDIR(st.st_mode) ? 0 : -1;
}

/* ------------------------------------------------------------------ */
/* Child processes (anchors, python checks, the plot)                  */

typedef struct child {
    int status;            /* exit status; 124 timeout (timeout(1)); -1 not run */
    char *out;             /* stdout, owned */
    double wall_ms;
} child;

/* Runs argv (PATH lookup) with stdin from /dev/null, stdout captured and
 * stderr appended to errlog (NULL: /dev/null). */
static int run_child(char *const argv[], const char *errlog, child *c)
{
    int fd[2];
    posix_spawn_file_actions_t fa;
    pid_t pid;
    size_t cap = 4096, len = 0;
    uint64_t t0 = sc_now_ns();

    c->status = -1;
    c->out = NULL;
    c->wall_ms = 0;
    if (pipe(fd))
        return -1;
    if (posix_spawn_file_actions_init(&fa)) {
        close(fd[0]);
        close(fd[1]);
        return -1;
    }
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_addopen(&fa, 2, errlog ? errlog : "/dev/null",
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    posix_spawn_file_actions_addclose(&fa, fd[1]);
    int rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    if (rc) {
        close(fd[0]);
        errno = rc;
        return -1;
    }
    c->out = malloc(cap);
    for (;;) {
        if (c->out && len + 1024 > cap) {
            char *n = realloc(c->out, cap * 2);
            if (!n) {
                free(c->out);
                c->out = NULL;
            } else {
                c->out = n;
                cap *= 2;
            }
        }
        char sink[1024];
        char *dst = c->out ? c->out + len : sink;
        ssize_t r = read(fd[0], dst, 1023);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            break;
        if (c->out)
            len += (size_t)r;
    }
    close(fd[0]);
    if (c->out)
        c->out[len] = 0;
    int ws;
    while (waitpid(pid, &ws, 0) < 0)
        if (errno != EINTR)
            return -1;
    c->status = WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + WTERMSIG(ws);
    c->wall_ms = (double)(sc_now_ns() - t0) * 1e-6;
    return 0;
}

/* The last line of text that parses as a JSON object; NULL if none. */
static json_t *last_json_line(const char *text)
{
    json_t *found = NULL;
    if (!text)
        return NULL;
    for (const char *s = text; *s;) {
        size_t n = strcspn(s, "\n");
        if (*s == '{') {
            json_t *o = json_loadb(s, n, 0, NULL);
            if (o && json_is_object(o)) {
                json_decref(found);
                found = o;
            } else
                json_decref(o);
        }
        s += n;
        if (*s == '\n')
            s++;
    }
    return found;
}

static char *join_argv(char *const argv[])
{
    size_t n = 1;
    for (int i = 0; argv[i]; i++)
        n += strlen(argv[i]) + 3;
    char *s = malloc(n), *p = s;
    if (!s)
        return NULL;
    for (int i = 0; argv[i]; i++) {
        int q = strchr(argv[i], ' ') != NULL;
        p += sprintf(p, "%s%s%s%s", i ? " " : "", q ? "'" : "", argv[i], q ? "'" : "");
    }
    return s;
}

/* ------------------------------------------------------------------ */
/* Pipelines and runs                                                  */

static int set_double(sc_context *ctx, sc_pipeline *p, const char *key, double v)
{
    char text[64];
    snprintf(text, sizeof text, "%.17g", v);
    return sc_pipeline_set(ctx, p, key, text);
}

/* The pipeline of one case: --mode, --resample R --warp R, --window 0,255,
 * for ea --tf ramp:... and ea.termination. */
static int make_pipeline(sc_context *ctx, const bmode *m, const char *resample,
                         sc_pipeline **out)
{
    sc_pipeline *p = NULL;
    if (sc_pipeline_create(ctx, &p) ||
        sc_pipeline_select(ctx, p, SC_INTEGRATE, m->integrate) ||
        sc_pipeline_select(ctx, p, SC_RESAMPLE, resample) ||
        sc_pipeline_select(ctx, p, SC_WARP, resample) ||
        sc_pipeline_set_window(ctx, p, 0, 255))
        goto fail;
    if (m->ea && (sc_pipeline_select(ctx, p, SC_CLASSIFY, "ramp") ||
                  set_double(ctx, p, "ramp.t0", TF_T0) ||
                  set_double(ctx, p, "ramp.t1", TF_T1) ||
                  set_double(ctx, p, "ramp.max_opacity", TF_AMAX) ||
                  set_double(ctx, p, "ea.termination", m->termination)))
        goto fail;
    if (sc_pipeline_commit(ctx, p))
        goto fail;
    *out = p;
    return SC_OK;
fail:
    sc_pipeline_destroy(&p);
    return ctx->code ? ctx->code : SC_EINTERNAL;
}

typedef struct brun {
    const bengine *e;
    int threads;
    bstats ms;             /* ms per frame, handler clocks off */
    uint64_t samples;
    double sps;            /* samples per second at the median */
    int have_tf;
    bstats tf;             /* TF change → finished frame, ms */
    int have_h;
    bstats h_frame;        /* frame ms with handler clocks on */
    double h_stage[SC_STAGE_COUNT], h_setup, h_over;
    uint64_t h_calls[SC_STAGE_COUNT];
    const char *h_name[SC_STAGE_COUNT];
} brun;

static int render_one(bench *b, const sc_volume *vol, sc_pipeline *p,
                      const sc_render_options *ro, sc_frame_stats *st,
                      double *ms)
{
    uint64_t t0 = sc_now_ns();
    if (sc_render(&b->ctx, vol, p, ro, &b->img, st))
        return b->ctx.code;
    *ms = (double)(sc_now_ns() - t0) * 1e-6;
    return SC_OK;
}

/* One run: a warm-up frame, `frames` timed frames, for ea `frames`
 * TF-change frames, and with want_h `frames` frames with handler clocks. */
static int measure(bench *b, const sc_volume *vol, sc_pipeline *p,
                   const bengine *e, int threads, const sc_view *view,
                   int frames, int want_tf, int want_h, brun *r)
{
    sc_render_options ro = {0};
    sc_frame_stats st;
    double *v = calloc((size_t)frames, sizeof *v);
    double *hs[SC_STAGE_COUNT + 2] = {0};
    double warm;
    int rc = SC_OK;

    memset(r, 0, sizeof *r);
    r->e = e;
    r->threads = e->threaded ? threads : 1;
    r->sps = NAN;
    if (!v)
        return sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
    ro.engine = e->id;
    ro.width = b->width;
    ro.height = b->height;
    ro.view = *view;
    ro.threads = r->threads;
    ro.timings = 0;

    if ((rc = render_one(b, vol, p, &ro, &st, &warm)))
        goto out;
    for (int k = 0; k < frames; k++)
        if ((rc = render_one(b, vol, p, &ro, &st, &v[k])))
            goto out;
    r->samples = st.samples;
    r->ms = stats_of(v, frames);
    r->sps = r->ms.med > 0 ? (double)r->samples / (r->ms.med * 1e-3) : NAN;

    if (want_tf) {
        for (int k = 0; k < frames; k++) {
            uint64_t t0 = sc_now_ns();
            if (set_double(&b->ctx, p, "ramp.t0", TF_T0 + TF_STEP * (k + 1)) ||
                sc_render(&b->ctx, vol, p, &ro, &b->img, &st)) {
                rc = b->ctx.code;
                goto out;
            }
            v[k] = (double)(sc_now_ns() - t0) * 1e-6;
        }
        r->tf = stats_of(v, frames);
        r->have_tf = 1;
        /* back to the case's transfer function for the next run */
        if ((rc = set_double(&b->ctx, p, "ramp.t0", TF_T0)) ||
            (rc = sc_pipeline_commit(&b->ctx, p)))
            goto out;
    }

    if (want_h) {
        for (int s = 0; s < SC_STAGE_COUNT + 2; s++)
            if (!(hs[s] = calloc((size_t)frames, sizeof(double)))) {
                rc = sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
                goto out;
            }
        ro.timings = 1;
        for (int k = 0; k < frames; k++) {
            if ((rc = render_one(b, vol, p, &ro, &st, &v[k])))
                goto out;
            v[k] = st.frame_ms;
            for (int s = 0; s < SC_STAGE_COUNT; s++) {
                hs[s][k] = st.stage_ms[s];
                r->h_calls[s] = st.stage_calls[s];
            }
            hs[SC_STAGE_COUNT][k] = st.setup_ms;
            hs[SC_STAGE_COUNT + 1][k] = st.overhead_ms;
        }
        r->h_frame = stats_of(v, frames);
        for (int s = 0; s < SC_STAGE_COUNT; s++) {
            r->h_stage[s] = median_of(hs[s], frames);
            r->h_name[s] = sc_pipeline_active(p, (sc_stage)s)->cls->name;
        }
        r->h_setup = median_of(hs[SC_STAGE_COUNT], frames);
        r->h_over = median_of(hs[SC_STAGE_COUNT + 1], frames);
        r->have_h = 1;
    }
out:
    free(v);
    for (int s = 0; s < SC_STAGE_COUNT + 2; s++)
        free(hs[s]);
    return rc;
}

static json_t *jrun(const brun *r, double serial_ms, double one_ms)
{
    json_t *o = json_object();
    json_object_set_new(o, "engine", json_string(r->e->name));
    json_object_set_new(o, "threads", json_integer(r->threads));
    json_object_set_new(o, "frames", json_integer(r->ms.n));
    json_object_set_new(o, "frame_ms", jstats(&r->ms));
    json_object_set_new(o, "samples", json_integer((json_int_t)r->samples));
    json_object_set_new(o, "samples_per_s", jnum(r->sps));
    json_object_set_new(o, "tf_change_ms", r->have_tf ? jstats(&r->tf) : json_null());
    json_object_set_new(o, "speedup_vs_serial", jnum(serial_ms / r->ms.med));
    json_object_set_new(o, "speedup_vs_1thread",
                        r->e->threaded ? jnum(one_ms / r->ms.med) : json_null());
    if (r->have_h) {
        json_t *h = json_object(), *stages = json_object();
        double t = r->h_frame.med;
        json_object_set_new(h, "frames", json_integer(r->h_frame.n));
        json_object_set_new(h, "frame_ms", jnum(t));
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            json_object_set_new(stages, sc_stage_name((sc_stage)s),
                                json_pack("{s:s, s:o, s:o, s:I}", "handler", r->h_name[s],
                                          "ms", jnum(r->h_stage[s]), "pct",
                                          jnum(100.0 * r->h_stage[s] / t), "calls",
                                          (json_int_t)r->h_calls[s]));
        json_object_set_new(h, "stages", stages);
        json_object_set_new(h, "setup_ms", jnum(r->h_setup));
        json_object_set_new(h, "setup_pct", jnum(100.0 * r->h_setup / t));
        json_object_set_new(h, "overhead_ms", jnum(r->h_over));
        json_object_set_new(h, "overhead_pct", jnum(100.0 * r->h_over / t));
        json_object_set_new(o, "handlers", h);
    } else
        json_object_set_new(o, "handlers", json_null());
    return o;
}

static void fmt_ratio(char *buf, size_t n, double x)
{
    if (isfinite(x))
        snprintf(buf, n, "%.2f", x);
    else
        snprintf(buf, n, "-");
}

static void print_run_header(bench *b)
{
    say(b, "  %-22s %-8s %3s %9s %9s %9s %7s %9s %9s %7s %6s\n", "case", "engine",
        "thr", "median", "min", "max", "IQR", "Msamp/s", "TF->frm", "xserial",
        "x1thr");
}

static void print_run(bench *b, const char *label, const brun *r, double serial_ms,
                      double one_ms)
{
    char tf[32], xs[32], x1[32];
    if (r->have_tf)
        snprintf(tf, sizeof tf, "%.2f", r->tf.med);
    else
        snprintf(tf, sizeof tf, "-");
    fmt_ratio(xs, sizeof xs, r->e->threaded ? serial_ms / r->ms.med : NAN);
    fmt_ratio(x1, sizeof x1, r->e->threaded && r->threads > 1 ? one_ms / r->ms.med : NAN);
    say(b, "  %-22s %-8s %3d %9.2f %9.2f %9.2f %7.2f %9.1f %9s %7s %6s\n", label,
        r->e->name, r->threads, r->ms.med, r->ms.min, r->ms.max, r->ms.q3 - r->ms.q1,
        r->sps * 1e-6, tf, xs, x1);
}

/* ------------------------------------------------------------------ */
/* Sections                                                            */

typedef struct hrow {
    char label[64];
    brun r;
} hrow;

static void print_handlers(bench *b, const bvol *v, const hrow *rows, int n)
{
    if (n == 0)
        return;
    say(b, "\n  Per-handler breakdown, %s (the paper's table 2; median of %d frames with\n"
           "  handler clocks on, ms and %% of that frame; nearest cases in bench.json):\n",
        v->name, rows[0].r.h_frame.n);
    say(b, "  %-22s %-8s %3s", "case", "engine", "thr");
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        say(b, " %12s", sc_stage_name((sc_stage)s));
    say(b, " %12s %12s %8s\n", "setup", "overhead", "frame");
    for (int i = 0; i < n; i++) {
        const brun *r = &rows[i].r;
        double t = r->h_frame.med;
        say(b, "  %-22s %-8s %3d", rows[i].label, r->e->name, r->threads);
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            say(b, " %7.2f %3.0f%%", r->h_stage[s], 100.0 * r->h_stage[s] / t);
        say(b, " %7.2f %3.0f%% %7.2f %3.0f%% %8.2f\n", r->h_setup, 100.0 * r->h_setup / t,
            r->h_over, 100.0 * r->h_over / t, t);
    }
}

static int any_wanted(const bench *b, const bvol *v)
{
    char id[160];
    for (size_t iv = 0; iv < 2; iv++)
        for (size_t m = 0; m < 4; m++)
            for (size_t rs = 0; rs < 2; rs++) {
                const bmode *bm = m < 3 ? &bmodes[m] : &bmode_t1;
                snprintf(id, sizeof id, "%s/%s/%s/%s", v->name, bviews[iv].name, bm->name,
                         bresample[rs]);
                if ((m < 3 || v->headline) && case_wanted(b, id))
                    return 1;
                snprintf(id, sizeof id, "%s/%s/%s/anchor", v->name, bviews[iv].name,
                         bm->name);
                if (v->anchors && m != 1 && m < 3 && case_wanted(b, id))
                    return 1;
            }
    for (size_t m = 0; m < 2; m++) {
        snprintf(id, sizeof id, "%s/sweep/%s", v->name, m ? "mip" : "ea");
        if (v->sweep && case_wanted(b, id))
            return 1;
    }
    return 0;
}

/* The first threaded engine (the sweep's and the anchors' "ours"). */
static const bengine *first_threaded(const bench *b)
{
    for (int i = 0; i < b->neng; i++)
        if (b->eng[i].threaded)
            return &b->eng[i];
    return b->neng ? &b->eng[0] : NULL;
}

/* Frontal and diagonal × modes × resampling, every engine. */
static int run_cases(bench *b, const bvol *v)
{
    int rc = SC_OK, printed = 0;
    int nh = 0, maxh = 2 * 4 * (1 + MAX_ENGINES * 8);
    hrow *hrows = calloc((size_t)maxh, sizeof *hrows);
    brun *runs = calloc((size_t)(MAX_ENGINES * MAX_THREADS), sizeof *runs);
    if (!hrows || !runs) {
        free(hrows);
        free(runs);
        return sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
    }
    for (size_t iv = 0; iv < 2 && !rc; iv++)
        for (size_t m = 0; m < 4 && !rc; m++)
            for (size_t rs = 0; rs < 2 && !rc; rs++) {
                const bmode *bm = m < 3 ? &bmodes[m] : &bmode_t1;
                const bviewdef *vw = &bviews[iv];
                char id[160], label[96];
                sc_pipeline *p = NULL;
                if (m == 3 && (!v->headline || iv != 0 || rs != 1))
                    continue;   /* termination=1: one case */
                snprintf(label, sizeof label, "%s/%s/%s", vw->name, bm->name, bresample[rs]);
                snprintf(id, sizeof id, "%s/%s", v->name, label);
                if (!case_wanted(b, id))
                    continue;
                if (!printed) {
                    say(b, "\n== %s: %s, %dx%d, %d frames per run (ms per frame) ==\n",
                        v->name, v->what, b->width, b->height, v->frames);
                    print_run_header(b);
                    printed = 1;
                }
                if ((rc = make_pipeline(&b->ctx, bm, bresample[rs], &p)))
                    break;
                json_t *jc = json_object(), *jr = json_array();
                json_object_set_new(jc, "id", json_string(id));
                json_object_set_new(jc, "volume", json_string(v->name));
                json_object_set_new(jc, "view_name", json_string(vw->name));
                json_object_set_new(jc, "view", jview(&vw->view));
                json_object_set_new(jc, "mode", json_string(bm->integrate));
                json_object_set_new(jc, "variant", json_string(bm->name));
                json_object_set_new(jc, "resample", json_string(bresample[rs]));
                json_object_set_new(jc, "warp", json_string(bresample[rs]));
                json_object_set_new(jc, "termination",
                                    bm->ea ? json_real(bm->termination) : json_null());
                json_object_set_new(jc, "tf", bm->ea ? json_string(TF_SPEC) : json_null());
                json_object_set_new(jc, "window", json_pack("[f,f]", 0.0, 255.0));
                json_object_set_new(jc, "runs", jr);
                json_array_append_new(b->jcases, jc);

                int nr = 0;
                int want_h = v->handlers;
                double serial_ms = NAN;
                for (int ie = 0; ie < b->neng && !rc; ie++) {
                    const bengine *e = &b->eng[ie];
                    int tmax = e->threaded ? b->threads_max : 1;
                    double one_ms = NAN;
                    for (int t = 1; t <= tmax && !rc; t++) {
                        brun *r = &runs[nr++];
                        rc = measure(b, v->vol, p, e, t, &vw->view, v->frames, bm->ea,
                                     want_h, r);
                        if (rc)
                            break;
                        if (!strcmp(e->name, "serial"))
                            serial_ms = r->ms.med;
                        if (t == 1)
                            one_ms = r->ms.med;
                        print_run(b, label, r, serial_ms, one_ms);
                        json_array_append_new(jr, jrun(r, serial_ms, one_ms));
                        if (want_h && rs == 1 && nh < maxh) {
                            snprintf(hrows[nh].label, sizeof hrows[nh].label, "%s", label);
                            hrows[nh++].r = *r;
                        }
                        /* headline numbers (serial, the first threaded engine) */
                        if (v->handlers && rs == 1 && (m == 0 || m == 2)) {
                            int ea = m == 2;
                            int slots[2] = {-1, -1};
                            if (!strcmp(e->name, "serial"))
                                slots[0] = 0;
                            else if (e == first_threaded(b)) {
                                if (t == 1)
                                    slots[0] = 1;
                                if (t == b->threads_max)
                                    slots[1] = 2;
                            }
                            for (int k = 0; k < 2; k++)
                                if (slots[k] >= 0) {
                                    b->head_ms[iv][ea][slots[k]] = r->ms.med;
                                    if (slots[k] == 2)
                                        b->head_min[iv][ea] = r->ms.min;
                                    if (ea)
                                        b->head_tf[iv][slots[k]] = r->tf.med;
                                }
                            if (ea && iv == 0 && e == first_threaded(b)) {
                                if (t == 1)
                                    b->head_t1_ert[0] = r->ms.med;
                                if (t == b->threads_max)
                                    b->head_t1_ert[1] = r->ms.med;
                            }
                        }
                        if (m == 3 && e == first_threaded(b)) {
                            if (t == 1)
                                b->head_t1_ms[0] = r->ms.med;
                            if (t == b->threads_max)
                                b->head_t1_ms[1] = r->ms.med;
                        }
                    }
                }
                sc_pipeline_destroy(&p);
            }
    if (!rc)
        print_handlers(b, v, hrows, nh);
    free(hrows);
    free(runs);
    return rc;
}

/* 36 azimuths (elevation 0), ea and mip, bilinear, threads 1..N. */
static int run_sweep(bench *b, const bvol *v)
{
    enum { NAZ = 36 };
    const bengine *e = first_threaded(b);
    int tmax = e && e->threaded ? b->threads_max : 1;
    int frames = v->frames > 2 ? (v->frames + 1) / 2 : v->frames;
    double *med = calloc((size_t)(2 * MAX_THREADS * NAZ), sizeof *med);
    int done[2] = {0, 0}, rc = SC_OK;
    if (!med) {
        return sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
    }
    if (!e) {
        free(med);
        return SC_OK;
    }
    for (int m = 0; m < 2 && !rc; m++) {
        char id[128];
        const bmode *bm = m ? &bmodes[0] : &bmodes[2];
        sc_pipeline *p = NULL;
        snprintf(id, sizeof id, "%s/sweep/%s", v->name, bm->name);
        if (!case_wanted(b, id))
            continue;
        if ((rc = make_pipeline(&b->ctx, bm, "bilinear", &p)))
            break;
        json_t *js = json_object(), *jt = json_array();
        json_object_set_new(js, "id", json_string(id));
        json_object_set_new(js, "volume", json_string(v->name));
        json_object_set_new(js, "mode", json_string(bm->integrate));
        json_object_set_new(js, "resample", json_string("bilinear"));
        json_object_set_new(js, "termination", bm->ea ? json_real(bm->termination) : json_null());
        json_object_set_new(js, "engine", json_string(e->name));
        json_object_set_new(js, "frames", json_integer(frames));
        json_t *jaz = json_array();
        for (int a = 0; a < NAZ; a++)
            json_array_append_new(jaz, json_integer(10 * a));
        json_object_set_new(js, "azimuth", jaz);
        json_object_set_new(js, "elevation", json_real(0));
        json_t *jmed[MAX_THREADS], *jmin[MAX_THREADS], *jmax[MAX_THREADS];
        for (int t = 0; t < tmax; t++) {
            jmed[t] = json_array();
            jmin[t] = json_array();
            jmax[t] = json_array();
        }
        /* azimuth outside, threads inside: thread counts side by side */
        for (int a = 0; a < NAZ && !rc; a++) {
            sc_view view = {10.0 * a, 0, 0};
            for (int t = 1; t <= tmax && !rc; t++) {
                brun r;
                rc = measure(b, v->vol, p, e, t, &view, frames, 0, 0, &r);
                if (rc)
                    break;
                med[(m * MAX_THREADS + (t - 1)) * NAZ + a] = r.ms.med;
                json_array_append_new(jmed[t - 1], jnum(r.ms.med));
                json_array_append_new(jmin[t - 1], jnum(r.ms.min));
                json_array_append_new(jmax[t - 1], jnum(r.ms.max));
            }
        }
        for (int t = 0; t < tmax; t++) {
            double lo = INFINITY, hi = 0;
            for (int a = 0; a < NAZ; a++) {
                double x = med[(m * MAX_THREADS + t) * NAZ + a];
                lo = x < lo ? x : lo;
                hi = x > hi ? x : hi;
            }
            json_array_append_new(
                jt, json_pack("{s:i, s:o, s:o, s:o, s:o}", "threads", t + 1, "median_ms",
                              jmed[t], "min_ms", jmin[t], "max_ms", jmax[t],
                              "max_over_min", jnum(hi / lo)));
            if (t == tmax - 1)
                b->sweep_ratio[m] = hi / lo;
        }
        json_object_set_new(js, "by_threads", jt);
        json_array_append_new(b->jsweep, js);
        sc_pipeline_destroy(&p);
        done[m] = 1;
    }
    if (!rc && (done[0] || done[1])) {
        say(b, "\n== %s: sweep of 36 azimuths (elevation 0), bilinear, %s engine, "
               "median ms of %d frames ==\n  %5s",
            v->name, e->name, frames, "az");
        for (int m = 0; m < 2; m++)
            for (int t = 1; t <= tmax && done[m]; t++)
                say(b, "  %4s %2dthr", m ? "mip" : "ea", t);
        say(b, "\n");
        for (int a = 0; a < NAZ; a++) {
            say(b, "  %5d", 10 * a);
            for (int m = 0; m < 2; m++)
                for (int t = 0; t < tmax && done[m]; t++)
                    say(b, "  %10.2f", med[(m * MAX_THREADS + t) * NAZ + a]);
            say(b, "\n");
        }
        say(b, "  %5s", "max/min");
        for (int m = 0; m < 2; m++)
            for (int t = 0; t < tmax && done[m]; t++) {
                double lo = INFINITY, hi = 0;
                for (int a = 0; a < NAZ; a++) {
                    double x = med[(m * MAX_THREADS + t) * NAZ + a];
                    lo = x < lo ? x : lo;
                    hi = x > hi ? x : hi;
                }
                say(b, "  %10.2f", hi / lo);
            }
        say(b, "\n");
    }
    free(med);
    return rc;
}

/* ------------------------------------------------------------------ */
/* Anchors                                                             */

typedef struct anchor_res {
    const char *status;    /* "ok", "absent", "missing", "timeout", "failed" */
    char why[256];
    double ms[ROUNDS], classify[ROUNDS];
    int n;
    json_t *rounds;        /* the parsed JSON lines */
    char *command;
} anchor_res;

static void anchor_init(anchor_res *a, const char *status, const char *why)
{
    memset(a, 0, sizeof *a);
    a->status = status;
    snprintf(a->why, sizeof a->why, "%s", why ? why : "");
    a->rounds = json_array();
}

/* Runs one anchor round under timeout(1); records the JSON line. */
static void anchor_round(bench *b, anchor_res *a, char *const argv[])
{
    char tmo[32], log[PATH_MAX + 32];
    char *full[40];
    int n = 0;
    child c;
    snprintf(tmo, sizeof tmo, "%g", b->anchor_timeout);
    snprintf(log, sizeof log, "%s/anchors/anchors.log", b->outdir);
    full[n++] = "timeout";
    full[n++] = "-k";
    full[n++] = "10";
    full[n++] = tmo;
    for (int i = 0; argv[i] && n < 39; i++)
        full[n++] = argv[i];
    full[n] = NULL;
    if (!a->command)
        a->command = join_argv(argv);
    if (run_child(full, log, &c)) {
        a->status = "missing";
        snprintf(a->why, sizeof a->why, "cannot run %s: %s", argv[0], strerror(errno));
        return;
    }
    if (c.status == 124 || c.status == 137) {
        a->status = "timeout";
        snprintf(a->why, sizeof a->why, "no result within %g s (see %s)", b->anchor_timeout, log);
    } else if (c.status != 0) {
        a->status = "failed";
        snprintf(a->why, sizeof a->why, "exit status %d (see %s)", c.status, log);
    } else {
        json_t *o = last_json_line(c.out);
        json_t *fm = o ? json_object_get(o, "frame_ms") : NULL;
        json_t *md = fm ? json_object_get(fm, "median") : NULL;
        if (!md || !json_is_number(md)) {
            a->status = "failed";
            snprintf(a->why, sizeof a->why, "no JSON line with frame_ms.median (see %s)", log);
            json_decref(o);
        } else {
            json_t *cl = json_object_get(o, "classify_ms");
            a->ms[a->n] = json_number_value(md);
            a->classify[a->n] = cl && json_is_number(cl) ? json_number_value(cl) : NAN;
            a->n++;
            json_object_set_new(o, "wall_ms", json_real(c.wall_ms));
            json_array_append_new(a->rounds, o);
            if (strcmp(a->status, "ok") && a->n == 1)
                a->status = "ok";
        }
    }
    free(c.out);
}

static json_t *janchor(const anchor_res *a)
{
    double ms[ROUNDS], cl[ROUNDS];
    int ncl = 0;
    memcpy(ms, a->ms, sizeof ms);
    for (int i = 0; i < a->n; i++)
        if (isfinite(a->classify[i]))
            cl[ncl++] = a->classify[i];
    bstats s = stats_of(ms, a->n);
    double cmed = median_of(cl, ncl);
    json_t *o = json_object();
    json_object_set_new(o, "status", json_string(a->status));
    json_object_set_new(o, "why", a->why[0] ? json_string(a->why) : json_null());
    json_object_set_new(o, "command", a->command ? json_string(a->command) : json_null());
    json_object_set_new(o, "rounds", json_incref(a->rounds));
    json_object_set_new(o, "frame_ms", jstats(&s));
    json_object_set_new(o, "classify_ms", jnum(cmed));
    json_object_set_new(o, "tf_change_ms", jnum(cmed + s.med));
    return o;
}

/* Median over rounds of ours[r] / theirs[r] (side by side). */
static double round_ratio(const double *ours, const anchor_res *a, double *lo, double *hi)
{
    double v[ROUNDS];
    int n = a->n;
    for (int i = 0; i < n; i++)
        v[i] = ours[i] / a->ms[i];
    bstats s = stats_of(v, n);
    *lo = s.min;
    *hi = s.max;
    return s.med;
}

static int run_anchors(bench *b, const bvol *v)
{
    const bengine *e = first_threaded(b);
    int rc = SC_OK, header = 0;
    if (!e)
        return SC_OK;
    for (size_t iv = 0; iv < 2 && !rc; iv++)
        for (int m = 0; m < 2 && !rc; m++) {
            const bviewdef *vw = &bviews[iv];
            const bmode *bm = m ? &bmodes[0] : &bmodes[2];
            char id[128], viewtxt[64], frames[16], size[32], png[PATH_MAX + 96];
            sc_pipeline *p = NULL;
            anchor_res vp, vtk;
            double ours[ROUNDS], ours1[ROUNDS], tf[ROUNDS], tf1[ROUNDS];
            snprintf(id, sizeof id, "%s/%s/%s/anchor", v->name, vw->name, bm->name);
            if (!case_wanted(b, id))
                continue;
            if (!header) {
                say(b, "\n== anchors: %s, %dx%d, bilinear, %d rounds of %d frames, "
                       "alternating ours / VolPack / VTK ==\n",
                    v->name, b->width, b->height, ROUNDS, v->frames);
                say(b, "  %-16s %-22s %-9s %9s %9s %9s %9s\n", "case", "renderer", "status",
                    "round 1", "round 2", "round 3", "classify");
                say(b, "  %-16s %-22s %-9s %9s %9s %9s %9s\n", "", "", "", "", "", "", "(median)");
                header = 1;
            }
            if ((rc = make_pipeline(&b->ctx, bm, "bilinear", &p)))
                break;
            snprintf(viewtxt, sizeof viewtxt, "%g,%g,%g", vw->view.az, vw->view.el,
                     vw->view.roll);
            snprintf(frames, sizeof frames, "%d", v->frames);
            snprintf(size, sizeof size, "%dx%d", b->width, b->height);
            if (bm->ea)
                anchor_init(&vp, b->have_volpack ? "failed" : "missing",
                            b->have_volpack ? "" : "volpack_anchor not built (libvolpack1-dev)");
            else
                anchor_init(&vp, "absent", "VolPack 1.1 has no MIP");
            anchor_init(&vtk, b->have_vtk ? "failed" : "missing",
                        b->have_vtk ? "" : "vtk_anchor.py or python3-vtk9 not found "
                                           "(scripts/setup-bench)");
            for (int r = 0; r < ROUNDS && !rc; r++) {
                brun run;
                rc = measure(b, v->vol, p, e, b->threads_max, &vw->view, v->frames, bm->ea, 0,
                             &run);
                if (rc)
                    break;
                ours[r] = run.ms.med;
                tf[r] = run.have_tf ? run.tf.med : NAN;
                if (r == 0) {
                    snprintf(png, sizeof png, "%s/anchors/ours_%s_%s.png", b->outdir, vw->name,
                             bm->name);
                    if ((rc = sc_png_write(&b->ctx, png, b->img)))
                        break;
                }
                if (b->threads_max > 1 && e->threaded) {
                    if ((rc = measure(b, v->vol, p, e, 1, &vw->view, v->frames, bm->ea, 0,
                                      &run)))
                        break;
                }
                ours1[r] = run.ms.med;
                tf1[r] = run.have_tf ? run.tf.med : NAN;
                if (bm->ea && b->have_volpack) {
                    snprintf(png, sizeof png, "%s/anchors/volpack_%s_%s.png", b->outdir,
                             vw->name, bm->name);
                    char *argv[] = {b->volpack, b->raw256, "--raw", "256x256x256:uint8",
                                    "--view", viewtxt, "--size", size, "--frames", frames,
                                    "--max-ray-opacity", "0.99", "--out", png, NULL};
                    anchor_round(b, &vp, argv);
                }
                if (b->have_vtk) {
                    snprintf(png, sizeof png, "%s/anchors/vtk_%s_%s.png", b->outdir, vw->name,
                             bm->name);
                    char *argv[] = {PYTHON, b->vtk, b->raw256, "--dims", "256x256x256",
                                    "--view", viewtxt, "--size", size, "--frames", frames,
                                    "--mode", (char *)bm->integrate, "--out", png, NULL};
                    anchor_round(b, &vtk, argv);
                }
            }
            sc_pipeline_destroy(&p);
            if (rc) {
                json_decref(vp.rounds);
                json_decref(vtk.rounds);
                free(vp.command);
                free(vtk.command);
                break;
            }
            /* ours */
            double o_s[ROUNDS], o1_s[ROUNDS], tf_s[ROUNDS];
            memcpy(o_s, ours, sizeof o_s);
            memcpy(o1_s, ours1, sizeof o1_s);
            memcpy(tf_s, tf, sizeof tf_s);
            bstats so = stats_of(o_s, ROUNDS), so1 = stats_of(o1_s, ROUNDS);
            double tfm = bm->ea ? median_of(tf_s, ROUNDS) : NAN;
            json_t *ja = json_object(), *jr = json_object();
            json_object_set_new(ja, "id", json_string(id));
            json_object_set_new(ja, "volume", json_string(v->name));
            json_object_set_new(ja, "view_name", json_string(vw->name));
            json_object_set_new(ja, "view", jview(&vw->view));
            json_object_set_new(ja, "mode", json_string(bm->integrate));
            json_object_set_new(ja, "termination", bm->ea ? json_real(ERT) : json_null());
            json_t *jo = json_object();
            json_object_set_new(jo, "engine", json_string(e->name));
            json_object_set_new(jo, "threads", json_integer(b->threads_max));
            json_object_set_new(jo, "round_median_ms",
                                json_pack("[o,o,o]", jnum(ours[0]), jnum(ours[1]), jnum(ours[2])));
            json_object_set_new(jo, "frame_ms", jstats(&so));
            json_object_set_new(jo, "tf_change_ms", jnum(tfm));
            json_object_set_new(ja, "ours", jo);
            jo = json_object();
            json_object_set_new(jo, "engine", json_string(e->name));
            json_object_set_new(jo, "threads", json_integer(1));
            json_object_set_new(jo, "round_median_ms", json_pack("[o,o,o]", jnum(ours1[0]),
                                                                 jnum(ours1[1]), jnum(ours1[2])));
            json_object_set_new(jo, "frame_ms", jstats(&so1));
            json_object_set_new(jo, "tf_change_ms", jnum(bm->ea ? median_of(tf1, ROUNDS) : NAN));
            json_object_set_new(ja, "ours_1thread", jo);
            json_object_set_new(ja, "volpack", janchor(&vp));
            json_object_set_new(ja, "vtk", janchor(&vtk));
            /* ratios: ours / theirs, per round side by side, median */
            double lo, hi;
            const anchor_res *an[2] = {&vp, &vtk};
            const char *nm[2] = {"volpack", "vtk"};
            double rat[2] = {NAN, NAN}, rat1[2] = {NAN, NAN};
            for (int k = 0; k < 2; k++) {
                if (an[k]->n == 0) {
                    json_object_set_new(jr, nm[k], json_null());
                    continue;
                }
                double ours_r[ROUNDS], ours1_r[ROUNDS];
                memcpy(ours_r, ours, sizeof ours_r);
                memcpy(ours1_r, ours1, sizeof ours1_r);
                rat[k] = round_ratio(ours_r, an[k], &lo, &hi);
                double lo1, hi1;
                rat1[k] = round_ratio(ours1_r, an[k], &lo1, &hi1);
                json_object_set_new(
                    jr, nm[k],
                    json_pack("{s:o, s:o, s:o, s:o, s:o}", "ours_over_theirs", jnum(rat[k]),
                              "round_min", jnum(lo), "round_max", jnum(hi), "speedup",
                              jnum(1.0 / rat[k]), "ours_1thread_over_theirs", jnum(rat1[k])));
            }
            double tfr = NAN;
            if (vp.n > 0 && bm->ea) {
                double cl[ROUNDS], fm[ROUNDS];
                int ncl = 0;
                for (int i = 0; i < vp.n; i++)
                    if (isfinite(vp.classify[i]))
                        cl[ncl++] = vp.classify[i];
                memcpy(fm, vp.ms, sizeof fm);
                tfr = (median_of(cl, ncl) + median_of(fm, vp.n)) / tfm;
            }
            json_object_set_new(jr, "tf_change_volpack_over_ours", jnum(tfr));
            json_object_set_new(ja, "ratio", jr);
            json_array_append_new(b->janchors, ja);

            /* console */
            char label[64];
            snprintf(label, sizeof label, "%s/%s", vw->name, bm->name);
            say(b, "  %-16s %-22s %-9s %9.2f %9.2f %9.2f %9s\n", label, "shearcast", "ok",
                ours[0], ours[1], ours[2], bm->ea ? "" : "");
            if (b->threads_max > 1)
                say(b, "  %-16s %-22s %-9s %9.2f %9.2f %9.2f\n", "", "shearcast 1 thread", "ok",
                    ours1[0], ours1[1], ours1[2]);
            if (bm->ea)
                say(b, "  %-16s %-22s %-9s %9.2f %9.2f %9.2f   (TF change -> frame, ours)\n",
                    "", "", "", tf[0], tf[1], tf[2]);
            for (int k = 0; k < 2; k++) {
                const anchor_res *a = an[k];
                say(b, "  %-16s %-22s %-9s", "", k ? "VTK fixed-point" : "VolPack classified",
                    a->status);
                for (int r = 0; r < ROUNDS; r++) {
                    if (r < a->n)
                        say(b, " %9.2f", a->ms[r]);
                    else
                        say(b, " %9s", "-");
                }
                if (k == 0 && a->n > 0) {
                    double cl[ROUNDS];
                    memcpy(cl, a->classify, sizeof cl);
                    say(b, " %9.1f", median_of(cl, a->n));
                }
                if (a->n == 0 && a->why[0])
                    say(b, "  %s", a->why);
                say(b, "\n");
            }
            char r0[32], r1[32], r2[32];
            fmt_ratio(r0, sizeof r0, rat[0]);
            fmt_ratio(r1, sizeof r1, rat[1]);
            fmt_ratio(r2, sizeof r2, tfr);
            say(b, "  %-16s ours/theirs (frame time, median of per-round ratios): VolPack %s, "
                   "VTK %s; VolPack classify+frame / our TF change: %s\n",
                "", r0, r1, r2);
            b->ratio_vtk[iv][m ? 1 : 0] = rat[1];
            if (bm->ea) {
                b->ratio_vp[iv] = rat[0];
                b->ratio_tf_vp[iv] = tfr;
            }
            json_decref(vp.rounds);
            json_decref(vtk.rounds);
            free(vp.command);
            free(vtk.command);
        }
    return rc;
}

/* ------------------------------------------------------------------ */
/* Setup                                                               */

static int file_exists_x(const char *path)
{
    return access(path, X_OK) == 0;
}

static void locate_tools(bench *b)
{
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    const char *src = getenv("SC_SOURCE_DIR");
    b->exe_dir[0] = 0;
    if (n > 0) {
        exe[n] = 0;
        char *slash = strrchr(exe, '/');
        if (slash) {
            *slash = 0;
            snprintf(b->exe_dir, sizeof b->exe_dir, "%s", exe);
        }
    }
    snprintf(b->volpack, sizeof b->volpack, "%s/bench/volpack_anchor", b->exe_dir);
    b->vtk[0] = b->plot_py[0] = 0;
    if (src && *src) {
        snprintf(b->vtk, sizeof b->vtk, "%s/bench/anchors/vtk_anchor.py", src);
        snprintf(b->plot_py, sizeof b->plot_py, "%s/bench/plot.py", src);
    }
    if (!b->vtk[0] || access(b->vtk, R_OK))
        snprintf(b->vtk, sizeof b->vtk, "%s/../bench/anchors/vtk_anchor.py", b->exe_dir);
    if (!b->plot_py[0] || access(b->plot_py, R_OK))
        snprintf(b->plot_py, sizeof b->plot_py, "%s/../bench/plot.py", b->exe_dir);
}

/* /usr/bin/python3 -c "import MODULE" succeeds. */
static int python_has(const char *module)
{
    char code[64];
    child c;
    snprintf(code, sizeof code, "import %s", module);
    char *argv[] = {"timeout", "120", PYTHON, "-c", code, NULL};
    if (access(PYTHON, X_OK) || run_child(argv, NULL, &c))
        return 0;
    free(c.out);
    return c.status == 0;
}

static void read_first_line(const char *path, const char *key, char *out, size_t n)
{
    FILE *f = fopen(path, "r");
    char line[1024];
    out[0] = 0;
    if (!f)
        return;
    while (fgets(line, sizeof line, f)) {
        if (key && strncmp(line, key, strlen(key)))
            continue;
        char *s = key ? strchr(line, ':') : line;
        if (!s)
            continue;
        s += key ? 1 : 0;
        while (*s == ' ' || *s == '\t')
            s++;
        s[strcspn(s, "\n")] = 0;
        snprintf(out, n, "%s", s);
        break;
    }
    fclose(f);
}

static json_t *jhost(void)
{
    char model[256], flags[8192], load[128];
    struct utsname u;
    json_t *o = json_object();
    read_first_line("/proc/cpuinfo", "model name", model, sizeof model);
    read_first_line("/proc/cpuinfo", "flags", flags, sizeof flags);
    read_first_line("/proc/loadavg", NULL, load, sizeof load);
    json_object_set_new(o, "cpus", json_integer(sysconf(_SC_NPROCESSORS_ONLN)));
    json_object_set_new(o, "cpu_model", json_string(model));
    json_t *simd = json_array();
    const char *names[] = {"sse2", "avx", "avx2", "fma", "avx512f", "neon", "asimd"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char pat[32];
        snprintf(pat, sizeof pat, " %s ", names[i]);
        char padded[8200];
        snprintf(padded, sizeof padded, " %s ", flags);
        if (strstr(padded, pat))
            json_array_append_new(simd, json_string(names[i]));
    }
    json_object_set_new(o, "cpu_flags", simd);
    if (uname(&u) == 0) {
        json_object_set_new(o, "hostname", json_string(u.nodename));
        json_object_set_new(o, "kernel", json_string(u.release));
        json_object_set_new(o, "machine", json_string(u.machine));
    }
    json_object_set_new(o, "loadavg_start", json_string(load));
    return o;
}

static int parse_int_opt(const char *opt, const char *v, long lo, long hi, int *out)
{
    char *end;
    errno = 0;
    long n = strtol(v, &end, 10);
    if (end == v || *end || errno || n < lo || n > hi)
        return cli_usage_error("bench: %s '%s': expected an integer %ld..%ld", opt, v, lo, hi);
    *out = (int)n;
    return 0;
}

static int parse_engines(bench *b, const char *list)
{
    const char *s = list;
    b->neng = 0;
    while (*s) {
        char name[64];
        size_t n = strcspn(s, ",");
        if (n == 0 || n >= sizeof name)
            return cli_usage_error("bench: --engines '%s': expected comma-separated "
                                   "engine names", list);
        memcpy(name, s, n);
        name[n] = 0;
        sc_engine e;
        if (sc_engine_parse(&b->ctx, name, &e)) {
            sc_error_prefix(&b->ctx, "bench: --engines");
            return cli_report(&b->ctx);
        }
        if (b->neng >= MAX_ENGINES)
            return cli_usage_error("bench: --engines: at most %d", MAX_ENGINES);
        b->eng[b->neng].id = e;
        b->eng[b->neng].name = sc_engine_name(e);
        b->eng[b->neng].threaded = strcmp(name, "serial") && strcmp(name, "raycast");
        b->neng++;
        s += n;
        if (*s == ',')
            s++;
    }
    if (b->neng == 0)
        return cli_usage_error("bench: --engines '%s': no engine", list);
    return 0;
}

/* serial, then every other engine but the reference ray caster and the
 * MPI engines (mpi*: they need mpirun and sc_mpi_init). */
static void default_engines(bench *b)
{
    b->neng = 0;
    for (int e = 0; e < SC_ENGINE_COUNT && b->neng < MAX_ENGINES; e++) {
        const char *name = sc_engine_name((sc_engine)e);
        if (!strcmp(name, "raycast") || !strncmp(name, "mpi", 3))
            continue;
        b->eng[b->neng].id = (sc_engine)e;
        b->eng[b->neng].name = name;
        b->eng[b->neng].threaded = strcmp(name, "serial") != 0;
        b->neng++;
    }
}

static json_t *jvolume(const bvol *v, const char *source, double make_ms)
{
    const sc_volume *x = v->vol;
    return json_pack("{s:s, s:s, s:s, s:[I,I,I], s:s, s:[f,f,f], s:[f,f], s:I, s:i, s:o}",
                     "name", v->name, "what", v->what, "source", source, "dims",
                     (json_int_t)x->dim[0], (json_int_t)x->dim[1], (json_int_t)x->dim[2],
                     "type", sc_dtype_name(x->type), "spacing", x->spacing[0], x->spacing[1],
                     x->spacing[2], "range", x->vmin, x->vmax, "bytes",
                     (json_int_t)sc_volume_bytes(x), "frames", v->frames, "make_ms",
                     jnum(make_ms));
}

static int write_raw(bench *b, const sc_volume *v, const char *path)
{
    FILE *f = fopen(path, "wb");
    size_t n = sc_volume_bytes(v);
    if (!f)
        return sc_error(&b->ctx, SC_EIO, "%s: cannot create: %s", path, strerror(errno));
    if (fwrite(v->data, 1, n, f) != n) {
        fclose(f);
        return sc_error(&b->ctx, SC_EIO, "%s: write failed: %s", path, strerror(errno));
    }
    if (fclose(f))
        return sc_error(&b->ctx, SC_EIO, "%s: write failed: %s", path, strerror(errno));
    return SC_OK;
}

static int write_json(bench *b, const char *path)
{
    if (json_dump_file(b->root, path, JSON_INDENT(1) | JSON_PRESERVE_ORDER |
                                          JSON_REAL_PRECISION(7))) {
        fprintf(stderr, "shearcast: bench: %s: cannot write\n", path);
        return CLI_BAD;
    }
    return CLI_OK;
}

/* Runs one volume's sections. */
static int run_volume(bench *b, bvol *v, const char *source, double make_ms)
{
    int rc;
    json_array_append_new(json_object_get(b->root, "volumes"), jvolume(v, source, make_ms));
    if ((rc = run_cases(b, v)))
        return rc;
    if (v->sweep && (rc = run_sweep(b, v)))
        return rc;
    if (v->anchors && b->anchors && (rc = run_anchors(b, v)))
        return rc;
    return SC_OK;
}

static void goal(bench *b, json_t *goals, const char *what, double value, double target,
                 int at_most, const char *unit)
{
    int met = isfinite(value) ? (at_most ? value <= target : value >= target) : -1;
    json_array_append_new(goals, json_pack("{s:s, s:o, s:f, s:s, s:s, s:o}", "goal", what,
                                           "value", jnum(value), "target", target, "compare",
                                           at_most ? "<=" : ">=", "unit", unit, "met",
                                           met < 0 ? json_null() : json_boolean(met)));
    if (isfinite(value))
        say(b, "  %-50s %9.2f %-2s (goal %s %g %s)  %s\n", what, value, unit,
            at_most ? "<=" : ">=", target, unit, met ? "met" : "MISSED");
    else
        say(b, "  %-50s %9s    (goal %s %g %s)  not measured\n", what, "-",
            at_most ? "<=" : ">=", target, unit);
}

static void fmt_ms(char *buf, size_t n, double x)
{
    if (isfinite(x))
        snprintf(buf, n, "%.2f", x);
    else
        snprintf(buf, n, "-");
}

static void summary(bench *b, const char *vname)
{
    const bengine *e = first_threaded(b);
    json_t *goals = json_array();
    int N = b->threads_max;
    char name[128], c[5][32];
    say(b, "\n== headline: %s, %dx%d, bilinear (ms per frame, median) ==\n", vname,
        b->width, b->height);
    say(b, "  %-14s %9s %9s %9s %9s %9s\n", "case", "serial", "1 thread", "N thread",
        "N min", "TF->frm");
    for (int iv = 0; iv < 2; iv++)
        for (int ea = 1; ea >= 0; ea--) {
            snprintf(name, sizeof name, "%s/%s", bviews[iv].name, ea ? "ea" : "mip");
            for (int k = 0; k < 3; k++)
                fmt_ms(c[k], sizeof c[k], b->head_ms[iv][ea][k]);
            fmt_ms(c[3], sizeof c[3], ea ? b->head_tf[iv][2] : NAN);
            fmt_ms(c[4], sizeof c[4], b->head_min[iv][ea]);
            say(b, "  %-14s %9s %9s %9s %9s %9s\n", name, c[0], c[1], c[2], c[4], c[3]);
        }
    say(b, "  (N = %d threads, %s engine; N min = fastest frame at N threads, the least\n"
           "  disturbed by other work; TF->frm = transfer-function change to the next "
           "finished frame)\n",
        N, e ? e->name : "-");
    if (isfinite(b->head_t1_ms[1]))
        say(b, "  frontal ea with ea.termination=1 (no early termination): %.2f ms at %d "
               "threads vs %.2f ms at 0.99 (x%.2f); 1 thread %.2f vs %.2f ms\n",
            b->head_t1_ms[1], N, b->head_t1_ert[1], b->head_t1_ms[1] / b->head_t1_ert[1],
            b->head_t1_ms[0], b->head_t1_ert[0]);
    if (isfinite(b->sweep_ratio[0]) || isfinite(b->sweep_ratio[1]))
        say(b, "  sweep, slowest / fastest azimuth at %d threads: ea %.2f, mip %.2f\n", N,
            b->sweep_ratio[0], b->sweep_ratio[1]);
    if (strcmp(vname, "ch2-256")) {
        json_object_set_new(b->root, "goals", goals);
        return;
    }

    say(b, "\n== goals (issue 3, \"What it must show\"; %s engine, %d threads) ==\n",
        e ? e->name : "-", N);
    for (int iv = 0; iv < 2; iv++) {
        const char *vn = bviews[iv].name;
        snprintf(name, sizeof name, "%s ea median", vn);
        goal(b, goals, name, b->head_ms[iv][1][2], 3.5, 1, "ms");
        snprintf(name, sizeof name, "%s mip median", vn);
        goal(b, goals, name, b->head_ms[iv][0][2], 8, 1, "ms");
        snprintf(name, sizeof name, "%s ea: VolPack frame / ours", vn);
        goal(b, goals, name, 1.0 / b->ratio_vp[iv], 2, 0, "x");
        snprintf(name, sizeof name, "%s ea: VTK frame / ours", vn);
        goal(b, goals, name, 1.0 / b->ratio_vtk[iv][0], 15, 0, "x");
        snprintf(name, sizeof name, "%s mip: VTK frame / ours", vn);
        goal(b, goals, name, 1.0 / b->ratio_vtk[iv][1], 15, 0, "x");
        snprintf(name, sizeof name, "%s ea TF change -> frame", vn);
        goal(b, goals, name, b->head_tf[iv][2], 6, 1, "ms");
        snprintf(name, sizeof name, "%s ea: VolPack classify+frame / our TF change", vn);
        goal(b, goals, name, b->ratio_tf_vp[iv], 40, 0, "x");
        if (N >= 2) {
            snprintf(name, sizeof name, "%s ea: %d threads / 1 thread", vn, N);
            goal(b, goals, name, b->head_ms[iv][1][1] / b->head_ms[iv][1][2], 1.8, 0, "x");
            snprintf(name, sizeof name, "%s mip: %d threads / 1 thread", vn, N);
            goal(b, goals, name, b->head_ms[iv][0][1] / b->head_ms[iv][0][2], 1.8, 0, "x");
        }
    }
    goal(b, goals, "diagonal / frontal, ea", b->head_ms[1][1][2] / b->head_ms[0][1][2], 1.5, 1,
         "x");
    goal(b, goals, "diagonal / frontal, mip", b->head_ms[1][0][2] / b->head_ms[0][0][2], 1.5, 1,
         "x");
    json_object_set_new(b->root, "goals", goals);
}

static void run_plot(bench *b, const char *json_path)
{
    json_t *pl = json_object();
    char log[PATH_MAX + 32];
    snprintf(log, sizeof log, "%s/plot.log", b->outdir);
    if (!b->plot) {
        json_object_set_new(pl, "status", json_string("skipped: --no-plot"));
    } else if (access(PYTHON, X_OK) || access(b->plot_py, R_OK)) {
        say(b, "\nplots: skipped (%s or %s missing)\n", PYTHON, b->plot_py);
        json_object_set_new(pl, "status", json_string("skipped: python3 or plot.py missing"));
    } else {
        child c;
        char *argv[] = {"timeout", "300", PYTHON, b->plot_py, (char *)json_path,
                        (char *)b->outdir, NULL};
        remove(log);
        if (run_child(argv, log, &c)) {
            say(b, "\nplots: cannot run %s: %s\n", PYTHON, strerror(errno));
            json_object_set_new(pl, "status", json_string("failed"));
        } else if (c.status == 3) {
            say(b, "\nplots: skipped: %s has no matplotlib (scripts/setup-bench installs "
                   "python3-matplotlib)\n", PYTHON);
            json_object_set_new(pl, "status", json_string("skipped: no matplotlib"));
        } else if (c.status) {
            say(b, "\nplots: bench/plot.py failed (exit %d, see %s)\n", c.status, log);
            json_object_set_new(pl, "status", json_string("failed"));
        } else {
            json_t *files = json_array();
            for (char *s = c.out; s && *s;) {
                size_t n = strcspn(s, "\n");
                if (n)
                    json_array_append_new(files, json_stringn(s, n));
                s += n;
                if (*s)
                    s++;
            }
            json_object_set_new(pl, "status", json_string("ok"));
            say(b, "plots:    ");
            for (size_t i = 0; i < json_array_size(files); i++)
                say(b, " %s", json_string_value(json_array_get(files, i)));
            say(b, "%s\n", json_array_size(files) ? "" : " none (no sweep or thread data)");
            json_object_set_new(pl, "files", files);
        }
        free(c.out);
    }
    json_object_set_new(b->root, "plots", pl);
}

/* ------------------------------------------------------------------ */
/* bench --mpi: the paper's table 1 (every rank runs it; rank 0 reports) */

static const char bench_mpi_help[] =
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
    "\n"
    "  --out DIR        output folder (default out/bench)\n"
    "  --frames N       timed frames per case (default 5)\n"
    "  --threads N      threads per rank (default 1)\n"
    "  --size WxH       image size (default 512x512)\n"
    "  --engines LIST   MPI engines (default: every mpi-* engine)\n"
    "  --full           add the 512^3 phantom\n"
    "  --tiny           only a 48^3 phantom, 128x128, 2 frames (tests)\n"
    "  --mpi-composite auto|direct|swap   mpi-bricks' compositing (default auto)\n";

typedef struct mvol {
    const char *name, *what;
    int64_t n;
} mvol;

/* Writes (rank 0) or reads (all) one volume and runs its cases. */
static int mpi_volume(bench *b, const mvol *mv, int threads, json_t *jvols, json_t *jcases,
                      FILE *txt)
{
    sc_context *ctx = &b->ctx;
    const int rank = sc_mpi_rank(), nranks = sc_mpi_size();
    char path[PATH_MAX + 64], spec[96];
    sc_volume *vol = NULL;
    int rc = SC_OK;
    double make_ms = 0.0;

    snprintf(path, sizeof path, "%s/mpi-%s.raw", b->outdir, mv->name);
    snprintf(spec, sizeof spec, "%lldx%lldx%lld:uint8", (long long)mv->n, (long long)mv->n,
             (long long)mv->n);
    /* rank 0 makes the volume and writes it; nobody keeps it */
    if (rank == 0) {
        uint64_t t0 = sc_now_ns();
        sc_volume *src = NULL, *v = NULL;
        if (!strncmp(mv->name, "ch2", 3)) {
            sc_load_options lo = {0};
            const int64_t dim[3] = {mv->n, mv->n, mv->n};
            rc = sc_volume_load(ctx, CH2_PATH, &lo, &src);
            if (!rc)
                rc = sc_volume_resize(ctx, src, dim, 0, &v);
        } else {
            rc = sc_phantom_create(ctx, "shepp-logan", mv->n, 0, &v);
        }
        if (!rc && v->type != SC_U8)
            rc = sc_error(ctx, SC_EINTERNAL, "bench: %s is %s, not uint8", mv->name,
                          sc_dtype_name(v->type));
        if (!rc)
            rc = write_raw(b, v, path);
        sc_volume_destroy(&src);
        sc_volume_destroy(&v);
        make_ms = (double)(sc_now_ns() - t0) * 1e-6;
    }
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;
    sc_load_options lo = {0};
    lo.raw = spec;
    lo.raw_offset = 0;
    if (rank == 0) {
        json_array_append_new(jvols, json_pack("{s:s, s:s, s:s, s:s, s:I, s:f}", "name",
                                               mv->name, "what", mv->what, "file", path,
                                               "raw", spec, "bytes",
                                               (json_int_t)(mv->n * mv->n * mv->n),
                                               "make_ms", make_ms));
        say(b, "\n%s: %s, %s\n", mv->name, mv->what, spec);
        say(b, "%-12s %-9s %-4s %5s %9s %9s %6s %12s %12s %10s %10s\n", "engine", "view",
            "mode", "grid", "ms med", "ms min", "exch", "strip B", "comm B/frame",
            "tile MiB", "peak MiB");
    }
    sc_mpi_rank_report *rr = calloc((size_t)nranks, sizeof *rr);
    if (!rr) {
        sc_volume_destroy(&vol);
        return sc_error(ctx, SC_ENOMEM, "bench: out of memory");
    }
    const bmode *modes[2] = {&bmodes[0], &bmodes[2]};   /* mip, ea */
    int frames = b->frames;
    for (int ie = 0; ie < b->neng && !rc; ie++) {
        const bengine *e = &b->eng[ie];
        const int columns = e->id == SC_ENGINE_MPI_COLUMNS;
        int engine_failed = 0;
        /* every engine loads the volume its own way (every rank reads its
         * own part of the raw file); the peaks are from here on */
        sc_volume_destroy(&vol);
        sc_mpi_reset_peak();
        rc = e->id == SC_ENGINE_MPI_BRICKS ? sc_mpi_bricks_volume_load(ctx, path, &lo, &vol)
                                           : sc_mpi_volume_load(ctx, path, &lo, &vol);
        if (rc)
            break;
        for (int iv = 0; iv < 2 && !rc && !engine_failed; iv++)
            for (int im = 0; im < 2 && !rc && !engine_failed; im++) {
                sc_pipeline *p = NULL;
                sc_render_options ro = {0};
                sc_frame_stats st;
                sc_mpi_frame_report fr;
                double *ms = calloc((size_t)frames, sizeof *ms), first_ms = 0.0;
                if (!ms) {
                    rc = sc_error(ctx, SC_ENOMEM, "bench: out of memory");
                    break;
                }
                rc = sc_mpi_agree(ctx, make_pipeline(ctx, modes[im], "bilinear", &p));
                ro.engine = e->id;
                ro.width = b->width;
                ro.height = b->height;
                ro.view = bviews[iv].view;
                ro.threads = threads;
                /* warm-up: the first frame of this axis fetches the tiles */
                for (int k = -1; k < frames && !rc; k++) {
                    double t = 0.0;
                    sc_mpi_barrier();
                    memset(&st, 0, sizeof st);
                    int r = render_one(b, vol, p, &ro, &st, &t);
                    if (r) {
                        /* agreed inside the engine: the same on every rank */
                        if (rank == 0) {
                            say(b, "%-12s %-9s %-4s  error: %s\n", e->name, bviews[iv].name,
                                modes[im]->name, ctx->msg);
                            json_array_append_new(
                                jcases, json_pack("{s:s, s:s, s:s, s:s, s:s}", "volume",
                                                  mv->name, "engine", e->name, "view",
                                                  bviews[iv].name, "mode", modes[im]->name,
                                                  "error", ctx->msg));
                        }
                        memset(ctx, 0, sizeof *ctx);
                        engine_failed = 1;
                        break;
                    }
                    if (k < 0)
                        first_ms = t;
                    else
                        ms[k] = t;
                }
                if (!rc && !engine_failed) {
                    /* collective: every rank's memory, for any engine */
                    sc_mpi_rank_report *mem = calloc((size_t)nranks, sizeof *mem);
                    int nm = mem ? sc_mpi_memory_report(mem, nranks) : 0;
                    memset(&fr, 0, sizeof fr);
                    int n = columns ? sc_mpi_last_frame_report(&fr, rr, nranks) : 0;
                    if (!columns) {
                        memset(rr, 0, sizeof *rr * (size_t)nranks);
                        for (int r = 0; r < nranks; r++)
                            rr[r].rank = r;
                        n = rank == 0 ? nranks : 0;
                    }
                    for (int r = 0; r < nm && r < n; r++) {
                        rr[r].peak_rss_kib = mem[r].peak_rss_kib;
                        rr[r].hwm_kib = mem[r].hwm_kib;
                        rr[r].rss_kib = mem[r].rss_kib;
                    }
                    free(mem);
                    if (rank != 0)
                        goto next_case;
                    bstats s = stats_of(ms, frames);
                    uint64_t tile_max = 0, whole = 0;
                    long peak = 0, life = 0;
                    json_t *jr = json_array();
                    for (int r = 0; r < n; r++) {
                        if (rr[r].tile_bytes > tile_max)
                            tile_max = rr[r].tile_bytes;
                        if (rr[r].whole_bytes > whole)
                            whole = rr[r].whole_bytes;
                        if (rr[r].hwm_kib > peak)
                            peak = rr[r].hwm_kib;
                        if (rr[r].peak_rss_kib > life)
                            life = rr[r].peak_rss_kib;
                        json_array_append_new(
                            jr, json_pack("{s:i, s:b, s:i, s:[I,I,I,I], s:I, s:I, s:I, s:f, "
                                          "s:I, s:I, s:I}",
                                          "rank", rr[r].rank, "worker", rr[r].worker,
                                          "threads", rr[r].threads, "tile",
                                          (json_int_t)rr[r].tile[0], (json_int_t)rr[r].tile[1],
                                          (json_int_t)rr[r].tile[2], (json_int_t)rr[r].tile[3],
                                          "tile_bytes", (json_int_t)rr[r].tile_bytes,
                                          "whole_volume_bytes", (json_int_t)rr[r].whole_bytes,
                                          "strip_bytes_sent", (json_int_t)rr[r].sent_bytes,
                                          "composite_ms", rr[r].composite_ms, "peak_rss_kib",
                                          (json_int_t)rr[r].hwm_kib, "lifetime_peak_rss_kib",
                                          (json_int_t)rr[r].peak_rss_kib, "rss_kib",
                                          (json_int_t)rr[r].rss_kib));
                    }
                    char grid[16];
                    snprintf(grid, sizeof grid, "%dx%d", fr.px, fr.py);
                    say(b, "%-12s %-9s %-4s %5s %9.1f %9.1f %6llu %12llu %12llu %10.2f %10.1f\n",
                        e->name, bviews[iv].name, modes[im]->name, columns ? grid : "-", s.med,
                        s.min, (unsigned long long)fr.exchanges,
                        (unsigned long long)fr.strip_bytes,
                        (unsigned long long)st.comm_bytes, tile_max / 1048576.0,
                        peak / 1024.0);
                    json_array_append_new(
                        jcases,
                        json_pack("{s:s, s:s, s:s, s:o, s:s, s:i, s:i, s:i, s:i, s:o, s:f, "
                                  "s:I, s:I, s:I, s:I, s:f, s:I, s:I, s:I, s:o}",
                                  "volume", mv->name, "engine", e->name, "view",
                                  bviews[iv].name, "view_angles", jview(&bviews[iv].view),
                                  "mode", modes[im]->name, "ranks", nranks, "threads_per_rank",
                                  threads, "grid_x", fr.px, "grid_y", fr.py, "ms", jstats(&s),
                                  "first_frame_ms", first_ms, "exchanges",
                                  (json_int_t)fr.exchanges, "strip_bytes",
                                  (json_int_t)fr.strip_bytes, "reduce_bytes_per_rank",
                                  (json_int_t)fr.reduce_bytes, "comm_bytes",
                                  (json_int_t)st.comm_bytes, "reduce_ms", fr.reduce_ms,
                                  "max_tile_bytes", (json_int_t)tile_max,
                                  "max_peak_rss_kib", (json_int_t)peak,
                                  "whole_volume_bytes_held", (json_int_t)whole, "per_rank",
                                  jr));
                }
            next_case:
                sc_pipeline_destroy(&p);
                free(ms);
            }
        if (rc || engine_failed || !columns)
            continue;   /* re-tiling: the columns scheme only (bricks do not move) */
        /* re-tiling: alternate the three principal axes, every frame
         * re-tiles, first by the MPI_Alltoallv transposition of the ranks'
         * columns, then by fetching them again (re-read or scatter) */
        static const sc_view axes[3] = {{89, 0, 0}, {0, 89, 0}, {0, 0, 0}};
        static const char *const how_name[2] = {"transpose", "refetch"};
        for (int how = 0; how < 2 && !rc; how++) {
            sc_pipeline *p = NULL;
            sc_render_options ro = {0};
            double fetch[3][2] = {{NAN, NAN}, {NAN, NAN}, {NAN, NAN}};
            int nrep = 2;
            sc_mpi_set_retile(how ? SC_MPI_RETILE_REFETCH : SC_MPI_RETILE_TRANSPOSE);
            rc = sc_mpi_agree(ctx, make_pipeline(ctx, &bmodes[0], "bilinear", &p));
            ro.engine = e->id;
            ro.width = b->width;
            ro.height = b->height;
            ro.threads = threads;
            for (int k = 0; k < nrep && !rc; k++)
                for (int a = 0; a < 3 && !rc; a++) {
                    sc_frame_stats st;
                    double t = 0.0;
                    ro.view = axes[a];
                    sc_mpi_barrier();
                    if ((rc = render_one(b, vol, p, &ro, &st, &t)))
                        break;
                    fetch[a][k] = 0.0;
                    if (rank == 0) {
                        sc_mpi_frame_report fr;
                        int n = sc_mpi_last_frame_report(&fr, rr, nranks);
                        for (int r = 0; r < n; r++)
                            if (rr[r].fetch_ms > fetch[a][k])
                                fetch[a][k] = rr[r].fetch_ms;
                        if (!fr.retiled || fr.transposed != !how)
                            fetch[a][k] = NAN;
                    }
                }
            sc_pipeline_destroy(&p);
            if (!rc && rank == 0) {
                double m[3];
                for (int a = 0; a < 3; a++)
                    m[a] = fetch[a][0] < fetch[a][1] ? fetch[a][0] : fetch[a][1];
                say(b, "%-12s re-tiling on an axis change, %-9s (slowest rank, best of %d): "
                    "x %.1f ms, y %.1f ms, z %.1f ms\n", e->name, how_name[how], nrep, m[0],
                    m[1], m[2]);
                json_array_append_new(jcases,
                                      json_pack("{s:s, s:s, s:s, s:s, s:i, s:{s:o, s:o, s:o}}",
                                                "volume", mv->name, "engine", e->name, "what",
                                                "retile", "how", how_name[how], "ranks",
                                                nranks, "retile_ms", "x", jnum(m[0]), "y",
                                                jnum(m[1]), "z", jnum(m[2])));
            }
        }
        sc_mpi_set_retile(SC_MPI_RETILE_TRANSPOSE);
    }
    (void)txt;
    free(rr);
    sc_volume_destroy(&vol);
    if (rank == 0)
        remove(path);
    return rc;
}

static int bench_mpi(int argc, char **argv)
{
    bench B, *b = &B;
    int threads = 1, full = 0, status = CLI_BAD, rc = SC_OK, size_given = 0;
    const char *engines = NULL;
    char path[PATH_MAX + 64];
    uint64_t t_start = sc_now_ns();

    memset(b, 0, sizeof *b);
    b->outdir = "out/bench";
    b->frames = 5;
    b->width = b->height = 512;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--mpi"))
            continue;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            printf("%s", bench_mpi_help);
            return CLI_OK;
        } else if (!strcmp(a, "--full"))
            full = 1;
        else if (!strcmp(a, "--tiny"))
            b->tiny = 1;
        else if (!strcmp(a, "--out") || !strcmp(a, "--frames") || !strcmp(a, "--threads") ||
                 !strcmp(a, "--size") || !strcmp(a, "--engines") ||
                 !strcmp(a, "--mpi-composite")) {
            if (i + 1 >= argc)
                return cli_usage_error("bench: option %s needs a value", a);
            const char *v = argv[++i];
            if (!strcmp(a, "--mpi-composite")) {
                if (cli_mpi_composite(v))
                    return CLI_BAD;
            } else if (!strcmp(a, "--out")) {
                if (!*v)
                    return cli_usage_error("bench: --out: empty folder name");
                b->outdir = v;
            } else if (!strcmp(a, "--frames")) {
                if (parse_int_opt(a, v, 1, 100000, &b->frames))
                    return CLI_BAD;
            } else if (!strcmp(a, "--threads")) {
                if (parse_int_opt(a, v, 1, 1024, &threads))
                    return CLI_BAD;
            } else if (!strcmp(a, "--engines")) {
                engines = v;
            } else {
                if (cli_parse_wxh(v, &b->width, &b->height))
                    return cli_usage_error("bench: --size '%s': expected WxH, each 1..%d", v,
                                           SC_MAX_IMAGE);
                size_given = 1;
            }
        } else
            return cli_usage_error("bench --mpi: unknown option '%s' (see shearcast bench "
                                   "--mpi --help)", a);
    }
    if (b->tiny) {
        if (!size_given)
            b->width = b->height = 128;
        if (b->frames > 2)
            b->frames = 2;
    }
    if (engines) {
        if (parse_engines(b, engines))
            return CLI_BAD;
    } else {
        b->neng = 0;
        for (int e = 0; e < SC_ENGINE_COUNT && b->neng < MAX_ENGINES; e++) {
            const char *name = sc_engine_name((sc_engine)e);
            if (strncmp(name, "mpi-", 4))
                continue;
            b->eng[b->neng].id = (sc_engine)e;
            b->eng[b->neng].name = name;
            b->eng[b->neng].threaded = 1;
            b->neng++;
        }
    }
    if (!sc_mpi_built()) {
        fprintf(stderr, "shearcast: bench --mpi: not built (shearcast was built without MPI: "
                "install libopenmpi-dev and rebuild)\n");
        return CLI_BAD;
    }
    if (!sc_mpi_active() && sc_mpi_init(NULL, NULL, 1)) {
        fprintf(stderr, "shearcast: bench --mpi: MPI_Init failed\n");
        return CLI_FAIL;
    }
    const int rank = sc_mpi_rank(), nranks = sc_mpi_size();
    /* rank 0 makes the folder; everyone agrees on the outcome */
    if (rank == 0 && mkdir_p(b->outdir))
        rc = sc_error(&b->ctx, SC_EIO, "bench: --out %s: cannot create the folder: %s",
                      b->outdir, strerror(errno));
    if ((rc = sc_mpi_agree(&b->ctx, rc)))
        return cli_report(&b->ctx);

    json_t *jvols = json_array(), *jcases = json_array();
    if (rank == 0) {
        char *cmd = join_argv(argv);
        char when[64];
        time_t now = time(NULL);
        struct tm tmv;
        long cores = sysconf(_SC_NPROCESSORS_ONLN);
        strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", gmtime_r(&now, &tmv));
        b->root = json_object();
        json_object_set_new(b->root, "schema", json_string("shearcast-bench-mpi/1"));
        json_object_set_new(b->root, "version", json_string(SC_VERSION));
        json_object_set_new(b->root, "command",
                            cmd ? json_sprintf("mpirun -n %d shearcast %s", nranks, cmd)
                                : json_null());
        free(cmd);
        json_object_set_new(b->root, "date", json_string(when));
        json_object_set_new(b->root, "host", jhost());
        json_object_set_new(b->root, "ranks", json_integer(nranks));
        json_object_set_new(b->root, "threads_per_rank", json_integer(threads));
        json_object_set_new(b->root, "oversubscribed",
                            json_boolean((long)nranks * threads > cores));
        json_object_set_new(b->root, "settings",
                            json_pack("{s:i, s:[i,i], s:s, s:s, s:f, s:b, s:b}", "frames",
                                      b->frames, "image", b->width, b->height, "resample",
                                      "bilinear", "tf", TF_SPEC, "termination", ERT, "full",
                                      full, "tiny", b->tiny));
        json_object_set_new(b->root, "volumes", jvols);
        json_object_set_new(b->root, "cases", jcases);
        say(b, "shearcast bench --mpi %s: %d ranks x %d threads on %ld cores; %d frames per "
            "case after 1 warm-up; %dx%d; engines", SC_VERSION, nranks, threads, cores,
            b->frames, b->width, b->height);
        for (int i = 0; i < b->neng; i++)
            say(b, " %s", b->eng[i].name);
        say(b, "\n");
        if ((long)nranks * threads > cores)
            say(b, "note: %d ranks x %d threads share %ld cores (oversubscribed): the times "
                "below measure communication and oversubscription cost, not speed-up\n",
                nranks, threads, cores);
    }
    mvol vols[3];
    int nv = 0;
    if (b->tiny) {
        vols[nv++] = (mvol){"phantom-48", "Shepp-Logan phantom 48^3 (test mode)", 48};
    } else {
        if (access(CH2_PATH, R_OK) == 0) {
            vols[nv++] = (mvol){"ch2-128", "ch2 resized to 128^3, spacing 1", 128};
            vols[nv++] = (mvol){"ch2-256", "ch2 resized to 256^3, spacing 1", 256};
        } else if (rank == 0) {
            say(b, "skip: %s missing (Debian mricron-data): no brain cases\n", CH2_PATH);
        }
        if (full)
            vols[nv++] = (mvol){"phantom-512", "Shepp-Logan phantom 512^3", 512};
    }
    for (int i = 0; i < nv && !rc; i++)
        rc = mpi_volume(b, &vols[i], threads, jvols, jcases, NULL);
    if (rc) {
        status = cli_report(&b->ctx);
        goto out;
    }
    if (rank == 0) {
        double total = (double)(sc_now_ns() - t_start) * 1e-9;
        json_object_set_new(b->root, "total_s", json_real(total));
        snprintf(path, sizeof path, "%s/bench-mpi-%d.json", b->outdir, nranks);
        status = write_json(b, path);
        say(b, "\ncomm B/frame: strips between ranks plus the reduction of the intermediate "
            "image to rank 0; tile MiB: the largest rank's voxel copy (its columns and the "
            "edges); peak MiB: the largest rank's VmHWM since its volume was loaded\n");
        say(b, "%.2f s in all; results: %s\n", total, path);
    } else {
        status = CLI_OK;
    }
out:
    if (rank == 0)
        json_decref(b->root);
    else {
        json_decref(jvols);
        json_decref(jcases);
    }
    sc_image_destroy(&b->img);
    return status;
}

int cli_bench(int argc, char **argv)
{
    bench B, *b = &B;
    int status = CLI_BAD, rc = SC_OK;
    sc_volume *ch2 = NULL, *ch256 = NULL, *ph = NULL;
    char path[PATH_MAX + 64];
    uint64_t t_start = sc_now_ns();

    memset(b, 0, sizeof *b);
    b->outdir = "out/bench";
    b->frames = 10;
    b->threads_max = (int)sysconf(_SC_NPROCESSORS_ONLN);
    if (b->threads_max < 1)
        b->threads_max = 1;
    if (b->threads_max > MAX_THREADS)
        b->threads_max = MAX_THREADS;
    b->anchors = -1;
    b->plot = 1;
    b->width = b->height = 512;
    b->anchor_timeout = 300;
    for (int iv = 0; iv < 2; iv++) {
        b->ratio_vp[iv] = b->ratio_tf_vp[iv] = NAN;
        b->ratio_vtk[iv][0] = b->ratio_vtk[iv][1] = NAN;
        b->head_t1_ms[iv] = b->head_t1_ert[iv] = NAN;
        b->sweep_ratio[iv] = NAN;
        for (int k = 0; k < 3; k++) {
            b->head_ms[iv][0][k] = b->head_ms[iv][1][k] = NAN;
            b->head_tf[iv][k] = NAN;
        }
        b->head_min[iv][0] = b->head_min[iv][1] = NAN;
    }
    default_engines(b);
    int size_given = 0;
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--mpi"))
            return bench_mpi(argc, argv);

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            printf("%s", bench_help);
            return CLI_OK;
        } else if (!strcmp(a, "--quick"))
            b->quick = 1;
        else if (!strcmp(a, "--tiny"))   /* hidden: 48^3 phantom only (tests) */
            b->tiny = 1;
        else if (!strcmp(a, "--anchors"))
            b->anchors = 1, b->anchors_explicit = 1;
        else if (!strcmp(a, "--no-anchors"))
            b->anchors = 0;
        else if (!strcmp(a, "--no-plot"))
            b->plot = 0;
        else if (!strcmp(a, "--out") || !strcmp(a, "--frames") || !strcmp(a, "--threads-max") ||
                 !strcmp(a, "--cases") || !strcmp(a, "--engines") || !strcmp(a, "--size") ||
                 !strcmp(a, "--anchor-timeout")) {
            if (i + 1 >= argc)
                return cli_usage_error("bench: option %s needs a value", a);
            const char *v = argv[++i];
            if (!strcmp(a, "--out")) {
                if (!*v)
                    return cli_usage_error("bench: --out: empty folder name");
                b->outdir = v;
            } else if (!strcmp(a, "--frames")) {
                if (parse_int_opt(a, v, 1, 100000, &b->frames))
                    return CLI_BAD;
            } else if (!strcmp(a, "--threads-max")) {
                if (parse_int_opt(a, v, 1, MAX_THREADS, &b->threads_max))
                    return CLI_BAD;
            } else if (!strcmp(a, "--cases"))
                b->filter = v;
            else if (!strcmp(a, "--engines")) {
                if (parse_engines(b, v))
                    return CLI_BAD;
            } else if (!strcmp(a, "--size")) {
                if (cli_parse_wxh(v, &b->width, &b->height))
                    return cli_usage_error("bench: --size '%s': expected WxH, each 1..%d", v,
                                           SC_MAX_IMAGE);
                size_given = 1;
            } else {
                char *end;
                double s = strtod(v, &end);
                if (end == v || *end || !isfinite(s) || s <= 0 || s > 86400)
                    return cli_usage_error("bench: --anchor-timeout '%s': expected seconds "
                                           "(0..86400]", v);
                b->anchor_timeout = s;
            }
        } else
            return cli_usage_error("bench: unknown option '%s' (see shearcast bench --help)", a);
    }
    if (b->tiny) {
        if (!size_given)
            b->width = b->height = 128;
        b->anchors = 0;
    }

    if (mkdir_p(b->outdir)) {
        fprintf(stderr, "shearcast: bench: --out %s: cannot create the folder: %s\n", b->outdir,
                strerror(errno));
        return CLI_BAD;
    }
    snprintf(path, sizeof path, "%s/bench.txt", b->outdir);
    b->txt = fopen(path, "w");
    if (!b->txt) {
        fprintf(stderr, "shearcast: bench: %s: cannot create: %s\n", path, strerror(errno));
        return CLI_BAD;
    }
    locate_tools(b);
    if (b->anchors != 0) {
        b->have_volpack = file_exists_x(b->volpack);
        b->have_vtk = access(b->vtk, R_OK) == 0 && python_has("vtk");
        if (b->anchors < 0)
            b->anchors = b->have_volpack || b->have_vtk;
        if (b->anchors) {
            snprintf(path, sizeof path, "%s/anchors", b->outdir);
            if (mkdir_p(path)) {
                fprintf(stderr, "shearcast: bench: %s: cannot create the folder: %s\n", path,
                        strerror(errno));
                fclose(b->txt);
                return CLI_BAD;
            }
            snprintf(path, sizeof path, "%s/anchors/anchors.log", b->outdir);
            remove(path);
        }
    }

    /* The JSON document */
    b->root = json_object();
    b->jcases = json_array();
    b->jsweep = json_array();
    b->janchors = json_array();
    {
        char *cmd = join_argv(argv);
        char when[64];
        time_t now = time(NULL);
        struct tm tmv;
        strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", gmtime_r(&now, &tmv));
        json_object_set_new(b->root, "schema", json_string(BENCH_SCHEMA));
        json_object_set_new(b->root, "version", json_string(SC_VERSION));
        json_object_set_new(b->root, "command",
                            cmd ? json_sprintf("shearcast %s", cmd) : json_null());
        free(cmd);
        json_object_set_new(b->root, "date", json_string(when));
        json_object_set_new(b->root, "host", jhost());
        json_t *eng = json_array();
        for (int i = 0; i < b->neng; i++)
            json_array_append_new(eng, json_pack("{s:s, s:b}", "name", b->eng[i].name,
                                                 "threaded", b->eng[i].threaded));
        int fl = b->frames > 2 ? (b->frames + 1) / 2 : b->frames;
        json_object_set_new(
            b->root, "settings",
            json_pack("{s:i, s:i, s:i, s:i, s:[i,i], s:b, s:b, s:o, s:o, s:s, s:f, s:f, s:[f,f], "
                      "s:i, s:b, s:f}",
                      "frames", b->frames, "frames_large", fl, "frames_sweep", fl, "threads_max",
                      b->threads_max, "image", b->width, b->height, "quick", b->quick, "tiny",
                      b->tiny, "cases", b->filter ? json_string(b->filter) : json_null(),
                      "engines", eng, "tf", TF_SPEC, "tf_change_step", TF_STEP, "termination",
                      ERT, "window", 0.0, 255.0, "anchor_rounds", ROUNDS, "anchors", b->anchors,
                      "anchor_timeout_s", b->anchor_timeout));
        json_object_set_new(b->root, "volumes", json_array());
        json_object_set_new(b->root, "cases", b->jcases);
        json_object_set_new(b->root, "sweep", b->jsweep);
        json_t *ja = json_object();
        json_object_set_new(ja, "enabled", json_boolean(b->anchors));
        json_object_set_new(ja, "volpack", json_pack("{s:s, s:b}", "path", b->volpack,
                                                     "available", b->have_volpack));
        json_object_set_new(ja, "vtk", json_pack("{s:s, s:s, s:b}", "path", b->vtk, "python",
                                                 PYTHON, "available", b->have_vtk));
        json_object_set_new(ja, "volume_file", json_null());
        json_object_set_new(ja, "cases", b->janchors);
        json_object_set_new(b->root, "anchors", ja);
    }

    say(b, "shearcast bench %s: %d cores, threads 1..%d, engines", SC_VERSION,
        (int)sysconf(_SC_NPROCESSORS_ONLN), b->threads_max);
    for (int i = 0; i < b->neng; i++)
        say(b, " %s", b->eng[i].name);
    say(b, "; %d frames per run after 1 warm-up; output %s/\n", b->frames, b->outdir);
    if (b->anchors)
        say(b, "anchors: VolPack %s, VTK %s\n", b->have_volpack ? b->volpack : "missing",
            b->have_vtk ? b->vtk : "missing");
    else
        say(b, "anchors: off\n");

    int flarge = b->frames > 2 ? (b->frames + 1) / 2 : b->frames;
    if (b->tiny) {
        bvol v = {"tiny", "Shepp-Logan phantom 48^3 (test mode)", NULL, b->frames, 1, 1, 0, 1};
        uint64_t t0 = sc_now_ns();
        if ((rc = sc_phantom_create(&b->ctx, "shepp-logan", 48, 0, &ph)))
            goto report;
        v.vol = ph;
        if ((rc = run_volume(b, &v, "demo:shepp-logan:48", (double)(sc_now_ns() - t0) * 1e-6)))
            goto report;
        sc_volume_destroy(&ph);
    } else {
        bvol vn = {"ch2", "real brain ch2.nii.gz as is", NULL, b->frames, 0, 0, 0, 0};
        bvol v256 = {"ch2-256", "ch2 resized to 256^3, spacing 1 (the anchors' volume)", NULL,
                     b->frames, 1, 1, 1, 1};
        int want_n = any_wanted(b, &vn), want_256 = any_wanted(b, &v256);
        if ((want_n || want_256) && access(CH2_PATH, R_OK)) {
            say(b, "\nskip: %s missing (Debian mricron-data): no brain cases\n", CH2_PATH);
            want_n = want_256 = 0;
        }
        if (want_n || want_256) {
            sc_load_options lo = {0};
            uint64_t t0 = sc_now_ns();
            if ((rc = sc_volume_load(&b->ctx, CH2_PATH, &lo, &ch2)))
                goto report;
            double load_ms = (double)(sc_now_ns() - t0) * 1e-6;
            if (want_n) {
                vn.vol = ch2;
                if ((rc = run_volume(b, &vn, CH2_PATH, load_ms)))
                    goto report;
            }
            if (want_256) {
                const int64_t dim[3] = {256, 256, 256};
                t0 = sc_now_ns();
                if ((rc = sc_volume_resize(&b->ctx, ch2, dim, 0, &ch256)))
                    goto report;
                ch256->spacing[0] = ch256->spacing[1] = ch256->spacing[2] = 1.0;
                double make_ms = (double)(sc_now_ns() - t0) * 1e-6;
                sc_volume_destroy(&ch2);
                if (ch256->type != SC_U8) {
                    rc = sc_error(&b->ctx, SC_EINTERNAL, "bench: ch2 resized is %s, not uint8",
                                  sc_dtype_name(ch256->type));
                    goto report;
                }
                snprintf(b->raw256, sizeof b->raw256, "%s/ch2_256.raw", b->outdir);
                if ((rc = write_raw(b, ch256, b->raw256)))
                    goto report;
                json_object_set_new(json_object_get(b->root, "anchors"), "volume_file",
                                    json_pack("{s:s, s:s, s:s, s:s}", "path", b->raw256, "raw",
                                              "256x256x256:uint8", "window", "0,255", "tf",
                                              TF_SPEC));
                v256.vol = ch256;
                if ((rc = run_volume(b, &v256, CH2_PATH " resized", make_ms)))
                    goto report;
                sc_volume_destroy(&ch256);
            }
            sc_volume_destroy(&ch2);
        }
        bvol vp = {"phantom-512", "Shepp-Logan phantom 512^3", NULL, flarge, 0, 0, 0, 0};
        if (!b->quick && any_wanted(b, &vp)) {
            uint64_t t0 = sc_now_ns();
            if ((rc = sc_phantom_create(&b->ctx, "shepp-logan", 512, 0, &ph)))
                goto report;
            vp.vol = ph;
            if ((rc = run_volume(b, &vp, "demo:shepp-logan:512",
                                 (double)(sc_now_ns() - t0) * 1e-6)))
                goto report;
            sc_volume_destroy(&ph);
        }
    }

    summary(b, b->tiny ? "tiny" : "ch2-256");
    {
        struct rusage self, kids;
        char load[128];
        getrusage(RUSAGE_SELF, &self);
        getrusage(RUSAGE_CHILDREN, &kids);
        read_first_line("/proc/loadavg", NULL, load, sizeof load);
        json_object_set_new(json_object_get(b->root, "host"), "loadavg_end", json_string(load));
        json_object_set_new(b->root, "peak_rss_kib", json_integer(self.ru_maxrss));
        json_object_set_new(b->root, "children_peak_rss_kib", json_integer(kids.ru_maxrss));
        double total = (double)(sc_now_ns() - t_start) * 1e-9;
        json_object_set_new(b->root, "total_s", json_real(total));
        say(b, "\npeak RSS %.1f MiB (anchors: %.1f MiB); %.1f s in all; load average %s\n",
            self.ru_maxrss / 1024.0, kids.ru_maxrss / 1024.0, total, load);
    }
    snprintf(path, sizeof path, "%s/bench.json", b->outdir);
    if ((status = write_json(b, path)) != CLI_OK)
        goto out;
    say(b, "results:   %s, %s/bench.txt\n", path, b->outdir);
    run_plot(b, path);
    status = write_json(b, path);
    goto out;
report:
    (void)rc;
    status = cli_report(&b->ctx);
out:
    if (b->txt)
        fclose(b->txt);
    json_decref(b->root);
    sc_image_destroy(&b->img);
    sc_volume_destroy(&ch2);
    sc_volume_destroy(&ch256);
    sc_volume_destroy(&ph);
    return status;
}
