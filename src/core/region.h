/* The region a frame keeps: the crop box (voxel index ranges) ∩ the clip
 * half-spaces (planes in patient millimetres), the pipeline's `region`
 * parameters (docs/rendering.md, "Crop and clip").
 *
 * The region is convex, so every line meets it in one interval: each
 * engine asks sc_region_line for the interval of its ray or scanline and
 * restricts what it samples to it; samples outside are never taken (they
 * count as empty: no opacity, not in a MIP, MinIP, average or sum).  This
 * file is the one implementation of that interval; every engine, the MPI
 * ones included, calls it. */
#ifndef SC_REGION_H
#define SC_REGION_H

#include <shearcast/shearcast.h>

#define SC_MAX_CLIP 6                  /* clip planes at most */
#define SC_REGION_MAX (6 + SC_MAX_CLIP) /* half-spaces at most */

/* What the parameters say, parsed (the `region` handler's state). */
typedef struct sc_region_spec {
    int has_crop;
    int64_t crop[6];                   /* I0, I1, J0, J1, K0, K1 inclusive */
    int nclip;
    double clip[SC_MAX_CLIP][4];       /* NX, NY, NZ, D: keep n·p <= D */
} sc_region_spec;

/* Half-spaces a·q <= c in some coordinates (index or permuted index),
 * each a of unit length. */
typedef struct sc_region {
    int n;
    double a[SC_REGION_MAX][3], c[SC_REGION_MAX];
} sc_region;

/* Tolerance, in voxel index units, of the region's boundary: a sample
 * within it of a face is kept (sample positions on the face itself, an
 * integer crop bound, are exactly inside). */
#define SC_REGION_EPS 1e-6

/* "I0,I1,J0,J1,K0,K1" (integers, I0 <= I1, each >= 0) or "" (no crop).
 * Messages start with "crop: ". */
int sc_region_parse_crop(sc_context *ctx, const char *text, sc_region_spec *out);
/* "NX,NY,NZ,D" planes separated by ';' (at most SC_MAX_CLIP, n != 0, all
 * finite) or "" (no clip).  Messages start with "clip: ". */
int sc_region_parse_clip(sc_context *ctx, const char *text, sc_region_spec *out);

/* The region of spec in the index space of vol (the volume rendered, or
 * the header of the whole volume under MPI).  opt's lod_scale/lod_offset
 * map vol's indices to those of the volume the crop refers to (a coarse
 * level of detail); clip planes are in patient space (sc_volume_patient:
 * the file's voxel-to-patient transform, else index × spacing).  A crop
 * past the volume's last index is an error naming the axis and the dims.
 * out->n == 0: nothing is cut (no crop and no clip, or a crop of the whole
 * volume and no clip). */
int sc_region_build(sc_context *ctx, const sc_region_spec *spec, const sc_volume *vol,
                    const sc_render_options *opt, sc_region *out);

/* The region in the coordinates of a factorization's permuted axes
 * (q[c] = idx[perm[c]]). */
void sc_region_permute(const sc_region *in, const int perm[3], sc_region *out);

/* The interval [*t0, *t1] of t where q0 + t·dq is inside r (within
 * SC_REGION_EPS of each face), intersected with the given [*t0, *t1];
 * returns 0 when it is empty.  The one implementation every engine uses. */
int sc_region_line(const sc_region *r, const double q0[3], const double dq[3], double *t0,
                   double *t1);

/* Checks text for the region parameter param ("crop" or "clip"); the
 * message starts "region.PARAM: ". */
int sc_region_check(sc_context *ctx, const char *param, const char *text);
/* The pipeline's region parameters (sc_pipeline_region_class) and what an
 * instance of it parsed. */
extern const sc_handler_class sc_region_class;
const sc_region_spec *sc_region_spec_of(const sc_handler *h);

#endif
