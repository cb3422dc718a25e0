/* Label tables: names and colours of the values of an integer label
 * volume (an atlas), for the labels classifier (classify/labels), the
 * server's open reply and the browser's hover readout.
 *
 * Formats read (one label a line; blank lines and lines starting with '#'
 * skipped), told apart line by line:
 *   ITK-SNAP      IDX R G B A VIS MSH "NAME"   (R G B 0..255, A 0..1,
 *                 VIS 0 hides the label)
 *   FreeSurfer    IDX NAME R G B [A]           (FreeSurferColorLUT.txt; A
 *                 ignored: FreeSurfer's is a transparency nobody sets)
 *   FSL / FSLeyes IDX R G B NAME...            (R G B 0..1 when all three
 *                 are at most 1 and one has a '.', else 0..255)
 *   mricron .txt  IDX NAME [anything]          (names only: the colours
 *                 are the fixed palette's)
 *   ImageJ/mricron .lut  768 bytes, binary: 256 reds, 256 greens, 256
 *                 blues for the values 0..255 (no names; the .txt of the
 *                 same name beside it, as mricron-data ships aal.nii.lut
 *                 and aal.nii.txt, gives them).
 * Library code: no printing; errors name the file, the line and the field. */
#ifndef SHEARCAST_LABELS_H
#define SHEARCAST_LABELS_H

#include <stdint.h>
#include "error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SC_LABEL_NAME_MAX 128
/* A table holds at most this many labels (larger files are refused). */
#define SC_LABELS_MAX 65536

typedef struct sc_label {
    int64_t value;
    char name[SC_LABEL_NAME_MAX];   /* "" when the file names none */
    float rgb[3];                   /* 0..1; the palette's when has_rgb is 0 */
    int has_rgb;
    float alpha;                    /* 0..1 from the file (ITK-SNAP A·VIS), else 1 */
} sc_label;

typedef struct sc_labels {
    int count;
    sc_label *label;                /* sorted by value, values unique */
} sc_labels;

/* Parses a table from text (any of the text formats above); what names it
 * in messages ("aal.nii.txt").  *out is created (sc_labels_destroy). */
int sc_labels_parse(sc_context *ctx, const char *text, const char *what,
                    sc_labels **out);
/* Reads a table file: a 768-byte binary .lut (and the .txt beside it for
 * names, when there is one) or a text table. */
int sc_labels_load(sc_context *ctx, const char *path, sc_labels **out);
void sc_labels_destroy(sc_labels **labels);

/* The label of value, or NULL. */
const sc_label *sc_labels_find(const sc_labels *labels, int64_t value);

/* The fixed palette: 20 colours of maximum contrast (Kelly's, without
 * white and black) for the values 1, 2, ... in turn; 0 is dark grey. */
void sc_label_palette(int64_t value, float rgb[3]);

/* The table beside a volume file, as mricron-data ships them: for
 * "DIR/aal.nii.gz" the first of DIR/aal.nii.lut, DIR/aal.nii.txt,
 * DIR/aal.lut, DIR/aal.txt that exists (a .lut first: its colours, and
 * loading it reads the names of the .txt beside it).  Writes the path into
 * out and returns 1, or returns 0 when there is none. */
int sc_labels_beside(const char *volume_path, char *out, size_t size);

/* The table as ITK-SNAP text (what sc_labels_parse reads back the same):
 * the form in which the server hands a file's table to its pipeline.
 * *out is malloc'ed. */
int sc_labels_format(sc_context *ctx, const sc_labels *labels, char **out);

#ifdef __cplusplus
}
#endif
#endif
