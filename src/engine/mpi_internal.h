/* What the two MPI engines share (mpi.c, mpi_bricks.c). */
#ifndef SC_MPI_INTERNAL_H
#define SC_MPI_INTERNAL_H

#include "core/internal.h"
#include "io/io_internal.h"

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

#endif
