/* src/server: the render server: network, sessions, protocol, workers, jail.
 *
 * The render server's network side: one libwebsockets context serving HTTP
 * (the browser client's files) and WebSocket (docs/protocol.md) on one
 * port, in one service thread.  The protocol and the rendering are in
 * session.c; render workers hand finished messages back through each
 * session's out queue and wake the service thread with lws_cancel_service.
 *
 * Locking: srv->lock guards the session list, the ready queue and every
 * session's jobs and out queue.  Rendering happens outside it. */
#define _DEFAULT_SOURCE
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdlib.h>
#include "core/alloc.h"
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <string.h>
#include <sys/random.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include "server/internal.h"

typedef struct pss {
    session *s;
} pss;

/* ---- messages ----------------------------------------------------------- */

sc_msg *sc_srv_msg_new(const void *data, size_t len, int binary)
{
    sc_msg *m = sc_malloc(sizeof *m + LWS_PRE + len);
    if (!m)
        return NULL;
    m->next = NULL;
    m->len = len;
    m->binary = binary;
    m->seq = 0;
    m->link = -1;
    m->pixels = 0;
    m->image = 0;
    if (data)
        memcpy(m->buf + LWS_PRE, data, len);
    return m;
}

static void msgs_free(sc_msg *m)
{
    while (m) {
        sc_msg *n = m->next;
        free(m);
        m = n;
    }
}

void sc_srv_queue_msg(session *s, sc_msg *m)
{
    sc_server *srv = s->srv;
    if (!m)
        return;
    pthread_mutex_lock(&srv->lock);
    if (!s->wsi) {
        free(m);   /* gone */
    } else if (s->nout >= SC_MAX_OUT_MESSAGES ||
               s->nout_bytes + m->len > SC_MAX_OUT_BYTES) {
        /* not reading: its messages would pile up without bound (a
         * histogram is 9 KB); drop, and the service thread cuts it */
        free(m);
        s->not_reading = 1;
    } else {
        *s->out_tail = m;
        s->out_tail = &m->next;
        s->nout++;
        s->nout_bytes += m->len;
    }
    pthread_mutex_unlock(&srv->lock);
    lws_cancel_service(srv->lws);
}

void sc_srv_queue_frame(session *s, sc_msg *m)
{
    sc_server *srv = s->srv;
    if (!m)
        return;
    pthread_mutex_lock(&srv->lock);
    if (s->wsi)
        sc_srv_flow_queued(s, s->frame, m);
    free(s->frame);   /* latest wins: an unsent older frame is dropped */
    s->frame = s->wsi ? m : NULL;
    if (!s->wsi)
        free(m);
    pthread_mutex_unlock(&srv->lock);
    lws_cancel_service(srv->lws);
}

void sc_srv_send_json(session *s, json_t *o)
{
    char *text;
    if (!o)
        return;
    text = json_dumps(o, JSON_COMPACT);   /* reals exact (%.17g) */
    json_decref(o);
    if (!text)
        return;
    sc_srv_queue_msg(s, sc_srv_msg_new(text, strlen(text), 0));
    free(text);
}

void sc_srv_send_error(session *s, const char *code, json_t *id,
                       const char *fmt, ...)
{
    char msg[SC_MSG_MAX + 256];
    va_list ap;
    json_t *o;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    o = json_pack("{s:s, s:s, s:s}", "type", "error", "code", code,
                  "message", msg);
    if (!o) /* a message that is not UTF-8 (a hostile name echoed back) */
        o = json_pack("{s:s, s:s, s:s}", "type", "error", "code", code,
                      "message", "(message not UTF-8)");
    if (o && id)
        json_object_set(o, "id", id);
    sc_srv_send_json(s, o);
}

/* ---- jobs and the ready queue ------------------------------------------ */

void job_discard(job *j)
{
    if (j && j->kind == JOB_UPLOADED && j->path)
        unlink(j->path);
    job_free(j);
}

void job_free(job *j)
{
    if (!j)
        return;
    json_decref(j->msg);
    free(j->path);
    free(j->name);
    free(j->raw);
    free(j);
}

void sc_srv_make_ready(session *s)
{
    sc_server *srv = s->srv;
    if (s->queued || !s->wsi)
        return;
    s->queued = 1;
    s->refs++;
    s->next_ready = NULL;
    *srv->ready_tail = s;
    srv->ready_tail = &s->next_ready;
    pthread_cond_signal(&srv->wake);
}

void sc_srv_add_job(session *s, job *j)
{
    sc_server *srv = s->srv;
    j->t = sc_now_ns();
    pthread_mutex_lock(&srv->lock);
    j->next = NULL;
    *s->jobs_tail = j;
    s->jobs_tail = &j->next;
    sc_srv_make_ready(s);
    pthread_mutex_unlock(&srv->lock);
}

void sc_srv_session_unref(session *s)
{
    sc_server *srv = s->srv;
    if (--s->refs > 0)
        return;
    for (session **p = &srv->all; *p; p = &(*p)->next_all)
        if (*p == s) {
            *p = s->next_all;
            break;
        }
    srv->nsessions--;
    for (job *j = s->jobs; j;) {
        job *n = j->next;
        job_discard(j);
        j = n;
    }
    msgs_free(s->out);
    free(s->frame);
    sc_session_fini(s);   /* worker-owned state; the volume ref under lock */
    free(s);
#ifdef __GLIBC__
    /* glibc keeps freed frames and volumes in the workers' arenas (its
     * mmap threshold grows with each large free): without this the server
     * stays at its peak after clients leave.  A session's end is rare next
     * to its frames; the trim costs about a millisecond. */
    malloc_trim(0);
#endif
}


/* Waits for a session with work or a still frame due; NULL when stopping.
 * Returns with the session's jobs still attached (the worker takes them). */
session *sc_srv_next_ready(sc_server *srv)
{
    pthread_mutex_lock(&srv->lock);
    for (;;) {
        session *s;
        uint64_t soonest = 0, t = sc_now_ns();
        if (srv->stopping) {
            pthread_mutex_unlock(&srv->lock);
            return NULL;
        }
        if ((s = srv->ready)) {
            srv->ready = s->next_ready;
            if (!srv->ready)
                srv->ready_tail = &srv->ready;
            pthread_mutex_unlock(&srv->lock);
            return s;
        }
        for (session *x = srv->all; x; x = x->next_all) {
            uint64_t ack_due;
            if (x->queued || !x->wsi)
                continue;
            if ((ack_due = sc_srv_flow_deadline(x)) && ack_due <= t) {
                /* a frame waits behind an ack that does not come */
                sc_srv_flow_expire(x);
                sc_srv_make_ready(x);
                soonest = 0;
                break;
            }
            if (ack_due && (!soonest || ack_due < soonest))
                soonest = ack_due;
            if (x->still_at) {
                if (x->still_at <= t) {
                    sc_srv_make_ready(x);
                    soonest = 0;
                    break;
                }
                if (!soonest || x->still_at < soonest)
                    soonest = x->still_at;
            }
        }
        if (srv->ready)
            continue;
        if (soonest) {
            struct timespec ts;
            clock_gettime(CLOCK_MONOTONIC, &ts);
            uint64_t wait = soonest - t;
            ts.tv_sec += (time_t)(wait / 1000000000u);
            ts.tv_nsec += (long)(wait % 1000000000u);
            if (ts.tv_nsec >= 1000000000L) {
                ts.tv_sec++;
                ts.tv_nsec -= 1000000000L;
            }
            pthread_cond_timedwait(&srv->wake, &srv->lock, &ts);
        } else {
            pthread_cond_wait(&srv->wake, &srv->lock);
        }
    }
}

/* The worker is done with s: requeue it if more work came meanwhile. */
void sc_srv_done(session *s)
{
    sc_server *srv = s->srv;
    pthread_mutex_lock(&srv->lock);
    s->queued = 0;
    if (s->jobs)
        sc_srv_make_ready(s);
    sc_srv_session_unref(s);
    pthread_mutex_unlock(&srv->lock);
}

/* ---- connections that have not finished a request ---------------------- */

/* A stranger (no token) must not be able to keep real clients out by
 * opening connections and sending nothing, or a request a byte at a time
 * (docs/protocol.md, "Limits").  Every accepted connection is "pending"
 * until it has sent a complete request that carries the token; then it is
 * a user's.  A pending connection
 * - is cut SC_HEADER_TIMEOUT_S after it was accepted: by its own timer,
 *   which also counts the TLS handshake and a wait for a header table
 *   (lws's timeout_secs_ah_idle, set to the same, does neither: with TLS,
 *   lws 4.1 lets a connection idle timeout_secs after its handshake);
 * - is one of at most srv->max_pending: one more accepted cuts the oldest
 *   pending one, so the newest connection, a real client's, always gets
 *   its turn and strangers never hold more file descriptors than that.
 * A request without the token is answered 403 and the connection closed
 * (no keep-alive), so a stranger's connection never stops being pending.
 * Nodes come from a fixed array; wsi's opaque user data points at its node
 * (or at pend_evicted once it has been cut). */
#define SC_HEADER_TIMEOUT_S 3
#define SC_MAX_PENDING 2048   /* most pending connections at once */
#define SC_FD_WANT 8192       /* soft RLIMIT_NOFILE raised to this if allowed */
#define SC_FD_RESERVE 64      /* descriptors kept for everything else */

typedef struct sc_pending {
    struct lws *wsi;
    struct sc_pending *prev, *next;   /* oldest first */
} sc_pending;

static char pend_evicted;   /* opaque user data of a connection being cut */

/* The soft limit on open files, raised towards SC_FD_WANT if the hard limit
 * allows; how many pending connections that leaves room for. */
static int pending_limit(int max_sessions)
{
    struct rlimit rl;
    long fds = 1024, n;
    if (!getrlimit(RLIMIT_NOFILE, &rl)) {
        if (rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur < SC_FD_WANT &&
            rl.rlim_max > rl.rlim_cur) {
            struct rlimit up = rl;
            up.rlim_cur = rl.rlim_max == RLIM_INFINITY || rl.rlim_max > SC_FD_WANT
                              ? SC_FD_WANT : rl.rlim_max;
            if (!setrlimit(RLIMIT_NOFILE, &up))
                rl = up;
        }
        fds = rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur > LONG_MAX / 2
                  ? LONG_MAX / 2 : (long)rl.rlim_cur;
    }
    /* half of what is left after the reserve and the sessions: the rest is
     * for the users' HTTP connections, volume files and uploads */
    n = (fds - SC_FD_RESERVE - max_sessions) / 2;
    return n > SC_MAX_PENDING ? SC_MAX_PENDING : n < 8 ? 8 : (int)n;
}

static int pending_init(sc_server *srv)
{
    srv->max_pending = pending_limit(srv->opt.max_sessions);
    srv->pend_nodes = sc_calloc((size_t)srv->max_pending, sizeof *srv->pend_nodes);
    if (!srv->pend_nodes)
        return -1;
    for (int i = 0; i < srv->max_pending; i++)
        srv->pend_nodes[i].next = i + 1 < srv->max_pending ? &srv->pend_nodes[i + 1]
                                                           : NULL;
    srv->pend_free = srv->pend_nodes;
    return 0;
}

/* wsi's node, or NULL (not pending, or not a connection of ours). */
static sc_pending *pending_of(sc_server *srv, struct lws *wsi)
{
    uintptr_t a = (uintptr_t)lws_get_opaque_user_data(wsi), base;
    sc_pending *p;
    if (!srv || !srv->pend_nodes)
        return NULL;
    base = (uintptr_t)srv->pend_nodes;
    if (a < base || a >= base + (size_t)srv->max_pending * sizeof *p ||
        (a - base) % sizeof *p)
        return NULL;
    p = (sc_pending *)a;
    return p->wsi == wsi ? p : NULL;
}

/* Takes p off the list; the connection is no longer pending. */
static void pending_unlink(sc_server *srv, sc_pending *p, void *mark)
{
    if (p->prev)
        p->prev->next = p->next;
    else
        srv->pend_head = p->next;
    if (p->next)
        p->next->prev = p->prev;
    else
        srv->pend_tail = p->prev;
    lws_set_opaque_user_data(p->wsi, mark);
    p->wsi = NULL;
    p->prev = NULL;
    p->next = srv->pend_free;
    srv->pend_free = p;
    srv->npending--;
}

/* A connection was accepted (LWS_CALLBACK_SERVER_NEW_CLIENT_INSTANTIATED). */
static void pending_add(sc_server *srv, struct lws *wsi)
{
    sc_pending *p;
    if (!srv || !srv->pend_nodes)
        return;
    if (!srv->pend_free) {
        /* full: the oldest pending connection goes (at its timer, now) */
        sc_pending *old = srv->pend_head;
        struct lws *victim = old->wsi;
        pending_unlink(srv, old, &pend_evicted);
        lws_set_timer_usecs(victim, 1);
        lws_set_timeout(victim, PENDING_TIMEOUT_USER_OK, LWS_TO_KILL_ASYNC);
    }
    p = srv->pend_free;
    srv->pend_free = p->next;
    p->wsi = wsi;
    p->next = NULL;
    p->prev = srv->pend_tail;
    if (srv->pend_tail)
        srv->pend_tail->next = p;
    else
        srv->pend_head = p;
    srv->pend_tail = p;
    srv->npending++;
    lws_set_opaque_user_data(wsi, p);
    lws_set_timer_usecs(wsi, (lws_usec_t)SC_HEADER_TIMEOUT_S * LWS_USEC_PER_SEC);
}

/* wsi sent a complete request with the token: it is a user's connection.
 * -1 if it was cut meanwhile (the caller closes it). */
static int pending_done(sc_server *srv, struct lws *wsi)
{
    struct lws *nwsi = lws_get_network_wsi(wsi);   /* h2: the connection */
    sc_pending *p;
    if (!nwsi)
        nwsi = wsi;
    if (lws_get_opaque_user_data(nwsi) == (void *)&pend_evicted)
        return -1;
    if ((p = pending_of(srv, nwsi))) {
        pending_unlink(srv, p, NULL);
        /* lws 4.1.6 runs the timer at once instead of cancelling it: the
         * callback then finds the connection no longer pending */
        lws_set_timer_usecs(nwsi, LWS_SET_TIMER_USEC_CANCEL);
    }
    return 0;
}

/* LWS_CALLBACK_TIMER: 1 if the connection is to be closed (still pending
 * at its deadline, or cut to make room). */
static int pending_expired(sc_server *srv, struct lws *wsi)
{
    sc_pending *p;
    if (lws_get_opaque_user_data(wsi) == (void *)&pend_evicted)
        return 1;
    if ((p = pending_of(srv, wsi))) {
        pending_unlink(srv, p, &pend_evicted);
        return 1;
    }
    return 0;
}

/* LWS_CALLBACK_WSI_DESTROY */
static void pending_gone(sc_server *srv, struct lws *wsi)
{
    sc_pending *p = pending_of(srv, wsi);
    if (p)
        pending_unlink(srv, p, NULL);
    else if (lws_get_opaque_user_data(wsi) == (void *)&pend_evicted)
        lws_set_opaque_user_data(wsi, NULL);
}

/* ---- HTTP --------------------------------------------------------------- */

static int token_equal(const char *a, const char *b)
{
    size_t n = strlen(a), m = strlen(b);
    unsigned diff = (unsigned)(n ^ m);
    for (size_t i = 0; i < n; i++)
        diff |= (unsigned char)a[i] ^ (unsigned char)b[i % (m ? m : 1)];
    return diff == 0 && m > 0;
}

/* The token from the query (?token=) or the cookie; 1 if it is right. */
static int token_ok(struct lws *wsi, sc_server *srv, int *from_query)
{
    char buf[512];
    *from_query = 0;
    if (lws_get_urlarg_by_name(wsi, "token=", buf, sizeof buf) &&
        token_equal(buf + 6, srv->token)) {
        *from_query = 1;
        return 1;
    }
    if (lws_hdr_copy(wsi, buf, sizeof buf, WSI_TOKEN_HTTP_COOKIE) > 0) {
        char *p = buf;
        while ((p = strstr(p, "shearcast_token="))) {
            char *v = p + 16, *e = v;
            while (*e && *e != ';' && *e != ' ')
                e++;
            char save = *e;
            *e = '\0';
            int ok = token_equal(v, srv->token);
            *e = save;
            if (ok)
                return 1;
            p = v;
        }
    }
    return 0;
}

static const char *mime_of(const char *path)
{
    static const struct { const char *ext, *mime; } m[] = {
        {".html", "text/html; charset=utf-8"},
        {".js", "text/javascript; charset=utf-8"},
        {".mjs", "text/javascript; charset=utf-8"},
        {".css", "text/css; charset=utf-8"},
        {".json", "application/json"},
        {".png", "image/png"},
        {".svg", "image/svg+xml"},
        {".ico", "image/x-icon"},
        {".txt", "text/plain; charset=utf-8"},
    };
    const char *dot = strrchr(path, '.');
    for (size_t i = 0; dot && i < sizeof m / sizeof m[0]; i++)
        if (!strcmp(dot, m[i].ext))
            return m[i].mime;
    return NULL;
}

static int http_done(struct lws *wsi)
{
    return lws_http_transaction_completed(wsi) ? -1 : 0;
}

static int http_status(struct lws *wsi, unsigned code, const char *text)
{
    lws_return_http_status(wsi, code, text);
    return http_done(wsi);
}

static int serve_http(struct lws *wsi, sc_server *srv, const char *uri)
{
    char rel[1024], path[PATH_MAX + 1100], real[PATH_MAX];
    unsigned char headers[1024], *p = headers, *end = headers + sizeof headers;
    const char *mime;
    struct stat st;
    int from_query, n;

    if (!token_ok(wsi, srv, &from_query)) {
        /* and no keep-alive: a stranger's connection ends here */
        lws_return_http_status(wsi, HTTP_STATUS_FORBIDDEN,
                               "shearcast: a valid token is required: open the "
                               "URL that shearcast serve printed");
        return -1;
    }
    if (pending_done(srv, wsi))
        return -1;
    if (!uri || uri[0] != '/' || strlen(uri) >= sizeof rel)
        return http_status(wsi, HTTP_STATUS_BAD_REQUEST, "bad path");
    snprintf(rel, sizeof rel, "%s", strcmp(uri, "/") ? uri + 1 : "index.html");
    if (strstr(rel, "..") || strchr(rel, '\\') || rel[0] == '/')
        return http_status(wsi, HTTP_STATUS_FORBIDDEN, "bad path");
    snprintf(path, sizeof path, "%s/%s", srv->web_real, rel);
    if (!realpath(path, real) || strncmp(real, srv->web_real, strlen(srv->web_real)) ||
        stat(real, &st) || !S_ISREG(st.st_mode) || !(mime = mime_of(real)))
        return http_status(wsi, HTTP_STATUS_NOT_FOUND, "not found");
    if (from_query) {
        char cookie[300];
        snprintf(cookie, sizeof cookie,
                 "shearcast_token=%s; Path=/; HttpOnly; SameSite=Strict",
                 srv->token);
        if (lws_add_http_header_by_name(wsi, (const unsigned char *)"set-cookie:",
                                        (const unsigned char *)cookie,
                                        (int)strlen(cookie), &p, end))
            return -1;
    }
    if (lws_add_http_header_by_name(wsi, (const unsigned char *)"cache-control:",
                                    (const unsigned char *)"no-cache", 8, &p, end) ||
        lws_add_http_header_by_name(wsi, (const unsigned char *)"x-content-type-options:",
                                    (const unsigned char *)"nosniff", 7, &p, end))
        return -1;
    n = lws_serve_http_file(wsi, real, mime, (const char *)headers,
                            (int)(p - headers));
    if (n < 0 || (n > 0 && lws_http_transaction_completed(wsi)))
        return -1;
    return 0;
}

/* ---- WebSocket ---------------------------------------------------------- */

session *sc_srv_session_new(sc_server *srv, struct lws *wsi)
{
    session *s = sc_calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->srv = srv;
    s->wsi = wsi;
    s->refs = 1;
    s->jobs_tail = &s->jobs;
    s->out_tail = &s->out;
    if (sc_session_init(s)) {
        free(s);
        return NULL;
    }
    pthread_mutex_lock(&srv->lock);
    s->id = ++srv->next_id;
    s->next_all = srv->all;
    srv->all = s;
    srv->nsessions++;
    s->reject = srv->nsessions > srv->opt.max_sessions;
    pthread_mutex_unlock(&srv->lock);
    return s;
}

void sc_srv_session_closed(session *s)
{
    sc_server *srv = s->srv;
    sc_session_cancel_upload(s);
    free(s->rx);
    s->rx = NULL;
    pthread_mutex_lock(&srv->lock);
    s->wsi = NULL;
    sc_srv_session_unref(s);   /* a worker may still hold it */
    pthread_mutex_unlock(&srv->lock);
}

sc_msg *sc_srv_next_out(session *s)
{
    sc_msg *m;
    if ((m = s->out)) {
        s->out = m->next;
        if (!s->out)
            s->out_tail = &s->out;
        s->nout--;
        s->nout_bytes -= m->len;
        m->next = NULL;
    } else if ((m = s->frame)) {
        s->frame = NULL;
        sc_srv_flow_sent(s, m, sc_now_ns());
    }
    return m;
}

static int on_writable(struct lws *wsi, session *s)
{
    sc_server *srv = s->srv;
    sc_msg *m;
    int more;
    pthread_mutex_lock(&srv->lock);
    m = sc_srv_next_out(s);
    more = s->out || s->frame;
    pthread_mutex_unlock(&srv->lock);
    if (m) {
        int n = lws_write(wsi, m->buf + LWS_PRE, m->len,
                          m->binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT);
        free(m);
        if (n < 0)
            return -1;
    }
    if (more) {
        lws_callback_on_writable(wsi);
        return 0;
    }
    if (s->reject || s->closing) {
        static const char why_busy[] = "server busy";
        static const char why_down[] = "server shutting down";
        static const char why_lost[] = "an MPI rank was lost";
        if (s->reject)
            lws_close_reason(wsi, LWS_CLOSE_STATUS_POLICY_VIOLATION,
                             (unsigned char *)why_busy, sizeof why_busy - 1);
        else if (s->srv->mpi_lost)
            lws_close_reason(wsi, LWS_CLOSE_STATUS_UNEXPECTED_CONDITION,
                             (unsigned char *)why_lost, sizeof why_lost - 1);
        else
            lws_close_reason(wsi, LWS_CLOSE_STATUS_GOINGAWAY,
                             (unsigned char *)why_down, sizeof why_down - 1);
        return -1;   /* lws sends the close frame with that reason */
    }
    return 0;
}

static void on_receive(session *s, struct lws *wsi, const void *in, size_t len)
{
    sc_server *srv = s->srv;
    int binary = lws_frame_is_binary(wsi);
    size_t limit = binary ? SC_UPLOAD_CHUNK : srv->opt.max_message;
    if (lws_is_first_fragment(wsi)) {
        s->rx_len = 0;
        s->rx_overflow = 0;
        s->rx_binary = binary;
    }
    if (!s->rx_overflow) {
        if (s->rx_len + len > limit) {
            s->rx_overflow = 1;
        } else {
            if (sc_reserve(&s->rx, &s->rx_cap, s->rx_len + len + 1, 4096)) {
                s->rx_overflow = 1;
                goto check_final;
            }
            memcpy(s->rx + s->rx_len, in, len);
            s->rx_len += len;
        }
    }
check_final:
    if (!lws_is_final_fragment(wsi) || lws_remaining_packet_payload(wsi))
        return;
    if (s->reject)
        return;
    if (s->rx_overflow) {
        if (s->rx_binary)
            sc_session_cancel_upload(s);
        sc_srv_send_error(s, "too_large", NULL,
                          "%s message over the limit of %zu bytes%s",
                          s->rx_binary ? "binary" : "text", limit,
                          s->rx_binary ? " (the upload is cancelled)" : "");
    } else if (s->rx_binary) {
        sc_session_binary(s, s->rx, s->rx_len);
    } else {
        s->rx[s->rx_len] = '\0';
        sc_session_text(s, (const char *)s->rx, s->rx_len);
    }
    s->rx_len = 0;
    /* do not keep a megabyte per idle session */
    if (s->rx_cap > 65536) {
        free(s->rx);
        s->rx = NULL;
        s->rx_cap = 0;
    }
}

static int callback(struct lws *wsi, enum lws_callback_reasons reason,
                    void *user, void *in, size_t len)
{
    struct lws_context *lc = lws_get_context(wsi);
    sc_server *srv = lc ? lws_context_user(lc) : NULL;
    pss *ps = user;
    int from_query;

    switch (reason) {
    case LWS_CALLBACK_HTTP:
        return serve_http(wsi, srv, in);
    case LWS_CALLBACK_HTTP_FILE_COMPLETION:
        return http_done(wsi);
    case LWS_CALLBACK_HTTP_CONFIRM_UPGRADE:
        /* refused before any work: a 403 answer, no WebSocket */
        if (srv->stop) {
            lws_return_http_status(wsi, HTTP_STATUS_SERVICE_UNAVAILABLE,
                                   "shutting down");
            return 1;
        }
        if (!token_ok(wsi, srv, &from_query)) {
            lws_return_http_status(wsi, HTTP_STATUS_FORBIDDEN,
                                   "shearcast: a valid token is required");
            return 1;
        }
        return pending_done(srv, wsi) ? 1 : 0;
    case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION:
        /* the same check again, should an upgrade bypass the one above */
        return srv->stop || !token_ok(wsi, srv, &from_query) ||
               pending_done(srv, wsi);
    case LWS_CALLBACK_SERVER_NEW_CLIENT_INSTANTIATED:
        pending_add(srv, wsi);
        break;
    case LWS_CALLBACK_TIMER:
        if (pending_expired(srv, wsi))
            return -1;   /* no complete request in time, or cut for room */
        break;
    case LWS_CALLBACK_WSI_DESTROY:
        pending_gone(srv, wsi);
        break;
    case LWS_CALLBACK_ESTABLISHED:
        ps->s = sc_srv_session_new(srv, wsi);
        if (!ps->s)
            return -1;
        if (ps->s->reject) {
            sc_srv_send_error(ps->s, "busy", NULL,
                              "the server is at its limit of %d sessions; "
                              "try again later", srv->opt.max_sessions);
        } else {
            sc_srv_send_json(ps->s, sc_session_hello(ps->s));
            if (srv->opt.open) {
                /* the session starts with the server's volume */
                json_t *m = json_pack("{s:s, s:s}", "type", "open", "name",
                                      srv->opt.open);
                if (m && srv->opt.open_raw)
                    json_object_set_new(m, "raw", json_string(srv->opt.open_raw));
                if (m) {
                    char *t = json_dumps(m, JSON_COMPACT);
                    if (t)
                        sc_session_text(ps->s, t, strlen(t));
                    free(t);
                    json_decref(m);
                }
            }
        }
        lws_callback_on_writable(wsi);
        break;
    case LWS_CALLBACK_RECEIVE:
        if (ps && ps->s)
            on_receive(ps->s, wsi, in, len);
        break;
    case LWS_CALLBACK_SERVER_WRITEABLE:
        if (ps && ps->s)
            return on_writable(wsi, ps->s);
        break;
    case LWS_CALLBACK_CLOSED:
        if (ps && ps->s) {
            sc_srv_session_closed(ps->s);
            ps->s = NULL;
        }
        break;
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
        if (!srv)
            break;
        pthread_mutex_lock(&srv->lock);
        for (session *s = srv->all; s; s = s->next_all)
            if (s->wsi && s->not_reading)
                /* its messages overflowed SC_MAX_OUT_*: cut it (it may
                 * never become writable again) */
                lws_set_timeout(s->wsi, PENDING_TIMEOUT_USER_OK, LWS_TO_KILL_ASYNC);
            else if (s->wsi && (s->out || s->frame || s->closing))
                lws_callback_on_writable(s->wsi);
        pthread_mutex_unlock(&srv->lock);
        break;
    default:
        break;
    }
    return 0;
}

static const struct lws_protocols protocols[] = {
    {SC_PROTOCOL_NAME, callback, sizeof(pss), 65536, 0, NULL, 0},
    {NULL, NULL, 0, 0, 0, NULL, 0},
};

/* Keep-alive: a ping after 30 s without traffic, hang up after 60 s. */
static const lws_retry_bo_t retry = {
    .secs_since_valid_ping = 30,
    .secs_since_valid_hangup = 60,
};

/* ---- life cycle --------------------------------------------------------- */

static void quiet_log(int level, const char *line)
{
    (void)level;
    (void)line;   /* the library never prints */
}

void sc_srv_quiet_lws(void)
{
    lws_set_log_level(LLL_ERR | LLL_WARN, quiet_log);
}

int sc_srv_data_dir(sc_context *ctx, sc_server *srv)
{
    struct stat st;
    if (!srv->opt.data_dir)
        return SC_OK;
    if (!realpath(srv->opt.data_dir, srv->data_real) ||
        stat(srv->data_real, &st) || !S_ISDIR(st.st_mode)) {
        srv->data_real[0] = '\0';
        return sc_error(ctx, SC_EIO, "--data %s: not a directory", srv->opt.data_dir);
    }
    return SC_OK;
}

static int random_token(sc_context *ctx, char *out)
{
    unsigned char r[16];
    size_t got = 0;
    while (got < sizeof r) {
        ssize_t n = getrandom(r + got, sizeof r - got, 0);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return sc_error(ctx, SC_EINTERNAL, "cannot make a token: getrandom: %s",
                            strerror(errno));
        }
        got += (size_t)n;
    }
    for (size_t i = 0; i < sizeof r; i++)
        sprintf(out + 2 * i, "%02x", r[i]);
    return SC_OK;
}

static int is_loopback(const char *addr)
{
    return !strcmp(addr, "127.0.0.1") || !strcmp(addr, "localhost") ||
           !strcmp(addr, "::1") || !strncmp(addr, "127.", 4);
}

sc_server *sc_srv_alloc(sc_context *ctx, const sc_server_options *opt)
{
    sc_server *srv = sc_calloc(1, sizeof *srv);
    if (!srv) {
        sc_error(ctx, SC_ENOMEM, "server: out of memory");
        return NULL;
    }
    srv->opt = *opt;
    if (!srv->opt.listen)
        srv->opt.listen = "127.0.0.1";
    if (srv->opt.max_sessions <= 0)
        srv->opt.max_sessions = 32;
    if (!srv->opt.max_message)
        srv->opt.max_message = (size_t)1 << 20;
    if (!srv->opt.max_upload)
        srv->opt.max_upload = sc_default_max_bytes();
    if (!srv->opt.max_volume)
        srv->opt.max_volume = sc_default_max_bytes();
    if (srv->opt.workers <= 0)
        srv->opt.workers = 1;
    if (srv->opt.still_ms <= 0)
        srv->opt.still_ms = 250;
    pthread_mutex_init(&srv->lock, NULL);
    {
        pthread_condattr_t ca;   /* sc_srv_next_ready waits on this clock */
        pthread_condattr_init(&ca);
        pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
        pthread_cond_init(&srv->wake, &ca);
        pthread_condattr_destroy(&ca);
    }
    srv->ready_tail = &srv->ready;
    return srv;
}

int sc_srv_uploads_and_hello(sc_context *ctx, sc_server *srv)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(srv->tmpdir, sizeof srv->tmpdir, "%s/shearcast-XXXXXX",
             tmp && tmp[0] ? tmp : "/tmp");
    if (!mkdtemp(srv->tmpdir)) {
        int rc = sc_error(ctx, SC_EIO, "%s: cannot make the upload directory: %s",
                          srv->tmpdir, strerror(errno));
        srv->tmpdir[0] = '\0';
        return rc;
    }
    if (!(srv->hello_fixed = sc_srv_hello_fixed(ctx, srv)))
        return ctx && ctx->code ? ctx->code : SC_ENOMEM;
    return SC_OK;
}

int sc_server_create(sc_context *ctx, const sc_server_options *opt,
                     sc_server **out)
{
    struct lws_context_creation_info info;
    sc_server *srv;
    const char *web;
    int rc;

    if (!(srv = *out = sc_srv_alloc(ctx, opt)))
        return SC_ENOMEM;   /* sc_server_destroy cleans up from here on */

    if (opt->port < 0 || opt->port > 65535) {
        rc = sc_error(ctx, SC_EINVAL, "--port %d: expected 0..65535", opt->port);
        goto fail;
    }
    if (opt->token) {
        size_t n = strlen(opt->token);
        if (n < 1 || n >= sizeof srv->token) {
            rc = sc_error(ctx, SC_EINVAL, "--token: expected 1..%zu characters",
                          sizeof srv->token - 1);
            goto fail;
        }
        for (size_t i = 0; i < n; i++) {
            char c = opt->token[i];
            if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') ||
                  (c >= 'A' && c <= 'Z') || c == '-' || c == '_' || c == '.')) {
                rc = sc_error(ctx, SC_EINVAL, "--token: only letters, digits "
                              "and - _ . are allowed (it goes into URLs and "
                              "cookies)");
                goto fail;
            }
        }
        if (!is_loopback(srv->opt.listen) && n < 16) {
            rc = sc_error(ctx, SC_EINVAL, "--token: at least 16 characters "
                          "when listening beyond loopback (--listen %s)",
                          srv->opt.listen);
            goto fail;
        }
        strcpy(srv->token, opt->token);
    } else if ((rc = random_token(ctx, srv->token))) {
        goto fail;
    }
    if ((rc = sc_srv_data_dir(ctx, srv)) != SC_OK)
        goto fail;
    web = opt->web_dir ? opt->web_dir : SC_WEB_DIR;
    if (!realpath(web, srv->web_real)) {
        rc = sc_error(ctx, SC_EIO, "--web %s: %s", web, strerror(errno));
        goto fail;
    }
    if ((!opt->cert) != (!opt->key)) {
        rc = sc_error(ctx, SC_EINVAL, "TLS needs both --cert and --key");
        goto fail;
    }
    if ((rc = sc_srv_uploads_and_hello(ctx, srv)) != SC_OK)
        goto fail;

    if (pending_init(srv)) {   /* before lws reads the file limit */
        rc = sc_error(ctx, SC_ENOMEM, "server: out of memory");
        goto fail;
    }
    sc_srv_quiet_lws();
    memset(&info, 0, sizeof info);
    info.port = opt->port;   /* 0: the system picks one */
    info.iface = srv->opt.listen;
    info.protocols = protocols;
    info.user = srv;
    /* no LWS_SERVER_OPTION_VALIDATE_UTF8: lws would close the connection;
     * jansson rejects bad UTF-8 as bad_json and the session goes on */
    info.options = LWS_SERVER_OPTION_DISABLE_IPV6;
    info.retry_and_idle_policy = &retry;
    info.timeout_secs = 20;
    /* every pending connection holds a header table (4 KiB): room for all
     * of them and for the users' requests in progress; lws's own limit on
     * holding one without finishing the headers is the pending timeout */
    info.max_http_header_pool = (unsigned short)(srv->max_pending + 256);
    info.timeout_secs_ah_idle = SC_HEADER_TIMEOUT_S;
    info.pt_serv_buf_size = 65536;
    if (opt->cert) {
        info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
        info.ssl_cert_filepath = opt->cert;
        info.ssl_private_key_filepath = opt->key;
    }
    srv->lws = lws_create_context(&info);
    if (!srv->lws) {
        rc = sc_error(ctx, SC_EIO, "cannot listen on %s:%d (address in use, "
                      "not an address of this machine, or a bad --cert/--key)",
                      srv->opt.listen, opt->port);
        goto fail;
    }
    {
        struct lws_vhost *vh = lws_get_vhost_by_name(srv->lws, "default");
        srv->port = vh ? lws_get_vhost_port(vh) : opt->port;
        if (srv->port <= 0) {
            rc = sc_error(ctx, SC_EIO, "cannot listen on %s:%d", srv->opt.listen,
                          opt->port);
            goto fail;
        }
    }
    snprintf(srv->url, sizeof srv->url, "%s://%s:%d/?token=%s",
             opt->cert ? "https" : "http", srv->opt.listen, srv->port, srv->token);

    srv->workers = sc_calloc((size_t)srv->opt.workers, sizeof *srv->workers);
    if (!srv->workers) {
        rc = sc_error(ctx, SC_ENOMEM, "server: out of memory");
        goto fail;
    }
    if (srv->opt.mpi) {
        const sc_engine_class *ec = sc_engine_class_get(srv->opt.engine);
        if (!ec || !(ec->flags & SC_ENGINE_DISTRIBUTED)) {
            char names[160];
            sc_engine_list(SC_ENGINE_DISTRIBUTED, 0, names, sizeof names);
            rc = sc_error(ctx, SC_EINVAL, "serve under MPI: the engine must be "
                          "%s (not %s)", names, sc_engine_name(srv->opt.engine));
            goto fail;
        }
        srv->opt.workers = 1;   /* sc_server_work is the one */
        return SC_OK;
    }
    for (int i = 0; i < srv->opt.workers; i++) {
        if (pthread_create(&srv->workers[i], NULL, sc_worker_main, srv)) {
            rc = sc_error(ctx, SC_EINTERNAL, "server: cannot start a render worker");
            goto fail;
        }
        srv->nworkers++;
    }
    return SC_OK;
fail:
    sc_server_destroy(out);
    return rc;
}

int sc_server_port(const sc_server *s)
{
    return s->port;
}

const char *sc_server_url(const sc_server *s)
{
    return s->url;
}

void sc_server_stop(sc_server *s)
{
    if (!s)
        return;
    s->stop = 1;
    if (s->lws)
        lws_cancel_service(s->lws);
}

static void stop_workers(sc_server *srv)
{
    pthread_mutex_lock(&srv->lock);
    srv->stopping = 1;
    pthread_cond_broadcast(&srv->wake);
    pthread_mutex_unlock(&srv->lock);
    for (int i = 0; i < srv->nworkers; i++)
        pthread_join(srv->workers[i], NULL);
    srv->nworkers = 0;
}

int sc_server_run(sc_context *ctx, sc_server *srv)
{
    uint64_t deadline;
    while (!srv->stop)
        if (lws_service(srv->lws, 0) < 0)
            break;
    /* the frames in progress finish; then every client gets a close frame */
    stop_workers(srv);
    if (srv->opt.mpi) {
        /* rank 0's worker (sc_server_work, another thread) checks the
         * ranks and may have an error for every client: wait for it, up to
         * the launcher's grace (under OpenMPI its SIGKILL follows a SIGTERM
         * in a second) or, after a lost rank, its message */
        deadline = sc_now_ns() + 3000000000ull;
        while (!srv->mpi_done && sc_now_ns() < deadline)
            if (lws_service(srv->lws, 0) < 0)
                break;
    }
    pthread_mutex_lock(&srv->lock);
    for (session *s = srv->all; s; s = s->next_all)
        s->closing = 1;
    pthread_mutex_unlock(&srv->lock);
    lws_cancel_service(srv->lws);
    deadline = sc_now_ns() + 2000000000ull;
    for (;;) {
        int open;
        pthread_mutex_lock(&srv->lock);
        open = 0;
        for (session *s = srv->all; s; s = s->next_all)
            open += s->wsi != NULL;
        pthread_mutex_unlock(&srv->lock);
        if (!open || sc_now_ns() > deadline)
            break;
        lws_cancel_service(srv->lws);
        if (lws_service(srv->lws, 0) < 0)
            break;
    }
    (void)ctx;
    return SC_OK;
}

static void remove_tmpdir(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    if (d) {
        while ((e = readdir(d))) {
            char p[PATH_MAX + 300];
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
                continue;
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            unlink(p);
        }
        closedir(d);
    }
    rmdir(dir);
}

void sc_server_destroy(sc_server **sp)
{
    sc_server *srv;
    if (!sp || !(srv = *sp))
        return;
    stop_workers(srv);
    if (srv->lws)
        lws_context_destroy(srv->lws);   /* closes the connections: CLOSED */
    srv->lws = NULL;
    free(srv->pend_nodes);
    srv->pend_nodes = NULL;
    /* sessions whose connection never closed cleanly */
    pthread_mutex_lock(&srv->lock);
    while (srv->all) {
        session *s = srv->all;
        s->wsi = NULL;
        s->refs = 1;
        sc_srv_session_unref(s);
    }
    while (srv->vols) {
        vol_ref *v = srv->vols;
        srv->vols = v->next;
        sc_srv_vol_free(v);
    }
    pthread_mutex_unlock(&srv->lock);
    if (srv->tmpdir[0])
        remove_tmpdir(srv->tmpdir);
    json_decref(srv->hello_fixed);
    free(srv->workers);
    pthread_cond_destroy(&srv->wake);
    pthread_mutex_destroy(&srv->lock);
    free(srv);
    *sp = NULL;
}
