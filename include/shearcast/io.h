/* shearcast — reading volumes, writing images, built-in demo volumes. */
#ifndef SHEARCAST_IO_H
#define SHEARCAST_IO_H

#include "volume.h"
#include "image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sc_load_options {
    size_t max_bytes;      /* refuse volumes whose voxel data exceeds this;
                              0 means sc_default_max_bytes() */
    /* Raw files: set raw to a spec "NXxNYxNZ:TYPE[:ENDIAN]" (ENDIAN is
       "le" or "be", default le), or leave NULL to detect by extension. */
    const char *raw;
    int64_t raw_offset;    /* bytes to skip at the start of a raw file */
    int volume_index;      /* which volume of a 4-D file (0 = first) */
    /* Files from strangers (the server): where a NRRD header may point.
       data_root: an absolute, resolved directory (realpath); a detached
       data file must resolve, links followed, to a regular file inside
       it, and absolute names, LIST, SKIPLIST and "%d" formats are refused
       with SC_EFORBIDDEN.  NULL: any file the header names.
       attached_only: refuse every header that names a data file
       (SC_EFORBIDDEN), as for uploads. */
    const char *data_root;
    int attached_only;
    /* DICOM: the SeriesInstanceUID to read from a folder that holds
       several series (NULL: the folder's only series, or the series of
       the file named) */
    const char *series;
} sc_load_options;

/* A NRRD header's limits: the longest line (teem formats its messages,
 * which quote a line, into a 1 KiB buffer) and the whole header, in bytes.
 * Longer ones are refused (SC_ELIMIT) before teem sees them. */
#define SC_NRRD_LINE_MAX 448
#define SC_NRRD_HEADER_MAX (1 << 20)

/* Half the physical memory, at least 256 MiB. */
size_t sc_default_max_bytes(void);

/* Reads a volume file.  The format comes from opts->raw (raw) or the
 * extension: .nii .nii.gz (NIfTI-1/-2, niftilib), .nrrd .nhdr (teem),
 * .den (VolPack); a folder, a .dcm file or a file that starts like
 * DICOM (the "DICM" preamble) is a DICOM series (sc_load_dicom).  "demo", "demo:NAME" and "demo:NAME:N" name a built-in
 * phantom (see sc_phantom_create).  Every failure names the file and the
 * field.  *out is owned by the caller (sc_volume_destroy). */
int sc_volume_load(sc_context *ctx, const char *path,
                   const sc_load_options *opts, sc_volume **out);

/* Individual readers (same contract as sc_volume_load). */
int sc_load_nifti(sc_context *ctx, const char *path,
                  const sc_load_options *opts, sc_volume **out);
int sc_load_nrrd(sc_context *ctx, const char *path,
                 const sc_load_options *opts, sc_volume **out);
int sc_load_den(sc_context *ctx, const char *path,
                const sc_load_options *opts, sc_volume **out);
int sc_load_raw(sc_context *ctx, const char *path,
                const sc_load_options *opts, sc_volume **out);
/* A DICOM series (GDCM): path is a folder, or one file of the series
 * (which picks its series; opts->series overrides).  Slices sorted along
 * the normal of ImageOrientationPatient, one size, orientation and
 * spacing; 8/16-bit, signed or unsigned, one sample per pixel; rescale
 * slope/intercept (float32 when it differs between slices); to_patient
 * from ImagePositionPatient/ImageOrientationPatient/PixelSpacing, in RAS.
 * A folder with several series and no opts->series is SC_EINVAL listing
 * each UID, description and file count. */
int sc_load_dicom(sc_context *ctx, const char *path,
                  const sc_load_options *opts, sc_volume **out);
/* Whether path is what sc_load_dicom reads: a folder, a .dcm file, or a
 * file with "DICM" at byte 128. */
int sc_is_dicom(const char *path);

/* Built-in phantoms: "shepp-logan" (3-D Shepp–Logan head, uint8),
 * "marschner-lobb" (the Marschner–Lobb test signal, uint8),
 * n voxels per axis (2..SC_MAX_DIM; 0 = 128). */
int sc_phantom_create(sc_context *ctx, const char *name, int64_t n,
                      size_t max_bytes, sc_volume **out);
/* NULL-terminated list of phantom names. */
const char *const *sc_phantom_names(void);

/* Writes an 8-bit RGB PNG (libpng), value round(255*clamp(x,0,1)) with
 * halves rounded up. */
int sc_png_write(sc_context *ctx, const char *path, const sc_image *img);
/* The same PNG bytes, in memory: *out is malloc'ed (free it). */
int sc_png_encode(sc_context *ctx, const sc_image *img, uint8_t **out,
                  size_t *len);
/* A baseline JPEG (libturbojpeg, 4:2:0 below quality 90, 4:4:4 from 90),
 * quality 1..100, the same 8-bit values as the PNG; *out is malloc'ed. */
int sc_jpeg_encode(sc_context *ctx, const sc_image *img, int quality,
                   uint8_t **out, size_t *len);
/* Decodes a JPEG or PNG held in memory into an image (tests, the client);
 * *out owned by the caller. */
int sc_image_decode(sc_context *ctx, const uint8_t *data, size_t len,
                    sc_image **out);
/* Reads an 8-bit grey/RGB/RGBA PNG into an image (values v/255); used by
 * tests and tools.  *out owned by caller. */
int sc_png_read(sc_context *ctx, const char *path, sc_image **out);

#ifdef __cplusplus
}
#endif
#endif
