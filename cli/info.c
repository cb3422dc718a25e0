/* shearcast info FILE [load options] [--json]: what the loader made of a
 * volume file. */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"

static void usage(FILE *out)
{
    fprintf(out,
            "usage: shearcast info FILE [options]\n"
            "Prints the file's format, dims, data type, spacing, value "
            "range,\n"
            "scaling, memory size and orientation.  FILE is .nii, .nii.gz, "
            ".nrrd,\n"
            ".nhdr, .den, a raw file with --raw, or demo[:NAME[:N]].\n\n"
            "options:\n"
            "  --json                one JSON object instead of text\n"
            "%s"
            "  -h, --help            this text\n",
            cli_load_help);
}

static int print_json(const char *path, const sc_volume *v)
{
    size_t bytes = sc_volume_bytes(v);
    json_t *o = json_pack(
        "{s:s, s:s, s:[I,I,I], s:s, s:[f,f,f], s:{s:f, s:f}, "
        "s:{s:f, s:f}, s:I, s:f, s:s}",
        "file", path, "format", v->format, "dims", (json_int_t)v->dim[0],
        (json_int_t)v->dim[1], (json_int_t)v->dim[2], "type",
        sc_dtype_name(v->type), "spacing", v->spacing[0], v->spacing[1],
        v->spacing[2], "range", "min", v->vmin, "max", v->vmax, "scaling",
        "slope", v->slope, "inter", v->inter, "bytes", (json_int_t)bytes,
        "mib", (double)bytes / 1048576.0, "orientation", v->orientation);
    char *text;
    if (!o) {
        fprintf(stderr, "shearcast: info: cannot build the JSON object\n");
        return CLI_FAIL;
    }
    text = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER |
                             JSON_REAL_PRECISION(10));
    json_decref(o);
    if (!text) {
        fprintf(stderr, "shearcast: info: out of memory\n");
        return CLI_FAIL;
    }
    printf("%s\n", text);
    free(text);
    return CLI_OK;
}

static void print_text(const char *path, const sc_volume *v)
{
    size_t bytes = sc_volume_bytes(v);
    printf("file:        %s\n", path);
    printf("format:      %s\n", v->format);
    printf("dims:        %lld x %lld x %lld\n", (long long)v->dim[0],
           (long long)v->dim[1], (long long)v->dim[2]);
    printf("type:        %s\n", sc_dtype_name(v->type));
    printf("spacing:     %.10g x %.10g x %.10g\n", v->spacing[0],
           v->spacing[1], v->spacing[2]);
    printf("range:       %.10g %.10g\n", v->vmin, v->vmax);
    printf("scaling:     slope %.10g, inter %.10g\n", v->slope, v->inter);
    printf("memory:      %zu bytes (%.2f MiB)\n", bytes,
           (double)bytes / 1048576.0);
    printf("orientation: %s\n", v->orientation[0] ? v->orientation
                                                  : "unknown");
}

int cli_info(int argc, char **argv)
{
    sc_load_options opts = {0};
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    const char *path = NULL;
    int json = 0, rc;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int r;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return CLI_OK;
        }
        if (!strcmp(a, "--json")) {
            json = 1;
            continue;
        }
        r = cli_load_option(argc, argv, &i, &opts);
        if (r < 0)
            return CLI_BAD;
        if (r > 0)
            continue;
        if (a[0] == '-' && a[1] != '\0')
            return cli_usage_error("info: unknown option '%s' (see "
                                   "shearcast info --help)", a);
        if (path)
            return cli_usage_error("info: more than one file ('%s' and "
                                   "'%s')", path, a);
        path = a;
    }
    if (!path)
        return cli_usage_error("info: no FILE given (see shearcast info "
                               "--help)");
    if (sc_volume_load(&ctx, path, &opts, &vol) != SC_OK)
        return cli_report(&ctx);
    if (json) {
        rc = print_json(path, vol);
    } else {
        print_text(path, vol);
        rc = CLI_OK;
    }
    sc_volume_destroy(&vol);
    if (fflush(stdout) != 0 && rc == CLI_OK) {
        fprintf(stderr, "shearcast: info: cannot write the output\n");
        rc = CLI_FAIL;
    }
    return rc;
}
