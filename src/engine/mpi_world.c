/* The MPI runtime (src/engine/mpi_runtime.h) on MPI itself, over
 * MPI_COMM_WORLD.  CMake compiles this file only when it finds MPI; the
 * rest of the library reaches MPI through sc_mpi_world_ops (and the grid's
 * torus hand-over, comm_mpi.c), never through mpi.h.  Every step is a
 * nonblocking call completed by sc_mpi_wait under the step deadline
 * (mpi_deadline.h; docs/distributed.md, "Deadlines"). */
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <mpi.h>
#include "engine/comm.h"
#include "engine/mpi_deadline.h"
#include "engine/mpi_runtime.h"

static int g_inited_here;   /* sc_mpi_init called MPI_Init_thread */

/* ---- deadlines (src/engine/mpi_deadline.h) ----------------------------- */

/* Who each rank is, for naming a silent one: its process and its node
 * (an MPI_Allgather at sc_mpi_init). */
typedef struct rank_id {
    int pid;
    char host[64];
} rank_id;

#define TAG_PING 1
#define TAG_PONG 2

static rank_id *g_ids;                       /* [size], NULL: not set up */
static MPI_Comm g_alive = MPI_COMM_NULL;     /* pings and their answers */
static MPI_Comm g_grid = MPI_COMM_NULL;      /* the grids' exchanges */
static MPI_Request g_ping_req = MPI_REQUEST_NULL;
static int g_ping_in, g_token = 1;
static int g_failed, g_reporter;
static int g_oversubscribed;                 /* more ranks on this node than cores */
static char g_fail_msg[SC_MSG_MAX];

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void nap(long ns)
{
    struct timespec ts = {0, ns};
    nanosleep(&ts, NULL);
}

static int world_active(void)
{
    int a = 0, f = 0;
    MPI_Initialized(&a);
    if (a)
        MPI_Finalized(&f);
    return a && !f;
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

int sc_mpi_world_failed(void)
{
    return g_failed;
}

MPI_Comm sc_mpi_grid_comm(void)
{
    return g_grid != MPI_COMM_NULL ? g_grid : MPI_COMM_WORLD;
}

/* Answers every ping that came (a pong to its sender); called in every
 * wait, so a rank that waits anywhere in MPI answers. */
static void answer_pings(void)
{
    while (g_alive != MPI_COMM_NULL && g_ping_req != MPI_REQUEST_NULL) {
        int got = 0;
        MPI_Status st;
        MPI_Request r;
        if (MPI_Test(&g_ping_req, &got, &st) != MPI_SUCCESS || !got)
            return;
        if (MPI_Isend(&g_token, 1, MPI_INT, st.MPI_SOURCE, TAG_PONG, g_alive, &r) ==
            MPI_SUCCESS)
            MPI_Request_free(&r);
        if (MPI_Irecv(&g_ping_in, 1, MPI_INT, MPI_ANY_SOURCE, TAG_PING, g_alive,
                      &g_ping_req) != MPI_SUCCESS)
            g_ping_req = MPI_REQUEST_NULL;
    }
}

/* Pings every other rank and waits up to grace seconds for the answers:
 * silent[r] = 1 for each rank that did not answer.  0, or −1 when the
 * pings were never set up (silent unknown, all 0). */
static int probe(double grace, unsigned char *silent)
{
    const int n = world_size(), me = world_rank();
    memset(silent, 0, (size_t)n);
    if (g_alive == MPI_COMM_NULL || n < 2)
        return g_alive == MPI_COMM_NULL ? -1 : 0;
    MPI_Request *rq = calloc(2 * (size_t)n, sizeof *rq);
    int *pong = calloc((size_t)n, sizeof *pong);
    if (!rq || !pong) {
        free(rq);
        free(pong);
        return -1;
    }
    for (int r = 0; r < n; r++) {
        rq[r] = rq[n + r] = MPI_REQUEST_NULL;
        if (r == me)
            continue;
        MPI_Irecv(&pong[r], 1, MPI_INT, r, TAG_PONG, g_alive, &rq[r]);
        MPI_Isend(&g_token, 1, MPI_INT, r, TAG_PING, g_alive, &rq[n + r]);
    }
    const double t0 = now_s();
    for (;;) {
        int open = 0;
        for (int r = 0; r < n; r++) {
            int got = 0;
            if (rq[r] == MPI_REQUEST_NULL)
                continue;
            if (MPI_Test(&rq[r], &got, MPI_STATUS_IGNORE) != MPI_SUCCESS) {
                rq[r] = MPI_REQUEST_NULL;   /* an error from a lost peer */
                silent[r] = 1;
            } else if (!got) {
                open++;
            }
        }
        answer_pings();
        if (!open || now_s() - t0 >= grace)
            break;
        nap(1000000);
    }
    for (int r = 0; r < n; r++) {
        if (rq[r] != MPI_REQUEST_NULL) {
            silent[r] = 1;
            MPI_Cancel(&rq[r]);
            MPI_Request_free(&rq[r]);
        }
        if (rq[n + r] != MPI_REQUEST_NULL)
            MPI_Request_free(&rq[n + r]);
    }
    /* pong[] may still be written by a late answer inside MPI: keep it */
    (void)pong;
    free(rq);
    return 0;
}

/* What this node can see of rank r's process: " (its process N is
 * stopped ...)", " (... has ended)", ... into why; returns 1 when the
 * process has ended (then the launcher names it too), else 0. */
static int process_state(int r, char *why, size_t cap)
{
    char host[64] = "", path[64], buf[512];
    why[0] = '\0';
    if (!g_ids)
        return 0;
    gethostname(host, sizeof host - 1);
    if (strcmp(host, g_ids[r].host)) {
        snprintf(why, cap, " (pid %d on node %s)", g_ids[r].pid, g_ids[r].host);
        return 0;
    }
    snprintf(path, sizeof path, "/proc/%d/stat", g_ids[r].pid);
    FILE *f = fopen(path, "r");
    size_t len = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f)
        fclose(f);
    buf[len] = '\0';
    const char *paren = strrchr(buf, ')');
    char state = paren && paren[1] == ' ' ? paren[2] : '?';
    const char *what = !f ? "has ended"
                       : state == 'T' || state == 't' ? "is stopped (SIGSTOP or a debugger)"
                       : state == 'Z' || state == 'X' ? "has ended"
                       : state == 'D' ? "waits in the kernel (disk or network I/O)"
                                      : "runs but does not answer (busy outside MPI)";
    snprintf(why, cap, " (its process %d %s)", g_ids[r].pid, what);
    return !f || state == 'Z' || state == 'X';
}

/* Fails the runtime for good with the check's findings: step (the MPI
 * call) waited waited seconds (interrupted: 1 after sc_mpi_interrupt, 2
 * for sc_mpi_check_ranks; grace: how long the pings wait, 0: the rule); detail (the peers of the requests still
 * open, or MPI's error) is said only when every rank answered: the
 * silent ones are the cause, the others may only wait for them too. */
static int fail_step(const char *step, double waited, int interrupted, const char *detail,
                     double grace)
{
    const int n = world_size(), me = world_rank();
    unsigned char *silent = calloc((size_t)n, 1);
    char names[SC_MSG_MAX] = "";
    size_t at = 0;
    int nsilent = 0, probed = -1;
    if (grace <= 0) {
        /* a quarter of the deadline, 0.5–5 s; half a second after an
         * interrupt: the launcher's SIGKILL follows its SIGTERM in 1 s */
        const double t = sc_mpi_step_timeout();
        grace = t > 0 ? t / 4 : 2.0;
        grace = grace < 0.5 ? 0.5 : grace > 5.0 ? 5.0 : grace;
        if (interrupted)
            grace = 0.5;
    }
    if (silent)
        probed = probe(grace, silent);
    /* the reporter: the lowest rank that answered (or this one) — unless
     * every rank below it has ended: then it may be a rank that was itself
     * stopped and woke to a job its launcher is ending, and the launcher
     * names the ranks that ended ("mpirun noticed that process rank ...") */
    int ended_below = 1;
    g_reporter = me;
    for (int r = 0; silent && r < n; r++)
        if (!silent[r]) {
            g_reporter = r < me ? r : me;
            break;
        }
    for (int r = 0; silent && r < n && at < sizeof names - 200; r++) {
        char why[200];
        if (!silent[r])
            continue;
        int ended = process_state(r, why, sizeof why);
        if (r < g_reporter && !ended)
            ended_below = 0;
        at += (size_t)snprintf(names + at, sizeof names - at, "%s%d%s",
                               nsilent ? ", rank " : "rank ", r, why);
        nsilent++;
    }
    if (g_reporter > 0 && ended_below)
        g_reporter = -1;
    free(silent);
    if (interrupted == 2 && !nsilent)
        return SC_OK;   /* a check, and this time every rank answered */
    if (interrupted == 2)
        snprintf(g_fail_msg, sizeof g_fail_msg, "%s: no answer within %.1f s from %s",
                 step, waited, names);
    else if (interrupted && nsilent)
        snprintf(g_fail_msg, sizeof g_fail_msg,
                 "interrupted in %s after %.1f s (the launcher ends the job when a rank "
                 "ends): no answer from %s", step, waited, names);
    else if (interrupted)
        snprintf(g_fail_msg, sizeof g_fail_msg, "interrupted in %s after %.1f s; every "
                 "rank still answers%s", step, waited, detail);
    else if (nsilent)
        snprintf(g_fail_msg, sizeof g_fail_msg, "%s waited %.1f s (--mpi-timeout): no "
                 "answer from %s", step, waited, names);
    else
        snprintf(g_fail_msg, sizeof g_fail_msg, "%s did not complete in %.1f s "
                 "(--mpi-timeout), though %s%s", step, waited,
                 probed < 0 ? "the ranks could not be checked"
                            : "every rank answers a ping (a slow step: raise --mpi-timeout)",
                 detail);
    g_failed = 1;
    return SC_ERANK;
}

int sc_mpi_wait(int n, MPI_Request *req, MPI_Status *st, const char *step,
                const int *peer, double timeout)
{
    if (g_failed)
        return SC_ERANK;
    if (timeout < 0)
        timeout = sc_mpi_step_timeout();
    double t0 = now_s(), last = t0;
    long nap_ns = 0;
    for (;;) {
        int done = 0, rc = MPI_Testall(n, req, &done, st);
        const double t = now_s();
        /* a gap of more than 0.5 s between two tests (naps are 1 ms at
         * most): this rank itself was stopped (SIGSTOP, then SIGCONT) or
         * starved; that time is not the others' */
        if (t - last > 0.5)
            t0 += t - last;
        last = t;
        char detail[SC_MSG_MAX / 2] = "";
        if (rc != MPI_SUCCESS) {
            char es[MPI_MAX_ERROR_STRING] = "";
            int len = 0;
            MPI_Error_string(rc, es, &len);
            snprintf(detail, sizeof detail, "; MPI: %s", es);
            return fail_step(step, now_s() - t0, 0, detail, 0);
        }
        if (done)
            return SC_OK;
        answer_pings();
        const double waited = now_s() - t0;
        const int intr = sc_mpi_interrupted();
        if (intr || (timeout > 0 && waited >= timeout)) {
            /* the peers of the requests still open, where known */
            size_t at = 0;
            for (int i = 0; peer && i < n && at < sizeof detail - 40; i++) {
                int flag = 1, seen = 0;
                if (req[i] != MPI_REQUEST_NULL)
                    MPI_Request_get_status(req[i], &flag, MPI_STATUS_IGNORE);
                for (int k = 0; k < i; k++)
                    seen |= peer[k] == peer[i];
                if (!flag && !seen)
                    at += (size_t)snprintf(detail + at, sizeof detail - at, "%s%d",
                                           at ? ", " : "; waiting for rank ", peer[i]);
            }
            return fail_step(step, waited, intr, detail, 0);
        }
        if (waited * 1e9 < SC_MPI_SPIN_NS) {
            if (g_oversubscribed)
                sched_yield();   /* let the rank we wait for have the core */
            continue;
        }
        nap_ns = nap_ns ? (nap_ns * 2 > 1000000 ? 1000000 : nap_ns * 2) : 10000;
        nap(nap_ns);
    }
}

/* One request under the deadline. */
static int wait1(MPI_Request *r, const char *step, int peer)
{
    return sc_mpi_wait(1, r, MPI_STATUSES_IGNORE, step, peer >= 0 ? &peer : NULL, -1);
}

static int world_failure(sc_context *ctx)
{
    if (!g_failed)
        return SC_OK;
    return sc_error(ctx, SC_ERANK, "rank %d: %s", world_rank(), g_fail_msg);
}

static int world_reporter(void)
{
    return g_failed ? g_reporter == world_rank() : world_rank() == 0;
}

static int world_check(sc_context *ctx, double seconds)
{
    if (g_failed)
        return world_failure(ctx);
    const int n = world_size();
    unsigned char *silent = calloc((size_t)n, 1);
    int any = 0;
    if (silent && probe(seconds, silent) == 0)
        for (int r = 0; r < n; r++)
            any |= silent[r];
    free(silent);
    if (!any)
        return SC_OK;
    /* again, for the message: the ranks that answered answer at once */
    fail_step("a check of the ranks", seconds, 2, "", seconds);
    return world_failure(ctx);
}

static void world_abort(int code)
{
    MPI_Abort(MPI_COMM_WORLD, code);
}

/* The deadlines' communicators and the ranks' names (collective, once). */
static void setup_deadlines(void)
{
    const int n = world_size();
    rank_id me;
    if (g_ids)
        return;
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    memset(&me, 0, sizeof me);
    me.pid = (int)getpid();
    gethostname(me.host, sizeof me.host - 1);
    g_ids = calloc((size_t)n, sizeof *g_ids);
    rank_id *dst = g_ids ? g_ids : calloc((size_t)n, sizeof *g_ids);
    if (!dst)
        return;   /* the collective below would hang elsewhere: abort */
    MPI_Allgather(&me, (int)sizeof me, MPI_BYTE, dst, (int)sizeof me, MPI_BYTE,
                  MPI_COMM_WORLD);
    if (g_ids) {
        int local = 0;
        for (int r = 0; r < n; r++)
            local += !strcmp(g_ids[r].host, me.host);
        g_oversubscribed = local > sysconf(_SC_NPROCESSORS_ONLN);
    }
    MPI_Comm_dup(MPI_COMM_WORLD, &g_alive);
    MPI_Comm_dup(MPI_COMM_WORLD, &g_grid);
    MPI_Irecv(&g_ping_in, 1, MPI_INT, MPI_ANY_SOURCE, TAG_PING, g_alive, &g_ping_req);
}

static int world_init(int *argc, char ***argv, int force)
{
    int already = 0;
    MPI_Initialized(&already);
    if (already) {
        if (world_active())
            setup_deadlines();
        return SC_OK;
    }
    if (!force && !getenv("OMPI_COMM_WORLD_SIZE") && !getenv("PMI_SIZE") &&
        !getenv("PMIX_RANK"))
        return SC_OK;
    /* a rank's threads composite; only the thread that called sc_mpi_init
     * (the pool's worker 0) calls MPI */
    int provided = MPI_THREAD_SINGLE;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
        return SC_EINTERNAL;
    g_inited_here = 1;
    setup_deadlines();
    return SC_OK;
}

static void world_finalize(void)
{
    if (g_inited_here && world_active()) {
        if (g_ping_req != MPI_REQUEST_NULL) {
            MPI_Cancel(&g_ping_req);
            MPI_Request_free(&g_ping_req);
        }
        if (g_alive != MPI_COMM_NULL)
            MPI_Comm_free(&g_alive);
        if (g_grid != MPI_COMM_NULL)
            MPI_Comm_free(&g_grid);
        MPI_Finalize();
    }
    free(g_ids);
    g_ids = NULL;
    g_inited_here = 0;
}

static void world_barrier(void)
{
    MPI_Request r;
    if (g_failed || MPI_Ibarrier(MPI_COMM_WORLD, &r) != MPI_SUCCESS)
        return;
    wait1(&r, "MPI_Barrier", -1);
}

static void world_bcast(void *buf, size_t bytes, int root)
{
    MPI_Request r;
    if (!g_failed && MPI_Ibcast(buf, (int)bytes, MPI_BYTE, root, MPI_COMM_WORLD, &r) ==
                         MPI_SUCCESS &&
        !wait1(&r, "MPI_Bcast", root == world_rank() ? -1 : root))
        return;
    if (world_rank() != root)
        memset(buf, 0, bytes);   /* what came is lost: zeros, never garbage */
}

static int world_bcast_wait(void *buf, size_t bytes, int root, double timeout)
{
    MPI_Request r;
    if (g_failed)
        return SC_ERANK;
    if (MPI_Ibcast(buf, (int)bytes, MPI_BYTE, root, MPI_COMM_WORLD, &r) != MPI_SUCCESS)
        return fail_step("MPI_Bcast", 0, 0, "", 0);
    return sc_mpi_wait(1, &r, MPI_STATUSES_IGNORE, "MPI_Bcast",
                       root == world_rank() ? NULL : &root, timeout);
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
    MPI_Request r;
    if (!g_failed && MPI_Iallreduce(MPI_IN_PLACE, buf, n, mpi_type(t), mpi_op(op),
                                    MPI_COMM_WORLD, &r) == MPI_SUCCESS)
        wait1(&r, "MPI_Allreduce", -1);
}

static void world_reduce(const void *in, void *out, int n, sc_mpi_type t, sc_mpi_op op,
                         int root)
{
    MPI_Request r;
    if (!g_failed && MPI_Ireduce(in, out, n, mpi_type(t), mpi_op(op), root, MPI_COMM_WORLD,
                                 &r) == MPI_SUCCESS)
        wait1(&r, "MPI_Reduce", -1);
}

static void world_gather(const void *in, size_t bytes, void *out, int root)
{
    MPI_Request r;
    if (!g_failed && MPI_Igather(in, (int)bytes, MPI_BYTE, out, (int)bytes, MPI_BYTE, root,
                                 MPI_COMM_WORLD, &r) == MPI_SUCCESS &&
        !wait1(&r, "MPI_Gather", world_rank() == root ? -1 : root))
        return;
    if (out && world_rank() == root)
        memset(out, 0, bytes * (size_t)world_size());
}

static void world_allgather(const void *in, size_t bytes, void *out)
{
    MPI_Request r;
    if (!g_failed && MPI_Iallgather(in, (int)bytes, MPI_BYTE, out, (int)bytes, MPI_BYTE,
                                    MPI_COMM_WORLD, &r) == MPI_SUCCESS &&
        !wait1(&r, "MPI_Allgather", -1))
        return;
    memset(out, 0, bytes * (size_t)world_size());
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
    MPI_Request r;
    int ok = !g_failed && MPI_Ialltoallv(sbuf, scount, sdisp, el, rbuf, rcount, rdisp, el,
                                         MPI_COMM_WORLD, &r) == MPI_SUCCESS &&
             !wait1(&r, "MPI_Alltoallv", -1);
    type_done(&el);
    for (int q = 0; !ok && q < world_size(); q++)
        if (rcount[q] > 0)
            memset((char *)rbuf + (size_t)rdisp[q] * es, 0, (size_t)rcount[q] * es);
}

static void world_gatherv(const void *in, int n, size_t es, void *out, const int *count,
                          const int *disp, int root)
{
    MPI_Datatype el = type_of(es);
    MPI_Request r;
    const int me = world_rank();
    int ok = !g_failed && MPI_Igatherv(in, n, el, out, count, disp, el, root, MPI_COMM_WORLD,
                                       &r) == MPI_SUCCESS &&
             !wait1(&r, "MPI_Gatherv", me == root ? -1 : root);
    type_done(&el);
    for (int q = 0; !ok && me == root && q < world_size(); q++)
        if (count[q] > 0)
            memset((char *)out + (size_t)disp[q] * es, 0, (size_t)count[q] * es);
}

static void world_send(const void *buf, int n, size_t es, int to, int tag)
{
    MPI_Datatype el = type_of(es);
    MPI_Request r;
    if (!g_failed && MPI_Isend(buf, n, el, to, tag, MPI_COMM_WORLD, &r) == MPI_SUCCESS)
        wait1(&r, "MPI_Send", to);
    type_done(&el);
}

static void world_recv(void *buf, int n, size_t es, int from, int tag)
{
    MPI_Datatype el = type_of(es);
    MPI_Request r;
    int ok = !g_failed && MPI_Irecv(buf, n, el, from, tag, MPI_COMM_WORLD, &r) ==
                              MPI_SUCCESS &&
             !wait1(&r, "MPI_Recv", from);
    type_done(&el);
    if (!ok)
        memset(buf, 0, (size_t)n * es);
}

static void world_sendrecv(const void *sbuf, int sn, int to, void *rbuf, int rn, int from,
                           int tag, size_t es)
{
    MPI_Datatype el = type_of(es);
    MPI_Request r[2];
    int peer[2] = {from, to}, ok = 0;
    if (!g_failed &&
        MPI_Irecv(rbuf, rn, el, from, tag, MPI_COMM_WORLD, &r[0]) == MPI_SUCCESS) {
        if (MPI_Isend(sbuf, sn, el, to, tag, MPI_COMM_WORLD, &r[1]) == MPI_SUCCESS)
            ok = !sc_mpi_wait(2, r, MPI_STATUSES_IGNORE, "MPI_Sendrecv", peer, -1);
        else
            ok = 0;
    }
    type_done(&el);
    if (!ok)
        memset(rbuf, 0, (size_t)rn * es);
}

static int world_node_ranks(void)
{
    MPI_Comm node;
    int local = 0;
    if (g_ids) {
        /* from the names sc_mpi_init gathered: no collective, no wait */
        const int n = world_size(), me = world_rank();
        for (int r = 0; r < n; r++)
            local += !strcmp(g_ids[r].host, g_ids[me].host);
        return local;
    }
    local = 1;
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
    .gatherv = world_gatherv,
    .send = world_send,
    .recv = world_recv,
    .sendrecv = world_sendrecv,
    .node_ranks = world_node_ranks,
    .grid = sc_comm_mpi_create,
    .failure = world_failure,
    .reporter = world_reporter,
    .check = world_check,
    .abort = world_abort,
    .bcast_wait = world_bcast_wait,
};
