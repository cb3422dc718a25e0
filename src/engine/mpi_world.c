/* The MPI runtime (src/engine/mpi_runtime.h) on MPI itself, over
 * MPI_COMM_WORLD.  CMake compiles this file only when it finds MPI; the
 * rest of the library reaches MPI through sc_mpi_world_ops (and the grid's
 * Cartesian hand-over, comm_mpi.c), never through mpi.h. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <mpi.h>
#include "engine/comm.h"
#include "engine/mpi_runtime.h"

static int g_inited_here;   /* sc_mpi_init called MPI_Init_thread */

static int world_active(void)
{
    int a = 0, f = 0;
    MPI_Initialized(&a);
    if (a)
        MPI_Finalized(&f);
    return a && !f;
}

static int world_init(int *argc, char ***argv, int force)
{
    int already = 0;
    MPI_Initialized(&already);
    if (already)
        return SC_OK;
    if (!force && !getenv("OMPI_COMM_WORLD_SIZE") && !getenv("PMI_SIZE") &&
        !getenv("PMIX_RANK"))
        return SC_OK;
    /* a rank's threads composite; only the thread that called sc_mpi_init
     * (the pool's worker 0) calls MPI */
    int provided = MPI_THREAD_SINGLE;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
        return SC_EINTERNAL;
    g_inited_here = 1;
    return SC_OK;
}

static void world_finalize(void)
{
    if (g_inited_here && world_active())
        MPI_Finalize();
    g_inited_here = 0;
}

static int world_rank(void)
{
    int r = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    return r;
}

static int world_size(void)
{
    int n = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &n);
    return n;
}

static void world_barrier(void)
{
    MPI_Barrier(MPI_COMM_WORLD);
}

static void world_bcast(void *buf, size_t bytes, int root)
{
    MPI_Bcast(buf, (int)bytes, MPI_BYTE, root, MPI_COMM_WORLD);
}

static MPI_Datatype mpi_type(sc_mpi_type t)
{
    return t == SC_MPI_INT ? MPI_INT : t == SC_MPI_DOUBLE ? MPI_DOUBLE : MPI_UINT64_T;
}

static MPI_Op mpi_op(sc_mpi_op op)
{
    return op == SC_MPI_MIN ? MPI_MIN : op == SC_MPI_MAX ? MPI_MAX : MPI_SUM;
}

static void world_allreduce(void *buf, int n, sc_mpi_type t, sc_mpi_op op)
{
    MPI_Allreduce(MPI_IN_PLACE, buf, n, mpi_type(t), mpi_op(op), MPI_COMM_WORLD);
}

static void world_reduce(const void *in, void *out, int n, sc_mpi_type t, sc_mpi_op op,
                         int root)
{
    MPI_Reduce(in, out, n, mpi_type(t), mpi_op(op), root, MPI_COMM_WORLD);
}

static void world_gather(const void *in, size_t bytes, void *out, int root)
{
    MPI_Gather(in, (int)bytes, MPI_BYTE, out, (int)bytes, MPI_BYTE, root, MPI_COMM_WORLD);
}

static void world_allgather(const void *in, size_t bytes, void *out)
{
    MPI_Allgather(in, (int)bytes, MPI_BYTE, out, (int)bytes, MPI_BYTE, MPI_COMM_WORLD);
}

/* Elements of es bytes as one MPI type (counts stay int-sized for large
 * parts); MPI_BYTE for single bytes.  Freed with type_done. */
static MPI_Datatype type_of(size_t es)
{
    MPI_Datatype el = MPI_BYTE;
    if (es > 1) {
        MPI_Type_contiguous((int)es, MPI_BYTE, &el);
        MPI_Type_commit(&el);
    }
    return el;
}

static void type_done(MPI_Datatype *el)
{
    if (*el != MPI_BYTE)
        MPI_Type_free(el);
}

static void world_alltoallv(const void *sbuf, const int *scount, const int *sdisp, void *rbuf,
                            const int *rcount, const int *rdisp, size_t es)
{
    MPI_Datatype el = type_of(es);
    MPI_Alltoallv(sbuf, scount, sdisp, el, rbuf, rcount, rdisp, el, MPI_COMM_WORLD);
    type_done(&el);
}

static void world_send(const void *buf, int n, size_t es, int to, int tag)
{
    MPI_Datatype el = type_of(es);
    MPI_Send(buf, n, el, to, tag, MPI_COMM_WORLD);
    type_done(&el);
}

static void world_recv(void *buf, int n, size_t es, int from, int tag)
{
    MPI_Datatype el = type_of(es);
    MPI_Recv(buf, n, el, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    type_done(&el);
}

static void world_sendrecv(const void *sbuf, int sn, int to, void *rbuf, int rn, int from,
                           int tag, size_t es)
{
    MPI_Datatype el = type_of(es);
    MPI_Sendrecv(sbuf, sn, el, to, tag, rbuf, rn, el, from, tag, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
    type_done(&el);
}

/* The initial value of the reduction in progress: an MPI_Op's function
 * gets no argument of ours, so reduce_retired sets it just before. */
static float g_init[4];

/* Keeps, per pixel, the value that is not the initial one (at most one
 * rank retired each pixel; equal bits either way otherwise). */
static void keep_retired(void *in, void *inout, int *len, MPI_Datatype *dt)
{
    const float *a = in;
    float *b = inout;
    (void)dt;
    for (int i = 0; i < *len; i++)
        if (memcmp(a + 4 * (size_t)i, g_init, sizeof g_init))
            memcpy(b + 4 * (size_t)i, a + 4 * (size_t)i, sizeof g_init);
}

static void world_reduce_retired(float *acc, int64_t npix, const float init[4])
{
    MPI_Datatype px4;
    MPI_Op op;
    const int rank = world_rank();
    memcpy(g_init, init, sizeof g_init);
    MPI_Type_contiguous(4, MPI_FLOAT, &px4);
    MPI_Type_commit(&px4);
    MPI_Op_create(keep_retired, 1, &op);
    /* in chunks: counts are int */
    const int64_t chunk = 1 << 24;
    for (int64_t a = 0; a < npix; a += chunk) {
        int n = (int)(npix - a < chunk ? npix - a : chunk);
        float *p = acc + 4 * (size_t)a;
        if (rank == 0)
            MPI_Reduce(MPI_IN_PLACE, p, n, px4, op, 0, MPI_COMM_WORLD);
        else
            MPI_Reduce(p, NULL, n, px4, op, 0, MPI_COMM_WORLD);
    }
    MPI_Op_free(&op);
    MPI_Type_free(&px4);
}

static int world_node_ranks(void)
{
    MPI_Comm node;
    int local = 1;
    if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL,
                            &node) == MPI_SUCCESS) {
        MPI_Comm_size(node, &local);
        MPI_Comm_free(&node);
    }
    return local;
}

const sc_mpi_ops sc_mpi_world_ops = {
    .init = world_init,
    .finalize = world_finalize,
    .active = world_active,
    .rank = world_rank,
    .size = world_size,
    .barrier = world_barrier,
    .bcast = world_bcast,
    .allreduce = world_allreduce,
    .reduce = world_reduce,
    .gather = world_gather,
    .allgather = world_allgather,
    .alltoallv = world_alltoallv,
    .send = world_send,
    .recv = world_recv,
    .sendrecv = world_sendrecv,
    .reduce_retired = world_reduce_retired,
    .node_ranks = world_node_ranks,
    .grid = sc_comm_mpi_create,
};
