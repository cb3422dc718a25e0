/* Encoded per-voxel gradients (src/engine/gradient.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "engine/gradient.h"
#include "resample/resample_common.h"
#include "core/alloc.h"

struct grad_job {
    const sc_volume *vol;
    int64_t n[3];
    double unit;            /* 32767 / scale */
    int16_t *out[3];
};

static int16_t encode(double g, double unit)
{
    double q = g * unit;
    if (!(q == q))
        return 0;           /* NaN voxels: no gradient */
    q = q < -32767.0 ? -32767.0 : q > 32767.0 ? 32767.0 : q;
    return (int16_t)lrint(q);
}

static void grad_worker(void *arg, int w, int nw)
{
    struct grad_job *j = arg;
    const int64_t nx = j->n[0], ny = j->n[1], nz = j->n[2];
    /* the layout as a frame: the resamplers' central differences */
    sc_frame fr;
    memset(&fr, 0, sizeof fr);
    fr.vol = j->vol;
    for (int q = 0; q < 3; q++)
        fr.n[q] = j->n[q];
    fr.stride[0] = 1;
    fr.stride[1] = nx;
    fr.stride[2] = nx * ny;
    for (int64_t z = w; z < nz; z += nw)
        for (int64_t y = 0; y < ny; y++)
            for (int64_t x = 0; x < nx; x++) {
                const int64_t i = x + nx * (y + ny * z);
                for (int q = 0; q < 3; q++)
                    j->out[q][i] = encode(sc_voxel_diff(&fr, x, y, z, q), j->unit);
            }
}

int sc_gradients_get(sc_context *ctx, sc_gradients *g, sc_pool *pool,
                     const sc_volume *vol, const int64_t n[3])
{
    if (g->plane[0] && g->data == vol->data && g->serial == vol->serial &&
        g->type == vol->type && g->slope == vol->slope && !memcmp(g->n, n, sizeof g->n))
        return SC_OK;
    sc_gradients_free(g);
    size_t count = (size_t)n[0] * (size_t)n[1] * (size_t)n[2];
    int16_t *planes = sc_malloc(count * 3 * sizeof(int16_t));
    if (!planes)
        return sc_error(ctx, SC_ENOMEM, "out of memory for the gradients "
                        "(%.1f MiB, 6 bytes per voxel)", (double)count * 6.0 / 1048576.0);
    for (int q = 0; q < 3; q++)
        g->plane[q] = planes + count * (size_t)q;
    double scale = vol->vmax - vol->vmin;
    if (!(scale > 0.0) || !isfinite(scale))
        scale = 1.0;
    struct grad_job job = {vol, {n[0], n[1], n[2]}, SC_GRAD_UNIT / scale,
                           {g->plane[0], g->plane[1], g->plane[2]}};
    sc_pool_run(pool, grad_worker, &job);
    g->data = vol->data;
    g->serial = vol->serial;
    g->type = vol->type;
    g->slope = vol->slope;
    memcpy(g->n, n, sizeof g->n);
    g->scale = scale;
    return SC_OK;
}

void sc_gradients_free(sc_gradients *g)
{
    free(g->plane[0]);
    memset(g, 0, sizeof *g);
}
