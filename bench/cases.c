/* The suite's cases: volumes × views × modes × resampling, every engine at
 * its thread counts; --cases selection; the per-handler table; the
 * headline numbers the summary reports. */
#include <fnmatch.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "suite.h"

/* Every mode, one row each.  The ea rows: VolPack's ramp (TF_SPEC), lit
 * with phong's defaults (issue 12's lit case, VolPack's shaded default as
 * its anchor), and the sharp transfer functions one sample per slice
 * under-samples: the mr-default colour map (its TF change scales the
 * opacity curve: lut has no ramp) and a near-isosurface ramp. */

/* The TF change of the ramps: ramp.t0 up from T0. */
#define RAMP_TF(t0) .tf_key = "ramp.t0", .tf_base = (t0), .tf_step = TF_STEP
/* The colour map has no ramp: its opacity curve scaled down from 1. */
#define LUT_TF .tf_key = "lut.max_opacity", .tf_base = 1.0, .tf_step = -TF_STEP

const bmode bmodes[BM_COUNT] = {
    [BM_MIP] = {.name = "mip", .integrate = "mip", .termination = 1.0, .where = BM_EVERY,
                .anchor = 1, .no_volpack = "VolPack 1.1 has no MIP"},
    [BM_XRAY] = {.name = "xray", .integrate = "xray", .termination = 1.0, .where = BM_EVERY},
    [BM_EA] = {.name = "ea", .integrate = "ea", .ea = 1, .termination = ERT, .tf = TF_SPEC,
               .where = BM_EVERY, RAMP_TF(TF_T0), .anchor = 1},
    [BM_EA_T1] = {.name = "ea-t1", .integrate = "ea", .ea = 1, .termination = 1.0,
                  .tf = TF_SPEC, .where = BM_HEADLINE, RAMP_TF(TF_T0)},
    [BM_EA_LIT] = {.name = "ea-lit", .integrate = "ea", .ea = 1, .termination = ERT,
                   .tf = TF_SPEC, .shade = "phong", .where = BM_LIT, RAMP_TF(TF_T0),
                   .anchor = 1, .volpack_arg = "--shade",
                   .no_vtk = "vtk_anchor.py renders unshaded only"},
    [BM_EA_MR] = {.name = "ea-mr", .integrate = "ea", .ea = 1, .termination = ERT,
                  .tf = TF_PRESET, .where = BM_LIT, LUT_TF},
    [BM_EA_MR_LIT] = {.name = "ea-mr-lit", .integrate = "ea", .ea = 1, .termination = ERT,
                      .tf = TF_PRESET, .shade = "phong", .where = BM_LIT, LUT_TF},
    [BM_EA_ISO] = {.name = "ea-iso", .integrate = "ea", .ea = 1, .termination = ERT,
                   .tf = TF_ISO, .where = BM_LIT, RAMP_TF(TF_ISO_T0)},
};

const bviewdef bviews[2] = {
    {"frontal", {0, 0, 0}},
    {"diagonal", {45, 30, 0}},
};

const char *const bresample[2] = {"nearest", "bilinear"};

int case_wanted(const bench *b, const char *id)
{
    if (!b->filter || !*b->filter)
        return 1;
    const char *s = b->filter;
    while (*s) {
        char pat[256];
        size_t n = strcspn(s, ",");
        if (n > 0 && n < sizeof pat) {
            memcpy(pat, s, n);
            pat[n] = 0;
            if (strpbrk(pat, "*?[") ? !fnmatch(pat, id, 0) : strstr(id, pat) != NULL)
                return 1;
        }
        s += n;
        if (*s == ',')
            s++;
    }
    return 0;
}

int mode_runs(const bvol *v, const bmode *m, size_t iv, size_t rs)
{
    switch (m->where) {
    case BM_HEADLINE:
        return v->headline && iv == 0 && rs == 1;
    case BM_LIT:
        return v->lit && rs == 1;
    default:
        return 1;
    }
}

int any_wanted(const bench *b, const bvol *v)
{
    char id[160];
    for (size_t iv = 0; iv < 2; iv++)
        for (size_t m = 0; m < BM_COUNT; m++) {
            const bmode *bm = &bmodes[m];
            for (size_t rs = 0; rs < 2; rs++) {
                snprintf(id, sizeof id, "%s/%s/%s/%s", v->name, bviews[iv].name, bm->name,
                         bresample[rs]);
                if (mode_runs(v, bm, iv, rs) && case_wanted(b, id))
                    return 1;
            }
            snprintf(id, sizeof id, "%s/%s/%s/anchor", v->name, bviews[iv].name, bm->name);
            if (v->anchors && bm->anchor && case_wanted(b, id))
                return 1;
        }
    for (size_t m = 0; m < 2; m++) {
        snprintf(id, sizeof id, "%s/sweep/%s", v->name, m ? "mip" : "ea");
        if (v->sweep && case_wanted(b, id))
            return 1;
    }
    return 0;
}

const bengine *first_threaded(const bench *b)
{
    for (int i = 0; i < b->neng; i++)
        if (b->eng[i].threaded)
            return &b->eng[i];
    return b->neng ? &b->eng[0] : NULL;
}

typedef struct hrow {
    char label[64];
    brun r;
} hrow;

static void print_handlers(bench *b, const bvol *v, const hrow *rows, int n)
{
    if (n == 0)
        return;
    say(b, "\n  Per-handler breakdown, %s (the paper's table 2; median of %d frames with\n"
           "  handler clocks on, ms and %% of that frame; nearest cases in bench.json):\n",
        v->name, rows[0].r.h_frame.n);
    say(b, "  %-28s %-8s %3s", "case", "engine", "thr");
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        say(b, " %12s", sc_stage_name((sc_stage)s));
    say(b, " %12s %12s %8s\n", "setup", "overhead", "frame");
    for (int i = 0; i < n; i++) {
        const brun *r = &rows[i].r;
        double t = r->h_frame.med;
        say(b, "  %-28s %-8s %3d", rows[i].label, r->e->name, r->threads);
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            say(b, " %7.2f %3.0f%%", r->h_stage[s], 100.0 * r->h_stage[s] / t);
        say(b, " %7.2f %3.0f%% %7.2f %3.0f%% %8.2f\n", r->h_setup, 100.0 * r->h_setup / t,
            r->h_over, 100.0 * r->h_over / t, t);
    }
}

/* The headline numbers of the summary: serial and the first threaded
 * engine at 1 and N threads, every bilinear case of the volume with the
 * handler breakdown. */
static void record_headline(bench *b, const bvol *v, size_t iv, size_t m, size_t rs,
                            const brun *r, int t)
{
    const bengine *e = r->e, *ours = first_threaded(b);
    int slots[2] = {-1, -1};
    if (!v->handlers || rs != 1)
        return;
    if (!strcmp(e->name, "serial"))
        slots[0] = 0;
    else if (e == ours) {
        if (t == 1)
            slots[0] = 1;
        if (t == b->threads_max)
            slots[1] = 2;
    }
    for (int k = 0; k < 2; k++)
        if (slots[k] >= 0) {
            b->head_ms[iv][m][slots[k]] = r->ms.med;
            b->head_tf[iv][m][slots[k]] = r->have_tf ? r->tf.med : NAN;
            if (slots[k] == 2)
                b->head_min[iv][m] = r->ms.min;
        }
}

/* The case's entry of bench.json's cases[]; its runs[] is `runs`. */
static json_t *jcase(const char *id, const bvol *v, const bviewdef *vw, const bmode *bm,
                     const char *resample, json_t *runs)
{
    json_t *jc = json_object();
    json_object_set_new(jc, "id", json_string(id));
    json_object_set_new(jc, "volume", json_string(v->name));
    json_object_set_new(jc, "view_name", json_string(vw->name));
    json_object_set_new(jc, "view", jview(&vw->view));
    json_object_set_new(jc, "mode", json_string(bm->integrate));
    json_object_set_new(jc, "variant", json_string(bm->name));
    json_object_set_new(jc, "resample", json_string(resample));
    json_object_set_new(jc, "warp", json_string(resample));
    json_object_set_new(jc, "termination", bm->ea ? json_real(bm->termination) : json_null());
    json_object_set_new(jc, "tf", bm->tf ? json_string(bm->tf) : json_null());
    json_object_set_new(jc, "shade", json_string(bm->shade ? bm->shade : "none"));
    json_object_set_new(jc, "window", json_pack("[f,f]", 0.0, 255.0));
    json_object_set_new(jc, "runs", runs);
    return jc;
}

typedef struct caseacc {
    hrow *hrows;           /* per-handler rows, bilinear */
    int nh, maxh;
    brun *runs;            /* scratch, MAX_ENGINES * MAX_THREADS */
} caseacc;

/* One case: every engine, serial once, the others at 1..N threads. */
static int run_case(bench *b, const bvol *v, size_t iv, size_t m, size_t rs,
                    const char *label, sc_pipeline *p, json_t *jr, caseacc *acc)
{
    const bmode *bm = &bmodes[m];
    const bviewdef *vw = &bviews[iv];
    int nr = 0, rc = SC_OK;
    double serial_ms = NAN;
    for (int ie = 0; ie < b->neng && !rc; ie++) {
        const bengine *e = &b->eng[ie];
        int tmax = e->threaded ? b->threads_max : 1;
        double one_ms = NAN;
        for (int t = 1; t <= tmax && !rc; t++) {
            brun *r = &acc->runs[nr++];
            rc = measure(b, v->vol, p, e, t, &vw->view, v->frames, bm, v->handlers, r);
            if (rc)
                break;
            if (!strcmp(e->name, "serial"))
                serial_ms = r->ms.med;
            if (t == 1)
                one_ms = r->ms.med;
            print_run(b, label, r, serial_ms, one_ms);
            json_array_append_new(jr, jrun(r, serial_ms, one_ms));
            if (v->handlers && rs == 1 && acc->nh < acc->maxh) {
                snprintf(acc->hrows[acc->nh].label, sizeof acc->hrows[acc->nh].label, "%s",
                         label);
                acc->hrows[acc->nh++].r = *r;
            }
            record_headline(b, v, iv, m, rs, r, t);
        }
    }
    return rc;
}

/* Frontal and diagonal × modes × resampling, every engine. */
static int run_cases(bench *b, const bvol *v)
{
    int rc = SC_OK, printed = 0;
    caseacc acc = {0};
    acc.maxh = 2 * BM_COUNT * (1 + MAX_ENGINES * 8);
    acc.hrows = calloc((size_t)acc.maxh, sizeof *acc.hrows);
    acc.runs = calloc((size_t)(MAX_ENGINES * MAX_THREADS), sizeof *acc.runs);
    if (!acc.hrows || !acc.runs) {
        free(acc.hrows);
        free(acc.runs);
        return sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
    }
    for (size_t iv = 0; iv < 2 && !rc; iv++)
        for (size_t m = 0; m < BM_COUNT && !rc; m++)
            for (size_t rs = 0; rs < 2 && !rc; rs++) {
                const bmode *bm = &bmodes[m];
                char id[160], label[96];
                sc_pipeline *p = NULL;
                if (!mode_runs(v, bm, iv, rs))
                    continue;
                snprintf(label, sizeof label, "%s/%s/%s", bviews[iv].name, bm->name,
                         bresample[rs]);
                snprintf(id, sizeof id, "%s/%s", v->name, label);
                if (!case_wanted(b, id))
                    continue;
                if (!printed) {
                    say(b, "\n== %s: %s, %dx%d, %d frames per run (ms per frame) ==\n",
                        v->name, v->what, b->width, b->height, v->frames);
                    print_run_header(b);
                    printed = 1;
                }
                if ((rc = make_pipeline(&b->ctx, bm, bresample[rs], &p)))
                    break;
                json_t *jr = json_array();
                json_array_append_new(b->jcases,
                                      jcase(id, v, &bviews[iv], bm, bresample[rs], jr));
                rc = run_case(b, v, iv, m, rs, label, p, jr, &acc);
                sc_pipeline_destroy(&p);
            }
    if (!rc)
        print_handlers(b, v, acc.hrows, acc.nh);
    free(acc.hrows);
    free(acc.runs);
    return rc;
}

static json_t *jvolume(const bvol *v, const char *source, double make_ms)
{
    const sc_volume *x = v->vol;
    return json_pack("{s:s, s:s, s:s, s:[I,I,I], s:s, s:[f,f,f], s:[f,f], s:I, s:i, s:o}",
                     "name", v->name, "what", v->what, "source", source, "dims",
                     (json_int_t)x->dim[0], (json_int_t)x->dim[1], (json_int_t)x->dim[2],
                     "type", sc_dtype_name(x->type), "spacing", x->spacing[0], x->spacing[1],
                     x->spacing[2], "range", x->vmin, x->vmax, "bytes",
                     (json_int_t)sc_volume_bytes(x), "frames", v->frames, "make_ms",
                     jnum(make_ms));
}

int run_volume(bench *b, bvol *v, const char *source, double make_ms)
{
    int rc;
    json_array_append_new(json_object_get(b->root, "volumes"), jvolume(v, source, make_ms));
    if ((rc = run_cases(b, v)))
        return rc;
    if (v->sweep && (rc = run_sweep(b, v)))
        return rc;
    if (v->anchors && b->anchors && (rc = run_anchors(b, v)))
        return rc;
    return SC_OK;
}
