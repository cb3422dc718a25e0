/* What the files of the benchmark program share: its state, the suite's
 * tables and each file's functions (bench/README.md has what it measures;
 * bench.h is the entry the CLI calls). */
#ifndef SHEARCAST_BENCH_SUITE_H
#define SHEARCAST_BENCH_SUITE_H

#include <jansson.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <shearcast/shearcast.h>

/* Exit statuses (the CLI's): BENCH_HELP is "--help printed, exit 0". */
enum { BENCH_OK = 0, BENCH_FAIL = 1, BENCH_BAD = 2, BENCH_HELP = -1 };

#define BENCH_SCHEMA "shearcast-bench/1"
#define MAX_THREADS 256
#define MAX_ENGINES 16
#define ROUNDS 3
/* VolPack's opacity ramp, 0 below 40 and 1 above 200 on 0..255, per voxel
 * length (bench/anchors/README.md). */
#define TF_T0 0.156863
#define TF_SPEC "ramp:0.156863,0.784314,1"
/* The sharp transfer functions of issue 12, which one sample per slice
 * under-samples: the colour-map preset and a near-isosurface ramp. */
#define TF_PRESET "mr-default"
#define TF_ISO_T0 0.3
#define TF_ISO "ramp:0.3,0.45,1"
#define TF_STEP 0.0005  /* TF-change step per frame (bmode.tf_key) */
#define ERT 0.99        /* ea.termination, VolPack's VP_MAX_RAY_OPACITY */

/* ---- the suite's tables (cases.c) ------------------------------------ */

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
    int headline;          /* the BM_HEADLINE modes (ea termination=1) */
    int lit;               /* the BM_LIT modes (lit and sharp) */
} bvol;

/* Which cases of a volume a mode has (bmode.where). */
enum {
    BM_EVERY,              /* every volume, both views, nearest and bilinear */
    BM_HEADLINE,           /* volumes with `headline`: frontal, bilinear */
    BM_LIT,                /* volumes with `lit`: both views, bilinear */
};

/* One mode of the suite: a row of bmodes[], the only place a mode is
 * described; cases, the headline, the anchors and the goals read it. */
typedef struct bmode {
    const char *name;      /* in case ids */
    const char *integrate; /* handler */
    int ea;
    double termination;    /* ea.termination */
    const char *tf;        /* ea: sc_pipeline_apply_tf's SPEC (ramp or preset) */
    const char *shade;     /* shade handler; NULL: the default (none) */
    int where;             /* BM_EVERY, BM_HEADLINE, BM_LIT */
    /* the TF change: parameter staged before each frame, its value at
     * frame k is tf_base + tf_step·(k+1), then tf_base again */
    const char *tf_key;
    double tf_base, tf_step;
    /* anchors: an anchor case on volumes with `anchors` (frontal and
     * diagonal, bilinear); an extra volpack_anchor argument; non-NULL
     * no_volpack / no_vtk: that anchor is "absent", for this reason */
    int anchor;
    const char *volpack_arg;
    const char *no_volpack, *no_vtk;
} bmode;

enum {
    BM_MIP, BM_XRAY, BM_EA, BM_EA_T1, BM_EA_LIT, BM_EA_MR, BM_EA_MR_LIT, BM_EA_ISO,
    BM_COUNT
};

typedef struct bviewdef {
    const char *name;
    sc_view view;
} bviewdef;

extern const bmode bmodes[BM_COUNT];
extern const bviewdef bviews[2];       /* frontal, diagonal */
extern const char *const bresample[2]; /* nearest, bilinear */

/* ---- the state of one run of the program ----------------------------- */

typedef struct bench {
    /* options (options.c) */
    const char *outdir;
    int quick, tiny, frames, threads_max, anchors, plot, width, height;
    int size_given;
    double anchor_timeout;
    const char *filter;
    bengine eng[MAX_ENGINES];
    int neng;
    int mpi_threads, mpi_full;     /* bench --mpi: threads per rank, 512^3 */
    const char *mpi_engines;       /* bench --mpi --engines, parsed later */
    /* goals.json (config.c): the document and the paths it names */
    json_t *cfg;
    char cfg_path[PATH_MAX + 64];
    char ch2[PATH_MAX], python[PATH_MAX];
    char volpack[PATH_MAX + 64], vtk[PATH_MAX + 64], plot_py[PATH_MAX + 64];
    /* state */
    sc_context ctx;
    sc_image *img;
    FILE *txt;             /* DIR/bench.txt: a copy of the console */
    json_t *root, *jcases, *jsweep, *janchors;
    char raw256[PATH_MAX + 64];
    int have_volpack, have_vtk;
    /* headline numbers for the summary (NaN when not measured), bilinear,
     * of the volume with the handler breakdown; [view][bmodes index] */
    double head_ms[2][BM_COUNT][3];  /* [serial, 1 thread, N threads] */
    double head_tf[2][BM_COUNT][3];  /* TF change, the same */
    double head_min[2][BM_COUNT];    /* fastest frame at N threads */
    /* ours / anchor (median of the rounds); VolPack classify + frame over
     * our TF change */
    double ratio_vp[2][BM_COUNT], ratio_vtk[2][BM_COUNT], ratio_tf_vp[2][BM_COUNT];
    double sweep_ratio[2];     /* max/min over azimuths, [ea, mip], N threads */
} bench;

/* ---- stats.c: order statistics ---------------------------------------- */

typedef struct bstats {
    int n;
    double med, min, max, q1, q3;
} bstats;

/* Sorts v in place; NaN everywhere when n < 1. */
bstats stats_of(double *v, int n);
double median_of(double *v, int n);

/* ---- report.c: console, JSON and files -------------------------------- */

/* Prints to stdout and DIR/bench.txt. */
void say(bench *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* "shearcast: MESSAGE" on stderr (one line); returns BENCH_BAD. */
int bench_fail(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
/* The context's error as one line; BENCH_FAIL for internal/out of memory
 * errors, else BENCH_BAD. */
int bench_report(const sc_context *ctx);
json_t *jnum(double x);            /* non-finite numbers become null */
json_t *jstats(const bstats *s);
json_t *jview(const sc_view *v);
/* "%.2f", or "-" when not finite. */
void fmt_num(char *buf, size_t n, double x);
/* The first line of a file (key NULL) or the value after "key:". */
void read_first_line(const char *path, const char *key, char *out, size_t n);
/* A new document: schema, version, command (prefix "shearcast" argv),
 * date, host. */
json_t *jdocument(const char *schema, const char *prefix, char **argv);
int write_json(bench *b, const char *path);
int mkdir_p(const char *path);
int write_raw(bench *b, const sc_volume *v, const char *path);

/* ---- child.c: child processes ----------------------------------------- */

typedef struct child {
    int status;            /* exit status; 124 timeout (timeout(1)); -1 not run */
    char *out;             /* stdout, owned */
    double wall_ms;
} child;

/* Runs argv (PATH lookup) with stdin from /dev/null, stdout captured and
 * stderr appended to errlog (NULL: /dev/null); -1 with errno if it could
 * not be started. */
int run_child(char *const argv[], const char *errlog, child *c);
/* The last line of text that parses as a JSON object; NULL if none. */
json_t *last_json_line(const char *text);
/* argv as one line, arguments with spaces quoted; malloc'ed. */
char *join_argv(char *const argv[]);
/* goals.json's python -c "import MODULE" succeeds. */
int python_has(const bench *b, const char *module);
/* bench/plot.py on the JSON: DIR/sweep.png, DIR/threads.png. */
void run_plot(bench *b, const char *json_path);

/* ---- config.c: bench/goals.json --------------------------------------- */

/* Finds and reads goals.json, resolves its paths and checks its goals. */
int bench_config(bench *b);

/* ---- options.c -------------------------------------------------------- */

/* The options of `shearcast bench` and of `bench --mpi`, one sc_option
 * table each: BENCH_OK, BENCH_HELP after printing the help, or the exit
 * status after printing the error. */
int bench_options(bench *b, int argc, char **argv);
int bench_mpi_options(bench *b, int argc, char **argv);
/* --engines LIST into b->eng (the exit status after printing an error). */
int parse_engines(bench *b, const char *list);
/* serial and every threaded engine but the reference and the MPI ones. */
void default_engines(bench *b);
/* every mpi-* engine. */
void default_mpi_engines(bench *b);

/* ---- run.c: one pipeline, one run ------------------------------------- */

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

int set_double(sc_context *ctx, sc_pipeline *p, const char *key, double v);
/* The pipeline of one case: mode, resample = warp, for ea the transfer
 * function and ea.termination, the shade handler, window 0,255. */
int make_pipeline(sc_context *ctx, const bmode *m, const char *resample,
                  sc_pipeline **out);
/* One sc_render into b->img, timed. */
int render_one(bench *b, const sc_volume *vol, sc_pipeline *p,
               const sc_render_options *ro, sc_frame_stats *st, double *ms);
/* A warm-up frame, `frames` timed frames, with tf (its tf_key; NULL or no
 * key: none) as many TF-change frames, with want_h as many frames with
 * handler clocks. */
int measure(bench *b, const sc_volume *vol, sc_pipeline *p, const bengine *e,
            int threads, const sc_view *view, int frames, const bmode *tf, int want_h,
            brun *r);
json_t *jrun(const brun *r, double serial_ms, double one_ms);
void print_run_header(bench *b);
void print_run(bench *b, const char *label, const brun *r, double serial_ms,
               double one_ms);

/* ---- cases.c, sweep.c, anchors.c, goals.c: the sections ---------------- */

/* --cases: comma-separated patterns, a glob when it has * ? [, else a
 * substring. */
int case_wanted(const bench *b, const char *id);
/* Any case of the volume is wanted. */
int any_wanted(const bench *b, const bvol *v);
/* Mode m has a case on v at view iv with resampler rs (bmode.where). */
int mode_runs(const bvol *v, const bmode *m, size_t iv, size_t rs);
/* The first threaded engine (the sweep's and the anchors' "ours"). */
const bengine *first_threaded(const bench *b);
/* The volume's cases, sweep and anchors. */
int run_volume(bench *b, bvol *v, const char *source, double make_ms);
int run_sweep(bench *b, const bvol *v);
/* Whether the anchors goals.json names are there. */
void find_anchors(bench *b);
int run_anchors(bench *b, const bvol *v);
/* The headline table, and goals.json's goals when vname is the 256^3
 * brain. */
void summary(bench *b, const char *vname);
/* Checks goals.json's "goals" (at load time, so a typo fails at once). */
int goals_check(const bench *b, const json_t *goals);

/* ---- mpi.c ------------------------------------------------------------ */

int bench_mpi(int argc, char **argv);

#endif
