/* cli: the shearcast command, one thin file per subcommand over the library.
 *
 * shearcast: the command-line tool.  Dispatches to one file per
 * subcommand. */
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <shearcast/mpi.h>
#include "cli.h"

static int g_stderr = -1;   /* a rank past 0: its stderr before /dev/null */

/* Under mpirun, SIGTERM (or SIGINT) on rank 0 is OpenMPI's launcher ending
 * the job — after another rank ended, or on the user's Ctrl-C — with a
 * SIGKILL one second later: the MPI step in progress checks which ranks
 * still answer and fails with their names (sc_mpi_interrupt). */
static void on_term(int sig)
{
    (void)sig;
    sc_mpi_interrupt();
}

void cli_mpi_end(int status)
{
    sc_context ctx = {0};
    if (!sc_mpi_failure(&ctx))
        return;
    if (sc_mpi_failure_reporter()) {
        /* rank 0 printed it already (cli_report); another rank prints
         * where rank 0 would have — two seconds later, for it may be a
         * rank that was itself stopped and woke to a job the launcher is
         * ending (a SIGCONT, SIGTERM, and SIGKILL one second later: then
         * it ends before it prints) */
        if (sc_mpi_rank() > 0 && g_stderr >= 0) {
            struct timespec ts = {2, 0};
            nanosleep(&ts, NULL);
            dprintf(g_stderr, "shearcast: %s\n", ctx.msg);
        }
    } else {
        /* the reporter prints first (and serve tells its clients): its
         * MPI_Abort ends this rank */
        struct timespec ts = {5, 0};
        nanosleep(&ts, NULL);
    }
    sc_mpi_abort(status ? status : CLI_FAIL);
}


const cli_command cli_commands[] = {
    {"render", cli_render, "render a volume to a PNG image"},
    {"info", cli_info, "print a volume file's header and value range"},
    {"slice", cli_slice, "a slice through a volume in patient space to a PNG image"},
    {"handlers", cli_handlers, "list the handlers and their parameters"},
    {"demo", cli_demo, "render the built-in phantom in every integration mode"},
    {"serve", cli_serve, "the render server: browser client and WebSocket protocol"},
    {"client", cli_client, "drive a render server from a script (PNG frames, timings)"},
    {"bench", cli_bench, "run the benchmark suite (tables, JSON, plots, anchors)"},
    {"man", cli_man, "print the manual page shearcast(1), roff, from every --help"},
    {NULL, NULL, NULL}};

static void usage(FILE *out)
{
    fprintf(out, "usage: shearcast COMMAND [options]   (shearcast COMMAND --help)\n\n"
                 "commands:\n");
    for (const cli_command *c = cli_commands; c->name; c++)
        fprintf(out, "  %-9s %s\n", c->name, c->help);
    fprintf(out, "\nshearcast %s — shear-warp volume rendering\n", SC_VERSION);
}

static int dispatch(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return CLI_BAD;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
        !strcmp(argv[1], "help")) {
        usage(stdout);
        return CLI_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("shearcast %s\n", SC_VERSION);
        return CLI_OK;
    }
    for (const cli_command *c = cli_commands; c->name; c++)
        if (!strcmp(argv[1], c->name))
            return c->run(argc - 1, argv + 1);
    return cli_usage_error("unknown command '%s' (valid: render, info, "
                           "slice, handlers, demo, serve, client, bench, man; see "
                           "shearcast --help)", argv[1]);
}

/* Under mpirun (or with an MPI engine named on the command line) every
 * rank runs the same command; only rank 0 prints and writes files, and
 * errors that happen on other ranks reach rank 0 through the engine's
 * agreement (sc_mpi_agree), so they are printed once. */
int main(int argc, char **argv)
{
    int force = 0, status;
    for (int i = 1; i < argc; i++)   /* --engine mpi-... or --engine=mpi-... */
        if ((i > 1 && !strcmp(argv[i - 1], "--engine") && !strncmp(argv[i], "mpi-", 4)) ||
            !strncmp(argv[i], "--engine=mpi-", 13))
            force = 1;
    if (sc_mpi_init(&argc, &argv, force)) {
        fprintf(stderr, "shearcast: MPI_Init failed\n");
        return CLI_FAIL;
    }
    if (sc_mpi_size() > 1) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sigemptyset(&sa.sa_mask);
        sa.sa_handler = sc_mpi_rank() == 0 ? on_term : SIG_IGN;
        /* the other ranks outlive the launcher's SIGTERM, so that rank 0's
         * check sees which rank really ended (its SIGKILL ends them) */
        sigaction(SIGTERM, &sa, NULL);
        sigaction(SIGINT, &sa, NULL);
    }
    if (sc_mpi_rank() > 0) {
        g_stderr = dup(2);
        if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr))
            return CLI_FAIL;
    }
    status = dispatch(argc, argv);
    cli_mpi_end(status);   /* after a lost rank: MPI_Abort, no return */
    sc_mpi_finalize();
    return status;
}
