/* Label maps (issue 13): the label-table formats, the labels classifier's
 * colours, nearest resampling chosen for it, hiding and per-label opacity,
 * and the server-side refusal of table files.
 *
 * The render checks use a 40³ volume of two touching balls, labels 10 and
 * 200 (a gap of 190 values, so a bilinear sample between them would be a
 * label in between, coloured by the palette as neither), seen obliquely,
 * ea with opacity 1 (opaque surfaces) and the nearest warp: every pixel
 * must be black or exactly the colour of 10 or of 200, in every local
 * engine, the reference ray caster included. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "testutil.h"

enum { N = 40, W = 80 };

static sc_volume *balls(void)
{
    sc_context ctx = {0};
    const int64_t d[3] = {N, N, N};
    sc_volume *v = NULL;
    TU_OK(&ctx, sc_volume_create(&ctx, d, SC_U8, 0, &v));
    if (!v)
        return NULL;
    uint8_t *p = v->data;
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                double a = hypot(hypot(i - 14.0, j - 20.0), k - 20.0);
                double b = hypot(hypot(i - 27.0, j - 20.0), k - 20.0);
                p[i + N * (j + N * k)] = a < 10 ? 10 : b < 10 ? 200 : 0;
            }
    for (int a = 0; a < 3; a++)
        v->spacing[a] = 1.0;
    sc_volume_update_range(v);
    return v;
}

static sc_image *draw(const sc_volume *v, sc_engine e, int generic, const char *const *sets)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    sc_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.engine = e;
    ro.width = ro.height = W;
    ro.view = (sc_view){33, 27, 11, {0, 0}};
    ro.threads = 2;
    ro.generic = generic;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (!p)
        return NULL;
    TU_OK(&ctx, sc_pipeline_apply_tf(&ctx, p, "labels"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, "ea"));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_WARP, "nearest"));
    /* bilinear chosen: the labels classifier must resample nearest anyway */
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_RESAMPLE, "bilinear"));
    for (int i = 0; sets && sets[i]; i++)
        TU_OK(&ctx, sc_pipeline_set_arg(&ctx, p, sets[i]));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    TU_OK(&ctx, sc_render(&ctx, v, p, &ro, &img, NULL));
    sc_pipeline_destroy(&p);
    return img;
}

/* Pixels of each kind: black, label 10's colour, 200's, anything else. */
static void census(const sc_image *img, int64_t count[4])
{
    float c10[3], c200[3];
    sc_label_palette(10, c10);
    sc_label_palette(200, c200);
    memset(count, 0, 4 * sizeof *count);
    for (int64_t i = 0; i < (int64_t)img->width * img->height; i++) {
        const float *px = img->px + 3 * i;
        float d0 = 0, d10 = 0, d200 = 0;
        for (int c = 0; c < 3; c++) {
            d0 = fmaxf(d0, fabsf(px[c]));
            d10 = fmaxf(d10, fabsf(px[c] - c10[c]));
            d200 = fmaxf(d200, fabsf(px[c] - c200[c]));
        }
        count[d0 < 1e-4f ? 0 : d10 < 1e-3f ? 1 : d200 < 1e-3f ? 2 : 3]++;
    }
}

static void test_formats(void)
{
    sc_context ctx = {0};
    sc_labels *t = NULL;
    /* ITK-SNAP, FreeSurfer, FSL (0..1), mricron names, one line each */
    TU_OK(&ctx, sc_labels_parse(&ctx,
                                "# a comment\n"
                                "  5   255 0 0 1 1 1 \"Left \\\"thing\"\n"
                                "\n"
                                "17 Left-Hippocampus 220 216 20 0\n"
                                "3 0.0 0.5 1.0 Frontal pole\n"
                                "2\tPrecentral_R 2002\n"
                                "9 0 0 255 0.5 0 1 \"hidden\"\n",
                                "t.txt", &t));
    TU_CHECK(t && t->count == 5, "5 labels, got %d", t ? t->count : -1);
    if (t && t->count == 5) {
        const sc_label *l = sc_labels_find(t, 5);
        TU_CHECK(l && l->rgb[0] == 1.0f && l->rgb[1] == 0.0f && l->alpha == 1.0f &&
                 !strcmp(l->name, "Left \\"), "ITK-SNAP line: %s", l ? l->name : "none");
        l = sc_labels_find(t, 17);
        TU_CHECK(l && !strcmp(l->name, "Left-Hippocampus") && fabsf(l->rgb[1] - 216 / 255.0f) < 1e-6f,
                 "FreeSurfer line");
        l = sc_labels_find(t, 3);
        TU_CHECK(l && !strcmp(l->name, "Frontal pole") && l->rgb[1] == 0.5f && l->rgb[2] == 1.0f,
                 "FSL line: '%s'", l ? l->name : "none");
        l = sc_labels_find(t, 2);
        float pal[3];
        sc_label_palette(2, pal);
        TU_CHECK(l && !strcmp(l->name, "Precentral_R") && !l->has_rgb && l->rgb[0] == pal[0],
                 "mricron line: the palette's colour");
        l = sc_labels_find(t, 9);
        TU_CHECK(l && l->alpha == 0.0f, "ITK-SNAP VIS 0 hides the label");
        TU_CHECK(t->label[0].value == 2 && t->label[4].value == 17, "sorted by value");
        /* the text form reads back the same */
        char *text = NULL;
        sc_labels *u = NULL;
        TU_OK(&ctx, sc_labels_format(&ctx, t, &text));
        TU_OK(&ctx, sc_labels_parse(&ctx, text, "formatted", &u));
        TU_CHECK(u && u->count == 5 && !strcmp(sc_labels_find(u, 3)->name, "Frontal pole") &&
                 sc_labels_find(u, 9)->alpha == 0.0f, "the formatted table reads back");
        free(text);
        sc_labels_destroy(&u);
    }
    sc_labels_destroy(&t);
    /* errors name the file, the line and the field */
    static const struct { const char *text, *msg; } bad[] = {
        {"1 a\nx b\n", "bad.txt line 2: 'x' is not a label value"},
        {"1 300 0 0 1 1 1 \"n\"\n", "bad.txt line 1: R 300 is outside 0..255"},
        {"1 2 3 \"n\"\n", "bad.txt line 1: 3 numbers before the name, expected 7"},
        {"1 a\n1 b\n", "bad.txt: label 1 is listed twice"},
        {"# nothing\n", "bad.txt: no labels in the table"},
        {"1.5 a\n", "bad.txt line 1: label value 1.5 is not an integer"},
        {"4 1 2\n", "bad.txt line 1: expected 'IDX NAME'"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        sc_context e = {0};
        int rc = sc_labels_parse(&e, bad[i].text, "bad.txt", &t);
        TU_CHECK(rc == SC_EFORMAT && !strncmp(e.msg, bad[i].msg, strlen(bad[i].msg)) && !t,
                 "bad table %zu: got %d '%s', expected '%s'", i, rc, e.msg, bad[i].msg);
    }
}

static void test_mricron(void)
{
    sc_context ctx = {0};
    const char *vol = "/usr/share/mricron/templates/aal.nii.gz";
    char path[4096];
    sc_labels *t = NULL;
    if (access(vol, R_OK)) {
        TU_CHECK(!getenv("CI"), "%s missing (mricron-data)", vol);
        return;
    }
    TU_CHECK(sc_labels_beside(vol, path, sizeof path) &&
             !strcmp(path, "/usr/share/mricron/templates/aal.nii.lut"),
             "the table beside aal.nii.gz: %s", path);
    TU_OK(&ctx, sc_labels_load(&ctx, path, &t));
    TU_CHECK(t && t->count == 256, "a binary .lut: 256 colours");
    const sc_label *l = t ? sc_labels_find(t, 1) : NULL;
    TU_CHECK(l && !strcmp(l->name, "Precentral_L"), "names from aal.nii.txt: '%s'",
             l ? l->name : "none");
    l = t ? sc_labels_find(t, 116) : NULL;
    TU_CHECK(l && !strcmp(l->name, "Vermis_10") && l->has_rgb, "label 116");
    sc_labels_destroy(&t);
    TU_OK(&ctx, sc_labels_load(&ctx, "/usr/share/mricron/templates/JHU-WhiteMatter-labels-1mm.nii.txt", &t));
    l = t ? sc_labels_find(t, 1) : NULL;
    TU_CHECK(l && !strcmp(l->name, "Middle_cerebellar_peduncle"), "JHU names (tab-separated)");
    sc_labels_destroy(&t);
}

static void test_render(void)
{
    sc_volume *v = balls();
    int64_t c[4];
    if (!v)
        return;
    /* the ray caster too: it samples a categorical classifier nearest
     * (trilinear made the labels in between at the balls' faces) */
    const sc_engine engines[] = {SC_ENGINE_THREADS, SC_ENGINE_GRID, SC_ENGINE_SERIAL,
                                 SC_ENGINE_RAYCAST};
    for (size_t e = 0; e < sizeof engines / sizeof engines[0]; e++) {
        const char *en = sc_engine_name(engines[e]);
        sc_image *img = draw(v, engines[e], 0, NULL);
        if (!img)
            continue;
        census(img, c);
        TU_CHECK(c[3] == 0 && c[1] > 200 && c[2] > 200,
                 "%s: %lld pixels of neither label's colour (labels 10: %lld, 200: %lld): "
                 "interpolated labels", en, (long long)c[3], (long long)c[1], (long long)c[2]);
        if (engines[e] == SC_ENGINE_THREADS) {
            sc_image *g = draw(v, engines[e], 1, NULL);
            tu_diff d = g ? tu_image_diff(img, g, 16, NULL) : (tu_diff){0};
            TU_CHECK(g && d.max_diff == 0, "threads: the fused kernel differs from the "
                     "handlers by %d levels", d.max_diff);
            sc_image_destroy(&g);
        }
        sc_image_destroy(&img);
        /* hiding a label, and a label's own opacity */
        const char *hide[] = {"labels.hide=0,150-250", NULL};
        const char *clear[] = {"labels.opacities=10:0", NULL};
        img = draw(v, engines[e], 0, hide);
        census(img, c);
        TU_CHECK(c[2] == 0 && c[1] > 200 && c[3] == 0, "%s: labels.hide=0,150-250 still "
                 "shows %lld pixels of label 200", en, (long long)c[2]);
        sc_image_destroy(&img);
        img = draw(v, engines[e], 0, clear);
        census(img, c);
        TU_CHECK(c[1] == 0 && c[2] > 200, "%s: labels.opacities=10:0 still shows %lld "
                 "pixels of label 10", en, (long long)c[1]);
        sc_image_destroy(&img);
    }
    sc_volume_destroy(&v);
}

static void test_params(void)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (!p)
        return;
    static const struct { const char *arg, *msg; } bad[] = {
        {"labels.hide=1,x", "labels.hide: '1,x' is not a list of label values and ranges"},
        {"labels.hide=9-3", "labels.hide: the range 9-3 runs backwards"},
        {"labels.opacities=4:2", "labels.opacities: the opacity of label 4 must be a number in [0, 1]"},
        {"labels.opacities=4", "labels.opacities: '4' is not a list of VALUE:OPACITY"},
        {"labels.table=/nonexistent.lut", "labels.table: /nonexistent.lut: No such file"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        sc_context e = {0};
        int rc = sc_pipeline_set_arg(&e, p, bad[i].arg) || sc_pipeline_commit(&e, p);
        TU_CHECK(rc && strstr(e.msg, bad[i].msg), "%s: '%s', expected '%s'", bad[i].arg, e.msg,
                 bad[i].msg);
        sc_pipeline_discard(p);
    }
    /* a server's pipeline reads no table files, but takes a table's text */
    sc_pipeline_forbid_files(p, 1);
    sc_context e = {0};
    int rc = sc_pipeline_set(&e, p, "labels.table", "/usr/share/mricron/templates/aal.nii.lut");
    TU_CHECK(rc == SC_EINVAL && strstr(e.msg, "names a file, and this renderer reads no files"),
             "forbid_files: '%s'", e.msg);
    TU_OK(&ctx, sc_pipeline_set(&ctx, p, "labels.table", "1 255 0 0 1 1 1 \"one\"\n"));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    /* --tf: labels, labels:TABLE, FILE.lut / FILE.txt */
    TU_OK(&ctx, sc_pipeline_apply_tf(&ctx, p, "labels"));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    TU_CHECK(!strcmp(sc_pipeline_active(p, SC_CLASSIFY)->cls->name, "labels"), "--tf labels");
    sc_pipeline_destroy(&p);
}

int main(void)
{
    test_formats();
    test_mricron();
    test_render();
    test_params();
    return tu_exit_status();
}
