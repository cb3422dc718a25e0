/* The MPI runtime behind one small interface: the collectives and messages
 * the MPI engines, the distributed volume and the public calls of
 * include/shearcast/mpi.h use, over the ranks of MPI_COMM_WORLD.
 *
 * Two implementations (IceT's communicator, DESIGN.md habit 8):
 *   - src/engine/mpi_world.c, MPI itself, compiled only when CMake finds
 *     MPI (the one file of the library that includes mpi.h, besides the
 *     grid's torus hand-over in comm_mpi.c; both wait through
 *     mpi_deadline.h, under the step deadline);
 *   - src/engine/mpi_single.c, one process as rank 0 of 1: every
 *     collective is a copy or nothing, no message is ever sent.
 * sc_mpi_runtime() is MPI's while MPI is initialised, else the one-rank
 * one, so everything above compiles and runs the same way in both builds
 * and nothing above says #ifdef SC_HAVE_MPI.  The MPI engines refuse to
 * run without MPI in the build ("not built") by asking sc_mpi_built(), not
 * by compiling to a stub. */
#ifndef SC_MPI_RUNTIME_H
#define SC_MPI_RUNTIME_H

#include <shearcast/mpi.h>
#include "core/internal.h"

struct sc_comm;

typedef enum sc_mpi_type { SC_MPI_INT, SC_MPI_DOUBLE, SC_MPI_U64 } sc_mpi_type;
typedef enum sc_mpi_op { SC_MPI_MIN, SC_MPI_MAX, SC_MPI_SUM } sc_mpi_op;

/* Counts are elements of es bytes (MPI counts are int); every call but
 * grid is collective over the world or a matched pair of messages. */
typedef struct sc_mpi_ops {
    /* the world itself (mpi_world.c only; NULL in the one-rank table) */
    int (*init)(int *argc, char ***argv, int force);
    void (*finalize)(void);
    int (*active)(void);
    int (*rank)(void);
    int (*size)(void);
    void (*barrier)(void);
    void (*bcast)(void *buf, size_t bytes, int root);
    /* in place on every rank */
    void (*allreduce)(void *buf, int n, sc_mpi_type t, sc_mpi_op op);
    /* in (n values) of every rank into out on root (out unused elsewhere) */
    void (*reduce)(const void *in, void *out, int n, sc_mpi_type t, sc_mpi_op op, int root);
    /* bytes of every rank into out on root, rank r's at out + r·bytes */
    void (*gather)(const void *in, size_t bytes, void *out, int root);
    void (*allgather)(const void *in, size_t bytes, void *out);
    /* MPI_Alltoallv with displacements and counts in elements */
    void (*alltoallv)(const void *sbuf, const int *scount, const int *sdisp, void *rbuf,
                      const int *rcount, const int *rdisp, size_t es);
    /* MPI_Gatherv: n elements of every rank into out on root, rank q's
     * count[q] at disp[q] (count, disp, out read on root only) */
    void (*gatherv)(const void *in, int n, size_t es, void *out, const int *count,
                    const int *disp, int root);
    void (*send)(const void *buf, int n, size_t es, int to, int tag);
    void (*recv)(void *buf, int n, size_t es, int from, int tag);
    void (*sendrecv)(const void *sbuf, int sn, int to, void *rbuf, int rn, int from,
                     int tag, size_t es);
    /* Ranks of the world on this node (MPI_COMM_TYPE_SHARED). */
    int (*node_ranks)(void);
    /* The px × py torus of the grid (src/engine/comm.h): this rank is
     * worker `rank`; ranks at or past px·py get *out NULL.  Not a collective:
     * no rank waits in it. */
    int (*grid)(sc_context *ctx, int px, int py, int max_pixels, struct sc_comm **out);
    /* deadlines (mpi_world.c only; NULL in the one-rank table): the
     * failure recorded by a step, whether this rank reports it, the
     * liveness check, MPI_Abort */
    int (*failure)(sc_context *ctx);
    int (*reporter)(void);
    int (*check)(sc_context *ctx, double seconds);
    void (*abort)(int code);
    /* a bcast with its own deadline (0: none): SC_OK or SC_ERANK */
    int (*bcast_wait)(void *buf, size_t bytes, int root, double timeout);
} sc_mpi_ops;

extern const sc_mpi_ops sc_mpi_single_ops;   /* mpi_single.c */

/* MPI's table while MPI is initialised, else the one-rank table. */
const sc_mpi_ops *sc_mpi_runtime(void);

static inline void sc_mpi_bcast(void *buf, size_t bytes, int root)
{
    sc_mpi_runtime()->bcast(buf, bytes, root);
}

static inline void sc_mpi_allreduce(void *buf, int n, sc_mpi_type t, sc_mpi_op op)
{
    sc_mpi_runtime()->allreduce(buf, n, t, op);
}

static inline void sc_mpi_reduce(const void *in, void *out, int n, sc_mpi_type t,
                                 sc_mpi_op op, int root)
{
    sc_mpi_runtime()->reduce(in, out, n, t, op, root);
}

static inline void sc_mpi_gather(const void *in, size_t bytes, void *out, int root)
{
    sc_mpi_runtime()->gather(in, bytes, out, root);
}

static inline void sc_mpi_send(const void *buf, int n, size_t es, int to, int tag)
{
    sc_mpi_runtime()->send(buf, n, es, to, tag);
}

static inline void sc_mpi_recv(void *buf, int n, size_t es, int from, int tag)
{
    sc_mpi_runtime()->recv(buf, n, es, from, tag);
}

/* The deadline of one MPI step (sc_mpi_set_timeout), and whether
 * sc_mpi_interrupt was called since (the flag stays set). */
double sc_mpi_step_timeout(void);
int sc_mpi_interrupted(void);
/* Forgets an interrupt (the server: the frame it was for is over). */
void sc_mpi_interrupt_clear(void);
/* MPI_Bcast under a deadline of its own (0: none; the serve followers'
 * wait for the next command: an idle server is no stalled one).  SC_OK,
 * or SC_ERANK once a rank was lost; nothing without MPI. */
int sc_mpi_bcast_wait(void *buf, size_t bytes, int root, double timeout);

/* This process' memory: VmHWM and VmRSS from /proc/self/status and
 * getrusage's peak (KiB, −1 where unknown). */
void sc_mpi_proc_memory(long *peak_rss, long *hwm, long *rss);

/* "engine NAME: not built (...)" when MPI is not in the build, "MPI is not
 * initialised" when it is but nobody started it; SC_OK when the engine
 * can run.  The first check of both MPI engines' frames. */
int sc_mpi_engine_check(sc_context *ctx, const char *engine);

#endif
