/* The serial shear-warp engine against the brute-force trilinear ray caster
 * (SC_ENGINE_RAYCAST, step 0.25 of the smallest spacing), every contract
 * integration mode, several views, the Shepp–Logan phantom (96³) and the
 * real brain ch2.nii.gz (181×217×181, 1 mm), 256×256, fit zoom.
 *
 * Thresholds (CONTRACT.md, "How close a correct shear-warp comes": a
 * correct bilinear/bilinear shear-warp scores 36–48 dB for mip, 39–70 dB for
 * xray, 42–62 dB for ea on brains, at most 0.25 % of pixels > 16 levels
 * off; bugs score: vertical flip 14–22 dB, missing opacity correction
 * 22–24 dB, X-ray without the step length 13–18 dB).  They apply to the
 * "interior": every pixel but the one-pixel fringe of the projected box,
 * which the contract lets a shear-warp's warp spill into (the fringe's
 * off fraction is printed, not checked).
 *
 *                     bilinear resample + warp     nearest resample + warp
 *                     PSNR >=   > 16 levels <=     PSNR >=   > 16 levels <=
 *   mip               36 dB     0.5 %              30 dB     3 %
 *   xray              42 dB     0.5 %              32 dB     3 %
 *   ea                40 dB     0.5 %              32 dB     3 %
 *   minip             33 dB     1.5 %              27 dB     8 %
 *   average           40 dB     0.5 %              34 dB     2 %
 *   ea + phong        36 dB     0.5 %              30 dB     3 %
 *   ea, termination   40 dB     0.5 %              32 dB     3 %
 *     at 0.99 (both engines stop early; as ea)
 *
 * Measured with the serial engine (interior minimum over all cases;
 * bilinear / nearest): mip 40.5 / 34.2 dB, xray 50.9 / 36.8, ea 45.3 /
 * 37.0, minip 37.4 / 30.9 (brain-core; off 0.8 % / 4.6 %), average 48.6 /
 * 40.6, ea+phong 39.9 / 37.4; off fractions <= 0.1 % bilinear except minip.
 * So each threshold is 4–9 dB under the worst correct case here, at or
 * just under the low end of the contract's range, and 12+ dB above every
 * bug score.  minip and average have no range in the contract: minip, a
 * minimum like mip's maximum, suffers the same "min of the interpolated
 * ray vs interpolated min of the slices" gap on noisy tissue, hence its
 * looser 33 dB / 1.5 %.  Nearest snaps each slice and the warp to the
 * voxel / pixel grid (edges move by up to half a voxel): thresholds 3–6 dB
 * under the measured minimum, still above the bug scores.
 *
 * minip is rendered with a window whose low end is below 0, so air inside
 * the box shows as grey and the box silhouette is tested; and on a block
 * cropped from inside the brain ("brain-core", data touching every face
 * of the box), where it shows structure.
 *
 * Environment: SC_TEST_QUICK=1 runs fewer views; SC_TEST_TMP receives the
 * test/ref/diff PNGs of any failing case.
 */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct view_case {
    const char *name;
    sc_view view;
    int quick;           /* part of the SC_TEST_QUICK set */
} view_case;

static const view_case views[] = {
    {"0,0,0", {0, 0, 0}, 1},     {"30,0,0", {30, 0, 0}, 0},
    {"45,0,0", {45, 0, 0}, 1},   {"89,0,0", {89, 0, 0}, 0},
    {"20,70,0", {20, 70, 0}, 0}, {"30,20,40", {30, 20, 40}, 1},
};
#define NVIEWS (int)(sizeof views / sizeof views[0])

typedef struct mode_case {
    const char *name;                    /* label */
    const char *integ;                   /* SC_INTEGRATE handler */
    const char *shade;                   /* SC_SHADE handler or NULL */
    double min_psnr, max_frac;           /* bilinear/bilinear */
    double near_psnr, near_frac;         /* nearest/nearest */
} mode_case;

static const mode_case modes[] = {
    {"mip", "mip", NULL, 36.0, 0.005, 30.0, 0.03},
    {"xray", "xray", NULL, 42.0, 0.005, 32.0, 0.03},
    {"ea", "ea", NULL, 40.0, 0.005, 32.0, 0.03},
    {"minip", "minip", NULL, 33.0, 0.015, 27.0, 0.08},
    {"average", "average", NULL, 40.0, 0.005, 34.0, 0.02},
    {"ea+phong", "ea", "phong", 36.0, 0.005, 30.0, 0.03},
    {"ea+term", "ea", NULL, 40.0, 0.005, 32.0, 0.03},
};
#define NMODES (int)(sizeof modes / sizeof modes[0])

/* Per-volume parameters for the modes. */
typedef struct vol_case {
    const char *name;
    sc_volume *vol;
    double gain;                 /* xray.gain */
    double t0, t1, amax;         /* ramp for ea */
    double minip_lo;             /* window.lo for minip */
    unsigned modes_mask;         /* which modes (bit per modes[]) */
} vol_case;

/* Summary of one mode over every case, for the final table. */
typedef struct mode_stat {
    double min_psnr, sum_psnr, max_frac;
    int n;
} mode_stat;

static void stat_add(mode_stat *s, const tu_diff *d)
{
    double p = isfinite(d->psnr) ? d->psnr : 99.0;
    if (s->n == 0 || p < s->min_psnr) s->min_psnr = p;
    if (d->frac_over > s->max_frac) s->max_frac = d->frac_over;
    s->sum_psnr += p;
    s->n++;
}

/* Builds the parameter list for a mode on a volume (static storage per
 * call: the strings live until the next call). */
static void mode_params(const vol_case *vc, const char *mode,
                        const char **cls, const char *kv[8])
{
    static char buf[6][64];
    int n = 0;
    *cls = "window";
    if (strcmp(mode, "ea+phong") == 0) {
        /* an off-axis light, so a sign error in the gradient shows */
        kv[n++] = "phong.light_az=30";
        kv[n++] = "phong.light_el=20";
        mode = "ea";
    } else if (strcmp(mode, "ea+term") == 0) {
        /* early ray termination at the contract's lowest threshold */
        kv[n++] = "ea.termination=0.99";
        mode = "ea";
    }
    if (strcmp(mode, "xray") == 0) {
        snprintf(buf[n], sizeof buf[n], "xray.gain=%g", vc->gain);
        kv[n] = buf[n];
        n++;
    } else if (strcmp(mode, "ea") == 0) {
        *cls = "ramp";
        snprintf(buf[n], sizeof buf[n], "ramp.t0=%g", vc->t0);
        kv[n] = buf[n];
        n++;
        snprintf(buf[n], sizeof buf[n], "ramp.t1=%g", vc->t1);
        kv[n] = buf[n];
        n++;
        snprintf(buf[n], sizeof buf[n], "ramp.max_opacity=%g", vc->amax);
        kv[n] = buf[n];
        n++;
    } else if (strcmp(mode, "minip") == 0 && vc->minip_lo != 0.0) {
        snprintf(buf[n], sizeof buf[n], "window.lo=%g", vc->minip_lo);
        kv[n] = buf[n];
        n++;
    }
    kv[n] = NULL;
}

/* A block of the brain from inside the head: no air along any ray. */
static int crop(sc_context *ctx, const sc_volume *src, const int64_t o[3],
                const int64_t d[3], sc_volume **out)
{
    size_t es = sc_dtype_size(src->type);
    int st = sc_volume_create(ctx, d, src->type, 0, out);
    if (st != SC_OK)
        return st;
    for (int64_t k = 0; k < d[2]; k++)
        for (int64_t j = 0; j < d[1]; j++) {
            const char *s = (const char *)src->data +
                            es * (size_t)((o[0]) + (o[1] + j) * src->dim[0] +
                                          (o[2] + k) * src->dim[0] * src->dim[1]);
            char *t = (char *)(*out)->data +
                      es * (size_t)(j * d[0] + k * d[0] * d[1]);
            memcpy(t, s, es * (size_t)d[0]);
        }
    for (int c = 0; c < 3; c++)
        (*out)->spacing[c] = src->spacing[c];
    (*out)->slope = src->slope;
    (*out)->inter = src->inter;
    sc_volume_update_range(*out);
    return SC_OK;
}

/* The Shepp–Logan phantom is piecewise constant with one-voxel steps and a
 * thin bright shell: there "max of the interpolated ray" (ray caster) and
 * "interpolated max of the slices" (shear-warp) differ by up to 40 % at
 * every edge (measured: mip 29 dB, ea 28 dB at 0,0,0 on the raw phantom,
 * both engines otherwise correct).  The contract's figures are for real,
 * band-limited data, so the phantom is smoothed with a [1 4 6 4 1]/16
 * binomial per axis first (stored as float32, which also covers the float
 * path). */
static int smooth(sc_context *ctx, const sc_volume *src, sc_volume **out)
{
    static const double k5[5] = {1 / 16.0, 4 / 16.0, 6 / 16.0, 4 / 16.0,
                                 1 / 16.0};
    const int64_t *d = src->dim;
    size_t n = (size_t)d[0] * (size_t)d[1] * (size_t)d[2];
    float *a, *b;
    int st = sc_volume_create(ctx, d, SC_F32, 0, out);
    if (st != SC_OK)
        return st;
    a = (*out)->data;
    b = malloc(n * sizeof *b);
    if (!b) {
        sc_volume_destroy(out);
        return sc_error(ctx, SC_ENOMEM, "out of memory");
    }
    for (int64_t k = 0; k < d[2]; k++)
        for (int64_t j = 0; j < d[1]; j++)
            for (int64_t i = 0; i < d[0]; i++)
                a[i + d[0] * (j + d[1] * k)] =
                    (float)sc_volume_value(src, i, j, k);
    for (int ax = 0; ax < 3; ax++) {
        int64_t st_ = ax == 0 ? 1 : (ax == 1 ? d[0] : d[0] * d[1]);
        for (int64_t k = 0; k < d[2]; k++)
            for (int64_t j = 0; j < d[1]; j++)
                for (int64_t i = 0; i < d[0]; i++) {
                    int64_t idx[3] = {i, j, k}, o = i + d[0] * (j + d[1] * k);
                    double acc = 0.0;
                    for (int t = -2; t <= 2; t++) {
                        int64_t q = idx[ax] + t;
                        if (q < 0) q = 0;
                        if (q > d[ax] - 1) q = d[ax] - 1;
                        acc += k5[t + 2] * a[o + (q - idx[ax]) * st_];
                    }
                    b[o] = (float)acc;
                }
        memcpy(a, b, n * sizeof *a);
    }
    free(b);
    for (int c = 0; c < 3; c++)
        (*out)->spacing[c] = src->spacing[c];
    sc_volume_update_range(*out);
    return SC_OK;
}

int main(void)
{
    sc_context ctx = {0};
    sc_volume *raw = NULL, *phantom = NULL, *brain = NULL, *core = NULL;
    sc_image *ref = NULL, *sw = NULL;
    mode_stat bil[NMODES], near[NMODES];
    int quick = tu_quick(), brc, nvol = 0;
    double t_all = tu_ms(), ms_ref = 0.0, ms_sw = 0.0;
    vol_case vc[3];

    memset(bil, 0, sizeof bil);
    memset(near, 0, sizeof near);

    TU_OK(&ctx, sc_phantom_create(&ctx, "shepp-logan", 96, 0, &raw));
    if (raw)
        TU_OK(&ctx, smooth(&ctx, raw, &phantom));
    sc_volume_destroy(&raw);
    if (!phantom)
        return tu_exit_status();
    brc = tu_load_brain(&ctx, &brain);
    if (brc == 1)
        tu_failures++;

    /* Phantom: 96 units thick, mean t along a central ray ~0.2.  The brain:
     * ~180 mm, uint8 T1, grey/white matter at t ~0.3–0.5 of the range. */
    vc[nvol++] = (vol_case){"phantom", phantom, 0.12, 0.1, 0.5, 0.2,
                            -0.25 * phantom->vmax, 0x7f};
    if (brain) {
        int64_t o[3] = {50, 60, 50}, d[3] = {80, 96, 72};
        vc[nvol++] = (vol_case){"brain", brain, 0.03, 0.25, 0.6, 0.1,
                                -0.25 * brain->vmax, 0x7f};
        for (int c = 0; c < 3; c++)
            if (o[c] + d[c] > brain->dim[c])
                o[c] = 0, d[c] = brain->dim[c];
        TU_OK(&ctx, crop(&ctx, brain, o, d, &core));
        if (core)
            vc[nvol++] = (vol_case){"brain-core", core, 0.05, 0.25, 0.6, 0.1,
                                    0.0, (1u << 3) | (1u << 4)};
    }

    printf("interior = all pixels but the one-pixel fringe of the projected "
           "box (CONTRACT.md: a\nshear-warp's warp may spill one pixel past "
           "it); thresholds apply to the interior.\n");
    tu_compare_header();
    for (int vi = 0; vi < nvol; vi++) {
        for (int wi = 0; wi < NVIEWS; wi++) {
            uint8_t *mask, *fringe;
            if (quick && !views[wi].quick)
                continue;
            mask = tu_box_mask(vc[vi].vol, &views[wi].view, 0.0, 256, 256);
            fringe = mask ? tu_fringe(mask, 256, 256) : NULL;
            TU_CHECK(fringe != NULL, "out of memory");
            for (int mi = 0; mi < NMODES; mi++) {
                const char *kv[8], *cls;
                char label[128];
                tu_render_spec rs;
                tu_diff d;
                double t0;
                if (!(vc[vi].modes_mask & (1u << mi)))
                    continue;
                mode_params(&vc[vi], modes[mi].name, &cls, kv);
                memset(&rs, 0, sizeof rs);
                rs.mode = modes[mi].integ;
                rs.shade = modes[mi].shade;
                rs.classify = cls;
                rs.params = kv;
                rs.view = views[wi].view;
                rs.width = rs.height = 256;

                rs.engine = SC_ENGINE_RAYCAST;
                t0 = tu_ms();
                TU_OK(&ctx, tu_render(&ctx, vc[vi].vol, &rs, &ref, NULL));
                ms_ref += tu_ms() - t0;
                if (!ref)
                    continue;

                rs.engine = SC_ENGINE_SERIAL;
                for (int r = 0; r < 2; r++) {   /* bilinear, then nearest */
                    const char *how = r ? "nearest" : "bilinear";
                    rs.resample = rs.warp = how;
                    t0 = tu_ms();
                    TU_OK(&ctx, tu_render(&ctx, vc[vi].vol, &rs, &sw, NULL));
                    ms_sw += tu_ms() - t0;
                    if (!sw)
                        continue;
                    snprintf(label, sizeof label, "%s %s %s %s", vc[vi].name,
                             views[wi].name, modes[mi].name, how);
                    tu_compare(label, sw, ref, 16,
                               r ? modes[mi].near_psnr : modes[mi].min_psnr,
                               r ? modes[mi].near_frac : modes[mi].max_frac,
                               fringe, NULL, &d);
                    stat_add(r ? &near[mi] : &bil[mi], &d);
                }
                /* The reference must not be blank, or the comparison is
                 * vacuous. */
                TU_CHECK(tu_nonblack_fraction(ref) > 0.05,
                         "%s %s %s: reference image is (nearly) black",
                         vc[vi].name, views[wi].name, modes[mi].name);
            }
            free(mask);
            free(fringe);
        }
    }

    printf("\nsummary (interior)  bilinear: min / mean PSNR, max off   "
           "nearest: min / mean PSNR, max off\n");
    for (int mi = 0; mi < NMODES; mi++)
        if (bil[mi].n)
            printf("  %-8s %3d cases  %6.2f / %6.2f dB %6.3f %%        "
                   "%6.2f / %6.2f dB %6.3f %%\n",
                   modes[mi].name, bil[mi].n, bil[mi].min_psnr,
                   bil[mi].sum_psnr / bil[mi].n, 100.0 * bil[mi].max_frac,
                   near[mi].min_psnr, near[mi].n ? near[mi].sum_psnr / near[mi].n : 0.0,
                   100.0 * near[mi].max_frac);
    printf("time: ray caster %.1f s, shear-warp %.2f s, total %.1f s%s\n",
           ms_ref * 1e-3, ms_sw * 1e-3, (tu_ms() - t_all) * 1e-3,
           quick ? " (SC_TEST_QUICK)" : "");
    if (brc == TU_SKIP)
        printf("note: brain cases skipped (ch2.nii.gz missing)\n");

    sc_image_destroy(&ref);
    sc_image_destroy(&sw);
    sc_volume_destroy(&phantom);
    sc_volume_destroy(&brain);
    sc_volume_destroy(&core);
    return tu_exit_status();
}
