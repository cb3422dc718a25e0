/* shearcast serve: the render server (docs/protocol.md).  The first line
 * on standard output is the URL to open, token included. */
#include <pthread.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include <shearcast/server.h>
#include "cli.h"

static const char serve_head[] =
    "usage: shearcast serve [options]\n"
    "\n"
    "Serves the browser client at / and the WebSocket protocol at /ws\n"
    "(docs/protocol.md).  Prints the URL to open (with the access token) as\n"
    "the first line; stops cleanly on Ctrl-C (SIGINT) or SIGTERM.\n"
    "\n";

#define O(f) offsetof(sc_server_options, f)
static const sc_option serve_options[] = {
    {{"port", "TCP port (default 8080; 0 picks a free one)", SC_PARAM_INT, O(port),
      {.i = 8080}, 0, 65535}, .metavar = "PORT"},
    {{"listen", "address to bind (default 127.0.0.1: this machine\n"
      "only; 0.0.0.0 for every interface)", SC_PARAM_STRING, O(listen)},
     .metavar = "ADDR"},
    {{"data", "volumes clients may open (names relative to DIR)", SC_PARAM_STRING,
      O(data_dir)}, .metavar = "DIR"},
    {{"open", "the volume every new session starts with: a file\n"
      "under --data, or demo[:NAME[:N]]", SC_PARAM_STRING, O(open)},
     .metavar = "NAME"},
    {{"open-raw", "its raw spec NXxNYxNZ:TYPE[:ENDIAN], if raw", SC_PARAM_STRING,
      O(open_raw)}, .metavar = "SPEC"},
    {{"token", "access token (default: a random one); letters,\n"
      "digits, - _ .; at least 16 characters beyond\n"
      "loopback", SC_PARAM_STRING, O(token)}, .metavar = "T"},
    {{"web", "the browser client's files (default: the installed\n"
      "copy, PREFIX/share/shearcast/web, else the source\n"
      "tree's web/)", SC_PARAM_STRING, O(web_dir)}, .metavar = "DIR"},
    {{"cert", "TLS (https, wss) with this PEM certificate", SC_PARAM_STRING,
      O(cert)}, .metavar = "FILE"},
    {{"key", "and this PEM private key (both or neither)", SC_PARAM_STRING, O(key)},
     .metavar = "FILE"},
    {{"engine", "default engine of a session (threads, serial,\n"
      "grid, raycast; default threads).  Under mpirun\n"
      "rank 0 serves and every rank renders: mpi-columns\n"
      "(default) or mpi-bricks", .offset = O(engine)},
     .metavar = "E", .parse = sc_option_engine},
    {{"threads", "engine threads per frame (0, the default: all cores)",
      SC_PARAM_INT, O(threads), {.i = 0}, 0, 1024}, .metavar = "N"},
    {{"workers", "frames rendered at once (default 1)", SC_PARAM_INT, O(workers),
      {.i = 0}, 1, 64}, .metavar = "N"},
    {{"max-sessions", "connections at once (default 32)", SC_PARAM_INT,
      O(max_sessions), {.i = 0}, 1, 4096}, .metavar = "N"},
    {{"max-upload", "largest upload (default half the memory)",
      .offset = O(max_upload)}, .metavar = "SIZE", .parse = sc_option_bytes},
    {{"max-memory", "largest volume, voxel bytes (default half the memory)",
      .offset = O(max_volume)}, .metavar = "SIZE", .parse = sc_option_bytes},
    {{"max-message", "largest text message (default 1M)",
      .offset = O(max_message)}, .metavar = "SIZE", .parse = sc_option_bytes},
    {{"still-ms", "quiet time before the still frame (default 250)", SC_PARAM_INT,
      O(still_ms), {.i = 0}, 1, 60000}, .metavar = "MS"},
    {{"frame-budget", "time budget of an interactive frame: one that\n"
      "takes longer makes the next ones render from a\n"
      "copy of the volume at half (then a quarter) the\n"
      "resolution until they fit; the still frame is\n"
      "always full (default 50; 0: always full)", SC_PARAM_INT,
      O(frame_budget_ms), {.i = 50}, 0, 60000}, .metavar = "MS"},
    {{NULL}}};

static sc_server *g_server;

/* The installed browser client: SC_INSTALLED_WEB is the data folder
 * relative to the folder of the installed executable (cmake/package.cmake:
 * "../share/shearcast/web"), found through /proc/self/exe, so an install
 * under any --prefix serves its own copy.  NULL when that folder has no
 * index.html (the build tree's binary): the library then serves the source
 * tree's web/. */
static const char *installed_web(char *buf, size_t size)
{
#ifdef SC_INSTALLED_WEB
    char exe[4096], *slash;
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0)
        return NULL;
    exe[n] = '\0';
    if (!(slash = strrchr(exe, '/')))
        return NULL;
    *slash = '\0';
    if ((size_t)snprintf(buf, size, "%s/%s/index.html", exe, SC_INSTALLED_WEB) >= size ||
        access(buf, R_OK))
        return NULL;
    buf[strlen(buf) - strlen("/index.html")] = '\0';
    return buf;
#else
    (void)buf;
    (void)size;
    return NULL;
#endif
}

static void on_signal(int sig)
{
    (void)sig;
    sc_server_stop(g_server);
    /* under mpirun: the launcher's SIGTERM (another rank ended, or the
     * user): a frame waiting in MPI checks the ranks now */
    sc_mpi_interrupt();
}

static void *service(void *arg)
{
    sc_context ctx = {0};
    sc_server_run(&ctx, arg);
    return NULL;
}

/* mpirun -n N shearcast serve: rank 0 serves, every rank renders. */
static int serve_mpi(sc_server_options *o, int engine_given)
{
    sc_context ctx = {0};
    pthread_t th;
    int rc = SC_OK;
    if (!engine_given)
        o->engine = SC_ENGINE_MPI_COLUMNS;
    o->mpi = 1;
    if (sc_mpi_rank() == 0)
        rc = sc_server_create(&ctx, o, &g_server);
    else if (!(sc_engine_class_get(o->engine)->flags & SC_ENGINE_DISTRIBUTED))
        rc = SC_EINVAL;   /* rank 0 says why */
    if (sc_mpi_agree(&ctx, rc))
        return cli_report(&ctx);
    if (sc_mpi_rank() != 0) {
        if (sc_server_follow(&ctx, o->engine, o->max_volume))
            return cli_report(&ctx);
        return CLI_OK;
    }
    printf("%s\n", sc_server_url(g_server));
    fflush(stdout);
    fprintf(stderr, "shearcast: serving on port %d with %d MPI ranks (%s); Ctrl-C "
            "stops\n", sc_server_port(g_server), sc_mpi_size(), sc_engine_name(o->engine));
    pthread_create(&th, NULL, service, g_server);
    rc = sc_server_work(&ctx, g_server);   /* MPI from this thread only */
    pthread_join(th, NULL);
    sc_server_destroy(&g_server);
    if (rc)
        return cli_report(&ctx);
    fprintf(stderr, "shearcast: stopped\n");
    return CLI_OK;
}

int cli_serve(int argc, char **argv)
{
    sc_context ctx = {0};
    sc_server_options o = {0};
    double mpi_timeout = SC_MPI_TIMEOUT_DEFAULT;
    const sc_option_group groups[] = {{NULL, serve_options, &o},
                                      {NULL, cli_mpi_timeout_option, &mpi_timeout}, {NULL}};
    struct sigaction sa;
    char web[4096 + 64];
    int rc, engine_given;

    o.engine = SC_ENGINE_COUNT;   /* not given */
    rc = cli_options("serve", argc, argv, groups, NULL, NULL, serve_head, NULL);
    if (rc != CLI_GO)
        return rc;
    sc_mpi_set_timeout(mpi_timeout);
    if (!o.web_dir)
        o.web_dir = installed_web(web, sizeof web);
    engine_given = o.engine != SC_ENGINE_COUNT;
    if (!engine_given)
        o.engine = SC_ENGINE_THREADS;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    if (sc_mpi_size() > 1) {
        /* mpirun delivers SIGINT/SIGTERM to every rank: only rank 0 acts */
        if (sc_mpi_rank() == 0) {
            sigaction(SIGINT, &sa, NULL);
            sigaction(SIGTERM, &sa, NULL);
        } else {
            signal(SIGINT, SIG_IGN);
            signal(SIGTERM, SIG_IGN);
        }
        signal(SIGPIPE, SIG_IGN);
        return serve_mpi(&o, engine_given);
    }
    if (sc_engine_class_get(o.engine)->flags & SC_ENGINE_DISTRIBUTED) {
        char names[160];
        sc_engine_list(0, SC_ENGINE_DISTRIBUTED, names, sizeof names);
        return cli_usage_error("serve: --engine %s: the server runs %s (the MPI engines "
                               "under mpirun)", sc_engine_name(o.engine), names);
    }
    if (sc_server_create(&ctx, &o, &g_server))
        return cli_report(&ctx);
    printf("%s\n", sc_server_url(g_server));
    fflush(stdout);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    fprintf(stderr, "shearcast: serving on port %d; Ctrl-C stops\n",
            sc_server_port(g_server));
    rc = sc_server_run(&ctx, g_server);
    sc_server_destroy(&g_server);
    if (rc)
        return cli_report(&ctx);
    fprintf(stderr, "shearcast: stopped\n");
    return CLI_OK;
}
