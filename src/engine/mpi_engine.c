/* What the two MPI engines share around a frame (src/engine/mpi_engine.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "engine/mpi_engine.h"
#include "engine/mpi_runtime.h"
#include "core/alloc.h"

int sc_mpi_engine_geometry(sc_context *ctx, const sc_engine_class *c, size_t state_size,
                           const char *loader, const char *hint, const sc_volume *vol,
                           sc_pipeline *p, sc_volume *header)
{
    void **slot;
    int rc;
    if ((rc = sc_mpi_engine_check(ctx, c->name)))
        return rc;
    slot = sc_pipeline_engine_state(p, c);
    if (!*slot && !(*slot = sc_calloc(1, state_size)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for engine %s's state", c->name);
    if ((rc = sc_mpi_agree(ctx, rc)))
        return rc;
    sc_mpi_engine_state *st = *slot;
    /* rank 0's volume: header, identity, where the data comes from */
    if ((rc = sc_mpi_frame_volume_get(ctx, c->name, loader, hint, vol, &st->fv)))
        return rc;
    sc_mpi_header_to(&st->fv.h, header);
    return SC_OK;
}

/* The state whose report sc_mpi_last_frame_report returns: the last one
 * written, by either engine (the public call has no pipeline); cleared
 * when it is freed. */
static const sc_mpi_engine_state *g_last;

int sc_mpi_last_frame_report(sc_mpi_frame_report *frame, sc_mpi_rank_report *ranks,
                             int max_ranks)
{
    const sc_mpi_engine_state *st = g_last;
    if (!st || !st->nranks)
        return 0;
    if (frame)
        *frame = st->frame;
    for (int r = 0; ranks && r < st->nranks && r < max_ranks; r++)
        ranks[r] = st->ranks[r];
    return st->nranks;
}

void sc_mpi_engine_state_release(sc_mpi_engine_state *st)
{
    if (g_last == st)
        g_last = NULL;
    free(st->ranks);
    st->ranks = NULL;
    st->nranks = 0;
    sc_pool_destroy(&st->pool);
    st->fast.pool = NULL;
    sc_accel_release(&st->fast);
}

int sc_mpi_report_room(sc_context *ctx, sc_mpi_engine_state *st)
{
    if (sc_mpi_rank() != 0 || (st->ranks && st->nranks == sc_mpi_size()))
        return SC_OK;
    free(st->ranks);
    st->nranks = 0;
    if (!(st->ranks = sc_calloc((size_t)sc_mpi_size(), sizeof *st->ranks)))
        return sc_error(ctx, SC_ENOMEM, "out of memory for the ranks' report");
    return SC_OK;
}

void sc_mpi_report_gather(sc_mpi_engine_state *st, sc_mpi_rank_report *me,
                          const sc_mpi_frame_report *fr)
{
    const int rank = sc_mpi_rank();
    me->rank = rank;
    me->samples = st->samples;
    me->skipped = st->skipped;
    sc_mpi_proc_memory(&me->peak_rss_kib, &me->hwm_kib, &me->rss_kib);
    sc_mpi_gather(me, sizeof *me, rank == 0 ? (void *)st->ranks : NULL, 0);
    if (rank != 0)
        return;
    st->frame = *fr;
    st->nranks = sc_mpi_size();
    sc_mpi_frame_report *f = &st->frame;
    f->image_bytes = f->max_sent_bytes = f->max_recv_bytes = 0;
    f->rank0_recv_bytes = st->ranks[0].image_recv_bytes;
    for (int r = 0; r < st->nranks; r++) {
        const sc_mpi_rank_report *q = &st->ranks[r];
        f->image_bytes += q->image_sent_bytes;
        if (q->image_sent_bytes > f->max_sent_bytes)
            f->max_sent_bytes = q->image_sent_bytes;
        if (q->image_recv_bytes > f->max_recv_bytes)
            f->max_recv_bytes = q->image_recv_bytes;
    }
    g_last = st;
}

int sc_mpi_rank_pool(sc_context *ctx, sc_mpi_engine_state *st, int nthreads, sc_pool **out)
{
    *out = NULL;
    if (nthreads <= 1)
        return SC_OK;
    if (!st->pool || sc_pool_size(st->pool) != nthreads) {
        sc_pool_destroy(&st->pool);
        int rc = sc_pool_create(ctx, nthreads, &st->pool);
        if (rc)
            return rc;
    }
    *out = st->pool;
    return SC_OK;
}

int sc_mpi_segments_fit(const sc_factor *f)
{
    for (int64_t k = 1; k < f->n[2]; k++) {
        const int64_t z = f->z_first + k * f->z_step, zf = z - f->z_step;
        const double dx = floor(-sc_factor_offset_x(f, z)) - floor(-sc_factor_offset_x(f, zf));
        const double dy = floor(-sc_factor_offset_y(f, z)) - floor(-sc_factor_offset_y(f, zf));
        if (fabs(dx) > 1.0 || fabs(dy) > 1.0)
            return 0;
    }
    return 1;
}

int sc_mpi_fast_setup(sc_context *ctx, const sc_engine_job *job, sc_mpi_engine_state *st,
                      const sc_volume *lv, const int64_t org[3], int worker, int fresh,
                      int sort_last, int inter, sc_fast_frame *ff)
{
    static const int ident[3] = {0, 1, 2};
    sc_accel *a = &st->fast;
    int rc;
    a->pool = st->pool;
    /* the bricks of this rank's own copy (idle ranks: none, no skipping) */
    if (fresh || !worker) {
        sc_bricks_free(&a->bricks);
        a->have_bricks = 0;
        sc_gradients_free(&a->grad[0]);   /* a new copy may reuse the address */
    }
    if (worker && !a->have_bricks) {
        if ((rc = sc_bricks_build(ctx, a->pool, lv, &a->bricks)))
            return rc;
        a->have_bricks = 1;
    }
    rc = sc_fast_frame_view(ctx, job, sc_mpi_segments_fit(job->f), a, lv, org, ident,
                            worker ? &a->grad[0] : NULL, inter, ff);
    if (rc)
        return rc;
    if (sort_last && ff->h[SC_INTEGRATE]->cls->mode == SC_MODE_OTHER)
        return sc_error(ctx, SC_EINVAL, "engine mpi-bricks: integrator '%s' has no "
                        "compositing rule (ea, mip, minip, xray, average)",
                        ff->h[SC_INTEGRATE]->cls->name);
    return SC_OK;
}
