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
/* A 16-bit grey PNG of a grey image (R = G = B at every pixel, as the grey
 * modes give; else SC_EINVAL naming the first pixel that is not), value
 * round(65535*clamp(x,0,1)) with halves up. */
int sc_png_write_grey16(sc_context *ctx, const char *path, const sc_image *img);

/* A WebP (libwebp): lossless for quality 0 (the same 8-bit values as the
 * PNG, exactly), else lossy (VP8) at quality 1..100; *out is malloc'ed. */
int sc_webp_encode(sc_context *ctx, const sc_image *img, int quality,
                   uint8_t **out, size_t *len);

/* Image files by extension (`shearcast render -o`, `shearcast client -o`).
 * The one table of extensions: every command that writes an image file
 * decides its format here and writes it with sc_image_write. */
typedef enum sc_image_format {
    SC_IMAGE_PNG,          /* .png */
    SC_IMAGE_JPEG,         /* .jpg .jpeg */
    SC_IMAGE_WEBP          /* .webp: a still, or an animation (sc_anim) */
} sc_image_format;
/* The format path's extension names (case ignored); SC_EINVAL otherwise:
 * "x.tif: unknown image format '.tif' (supported: .png, .jpg, .jpeg,
 * .webp)". */
int sc_image_format_of(sc_context *ctx, const char *path, sc_image_format *out);
/* Its name: "PNG", "JPEG", "WebP". */
const char *sc_image_format_name(sc_image_format f);
typedef struct sc_write_options {
    int bit_depth;         /* 8 (0 means 8) or 16 (PNG of a grey image only) */
    int quality;           /* JPEG quality 1..100, 0: 90; WebP: 0 lossless
                              (the default), 1..100 lossy */
} sc_write_options;
/* Checks opt against format f as sc_image_write will (16 bits only for
 * PNG, a quality only for JPEG and WebP), so that a command can refuse
 * before any work; the message names path. */
int sc_write_options_check(sc_context *ctx, const char *path, sc_image_format f,
                           const sc_write_options *opt);
/* Writes img to path in the format of its extension (sc_image_format_of):
 * PNG as sc_png_write (8-bit) or sc_png_write_grey16, JPEG as
 * sc_jpeg_encode's bytes, WebP as sc_webp_encode's.  opt NULL: the
 * defaults.  A file that could not be written whole is removed. */
int sc_image_write(sc_context *ctx, const char *path, const sc_image *img,
                   const sc_write_options *opt);
/* Writes len encoded bytes (an image, an animation) to path; a file that
 * could not be written whole is removed.  The message names path and
 * what (e.g. "JPEG"). */
int sc_image_write_bytes(sc_context *ctx, const char *path, const char *what,
                         const uint8_t *data, size_t len);

/* Numbered frames: a printf-style pattern with exactly one %d or %0Nd
 * (N 1..9) and no other conversion ("%%" is a literal %), e.g.
 * "frames/%03d.png".  *is_pattern is 1 when path is such a pattern, 0
 * when it holds no '%' at all; anything else is SC_EINVAL with a message
 * naming path ("frames/%s.png: a frame pattern takes one %d or %0Nd, not
 * '%s'"). */
int sc_frame_pattern(sc_context *ctx, const char *path, int *is_pattern);
/* Frame k's file name of a pattern (sc_frame_pattern 1) into buf;
 * SC_ELIMIT when it does not fit. */
int sc_frame_path(sc_context *ctx, const char *pattern, int k, char *buf,
                  size_t size);

/* Animations (animated WebP through libwebpmux's WebPAnimEncoder): frames
 * of one size added in order, frame k shown from round(1000·k/fps) ms,
 * looping forever.  quality as sc_webp_encode (0: lossless, each frame
 * exactly the 8-bit values of its PNG).  The encoded frames are held in
 * memory until sc_anim_encode.  As libwebp's encoder does, a frame equal
 * to the one before is stored once, lasting both, and a single frame
 * makes a still WebP.  *out owned by the caller (sc_anim_destroy). */
typedef struct sc_anim sc_anim;
#define SC_ANIM_MAX_FRAMES 3600
#define SC_ANIM_FPS_MIN 0.1
#define SC_ANIM_FPS_MAX 100
int sc_anim_create(sc_context *ctx, int width, int height, double fps,
                   int quality, sc_anim **out);
int sc_anim_add(sc_context *ctx, sc_anim *a, const sc_image *frame);
/* The frames added so far. */
int sc_anim_frames(const sc_anim *a);
/* The whole file's bytes (*out malloc'ed); the animation takes no more
 * frames after it. */
int sc_anim_encode(sc_context *ctx, sc_anim *a, uint8_t **out, size_t *len);
void sc_anim_destroy(sc_anim **a);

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
