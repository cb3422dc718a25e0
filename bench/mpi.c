/* bench --mpi: the paper's table 1 for this machine (every rank runs it,
 * rank 0 reports): the MPI engines on raw volumes that every rank reads
 * its own part of, per-rank memory and traffic, the cost of re-tiling. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include "suite.h"

typedef struct mvol {
    const char *name, *what;
    int64_t n;
} mvol;

/* What one volume's cases share. */
typedef struct mrun {
    bench *b;
    const mvol *mv;
    sc_volume *vol;
    sc_load_options lo;
    char path[PATH_MAX + 64], spec[96];
    int rank, nranks;
    sc_mpi_rank_report *rr;    /* nranks */
    json_t *jcases;
} mrun;

/* Rank 0 makes the volume (ch2 resized, or the phantom) and writes it as a
 * raw file; nobody keeps it.  *make_ms: how long that took. */
static int make_volume(mrun *m, double *make_ms)
{
    sc_context *ctx = &m->b->ctx;
    uint64_t t0 = sc_now_ns();
    sc_volume *src = NULL, *v = NULL;
    int rc;
    if (!strncmp(m->mv->name, "ch2", 3)) {
        sc_load_options lo = {0};
        const int64_t dim[3] = {m->mv->n, m->mv->n, m->mv->n};
        rc = sc_volume_load(ctx, m->b->ch2, &lo, &src);
        if (!rc)
            rc = sc_volume_resize(ctx, src, dim, 0, &v);
    } else {
        rc = sc_phantom_create(ctx, "shepp-logan", m->mv->n, 0, &v);
    }
    if (!rc && v->type != SC_U8)
        rc = sc_error(ctx, SC_EINTERNAL, "bench: %s is %s, not uint8", m->mv->name,
                      sc_dtype_name(v->type));
    if (!rc)
        rc = write_raw(m->b, v, m->path);
    sc_volume_destroy(&src);
    sc_volume_destroy(&v);
    *make_ms = (double)(sc_now_ns() - t0) * 1e-6;
    return rc;
}

static json_t *jrank(const sc_mpi_rank_report *r)
{
    return json_pack("{s:i, s:b, s:i, s:[I,I,I,I], s:I, s:I, s:I, s:I, s:I, s:f, s:I, s:I, "
                     "s:I, s:I, "
                     "s:I}",
                     "rank", r->rank, "worker", r->worker, "threads", r->threads, "tile",
                     (json_int_t)r->tile[0], (json_int_t)r->tile[1], (json_int_t)r->tile[2],
                     (json_int_t)r->tile[3], "tile_bytes", (json_int_t)r->tile_bytes,
                     "whole_volume_bytes", (json_int_t)r->whole_bytes, "strip_bytes_sent",
                     (json_int_t)r->sent_bytes, "image_bytes_sent",
                     (json_int_t)r->image_sent_bytes, "image_bytes_received",
                     (json_int_t)r->image_recv_bytes, "composite_ms", r->composite_ms,
                     "peak_rss_kib", (json_int_t)r->hwm_kib, "lifetime_peak_rss_kib",
                     (json_int_t)r->peak_rss_kib, "rss_kib", (json_int_t)r->rss_kib,
                     "samples", (json_int_t)r->samples, "skipped", (json_int_t)r->skipped);
}

/* Rank 0: one case's row and its entry of cases[]. */
static void report_case(mrun *m, const bengine *e, int iv, const bmode *mode, int n,
                        const sc_mpi_frame_report *fr, const sc_frame_stats *st,
                        double *ms, double first_ms, double *side_mpi, double *side_thr)
{
    bench *b = m->b;
    const int columns = e->id == SC_ENGINE_MPI_COLUMNS;
    bstats s = stats_of(ms, b->frames);
    bstats sm = stats_of(side_mpi, b->frames), sth = stats_of(side_thr, b->frames);
    const double ratio = sth.med > 0 ? sm.med / sth.med : NAN;
    uint64_t tile_max = 0, whole = 0;
    long peak = 0;
    json_t *jr = json_array();
    for (int r = 0; r < n; r++) {
        if (m->rr[r].tile_bytes > tile_max)
            tile_max = m->rr[r].tile_bytes;
        if (m->rr[r].whole_bytes > whole)
            whole = m->rr[r].whole_bytes;
        if (m->rr[r].hwm_kib > peak)
            peak = m->rr[r].hwm_kib;
        json_array_append_new(jr, jrank(&m->rr[r]));
    }
    char grid[16];
    snprintf(grid, sizeof grid, "%dx%d", fr->px, fr->py);
    char per[160] = "";
    for (int r = 0, at = 0; r < n && at < (int)sizeof per - 12; r++)
        at += snprintf(per + at, sizeof per - (size_t)at, "%s%.1f", r ? " " : "",
                       m->rr[r].hwm_kib / 1024.0);
    uint64_t skipped = 0;
    for (int r = 0; r < n; r++)
        skipped += m->rr[r].skipped;
    say(b, "%-12s %-9s %-6s %5s %9.1f %9.1f %8.1f %8.1f %6.2f %6llu %12llu %12llu %10llu %10llu "
        "%10.2f %10.1f  %s\n", e->name, bviews[iv].name, mode->name, columns ? grid : "-", s.med,
        s.min, sm.med, sth.med, ratio, (unsigned long long)fr->exchanges,
        (unsigned long long)fr->strip_bytes, (unsigned long long)st->comm_bytes,
        (unsigned long long)fr->rank0_recv_bytes, (unsigned long long)fr->max_recv_bytes,
        tile_max / 1048576.0, peak / 1024.0, per);
    json_array_append_new(
        m->jcases,
        json_pack("{s:s, s:s, s:s, s:o, s:s, s:i, s:i, s:i, s:i, s:o, s:f, "
                  "s:I, s:I, s:I, s:I, s:f, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:o}",
                  "volume", m->mv->name, "engine", e->name, "view", bviews[iv].name,
                  "view_angles", jview(&bviews[iv].view), "mode", mode->name, "ranks",
                  m->nranks, "threads_per_rank", b->mpi_threads, "grid_x", fr->px, "grid_y",
                  fr->py, "ms", jstats(&s), "first_frame_ms", first_ms, "exchanges",
                  (json_int_t)fr->exchanges, "strip_bytes", (json_int_t)fr->strip_bytes,
                  "reduce_bytes_per_rank", (json_int_t)fr->reduce_bytes, "comm_bytes",
                  (json_int_t)st->comm_bytes, "reduce_ms", fr->reduce_ms, "max_tile_bytes",
                  (json_int_t)tile_max, "max_peak_rss_kib", (json_int_t)peak,
                  "whole_volume_bytes_held", (json_int_t)whole, "image_bytes",
                  (json_int_t)fr->image_bytes, "image_bytes_into_rank0",
                  (json_int_t)fr->rank0_recv_bytes, "image_bytes_max_received_by_a_rank",
                  (json_int_t)fr->max_recv_bytes, "image_bytes_max_sent_by_a_rank",
                  (json_int_t)fr->max_sent_bytes, "final_image_bytes",
                  (json_int_t)fr->final_bytes, "per_rank", jr));
    json_t *jc = json_array_get(m->jcases, json_array_size(m->jcases) - 1);
    json_object_set_new(jc, "skipped_samples", json_integer((json_int_t)skipped));
    json_object_set_new(
        jc, "side_by_side",
        json_pack("{s:s, s:i, s:o, s:o, s:o}", "threads_engine", "threads", "threads",
                  m->nranks * (b->mpi_threads > 0 ? b->mpi_threads : 1), "mpi_ms",
                  jstats(&sm), "threads_ms", jstats(&sth), "ratio", jnum(ratio)));
}

/* After a case's frames (collective): the engine's per-rank report of the
 * last frame (either engine) into m->rr, with every rank's memory since
 * the case began (run_case reset the peaks).  Returns the ranks reported
 * (0 on ranks other than 0). */
static int gather_reports(mrun *m, sc_mpi_frame_report *fr)
{
    sc_mpi_rank_report *mem = calloc((size_t)m->nranks, sizeof *mem);
    int nm = mem ? sc_mpi_memory_report(mem, m->nranks) : 0;
    memset(fr, 0, sizeof *fr);
    memset(m->rr, 0, sizeof *m->rr * (size_t)m->nranks);
    int n = sc_mpi_last_frame_report(fr, m->rr, m->nranks);
    for (int r = 0; r < nm && r < n; r++) {
        m->rr[r].peak_rss_kib = mem[r].peak_rss_kib;
        m->rr[r].hwm_kib = mem[r].hwm_kib;
        m->rr[r].rss_kib = mem[r].rss_kib;
    }
    free(mem);
    return n;
}

/* Rank 0 sleeps this long before each threads frame of side_by_side, so
 * that the other ranks, waiting in a barrier, are past their spin
 * (SC_MPI_SPIN_NS, 50 ms, src/engine/mpi_deadline.h) and nap. */
#define SIDE_NAP_MS 60

/* The threads engine side by side with the MPI engine, in the same run
 * (collective): after a warm-up, `frames` rounds of one frame of the MPI
 * engine on every rank (pipeline p, options ro) and one frame of
 * `--engine threads` with ranks × threads-per-rank threads on rank 0
 * alone, over the whole volume (rank 0 reads it for this, after the case's
 * peaks were taken, and frees it), while the other ranks nap in a barrier:
 * the threads engine has the same cores.  Alternating frame by frame keeps
 * the load of a shared machine the same for both.  mpi_ms, thr_ms: the
 * rounds' frame times (rank 0's). */
static int side_by_side(mrun *m, const bmode *mode, sc_pipeline *p, const sc_render_options *ro,
                        double *mpi_ms, double *thr_ms)
{
    bench *b = m->b;
    sc_context *ctx = &b->ctx;
    sc_volume *whole = NULL;
    sc_pipeline *tp = NULL;
    sc_render_options rt = *ro;
    sc_frame_stats st;
    const struct timespec nap = {0, SIDE_NAP_MS * 1000000L};
    int rc = SC_OK;
    rt.engine = SC_ENGINE_THREADS;
    rt.threads = m->nranks * (b->mpi_threads > 0 ? b->mpi_threads : 1);
    if (m->rank == 0) {
        sc_load_options lo = m->lo;
        rc = sc_volume_load(ctx, m->path, &lo, &whole);
        if (!rc)
            rc = make_pipeline(ctx, mode, "bilinear", &tp);
    }
    rc = sc_mpi_agree(ctx, rc);
    for (int k = -1; k < b->frames && !rc; k++) {
        double t = 0.0, tt = 0.0;
        sc_mpi_barrier();
        rc = render_one(b, m->vol, p, ro, &st, &t);
        if (rc)
            break;
        sc_mpi_barrier();
        if (m->rank == 0) {
            nanosleep(&nap, NULL);
            rc = render_one(b, whole, tp, &rt, &st, &tt);
        }
        if ((rc = sc_mpi_agree(ctx, rc)))
            break;
        if (k >= 0) {
            mpi_ms[k] = t;
            thr_ms[k] = tt;
        }
    }
    sc_pipeline_destroy(&tp);
    sc_volume_destroy(&whole);
    return rc;
}

/* One view and mode: a warm-up frame (it fetches the axis's tiles), then
 * the timed frames.  *failed: the engine refused it (agreed on every rank,
 * reported on rank 0); the other cases of the engine are skipped. */
static int run_case(mrun *m, const bengine *e, int iv, const bmode *mode, int *failed)
{
    bench *b = m->b;
    sc_context *ctx = &b->ctx;
    sc_pipeline *p = NULL;
    sc_render_options ro = {0};
    sc_frame_stats st;
    sc_mpi_frame_report fr;
    double *ms = calloc((size_t)b->frames * 3, sizeof *ms), first_ms = 0.0;
    double *side_mpi = ms + b->frames, *side_thr = ms + 2 * b->frames;
    int rc;
    if (!ms)
        return sc_error(ctx, SC_ENOMEM, "bench: out of memory");
    /* the case's own peak: the last case's copies are freed (its pipeline
     * is gone), so the peak starts from what every rank holds now */
    sc_mpi_barrier();
    sc_mpi_reset_peak();
    rc = sc_mpi_agree(ctx, make_pipeline(ctx, mode, "bilinear", &p));
    ro.engine = e->id;
    ro.width = b->width;
    ro.height = b->height;
    ro.view = bviews[iv].view;
    ro.threads = b->mpi_threads;
    for (int k = -1; k < b->frames && !rc; k++) {
        double t = 0.0;
        sc_mpi_barrier();
        memset(&st, 0, sizeof st);
        if (render_one(b, m->vol, p, &ro, &st, &t)) {
            if (m->rank == 0) {
                say(b, "%-12s %-9s %-4s  error: %s\n", e->name, bviews[iv].name, mode->name,
                    ctx->msg);
                json_array_append_new(
                    m->jcases, json_pack("{s:s, s:s, s:s, s:s, s:s}", "volume", m->mv->name,
                                         "engine", e->name, "view", bviews[iv].name, "mode",
                                         mode->name, "error", ctx->msg));
            }
            memset(ctx, 0, sizeof *ctx);
            *failed = 1;
            break;
        }
        if (k < 0)
            first_ms = t;
        else
            ms[k] = t;
    }
    if (!rc && !*failed) {
        int n = gather_reports(m, &fr);
        sc_frame_stats st_case = st;
        rc = side_by_side(m, mode, p, &ro, side_mpi, side_thr);
        if (!rc && m->rank == 0)
            report_case(m, e, iv, mode, n, &fr, &st_case, ms, first_ms, side_mpi, side_thr);
    }
    sc_pipeline_destroy(&p);
    free(ms);
    return rc;
}

/* Re-tiling (the columns scheme only: bricks do not move): alternate the
 * three principal axes so every frame re-tiles, first by the
 * MPI_Alltoallv transposition of the ranks' columns, then by fetching them
 * again (re-read or scatter). */
static int run_retile(mrun *m, const bengine *e)
{
    static const sc_view axes[3] = {{89, 0, 0}, {0, 89, 0}, {0, 0, 0}};
    static const char *const how_name[2] = {"transpose", "refetch"};
    bench *b = m->b;
    int rc = SC_OK;
    for (int how = 0; how < 2 && !rc; how++) {
        sc_pipeline *p = NULL;
        sc_render_options ro = {0};
        double fetch[3][2] = {{NAN, NAN}, {NAN, NAN}, {NAN, NAN}};
        int nrep = 2;
        sc_mpi_set_retile(how ? SC_MPI_RETILE_REFETCH : SC_MPI_RETILE_TRANSPOSE);
        rc = sc_mpi_agree(&b->ctx, make_pipeline(&b->ctx, &bmodes[BM_MIP], "bilinear", &p));
        ro.engine = e->id;
        ro.width = b->width;
        ro.height = b->height;
        ro.threads = b->mpi_threads;
        for (int k = 0; k < nrep && !rc; k++)
            for (int a = 0; a < 3 && !rc; a++) {
                sc_frame_stats st;
                double t = 0.0;
                ro.view = axes[a];
                sc_mpi_barrier();
                if ((rc = render_one(b, m->vol, p, &ro, &st, &t)))
                    break;
                fetch[a][k] = 0.0;
                if (m->rank == 0) {
                    sc_mpi_frame_report fr;
                    int n = sc_mpi_last_frame_report(&fr, m->rr, m->nranks);
                    for (int r = 0; r < n; r++)
                        if (m->rr[r].fetch_ms > fetch[a][k])
                            fetch[a][k] = m->rr[r].fetch_ms;
                    if (!fr.retiled || fr.transposed != !how)
                        fetch[a][k] = NAN;
                }
            }
        sc_pipeline_destroy(&p);
        if (!rc && m->rank == 0) {
            double best[3];
            for (int a = 0; a < 3; a++)
                best[a] = fetch[a][0] < fetch[a][1] ? fetch[a][0] : fetch[a][1];
            say(b, "%-12s re-tiling on an axis change, %-9s (slowest rank, best of %d): "
                "x %.1f ms, y %.1f ms, z %.1f ms\n", e->name, how_name[how], nrep, best[0],
                best[1], best[2]);
            json_array_append_new(m->jcases,
                                  json_pack("{s:s, s:s, s:s, s:s, s:i, s:{s:o, s:o, s:o}}",
                                            "volume", m->mv->name, "engine", e->name, "what",
                                            "retile", "how", how_name[how], "ranks",
                                            m->nranks, "retile_ms", "x", jnum(best[0]), "y",
                                            jnum(best[1]), "z", jnum(best[2])));
        }
    }
    sc_mpi_set_retile(SC_MPI_RETILE_TRANSPOSE);
    return rc;
}

/* Every engine loads the volume its own way (every rank reads its own part
 * of the raw file; the peaks are from there on), then runs its cases. */
static int run_engines(mrun *m)
{
    static const bmode *const modes[3] = {&bmodes[BM_MIP], &bmodes[BM_EA],
                                          &bmodes[BM_EA_LIT]};
    bench *b = m->b;
    int rc = SC_OK;
    for (int ie = 0; ie < b->neng && !rc; ie++) {
        const bengine *e = &b->eng[ie];
        int failed = 0;
        sc_volume_destroy(&m->vol);
        rc = e->id == SC_ENGINE_MPI_BRICKS
                 ? sc_mpi_bricks_volume_load(&b->ctx, m->path, &m->lo, &m->vol)
                 : sc_mpi_volume_load(&b->ctx, m->path, &m->lo, &m->vol);
        if (rc)
            break;
        for (int iv = 0; iv < 2 && !rc && !failed; iv++)
            for (int im = 0; im < 3 && !rc && !failed; im++)
                rc = run_case(m, e, iv, modes[im], &failed);
        if (!rc && !failed && e->id == SC_ENGINE_MPI_COLUMNS)
            rc = run_retile(m, e);
    }
    return rc;
}

/* Writes (rank 0) or reads (all) one volume and runs its cases. */
static int mpi_volume(bench *b, const mvol *mv, json_t *jvols, json_t *jcases)
{
    mrun m = {0};
    double make_ms = 0.0;
    int rc = SC_OK;
    m.b = b;
    m.mv = mv;
    m.rank = sc_mpi_rank();
    m.nranks = sc_mpi_size();
    m.jcases = jcases;
    snprintf(m.path, sizeof m.path, "%s/mpi-%s.raw", b->outdir, mv->name);
    snprintf(m.spec, sizeof m.spec, "%lldx%lldx%lld:uint8", (long long)mv->n,
             (long long)mv->n, (long long)mv->n);
    if (m.rank == 0)
        rc = make_volume(&m, &make_ms);
    if ((rc = sc_mpi_agree(&b->ctx, rc)))
        return rc;
    m.lo.raw = m.spec;
    m.lo.raw_offset = 0;
    if (m.rank == 0) {
        json_array_append_new(jvols, json_pack("{s:s, s:s, s:s, s:s, s:I, s:f}", "name",
                                               mv->name, "what", mv->what, "file", m.path,
                                               "raw", m.spec, "bytes",
                                               (json_int_t)(mv->n * mv->n * mv->n),
                                               "make_ms", make_ms));
        say(b, "\n%s: %s, %s\n", mv->name, mv->what, m.spec);
        say(b, "%-12s %-9s %-6s %5s %9s %9s %8s %8s %6s %6s %12s %12s %10s %10s %10s %10s  %s\n",
            "engine", "view", "mode", "grid", "ms med", "ms min", "side", "threads", "ratio",
            "exch", "strip B", "comm B/frame", "rank0 in B", "max in B", "tile MiB", "peak MiB",
            "peak MiB per rank");
    }
    if (!(m.rr = calloc((size_t)m.nranks, sizeof *m.rr)))
        return sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
    rc = run_engines(&m);
    free(m.rr);
    sc_volume_destroy(&m.vol);
    if (m.rank == 0)
        remove(m.path);
    return rc;
}

/* Options, MPI, the output folder; BENCH_OK to go on, else the status. */
static int mpi_setup(bench *b, int argc, char **argv)
{
    int rc;
    memset(b, 0, sizeof *b);
    b->outdir = "out/bench";
    b->frames = 5;
    b->width = b->height = 512;
    b->mpi_threads = 1;
    if ((rc = bench_mpi_options(b, argc, argv)))
        return rc;
    if (b->tiny) {
        if (!b->size_given)
            b->width = b->height = 128;
        if (b->frames > 2)
            b->frames = 2;
    }
    if (b->mpi_engines) {
        if ((rc = parse_engines(b, b->mpi_engines)))
            return rc;
    } else {
        default_mpi_engines(b);
    }
    if ((rc = bench_config(b)))
        return rc;
    if (!sc_mpi_built()) {
        fprintf(stderr, "shearcast: bench --mpi: not built (shearcast was built without MPI: "
                "install libopenmpi-dev and rebuild)\n");
        return BENCH_BAD;
    }
    if (!sc_mpi_active() && sc_mpi_init(NULL, NULL, 1)) {
        fprintf(stderr, "shearcast: bench --mpi: MPI_Init failed\n");
        return BENCH_FAIL;
    }
    /* rank 0 makes the folder; everyone agrees on the outcome */
    rc = SC_OK;
    if (sc_mpi_rank() == 0 && mkdir_p(b->outdir))
        rc = sc_error(&b->ctx, SC_EIO, "bench: --out %s: cannot create the folder: %s",
                      b->outdir, strerror(errno));
    if ((rc = sc_mpi_agree(&b->ctx, rc)))
        return bench_report(&b->ctx);
    return BENCH_OK;
}

/* Rank 0: the document's head and the console's first lines. */
static void mpi_start(bench *b, char **argv, json_t *jvols, json_t *jcases)
{
    const int nranks = sc_mpi_size(), threads = b->mpi_threads;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    char prefix[64];
    snprintf(prefix, sizeof prefix, "mpirun -n %d ", nranks);
    b->root = jdocument("shearcast-bench-mpi/1", prefix, argv);
    json_object_set_new(b->root, "ranks", json_integer(nranks));
    json_object_set_new(b->root, "threads_per_rank", json_integer(threads));
    json_object_set_new(b->root, "oversubscribed",
                        json_boolean((long)nranks * threads > cores));
    json_object_set_new(b->root, "settings",
                        json_pack("{s:i, s:[i,i], s:s, s:s, s:f, s:b, s:b}", "frames",
                                  b->frames, "image", b->width, b->height, "resample",
                                  "bilinear", "tf", TF_SPEC, "termination", ERT, "full",
                                  b->mpi_full, "tiny", b->tiny));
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

/* The volumes of this run: the 48^3 phantom with --tiny, else the brain
 * at 128^3 and 256^3 (when it is there) and with --full the 512^3 phantom. */
static int mpi_volumes(bench *b, mvol *vols)
{
    int nv = 0;
    if (b->tiny) {
        vols[nv++] = (mvol){"phantom-48", "Shepp-Logan phantom 48^3 (test mode)", 48};
        return nv;
    }
    if (access(b->ch2, R_OK) == 0) {
        vols[nv++] = (mvol){"ch2-128", "ch2 resized to 128^3, spacing 1", 128};
        vols[nv++] = (mvol){"ch2-256", "ch2 resized to 256^3, spacing 1", 256};
    } else if (sc_mpi_rank() == 0) {
        say(b, "skip: %s missing (Debian mricron-data): no brain cases\n", b->ch2);
    }
    if (b->mpi_full)
        vols[nv++] = (mvol){"phantom-512", "Shepp-Logan phantom 512^3", 512};
    return nv;
}

int bench_mpi(int argc, char **argv)
{
    bench B, *b = &B;
    int status, rc = SC_OK;
    char path[PATH_MAX + 64];
    uint64_t t_start = sc_now_ns();
    mvol vols[3];

    if ((status = mpi_setup(b, argc, argv))) {
        json_decref(b->cfg);
        return status == BENCH_HELP ? BENCH_OK : status;
    }
    const int rank = sc_mpi_rank(), nranks = sc_mpi_size();
    json_t *jvols = json_array(), *jcases = json_array();
    if (rank == 0)
        mpi_start(b, argv, jvols, jcases);
    int nv = mpi_volumes(b, vols);
    for (int i = 0; i < nv && !rc; i++)
        rc = mpi_volume(b, &vols[i], jvols, jcases);
    if (rc) {
        status = bench_report(&b->ctx);
    } else if (rank == 0) {
        double total = (double)(sc_now_ns() - t_start) * 1e-9;
        json_object_set_new(b->root, "total_s", json_real(total));
        snprintf(path, sizeof path, "%s/bench-mpi-%d.json", b->outdir, nranks);
        status = write_json(b, path);
        say(b, "\nside, threads, ratio: medians of the same number of frames of this MPI "
            "engine and of --engine threads with ranks x threads-per-rank threads on rank 0 "
            "alone (the other ranks napping), alternating frame by frame in this run; ratio = "
            "side / threads\n");
        say(b, "comm B/frame: strips between ranks plus the reduction of the intermediate "
            "image to rank 0 (columns) or the compositing (bricks); tile MiB: the largest "
            "rank's voxel copy (its columns or brick and the edges); peak MiB: the largest "
            "rank's VmHWM during the case (reset at its start), then every rank's\n");
        say(b, "%.2f s in all; results: %s\n", total, path);
    } else {
        status = BENCH_OK;
    }
    if (rank == 0)
        json_decref(b->root);
    else {
        json_decref(jvols);
        json_decref(jcases);
    }
    json_decref(b->cfg);
    sc_image_destroy(&b->img);
    return status;
}
