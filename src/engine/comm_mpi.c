/* The grid's hand-over on MPI: a periodic px × py Cartesian communicator
 * (MPI_Cart_create, periods 1 — the MasPar's XNet torus), one rank per
 * worker.  Rank w = i + px·j sits at Cartesian coordinates (j, i) (dims
 * {py, px}, no reordering), so worker index and rank agree.
 *
 * An exchange posts, for each of the 8 directions d, one MPI_Irecv of at
 * most max_pixels pixels from the neighbour in direction d (tag 8 − d: what
 * that neighbour sent towards us) and one MPI_Isend of send[d] (tag d) —
 * always 8 messages each way, empty ones included, so both sides agree on
 * the messages without a count round; the count is the message's own
 * length (MPI_Get_count).  Then MPI_Waitall.  The tags keep the directions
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

typedef struct mpi_comm {
    sc_comm base;
    MPI_Comm cart;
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
    int nreq = 0, rd[SC_DIRS];
    (void)w;
    for (int d = 0; d < SC_DIRS; d++) {
        if (d == 4)
            continue;
        if (send[d].count > c->max_pixels)
            return SC_EINTERNAL;
        rd[d] = nreq;
        MPI_Irecv(c->rbuf + (size_t)d * c->max_pixels * 4, c->max_pixels * 4, MPI_FLOAT,
                  c->nb[d], 8 - d, c->cart, &req[nreq++]);
    }
    for (int d = 0; d < SC_DIRS; d++) {
        if (d == 4)
            continue;
        MPI_Isend(send[d].px, send[d].count * 4, MPI_FLOAT, c->nb[d], d, c->cart,
                  &req[nreq++]);
        c->base.bytes_sent += (unsigned long long)send[d].count * 4 * sizeof(float);
    }
    if (MPI_Waitall(nreq, req, st) != MPI_SUCCESS)
        return SC_EINTERNAL;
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
    if (c->cart != MPI_COMM_NULL)
        MPI_Comm_free(&c->cart);
    free(c->rbuf);
    free(c);
}

static const sc_comm_ops mpi_ops = {mpi_exchange, mpi_destroy};

int sc_comm_mpi_create(sc_context *ctx, int px, int py, int max_pixels, sc_comm **out)
{
    MPI_Comm world = MPI_COMM_WORLD, cart = MPI_COMM_NULL;
    int dims[2] = {py, px}, periods[2] = {1, 1};
    *out = NULL;
    /* collective over world: ranks past px·py get MPI_COMM_NULL */
    if (MPI_Cart_create(world, 2, dims, periods, 0, &cart) != MPI_SUCCESS)
        return sc_error(ctx, SC_EINTERNAL, "MPI_Cart_create %dx%d failed", px, py);
    if (cart == MPI_COMM_NULL)
        return SC_OK;
    mpi_comm *c = sc_calloc(1, sizeof *c);
    if (!c) {
        MPI_Comm_free(&cart);
        return sc_error(ctx, SC_ENOMEM, "out of memory for the worker grid");
    }
    c->base.ops = &mpi_ops;
    c->base.px = px;
    c->base.py = py;
    c->cart = cart;
    c->max_pixels = max_pixels > 0 ? max_pixels : 1;
    c->rbuf = sc_malloc(sizeof(float) * SC_DIRS * 4 * (size_t)c->max_pixels);
    if (!c->rbuf) {
        mpi_destroy(&c->base);
        return sc_error(ctx, SC_ENOMEM, "out of memory for the grid's receive buffers");
    }
    int me, co[2];
    MPI_Comm_rank(cart, &me);
    MPI_Cart_coords(cart, me, 2, co);
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int nc[2] = {co[0] + dy, co[1] + dx}, r;
            MPI_Cart_rank(cart, nc, &r);   /* periodic: wraps */
            c->nb[sc_dir(dx, dy)] = r;
        }
    *out = &c->base;
    return SC_OK;
}
