/* The soak driver of tests/cli_soak.sh: many clients against one running
 * `shearcast serve` on loopback, for a bounded time.
 *
 *   soak_client URL SERVER_PID
 *
 * Phases:
 *  1. the server's RSS, open descriptors and threads at start;
 *  2. baseline: a probe client alone (a still 96x96 MIP frame of
 *     demo:shepp-logan:64 per request, one request every 20 ms): latency
 *     from sending the set to receiving its frame;
 *  3. soak: SC_SOAK_CLIENTS clients, each until it has received
 *     SC_SOAK_FRAMES frames, doing random things (docs/protocol.md): sets of
 *     view, pan, zoom, size, mode, tf, window, gain, handlers, params,
 *     engine, interactive, still_ms, jpeg_quality; bursts that coalesce;
 *     refused sets (an error with their id, nothing else); render; open of
 *     phantoms; complete uploads; histogram, get, ping; cancelled uploads;
 *     and disconnects: mid-upload (the client library closing after part of
 *     the bytes, or a raw socket cut with a reset in the middle of a binary
 *     WebSocket frame) and mid-frame (closing right after the set, while
 *     the frame renders, or a raw socket with a tiny receive buffer reset
 *     in the middle of reading the frame).  Beside them, SC_SOAK_READERS
 *     "readers that never read": raw sockets with a 1 KiB receive buffer
 *     that keep asking for frames, histograms and states and never read,
 *     and client-library connections that stop servicing their socket.
 *     Meanwhile the probe goes on as in the baseline and the server's RSS
 *     is sampled every 50 ms;
 *  4. everybody leaves; after SC_SOAK_SETTLE_MS the server's RSS,
 *     descriptors and threads again; then SC_SOAK_MAX_SESSIONS clients at
 *     once must all get hello (no session slot was lost).
 *
 * Checks (exit 1 on any failure): every well-behaved reply arrived within
 * SC_SOAK_REPLY_MS and was the expected one (frames of the size and
 * quality asked for, histograms that sum to the volume's voxels, states
 * with the size set, the refused sets' error codes); probe p50 and p95
 * during the soak within SC_SOAK_LAT_FACTOR times the baseline's, plus
 * SC_SOAK_LAT_SLACK_MS (see docs); RSS after within SC_SOAK_RSS_TOL_MIB of
 * the RSS after the baseline (skipped with SC_SOAK_ASAN=1: ASan's
 * quarantine and shadow memory are not the server's); descriptors and
 * threads back to their start; the capacity check.
 *
 * SC_SOAK_SEED (printed) fixes every client's sequence of actions and
 * parameters; the interleaving of threads is the scheduler's.  Client i's
 * generator is seeded with splitmix64(seed + i). */
#define _DEFAULT_SOURCE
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

/* ---- settings ----------------------------------------------------------- */

static int g_clients, g_frames, g_readers, g_reply_ms, g_settle_ms, g_max_sessions;
static int g_asan, g_rss_check, g_verbose, g_deadline_s;
static double g_lat_factor, g_lat_slack_ms, g_rss_tol_mib;
static uint64_t g_seed;
static pid_t g_pid;
static char g_url[512];
static char g_host[64], g_token[200];
static int g_port;

static atomic_int g_active;        /* soak clients still running */
static atomic_int g_stop;          /* readers and the sampler: leave */
static atomic_int g_done;          /* main finished (the watchdog) */
static atomic_long g_rss_peak_kib;

static long env_long(const char *name, long def)
{
    const char *v = getenv(name);
    return v && *v ? strtol(v, NULL, 0) : def;
}

static double env_double(const char *name, double def)
{
    const char *v = getenv(name);
    return v && *v ? strtod(v, NULL) : def;
}

/* ---- random numbers (splitmix64) ---------------------------------------- */

static uint64_t rnd(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static int rint_in(uint64_t *s, int lo, int hi)
{
    return lo + (int)(rnd(s) % (uint64_t)(hi - lo + 1));
}

/* A number in [lo, hi] rounded to 1/1000, so messages stay short. */
static double rreal(uint64_t *s, double lo, double hi)
{
    double u = (double)(rnd(s) >> 11) / 9007199254740992.0;
    double x = floor((lo + (hi - lo) * u) * 1000.0) / 1000.0;
    return x < lo ? lo : x;
}

static int chance(uint64_t *s, int pct)
{
    return (int)(rnd(s) % 100) < pct;
}

static const char *pick(uint64_t *s, const char *const *list, int n)
{
    return list[rnd(s) % (uint64_t)n];
}

static double now_ms(void)
{
    return (double)sc_now_ns() / 1e6;
}

static void sleep_ms(int ms)
{
    if (ms > 0)
        usleep((useconds_t)ms * 1000u);
}

/* ---- the server process -------------------------------------------------- */

static long proc_kib(const char *key)
{
    char path[64], line[256];
    long v = -1;
    size_t n = strlen(key);
    FILE *f;
    snprintf(path, sizeof path, "/proc/%d/status", (int)g_pid);
    if (!(f = fopen(path, "r")))
        return -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, key, n) && line[n] == ':') {
            v = strtol(line + n + 1, NULL, 10);
            break;
        }
    fclose(f);
    return v;
}

static int proc_fds(void)
{
    char path[64];
    DIR *d;
    struct dirent *e;
    int n = 0;
    snprintf(path, sizeof path, "/proc/%d/fd", (int)g_pid);
    if (!(d = opendir(path)))
        return -1;
    while ((e = readdir(d)))
        n += e->d_name[0] != '.';
    closedir(d);
    return n;
}

static void *sampler_main(void *arg)
{
    (void)arg;
    while (!atomic_load(&g_stop)) {
        long r = proc_kib("VmRSS");
        if (r > atomic_load(&g_rss_peak_kib))
            atomic_store(&g_rss_peak_kib, r);
        sleep_ms(50);
    }
    return NULL;
}

/* ---- statistics ----------------------------------------------------------- */

typedef struct samples {
    double *v;
    size_t n, cap;
} samples;

static void add_sample(samples *s, double x)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 256;
        double *v = realloc(s->v, cap * sizeof *v);
        if (!v)
            return;
        s->v = v;
        s->cap = cap;
    }
    s->v[s->n++] = x;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Nearest-rank percentile (q in (0, 1]); sorts s. */
static double pct(samples *s, double q)
{
    size_t k;
    if (!s->n)
        return NAN;
    qsort(s->v, s->n, sizeof *s->v, cmp_double);
    k = (size_t)ceil(q * (double)s->n);
    return s->v[k ? k - 1 : 0];
}

/* ---- raw WebSocket over TCP ---------------------------------------------- */

static int write_all(int fd, const void *p, size_t n)
{
    const unsigned char *b = p;
    while (n) {
        ssize_t k = send(fd, b, n, MSG_NOSIGNAL);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return -1;
        b += k;
        n -= (size_t)k;
    }
    return 0;
}

static int read_exact(int fd, void *p, size_t n)
{
    unsigned char *b = p;
    while (n) {
        ssize_t k = recv(fd, b, n, 0);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return -1;
        b += k;
        n -= (size_t)k;
    }
    return 0;
}

/* A WebSocket upgrade on a new socket (rcvbuf: SO_RCVBUF before connect,
 * 0 for the default); -1 if it cannot connect. */
static int raw_open(int rcvbuf)
{
    struct sockaddr_in a;
    struct timeval tv = {2, 0};
    char req[512];
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return -1;
    if (rcvbuf)
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    tv.tv_sec = g_reply_ms / 1000;
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)g_port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    snprintf(req, sizeof req,
             "GET /ws?token=%s HTTP/1.1\r\nHost: %s:%d\r\nUpgrade: websocket\r\n"
             "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
             "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: shearcast.v1\r\n\r\n",
             g_token, g_host, g_port);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) || write_all(fd, req, strlen(req))) {
        close(fd);
        return -1;
    }
    return fd;
}

/* Reads the upgrade's answer (up to the blank line): 0 for 101. */
static int raw_wait_101(int fd)
{
    char buf[2048];
    size_t n = 0;
    while (n + 1 < sizeof buf) {
        if (read_exact(fd, buf + n, 1))
            return -1;
        n++;
        if (n >= 4 && !memcmp(buf + n - 4, "\r\n\r\n", 4))
            break;
    }
    buf[n] = '\0';
    return strncmp(buf, "HTTP/1.1 101", 12) ? -1 : 0;
}

/* A masked frame whose header announces len bytes, of which only the
 * first `upto` are sent. */
static int ws_send(int fd, int opcode, const void *data, size_t len, size_t upto,
                   uint64_t *rng)
{
    unsigned char h[14], *p;
    size_t hn = 0;
    uint32_t key = (uint32_t)rnd(rng);
    int rc;
    h[hn++] = (unsigned char)(0x80 | opcode);
    if (len < 126) {
        h[hn++] = (unsigned char)(0x80 | len);
    } else if (len < 65536) {
        h[hn++] = 0x80 | 126;
        h[hn++] = (unsigned char)(len >> 8);
        h[hn++] = (unsigned char)len;
    } else {
        h[hn++] = 0x80 | 127;
        for (int i = 7; i >= 0; i--)
            h[hn++] = (unsigned char)((uint64_t)len >> (8 * i));
    }
    memcpy(h + hn, &key, 4);
    hn += 4;
    if (upto > len)
        upto = len;
    if (!(p = malloc(upto ? upto : 1)))
        return -1;
    for (size_t i = 0; i < upto; i++)
        p[i] = ((const unsigned char *)data)[i] ^ ((const unsigned char *)&key)[i % 4];
    rc = write_all(fd, h, hn) || write_all(fd, p, upto) ? -1 : 0;
    free(p);
    return rc;
}

static int ws_text(int fd, const char *t, uint64_t *rng)
{
    return ws_send(fd, 1, t, strlen(t), strlen(t), rng);
}

/* The next server frame's opcode and payload length (unmasked). */
static int ws_header(int fd, int *opcode, uint64_t *len)
{
    unsigned char h[8];
    if (read_exact(fd, h, 2))
        return -1;
    *opcode = h[0] & 15;
    *len = h[1] & 127;
    if (*len == 126) {
        if (read_exact(fd, h, 2))
            return -1;
        *len = (uint64_t)h[0] << 8 | h[1];
    } else if (*len == 127) {
        if (read_exact(fd, h, 8))
            return -1;
        *len = 0;
        for (int i = 0; i < 8; i++)
            *len = *len << 8 | h[i];
    }
    return 0;
}

static int ws_skip(int fd, uint64_t n)
{
    unsigned char buf[4096];
    while (n) {
        size_t k = n < sizeof buf ? (size_t)n : sizeof buf;
        if (read_exact(fd, buf, k))
            return -1;
        n -= k;
    }
    return 0;
}

/* Closes: with rst, a TCP reset (SO_LINGER 0) instead of a FIN. */
static void raw_close(int fd, int rst)
{
    if (rst) {
        struct linger l = {1, 0};
        setsockopt(fd, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    }
    close(fd);
}

/* ---- a soak client --------------------------------------------------------- */

typedef struct soak {
    int idx;
    uint64_t rng;
    sc_client *c;
    int w, h, interactive;     /* the session's state as set */
    long long nvox;            /* the session's volume */
    int next_id;
    int frames, actions, sessions;
    int n_kind[12];            /* actions of each kind (k_actions) */
    int failed;
    const char *doing;
    double ms_kind[12];        /* time spent in each kind of action */
    double f_frame_ms, f_wait_ms, f_encode_ms;   /* the last awaited frame's */
    char f_what[96];
    double max_lat;            /* the slowest set -> frame, and its frame */
    char max_what[200];
    samples lat;               /* set -> its frame, ms */
} soak;

static atomic_int g_failures;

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

static const char *type_of(json_t *o)
{
    const char *t = json_string_value(json_object_get(o, "type"));
    return t ? t : "";
}

static json_int_t id_of(json_t *o)
{
    json_t *v = json_object_get(o, "id");
    return json_is_integer(v) ? json_integer_value(v) : -1;
}

static int send_json(soak *s, json_t *o)
{
    sc_context ctx = {0};
    char *t = json_dumps(o, JSON_COMPACT);
    int rc;
    json_decref(o);
    if (!t) {
        FAIL(s, "json_dumps");
        return -1;
    }
    if (g_verbose)
        fprintf(stderr, "client %d > %s\n", s->idx, t);
    rc = sc_client_send(&ctx, s->c, t, strlen(t), 0);
    free(t);
    if (rc)
        FAIL(s, "send: %s", ctx.msg);
    return rc ? -1 : 0;
}

/* The next message: a text message's object, or a frame's header with
 * "type": "frame" and "_magic" (0 PNG, 1 JPEG, -1 neither).  Counts frames.
 * NULL (and a failure) on a closed connection or a timeout. */
static json_t *next_msg(soak *s, int timeout_ms)
{
    sc_context ctx = {0};
    sc_client_msg m;
    json_t *o;
    if (sc_client_recv(&ctx, s->c, timeout_ms, &m)) {
        FAIL(s, "recv: %s", ctx.msg);
        return NULL;
    }
    if (m.binary) {
        const char *hd;
        const unsigned char *img;
        size_t hl, il;
        if (sc_client_frame(&ctx, &m, &hd, &hl, &img, &il)) {
            FAIL(s, "%s", ctx.msg);
            sc_client_msg_free(&m);
            return NULL;
        }
        o = json_loadb(hd, hl, 0, NULL);
        if (o) {
            int magic = il > 8 && !memcmp(img, "\x89PNG\r\n\x1a\n", 8) ? 0
                        : il > 3 && img[0] == 0xff && img[1] == 0xd8 ? 1 : -1;
            json_object_set_new(o, "_magic", json_integer(magic));
        }
        s->frames++;
    } else {
        o = json_loadb((const char *)m.data, m.len, 0, NULL);
    }
    sc_client_msg_free(&m);
    if (!o)
        FAIL(s, "a message that is not JSON");
    return o;
}

/* Waits for a message of `type` ("frame" for frames) with the id (-1:
 * any); an error with another id, or any error when type is not "error",
 * is a failure.  Returns the message (owned) or NULL. */
static json_t *await(soak *s, const char *type, json_int_t id)
{
    double until = now_ms() + g_reply_ms;
    for (;;) {
        int left = (int)(until - now_ms());
        json_t *o = next_msg(s, left > 1 ? left : 1);
        if (!o)
            return NULL;
        if (!strcmp(type_of(o), "volume")) {
            json_t *d = json_object_get(json_object_get(o, "info"), "dims");
            s->nvox = (long long)json_integer_value(json_array_get(d, 0)) *
                      json_integer_value(json_array_get(d, 1)) *
                      json_integer_value(json_array_get(d, 2));
        }
        if (!strcmp(type_of(o), type) && (id < 0 || id_of(o) == id))
            return o;
        if (!strcmp(type_of(o), "error")) {
            FAIL(s, "waiting for %s %lld: error %s (id %lld): %s", type, (long long)id,
                 json_string_value(json_object_get(o, "code")), (long long)id_of(o),
                 json_string_value(json_object_get(o, "message")));
            json_decref(o);
            return NULL;
        }
        json_decref(o);
    }
}

/* Waits for the frame of request id and checks it is of the session's
 * size and of the quality (-1: either). */
static int await_frame(soak *s, json_int_t id, int still)
{
    json_t *f = await(s, "frame", id);
    int ok = 0;
    if (!f)
        return -1;
    {
        int w = (int)json_integer_value(json_object_get(f, "width"));
        int h = (int)json_integer_value(json_object_get(f, "height"));
        const char *q = json_string_value(json_object_get(f, "quality"));
        int magic = (int)json_integer_value(json_object_get(f, "_magic"));
        int is_still = q && !strcmp(q, "still");
        json_t *tm = json_object_get(f, "timings");
        s->f_frame_ms = json_number_value(json_object_get(tm, "frame_ms"));
        s->f_wait_ms = json_number_value(json_object_get(tm, "wait_ms"));
        s->f_encode_ms = json_number_value(json_object_get(tm, "encode_ms"));
        snprintf(s->f_what, sizeof s->f_what, "%s %dx%d %s %s",
                 json_string_value(json_object_get(f, "engine")), w, h,
                 json_string_value(json_object_get(json_object_get(f, "handlers"), "integrate")),
                 q ? q : "?");
        if (w != s->w || h != s->h)
            FAIL(s, "frame %lld is %dx%d, the session's size is %dx%d", (long long)id,
                 w, h, s->w, s->h);
        else if (still >= 0 && is_still != still)
            FAIL(s, "frame %lld is %s, expected %s", (long long)id, q ? q : "?",
                 still ? "still" : "interactive");
        else if (magic != (is_still ? 0 : 1))
            FAIL(s, "frame %lld (%s): its image is not %s", (long long)id, q ? q : "?",
                 is_still ? "a PNG" : "a JPEG");
        else
            ok = 1;
    }
    json_decref(f);
    return ok ? 0 : -1;
}

static json_t *msg_new(soak *s, const char *type, int *id)
{
    json_t *o = json_object();
    json_object_set_new(o, "type", json_string(type));
    *id = ++s->next_id;
    json_object_set_new(o, "id", json_integer(*id));
    return o;
}

static const char *const k_modes[] = {"mip", "xray", "ea", "minip", "average"};
static const char *const k_presets[] = {"grey", "hot", "bone", "viridis"};
static const char *const k_volumes[] = {
    "demo:shepp-logan:32", "demo:shepp-logan:48", "demo:shepp-logan:64",
    "demo:shepp-logan:64", "demo:marschner-lobb:32", "demo:marschner-lobb:41",
    "demo:shepp-logan:40", "demo"};

/* Random valid members of a set; updates the tracked size and mode. */
static void random_set(soak *s, json_t *o)
{
    uint64_t *r = &s->rng;
    if (chance(r, 75))
        json_object_set_new(o, "view", json_pack("[f,f,f]", rreal(r, -180, 180),
                                                 rreal(r, -90, 90), rreal(r, -180, 180)));
    if (chance(r, 10))
        json_object_set_new(o, "pan", json_pack("[f,f]", rreal(r, -8, 8), rreal(r, -8, 8)));
    if (chance(r, 10))
        json_object_set_new(o, "zoom", chance(r, 40) ? json_null()
                                                     : json_real(rreal(r, 0.3, 3)));
    if (chance(r, 30)) {
        s->w = rint_in(r, 64, 128);
        s->h = rint_in(r, 64, 128);
        json_object_set_new(o, "size", json_pack("[i,i]", s->w, s->h));
    }
    if (chance(r, 25))
        json_object_set_new(o, "mode", json_string(pick(r, k_modes, 5)));
    if (chance(r, 10)) {
        char tf[96];
        if (chance(r, 50)) {
            snprintf(tf, sizeof tf, "ramp:%.3f,%.3f,%.3f", rreal(r, 0, 0.45),
                     rreal(r, 0.55, 1), rreal(r, 0.1, 1));
            json_object_set_new(o, "tf", json_string(tf));
        } else {
            json_object_set_new(o, "tf", json_string(pick(r, k_presets, 4)));
        }
    }
    if (chance(r, 10)) {
        if (chance(r, 30)) {
            json_object_set_new(o, "window", json_null());
        } else {
            double lo = rreal(r, 0, 150);
            json_object_set_new(o, "window", json_pack("[f,f]", lo, lo + rreal(r, 10, 100)));
        }
    }
    if (chance(r, 5))
        json_object_set_new(o, "gain", json_real(rreal(r, 0.001, 0.1)));
    if (chance(r, 15)) {
        static const char *const rs[] = {"bilinear", "nearest"};
        static const char *const cl[] = {"window", "ramp", "lut"};
        static const char *const sh[] = {"none", "phong"};
        json_t *hd = json_object();
        if (chance(r, 50))
            json_object_set_new(hd, "resample", json_string(pick(r, rs, 2)));
        if (chance(r, 50))
            json_object_set_new(hd, "classify", json_string(pick(r, cl, 3)));
        if (chance(r, 50))
            json_object_set_new(hd, "shade", json_string(pick(r, sh, 2)));
        if (chance(r, 30))
            json_object_set_new(hd, "warp", json_string(pick(r, rs, 2)));
        if (chance(r, 20))
            json_object_set_new(hd, "integrate", json_string(pick(r, k_modes, 5)));
        json_object_set_new(o, "handlers", hd);
    }
    if (chance(r, 15)) {
        json_t *p = json_object();
        switch (rint_in(r, 0, 7)) {
        case 0: json_object_set_new(p, "ea.termination", json_real(rreal(r, 0.99, 1))); break;
        case 1:
            json_object_set_new(p, "phong.ambient", json_real(rreal(r, 0, 1)));
            json_object_set_new(p, "phong.shininess", json_real(rreal(r, 1, 256)));
            json_object_set_new(p, "phong.two_sided", json_boolean(chance(r, 50)));
            break;
        case 2:
            json_object_set_new(p, "phong.light_az", json_real(rreal(r, -180, 180)));
            json_object_set_new(p, "phong.light_el", json_real(rreal(r, -90, 90)));
            break;
        case 3: json_object_set_new(p, "window.opacity", json_real(rreal(r, 0, 1))); break;
        case 4:
            json_object_set_new(p, "ramp.t0", json_real(rreal(r, 0, 0.45)));
            json_object_set_new(p, "ramp.t1", json_real(rreal(r, 0.55, 1)));
            json_object_set_new(p, "ramp.max_opacity", json_real(rreal(r, 0.05, 1)));
            break;
        case 5: json_object_set_new(p, "lut.colormap", json_string(pick(r, k_presets, 4))); break;
        case 6: json_object_set_new(p, "xray.gain", json_real(rreal(r, 0.001, 0.1))); break;
        default:
            json_object_set_new(p, "window.lo", json_null());
            json_object_set_new(p, "window.hi", json_null());
            break;
        }
        json_object_set_new(o, "params", p);
    }
    if (chance(r, 6)) {
        int e = rint_in(r, 0, 19);
        json_object_set_new(o, "engine", json_string(e < 13 ? "threads" : e < 16 ? "serial"
                                                     : e < 19 ? "grid" : "raycast"));
    }
    if (chance(r, 60)) {
        s->interactive = chance(r, 50);
        json_object_set_new(o, "interactive", json_boolean(s->interactive));
    }
    if (chance(r, 20))
        json_object_set_new(o, "still_ms", json_integer(rint_in(r, 10, 300)));
    if (chance(r, 10))
        json_object_set_new(o, "jpeg_quality", json_integer(rint_in(r, 20, 95)));
}

/* Connects, sets a small size and opens a volume (its still frame). */
static int session_start(soak *s)
{
    sc_context ctx = {0};
    json_t *o;
    int id;
    s->sessions++;
    if (sc_client_connect(&ctx, g_url, g_reply_ms, &s->c)) {
        FAIL(s, "connect: %s", ctx.msg);
        return -1;
    }
    if (!(o = await(s, "hello", -1)))
        return -1;
    json_decref(o);
    s->w = rint_in(&s->rng, 64, 128);
    s->h = rint_in(&s->rng, 64, 128);
    s->interactive = chance(&s->rng, 50);
    o = msg_new(s, "set", &id);
    json_object_set_new(o, "size", json_pack("[i,i]", s->w, s->h));
    json_object_set_new(o, "interactive", json_boolean(s->interactive));
    json_object_set_new(o, "still_ms", json_integer(rint_in(&s->rng, 10, 300)));
    if (send_json(s, o))   /* no volume yet: no frame, no reply */
        return -1;
    o = msg_new(s, "open", &id);
    json_object_set_new(o, "name", json_string(pick(&s->rng, k_volumes, 8)));
    if (send_json(s, o))
        return -1;
    if (!(o = await(s, "volume", id)))
        return -1;
    json_decref(o);
    return await_frame(s, id, 1);
}

static void session_end(soak *s)
{
    sc_client_destroy(&s->c);
}

static int act_set(soak *s)
{
    int id;
    json_t *o = msg_new(s, "set", &id);
    double t0;
    random_set(s, o);
    t0 = now_ms();
    if (send_json(s, o) || await_frame(s, id, !s->interactive))
        return -1;
    t0 = now_ms() - t0;
    add_sample(&s->lat, t0);
    if (t0 > s->max_lat) {
        s->max_lat = t0;
        snprintf(s->max_what, sizeof s->max_what, "client %d set %d: %s, waited %.1f ms "
                 "for a worker, rendered in %.1f ms, encoded in %.1f ms", s->idx, id,
                 s->f_what, s->f_wait_ms, s->f_frame_ms, s->f_encode_ms);
    }
    return 0;
}

/* Several sets at once: they coalesce; the frame of the last one comes. */
static int act_burst(soak *s)
{
    int id = 0, n = rint_in(&s->rng, 2, 8);
    for (int i = 0; i < n; i++) {
        json_t *o = msg_new(s, "set", &id);
        random_set(s, o);
        if (send_json(s, o))
            return -1;
    }
    /* the quality: the highest any of them asked for (a still if one of
     * them said interactive: false) */
    return await_frame(s, id, -1);
}

/* A set that is refused as a whole: its error, with its id. */
static int act_bad_set(soak *s)
{
    static const struct { const char *member, *json, *code; } bad[] = {
        {"size", "[5000, 64]", "too_large"},
        {"params", "{\"ea.termination\": 2}", "bad_param"},
        {"mode", "\"glow\"", "bad_param"},
        {"view", "\"left\"", "bad_field"},
        {"colour", "1", "bad_field"},
        {"still_ms", "0", "bad_field"},
        {"handlers", "{\"shade\": \"toon\"}", "bad_param"},
        {"window", "[1, \"x\"]", "bad_field"},
    };
    int k = rint_in(&s->rng, 0, 7), id;
    int w = s->w, h = s->h, inter = s->interactive;
    json_t *o = msg_new(s, "set", &id), *e;
    const char *code;
    random_set(s, o);   /* good members beside the bad one change nothing */
    s->w = w;
    s->h = h;
    s->interactive = inter;
    json_object_set_new(o, bad[k].member, json_loads(bad[k].json, JSON_DECODE_ANY, NULL));
    if (send_json(s, o) || !(e = await(s, "error", id)))
        return -1;
    code = json_string_value(json_object_get(e, "code"));
    if (!code || strcmp(code, bad[k].code))
        FAIL(s, "set %s: %s: error %s, expected %s (%s)", bad[k].member, bad[k].json,
             code ? code : "?", bad[k].code, json_string_value(json_object_get(e, "message")));
    json_decref(e);
    return s->failed ? -1 : 0;
}

static int act_render(soak *s)
{
    int id, still = chance(&s->rng, 50);
    json_t *o = msg_new(s, "render", &id);
    json_object_set_new(o, "quality", json_string(still ? "still" : "interactive"));
    if (send_json(s, o))
        return -1;
    return await_frame(s, id, still);
}

static int act_open(soak *s)
{
    int id;
    json_t *o = msg_new(s, "open", &id);
    json_object_set_new(o, "name", json_string(pick(&s->rng, k_volumes, 8)));
    if (send_json(s, o) || !(o = await(s, "volume", id)))
        return -1;
    json_decref(o);
    return await_frame(s, id, 1);
}

/* Announces an upload of a random small raw volume; fills *data, *n. */
static int upload_begin(soak *s, unsigned char **data, size_t *n, int *idp)
{
    int nx = rint_in(&s->rng, 4, 32), ny = rint_in(&s->rng, 4, 32), nz = rint_in(&s->rng, 4, 32);
    char raw[64], name[64];
    json_t *o;
    *n = (size_t)nx * ny * nz;
    if (!(*data = malloc(*n))) {
        FAIL(s, "out of memory");
        return -1;
    }
    for (size_t i = 0; i < *n; i++)
        (*data)[i] = (unsigned char)(((i % nx) * 7 + (i / nx % ny) * 5 + (i / nx / ny) * 3) ^
                                     (rnd(&s->rng) & 15));
    snprintf(raw, sizeof raw, "%dx%dx%d:uint8", nx, ny, nz);
    snprintf(name, sizeof name, "soak-%d-%d.raw", s->idx, s->next_id + 1);
    o = msg_new(s, "upload", idp);
    json_object_set_new(o, "name", json_string(name));
    json_object_set_new(o, "raw", json_string(raw));
    json_object_set_new(o, "bytes", json_integer((json_int_t)*n));
    return send_json(s, o);
}

static int send_bytes(soak *s, const unsigned char *p, size_t n)
{
    sc_context ctx = {0};
    if (sc_client_send(&ctx, s->c, p, n, 1)) {
        FAIL(s, "send binary: %s", ctx.msg);
        return -1;
    }
    return 0;
}

static int act_upload(soak *s)
{
    unsigned char *data = NULL;
    size_t n, done = 0;
    int id, rc = -1;
    json_t *o;
    if (upload_begin(s, &data, &n, &id) || !(o = await(s, "upload_ready", id)))
        goto out;
    json_decref(o);
    while (done < n) {
        size_t k = n - done;
        if (chance(&s->rng, 60) && k > 1)
            k = (size_t)rint_in(&s->rng, 1, (int)k);
        if (send_bytes(s, data + done, k))
            goto out;
        done += k;
    }
    if (!(o = await(s, "volume", id)))
        goto out;
    if (s->nvox != (long long)n)
        FAIL(s, "upload of %zu voxels: the volume has %lld", n, s->nvox);
    json_decref(o);
    rc = s->failed ? -1 : await_frame(s, id, 1);
out:
    free(data);
    return rc;
}

/* histogram (sums to the voxels), get (the size set), ping. */
static int act_query(soak *s)
{
    int id, k = rint_in(&s->rng, 0, 2);
    json_t *o;
    if (k == 0) {
        int bins = rint_in(&s->rng, 1, 4096);
        long long total = 0;
        json_t *counts;
        o = msg_new(s, "histogram", &id);
        json_object_set_new(o, "bins", json_integer(bins));
        if (send_json(s, o) || !(o = await(s, "histogram", id)))
            return -1;
        counts = json_object_get(o, "counts");
        for (size_t i = 0; i < json_array_size(counts); i++)
            total += json_integer_value(json_array_get(counts, i));
        if ((int)json_array_size(counts) != bins || total != s->nvox)
            FAIL(s, "histogram: %zu bins (asked %d), total %lld (voxels %lld)",
                 json_array_size(counts), bins, total, s->nvox);
    } else if (k == 1) {
        json_t *sz;
        if (send_json(s, msg_new(s, "get", &id)) || !(o = await(s, "state", id)))
            return -1;
        sz = json_object_get(o, "size");
        if (json_integer_value(json_array_get(sz, 0)) != s->w ||
            json_integer_value(json_array_get(sz, 1)) != s->h)
            FAIL(s, "state: size [%lld, %lld], set [%d, %d]",
                 (long long)json_integer_value(json_array_get(sz, 0)),
                 (long long)json_integer_value(json_array_get(sz, 1)), s->w, s->h);
    } else {
        if (send_json(s, msg_new(s, "ping", &id)) || !(o = await(s, "pong", id)))
            return -1;
    }
    json_decref(o);
    return s->failed ? -1 : 0;
}

/* An upload cancelled half way; the session goes on (a ping). */
static int act_cancel(soak *s)
{
    unsigned char *data = NULL;
    size_t n;
    int id, rc = -1;
    json_t *o;
    if (upload_begin(s, &data, &n, &id) || !(o = await(s, "upload_ready", id)))
        goto out;
    json_decref(o);
    if (n > 1 && send_bytes(s, data, (size_t)rint_in(&s->rng, 1, (int)n - 1)))
        goto out;
    o = json_object();
    json_object_set_new(o, "type", json_string("cancel"));
    if (send_json(s, o) || send_json(s, msg_new(s, "ping", &id)) ||
        !(o = await(s, "pong", id)))
        goto out;
    json_decref(o);
    rc = 0;
out:
    free(data);
    return rc;
}

/* The client library closes in the middle of an upload; a new session. */
static int act_drop_upload(soak *s)
{
    unsigned char *data = NULL;
    size_t n;
    int id, rc = -1;
    if (upload_begin(s, &data, &n, &id))
        goto out;
    if (chance(&s->rng, 70)) {
        json_t *o = await(s, "upload_ready", id);
        if (!o)
            goto out;
        json_decref(o);
        if (n > 1 && send_bytes(s, data, (size_t)rint_in(&s->rng, 1, (int)n - 1)))
            goto out;
    }
    session_end(s);
    rc = session_start(s);
out:
    free(data);
    return rc;
}

/* The client library closes while its frame renders (or is sent). */
static int act_drop_frame(soak *s)
{
    int id;
    json_t *o = msg_new(s, "set", &id);
    random_set(s, o);
    if (chance(&s->rng, 30)) {   /* a slower frame */
        json_object_set_new(o, "engine", json_string(chance(&s->rng, 30) ? "raycast" : "serial"));
        json_object_set_new(o, "mode", json_string("ea"));
        json_object_set_new(o, "handlers", json_pack("{s:s}", "shade", "phong"));
    }
    if (send_json(s, o))
        return -1;
    sleep_ms(rint_in(&s->rng, 0, 3) == 0 ? 0 : rint_in(&s->rng, 0, 12));
    session_end(s);
    return session_start(s);
}

/* A raw connection cut (a reset or a FIN) in the middle of a binary
 * WebSocket frame of an upload. */
static int act_raw_drop_upload(soak *s)
{
    char t[256];
    unsigned char data[8192];
    int fd = raw_open(chance(&s->rng, 50) ? 1024 : 0), nx = rint_in(&s->rng, 8, 20);
    size_t n = (size_t)nx * nx * nx, part;
    if (fd < 0) {
        FAIL(s, "raw connect failed");
        return -1;
    }
    if (chance(&s->rng, 50) && raw_wait_101(fd)) {
        FAIL(s, "raw upgrade refused");
        raw_close(fd, 1);
        return -1;
    }
    for (size_t i = 0; i < n; i++)
        data[i] = (unsigned char)(i * 13);
    snprintf(t, sizeof t, "{\"type\":\"upload\",\"id\":1,\"name\":\"raw%d.raw\","
             "\"raw\":\"%dx%dx%d:uint8\",\"bytes\":%zu}", s->idx, nx, nx, nx, n);
    part = (size_t)rint_in(&s->rng, 0, (int)n - 1);
    /* a whole first chunk sometimes, then a frame cut short */
    if (ws_text(fd, t, &s->rng) ||
        (chance(&s->rng, 40) && part > 0 && ws_send(fd, 2, data, part / 2, part / 2, &s->rng)) ||
        ws_send(fd, 2, data, n - part / 2, (size_t)rint_in(&s->rng, 0, (int)(n - part / 2) - 1),
                &s->rng)) {
        /* the server may have cut it already: not a failure */
    }
    sleep_ms(rint_in(&s->rng, 0, 5));
    raw_close(fd, chance(&s->rng, 70));
    return 0;
}

/* A raw connection with a small receive buffer, reset while the frame is
 * being sent: it reads the stream up to the frame and part of it. */
static int act_raw_drop_frame(soak *s)
{
    char t[256];
    int reads = chance(&s->rng, 60);
    /* 1 KiB: the kernel's window is then below what loopback TCP sends
     * promptly (seconds for the hello), so that one never reads */
    int fd = raw_open(reads ? (chance(&s->rng, 50) ? 2048 : 0) : 1024), op;
    uint64_t len;
    if (fd < 0) {
        FAIL(s, "raw connect failed");
        return -1;
    }
    snprintf(t, sizeof t, "{\"type\":\"set\",\"size\":[%d,%d],\"interactive\":false,"
             "\"mode\":\"%s\"}", rint_in(&s->rng, 96, 128), rint_in(&s->rng, 96, 128),
             pick(&s->rng, k_modes, 5));
    if (raw_wait_101(fd) || ws_text(fd, t, &s->rng)) {
        FAIL(s, "raw upgrade or send failed");
        raw_close(fd, 1);
        return -1;
    }
    snprintf(t, sizeof t, "{\"type\":\"open\",\"id\":2,\"name\":\"%s\"}",
             pick(&s->rng, k_volumes, 7));
    ws_text(fd, t, &s->rng);
    if (reads) {
        /* read to the first binary frame, then part of it */
        for (;;) {
            if (ws_header(fd, &op, &len)) {
                FAIL(s, "raw: the stream ended before a frame");
                raw_close(fd, 1);
                return -1;
            }
            if (op == 2) {
                ws_skip(fd, (uint64_t)rint_in(&s->rng, 0, (int)(len > 1 ? len - 1 : 0)));
                break;
            }
            if (ws_skip(fd, len))
                break;
        }
    } else {
        /* the hello, the volume and the frame wait in the server */
        sleep_ms(rint_in(&s->rng, 0, 40));
    }
    raw_close(fd, chance(&s->rng, 80));
    return 0;
}

/* The actions and their odds: action k when the draw (0..99) is below
 * its upto and not below the one before's. */
static const struct {
    int upto;
    const char *name;
    int (*run)(soak *);
} k_actions[] = {
    {52, "set", act_set},
    {60, "burst", act_burst},
    {64, "refused set", act_bad_set},
    {70, "render", act_render},
    {74, "open", act_open},
    {77, "upload", act_upload},
    {83, "query", act_query},
    {85, "cancel", act_cancel},
    {88, "drop upload", act_drop_upload},
    {92, "drop frame", act_drop_frame},
    {95, "raw drop upload", act_raw_drop_upload},
    {100, "raw drop frame", act_raw_drop_frame},
};
#define N_ACTIONS ((int)(sizeof k_actions / sizeof k_actions[0]))

static void *soak_main(void *arg)
{
    soak *s = arg;
    s->doing = "start";
    if (!session_start(s))
        while (s->frames < g_frames && !s->failed && !atomic_load(&g_stop)) {
            int r = rint_in(&s->rng, 0, 99), rc;
            double t0 = now_ms();
            s->actions++;
            int k = 0;
            while (r >= k_actions[k].upto)
                k++;
            s->doing = k_actions[k].name;
            s->n_kind[k]++;
            rc = k_actions[k].run(s);
            s->ms_kind[k] += now_ms() - t0;
            if (rc)
                break;
            r = rint_in(&s->rng, 0, 99);
            sleep_ms(r < 70 ? rint_in(&s->rng, 0, 5) : r < 95 ? rint_in(&s->rng, 5, 40)
                                                             : rint_in(&s->rng, 150, 350));
        }
    s->doing = "done";
    session_end(s);
    atomic_fetch_sub(&g_active, 1);
    return NULL;
}

/* ---- readers that never read ---------------------------------------------- */

typedef struct reader {
    int idx;
    uint64_t rng;
    int raw;
    int sent, cut;   /* messages sent; the server closed it (send failed) */
} reader;

static void *reader_main(void *arg)
{
    reader *r = arg;
    char t[256];
    if (r->raw) {
        /* tiny receive buffer; reads only the upgrade's answer */
        int fd = raw_open(1024);
        if (fd < 0 || raw_wait_101(fd)) {
            r->cut = 1;
            if (fd >= 0)
                close(fd);
            return NULL;
        }
        ws_text(fd, "{\"type\":\"set\",\"size\":[128,128],\"interactive\":false}", &r->rng);
        ws_text(fd, "{\"type\":\"open\",\"name\":\"demo:shepp-logan:64\"}", &r->rng);
        for (int i = 0; !atomic_load(&g_stop); i++) {
            if (i % 20 == 9)
                snprintf(t, sizeof t, "{\"type\":\"histogram\",\"bins\":4096}");
            else if (i % 20 == 19)
                snprintf(t, sizeof t, "{\"type\":\"get\"}");
            else
                snprintf(t, sizeof t, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,%d,0]}",
                         i, rint_in(&r->rng, -180, 180), rint_in(&r->rng, -90, 90));
            if (ws_text(fd, t, &r->rng)) {
                r->cut = 1;
                break;
            }
            r->sent++;
            sleep_ms(15);
        }
        while (!atomic_load(&g_stop))
            sleep_ms(20);
        raw_close(fd, 1);
    } else {
        /* the client library, which reads only while it sends: 150
         * requests, then it stops servicing the connection altogether */
        sc_context ctx = {0};
        sc_client *c = NULL;
        if (sc_client_connect(&ctx, g_url, g_reply_ms, &c)) {
            r->cut = 1;
            return NULL;
        }
        for (int i = 0; i < 150 && !atomic_load(&g_stop); i++) {
            if (i == 0)
                    snprintf(t, sizeof t, "{\"type\":\"set\",\"size\":[128,128],"
                         "\"interactive\":false}");
            else if (i == 1)
                snprintf(t, sizeof t, "{\"type\":\"open\",\"name\":\"demo:shepp-logan:48\"}");
            else if (i % 10 == 0)
                snprintf(t, sizeof t, "{\"type\":\"histogram\",\"bins\":4096}");
            else
                snprintf(t, sizeof t, "{\"type\":\"set\",\"view\":[%d,%d,0]}",
                         rint_in(&r->rng, -180, 180), rint_in(&r->rng, -90, 90));
            if (sc_client_send(&ctx, c, t, strlen(t), 0)) {
                r->cut = 1;
                break;
            }
            r->sent++;
        }
        while (!atomic_load(&g_stop))
            sleep_ms(20);
        sc_client_destroy(&c);
    }
    return NULL;
}

/* ---- the probe -------------------------------------------------------------- */

/* One probe request: a still frame of a new view; its latency in ms, or
 * a negative number after a failure. */
static double probe_once(soak *p)
{
    int id;
    json_t *o = msg_new(p, "set", &id);
    double t0;
    json_object_set_new(o, "view", json_pack("[i,i,i]", (id * 37) % 360 - 180, 20, 0));
    t0 = now_ms();
    if (send_json(p, o) || await_frame(p, id, 1))
        return -1;
    return now_ms() - t0;
}

static int probe_start(soak *p)
{
    sc_context ctx = {0};
    json_t *o;
    int id;
    p->doing = "probe";
    if (sc_client_connect(&ctx, g_url, g_reply_ms, &p->c)) {
        FAIL(p, "probe connect: %s", ctx.msg);
        return -1;
    }
    if (!(o = await(p, "hello", -1)))
        return -1;
    json_decref(o);
    p->w = p->h = 96;
    o = msg_new(p, "set", &id);
    json_object_set_new(o, "size", json_pack("[i,i]", 96, 96));
    json_object_set_new(o, "mode", json_string("mip"));
    json_object_set_new(o, "interactive", json_false());
    if (send_json(p, o))
        return -1;
    o = msg_new(p, "open", &id);
    json_object_set_new(o, "name", json_string("demo:shepp-logan:64"));
    if (send_json(p, o) || !(o = await(p, "volume", id)))
        return -1;
    json_decref(o);
    return await_frame(p, id, 1);
}

/* ---- the capacity check ------------------------------------------------------ */

/* max clients at once all get hello: no session slot was lost. */
static int capacity_check(int max, int *got)
{
    sc_client **cs = calloc((size_t)max, sizeof *cs);
    int ok = 0;
    if (!cs)
        return -1;
    for (int i = 0; i < max; i++) {
        sc_context ctx = {0};
        sc_client_msg m;
        json_t *o;
        if (sc_client_connect(&ctx, g_url, g_reply_ms, &cs[i])) {
            fprintf(stderr, "capacity: client %d: %s\n", i, ctx.msg);
            break;
        }
        if (sc_client_recv(&ctx, cs[i], g_reply_ms, &m)) {
            fprintf(stderr, "capacity: client %d: %s\n", i, ctx.msg);
            break;
        }
        o = m.binary ? NULL : json_loadb((const char *)m.data, m.len, 0, NULL);
        sc_client_msg_free(&m);
        if (!o || strcmp(type_of(o), "hello")) {
            fprintf(stderr, "capacity: client %d of %d got %s %s\n", i + 1, max,
                    o ? type_of(o) : "(not JSON)",
                    o ? json_string_value(json_object_get(o, "code")) : "");
            json_decref(o);
            break;
        }
        json_decref(o);
        ok++;
    }
    for (int i = 0; i < max; i++)
        sc_client_destroy(&cs[i]);
    free(cs);
    *got = ok;
    return ok == max ? 0 : -1;
}

/* ---- main ----------------------------------------------------------------------- */

static void *watchdog_main(void *arg)
{
    soak *all = arg;
    for (int t = 0; t < g_deadline_s * 10; t++) {
        if (atomic_load(&g_done))
            return NULL;
        sleep_ms(100);
    }
    fprintf(stderr, "FAIL soak: not finished after %d s (SC_SOAK_DEADLINE_S); "
            "seed %llu; clients still running:\n", g_deadline_s, (unsigned long long)g_seed);
    for (int i = 0; i < g_clients; i++)
        if (strcmp(all[i].doing ? all[i].doing : "", "done"))
            fprintf(stderr, "  client %d: %d frames, action %d: %s\n", i, all[i].frames,
                    all[i].actions, all[i].doing ? all[i].doing : "?");
    fflush(stderr);
    _exit(1);
}

static int parse_url(const char *url)
{
    const char *p = strstr(url, "://"), *colon, *tok;
    if (!p)
        return -1;
    p += 3;
    colon = strchr(p, ':');
    tok = strstr(url, "token=");
    if (!colon || !tok || (size_t)(colon - p) >= sizeof g_host)
        return -1;
    memcpy(g_host, p, (size_t)(colon - p));
    g_host[colon - p] = '\0';
    g_port = atoi(colon + 1);
    snprintf(g_token, sizeof g_token, "%s", tok + 6);
    return g_port > 0 ? 0 : -1;
}

static int g_checks_failed;

static void check(int ok, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

static void check(int ok, const char *fmt, ...)
{
    va_list ap;
    printf("%s ", ok ? "ok  " : "FAIL");
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    putchar('\n');
    g_checks_failed += !ok;
}

int main(int argc, char **argv)
{
    soak *cl, probe;
    reader *rd;
    pthread_t *th, *rth, sampler, watchdog;
    samples base = {0}, during = {0}, all_lat = {0};
    long rss_start, rss_base, rss_after, rss_peak;
    int fds_start, fds_after, thr_start, thr_after, probe_fail = 0, cap_got = 0;
    long frames = 0, n[12] = {0};
    double ms_kind[12] = {0};
    const soak *slowest = NULL;
    int min_frames = 1 << 30, readers_cut = 0;
    double t_start, t_soak, t_soak_end;

    if (argc != 3) {
        fprintf(stderr, "usage: soak_client URL SERVER_PID (see tests/cli_soak.sh)\n");
        return 2;
    }
    snprintf(g_url, sizeof g_url, "%s", argv[1]);
    g_pid = (pid_t)atoi(argv[2]);
    if (parse_url(g_url)) {
        fprintf(stderr, "soak_client: cannot parse %s\n", g_url);
        return 2;
    }
    g_clients = (int)env_long("SC_SOAK_CLIENTS", 32);
    g_frames = (int)env_long("SC_SOAK_FRAMES", 200);
    g_readers = (int)env_long("SC_SOAK_READERS", 4);
    g_reply_ms = (int)env_long("SC_SOAK_REPLY_MS", 30000);
    g_settle_ms = (int)env_long("SC_SOAK_SETTLE_MS", 3000);
    g_max_sessions = (int)env_long("SC_SOAK_MAX_SESSIONS", 0);
    g_deadline_s = (int)env_long("SC_SOAK_DEADLINE_S", 300);
    g_asan = (int)env_long("SC_SOAK_ASAN", 0);
    g_rss_check = (int)env_long("SC_SOAK_RSS_CHECK", !g_asan);
    g_verbose = (int)env_long("SC_SOAK_VERBOSE", 0);
    g_lat_factor = env_double("SC_SOAK_LAT_FACTOR", 60);
    g_lat_slack_ms = env_double("SC_SOAK_LAT_SLACK_MS", 100);
    g_rss_tol_mib = env_double("SC_SOAK_RSS_TOL_MIB", 20);
    {
        const char *sv = getenv("SC_SOAK_SEED");
        if (sv && *sv) {
            g_seed = strtoull(sv, NULL, 0);
        } else {
            uint64_t x = sc_now_ns() ^ ((uint64_t)getpid() << 32);
            g_seed = rnd(&x) % 1000000000ull;
        }
    }
    printf("soak: seed %llu (replay: SC_SOAK_SEED=%llu), %d clients x %d frames, "
           "%d readers that never read, server pid %d\n", (unsigned long long)g_seed,
           (unsigned long long)g_seed, g_clients, g_frames, g_readers, (int)g_pid);
    fflush(stdout);

    cl = calloc((size_t)g_clients, sizeof *cl);
    th = calloc((size_t)g_clients, sizeof *th);
    rd = calloc((size_t)(g_readers ? g_readers : 1), sizeof *rd);
    rth = calloc((size_t)(g_readers ? g_readers : 1), sizeof *rth);
    if (!cl || !th || !rd || !rth)
        return 2;
    pthread_create(&watchdog, NULL, watchdog_main, cl);

    /* 1. start */
    rss_start = proc_kib("VmRSS");
    fds_start = proc_fds();
    thr_start = (int)proc_kib("Threads");
    t_start = now_ms();

    /* 2. the baseline: the probe alone */
    memset(&probe, 0, sizeof probe);
    probe.idx = -1;
    probe.rng = g_seed;
    if (probe_start(&probe)) {
        check(0, "probe: cannot start");
        return 1;
    }
    for (int i = 0; i < 110 && !probe.failed; i++) {
        double ms = probe_once(&probe);
        if (i >= 10 && ms >= 0)   /* the first 10: warm-up */
            add_sample(&base, ms);
        sleep_ms(20);
    }
    rss_base = proc_kib("VmRSS");
    atomic_store(&g_rss_peak_kib, rss_base);

    /* 3. the soak */
    pthread_create(&sampler, NULL, sampler_main, NULL);
    atomic_store(&g_active, g_clients);
    t_soak = now_ms();
    for (int i = 0; i < g_readers; i++) {
        uint64_t x = g_seed + 1000000u + (uint64_t)i;
        rd[i].idx = i;
        rd[i].rng = rnd(&x);
        rd[i].raw = i % 2 == 0;
        pthread_create(&rth[i], NULL, reader_main, &rd[i]);
    }
    for (int i = 0; i < g_clients; i++) {
        uint64_t x = g_seed + (uint64_t)i;
        cl[i].idx = i;
        cl[i].rng = rnd(&x);
        cl[i].doing = "not started";
        pthread_create(&th[i], NULL, soak_main, &cl[i]);
    }
    while (atomic_load(&g_active) > 0 && !probe.failed) {
        /* "during the soak": at least 3/4 of the clients ran all along */
        int before = atomic_load(&g_active);
        double ms = probe_once(&probe);
        if (ms >= 0 && before * 4 >= g_clients * 3 && atomic_load(&g_active) * 4 >= g_clients * 3)
            add_sample(&during, ms);
        sleep_ms(20);
    }
    probe_fail = probe.failed;
    if (probe.failed)
        atomic_store(&g_stop, 1);   /* the others stop too */
    for (int i = 0; i < g_clients; i++)
        pthread_join(th[i], NULL);
    t_soak_end = now_ms();
    atomic_store(&g_stop, 1);
    for (int i = 0; i < g_readers; i++)
        pthread_join(rth[i], NULL);
    pthread_join(sampler, NULL);
    sc_client_destroy(&probe.c);
    rss_peak = atomic_load(&g_rss_peak_kib);

    /* 4. after */
    sleep_ms(g_settle_ms);
    rss_after = proc_kib("VmRSS");
    fds_after = proc_fds();
    thr_after = (int)proc_kib("Threads");
    if (g_max_sessions > 0)
        capacity_check(g_max_sessions, &cap_got);

    for (int i = 0; i < g_clients; i++) {
        soak *s = &cl[i];
        frames += s->frames;
        if (s->frames < min_frames)
            min_frames = s->frames;
        for (int k = 0; k < N_ACTIONS; k++) {
            n[k] += s->n_kind[k];
            ms_kind[k] += s->ms_kind[k];
        }
        if (!slowest || s->max_lat > slowest->max_lat)
            slowest = s;
        for (size_t k = 0; k < s->lat.n; k++)
            add_sample(&all_lat, s->lat.v[k]);
        free(s->lat.v);
    }
    for (int i = 0; i < g_readers; i++)
        readers_cut += rd[i].cut;

    {
        double b50 = pct(&base, 0.5), b95 = pct(&base, 0.95);
        double d50 = pct(&during, 0.5), d95 = pct(&during, 0.95);
        double lim50 = g_lat_factor * b50 + g_lat_slack_ms;
        double lim95 = g_lat_factor * b95 + g_lat_slack_ms;
        double tol_kib = g_rss_tol_mib * 1024.0;
        printf("soak: actions (count, mean ms):");
        for (int k = 0; k < N_ACTIONS; k++)
            printf("%s %s %ld %.1f", k ? "," : "", k_actions[k].name, n[k],
                   ms_kind[k] / (double)(n[k] ? n[k] : 1));
        putchar('\n');
        if (slowest && slowest->max_lat > 0)
            printf("soak: slowest set -> frame %.1f ms: %s\n", slowest->max_lat,
                   slowest->max_what);
        printf("soak: summary: seed %llu; %d clients: %ld frames (min %d per client) in %.1f s; "
               "disconnects: %ld mid-upload + %ld raw mid-upload, %ld mid-frame + %ld raw "
               "mid-frame; %d never-readers (%d cut by the server); "
               "RSS MiB start %.1f, after baseline %.1f, peak %.1f, after %.1f; "
               "fds %d -> %d; threads %d -> %d; "
               "probe latency ms: baseline p50 %.2f p95 %.2f (n %zu), soak p50 %.2f p95 %.2f "
               "(n %zu), ratio p50 %.1f p95 %.1f; "
               "clients' set->frame p50 %.2f p95 %.2f max %.2f ms; "
               "total %.1f s\n",
               (unsigned long long)g_seed, g_clients, frames, min_frames,
               (t_soak_end - t_soak) / 1000.0, n[8], n[10], n[9], n[11], g_readers,
               readers_cut, rss_start / 1024.0, rss_base / 1024.0, rss_peak / 1024.0,
               rss_after / 1024.0, fds_start, fds_after, thr_start, thr_after, b50, b95,
               base.n, d50, d95, during.n, d50 / b50, d95 / b95, pct(&all_lat, 0.5),
               pct(&all_lat, 0.95), pct(&all_lat, 1.0), (now_ms() - t_start) / 1000.0);
        check(atomic_load(&g_failures) == 0 && min_frames >= g_frames && !probe_fail,
              "every client got its %d frames and every reply it expected (%d failures)",
              g_frames, atomic_load(&g_failures));
        check(during.n >= 20, "probe: %zu samples during the soak (>= 20)", during.n);
        check(d50 <= lim50, "probe p50 during the soak %.2f ms <= %.0f x baseline p50 %.2f "
              "+ %.0f ms = %.2f ms", d50, g_lat_factor, b50, g_lat_slack_ms, lim50);
        check(d95 <= lim95, "probe p95 during the soak %.2f ms <= %.0f x baseline p95 %.2f "
              "+ %.0f ms = %.2f ms", d95, g_lat_factor, b95, g_lat_slack_ms, lim95);
        if (!g_rss_check)
            printf("skip RSS after %.1f MiB vs %.1f MiB after the baseline: %s\n",
                   rss_after / 1024.0, rss_base / 1024.0,
                   g_asan ? "ASan build (quarantine and shadow memory; LeakSanitizer "
                            "checks leaks at exit)"
                          : "SC_SOAK_RSS_CHECK=0 (glibc's dynamic mmap threshold keeps "
                            "freed memory)");
        else
            check(rss_after >= 0 && rss_after <= rss_base + tol_kib,
                  "RSS after %.1f MiB <= after-baseline %.1f MiB + %.0f MiB (peak %.1f MiB)",
                  rss_after / 1024.0, rss_base / 1024.0, g_rss_tol_mib, rss_peak / 1024.0);
        check(fds_after == fds_start, "open descriptors back to %d (now %d)", fds_start,
              fds_after);
        check(thr_after == thr_start, "threads back to %d (now %d)", thr_start, thr_after);
        if (g_max_sessions > 0)
            check(cap_got == g_max_sessions, "%d of %d sessions at once after the soak",
                  cap_got, g_max_sessions);
    }
    free(base.v);
    free(during.v);
    free(all_lat.v);
    free(cl);
    free(th);
    free(rd);
    free(rth);
    atomic_store(&g_done, 1);
    pthread_join(watchdog, NULL);
    return g_checks_failed ? 1 : 0;
}
