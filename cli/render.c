/* shearcast render: one volume, one view, one PNG, JPEG or WebP — with the
 * contract's options, handler selection, --set for any handler parameter,
 * and per-handler timings (the paper's table 2); or a turntable of N views
 * (cli/turntable.c).  --state/--save-state: a saved session. */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <shearcast/mpi.h>
#include "cli.h"

static const char render_head[] =
    "usage: shearcast render IN -o OUT.png|OUT.jpg|OUT.webp [options]\n"
    "       shearcast render --state FILE [IN] -o OUT.png|OUT.jpg|OUT.webp [options]\n"
    "       shearcast render IN --turntable N -o SPIN.webp|frames/%03d.png [options]\n"
    "\n"
    "IN is a volume file (.nii .nii.gz .nrrd .nhdr .den, or raw with --raw),\n"
    "a DICOM series (its folder or any of its files)\n"
    "or a built-in phantom: demo, demo:shepp-logan[:N], demo:marschner-lobb[:N].\n"
    "\n";

typedef struct render_args {
    cli_frame f;
    sc_load_options lopt;
    cli_operand in;            /* IN */
    const char *out;
    sc_write_options wopt;     /* --bit-depth, --quality (0: not given) */
    const char *preset;        /* --preset NAME, or NULL */
    const char *state;         /* --state FILE, or NULL */
    const char *save_state;    /* --save-state FILE, or NULL */
    sc_state *st;              /* --state's document, read once */
    int repeat;
    int timings;               /* -1: none, else an index of timing_formats */
    cli_turntable tt;          /* --turntable N, --fps, --print-views */
} render_args;

static const sc_enum_item timing_formats[] = {
    {"table", "a table per handler"}, {"json", "one JSON object"}, {NULL}};

#define R(f) offsetof(render_args, f)
static const sc_option render_output[] = {
    {{"output", "the image to write (required), in the format its\n"
      "extension names: .png, .jpg or .jpeg, .webp\n"
      "(lossless; an animation with --turntable)", SC_PARAM_STRING, R(out)},
     .metavar = "FILE", .short_name = 'o'},
    {{"bit-depth", "PNG bits per channel: 8 (default, RGB) or 16 (grey:\n"
      "the grey modes, mip xray minip average, without a\n"
      "colour map)", SC_PARAM_INT, R(wopt.bit_depth), {.i = 0}, 8, 16},
     .metavar = "8|16"},
    {{"quality", "JPEG quality 1..100 (default 90); WebP: lossy at\n"
      "that quality (default lossless)", SC_PARAM_INT, R(wopt.quality),
      {.i = 0}, 1, 100}, .metavar = "Q"},
    {{NULL}}};
static const sc_option render_preset[] = {
    {{"preset", "a rendering preset (mode, shading, colour map,\n"
      "opacity, window in one; see below); applied first,\n"
      "so --mode, --tf, --window, --set ... given anywhere\n"
      "change it", SC_PARAM_STRING, R(preset)}, .metavar = "NAME"},
    {{NULL}}};
static const sc_option render_state[] = {
    {{"state", "a saved session (docs/sessions.md): volume, camera,\n"
      "image, engine, handlers and every parameter; applied\n"
      "first, so IN and the options given change it", SC_PARAM_STRING, R(state)},
     .metavar = "FILE"},
    {{"save-state", "also write this image's session to FILE (JSON,\n"
      "written atomically; --state FILE renders it again)", SC_PARAM_STRING,
      R(save_state)}, .metavar = "FILE"},
    {{NULL}}};
static const sc_option render_run[] = {
    {{"repeat", "render the frame N times (for timing)", SC_PARAM_INT, R(repeat),
      {.i = 1}, 1, 100000}, .metavar = "N"},
    {{"timings", "print per-handler times (median over --repeat)", SC_PARAM_ENUM,
      R(timings), {.i = -1}, .items = timing_formats},
     .metavar = "[table|json]", .flags = SC_OPTION_OPTIONAL, .implicit = "table"},
    {{NULL}}};

static void print_tail(void)
{
    printf("\npresets (--preset):\n");
    for (const sc_preset *p = sc_presets(); p->name; p++)
        printf("  %-11s %s (%s data)\n", p->name, p->label,
               !strcmp(p->modality, "any") ? "any" : !strcmp(p->modality, "ct") ? "CT" : "MR");
    cli_print_engines();
}

/* --state FILE: the document's values take the place of the tables'
 * defaults, and the command line is walked again over them (without the
 * defaults), so that every option given, wherever it stands, wins; IN
 * too.  CLI_GO or the exit status. */
static int state_options(int argc, char **argv, const sc_option_group *groups,
                         render_args *a)
{
    sc_context ctx = {0};
    sc_state *s;
    struct stat sb;
    int rc;
    if (sc_state_read(&ctx, a->state, &a->st))
        return cli_report(&ctx);
    s = a->st;
    a->f.ro.engine = s->engine;
    a->f.ro.zoom = s->zoom;
    a->f.ro.view = s->view;
    a->f.ro.space = s->space;
    a->f.ro.threads = s->threads;
    a->f.ro.ray_step = s->ray_step;
    a->f.ro.generic = s->generic;
    a->f.size[0] = s->width;
    a->f.size[1] = s->height;
    a->lopt.raw = s->raw;
    a->lopt.raw_offset = s->raw_offset;
    a->lopt.volume_index = s->volume_index;
    a->lopt.series = s->series;
    a->wopt.bit_depth = s->bit_depth;
    a->wopt.quality = s->quality;
    /* the lists start again: the second walk appends what was given */
    sc_option_list_free(&a->f.views);
    sc_option_list_free(&a->f.sets);
    sc_option_list_free(&a->f.clips);
    a->in.value = NULL;
    if ((rc = cli_options_given("render", argc, argv, groups, cli_one_operand, &a->in,
                                render_head, print_tail)) != CLI_GO)
        return rc;
    if (!a->in.value) {
        a->in.value = s->volume;
        if (strcmp(s->volume, "demo") && strncmp(s->volume, "demo:", 5) &&
            stat(s->volume, &sb) != 0)
            return cli_usage_error("%s: volume.path: '%s': %s (give IN to use another "
                                   "volume)", a->state, s->volume, strerror(errno));
    }
    return CLI_GO;
}

/* --save-state FILE: the session of the image just written. */
static int save_state(sc_context *ctx, const render_args *a, const sc_render_options *ro,
                      sc_pipeline *p)
{
    sc_state *s = NULL;
    int rc;
    if ((rc = sc_state_create(ctx, &s)) ||
        (rc = sc_state_set_string(ctx, &s->volume, a->in.value)) ||
        (rc = sc_state_set_string(ctx, &s->raw, a->lopt.raw)) ||
        (rc = sc_state_set_string(ctx, &s->series, a->lopt.series)))
        goto out;
    s->raw_offset = a->lopt.raw_offset;
    s->volume_index = a->lopt.volume_index;
    s->space = ro->space;
    s->view = ro->view;
    s->zoom = ro->zoom;
    s->width = ro->width;
    s->height = ro->height;
    s->bit_depth = a->wopt.bit_depth;
    s->quality = a->wopt.quality;
    s->engine = ro->engine;
    s->threads = ro->threads;
    s->ray_step = ro->ray_step;
    s->generic = ro->generic;
    if (!(rc = sc_state_capture(ctx, s, p)))
        rc = sc_state_write(ctx, a->save_state, s);
    if (rc)
        sc_error_prefix(ctx, "--save-state");
out:
    sc_state_destroy(&s);
    return rc;
}

/* The options into a, the render options into a->f.ro: CLI_GO or the exit
 * status. */
static int render_parse(int argc, char **argv, render_args *a)
{
    sc_context ctx = {0};
    const sc_option_group groups[] = {
        {NULL, render_output, a}, {NULL, render_preset, a}, {NULL, render_state, a},
        {NULL, cli_frame_options, &a->f},
        {NULL, cli_engine_options(), &a->f}, {NULL, cli_composite_options, &a->f},
        {NULL, render_run, a}, {"turntable:", cli_turntable_options, &a->tt},
        CLI_LOAD_GROUP(&a->lopt), {NULL}};
    int st = cli_options("render", argc, argv, groups, cli_one_operand, &a->in,
                         render_head, print_tail);
    if (st != CLI_GO)
        return st;
    if (a->state && (st = state_options(argc, argv, groups, a)) != CLI_GO)
        return st;
    if (!a->in.value)
        return cli_usage_error("render: no input volume (see shearcast render --help)");
    if (!a->out)
        return cli_usage_error("render: no output file: give -o OUT.png");
    /* the output's format from its extension, checked before any work */
    sc_image_format fmt;
    if (sc_image_format_of(&ctx, a->out, &fmt))
        return cli_report(&ctx);
    if (a->wopt.bit_depth && a->wopt.bit_depth != 8 && a->wopt.bit_depth != 16)
        return cli_usage_error("render: --bit-depth %d: 8 or 16", a->wopt.bit_depth);
    if (fmt != SC_IMAGE_PNG && a->wopt.bit_depth == 16)
        return cli_usage_error("render: --bit-depth 16: a %s is 8-bit (16 bits are "
                               "PNG only: -o OUT.png)", sc_image_format_name(fmt));
    if (fmt == SC_IMAGE_PNG && a->wopt.quality)
        return cli_usage_error("render: --quality is for JPEG and WebP output (-o OUT.jpg, "
                               "OUT.webp), and %s is a PNG", a->out);
    a->f.ro.width = a->f.size[0];
    a->f.ro.height = a->f.size[1];
    if (a->f.views.n &&
        sc_view_parse(&ctx, a->f.views.v[a->f.views.n - 1], &a->f.ro.view))
        return cli_report(&ctx);
    if ((st = cli_turntable_check(&a->tt, a->out, fmt, a->f.views.n > 0,
                                  &a->f.ro.view)) != CLI_GO)
        return st;
    if (a->tt.frames && (a->repeat > 1 || a->timings >= 0))
        return cli_usage_error("render: --%s is for one frame, not --turntable",
                               a->repeat > 1 ? "repeat" : "timings");
    if (a->f.composite >= 0)
        sc_mpi_set_composite((sc_mpi_composite)a->f.composite);
    sc_mpi_set_timeout(a->f.mpi_timeout);
    const sc_preset *pr;
    if (a->preset && sc_preset_lookup(&ctx, a->preset, &pr)) {
        sc_error_prefix(&ctx, "--preset");
        return cli_report(&ctx);
    }
    /* a window from the data's percentiles: every rank must see the same
     * data, which the MPI engines' ranks do not hold */
    if (a->preset && pr->window_kind == SC_PRESET_WINDOW_PERCENTILE &&
        (sc_engine_class_get(a->f.ro.engine)->flags & SC_ENGINE_DISTRIBUTED) &&
        isnan(a->f.window[0]))
        return cli_usage_error("--preset %s: its window comes from the data's "
                               "percentiles, which engine %s does not hold on every "
                               "rank; give --window LO,HI (shearcast info FILE prints "
                               "the preset's)", a->preset, sc_engine_name(a->f.ro.engine));
    return CLI_GO;
}

/* The pipeline of the options: --state's handlers and parameters first,
 * then the preset (its window from vol's data where it takes one: NULL,
 * auto), then the shorthands and every --set (cli_frame_pipeline), so
 * explicit options win; committed. */
static int render_pipeline(sc_context *ctx, sc_pipeline *p, const render_args *a,
                           const sc_volume *vol)
{
    if (a->st && sc_state_apply(ctx, a->st, p, a->state))
        return ctx->code;
    if (a->preset && sc_pipeline_apply_preset(ctx, p, a->preset, vol))
        return sc_error_prefix(ctx, "--preset");
    if (cli_frame_pipeline(ctx, p, &a->f))
        return ctx->code;
    return sc_pipeline_commit(ctx, p);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Per-frame measurements of the --repeat frames: frame times without
 * handler clocks, and the handler times of the frames with them. */
typedef struct samples {
    int nframes, ntimed;
    double *frame_ms, *tframe_ms, *stage_ms[SC_STAGE_COUNT], *setup_ms, *over_ms;
    uint64_t last_samples, last_comm_bytes, last_skipped;
    double last_comm_ms;
} samples;

static int samples_alloc(samples *m, int repeat)
{
    int ok = 1;
    double **all[] = {&m->frame_ms, &m->tframe_ms, &m->setup_ms, &m->over_ms};
    for (size_t k = 0; k < sizeof all / sizeof all[0]; k++)
        ok &= (*all[k] = calloc((size_t)repeat, sizeof(double))) != NULL;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        ok &= (m->stage_ms[s] = calloc((size_t)repeat, sizeof(double))) != NULL;
    return ok ? 0 : -1;
}

static void samples_free(samples *m)
{
    free(m->frame_ms);
    free(m->tframe_ms);
    free(m->setup_ms);
    free(m->over_ms);
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        free(m->stage_ms[s]);
}

static void print_timings(const render_args *a, const sc_render_options *ro_,
                          sc_pipeline *p, samples *m)
{
    const sc_render_options ro = *ro_;
    const int repeat = a->repeat, nframes = m->nframes, ntimed = m->ntimed;
    double *frame_ms = m->frame_ms, *tframe_ms = m->tframe_ms, *setup_ms = m->setup_ms,
           *over_ms = m->over_ms, **stage_ms = m->stage_ms;
    const uint64_t last_samples = m->last_samples, last_comm_bytes = m->last_comm_bytes;
    const uint64_t last_skipped = m->last_skipped;
    const double last_comm_ms = m->last_comm_ms;
    double fmin = frame_ms[0], fmax = frame_ms[0];
    for (int r = 1; r < nframes; r++) {
        if (frame_ms[r] < fmin) fmin = frame_ms[r];
        if (frame_ms[r] > fmax) fmax = frame_ms[r];
    }
    double fmed = median(frame_ms, nframes);
    if (a->timings == 1) {
        printf("{\"engine\": \"%s\", \"frames\": %d, \"frame_ms\": "
               "{\"median\": %.4f, \"min\": %.4f, \"max\": %.4f}, "
               "\"handlers\": {",
               sc_engine_name(ro.engine), nframes, fmed, fmin, fmax);
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            printf("%s\"%s.%s\": %.4f", s ? ", " : "",
                   sc_stage_name((sc_stage)s),
                   sc_pipeline_active(p, (sc_stage)s)->cls->name,
                   median(stage_ms[s], ntimed));
        printf("}, \"setup_ms\": %.4f, \"overhead_ms\": %.4f, \"samples\": %llu, "
               "\"skipped\": %llu, \"comm_bytes\": %llu, \"comm_ms\": %.4f",
               median(setup_ms, ntimed), median(over_ms, ntimed),
               (unsigned long long)last_samples, (unsigned long long)last_skipped,
               (unsigned long long)last_comm_bytes, last_comm_ms);
        sc_mpi_composite_report cr;
        if (ro.engine == SC_ENGINE_MPI_BRICKS && sc_mpi_last_composite(&cr))
            printf(", \"composite\": {\"scheme\": \"%s\", \"bricks\": %d, \"rounds\": %d, "
                   "\"sent_bytes\": %llu, \"max_sent_bytes\": %llu, "
                   "\"max_recv_bytes\": %llu, \"cost_direct\": %llu, "
                   "\"cost_swap\": %llu, \"ms\": %.4f}",
                   cr.scheme == SC_MPI_COMPOSITE_SWAP ? "swap" : "direct", cr.bricks,
                   cr.rounds, (unsigned long long)cr.sent_bytes,
                   (unsigned long long)cr.max_sent_bytes,
                   (unsigned long long)cr.max_recv_bytes,
                   (unsigned long long)cr.cost_direct, (unsigned long long)cr.cost_swap,
                   cr.ms);
        /* every rank's voxel copy and memory (rank 0 gathered them at the
         * end of the last frame): the peak is the process' VmHWM so far
         * (getrusage ru_maxrss where /proc is not there) */
        int nr = (ro.engine == SC_ENGINE_MPI_COLUMNS || ro.engine == SC_ENGINE_MPI_BRICKS)
                     ? sc_mpi_last_frame_report(NULL, NULL, 0) : 0;
        sc_mpi_rank_report *rr = nr ? calloc((size_t)nr, sizeof *rr) : NULL;
        sc_mpi_frame_report fr;
        if (rr && sc_mpi_last_frame_report(&fr, rr, nr) == nr) {
            /* the image bytes of the frame's compositing, halo and final
             * gather (mpi_warp.c): into rank 0 against the final image */
            printf(", \"image_bytes\": {\"total\": %llu, \"into_rank0\": %llu, "
                   "\"max_recv_rank\": %llu, \"max_sent_rank\": %llu, "
                   "\"final_image\": %llu}",
                   (unsigned long long)fr.image_bytes, (unsigned long long)fr.rank0_recv_bytes,
                   (unsigned long long)fr.max_recv_bytes, (unsigned long long)fr.max_sent_bytes,
                   (unsigned long long)fr.final_bytes);
            printf(", \"ranks\": [");
            for (int r = 0; r < nr; r++)
                printf("%s{\"rank\": %d, \"worker\": %d, \"threads\": %d, "
                       "\"tile_bytes\": %llu, \"whole_volume_bytes\": %llu, "
                       "\"image_sent_bytes\": %llu, \"image_recv_bytes\": %llu, "
                       "\"peak_rss_kib\": %ld, \"rss_kib\": %ld, \"samples\": %llu, "
                       "\"skipped\": %llu}",
                       r ? ", " : "", rr[r].rank, rr[r].worker, rr[r].threads,
                       (unsigned long long)rr[r].tile_bytes,
                       (unsigned long long)rr[r].whole_bytes,
                       (unsigned long long)rr[r].image_sent_bytes,
                       (unsigned long long)rr[r].image_recv_bytes,
                       rr[r].hwm_kib >= 0 ? rr[r].hwm_kib : rr[r].peak_rss_kib, rr[r].rss_kib,
                       (unsigned long long)rr[r].samples, (unsigned long long)rr[r].skipped);
            printf("]");
        }
        free(rr);
        printf("}\n");
    } else {
        double tmed = median(tframe_ms, ntimed);
        printf("%-24s %10s %7s\n", "handler", "ms", "%");
        for (int s = 0; s < SC_STAGE_COUNT; s++) {
            char name[64];
            double ms = median(stage_ms[s], ntimed);
            snprintf(name, sizeof name, "%s/%s", sc_stage_name((sc_stage)s),
                     sc_pipeline_active(p, (sc_stage)s)->cls->name);
            printf("%-24s %10.3f %6.1f%%\n", name, ms,
                   tmed > 0 ? 100.0 * ms / tmed : 0.0);
        }
        double su = median(setup_ms, ntimed), ov = median(over_ms, ntimed);
        printf("%-24s %10.3f %6.1f%%\n", "setup (factor, buffers)", su,
               tmed > 0 ? 100.0 * su / tmed : 0.0);
        printf("%-24s %10.3f %6.1f%%\n", "framework overhead", ov,
               tmed > 0 ? 100.0 * ov / tmed : 0.0);
        printf("%-24s %10.3f  (handler clocks on, median of %d)\n", "frame, timed", tmed,
               ntimed);
        printf("%-24s %10.3f  (median of %d; min %.3f, max %.3f; engine %s)\n",
               "frame", fmed, nframes, fmin, fmax, sc_engine_name(ro.engine));
        printf("Handler times cost one clock read per call (the paper's \"timing\");\n"
               "\"frame\" is measured without them%s.\n",
               repeat > 1 ? " (another N frames)" : " (not here: --repeat 1)");
    }
}

int cli_render(int argc, char **argv)
{
    sc_context ctx = {0};
    render_args a;
    sc_pipeline *p = NULL;
    sc_volume *vol = NULL;
    sc_image *img = NULL;
    samples m = {0};
    int status;

    cli_frame_init(&a.f);
    a.lopt = (sc_load_options){0};
    a.in = (cli_operand){"render", "input", NULL};
    a.out = NULL;
    a.wopt = (sc_write_options){0};
    a.preset = NULL;
    a.state = a.save_state = NULL;
    a.st = NULL;
    a.tt = (cli_turntable){0};
    if ((status = render_parse(argc, argv, &a)) != CLI_GO)
        goto out;
    sc_render_options ro = a.f.ro;
    const int repeat = a.repeat, timings = a.timings >= 0;
    status = CLI_BAD;

    /* The pipeline, checked before the volume is read: a preset, then
     * selections, the shorthand options and --set in order, so an
     * explicit --set wins. */
    if (sc_pipeline_create(&ctx, &p) || render_pipeline(&ctx, p, &a, NULL))
        goto report;

    /* mpi-columns, mpi-bricks: rank 0 reads (raw: every rank its own
     * columns or brick) */
    if (sc_engine_volume_load(&ctx, ro.engine, a.in.value, &a.lopt, &vol))
        goto report;
    /* a preset's window from the data: staged again over the same
     * pipeline with the volume, the explicit options again on top */
    if (a.preset && sc_preset_find(a.preset)->window_kind == SC_PRESET_WINDOW_PERCENTILE &&
        render_pipeline(&ctx, p, &a, vol))
        goto report;
    if (cli_labels_beside(&ctx, p, a.in.value))
        goto report;

    if (a.tt.frames) {
        status = cli_turntable_run(&ctx, &a.tt, vol, p, &ro, a.out, &a.wopt) ? cli_report(&ctx)
                                                                            : CLI_OK;
        goto out;
    }
    if (samples_alloc(&m, repeat)) {
        status = CLI_FAIL;
        goto out;
    }
    /* With --timings and --repeat N, the N frame times come from frames
     * rendered without per-handler clocks, and N more frames with them give
     * the handler times, so timing does not inflate frame_ms. */
    int total = timings && repeat > 1 ? 2 * repeat : repeat;
    for (int r = 0; r < total; r++) {
        sc_frame_stats st;
        ro.timings = timings && (repeat == 1 || r >= repeat);
        if (sc_render(&ctx, vol, p, &ro, &img, &st))
            goto report;
        m.last_samples = st.samples;
        m.last_skipped = st.skipped;
        m.last_comm_bytes = st.comm_bytes;
        m.last_comm_ms = st.comm_ms;
        if (!ro.timings || repeat == 1)
            m.frame_ms[m.nframes++] = st.frame_ms;
        if (ro.timings) {
            m.setup_ms[m.ntimed] = st.setup_ms;
            m.over_ms[m.ntimed] = st.overhead_ms;
            m.tframe_ms[m.ntimed] = st.frame_ms;
            for (int s = 0; s < SC_STAGE_COUNT; s++)
                m.stage_ms[s][m.ntimed] = st.stage_ms[s];
            m.ntimed++;
        }
    }
    if (sc_mpi_rank() == 0 && sc_image_write(&ctx, a.out, img, &a.wopt))
        goto report;
    if (sc_mpi_rank() == 0 && a.save_state && save_state(&ctx, &a, &ro, p))
        goto report;
    if (timings)
        print_timings(&a, &ro, p, &m);
    status = CLI_OK;
    goto out;
report:
    status = cli_report(&ctx);
out:
    cli_frame_free(&a.f);
    sc_state_destroy(&a.st);
    samples_free(&m);
    sc_image_destroy(&img);
    sc_volume_destroy(&vol);
    sc_pipeline_destroy(&p);
    return status;
}
