/* Resizing a volume: trilinear (the benchmark's 256³ brain) and the 2×
 * box filter of the render server's level of detail. */
#include <math.h>
#include <string.h>
#include "core/internal.h"

int sc_volume_resize(sc_context *ctx, const sc_volume *vol,
                     const int64_t dim[3], size_t max_bytes, sc_volume **out)
{
    sc_volume *r;
    double scale[3];
    int rc = sc_volume_create(ctx, dim, vol->type, max_bytes, &r);
    if (rc)
        return rc;
    for (int a = 0; a < 3; a++) {
        scale[a] = dim[a] > 1 ? (double)(vol->dim[a] - 1) / (double)(dim[a] - 1) : 0.0;
        r->spacing[a] = dim[a] > 1 && vol->dim[a] > 1
                            ? vol->spacing[a] * scale[a]
                            : vol->spacing[a] * (double)vol->dim[a] / (double)dim[a];
    }
    r->slope = vol->slope;
    r->inter = vol->inter;
    memcpy(r->orientation, vol->orientation, sizeof r->orientation);
    memcpy(r->format, vol->format, sizeof r->format);
    /* voxel i' is at old index i'·scale (the same corners) */
    r->has_patient = vol->has_patient;
    memcpy(r->patient_from, vol->patient_from, sizeof r->patient_from);
    r->form_gap = vol->form_gap;
    for (int q = 0; q < 12; q++)
        r->to_patient[q] = vol->to_patient[q] *
                           (q % 4 < 3 ? r->spacing[q % 4] / vol->spacing[q % 4] : 1.0);
    const int64_t nx = vol->dim[0], ny = vol->dim[1], nz = vol->dim[2];
    int is_int = vol->type != SC_F32 && vol->type != SC_F64;
#define V(a, b, c) sc_stored(vol, (a) + nx * ((b) + ny * (c)))
    SC_FOR_EACH_TYPE(vol->type, T, {
        T *dst = (T *)r->data;
        for (int64_t k = 0; k < dim[2]; k++) {
            double z = k * scale[2], zf = floor(z), wz = z - zf;
            int64_t z0 = sc_clamp_i64((int64_t)zf, 0, nz - 1), z1 = sc_clamp_i64(z0 + 1, 0, nz - 1);
            for (int64_t j = 0; j < dim[1]; j++) {
                double y = j * scale[1], yf = floor(y), wy = y - yf;
                int64_t y0 = sc_clamp_i64((int64_t)yf, 0, ny - 1), y1 = sc_clamp_i64(y0 + 1, 0, ny - 1);
                for (int64_t i = 0; i < dim[0]; i++) {
                    double x = i * scale[0], xf = floor(x), wx = x - xf;
                    int64_t x0 = sc_clamp_i64((int64_t)xf, 0, nx - 1), x1 = sc_clamp_i64(x0 + 1, 0, nx - 1);
                    double c00 = V(x0, y0, z0) + wx * (V(x1, y0, z0) - V(x0, y0, z0));
                    double c10 = V(x0, y1, z0) + wx * (V(x1, y1, z0) - V(x0, y1, z0));
                    double c01 = V(x0, y0, z1) + wx * (V(x1, y0, z1) - V(x0, y0, z1));
                    double c11 = V(x0, y1, z1) + wx * (V(x1, y1, z1) - V(x0, y1, z1));
                    double c0 = c00 + wy * (c10 - c00), c1 = c01 + wy * (c11 - c01);
                    double v = c0 + wz * (c1 - c0);
                    dst[i + dim[0] * (j + dim[1] * k)] = (T)(is_int ? floor(v + 0.5) : v);
                }
            }
        }
    })
#undef V
    sc_volume_update_range(r);
    *out = r;
    return SC_OK;
}

int sc_volume_downsample(sc_context *ctx, const sc_volume *vol, size_t max_bytes,
                         sc_volume **out)
{
    sc_volume *r;
    int64_t dim[3];
    int rc;
    *out = NULL;
    if (!vol || !vol->data)
        return sc_error(ctx, SC_EINVAL, "downsample: the volume has no voxels "
                        "in memory");
    for (int a = 0; a < 3; a++)
        dim[a] = (vol->dim[a] + 1) / 2;
    if ((rc = sc_volume_create(ctx, dim, vol->type, max_bytes, &r)))
        return rc;
    for (int a = 0; a < 3; a++)   /* a 1-voxel axis keeps its slab */
        r->spacing[a] = vol->dim[a] > 1 ? 2.0 * vol->spacing[a] : vol->spacing[a];
    r->slope = vol->slope;
    r->inter = vol->inter;
    memcpy(r->orientation, vol->orientation, sizeof r->orientation);
    memcpy(r->format, vol->format, sizeof r->format);
    /* voxel k' averages old 2k' and 2k'+1: its centre is old index
     * 2k' + 0.5 (a 1-voxel axis keeps its index) */
    r->has_patient = vol->has_patient;
    memcpy(r->patient_from, vol->patient_from, sizeof r->patient_from);
    r->form_gap = vol->form_gap;
    memcpy(r->to_patient, vol->to_patient, sizeof r->to_patient);
    for (int row = 0; row < 3; row++)
        for (int a = 0; a < 3; a++)
            if (vol->dim[a] > 1) {
                r->to_patient[4 * row + 3] += 0.5 * vol->to_patient[4 * row + a];
                r->to_patient[4 * row + a] *= 2.0;
            }
    const int64_t nx = vol->dim[0], ny = vol->dim[1], nz = vol->dim[2];
    const int is_int = vol->type != SC_F32 && vol->type != SC_F64;
    SC_FOR_EACH_TYPE(vol->type, T, {
        const T *src = (const T *)vol->data;
        T *dst = (T *)r->data;
        for (int64_t k = 0; k < dim[2]; k++) {
            int64_t k0 = 2 * k, k1 = k0 + 2 < nz ? k0 + 2 : nz;
            for (int64_t j = 0; j < dim[1]; j++) {
                int64_t j0 = 2 * j, j1 = j0 + 2 < ny ? j0 + 2 : ny;
                T *drow = dst + dim[0] * (j + dim[1] * k);
                for (int64_t i = 0; i < dim[0]; i++) {
                    int64_t i0 = 2 * i, i1 = i0 + 2 < nx ? i0 + 2 : nx;
                    double sum = 0.0, m;
                    int n = 0;
                    for (int64_t z = k0; z < k1; z++)
                        for (int64_t y = j0; y < j1; y++)
                            for (int64_t x = i0; x < i1; x++) {
                                double v = (double)src[x + nx * (y + ny * z)];
                                if (isfinite(v)) {   /* floats: NaN, inf */
                                    sum += v;
                                    n++;
                                }
                            }
                    m = n ? sum / n : NAN;
                    /* integer means round half up; they stay in T's range */
                    drow[i] = is_int ? (T)(isfinite(m) ? floor(m + 0.5) : 0) : (T)m;
                }
            }
        }
    })
    /* the source's range, not the means' (which is narrower): an auto
     * window and the transfer function's data range stay the same, so the
     * coarse picture has the same brightness and colours */
    r->vmin = vol->vmin;
    r->vmax = vol->vmax;
    *out = r;
    return SC_OK;
}
