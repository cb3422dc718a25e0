/* What the two MPI engines share around a frame (src/engine/mpi_engine.h). */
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
    sc_gradients_free(&st->grad);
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

int sc_mpi_local_setup(sc_context *ctx, sc_pipeline *p, const sc_render_options *opt,
                       const sc_factor *f, int sort_last, sc_mpi_engine_state *st,
                       sc_mpi_local *l)
{
    sc_handler **h = l->h;
    int rc = sc_engine_prepare(ctx, p, &l->lv, f, &l->fr, h);
    l->stop = 2.0f;
    if (rc)
        return rc;
    /* the frame reads the rank's copy, with its own dims */
    l->fr.n[0] = l->lv.dim[0];
    l->fr.n[1] = l->lv.dim[1];
    l->fr.n[2] = l->lv.dim[2];
    l->fr.stride[0] = 1;
    l->fr.stride[1] = l->lv.dim[0];
    l->fr.stride[2] = l->lv.dim[0] * l->lv.dim[1];
    memset(&l->sp, 0, sizeof l->sp);
    l->sp.fr = &l->fr;
    l->sp.h = h;
    l->sp.need_rgba = (h[SC_INTEGRATE]->cls->flags & SC_HANDLER_NEEDS_RGBA) != 0;
    l->sp.need_grad = l->sp.need_rgba && h[SC_SHADE]->cls->shade &&
                      (h[SC_SHADE]->cls->flags & SC_HANDLER_NEEDS_GRADIENT);
    l->sp.timing = opt->timings;
    if (h[SC_INTEGRATE]->cls->mode == SC_MODE_EA) {
        double term = sc_param_get_float(h[SC_INTEGRATE]->cls->params,
                                         h[SC_INTEGRATE]->priv, "termination", 1.0);
        if (term < 1.0)
            l->stop = (float)term;
    }
    if (sort_last && h[SC_INTEGRATE]->cls->mode == SC_MODE_OTHER)
        return sc_error(ctx, SC_EINVAL, "engine mpi-bricks: integrator '%s' has no "
                        "compositing rule (ea, mip, minip, xray, average)",
                        h[SC_INTEGRATE]->cls->name);
    if (!opt->generic) {
        const sc_gradients *g = NULL;
        if (sc_kernel_wants_gradients(h, l->sp.need_grad)) {
            if ((rc = sc_gradients_get(ctx, &st->grad, st->pool, &l->lv, l->lv.dim)))
                return rc;
            g = &st->grad;
        }
        int k = sc_kernel_setup(&l->kernel, sc_isa_best(), &l->fr, h, l->sp.need_grad,
                                l->stop, g ? g->plane : NULL, g ? g->scale : 1.0, NULL);
        if (k < 0)
            return sc_error(ctx, SC_ENOMEM, "out of memory for the transfer-function table");
        if (k > 0) {
            l->sp.kernel = l->kernel.span;
            l->sp.kernel_frame = &l->kernel.kf;
        }
    }
    return SC_OK;
}
