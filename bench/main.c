/* bench/: the benchmark program, its goals and paths (goals.json).
 *
 * shearcast bench: the reproducible benchmark suite (issue 3, items 6-7;
 * bench/README.md).  Volumes (the real brain ch2 as is, it resized to 256³
 * with spacing 1, a 512³ Shepp–Logan phantom), views, modes and engines
 * through the public API; tables on the console and in DIR/bench.txt,
 * everything in DIR/bench.json, plots by bench/plot.py.  This file: the
 * entry, the set-up, the volumes and the end of a run. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>
#include "bench.h"
#include "suite.h"

static void defaults(bench *b)
{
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
        b->sweep_ratio[iv] = NAN;
        for (int m = 0; m < BM_COUNT; m++) {
            b->ratio_vp[iv][m] = b->ratio_vtk[iv][m] = b->ratio_tf_vp[iv][m] = NAN;
            b->head_min[iv][m] = NAN;
            for (int k = 0; k < 3; k++)
                b->head_ms[iv][m][k] = b->head_tf[iv][m][k] = NAN;
        }
    }
    default_engines(b);
}

/* The output folder, DIR/bench.txt, and the anchors' folder and log. */
static int open_output(bench *b)
{
    char path[PATH_MAX + 64];
    if (mkdir_p(b->outdir)) {
        fprintf(stderr, "shearcast: bench: --out %s: cannot create the folder: %s\n",
                b->outdir, strerror(errno));
        return BENCH_BAD;
    }
    snprintf(path, sizeof path, "%s/bench.txt", b->outdir);
    if (!(b->txt = fopen(path, "w"))) {
        fprintf(stderr, "shearcast: bench: %s: cannot create: %s\n", path, strerror(errno));
        return BENCH_BAD;
    }
    if (b->anchors == 0)
        return BENCH_OK;
    find_anchors(b);
    if (b->anchors < 0)
        b->anchors = b->have_volpack || b->have_vtk;
    if (!b->anchors)
        return BENCH_OK;
    snprintf(path, sizeof path, "%s/anchors", b->outdir);
    if (mkdir_p(path)) {
        fprintf(stderr, "shearcast: bench: %s: cannot create the folder: %s\n", path,
                strerror(errno));
        return BENCH_BAD;
    }
    snprintf(path, sizeof path, "%s/anchors/anchors.log", b->outdir);
    remove(path);
    return BENCH_OK;
}

/* bench.json before the first case: settings, empty sections. */
static void start_document(bench *b, char **argv)
{
    b->root = jdocument(BENCH_SCHEMA, "", argv);
    b->jcases = json_array();
    b->jsweep = json_array();
    b->janchors = json_array();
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
                                             b->python, "available", b->have_vtk));
    json_object_set_new(ja, "volume_file", json_null());
    json_object_set_new(ja, "cases", b->janchors);
    json_object_set_new(b->root, "anchors", ja);
}

static void print_intro(bench *b)
{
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
}

static double ms_since(uint64_t t0)
{
    return (double)(sc_now_ns() - t0) * 1e-6;
}

/* A Shepp-Logan phantom of n³ as volume v. */
static int run_phantom(bench *b, bvol *v, int64_t n, const char *source)
{
    sc_volume *ph = NULL;
    uint64_t t0 = sc_now_ns();
    int rc = sc_phantom_create(&b->ctx, "shepp-logan", n, 0, &ph);
    if (!rc) {
        v->vol = ph;
        rc = run_volume(b, v, source, ms_since(t0));
    }
    sc_volume_destroy(&ph);
    return rc;
}

/* ch2 resized to 256³, spacing 1, written as DIR/ch2_256.raw for the
 * anchors, then its sections; *ch2 is destroyed once resized. */
static int run_ch2_256(bench *b, bvol *v, sc_volume **ch2)
{
    const int64_t dim[3] = {256, 256, 256};
    char source[PATH_MAX + 16];
    sc_volume *ch256 = NULL;
    uint64_t t0 = sc_now_ns();
    int rc = sc_volume_resize(&b->ctx, *ch2, dim, 0, &ch256);
    double make_ms = ms_since(t0);
    sc_volume_destroy(ch2);   /* the 256^3 copy is all that is needed now */
    if (rc)
        return rc;
    ch256->spacing[0] = ch256->spacing[1] = ch256->spacing[2] = 1.0;
    if (ch256->type != SC_U8) {
        rc = sc_error(&b->ctx, SC_EINTERNAL, "bench: ch2 resized is %s, not uint8",
                      sc_dtype_name(ch256->type));
        goto out;
    }
    snprintf(b->raw256, sizeof b->raw256, "%s/ch2_256.raw", b->outdir);
    if ((rc = write_raw(b, ch256, b->raw256)))
        goto out;
    json_object_set_new(json_object_get(b->root, "anchors"), "volume_file",
                        json_pack("{s:s, s:s, s:s, s:s}", "path", b->raw256, "raw",
                                  "256x256x256:uint8", "window", "0,255", "tf", TF_SPEC));
    v->vol = ch256;
    snprintf(source, sizeof source, "%s resized", b->ch2);
    rc = run_volume(b, v, source, make_ms);
out:
    sc_volume_destroy(&ch256);
    return rc;
}

/* The real brain as is and resized; the 512³ phantom unless --quick. */
static int run_volumes(bench *b)
{
    bvol vn = {"ch2", "real brain ch2.nii.gz as is", NULL, b->frames, 0, 0, 0, 0, 1};
    bvol v256 = {"ch2-256", "ch2 resized to 256^3, spacing 1 (the anchors' volume)", NULL,
                 b->frames, 1, 1, 1, 1, 1};
    int flarge = b->frames > 2 ? (b->frames + 1) / 2 : b->frames;
    bvol vp = {"phantom-512", "Shepp-Logan phantom 512^3", NULL, flarge, 0, 0, 0, 0, 0};
    int want_n = any_wanted(b, &vn), want_256 = any_wanted(b, &v256), rc = SC_OK;
    if ((want_n || want_256) && access(b->ch2, R_OK)) {
        say(b, "\nskip: %s missing (Debian mricron-data): no brain cases\n", b->ch2);
        want_n = want_256 = 0;
    }
    if (want_n || want_256) {
        sc_load_options lo = {0};
        sc_volume *ch2 = NULL;
        uint64_t t0 = sc_now_ns();
        if ((rc = sc_volume_load(&b->ctx, b->ch2, &lo, &ch2)))
            return rc;
        double load_ms = ms_since(t0);
        vn.vol = ch2;
        if (want_n)
            rc = run_volume(b, &vn, b->ch2, load_ms);
        if (!rc && want_256)
            rc = run_ch2_256(b, &v256, &ch2);
        sc_volume_destroy(&ch2);
        if (rc)
            return rc;
    }
    if (!b->quick && any_wanted(b, &vp))
        rc = run_phantom(b, &vp, 512, "demo:shepp-logan:512");
    return rc;
}

/* Load, memory and time at the end, into the document and the console. */
static void finish_document(bench *b, uint64_t t_start)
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

static int run_suite(bench *b, char **argv, uint64_t t_start)
{
    char path[PATH_MAX + 64];
    int rc, status;
    start_document(b, argv);
    print_intro(b);
    if (b->tiny) {
        bvol v = {"tiny", "Shepp-Logan phantom 48^3 (test mode)", NULL, b->frames, 1, 1, 0, 1,
                  1};
        rc = run_phantom(b, &v, 48, "demo:shepp-logan:48");
    } else {
        rc = run_volumes(b);
    }
    if (rc)
        return bench_report(&b->ctx);
    summary(b, b->tiny ? "tiny" : "ch2-256");
    finish_document(b, t_start);
    snprintf(path, sizeof path, "%s/bench.json", b->outdir);
    if ((status = write_json(b, path)) != BENCH_OK)
        return status;
    say(b, "results:   %s, %s/bench.txt\n", path, b->outdir);
    run_plot(b, path);
    return write_json(b, path);
}

int bench_main(int argc, char **argv)
{
    bench B, *b = &B;
    uint64_t t_start = sc_now_ns();
    int status;

    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--mpi"))
            return bench_mpi(argc, argv);
    defaults(b);
    if ((status = bench_options(b, argc, argv)))
        return status == BENCH_HELP ? BENCH_OK : status;
    if (b->tiny) {
        if (!b->size_given)
            b->width = b->height = 128;
        b->anchors = 0;
    }
    if (!(status = bench_config(b)) && !(status = open_output(b)))
        status = run_suite(b, argv, t_start);
    if (b->txt)
        fclose(b->txt);
    json_decref(b->root);
    json_decref(b->cfg);
    sc_image_destroy(&b->img);
    return status;
}
