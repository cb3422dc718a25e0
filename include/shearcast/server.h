/* shearcast — the render server (docs/protocol.md): HTTP + WebSocket on one
 * port (libwebsockets), sessions with their own volume, camera and
 * handlers, rendered in turn by a fixed set of render workers. */
#ifndef SHEARCAST_SERVER_H
#define SHEARCAST_SERVER_H

#include <stddef.h>
#include "error.h"
#include "render.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sc_server_options {
    const char *listen;    /* address to bind; NULL: "127.0.0.1" */
    int port;              /* 0: a free port (see sc_server_port) */
    const char *data_dir;  /* volumes clients may open; NULL: none */
    const char *token;     /* NULL: a random one (32 hex digits) */
    const char *web_dir;   /* the browser client; NULL: the source tree's web/ */
    const char *cert, *key;/* PEM files: TLS (https/wss) when both are set */
    const char *open;      /* volume every new session starts with (a data
                              file name or demo[:NAME[:N]]); NULL: none */
    const char *open_raw;  /* its raw spec, if it is raw */
    int max_sessions;      /* 0: 32 */
    size_t max_message;    /* text message limit; 0: 1 MiB */
    size_t max_upload;     /* upload limit; 0: sc_default_max_bytes() */
    size_t max_volume;     /* voxel bytes per volume; 0: sc_default_max_bytes() */
    int workers;           /* frames rendered at once; 0: 1 */
    int threads;           /* engine threads per frame; 0: all cores */
    sc_engine engine;      /* default engine of a session (SERIAL, THREADS,
                              GRID, RAYCAST) */
    int still_ms;          /* still frame after this much quiet; 0: 250 */
    int max_in_flight;     /* frames a client that acknowledges them may
                              have unacknowledged (1..8); 0: 3 */
    int ack_timeout_ms;    /* a frame unacknowledged this long turns flow
                              control off until the client's next ack; 0:
                              10000 (docs/protocol.md, "Flow control") */
    int frame_budget_ms;   /* interactive frames' time budget (render and
                              encode): a session whose interactive frame
                              took longer renders the next ones from a
                              downsampled copy of the volume (a level of
                              detail), still frames never; 0: no level of
                              detail (`shearcast serve` defaults to 50);
                              not under opt.mpi */
    int mpi;               /* render with every MPI rank (engine must be
                              MPI_COLUMNS or MPI_BRICKS): no worker threads
                              are started; the thread that initialised MPI
                              calls sc_server_work, the other ranks
                              sc_server_follow */
} sc_server_options;

typedef struct sc_server sc_server;

/* Binds the port and prepares everything; nothing is served until
 * sc_server_run.  Errors name the address, the port or the file. */
int sc_server_create(sc_context *ctx, const sc_server_options *opt,
                     sc_server **out);
/* Serves until sc_server_stop; then finishes the frames in progress, sends
 * every client a close frame and returns. */
int sc_server_run(sc_context *ctx, sc_server *s);
/* Asks sc_server_run to return.  Safe from another thread and from a
 * signal handler. */
void sc_server_stop(sc_server *s);
/* With opt.mpi: the render worker, in the calling thread (the one that
 * initialised MPI), until the server stops; then tells the other ranks to
 * leave sc_server_follow. */
int sc_server_work(sc_context *ctx, sc_server *s);
/* With opt.mpi, on every rank but 0: take part in rank 0's collective loads
 * and frames until it stops.  engine and max_volume as rank 0's. */
int sc_server_follow(sc_context *ctx, sc_engine engine, size_t max_volume);

/* Frees everything, removes the temporary directory. */
void sc_server_destroy(sc_server **s);

/* The bound port, and the URL to open (with the token). */
int sc_server_port(const sc_server *s);
const char *sc_server_url(const sc_server *s);

#ifdef __cplusplus
}
#endif
#endif
