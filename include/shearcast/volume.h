/* shearcast — volumes in memory.
 *
 * Voxels are kept in their native type (8- and 16-bit data stay 8- and
 * 16-bit), in native byte order, i fastest then j then k (NIfTI / raw order).
 * The data value of a voxel is stored * slope + inter (the contract's NIfTI
 * scl_slope/scl_inter rule, resolved at load: slope 1 and inter 0 when the
 * file has no scaling).
 */
#ifndef SHEARCAST_VOLUME_H
#define SHEARCAST_VOLUME_H

#include <stdint.h>
#include <stddef.h>
#include "error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sc_dtype {
    SC_U8 = 0,
    SC_I8,
    SC_U16,
    SC_I16,
    SC_I32,
    SC_F32,
    SC_F64,
    SC_DTYPE_COUNT
} sc_dtype;

/* Largest size of one axis the library accepts (all index arithmetic is
 * int64_t, but spans and images use int). */
#define SC_MAX_DIM 65535

typedef struct sc_volume {
    int64_t dim[3];        /* nx, ny, nz, each 1..SC_MAX_DIM */
    sc_dtype type;
    double spacing[3];     /* sx, sy, sz: finite, > 0 */
    double slope, inter;   /* data value = stored * slope + inter */
    double vmin, vmax;     /* range of the data values (finite voxels) */
    void *data;            /* owned: dim[0]*dim[1]*dim[2] elements of type */
    char orientation[4];   /* e.g. "RAS" from sform/qform; "" when unknown */
    /* Patient space (RAS millimetres: +x towards the patient's right, +y
     * anterior, +z superior, as NIfTI and 3D Slicer): the voxel at index
     * (i, j, k) has its centre at
     *   p_r = to_patient[4r]·i + to_patient[4r+1]·j + to_patient[4r+2]·k
     *         + to_patient[4r+3]      (r = 0, 1, 2: a row-major 3×4)
     * from the file (NIfTI sform when sform_code > 0, else qform when
     * qform_code > 0; NRRD space directions and origin; DICOM position and
     * orientation), finite and with an invertible 3×3 part.  has_patient
     * 0: the file has none and to_patient is not read (the renderer works
     * in voxel space; sc_volume_patient gives diag(spacing) then). */
    double to_patient[12];
    int has_patient;
    char patient_from[8];  /* where to_patient came from: "sform", "qform"
                              (NIfTI), "space" (NRRD), "dicom"; "" none */
    double form_gap;       /* NIfTI with both sform_code and qform_code > 0:
                              the largest |sform − qform| over the 3×4
                              elements (mm; the sform is used); else 0 */
    char format[16];       /* "nifti1", "nifti2", "nrrd", "den", "raw", "demo" */
    uint64_t serial;       /* unique per volume made in this process
                              (sc_volume_create, the MPI loaders; 0 for a
                              struct filled by hand): engines key their
                              caches by it, never only by an address that a
                              later volume may get again */
    struct sc_volume_source *source;
                           /* owned, NULL for a volume in memory: where the
                              MPI loaders (sc_mpi_volume_load) left the data
                              of the volume of a rank — the file each rank
                              reads its part of by offset, or the file rank
                              0 read whole; freed by sc_volume_destroy */
} sc_volume;

/* form_gap above this (mm) is a disagreement worth telling (the qform's
 * quaternion is single precision: a qform made from the sform differs by
 * ~1e-5 mm at most in head-sized volumes). */
#define SC_FORM_TOLERANCE 1e-3

/* Size in bytes of one element of type t; 0 for an invalid type. */
size_t sc_dtype_size(sc_dtype t);
/* "uint8", "int8", "uint16", "int16", "int32", "float32", "float64". */
const char *sc_dtype_name(sc_dtype t);
/* Parses a name above (also "u8", "i16", "f32", "float", "double", ...).
 * Returns SC_OK or SC_EINVAL with a message listing the names. */
int sc_dtype_parse(sc_context *ctx, const char *name, sc_dtype *out);

/* Creates a volume with zeroed data of the given size and type, spacing 1,
 * slope 1, inter 0.  Checks dims (1..SC_MAX_DIM), overflow of the byte
 * count and max_bytes (0: no limit).  *out is owned by the caller. */
int sc_volume_create(sc_context *ctx, const int64_t dim[3], sc_dtype type,
                     size_t max_bytes, sc_volume **out);
/* Frees the volume and its data; sets *vol to NULL.  NULL is fine. */
void sc_volume_destroy(sc_volume **vol);

/* Number of voxels and bytes of data. */
int64_t sc_volume_voxels(const sc_volume *vol);
size_t sc_volume_bytes(const sc_volume *vol);

/* Data value (scaled) of voxel (i,j,k); no bounds check. */
double sc_volume_value(const sc_volume *vol, int64_t i, int64_t j, int64_t k);

/* The space a volume is rendered in: patient (the file's voxel-to-patient
 * transform when it has one, else voxel space) or voxel (diag(spacing),
 * shared/CONTRACT.md's index space). */
typedef enum sc_space { SC_SPACE_PATIENT = 0, SC_SPACE_VOXEL } sc_space;

/* The voxel axes of vol in space (row-major 3×3, column a the object-space
 * step of index axis a): the 3×3 part of to_patient when space is patient
 * and vol has_patient, else diag(spacing).  Returns 1 for patient axes. */
int sc_volume_axes(const sc_volume *vol, sc_space space, double axes[9]);

/* The voxel-to-patient matrix of vol (row-major 3×4, as to_patient):
 * the file's when has_patient, else diag(spacing) with origin 0.
 * Returns has_patient. */
int sc_volume_patient(const sc_volume *vol, double m[12]);

/* Recomputes vmin/vmax over the finite data values. */
void sc_volume_update_range(sc_volume *vol);

/* Checks the invariants above (dims, spacing, slope, type, data, a finite
 * range: a scaling that overflows the doubles is refused); returns
 * SC_EFORMAT naming the field.  Loaders call it before returning. */
int sc_volume_validate(sc_context *ctx, const sc_volume *vol);

/* The last step of every reader: sets vol->format (when format is
 * non-NULL), computes the value range and validates, prefixing any error
 * with source (the file name).  Returns the status. */
int sc_volume_finish(sc_context *ctx, sc_volume *vol, const char *source,
                     const char *format);

/* Resamples vol to dim (trilinear in index space, same type, values
 * rounded for integer types) keeping the physical extent of the box of
 * voxel centres: spacing' = spacing·(n−1)/(n'−1).  Used to make the
 * benchmark's 256³ brain.  *out owned by the caller. */
int sc_volume_resize(sc_context *ctx, const sc_volume *vol,
                     const int64_t dim[3], size_t max_bytes, sc_volume **out);

/* vol at half the resolution, for a level of detail: the mean of each
 * block of 2×2×2 voxels (a box filter; at odd dims the last block holds
 * the voxels that exist, an axis of 1 voxel stays 1), so dims are
 * ceil(n/2) and the spacing doubles on every axis of more than one voxel.
 * Integer types round the mean half up; floats average their finite
 * values.  Type, slope, inter, orientation and format are vol's, and so is
 * the value range vmin..vmax (the means lie inside it): windows and
 * transfer functions derived from the data are the same as vol's.  Voxel
 * I of an axis of n stands for vol's voxels 2I and 2I+1, so the coarse box
 * of voxel centres is centred (2·ceil(n/2) − n)/2 of vol's voxels further
 * along that axis than vol's (half a voxel at odd n; see the server's
 * level of detail for the correction).  *out owned by the caller. */
int sc_volume_downsample(sc_context *ctx, const sc_volume *vol, size_t max_bytes,
                         sc_volume **out);

/* The JSON object of `shearcast info --json` for a volume read from name:
 * file, format, dims, type, spacing, range, scaling, bytes, mib,
 * orientation.  *out is malloc'ed (free it). */
int sc_volume_info_json(sc_context *ctx, const sc_volume *vol,
                        const char *name, char **out);

/* Histogram of the finite data values over [vmin, vmax] in bins equal
 * bins: bin b holds floor((v - vmin) / (vmax - vmin) * bins) = b, vmax in
 * the last bin, everything in bin 0 for a constant volume.  counts has
 * room for bins entries (1..SC_HISTOGRAM_MAX_BINS). */
#define SC_HISTOGRAM_MAX_BINS 4096
int sc_volume_histogram(sc_context *ctx, const sc_volume *vol, int bins,
                        uint64_t *counts);

#ifdef __cplusplus
}
#endif
#endif
