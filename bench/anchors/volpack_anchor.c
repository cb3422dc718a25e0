/* volpack_anchor — VolPack's classified run-length-encoded shear-warp
 * (Lacroute & Levoy 1994, Debian libvolpack1-dev) on shearcast's volume,
 * view, image size and transfer function, timed, for `shearcast bench`.
 *
 *   volpack_anchor IN [--raw NXxNYxNZ:TYPE[:ENDIAN]] [--resize N]
 *       [--view AZ,EL,ROLL] [--size WxH] [--zoom Z] [--frames F]
 *       [--mode ea|mip] [--max-ray-opacity A] [--octree] [--shade]
 *       [--save-volume FILE.raw] --out IMG.png
 *
 * The volume is loaded with sc_volume_load, resized to N³ with
 * sc_volume_resize when asked, and its spacing is then set to 1,1,1:
 * VolPack knows only cubic voxels, and its opacities are per voxel length.
 * --save-volume writes exactly these voxels as raw uint8 (i fastest), the
 * file shearcast and vtk_anchor.py read for the same picture:
 *   shearcast render FILE.raw --raw NxNxN:uint8 --window 0,255 --mode ea \
 *       --tf ramp:0.156863,0.784314,1 ...
 *
 * Transfer function (VolPack's own classification model, applied to voxels
 * before interpolation — pre-classification): opacity per voxel
 * 0 below 40, 1 above 200, linear between (on 0..255); colour = value/255
 * through a one-material lookup shader (no lighting).  VolPack corrects the
 * opacity for the voxel's apparent thickness along the ray,
 * 1 − (1 − α)^√(1+s_i²+s_j²), which is shearcast's α₁ per unit length.
 *
 * Camera: VolPack's view matrix is viewport·PROJECT·VIEW·MODEL·prematrix,
 * where prematrix maps voxel index q to (q − n/2)/max(n) and viewport maps
 * clip [-1,1]² to image pixels whose centres are integers, row 0 at the
 * bottom, with the image depth increasing towards the viewer.  MODEL is
 * the view rotation R (what vpShadeTable needs to place the viewer and the
 * lights), VIEW the identity, and PROJECT is solved so that the whole
 * product is shearcast's camera (shared/CONTRACT.md): voxel q → p = q − (n−1)/2 →
 * e = R·p, R = Rz(roll)·Rx(el)·Ry(az) → pixel centre column
 * zoom·e.x + W/2 − 0.5, row (from the bottom) zoom·e.y + H/2 − 0.5; the
 * image is flipped to row 0 at the top when written.
 *
 * Shading (--shade): VolPack's shaded default, as its examples
 * (makevolume.c, rendervolume.c) do it: vpVolumeNormals computes encoded
 * normals (13 bits, VP_NORM_MAX) and gradient magnitudes from the voxels
 * into the voxel's normal and gradient fields (timed: normals_ms); the
 * lookup shader's colour field is the normal, its table filled by
 * vpShadeTable before every frame, as rendervolume.c does (timed inside
 * the frame and apart: shade_table_ms).  One material, both sides:
 * ambient 0.3, diffuse 0.7, specular 0.3, shininess 20 (shearcast's phong
 * defaults); one white light, VP_DIRECTION 0,0,1 — towards the viewer, a
 * headlight: it is set while MODEL is the identity, and MODEL carries the
 * view rotation (set_camera), so vpShadeTable sees the light and the
 * viewer along the eye's +z; VP_LIGHT_BOTH_SIDES, the |n·l|, |n·h| of
 * phong.two_sided.  No depth cueing (rendervolume.c has it; shearcast has
 * none).  Where VolPack's model differs from shearcast's phong:
 *   - colour: VolPack's one-material colour is the shade alone,
 *     255·(ka + kd|n·l| + ks|n·h|^20), the same for every density (with one
 *     material VolPack ignores the weight table); shearcast's is
 *     t·(ka + kd|n·l|) + ks|n·h|^20, the grey value t times the light plus
 *     white highlights.  Matching it needs two materials weighted by the
 *     density, which VolPack composites with its generic N-material loop
 *     (VPCompAC1NB) instead of the one-material VPCompAC11B: not its shaded
 *     default, so the pictures differ in brightness, not in what is done
 *     per voxel;
 *   - where: VolPack shades voxels (pre-classified, normals from central
 *     differences at the voxels, quantized to 7924 directions) and
 *     interpolates the shaded colours; shearcast shades the resampled
 *     samples with gradients at the sample;
 *   - clamping: each shade-table entry is clamped to 255 (ka+kd+ks = 1.3
 *     can exceed it); a zero gradient gets the ambient term only (shearcast
 *     lights it as if facing the light).
 *
 * MIP: VolPack 1.1 has no maximum-intensity projection (no option in
 * volpack.h; its compositing is over-operator only): --mode mip exits with
 * status 3 and a one-line message, which the bench reports as "absent".
 *
 * Early ray termination: VP_MAX_RAY_OPACITY (--max-ray-opacity, default
 * 0.99, the contract's lowest allowed threshold; 1 turns it off, since
 * VolPack stops only once the opacity exceeds it).  --octree builds
 * VolPack's min-max octree before classifying (octree_ms).
 *
 * Timing: vpClassifyVolume once (classify_ms: builds the three RLE
 * encodings), then F frames at the same view, each one call of
 * vpRenderClassifiedVolume, preceded with --shade by vpShadeTable (VolPack
 * re-composites and re-warps every call; only the factorization is
 * cached).  One JSON line on stdout.
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <volpack.h>

#include "shearcast/shearcast.h"

#define RAMP_LO 40
#define RAMP_HI 200

static void die(int status, const char *fmt, const char *a)
{
    fprintf(stderr, "volpack_anchor: ");
    fprintf(stderr, fmt, a);
    fprintf(stderr, "\n");
    exit(status);
}

static void vp_check(vpContext *vpc, vpResult r, const char *what)
{
    if (r != VP_OK) {
        fprintf(stderr, "volpack_anchor: %s: VolPack error: %s\n", what,
                vpGetErrorString(vpGetError(vpc)));
        exit(1);
    }
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* c = a·b for 4x4 matrices */
static void mat4_mul(double c[4][4], double a[4][4], double b[4][4])
{
    double t[4][4];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0;
            for (int k = 0; k < 4; k++)
                s += a[i][k] * b[k][j];
            t[i][j] = s;
        }
    memcpy(c, t, sizeof t);
}

static void usage(void)
{
    fprintf(stderr,
            "usage: volpack_anchor IN --out IMG.png [--raw NXxNYxNZ:TYPE[:ENDIAN]]\n"
            "       [--resize N] [--view AZ,EL,ROLL] [--size WxH] [--zoom Z]\n"
            "       [--frames F] [--mode ea|mip] [--max-ray-opacity A] [--octree]\n"
            "       [--shade] [--save-volume FILE.raw]\n");
    exit(2);
}

/* The command line. */
typedef struct options {
    const char *in, *out, *raw, *save, *mode;
    long resize, frames;
    int W, H;
    double zoom, max_ray_opacity;
    int use_octree, shade;
    sc_view view;
} options;

static void parse_args(int argc, char **argv, options *o)
{
    sc_context ctx = {0};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        if (a[0] != '-') {
            if (o->in)
                usage();
            o->in = a;
            continue;
        }
        if (!strcmp(a, "--octree")) {
            o->use_octree = 1;
            continue;
        }
        if (!strcmp(a, "--shade")) {
            o->shade = 1;
            continue;
        }
        if (!v)
            die(2, "option %s needs a value", a);
        i++;
        if (!strcmp(a, "--out") || !strcmp(a, "-o"))
            o->out = v;
        else if (!strcmp(a, "--raw"))
            o->raw = v;
        else if (!strcmp(a, "--save-volume"))
            o->save = v;
        else if (!strcmp(a, "--mode"))
            o->mode = v;
        else if (!strcmp(a, "--resize")) {
            o->resize = strtol(v, NULL, 10);
            if (o->resize < 2 || o->resize > VP_MAX_VOLUME_DIM)
                die(2, "--resize %s: need 2..1024 (VP_MAX_VOLUME_DIM)", v);
        } else if (!strcmp(a, "--frames")) {
            o->frames = strtol(v, NULL, 10);
            if (o->frames < 1 || o->frames > 100000)
                die(2, "--frames %s: need 1..100000", v);
        } else if (!strcmp(a, "--size")) {
            if (sscanf(v, "%dx%d", &o->W, &o->H) != 2 || o->W < 1 || o->H < 1 ||
                o->W > 16384 || o->H > 16384)
                die(2, "--size %s: need WxH, 1..16384", v);
        } else if (!strcmp(a, "--zoom")) {
            o->zoom = strtod(v, NULL);
            if (!(o->zoom > 0))
                die(2, "--zoom %s: need a positive number", v);
        } else if (!strcmp(a, "--max-ray-opacity")) {
            o->max_ray_opacity = strtod(v, NULL);
            if (!(o->max_ray_opacity > 0 && o->max_ray_opacity <= 1))
                die(2, "--max-ray-opacity %s: need 0 < A <= 1", v);
        } else if (!strcmp(a, "--view")) {
            if (sc_view_parse(&ctx, v, &o->view) != SC_OK)
                die(2, "--view: %s", ctx.msg);
        } else
            usage();
    }
    if (!o->in || !o->out)
        usage();
}

/* The volume as VolPack gets it: loaded, resized when asked, spacing
 * 1,1,1, 8-bit (quantized if it is not), saved with --save-volume.  Sets
 * dim and, without --zoom, the zoom that fits the box in the image. */
static unsigned char *load_voxels(options *o, int dim[3])
{
    sc_context ctx = {0};
    sc_load_options lo = {0};
    lo.raw = o->raw;
    sc_volume *vol = NULL;
    if (sc_volume_load(&ctx, o->in, &lo, &vol) != SC_OK)
        die(2, "%s", ctx.msg);
    if (o->resize) {
        int64_t d[3] = {o->resize, o->resize, o->resize};
        sc_volume *r = NULL;
        if (sc_volume_resize(&ctx, vol, d, 0, &r) != SC_OK)
            die(2, "resize: %s", ctx.msg);
        sc_volume_destroy(&vol);
        vol = r;
    }
    for (int a = 0; a < 3; a++) {
        vol->spacing[a] = 1.0;
        if (vol->dim[a] > VP_MAX_VOLUME_DIM)
            die(2, "%s: an axis exceeds VolPack's VP_MAX_VOLUME_DIM (1024)", o->in);
        dim[a] = (int)vol->dim[a];
    }
    size_t nvox = (size_t)dim[0] * (size_t)dim[1] * (size_t)dim[2];
    unsigned char *voxels = malloc(nvox);
    if (!voxels)
        die(1, "%s", "out of memory");
    if (vol->type == SC_U8 && vol->slope == 1.0 && vol->inter == 0.0) {
        memcpy(voxels, vol->data, nvox);
    } else {
        /* Not 8-bit: quantize the data range to 0..255 (shearcast's default
         * window); the saved volume is then what both renderers see. */
        double lo_v = vol->vmin, span = vol->vmax - vol->vmin;
        fprintf(stderr, "volpack_anchor: note: %s is %s; quantizing its "
                "range to 0..255\n", o->in, sc_dtype_name(vol->type));
        size_t n = 0;
        for (int64_t k = 0; k < vol->dim[2]; k++)
            for (int64_t j = 0; j < vol->dim[1]; j++)
                for (int64_t i = 0; i < vol->dim[0]; i++, n++) {
                    double t = span > 0 ? (sc_volume_value(vol, i, j, k) - lo_v) / span : 0;
                    t = t < 0 ? 0 : t > 1 ? 1 : t;
                    voxels[n] = (unsigned char)floor(t * 255.0 + 0.5);
                }
    }
    if (o->save) {
        FILE *f = fopen(o->save, "wb");
        if (!f || fwrite(voxels, 1, nvox, f) != nvox || fclose(f) != 0)
            die(2, "--save-volume %s: cannot write", o->save);
    }
    int64_t d64[3] = {dim[0], dim[1], dim[2]};
    double spacing[3] = {1, 1, 1};
    if (o->zoom <= 0)
        o->zoom = sc_fit_zoom(d64, spacing, o->W, o->H);
    sc_volume_destroy(&vol);
    return voxels;
}

/* A VolPack voxel, the layout of VolPack's examples (volume.h): a 2-byte
 * shading field first — the lookup shader needs a 2-byte index
 * (VPCheckShader) — then the density the classifier reads and the gradient
 * magnitude vpVolumeNormals writes.  Unlit, the shading field is the value
 * 0..255 (the colour index); with --shade it is the encoded normal. */
typedef struct {
    unsigned short shade;
    unsigned char density;
    unsigned char gradient;
} anchor_voxel;

enum { SHADE_FIELD, DENSITY_FIELD, GRADIENT_FIELD, VOXEL_FIELDS };

/* shearcast's phong defaults (src/shade/phong.c). */
#define PHONG_AMBIENT 0.3
#define PHONG_DIFFUSE 0.7
#define PHONG_SPECULAR 0.3
#define PHONG_SHININESS 20.0

/* The shade table: one grey entry per encoded normal, one material. */
static float shade_table[VP_NORM_MAX + 1];

/* VolPack's shaded default (the header): normals into the voxels, the
 * lookup shader on them, the material and the headlight (MODEL is still
 * the identity here, so the direction is the eye's +z). */
static void set_shading(vpContext *vpc, const unsigned char *voxels, size_t nvox,
                        double *normals_ms)
{
    double t = now_ms();
    vp_check(vpc, vpVolumeNormals(vpc, (unsigned char *)voxels, (int)nvox, DENSITY_FIELD,
                                  GRADIENT_FIELD, SHADE_FIELD),
             "vpVolumeNormals");
    *normals_ms = now_ms() - t;
    vp_check(vpc, vpSetLookupShader(vpc, 1, 1, SHADE_FIELD, shade_table, sizeof shade_table,
                                    0, NULL, 0),
             "vpSetLookupShader");
    vp_check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, PHONG_AMBIENT,
                                PHONG_AMBIENT, PHONG_AMBIENT), "vpSetMaterial");
    vp_check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, PHONG_DIFFUSE,
                                PHONG_DIFFUSE, PHONG_DIFFUSE), "vpSetMaterial");
    vp_check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES, PHONG_SPECULAR,
                                PHONG_SPECULAR, PHONG_SPECULAR), "vpSetMaterial");
    vp_check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                                PHONG_SHININESS, 0, 0), "vpSetMaterial");
    vp_check(vpc, vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 1), "vpSetLight");
    vp_check(vpc, vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1, 1, 1), "vpSetLight");
    vp_check(vpc, vpEnable(vpc, VP_LIGHT0, 1), "vpEnable");
    vp_check(vpc, vpEnable(vpc, VP_LIGHT_BOTH_SIDES, 1), "vpEnable");
}

/* The context: the voxels, the opacity ramp, the lookup shader (with
 * --shade the normals, material and light: *normals_ms, else -1), early ray
 * termination, with --octree the min-max octree; then vpClassifyVolume,
 * timed (*classify_ms, *octree_ms: -1 without --octree).  *raw_out: the
 * voxel array VolPack reads, freed by the caller after the context. */
static vpContext *classify(const options *o, const unsigned char *voxels, const int dim[3],
                           anchor_voxel **raw_out, double *classify_ms, double *octree_ms,
                           double *normals_ms)
{
    int nx = dim[0], ny = dim[1], nz = dim[2];
    size_t nvox = (size_t)nx * (size_t)ny * (size_t)nz;
    anchor_voxel *raw_voxels = malloc(nvox * sizeof(anchor_voxel));
    if (!raw_voxels)
        die(1, "%s", "out of memory");
    for (size_t n = 0; n < nvox; n++) {
        raw_voxels[n].shade = voxels[n];
        raw_voxels[n].density = voxels[n];
        raw_voxels[n].gradient = 0;
    }
    int vsize = (int)sizeof(anchor_voxel);
    vpContext *vpc = vpCreateContext();
    vp_check(vpc, vpSetVolumeSize(vpc, nx, ny, nz), "vpSetVolumeSize");
    vp_check(vpc, vpSetVoxelSize(vpc, vsize, VOXEL_FIELDS, 1, 1), "vpSetVoxelSize");
    vp_check(vpc, vpSetVoxelField(vpc, SHADE_FIELD, 2, (int)offsetof(anchor_voxel, shade),
                                  o->shade ? VP_NORM_MAX : 255),
             "vpSetVoxelField");
    vp_check(vpc, vpSetVoxelField(vpc, DENSITY_FIELD, 1, (int)offsetof(anchor_voxel, density),
                                  255),
             "vpSetVoxelField");
    vp_check(vpc, vpSetVoxelField(vpc, GRADIENT_FIELD, 1,
                                  (int)offsetof(anchor_voxel, gradient), VP_GRAD_MAX),
             "vpSetVoxelField");
    vp_check(vpc, vpSetRawVoxels(vpc, raw_voxels, (int)(nvox * sizeof(anchor_voxel)),
                                 vsize, nx * vsize, nx * ny * vsize),
             "vpSetRawVoxels");

    static float opacity[256], colour[256];
    for (int v = 0; v < 256; v++) {
        double a = (double)(v - RAMP_LO) / (double)(RAMP_HI - RAMP_LO);
        opacity[v] = (float)(a < 0 ? 0 : a > 1 ? 1 : a);
        colour[v] = (float)v; /* VolPack colours are on 0..255 */
    }
    vp_check(vpc, vpSetClassifierTable(vpc, 0, DENSITY_FIELD, opacity, sizeof opacity),
             "vpSetClassifierTable");
    /* keep every voxel with a non-zero ramp opacity (value >= 41) */
    vp_check(vpc, vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 1e-3), "VP_MIN_VOXEL_OPACITY");
    *normals_ms = -1;
    if (o->shade)
        set_shading(vpc, voxels, nvox, normals_ms);
    else
        vp_check(vpc, vpSetLookupShader(vpc, 1, 1, SHADE_FIELD, colour, sizeof colour, 0,
                                        NULL, 0), "vpSetLookupShader");
    vp_check(vpc, vpSetd(vpc, VP_MAX_RAY_OPACITY, o->max_ray_opacity),
             "VP_MAX_RAY_OPACITY");

    *octree_ms = -1;
    if (o->use_octree) {
        /* VolPack's min-max octree (built once from the raw voxels, like
         * its example makeoctree.c: threshold 4, base node 4) lets
         * vpClassifyVolume skip transparent regions. */
        double t = now_ms();
        vp_check(vpc, vpMinMaxOctreeThreshold(vpc, 0, 4), "vpMinMaxOctreeThreshold");
        vp_check(vpc, vpCreateMinMaxOctree(vpc, 0, 4), "vpCreateMinMaxOctree");
        *octree_ms = now_ms() - t;
    }
    double t0 = now_ms();
    vp_check(vpc, vpClassifyVolume(vpc), "vpClassifyVolume");
    *classify_ms = now_ms() - t0;
    *raw_out = raw_voxels;
    return vpc;
}

/* Camera: MODEL the view rotation, PROJECT solved so the whole product is
 * shearcast's. */
static void set_camera(vpContext *vpc, const options *o, const int dim[3])
{
    int nx = dim[0], ny = dim[1], nz = dim[2], W = o->W, H = o->H;
    double R[9];
    sc_view_rotation(&o->view, R);
    int maxdim = nx > ny ? nx : ny;
    if (nz > maxdim)
        maxdim = nz;
    double s = 1.0 / maxdim;
    double half[3] = {nx * 0.5, ny * 0.5, nz * 0.5};
    double cen[3] = {(nx - 1) * 0.5, (ny - 1) * 0.5, (nz - 1) * 0.5};
    double radius = 0.5 * sqrt((double)(nx - 1) * (nx - 1) + (double)(ny - 1) * (ny - 1) +
                               (double)(nz - 1) * (nz - 1));
    if (radius <= 0)
        radius = 1;
    /* prematrix inverse: unit-cube coordinate x' -> voxel index x'/s + n/2 */
    double preinv[4][4] = {{1 / s, 0, 0, half[0]},
                           {0, 1 / s, 0, half[1]},
                           {0, 0, 1 / s, half[2]},
                           {0, 0, 0, 1}};
    /* target: voxel index -> image (X, Y up, depth growing towards viewer) */
    double scale_row[3] = {o->zoom, o->zoom, 0.5 / radius};
    double off_row[3] = {W * 0.5 - 0.5, H * 0.5 - 0.5, 0.5};
    double target[4][4] = {{0}};
    for (int r = 0; r < 3; r++) {
        double c = off_row[r];
        for (int k = 0; k < 3; k++) {
            target[r][k] = scale_row[r] * R[3 * r + k];
            c -= scale_row[r] * R[3 * r + k] * cen[k];
        }
        target[r][3] = c;
    }
    target[3][3] = 1;
    /* viewport inverse: image -> clip */
    double vpinv[4][4] = {{2.0 / W, 0, 0, -1},
                          {0, 2.0 / H, 0, -1},
                          {0, 0, -2, 1},
                          {0, 0, 0, 1}};
    /* MODEL: the rotation alone (about the unit cube's origin), so that
     * vpShadeTable, which takes the viewer and the lights back to object
     * space through MODEL only, sees the eye's +z as the viewer; PROJECT
     * undoes it: PROJECT·MODEL·prematrix = viewport⁻¹·target. */
    double model[4][4] = {{0}}, model_inv[4][4] = {{0}};
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) {
            model[r][k] = R[3 * r + k];
            model_inv[k][r] = R[3 * r + k];
        }
    model[3][3] = model_inv[3][3] = 1;
    double proj[4][4];
    mat4_mul(proj, preinv, model_inv);
    mat4_mul(proj, target, proj);
    mat4_mul(proj, vpinv, proj);
    vp_check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
    vp_check(vpc, vpSetMatrix(vpc, model), "vpSetMatrix");
    vp_check(vpc, vpCurrentMatrix(vpc, VP_VIEW), "vpCurrentMatrix");
    vp_check(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
    vp_check(vpc, vpCurrentMatrix(vpc, VP_PROJECT), "vpCurrentMatrix");
    vp_check(vpc, vpSetMatrix(vpc, proj), "vpSetMatrix");
}

/* VOLPACK_ANCHOR_DEBUG: VolPack's screen matrix and intermediate image. */
static void debug_dump(vpContext *vpc, const unsigned char *img, int W, int H)
{
    vpMatrix4 scr;
    int iw = 0, ih = 0, axis = -1, mx = 0;
    vpGetMatrix(vpc, VP_SCREEN, scr);
    vpGeti(vpc, VP_INTERMEDIATE_WIDTH, &iw);
    vpGeti(vpc, VP_INTERMEDIATE_HEIGHT, &ih);
    vpGeti(vpc, VP_VIEW_AXIS, &axis);
    for (size_t n = 0; n < (size_t)W * (size_t)H; n++)
        if (img[n] > mx)
            mx = img[n];
    fprintf(stderr, "screen matrix:\n");
    for (int r = 0; r < 4; r++)
        fprintf(stderr, "  %10.5f %10.5f %10.5f %10.5f\n", scr[r][0], scr[r][1], scr[r][2],
                scr[r][3]);
    fprintf(stderr, "intermediate %dx%d axis %d, image max %d\n", iw, ih, axis, mx);
}

/* The last frame as a PNG, row 0 at the top. */
static void write_picture(const char *out, const unsigned char *img, int W, int H)
{
    sc_context ctx = {0};
    sc_image *pic = NULL;
    if (sc_image_create(&ctx, W, H, &pic) != SC_OK)
        die(1, "%s", ctx.msg);
    for (int y = 0; y < H; y++) {
        const unsigned char *src = img + (size_t)(H - 1 - y) * (size_t)W;
        float *dst = pic->px + (size_t)3 * (size_t)y * (size_t)W;
        for (int x = 0; x < W; x++)
            dst[3 * x] = dst[3 * x + 1] = dst[3 * x + 2] = (float)src[x] / 255.0f;
    }
    if (sc_png_write(&ctx, out, pic) != SC_OK)
        die(2, "%s", ctx.msg);
    sc_image_destroy(&pic);
}

/* A non-negative time as JSON, null when negative (not measured). */
static void json_ms(char *buf, size_t n, double ms)
{
    if (ms >= 0)
        snprintf(buf, n, "%.3f", ms);
    else
        snprintf(buf, n, "null");
}

static double median_sorted(double *v, long n)
{
    qsort(v, (size_t)n, sizeof(double), cmp_double);
    return (n % 2) ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The one JSON line (ms: the frame times, sorted here; table_ms: the
 * vpShadeTable part of each, --shade only). */
static void print_result(const options *o, const int dim[3], double *ms, double *table_ms,
                         double classify_ms, double octree_ms, double normals_ms)
{
    long frames = o->frames;
    double median = median_sorted(ms, frames);
    char octree_buf[32], normals_buf[32], table_buf[32];
    json_ms(octree_buf, sizeof octree_buf, octree_ms);
    json_ms(normals_buf, sizeof normals_buf, normals_ms);
    json_ms(table_buf, sizeof table_buf, o->shade ? median_sorted(table_ms, frames) : -1);
    printf("{\"renderer\":\"volpack\",\"mode\":\"%s\",\"shade\":%s,\"classify_ms\":%.3f,"
           "\"frame_ms\":{\"median\":%.3f,\"min\":%.3f,\"max\":%.3f},"
           "\"frames\":%ld,\"size\":[%d,%d],\"view\":[%g,%g,%g],"
           "\"dims\":[%d,%d,%d],\"zoom\":%.6f,\"max_ray_opacity\":%g,"
           "\"octree_ms\":%s,\"normals_ms\":%s,\"shade_table_ms\":%s}\n",
           o->mode, o->shade ? "true" : "false", classify_ms, median, ms[0], ms[frames - 1],
           frames, o->W, o->H, o->view.az, o->view.el, o->view.roll, dim[0], dim[1], dim[2],
           o->zoom, o->max_ray_opacity, octree_buf, normals_buf, table_buf);
}

int main(int argc, char **argv)
{
    options o = {0};
    int dim[3];
    double classify_ms, octree_ms, normals_ms;
    anchor_voxel *raw_voxels;

    o.mode = "ea";
    o.frames = 10;
    o.W = o.H = 512;
    o.max_ray_opacity = 0.99;
    parse_args(argc, argv, &o);
    if (!strcmp(o.mode, "mip")) {
        fprintf(stderr, "volpack_anchor: --mode mip: VolPack 1.1 has no "
                        "maximum-intensity projection (compositing only)\n");
        return 3;
    }
    if (strcmp(o.mode, "ea"))
        die(2, "--mode %s: need ea (or mip, which VolPack lacks)", o.mode);

    unsigned char *voxels = load_voxels(&o, dim);
    vpContext *vpc = classify(&o, voxels, dim, &raw_voxels, &classify_ms, &octree_ms,
                              &normals_ms);
    set_camera(vpc, &o, dim);

    unsigned char *img = malloc((size_t)o.W * (size_t)o.H);
    double *ms = malloc(sizeof(double) * (size_t)o.frames);
    double *table_ms = malloc(sizeof(double) * (size_t)o.frames);
    if (!img || !ms || !table_ms)
        die(1, "%s", "out of memory");
    vp_check(vpc, vpSetImage(vpc, img, o.W, o.H, o.W, VP_LUMINANCE), "vpSetImage");
    for (long f = 0; f < o.frames; f++) {
        double a = now_ms();
        if (o.shade)
            vp_check(vpc, vpShadeTable(vpc), "vpShadeTable");
        table_ms[f] = now_ms() - a;
        vp_check(vpc, vpRenderClassifiedVolume(vpc), "vpRenderClassifiedVolume");
        ms[f] = now_ms() - a;
    }
    if (getenv("VOLPACK_ANCHOR_DEBUG"))
        debug_dump(vpc, img, o.W, o.H);
    write_picture(o.out, img, o.W, o.H);
    print_result(&o, dim, ms, table_ms, classify_ms, octree_ms, normals_ms);

    free(table_ms);
    free(ms);
    free(img);
    vpDestroyContext(vpc);
    free(raw_voxels);
    free(voxels);
    return 0;
}
