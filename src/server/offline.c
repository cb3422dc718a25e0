/* A server without a network, for the fuzz target fuzz/fuzz_server.c (and
 * any test that wants one session message by message): the same session
 * code (session.c) and the same queues (server.c) as a served connection,
 * but no listening socket and no worker threads.  Messages go straight to
 * sc_session_text / sc_session_binary, the jobs they queue run in the
 * calling thread (sc_srv_offline_work) and what the session would send is
 * taken from its out queue (sc_srv_offline_next).
 *
 * The queues wake the service thread with lws_cancel_service, so the
 * server holds a libwebsockets context that does not listen. */
#define _DEFAULT_SOURCE
#include <stdlib.h>
#include <string.h>
#include "server/internal.h"
#include "core/alloc.h"

/* An offline session's connection: never handed to libwebsockets (nothing
 * services it); the queues only test wsi against NULL (gone). */
static char offline_connection;

int sc_srv_offline_create(sc_context *ctx, const sc_server_options *opt,
                          sc_server **out)
{
    struct lws_context_creation_info info;
    sc_server *srv;
    int rc;

    *out = NULL;
    if (!(srv = *out = sc_srv_alloc(ctx, opt)))
        return SC_ENOMEM;   /* sc_server_destroy cleans up from here on */
    srv->opt.workers = 0;
    srv->opt.mpi = 0;
    if ((rc = sc_srv_data_dir(ctx, srv)) != SC_OK ||
        (rc = sc_srv_uploads_and_hello(ctx, srv)) != SC_OK)
        goto fail;
    sc_srv_quiet_lws();
    memset(&info, 0, sizeof info);
    info.port = CONTEXT_PORT_NO_LISTEN;
    srv->lws = lws_create_context(&info);
    if (!srv->lws) {
        rc = sc_error(ctx, SC_EINTERNAL, "server: cannot make a libwebsockets "
                      "context");
        goto fail;
    }
    return SC_OK;
fail:
    sc_server_destroy(out);
    return rc;
}

session *sc_srv_offline_session(sc_server *srv)
{
    session *s = sc_srv_session_new(srv, (struct lws *)(void *)&offline_connection);
    if (s)
        sc_srv_send_json(s, sc_session_hello(s));
    return s;
}

void sc_srv_offline_text(session *s, const char *text, size_t len)
{
    /* as received: a NUL-terminated copy */
    char *t = sc_malloc(len + 1);
    if (!t) {
        sc_srv_send_error(s, "too_large", NULL, "out of memory");
        return;
    }
    memcpy(t, text, len);
    t[len] = '\0';
    sc_session_text(s, t, len);
    free(t);
}

void sc_srv_offline_binary(session *s, const unsigned char *data, size_t len)
{
    sc_session_binary(s, data, len);
}

int sc_srv_offline_work(sc_server *srv, int stills)
{
    int n = 0;
    for (;;) {
        session *s;
        int have;
        pthread_mutex_lock(&srv->lock);
        have = srv->ready != NULL;
        for (session *x = srv->all; x && !have; x = x->next_all) {
            uint64_t ack_due = sc_srv_flow_deadline(x);
            if (ack_due && ack_due <= sc_now_ns() && !x->queued && x->wsi)
                have = 1;   /* sc_srv_next_ready turns its flow control off */
            else if (stills && x->still_at && !x->queued && x->wsi) {
                x->still_at = 1;   /* due now: sc_srv_next_ready queues it */
                have = 1;
            }
        }
        pthread_mutex_unlock(&srv->lock);
        /* with work ready, sc_srv_next_ready returns at once */
        if (!have || !(s = sc_srv_next_ready(srv)))
            return n;
        sc_session_process(s);
        sc_srv_done(s);
        n++;
    }
}

sc_msg *sc_srv_offline_next(session *s)
{
    sc_msg *m;
    pthread_mutex_lock(&s->srv->lock);
    m = sc_srv_next_out(s);
    pthread_mutex_unlock(&s->srv->lock);
    return m;
}

void sc_srv_offline_close(session *s)
{
    sc_srv_session_closed(s);
}
