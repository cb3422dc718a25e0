/* src/reference: the brute-force ray caster the fast engines answer to.
 *
 * The reference engine: a brute-force trilinear 3-D ray caster written from
 * shared/CONTRACT.md alone, independent of the shear-warp code.
 *
 * For every final pixel (u,v) the eye-space ray e.x = (u+0.5-W/2)/zoom,
 * e.y = (H/2-v-0.5)/zoom runs towards -z; in object space it is
 * p(s) = R^T·(e.x, e.y, 0) + s·R^T·(0,0,-1), s in object units, front to
 * back with increasing s.  It is clipped to the domain (the box of voxel
 * centres, an axis of length 1 being a slab of ±0.5 voxel) to [s0,s1],
 * which is divided into N = max(1, ceil((s1-s0)/step)) equal segments of
 * length Δ; one sample sits at the middle of each.  Samples are trilinear
 * interpolations of the data values (neighbour indices clamped at the
 * edges), or the nearest voxel's value and gradient for a categorical
 * classifier (a label map: a trilinear sample between labels 10 and 200
 * is label 105, which is not there; the shear-warp engines resample it
 * nearest too), classified and shaded through the pipeline's active handlers on
 * spans of samples of one ray, and integrated here, per the contract's
 * mode, from the integrate handler's `mode`.
 */
#include <stddef.h>
#include <shearcast/render.h>
#include <shearcast/view.h>
#include "core/alloc.h"
#include "core/region.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define RC_CHUNK 256              /* samples per handler call */
#define RC_MAX_SAMPLES 50000000.0 /* per ray: guards a silly ray_step */

typedef struct rc_volume {
    int64_t n[3];
    int64_t stride[3];
    float *val;       /* data values, i fastest */
    float *grad;      /* 3 floats per voxel (index-space central
                         differences), NULL unless needed */
} rc_volume;

/* Trilinear interpolation at index-space position q: the offset of the
 * lower corner, the steps to the upper neighbours (0 along an axis of
 * length 1, which is constant) and the weights of the upper neighbours.
 * Positions are clamped into the grid, so neighbour indices never leave
 * it. */
typedef struct rc_cell {
    int64_t base;
    int64_t step[3];
    double f[3];
} rc_cell;

static inline void rc_locate(const rc_volume *rv, const double q[3],
                             rc_cell *c)
{
    c->base = 0;
    for (int a = 0; a < 3; a++) {
        int64_t n = rv->n[a], i;
        double x = q[a];
        if (n == 1) {
            c->step[a] = 0;
            c->f[a] = 0.0;
            continue;
        }
        if (!(x > 0.0)) x = 0.0;                 /* also NaN */
        if (x > (double)(n - 1)) x = (double)(n - 1);
        i = (int64_t)x;                          /* x >= 0: floor */
        if (i > n - 2) i = n - 2;
        c->base += i * rv->stride[a];
        c->step[a] = rv->stride[a];
        c->f[a] = x - (double)i;
    }
}

/* The offset of the voxel nearest to index-space position q (clamped into
 * the grid; halves round up, as the nearest resampler's weights >= 0.5). */
static inline int64_t rc_nearest(const rc_volume *rv, const double q[3])
{
    int64_t o = 0;
    for (int a = 0; a < 3; a++) {
        double x = q[a];
        if (!(x > 0.0)) x = 0.0;                 /* also NaN */
        if (x > (double)(rv->n[a] - 1)) x = (double)(rv->n[a] - 1);
        o += (int64_t)(x + 0.5) * rv->stride[a];
    }
    return o;
}

static inline double rc_lerp(double a, double b, double f)
{
    return a + f * (b - a);
}

/* Trilinear interpolation of a field with `comps` floats per voxel,
 * component c. */
static inline double rc_interp(const float *field, int comps, int comp,
                               const rc_cell *c)
{
    const float *p = field + c->base * comps + comp;
    int64_t sx = c->step[0] * comps, sy = c->step[1] * comps,
            sz = c->step[2] * comps;
    double c00 = rc_lerp(p[0], p[sx], c->f[0]);
    double c10 = rc_lerp(p[sy], p[sy + sx], c->f[0]);
    double c01 = rc_lerp(p[sz], p[sz + sx], c->f[0]);
    double c11 = rc_lerp(p[sz + sy], p[sz + sy + sx], c->f[0]);
    return rc_lerp(rc_lerp(c00, c10, c->f[1]), rc_lerp(c01, c11, c->f[1]),
                   c->f[2]);
}

static int rc_prepare(sc_context *ctx, const sc_volume *vol, int need_grad,
                      rc_volume *rv)
{
    int64_t nx = vol->dim[0], ny = vol->dim[1], nz = vol->dim[2];
    size_t nvox = (size_t)nx * (size_t)ny * (size_t)nz;

    memset(rv, 0, sizeof *rv);
    rv->n[0] = nx;
    rv->n[1] = ny;
    rv->n[2] = nz;
    rv->stride[0] = 1;
    rv->stride[1] = nx;
    rv->stride[2] = nx * ny;
    rv->val = sc_malloc(nvox * sizeof(float));
    if (!rv->val)
        return sc_error(ctx, SC_ENOMEM,
                        "raycast: out of memory for %zu voxel values", nvox);
    for (int64_t k = 0; k < nz; k++)
        for (int64_t j = 0; j < ny; j++)
            for (int64_t i = 0; i < nx; i++)
                rv->val[i + j * nx + k * nx * ny] =
                    (float)sc_volume_value(vol, i, j, k);
    if (!need_grad)
        return SC_OK;

    rv->grad = sc_malloc(nvox * 3 * sizeof(float));
    if (!rv->grad)
        return sc_error(ctx, SC_ENOMEM,
                        "raycast: out of memory for %zu voxel gradients", nvox);
    for (int64_t k = 0; k < nz; k++)
        for (int64_t j = 0; j < ny; j++)
            for (int64_t i = 0; i < nx; i++) {
                int64_t idx[3] = {i, j, k};
                int64_t o = i + j * nx + k * nx * ny;
                for (int c = 0; c < 3; c++) {
                    int64_t n = rv->n[c], s = rv->stride[c];
                    double g;
                    if (n == 1)
                        g = 0.0;
                    else if (idx[c] == 0)
                        g = (double)rv->val[o + s] - (double)rv->val[o];
                    else if (idx[c] == n - 1)
                        g = (double)rv->val[o] - (double)rv->val[o - s];
                    else
                        g = 0.5 * ((double)rv->val[o + s] -
                                   (double)rv->val[o - s]);
                    rv->grad[3 * o + c] = (float)g;
                }
            }
    return SC_OK;
}

static void rc_release(rc_volume *rv)
{
    free(rv->val);
    free(rv->grad);
    rv->val = rv->grad = NULL;
}

/* Clips the line q(s) = q0 + s·dq (index space) to the domain box.
 * Returns 0 when it misses (or only touches it over zero length). */
static int rc_clip(const double q0[3], const double dq[3], const double lo[3],
                   const double hi[3], double *s0, double *s1)
{
    double a = -INFINITY, b = INFINITY;
    for (int c = 0; c < 3; c++) {
        if (dq[c] == 0.0) {
            if (q0[c] < lo[c] || q0[c] > hi[c])
                return 0;
            continue;
        }
        double ta = (lo[c] - q0[c]) / dq[c];
        double tb = (hi[c] - q0[c]) / dq[c];
        if (ta > tb) {
            double x = ta;
            ta = tb;
            tb = x;
        }
        if (ta > a) a = ta;
        if (tb < b) b = tb;
    }
    if (!(b > a))
        return 0;
    *s0 = a;
    *s1 = b;
    return 1;
}

/* One frame's state: the handlers and mode, the camera, the ray step and
 * the domain, the float copy of the volume and the sample buffers. */
typedef struct rc_frame {
    const sc_volume *vol;
    const sc_render_options *opt;
    const sc_region *region;  /* index space; NULL: nothing cut */
    sc_handler *cls, *sh, *integ;
    sc_mode mode;
    int need_rgba, need_grad;
    int nearest;              /* a categorical classifier: nearest samples */
    double gain, term;
    double R[9], zoom, step, lo[3], hi[3], dq[3];
    /* the voxel axes (sc_volume_axes) and their inverse: object offset
     * -> index offset; diag: voxel space, divided by the spacing */
    double axes[9], Ai[9], len[3];   /* len: the columns' lengths */
    int diag;
    int W, H;
    uint64_t nsamples;
    rc_volume rv;
    sc_frame frame;
    float *value, *tv, *rgba, *grad;
} rc_frame;

/* The voxel axes of the space the options ask for and their inverse. */
static int rc_axes(sc_context *ctx, const sc_volume *vol, sc_space space, rc_frame *rf)
{
    double *A = rf->axes, *I = rf->Ai;
    sc_volume_axes(vol, space, A);
    rf->diag = sc_axes_diagonal(A);
    for (int c = 0; c < 3; c++)
        rf->len[c] = sc_axis_length(A, c);
    if (!rf->diag && !sc_axes_invert(A, I))
        return sc_error(ctx, SC_EINVAL, "raycast: the voxel-to-patient transform is "
                        "not invertible");
    return SC_OK;
}

/* The checks and the camera: handlers, mode, spacing, view, zoom, step. */
static int rc_setup(sc_context *ctx, const sc_engine_job *job, rc_frame *rf)
{
    const sc_volume *vol = job->vol;
    const sc_render_options *opt = job->opt;
    sc_handler *integ;
    double diag = 0.0;
    int status;

    memset(rf, 0, sizeof *rf);
    rf->gain = 1.0;
    rf->term = 1.0;
    if (!vol || !job->p || !opt || !job->out)
        return sc_error(ctx, SC_EINVAL, "raycast: NULL argument");
    rf->vol = vol;
    rf->opt = opt;
    rf->region = job->region;
    rf->W = job->out->width;
    rf->H = job->out->height;
    rf->cls = sc_pipeline_active(job->p, SC_CLASSIFY);
    rf->sh = sc_pipeline_active(job->p, SC_SHADE);
    rf->integ = integ = sc_pipeline_active(job->p, SC_INTEGRATE);
    if (!rf->cls || !rf->cls->cls || !rf->cls->cls->classify)
        return sc_error(ctx, SC_EINTERNAL,
                        "raycast: no active classify handler");
    if (!integ || !integ->cls)
        return sc_error(ctx, SC_EINTERNAL,
                        "raycast: no active integrate handler");
    rf->mode = integ->cls->mode;
    switch (rf->mode) {
    case SC_MODE_XRAY:
        rf->gain = sc_param_get_float(integ->cls->params, integ->priv, "gain", 1.0);
        break;
    case SC_MODE_EA:
        rf->term = sc_param_get_float(integ->cls->params, integ->priv,
                                      "termination", 1.0);
        break;
    case SC_MODE_MIP:
    case SC_MODE_MINIP:
    case SC_MODE_AVERAGE:
        break;
    default:
        return sc_error(ctx, SC_EUNSUPPORTED,
                        "raycast: integrate handler '%s' has no contract mode "
                        "the reference ray caster implements",
                        integ->cls->name);
    }
    rf->need_rgba = rf->mode == SC_MODE_EA;
    rf->nearest = (rf->cls->cls->flags & SC_HANDLER_CATEGORICAL) != 0;
    rf->need_grad = rf->need_rgba && rf->sh && rf->sh->cls && rf->sh->cls->shade &&
                    (rf->sh->cls->flags & SC_HANDLER_NEEDS_GRADIENT);

    for (int c = 0; c < 3; c++)
        if (!(vol->spacing[c] > 0.0) || !isfinite(vol->spacing[c]))
            return sc_error(ctx, SC_EINVAL, "raycast: spacing[%d] = %g", c,
                            vol->spacing[c]);
    if (!isfinite(opt->view.az) || !isfinite(opt->view.el) ||
        !isfinite(opt->view.roll))
        return sc_error(ctx, SC_EINVAL, "raycast: non-finite view angle");
    sc_view_rotation(&opt->view, rf->R);
    if ((status = rc_axes(ctx, vol, opt->space, rf)))
        return status;
    rf->zoom = opt->zoom > 0.0 ? opt->zoom
                               : sc_fit_zoom_axes(vol->dim, rf->axes, rf->W, rf->H);
    if (!(rf->zoom > 0.0) || !isfinite(rf->zoom))
        return sc_error(ctx, SC_EINVAL, "raycast: zoom %g", rf->zoom);
    double step = opt->ray_step;
    if (!(step > 0.0)) {
        step = rf->len[0];
        if (rf->len[1] < step) step = rf->len[1];
        if (rf->len[2] < step) step = rf->len[2];
        step *= 0.25;
    }
    rf->step = step;
    if (!isfinite(step))
        return sc_error(ctx, SC_EINVAL, "raycast: ray step %g", step);
    for (int c = 0; c < 3; c++) {
        double ext;
        sc_axis_bounds(vol->dim[c], &rf->lo[c], &rf->hi[c]);
        ext = (rf->hi[c] - rf->lo[c]) * rf->len[c];
        diag += ext * ext;
        /* object direction R^T·(0,0,-1), in index units per object unit */
        rf->dq[c] = rf->diag ? -rf->R[6 + c] / rf->axes[4 * c]
                             : -(rf->Ai[3 * c] * rf->R[6] + rf->Ai[3 * c + 1] * rf->R[7] +
                                 rf->Ai[3 * c + 2] * rf->R[8]);
    }
    diag = sqrt(diag);
    if (diag / step > RC_MAX_SAMPLES)
        return sc_error(ctx, SC_EINVAL,
                        "raycast: ray step %g gives more than %.0f samples a "
                        "ray", step, RC_MAX_SAMPLES);
    return SC_OK;
}

/* The float volume (and gradients), the buffers and the handlers' frame. */
static int rc_begin(sc_context *ctx, rc_frame *rf)
{
    const sc_volume *vol = rf->vol;
    sc_frame *frame = &rf->frame;
    sc_handler *used[3];
    int status = rc_prepare(ctx, vol, rf->need_grad, &rf->rv);
    if (status != SC_OK)
        return status;
    rf->value = sc_malloc(RC_CHUNK * sizeof *rf->value);
    rf->tv = sc_malloc(RC_CHUNK * sizeof *rf->tv);
    rf->rgba = sc_malloc(RC_CHUNK * 4 * sizeof *rf->rgba);
    rf->grad = sc_malloc(RC_CHUNK * 3 * sizeof *rf->grad);
    if (!rf->value || !rf->tv || !rf->rgba || !rf->grad)
        return sc_error(ctx, SC_ENOMEM, "raycast: out of memory");

    memset(frame, 0, sizeof *frame);
    frame->vol = vol;
    frame->factor = NULL;
    for (int c = 0; c < 3; c++) {
        frame->stride[c] = rf->rv.stride[c];
        frame->n[c] = rf->rv.n[c];
    }
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            frame->grad_to_eye[3 * r + c] =
                rf->diag ? rf->R[3 * r + c] / rf->axes[4 * c]
                         : rf->R[3 * r] * rf->Ai[3 * c] + rf->R[3 * r + 1] * rf->Ai[3 * c + 1] +
                               rf->R[3 * r + 2] * rf->Ai[3 * c + 2];
    /* Δ varies a little per ray (len/N): begin_frame sees the nominal step,
     * shade calls see the ray's own Δ. */
    frame->delta = rf->step;

    used[0] = rf->cls;
    used[1] = rf->need_grad ? rf->sh : NULL;
    used[2] = rf->integ;
    for (int u = 0; u < 3; u++)
        if (used[u] && used[u]->cls->begin_frame) {
            status = used[u]->cls->begin_frame(used[u], ctx, frame);
            if (status != SC_OK)
                return status;
        }
    return SC_OK;
}

/* The ray through the centre of pixel (u, v), integrated into px. */
static void rc_ray(rc_frame *rf, int u, int v, float *px)
{
    const sc_volume *vol = rf->vol;
    const sc_mode mode = rf->mode;
    const int need_grad = rf->need_grad;
    const double *R = rf->R, zoom = rf->zoom, step = rf->step, term = rf->term;
    sc_handler *cls = rf->cls, *sh = rf->sh;
    float *value = rf->value, *tv = rf->tv, *rgba = rf->rgba, *grad = rf->grad;
    const int W = rf->W, H = rf->H;
    double ex = ((double)u + 0.5 - 0.5 * (double)W) / zoom + rf->opt->view.pan[0];
    double ey = (0.5 * (double)H - (double)v - 0.5) / zoom + rf->opt->view.pan[1];
    double q0[3], s0, s1, len, delta;
    int64_t N;
    /* accumulators */
    double sum = 0.0, vmax = -INFINITY, vmin = INFINITY;
    double C[3] = {0.0, 0.0, 0.0}, A = 0.0, last_a1 = -1.0, last_a = 0.0;
    int stop = 0;

    for (int c = 0; c < 3; c++) {
        /* p = R^T·(ex, ey, 0) */
        double pc = R[c] * ex + R[3 + c] * ey;
        q0[c] = rf->diag ? pc / rf->axes[4 * c] : 0.0;
    }
    if (!rf->diag) {
        /* q = A⁻¹·p: p's components again, from R^T·(ex, ey, 0) */
        double p[3];
        for (int c = 0; c < 3; c++)
            p[c] = R[c] * ex + R[3 + c] * ey;
        for (int c = 0; c < 3; c++)
            q0[c] = rf->Ai[3 * c] * p[0] + rf->Ai[3 * c + 1] * p[1] + rf->Ai[3 * c + 2] * p[2];
    }
    for (int c = 0; c < 3; c++)
        q0[c] += 0.5 * (double)(vol->dim[c] - 1);
    if (!rc_clip(q0, rf->dq, rf->lo, rf->hi, &s0, &s1)) {
        px[0] = px[1] = px[2] = 0.0f;
        return;
    }
    len = s1 - s0;
    N = (int64_t)ceil(len / step);
    if (N < 1) N = 1;
    delta = len / (double)N;
    rf->frame.delta = delta;
    /* the region: the samples m_lo .. m_hi − 1 whose positions
     * s0 + (m + ½)·Δ lie in the ray's interval of it (the samples stay
     * where they are without a region; those outside are not taken) */
    int64_t m_lo = 0, m_hi = N;
    if (rf->region) {
        double r0 = s0, r1 = s1;
        if (sc_region_line(rf->region, q0, rf->dq, &r0, &r1)) {
            double a = ceil((r0 - s0) / delta - 0.5 - 1e-9);
            double b = floor((r1 - s0) / delta - 0.5 + 1e-9) + 1.0;
            m_lo = a > 0 ? (int64_t)a : 0;
            m_hi = b < (double)N ? (int64_t)b : N;
            if (m_hi < m_lo)
                m_hi = m_lo;
        } else {
            m_hi = m_lo;
        }
    }

    for (int64_t m0 = m_lo; m0 < m_hi && !stop; m0 += RC_CHUNK) {
        int n = (int)((m_hi - m0) < RC_CHUNK ? (m_hi - m0) : RC_CHUNK);
        for (int m = 0; m < n; m++) {
            double s = s0 + ((double)(m0 + m) + 0.5) * delta;
            double q[3];
            rc_cell cell;
            for (int c = 0; c < 3; c++)
                q[c] = q0[c] + s * rf->dq[c];
            if (rf->nearest) {
                int64_t o = rc_nearest(&rf->rv, q);
                value[m] = rf->rv.val[o];
                if (need_grad)
                    for (int c = 0; c < 3; c++)
                        grad[3 * m + c] = rf->rv.grad[3 * o + c];
                continue;
            }
            rc_locate(&rf->rv, q, &cell);
            value[m] = (float)rc_interp(rf->rv.val, 1, 0, &cell);
            if (need_grad)
                for (int c = 0; c < 3; c++)
                    grad[3 * m + c] =
                        (float)rc_interp(rf->rv.grad, 3, c, &cell);
        }
        rf->nsamples += (uint64_t)n;
        cls->cls->classify(cls, n, value, tv, rf->need_rgba ? rgba : NULL);
        cls->calls++;
        if (need_grad) {
            sh->cls->shade(sh, &rf->frame, n, grad, rgba);
            sh->calls++;
        }
        switch (mode) {
        case SC_MODE_XRAY:
        case SC_MODE_AVERAGE:
            for (int m = 0; m < n; m++)
                sum += (double)tv[m];
            break;
        case SC_MODE_MIP:
            for (int m = 0; m < n; m++)
                if ((double)tv[m] > vmax) vmax = tv[m];
            break;
        case SC_MODE_MINIP:
            for (int m = 0; m < n; m++)
                if ((double)tv[m] < vmin) vmin = tv[m];
            break;
        case SC_MODE_EA:
            for (int m = 0; m < n; m++) {
                double a1 = rgba[4 * m + 3], a, wgt;
                if (!(a1 > 0.0))
                    continue;               /* α = 0: no change */
                if (a1 > 1.0) a1 = 1.0;
                if (a1 != last_a1) {        /* runs of equal α₁ */
                    last_a1 = a1;
                    last_a = 1.0 - pow(1.0 - a1, delta);
                }
                a = last_a;
                wgt = (1.0 - A) * a;
                for (int c = 0; c < 3; c++)
                    C[c] += wgt * (double)rgba[4 * m + c];
                A += wgt;
                if (term < 1.0 && A >= term) {
                    stop = 1;
                    break;
                }
            }
            break;
        default:
            break;
        }
    }

    switch (mode) {
    case SC_MODE_XRAY:
        px[0] = (float)(1.0 - exp(-rf->gain * sum * delta));
        break;
    case SC_MODE_AVERAGE:
        /* over the samples taken (all N without a region) */
        px[0] = m_hi > m_lo ? (float)(sum / (double)(m_hi - m_lo)) : 0.0f;
        break;
    case SC_MODE_MIP:
        px[0] = m_hi > m_lo ? (float)vmax : 0.0f;   /* none taken: empty */
        break;
    case SC_MODE_MINIP:
        px[0] = m_hi > m_lo ? (float)vmin : 0.0f;
        break;
    default:
        break;
    }
    if (mode == SC_MODE_EA) {
        px[0] = (float)C[0];
        px[1] = (float)C[1];
        px[2] = (float)C[2];
    } else {
        px[1] = px[2] = px[0];
        /* a grey mode through the transfer function's colours */
        if (cls->cls->transfer) {
            float rgba4[4];
            cls->cls->transfer(cls, 1, px, rgba4);
            px[0] = rgba4[0];
            px[1] = rgba4[1];
            px[2] = rgba4[2];
        }
    }
}

static int raycast_render(sc_context *ctx, const sc_engine_job *job)
{
    uint64_t t_start = sc_now_ns();
    rc_frame rf;
    int status = rc_setup(ctx, job, &rf);
    if (status != SC_OK)
        return status;
    status = rc_begin(ctx, &rf);
    for (int v = 0; status == SC_OK && v < rf.H; v++)
        for (int u = 0; u < rf.W; u++)
            rc_ray(&rf, u, v, job->out->px + 3 * ((size_t)v * (size_t)rf.W + (size_t)u));
    free(rf.value);
    free(rf.tv);
    free(rf.rgba);
    free(rf.grad);
    rc_release(&rf.rv);
    if (job->stats) {
        job->stats->samples = rf.nsamples;
        job->stats->frame_ms = (double)(sc_now_ns() - t_start) * 1e-6;
    }
    return status;
}

static const sc_param raycast_params[] = {
    {"ray_step", "ray step in object units (0: a quarter of the smallest spacing)",
     SC_PARAM_FLOAT, offsetof(sc_render_options, ray_step), {.d = 0.0}, 0.0,
     1e30, SC_PARAM_RUNTIME, NULL,
     "Ray step"},
    {NULL},
};

const sc_engine_class sc_engine_raycast_class = {
    .name = "raycast",
    .help = "brute-force trilinear 3-D ray caster: the slow reference",
    .id = SC_ENGINE_RAYCAST,
    .flags = SC_ENGINE_REFERENCE,
    .params = raycast_params,
    .render = raycast_render,
};
