/* Shared pieces of the shear-warp engines. */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include "engine/engine.h"
#include "engine/kernel.h"
#include "engine/accel.h"
#include "core/alloc.h"
#include "core/region.h"

#define EPS 1e-9

int sc_factor_ray_hits(const sc_factor *f, double u, double v)
{
    /* The ray through (u,v) visits permuted voxel positions
     * (u − s_x z − t_x, v − s_y z − t_y, z); it meets the box when the
     * z-intervals where x and y are inside overlap [lo_z, hi_z]. */
    double zlo = f->lo[2] - EPS, zhi = f->hi[2] + EPS;
    double pos[2] = {u - f->trans[0], v - f->trans[1]};
    for (int q = 0; q < 2 && zlo <= zhi; q++) {
        double s = f->shear[q], a, b;
        double lo = f->lo[q] - EPS, hi = f->hi[q] + EPS;
        if (fabs(s) < 1e-15) {
            if (pos[q] < lo || pos[q] > hi)
                return 0;
            continue;
        }
        /* lo <= pos − s z <= hi  ⇔  z in [(pos−hi)/s, (pos−lo)/s] (s>0) */
        a = (pos[q] - hi) / s;
        b = (pos[q] - lo) / s;
        if (a > b) { double t = a; a = b; b = t; }
        if (a > zlo) zlo = a;
        if (b < zhi) zhi = b;
    }
    return zlo <= zhi;
}

/* First and last integer coordinate c whose sample lo <= c − o <= hi. */
static void span_range(double lo, double hi, double o, int limit, int *c0, int *c1)
{
    double a = ceil(lo + o - EPS), b = floor(hi + o + EPS);
    if (a < 0) a = 0;
    if (b > limit - 1) b = limit - 1;
    *c0 = (int)a;
    *c1 = (int)b;
}

int sc_slice_setup(const sc_factor *f, int64_t k, sc_slice *s)
{
    double ox, oy, fx, fy;
    s->z = f->z_first + k * f->z_step;
    ox = sc_factor_offset_x(f, s->z);
    oy = sc_factor_offset_y(f, s->z);
    /* End slices stand for half a step: the domain ends at the voxel
     * centres.  A single slice is a slab of one voxel. */
    s->length = (float)(f->n[2] == 1 ? f->delta
                        : (k == 0 || k == f->n[2] - 1) ? 0.5 * f->delta : f->delta);
    span_range(f->lo[0], f->hi[0], ox, f->inter_w, &s->u0, &s->u1);
    span_range(f->lo[1], f->hi[1], oy, f->inter_h, &s->v0, &s->v1);
    fx = floor(-ox);
    fy = floor(-oy);
    s->bx = (int64_t)fx;
    s->by = (int64_t)fy;
    s->wx = (float)(-ox - fx);
    s->wy = (float)(-oy - fy);
    s->ox = ox;
    s->oy = oy;
    return s->u0 <= s->u1 && s->v0 <= s->v1;
}

int sc_region_row(const sc_region *r, const sc_slice *sl, int64_t v, int *u0, int *u1)
{
    /* pixel u of the row samples (u − ox, v − oy, z): the line q0 + u·(1,0,0) */
    const double q0[3] = {-sl->ox, (double)v - sl->oy, (double)sl->z}, dq[3] = {1, 0, 0};
    double t0 = *u0, t1 = *u1;
    if (!sc_region_line(r, q0, dq, &t0, &t1))
        return 0;
    int a = (int)ceil(t0), b = (int)floor(t1);
    if (a > b)
        return 0;
    *u0 = a;
    *u1 = b;
    return 1;
}

int sc_engine_prepare(sc_context *ctx, sc_pipeline *p, const sc_volume *vol,
                      const sc_factor *f, sc_frame *fr,
                      sc_handler *h[SC_STAGE_COUNT])
{
    int64_t so[3] = {1, vol->dim[0], vol->dim[0] * vol->dim[1]};
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        h[s] = sc_pipeline_active(p, (sc_stage)s);
    if (h[SC_CLASSIFY]->cls->flags & SC_HANDLER_CATEGORICAL) {
        /* a label map: interpolated labels are labels that are not there;
         * the grey modes colour the warped t, so they warp nearest too */
        sc_handler *rn = sc_pipeline_handler(p, SC_RESAMPLE, "nearest");
        sc_handler *wn = sc_pipeline_handler(p, SC_WARP, "nearest");
        if (rn)
            h[SC_RESAMPLE] = rn;
        if (wn && !(h[SC_INTEGRATE]->cls->flags & SC_HANDLER_NEEDS_RGBA))
            h[SC_WARP] = wn;
    }
    if (!h[SC_RESAMPLE]->cls->resample || !h[SC_CLASSIFY]->cls->classify ||
        !h[SC_INTEGRATE]->cls->integrate || !h[SC_INTEGRATE]->cls->finish ||
        !h[SC_WARP]->cls->warp)
        return sc_error(ctx, SC_EINTERNAL, "a handler lacks its invoke callback");
    memset(fr, 0, sizeof *fr);
    fr->vol = vol;
    fr->factor = f;
    for (int q = 0; q < 3; q++) {
        fr->stride[q] = so[f->perm[q]];
        fr->n[q] = f->n[q];
    }
    memcpy(fr->grad_to_eye, f->grad_to_eye, sizeof fr->grad_to_eye);
    fr->delta = f->delta;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (h[s]->cls->begin_frame) {
            int rc = h[s]->cls->begin_frame(h[s], ctx, fr);
            if (rc)
                return sc_error_prefix(ctx, h[s]->cls->name);
        }
    return SC_OK;
}

struct clear_job { float *acc; int64_t npix; const float *init; };

static void clear_worker(void *arg, int w, int n)
{
    struct clear_job *j = arg;
    int64_t a = j->npix * w / n, b = j->npix * (w + 1) / n;
    for (int64_t i = a; i < b; i++)
        memcpy(j->acc + 4 * i, j->init, 4 * sizeof(float));
}

void sc_acc_clear(sc_pool *pool, float *acc, int64_t npix, const float init[4])
{
    struct clear_job j = {acc, npix, init};
    sc_pool_run(pool, clear_worker, &j);
}

/* The end of a frame, on rows [a, b) of the intermediate and final images
 * of worker w of n. */
struct finish_job {
    const sc_frame *fr;
    sc_handler *const *h;
    int need_rgba, timing;
    const float *acc;
    sc_image *inter, *out;
    uint64_t *wns;                 /* per worker × stage: ns */
};

static void finish_rows_worker(void *arg, int w, int n)
{
    struct finish_job *j = arg;
    sc_handler *const *h = j->h;
    uint64_t *ns = j->wns + (size_t)w * SC_STAGE_COUNT, t0 = 0;
    int ih = j->inter->height, iw = j->inter->width;
    int a = ih * w / n, b = ih * (w + 1) / n;
    if (j->timing) t0 = sc_now_ns();
    h[SC_INTEGRATE]->cls->finish(h[SC_INTEGRATE], (int64_t)(b - a) * iw,
                                 j->acc + 4 * (size_t)a * iw,
                                 j->inter->px + 3 * (size_t)a * iw);
    if (j->timing) ns[SC_INTEGRATE] += sc_now_ns() - t0;
}

void sc_engine_warp_part(const sc_frame *fr, sc_handler *const h[SC_STAGE_COUNT],
                         int need_rgba, const sc_image *in, sc_image *part,
                         const sc_warp_window *win, uint64_t *ns)
{
    const sc_factor *f = fr->factor;
    uint64_t t0 = ns ? sc_now_ns() : 0;
    h[SC_WARP]->cls->warp(h[SC_WARP], fr, in, part, win);
    if (ns) { uint64_t t = sc_now_ns(); ns[SC_WARP] += t - t0; t0 = t; }
    if (!need_rgba && h[SC_CLASSIFY]->cls->transfer) {
        /* A grey mode through the transfer function's colours (after the
         * warp, so an edge pixel is the map's colour of its grey value). */
        float t[256], rgba[4 * 256];
        int64_t npx = (int64_t)part->width * part->height;
        for (int64_t i = 0; i < npx; i += 256) {
            int cnt = npx - i < 256 ? (int)(npx - i) : 256;
            for (int m = 0; m < cnt; m++)
                t[m] = part->px[3 * (i + m)];
            h[SC_CLASSIFY]->cls->transfer(h[SC_CLASSIFY], cnt, t, rgba);
            for (int m = 0; m < cnt; m++)
                memcpy(part->px + 3 * (i + m), rgba + 4 * m, 3 * sizeof(float));
        }
        if (ns) { uint64_t t1 = sc_now_ns(); ns[SC_CLASSIFY] += t1 - t0; t0 = t1; }
    }
    /* Clip to the projected box: the warp's bilinear footprint spills about
     * a pixel past it, and the contract's domain ends there. */
    for (int py = 0; py < part->height; py++)
        for (int px = 0; px < part->width; px++) {
            double u, v;
            sc_warp_point(f->warp, win->out_x + px, win->out_y + py, &u, &v);
            if (!sc_factor_ray_hits(f, u, v)) {
                float *o = part->px + 3 * ((size_t)py * part->width + px);
                o[0] = o[1] = o[2] = 0.0f;
            }
        }
}

static void warp_rows_worker(void *arg, int w, int n)
{
    struct finish_job *j = arg;
    uint64_t *ns = j->wns + (size_t)w * SC_STAGE_COUNT;
    int oa = j->out->height * w / n, ob = j->out->height * (w + 1) / n;
    if (oa >= ob)
        return;
    /* rows [oa, ob) of the final image, the whole intermediate image */
    sc_image part = {j->out->width, ob - oa, j->out->px + 3 * (size_t)oa * j->out->width};
    const sc_warp_window win = {0, oa, 0, 0, j->inter->width, j->inter->height};
    sc_engine_warp_part(j->fr, j->h, j->need_rgba, j->inter, &part, &win,
                        j->timing ? ns : NULL);
}

int sc_engine_finish(sc_context *ctx, sc_pool *pool, const sc_frame *fr,
                     sc_handler *const h[SC_STAGE_COUNT], int need_rgba,
                     const float *acc, sc_image *inter, sc_image *out,
                     sc_frame_stats *stats, int timing)
{
    int n = pool ? sc_pool_size(pool) : 1;
    struct finish_job j = {fr, h, need_rgba, timing, acc, inter, out, NULL};
    j.wns = sc_calloc((size_t)n * SC_STAGE_COUNT, sizeof(uint64_t));
    if (!j.wns)
        return sc_error(ctx, SC_ENOMEM, "out of memory");
    sc_pool_run(pool, finish_rows_worker, &j);
    sc_pool_run(pool, warp_rows_worker, &j);
    for (int w = 0; w < n; w++)
        for (int s = 0; s < SC_STAGE_COUNT; s++) {
            uint64_t ns = j.wns[(size_t)w * SC_STAGE_COUNT + s];
            stats->stage_ms[s] += (double)ns * 1e-6 / n;
            if (ns && timing)
                stats->stage_calls[s]++;
        }
    free(j.wns);
    return SC_OK;
}

int sc_worker_init(sc_context *ctx, sc_worker *w, int width)
{
    memset(w, 0, sizeof *w);
    w->value = sc_malloc(sizeof(float) * (size_t)width);
    w->t = sc_malloc(sizeof(float) * (size_t)width);
    w->rgba = sc_malloc(sizeof(float) * 4 * (size_t)width);
    w->grad = sc_malloc(sizeof(float) * 3 * (size_t)width);
    if (!w->value || !w->t || !w->rgba || !w->grad) {
        sc_worker_release(w);
        return sc_error(ctx, SC_ENOMEM, "out of memory for worker buffers");
    }
    return SC_OK;
}

void sc_worker_release(sc_worker *w)
{
    free(w->value);
    free(w->t);
    free(w->rgba);
    free(w->grad);
    w->value = w->t = w->rgba = w->grad = NULL;
}

void sc_workers_stats(const sc_worker *w, int n, sc_frame_stats *stats)
{
    for (int i = 0; i < n; i++) {
        for (int s = 0; s < SC_STAGE_COUNT; s++) {
            stats->stage_ms[s] += (double)w[i].ns[s] * 1e-6 / n;
            stats->stage_calls[s] += w[i].calls[s];
        }
        stats->samples += w[i].samples;
        stats->skipped += w[i].skipped;
    }
}

#define TIMED(stage, call)                                                    \
    do {                                                                      \
        if (s->timing) {                                                      \
            uint64_t t_ = sc_now_ns();                                        \
            call;                                                             \
            w->ns[stage] += sc_now_ns() - t_;                                 \
            w->calls[stage]++;                                                \
        } else {                                                              \
            call;                                                             \
        }                                                                     \
    } while (0)

void sc_spanner_run(const sc_spanner *s, sc_worker *w, const sc_span *sp,
                    float length, float *acc)
{
    sc_handler *const *h = s->h;
    w->samples += (uint64_t)sp->n;
    if (s->kernel) {
        /* fused: resample, classify and integrate, counted as integrate */
        TIMED(SC_INTEGRATE, s->kernel((const sc_kernel_frame *)s->kernel_frame, sp,
                                      length, acc));
        return;
    }
    TIMED(SC_RESAMPLE, h[SC_RESAMPLE]->cls->resample(h[SC_RESAMPLE], s->fr, sp, w->value));
    if (s->need_grad)
        TIMED(SC_RESAMPLE, h[SC_RESAMPLE]->cls->gradient(h[SC_RESAMPLE], s->fr, sp, w->grad));
    TIMED(SC_CLASSIFY, h[SC_CLASSIFY]->cls->classify(h[SC_CLASSIFY], sp->n, w->value, w->t,
                                                     s->need_rgba ? w->rgba : NULL));
    if (s->need_rgba && h[SC_SHADE]->cls->shade)
        TIMED(SC_SHADE, h[SC_SHADE]->cls->shade(h[SC_SHADE], s->fr, sp->n, w->grad, w->rgba));
    TIMED(SC_INTEGRATE, h[SC_INTEGRATE]->cls->integrate(h[SC_INTEGRATE], sp->n, w->t, w->rgba,
                                                        length, acc));
}

int sc_brick_run(const uint8_t *vrow, int64_t xi, int m, int n, int64_t nx, int *m1)
{
    const int64_t xlast = nx - 1, blast = xlast / SC_BRICK;
    int64_t bx = sc_clamp_i64(xi + m, 0, xlast) / SC_BRICK, be = bx;
    int vis = vrow[bx];
    while (be < blast && vrow[be + 1] == vis)
        be++;
    *m1 = n;
    if (be < blast) {
        int64_t e1 = (be + 1) * SC_BRICK - xi;   /* first m past the run */
        *m1 = e1 < n ? (int)e1 : n;
        if (*m1 <= m)
            *m1 = m + 1;
    }
    return vis;
}

int sc_fast_frame_setup(sc_context *ctx, const sc_engine_job *job, int segments,
                        sc_fast_frame *ff)
{
    const sc_volume *vol = job->vol;
    const void *layout;
    sc_volume view;
    sc_accel *a;
    int rc;
    static const int64_t org[3] = {0, 0, 0};

    memset(ff, 0, sizeof *ff);
    if ((rc = sc_accel_get(ctx, job->p, vol, job->opt->threads, &a)))
        return rc;
    if ((rc = sc_accel_layout(ctx, a, vol, job->f, &layout)))
        return rc;
    /* the frame sees the volume in the axis' layout: contiguous x; the
     * bricks were made over the object-order volume */
    view = *vol;
    view.data = (void *)layout;
    for (int q = 0; q < 3; q++)
        view.dim[q] = job->f->n[q];
    return sc_fast_frame_view(ctx, job, segments, a, &view, org, job->f->perm,
                              &a->grad[job->f->axis], 1, ff);
}

int sc_fast_frame_view(sc_context *ctx, const sc_engine_job *job, int segments,
                       sc_accel *a, const sc_volume *view, const int64_t org[3],
                       const int brick_perm[3], sc_gradients *grad, int inter,
                       sc_fast_frame *ff)
{
    const sc_render_options *opt = job->opt;
    sc_pipeline *p = job->p;
    int rc;

    memset(ff, 0, sizeof *ff);
    ff->f = *job->f;
    ff->accel = a;
    ff->view = *view;
    memcpy(ff->org, org, sizeof ff->org);
    if ((rc = sc_engine_prepare(ctx, p, &ff->view, &ff->f, &ff->fr, ff->h)))
        return rc;
    /* the frame reads the view with its own dims */
    for (int q = 0; q < 3; q++)
        ff->fr.n[q] = ff->view.dim[q];
    ff->fr.stride[0] = 1;
    ff->fr.stride[1] = ff->view.dim[0];
    ff->fr.stride[2] = ff->view.dim[0] * ff->view.dim[1];

    sc_spanner *sp = &ff->spanner;
    sp->fr = &ff->fr;
    sp->h = ff->h;
    sp->need_rgba = (ff->h[SC_INTEGRATE]->cls->flags & SC_HANDLER_NEEDS_RGBA) != 0;
    sp->need_grad = sp->need_rgba && ff->h[SC_SHADE]->cls->shade &&
                    (ff->h[SC_SHADE]->cls->flags & SC_HANDLER_NEEDS_GRADIENT);
    sp->timing = opt->timings;
    ff->stop = 2.0f;
    if (ff->h[SC_INTEGRATE]->cls->mode == SC_MODE_EA) {
        double term = sc_param_get_float(ff->h[SC_INTEGRATE]->cls->params,
                                         ff->h[SC_INTEGRATE]->priv, "termination", 1.0);
        if (term < 1.0)
            ff->stop = (float)term;
    }
    if (!opt->generic) {
        sc_gradients *g = NULL;
        if (grad && sc_kernel_wants_gradients(ff->h, sp->need_grad)) {
            g = grad;
            if ((rc = sc_gradients_get(ctx, g, a->pool, &ff->view, ff->view.dim)))
                return rc;
        }
        /* a pre-integrated segment reads the slice in front of its sample:
         * at the region's face that one lies outside, so a region samples
         * once per slice, as the serial engine does */
        int k = sc_kernel_setup(&ff->kernel, sc_isa_best(), &ff->fr, ff->h, sp->need_grad,
                                ff->stop, g ? g->plane : NULL, g ? g->scale : 1.0,
                                segments && !job->pregion ? &a->pre : NULL);
        if (k < 0)
            return sc_error(ctx, SC_ENOMEM, "out of memory for the transfer-function table");
        ff->kernel.kf.z_org = ff->org[2];
        sp->kernel = ff->kernel.span;
        sp->kernel_frame = &ff->kernel.kf;
    }
    /* empty-space skipping for this transfer function; a pre-integrated
     * segment (the kernel chosen above) reads the front slice too: a brick
     * stays visible where its neighbours' values may be */
    sc_skip_rule rule = sc_skip_rule_for(ff->h[SC_INTEGRATE]);
    if (rule != SC_SKIP_NONE && a->have_bricks) {
        int grow = ff->kernel.kf.pre != NULL;
        if ((rc = sc_accel_visibility(ctx, a, &ff->view, brick_perm, ff->h[SC_CLASSIFY], rule,
                                      grow, ff->nb)))
            return rc;
        ff->visible = a->visible;
    }
    if (inter && (rc = sc_image_create(ctx, ff->f.inter_w, ff->f.inter_h, &ff->inter)))
        return rc;
    ff->acc = sc_malloc(sizeof(float) * 4 * (size_t)ff->f.inter_w * (size_t)ff->f.inter_h);
    if (!ff->acc)
        return sc_error(ctx, SC_ENOMEM, "out of memory for a %dx%d intermediate image",
                        ff->f.inter_w, ff->f.inter_h);
    sc_acc_clear(a->pool, ff->acc, (int64_t)ff->f.inter_w * ff->f.inter_h,
                 ff->h[SC_INTEGRATE]->cls->acc_init);
    return SC_OK;
}

void sc_fast_frame_release(sc_fast_frame *ff)
{
    sc_kernel_release(&ff->kernel);
    free(ff->acc);
    ff->acc = NULL;
    sc_image_destroy(&ff->inter);
}

/* The threaded engines' options: the worker count (its default differs)
 * and the handlers-only switch. */
#define ENGINE_THREAD_PARAMS(threads_help)                                       \
    {"threads", threads_help, SC_PARAM_INT, offsetof(sc_render_options, threads), \
     {.i = 0}, 0, 1024, SC_PARAM_RUNTIME, NULL, "Worker threads"},                \
    {"generic", "run the handlers, never a fused kernel (for comparison)",        \
     SC_PARAM_BOOL, offsetof(sc_render_options, generic), {.i = 0}, 0, 1,         \
     SC_PARAM_RUNTIME, NULL, "Handlers only (no fused kernel)"},                  \
    {NULL}

const sc_param sc_engine_thread_params[] = {ENGINE_THREAD_PARAMS("worker threads (0: all cores)")};
const sc_param sc_engine_rank_params[] = {ENGINE_THREAD_PARAMS("worker threads per rank (0: one)")};
