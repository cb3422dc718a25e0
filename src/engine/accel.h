/* What the fast engines keep across frames: the thread pool, the volume in
 * the layout of each principal axis (permuted x contiguous, made once when
 * the axis is first used — the paper's transposition), and the min/max of
 * every brick of raw values (made once per volume), from which empty-space
 * skipping is re-derived for each transfer function in microseconds, and
 * the encoded gradients of each axis' layout once a lit frame needs them
 * (4 bytes per voxel per axis used, src/engine/gradient.h). */
#ifndef SC_ACCEL_H
#define SC_ACCEL_H

#include "core/internal.h"
#include "engine/pool.h"
#include "engine/gradient.h"
#include "engine/kernel.h"

#define SC_BRICK 8   /* brick edge in voxels */

typedef struct sc_bricks {
    int64_t nb[3];          /* bricks per object axis */
    float *vmin, *vmax;     /* stored values over each brick grown by one
                               voxel on every side (what bilinear samples
                               and central differences read) */
} sc_bricks;

typedef struct sc_accel {
    sc_pool *pool;
    /* identity of the volume the rest was made for */
    const void *data;
    uint64_t serial;
    int64_t dim[3];
    sc_dtype type;
    void *layout[3];        /* per principal axis; layout[2] is vol->data */
    sc_gradients grad[3];   /* per principal axis, made when lit first */
    sc_pre_table pre;       /* pre-integrated ea's table, per TF and delta */
    sc_bricks bricks;
    int have_bricks;
    /* per frame: visibility of the bricks in permuted order */
    uint8_t *visible;
    size_t visible_cap;
} sc_accel;

/* Min/max of every brick of vol, in vol's own index order (whatever axes
 * they are), in parallel on pool (NULL: this thread).  Replaces b. */
int sc_bricks_build(sc_context *ctx, sc_pool *pool, const sc_volume *vol, sc_bricks *b);
void sc_bricks_free(sc_bricks *b);

/* The accel state's voxel-derived caches (layouts, gradients, bricks, the
 * pre-integration table, the visibility flags) freed; the pool is left to
 * its owner.  For an sc_accel that an engine embeds (the MPI engines: one
 * per rank, over its local copy) rather than the pipeline's. */
void sc_accel_release(sc_accel *a);

/* The pipeline's accel state, created on first use, with a pool of
 * nthreads workers (0: all cores); refreshed when vol is another volume. */
int sc_accel_get(sc_context *ctx, sc_pipeline *p, const sc_volume *vol,
                 int nthreads, sc_accel **out);

/* Voxel data with permuted x contiguous for factor f: element (x,y,z) at
 * x + n0·(y + n1·z).  Made on first use (in parallel). */
int sc_accel_layout(sc_context *ctx, sc_accel *a, const sc_volume *vol,
                    const sc_factor *f, const void **out);

/* What a skipped sample must not change, for the active handlers. */
typedef enum sc_skip_rule {
    SC_SKIP_NONE = 0,       /* every sample counts (minip, average, others) */
    SC_SKIP_ZERO_T,         /* skip where t == 0 (mip, xray) */
    SC_SKIP_ZERO_ALPHA      /* skip where the opacity is 0 (ea) */
} sc_skip_rule;

sc_skip_rule sc_skip_rule_for(const sc_handler *integrate);

/* Fills a->visible from a->bricks: one byte per brick in the frame's
 * permuted order (bx fastest), 1 where a sample may contribute.  perm[q]:
 * the bricks' axis that is the frame's permuted axis q (the factor's perm
 * for bricks over the object-order volume, the identity for bricks made
 * over a layout that is already permuted).  vol gives the value range and
 * scaling (the whole volume's, also for a rank's part).  Uses the
 * committed, begin_frame'd classifier.  *nb_out receives the permuted brick
 * counts.  With SC_SKIP_NONE every brick is visible.  grow: a brick's
 * values are taken over it and its 26 neighbours (for pre-integrated
 * segments, whose front sample lies up to two voxels away). */
int sc_accel_visibility(sc_context *ctx, sc_accel *a, const sc_volume *vol,
                        const int perm[3], sc_handler *classify,
                        sc_skip_rule rule, int grow, int64_t nb_out[3]);

#endif
