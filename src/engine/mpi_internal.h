/* What the two MPI engines share (mpi.c, mpi_bricks.c). */
#ifndef SC_MPI_INTERNAL_H
#define SC_MPI_INTERNAL_H

#include "core/internal.h"
#include "io/io_internal.h"
#include "engine/pool.h"

/* A volume's header, sent to every rank while the data stays where it is. */
typedef struct sc_mpi_header {
    int64_t dim[3];
    int type;
    double spacing[3], slope, inter, vmin, vmax;
    char orientation[4], format[16];
} sc_mpi_header;

void sc_mpi_header_of(const sc_volume *v, sc_mpi_header *h);
void sc_mpi_header_to(const sc_mpi_header *h, sc_volume *v);
/* "NXxNYxNZ:TYPE[:ENDIAN]"; 0 when it does not parse (sc_load_raw then
 * reports the problem in its own words). */
int sc_mpi_parse_raw(const char *spec, int64_t dim[3], sc_dtype *type, int *big);
/* Collective: the data-value range (stored × slope + inter over the finite
 * voxels) of the whole volume from every rank's n elements of data (NULL:
 * a rank that holds none). */
void sc_mpi_data_range(const void *data, sc_dtype type, int64_t n, double slope,
                       double inter, double *vmin, double *vmax);

/* A file every rank reads its own part of by offset: a raw file (--raw)
 * or an uncompressed NIfTI file after its header.  vol is the header-only
 * volume (data NULL) the loader returned; the engine recognises it. */
typedef struct sc_mpi_source {
    const sc_volume *vol;
    char *path;
    int64_t offset;        /* byte offset of voxel (0,0,0) */
    int big;               /* the file's voxels are big-endian */
    size_t max_bytes;      /* --max-memory, for one rank's part */
} sc_mpi_source;

/* Collective.  When path is a raw file (opts->raw, a spec that parses) or
 * an uncompressed NIfTI file (rank 0 reads and checks the header with
 * sc_nifti_probe and broadcasts it), makes *out a header-only volume,
 * fills *src (its previous path freed) and returns SC_OK; every rank checks
 * that it can open the file.  Returns SC_OK with *out NULL when the file is
 * neither (then rank 0 must read it whole), *gz set to 1 for a gzip'd
 * NIfTI file (*vol_bytes: its decompressed size).  Failures are agreed. */
int sc_mpi_offset_load(sc_context *ctx, const char *path, const sc_load_options *opts,
                       sc_mpi_source *src, sc_volume **out, int *gz, uint64_t *vol_bytes);
void sc_mpi_source_clear(sc_mpi_source *src);
/* Collective, the first step of both MPI engines' frames: rank 0's volume
 * must hold its voxels or be src's header-only volume (read by offset:
 * *raw = 1); every rank gets its header *hd, the identity part of the tile
 * cache's key (key[0..2]: serial, data address, raw) and *raw; with raw,
 * every rank must have loaded the same file (src->vol == vol).  engine and
 * loader name the engine and its loader in messages, hint ends rank 0's
 * "no volume data" message.  Failures are agreed. */
int sc_mpi_frame_volume(sc_context *ctx, const char *engine, const char *loader,
                        const char *hint, const sc_volume *vol, const sc_mpi_source *src,
                        sc_mpi_header *hd, uint64_t key[3], int *raw);
/* Collective: rank 0 reads the whole file (sc_volume_load) and keeps it,
 * the other ranks get its header.  gz, gz_bytes from sc_mpi_offset_load: a
 * gzip'd NIfTI file whose decompressed size exceeds --max-memory is
 * refused before it is decompressed.  Remembers path and --max-memory for
 * sc_mpi_whole_fits. */
int sc_mpi_rank0_load(sc_context *ctx, const char *path, const sc_load_options *opts,
                      int gz, uint64_t gz_bytes, sc_volume **out);
/* This rank's thread pool for --threads N (kept across frames, freed by
 * sc_mpi_finalize); *out NULL for one thread. */
int sc_mpi_pool(sc_context *ctx, int nthreads, sc_pool **out);
/* On rank 0, before it sends the parts: SC_ELIMIT with a message when the
 * whole volume, rank 0's own part and the send buffer exceed the
 * --max-memory of the last sc_mpi_rank0_load (part: "columns", "bricks"). */
int sc_mpi_whole_fits(sc_context *ctx, uint64_t whole, uint64_t own, uint64_t buf,
                      const char *part);

#endif
