/* The threaded shear-warp engine: bands of intermediate-image rows taken
 * dynamically by the workers of the pipeline's pool (the fast path's row
 * loop, src/engine/fast_rows.c, over the whole layout; the MPI engines'
 * ranks run the same over their parts).
 *
 * The volume is read in the layout of the principal axis (permuted x
 * contiguous), empty bricks are skipped, and ea rays stop once opaque
 * (ea.termination).  Spans go through a fused kernel when one exists for
 * the handlers (src/engine/kernel.h), otherwise through the handlers
 * themselves; either way the image equals the serial engine's (bit for
 * bit where the arithmetic is the same, see docs/performance.md). */
#include <string.h>
#include "engine/accel.h"
#include "engine/engine.h"

static int threads_render(sc_context *ctx, const sc_engine_job *ej)
{
    sc_frame_stats *stats = ej->stats;
    uint64_t t_setup = sc_now_ns();
    sc_fast_frame ff;
    sc_fast_team team;
    int rc;

    memset(&team, 0, sizeof team);
    if ((rc = sc_fast_frame_setup(ctx, ej, 1, &ff)))
        goto done;
    if ((rc = sc_fast_team_init(ctx, &team, &ff)))
        goto done;
    stats->setup_ms = (double)(sc_now_ns() - t_setup) * 1e-6;

    sc_fast_rows(&ff, ej->pregion, NULL, NULL, 0, ff.f.inter_h, &team);
    sc_workers_stats(team.ws, team.n, stats);
    rc = sc_engine_finish(ctx, ff.accel->pool, &ff.fr, ff.h, ff.spanner.need_rgba,
                          ff.acc, ff.inter, ej->out, stats, ej->opt->timings);
done:
    sc_fast_team_release(&team);
    sc_fast_frame_release(&ff);
    return rc;
}

const sc_engine_class sc_engine_threads_class = {
    .name = "threads",
    .help = "shear-warp on all cores: bands of rows, fused SIMD kernels, empty-space skipping (default)",
    .id = SC_ENGINE_THREADS,
    .flags = SC_ENGINE_SHEAR_WARP | SC_ENGINE_THREADED,
    .params = sc_engine_thread_params,
    .render = threads_render,
};
