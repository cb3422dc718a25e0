/* sc_render: commit the pipeline, check the options, factor the view once,
 * run the engine's class, and account the frame's time (the paper's
 * table 2). */
#include <math.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "core/internal.h"
#include "core/region.h"

/* The view factored for the whole volume: the engine's geometry hook gives
 * the distributed engines the same dimensions on every rank, and they
 * agree on the outcome (a rank that fails alone must not leave the others
 * waiting). */
static int factor_view(sc_context *ctx, const sc_engine_class *c, const sc_volume *vol,
                       sc_pipeline *p, const sc_render_options *opt, sc_factor *f,
                       sc_volume *hdr)
{
    double axes[9];
    int rc = SC_OK;

    memset(hdr, 0, sizeof *hdr);
    if (c->geometry)
        rc = c->geometry(ctx, vol, p, hdr);
    else
        *hdr = *vol;
    if (!rc) {
        sc_volume_axes(hdr, opt->space, axes);
        rc = sc_factorize_axes(ctx, hdr->dim, axes, &opt->view, opt->width, opt->height,
                               opt->zoom, f);
    }
    return c->flags & SC_ENGINE_DISTRIBUTED ? sc_mpi_agree(ctx, rc) : rc;
}

int sc_render(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
              const sc_render_options *opt, sc_image **out,
              sc_frame_stats *stats)
{
    const sc_engine_class *c = sc_engine_class_get(opt->engine);
    const int distributed = c && (c->flags & SC_ENGINE_DISTRIBUTED);
    sc_frame_stats local;
    sc_factor f;
    sc_volume hdr;
    sc_region region, pregion;
    uint64_t t0 = sc_now_ns(), t_factor = 0;
    double inner = 0.0;
    int rc;

    if (!stats)
        stats = &local;
    memset(stats, 0, sizeof *stats);
    if (!c)
        return sc_error(ctx, SC_EINVAL, "invalid engine %d", (int)opt->engine);
    /* under MPI only rank 0 may hold data (or none does: raw files are
     * read per tile): the engine checks and agrees */
    if (!distributed && (rc = sc_volume_validate(ctx, vol)))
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
        if (distributed)
            rc = sc_mpi_agree(ctx, rc);
        if (rc)
            return rc;
    } else {
        memset((*out)->px, 0,
               sizeof(float) * 3 * (size_t)opt->width * (size_t)opt->height);
    }
    if (c->flags & SC_ENGINE_SHEAR_WARP) {
        uint64_t t1 = sc_now_ns();
        if ((rc = factor_view(ctx, c, vol, p, opt, &f, &hdr)))
            return rc;
        t_factor = sc_now_ns() - t1;
    } else {
        hdr = *vol;
    }
    /* the region kept, in the whole volume's index space (every rank has
     * the same header and parameters: they fail alike, without a word) */
    rc = sc_region_build(ctx, sc_region_spec_of(sc_pipeline_handler(p, SC_STAGE_COUNT,
                                                                    "region")),
                         &hdr, opt, &region);
    if (rc)
        return rc;
    if (region.n && (c->flags & SC_ENGINE_SHEAR_WARP))
        sc_region_permute(&region, f.perm, &pregion);
    sc_engine_job job = {vol, p, opt, c->flags & SC_ENGINE_SHEAR_WARP ? &f : NULL,
                         *out, stats, region.n ? &region : NULL,
                         region.n && (c->flags & SC_ENGINE_SHEAR_WARP) ? &pregion : NULL};
    rc = c->render(ctx, &job);
    if (distributed) {
        /* a step that waited past its deadline: the frame unwound through
         * steps that returned at once; its message, not theirs */
        int lost = sc_mpi_failure(ctx);
        if (lost)
            rc = lost;
    }
    stats->setup_ms += (double)t_factor * 1e-6;
    stats->frame_ms = (double)(sc_now_ns() - t0) * 1e-6;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        inner += stats->stage_ms[s];
    stats->overhead_ms = stats->frame_ms - inner - stats->setup_ms;
    if (stats->overhead_ms < 0)
        stats->overhead_ms = 0;
    return rc;
}
