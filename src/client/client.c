/* src/client: the blocking WebSocket client library (shearcast/client.h).
 *
 * The blocking client: a private libwebsockets context per client, serviced
 * only inside sc_client_send and sc_client_recv (so the caller's thread
 * does all the work, and a timeout is a scheduled lws event). */
#define _DEFAULT_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <libwebsockets.h>
#include <shearcast/client.h>
#include <shearcast/render.h>
#include "core/alloc.h"

typedef struct qmsg {
    struct qmsg *next;
    int binary;
    size_t len;
    unsigned char *data;   /* recv: data; send: LWS_PRE + data */
} qmsg;

enum { C_CONNECTING, C_OPEN, C_CLOSED, C_FAILED };

struct sc_client {
    struct lws_context *lws;
    struct lws *wsi;
    int state;
    char why[512];         /* connection error or close reason */
    int close_code;
    qmsg *in, **in_tail;
    qmsg *out, **out_tail;
    unsigned char *rx;
    size_t rx_len, rx_cap;
    int rx_binary;
    int rx_failed;
    lws_sorted_usec_list_t sul;
    int ticked;
};

static void tick(lws_sorted_usec_list_t *sul)
{
    sc_client *c = lws_container_of(sul, sc_client, sul);
    c->ticked = 1;
}

static int callback(struct lws *wsi, enum lws_callback_reasons reason,
                    void *user, void *in, size_t len)
{
    struct lws_context *lc = lws_get_context(wsi);
    sc_client *c = lc ? lws_context_user(lc) : NULL;
    (void)user;
    if (!c)
        return 0;
    switch (reason) {
    case LWS_CALLBACK_CLIENT_ESTABLISHED:
        c->state = C_OPEN;
        if (c->out)
            lws_callback_on_writable(wsi);
        break;
    case LWS_CALLBACK_CLIENT_CONNECTION_ERROR:
        c->state = C_FAILED;
        snprintf(c->why, sizeof c->why, "%s",
                 in && len ? (const char *)in : "connection failed");
        c->wsi = NULL;
        break;
    case LWS_CALLBACK_WS_PEER_INITIATED_CLOSE:
        if (len >= 2) {
            const unsigned char *p = in;
            c->close_code = (p[0] << 8) | p[1];
            snprintf(c->why, sizeof c->why, "closed by the server (%d %.*s)",
                     c->close_code, (int)(len - 2), (const char *)in + 2);
        }
        break;
    case LWS_CALLBACK_CLIENT_CLOSED:
        if (c->state != C_FAILED)
            c->state = C_CLOSED;
        if (!c->why[0])
            snprintf(c->why, sizeof c->why, "the server closed the connection");
        c->wsi = NULL;
        break;
    case LWS_CALLBACK_CLIENT_RECEIVE: {
        if (lws_is_first_fragment(wsi)) {
            c->rx_len = 0;
            c->rx_failed = 0;
            c->rx_binary = lws_frame_is_binary(wsi);
        }
        if (sc_reserve(&c->rx, &c->rx_cap, c->rx_len + len + 1, 65536)) {
            c->rx_failed = 1;
            break;
        }
        memcpy(c->rx + c->rx_len, in, len);
        c->rx_len += len;
        if (lws_is_final_fragment(wsi) && !lws_remaining_packet_payload(wsi) &&
            !c->rx_failed) {
            qmsg *m = sc_malloc(sizeof *m);
            if (!m)
                break;
            m->next = NULL;
            m->binary = c->rx_binary;
            m->len = c->rx_len;
            c->rx[c->rx_len] = '\0';
            m->data = c->rx;   /* hand the buffer over */
            c->rx = NULL;
            c->rx_cap = c->rx_len = 0;
            *c->in_tail = m;
            c->in_tail = &m->next;
        }
        break;
    }
    case LWS_CALLBACK_CLIENT_WRITEABLE: {
        qmsg *m = c->out;
        if (!m)
            break;
        c->out = m->next;
        if (!c->out)
            c->out_tail = &c->out;
        int n = lws_write(wsi, m->data + LWS_PRE, m->len,
                          m->binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT);
        free(m->data);
        free(m);
        if (n < 0)
            return -1;
        if (c->out)
            lws_callback_on_writable(wsi);
        break;
    }
    default:
        break;
    }
    return 0;
}

static const struct lws_protocols protocols[] = {
    {"shearcast.v1", callback, 0, 65536, 0, NULL, 0},
    {NULL, NULL, 0, 0, 0, NULL, 0},
};

static void quiet_log(int level, const char *line)
{
    (void)level;
    (void)line;
}

/* Services until done(c) or the deadline; 0 when done. */
static int service_until(sc_client *c, uint64_t deadline,
                         int (*done)(const sc_client *))
{
    while (!done(c)) {
        uint64_t now = sc_now_ns();
        if (now >= deadline)
            return -1;
        uint64_t us = (deadline - now) / 1000;
        if (us > 50000)
            us = 50000;
        c->ticked = 0;
        lws_sul_schedule(c->lws, 0, &c->sul, tick, (lws_usec_t)us);
        if (lws_service(c->lws, 0) < 0)
            return -1;
    }
    return 0;
}

static int connected(const sc_client *c)
{
    return c->state != C_CONNECTING;
}

int sc_client_connect(sc_context *ctx, const char *url, int timeout_ms,
                      sc_client **out)
{
    struct lws_context_creation_info info;
    struct lws_client_connect_info ci;
    char buf[1024], host[256], path[768];
    const char *rest, *slash, *q;
    int port = 80, tls = 0;
    sc_client *c;

    *out = NULL;
    if (strlen(url) >= sizeof buf)
        return sc_error(ctx, SC_EINVAL, "URL too long");
    if (!strncmp(url, "http://", 7) || !strncmp(url, "ws://", 5)) {
        rest = strstr(url, "//") + 2;
    } else if (!strncmp(url, "https://", 8) || !strncmp(url, "wss://", 6)) {
        rest = strstr(url, "//") + 2;
        tls = 1;
        port = 443;
    } else {
        return sc_error(ctx, SC_EINVAL, "'%s': expected http://HOST:PORT/?token=T "
                        "(what shearcast serve prints) or ws://...", url);
    }
    slash = strchr(rest, '/');
    {
        size_t hl = slash ? (size_t)(slash - rest) : strlen(rest);
        const char *colon = memchr(rest, ':', hl);
        if (!hl || hl >= sizeof host)
            return sc_error(ctx, SC_EINVAL, "'%s': no host", url);
        memcpy(host, rest, hl);
        host[hl] = '\0';
        if (colon) {
            host[colon - rest] = '\0';
            port = atoi(colon + 1);
            if (port < 1 || port > 65535)
                return sc_error(ctx, SC_EINVAL, "'%s': bad port", url);
        }
    }
    q = slash ? strchr(slash, '?') : NULL;
    snprintf(path, sizeof path, "/ws%s", q ? q : "");

    c = sc_calloc(1, sizeof *c);
    if (!c)
        return sc_error(ctx, SC_ENOMEM, "client: out of memory");
    c->in_tail = &c->in;
    c->out_tail = &c->out;
    lws_set_log_level(LLL_ERR | LLL_WARN, quiet_log);
    memset(&info, 0, sizeof info);
    info.port = CONTEXT_PORT_NO_LISTEN;
    info.protocols = protocols;
    info.user = c;
    info.options = tls ? LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT : 0;
    c->lws = lws_create_context(&info);
    if (!c->lws) {
        free(c);
        return sc_error(ctx, SC_EINTERNAL, "client: cannot start libwebsockets");
    }
    memset(&ci, 0, sizeof ci);
    ci.context = c->lws;
    ci.address = host;
    ci.port = port;
    ci.path = path;
    ci.host = host;
    ci.origin = host;
    ci.protocol = "shearcast.v1";
    ci.ssl_connection = tls ? LCCSCF_USE_SSL | LCCSCF_ALLOW_SELFSIGNED |
                                  LCCSCF_SKIP_SERVER_CERT_HOSTNAME_CHECK
                            : 0;
    ci.pwsi = &c->wsi;
    if (!lws_client_connect_via_info(&ci) && !c->wsi && c->state != C_FAILED) {
        sc_client_destroy(&c);
        return sc_error(ctx, SC_EIO, "%s:%d: cannot connect", host, port);
    }
    if (service_until(c, sc_now_ns() + (uint64_t)timeout_ms * 1000000u, connected) ||
        c->state != C_OPEN) {
        int rc = c->state == C_CONNECTING
                     ? sc_error(ctx, SC_EIO, "%s:%d: cannot connect: no answer "
                                "within %d ms", host, port, timeout_ms)
                     : sc_error(ctx, SC_EIO, "%s:%d: cannot open the WebSocket: "
                                "%s (nothing listening there, or the server "
                                "refused the token)", host, port,
                                c->why[0] ? c->why : "connection refused");
        sc_client_destroy(&c);
        return rc;
    }
    *out = c;
    return SC_OK;
}

void sc_client_destroy(sc_client **cp)
{
    sc_client *c;
    if (!cp || !(c = *cp))
        return;
    if (c->lws) {
        lws_sul_cancel(&c->sul);
        lws_context_destroy(c->lws);
    }
    while (c->in) {
        qmsg *m = c->in;
        c->in = m->next;
        free(m->data);
        free(m);
    }
    while (c->out) {
        qmsg *m = c->out;
        c->out = m->next;
        free(m->data);
        free(m);
    }
    free(c->rx);
    free(c);
    *cp = NULL;
}

static int sent(const sc_client *c)
{
    return !c->out || c->state != C_OPEN;
}

int sc_client_send(sc_context *ctx, sc_client *c, const void *data,
                   size_t len, int binary)
{
    qmsg *m;
    if (c->state != C_OPEN)
        return sc_error(ctx, SC_EIO, "client: not connected (%s)", c->why);
    m = sc_malloc(sizeof *m);
    if (!m || !(m->data = sc_malloc(LWS_PRE + len))) {
        free(m);
        return sc_error(ctx, SC_ENOMEM, "client: out of memory");
    }
    memcpy(m->data + LWS_PRE, data, len);
    m->len = len;
    m->binary = binary;
    m->next = NULL;
    *c->out_tail = m;
    c->out_tail = &m->next;
    lws_callback_on_writable(c->wsi);
    if (service_until(c, sc_now_ns() + 30000000000ull, sent) || c->state != C_OPEN)
        return sc_error(ctx, SC_EIO, "client: cannot send: %s",
                        c->why[0] ? c->why : "timed out");
    return SC_OK;
}

static int has_input(const sc_client *c)
{
    return c->in || c->state != C_OPEN;
}

int sc_client_recv(sc_context *ctx, sc_client *c, int timeout_ms,
                   sc_client_msg *out)
{
    qmsg *m;
    memset(out, 0, sizeof *out);
    if (service_until(c, sc_now_ns() + (uint64_t)timeout_ms * 1000000u, has_input) &&
        !c->in)
        return sc_error(ctx, SC_EIO, "client: no message from the server within "
                        "%d ms", timeout_ms);
    if (!(m = c->in))
        return sc_error(ctx, SC_EIO, "client: %s", c->why[0] ? c->why
                        : "the connection closed");
    c->in = m->next;
    if (!c->in)
        c->in_tail = &c->in;
    out->binary = m->binary;
    out->data = m->data;
    out->len = m->len;
    free(m);
    return SC_OK;
}

void sc_client_msg_free(sc_client_msg *m)
{
    if (!m)
        return;
    free(m->data);
    m->data = NULL;
    m->len = 0;
}

int sc_client_frame(sc_context *ctx, const sc_client_msg *m,
                    const char **header, size_t *header_len,
                    const unsigned char **image, size_t *image_len)
{
    uint32_t hl;
    if (!m->binary || m->len < 8 || memcmp(m->data, "SCF1", 4))
        return sc_error(ctx, SC_EFORMAT, "frame: not a shearcast frame (no "
                        "SCF1 magic)");
    hl = (uint32_t)m->data[4] | (uint32_t)m->data[5] << 8 |
         (uint32_t)m->data[6] << 16 | (uint32_t)m->data[7] << 24;
    if (hl > m->len - 8)
        return sc_error(ctx, SC_EFORMAT, "frame: header length %u past the end "
                        "(%zu bytes)", hl, m->len);
    *header = (const char *)m->data + 8;
    *header_len = hl;
    *image = m->data + 8 + hl;
    *image_len = m->len - 8 - hl;
    return SC_OK;
}
