/* The MPI runtime (src/engine/mpi_runtime.h) of one process: rank 0 of 1.
 * Every collective is what MPI would do on one rank — a copy or nothing —
 * and no message is ever sent (a part for rank 0 is never sent to it).
 * In every build: it answers whenever MPI is not initialised. */
#include <string.h>
#include "engine/comm.h"
#include "engine/mpi_runtime.h"

static int one_rank(void)
{
    return 0;
}

static int one_size(void)
{
    return 1;
}

static void one_barrier(void)
{
}

static void one_bcast(void *buf, size_t bytes, int root)
{
    (void)buf;
    (void)bytes;
    (void)root;
}

static void one_allreduce(void *buf, int n, sc_mpi_type t, sc_mpi_op op)
{
    (void)buf;
    (void)n;
    (void)t;
    (void)op;
}

static size_t type_size(sc_mpi_type t)
{
    return t == SC_MPI_INT ? sizeof(int) : t == SC_MPI_DOUBLE ? sizeof(double)
                                                              : sizeof(uint64_t);
}

static void one_reduce(const void *in, void *out, int n, sc_mpi_type t, sc_mpi_op op,
                       int root)
{
    (void)op;
    (void)root;
    if (out && out != in)
        memcpy(out, in, (size_t)n * type_size(t));
}

static void one_gather(const void *in, size_t bytes, void *out, int root)
{
    (void)root;
    if (out && out != in)
        memcpy(out, in, bytes);
}

static void one_allgather(const void *in, size_t bytes, void *out)
{
    one_gather(in, bytes, out, 0);
}

static void one_alltoallv(const void *sbuf, const int *scount, const int *sdisp, void *rbuf,
                          const int *rcount, const int *rdisp, size_t es)
{
    int n = scount[0] < rcount[0] ? scount[0] : rcount[0];
    if (n > 0)
        memcpy((char *)rbuf + (size_t)rdisp[0] * es, (const char *)sbuf + (size_t)sdisp[0] * es,
               (size_t)n * es);
}

static void one_gatherv(const void *in, int n, size_t es, void *out, const int *count,
                        const int *disp, int root)
{
    (void)root;
    int m = n < count[0] ? n : count[0];
    if (m > 0 && (const char *)out + (size_t)disp[0] * es != in)
        memcpy((char *)out + (size_t)disp[0] * es, in, (size_t)m * es);
}

static void one_send(const void *buf, int n, size_t es, int to, int tag)
{
    (void)buf;
    (void)n;
    (void)es;
    (void)to;
    (void)tag;
}

static void one_recv(void *buf, int n, size_t es, int from, int tag)
{
    (void)buf;
    (void)n;
    (void)es;
    (void)from;
    (void)tag;
}

static void one_sendrecv(const void *sbuf, int sn, int to, void *rbuf, int rn, int from,
                         int tag, size_t es)
{
    (void)to;
    (void)from;
    (void)tag;
    memcpy(rbuf, sbuf, (size_t)(sn < rn ? sn : rn) * es);
}

static int one_node_ranks(void)
{
    return 1;
}

/* The 1 × 1 torus: the shared-memory hand-over with one worker. */
static int one_grid(sc_context *ctx, int px, int py, int max_pixels, sc_comm **out)
{
    *out = NULL;
    if (px * py != 1)
        return sc_error(ctx, SC_EINTERNAL, "a %dx%d grid on one rank (a bug)", px, py);
    return sc_comm_shm_create(ctx, 1, 1, max_pixels, out);
}

const sc_mpi_ops sc_mpi_single_ops = {
    .rank = one_rank,
    .size = one_size,
    .barrier = one_barrier,
    .bcast = one_bcast,
    .allreduce = one_allreduce,
    .reduce = one_reduce,
    .gather = one_gather,
    .allgather = one_allgather,
    .alltoallv = one_alltoallv,
    .gatherv = one_gatherv,
    .send = one_send,
    .recv = one_recv,
    .sendrecv = one_sendrecv,
    .node_ranks = one_node_ranks,
    .grid = one_grid,
};
