/* Compositing the partial images of the mpi-bricks engine (mpi_bricks.c):
 * direct-send to rank 0 or binary swap (Ma et al. 1994, with their
 * bounding rectangles), chosen per frame from the footprints every rank
 * knows.  See docs/distributed.md, "Compositing". */
#ifndef SC_MPI_COMPOSITE_H
#define SC_MPI_COMPOSITE_H

#include <shearcast/mpi.h>
#include "core/internal.h"

/* A rectangle of intermediate pixels, [x0, x1) × [y0, y1). */
typedef struct sc_mpi_rect {
    int x0, y0, x1, y1;
} sc_mpi_rect;

/* Brick b and its depth key; sorted by key (ties by b), front to back. */
typedef struct sc_mpi_depth {
    int key, b;
} sc_mpi_depth;

/* Binary swap's plan (see mpi_composite.c). */
typedef struct sc_mpi_swap_plan {
    int P, e, rounds;
    int *vb;                  /* participant v's brick (= rank) */
    sc_mpi_rect *t;
} sc_mpi_swap_plan;

/* One frame's compositing: what the engine fills in, then what
 * sc_mpi_composite_begin makes. */
typedef struct sc_mpi_compositor {
    int nb;                          /* ranks holding a brick */
    const sc_mpi_depth *order;       /* the nb bricks front to back */
    const sc_mpi_rect *foot;         /* every rank's footprint */
    int W, H;                        /* the intermediate image */
    int out_w, out_h;                /* the final image (the AUTO rule) */
    sc_mode mode;
    float stop;                      /* ea termination (2: none) */
    /* made by begin */
    int swap;                        /* 1: binary swap, 0: direct-send */
    sc_mpi_swap_plan plan;
    int64_t *bsent, *brecv;          /* pixels per brick, the scheme run */
    int64_t cost_d, cost_s;          /* the AUTO rule's critical paths */
    int64_t cap;                     /* pixels of a message chunk */
    float *res;                      /* rank 0, direct-send: the composite
                                        (binary swap: each participant's
                                        region in its own acc) */
    float *tmp, *sbuf;               /* receive and send buffers */
} sc_mpi_compositor;

/* The plan (every rank computes the same), the scheme (sc_mpi_set_composite
 * or the AUTO rule) and the buffers; not collective but for the node
 * check the AUTO rule makes once per process: the caller agrees. */
int sc_mpi_composite_begin(sc_context *ctx, sc_mpi_compositor *c);
/* Collective: composites every rank's acc (acc_init where it touched
 * nothing; mine its footprint): into c->res on rank 0 (direct-send) or
 * each participant's region of its acc (binary swap); adds the bytes this
 * rank sent to *sent. */
void sc_mpi_composite_run(sc_mpi_compositor *c, const float *init, float *acc,
                          sc_mpi_rect mine, uint64_t *sent);
/* After sc_mpi_composite_run: the intermediate pixels each of the size
 * ranks holds composited (direct-send: rank 0 all of them, in res; binary
 * swap: each participant its region, in its acc), a partition of the
 * image, for the distributed warp (mpi_warp.h). */
void sc_mpi_composite_owned(const sc_mpi_compositor *c, int size, sc_mpi_rect *own);
/* What ran, for sc_mpi_last_composite (ms: this rank's time). */
void sc_mpi_composite_record(const sc_mpi_compositor *c, double ms,
                             sc_mpi_composite_report *out);
void sc_mpi_composite_end(sc_mpi_compositor *c);

/* Folds the partial p (behind) into r (in front) for n pixels. */
void sc_mpi_fold(sc_mode mode, float stop, int64_t n, float *r, const float *p);

#endif
