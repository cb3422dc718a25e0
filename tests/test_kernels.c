/* Fused kernels are chosen by what a handler's class declares
 * (sc_handler_class.fused), never by its address: a third-party class with
 * a built-in's callbacks but no declaration runs the handlers (the image of
 * the --generic path), and a copy of a built-in's class that keeps the
 * declaration gets the kernel (the built-in's image).  Whether a frame ran
 * the kernel shows in its counters: the kernel is timed as integrate, so
 * the resample stage has no calls.
 *
 * There is no API to register a third-party class with a pipeline, so the
 * test puts its class into the pipeline's instance of the built-in it
 * copies (the same private state, parameters and callbacks). */
#include <string.h>
#include "testutil.h"
#include "core/internal.h"
#include "engine/kernel.h"

static int undeclared, declared;

static int same_bits(const sc_image *a, const sc_image *b)
{
    return a && b && a->width == b->width && a->height == b->height &&
           !memcmp(a->px, b->px, sizeof(float) * 3 * (size_t)a->width * a->height);
}

/* One frame of the threads engine; returns whether the kernel ran. */
static int render(const sc_volume *vol, sc_pipeline *p, int generic, sc_image **out)
{
    sc_context ctx = {0};
    sc_render_options ro = {0};
    sc_frame_stats st;
    memset(&st, 0, sizeof st);
    ro.engine = SC_ENGINE_THREADS;
    ro.width = 73;
    ro.height = 61;
    ro.view.az = 30;
    ro.view.el = 20;
    ro.threads = 2;
    ro.generic = generic;
    ro.timings = 1;
    TU_OK(&ctx, sc_render(&ctx, vol, p, &ro, out, &st));
    return st.stage_calls[SC_RESAMPLE] == 0 && st.stage_calls[SC_INTEGRATE] > 0;
}

static sc_pipeline *make_pipeline(const char *mode, const char *cls)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (!p)
        return NULL;
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, mode));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, cls));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_RESAMPLE, "bilinear"));
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "ramp.max_opacity", "0.3"));
    /* the handlers sample once per slice: so does the kernel compared */
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "ea.sampling", "slice"));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    return p;
}

/* For each stage a kernel depends on, a third-party copy of the active
 * class without the declaration, then with it. */
static void by_declaration(const sc_volume *vol, const char *mode, const char *cls)
{
    static const sc_stage stages[] = {SC_RESAMPLE, SC_CLASSIFY, SC_SHADE, SC_INTEGRATE};
    int ea = !strcmp(mode, "ea");
    sc_pipeline *p = make_pipeline(mode, cls);
    sc_image *kernel = NULL, *generic = NULL, *img = NULL;
    if (!p)
        return;
    TU_CHECK(render(vol, p, 0, &kernel), "%s/%s: the built-in handlers get no kernel",
             mode, cls);
    TU_CHECK(!render(vol, p, 1, &generic), "%s/%s: --generic ran a kernel", mode, cls);
    for (size_t i = 0; i < sizeof stages / sizeof stages[0]; i++) {
        sc_handler *h = sc_pipeline_active(p, stages[i]);
        const sc_handler_class *builtin = h->cls;
        sc_handler_class third = *builtin;
        const char *what = sc_stage_name(stages[i]);

        /* the shader only matters where colours are integrated (ea) */
        if (stages[i] == SC_SHADE && !ea)
            continue;
        third.fused = SC_FUSED_NONE;
        third.fused_params = NULL;
        h->cls = &third;
        undeclared++;
        TU_CHECK(!render(vol, p, 0, &img), "%s/%s: an undeclared %s %s got the kernel",
                 mode, cls, what, builtin->name);
        TU_CHECK(same_bits(img, generic), "%s/%s: an undeclared %s %s: not the image "
                 "of the handlers", mode, cls, what, builtin->name);

        third = *builtin;   /* declared, at another address */
        declared++;
        TU_CHECK(render(vol, p, 0, &img), "%s/%s: a declared copy of %s %s got no kernel",
                 mode, cls, what, builtin->name);
        TU_CHECK(same_bits(img, kernel), "%s/%s: a declared copy of %s %s: not the "
                 "kernel's image", mode, cls, what, builtin->name);

        if (stages[i] == SC_CLASSIFY) {
            /* the window is the instance's: without a way to get it, no kernel */
            third.fused_params = NULL;
            TU_CHECK(!render(vol, p, 0, &img), "%s/%s: a window classifier without "
                     "fused_params got the kernel", mode, cls);
            TU_CHECK(same_bits(img, generic), "%s/%s: a window classifier without "
                     "fused_params: not the image of the handlers", mode, cls);
        }
        h->cls = builtin;
    }
    /* the tabulated ea kernel is within a level of the handlers; the grey
     * modes' kernels give their bits */
    if (!ea)
        TU_CHECK(same_bits(kernel, generic), "%s/%s: the kernel's image differs from "
                 "the handlers'", mode, cls);
    sc_image_destroy(&kernel);
    sc_image_destroy(&generic);
    sc_image_destroy(&img);
    sc_pipeline_destroy(&p);
}

/* Gradient opacity (phong.gradient_lo/hi) in the lit kernel: within the
 * lit kernel's few levels of the handlers, and visibly not the picture
 * without it (plain: the lit image without gradient opacity). */
static void gradient_opacity(const sc_volume *vol, sc_pipeline *p, const sc_image *plain)
{
    sc_context ctx = {0};
    sc_image *img = NULL, *generic = NULL;
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "phong.gradient_lo", "0.01"));
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "phong.gradient_hi", "0.2"));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    TU_CHECK(render(vol, p, 0, &img), "ea with gradient opacity: no kernel");
    TU_CHECK(!render(vol, p, 1, &generic), "gradient opacity --generic: a kernel ran");
    tu_diff d = tu_image_diff(img, generic, 16, NULL);
    TU_CHECK(d.max_diff <= 3 && d.psnr >= 50.0, "gradient opacity: the lit kernel is %d "
             "levels (PSNR %.1f) from the handlers, more than 3 (50 dB)", d.max_diff, d.psnr);
    tu_diff off = tu_image_diff(img, plain, 16, NULL);
    TU_CHECK(off.max_diff >= 32, "gradient opacity changed the image by only %d levels",
             off.max_diff);
    printf("kernels: gradient opacity kernel vs handlers: max %d levels, PSNR %.1f dB "
           "(%d levels from the image without it)\n", d.max_diff, d.psnr, off.max_diff);
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "phong.gradient_hi", "0"));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    sc_image_destroy(&img);
    sc_image_destroy(&generic);
}

/* A lit ea frame gets the lit kernel (phong declares SC_FUSED_PHONG),
 * within a few levels of the handlers (the kernel reads 16-bit gradients
 * and a tabulated specular term); --generic runs the handlers, and an
 * undeclared copy of phong runs them too; a grey mode ignores the shader
 * and keeps its kernel. */
static void lit(const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_image *img = NULL, *generic = NULL;
    for (int grey = 0; grey < 2; grey++) {
        sc_pipeline *p = make_pipeline(grey ? "mip" : "ea", grey ? "window" : "ramp");
        if (!p)
            continue;
        TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_SHADE, "phong"));
        TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
        TU_CHECK(render(vol, p, 0, &img), "%s with phong: no kernel", grey ? "mip" : "ea");
        if (!grey) {
            TU_CHECK(!render(vol, p, 1, &generic), "ea with phong --generic: a kernel ran");
            tu_diff d = tu_image_diff(img, generic, 16, NULL);
            TU_CHECK(d.max_diff <= 3 && d.psnr >= 50.0, "ea with phong: the lit kernel "
                     "is %d levels (PSNR %.1f) from the handlers, more than 3 (50 dB)",
                     d.max_diff, d.psnr);
            printf("kernels: lit ea kernel vs handlers: max %d levels, PSNR %.1f dB\n",
                   d.max_diff, d.psnr);
            gradient_opacity(vol, p, img);
            sc_handler *h = sc_pipeline_active(p, SC_SHADE);
            const sc_handler_class *builtin = h->cls;
            sc_handler_class third = *builtin;
            third.fused = SC_FUSED_NONE;
            third.fused_params = NULL;
            h->cls = &third;
            TU_CHECK(!render(vol, p, 0, &img), "an undeclared phong got the lit kernel");
            TU_CHECK(same_bits(img, generic), "an undeclared phong: not the handlers' image");
            h->cls = builtin;
        }
        sc_pipeline_destroy(&p);
    }
    sc_image_destroy(&img);
    sc_image_destroy(&generic);
}

int main(void)
{
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    TU_OK(&ctx, sc_phantom_create(&ctx, "marschner-lobb", 41, 0, &vol));
    if (!vol)
        return tu_exit_status();
    by_declaration(vol, "mip", "window");
    by_declaration(vol, "xray", "lut");
    by_declaration(vol, "minip", "window");
    by_declaration(vol, "average", "window");
    by_declaration(vol, "ea", "ramp");
    lit(vol);
    sc_volume_destroy(&vol);
    printf("kernels: %d undeclared third-party classes ran the handlers, %d declared "
           "copies of built-ins got the kernel\n", undeclared, declared);
    return tu_exit_status();
}
