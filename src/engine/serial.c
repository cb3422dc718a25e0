/* The serial shear-warp engine: the paper's algorithm on one thread, the
 * plain and obviously correct version every faster engine is compared to.
 *
 * Slices go front to back; slice z lands in the intermediate image at
 * offset o(z) = shear·z + trans, so intermediate row v samples voxel row
 * y = v − o_y(z) at the fractional positions x = u − o_x(z).  Each row of a
 * slice is one span through resample → classify → shade → integrate; then
 * the integrator turns its accumulators into colours and the warp maps the
 * intermediate image to the final one. */
#include <stdlib.h>
#include <string.h>
#include "core/internal.h"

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
        if (s == 0.0 || fabs(s) < 1e-15) {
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

/* First and last integer coordinate whose sample lo <= c − o <= hi. */
static void span_range(double lo, double hi, double o, int limit, int *c0,
                       int *c1)
{
    double a = ceil(lo + o - EPS), b = floor(hi + o + EPS);
    if (a < 0) a = 0;
    if (b > limit - 1) b = limit - 1;
    *c0 = (int)a;
    *c1 = (int)b;
}

#define TIMED(stage, call)                                                    \
    do {                                                                      \
        if (timing) {                                                         \
            uint64_t t_ = sc_now_ns();                                        \
            call;                                                             \
            uint64_t d_ = sc_now_ns() - t_;                                   \
            ns[stage] += d_;                                                  \
            calls[stage]++;                                                   \
        } else {                                                              \
            call;                                                             \
        }                                                                     \
    } while (0)

int sc_engine_serial(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                     const sc_render_options *opt, sc_image *out,
                     sc_frame_stats *stats)
{
    uint64_t t_setup = sc_now_ns(), ns[SC_STAGE_COUNT] = {0};
    uint64_t calls[SC_STAGE_COUNT] = {0}, samples = 0;
    sc_handler *h[SC_STAGE_COUNT];
    sc_factor f;
    sc_frame fr;
    sc_image *inter = NULL;
    float *acc = NULL, *value = NULL, *t = NULL, *rgba = NULL, *grad = NULL;
    int rc, timing = opt->timings, need_rgba, need_grad;
    int64_t stride_obj[3], npix;

    rc = sc_factorize(ctx, vol->dim, vol->spacing, &opt->view, opt->width,
                      opt->height, opt->zoom, &f);
    if (rc)
        return rc;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        h[s] = sc_pipeline_active(p, (sc_stage)s);
    if (!h[SC_RESAMPLE]->cls->resample || !h[SC_CLASSIFY]->cls->classify ||
        !h[SC_INTEGRATE]->cls->integrate || !h[SC_WARP]->cls->warp)
        return sc_error(ctx, SC_EINTERNAL, "a handler lacks its invoke callback");
    need_rgba = (h[SC_INTEGRATE]->cls->flags & SC_HANDLER_NEEDS_RGBA) != 0;
    need_grad = need_rgba && h[SC_SHADE]->cls->shade &&
                (h[SC_SHADE]->cls->flags & SC_HANDLER_NEEDS_GRADIENT);

    memset(&fr, 0, sizeof fr);
    fr.vol = vol;
    fr.factor = &f;
    stride_obj[0] = 1;
    stride_obj[1] = vol->dim[0];
    stride_obj[2] = vol->dim[0] * vol->dim[1];
    for (int q = 0; q < 3; q++) {
        fr.stride[q] = stride_obj[f.perm[q]];
        fr.n[q] = f.n[q];
    }
    memcpy(fr.grad_to_eye, f.grad_to_eye, sizeof fr.grad_to_eye);
    fr.delta = f.delta;

    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (h[s]->cls->begin_frame &&
            (rc = h[s]->cls->begin_frame(h[s], ctx, &fr)))
            return sc_error_prefix(ctx, h[s]->cls->name);

    npix = (int64_t)f.inter_w * f.inter_h;
    rc = sc_image_create(ctx, f.inter_w, f.inter_h, &inter);
    if (rc)
        return rc;
    acc = malloc(sizeof(float) * 4 * (size_t)npix);
    value = malloc(sizeof(float) * (size_t)f.inter_w);
    t = malloc(sizeof(float) * (size_t)f.inter_w);
    rgba = malloc(sizeof(float) * 4 * (size_t)f.inter_w);
    grad = malloc(sizeof(float) * 3 * (size_t)f.inter_w);
    if (!acc || !value || !t || !rgba || !grad) {
        rc = sc_error(ctx, SC_ENOMEM,
                      "out of memory for a %dx%d intermediate image",
                      f.inter_w, f.inter_h);
        goto done;
    }
    for (int64_t i = 0; i < npix; i++)
        memcpy(acc + 4 * i, h[SC_INTEGRATE]->cls->acc_init, 4 * sizeof(float));
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    for (int64_t k = 0; k < f.n[2]; k++) {
        int64_t z = f.z_first + k * f.z_step;
        double ox = sc_factor_offset_x(&f, z), oy = sc_factor_offset_y(&f, z);
        /* End slices stand for half a step: the domain ends at the voxel
         * centres.  A single slice is a slab of one voxel. */
        float length = (float)(f.n[2] == 1 ? f.delta
                               : (k == 0 || k == f.n[2] - 1) ? 0.5 * f.delta
                                                             : f.delta);
        int u0, u1, v0, v1;
        span_range(f.lo[0], f.hi[0], ox, f.inter_w, &u0, &u1);
        span_range(f.lo[1], f.hi[1], oy, f.inter_h, &v0, &v1);
        if (u0 > u1)
            continue;
        for (int iv = v0; iv <= v1; iv++) {
            sc_span sp = {u1 - u0 + 1, z, (double)u0 - ox, (double)iv - oy};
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
                                                  rgba, length, arow));
            samples += (uint64_t)sp.n;
        }
    }

    TIMED(SC_INTEGRATE,
          h[SC_INTEGRATE]->cls->finish(h[SC_INTEGRATE], npix, acc, inter->px));
    TIMED(SC_WARP, h[SC_WARP]->cls->warp(h[SC_WARP], &fr, inter, out));
    /* A grey mode through a colour map: colour the final grey values (after
     * the warp, so an edge pixel is the map's colour of its grey value). */
    if (!need_rgba && h[SC_CLASSIFY]->cls->colorize)
        TIMED(SC_CLASSIFY,
              h[SC_CLASSIFY]->cls->colorize(h[SC_CLASSIFY],
                                            (int64_t)out->width * out->height,
                                            out->px));

    /* Clip to the projected box: the warp's bilinear footprint spills
     * about a pixel past it, and the contract's domain ends there. */
    for (int py = 0; py < out->height; py++)
        for (int px = 0; px < out->width; px++) {
            double u = f.warp[0] + f.warp[1] * px + f.warp[2] * py;
            double v = f.warp[3] + f.warp[4] * px + f.warp[5] * py;
            if (!sc_factor_ray_hits(&f, u, v)) {
                float *o = out->px + 3 * ((size_t)py * out->width + px);
                o[0] = o[1] = o[2] = 0.0f;
            }
        }

    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        stats->stage_ms[s] = (double)ns[s] * 1e-6;
        stats->stage_calls[s] = calls[s];
        h[s]->calls += calls[s];
        h[s]->ns += ns[s];
    }
    stats->samples = samples;
    rc = SC_OK;
done:
    free(acc);
    free(value);
    free(t);
    free(rgba);
    free(grad);
    sc_image_destroy(&inter);
    return rc;
}
