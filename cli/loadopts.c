/* The options shared by the subcommands that load a volume, the option
 * walk every subcommand uses, and the CLI's error reporting. */
#include <limits.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"

#define LOAD(f) offsetof(sc_load_options, f)
const sc_option cli_load_options[] = {
    {{"raw", "read FILE as raw voxels (TYPE uint8, int8,\n"
      "uint16, int16, int32, float32, float64; ENDIAN le or be,\n"
      "default le)", SC_PARAM_STRING, LOAD(raw)},
     .metavar = "NXxNYxNZ:TYPE[:ENDIAN]"},
    {{"raw-offset", "bytes to skip at the start of a raw file",
      .offset = LOAD(raw_offset), .def.s = "0"},
     .metavar = "BYTES", .parse = sc_option_offset},
    {{"max-memory", "refuse volumes larger than SIZE (bytes, or with K/M/G/T;\n"
      "default half the physical memory)", .offset = LOAD(max_bytes), .min = 1},
     .metavar = "SIZE", .parse = sc_option_bytes},
    {{"volume", "which volume of a 4-D file to use (default 0)", SC_PARAM_INT,
      LOAD(volume_index), {.i = 0}, 0, INT_MAX}, .metavar = "N"},
    {{"series", "DICOM: the SeriesInstanceUID to read from a folder\n"
      "with several series (default: the only one, or the\n"
      "series of the file given)", SC_PARAM_STRING, LOAD(series)},
     .metavar = "UID"},
    {{NULL}}};

/* Prints one line: a message with a newline in it would break the
 * one-line-per-error rule, so newlines become spaces. */
static void print_line(const char *msg)
{
    fputs("shearcast: ", stderr);
    for (const char *p = msg; *p; p++)
        fputc(*p == '\n' || *p == '\r' ? ' ' : *p, stderr);
    fputc('\n', stderr);
}

int cli_report(const sc_context *ctx)
{
    int code = ctx ? ctx->code : SC_EINTERNAL;
    if (ctx && ctx->msg[0])
        print_line(ctx->msg);
    else
        print_line(sc_strerror(code));
    return code == SC_EINTERNAL || code == SC_ENOMEM || code == SC_ERANK ? CLI_FAIL : CLI_BAD;
}

int cli_usage_error(const char *fmt, ...)
{
    char msg[SC_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    print_line(msg);
    return CLI_BAD;
}

int cli_one_operand(sc_context *ctx, void *user, const char *arg)
{
    cli_operand *o = user;
    if (o->value)
        return sc_error(ctx, SC_EINVAL, "%s: more than one %s ('%s' and '%s')",
                        o->cmd, o->what, o->value, arg);
    o->value = arg;
    return SC_OK;
}

static int options(const char *cmd, int argc, char **argv,
                   const sc_option_group *groups, sc_option_operand operand,
                   void *user, const char *head, void (*tail)(void), int defaults)
{
    sc_context ctx = {0};
    int help = 0;
    char *text;
    if ((defaults && sc_option_defaults(&ctx, groups)) ||
        sc_option_parse(&ctx, cmd, argc, argv, groups, operand, user, &help))
        return cli_report(&ctx);
    if (!help)
        return CLI_GO;
    if (!(text = sc_option_help(groups)))
        return CLI_FAIL;
    fputs(head, stdout);
    fputs(text, stdout);
    free(text);
    if (tail)
        tail();
    return CLI_OK;
}

int cli_options(const char *cmd, int argc, char **argv,
                const sc_option_group *groups, sc_option_operand operand,
                void *user, const char *head, void (*tail)(void))
{
    return options(cmd, argc, argv, groups, operand, user, head, tail, 1);
}

int cli_options_given(const char *cmd, int argc, char **argv,
                      const sc_option_group *groups, sc_option_operand operand,
                      void *user, const char *head, void (*tail)(void))
{
    return options(cmd, argc, argv, groups, operand, user, head, tail, 0);
}
