/* Crop and clip (the pipeline's region.crop / region.clip) in every local
 * engine (serial, threads, grid, raycast):
 * - a cropped or clipped image equals the image of the same volume with
 *   every voxel outside the region set to 0, within a PSNR bound (the
 *   boundary differs: the zeroed volume's bilinear ramp over the voxel
 *   next to the face against the hard cut at the face), and differs from
 *   the uncut image by far more (so the check can fail);
 * - the threaded engines give the serial engine's image with a region as
 *   without: bit for bit for mip, xray, minip, average and ea through the
 *   handlers, the fused ea kernel within one 8-bit level;
 * - a crop of the whole volume and a plane that keeps everything change no
 *   bit;
 * - clip planes are in patient space: on a volume whose transform flips i
 *   and moves the origin, x <= D is the crop i >= (40 − D), bit for bit;
 * - bad values are refused with exact messages. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "core/region.h"

#define N 41
#define MIN_PSNR 27.0        /* cut vs zeroed, bilinear: measured 29.1 dB at the worst */
#define MAX_PSNR_UNCUT 25.0  /* cut vs uncut: the region must change the picture */

static int same_bits(const sc_image *a, const sc_image *b)
{
    return a && b && a->width == b->width && a->height == b->height &&
           !memcmp(a->px, b->px, sizeof(float) * 3 * (size_t)a->width * a->height);
}

static sc_volume *phantom(void)
{
    sc_context ctx = {0};
    sc_volume *v = NULL;
    TU_OK(&ctx, sc_phantom_create(&ctx, "marschner-lobb", N, 0, &v));
    if (v) {
        v->spacing[0] = 1.0;
        v->spacing[1] = 1.3;
        v->spacing[2] = 0.8;
    }
    return v;
}

/* A copy of vol with the voxels outside spec's region (p = index ×
 * spacing, or the transform) set to 0, computed here from the definition. */
static sc_volume *zeroed(const sc_volume *vol, const sc_region_spec *spec)
{
    sc_context ctx = {0};
    sc_volume *z = NULL;
    double m[12];
    TU_OK(&ctx, sc_volume_create(&ctx, vol->dim, vol->type, 0, &z));
    if (!z)
        return NULL;
    z->spacing[0] = vol->spacing[0];
    z->spacing[1] = vol->spacing[1];
    z->spacing[2] = vol->spacing[2];
    z->has_patient = vol->has_patient;
    memcpy(z->to_patient, vol->to_patient, sizeof z->to_patient);
    sc_volume_patient(vol, m);
    size_t es = sc_dtype_size(vol->type);
    for (int64_t k = 0; k < vol->dim[2]; k++)
        for (int64_t j = 0; j < vol->dim[1]; j++)
            for (int64_t i = 0; i < vol->dim[0]; i++) {
                int64_t idx[3] = {i, j, k};
                int in = 1;
                if (spec->has_crop)
                    for (int a = 0; a < 3; a++)
                        in = in && idx[a] >= spec->crop[2 * a] && idx[a] <= spec->crop[2 * a + 1];
                for (int c = 0; c < spec->nclip; c++) {
                    double d = 0;
                    for (int r = 0; r < 3; r++)
                        d += spec->clip[c][r] * (m[4 * r] * (double)i + m[4 * r + 1] * (double)j +
                                                 m[4 * r + 2] * (double)k + m[4 * r + 3]);
                    in = in && d <= spec->clip[c][3];
                }
                size_t o = (size_t)(i + vol->dim[0] * (j + vol->dim[1] * k)) * es;
                if (in)
                    memcpy((char *)z->data + o, (const char *)vol->data + o, es);
            }
    sc_volume_update_range(z);
    return z;
}

static const char *const mip_args[] = {"window.lo=0", "window.hi=255", NULL};
/* ea sampled once per slice: what the engines do under a region, so the
 * zeroed volume's image is made the same way */
static const char *const ea_args[] = {"ramp.lo=0", "ramp.hi=255", "ramp.t0=0.25",
                                      "ramp.t1=0.7", "ramp.max_opacity=0.4",
                                      "ea.sampling=slice", NULL};
static const char *resampler = "bilinear";

/* Renders vol with the given engine, mode, region and view. */
static sc_image *render(const sc_volume *vol, sc_engine e, int threads, int generic,
                        const char *mode, const char *crop, const char *clip,
                        const sc_view *view)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_render_options ro = {0};
    sc_image *img = NULL;
    int ea = !strcmp(mode, "ea");
    ro.engine = e;
    ro.width = e == SC_ENGINE_RAYCAST ? 61 : 97;
    ro.height = e == SC_ENGINE_RAYCAST ? 53 : 83;
    ro.view = *view;
    ro.threads = threads;
    ro.generic = generic;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (!p)
        return NULL;
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, mode));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, ea ? "ramp" : "window"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_RESAMPLE, resampler));
    for (const char *const *a = ea ? ea_args : mip_args; *a; a++)
        TU_OK(&ctx, sc_pipeline_set_arg(&ctx, p, *a));
    if (!strcmp(mode, "xray"))
        TU_OK(&ctx, sc_pipeline_set(&ctx, p, "xray.gain", "0.05"));
    if (crop)
        TU_OK(&ctx, sc_pipeline_set(&ctx, p, "region.crop", crop));
    if (clip)
        TU_OK(&ctx, sc_pipeline_set(&ctx, p, "region.clip", clip));
    TU_OK(&ctx, sc_render(&ctx, vol, p, &ro, &img, NULL));
    sc_pipeline_destroy(&p);
    return img;
}

static const sc_view views[] = {{0, 0, 0}, {30, 20, 0}, {89, 0, 0}, {200, -35, 10}};
static const struct { const char *crop, *clip; } regions[] = {
    {"6,30,4,33,3,36", NULL},
    {NULL, "0.3,1,0.2,25"},
    {"0,40,10,40,0,40", "-0.2,0,1,20;0,1,0.5,50"},
};

/* Cut against zeroed in the engines es (n of them) with resampler res on
 * the regions [r0, r1): at least min_psnr, at most max_levels off; and
 * the cut image at most MAX_PSNR_UNCUT from the uncut one. */
static double against_zeroed(const sc_volume *vol, const char *res, size_t r0, size_t r1,
                             const sc_engine *es, int n, double min_psnr, int max_levels)
{
    static const char *const modes[] = {"mip", "xray", "ea"};
    sc_context ctx = {0};
    double worst = INFINITY;
    int worst_levels = 0;
    resampler = res;
    for (size_t ri = r0; ri < r1; ri++) {
        sc_region_spec spec;
        memset(&spec, 0, sizeof spec);
        TU_OK(&ctx, sc_region_parse_crop(&ctx, regions[ri].crop, &spec));
        TU_OK(&ctx, sc_region_parse_clip(&ctx, regions[ri].clip, &spec));
        sc_volume *z = zeroed(vol, &spec);
        for (size_t vi = 0; vi < sizeof views / sizeof views[0] && z; vi++)
            for (int mi = 0; mi < 3; mi++)
                for (int ei = 0; ei < n; ei++) {
                    sc_engine e = es[ei];
                    int threads = e == SC_ENGINE_GRID ? 4 : 3;
                    if (e == SC_ENGINE_RAYCAST && vi % 2)
                        continue;   /* the slow one: two views */
                    char label[160];
                    snprintf(label, sizeof label, "region %zu view %g,%g,%g %s %s %s", ri,
                             views[vi].az, views[vi].el, views[vi].roll, modes[mi],
                             sc_engine_name(e), res);
                    sc_image *cut = render(vol, e, threads, 0, modes[mi], regions[ri].crop,
                                           regions[ri].clip, &views[vi]);
                    sc_image *ref = render(z, e, threads, 0, modes[mi], NULL, NULL, &views[vi]);
                    sc_image *uncut = render(vol, e, threads, 0, modes[mi], NULL, NULL,
                                             &views[vi]);
                    if (cut && ref && uncut) {
                        tu_diff d = tu_image_diff(cut, ref, 1, NULL);
                        tu_diff u = tu_image_diff(cut, uncut, 1, NULL);
                        if (d.psnr < worst)
                            worst = d.psnr;
                        if (d.max_diff > worst_levels)
                            worst_levels = d.max_diff;
                        TU_CHECK(d.psnr >= min_psnr && d.max_diff <= max_levels,
                                 "%s: %.1f dB, %d levels at most from the zeroed volume's "
                                 "image, expected >= %.1f dB, <= %d levels", label, d.psnr,
                                 d.max_diff, min_psnr, max_levels);
                        TU_CHECK(u.psnr <= MAX_PSNR_UNCUT, "%s: %.1f dB from the uncut "
                                 "image: the region changed too little", label, u.psnr);
                        if (d.psnr < min_psnr || d.max_diff > max_levels)
                            tu_write_diff(label, cut, ref);
                    }
                    sc_image_destroy(&cut);
                    sc_image_destroy(&ref);
                    sc_image_destroy(&uncut);
                }
        sc_volume_destroy(&z);
    }
    printf("cut vs zeroed, %s, regions %zu..%zu: worst %.1f dB, %d levels (bounds %.1f dB, "
           "%d levels)\n", res, r0, r1 - 1, worst, worst_levels, min_psnr, max_levels);
    resampler = "bilinear";
    return worst;
}

/* The threaded engines equal serial with a region as they do without. */
static void engines_agree(const sc_volume *vol)
{
    static const char *const modes[] = {"mip", "xray", "minip", "average", "ea"};
    static const struct { sc_engine e; int n; } runs[] = {
        {SC_ENGINE_THREADS, 1}, {SC_ENGINE_THREADS, 3}, {SC_ENGINE_GRID, 2},
        {SC_ENGINE_GRID, 6}};
    int cases = 0, exact = 0;
    for (size_t ri = 0; ri < sizeof regions / sizeof regions[0]; ri++)
        for (size_t vi = 0; vi < sizeof views / sizeof views[0]; vi++)
            for (int mi = 0; mi < 5; mi++) {
                int ea = mi == 4;
                sc_image *ref = render(vol, SC_ENGINE_SERIAL, 0, 0, modes[mi],
                                       regions[ri].crop, regions[ri].clip, &views[vi]);
                for (size_t ti = 0; ti < sizeof runs / sizeof runs[0] && ref; ti++)
                    for (int generic = 0; generic < 2; generic++) {
                        sc_image *img = render(vol, runs[ti].e, runs[ti].n, generic, modes[mi],
                                               regions[ri].crop, regions[ri].clip,
                                               &views[vi]);
                        cases++;
                        if (same_bits(img, ref)) {
                            exact++;
                        } else {
                            tu_diff d = img ? tu_image_diff(img, ref, 1, NULL) : (tu_diff){0};
                            TU_CHECK(img && ea && !generic && d.max_diff <= 1,
                                     "region %zu view %g,%g,%g %s %s %d%s: differs from "
                                     "serial (max %d levels)", ri, views[vi].az, views[vi].el,
                                     views[vi].roll, modes[mi], sc_engine_name(runs[ti].e),
                                     runs[ti].n, generic ? " generic" : "", d.max_diff);
                        }
                        sc_image_destroy(&img);
                    }
                sc_image_destroy(&ref);
            }
    printf("with a region: %d threaded renders, %d bit-identical to serial, the rest fused "
           "ea within one level\n", cases, exact);
}

/* Regions that cut nothing change nothing. */
static void no_op_regions(const sc_volume *vol)
{
    static const sc_engine es[] = {SC_ENGINE_SERIAL, SC_ENGINE_THREADS, SC_ENGINE_GRID,
                                   SC_ENGINE_RAYCAST};
    for (size_t ei = 0; ei < 4; ei++) {
        sc_image *a = render(vol, es[ei], 2, 0, "ea", NULL, NULL, &views[1]);
        sc_image *b = render(vol, es[ei], 2, 0, "ea", "0,40,0,40,0,40", NULL, &views[1]);
        sc_image *c = render(vol, es[ei], 2, 0, "ea", NULL, "1,1,1,1000;0,0,-1,1", &views[1]);
        TU_CHECK(same_bits(a, b), "%s: a crop of the whole volume changed the image",
                 sc_engine_name(es[ei]));
        TU_CHECK(same_bits(a, c), "%s: planes that keep everything changed the image",
                 sc_engine_name(es[ei]));
        sc_image_destroy(&a);
        sc_image_destroy(&b);
        sc_image_destroy(&c);
    }
}

/* Planes in patient space: i flipped, origin moved: x = 40 − i. */
static void patient_planes(sc_volume *vol)
{
    vol->has_patient = 1;
    memset(vol->to_patient, 0, sizeof vol->to_patient);
    vol->to_patient[0] = -1.0;
    vol->to_patient[3] = 40.0;
    vol->to_patient[5] = 1.3;
    vol->to_patient[7] = -5.0;
    vol->to_patient[10] = 0.8;
    vol->to_patient[11] = 2.0;
    static const sc_engine es[] = {SC_ENGINE_SERIAL, SC_ENGINE_THREADS, SC_ENGINE_RAYCAST};
    for (size_t ei = 0; ei < 3; ei++)
        for (size_t vi = 0; vi < 2; vi++) {
            /* the cells of voxels i >= 20 and k >= 10: x <= 20.5 ⇔ 40 − i <= 20.5
             * ⇔ i >= 19.5; z >= 9.6 ⇔ 0.8k + 2 >= 9.6 ⇔ k >= 9.5 */
            sc_image *a = render(vol, es[ei], 2, 0, "mip", NULL, "1,0,0,20.5;0,0,-1,-9.6",
                                 &views[vi]);
            sc_image *b = render(vol, es[ei], 2, 0, "mip", "20,40,0,40,10,40", NULL, &views[vi]);
            sc_image *c = render(vol, es[ei], 2, 0, "mip", NULL, NULL, &views[vi]);
            TU_CHECK(same_bits(a, b), "%s view %zu: the patient plane x <= 20 is not the crop "
                     "i >= 20 of the flipped volume", sc_engine_name(es[ei]), vi);
            TU_CHECK(!same_bits(a, c), "%s view %zu: the planes cut nothing",
                     sc_engine_name(es[ei]), vi);
            sc_image_destroy(&a);
            sc_image_destroy(&b);
            sc_image_destroy(&c);
        }
    vol->has_patient = 0;
}

static void expect(sc_pipeline *p, const char *key, const char *text, const char *msg)
{
    sc_context ctx = {0};
    int rc = sc_pipeline_set(&ctx, p, key, text);
    TU_CHECK(rc == SC_EINVAL && !strcmp(ctx.msg, msg), "%s=%s: got %d '%s', expected '%s'",
             key, text, rc, ctx.msg, msg);
}

static void bad_values(const sc_volume *vol)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (!p)
        return;
    expect(p, "region.crop", "1,2,3",
           "region.crop: expected 6 integers I0,I1,J0,J1,K0,K1, got 3");
    expect(p, "region.crop", "1,2,3,4,5,6,7",
           "region.crop: expected 6 integers I0,I1,J0,J1,K0,K1, got 7");
    expect(p, "region.crop", "0,10,5,4,0,1", "region.crop: J0 = 5 > J1 = 4: an empty range");
    expect(p, "region.crop", "-1,4,0,1,0,1", "region.crop: I0 = -1 is below 0 (the first index)");
    expect(p, "region.crop", "0,1.5,0,1,0,1", "region.crop: I1 = 1.5 is not an integer");
    expect(p, "region.crop", "nan,1,0,1,0,1", "region.crop: 'nan,1,0,1,0,1' is not "
           "I0,I1,J0,J1,K0,K1 (6 comma-separated integers)");
    expect(p, "region.clip", "1,0,0", "region.clip: plane 1 '1,0,0': expected NX,NY,NZ,D "
           "(4 finite numbers)");
    expect(p, "region.clip", "1,0,0,1;1,nan,0,1", "region.clip: plane 2 '1,nan,0,1': "
           "expected NX,NY,NZ,D (4 finite numbers)");
    expect(p, "region.clip", "0,0,0,1", "region.clip: plane 1 '0,0,0,1': the normal is zero");
    expect(p, "region.clip", "1,0,0,1;1,0,0,1;1,0,0,1;1,0,0,1;1,0,0,1;1,0,0,1;1,0,0,1",
           "region.clip: 7 planes, at most 6");
    expect(p, "region.foo", "1", "region has no parameter 'foo' (valid: crop, clip)");
    /* a crop past the volume is refused by the frame */
    {
        sc_render_options ro = {0};
        sc_image *img = NULL;
        ro.width = ro.height = 16;
        TU_OK(&ctx, sc_pipeline_set(&ctx, p, "region.crop", "0,40,0,40,0,41"));
        for (int e = 0; e < 4; e++) {
            sc_context c2 = {0};
            ro.engine = (sc_engine)e;
            int rc = sc_render(&c2, vol, p, &ro, &img, NULL);
            TU_CHECK(rc == SC_EINVAL && !strcmp(c2.msg, "region.crop: K1 = 41 is past the "
                                                "last index k = 40 (dims 41x41x41)"),
                     "%s: crop past the volume: %d '%s'", sc_engine_name((sc_engine)e), rc,
                     c2.msg);
        }
        sc_image_destroy(&img);
    }
    sc_pipeline_destroy(&p);
}

int main(void)
{
    sc_volume *vol = phantom();
    if (!vol)
        return tu_exit_status();
    bad_values(vol);
    no_op_regions(vol);
    patient_planes(vol);
    {
        static const sc_engine all[] = {SC_ENGINE_SERIAL, SC_ENGINE_THREADS, SC_ENGINE_GRID,
                                        SC_ENGINE_RAYCAST};
        against_zeroed(vol, "bilinear", 0, 3, all, 4, MIN_PSNR, 255);
        /* nearest: the zeroed volume's edge is the cell's face, as the cut's */
        against_zeroed(vol, "nearest", 0, 1, all, 3, 90.0, 0);
    }
    engines_agree(vol);
    sc_volume_destroy(&vol);
    return tu_exit_status();
}
