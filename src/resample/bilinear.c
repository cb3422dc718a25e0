/* src/resample: the resamplers (bilinear, nearest): voxel rows to values.
 *
 * resample/bilinear: bilinear interpolation within the slice.  The weights
 * are the same for the whole slice (the fractional part of the shear
 * offset), the paper's "posbin". */
#include "resample/resample_common.h"

static void bilinear_resample(const sc_handler *h, const sc_frame *f,
                              const sc_span *s, float *value)
{
    const sc_volume *vol = f->vol;
    int64_t nx = f->n[0], ny = f->n[1];
    int64_t y0 = sc_clamp_i64(s->yi, 0, ny - 1);
    int64_t y1 = sc_clamp_i64(s->yi + 1, 0, ny - 1);
    int64_t r0 = y0 * f->stride[1] + s->z * f->stride[2];
    int64_t r1 = y1 * f->stride[1] + s->z * f->stride[2];
    int64_t sx = f->stride[0], xi = s->xi;
    float slope = (float)vol->slope, inter = (float)vol->inter;
    float wx = s->wx, wy = s->wy;
    SC_FOR_EACH_TYPE(vol->type, T, {
        const T *d = (const T *)vol->data;
        for (int m = 0; m < s->n; m++) {
            int64_t x0 = sc_clamp_i64(xi + m, 0, nx - 1);
            int64_t x1 = sc_clamp_i64(xi + m + 1, 0, nx - 1);
            float a = (float)d[r0 + x0 * sx], b = (float)d[r0 + x1 * sx];
            float c = (float)d[r1 + x0 * sx], e = (float)d[r1 + x1 * sx];
            float top = a + wx * (b - a), bot = c + wx * (e - c);
            value[m] = (top + wy * (bot - top)) * slope + inter;
        }
    })
}

static void bilinear_gradient(const sc_handler *h, const sc_frame *f,
                              const sc_span *s, float *grad)
{
    int64_t nx = f->n[0], ny = f->n[1];
    int64_t y0 = sc_clamp_i64(s->yi, 0, ny - 1);
    int64_t y1 = sc_clamp_i64(s->yi + 1, 0, ny - 1);
    double wx = s->wx, wy = s->wy;
    for (int m = 0; m < s->n; m++) {
        int64_t x0 = sc_clamp_i64(s->xi + m, 0, nx - 1);
        int64_t x1 = sc_clamp_i64(s->xi + m + 1, 0, nx - 1);
        for (int q = 0; q < 3; q++) {
            double a = sc_voxel_diff(f, x0, y0, s->z, q);
            double b = sc_voxel_diff(f, x1, y0, s->z, q);
            double c = sc_voxel_diff(f, x0, y1, s->z, q);
            double e = sc_voxel_diff(f, x1, y1, s->z, q);
            double top = a + wx * (b - a), bot = c + wx * (e - c);
            grad[3 * m + q] = (float)(top + wy * (bot - top));
        }
    }
}

const sc_handler_class sc_resample_bilinear = {
    .name = "bilinear",
    .stage = SC_RESAMPLE,
    .help = "bilinear interpolation of the four nearest voxels in the slice",
    .resample = bilinear_resample,
    .gradient = bilinear_gradient,
};
