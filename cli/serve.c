/* shearcast serve: the render server (docs/protocol.md).  The first line
 * on standard output is the URL to open, token included. */
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include <shearcast/server.h>
#include "cli.h"

static const char serve_help[] =
    "usage: shearcast serve [options]\n"
    "\n"
    "Serves the browser client at / and the WebSocket protocol at /ws\n"
    "(docs/protocol.md).  Prints the URL to open (with the access token) as\n"
    "the first line; stops cleanly on Ctrl-C (SIGINT) or SIGTERM.\n"
    "\n"
    "  --port PORT           TCP port (default 8080; 0 picks a free one)\n"
    "  --listen ADDR         address to bind (default 127.0.0.1: this machine\n"
    "                        only; 0.0.0.0 for every interface)\n"
    "  --data DIR            volumes clients may open (names relative to DIR)\n"
    "  --open NAME           the volume every new session starts with: a file\n"
    "                        under --data, or demo[:NAME[:N]]\n"
    "  --open-raw SPEC       its raw spec NXxNYxNZ:TYPE[:ENDIAN], if raw\n"
    "  --token T             access token (default: a random one); letters,\n"
    "                        digits, - _ .; at least 16 characters beyond\n"
    "                        loopback\n"
    "  --web DIR             the browser client's files (default: the source\n"
    "                        tree's web/)\n"
    "  --cert FILE --key FILE  TLS (https, wss) with this PEM certificate\n"
    "  --engine E            default engine of a session (threads, serial,\n"
    "                        grid, raycast; default threads).  Under mpirun\n"
    "                        rank 0 serves and every rank renders: mpi-columns\n"
    "                        (default) or mpi-bricks\n"
    "  --threads N           engine threads per frame (default all cores)\n"
    "  --workers N           frames rendered at once (default 1)\n"
    "  --max-sessions N      connections at once (default 32)\n"
    "  --max-upload SIZE     largest upload (default half the memory)\n"
    "  --max-memory SIZE     largest volume, voxel bytes (default half the memory)\n"
    "  --max-message SIZE    largest text message (default 1M)\n"
    "  --still-ms MS         quiet time before the still frame (default 250)\n";

static sc_server *g_server;

static void on_signal(int sig)
{
    (void)sig;
    sc_server_stop(g_server);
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

static int parse_int(const char *opt, const char *v, long lo, long hi, int *out)
{
    char *end;
    long n = strtol(v, &end, 10);
    if (end == v || *end || n < lo || n > hi)
        return cli_usage_error("%s '%s': expected an integer %ld..%ld", opt, v,
                               lo, hi);
    *out = (int)n;
    return CLI_OK;
}

int cli_serve(int argc, char **argv)
{
    sc_context ctx = {0};
    sc_server_options o = {0};
    struct sigaction sa;
    int rc;

    int engine_given = 0;
    o.port = 8080;
    o.engine = SC_ENGINE_THREADS;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(serve_help, stdout);
            return CLI_OK;
        }
        if (i + 1 >= argc)
            return cli_usage_error("serve: %s needs a value (see shearcast "
                                   "serve --help)", a);
        v = argv[++i];
        if (!strcmp(a, "--port")) {
            if (parse_int(a, v, 0, 65535, &o.port))
                return CLI_BAD;
        } else if (!strcmp(a, "--listen")) {
            o.listen = v;
        } else if (!strcmp(a, "--data")) {
            o.data_dir = v;
        } else if (!strcmp(a, "--open")) {
            o.open = v;
        } else if (!strcmp(a, "--open-raw")) {
            o.open_raw = v;
        } else if (!strcmp(a, "--token")) {
            o.token = v;
        } else if (!strcmp(a, "--web")) {
            o.web_dir = v;
        } else if (!strcmp(a, "--cert")) {
            o.cert = v;
        } else if (!strcmp(a, "--key")) {
            o.key = v;
        } else if (!strcmp(a, "--engine")) {
            if (sc_engine_parse(&ctx, v, &o.engine))
                return cli_report(&ctx);
            engine_given = 1;
        } else if (!strcmp(a, "--threads")) {
            if (parse_int(a, v, 1, 1024, &o.threads))
                return CLI_BAD;
        } else if (!strcmp(a, "--workers")) {
            if (parse_int(a, v, 1, 64, &o.workers))
                return CLI_BAD;
        } else if (!strcmp(a, "--max-sessions")) {
            if (parse_int(a, v, 1, 4096, &o.max_sessions))
                return CLI_BAD;
        } else if (!strcmp(a, "--still-ms")) {
            if (parse_int(a, v, 1, 60000, &o.still_ms))
                return CLI_BAD;
        } else if (!strcmp(a, "--max-upload") || !strcmp(a, "--max-memory") ||
                   !strcmp(a, "--max-message")) {
            size_t n;
            if (cli_parse_size(&ctx, v, &n)) {
                sc_error_prefix(&ctx, a);
                return cli_report(&ctx);
            }
            if (!strcmp(a, "--max-upload"))
                o.max_upload = n;
            else if (!strcmp(a, "--max-memory"))
                o.max_volume = n;
            else
                o.max_message = n;
        } else {
            return cli_usage_error("serve: unknown option '%s' (see shearcast "
                                   "serve --help)", a);
        }
    }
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
