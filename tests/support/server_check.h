/* Test support: a real render server on a loopback port in this process,
 * driven by the real WebSocket client library (tests/test_server_set.c).
 * Test code: prints what failed, counts failures through TU_CHECK. */
#ifndef SHEARCAST_SERVER_CHECK_H
#define SHEARCAST_SERVER_CHECK_H

#include <pthread.h>
#include <jansson.h>
#include <shearcast/client.h>
#include <shearcast/server.h>

#define SV_TIMEOUT 30000

typedef struct sv_running {
    sc_server *srv;
    pthread_t thread;
    char url[512];
} sv_running;

/* Starts a server with o (port 0, the threads engine with 2 threads, the
 * source tree's web/ unless o->web_dir) on its own thread; -1 on failure. */
int sv_start(sv_running *r, sc_server_options *o);
void sv_stop(sv_running *r);

/* A connection (NULL after a counted failure). */
sc_client *sv_connect(const char *url);
int sv_send(sc_client *c, const char *text);
/* The next text message, frames skipped; NULL on timeout. */
json_t *sv_next(sc_client *c);
/* The message's "type" ("(none)" when it has none). */
const char *sv_type(json_t *o);
/* The next message of type, skipping others (and frames); NULL on timeout
 * or after an error message when type is not "error". */
json_t *sv_expect(sc_client *c, const char *type);
/* Waits for a still frame answering id; 0 when it came. */
int sv_expect_still(sc_client *c, json_int_t id);

#endif
