/* The grid's hand-over on MPI: a periodic px × py torus (the MasPar's XNet)
 * of the first px·py ranks, one rank per worker: worker w = i + px·j is
 * rank w, its neighbours those of sc_comm_neighbour (what a periodic
 * MPI_Cart_create without reordering gives, but with no collective to
 * wait in).  The messages go on a duplicate of MPI_COMM_WORLD made once
 * by sc_mpi_init (sc_mpi_grid_comm), apart from the runtime's.
 *
 * An exchange posts, for each of the 8 directions d, one MPI_Irecv of at
 * most max_pixels pixels from the neighbour in direction d (tag 8 − d: what
 * that neighbour sent towards us) and one MPI_Isend of send[d] (tag d) —
 * always 8 messages each way, empty ones included, so both sides agree on
 * the messages without a count round; the count is the message's own
 * length (MPI_Get_count).  Then sc_mpi_wait: the deadline of every MPI
 * step (src/engine/mpi_deadline.h), naming the neighbour that did not
 * send.  The tags keep the directions
 * apart when two directions lead to the same rank (px or py of 1 or 2);
 * MPI's non-overtaking order keeps successive exchanges apart.
 *
 * Compiled only with MPI; the runtime's table (mpi_world.c) hands
 * sc_comm_mpi_create out, and the one-rank runtime has its own 1 × 1 grid. */
#include <stdlib.h>
#include <string.h>
#include "engine/comm.h"
#include "core/alloc.h"

#include <mpi.h>
#include "engine/mpi_deadline.h"

typedef struct mpi_comm {
    sc_comm base;
    MPI_Comm comm;              /* sc_mpi_grid_comm(): not ours to free */
    int max_pixels;
    int nb[SC_DIRS];            /* neighbour rank per direction */
    float *rbuf;                /* SC_DIRS × max_pixels × 4 */
} mpi_comm;

static int mpi_exchange(sc_comm *base, int w, const sc_strip send[SC_DIRS],
                        sc_strip recv[SC_DIRS])
{
    mpi_comm *c = (mpi_comm *)base;
    MPI_Request req[2 * SC_DIRS];
    MPI_Status st[2 * SC_DIRS];
    int nreq = 0, rd[SC_DIRS], peer[2 * SC_DIRS];
    (void)w;
    if (sc_mpi_world_failed())
        return SC_ERANK;   /* a rank was lost: send nothing, wait for nothing */
    for (int d = 0; d < SC_DIRS; d++) {
        if (d == 4)
            continue;
        if (send[d].count > c->max_pixels)
            return SC_EINTERNAL;
        rd[d] = nreq;
        peer[nreq] = c->nb[d];
        MPI_Irecv(c->rbuf + (size_t)d * c->max_pixels * 4, c->max_pixels * 4, MPI_FLOAT,
                  c->nb[d], 8 - d, c->comm, &req[nreq++]);
    }
    for (int d = 0; d < SC_DIRS; d++) {
        if (d == 4)
            continue;
        peer[nreq] = c->nb[d];
        MPI_Isend(send[d].px, send[d].count * 4, MPI_FLOAT, c->nb[d], d, c->comm,
                  &req[nreq++]);
        c->base.bytes_sent += (unsigned long long)send[d].count * 4 * sizeof(float);
    }
    int rc = sc_mpi_wait(nreq, req, st, "the grid's strip exchange", peer, -1);
    if (rc)
        return rc;
    c->base.exchanges++;
    for (int d = 0; d < SC_DIRS; d++) {
        int n = 0;
        recv[d].count = 0;
        recv[d].px = c->rbuf + (size_t)d * c->max_pixels * 4;
        if (d == 4)
            continue;
        MPI_Get_count(&st[rd[d]], MPI_FLOAT, &n);
        if (n < 0 || n % 4)
            return SC_EINTERNAL;
        recv[d].count = n / 4;
    }
    return SC_OK;
}

static void mpi_destroy(sc_comm *base)
{
    mpi_comm *c = (mpi_comm *)base;
    if (!c)
        return;
    free(c->rbuf);
    free(c);
}

static const sc_comm_ops mpi_ops = {mpi_exchange, mpi_destroy};

int sc_comm_mpi_create(sc_context *ctx, int px, int py, int max_pixels, sc_comm **out)
{
    int me = 0, size = 1;
    *out = NULL;
    MPI_Comm_rank(MPI_COMM_WORLD, &me);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (px < 1 || py < 1 || px * py > size)
        return sc_error(ctx, SC_EINTERNAL, "a %dx%d grid on %d ranks (a bug)", px, py, size);
    if (me >= px * py)
        return SC_OK;   /* not a worker of this grid */
    mpi_comm *c = sc_calloc(1, sizeof *c);
    if (!c)
        return sc_error(ctx, SC_ENOMEM, "out of memory for the worker grid");
    c->base.ops = &mpi_ops;
    c->base.px = px;
    c->base.py = py;
    c->comm = sc_mpi_grid_comm();
    c->max_pixels = max_pixels > 0 ? max_pixels : 1;
    c->rbuf = sc_malloc(sizeof(float) * SC_DIRS * 4 * (size_t)c->max_pixels);
    if (!c->rbuf) {
        mpi_destroy(&c->base);
        return sc_error(ctx, SC_ENOMEM, "out of memory for the grid's receive buffers");
    }
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++)
            c->nb[sc_dir(dx, dy)] = sc_comm_neighbour(&c->base, me, dx, dy);
    *out = &c->base;
    return SC_OK;
}
