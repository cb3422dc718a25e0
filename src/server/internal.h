/* The render server's internals (see docs/protocol.md and server.c). */
#ifndef SC_SERVER_INTERNAL_H
#define SC_SERVER_INTERNAL_H

#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <jansson.h>
#include <libwebsockets.h>
#include <shearcast/shearcast.h>
#include <shearcast/server.h>
#include "io/io_internal.h"   /* the volume extensions: uploads, listing */

#define SC_PROTOCOL_VERSION 1
#define SC_PROTOCOL_NAME "shearcast.v1"
#define SC_UPLOAD_CHUNK ((size_t)1 << 20)
#define SC_MAX_OUT_MESSAGES 4096   /* control messages queued per session */
#define SC_MAX_OUT_BYTES ((size_t)4 << 20)   /* and their bytes */
#define SC_NAME_MAX 1024           /* longest volume name in a message */
#define SC_SLICE_MAX_BYTES ((size_t)1 << 20)
                                   /* the largest slice reply (its PNG):
                                      a quarter of SC_MAX_OUT_BYTES, so the
                                      three planes' replies fit the queue */

/* An outgoing WebSocket message, with libwebsockets' LWS_PRE headroom. */
typedef struct sc_msg {
    struct sc_msg *next;
    size_t len;
    int binary;
    uint64_t seq;          /* a frame's seq; 0: not a frame */
    int link;              /* a frame's link level (flow.c); -1: a still */
    int pixels;            /* a frame's width x height */
    size_t image;          /* a frame's image bytes (the rest: its header) */
    unsigned char buf[];   /* LWS_PRE bytes, then len bytes of payload */
} sc_msg;

typedef enum job_kind {
    JOB_SET, JOB_OPEN, JOB_UPLOADED, JOB_RENDER, JOB_HISTOGRAM, JOB_GET, JOB_SLICE,
    JOB_PROBE
} job_kind;

/* Work for a session's render worker, in arrival order. */
typedef struct job {
    struct job *next;
    job_kind kind;
    json_t *msg;           /* the client's message (a reference) */
    char *path;            /* OPEN/UPLOADED: file to read (or demo:...) */
    char *name;            /* the name the client knows it by */
    char *raw;             /* raw spec or NULL */
    int quality;           /* RENDER: FRAME_INTERACTIVE or FRAME_STILL */
    int bins;              /* HISTOGRAM */
    uint64_t t;            /* arrival (sc_now_ns) */
} job;

enum { FRAME_NONE = 0, FRAME_INTERACTIVE = 1, FRAME_STILL = 2 };

/* Levels of detail of interactive frames: level L renders a copy of the
 * volume downsampled L times (2× per axis each, sc_volume_downsample). */
#define SC_LOD_MAX 2
/* The predicted cost of one level finer, in times this level's
 * (sc_srv_lod_next). */
#define SC_LOD_STEP 4.0

/* Flow control (flow.c, docs/protocol.md "Flow control"): a client that
 * acknowledges frames has at most max_in_flight of them sent (or queued,
 * or rendering) and not acknowledged; the server remembers the last
 * SC_FLOW_TRACK frames it sent, so that an ack can be checked. */
#define SC_FLOW_IN_FLIGHT 3        /* default max_in_flight */
#define SC_FLOW_IN_FLIGHT_MAX 8
#define SC_FLOW_TRACK 16
#define SC_FLOW_ACK_TIMEOUT_MS 10000   /* default: no ack for this long, and
                                          flow control is off until the next */
#define SC_FLOW_TARGET_FPS 8.0     /* interactive frames a second it aims at */
/* Link levels of interactive frames: image scale and JPEG quality, level 0
 * the session's size and jpeg_quality (flow.c, sc_srv_link_levels). */
#define SC_LINK_LEVELS 6
#define SC_LINK_SAMPLES 8          /* delivery-rate samples kept */
#define SC_LINK_RTTS 16            /* round trips kept */

/* A frame sent (or queued) and not acknowledged. */
typedef struct sc_flight {
    uint64_t seq;
    uint64_t sent;         /* ns; 0: queued, not handed to the socket yet */
    size_t bytes, image;
    int link, pixels;      /* as in its sc_msg */
    /* for its delivery-rate sample (as TCP BBR's): at its sending, the
     * bytes acknowledged so far, when the last of them was, and when the
     * frame acknowledged last had been sent */
    uint64_t prior_delivered, prior_time, first_sent;
    int app_limited;       /* nothing else was in flight when it was sent */
} sc_flight;

/* What a session knows of its link, from its acks. */
typedef struct sc_link {
    double rate[SC_LINK_SAMPLES];   /* bytes/s: delivery-rate samples */
    int nrate;                      /* samples taken (newest at nrate-1 mod) */
    double rtt[SC_LINK_RTTS];       /* s: send to ack of a frame */
    double rtt_bytes[SC_LINK_RTTS]; /* that frame's bytes */
    int nrtt;
    double bpp[SC_LINK_LEVELS];     /* bytes per pixel measured at each link
                                       level in this drag; 0: none */
    double last_bpp;                /* the newest measure (any drag) ... */
    double overhead;                /* ... the bytes of its header ... */
    int last_level;                 /* ... and its level; -1: none */
    uint64_t delivered;             /* bytes acknowledged */
    uint64_t delivered_time;        /* ns: the last ack */
    uint64_t delivered_sent;        /* ns: when the frame acked last was sent */
    int level;                      /* link level of the last interactive frame */
} sc_link;

/* A volume shared by the sessions that opened the same file. */
typedef struct vol_ref {
    struct vol_ref *next;
    char *key;             /* path + size + mtime + raw spec; NULL: private */
    sc_volume *vol;
    int refs;
    char *path, *raw;      /* where it came from (MPI: reloaded from there) */
    int upload;            /* path is an upload to remove with the volume */
    sc_volume *lod[SC_LOD_MAX + 1];
                           /* under srv->lock: the downsampled copies of
                              levels 1.., made on first need (lod[0] unused) */
} vol_ref;

typedef struct session session;

struct sc_server {
    sc_server_options opt;
    struct lws_context *lws;
    int port;
    char url[512];
    char token[129];
    char data_real[4096];  /* realpath of --data, "" for none */
    char web_real[4096];
    char tmpdir[4096];     /* private upload directory */
    json_t *hello_fixed;   /* hello's unchanging part: engines, the handler
                              list (`shearcast handlers --json`), presets,
                              demos; built once */
    pthread_mutex_t lock;  /* everything shared below */
    pthread_cond_t wake;   /* workers: work or a deadline */
    session *all;          /* every live session */
    session *ready, **ready_tail;
    int nsessions;
    int next_id;
    uint64_t upload_seq;
    vol_ref *vols;
    pthread_t *workers;
    int nworkers;
    int stopping;          /* workers: finish and leave */
    volatile int stop;     /* sc_server_stop was called */
    uint64_t mpi_serial;   /* MPI: serial of the volume the ranks hold now */
    volatile int mpi_lost; /* MPI: a rank was lost; connections close 1011 */
    volatile int mpi_done; /* MPI: rank 0's worker has ended (sc_srv_mpi_end):
                              its last messages are queued */
    /* connections that have not sent a complete request yet (server.c,
     * "pending"): the service thread only */
    struct sc_pending *pend_nodes, *pend_free, *pend_head, *pend_tail;
    int npending, max_pending;
};

struct session {
    sc_server *srv;
    int id;
    int refs;              /* the connection, plus the ready queue/worker */
    struct lws *wsi;       /* NULL once the connection is gone */
    int reject;            /* over the session limit: close after sending */
    int closing;           /* shutdown: close after the queue drains */
    /* under srv->lock */
    job *jobs, **jobs_tail;
    sc_msg *out, **out_tail;
    int nout;
    size_t nout_bytes;
    int not_reading;       /* its queue overflowed: the connection is cut */
    sc_msg *frame;         /* newest unsent frame */
    /* flow control (flow.c), under srv->lock too */
    int acks;              /* the client acknowledges frames (it sent an ack
                              and none timed out since) */
    sc_flight flight[SC_FLOW_TRACK];   /* unacknowledged frames, oldest first */
    int nflight;
    uint64_t flow_forgot;   /* the newest seq forgotten unacknowledged (flow.c) */
    int rendering;         /* a worker renders a frame: it holds a slot */
    int deferred;          /* FRAME_*: a frame held back for a free slot */
    uint64_t deferred_t;   /* when the first job it answers arrived (ns) */
    sc_link link;
    double render_s;       /* the last interactive frame's render + encoding */
    int queued;            /* in the ready queue or with a worker */
    uint64_t still_at;     /* ns: render the still frame then; 0: none */
    session *next_ready, *next_all;
    /* service thread only */
    unsigned char *rx;
    size_t rx_len, rx_cap;
    int rx_overflow, rx_binary;
    FILE *up_fp;
    char *up_path, *up_name, *up_raw;
    json_t *up_msg;        /* the upload message (its id) */
    uint64_t up_bytes, up_received;
    /* the session's worker only (one at a time) */
    sc_pipeline *pipe;
    vol_ref *vol;
    char *vol_name;
    const char *preset;    /* the rendering preset applied last (the
                              table's name), NULL: none */
    sc_render_options ro;
    int interactive, still_ms, jpeg_quality;
    int frame_budget_ms;   /* interactive frames' budget; 0: no level of detail */
    int lod;               /* the level of the next interactive frame */
    unsigned lod_warm;     /* bit L: a frame of level L ran since the volume
                              was opened (its copy and caches exist) */
    double lod_ms[SC_LOD_MAX + 1];   /* last time measured per level; 0: none */
    sc_pipeline *lod_pipe[SC_LOD_MAX + 1];
                           /* the pipelines of levels 1.. (their engine
                              caches are the coarse volumes'); NULL until used */
    uint64_t seq, state_seq;
    json_t *last_id;
    sc_image *img;
};

/* server.c */
/* A server with opt and its defaults, its lock and ready queue (the rest
 * zero), or NULL when out of memory; sc_server_destroy frees it. */
sc_server *sc_srv_alloc(sc_context *ctx, const sc_server_options *opt);
/* opt.data_dir resolved (realpath, a directory) into data_real. */
int sc_srv_data_dir(sc_context *ctx, sc_server *srv);
/* libwebsockets' messages go nowhere: the library never prints. */
void sc_srv_quiet_lws(void);
/* The private upload directory and hello's unchanging part. */
int sc_srv_uploads_and_hello(sc_context *ctx, sc_server *srv);
/* A new session of connection wsi (initialised, listed, counted; over
 * max_sessions it is marked reject), or NULL when out of memory. */
session *sc_srv_session_new(sc_server *srv, struct lws *wsi);
/* The connection ended: its upload is cancelled, and the session goes
 * once no worker holds it. */
void sc_srv_session_closed(session *s);
/* Under srv->lock: the next message to send (control messages first, then
 * the newest frame), or NULL; the caller frees it. */
sc_msg *sc_srv_next_out(session *s);
void sc_srv_queue_msg(session *s, sc_msg *m);      /* takes m */
void sc_srv_queue_frame(session *s, sc_msg *m);    /* takes m */
sc_msg *sc_srv_msg_new(const void *data, size_t len, int binary);
void sc_srv_send_json(session *s, json_t *o);      /* steals o */
void sc_srv_send_error(session *s, const char *code, json_t *id,
                       const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
void sc_srv_session_unref(session *s);             /* under srv->lock */
/* An error message without id to every connected session (not under
 * srv->lock). */
void sc_srv_broadcast_error(sc_server *srv, const char *code, const char *msg);
void sc_srv_make_ready(session *s);                /* under srv->lock */
void sc_srv_add_job(session *s, job *j);
void job_free(job *j);
void job_discard(job *j);   /* job_free, and an unread upload's file goes */
session *sc_srv_next_ready(sc_server *srv);        /* workers; NULL: stop */
void sc_srv_done(session *s);                      /* worker finished s */

/* session.c: the protocol */
int sc_session_init(session *s);                   /* pipeline, defaults */
void sc_session_fini(session *s);
void sc_srv_vol_free(vol_ref *v);                  /* the volume, its upload */
json_t *sc_session_hello(session *s);
json_t *sc_srv_hello_fixed(sc_context *ctx, sc_server *srv);
/* {stage: active handler} of a pipeline. */
json_t *sc_srv_handlers_json(sc_pipeline *p);
/* Every parameter of every handler, typed JSON (null: auto), keyed
 * HANDLER.PARAM or, with stage_keys, STAGE.HANDLER.PARAM. */
json_t *sc_srv_params_json(sc_pipeline *p, int stage_keys);
/* A JSON scalar as the text sc_pipeline_set parses (numbers exactly,
 * null as auto); -1 for arrays and objects. */
int sc_srv_param_text(json_t *v, char *buf, size_t size, const char **out);
/* The largest image a session may ask for, per side (hello's max_image). */
#define SC_SERVER_MAX_IMAGE 4096

/* The level of the next interactive frame after one of level `level` that
 * took ms (render and encode), under a budget of budget_ms (> 0); last[]
 * holds the last time measured at each level and is updated.  A frame
 * whose level was cold (warm 0: its copy and caches were just built) is
 * not measured.  Over the budget: one level coarser.  At a coarse level:
 * one level finer when the finer level's predicted time is under the
 * budget, the prediction being SC_LOD_STEP × ms or the time last measured
 * there, whichever is less (the session forgets last[] at each still
 * frame).  docs/protocol.md, "Level of detail". */
int sc_srv_lod_next(int level, int warm, double ms, double budget_ms,
                    double last[SC_LOD_MAX + 1]);

/* slice.c: a slice message's shape (0, or -1 after the error went out),
 * and its answer (in a worker); the binary header's little-endian length. */
int sc_srv_check_slice(session *s, json_t *msg, json_t *id);
/* The session's volume with its voxels, or NULL after a no_volume or
 * unavailable (MPI: no rank holds them all) error for request `what`. */
const sc_volume *sc_srv_whole_volume(session *s, json_t *id, const char *what);
void sc_srv_send_slice(session *s, json_t *msg, json_t *id);
/* The probe message (the voxel under a patient point, for a page's hover
 * readout): its shape, and its answer in a worker. */
int sc_srv_check_probe(session *s, json_t *msg, json_t *id);
void sc_srv_send_probe(session *s, json_t *msg, json_t *id);
void sc_srv_put_u32le(unsigned char *p, uint32_t v);

/* The members of a set message (docs/protocol.md), in the order they are
 * applied: the i-th name, NULL past the end. */
const char *sc_srv_set_member(int i);
/* set.c: a set's shape in the service thread (0, or -1 after the error
 * went out); applying it in the worker (1 applied, 0 after an error). */
int sc_srv_check_set(session *s, json_t *msg, json_t *id);
int sc_session_apply_set(session *s, json_t *msg);
/* The engines a session of srv may pick. */
int sc_srv_engine_allowed(const sc_server *srv, sc_engine e);
void sc_session_text(session *s, const char *text, size_t len);
void sc_session_binary(session *s, const unsigned char *data, size_t len);
void sc_session_cancel_upload(session *s);
void sc_session_process(session *s);               /* a dequeued session's work */
void *sc_worker_main(void *arg);

/* flow.c: flow control and the link's measure (docs/protocol.md, "Flow
 * control").  Everything on a session under srv->lock, except on_ack
 * (the service thread, it locks). */
int sc_srv_max_in_flight(const sc_server *srv);
int sc_srv_ack_timeout_ms(const sc_server *srv);
json_t *sc_srv_flow_hello(const sc_server *srv);
void sc_srv_flow_init(session *s);
/* 1 when s may not start another frame now (its acks hold every slot). */
int sc_srv_flow_blocked(const session *s);
/* Frame m goes into s->frame in place of old (unsent, or NULL). */
void sc_srv_flow_queued(session *s, const sc_msg *old, const sc_msg *m);
/* Frame m was handed to the connection. */
void sc_srv_flow_sent(session *s, const sc_msg *m, uint64_t now);
/* The service thread: an ack message (0, or -1 after the error went out). */
int sc_srv_on_ack(session *s, json_t *msg, json_t *id);
/* When s's oldest unacknowledged frame times out while a frame waits for
 * its slot (ns), or 0; sc_srv_flow_expire turns flow control off until
 * the client's next ack. */
uint64_t sc_srv_flow_deadline(const session *s);
void sc_srv_flow_expire(session *s);
/* The link levels: scale of the image (per side) and JPEG quality (0: the
 * session's jpeg_quality). */
typedef struct sc_link_level {
    double scale;
    int quality;
    double bpp;            /* bytes per pixel, relative to level 0's: the
                              prediction for a level not measured yet */
} sc_link_level;
extern const sc_link_level sc_srv_link_levels[SC_LINK_LEVELS];
/* Measures one acknowledged frame f (rtt_s its round trip, rate a
 * delivery-rate sample in bytes/s, 0: none). */
void sc_srv_link_measure(sc_link *l, const sc_flight *f, double rtt_s, double rate);
/* The estimates: bandwidth (bytes/s, 0: none yet), base round trip (s). */
double sc_srv_link_rate(const sc_link *l);
double sc_srv_link_base_rtt(const sc_link *l);
/* The link level of the next interactive frame of w x h pixels, for a
 * target of fps frames a second (or 1/render_s if less) with in_flight
 * frames in flight, render_s the last interactive frame's render and
 * encoding time, coming from level `current`: the finest whose predicted
 * bytes fit rate x min(1/fps, in_flight/fps - base round trip - render_s);
 * a level finer than current only under 0.8 of that; 0 while the link is
 * not measured. */
int sc_srv_link_choose(const sc_link *l, int w, int h, int in_flight, double fps,
                       double render_s, int current);
/* Level `level` applied to a frame's options and JPEG quality. */
void sc_srv_link_apply(int level, sc_render_options *ro, int *quality);
/* A drag ended (a still frame): the levels are measured afresh. */
void sc_srv_link_forget(sc_link *l);

/* mpi_serve.c: rank 0's side of rendering with the other ranks */
/* upload: the file was uploaded (a NRRD must hold its data); a NRRD's
 * detached data must lie inside srv->data_real. */
int sc_srv_mpi_load(sc_context *ctx, sc_server *srv, const char *path,
                    const char *raw, int upload, sc_volume **out);
int sc_srv_mpi_render(sc_context *ctx, session *s, const sc_render_options *ro,
                      sc_frame_stats *st);
int sc_srv_mpi_end(sc_context *ctx, sc_server *srv);

/* offline.c: a server without a network (fuzz/fuzz_server.c, tests): no
 * listening socket, no worker threads; sessions are fed messages directly
 * and their work runs in the calling thread.  sc_server_destroy frees it. */
int sc_srv_offline_create(sc_context *ctx, const sc_server_options *opt,
                          sc_server **out);
session *sc_srv_offline_session(sc_server *srv);   /* connected; hello queued */
void sc_srv_offline_text(session *s, const char *text, size_t len);
void sc_srv_offline_binary(session *s, const unsigned char *data, size_t len);
/* Runs every ready session's work now; with stills, also the still frames
 * that are still waiting for their quiet time; and those whose frame
 * waits behind an ack that timed out.  Returns the sessions run. */
int sc_srv_offline_work(sc_server *srv, int stills);
/* The next message the session would send (control messages first, then
 * the newest frame; payload at m->buf + LWS_PRE), or NULL; free() it. */
sc_msg *sc_srv_offline_next(session *s);
void sc_srv_offline_close(session *s);             /* the connection's end */

/* jail.c: the data directory.  Where a NRRD's detached data may lie is
 * decided by the reader itself (sc_load_options.data_root, attached_only),
 * from what teem parsed. */
int sc_jail_resolve(sc_context *ctx, const char *root, const char *name,
                    char *out, size_t size);
json_t *sc_jail_list(const char *root);

/* The label table beside the data-directory volume at path (labels.h's
 * sc_labels_beside, its real path in the volume's own folder): set on
 * pipe's labels classifier as text and committed, and returned as
 * [{"value", "name", "rgb": [R, G, B]}]; JSON null when there is none or it
 * cannot be read (src/server/labels.c). */
json_t *sc_srv_open_labels(sc_pipeline *pipe, const char *path);

#endif
