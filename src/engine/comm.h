/* The hand-over between the workers of the grid engine: px × py workers on
 * a torus (the MasPar's XNet), each talking to its eight neighbours.  One
 * small interface with a shared-memory implementation (threads: mailboxes
 * and a barrier); the MPI engine implements the same operations on a
 * periodic Cartesian communicator. */
#ifndef SC_COMM_H
#define SC_COMM_H

#include "core/internal.h"

/* Directions d = (dx+1) + 3·(dy+1), dx, dy in {−1, 0, 1}; 4 is "here". */
#define SC_DIRS 9
static inline int sc_dir(int dx, int dy) { return (dx + 1) + 3 * (dy + 1); }

/* Accumulator pixels (4 floats each) in the order both sides agree on. */
typedef struct sc_strip {
    int count;
    float *px;
} sc_strip;

typedef struct sc_comm sc_comm;

typedef struct sc_comm_ops {
    /* Collective over all workers: worker w sends send[d] to its torus
     * neighbour in direction d and receives in recv[d] what the neighbour
     * in direction d sent towards it (recv[d].px points into storage owned
     * by the communicator, valid until the next exchange).  Returns
     * SC_OK or an error code. */
    int (*exchange)(sc_comm *c, int worker, const sc_strip send[SC_DIRS],
                    sc_strip recv[SC_DIRS]);
    void (*destroy)(sc_comm *c);
} sc_comm_ops;

struct sc_comm {
    const sc_comm_ops *ops;
    int px, py;                 /* the grid */
};

/* Worker index of the torus neighbour of worker w in direction (dx, dy). */
static inline int sc_comm_neighbour(const sc_comm *c, int w, int dx, int dy)
{
    int i = w % c->px, j = w / c->px;
    i = (i + dx + c->px) % c->px;
    j = (j + dy + c->py) % c->py;
    return i + c->px * j;
}

/* Shared memory: px·py worker threads; strips of at most max_pixels. */
int sc_comm_shm_create(sc_context *ctx, int px, int py, int max_pixels,
                       sc_comm **out);

#endif
