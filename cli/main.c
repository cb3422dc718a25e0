/* cli: the shearcast command, one thin file per subcommand over the library.
 *
 * shearcast: the command-line tool.  Dispatches to one file per
 * subcommand. */
#include <stdio.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "cli.h"


static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *help;
} commands[] = {
    {"render", cli_render, "render a volume to a PNG image"},
    {"info", cli_info, "print a volume file's header and value range"},
    {"slice", cli_slice, "a slice through a volume in patient space to a PNG image"},
    {"handlers", cli_handlers, "list the handlers and their parameters"},
    {"demo", cli_demo, "render the built-in phantom in every integration mode"},
    {"serve", cli_serve, "the render server: browser client and WebSocket protocol"},
    {"client", cli_client, "drive a render server from a script (PNG frames, timings)"},
    {"bench", cli_bench, "run the benchmark suite (tables, JSON, plots, anchors)"},
};

static void usage(FILE *out)
{
    fprintf(out, "usage: shearcast COMMAND [options]   (shearcast COMMAND --help)\n\n"
                 "commands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(out, "  %-9s %s\n", commands[i].name, commands[i].help);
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
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].run(argc - 1, argv + 1);
    return cli_usage_error("unknown command '%s' (valid: render, info, "
                           "slice, handlers, demo, serve, client, bench; see "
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
    if (sc_mpi_rank() > 0) {
        if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr))
            return CLI_FAIL;
    }
    status = dispatch(argc, argv);
    sc_mpi_finalize();
    return status;
}
