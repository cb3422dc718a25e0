/* Per-voxel gradients for the lit kernels, made once per volume layout
 * (independent of the transfer function, the lights and the view) and
 * kept by the engine that made them.
 *
 * Three planes of signed 16-bit integers, 6 bytes per voxel: component q
 * of the central-difference gradient (the resamplers' sc_voxel_diff along
 * the layout's axes, value units per index) as round(32767·g_q/range),
 * range = vmax − vmin, the largest central difference the data allow (so
 * the step is range/32767: 0.008 for 8-bit data, whose smallest nonzero
 * difference is 0.5).  Planes rather than packed words: a kernel converts
 * VW voxels of one component with one widening load, the same as it reads
 * 16-bit voxels (measured: a packed 4-byte direction + magnitude word cost
 * the lit kernel more in unpacking than the 2 bytes it saved in memory). */
#ifndef SC_GRADIENT_H
#define SC_GRADIENT_H

#include "core/internal.h"
#include "engine/pool.h"

/* The encoded units per value unit per index: 32767/scale. */
#define SC_GRAD_UNIT 32767.0

typedef struct sc_gradients {
    /* identity of the layout the words were made from */
    const void *data;
    uint64_t serial;
    int64_t n[3];
    sc_dtype type;
    double slope;
    int16_t *plane[3];      /* n0·n1·n2 each, the layout's order; one
                               allocation owned through plane[0] */
    double scale;           /* range above: g_q = plane[q]·scale/32767 */
} sc_gradients;

/* The gradients of vol read as a contiguous n[0]×n[1]×n[2] layout
 * (x fastest), made on first use (in parallel on pool, which may be NULL)
 * and again when vol is another volume. */
int sc_gradients_get(sc_context *ctx, sc_gradients *g, sc_pool *pool,
                     const sc_volume *vol, const int64_t n[3]);
void sc_gradients_free(sc_gradients *g);

#endif
