/* Rendering presets in the library (include/shearcast/preset.h): every
 * preset stages exactly its table row; an unknown name lists the valid
 * ones; percentiles of known data; which preset a volume opens in (CT by
 * its Hounsfield range, MR otherwise); the render options a preset stands
 * for; a constant volume keeps the auto window. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"

static sc_volume *ramp_volume(sc_dtype type, double first, double step, double inter)
{
    sc_context ctx = {0};
    const int64_t dim[3] = {10, 10, 10};
    sc_volume *v = NULL;
    TU_OK(&ctx, sc_volume_create(&ctx, dim, type, 0, &v));
    if (!v)
        return NULL;
    for (int i = 0; i < 1000; i++) {
        double x = first + step * i;
        if (type == SC_U16)
            ((uint16_t *)v->data)[i] = (uint16_t)x;
        else if (type == SC_I16)
            ((int16_t *)v->data)[i] = (int16_t)x;
        else
            ((uint8_t *)v->data)[i] = (uint8_t)x;
    }
    v->inter = inter;
    sc_volume_update_range(v);
    return v;
}

static const char *param_string(sc_pipeline *p, const char *handler, const char *name)
{
    sc_handler *h = sc_pipeline_handler(p, SC_CLASSIFY, handler);
    const sc_param *q = h ? sc_param_find(h->cls->params, name) : NULL;
    return q ? *(char **)((char *)h->priv + q->offset) : NULL;
}

static double param_double(sc_pipeline *p, sc_stage st, const char *handler, const char *name)
{
    sc_handler *h = sc_pipeline_handler(p, st, handler);
    const sc_param *q = h ? sc_param_find(h->cls->params, name) : NULL;
    return q ? *(double *)((char *)h->priv + q->offset) : -12345;
}

static void test_percentiles(void)
{
    sc_context ctx = {0};
    sc_volume *v = ramp_volume(SC_U16, 0, 1, 0);   /* 0 .. 999, each once */
    const double q[3] = {0, 50, 100};
    double out[3] = {NAN, NAN, NAN}, bad = 101;
    if (!v)
        return;
    TU_OK(&ctx, sc_volume_percentiles(&ctx, v, 3, q, out));
    TU_CHECK(out[0] == 0 && fabs(out[1] - 499.5) <= 1 && out[2] == 999,
             "percentiles 0, 50, 100 of 0..999: %g %g %g", out[0], out[1], out[2]);
    TU_CHECK(sc_volume_percentiles(&ctx, v, 1, &bad, out) == SC_EINVAL &&
                 strstr(ctx.msg, "101") && strstr(ctx.msg, "0..100"),
             "percentile 101: %s", ctx.msg);
    sc_volume_destroy(&v);
}

static void test_for_volume(void)
{
    struct {
        sc_dtype type;
        double first, step, inter;
        const char *want, *what;
    } cases[] = {
        {SC_I16, -1024, 4, 0, "ct-bone", "int16 -1024..2972 HU"},
        {SC_U16, 0, 3, -1024, "ct-bone", "uint16 with inter -1024 (HU after scaling)"},
        {SC_I16, -400, 2, 0, "mr-brain", "int16 -400..1598: no air"},
        {SC_I16, -1024, 1, 0, "mr-brain", "int16 -1024..-25: no bone"},
        {SC_U8, 0, 0.25, 0, "mr-brain", "uint8 0..249"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        sc_volume *v = ramp_volume(cases[k].type, cases[k].first, cases[k].step,
                                   cases[k].inter);
        const char *got = sc_preset_for_volume(v);
        TU_CHECK(v && !strcmp(got, cases[k].want), "%s (%g..%g): %s, expected %s",
                 cases[k].what, v ? v->vmin : 0, v ? v->vmax : 0, got, cases[k].want);
        sc_volume_destroy(&v);
    }
}

/* Each preset, staged and committed: the handlers and parameters of its
 * row, nothing else. */
static void test_apply(void)
{
    sc_volume *v = ramp_volume(SC_U8, 0, 0.25, 0);
    int n = 0;
    for (const sc_preset *pr = sc_presets(); pr->name; pr++, n++) {
        sc_context ctx = {0};
        sc_pipeline *p = NULL;
        double lo, hi;
        TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
        if (!p)
            continue;
        TU_OK(&ctx, sc_pipeline_apply_preset(&ctx, p, pr->name, v));
        TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
        TU_OK(&ctx, sc_preset_window_of(&ctx, pr, v, &lo, &hi));
        TU_CHECK(!strcmp(sc_pipeline_active(p, SC_INTEGRATE)->cls->name, pr->mode) &&
                     !strcmp(sc_pipeline_active(p, SC_SHADE)->cls->name, pr->shade) &&
                     !strcmp(sc_pipeline_active(p, SC_CLASSIFY)->cls->name, pr->classify),
                 "%s: handlers", pr->name);
        TU_CHECK(!strcmp(sc_pipeline_active(p, SC_RESAMPLE)->cls->name, "bilinear"),
                 "%s changed the resampler", pr->name);
        if (pr->colormap)
            TU_CHECK(!strcmp(param_string(p, "lut", "colormap"), pr->colormap),
                     "%s: lut.colormap %s", pr->name, param_string(p, "lut", "colormap"));
        {
            double plo = param_double(p, SC_CLASSIFY, pr->classify, "lo");
            double phi = param_double(p, SC_CLASSIFY, pr->classify, "hi");
            TU_CHECK((isnan(lo) ? isnan(plo) && isnan(phi) : plo == lo && phi == hi),
                     "%s: window %g..%g, staged %g..%g", pr->name, lo, hi, plo, phi);
        }
        if (pr->window_kind == SC_PRESET_WINDOW_FIXED)
            TU_CHECK(lo == pr->window[0] && hi == pr->window[1], "%s: fixed window", pr->name);
        if (pr->window_kind == SC_PRESET_WINDOW_PERCENTILE)
            TU_CHECK(lo >= v->vmin && hi <= v->vmax && hi > lo,
                     "%s: window %g..%g from 0..249", pr->name, lo, hi);
        TU_CHECK(strlen(pr->label) && strlen(pr->help) &&
                     (!strcmp(pr->modality, "ct") || !strcmp(pr->modality, "mr") ||
                      !strcmp(pr->modality, "any")),
                 "%s: label, help, modality", pr->name);
        sc_pipeline_destroy(&p);
    }
    TU_CHECK(n >= 5, "%d presets", n);
    sc_volume_destroy(&v);
    /* the five */
    const char *want[] = {"mr-brain", "ct-bone", "ct-soft", "mip-angio", "xray"};
    for (size_t k = 0; k < 5; k++)
        TU_CHECK(sc_preset_find(want[k]) != NULL, "no preset %s", want[k]);
}

static void test_errors_and_options(void)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_volume *flat = ramp_volume(SC_U8, 7, 0, 0);
    char buf[512];
    double lo = 0, hi = 0;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (p) {
        TU_CHECK(sc_pipeline_apply_preset(&ctx, p, "ct-lung", NULL) == SC_EINVAL &&
                     strstr(ctx.msg, "unknown preset 'ct-lung' (valid: mr-brain, ct-bone, "
                                     "ct-soft, mip-angio, xray)"),
                 "unknown preset: %s", ctx.msg);
        /* nothing was staged: a commit changes nothing */
        TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
        TU_CHECK(!strcmp(sc_pipeline_active(p, SC_INTEGRATE)->cls->name, "mip"),
                 "an unknown preset staged something");
    }
    TU_OK(&ctx, sc_preset_options(&ctx, sc_preset_find("ct-bone"), NULL, buf, sizeof buf));
    TU_CHECK(!strcmp(buf, "--mode ea --shade phong --classify lut --tf ct-bone "
                          "--window -1000,2000 --set lut.max_opacity=0.5"),
             "ct-bone as options: %s", buf);
    TU_OK(&ctx, sc_preset_options(&ctx, sc_preset_find("mr-brain"), NULL, buf, sizeof buf));
    TU_CHECK(!strstr(buf, "--window"), "mr-brain without a volume has the auto window: %s", buf);
    if (flat)
        TU_OK(&ctx, sc_preset_window_of(&ctx, sc_preset_find("mr-brain"), flat, &lo, &hi));
    TU_CHECK(isnan(lo) && isnan(hi), "a constant volume: window %g..%g, not auto", lo, hi);
    sc_volume_destroy(&flat);
    sc_pipeline_destroy(&p);
}

int main(void)
{
    test_percentiles();
    test_for_volume();
    test_apply();
    test_errors_and_options();
    return tu_exit_status();
}
