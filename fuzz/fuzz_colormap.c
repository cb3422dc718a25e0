/* ParaView colour-map presets (src/io/paraview.c): the input up to
 * its first NUL byte is the JSON text, the rest (if any) the "Name" to
 * select.  Parsed from memory and, the same bytes, from a file; a table
 * that parses holds colours and opacities in [0,1] (colormap.h), which is
 * checked entry by entry. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/colormap.h>
#include "fuzz.h"

static void check(const sc_colormap *cm, const char *how)
{
    for (int e = 0; e < SC_COLORMAP_SIZE; e++)
        for (int c = 0; c < 4; c++) {
            float v = cm->rgba[e][c];
            if (!(v >= 0.0f && v <= 1.0f))
                fuzz_fail("%s: entry %d component %d is %g, outside [0,1]",
                          how, e, c, (double)v);
        }
    if (!memchr(cm->name, '\0', sizeof cm->name))
        fuzz_fail("%s: name not terminated", how);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static sc_colormap cm;   /* 16 KiB */
    sc_context ctx = {0};
    const uint8_t *nul = memchr(data, '\0', size);
    size_t jl = nul ? (size_t)(nul - data) : size;
    char *json = fuzz_strndup(data, jl);
    char *name = nul ? fuzz_strndup(nul + 1, size - jl - 1) : NULL;
    const char *path = fuzz_path(0, "cmap.json");
    int rc;

    rc = sc_colormap_parse_paraview(&ctx, json, "fuzz", name, &cm);
    if (fuzz_verbose())
        fprintf(stderr, "fuzz: parse: %s\n", rc ? ctx.msg : "ok");
    if (rc == SC_OK)
        check(&cm, "parse");
    else if (!ctx.msg[0])
        fuzz_fail("parse failed (%d) without a message", rc);
    fuzz_write(path, json, jl);
    memset(&ctx, 0, sizeof ctx);
    rc = sc_colormap_load_paraview(&ctx, path, name, &cm);
    if (rc == SC_OK)
        check(&cm, "load");
    else if (!ctx.msg[0])
        fuzz_fail("load failed (%d) without a message", rc);
    free(json);
    free(name);
    return 0;
}
