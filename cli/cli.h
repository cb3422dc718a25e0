/* shearcast command-line tool: one file per subcommand. */
#ifndef SHEARCAST_CLI_H
#define SHEARCAST_CLI_H

#include <shearcast/shearcast.h>

/* Exit statuses: 0 success, 2 bad input or usage (a one-line message on
 * stderr naming the file or option and the problem), 1 internal error. */
enum { CLI_OK = 0, CLI_FAIL = 1, CLI_BAD = 2 };

/* Subcommands: argv[0] is the subcommand name. */
int cli_render(int argc, char **argv);
int cli_info(int argc, char **argv);
int cli_handlers(int argc, char **argv);
int cli_demo(int argc, char **argv);
int cli_bench(int argc, char **argv);
int cli_serve(int argc, char **argv);
int cli_client(int argc, char **argv);

/* Prints "shearcast: <msg>" for the recorded error and returns the exit
 * status for its code (CLI_FAIL for SC_EINTERNAL/SC_ENOMEM, else CLI_BAD). */
int cli_report(const sc_context *ctx);
/* Prints "shearcast: " + formatted message to stderr and returns CLI_BAD. */
int cli_usage_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* Options shared by every subcommand that loads a volume:
 *   --raw DIMxDIMxDIM:TYPE[:ENDIAN]   --raw-offset BYTES
 *   --max-memory SIZE (bytes, or with K/M/G/T suffix)   --volume N (4-D index)
 * If argv[*i] is one of them, consumes it (and its value) and returns 1,
 * leaving *i on the last argument consumed (the caller's loop i++ steps
 * past it); returns 0 if it is not a load option; returns -1 after
 * reporting a bad value (the caller exits CLI_BAD). */
int cli_load_option(int argc, char **argv, int *i, sc_load_options *opts);
/* Help text lines for the options above. */
extern const char cli_load_help[];

/* Parses an image size "WxH" (each 1..SC_MAX_IMAGE): 0 on success. */
int cli_parse_wxh(const char *text, int *w, int *h);

/* --mpi-composite auto|direct|swap (sc_mpi_set_composite); CLI_BAD after
 * the message. */
int cli_mpi_composite(const char *v);

/* Parses a memory size ("512M", "2G", "1048576"): SC_EINVAL on bad text. */
int cli_parse_size(sc_context *ctx, const char *text, size_t *out);

#endif
