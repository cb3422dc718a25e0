/* Options shared by the subcommands that load a volume, and the CLI's
 * error reporting. */
#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/mpi.h>
#include "cli.h"

const char cli_load_help[] =
    "  --raw NXxNYxNZ:TYPE[:ENDIAN]  read FILE as raw voxels (TYPE uint8, "
    "int8,\n"
    "                        uint16, int16, int32, float32, float64; ENDIAN "
    "le or be,\n"
    "                        default le)\n"
    "  --raw-offset BYTES    bytes to skip at the start of a raw file\n"
    "  --max-memory SIZE     refuse volumes larger than SIZE (bytes, or with "
    "K/M/G/T;\n"
    "                        default half the physical memory)\n"
    "  --volume N            which volume of a 4-D file to use (default 0)\n";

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
    return code == SC_EINTERNAL || code == SC_ENOMEM ? CLI_FAIL : CLI_BAD;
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

int cli_parse_size(sc_context *ctx, const char *text, size_t *out)
{
    const char *p = text;
    unsigned long long v;
    unsigned shift = 0;
    char *end;

    if (!text || !isdigit((unsigned char)*p))
        return sc_error(ctx, SC_EINVAL,
                        "size '%s': expected a number of bytes, optionally "
                        "with K, M, G or T (e.g. 512M)", text ? text : "");
    errno = 0;
    v = strtoull(p, &end, 10);
    if (errno == ERANGE)
        return sc_error(ctx, SC_EINVAL, "size '%s' is too large", text);
    switch (toupper((unsigned char)*end)) {
    case 'K': shift = 10; end++; break;
    case 'M': shift = 20; end++; break;
    case 'G': shift = 30; end++; break;
    case 'T': shift = 40; end++; break;
    default: break;
    }
    /* accept "512M", "512MB", "512MiB" and "100B" alike */
    if (shift && (end[0] == 'i' || end[0] == 'I') &&
        (end[1] == 'B' || end[1] == 'b'))
        end += 2;
    else if (*end == 'B' || *end == 'b')
        end++;
    if (*end != '\0')
        return sc_error(ctx, SC_EINVAL,
                        "size '%s': expected a number of bytes, optionally "
                        "with K, M, G or T (e.g. 512M)", text);
    if (shift && v > (SIZE_MAX >> shift))
        return sc_error(ctx, SC_EINVAL, "size '%s' is too large", text);
    if (v > SIZE_MAX)
        return sc_error(ctx, SC_EINVAL, "size '%s' is too large", text);
    *out = (size_t)(v << shift);
    return SC_OK;
}

/* Matches "--name VALUE" and "--name=VALUE"; sets *value (NULL if the
 * value is missing).  Returns 1 on a match, leaving *i on the last argument
 * consumed: callers loop with `for (i = 1; i < argc; i++)` and `continue`
 * after a load option (the convention of render.c and demo.c). */
static int match(int argc, char **argv, int *i, const char *name,
                 const char **value)
{
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (strncmp(a, name, n) != 0)
        return 0;
    if (a[n] == '=') {
        *value = a + n + 1;
        return 1;
    }
    if (a[n] != '\0')
        return 0;
    *value = *i + 1 < argc ? argv[*i + 1] : NULL;
    /* None of these values starts with a dash and a letter, so "--raw -o
     * x.png" is a missing value, not the spec "-o" ("-1" is still taken,
     * to be refused with the option's own message). */
    if (*value && (*value)[0] == '-' && isalpha((unsigned char)(*value)[1]))
        *value = NULL;
    if (*value)
        (*i)++;
    return 1;
}

int cli_load_option(int argc, char **argv, int *i, sc_load_options *opts)
{
    const char *v;
    sc_context ctx = {0};
    size_t size;

    if (match(argc, argv, i, "--raw", &v)) {
        if (!v || !*v)
            return cli_usage_error("--raw needs a value "
                                   "NXxNYxNZ:TYPE[:ENDIAN]"), -1;
        opts->raw = v;
        return 1;
    }
    if (match(argc, argv, i, "--raw-offset", &v)) {
        if (!v)
            return cli_usage_error("--raw-offset needs a value (bytes)"), -1;
        if (cli_parse_size(&ctx, v, &size) != SC_OK || size > INT64_MAX)
            return cli_usage_error("--raw-offset '%s': expected a number of "
                                   "bytes >= 0", v), -1;
        opts->raw_offset = (int64_t)size;
        return 1;
    }
    if (match(argc, argv, i, "--max-memory", &v)) {
        if (!v)
            return cli_usage_error("--max-memory needs a value (e.g. 2G)"), -1;
        if (cli_parse_size(&ctx, v, &size) != SC_OK) {
            sc_error_prefix(&ctx, "--max-memory");
            return cli_report(&ctx), -1;
        }
        if (size == 0)
            return cli_usage_error("--max-memory '%s': expected a size > 0",
                                   v), -1;
        opts->max_bytes = size;
        return 1;
    }
    if (match(argc, argv, i, "--volume", &v)) {
        char *end;
        long n;
        if (!v)
            return cli_usage_error("--volume needs a value (0 = first)"), -1;
        errno = 0;
        n = strtol(v, &end, 10);
        if (!*v || *end || errno == ERANGE || n < 0 || n > INT_MAX)
            return cli_usage_error("--volume '%s': expected an integer >= 0",
                                   v), -1;
        opts->volume_index = (int)n;
        return 1;
    }
    return 0;
}

int cli_parse_wxh(const char *text, int *w, int *h)
{
    char *end;
    long a = strtol(text, &end, 10), b;
    if (end == text || (*end != 'x' && *end != 'X'))
        return -1;
    text = end + 1;
    b = strtol(text, &end, 10);
    if (end == text || *end)
        return -1;
    if (a < 1 || b < 1 || a > SC_MAX_IMAGE || b > SC_MAX_IMAGE)
        return -1;
    *w = (int)a;
    *h = (int)b;
    return 0;
}


int cli_mpi_composite(const char *v)
{
    if (!strcmp(v, "auto"))
        sc_mpi_set_composite(SC_MPI_COMPOSITE_AUTO);
    else if (!strcmp(v, "direct"))
        sc_mpi_set_composite(SC_MPI_COMPOSITE_DIRECT);
    else if (!strcmp(v, "swap"))
        sc_mpi_set_composite(SC_MPI_COMPOSITE_SWAP);
    else
        return cli_usage_error("--mpi-composite '%s': expected auto, direct or swap", v);
    return CLI_OK;
}
