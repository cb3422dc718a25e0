/* shearcast render: one volume, one view, one PNG — with the contract's
 * options, handler selection, --set for any handler parameter, and
 * per-handler timings (the paper's table 2). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "cli.h"

static const char render_help[] =
    "usage: shearcast render IN -o OUT.png [options]\n"
    "\n"
    "IN is a volume file (.nii .nii.gz .nrrd .nhdr .den, or raw with --raw)\n"
    "or a built-in phantom: demo, demo:shepp-logan[:N], demo:marschner-lobb[:N].\n"
    "\n"
    "  -o, --output FILE     PNG to write (required)\n"
    "  --size WxH            image size (default 512x512)\n"
    "  --zoom Z              pixels per object unit (default: fit the volume's\n"
    "                        bounding sphere, the same for every view)\n"
    "  --view AZ,EL,ROLL     degrees (default 0,0,0: +i right, +j up)\n"
    "  --pan X,Y             the eye-space point (object units) at the image\n"
    "                        centre (default 0,0: the volume's centre)\n"
    "  --mode M              integration: mip (default), xray, ea, minip, average\n"
    "  --window LO,HI        data values mapped to t = 0 and 1 (default: data range)\n"
    "  --gain G              xray attenuation per object unit (default 0.02)\n"
    "  --tf SPEC             ea transfer function: ramp:T0,T1,AMAX, a preset name\n"
    "                        (grey, hot, viridis, bone, ...) or FILE.json\n"
    "                        (ParaView colour-map preset)\n"
    "  --resample nearest|bilinear   slice resampling (default bilinear)\n"
    "  --warp nearest|bilinear       final 2-D warp (default bilinear)\n"
    "  --shade none|phong    lighting for ea (default none)\n"
    "  --set H.P=V           set any handler parameter (see shearcast handlers)\n"
    "  --engine E            rendering engine (default threads; see below)\n"
    "  --ray-step S          raycast engine: step in object units\n"
    "                        (default 0.25 x smallest spacing)\n"
    "  --threads N           worker threads (threads/grid: default all cores;\n"
    "                        MPI engines: per rank, default 1)\n"
    "  --generic             threads/grid engines: run the handlers, no fused kernels\n"
    "  --mpi-composite auto|direct|swap   mpi-bricks: composite the bricks by\n"
    "                        direct-send to rank 0 or binary swap (default auto:\n"
    "                        whichever moves fewer bytes on the critical path)\n"
    "  --repeat N            render the frame N times (for timing)\n"
    "  --timings [table|json] print per-handler times (median over --repeat)\n";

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

int cli_render(int argc, char **argv)
{
    sc_context ctx = {0};
    sc_load_options lopt = {0};
    sc_render_options ro = {0};
    sc_pipeline *p = NULL;
    sc_volume *vol = NULL;
    sc_image *img = NULL;
    const char *in = NULL, *outpath = NULL, *tf = NULL, *timings = NULL;
    const char *window = NULL, *gain = NULL;
    const char *select[SC_STAGE_COUNT] = {0};
    const char **sets = NULL;
    int nsets = 0, repeat = 1, status = CLI_BAD;
    uint64_t last_samples = 0, last_comm_bytes = 0;
    double last_comm_ms = 0.0;
    int nframes = 0, ntimed = 0;
    double *frame_ms = NULL, *tframe_ms = NULL, *stage_ms[SC_STAGE_COUNT] = {0}, *setup_ms = NULL,
           *over_ms = NULL;

    ro.engine = SC_ENGINE_THREADS;
    ro.width = ro.height = 512;
    sets = calloc((size_t)argc, sizeof *sets);
    if (!sets)
        return CLI_FAIL;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int lo = cli_load_option(argc, argv, &i, &lopt);
        if (lo < 0)
            goto out;
        if (lo > 0)
            continue;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            printf("%s\nengines:\n", render_help);
            for (int e = 0; e < SC_ENGINE_COUNT; e++)
                printf("  %-11s %s\n", sc_engine_name((sc_engine)e),
                       sc_engine_help((sc_engine)e));
            printf("\nvolume options:\n%s", cli_load_help);
            status = CLI_OK;
            goto out;
        }
        if (a[0] != '-' || !a[1]) {
            if (in) {
                cli_usage_error("render: more than one input ('%s' and '%s')", in, a);
                goto out;
            }
            in = a;
            continue;
        }
        if (!strcmp(a, "--generic")) {
            ro.generic = 1;
            continue;
        }
        if (!strcmp(a, "--timings")) {
            timings = "table";
            if (i + 1 < argc && (!strcmp(argv[i + 1], "table") ||
                                 !strcmp(argv[i + 1], "json")))
                timings = argv[++i];
            continue;
        }
        if (i + 1 >= argc) {
            cli_usage_error("render: option %s needs a value", a);
            goto out;
        }
        const char *v = argv[++i];
        if (!strcmp(a, "-o") || !strcmp(a, "--output"))
            outpath = v;
        else if (!strcmp(a, "--size")) {
            if (cli_parse_wxh(v, &ro.width, &ro.height)) {
                cli_usage_error("--size '%s': expected WxH, each 1..%d", v,
                                SC_MAX_IMAGE);
                goto out;
            }
        } else if (!strcmp(a, "--zoom")) {
            char *end;
            ro.zoom = strtod(v, &end);
            if (end == v || *end || !isfinite(ro.zoom) || ro.zoom <= 0) {
                cli_usage_error("--zoom '%s': expected a number > 0 (pixels "
                                "per object unit)", v);
                goto out;
            }
        } else if (!strcmp(a, "--view")) {
            if (sc_view_parse(&ctx, v, &ro.view)) {
                status = cli_report(&ctx);
                goto out;
            }
        } else if (!strcmp(a, "--pan")) {
            if (sc_parse_numbers(v, ro.view.pan, 2) != 2) {
                cli_usage_error("--pan '%s': expected X,Y (numbers, object units)", v);
                goto out;
            }
        } else if (!strcmp(a, "--mode"))
            select[SC_INTEGRATE] = v;
        else if (!strcmp(a, "--resample"))
            select[SC_RESAMPLE] = v;
        else if (!strcmp(a, "--warp"))
            select[SC_WARP] = v;
        else if (!strcmp(a, "--shade"))
            select[SC_SHADE] = v;
        else if (!strcmp(a, "--classify"))
            select[SC_CLASSIFY] = v;
        else if (!strcmp(a, "--window"))
            window = v;
        else if (!strcmp(a, "--gain"))
            gain = v;
        else if (!strcmp(a, "--tf"))
            tf = v;
        else if (!strcmp(a, "--set"))
            sets[nsets++] = v;
        else if (!strcmp(a, "--engine")) {
            if (sc_engine_parse(&ctx, v, &ro.engine)) {
                status = cli_report(&ctx);
                goto out;
            }
        } else if (!strcmp(a, "--ray-step")) {
            char *end;
            ro.ray_step = strtod(v, &end);
            if (end == v || *end || !isfinite(ro.ray_step) || ro.ray_step <= 0) {
                cli_usage_error("--ray-step '%s': expected a number > 0", v);
                goto out;
            }
        } else if (!strcmp(a, "--threads")) {
            char *end;
            long n = strtol(v, &end, 10);
            if (end == v || *end || n < 1 || n > 1024) {
                cli_usage_error("--threads '%s': expected 1..1024", v);
                goto out;
            }
            ro.threads = (int)n;
        } else if (!strcmp(a, "--mpi-composite")) {
            if (cli_mpi_composite(v))
                goto out;
        } else if (!strcmp(a, "--repeat")) {
            char *end;
            long n = strtol(v, &end, 10);
            if (end == v || *end || n < 1 || n > 100000) {
                cli_usage_error("--repeat '%s': expected 1..100000", v);
                goto out;
            }
            repeat = (int)n;
        } else {
            cli_usage_error("render: unknown option '%s' (see shearcast render "
                            "--help)", a);
            goto out;
        }
    }
    if (!in) {
        cli_usage_error("render: no input volume (see shearcast render --help)");
        goto out;
    }
    if (!outpath) {
        cli_usage_error("render: no output file: give -o OUT.png");
        goto out;
    }

    /* The pipeline: selections first, then the shorthand options, then
     * --set in order, so an explicit --set wins. */
    if (sc_pipeline_create(&ctx, &p))
        goto report;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (select[s] && sc_pipeline_select(&ctx, p, (sc_stage)s, select[s]))
            goto report;
    if (tf && sc_pipeline_apply_tf(&ctx, p, tf)) {
        sc_error_prefix(&ctx, "--tf");
        goto report;
    }
    if (window) {
        double w[2];
        if (sc_parse_numbers(window, w, 2) != 2) {
            cli_usage_error("--window '%s': expected LO,HI (numbers)", window);
            goto out;
        }
        if (sc_pipeline_set_window(&ctx, p, w[0], w[1])) {
            sc_error_prefix(&ctx, "--window");
            goto report;
        }
    }
    if (gain && sc_pipeline_set(&ctx, p, "xray.gain", gain)) {
        sc_error_prefix(&ctx, "--gain");
        goto report;
    }
    for (int i = 0; i < nsets; i++)
        if (sc_pipeline_set_arg(&ctx, p, sets[i])) {
            sc_error_prefix(&ctx, "--set");
            goto report;
        }
    if (sc_pipeline_commit(&ctx, p))
        goto report;

    /* mpi-columns, mpi-bricks: rank 0 reads (raw: every rank its own
     * columns or brick) */
    if (sc_engine_volume_load(&ctx, ro.engine, in, &lopt, &vol))
        goto report;

    frame_ms = calloc((size_t)repeat, sizeof *frame_ms);
    setup_ms = calloc((size_t)repeat, sizeof *setup_ms);
    tframe_ms = calloc((size_t)repeat, sizeof *tframe_ms);
    over_ms = calloc((size_t)repeat, sizeof *over_ms);
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        stage_ms[s] = calloc((size_t)repeat, sizeof(double));
    if (!frame_ms || !tframe_ms || !setup_ms || !over_ms || !stage_ms[SC_STAGE_COUNT - 1]) {
        status = CLI_FAIL;
        goto out;
    }
    /* With --timings and --repeat N, the N frame times come from frames
     * rendered without per-handler clocks, and N more frames with them give
     * the handler times, so timing does not inflate frame_ms. */
    int total = timings && repeat > 1 ? 2 * repeat : repeat;
    for (int r = 0; r < total; r++) {
        sc_frame_stats st;
        ro.timings = timings != NULL && (repeat == 1 || r >= repeat);
        if (sc_render(&ctx, vol, p, &ro, &img, &st))
            goto report;
        last_samples = st.samples;
        last_comm_bytes = st.comm_bytes;
        last_comm_ms = st.comm_ms;
        if (!ro.timings || repeat == 1)
            frame_ms[nframes++] = st.frame_ms;
        if (ro.timings) {
            setup_ms[ntimed] = st.setup_ms;
            over_ms[ntimed] = st.overhead_ms;
            tframe_ms[ntimed] = st.frame_ms;
            for (int s = 0; s < SC_STAGE_COUNT; s++)
                stage_ms[s][ntimed] = st.stage_ms[s];
            ntimed++;
        }
    }
    if (sc_mpi_rank() == 0 && sc_png_write(&ctx, outpath, img))
        goto report;

    if (timings) {
        double fmin = frame_ms[0], fmax = frame_ms[0];
        for (int r = 1; r < nframes; r++) {
            if (frame_ms[r] < fmin) fmin = frame_ms[r];
            if (frame_ms[r] > fmax) fmax = frame_ms[r];
        }
        double fmed = median(frame_ms, nframes);
        if (!strcmp(timings, "json")) {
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
                   "\"comm_bytes\": %llu, \"comm_ms\": %.4f",
                   median(setup_ms, ntimed), median(over_ms, ntimed),
                   (unsigned long long)last_samples, (unsigned long long)last_comm_bytes,
                   last_comm_ms);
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
    status = CLI_OK;
    goto out;
report:
    status = cli_report(&ctx);
out:
    free(sets);
    free(frame_ms);
    free(tframe_ms);
    free(setup_ms);
    free(over_ms);
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        free(stage_ms[s]);
    sc_image_destroy(&img);
    sc_volume_destroy(&vol);
    sc_pipeline_destroy(&p);
    return status;
}
