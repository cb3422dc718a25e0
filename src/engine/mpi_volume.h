/* The distributed volume of both MPI engines (mpi_columns.c, mpi_bricks.c):
 * loading (a header on every rank, the data where it lives), the header
 * every rank learns at the start of a frame, and a rank's part of the
 * volume — an object-space box, read by offset from the file by every rank
 * or cut out of rank 0's whole copy and sent, once, by the same code for
 * both engines.  See docs/distributed.md, "Loading". */
#ifndef SC_MPI_VOLUME_H
#define SC_MPI_VOLUME_H

#include "core/internal.h"
#include "io/io_internal.h"

/* A volume's header, sent to every rank while the data stays where it is. */
typedef struct sc_mpi_header {
    int64_t dim[3];
    int type;
    double spacing[3], slope, inter, vmin, vmax;
    char orientation[4], format[16];
    double to_patient[12];
    int has_patient;
    char patient_from[8];
    double form_gap;
} sc_mpi_header;

void sc_mpi_header_of(const sc_volume *v, sc_mpi_header *h);
void sc_mpi_header_to(const sc_mpi_header *h, sc_volume *v);

/* Where the data of a volume that sc_mpi_volume_load made lives: owned by
 * the volume (vol->source, one allocation, freed by sc_volume_destroy), so
 * any number of volumes can be loaded and rendered in turn. */
struct sc_volume_source {
    int by_offset;         /* 1: every rank reads its part of path by
                              offset (vol->data NULL on every rank);
                              0: rank 0 read the file whole (its data) */
    int64_t offset;        /* by_offset: byte offset of voxel (0,0,0) */
    int big;               /* by_offset: the file's voxels are big-endian */
    size_t max_bytes;      /* --max-memory: for one rank's part (by_offset),
                              for what rank 0 holds (whole) */
    char path[];           /* the file */
};

/* "NXxNYxNZ:TYPE[:ENDIAN]"; 0 when it does not parse (sc_load_raw then
 * reports the problem in its own words). */
int sc_mpi_parse_raw(const char *spec, int64_t dim[3], sc_dtype *type, int *big);

/* What every rank knows of rank 0's volume in a frame. */
typedef struct sc_mpi_frame_volume {
    sc_mpi_header h;
    uint64_t key[3];       /* the identity the parts are cached by: rank 0's
                              volume serial, data address, raw */
    int raw;               /* 1: the parts are read by offset */
} sc_mpi_frame_volume;

/* Collective, the first step of both MPI engines' frames (their geometry
 * hooks): rank 0's volume must hold its voxels or be read by offset; every
 * rank gets its header, identity and raw; with raw every rank must have
 * loaded the same file by offset.  engine and loader name the engine and
 * its loader in messages, hint ends rank 0's "no volume data" message.
 * Failures are agreed. */
int sc_mpi_frame_volume_get(sc_context *ctx, const char *engine, const char *loader,
                            const char *hint, const sc_volume *vol,
                            sc_mpi_frame_volume *fv);

/* A box of voxels in object axes, [lo, hi). */
typedef struct sc_mpi_box {
    int64_t lo[3], hi[3];
} sc_mpi_box;

static inline int64_t sc_mpi_box_voxels(const sc_mpi_box *b)
{
    return (b->hi[0] - b->lo[0]) * (b->hi[1] - b->lo[1]) * (b->hi[2] - b->lo[2]);
}

/* How an engine names its parts in messages. */
typedef struct sc_mpi_part_names {
    const char *part;      /* "columns" | "brick": "this rank's %s" */
    const char *takes;     /* "columns take" | "brick takes" */
    const char *unit;      /* "tile" | "brick": "a %s of N voxels" */
    const char *parts;     /* "columns" | "bricks": "the ranks their %s" */
    const char *cut;       /* "volume columns" | "bricks": "cutting the
                              ranks' %s" */
} sc_mpi_part_names;

/* The largest transient buffer of the distribution, besides the parts
 * themselves: rank 0's send buffer (sc_mpi_part_scatter sends a part in
 * slabs of at most this many bytes, or one plane) and a rank's read buffer
 * (sc_mpi_part_fetch).  Part of the fixed overhead of docs/distributed.md,
 * "Memory per rank". */
#define SC_MPI_BUFFER_BYTES ((size_t)1 << 20)

/* This rank's part, box b laid out in the order perm (object axis perm[0]
 * fastest), allocated into *dst (bytes) and, when from_file is set and the
 * volume is read by offset, read from the file straight into that layout:
 * object rows in file order (several in one pread where they are
 * contiguous in the file), byte-swapped, through a bounce buffer of
 * sc_mpi_part_transient bytes when the layout is not the object order.
 * The part plus that buffer are checked against --max-memory (by offset),
 * the part against one MPI message.  Not collective: the caller agrees. */
int sc_mpi_part_fetch(sc_context *ctx, const sc_volume *vol, const sc_mpi_frame_volume *fv,
                      const sc_mpi_box *b, const int perm[3], const sc_mpi_part_names *nm,
                      int from_file, void **dst, size_t *bytes);

/* The read buffer sc_mpi_part_fetch uses for box b in the order perm
 * (0: it reads straight into the part, or the volume is not read by
 * offset). */
uint64_t sc_mpi_part_transient(const sc_volume *vol, const sc_mpi_frame_volume *fv,
                               const sc_mpi_box *b, const int perm[3]);

/* How sc_mpi_part_scatter sends box b in the order perm: slabs of
 * *planes planes (of *plane voxels) of its slowest axis perm[2], at most
 * SC_MPI_BUFFER_BYTES or one plane a message.  Returns *planes. */
int64_t sc_mpi_scatter_slab(const sc_mpi_box *b, const int perm[3], size_t es, int64_t *plane,
                            int64_t *planes);

/* Collective, for a volume rank 0 holds whole: rank 0 cuts every rank's
 * part (box(arg, r), ranks 0 .. nparts−1, in the order perm; box is called
 * on every rank for its own) out of its copy and sends it in slabs
 * (sc_mpi_scatter_slab), one rank after the other; rank r < nparts
 * receives it into own (rank 0 packs its own).  Before any message, rank
 * 0's whole volume, own part and send buffer are checked against
 * --max-memory and the buffer allocated; failures agreed. */
int sc_mpi_part_scatter(sc_context *ctx, const sc_volume *vol, const sc_mpi_frame_volume *fv,
                        int nparts, void (*box)(void *arg, int r, sc_mpi_box *b), void *arg,
                        const int perm[3], const sc_mpi_part_names *nm, void *own,
                        size_t own_bytes, int tag);

/* Collective: the data-value range (stored × slope + inter over the finite
 * voxels) of the whole volume from every rank's n elements of data (NULL:
 * a rank that holds none). */
void sc_mpi_data_range(const void *data, sc_dtype type, int64_t n, double slope,
                       double inter, double *vmin, double *vmax);

#endif
