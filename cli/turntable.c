/* shearcast render --turntable N: N views around the patient's superior
 * axis (sc_view_turntable), rendered with one pipeline and one volume, into
 * an animated WebP (sc_anim) or numbered still images (-o frames/%03d.png),
 * with a progress bar when stderr is a terminal. */
#define _DEFAULT_SOURCE
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include "cli.h"

#define T(f) offsetof(cli_turntable, f)
const sc_option cli_turntable_options[] = {
    {{"turntable", "render N views around the patient's superior\n"
      "axis (360/N degrees apart, the right side coming to\n"
      "the front), starting from --view (default: anterior),\n"
      "into an animation (-o OUT.webp) or numbered images\n"
      "(-o frames/%03d.png: one %d or %0Nd)", SC_PARAM_INT, T(frames), {.i = 0}, 1,
      SC_ANIM_MAX_FRAMES}, .metavar = "N"},
    {{"fps", "frames a second of the animation (default 25)", SC_PARAM_FLOAT, T(fps),
      {.d = 0}, SC_ANIM_FPS_MIN, SC_ANIM_FPS_MAX}, .metavar = "F"},
    {{"print-views", "print each frame's view on stdout (as --view\n"
      "takes it: render --view V gives that frame)", SC_PARAM_BOOL, T(print_views)}},
    {{NULL}}};

int cli_turntable_check(cli_turntable *t, const char *out, sc_image_format fmt,
                        int views_given, sc_view *view)
{
    sc_context ctx = {0};
    int is_pattern = 0;
    if (!t->frames) {
        if (t->fps > 0 || t->print_views)
            return cli_usage_error("render: --%s is for --turntable N",
                                   t->fps > 0 ? "fps" : "print-views");
        /* a pattern names frames, and one frame is not a turntable; a
         * file name that only holds a '%' is a file name */
        if (strchr(out, '%') && !sc_frame_pattern(&ctx, out, &is_pattern) && is_pattern)
            return cli_usage_error("render: %s is a frame pattern: give --turntable N "
                                   "(or a file name without %%d)", out);
        return CLI_GO;
    }
    if (sc_frame_pattern(&ctx, out, &is_pattern))
        return cli_report(&ctx);
    if (!is_pattern && fmt != SC_IMAGE_WEBP)
        return cli_usage_error("render: --turntable %d: -o %s is one %s image; give an "
                               "animation (-o OUT.webp) or a frame pattern "
                               "(-o frames/%%03d.png)", t->frames, out,
                               sc_image_format_name(fmt));
    if (is_pattern && t->fps > 0)
        return cli_usage_error("render: --fps is for an animation (-o OUT.webp), and "
                               "%s names still frames", out);
    if (!t->fps)
        t->fps = 25;
    t->pattern = is_pattern;
    /* from the front: from above (0,0,0) the axis points at the viewer
     * and the turntable only turns the picture */
    if (!views_given && sc_view_parse(&ctx, "anterior", view))
        return cli_report(&ctx);
    return CLI_GO;
}

static void progress(int done, int total)
{
    enum { WIDTH = 40 };
    int fill = (int)((long)WIDTH * done / total);
    fprintf(stderr, "\rturntable [%.*s%*s] %d/%d", fill,
            "========================================", WIDTH - fill, "", done, total);
    if (done == total)
        fputc('\n', stderr);
    fflush(stderr);
}

int cli_turntable_run(sc_context *ctx, const cli_turntable *t, const sc_volume *vol,
                      sc_pipeline *p, const sc_render_options *ro0, const char *out,
                      const sc_write_options *wopt)
{
    const int root = sc_mpi_rank() == 0;
    const int distributed = (sc_engine_class_get(ro0->engine)->flags & SC_ENGINE_DISTRIBUTED) != 0;
    const int bar = root && isatty(STDERR_FILENO);
    sc_render_options ro = *ro0;
    sc_context wctx = {0};   /* rank 0's writing, apart from the collective render */
    sc_anim *anim = NULL;
    sc_image *img = NULL;
    uint8_t *data = NULL;
    size_t len = 0;
    int rc = SC_OK;

    if (root && !t->pattern &&
        sc_anim_create(&wctx, ro.width, ro.height, t->fps, wopt->quality, &anim))
        goto done;
    for (int k = 0; k < t->frames; k++) {
        if (sc_view_turntable(ctx, &ro0->view, 360.0 * k / t->frames, &ro.view) ||
            sc_render(ctx, vol, p, &ro, &img, NULL)) {
            rc = ctx->code;
            break;
        }
        if (root && !wctx.code) {
            char path[4096];
            if (t->pattern) {
                if (!sc_frame_path(&wctx, out, k, path, sizeof path))
                    sc_image_write(&wctx, path, img, wopt);
            } else {
                sc_anim_add(&wctx, anim, img);
            }
            if (t->print_views && !wctx.code) {
                if (bar)
                    fputs("\r\033[K", stderr);   /* the line under the bar */
                printf("%d %.6f,%.6f,%.6f%s%s\n", k, ro.view.az, ro.view.el, ro.view.roll,
                       t->pattern ? " " : "", t->pattern ? path : "");
                fflush(stdout);
            }
        }
        /* a failed write ends the run, but the ranks of a distributed
         * engine render every frame together: they go on without it */
        if (wctx.code && !distributed)
            break;
        if (bar)
            progress(k + 1, t->frames);
    }
    if (root && !rc && !wctx.code && anim &&
        !sc_anim_encode(&wctx, anim, &data, &len))
        sc_image_write_bytes(&wctx, out, "WebP animation", data, len);
done:
    if (!rc && wctx.code) {
        *ctx = wctx;
        rc = ctx->code;
    }
    if (bar && rc)
        fputc('\n', stderr);
    free(data);
    sc_anim_destroy(&anim);
    sc_image_destroy(&img);
    return rc;
}
