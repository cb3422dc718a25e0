/* The server under MPI (`mpirun -n N shearcast serve`): rank 0 serves and
 * renders with the other ranks.  Its render worker runs in the thread that
 * initialised MPI (sc_server_work) and, before every collective step, tells
 * the other ranks what comes (sc_server_follow's loop): one MPI_Bcast of a
 * length and one of a JSON command.
 *
 *   {"op": "load", "path": P, "raw": R, "root": D, "attached": B}
 *                                            every rank: sc_mpi_volume_load
 *                                           (or the bricks loader), which
 *                                           replaces the rank's volume
 *   {"op": "render", "state": {...}}        every rank: the pipeline's full
 *                                           state (every handler's every
 *                                           parameter, as exact text), then
 *                                           sc_render with the MPI engine
 *   {"op": "quit"}
 *
 * The other ranks follow with one pipeline and one volume, so the ranks
 * hold one volume at a time: a frame of a session whose volume is not the
 * current one reloads it first (a header for raw and uncompressed NIfTI,
 * rank 0's file read for the others).  The engines keep their parts of
 * the volume per pipeline and agree on when to fetch them again, so rank
 * 0's sessions need not match the followers' single pipeline. */
#include <stdlib.h>
#include <string.h>
#include "server/internal.h"
#include <shearcast/mpi.h>
#include "core/alloc.h"
#include "engine/mpi_runtime.h"

#ifdef SC_HAVE_MPI
/* Rank 0's next command to every rank: its length, then its text, under
 * the step deadline — except a follower's wait for the length, which has
 * none (an idle server is no stalled one; it naps, it does not spin).
 * −1 when a rank was lost (sc_mpi_failure) or out of memory. */
static int bcast_json(json_t **o)
{
    char *text = NULL;
    long long n = 0;
    const int root = sc_mpi_rank() == 0;
    if (root) {
        text = json_dumps(*o, JSON_COMPACT);
        n = text ? (long long)strlen(text) : 0;
    }
    if (sc_mpi_bcast_wait(&n, sizeof n, 0, root ? -1 : 0)) {
        free(text);
        return -1;
    }
    if (!root) {
        text = sc_malloc((size_t)n + 1);
        if (!text)
            return -1;   /* the collective below would hang: abort instead */
    }
    if (sc_mpi_bcast_wait(text, (size_t)n, 0, -1)) {
        free(text);
        return -1;
    }
    if (!root) {
        text[n] = '\0';
        *o = json_loads(text, 0, NULL);
    }
    free(text);
    return 0;
}

static int load(sc_context *ctx, sc_engine engine, const char *path,
                const char *raw, const char *root, int attached, size_t max_bytes,
                sc_volume **out)
{
    sc_load_options lo = {0};
    lo.raw = raw;
    lo.max_bytes = max_bytes;
    lo.data_root = root && root[0] ? root : NULL;
    lo.attached_only = attached;
    return sc_engine_volume_load(ctx, engine, path, &lo, out);
}

/* The full state of p: the active handlers, every parameter of every
 * handler (exact values, stage-qualified keys) and the render options. */
static json_t *full_state(sc_pipeline *p, const sc_render_options *ro)
{
    /* doubles go as JSON reals, which jansson prints exactly (%.17g) */
    return json_pack("{s:o, s:o, s:{s:i, s:i, s:i, s:f, s:f, s:f, s:f, s:f, s:f, s:i}}",
                     "select", sc_srv_handlers_json(p), "params", sc_srv_params_json(p, 1),
                     "ro", "engine", (int)ro->engine, "width", ro->width, "height",
                     ro->height, "zoom", ro->zoom, "az", ro->view.az, "el", ro->view.el,
                     "roll", ro->view.roll, "pan_x", ro->view.pan[0], "pan_y",
                     ro->view.pan[1], "threads", ro->threads);
}

static int apply_state(sc_context *ctx, sc_pipeline *p, json_t *st,
                       sc_render_options *ro)
{
    const char *k;
    json_t *v, *r = json_object_get(st, "ro");
    json_object_foreach(json_object_get(st, "select"), k, v) {
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            if (!strcmp(k, sc_stage_name((sc_stage)s)) &&
                sc_pipeline_select(ctx, p, (sc_stage)s, json_string_value(v)))
                return ctx->code;
    }
    json_object_foreach(json_object_get(st, "params"), k, v) {
        char buf[64];
        const char *text;
        if (sc_srv_param_text(v, buf, sizeof buf, &text) ||
            sc_pipeline_set(ctx, p, k, text))
            return ctx->code ? ctx->code : SC_EINVAL;
    }
    if (sc_pipeline_commit(ctx, p))
        return ctx->code;
    memset(ro, 0, sizeof *ro);
    ro->engine = (sc_engine)json_integer_value(json_object_get(r, "engine"));
    ro->width = (int)json_integer_value(json_object_get(r, "width"));
    ro->height = (int)json_integer_value(json_object_get(r, "height"));
    ro->zoom = json_real_value(json_object_get(r, "zoom"));
    ro->view.az = json_real_value(json_object_get(r, "az"));
    ro->view.el = json_real_value(json_object_get(r, "el"));
    ro->view.roll = json_real_value(json_object_get(r, "roll"));
    ro->view.pan[0] = json_real_value(json_object_get(r, "pan_x"));
    ro->view.pan[1] = json_real_value(json_object_get(r, "pan_y"));
    ro->threads = (int)json_integer_value(json_object_get(r, "threads"));
    return SC_OK;
}

#endif /* SC_HAVE_MPI */

/* Rank 0: the collective load of vol_ref v's file (all ranks). */
int sc_srv_mpi_load(sc_context *ctx, sc_server *srv, const char *path,
                    const char *raw, int upload, sc_volume **out)
{
#ifdef SC_HAVE_MPI
    json_t *cmd = json_pack("{s:s, s:s, s:s?, s:s, s:b}", "op", "load", "path", path,
                            "raw", raw, "root", srv->data_real, "attached", upload);
    int rc;
    bcast_json(&cmd);
    json_decref(cmd);
    rc = load(ctx, srv->opt.engine, path, raw, srv->data_real, upload,
              srv->opt.max_volume, out);
    if (!rc)
        srv->mpi_serial = (*out)->serial;   /* serials never recur */
    return rc;
#else
    (void)srv;
    (void)path;
    (void)raw;
    (void)upload;
    (void)out;
    return sc_error(ctx, SC_EUNSUPPORTED, "built without MPI");
#endif
}

/* Rank 0: a collective frame of session s's state. */
int sc_srv_mpi_render(sc_context *ctx, session *s, const sc_render_options *ro,
                      sc_frame_stats *st)
{
#ifdef SC_HAVE_MPI
    sc_server *srv = s->srv;
    vol_ref *v = s->vol;
    json_t *cmd;
    if (srv->mpi_serial != v->vol->serial) {
        /* another session's volume is the ranks' current one: reload */
        sc_volume *nv = NULL;
        int rc = sc_srv_mpi_load(ctx, srv, v->path, v->raw, v->upload, &nv);
        if (rc)
            return rc;
        sc_volume_destroy(&v->vol);
        v->vol = nv;
        sc_pipeline_drop_cache(s->pipe);
    }
    cmd = json_pack("{s:s, s:o}", "op", "render", "state", full_state(s->pipe, ro));
    bcast_json(&cmd);
    json_decref(cmd);
    return sc_render(ctx, v->vol, s->pipe, ro, &s->img, st);
#else
    (void)s;
    (void)ro;
    (void)st;
    return sc_error(ctx, SC_EUNSUPPORTED, "built without MPI");
#endif
}

/* An error without id to every connected session: queued past the
 * per-session limits, for it is the last message before the close. */
void sc_srv_broadcast_error(sc_server *srv, const char *code, const char *msg)
{
    json_t *o = json_pack("{s:s, s:s, s:s}", "type", "error", "code", code, "message", msg);
    char *text = o ? json_dumps(o, JSON_COMPACT) : NULL;
    json_decref(o);
    if (!text)
        return;
    pthread_mutex_lock(&srv->lock);
    for (session *s = srv->all; s; s = s->next_all) {
        sc_msg *m;
        if (!s->wsi || !(m = sc_srv_msg_new(text, strlen(text), 0)))
            continue;
        *s->out_tail = m;
        s->out_tail = &m->next;
        s->nout++;
        s->nout_bytes += m->len;
    }
    pthread_mutex_unlock(&srv->lock);
    free(text);
    lws_cancel_service(srv->lws);
}

/* Rank 0 after its work loop (a stop, or a rank lost in a frame).  On a
 * stop, the ranks are checked first: under OpenMPI a SIGTERM from the
 * launcher is how rank 0 learns that another rank ended, and the check
 * (half a second; the launcher's SIGKILL follows in one) names it.  When
 * a rank was lost every client gets one error "rank_lost" with the
 * message, then the close (1011); the job cannot go on (docs/
 * distributed.md, Deadlines).  Else the followers get "quit". */
int sc_srv_mpi_end(sc_context *ctx, sc_server *srv)
{
#ifdef SC_HAVE_MPI
    /* an interrupt was for the frame in flight; none is now */
    sc_mpi_interrupt_clear();
    if (!sc_mpi_failure(ctx))
        sc_mpi_check_ranks(ctx, 0.5);
    if (sc_mpi_failure(ctx)) {
        char msg[SC_MSG_MAX + 160];
        snprintf(msg, sizeof msg, "%s; the server stops (a job that lost a rank cannot "
                 "go on)", ctx->msg);
        srv->mpi_lost = 1;
        sc_srv_broadcast_error(srv, "rank_lost", msg);
        srv->mpi_done = 1;
        sc_server_stop(srv);
        return SC_ERANK;
    }
    json_t *cmd = json_pack("{s:s}", "op", "quit");
    bcast_json(&cmd);
    json_decref(cmd);
    srv->mpi_done = 1;
    sc_server_stop(srv);   /* wakes the service thread */
    return SC_OK;
#else
    (void)ctx;
    (void)srv;
    return SC_OK;
#endif
}

int sc_server_follow(sc_context *ctx, sc_engine engine, size_t max_volume)
{
#ifdef SC_HAVE_MPI
    sc_volume *vol = NULL;
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    int rc = sc_pipeline_create(ctx, &p);
    if (rc)
        return rc;
    for (;;) {
        json_t *cmd = NULL;
        const char *op;
        if (bcast_json(&cmd) || !cmd) {
            if ((rc = sc_mpi_failure(ctx)))
                break;   /* a rank was lost: rank 0 reports, main aborts */
            rc = sc_error(ctx, SC_ENOMEM, "rank %d: cannot receive a command",
                          sc_mpi_rank());
            sc_mpi_abort(1);
            break;
        }
        op = json_string_value(json_object_get(cmd, "op"));
        if (!op || !strcmp(op, "quit")) {
            json_decref(cmd);
            break;
        }
        if (!strcmp(op, "load")) {
            sc_context lc = {0};
            sc_volume *nv = NULL;
            sc_pipeline_drop_cache(p);
            /* collective; a failure is agreed with rank 0, which reports it.
             * The new volume is made before the old one goes. */
            load(&lc, engine,
                 json_string_value(json_object_get(cmd, "path")),
                 json_string_value(json_object_get(cmd, "raw")),
                 json_string_value(json_object_get(cmd, "root")),
                 json_is_true(json_object_get(cmd, "attached")), max_volume, &nv);
            sc_volume_destroy(&vol);
            vol = nv;
        } else if (!strcmp(op, "render")) {
            sc_context lc = {0};
            sc_render_options ro;
            int arc = apply_state(&lc, p, json_object_get(cmd, "state"), &ro);
            if (arc) {
                /* cannot happen with rank 0's own state; never hang it */
                sc_mpi_abort(1);
            }
            sc_render(&lc, vol, p, &ro, &img, NULL);
        }
        json_decref(cmd);
        if ((rc = sc_mpi_failure(ctx)))
            break;   /* a rank was lost in that step */
    }
    sc_image_destroy(&img);
    sc_volume_destroy(&vol);
    sc_pipeline_destroy(&p);
    return rc;
#else
    (void)engine;
    (void)max_volume;
    return sc_error(ctx, SC_EUNSUPPORTED, "built without MPI");
#endif
}
