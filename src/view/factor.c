/* src/view: the camera and the shear-warp factorization of a view.
 *
 * The shear-warp factorization of the paper's section 3 (eq. 1–2), in the
 * conventions of shared/CONTRACT.md.
 *
 * With the volume permuted so that the principal axis is z, the top two
 * rows of the (spacing-scaled) view matrix M_p = [[a,b,c],[d,e,f],...] are
 * factored as W·S: the shear S moves slice z by s·z with
 *     a·s_x + b·s_y = c,   d·s_x + e·s_y = f
 *     s_x = (c·e − b·f)/(a·e − b·d),   s_y = (a·f − c·d)/(a·e − b·d)
 * (the paper prints s_x with the opposite sign; solving eq. 1 gives this),
 * and the warp W is the 2×2 block [[a,b],[d,e]] plus a translation.
 */
#include <shearcast/view.h>
#include <shearcast/image.h>

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (3.14159265358979323846 / 180.0)

static void matmul3(const double A[9], const double B[9], double C[9])
{
    double T[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            T[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] +
                           A[3 * r + 2] * B[6 + c];
    memcpy(C, T, sizeof T);
}

void sc_view_rotation(const sc_view *view, double R[9])
{
    double a = view->az * DEG, b = view->el * DEG, c = view->roll * DEG;
    const double Ry[9] = {cos(a), 0, sin(a), 0, 1, 0, -sin(a), 0, cos(a)};
    const double Rx[9] = {1, 0, 0, 0, cos(b), -sin(b), 0, sin(b), cos(b)};
    const double Rz[9] = {cos(c), -sin(c), 0, sin(c), cos(c), 0, 0, 0, 1};
    double T[9];
    matmul3(Rx, Ry, T);
    matmul3(Rz, T, R);
}

/* x rounded to 1e-6, so that "%.6f" prints it and strtod reads it back
 * to the same double (n/10^6 is correctly rounded both ways); -0 is 0. */
static double micro(double x)
{
    return round(x * 1e6) / 1e6 + 0.0;
}

int sc_view_turntable(sc_context *ctx, const sc_view *start, double angle, sc_view *out)
{
    double R[9], T[9], t = angle * DEG;
    if (!isfinite(start->az) || !isfinite(start->el) || !isfinite(start->roll) ||
        !isfinite(angle))
        return sc_error(ctx, SC_EINVAL, "turntable: view %g,%g,%g turned by %g degrees: "
                        "not finite", start->az, start->el, start->roll, angle);
    *out = *start;
    if (fmod(angle, 360.0) == 0.0)
        return SC_OK;   /* the start view itself, bit for bit */
    /* the object turned by t about its z axis (superior) first, then seen
     * from the start view: R·Rz(t) */
    const double Rz[9] = {cos(t), -sin(t), 0, sin(t), cos(t), 0, 0, 0, 1};
    sc_view_rotation(start, R);
    matmul3(R, Rz, T);
    /* T = Rz(c)·Rx(b)·Ry(a) has the bottom row (-cos b·sin a, sin b,
     * cos b·cos a) and the middle column (-sin c·cos b, cos c·cos b, sin b) */
    double cb = hypot(T[6], T[8]);
    if (cb > 1e-12) {
        out->az = atan2(-T[6], T[8]) / DEG;
        out->el = atan2(T[7], cb) / DEG;
        out->roll = atan2(-T[1], T[4]) / DEG;
    } else {
        /* b = ±90°: az and roll turn about the same axis; az 0, so
         * T = Rz(c)·Rx(b), whose first column is (cos c, sin c, 0) */
        out->az = 0;
        out->el = T[7] > 0 ? 90 : -90;
        out->roll = atan2(T[3], T[0]) / DEG;
    }
    out->az = micro(out->az);
    out->el = micro(out->el);
    out->roll = micro(out->roll);
    return SC_OK;
}

void sc_axis_bounds(int64_t n, double *lo, double *hi)
{
    if (n <= 1) {
        *lo = -0.5;
        *hi = 0.5;
    } else {
        *lo = 0.0;
        *hi = (double)(n - 1);
    }
}

void sc_axes_diag(const double spacing[3], double axes[9])
{
    memset(axes, 0, 9 * sizeof *axes);
    for (int a = 0; a < 3; a++)
        axes[4 * a] = spacing[a];
}

/* Only the nonzero terms of A·B: a product with a diagonal factor is then
 * the single product, bit for bit what the voxel-space formulas computed
 * before axes were general. */
static double dot3(const double *row, const double *B, int c)
{
    double s = 0.0;
    int any = 0;
    for (int k = 0; k < 3; k++)
        if (row[k] != 0.0 && B[3 * k + c] != 0.0) {
            s = any ? s + row[k] * B[3 * k + c] : row[k] * B[3 * k + c];
            any = 1;
        }
    return s;
}

double sc_axis_length(const double axes[9], int a)
{
    int nz = 0, last = 0;
    for (int r = 0; r < 3; r++)
        if (axes[3 * r + a] != 0.0) {
            nz++;
            last = r;
        }
    if (nz <= 1)
        return fabs(axes[3 * last + a]);
    return sqrt(axes[a] * axes[a] + axes[3 + a] * axes[3 + a] + axes[6 + a] * axes[6 + a]);
}

int sc_axes_diagonal(const double axes[9])
{
    return axes[1] == 0 && axes[2] == 0 && axes[3] == 0 && axes[5] == 0 && axes[6] == 0 &&
           axes[7] == 0 && axes[0] > 0 && axes[4] > 0 && axes[8] > 0;
}

/* Columns a and b at right angles, up to rounding. */
static int orthogonal(const double axes[9], int a, int b)
{
    double dot = axes[a] * axes[b] + axes[3 + a] * axes[3 + b] + axes[6 + a] * axes[6 + b];
    return fabs(dot) <= 1e-9 * sc_axis_length(axes, a) * sc_axis_length(axes, b);
}

double sc_fit_zoom(const int64_t dim[3], const double spacing[3], int width,
                   int height)
{
    double axes[9];
    sc_axes_diag(spacing, axes);
    return sc_fit_zoom_axes(dim, axes, width, height);
}

double sc_fit_zoom_axes(const int64_t dim[3], const double axes[9], int width, int height)
{
    double ext[3], d2 = 0.0;
    for (int a = 0; a < 3; a++) {
        double lo, hi;
        sc_axis_bounds(dim[a], &lo, &hi);
        ext[a] = hi - lo;
    }
    if (orthogonal(axes, 0, 1) && orthogonal(axes, 0, 2) && orthogonal(axes, 1, 2)) {
        for (int a = 0; a < 3; a++) {
            double e = ext[a] * sc_axis_length(axes, a);
            d2 += e * e;
        }
    } else {
        /* sheared (a gantry tilt): the box is a parallelepiped, and its
         * longest diagonal, the largest of |sum of +-ext_a col_a|, is the
         * diameter of its bounding sphere about the centre */
        for (int sy = -1; sy <= 1; sy += 2)
            for (int sz = -1; sz <= 1; sz += 2) {
                double v[3], n2 = 0.0;
                for (int r = 0; r < 3; r++) {
                    v[r] = ext[0] * axes[3 * r] + sy * ext[1] * axes[3 * r + 1] +
                           sz * ext[2] * axes[3 * r + 2];
                    n2 += v[r] * v[r];
                }
                if (n2 > d2)
                    d2 = n2;
            }
    }
    int side = width < height ? width : height;
    double diam = sqrt(d2);
    return diam > 0.0 ? (double)side / diam : 1.0;
}

int sc_factorize(sc_context *ctx, const int64_t dim[3],
                 const double spacing[3], const sc_view *view, int width,
                 int height, double zoom, sc_factor *f)
{
    double axes[9];
    memset(f, 0, sizeof *f);
    for (int a = 0; a < 3; a++)
        if (!isfinite(spacing[a]) || spacing[a] <= 0.0)
            return sc_error(ctx, SC_EINVAL,
                            "spacing[%d]=%g, expected a finite value > 0",
                            a + 1, spacing[a]);
    sc_axes_diag(spacing, axes);
    return sc_factorize_axes(ctx, dim, axes, view, width, height, zoom, f);
}

int sc_axes_invert(const double A[9], double I[9])
{
    double det = A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) +
                 A[2] * (A[3] * A[7] - A[4] * A[6]);
    /* |det| <= the product of the column lengths (Hadamard): their ratio
     * says how far from degenerate the axes are, whatever their scale */
    double scale = sc_axis_length(A, 0) * sc_axis_length(A, 1) * sc_axis_length(A, 2);
    if (!isfinite(det) || !(scale > 0.0) || !(fabs(det) > 1e-12 * scale))
        return 0;
    I[0] = (A[4] * A[8] - A[5] * A[7]) / det;
    I[1] = (A[2] * A[7] - A[1] * A[8]) / det;
    I[2] = (A[1] * A[5] - A[2] * A[4]) / det;
    I[3] = (A[5] * A[6] - A[3] * A[8]) / det;
    I[4] = (A[0] * A[8] - A[2] * A[6]) / det;
    I[5] = (A[2] * A[3] - A[0] * A[5]) / det;
    I[6] = (A[3] * A[7] - A[4] * A[6]) / det;
    I[7] = (A[1] * A[6] - A[0] * A[7]) / det;
    I[8] = (A[0] * A[4] - A[1] * A[3]) / det;
    return 1;
}

int sc_factorize_axes(sc_context *ctx, const int64_t dim[3], const double axes[9],
                      const sc_view *view, int width, int height, double zoom,
                      sc_factor *f)
{
    double R[9], M[9], c[3], Ai[9];
    const int diag = sc_axes_diagonal(axes);
    int axis = 2;

    memset(f, 0, sizeof *f);
    if (!isfinite(view->az) || !isfinite(view->el) || !isfinite(view->roll))
        return sc_error(ctx, SC_EINVAL,
                        "view %g,%g,%g: angles must be finite numbers",
                        view->az, view->el, view->roll);
    if (width < 1 || height < 1 || width > SC_MAX_IMAGE ||
        height > SC_MAX_IMAGE)
        return sc_error(ctx, SC_EINVAL, "image size %dx%d, expected 1..%d",
                        width, height, SC_MAX_IMAGE);
    for (int a = 0; a < 3; a++) {
        if (dim[a] < 1 || dim[a] > 65535)
            return sc_error(ctx, SC_EINVAL, "dim[%d]=%lld, expected 1..65535",
                            a + 1, (long long)dim[a]);
    }
    for (int i = 0; i < 9; i++)
        if (!isfinite(axes[i]))
            return sc_error(ctx, SC_EINVAL, "voxel axes: element (%d,%d) is %g, "
                            "expected finite", i / 3 + 1, i % 3 + 1, axes[i]);
    if (!diag && !sc_axes_invert(axes, Ai)) {
        return sc_error(ctx, SC_EINVAL, "voxel axes: not invertible (the "
                        "voxel-to-patient transform is degenerate)");
    }
    if (!(zoom > 0.0))
        zoom = sc_fit_zoom_axes(dim, axes, width, height);
    if (!isfinite(zoom))
        return sc_error(ctx, SC_EINVAL, "zoom %g must be finite", zoom);
    if (!isfinite(view->pan[0]) || !isfinite(view->pan[1]) ||
        fabs(view->pan[0]) > 1e9 || fabs(view->pan[1]) > 1e9)
        return sc_error(ctx, SC_EINVAL, "pan %g,%g: expected finite numbers "
                        "within +-1e9", view->pan[0], view->pan[1]);

    /* 1. Transform the axes: voxel index offsets to eye space, M = R·A
     * (A = diag(spacing) in voxel space, the voxel-to-patient 3×3 in
     * patient space). */
    sc_view_rotation(view, R);

    /* 2. Choose the principal axis: the largest component of the viewing
     * direction in voxel index space, d = A⁻¹·Rᵀ·(0,0,1), so that the shear
     * per slice is at most one voxel. */
    {
        double dv[3];
        for (int a = 0; a < 3; a++)
            dv[a] = diag ? R[6 + a] / axes[4 * a]
                         : Ai[3 * a] * R[6] + Ai[3 * a + 1] * R[7] + Ai[3 * a + 2] * R[8];
        double best = fabs(dv[2]);
        /* On an exact tie (45°) k stays principal; either choice is valid. */
        for (int a = 0; a < 2; a++) {
            double d = fabs(dv[a]);
            if (d > best * (1.0 + 1e-12)) {
                best = d;
                axis = a;
            }
        }
    }

    /* 3. Permute cyclically so the principal axis becomes z (keeps the
     * handedness): x = axis+1, y = axis+2, z = axis. */
    f->axis = axis;
    f->perm[0] = (axis + 1) % 3;
    f->perm[1] = (axis + 2) % 3;
    f->perm[2] = axis;
    for (int q = 0; q < 3; q++) {
        int a = f->perm[q];
        f->n[q] = dim[a];
        sc_axis_bounds(dim[a], &f->lo[q], &f->hi[q]);
        c[q] = 0.5 * (double)(dim[a] - 1);
        for (int r = 0; r < 3; r++)
            M[3 * r + q] = dot3(R + 3 * r, axes, a);
    }
    memcpy(f->R, R, sizeof f->R);
    memcpy(f->M, M, sizeof f->M);

    /* 4. Solve the shear (eq. 2).  |det| >= |d_z|·sx·sy·sz > 0 by the choice
     * of the principal axis, so this never divides by zero. */
    {
        double a = M[0], b = M[1], cc = M[2], d = M[3], e = M[4], ff = M[5];
        double det = a * e - b * d;
        if (!(fabs(det) > DBL_MIN) || !isfinite(det))
            return sc_error(ctx, SC_EINTERNAL,
                            "degenerate view %g,%g,%g (det %g)", view->az,
                            view->el, view->roll, det);
        f->shear[0] = (cc * e - b * ff) / det;
        f->shear[1] = (a * ff - cc * d) / det;
    }

    /* 5. Slice order: along a ray the permuted voxel position moves by
     * (−s_x, −s_y, 1) per slice; the slice nearer the viewer (larger eye z)
     * comes first. */
    {
        double dz = -M[6] * f->shear[0] - M[7] * f->shear[1] + M[8];
        f->delta = fabs(dz);
        if (dz > 0.0) {
            f->z_first = f->n[2] - 1;
            f->z_step = -1;
        } else {
            f->z_first = 0;
            f->z_step = 1;
        }
    }

    /* 6. Intermediate image: the union of the sheared slice footprints,
     * offset so that every coordinate is >= 0; pixel centres at integers. */
    {
        double zmax = (double)(f->n[2] - 1);
        int size[2];
        for (int q = 0; q < 2; q++) {
            double s = f->shear[q];
            double smin = s < 0 ? s * zmax : 0.0, smax = s > 0 ? s * zmax : 0.0;
            f->trans[q] = -(f->lo[q] + smin);
            double ext = (f->hi[q] - f->lo[q]) + (smax - smin);
            size[q] = (int)floor(ext + 1e-9) + 2;
        }
        f->inter_w = size[0];
        f->inter_h = size[1];
    }

    /* 7. The warp.  Eye xy of intermediate (u,v):
     *     e = A·(u,v) + w0,  w0 = −A·(t + c_xy) − m·c_z,
     * with A the top-left 2×2 block of M and m its third column (A·s = m);
     * final pixel (px,py) is the ray e = ((px+0.5−W/2)/zoom,
     * (H/2−py−0.5)/zoom). */
    {
        double A0 = M[0], A1 = M[1], A2 = M[3], A3 = M[4];
        double det = A0 * A3 - A1 * A2;
        double I0 = A3 / det, I1 = -A1 / det, I2 = -A2 / det, I3 = A0 / det;
        double tx = f->trans[0] + c[0], ty = f->trans[1] + c[1];
        double w0x = -(A0 * tx + A1 * ty) - M[2] * c[2];
        double w0y = -(A2 * tx + A3 * ty) - M[5] * c[2];
        /* e(px,py) = (ex0 + px/zoom, ey0 − py/zoom) */
        double ex0 = (0.5 - 0.5 * width) / zoom + view->pan[0] - w0x;
        double ey0 = (0.5 * height - 0.5) / zoom + view->pan[1] - w0y;
        f->warp[0] = I0 * ex0 + I1 * ey0;
        f->warp[1] = I0 / zoom;
        f->warp[2] = -I1 / zoom;
        f->warp[3] = I2 * ex0 + I3 * ey0;
        f->warp[4] = I2 / zoom;
        f->warp[5] = -I3 / zoom;
        /* inverse: px = zoom·(ex − ex0), py = −zoom·(ey − ey0), with
         * (ex,ey) = A·(u,v) + w0 shifted by −w0 already folded into ex0. */
        f->inv_warp[0] = -zoom * ex0;
        f->inv_warp[1] = zoom * A0;
        f->inv_warp[2] = zoom * A1;
        f->inv_warp[3] = zoom * ey0;
        f->inv_warp[4] = -zoom * A2;
        f->inv_warp[5] = -zoom * A3;
    }

    /* Gradients in permuted index space -> eye space: R·A⁻ᵀ·P
     * (R·diag(1/s)·P in voxel space). */
    for (int r = 0; r < 3; r++)
        for (int q = 0; q < 3; q++) {
            int a = f->perm[q];
            f->grad_to_eye[3 * r + q] =
                diag ? R[3 * r + a] / axes[4 * a]
                     : R[3 * r] * Ai[3 * a] + R[3 * r + 1] * Ai[3 * a + 1] +
                           R[3 * r + 2] * Ai[3 * a + 2];
        }
    f->width = width;
    f->height = height;
    f->zoom = zoom;
    for (int i = 0; i < 6; i++)
        if (!isfinite(f->warp[i]) || !isfinite(f->inv_warp[i]))
            return sc_error(ctx, SC_EINVAL,
                            "zoom %g gives a non-finite warp", zoom);
    return SC_OK;
}

/* The named views (docs/rendering.md): the viewer at that side of the
 * patient looking at it, up superior (anterior for superior/inferior);
 * R = Rz(roll)·Rx(el)·Ry(az) of these angles has the rows (screen right,
 * screen up, towards the viewer) in RAS. */
static const struct {
    const char *name;
    double az, el, roll;
} named_views[] = {
    {"anterior", 180, 90, 0},    /* rows (-1,0,0) (0,0,1) (0,1,0) */
    {"posterior", 0, -90, 0},    /* rows (1,0,0) (0,0,1) (0,-1,0) */
    {"left", 90, 0, 90},         /* rows (0,-1,0) (0,0,1) (-1,0,0) */
    {"right", -90, 0, -90},      /* rows (0,1,0) (0,0,1) (1,0,0) */
    {"superior", 0, 0, 0},       /* rows (1,0,0) (0,1,0) (0,0,1) */
    {"inferior", 180, 0, 0},     /* rows (-1,0,0) (0,1,0) (0,0,-1) */
};

const char *sc_view_name(int i)
{
    return i >= 0 && i < (int)(sizeof named_views / sizeof named_views[0])
               ? named_views[i].name : NULL;
}

int sc_view_parse(sc_context *ctx, const char *text, sc_view *out)
{
    double v[3] = {0, 0, 0};
    const char *s = text;
    int n = 0;
    if (!text || !*text)
        return sc_error(ctx, SC_EINVAL, "--view: empty, expected AZ,EL,ROLL");
    for (size_t i = 0; i < sizeof named_views / sizeof named_views[0]; i++)
        if (!strcmp(text, named_views[i].name)) {
            out->az = named_views[i].az;
            out->el = named_views[i].el;
            out->roll = named_views[i].roll;
            return SC_OK;
        }
    if ((*text >= 'a' && *text <= 'z') || (*text >= 'A' && *text <= 'Z'))
        return sc_error(ctx, SC_EINVAL, "--view '%s': not a named view (anterior, "
                        "posterior, left, right, superior, inferior) nor AZ,EL,ROLL",
                        text);
    while (1) {
        char *end;
        if (n == 3)
            return sc_error(ctx, SC_EINVAL,
                            "--view '%s': more than 3 angles, expected "
                            "AZ,EL,ROLL", text);
        v[n] = strtod(s, &end);
        if (end == s || !isfinite(v[n]))
            return sc_error(ctx, SC_EINVAL,
                            "--view '%s': expected AZ,EL,ROLL in degrees "
                            "(finite numbers)", text);
        n++;
        s = end;
        while (*s == ' ') s++;
        if (*s == '\0')
            break;
        if (*s != ',')
            return sc_error(ctx, SC_EINVAL,
                            "--view '%s': expected AZ,EL,ROLL in degrees",
                            text);
        s++;
    }
    out->az = v[0];
    out->el = v[1];
    out->roll = v[2];
    return SC_OK;
}
