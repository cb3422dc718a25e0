/* The serial shear-warp engine: the paper's algorithm on one thread, the
 * plain and obviously correct version every faster engine is compared to.
 *
 * Slices go front to back; slice z lands in the intermediate image at
 * offset o(z) = shear·z + trans, so intermediate row v samples voxel row
 * y = v − o_y(z) at the positions x = u − o_x(z), with the same fractional
 * weights for the whole slice.  Each row of a slice is one span through
 * resample → classify → shade → integrate; then the integrator turns its
 * accumulators into colours and the warp maps the intermediate image to the
 * final one. */
#include <stdlib.h>
#include <string.h>
#include "engine/engine.h"
#include "core/alloc.h"

#define TIMED(stage, call)                                                    \
    do {                                                                      \
        if (timing) {                                                         \
            uint64_t t_ = sc_now_ns();                                        \
            call;                                                             \
            ns[stage] += sc_now_ns() - t_;                                    \
            calls[stage]++;                                                   \
        } else {                                                              \
            call;                                                             \
        }                                                                     \
    } while (0)

static int serial_render(sc_context *ctx, const sc_engine_job *job)
{
    const sc_volume *vol = job->vol;
    const sc_render_options *opt = job->opt;
    const sc_factor f = *job->f;
    sc_image *out = job->out;
    sc_frame_stats *stats = job->stats;
    uint64_t t_setup = sc_now_ns(), ns[SC_STAGE_COUNT] = {0};
    uint64_t calls[SC_STAGE_COUNT] = {0}, samples = 0;
    sc_handler *h[SC_STAGE_COUNT];
    sc_frame fr;
    sc_image *inter = NULL;
    float *acc = NULL, *value = NULL, *t = NULL, *rgba = NULL, *grad = NULL;
    int rc, timing = opt->timings, need_rgba, need_grad;
    int64_t npix;

    if ((rc = sc_engine_prepare(ctx, job->p, vol, &f, &fr, h)))
        return rc;
    need_rgba = (h[SC_INTEGRATE]->cls->flags & SC_HANDLER_NEEDS_RGBA) != 0;
    need_grad = need_rgba && h[SC_SHADE]->cls->shade &&
                (h[SC_SHADE]->cls->flags & SC_HANDLER_NEEDS_GRADIENT);

    npix = (int64_t)f.inter_w * f.inter_h;
    rc = sc_image_create(ctx, f.inter_w, f.inter_h, &inter);
    if (rc)
        return rc;
    acc = sc_malloc(sizeof(float) * 4 * (size_t)npix);
    value = sc_malloc(sizeof(float) * (size_t)f.inter_w);
    t = sc_malloc(sizeof(float) * (size_t)f.inter_w);
    rgba = sc_malloc(sizeof(float) * 4 * (size_t)f.inter_w);
    grad = sc_malloc(sizeof(float) * 3 * (size_t)f.inter_w);
    if (!acc || !value || !t || !rgba || !grad) {
        rc = sc_error(ctx, SC_ENOMEM,
                      "out of memory for a %dx%d intermediate image",
                      f.inter_w, f.inter_h);
        goto done;
    }
    sc_acc_clear(NULL, acc, npix, h[SC_INTEGRATE]->cls->acc_init);
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    for (int64_t k = 0; k < f.n[2]; k++) {
        sc_slice sl;
        if (!sc_slice_setup(&f, k, &sl))
            continue;
        for (int iv = sl.v0; iv <= sl.v1; iv++) {
            int u0 = sl.u0, u1 = sl.u1;
            if (job->pregion && !sc_region_row(job->pregion, &sl, iv, &u0, &u1))
                continue;
            sc_span sp = sc_slice_span(&sl, u0, iv, u1 - u0 + 1);
            float *arow = acc + 4 * ((size_t)iv * f.inter_w + u0);
            TIMED(SC_RESAMPLE,
                  h[SC_RESAMPLE]->cls->resample(h[SC_RESAMPLE], &fr, &sp, value));
            if (need_grad)
                TIMED(SC_RESAMPLE,
                      h[SC_RESAMPLE]->cls->gradient(h[SC_RESAMPLE], &fr, &sp, grad));
            TIMED(SC_CLASSIFY,
                  h[SC_CLASSIFY]->cls->classify(h[SC_CLASSIFY], sp.n, value, t,
                                                need_rgba ? rgba : NULL));
            if (need_rgba && h[SC_SHADE]->cls->shade)
                TIMED(SC_SHADE, h[SC_SHADE]->cls->shade(h[SC_SHADE], &fr, sp.n,
                                                        grad, rgba));
            TIMED(SC_INTEGRATE,
                  h[SC_INTEGRATE]->cls->integrate(h[SC_INTEGRATE], sp.n, t,
                                                  rgba, sl.length, arow));
            samples += (uint64_t)sp.n;
        }
    }
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        stats->stage_ms[s] = (double)ns[s] * 1e-6;
        stats->stage_calls[s] = calls[s];
    }
    stats->samples = samples;
    rc = sc_engine_finish(ctx, NULL, &fr, h, need_rgba, acc, inter, out, stats,
                          timing);
done:
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        h[s]->calls += stats->stage_calls[s];
        h[s]->ns += (uint64_t)(stats->stage_ms[s] * 1e6);
    }
    free(acc);
    free(value);
    free(t);
    free(rgba);
    free(grad);
    sc_image_destroy(&inter);
    return rc;
}

const sc_engine_class sc_engine_serial_class = {
    .name = "serial",
    .help = "plain shear-warp on one thread: the reference the fast engines equal",
    .id = SC_ENGINE_SERIAL,
    .flags = SC_ENGINE_SHEAR_WARP | SC_ENGINE_REFERENCE,
    .render = serial_render,
};
