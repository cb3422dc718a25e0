/* Per-pipeline state of the fast engines: thread pool, per-axis volume
 * layouts, brick min/max and their per-frame visibility. */
#include "engine/accel.h"
#include "core/alloc.h"

#include <stdlib.h>
#include <string.h>

#define TF_SAMPLES 4096   /* samples of the transfer function over the data range */

void sc_bricks_free(sc_bricks *b)
{
    free(b->vmin);
    free(b->vmax);
    memset(b, 0, sizeof *b);
}

static void layouts_free(sc_accel *a)
{
    for (int i = 0; i < 2; i++) {
        free(a->layout[i]);
        a->layout[i] = NULL;
    }
    a->layout[2] = NULL;
    for (int i = 0; i < 3; i++)
        sc_gradients_free(&a->grad[i]);
}

void sc_accel_release(sc_accel *a)
{
    layouts_free(a);
    sc_bricks_free(&a->bricks);
    a->have_bricks = 0;
    sc_pre_table_free(&a->pre);
    free(a->visible);
    a->visible = NULL;
    a->visible_cap = 0;
}

static void accel_free(void *p)
{
    sc_accel *a = p;
    if (!a)
        return;
    sc_pool_destroy(&a->pool);
    sc_accel_release(a);
    free(a);
}

/* ---- brick min/max, in parallel over brick slabs ---- */

struct brick_job {
    const sc_volume *vol;
    sc_bricks *b;
};

static void brick_worker(void *arg, int w, int n)
{
    struct brick_job *job = arg;
    const sc_volume *vol = job->vol;
    sc_bricks *b = job->b;
    const int64_t nx = vol->dim[0], ny = vol->dim[1], nz = vol->dim[2];
    for (int64_t bz = w; bz < b->nb[2]; bz += n) {
        int64_t z0 = sc_clamp_i64(bz * SC_BRICK - 1, 0, nz - 1);
        int64_t z1 = sc_clamp_i64((bz + 1) * SC_BRICK + 1, 0, nz - 1);
        for (int64_t by = 0; by < b->nb[1]; by++) {
            int64_t y0 = sc_clamp_i64(by * SC_BRICK - 1, 0, ny - 1);
            int64_t y1 = sc_clamp_i64((by + 1) * SC_BRICK + 1, 0, ny - 1);
            for (int64_t bx = 0; bx < b->nb[0]; bx++) {
                int64_t x0 = sc_clamp_i64(bx * SC_BRICK - 1, 0, nx - 1);
                int64_t x1 = sc_clamp_i64((bx + 1) * SC_BRICK + 1, 0, nx - 1);
                float lo = INFINITY, hi = -INFINITY;
                SC_FOR_EACH_TYPE(vol->type, T, {
                    const T *d = (const T *)vol->data;
                    for (int64_t z = z0; z <= z1; z++)
                        for (int64_t y = y0; y <= y1; y++) {
                            const T *row = d + nx * (y + ny * z);
                            for (int64_t x = x0; x <= x1; x++) {
                                float v = (float)row[x];
                                if (v < lo) lo = v;
                                if (v > hi) hi = v;
                            }
                        }
                })
                size_t i = (size_t)(bx + b->nb[0] * (by + b->nb[1] * bz));
                if (lo > hi)          /* only NaN voxels: never skip */
                    lo = -INFINITY, hi = INFINITY;
                b->vmin[i] = lo;
                b->vmax[i] = hi;
            }
        }
    }
}

int sc_bricks_build(sc_context *ctx, sc_pool *pool, const sc_volume *vol, sc_bricks *b)
{
    size_t count = 1;
    sc_bricks_free(b);
    for (int i = 0; i < 3; i++) {
        b->nb[i] = (vol->dim[i] + SC_BRICK - 1) / SC_BRICK;
        count *= (size_t)b->nb[i];
    }
    b->vmin = sc_malloc(count * sizeof(float));
    b->vmax = sc_malloc(count * sizeof(float));
    if (!b->vmin || !b->vmax) {
        sc_bricks_free(b);
        return sc_error(ctx, SC_ENOMEM, "out of memory for %zu bricks", count);
    }
    struct brick_job job = {vol, b};
    sc_pool_run(pool, brick_worker, &job);
    return SC_OK;
}

int sc_accel_get(sc_context *ctx, sc_pipeline *p, const sc_volume *vol,
                 int nthreads, sc_accel **out)
{
    void **slot = sc_pipeline_cache(p, accel_free);
    sc_accel *a = *slot;
    int rc;
    if (nthreads <= 0)
        nthreads = sc_cpu_count();
    if (!a) {
        a = sc_calloc(1, sizeof *a);
        if (!a)
            return sc_error(ctx, SC_ENOMEM, "out of memory for engine state");
        *slot = a;
    }
    if (!a->pool || sc_pool_size(a->pool) != nthreads) {
        sc_pool_destroy(&a->pool);
        if ((rc = sc_pool_create(ctx, nthreads, &a->pool)))
            return rc;
    }
    if (a->data != vol->data || a->serial != vol->serial || a->type != vol->type ||
        memcmp(a->dim, vol->dim, sizeof a->dim) != 0) {
        layouts_free(a);
        sc_bricks_free(&a->bricks);
        a->have_bricks = 0;
        a->data = vol->data;
        a->serial = vol->serial;
        a->type = vol->type;
        memcpy(a->dim, vol->dim, sizeof a->dim);
    }
    if (!a->have_bricks) {
        if ((rc = sc_bricks_build(ctx, a->pool, vol, &a->bricks)))
            return rc;
        a->have_bricks = 1;
    }
    *out = a;
    return SC_OK;
}

/* ---- per-axis layouts ---- */

struct layout_job {
    const sc_volume *vol;
    const sc_factor *f;
    void *dst;
};

static void layout_worker(void *arg, int w, int n)
{
    struct layout_job *job = arg;
    const sc_volume *vol = job->vol;
    const sc_factor *f = job->f;
    int64_t so[3] = {1, vol->dim[0], vol->dim[0] * vol->dim[1]};
    int64_t st[3] = {so[f->perm[0]], so[f->perm[1]], so[f->perm[2]]};
    int64_t n0 = f->n[0], n1 = f->n[1];
    SC_FOR_EACH_TYPE(vol->type, T, {
        const T *src = (const T *)vol->data;
        T *dst = (T *)job->dst;
        for (int64_t z = w; z < f->n[2]; z += n)
            for (int64_t y = 0; y < n1; y++) {
                const T *s = src + y * st[1] + z * st[2];
                T *d = dst + n0 * (y + n1 * z);
                for (int64_t x = 0; x < n0; x++)
                    d[x] = s[x * st[0]];
            }
    })
}

int sc_accel_layout(sc_context *ctx, sc_accel *a, const sc_volume *vol,
                    const sc_factor *f, const void **out)
{
    if (f->axis == 2) {
        *out = vol->data;
        return SC_OK;
    }
    if (!a->layout[f->axis]) {
        void *dst = sc_malloc(sc_volume_bytes(vol));
        if (!dst)
            return sc_error(ctx, SC_ENOMEM,
                            "out of memory for the volume transposed for "
                            "principal axis %d (%.1f MiB)", f->axis,
                            (double)sc_volume_bytes(vol) / 1048576.0);
        struct layout_job job = {vol, f, dst};
        sc_pool_run(a->pool, layout_worker, &job);
        a->layout[f->axis] = dst;
    }
    *out = a->layout[f->axis];
    return SC_OK;
}

/* ---- visibility ---- */

sc_skip_rule sc_skip_rule_for(const sc_handler *integrate)
{
    switch (integrate->cls->mode) {
    case SC_MODE_MIP:
    case SC_MODE_XRAY: return SC_SKIP_ZERO_T;
    case SC_MODE_EA: return SC_SKIP_ZERO_ALPHA;
    default: return SC_SKIP_NONE;
    }
}

int sc_accel_visibility(sc_context *ctx, sc_accel *a, const sc_volume *vol,
                        const int perm[3], sc_handler *cls, sc_skip_rule rule,
                        int grow, int64_t nb_out[3])
{
    const sc_bricks *b = &a->bricks;
    size_t count = (size_t)b->nb[0] * (size_t)b->nb[1] * (size_t)b->nb[2];
    float slope = (float)vol->slope, inter = (float)vol->inter;
    float *amax = NULL;     /* sparse table of max opacity, levels × K */
    int levels = 0;
    double v0 = vol->vmin, range = vol->vmax - vol->vmin;

    for (int q = 0; q < 3; q++)
        nb_out[q] = b->nb[perm[q]];
    if (a->visible_cap < count) {
        uint8_t *nv = sc_realloc(a->visible, count);
        if (!nv)
            return sc_error(ctx, SC_ENOMEM, "out of memory for brick flags");
        a->visible = nv;
        a->visible_cap = count;
    }
    if (rule == SC_SKIP_NONE) {
        memset(a->visible, 1, count);
        return SC_OK;
    }
    if (rule == SC_SKIP_ZERO_ALPHA) {
        /* The classifier's opacity sampled over the data range, and a
         * sparse table for the maximum over any range of samples. */
        float *val = sc_malloc(sizeof(float) * TF_SAMPLES * 6);
        while ((1 << levels) < TF_SAMPLES)
            levels++;
        amax = sc_malloc(sizeof(float) * TF_SAMPLES * (size_t)(levels + 1));
        if (!val || !amax) {
            free(val);
            free(amax);
            return sc_error(ctx, SC_ENOMEM, "out of memory for the opacity table");
        }
        float *t = val + TF_SAMPLES, *rgba = val + 2 * TF_SAMPLES;
        for (int k = 0; k < TF_SAMPLES; k++)
            val[k] = (float)(v0 + range * k / (TF_SAMPLES - 1));
        cls->cls->classify(cls, TF_SAMPLES, val, t, rgba);
        for (int k = 0; k < TF_SAMPLES; k++)
            amax[k] = rgba[4 * k + 3];
        for (int l = 1; l <= levels; l++)
            for (int k = 0; k < TF_SAMPLES; k++) {
                const float *prev = amax + (size_t)(l - 1) * TF_SAMPLES;
                int k2 = k + (1 << (l - 1));
                float m = prev[k];
                if (k2 < TF_SAMPLES && prev[k2] > m)
                    m = prev[k2];
                amax[(size_t)l * TF_SAMPLES + k] = m;
            }
        free(val);
    }
    for (int64_t bz = 0; bz < nb_out[2]; bz++)
        for (int64_t by = 0; by < nb_out[1]; by++)
            for (int64_t bx = 0; bx < nb_out[0]; bx++) {
                int64_t q[3] = {bx, by, bz}, o[3];
                for (int c = 0; c < 3; c++)
                    o[perm[c]] = q[c];
                size_t i = (size_t)(o[0] + b->nb[0] * (o[1] + b->nb[1] * o[2]));
                size_t out = (size_t)(bx + nb_out[0] * (by + nb_out[1] * bz));
                /* the data values a sample can take, computed as the
                 * resamplers do (monotonic in float) */
                float smin = b->vmin[i], smax = b->vmax[i];
                if (grow)
                    for (int64_t z = o[2] - 1; z <= o[2] + 1; z++)
                        for (int64_t y = o[1] - 1; y <= o[1] + 1; y++)
                            for (int64_t x = o[0] - 1; x <= o[0] + 1; x++) {
                                if (x < 0 || y < 0 || z < 0 || x >= b->nb[0] ||
                                    y >= b->nb[1] || z >= b->nb[2])
                                    continue;
                                size_t k = (size_t)(x + b->nb[0] * (y + b->nb[1] * z));
                                if (b->vmin[k] < smin) smin = b->vmin[k];
                                if (b->vmax[k] > smax) smax = b->vmax[k];
                            }
                float e0 = smin * slope + inter, e1 = smax * slope + inter;
                float lo = e0 < e1 ? e0 : e1, hi = e0 < e1 ? e1 : e0;
                int vis = 1;
                if (!isfinite(lo) || !isfinite(hi)) {
                    vis = 1;
                } else if (rule == SC_SKIP_ZERO_T) {
                    /* the window is monotonic: its largest t is at an end */
                    float v[2] = {lo, hi}, t[2];
                    cls->cls->classify(cls, 2, v, t, NULL);
                    vis = t[0] > 0.0f || t[1] > 0.0f;
                } else {
                    /* bins covering [lo, hi], grown by one on each side */
                    double s = range > 0 ? (TF_SAMPLES - 1) / range : 0.0;
                    int64_t k0 = (int64_t)floor((lo - v0) * s) - 1;
                    int64_t k1 = (int64_t)ceil((hi - v0) * s) + 1;
                    if (k0 < 0) k0 = 0;
                    if (k1 > TF_SAMPLES - 1) k1 = TF_SAMPLES - 1;
                    if (k1 < k0) k1 = k0;
                    int l = 0;
                    while ((2 << l) <= k1 - k0 + 1)
                        l++;
                    const float *row = amax + (size_t)l * TF_SAMPLES;
                    float m = row[k0];
                    if (row[k1 - (1 << l) + 1] > m)
                        m = row[k1 - (1 << l) + 1];
                    vis = m > 0.0f;
                }
                a->visible[out] = (uint8_t)vis;
            }
    free(amax);
    return SC_OK;
}
