/* shearcast: the command-line tool.  Dispatches to one file per
 * subcommand. */
#include <stdio.h>
#include <string.h>
#include "cli.h"


static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *help;
} commands[] = {
    {"render", cli_render, "render a volume to a PNG image"},
    {"info", cli_info, "print a volume file's header and value range"},
    {"handlers", cli_handlers, "list the handlers and their parameters"},
    {"demo", cli_demo, "render the built-in phantom in every integration mode"},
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

int main(int argc, char **argv)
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
                           "handlers, demo; see shearcast --help)", argv[1]);
}
