/* shearcast info FILE [load options] [--json]: what the loader made of a
 * volume file. */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"

static const char info_head[] =
    "usage: shearcast info FILE [options]\n"
    "Prints the file's format, dims, data type, spacing, value range,\n"
    "scaling, memory size, orientation and the rendering preset it opens\n"
    "in (shearcast serve; render --preset) with the render options that\n"
    "preset stands for.  FILE is .nii, .nii.gz, .nrrd, .nhdr, .den, a raw\n"
    "file with --raw, or demo[:NAME[:N]].\n\n"
    "options:\n"
    "  -h, --help            this text\n";

typedef struct info_args {
    int json;
} info_args;

static const sc_option info_options[] = {
    {{"json", "one JSON object instead of text", SC_PARAM_BOOL,
      offsetof(info_args, json)}},
    {{NULL}}};

static int print_json(const char *path, const sc_volume *v)
{
    sc_context ctx = {0};
    char *text;
    if (sc_volume_info_json(&ctx, v, path, &text))
        return cli_report(&ctx);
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
    if (v->has_patient) {
        const double *m = v->to_patient;
        for (int r = 0; r < 3; r++)
            printf("%s [%.10g %.10g %.10g %.10g]\n", r ? "           " : "to patient:",
                   m[4 * r], m[4 * r + 1], m[4 * r + 2], m[4 * r + 3]);
        printf("patient from: %s\n", v->patient_from);
        if (v->form_gap > SC_FORM_TOLERANCE)
            printf("warning:     sform and qform disagree (largest difference %.6g "
                   "mm, tolerance %g): used the sform\n", v->form_gap,
                   SC_FORM_TOLERANCE);
    } else {
        printf("to patient:  none (voxel space)\n");
    }
    {
        /* the preset the server opens it in, as render options */
        const sc_preset *pr = sc_preset_find(sc_preset_for_volume(v));
        char opts[512];
        if (pr && !sc_preset_options(NULL, pr, v, opts, sizeof opts))
            printf("preset:      %s (%s)\n", pr->name, opts);
    }
}

int cli_info(int argc, char **argv)
{
    sc_load_options opts = {0};
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    info_args a = {0};
    cli_operand file = {"info", "file", NULL};
    const sc_option_group groups[] = {
        {NULL, info_options, &a}, {NULL, cli_load_options, &opts}, {NULL}};
    const char *path;
    int rc = cli_options("info", argc, argv, groups, cli_one_operand, &file,
                         info_head, NULL);

    if (rc != CLI_GO)
        return rc;
    if (!(path = file.value))
        return cli_usage_error("info: no FILE given (see shearcast info "
                               "--help)");
    if (sc_volume_load(&ctx, path, &opts, &vol) != SC_OK)
        return cli_report(&ctx);
    if (a.json) {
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
