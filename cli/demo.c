/* shearcast demo [IN] [--out DIR]: the main job of the quick start — render
 * a volume (default: the built-in Shepp–Logan phantom) in every integration
 * mode and say where the images are. */
#include <errno.h>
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

int cli_demo(int argc, char **argv)
{
    sc_context ctx = {0};
    sc_load_options lopt = {0};
    sc_render_options ro = {0};
    const char *in = "demo:shepp-logan:128", *dir = "out/demo";
    sc_volume *vol = NULL;
    sc_image *img = NULL;
    int status = CLI_OK;

    ro.engine = SC_ENGINE_THREADS;
    ro.width = ro.height = 512;
    ro.view.az = 30;
    ro.view.el = 20;
    for (int i = 1; i < argc; i++) {
        int lo = cli_load_option(argc, argv, &i, &lopt);
        if (lo < 0)
            return CLI_BAD;
        if (lo > 0)
            continue;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            printf("usage: shearcast demo [IN] [--out DIR]\n"
                   "Renders IN (default %s) at view 30,20,0 in every "
                   "integration mode into DIR (default %s).\n", in, dir);
            return CLI_OK;
        }
        if (!strcmp(argv[i], "--out") && i + 1 < argc)
            dir = argv[++i];
        else if (argv[i][0] != '-')
            in = argv[i];
        else
            return cli_usage_error("demo: unknown option '%s'", argv[i]);
    }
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
                                 sc_png_write(&ctx, path, img)))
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
