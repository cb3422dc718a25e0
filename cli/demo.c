/* shearcast demo [IN] [--out DIR]: the main job of the quick start — render
 * a volume (default: the built-in Shepp–Logan phantom) in every integration
 * mode and say where the images are. */
#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include "cli.h"

struct job {
    const char *file, *mode, *classify, *shade;
    const char *sets[4];
};

static const struct job jobs[] = {
    {"mip.png", "mip", "window", "none", {NULL}},
    {"xray.png", "xray", "window", "none", {"xray.gain=0.03", NULL}},
    {"ea.png", "ea", "ramp", "none",
     {"ramp.t0=0.15", "ramp.t1=0.6", "ramp.max_opacity=0.08", NULL}},
    {"ea-phong.png", "ea", "lut", "phong",
     {"lut.colormap=bone", "lut.max_opacity=0.3", NULL}},
    {"minip.png", "minip", "window", "none", {NULL}},
    {"average.png", "average", "window", "none", {NULL}},
};

typedef struct demo_args {
    const char *in, *dir;
    int size[2];
} demo_args;

static const sc_option demo_options[] = {
    {{"out", "the folder for the images (default out/demo)", SC_PARAM_STRING,
      offsetof(demo_args, dir), {.s = "out/demo"}}, .metavar = "DIR"},
    {{"size", "image size (default 512x512)", .offset = offsetof(demo_args, size),
      .def.s = "512x512", .min = 1, .max = SC_MAX_IMAGE},
     .metavar = "WxH", .parse = sc_option_wxh},
    {{NULL}}};

static int demo_input(sc_context *ctx, void *user, const char *arg)
{
    ((demo_args *)user)->in = arg;   /* the last one, as before */
    return SC_OK;
}

int cli_demo(int argc, char **argv)
{
    sc_context ctx = {0};
    sc_load_options lopt = {0};
    sc_render_options ro = {0};
    demo_args a = {"demo:shepp-logan:128", NULL, {0, 0}};
    const sc_option_group groups[] = {
        {NULL, demo_options, &a}, CLI_LOAD_GROUP(&lopt), {NULL}};
    const char *in, *dir;
    sc_volume *vol = NULL;
    sc_image *img = NULL;
    int status = cli_options("demo", argc, argv, groups, demo_input, &a,
                             "usage: shearcast demo [IN] [options]\n"
                             "Renders IN (default demo:shepp-logan:128) at view "
                             "30,20,0 in every\nintegration mode into DIR.\n\n",
                             NULL);

    if (status != CLI_GO)
        return status;
    status = CLI_OK;
    in = a.in;
    dir = a.dir;
    ro.engine = SC_ENGINE_THREADS;
    ro.width = a.size[0];
    ro.height = a.size[1];
    ro.view.az = 30;
    ro.view.el = 20;
    {
        char path[4096];
        size_t len = strlen(dir);
        if (len >= sizeof path)
            return cli_usage_error("demo: --out path too long");
        memcpy(path, dir, len + 1);
        for (char *s = path + 1; *s; s++)
            if (*s == '/') {
                *s = '\0';
                if (mkdir(path, 0777) && errno != EEXIST)
                    return cli_usage_error("%s: cannot create: %s", path, strerror(errno));
                *s = '/';
            }
        if (mkdir(path, 0777) && errno != EEXIST)
            return cli_usage_error("%s: cannot create: %s", path, strerror(errno));
    }
    if (sc_volume_load(&ctx, in, &lopt, &vol))
        return cli_report(&ctx);
    printf("%s: %lldx%lldx%lld %s, values %g..%g\n", in, (long long)vol->dim[0],
           (long long)vol->dim[1], (long long)vol->dim[2],
           sc_dtype_name(vol->type), vol->vmin, vol->vmax);
    for (size_t j = 0; j < sizeof jobs / sizeof jobs[0] && status == CLI_OK; j++) {
        const struct job *jb = &jobs[j];
        sc_pipeline *p = NULL;
        sc_frame_stats st;
        char path[4200];
        snprintf(path, sizeof path, "%s/%s", dir, jb->file);
        if (sc_pipeline_create(&ctx, &p) ||
            sc_pipeline_select(&ctx, p, SC_INTEGRATE, jb->mode) ||
            sc_pipeline_select(&ctx, p, SC_CLASSIFY, jb->classify) ||
            sc_pipeline_select(&ctx, p, SC_SHADE, jb->shade))
            status = cli_report(&ctx);
        for (int s = 0; status == CLI_OK && jb->sets[s]; s++)
            if (sc_pipeline_set_arg(&ctx, p, jb->sets[s]))
                status = cli_report(&ctx);
        if (status == CLI_OK && (sc_render(&ctx, vol, p, &ro, &img, &st) ||
                                 sc_image_write(&ctx, path, img, NULL)))
            status = cli_report(&ctx);
        if (status == CLI_OK)
            printf("  %-8s %-6s -> %s  (%.1f ms)\n", jb->mode, jb->classify, path,
                   st.frame_ms);
        sc_pipeline_destroy(&p);
    }
    sc_image_destroy(&img);
    sc_volume_destroy(&vol);
    if (status == CLI_OK)
        printf("Images written to %s/\n", dir);
    return status;
}
