/* Shared pieces of the resampling handlers: per-voxel central differences. */
#ifndef SC_RESAMPLE_COMMON_H
#define SC_RESAMPLE_COMMON_H

#include "core/internal.h"

/* Central difference of the data value along permuted axis q at permuted
 * voxel (x,y,z), per unit index; one-sided at the edges, 0 on an axis of
 * length 1. */
static inline double sc_voxel_diff(const sc_frame *f, int64_t x, int64_t y,
                                   int64_t z, int q)
{
    int64_t pos[3] = {x, y, z};
    int64_t n = f->n[q], a, b;
    if (n < 2)
        return 0.0;
    a = pos[q] > 0 ? pos[q] - 1 : 0;
    b = pos[q] < n - 1 ? pos[q] + 1 : n - 1;
    int64_t base = x * f->stride[0] + y * f->stride[1] + z * f->stride[2] -
                   pos[q] * f->stride[q];
    double d = sc_stored(f->vol, base + b * f->stride[q]) -
               sc_stored(f->vol, base + a * f->stride[q]);
    return d * f->vol->slope / (double)(b - a);
}

#endif
