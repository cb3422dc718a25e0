/* shearcast — slices: a multiplanar reformat of a volume in patient space. */
#ifndef SHEARCAST_SLICE_H
#define SHEARCAST_SLICE_H

#include "error.h"
#include "image.h"
#include "render.h"
#include "volume.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The three anatomical planes (RAS: x to the patient's right, y anterior,
 * z superior).  The normal of axial is z, of coronal y, of sagittal x. */
typedef enum sc_plane {
    SC_PLANE_AXIAL = 0,
    SC_PLANE_CORONAL,
    SC_PLANE_SAGITTAL,
    SC_PLANE_COUNT
} sc_plane;

/* "axial", "coronal", "sagittal". */
const char *sc_plane_name(sc_plane p);
/* SC_EINVAL listing the names. */
int sc_plane_parse(sc_context *ctx, const char *name, sc_plane *out);

typedef struct sc_slice_options {
    sc_plane plane;
    double position;       /* mm along the plane's normal in patient space
                              (axial: z, coronal: y, sagittal: x); NaN: the
                              centre of the volume's bounding box */
    int linear;            /* 0: nearest voxel (default), 1: trilinear */
    int neurological;      /* 0: radiological layout (the patient's right on
                              the screen's left), 1: the patient's right on
                              the right (axial and coronal; sagittal has no
                              left/right and is unchanged) */
} sc_slice_options;

/* The screen layout of a plane: the patient-space (RAS) unit directions of
 * the image's +column (rightwards) and +row (downwards) axes.
 *   axial     column -x (towards the patient's left), row -y (posterior):
 *             anterior up, the patient's right on the screen's left
 *   coronal   column -x, row -z (inferior): superior up, right on the left
 *   sagittal  column -y (posterior), row -z: superior up, anterior on the
 *             left
 * neurological negates the column of axial and coronal. */
void sc_slice_axes(sc_plane plane, int neurological, double col[3], double row[3]);

/* Where a slice's pixels lie (sc_slice_geometry): the image is width ×
 * height pixels; the centre of pixel (column u, row v) is the patient point
 * origin + u·col + v·row (RAS mm; col and row are the plane's screen axes,
 * sc_slice_axes, times pixel_mm).  position is the one used (the centre of
 * range when the options ask NaN); range, the positions accepted. */
typedef struct sc_slice_geometry {
    int width, height;
    double position, range[2];
    double pixel_mm;
    double origin[3], col[3], row[3];
    /* the bounding box of the voxels' edges in patient space (mm) */
    double box_lo[3], box_hi[3];
} sc_slice_geometry;

/* The geometry of the slice sc_slice_image makes for opts (no pixels are
 * sampled).  SC_EINVAL for a position outside range (naming it), SC_ELIMIT
 * for an image over SC_MAX_IMAGE a side, SC_EFORMAT for a transform that
 * is not invertible. */
int sc_slice_geometry_get(sc_context *ctx, const sc_volume *vol,
                          const sc_slice_options *opts, sc_slice_geometry *g);

/* Samples vol on the plane through its patient-space transform
 * (sc_volume_patient: the file's, else diag(spacing)), one pixel per
 * finest voxel spacing (the smallest column norm of the 3×3 part) over the
 * bounding box of the voxels (their edges, half a voxel past the centres),
 * and colours each sample the way the grey modes colour a pixel: t from
 * the pipeline's active classifier (its window), then its transfer
 * function's colour (window: grey t; lut: the colour map; labels: the
 * label's colour).  Pixels whose point lies outside the voxels are black.
 * The pipeline must be committed.  A position outside the bounding box
 * along the normal is SC_EINVAL naming the range.  *out owned by the
 * caller. */
int sc_slice_image(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
             const sc_slice_options *opts, sc_image **out);

/* The voxel under patient point p (RAS mm, the slices' coordinates): the
 * one a nearest slice (sc_slice_image, linear 0) shows at a pixel whose
 * centre is p, with the same tie-break (a point halfway between voxels
 * takes the one towards +x, +y, +z).  Its index into idx and its data value
 * into *value; returns 1, or 0 (idx and *value untouched) when p lies
 * outside the voxels' edges or the transform is not invertible. */
int sc_slice_probe(const sc_volume *vol, const double p[3], int64_t idx[3], double *value);

/* The range of positions (mm) along the plane's normal that sc_slice
 * accepts: the bounding box of the voxels' edges. */
void sc_slice_range(const sc_volume *vol, sc_plane plane, double *lo, double *hi);

#ifdef __cplusplus
}
#endif
#endif
