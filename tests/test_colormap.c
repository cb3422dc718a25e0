/* Colour maps: the built-in presets, table lookup, and ParaView preset JSON
 * (good files and the exact errors for bad ones). */
#include <shearcast/colormap.h>

#include <errno.h>
#include "testutil.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>


#define LAST (SC_COLORMAP_SIZE - 1)

static char datadir[900], tmpdir[900];

static int near(double a, double b, double tol)
{
    return fabs(a - b) <= tol;
}

static int rgba_near(const float got[4], double r, double g, double b,
                     double a, double tol)
{
    return near(got[0], r, tol) && near(got[1], g, tol) &&
           near(got[2], b, tol) && near(got[3], a, tol);
}

static void data_path(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", datadir, name);
}

/* ---- presets ---------------------------------------------------------- */

typedef struct expect_end {
    const char *name;
    double first[4], last[4];
} expect_end;

static const expect_end ends[] = {
    {"grey", {0, 0, 0, 0}, {1, 1, 1, 1}},
    {"hot", {0, 0, 0, 0}, {1, 1, 1, 1}},
    {"viridis", {0x44 / 255.0, 0x01 / 255.0, 0x54 / 255.0, 0},
     {0xfd / 255.0, 0xe7 / 255.0, 0x25 / 255.0, 1}},
    {"bone", {0, 0, 0, 0}, {1, 1, 1, 1}},
    {"cool-warm", {59 / 255.0, 76 / 255.0, 192 / 255.0, 1},
     {180 / 255.0, 4 / 255.0, 38 / 255.0, 1}},
    {"ct-bone", {0, 0, 0, 0}, {1, 1, 1, 1}},
    {"ct-soft-tissue", {0, 0, 0, 0}, {1, 0.95, 0.9, 0.9}},
    {"ct-muscle", {0, 0, 0, 0}, {1, 1, 1, 1}},
    {"mr-default", {0, 0, 0, 0}, {1, 1, 1, 0.8}},
    {"mr-angio", {0, 0, 0, 0}, {1, 1, 0.9, 1}},
};
#define NENDS (sizeof ends / sizeof ends[0])

/* Every preset exported as ParaView JSON (what the server sends the
 * browser's editor) reads back into the very same table. */
static void test_preset_export(void)
{
    static sc_colormap a, b;
    for (const char *const *n = sc_colormap_presets(); *n; n++) {
        sc_context ctx = {0};
        char *json = NULL;
        TU_CHECK(sc_colormap_preset_paraview(&ctx, *n, &json) == SC_OK, "%s: %s", *n, ctx.msg);
        if (!json)
            continue;
        TU_CHECK(sc_colormap_preset(&ctx, *n, &a) == SC_OK, "%s", ctx.msg);
        TU_CHECK(sc_colormap_parse_paraview(&ctx, json, "export", NULL, &b) == SC_OK,
              "%s: %s", *n, ctx.msg);
        TU_CHECK(memcmp(a.rgba, b.rgba, sizeof a.rgba) == 0, "%s: exported preset "
              "reads back differently", *n);
        free(json);
    }
    {
        sc_context ctx = {0};
        char *json = NULL;
        TU_CHECK(sc_colormap_preset_paraview(&ctx, "nope", &json) == SC_EINVAL && !json &&
              strstr(ctx.msg, "unknown colour map"), "unknown preset: %s", ctx.msg);
    }
}

static void test_presets(void)
{
    const char *const *names = sc_colormap_presets();
    static sc_colormap cm;
    sc_context ctx = {0};
    size_t count = 0;

    for (; names[count]; count++) {
        int rc = sc_colormap_preset(&ctx, names[count], &cm);
        int bad = 0;
        TU_CHECK(rc == SC_OK, "preset %s: %s", names[count], ctx.msg);
        TU_CHECK(strcmp(cm.name, names[count]) == 0, "name '%s' for %s",
              cm.name, names[count]);
        for (int e = 0; e < SC_COLORMAP_SIZE && !bad; e++)
            for (int c = 0; c < 4; c++)
                if (!(cm.rgba[e][c] >= 0.0f && cm.rgba[e][c] <= 1.0f)) {
                    TU_CHECK(0, "preset %s entry %d channel %d = %g",
                          names[count], e, c, cm.rgba[e][c]);
                    bad = 1;
                    break;
                }
    }
    TU_CHECK(count == NENDS, "%zu presets, expected %zu", count, NENDS);
    for (size_t p = 0; p < NENDS; p++) {
        const expect_end *x = &ends[p];
        int found = 0;
        for (size_t i = 0; i < count; i++)
            found |= strcmp(names[i], x->name) == 0;
        TU_CHECK(found, "preset %s not listed", x->name);
        if (sc_colormap_preset(&ctx, x->name, &cm) != SC_OK)
            continue;
        TU_CHECK(rgba_near(cm.rgba[0], x->first[0], x->first[1], x->first[2],
                        x->first[3], 1e-6),
              "%s first entry %g %g %g %g", x->name, cm.rgba[0][0],
              cm.rgba[0][1], cm.rgba[0][2], cm.rgba[0][3]);
        TU_CHECK(rgba_near(cm.rgba[LAST], x->last[0], x->last[1], x->last[2],
                        x->last[3], 1e-6),
              "%s last entry %g %g %g %g", x->name, cm.rgba[LAST][0],
              cm.rgba[LAST][1], cm.rgba[LAST][2], cm.rgba[LAST][3]);
    }

    /* grey: colour t, opacity t, at every entry. */
    sc_colormap_preset(&ctx, "grey", &cm);
    for (int e = 0; e < SC_COLORMAP_SIZE; e++) {
        double t = (double)e / LAST;
        if (!rgba_near(cm.rgba[e], t, t, t, t, 1e-6)) {
            TU_CHECK(0, "grey entry %d: %g, expected %g", e, cm.rgba[e][0], t);
            break;
        }
    }
    /* Lookup interpolates between entries and clamps. */
    {
        float v[4];
        sc_colormap_lookup(&cm, 0.3f, v);
        TU_CHECK(rgba_near(v, 0.3, 0.3, 0.3, 0.3, 1e-5), "grey(0.3) = %g", v[0]);
        sc_colormap_lookup(&cm, -2.0f, v);
        TU_CHECK(rgba_near(v, 0, 0, 0, 0, 0), "grey(-2) = %g", v[0]);
        sc_colormap_lookup(&cm, NAN, v);
        TU_CHECK(rgba_near(v, 0, 0, 0, 0, 0), "grey(NaN) = %g", v[0]);
        sc_colormap_lookup(&cm, 5.0f, v);
        TU_CHECK(rgba_near(v, 1, 1, 1, 1, 0), "grey(5) = %g", v[0]);
        sc_colormap_lookup(&cm, 1.0f, v);
        TU_CHECK(rgba_near(v, 1, 1, 1, 1, 0), "grey(1) = %g", v[0]);
    }
    sc_colormap_preset(&ctx, "viridis", &cm);
    {
        float v[4];
        int e = 700;
        sc_colormap_lookup(&cm, ((float)e + 0.25f) / LAST, v);
        for (int c = 0; c < 4; c++)
            TU_CHECK(near(v[c], 0.75 * cm.rgba[e][c] + 0.25 * cm.rgba[e + 1][c],
                       1e-5),
                  "viridis lookup between entries, channel %d: %g", c, v[c]);
        /* The 8th of 16 control colours, #23888E, sits at t = 7/15. */
        sc_colormap_lookup(&cm, 7.0f / 15.0f, v);
        TU_CHECK(rgba_near(v, 0x23 / 255.0, 0x88 / 255.0, 0x8e / 255.0,
                        7.0 / 15.0, 2e-3),
              "viridis(7/15) = %g %g %g %g", v[0], v[1], v[2], v[3]);
    }
    sc_colormap_preset(&ctx, "hot", &cm);
    {
        float v[4];
        sc_colormap_lookup(&cm, 0.2f, v);
        TU_CHECK(v[0] > 0.4f && v[1] == 0.0f && v[2] == 0.0f, "hot(0.2) red %g %g %g",
              v[0], v[1], v[2]);
        sc_colormap_lookup(&cm, 0.6f, v);
        TU_CHECK(v[0] == 1.0f && v[1] > 0.3f && v[2] == 0.0f,
              "hot(0.6) orange %g %g %g", v[0], v[1], v[2]);
    }
    sc_colormap_preset(&ctx, "cool-warm", &cm);
    {
        float v[4];
        sc_colormap_lookup(&cm, 0.5f, v);
        TU_CHECK(rgba_near(v, 221 / 255.0, 221 / 255.0, 221 / 255.0, 0, 2e-3),
              "cool-warm(0.5) = %g %g %g %g", v[0], v[1], v[2], v[3]);
    }
    /* ct-bone: air and soft tissue transparent, bone opaque. */
    sc_colormap_preset(&ctx, "ct-bone", &cm);
    {
        float air[4], soft[4], bone[4];
        sc_colormap_lookup(&cm, (float)((-500 + 1000) / 3000.0), air);
        sc_colormap_lookup(&cm, (float)((40 + 1000) / 3000.0), soft);
        sc_colormap_lookup(&cm, (float)((1200 + 1000) / 3000.0), bone);
        TU_CHECK(air[3] == 0.0f && soft[3] == 0.0f && bone[3] > 0.8f,
              "ct-bone opacities %g %g %g", air[3], soft[3], bone[3]);
    }

    {
        int rc = sc_colormap_preset(&ctx, "nope", &cm);
        TU_CHECK(rc == SC_EINVAL, "unknown preset rc %d", rc);
        TU_CHECK(strstr(ctx.msg, "unknown colour map 'nope' (expected one of: "
                              "grey, hot, viridis, bone, cool-warm, ct-bone, "
                              "ct-soft-tissue, ct-muscle, mr-default, "
                              "mr-angio)") != NULL,
              "message '%s'", ctx.msg);
        rc = sc_colormap_preset(&ctx, NULL, &cm);
        TU_CHECK(rc == SC_EINVAL, "NULL preset rc %d", rc);
    }
}

/* ---- ParaView JSON ---------------------------------------------------- */

static void test_paraview_good(void)
{
    static sc_colormap cm;
    sc_context ctx = {0};
    char path[1024];
    float v[4];
    int rc;

    data_path(path, sizeof path, "cmap_two.json");
    /* NULL: the first entry, "Cool", without Points: opacity ramp. */
    rc = sc_colormap_load_paraview(&ctx, path, NULL, &cm);
    TU_CHECK(rc == SC_OK, "%s: %s", path, ctx.msg);
    TU_CHECK(strcmp(cm.name, "Cool") == 0, "name '%s'", cm.name);
    TU_CHECK(rgba_near(cm.rgba[0], 0, 0, 1, 0, 1e-6), "Cool first %g %g %g %g",
          cm.rgba[0][0], cm.rgba[0][1], cm.rgba[0][2], cm.rgba[0][3]);
    TU_CHECK(rgba_near(cm.rgba[LAST], 1, 0, 0, 1, 1e-6), "Cool last %g %g %g %g",
          cm.rgba[LAST][0], cm.rgba[LAST][1], cm.rgba[LAST][2],
          cm.rgba[LAST][3]);
    sc_colormap_lookup(&cm, 0.5f, v);   /* x = 0: white */
    TU_CHECK(rgba_near(v, 1, 1, 1, 0.5, 2e-3), "Cool(0.5) %g %g %g %g", v[0],
          v[1], v[2], v[3]);
    sc_colormap_lookup(&cm, 0.25f, v);  /* x = -500: half way blue-white */
    TU_CHECK(rgba_near(v, 0.5, 0.5, 1, 0.25, 2e-3), "Cool(0.25) %g %g %g %g",
          v[0], v[1], v[2], v[3]);

    /* By name, with Points reaching beyond the RGBPoints range [0,100]:
     * at x = 0 the opacity is interpolated between (-100,0) and (50,0.2). */
    rc = sc_colormap_load_paraview(&ctx, path, "Warm", &cm);
    TU_CHECK(rc == SC_OK, "%s Warm: %s", path, ctx.msg);
    TU_CHECK(strcmp(cm.name, "Warm") == 0, "name '%s'", cm.name);
    TU_CHECK(rgba_near(cm.rgba[0], 0, 0, 0, 0.2 * 100.0 / 150.0, 1e-6),
          "Warm first %g %g %g %g", cm.rgba[0][0], cm.rgba[0][1],
          cm.rgba[0][2], cm.rgba[0][3]);
    TU_CHECK(rgba_near(cm.rgba[LAST], 1, 0.5, 0, 1, 1e-6),
          "Warm last %g %g %g %g", cm.rgba[LAST][0], cm.rgba[LAST][1],
          cm.rgba[LAST][2], cm.rgba[LAST][3]);
    sc_colormap_lookup(&cm, 0.5f, v);   /* x = 50 */
    TU_CHECK(rgba_near(v, 0.5, 0.25, 0, 0.2, 2e-3), "Warm(0.5) %g %g %g %g",
          v[0], v[1], v[2], v[3]);
    sc_colormap_lookup(&cm, 0.75f, v);  /* x = 75: opacity 0.2 + 0.8/2 */
    TU_CHECK(rgba_near(v, 0.75, 0.375, 0, 0.6, 2e-3), "Warm(0.75) %g %g %g %g",
          v[0], v[1], v[2], v[3]);

    /* A single object rather than an array. */
    data_path(path, sizeof path, "cmap_single.json");
    rc = sc_colormap_load_paraview(&ctx, path, NULL, &cm);
    TU_CHECK(rc == SC_OK, "%s: %s", path, ctx.msg);
    TU_CHECK(strcmp(cm.name, "Single") == 0, "name '%s'", cm.name);
    sc_colormap_lookup(&cm, 0.125f, v);
    TU_CHECK(rgba_near(v, 0, 0.5, 0, 0.125, 2e-3), "Single(0.125) %g %g %g",
          v[0], v[1], v[2]);
    sc_colormap_lookup(&cm, 0.25f, v);
    TU_CHECK(rgba_near(v, 0, 1, 0, 0.25, 2e-3), "Single(0.25) %g %g %g", v[0],
          v[1], v[2]);
    rc = sc_colormap_load_paraview(&ctx, path, "Single", &cm);
    TU_CHECK(rc == SC_OK, "%s by name: %s", path, ctx.msg);

    /* From memory: no Name, one colour range of zero width. */
    rc = sc_colormap_parse_paraview(
        &ctx, "{\"RGBPoints\": [5, 0.2, 0.4, 0.6, 5, 1, 1, 1]}", "mem.json",
        NULL, &cm);
    TU_CHECK(rc == SC_OK, "zero-width range: %s", ctx.msg);
    TU_CHECK(strcmp(cm.name, "entry 0") == 0, "unnamed entry name '%s'", cm.name);
    TU_CHECK(rgba_near(cm.rgba[0], 0.2, 0.4, 0.6, 0, 1e-6) &&
              rgba_near(cm.rgba[LAST], 0.2, 0.4, 0.6, 1, 1e-6) &&
              rgba_near(cm.rgba[300], 0.2, 0.4, 0.6, 300.0 / LAST, 1e-6),
          "zero-width range: %g %g %g", cm.rgba[LAST][0], cm.rgba[LAST][1],
          cm.rgba[LAST][2]);

    /* Repeated x: a step, the right-hand colour from the step on. */
    rc = sc_colormap_parse_paraview(
        &ctx,
        "[{\"Name\": \"Step\", \"ColorSpace\": \"RGB\", \"RGBPoints\": "
        "[0,0,0,0, 0.5,0,0,0, 0.5,1,1,1, 1,1,1,1],"
        " \"Points\": [0,1,0.5,0, 1,1,0.5,0]}]",
        "mem.json", "Step", &cm);
    TU_CHECK(rc == SC_OK, "step: %s", ctx.msg);
    TU_CHECK(cm.rgba[511][0] == 0.0f && cm.rgba[512][0] == 1.0f &&
              cm.rgba[0][3] == 1.0f && cm.rgba[700][3] == 1.0f,
          "step: %g %g opacity %g", cm.rgba[511][0], cm.rgba[512][0],
          cm.rgba[0][3]);
}

static void expect_parse_error(const char *json, const char *name, int code,
                               const char *msg)
{
    static sc_colormap cm;
    sc_context ctx = {0};
    int rc = sc_colormap_parse_paraview(&ctx, json, "mem.json", name, &cm);
    TU_CHECK(rc == code, "'%s': rc %d, expected %d (%s)", json, rc, code,
          ctx.msg);
    TU_CHECK(strstr(ctx.msg, msg) != NULL, "'%s': message '%s' lacks '%s'", json,
          ctx.msg, msg);
}

static void expect_load_error(const char *path, const char *name, int code,
                              const char *msg)
{
    static sc_colormap cm;
    sc_context ctx = {0};
    char full[2048];
    int rc = sc_colormap_load_paraview(&ctx, path, name, &cm);
    TU_CHECK(rc == code, "%s: rc %d, expected %d (%s)", path, rc, code, ctx.msg);
    snprintf(full, sizeof full, "%s: %s", path, msg);
    TU_CHECK(strstr(ctx.msg, full) != NULL, "message '%s' lacks '%s'", ctx.msg,
          full);
}

static void test_paraview_bad(void)
{
    char path[1024];

    data_path(path, sizeof path, "cmap_bad_length.json");
    expect_load_error(path, NULL, SC_EFORMAT,
                      "entry 0 (\"Cool\"): RGBPoints has 7 numbers, expected "
                      "a multiple of 4");
    data_path(path, sizeof path, "cmap_bad_syntax.json");
    expect_load_error(path, NULL, SC_EFORMAT, "line 5, column");
    data_path(path, sizeof path, "cmap_two.json");
    expect_load_error(path, "Nope", SC_EINVAL,
                      "no colour map named \"Nope\" (the file has \"Cool\", "
                      "\"Warm\")");
    data_path(path, sizeof path, "no-such-file.json");
    expect_load_error(path, NULL, SC_EIO, "cannot open");
    /* A directory opens but cannot be read. */
    expect_load_error(datadir, NULL, SC_EIO, "cannot read");
    /* An empty file is a JSON error at line 1. */
    {
        char empty[1024];
        FILE *fp;
        snprintf(empty, sizeof empty, "%s/empty.json", tmpdir);
        fp = fopen(empty, "wb");
        if (fp)
            fclose(fp);
        expect_load_error(empty, NULL, SC_EFORMAT, "line ");
    }

    expect_parse_error("[{\"Name\": \"A\", \"Points\": [0,0,0.5,0, 1,1,0.5,0]}]",
                       NULL, SC_EFORMAT,
                       "mem.json: entry 0 (\"A\"): missing RGBPoints");
    expect_parse_error("[{\"Name\": \"A\", \"RGBPoints\": [0,0,0,0, 1,1,1,1]},"
                       " {\"Name\": \"B\", \"IndexedColors\": [1,0,0]}]",
                       "B", SC_EFORMAT,
                       "mem.json: entry 1 (\"B\"): missing RGBPoints "
                       "(indexed colour maps are not supported)");
    expect_parse_error("{\"RGBPoints\": [0,0,0,\"x\", 1,1,1,1]}", NULL,
                       SC_EFORMAT,
                       "mem.json: entry 0: RGBPoints[3] is not a number");
    expect_parse_error("{\"RGBPoints\": [0,0,0,null, 1,1,1,1]}", NULL,
                       SC_EFORMAT, "RGBPoints[3] is not a number");
    expect_parse_error("{\"RGBPoints\": 5}", NULL, SC_EFORMAT,
                       "mem.json: entry 0: RGBPoints is not an array");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0]}", NULL, SC_EFORMAT,
                       "RGBPoints has 1 point, expected at least 2");
    expect_parse_error("{\"RGBPoints\": []}", NULL, SC_EFORMAT,
                       "RGBPoints has 0 points, expected at least 2");
    expect_parse_error("{\"RGBPoints\": [1,0,0,0, 0,1,1,1]}", NULL,
                       SC_EFORMAT,
                       "RGBPoints x values decrease: point 1 has x 0 after 1");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,2,1]}", NULL,
                       SC_EFORMAT, "RGBPoints[6] = 2 is outside [0,1] (a colour "
                       "component of point 1)");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,1,-0.5]}", NULL,
                       SC_EFORMAT, "RGBPoints[7] = -0.5 is outside [0,1]");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1e999,1,1,1]}", NULL,
                       SC_EFORMAT, "mem.json: line 1, column");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,1,1], \"Points\": [0,0,0.5]}",
                       NULL, SC_EFORMAT,
                       "Points has 3 numbers, expected a multiple of 4");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,1,1], \"Points\": []}",
                       NULL, SC_EFORMAT, "Points is empty");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,1,1], "
                       "\"Points\": [0,1.5,0.5,0]}",
                       NULL, SC_EFORMAT, "Points[1] = 1.5 is outside [0,1] (the "
                       "opacity of point 0)");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,1,1], "
                       "\"Points\": [1,0,0.5,0, 0,1,0.5,0]}",
                       NULL, SC_EFORMAT, "Points x values decrease");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,1,1], "
                       "\"Points\": [0,0,\"m\",0]}",
                       NULL, SC_EFORMAT, "Points[2] is not a number");
    expect_parse_error("{\"RGBPoints\": [0,0,0,0, 1,1,1,1], \"ColorSpace\": 3}",
                       NULL, SC_EFORMAT, "ColorSpace is not a string");
    expect_parse_error("\"hello\"", NULL, SC_EFORMAT, "mem.json: line 1");
    expect_parse_error("[]", NULL, SC_EFORMAT,
                       "mem.json: no colour map presets in the file");
    expect_parse_error("[5]", NULL, SC_EFORMAT,
                       "mem.json: entry 0 is not an object");
    expect_parse_error("[{\"Name\": \"A\", \"RGBPoints\": [0,0,0,0, 1,1,1,1]},\n"
                       " {\"Name\": \"B\", \"RGBPoints\": [0,0,0,0, 1,1,1,1]}\n"
                       "\n  {\"Name\": \"C\"}]",
                       NULL, SC_EFORMAT, "mem.json: line 4");
    expect_parse_error("[{\"RGBPoints\": [0,0,0,0, 1,1,1,1]}]", "A", SC_EINVAL,
                       "no colour map named \"A\" (the file has no named "
                       "entries)");
    expect_parse_error(NULL, NULL, SC_EINVAL, "no JSON text");
}

int main(void)
{
    const char *src = getenv("SC_SOURCE_DIR");
    const char *tmp = getenv("SC_TEST_TMP");
    if (src && *src) {
        snprintf(datadir, sizeof datadir, "%s/tests/data", src);
    } else {
        /* Run by hand: find the data next to this source file. */
        const char *slash = strrchr(__FILE__, '/');
        int len = slash ? (int)(slash - __FILE__) : 1;
        snprintf(datadir, sizeof datadir, "%.*s/data", len,
                 slash ? __FILE__ : ".");
    }
    snprintf(tmpdir, sizeof tmpdir, "%s/colormap",
             tmp && *tmp ? tmp : "/tmp/shearcast-test");
    if (tu_mkdir_p(tmpdir) != 0) {
        fprintf(stderr, "test_colormap: cannot create %s: %s\n", tmpdir,
                strerror(errno));
        return 1;
    }
    test_presets();
    test_preset_export();
    test_paraview_good();
    test_paraview_bad();
    if (!tu_failures)
        printf("test_colormap: all checks passed\n");
    return tu_exit_status();
}
