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
#include "soak.h"

/* ---- settings (soak.h says what they are) -------------------------------- */

int g_clients, g_frames, g_readers, g_reply_ms, g_settle_ms, g_max_sessions;
int g_asan, g_rss_check, g_verbose, g_deadline_s;
double g_lat_factor, g_lat_slack_ms, g_rss_tol_mib;
uint64_t g_seed;
pid_t g_pid;
char g_url[512];
char g_host[64], g_token[200];
int g_port;

atomic_int g_active;        /* soak clients still running */
atomic_int g_stop;          /* readers and the sampler: leave */
atomic_int g_done;          /* main finished (the watchdog) */
atomic_long g_rss_peak_kib;
atomic_int g_failures;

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

/* The URL, the server's pid and the SC_SOAK_* settings; prints the seed.
 * 0, or the exit status after a usage error. */
static int settings(int argc, char **argv)
{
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
    return 0;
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
    int rc;

    if ((rc = settings(argc, argv)) != 0)
        return rc;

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

