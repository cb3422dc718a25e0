/* Helpers the volume readers share. */
#ifndef SC_IO_INTERNAL_H
#define SC_IO_INTERNAL_H

#include <stddef.h>
#include <stdio.h>
#include <stdint.h>
#include <string.h>
#include <shearcast/io.h>

static inline int sc_host_is_big_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 0;
}

/* Reverses the bytes of each of n elements of esize bytes. */
static inline void sc_swap_bytes(void *data, size_t n, size_t esize)
{
    unsigned char *p = data;
    if (esize < 2)
        return;
    for (size_t i = 0; i < n; i++, p += esize)
        for (size_t a = 0, b = esize - 1; a < b; a++, b--) {
            unsigned char t = p[a];
            p[a] = p[b];
            p[b] = t;
        }
}

/* Whether the resolved path real is root or lies below it (both absolute
 * and resolved with realpath): the data folder's jail, for names
 * (src/server/jail.c) and for a NRRD's data file (nrrd.c). */
static inline int sc_path_inside(const char *root, const char *real)
{
    size_t n = strlen(root);
    return strncmp(real, root, n) == 0 && (real[n] == '/' || real[n] == '\0');
}

/* The volume file names the library knows, by extension, in one table
 * (load.c): sc_volume_load's choice of reader and its message, the
 * server's uploads (session.c) and its folder listing (jail.c). */
typedef struct sc_volume_ext {
    const char *ext;       /* with the dot, lower case: ".nii.gz" */
    /* The reader; NULL for raw data, read only with a raw spec. */
    int (*load)(sc_context *ctx, const char *path,
                const sc_load_options *opts, sc_volume **out);
    unsigned flags;        /* SC_EXT_* */
} sc_volume_ext;

#define SC_EXT_RAW 1u       /* raw voxels: needs a raw spec to be read */
#define SC_EXT_DETACHED 2u  /* a header that may name its data file
                               elsewhere (.nhdr): not for uploads */

/* The entry whose extension ends name, compared case-insensitively,
 * among those with none of the flags in skip; NULL when none does. */
const sc_volume_ext *sc_volume_ext_match(const char *name, unsigned skip);

/* The extensions with none of the flags in skip, for messages:
 * ".nii, .nii.gz, .nrrd or .den" into buf (truncated to size).  Returns
 * buf. */
char *sc_volume_ext_list(char *buf, size_t size, unsigned skip);

/* Opens path for reading (load.c): SC_EIO "cannot open" with the reason,
 * or "is a directory".  *out is the caller's to fclose. */
int sc_io_open(sc_context *ctx, const char *path, FILE **out);

/* The end of a reader that read vol's voxels from f: closes f (may be
 * NULL); with rc == SC_OK finishes vol (sc_volume_finish with format) into
 * *out, else (or when that fails) destroys it.  Returns the status. */
int sc_io_end(sc_context *ctx, FILE *f, int rc, sc_volume **vol, const char *path,
              const char *format, sc_volume **out);

/* How many regular files (not links) directly in dir are DICOM
 * (sc_is_dicom), their bytes added into *bytes: the server lists such a
 * folder as one volume. */
int sc_dicom_folder(const char *dir, uint64_t *bytes);

/* Where a NIfTI file's chosen volume lies (sc_nifti_probe). */
typedef struct sc_nifti_layout {
    int64_t offset;        /* byte offset of its first voxel in the file */
    int swapped;           /* the file's byte order is not the host's */
    int gzip;              /* compressed: no reading by offset */
} sc_nifti_layout;

/* Reads and checks a .nii/.nii.gz header exactly as sc_load_nifti does
 * (same checks, same messages, including the size of an uncompressed
 * file; not the memory limit: nothing is allocated) and fills *vol with
 * the header only (dims, type, spacing, scaling, orientation, format;
 * data NULL, range 0) and *lay with where the voxels are. */
int sc_nifti_probe(sc_context *ctx, const char *path,
                   const sc_load_options *opts, sc_volume *vol,
                   sc_nifti_layout *lay);

/* Where an attached raw NRRD file's voxels lie (sc_nrrd_probe). */
typedef struct sc_nrrd_layout {
    int by_offset;         /* 1: attached and raw, read by offset; 0: any
                              other NRRD (detached, gzip, bzip2, ascii,
                              hex), read whole by sc_load_nrrd */
    int64_t offset;        /* by_offset: byte offset of the first voxel */
    int swapped;           /* by_offset: the file's byte order is not the host's */
} sc_nrrd_layout;

/* Reads and checks a .nrrd header exactly as sc_load_nrrd does (same
 * checks, same messages; not the memory limit: nothing is allocated for
 * the voxels) and fills *vol with the header only (dims, type, spacing,
 * orientation, patient transform, format; data NULL, range 0) and *lay
 * with where the voxels are; for an attached raw file also checks that the
 * file holds them all ("... truncated"). */
int sc_nrrd_probe(sc_context *ctx, const char *path, const sc_load_options *opts,
                  sc_volume *vol, sc_nrrd_layout *lay);

#endif
