/* The threaded shear-warp engine: bands of intermediate-image rows taken
 * dynamically by the workers of the pipeline's pool.
 *
 * Each band goes through every slice front to back on its own; intermediate
 * row v of slice z reads voxel row v − o_y(z), so bands need no
 * synchronisation at all.  The volume is read in the layout of the
 * principal axis (permuted x contiguous), empty bricks are skipped, and ea
 * rays stop once opaque (ea.termination).  Spans go through a fused kernel
 * when one exists for the handlers (src/engine/kernel.h), otherwise through
 * the handlers themselves; either way the image equals the serial
 * engine's (bit for bit where the arithmetic is the same, see
 * docs/performance.md). */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include "engine/accel.h"
#include "engine/kernel.h"
#include "engine/engine.h"

#define BAND_ROWS 16

struct job {
    const sc_factor *f;
    sc_frame fr;                 /* vol = the layout view */
    sc_handler *h[SC_STAGE_COUNT];
    int need_rgba, need_grad, timing;
    float stop;                  /* ea termination threshold (2: off) */
    const uint8_t *visible;      /* per permuted brick, or NULL */
    int64_t nb[3];
    float *acc;
    sc_kernel kernel;            /* fused span kernel (span NULL: handlers) */
    atomic_int next;
    int nbands;
    /* per worker */
    struct scratch {
        float *value, *t, *rgba, *grad;
        int *skip;               /* BAND_ROWS × (W+1): next open pixel */
        uint64_t ns[SC_STAGE_COUNT], calls[SC_STAGE_COUNT], samples;
        int failed;
    } *ws;
};

#define TIMED(w, stage, call)                                                 \
    do {                                                                      \
        if (job->timing) {                                                    \
            uint64_t t_ = sc_now_ns();                                        \
            call;                                                             \
            (w)->ns[stage] += sc_now_ns() - t_;                               \
            (w)->calls[stage]++;                                              \
        } else {                                                              \
            call;                                                             \
        }                                                                     \
    } while (0)

/* One run of samples through the handlers (the general path). */
static void run_handlers(struct job *job, struct scratch *w, const sc_span *sp,
                         float length, float *arow)
{
    sc_handler *const *h = job->h;
    TIMED(w, SC_RESAMPLE, h[SC_RESAMPLE]->cls->resample(h[SC_RESAMPLE], &job->fr, sp, w->value));
    if (job->need_grad)
        TIMED(w, SC_RESAMPLE, h[SC_RESAMPLE]->cls->gradient(h[SC_RESAMPLE], &job->fr, sp, w->grad));
    TIMED(w, SC_CLASSIFY, h[SC_CLASSIFY]->cls->classify(h[SC_CLASSIFY], sp->n, w->value, w->t,
                                                        job->need_rgba ? w->rgba : NULL));
    if (job->need_rgba && h[SC_SHADE]->cls->shade)
        TIMED(w, SC_SHADE, h[SC_SHADE]->cls->shade(h[SC_SHADE], &job->fr, sp->n, w->grad, w->rgba));
    TIMED(w, SC_INTEGRATE, h[SC_INTEGRATE]->cls->integrate(h[SC_INTEGRATE], sp->n, w->t, w->rgba,
                                                           length, arow));
}

/* Early ray termination (Lacroute's dynamic screen): skip[u] == u for a
 * pixel still open, else a link towards the next open pixel, compressed as
 * it is followed.  skip[W] == W ends every row. */
static int next_open(int *skip, int u)
{
    int r = u;
    while (skip[r] != r)
        r = skip[r];
    while (skip[u] != u) {
        int nx = skip[u];
        skip[u] = r;
        u = nx;
    }
    return r;
}

static void run(struct job *job, struct scratch *w, const sc_span *row, int a,
                int m, int m1, float length, float *arow, int *skip)
{
    if (!skip) {
        sc_span sp = *row;
        sp.n = m1 - m;
        sp.xi += m;
        if (job->kernel.span)
            TIMED(w, SC_INTEGRATE, job->kernel.span(&job->kernel.kf, &sp, length,
                                                    arow + 4 * (size_t)(a + m)));
        else
            run_handlers(job, w, &sp, length, arow + 4 * (size_t)(a + m));
        w->samples += (uint64_t)sp.n;
        return;
    }
    /* only the runs of pixels still open */
    for (int u = a + m, uend = a + m1; u < uend;) {
        u = next_open(skip, u);
        if (u >= uend)
            break;
        int e = u + 1;
        for (;;) {
            while (e < uend && skip[e] == e)
                e++;
            /* bridge short opaque gaps: one longer span costs less than
             * several calls (the integrator skips opaque pixels anyway) */
            int u2 = e < uend ? next_open(skip, e) : uend;
            if (u2 >= uend || u2 - e > 16)
                break;
            e = u2 + 1;
        }
        run(job, w, row, a, u - a, e - a, length, arow, NULL);
        for (int q = u; q < e; q++)
            if (arow[4 * (size_t)q + 3] >= job->stop)
                skip[q] = q + 1;
        u = e;
    }
}

static void band_worker(void *arg, int wi, int nw)
{
    struct job *job = arg;
    struct scratch *w = &job->ws[wi];
    const sc_factor *f = job->f;
    const int W = f->inter_w;
    int b;
    (void)nw;
    while ((b = atomic_fetch_add(&job->next, 1)) < job->nbands) {
        int v0 = b * BAND_ROWS, v1 = v0 + BAND_ROWS;
        int term = job->stop <= 1.0f;
        if (v1 > f->inter_h)
            v1 = f->inter_h;
        if (term)
            for (int r = 0; r < BAND_ROWS; r++)
                for (int u = 0; u <= W; u++)
                    w->skip[r * (W + 1) + u] = u;
        for (int64_t k = 0; k < f->n[2]; k++) {
            sc_slice sl;
            if (!sc_slice_setup(f, k, &sl))
                continue;
            int va = sl.v0 > v0 ? sl.v0 : v0, vb = sl.v1 < v1 - 1 ? sl.v1 : v1 - 1;
            int64_t bz = sl.z / SC_BRICK;
            for (int iv = va; iv <= vb; iv++) {
                int r = iv - v0, a = sl.u0, e = sl.u1;
                float *arow = job->acc + 4 * (size_t)iv * W;
                int *skip = term ? w->skip + r * (W + 1) : NULL;
                if (skip && next_open(skip, a) > e)
                    continue;   /* the whole row is opaque here */
                sc_span row = sc_slice_span(&sl, a, iv, e - a + 1);
                /* sample m reads voxels xi+m and xi+m+1 of rows yi, yi+1:
                 * the bricks are grown by one voxel, so brick (xi+m)/B of
                 * row brick yi/B holds all of them */
                int64_t by = sc_clamp_i64(row.yi, 0, f->n[1] - 1) / SC_BRICK;
                const uint8_t *vrow = job->visible
                    ? job->visible + (size_t)(job->nb[0] * (by + job->nb[1] * bz)) : NULL;
                int m = 0, n = row.n;
                const int64_t xlast = f->n[0] - 1, blast = xlast / SC_BRICK;
                while (m < n) {
                    int m1 = n;
                    if (vrow) {
                        /* the run of bricks with the same visibility */
                        int64_t bx = sc_clamp_i64(row.xi + m, 0, xlast) / SC_BRICK, be = bx;
                        int vis = vrow[bx];
                        while (be < blast && vrow[be + 1] == vis)
                            be++;
                        if (be < blast) {
                            int64_t e1 = (be + 1) * SC_BRICK - row.xi;  /* first m past the run */
                            m1 = e1 < n ? (int)e1 : n;
                            if (m1 <= m)
                                m1 = m + 1;
                        }
                        if (!vis) {
                            m = m1;
                            continue;
                        }
                    }
                    run(job, w, &row, a, m, m1, sl.length, arow, skip);
                    m = m1;
                }
            }
        }
    }
}

int sc_engine_threads(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                      const sc_render_options *opt, sc_image *out,
                      sc_frame_stats *stats)
{
    uint64_t t_setup = sc_now_ns();
    struct job job;
    sc_accel *a;
    sc_factor f;
    sc_volume view;
    const void *layout;
    sc_image *inter = NULL;
    int rc, nw;

    memset(&job, 0, sizeof job);
    if ((rc = sc_factorize(ctx, vol->dim, vol->spacing, &opt->view, opt->width,
                           opt->height, opt->zoom, &f)))
        return rc;
    if ((rc = sc_accel_get(ctx, p, vol, opt->threads, &a)))
        return rc;
    if ((rc = sc_accel_layout(ctx, a, vol, &f, &layout)))
        return rc;
    nw = sc_pool_size(a->pool);

    /* the frame sees the volume in the axis' layout: contiguous x */
    view = *vol;
    view.data = (void *)layout;
    for (int q = 0; q < 3; q++)
        view.dim[q] = f.n[q];
    job.f = &f;
    if ((rc = sc_engine_prepare(ctx, p, &view, &f, &job.fr, job.h)))
        return rc;
    job.fr.stride[0] = 1;
    job.fr.stride[1] = f.n[0];
    job.fr.stride[2] = f.n[0] * f.n[1];
    job.need_rgba = (job.h[SC_INTEGRATE]->cls->flags & SC_HANDLER_NEEDS_RGBA) != 0;
    job.need_grad = job.need_rgba && job.h[SC_SHADE]->cls->shade &&
                    (job.h[SC_SHADE]->cls->flags & SC_HANDLER_NEEDS_GRADIENT);
    job.timing = opt->timings;
    job.stop = 2.0f;
    if (job.h[SC_INTEGRATE]->cls->mode == SC_MODE_EA) {
        double term = sc_param_get_float(job.h[SC_INTEGRATE]->cls->params,
                                         job.h[SC_INTEGRATE]->priv, "termination", 1.0);
        if (term < 1.0)
            job.stop = (float)term;
    }
    /* empty-space skipping for this transfer function */
    {
        sc_skip_rule rule = sc_skip_rule_for(job.h[SC_INTEGRATE]);
        if (rule != SC_SKIP_NONE) {
            if ((rc = sc_accel_visibility(ctx, a, vol, &f, job.h[SC_CLASSIFY], rule, job.nb)))
                return rc;
            job.visible = a->visible;
        }
    }
    if (!opt->generic &&
        sc_kernel_setup(&job.kernel, sc_isa_best(), &job.fr, job.h, job.need_grad,
                        job.stop) < 0)
        return sc_error(ctx, SC_ENOMEM, "out of memory for the transfer-function table");

    if ((rc = sc_image_create(ctx, f.inter_w, f.inter_h, &inter)))
        return rc;
    job.acc = malloc(sizeof(float) * 4 * (size_t)f.inter_w * (size_t)f.inter_h);
    job.ws = calloc((size_t)nw, sizeof *job.ws);
    if (!job.acc || !job.ws) {
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for a %dx%d intermediate image",
                      f.inter_w, f.inter_h);
        goto done;
    }
    for (int i = 0; i < nw; i++) {
        struct scratch *s = &job.ws[i];
        s->value = malloc(sizeof(float) * (size_t)f.inter_w);
        s->t = malloc(sizeof(float) * (size_t)f.inter_w);
        s->rgba = malloc(sizeof(float) * 4 * (size_t)f.inter_w);
        s->grad = malloc(sizeof(float) * 3 * (size_t)f.inter_w);
        s->skip = malloc(sizeof(int) * BAND_ROWS * ((size_t)f.inter_w + 1));
        if (!s->value || !s->t || !s->rgba || !s->grad || !s->skip) {
            rc = sc_error(ctx, SC_ENOMEM, "out of memory for worker buffers");
            goto done;
        }
    }
    sc_acc_clear(a->pool, job.acc, (int64_t)f.inter_w * f.inter_h,
                 job.h[SC_INTEGRATE]->cls->acc_init);
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    job.nbands = (f.inter_h + BAND_ROWS - 1) / BAND_ROWS;
    atomic_init(&job.next, 0);
    sc_pool_run(a->pool, band_worker, &job);

    for (int i = 0; i < nw; i++) {
        for (int s = 0; s < SC_STAGE_COUNT; s++) {
            stats->stage_ms[s] += (double)job.ws[i].ns[s] * 1e-6 / nw;
            stats->stage_calls[s] += job.ws[i].calls[s];
        }
        stats->samples += job.ws[i].samples;
    }
    rc = sc_engine_finish(ctx, a->pool, &job.fr, job.h, job.need_rgba, job.acc,
                          inter, out, stats, opt->timings);
done:
    if (job.ws)
        for (int i = 0; i < nw; i++) {
            free(job.ws[i].value);
            free(job.ws[i].t);
            free(job.ws[i].rgba);
            free(job.ws[i].grad);
            free(job.ws[i].skip);
        }
    free(job.ws);
    free(job.acc);
    sc_kernel_release(&job.kernel);
    sc_image_destroy(&inter);
    return rc;
}
