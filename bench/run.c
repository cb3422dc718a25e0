/* One case's pipeline and one run of it: warm-up, timed frames, the
 * transfer-function change, the per-handler clocks; its JSON and its row. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "suite.h"

int set_double(sc_context *ctx, sc_pipeline *p, const char *key, double v)
{
    char text[64];
    snprintf(text, sizeof text, "%.17g", v);
    return sc_pipeline_set(ctx, p, key, text);
}

int make_pipeline(sc_context *ctx, const bmode *m, const char *resample, sc_pipeline **out)
{
    sc_pipeline *p = NULL;
    if (sc_pipeline_create(ctx, &p) ||
        sc_pipeline_select(ctx, p, SC_INTEGRATE, m->integrate) ||
        sc_pipeline_select(ctx, p, SC_RESAMPLE, resample) ||
        sc_pipeline_select(ctx, p, SC_WARP, resample))
        goto fail;
    if (m->tf && (sc_pipeline_apply_tf(ctx, p, m->tf) ||
                  set_double(ctx, p, "ea.termination", m->termination)))
        goto fail;
    if (m->shade && sc_pipeline_select(ctx, p, SC_SHADE, m->shade))
        goto fail;
    if (sc_pipeline_set_window(ctx, p, 0, 255) || sc_pipeline_commit(ctx, p))
        goto fail;
    *out = p;
    return SC_OK;
fail:
    sc_pipeline_destroy(&p);
    return ctx->code ? ctx->code : SC_EINTERNAL;
}

int render_one(bench *b, const sc_volume *vol, sc_pipeline *p, const sc_render_options *ro,
               sc_frame_stats *st, double *ms)
{
    uint64_t t0 = sc_now_ns();
    if (sc_render(&b->ctx, vol, p, ro, &b->img, st))
        return b->ctx.code;
    *ms = (double)(sc_now_ns() - t0) * 1e-6;
    return SC_OK;
}

/* `frames` frames each after staging the mode's TF parameter a step
 * further, timed from the change to the finished frame; then back. */
static int measure_tf(bench *b, const sc_volume *vol, sc_pipeline *p,
                      const sc_render_options *ro, const bmode *m, int frames, double *v,
                      brun *r)
{
    sc_frame_stats st;
    int rc;
    for (int k = 0; k < frames; k++) {
        uint64_t t0 = sc_now_ns();
        if (set_double(&b->ctx, p, m->tf_key, m->tf_base + m->tf_step * (k + 1)) ||
            sc_render(&b->ctx, vol, p, ro, &b->img, &st))
            return b->ctx.code;
        v[k] = (double)(sc_now_ns() - t0) * 1e-6;
    }
    r->tf = stats_of(v, frames);
    r->have_tf = 1;
    if ((rc = set_double(&b->ctx, p, m->tf_key, m->tf_base)) ||
        (rc = sc_pipeline_commit(&b->ctx, p)))
        return rc;
    return SC_OK;
}

/* `frames` frames with the handler clocks on: per-stage medians. */
static int measure_handlers(bench *b, const sc_volume *vol, sc_pipeline *p,
                            sc_render_options ro, int frames, double *v, brun *r)
{
    sc_frame_stats st;
    double *hs[SC_STAGE_COUNT + 2] = {0};
    int rc = SC_OK;
    for (int s = 0; s < SC_STAGE_COUNT + 2; s++)
        if (!(hs[s] = calloc((size_t)frames, sizeof(double)))) {
            rc = sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
            goto out;
        }
    ro.timings = 1;
    for (int k = 0; k < frames; k++) {
        if ((rc = render_one(b, vol, p, &ro, &st, &v[k])))
            goto out;
        v[k] = st.frame_ms;
        for (int s = 0; s < SC_STAGE_COUNT; s++) {
            hs[s][k] = st.stage_ms[s];
            r->h_calls[s] = st.stage_calls[s];
        }
        hs[SC_STAGE_COUNT][k] = st.setup_ms;
        hs[SC_STAGE_COUNT + 1][k] = st.overhead_ms;
    }
    r->h_frame = stats_of(v, frames);
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        r->h_stage[s] = median_of(hs[s], frames);
        r->h_name[s] = sc_pipeline_active(p, (sc_stage)s)->cls->name;
    }
    r->h_setup = median_of(hs[SC_STAGE_COUNT], frames);
    r->h_over = median_of(hs[SC_STAGE_COUNT + 1], frames);
    r->have_h = 1;
out:
    for (int s = 0; s < SC_STAGE_COUNT + 2; s++)
        free(hs[s]);
    return rc;
}

int measure(bench *b, const sc_volume *vol, sc_pipeline *p, const bengine *e, int threads,
            const sc_view *view, int frames, const bmode *tf, int want_h, brun *r)
{
    sc_render_options ro = {0};
    sc_frame_stats st;
    double *v = calloc((size_t)frames, sizeof *v);
    double warm;
    int rc = SC_OK;

    memset(r, 0, sizeof *r);
    r->e = e;
    r->threads = e->threaded ? threads : 1;
    r->sps = NAN;
    if (!v)
        return sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
    ro.engine = e->id;
    ro.width = b->width;
    ro.height = b->height;
    ro.view = *view;
    ro.threads = r->threads;
    ro.timings = 0;

    if ((rc = render_one(b, vol, p, &ro, &st, &warm)))
        goto out;
    for (int k = 0; k < frames; k++)
        if ((rc = render_one(b, vol, p, &ro, &st, &v[k])))
            goto out;
    r->samples = st.samples;
    r->ms = stats_of(v, frames);
    r->sps = r->ms.med > 0 ? (double)r->samples / (r->ms.med * 1e-3) : NAN;
    if (tf && tf->tf_key && (rc = measure_tf(b, vol, p, &ro, tf, frames, v, r)))
        goto out;
    if (want_h)
        rc = measure_handlers(b, vol, p, ro, frames, v, r);
out:
    free(v);
    return rc;
}

static json_t *jhandlers(const brun *r)
{
    json_t *h = json_object(), *stages = json_object();
    double t = r->h_frame.med;
    json_object_set_new(h, "frames", json_integer(r->h_frame.n));
    json_object_set_new(h, "frame_ms", jnum(t));
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        json_object_set_new(stages, sc_stage_name((sc_stage)s),
                            json_pack("{s:s, s:o, s:o, s:I}", "handler", r->h_name[s], "ms",
                                      jnum(r->h_stage[s]), "pct",
                                      jnum(100.0 * r->h_stage[s] / t), "calls",
                                      (json_int_t)r->h_calls[s]));
    json_object_set_new(h, "stages", stages);
    json_object_set_new(h, "setup_ms", jnum(r->h_setup));
    json_object_set_new(h, "setup_pct", jnum(100.0 * r->h_setup / t));
    json_object_set_new(h, "overhead_ms", jnum(r->h_over));
    json_object_set_new(h, "overhead_pct", jnum(100.0 * r->h_over / t));
    return h;
}

json_t *jrun(const brun *r, double serial_ms, double one_ms)
{
    json_t *o = json_object();
    json_object_set_new(o, "engine", json_string(r->e->name));
    json_object_set_new(o, "threads", json_integer(r->threads));
    json_object_set_new(o, "frames", json_integer(r->ms.n));
    json_object_set_new(o, "frame_ms", jstats(&r->ms));
    json_object_set_new(o, "samples", json_integer((json_int_t)r->samples));
    json_object_set_new(o, "samples_per_s", jnum(r->sps));
    json_object_set_new(o, "tf_change_ms", r->have_tf ? jstats(&r->tf) : json_null());
    json_object_set_new(o, "speedup_vs_serial", jnum(serial_ms / r->ms.med));
    json_object_set_new(o, "speedup_vs_1thread",
                        r->e->threaded ? jnum(one_ms / r->ms.med) : json_null());
    json_object_set_new(o, "handlers", r->have_h ? jhandlers(r) : json_null());
    return o;
}

void print_run_header(bench *b)
{
    say(b, "  %-28s %-8s %3s %9s %9s %9s %7s %9s %9s %7s %6s\n", "case", "engine", "thr",
        "median", "min", "max", "IQR", "Msamp/s", "TF->frm", "xserial", "x1thr");
}

void print_run(bench *b, const char *label, const brun *r, double serial_ms, double one_ms)
{
    char tf[32], xs[32], x1[32];
    if (r->have_tf)
        snprintf(tf, sizeof tf, "%.2f", r->tf.med);
    else
        snprintf(tf, sizeof tf, "-");
    fmt_num(xs, sizeof xs, r->e->threaded ? serial_ms / r->ms.med : NAN);
    fmt_num(x1, sizeof x1, r->e->threaded && r->threads > 1 ? one_ms / r->ms.med : NAN);
    say(b, "  %-28s %-8s %3d %9.2f %9.2f %9.2f %7.2f %9.1f %9s %7s %6s\n", label, r->e->name,
        r->threads, r->ms.med, r->ms.min, r->ms.max, r->ms.q3 - r->ms.q1, r->sps * 1e-6, tf,
        xs, x1);
}
