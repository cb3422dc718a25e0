/* shearcast — the camera and the shear-warp factorization (paper eq. 1–2).
 *
 * Conventions (shared/CONTRACT.md): object point of voxel (i,j,k) is
 * p = ((i-(nx-1)/2)·sx, (j-(ny-1)/2)·sy, (k-(nz-1)/2)·sz); eye e = R·p with
 * R = Rz(roll)·Rx(el)·Ry(az); orthographic, viewer at e.z = +inf; final
 * pixel (u,v) is the ray e.x = (u+0.5-W/2)/zoom, e.y = (H/2-v-0.5)/zoom.
 */
#ifndef SHEARCAST_VIEW_H
#define SHEARCAST_VIEW_H

#include <stdint.h>
#include "error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sc_view {
    double az, el, roll;   /* degrees */
    double pan[2];         /* the eye-space point (object units) the image
                              centre looks at: final pixel (u,v) is the ray
                              e.x = (u+0.5-W/2)/zoom + pan[0],
                              e.y = (H/2-v-0.5)/zoom + pan[1].  0,0 (the
                              default) is the contract's camera. */
} sc_view;

/* R = Rz(roll)·Rx(el)·Ry(az), row-major 3x3. */
void sc_view_rotation(const sc_view *view, double R[9]);

/* A turntable's view: start with the object first turned by angle
 * degrees about its z axis (in patient space the superior axis: the
 * patient's right comes to the front for angle > 0), i.e. the rotation
 * R(start)·Rz(angle), as the angles of R = Rz(roll)·Rx(el)·Ry(az):
 * el in [-90, 90], az and roll in [-180, 180] (az 0 where el is ±90),
 * each rounded to 1e-6 degree so that "%.6f" prints exactly the view
 * (sc_view_parse reads it back to the same doubles).  A multiple of 360
 * gives start itself; the pan is start's.  SC_EINVAL for non-finite
 * angles. */
int sc_view_turntable(sc_context *ctx, const sc_view *start, double angle,
                      sc_view *out);

/* The zoom (pixels per object unit) that fits the volume's bounding sphere
 * (the box of voxel centres, slabs counted as thickness 1) into W×H, so the
 * zoom does not change as the view rotates. */
double sc_fit_zoom(const int64_t dim[3], const double spacing[3], int width,
                   int height);

/* The same for voxel axes (sc_factorize_axes): the diameter of the box
 * of voxel centres in object space (orthogonal axes: the root of the sum
 * of the squared extents, extent = index length times column length;
 * sheared axes: the longest of the parallelepiped's four diagonals). */
double sc_fit_zoom_axes(const int64_t dim[3], const double axes[9], int width,
                        int height);

/* axes = diag(spacing): voxel space. */
void sc_axes_diag(const double spacing[3], double axes[9]);

/* Voxel axes (row-major 3×3, column a one index step along axis a):
 * column a's length; whether they are diag(spacing) with positive
 * entries (voxel space, or a patient space stored in RAS order: the
 * arithmetic of voxel space applies bit for bit); and their inverse
 * (0 when degenerate: |det| at most 1e-12 of the product of the column
 * lengths, so the test does not depend on the voxels' scale). */
double sc_axis_length(const double axes[9], int a);
int sc_axes_diagonal(const double axes[9]);
int sc_axes_invert(const double axes[9], double inverse[9]);

/* Lower and upper bounds of the contract's domain along one axis in voxel
 * index units: [0, n-1], or [-0.5, 0.5] for an axis of length 1. */
void sc_axis_bounds(int64_t n, double *lo, double *hi);

/* The factorization of one view for one volume and image.
 *
 * After the permutation the principal axis is z: permuted voxel (x,y,z) is
 * object voxel index idx[perm[c]] = q[c].  Slice z lands in the intermediate
 * image translated by o(z) = shear·z + trans, i.e. intermediate pixel (u,v)
 * (centre at integer u,v) samples slice z at permuted voxel position
 * (u - o_x(z), v - o_y(z)).  Final pixel (px,py) (integer column and row)
 * samples the intermediate image at
 *   u = warp[0] + warp[1]·px + warp[2]·py,  v = warp[3] + warp[4]·px + warp[5]·py.
 */
typedef struct sc_factor {
    int axis;              /* principal axis in object index space: 0=i,1=j,2=k */
    int perm[3];           /* object axis of permuted x, y, z (cyclic) */
    int64_t n[3];          /* permuted dims */
    double lo[3], hi[3];   /* permuted domain bounds (sc_axis_bounds) */
    double R[9];           /* the view rotation */
    double M[9];           /* permuted voxel offset -> eye: R·A·P (A the
                              voxel axes: diag(spacing) in voxel space) */
    double shear[2];       /* s_x, s_y: intermediate offset per slice (|s| <= 1
                              in voxel units of x,y) */
    double trans[2];       /* t: offset of slice 0 */
    int64_t z_first;       /* front slice: n[2]-1 or 0 */
    int z_step;            /* -1 or +1: front to back */
    int inter_w, inter_h;  /* intermediate image size */
    double delta;          /* object length of a ray between adjacent slices */
    double warp[6];        /* final pixel -> intermediate coordinates */
    double inv_warp[6];    /* intermediate coordinates -> final pixel */
    double grad_to_eye[9]; /* permuted index-space gradient -> eye space
                              gradient: R·A⁻ᵀ·P */
    int width, height;     /* final image */
    double zoom;           /* pixels per object unit */
} sc_factor;

/* Factorizes the view.  zoom <= 0 selects sc_fit_zoom.  Errors (SC_EINVAL)
 * for non-finite angles or spacing, bad sizes; never divides by zero. */
int sc_factorize(sc_context *ctx, const int64_t dim[3],
                 const double spacing[3], const sc_view *view, int width,
                 int height, double zoom, sc_factor *out);

/* The same with general voxel axes: axes (row-major 3×3) maps a step of
 * one voxel index to object space, column a for index axis a — patient
 * space is the voxel-to-patient transform's 3×3 part (any invertible
 * matrix: flips, permutations, oblique and sheared acquisitions), voxel
 * space diag(spacing) (what sc_factorize passes, bit for bit the same
 * factorization).  Object space is centred on the voxel box as before. */
int sc_factorize_axes(sc_context *ctx, const int64_t dim[3], const double axes[9],
                      const sc_view *view, int width, int height, double zoom,
                      sc_factor *out);

/* Offset o(z) of slice z in the intermediate image. */
static inline double sc_factor_offset_x(const sc_factor *f, int64_t z)
{
    return f->shear[0] * (double)z + f->trans[0];
}
static inline double sc_factor_offset_y(const sc_factor *f, int64_t z)
{
    return f->shear[1] * (double)z + f->trans[1];
}

/* Parses "AZ,EL,ROLL" (missing parts 0) or a named view in patient space
 * (anterior, posterior, left, right, superior, inferior: the viewer at
 * that side of the patient, looking at it, with superior up — anterior up
 * for superior and inferior; docs/rendering.md has the table).  The pan
 * is left as it is.  SC_EINVAL on bad text. */
int sc_view_parse(sc_context *ctx, const char *text, sc_view *out);
/* The i-th named view's name (0..5), NULL past the last. */
const char *sc_view_name(int i);

#ifdef __cplusplus
}
#endif
#endif
