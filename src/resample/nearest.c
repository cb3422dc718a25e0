/* resample/nearest: the nearest voxel of the slice, the paper's "lookup"
 * (posfast). */
#include "resample/resample_common.h"

/* The nearest voxel: the one at or below the position, or the next when
 * the weight is one half or more. */
static void nearest_resample(const sc_handler *h, const sc_frame *f,
                             const sc_span *s, float *value)
{
    const sc_volume *vol = f->vol;
    int64_t nx = f->n[0], ny = f->n[1];
    int64_t y = sc_clamp_i64(s->yi + (s->wy >= 0.5f), 0, ny - 1);
    int64_t row = y * f->stride[1] + s->z * f->stride[2];
    int64_t sx = f->stride[0], xi = s->xi + (s->wx >= 0.5f);
    float slope = (float)vol->slope, inter = (float)vol->inter;
    SC_FOR_EACH_TYPE(vol->type, T, {
        const T *d = (const T *)vol->data;
        for (int m = 0; m < s->n; m++) {
            int64_t x = sc_clamp_i64(xi + m, 0, nx - 1);
            value[m] = (float)d[row + x * sx] * slope + inter;
        }
    })
}

static void nearest_gradient(const sc_handler *h, const sc_frame *f,
                             const sc_span *s, float *grad)
{
    int64_t nx = f->n[0], ny = f->n[1];
    int64_t y = sc_clamp_i64(s->yi + (s->wy >= 0.5f), 0, ny - 1);
    int64_t xi = s->xi + (s->wx >= 0.5f);
    for (int m = 0; m < s->n; m++) {
        int64_t x = sc_clamp_i64(xi + m, 0, nx - 1);
        for (int q = 0; q < 3; q++)
            grad[3 * m + q] = (float)sc_voxel_diff(f, x, y, s->z, q);
    }
}

const sc_handler_class sc_resample_nearest = {
    .name = "nearest",
    .stage = SC_RESAMPLE,
    .help = "the nearest voxel of the slice (the paper's lookup): fastest, "
            "blockier",
    .resample = nearest_resample,
    .gradient = nearest_gradient,
    .fused = SC_FUSED_NEAREST,
};
