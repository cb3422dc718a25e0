/* Deadlines for the MPI steps (docs/distributed.md, "Deadlines"): the one
 * wait every blocking MPI call of the library goes through.  Only for the
 * two files that include mpi.h (mpi_world.c, comm_mpi.c).
 *
 * sc_mpi_wait completes n nonblocking requests by MPI_Testall in a loop
 * that spins for SC_MPI_SPIN_NS (with sched_yield when the node has more
 * ranks than cores, so that the rank we wait for gets one; as OpenMPI's
 * own blocking calls do) and then sleeps, the naps doubling from
 * 10 µs to 1 ms (a rank waiting for a stalled one uses about 2 % of a
 * core, not all it can get), answering the other ranks' pings meanwhile.
 * Most waits of a frame (the strip exchanges) end within the spin: a nap
 * costs a wake-up, which on a loaded machine is a trip through the
 * scheduler per exchange.
 * When the step's deadline passes (sc_mpi_timeout seconds, 0: none), or
 * sc_mpi_interrupt was called (a signal handler), it pings every rank,
 * names those that do not answer within a grace period and why where it
 * can see (a rank on this node: its process stopped, gone or running), and
 * fails the runtime for good: every later step returns SC_ERANK at once
 * without calling MPI, so the frame unwinds to sc_render, which returns
 * the failure (sc_mpi_failure).  The requests still pending are left to
 * MPI_Abort: MPI cannot cancel a collective. */
#ifndef SC_MPI_DEADLINE_H
#define SC_MPI_DEADLINE_H

#include <mpi.h>

#define SC_MPI_SPIN_NS 50000000   /* spin (yielding) 50 ms before the first nap */

/* SC_OK, or SC_ERANK (the runtime failed: now or before).  step names the
 * MPI call in the message; peer[i] (NULL: unknown, a collective) is the
 * rank request i talks to, named when it is the one pending.  st may be
 * MPI_STATUSES_IGNORE.  timeout < 0: sc_mpi_timeout(); 0: no deadline
 * (an idle follower waiting for the next command). */
int sc_mpi_wait(int n, MPI_Request *req, MPI_Status *st, const char *step,
                const int *peer, double timeout);

/* 1 when the runtime has failed (the steps return at once). */
int sc_mpi_world_failed(void);

/* The communicator the grids' exchanges use (a duplicate of
 * MPI_COMM_WORLD made by sc_mpi_init, MPI_ERRORS_RETURN); MPI_COMM_WORLD
 * before that. */
MPI_Comm sc_mpi_grid_comm(void);

#endif
