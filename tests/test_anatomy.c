/* Patient space (issue 13): one anatomy stored several ways renders the
 * same picture.
 *
 * The anatomy is a 21×25×17 RAS grid (spacing 1, 1.2, 1.5 mm): a dim
 * ellipsoid "head" and a bright marker cube in its right-anterior-superior
 * corner.  It is stored as RAS, LPS, with its axes permuted, permuted and
 * flipped, and obliquely (the RAS grid turned 30° about the superior axis
 * in its transform, the voxels the same), each with the voxel-to-patient
 * transform that says so.  For every named view, an angle view and every
 * single-process engine (threads, grid, serial, raycast):
 *
 * - every storage gives the RAS storage's picture within 35 dB PSNR (the
 *   sample positions differ by flips, so not bit for bit; measured 38 dB
 *   at worst, a mirror scores 15), and the oblique storage seen from
 *   the view turned with it (the superior view rolled −30°) too;
 * - lit (ea + phong, the lit kernel in threads, the handlers in serial):
 *   every storage within 35 dB of the RAS picture at the angle view (the
 *   gradients turn with the transform);
 * - the marker lands where a radiologist expects it: anterior view — the
 *   patient's right on the screen's left, superior up; posterior — right on
 *   the right; left — anterior on the left; right — anterior on the right;
 *   superior — right on the right, anterior up; inferior — right on the
 *   left, anterior up;
 * - --space voxel (SC_SPACE_VOXEL) on the LPS storage is the mirrored
 *   picture, far from the RAS one (the transform is really applied). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"

enum { NI = 21, NJ = 25, NK = 17, W = 96, H = 96 };
static const double SP[3] = {1.0, 1.2, 1.5};

/* The anatomy at RAS grid index (i, j, k). */
static uint8_t anatomy(int64_t i, int64_t j, int64_t k)
{
    double x = (i - 10.0) / 9.5, y = (j - 12.0) / 11.5, z = (k - 8.0) / 7.5;
    if (i >= 15 && i <= 18 && j >= 18 && j <= 22 && k >= 12 && k <= 15)
        return 250;
    return x * x + y * y + z * z <= 1.0 ? 60 : 0;
}

/* A storage: stored index u (x fastest) holds RAS grid index
 * g = P·u + off (P a signed permutation), the transform diag(SP)·P. */
typedef struct storage {
    const char *name;
    int perm[3];    /* RAS axis r is stored axis perm[r] */
    int flip[3];    /* RAS axis r runs against its stored axis */
} storage;

static const storage storages[] = {
    {"RAS", {0, 1, 2}, {0, 0, 0}},
    {"LPS", {0, 1, 2}, {1, 1, 0}},
    {"permuted (j, k, i)", {2, 0, 1}, {0, 0, 0}},
    {"permuted and flipped", {1, 2, 0}, {1, 0, 1}},
};

static sc_volume *store(const storage *s, double turn_deg)
{
    sc_context ctx = {0};
    const int64_t n[3] = {NI, NJ, NK};
    int64_t d[3];
    sc_volume *v = NULL;
    for (int r = 0; r < 3; r++)
        d[s->perm[r]] = n[r];
    TU_OK(&ctx, sc_volume_create(&ctx, d, SC_U8, 0, &v));
    if (!v)
        return NULL;
    uint8_t *data = v->data;
    for (int64_t c = 0; c < d[2]; c++)
        for (int64_t b = 0; b < d[1]; b++)
            for (int64_t a = 0; a < d[0]; a++) {
                const int64_t u[3] = {a, b, c};
                int64_t g[3];
                for (int r = 0; r < 3; r++)
                    g[r] = s->flip[r] ? n[r] - 1 - u[s->perm[r]] : u[s->perm[r]];
                data[a + d[0] * (b + d[1] * c)] = anatomy(g[0], g[1], g[2]);
            }
    /* p = T·diag(SP)·g + o, g from u: column perm[r] of the 3×3 is
     * ±SP[r]·T's column r; T a turn about the superior axis */
    const double t = turn_deg * 3.14159265358979323846 / 180.0;
    const double T[9] = {cos(t), -sin(t), 0, sin(t), cos(t), 0, 0, 0, 1};
    memset(v->to_patient, 0, sizeof v->to_patient);
    for (int row = 0; row < 3; row++) {
        double o = 0.0;
        for (int r = 0; r < 3; r++) {
            double step = (s->flip[r] ? -1.0 : 1.0) * SP[r] * T[3 * row + r];
            v->to_patient[4 * row + s->perm[r]] = step;
            o += T[3 * row + r] * SP[r] * (s->flip[r] ? (double)(n[r] - 1) : 0.0);
        }
        v->to_patient[4 * row + 3] = o - 40.0 * (row + 1);   /* any origin */
    }
    for (int a = 0; a < 3; a++)
        v->spacing[a] = SP[0];   /* what a file's pixdim might say; unused */
    for (int r = 0; r < 3; r++)
        v->spacing[s->perm[r]] = SP[r];
    v->has_patient = 1;
    sc_volume_update_range(v);
    TU_OK(&ctx, sc_volume_validate(&ctx, v));
    return v;
}

static sc_image *render_lit(const sc_volume *v, sc_engine e, sc_view view, int lit,
                           sc_space space)
{
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    sc_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.engine = e;
    ro.width = W;
    ro.height = H;
    ro.view = view;
    ro.threads = 2;
    ro.space = space;
    ro.ray_step = 0.25;
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_INTEGRATE, lit ? "ea" : "mip"));
    if (lit) {
        TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_CLASSIFY, "ramp"));
        TU_OK(&ctx, sc_pipeline_select(&ctx, p, SC_SHADE, "phong"));
    }
    TU_OK(&ctx, sc_render(&ctx, v, p, &ro, &img, NULL));
    sc_pipeline_destroy(&p);
    return img;
}

static sc_image *render(const sc_volume *v, sc_engine e, sc_view view, sc_space space)
{
    return render_lit(v, e, view, 0, space);
}

/* The centroid of the marker's pixels (brighter than the head's 60/250),
 * in units of the image size with (0, 0) the centre, +x right, +y up. */
static int marker_at(const sc_image *img, double *x, double *y)
{
    double sx = 0, sy = 0;
    int64_t n = 0;
    for (int v = 0; v < img->height; v++)
        for (int u = 0; u < img->width; u++)
            if (img->px[3 * ((size_t)v * img->width + u)] > 0.6f) {
                sx += u + 0.5;
                sy += v + 0.5;
                n++;
            }
    if (!n)
        return 0;
    *x = sx / n / img->width - 0.5;
    *y = 0.5 - sy / n / img->height;
    return 1;
}

/* Where the marker (patient right, anterior, superior) must be on the
 * screen in each named view: +1 right/up, −1 left/down. */
static const struct {
    const char *view;
    int x, y;
} expect[] = {
    {"anterior", -1, +1}, {"posterior", +1, +1}, {"left", -1, +1},
    {"right", +1, +1},    {"superior", +1, +1},  {"inferior", -1, +1},
};

/* A transform's scale and shape (review findings): a volume of 0.1 µm
 * voxels with an orientation is as valid as without one; two dependent
 * columns are refused with a message; a sheared box (gantry tilt 45°)
 * fits the image at the default zoom from every side. */
static void check_transform_shapes(void)
{
    sc_context ctx = {0};
    sc_volume *v = NULL;
    const int64_t d[3] = {16, 16, 16};
    TU_OK(&ctx, sc_volume_create(&ctx, d, SC_U8, 0, &v));
    if (!v)
        return;
    memset(v->data, 200, 16 * 16 * 16);
    sc_volume_update_range(v);
    memset(v->to_patient, 0, sizeof v->to_patient);
    v->to_patient[0] = v->to_patient[5] = v->to_patient[10] = 1e-4;
    v->has_patient = 1;
    TU_OK(&ctx, sc_volume_validate(&ctx, v));
    v->to_patient[1] = v->to_patient[0];   /* column 2 = column 1 */
    v->to_patient[5] = 0.0;
    TU_CHECK(sc_volume_validate(&ctx, v) == SC_EFORMAT &&
             strstr(ctx.msg, "not invertible"), "dependent columns: '%s'", ctx.msg);
    memset(v->to_patient, 0, sizeof v->to_patient);
    v->to_patient[0] = v->to_patient[5] = v->to_patient[10] = 1.0;
    v->to_patient[6] = 1.0;   /* k steps up and anteriorly: a 45° tilt */
    TU_OK(&ctx, sc_volume_validate(&ctx, v));
    int touched = 0;
    for (int az = 0; az < 360; az += 30)
        for (int el = -60; el <= 60; el += 60) {
            const sc_view view = {az, el, 0, {0, 0}};
            sc_image *img = render(v, SC_ENGINE_THREADS, view, SC_SPACE_PATIENT);
            for (int i = 0; img && i < W; i++)
                touched += img->px[3 * i] > 0.0f ||
                           img->px[3 * ((size_t)(H - 1) * W + i)] > 0.0f ||
                           img->px[3 * ((size_t)i * W)] > 0.0f ||
                           img->px[3 * ((size_t)i * W + W - 1)] > 0.0f;
            sc_image_destroy(&img);
        }
    TU_CHECK(touched == 0, "sheared box: %d border pixels lit at the default zoom "
             "(the fit must hold the whole box)", touched);
    sc_volume_destroy(&v);
}

int main(void)
{
    sc_context ctx = {0};
    const sc_engine engines[] = {SC_ENGINE_THREADS, SC_ENGINE_GRID, SC_ENGINE_SERIAL,
                                 SC_ENGINE_RAYCAST};
    const int nstore = (int)(sizeof storages / sizeof storages[0]);
    sc_volume *vols[8] = {0}, *oblique = store(&storages[1], 30.0);
    double worst = INFINITY;
    for (int s = 0; s < nstore; s++)
        vols[s] = store(&storages[s], 0.0);
    for (int ve = 0; ve < 7; ve++) {
        sc_view view = {0};
        const char *vname = ve < 6 ? sc_view_name(ve) : "30,20,10";
        TU_OK(&ctx, sc_view_parse(&ctx, vname, &view));
        for (size_t e = 0; e < sizeof engines / sizeof engines[0]; e++) {
            const char *ename = sc_engine_name(engines[e]);
            sc_image *ref = render(vols[0], engines[e], view, SC_SPACE_PATIENT);
            if (!ref)
                continue;
            if (ve < 6) {
                double x = 0, y = 0;
                TU_CHECK(strcmp(expect[ve].view, vname) == 0, "named view %d is %s", ve, vname);
                TU_CHECK(marker_at(ref, &x, &y), "%s %s: no marker in the picture", ename, vname);
                TU_CHECK(x * expect[ve].x > 0.05 && y * expect[ve].y > 0.05,
                         "%s view %s: the right-anterior-superior marker at (%+.2f, %+.2f) "
                         "of the image, expected %s and %s", ename, vname, x, y,
                         expect[ve].x > 0 ? "right" : "left", expect[ve].y > 0 ? "up" : "down");
            }
            for (int s = 1; s <= nstore; s++) {
                sc_view turned = view;
                const sc_volume *v = s < nstore ? vols[s] : oblique;
                if (s == nstore) {
                    /* the oblique storage turned back: the view turns with it
                     * (30° about superior in patient space is, for view
                     * rotation R, R·Tᵀ: only for superior-up views an
                     * azimuth; checked at the superior view alone) */
                    if (strcmp(vname, "superior"))
                        continue;
                    turned.roll = -30.0;
                }
                sc_image *img = render(v, engines[e], turned, SC_SPACE_PATIENT);
                if (!img)
                    continue;
                tu_diff d = tu_image_diff(img, ref, 16, NULL);
                const char *sname = s < nstore ? storages[s].name : "oblique (30°)";
                TU_CHECK(d.psnr >= 35.0, "%s %s: %s storage %.1f dB from the RAS picture "
                         "(max %d levels), want >= 35", ename, vname, sname, d.psnr,
                         d.max_diff);
                worst = d.psnr < worst ? d.psnr : worst;
                sc_image_destroy(&img);
            }
            /* voxel space ignores the transform: LPS comes out mirrored */
            if (ve == 4) {
                sc_image *img = render(vols[1], engines[e], view, SC_SPACE_VOXEL);
                tu_diff d = img ? tu_image_diff(img, ref, 16, NULL) : (tu_diff){0};
                TU_CHECK(img && d.psnr < 25.0, "%s: LPS in voxel space is %.1f dB from the "
                         "RAS picture: the mirror should be far", ename, d.psnr);
                sc_image_destroy(&img);
            }
            sc_image_destroy(&ref);
        }
    }
    /* lit: the gradients in patient space */
    for (int e = 0; e < 2; e++) {
        const sc_engine eng = e ? SC_ENGINE_SERIAL : SC_ENGINE_THREADS;
        const sc_view view = {30, 20, 10, {0, 0}};
        sc_image *ref = render_lit(vols[0], eng, view, 1, SC_SPACE_PATIENT);
        for (int s = 1; s < nstore && ref; s++) {
            sc_image *img = render_lit(vols[s], eng, view, 1, SC_SPACE_PATIENT);
            tu_diff d = img ? tu_image_diff(img, ref, 16, NULL) : (tu_diff){0};
            TU_CHECK(img && d.psnr >= 35.0, "lit %s: %s storage %.1f dB from the RAS "
                     "picture, want >= 35", sc_engine_name(eng), storages[s].name, d.psnr);
            printf("anatomy: lit %s, %s storage %.1f dB from RAS\n", sc_engine_name(eng),
                   storages[s].name, d.psnr);
            sc_image_destroy(&img);
        }
        sc_image_destroy(&ref);
    }
    check_transform_shapes();
    printf("anatomy: %d storages x 7 views x 4 engines, worst %.1f dB from the RAS "
           "picture\n", nstore + 1, worst);
    for (int s = 0; s < nstore; s++)
        sc_volume_destroy(&vols[s]);
    sc_volume_destroy(&oblique);
    return tu_exit_status();
}
