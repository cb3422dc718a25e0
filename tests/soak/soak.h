/* The soak driver's parts (the files of tests/soak, built as soak_client; the
 * phases and checks are described in main.c): the settings, random numbers
 * and clocks, the server process's figures, raw WebSocket connections,
 * the client library's sessions and the clients' actions. */
#ifndef SOAK_H
#define SOAK_H

#include <arpa/inet.h>
#include <dirent.h>
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>
#include <shearcast/client.h>
#include <shearcast/render.h>


/* ---- settings (main.c) -------------------------------------------------- */

extern int g_clients, g_frames, g_readers, g_reply_ms, g_settle_ms, g_max_sessions;
extern int g_asan, g_rss_check, g_verbose, g_deadline_s;
extern double g_lat_factor, g_lat_slack_ms, g_rss_tol_mib;
extern uint64_t g_seed;
extern pid_t g_pid;
extern char g_url[512];
extern char g_host[64], g_token[200];
extern int g_port;

extern atomic_int g_active;        /* soak clients still running */
extern atomic_int g_stop;          /* readers and the sampler: leave */
extern atomic_int g_done;          /* main finished (the watchdog) */
extern atomic_long g_rss_peak_kib;
extern atomic_int g_failures;      /* FAIL()s so far */

/* ---- random numbers (splitmix64) ---------------------------------------- */

static inline uint64_t rnd(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static inline int rint_in(uint64_t *s, int lo, int hi)
{
    return lo + (int)(rnd(s) % (uint64_t)(hi - lo + 1));
}

/* A number in [lo, hi] rounded to 1/1000, so messages stay short. */
static inline double rreal(uint64_t *s, double lo, double hi)
{
    double u = (double)(rnd(s) >> 11) / 9007199254740992.0;
    double x = floor((lo + (hi - lo) * u) * 1000.0) / 1000.0;
    return x < lo ? lo : x;
}

static inline int chance(uint64_t *s, int pct)
{
    return (int)(rnd(s) % 100) < pct;
}

static inline const char *pick(uint64_t *s, const char *const *list, int n)
{
    return list[rnd(s) % (uint64_t)n];
}

static inline double now_ms(void)
{
    return (double)sc_now_ns() / 1e6;
}

static inline void sleep_ms(int ms)
{
    if (ms > 0)
        usleep((useconds_t)ms * 1000u);
}

/* ---- the server process and statistics (proc.c) ------------------------- */

typedef struct samples {
    double *v;
    size_t n, cap;
} samples;

/* A /proc/PID/status field of the server in its unit (kB), or -1. */
long proc_kib(const char *key);
/* The server's open descriptors, or -1. */
int proc_fds(void);
/* Samples the server's RSS into g_rss_peak_kib every 50 ms until g_stop. */
void *sampler_main(void *arg);
void add_sample(samples *s, double x);
/* Nearest-rank percentile (q in (0, 1]); sorts s. */
double pct(samples *s, double q);

/* ---- raw WebSocket over TCP (raw.c) -------------------------------------- */

/* A TCP connection to g_host:g_port with a receive buffer of rcvbuf bytes
 * (0: the system's) that has sent the upgrade request; -1 on failure. */
int raw_open(int rcvbuf);
/* Reads the upgrade's answer: 0 when it is 101. */
int raw_wait_101(int fd);
/* Sends a masked frame of len bytes, only its first upto bytes. */
int ws_send(int fd, int opcode, const void *data, size_t len, size_t upto,
            uint64_t *rng);
int ws_text(int fd, const char *t, uint64_t *rng);
int ws_header(int fd, int *opcode, uint64_t *len);
int ws_skip(int fd, uint64_t n);
/* Closes fd, with a reset (SO_LINGER 0) when rst. */
void raw_close(int fd, int rst);

/* ---- a soak client (client.c, actions.c) -------------------------------- */

#define N_ACTIONS 12   /* the entries of k_actions (checked in actions.c) */

typedef struct soak {
    int idx;
    uint64_t rng;
    sc_client *c;
    int w, h, interactive;     /* the session's state as set */
    long long nvox;            /* the session's volume */
    int next_id;
    int frames, actions, sessions;
    int n_kind[N_ACTIONS];            /* actions of each kind (k_actions) */
    int failed;
    const char *doing;
    double ms_kind[N_ACTIONS];        /* time spent in each kind of action */
    double f_frame_ms, f_wait_ms, f_encode_ms;   /* the last awaited frame's */
    char f_what[96];
    double max_lat;            /* the slowest set -> frame, and its frame */
    char max_what[200];
    samples lat;               /* set -> its frame, ms */
} soak;


#define FAIL(s, ...)                                                            \
    do {                                                                        \
        (s)->failed = 1;                                                        \
        if (atomic_fetch_add(&g_failures, 1) < 20) {                            \
            fprintf(stderr, "FAIL client %d (action %d, %s): ", (s)->idx,       \
                    (s)->actions, (s)->doing);                                  \
            fprintf(stderr, __VA_ARGS__);                                       \
            fputc('\n', stderr);                                                \
        }                                                                       \
    } while (0)


const char *type_of(json_t *o);
json_int_t id_of(json_t *o);
int send_json(soak *s, json_t *o);
json_t *await(soak *s, const char *type, json_int_t id);
int await_frame(soak *s, json_int_t id, int still);
json_t *msg_new(soak *s, const char *type, int *id);

/* The actions and their odds: action k when the draw (0..99) is below
 * its upto and not below the one before's (actions.c). */
typedef struct soak_action {
    int upto;
    const char *name;
    int (*run)(soak *);
} soak_action;
extern const soak_action k_actions[];

/* A soak client's thread: actions until it has g_frames frames. */
void *soak_main(void *arg);

/* ---- readers that never read (actions.c), the probe and the capacity
 * check (client.c) ------------------------------------------------------- */

typedef struct reader {
    int idx;
    uint64_t rng;
    int raw;
    int sent, cut;   /* messages sent; the server closed it (send failed) */
} reader;

void *reader_main(void *arg);
/* One probe request: a still frame of a new view; its latency in ms, or
 * a negative number after a failure. */
double probe_once(soak *p);
int probe_start(soak *p);
/* max clients at once all get hello: no session slot was lost. */
int capacity_check(int max, int *got);

#endif
