/* shearcast — a small blocking client for the render server's WebSocket
 * protocol (docs/protocol.md), built on libwebsockets: what `shearcast
 * client` and the tests use.  One client per thread. */
#ifndef SHEARCAST_CLIENT_H
#define SHEARCAST_CLIENT_H

#include <stddef.h>
#include "error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sc_client sc_client;

/* One message from the server: JSON text, or a binary frame.  data is
 * owned (sc_client_msg_free) and, for text, NUL-terminated. */
typedef struct sc_client_msg {
    int binary;
    unsigned char *data;
    size_t len;
} sc_client_msg;

/* Connects to url: the http(s)://HOST:PORT/?token=T that shearcast serve
 * prints, or ws(s)://HOST:PORT/ws?token=T.  Waits up to timeout_ms for the
 * connection (the server's hello is the first message sc_client_recv
 * returns).  A refused upgrade (wrong token) is SC_EIO naming the URL. */
int sc_client_connect(sc_context *ctx, const char *url, int timeout_ms,
                      sc_client **out);
void sc_client_destroy(sc_client **c);

/* Sends one message (text: JSON; binary: upload data) and waits until it
 * has gone out. */
int sc_client_send(sc_context *ctx, sc_client *c, const void *data,
                   size_t len, int binary);
/* The next message, waiting up to timeout_ms; SC_EIO when the connection
 * closed (the message gives the server's close code and reason) or the
 * time ran out. */
int sc_client_recv(sc_context *ctx, sc_client *c, int timeout_ms,
                   sc_client_msg *out);
void sc_client_msg_free(sc_client_msg *m);

/* Splits a binary frame ("SCF1", header length, JSON header, image):
 * pointers into m. */
int sc_client_frame(sc_context *ctx, const sc_client_msg *m,
                    const char **header, size_t *header_len,
                    const unsigned char **image, size_t *image_len);

#ifdef __cplusplus
}
#endif
#endif
