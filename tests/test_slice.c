/* Anatomy: slices in patient space (sc_slice_image) and the NIfTI
 * sform/qform disagreement that info reports.
 *
 * One anatomy, a 5x7x9 volume whose every voxel holds its own value, is
 * written as NIfTI-1 four ways (RAS sform; LPS sform with the axes
 * reversed; the axes permuted to k,i,j; LPS as a qform only).  Every plane
 * must give the same picture from each, and every pixel must show the
 * voxel the radiological layout puts there: axial anterior up and the
 * patient's right on the left, coronal superior up and right on the left,
 * sagittal superior up and anterior on the left.
 */
#define _DEFAULT_SOURCE   /* realpath */
#include <shearcast/shearcast.h>
#include "testutil.h"
#include "server/internal.h"
#include <jansson.h>
#include <limits.h>
#include <sys/stat.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- NIfTI-1 with a given sform or qform ------------------------------- */

typedef struct form {
    int sform;                 /* 0: none, else sform_code 1 with srow */
    double srow[12];
    int qform;                 /* 0: none, else qform_code 1 with quatern */
    double quat[3], qoff[3], qfac;
} form;

static void put16(unsigned char *b, size_t o, int v)
{
    int16_t x = (int16_t)v;
    memcpy(b + o, &x, 2);
}

static void putf(unsigned char *b, size_t o, double v)
{
    float x = (float)v;
    memcpy(b + o, &x, 4);
}

/* An int16 NIfTI-1 of dims n[3] (spacing 1) holding data, with fm. */
static int write_nii(const char *path, const int n[3], const int16_t *data,
                     const form *fm)
{
    size_t nvox = (size_t)n[0] * n[1] * n[2];
    unsigned char h[352] = {0};
    int32_t hs = 348;
    memcpy(h, &hs, 4);
    put16(h, 40, 3);
    for (int a = 0; a < 3; a++)
        put16(h, 42 + 2 * (size_t)a, n[a]);
    for (int a = 3; a < 7; a++)
        put16(h, 42 + 2 * (size_t)a, 1);
    put16(h, 70, 4);    /* int16 */
    put16(h, 72, 16);
    putf(h, 76, fm->qform ? fm->qfac : 1.0);
    for (int a = 1; a <= 3; a++)
        putf(h, 76 + 4 * (size_t)a, 1.0);
    putf(h, 108, 352);
    h[123] = 2;
    if (fm->qform) {
        put16(h, 252, 1);
        for (int q = 0; q < 3; q++) {
            putf(h, 256 + 4 * (size_t)q, fm->quat[q]);
            putf(h, 268 + 4 * (size_t)q, fm->qoff[q]);
        }
    }
    if (fm->sform) {
        put16(h, 254, 1);
        for (int q = 0; q < 12; q++)
            putf(h, 280 + 4 * (size_t)q, fm->srow[q]);
    }
    memcpy(h + 344, "n+1", 4);
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    int ok = fwrite(h, 1, sizeof h, f) == sizeof h &&
             fwrite(data, 2, nvox, f) == nvox;
    return fclose(f) == 0 && ok ? 0 : -1;
}

/* ---- the anatomy -------------------------------------------------------- */

enum { NX = 5, NY = 7, NZ = 9 };
/* RAS of canonical voxel (i, j, k): (i − 2, j − 3, k − 4): centred */
static int value_at(int x, int y, int z)   /* RAS mm, integers */
{
    return 1 + (x + 2) + NX * ((y + 3) + NY * (z + 4));
}

/* The anatomy stored one way: the file's index (a, b, c) and its dims. */
typedef struct variant {
    const char *name;
    int n[3];
    form fm;
    /* RAS (integers) of file index (a, b, c) */
    void (*ras)(int a, int b, int c, int out[3]);
} variant;

static void ras_ras(int a, int b, int c, int o[3]) { o[0] = a - 2; o[1] = b - 3; o[2] = c - 4; }
static void ras_lps(int a, int b, int c, int o[3]) { o[0] = 2 - a; o[1] = 3 - b; o[2] = c - 4; }
/* stored k, i, j: file axis 0 is superior, 1 right, 2 anterior */
static void ras_perm(int a, int b, int c, int o[3]) { o[0] = b - 2; o[1] = c - 3; o[2] = a - 4; }

static const variant variants[] = {
    {"ras", {NX, NY, NZ}, {1, {1, 0, 0, -2, 0, 1, 0, -3, 0, 0, 1, -4}}, ras_ras},
    {"lps", {NX, NY, NZ}, {1, {-1, 0, 0, 2, 0, -1, 0, 3, 0, 0, 1, -4}}, ras_lps},
    {"permuted", {NZ, NX, NY}, {1, {0, 1, 0, -2, 0, 0, 1, -3, 1, 0, 0, -4}}, ras_perm},
    /* qform only: a half turn about z (quaternion b, c, d = 0, 0, 1) */
    {"lps-qform", {NX, NY, NZ}, {0, {0}, 1, {0, 0, 1}, {2, 3, -4}, 1.0}, ras_lps},
};
#define NVAR (int)(sizeof variants / sizeof variants[0])

static const char *write_variant(const variant *v, char *path, size_t size)
{
    int n = v->n[0] * v->n[1] * v->n[2];
    int16_t *d = malloc(sizeof *d * (size_t)n);
    char name[64];
    snprintf(name, sizeof name, "anatomy-%s.nii", v->name);
    tu_tmp_path(path, size, name);
    for (int c = 0; c < v->n[2]; c++)
        for (int b = 0; b < v->n[1]; b++)
            for (int a = 0; a < v->n[0]; a++) {
                int r[3];
                v->ras(a, b, c, r);
                d[a + v->n[0] * (b + v->n[1] * c)] = (int16_t)value_at(r[0], r[1], r[2]);
            }
    int rc = write_nii(path, v->n, d, &v->fm);
    free(d);
    return rc ? NULL : path;
}

/* The value each pixel shows (t·1000 of the window 0..1000), −1 black. */
static int pixel_value(const sc_image *img, int c, int r)
{
    const float *p = img->px + 3 * ((size_t)r * img->width + c);
    return p[0] == 0.0f ? -1 : (int)lround(p[0] * 1000.0);
}

/* What the radiological layout puts at pixel (c, r) of the plane at pos
 * (mm, an integer) in the anatomy: the RAS point, then its voxel. */
static int expected(sc_plane plane, int pos, int neuro, int c, int r)
{
    switch (plane) {
    case SC_PLANE_AXIAL:      /* col 0 the patient's right, row 0 anterior */
        return value_at(neuro ? c - 2 : 2 - c, 3 - r, pos);
    case SC_PLANE_CORONAL:    /* col 0 right, row 0 superior */
        return value_at(neuro ? c - 2 : 2 - c, pos, 4 - r);
    default:                  /* col 0 anterior, row 0 superior */
        return value_at(pos, 3 - c, 4 - r);
    }
}

static void test_slices(void)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_volume *vol[NVAR] = {0};
    char path[512];
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, sc_pipeline_set_window(&ctx, p, 0, 1000));
    TU_OK(&ctx, sc_pipeline_commit(&ctx, p));
    for (int v = 0; v < NVAR; v++) {
        const char *f = write_variant(&variants[v], path, sizeof path);
        TU_CHECK(f != NULL, "cannot write %s", path);
        if (f)
            TU_OK(&ctx, sc_volume_load(&ctx, f, NULL, &vol[v]));
    }
    const int want_w[3] = {NX, NX, NY}, want_h[3] = {NY, NZ, NZ};
    const int half[3] = {4, 3, 2};   /* the half extent along each normal */
    for (int pl = 0; pl < SC_PLANE_COUNT; pl++)
        for (int neuro = 0; neuro < 2; neuro++)
            for (int pos = -half[pl]; pos <= half[pl]; pos += half[pl]) {
                for (int v = 0; v < NVAR && vol[v]; v++) {
                    sc_slice_options so = {(sc_plane)pl, pos == 0 ? NAN : pos, 0, neuro};
                    sc_image *img = NULL;
                    int bad = 0;
                    TU_OK(&ctx, sc_slice_image(&ctx, vol[v], p, &so, &img));
                    if (!img)
                        continue;
                    TU_CHECK(img->width == want_w[pl] && img->height == want_h[pl],
                             "%s %s: %dx%d, expected %dx%d", variants[v].name,
                             sc_plane_name((sc_plane)pl), img->width, img->height,
                             want_w[pl], want_h[pl]);
                    for (int r = 0; r < img->height && !bad; r++)
                        for (int c = 0; c < img->width && !bad; c++) {
                            int got = pixel_value(img, c, r),
                                want = expected((sc_plane)pl, pos, neuro, c, r);
                            if (got != want) {
                                bad = 1;
                                TU_CHECK(got == want, "%s %s%s at %d mm: pixel (%d,%d) "
                                         "shows value %d, expected %d",
                                         variants[v].name, sc_plane_name((sc_plane)pl),
                                         neuro ? " neurological" : "", pos, c, r, got,
                                         want);
                            }
                        }
                    sc_image_destroy(&img);
                }
            }
    /* the right-anterior-superior corner voxel: top-left of the radiological
     * axial (at the top), coronal (at the front) and, for sagittal at the
     * right edge, top-left too (anterior on the left) */
    if (vol[1]) {
        const int corner = value_at(2, 3, 4);
        const double at[3] = {4, 3, 2};
        for (int pl = 0; pl < SC_PLANE_COUNT; pl++) {
            sc_slice_options so = {(sc_plane)pl, at[pl], 0, 0};
            sc_image *img = NULL;
            TU_OK(&ctx, sc_slice_image(&ctx, vol[1], p, &so, &img));
            if (img)
                TU_CHECK(pixel_value(img, 0, 0) == corner, "lps %s: top-left %d, "
                         "expected the right-anterior-superior voxel %d",
                         sc_plane_name((sc_plane)pl), pixel_value(img, 0, 0), corner);
            sc_image_destroy(&img);
        }
        /* outside the volume: the voxels' edges are at ±4.5 mm in z */
        sc_slice_options so = {SC_PLANE_AXIAL, 4.6, 0, 0};
        sc_image *img = NULL;
        int rc = sc_slice_image(&ctx, vol[1], p, &so, &img);
        TU_CHECK(rc == SC_EINVAL && strstr(ctx.msg, "outside the volume") &&
                 strstr(ctx.msg, "-4.5 to 4.5") && !img,
                 "position 4.6: rc %d '%s', expected outside -4.5 to 4.5", rc, ctx.msg);
        sc_image_destroy(&img);
        /* linear at a voxel plane is the nearest picture */
        sc_image *a = NULL, *b = NULL;
        sc_slice_options sn = {SC_PLANE_CORONAL, 1, 0, 0}, sl = {SC_PLANE_CORONAL, 1, 1, 0};
        TU_OK(&ctx, sc_slice_image(&ctx, vol[1], p, &sn, &a));
        TU_OK(&ctx, sc_slice_image(&ctx, vol[1], p, &sl, &b));
        if (a && b)
            TU_CHECK(!memcmp(a->px, b->px, sizeof(float) * 3 * a->width * a->height),
                     "linear on a voxel plane differs from nearest");
        sc_image_destroy(&a);
        sc_image_destroy(&b);
        /* between two planes linear is their mean: (v(z=0) + v(z=1)) / 2 */
        sl.position = 0.5;
        sl.plane = SC_PLANE_AXIAL;
        TU_OK(&ctx, sc_slice_image(&ctx, vol[1], p, &sl, &b));
        if (b) {
            const float *px = b->px;
            double want = 0.5 * (value_at(2, 3, 0) + value_at(2, 3, 1)) / 1000.0;
            TU_CHECK(fabs(px[0] - want) < 1e-6, "linear at z 0.5: %g, expected %g",
                     px[0], want);
        }
        sc_image_destroy(&b);
    }
    for (int v = 0; v < NVAR; v++)
        sc_volume_destroy(&vol[v]);
    sc_pipeline_destroy(&p);
}

/* ---- sform and qform -------------------------------------------------- */

static void test_forms(void)
{
    sc_context ctx = {0};
    char path[512];
    int16_t d[8] = {0};
    const int n[3] = {2, 2, 2};
    /* the same LPS transform both ways: they agree */
    form agree = {1, {-1, 0, 0, 2, 0, -1, 0, 3, 0, 0, 1, -4}, 1, {0, 0, 1}, {2, 3, -4}, 1};
    /* an RAS sform with that LPS qform: 2 mm apart in x, y and more */
    form differ = agree;
    memcpy(differ.srow, (double[12]){1, 0, 0, -2, 0, 1, 0, -3, 0, 0, 1, -4},
           sizeof differ.srow);
    const form *fs[2] = {&agree, &differ};
    for (int k = 0; k < 2; k++) {
        sc_volume *v = NULL;
        tu_tmp_path(path, sizeof path, k ? "forms-differ.nii" : "forms-agree.nii");
        TU_CHECK(write_nii(path, n, d, fs[k]) == 0, "cannot write %s", path);
        TU_OK(&ctx, sc_volume_load(&ctx, path, NULL, &v));
        if (!v)
            continue;
        TU_CHECK(!strcmp(v->patient_from, "sform"), "%s: from '%s', expected sform",
                 path, v->patient_from);
        if (k)
            TU_CHECK(v->form_gap > SC_FORM_TOLERANCE && fabs(v->form_gap - 6.0) < 1e-6,
                     "%s: gap %g, expected 6 (the y offsets 3 and -3)", path,
                     v->form_gap);
        else
            TU_CHECK(v->form_gap <= SC_FORM_TOLERANCE, "%s: gap %g, expected agreement",
                     path, v->form_gap);
        sc_volume_destroy(&v);
    }
}

/* ---- the server's data directory: a DICOM folder is one volume -------- */

static void test_jail(void)
{
    sc_context ctx = {0};
    char root[512], real[PATH_MAX], p[600], out[PATH_MAX];
    unsigned char dcm[200] = {0};
    memcpy(dcm + 128, "DICM", 4);   /* what sc_is_dicom looks for */
    tu_tmp_path(root, sizeof root, "jail");
    snprintf(p, sizeof p, "%s/series", root);
    tu_mkdir_p(p);
    snprintf(p, sizeof p, "%s/other", root);
    tu_mkdir_p(p);
    for (int k = 0; k < 2; k++) {
        snprintf(p, sizeof p, "%s/series/%s", root, k ? "IM2" : "IM1");
        FILE *f = fopen(p, "wb");
        if (f) {
            fwrite(dcm, 1, sizeof dcm, f);
            fclose(f);
        }
    }
    snprintf(p, sizeof p, "%s/other/notes.txt", root);
    FILE *f = fopen(p, "w");
    if (f) {
        fputs("not a volume\n", f);
        fclose(f);
    }
    if (!realpath(root, real)) {
        TU_CHECK(0, "realpath %s", root);
        return;
    }
    json_t *list = sc_jail_list(real);
    int series = 0, other = 0;
    for (size_t i = 0; i < json_array_size(list); i++) {
        json_t *o = json_array_get(list, i);
        const char *n = json_string_value(json_object_get(o, "name"));
        series += n && !strcmp(n, "series") &&
                  json_integer_value(json_object_get(o, "bytes")) == 2 * (json_int_t)sizeof dcm;
        other += n && !strncmp(n, "other", 5);
    }
    TU_CHECK(series == 1 && other == 0, "listing: series %d (expected 1, 400 bytes), "
             "other %d (expected 0)", series, other);
    json_decref(list);
    TU_OK(&ctx, sc_jail_resolve(&ctx, real, "series", out, sizeof out));
    int rc = sc_jail_resolve(&ctx, real, "other", out, sizeof out);
    TU_CHECK(rc == SC_EIO && strstr(ctx.msg, "not a regular file or a folder of DICOM"),
             "other: rc %d '%s'", rc, ctx.msg);
}

int main(void)
{
    test_slices();
    test_forms();
    test_jail();
    return tu_exit_status();
}
