/* The public MPI calls of include/shearcast/mpi.h that every build has
 * (rank, size, agreement, barrier, memory), on the runtime of
 * src/engine/mpi_runtime.h: MPI's (mpi_world.c) while MPI is initialised,
 * else one rank's (mpi_single.c).  Which of the two exists is decided
 * here, once, by the build. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include "engine/mpi_runtime.h"
#include "core/alloc.h"

#ifdef SC_HAVE_MPI
extern const sc_mpi_ops sc_mpi_world_ops;   /* mpi_world.c */
static const sc_mpi_ops *const world = &sc_mpi_world_ops;
#else
static const sc_mpi_ops *const world = NULL;   /* built without MPI */
#endif

int sc_mpi_built(void)
{
    return world != NULL;
}

int sc_mpi_init(int *argc, char ***argv, int force)
{
    return world ? world->init(argc, argv, force) : SC_OK;
}

void sc_mpi_finalize(void)
{
    if (world)
        world->finalize();
}

int sc_mpi_active(void)
{
    return world && world->active();
}

const sc_mpi_ops *sc_mpi_runtime(void)
{
    return sc_mpi_active() ? world : &sc_mpi_single_ops;
}

int sc_mpi_rank(void)
{
    return sc_mpi_runtime()->rank();
}

int sc_mpi_size(void)
{
    return sc_mpi_runtime()->size();
}

void sc_mpi_barrier(void)
{
    sc_mpi_runtime()->barrier();
}

/* ---- deadlines ---------------------------------------------------------- */

static double g_timeout = SC_MPI_TIMEOUT_DEFAULT;
static volatile sig_atomic_t g_interrupt;

void sc_mpi_set_timeout(double seconds)
{
    g_timeout = seconds > 0 ? seconds : 0;
}

double sc_mpi_step_timeout(void)
{
    return g_timeout;
}

void sc_mpi_interrupt(void)
{
    g_interrupt = 1;
}

int sc_mpi_interrupted(void)
{
    return g_interrupt != 0;
}

void sc_mpi_interrupt_clear(void)
{
    g_interrupt = 0;
}

int sc_mpi_bcast_wait(void *buf, size_t bytes, int root, double timeout)
{
    return sc_mpi_active() ? world->bcast_wait(buf, bytes, root, timeout) : SC_OK;
}

int sc_mpi_failure(sc_context *ctx)
{
    return sc_mpi_active() ? world->failure(ctx) : SC_OK;
}

int sc_mpi_failure_reporter(void)
{
    return sc_mpi_active() ? world->reporter() : sc_mpi_rank() == 0;
}

int sc_mpi_check_ranks(sc_context *ctx, double seconds)
{
    return sc_mpi_active() ? world->check(ctx, seconds) : SC_OK;
}

void sc_mpi_abort(int code)
{
    if (sc_mpi_active())
        world->abort(code);
}

int sc_mpi_engine_check(sc_context *ctx, const char *engine)
{
    if (!sc_mpi_built())
        return sc_error(ctx, SC_EINVAL, "engine %s: not built (shearcast was built "
                        "without MPI: install libopenmpi-dev and rebuild)", engine);
    if (!sc_mpi_active())
        return sc_error(ctx, SC_EINVAL, "engine %s: MPI is not initialised (run under "
                        "mpirun; a program using the library calls sc_mpi_init)", engine);
    return SC_OK;
}

int sc_mpi_agree(sc_context *ctx, int rc)
{
    int f;
    if (!sc_mpi_active())
        return rc;      /* one process: its own status, its own message */
    if ((f = world->failure(ctx)))
        return f;   /* a rank was lost: no collective */
    int rank = sc_mpi_rank(), size = sc_mpi_size();
    int first = rc ? rank : size;
    sc_mpi_allreduce(&first, 1, SC_MPI_INT, SC_MPI_MIN);
    if ((f = world->failure(ctx)))
        return f;
    if (first == size)
        return SC_OK;
    struct {
        int code;
        char msg[SC_MSG_MAX];
    } m;
    memset(&m, 0, sizeof m);
    if (rank == first) {
        m.code = rc;
        if (size > 1)
            snprintf(m.msg, sizeof m.msg, "rank %d: %s", rank,
                     ctx && ctx->code ? ctx->msg : sc_strerror(rc));
        else
            snprintf(m.msg, sizeof m.msg, "%s", ctx && ctx->code ? ctx->msg : sc_strerror(rc));
    }
    sc_mpi_bcast(&m, sizeof m, first);
    if ((f = world->failure(ctx)))
        return f;
    if (ctx) {
        ctx->code = m.code;
        snprintf(ctx->msg, sizeof ctx->msg, "%s", m.msg);
    }
    return m.code;
}

/* ---- memory of this process ------------------------------------------ */

int sc_mpi_reset_peak(void)
{
#ifdef __GLIBC__
    /* freed memory back to the system first (glibc keeps freed heap pages
     * resident): the peak then starts from what the process holds */
    malloc_trim(0);
#endif
    FILE *f = fopen("/proc/self/clear_refs", "w");
    if (!f)
        return -1;
    int ok = fputs("5", f) >= 0;
    ok = fclose(f) == 0 && ok;
    return ok ? 0 : -1;
}

void sc_mpi_proc_memory(long *peak_rss, long *hwm, long *rss)
{
    char line[256];
    struct rusage ru;
    FILE *f = fopen("/proc/self/status", "r");
    *peak_rss = getrusage(RUSAGE_SELF, &ru) ? -1 : ru.ru_maxrss;
    *hwm = *rss = -1;
    if (!f)
        return;
    while (fgets(line, sizeof line, f)) {
        if (!strncmp(line, "VmHWM:", 6))
            *hwm = strtol(line + 6, NULL, 10);
        else if (!strncmp(line, "VmRSS:", 6))
            *rss = strtol(line + 6, NULL, 10);
    }
    fclose(f);
}

int sc_mpi_memory_report(sc_mpi_rank_report *ranks, int max_ranks)
{
    sc_mpi_rank_report me, *all = NULL;
    int rank = sc_mpi_rank(), n = sc_mpi_size();
    memset(&me, 0, sizeof me);
    me.rank = rank;
    sc_mpi_proc_memory(&me.peak_rss_kib, &me.hwm_kib, &me.rss_kib);
    if (rank == 0 && !(all = sc_calloc((size_t)n, sizeof *all)))
        n = 0;     /* the gather still runs; the report is lost */
    sc_mpi_gather(&me, sizeof me, all, 0);
    if (rank != 0)
        return 0;
    for (int r = 0; all && ranks && r < n && r < max_ranks; r++)
        ranks[r] = all[r];
    free(all);
    return n;
}
