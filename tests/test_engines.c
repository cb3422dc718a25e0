/* Every engine (threads: bands; grid: the paper's worker grid with strips
 * handed between neighbours), thread count and instruction set gives the
 * serial engine's
 * image: bit for bit for mip, xray, minip and average (the same float
 * operations), and for ea through the handlers; the fused ea kernel (a
 * tabulated transfer function) within one 8-bit level.  The SIMD kernels
 * are compared with the scalar kernel on random spans of odd lengths. */
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "engine/kernel.h"
#include "kernel_check.h"

static int same_bits(const sc_image *a, const sc_image *b)
{
    return a->width == b->width && a->height == b->height &&
           !memcmp(a->px, b->px, sizeof(float) * 3 * (size_t)a->width * a->height);
}

/* A volume of the given type with structure at several scales: the
 * Marschner–Lobb phantom resized to odd dims, values mapped into the
 * type's range (negative ones for signed types), and an empty margin so
 * bricks are skipped. */
static sc_volume *make_volume(sc_dtype type, const int64_t dim[3], double slope)
{
    sc_context ctx = {0};
    sc_volume *ml = NULL, *v = NULL;
    if (sc_phantom_create(&ctx, "marschner-lobb", 40, 0, &ml) ||
        sc_volume_create(&ctx, dim, type, 0, &v)) {
        fprintf(stderr, "make_volume: %s\n", ctx.msg);
        sc_volume_destroy(&ml);
        return NULL;
    }
    for (int64_t k = 0; k < dim[2]; k++)
        for (int64_t j = 0; j < dim[1]; j++)
            for (int64_t i = 0; i < dim[0]; i++) {
                int64_t si = i * 39 / (dim[0] > 1 ? dim[0] - 1 : 1);
                int64_t sj = j * 39 / (dim[1] > 1 ? dim[1] - 1 : 1);
                int64_t sk = k * 39 / (dim[2] > 1 ? dim[2] - 1 : 1);
                double x = sc_volume_value(ml, si, sj, sk) / 255.0;   /* 0..1 */
                int margin = i < 3 || j < 3 || k < 2 || i >= dim[0] - 3;
                if (margin) x = 0.0;
                size_t idx = (size_t)(i + dim[0] * (j + dim[1] * k));
                switch (type) {
                case SC_U8: ((uint8_t *)v->data)[idx] = (uint8_t)(x * 255); break;
                case SC_U16: ((uint16_t *)v->data)[idx] = (uint16_t)(x * 4000); break;
                case SC_I16: ((int16_t *)v->data)[idx] = (int16_t)(x * 3000 - 1000); break;
                case SC_F32: ((float *)v->data)[idx] = (float)(x * 2.5 - 0.25); break;
                case SC_F64: ((double *)v->data)[idx] = x * 100.0; break;
                default: break;
                }
            }
    v->spacing[0] = 1.0;
    v->spacing[1] = 1.3;
    v->spacing[2] = 0.8;
    v->slope = slope;
    sc_volume_update_range(v);
    sc_volume_destroy(&ml);
    return v;
}

static const char *const modes[] = {"mip", "xray", "minip", "average", "ea"};
static const sc_view views[] = {
    {0, 0, 0}, {30, 0, 0}, {45, 10, 0}, {89, 0, 0}, {20, 70, 0}, {30, 20, 40}, {200, -35, 10},
};

static void render_one(const sc_volume *vol, sc_engine e, int threads, int generic,
                       const char *mode, const char *res, const char *cls,
                       const char *const *extra, const sc_view *view, sc_image **out)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_render_options ro = {0};
    ro.engine = e;
    ro.width = 97;
    ro.height = 83;
    ro.view = *view;
    ro.threads = threads;
    ro.generic = generic;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (!p)
        return;
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, mode));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_RESAMPLE, res));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, cls));
    for (int i = 0; extra && extra[i]; i++)
        TU_OK(&ctx, sc_pipeline_set_arg(&ctx, p, extra[i]));
    TU_OK(&ctx, sc_render(&ctx, vol, p, &ro, out, NULL));
    sc_pipeline_destroy(&p);
}

static int cases, exact, close_ones;

static void compare_engines(const char *label, const sc_volume *vol)
{
    /* ea one sample per slice, the serial engine's algorithm (pre-
     * integration, the threads engine's default, is tested against the
     * ray caster in test_quality.c) */
    static const char *const ea_ramp[] = {"ramp.t0=0.25", "ramp.t1=0.7",
                                          "ramp.max_opacity=0.3", "ea.sampling=slice",
                                          "ea.termination=1", NULL};
    static const char *const ea_term[] = {"ramp.t0=0.25", "ramp.t1=0.7",
                                          "ramp.max_opacity=0.6", "ea.sampling=slice",
                                          "ea.termination=0.99", NULL};
    static const char *const lut[] = {"lut.colormap=viridis", "lut.max_opacity=0.2",
                                      "ea.sampling=slice", NULL};
    for (size_t vi = 0; vi < sizeof views / sizeof views[0]; vi++)
        for (int r = 0; r < 2; r++)
            for (int mi = 0; mi < 5; mi++) {
                const char *res = r ? "bilinear" : "nearest";
                int ea = !strcmp(modes[mi], "ea");
                const char *cls = ea ? "ramp" : "window";
                const char *const *extra = ea ? (vi % 2 ? ea_term : ea_ramp) : NULL;
                if (!ea && vi == 3) {          /* a grey mode through a colour map */
                    cls = "lut";
                    extra = lut;
                }
                if (ea && vi == 5) {
                    cls = "lut";
                    extra = lut;
                }
                sc_image *ref = NULL, *img = NULL;
                render_one(vol, SC_ENGINE_SERIAL, 0, 0, modes[mi], res, cls, extra,
                           &views[vi], &ref);
                /* threads: 1, 2, 3, 5 bands workers; grid: 1×1, 2×1, 3×1,
                 * 2×2, 3×2 and 3×3 tiles */
                static const struct { sc_engine e; int n; } runs[] = {
                    {SC_ENGINE_THREADS, 1}, {SC_ENGINE_THREADS, 2}, {SC_ENGINE_THREADS, 3},
                    {SC_ENGINE_THREADS, 5}, {SC_ENGINE_GRID, 1}, {SC_ENGINE_GRID, 2},
                    {SC_ENGINE_GRID, 3}, {SC_ENGINE_GRID, 4}, {SC_ENGINE_GRID, 6},
                    {SC_ENGINE_GRID, 9},
                };
                for (size_t ti = 0; ti < sizeof runs / sizeof runs[0] && ref; ti++)
                    for (int generic = 0; generic < 2; generic++) {
                        render_one(vol, runs[ti].e, runs[ti].n, generic, modes[mi],
                                   res, cls, extra, &views[vi], &img);
                        if (!img)
                            continue;
                        cases++;
                        if (same_bits(img, ref)) {
                            exact++;
                            continue;
                        }
                        tu_diff d = tu_image_diff(img, ref, 1, NULL);
                        /* only the fused ea kernel may differ, by a level */
                        if (ea && !generic && d.max_diff <= 1) {
                            close_ones++;
                            continue;
                        }
                        TU_CHECK(0, "%s view %g,%g,%g %s %s %s %s %d%s: differs "
                                 "from serial (max %d levels, PSNR %.1f)",
                                 label, views[vi].az, views[vi].el, views[vi].roll,
                                 modes[mi], res, cls, sc_engine_name(runs[ti].e), runs[ti].n,
                                 generic ? " generic" : "", d.max_diff, d.psnr);
                    }
                sc_image_destroy(&ref);
                sc_image_destroy(&img);
            }
}

/* The same pipeline, transfer function changed between frames: the
 * skipping structure follows. */
static void tf_change(const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL, *q = NULL;
    sc_render_options ro = {0};
    sc_image *a = NULL, *b = NULL;
    ro.width = ro.height = 64;
    ro.view.az = 30;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, sc_pipeline_create(&ctx, &q));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "ea"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, "ramp"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, q, SC_INTEGRATE, "ea"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, q, SC_CLASSIFY, "ramp"));
    const char *t0s[] = {"0.9", "0.1", "0.5", "0.0"};
    for (int i = 0; i < 4; i++) {
        TU_OK(&ctx, sc_pipeline_set(&ctx, p, "ramp.t0", t0s[i]));
        TU_OK(&ctx, sc_pipeline_set(&ctx, q, "ramp.t0", t0s[i]));
        ro.engine = SC_ENGINE_THREADS;
        ro.generic = 1;
        TU_OK(&ctx, sc_render(&ctx, vol, p, &ro, &a, NULL));
        ro.engine = SC_ENGINE_SERIAL;
        TU_OK(&ctx, sc_render(&ctx, vol, q, &ro, &b, NULL));
        TU_CHECK(a && b && same_bits(a, b), "after tf change to t0=%s the threaded "
                 "image differs", t0s[i]);
    }
    sc_image_destroy(&a);
    sc_image_destroy(&b);
    sc_pipeline_destroy(&p);
    sc_pipeline_destroy(&q);
}

int main(void)
{
    const int64_t odd[3] = {37, 29, 23}, slab[3] = {31, 27, 1};
    struct { sc_dtype type; const int64_t *dim; double slope; const char *label; } vols[] = {
        {SC_U8, odd, 1.0, "uint8 37x29x23"},
        {SC_U16, odd, 1.0, "uint16"},
        {SC_I16, odd, -0.5, "int16, slope -0.5"},
        {SC_F32, odd, 1.0, "float32"},
        {SC_F64, odd, 1.0, "float64 (handlers only)"},
        {SC_U8, slab, 1.0, "uint8 single slice"},
    };
    int quick = tu_quick();
    {
        int compared = 0, bad = sc_check_kernels(40, &compared, stderr);
        printf("kernels: %d random spans compared with the scalar kernel (best ISA here: %s)\n",
               compared, sc_isa_name(sc_isa_best()));
        TU_CHECK(bad == 0, "%d SIMD kernel results differ from the scalar kernel", bad);
    }
    for (size_t i = 0; i < sizeof vols / sizeof vols[0]; i++) {
        if (quick && i > 0 && i < 4)
            continue;
        sc_volume *v = make_volume(vols[i].type, vols[i].dim, vols[i].slope);
        TU_CHECK(v != NULL, "volume %s", vols[i].label);
        if (!v)
            continue;
        compare_engines(vols[i].label, v);
        if (i == 0)
            tf_change(v);
        sc_volume_destroy(&v);
    }
    printf("engines: %d threaded renders: %d bit-identical to serial, %d within one "
           "level (fused ea kernel)\n", cases, exact, close_ones);
    TU_CHECK(exact > cases / 2, "too few bit-identical images");
    return tu_exit_status();
}
