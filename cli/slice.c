/* shearcast slice FILE -o OUT.png --plane axial|coronal|sagittal: a
 * multiplanar reformat in patient space (sc_slice), in the radiological
 * layout, coloured by the window or a transfer function. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "cli.h"

static const char slice_head[] =
    "usage: shearcast slice FILE -o OUT.png --plane axial|coronal|sagittal [options]\n"
    "\n"
    "A slice through the volume in patient space (RAS, from the file's\n"
    "orientation; voxel space for a file without one), one pixel per voxel at\n"
    "the finest spacing, in the radiological layout: axial with anterior up and\n"
    "the patient's right on the screen's left, coronal with superior up and the\n"
    "right on the left, sagittal with superior up and anterior on the left.\n"
    "\n";

typedef struct slice_args {
    sc_load_options lopt;
    cli_operand in;
    const char *out, *tf, *resample;
    int plane, neurological;
    double position, window[2];
} slice_args;

static const sc_enum_item planes[] = {
    {"axial", "normal superior (z)"},
    {"coronal", "normal anterior (y)"},
    {"sagittal", "normal right (x)"},
    {NULL}};

#define S(f) offsetof(slice_args, f)
static const sc_option slice_options[] = {
    {{"output", "PNG to write (required)", SC_PARAM_STRING, S(out)},
     .metavar = "FILE", .short_name = 'o'},
    {{"plane", "the slice's plane (required)", SC_PARAM_ENUM, S(plane), {.i = -1},
      .items = planes}, .metavar = "axial|coronal|sagittal"},
    {{"position", "patient coordinate along the plane's normal, mm\n"
      "(default: the centre of the volume)", SC_PARAM_FLOAT, S(position),
      {.d = NAN}, -1e9, 1e9}, .metavar = "MM"},
    {{"window", "data values mapped to black and white (default: data range)",
      .offset = S(window)}, .metavar = "LO,HI", .parse = sc_option_pair},
    {{"tf", "colour by a transfer function, as render's --tf\n"
      "(a preset, FILE.json, labels, FILE.lut, FILE.txt)", SC_PARAM_STRING, S(tf)},
     .metavar = "SPEC"},
    {{"resample", "nearest (default) or linear (trilinear)", SC_PARAM_STRING,
      S(resample)}, .metavar = "nearest|linear"},
    {{"neurological", "the patient's right on the screen's right (axial, coronal)",
      SC_PARAM_BOOL, S(neurological)}},
    {{NULL}}};

int cli_slice(int argc, char **argv)
{
    sc_context ctx = {0};
    slice_args a = {.in = {"slice", "input", NULL}, .window = {NAN, NAN}};
    const sc_option_group groups[] = {
        {NULL, slice_options, &a}, CLI_LOAD_GROUP(&a.lopt), {NULL}};
    sc_pipeline *p = NULL;
    sc_volume *vol = NULL;
    sc_image *img = NULL;
    sc_slice_options so = {0};
    int st = cli_options("slice", argc, argv, groups, cli_one_operand, &a.in,
                         slice_head, NULL);
    if (st != CLI_GO)
        return st;
    if (!a.in.value)
        return cli_usage_error("slice: no input volume (see shearcast slice --help)");
    if (!a.out)
        return cli_usage_error("slice: no output file: give -o OUT.png");
    if (a.plane < 0)
        return cli_usage_error("slice: no plane: give --plane axial, coronal or sagittal");
    if (a.resample && strcmp(a.resample, "nearest") && strcmp(a.resample, "linear"))
        return cli_usage_error("slice: --resample '%s': expected nearest or linear",
                               a.resample);
    so.plane = (sc_plane)a.plane;
    so.position = a.position;
    so.linear = a.resample && !strcmp(a.resample, "linear");
    so.neurological = a.neurological;
    st = CLI_BAD;
    if (sc_pipeline_create(&ctx, &p) ||
        (a.tf && sc_pipeline_apply_tf(&ctx, p, a.tf) && sc_error_prefix(&ctx, "--tf")) ||
        (!isnan(a.window[0]) && sc_pipeline_set_window(&ctx, p, a.window[0], a.window[1]) &&
         sc_error_prefix(&ctx, "--window")) ||
        sc_pipeline_commit(&ctx, p) || cli_labels_beside(&ctx, p, a.in.value) ||
        sc_volume_load(&ctx, a.in.value, &a.lopt, &vol) ||
        sc_slice_image(&ctx, vol, p, &so, &img) || sc_png_write(&ctx, a.out, img))
        st = cli_report(&ctx);
    else
        st = CLI_OK;
    sc_image_destroy(&img);
    sc_volume_destroy(&vol);
    sc_pipeline_destroy(&p);
    return st;
}
