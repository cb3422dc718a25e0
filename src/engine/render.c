/* sc_render: commit the pipeline, check the options, run an engine, and
 * account the frame's time (the paper's table 2). */
#include <math.h>
#include <string.h>
#include <shearcast/mpi.h>
#include <time.h>
#include "core/internal.h"

uint64_t sc_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static const struct {
    const char *name, *help;
} engines[SC_ENGINE_COUNT] = {
    [SC_ENGINE_SERIAL] = {"serial", "plain shear-warp on one thread: the reference "
                                    "the fast engines equal"},
    [SC_ENGINE_RAYCAST] = {"raycast", "brute-force trilinear 3-D ray caster: the "
                                      "slow reference"},
    [SC_ENGINE_THREADS] = {"threads", "shear-warp on all cores: bands of rows, fused "
                                      "SIMD kernels, empty-space skipping (default)"},
    [SC_ENGINE_GRID] = {"grid", "the paper's worker grid: fixed volume tiles, "
                                "intermediate strips handed to 8 neighbours"},
    [SC_ENGINE_MPI_COLUMNS] = {"mpi-columns", "the worker grid on MPI ranks (mpirun -n N): "
                                              "each rank holds only its volume columns"},
    [SC_ENGINE_MPI_BRICKS] = {"mpi-bricks", "sort-last on MPI ranks (mpirun -n N): volume "
                                            "bricks, partial images composited in depth order"},
};

const char *sc_engine_name(sc_engine e)
{
    return (unsigned)e < SC_ENGINE_COUNT ? engines[e].name : "invalid";
}

const char *sc_engine_help(sc_engine e)
{
    return (unsigned)e < SC_ENGINE_COUNT ? engines[e].help : "";
}

int sc_engine_parse(sc_context *ctx, const char *name, sc_engine *out)
{
    for (int e = 0; e < SC_ENGINE_COUNT; e++)
        if (strcmp(name, engines[e].name) == 0) {
            *out = (sc_engine)e;
            return SC_OK;
        }
    return sc_error(ctx, SC_EINVAL, "unknown engine '%s' (valid: serial, raycast, "
                    "threads, grid, mpi-columns, mpi-bricks)", name);
}

int sc_render(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
              const sc_render_options *opt, sc_image **out,
              sc_frame_stats *stats)
{
    sc_frame_stats local;
    uint64_t t0 = sc_now_ns();
    double inner = 0.0;
    int rc;

    if (!stats)
        stats = &local;
    memset(stats, 0, sizeof *stats);
    /* under MPI only rank 0 may hold data (or none does: raw files are
     * read per tile): the engine checks and agrees */
    if (opt->engine != SC_ENGINE_MPI_COLUMNS && opt->engine != SC_ENGINE_MPI_BRICKS &&
        (rc = sc_volume_validate(ctx, vol)))
        return rc;
    if (!isfinite(opt->zoom))
        return sc_error(ctx, SC_EINVAL, "--zoom %g: expected a finite number",
                        opt->zoom);
    if ((rc = sc_pipeline_commit(ctx, p)))
        return rc;
    if (*out && ((*out)->width != opt->width || (*out)->height != opt->height))
        sc_image_destroy(out);
    if (!*out) {
        rc = sc_image_create(ctx, opt->width, opt->height, out);
        /* MPI engines: a rank that cannot allocate must tell the others,
         * or they wait in the engine's first collective for ever */
        if (opt->engine == SC_ENGINE_MPI_COLUMNS || opt->engine == SC_ENGINE_MPI_BRICKS)
            rc = sc_mpi_agree(ctx, rc);
        if (rc)
            return rc;
    } else {
        memset((*out)->px, 0,
               sizeof(float) * 3 * (size_t)opt->width * (size_t)opt->height);
    }
    switch (opt->engine) {
    case SC_ENGINE_SERIAL:
        rc = sc_engine_serial(ctx, vol, p, opt, *out, stats);
        break;
    case SC_ENGINE_RAYCAST:
        rc = sc_engine_raycast(ctx, vol, p, opt, *out, stats);
        break;
    case SC_ENGINE_THREADS:
        rc = sc_engine_threads(ctx, vol, p, opt, *out, stats);
        break;
    case SC_ENGINE_GRID:
        rc = sc_engine_grid(ctx, vol, p, opt, *out, stats);
        break;
    case SC_ENGINE_MPI_COLUMNS:
        rc = sc_engine_mpi_columns(ctx, vol, p, opt, *out, stats);
        break;
    case SC_ENGINE_MPI_BRICKS:
        rc = sc_engine_mpi_bricks(ctx, vol, p, opt, *out, stats);
        break;
    default:
        rc = sc_error(ctx, SC_EINVAL, "invalid engine %d", (int)opt->engine);
    }
    stats->frame_ms = (double)(sc_now_ns() - t0) * 1e-6;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        inner += stats->stage_ms[s];
    stats->overhead_ms = stats->frame_ms - inner - stats->setup_ms;
    if (stats->overhead_ms < 0)
        stats->overhead_ms = 0;
    return rc;
}
