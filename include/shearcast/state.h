/* shearcast — saved sessions: the whole state of a picture as a versioned
 * JSON document (docs/sessions.md).
 *
 *   {"format": "shearcast-session", "version": 1,
 *    "volume": {"path": ..., "raw": ..., "raw_offset": ..., "index": ...,
 *               "series": ..., "space": "patient"|"voxel"},
 *    "camera": {"view": [az, el, roll], "pan": [x, y], "zoom": Z|null},
 *    "image": {"size": [w, h], "bit_depth": 8|16|null, "quality": Q|null},
 *    "engine": {"name": ..., "threads": N|null, "ray_step": X|null,
 *               "generic": bool},
 *    "handlers": {"resample": ..., "classify": ..., ...},
 *    "params": {"STAGE.HANDLER.PARAM": value, ..., "region.crop": ...}}
 *
 * One serializer (sc_state_format) and one parser (sc_state_parse) serve
 * `shearcast render --save-state/--state` and the server's save and load
 * messages.  A document is read once into an sc_state; sc_state_apply
 * stages its handlers and parameters on a pipeline like a preset, so that
 * what is staged afterwards (the command line's explicit options) wins.
 */
#ifndef SHEARCAST_STATE_H
#define SHEARCAST_STATE_H

#include <stdint.h>
#include "render.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SC_STATE_FORMAT "shearcast-session"
#define SC_STATE_VERSION 1
/* The largest document read or written (bytes): every parameter of every
 * handler with an inline colour map and label table fits many times. */
#define SC_STATE_MAX_BYTES ((size_t)4 << 20)

/* One parameter: key "STAGE.HANDLER.PARAM" (or "region.PARAM"), value
 * the text sc_pipeline_set takes ("0.5", "true", "auto", "viridis"). */
typedef struct sc_state_param {
    char *key, *value;     /* owned */
} sc_state_param;

/* Every string is owned by the state (malloc'ed; sc_state_destroy frees
 * it); set them with sc_state_set_string so the old value is freed. */
typedef struct sc_state {
    /* the volume: a file, a DICOM folder or a phantom ("demo:...") */
    char *volume;          /* as read: relative names joined to the
                              document's folder (see sc_state_parse) */
    char *raw;             /* sc_load_options.raw, or NULL */
    int64_t raw_offset;
    int volume_index;
    char *series;          /* DICOM SeriesInstanceUID, or NULL */
    sc_space space;
    /* the camera and the image */
    sc_view view;          /* angles in degrees (a named view resolved) */
    double zoom;           /* <= 0: fit */
    int width, height;
    int bit_depth;         /* 8 or 16; 0: not given (8) */
    int quality;           /* JPEG 1..100; 0: not given (90) */
    /* the engine */
    sc_engine engine;
    int threads;           /* 0: not given (all cores) */
    double ray_step;       /* <= 0: not given */
    int generic;
    /* the pipeline: every stage's handler (NULL: not given) and the
     * parameters, in document order */
    char *select[SC_STAGE_COUNT];
    sc_state_param *params;
    int nparams;
} sc_state;

/* A state with the render command's defaults (512x512, engine threads,
 * patient space, the fit zoom) and no volume, handlers or parameters. */
int sc_state_create(sc_context *ctx, sc_state **out);
void sc_state_destroy(sc_state **st);
/* Replaces *field (one of st's strings) with a copy of value (NULL: none). */
int sc_state_set_string(sc_context *ctx, char **field, const char *value);

/* Records p's committed pipeline in st: each stage's active handler and
 * every parameter of every handler and of the region, so the document
 * stands alone.  A parameter that names a file the handler reads
 * (SC_PARAM_FILE, SC_PARAM_PATH: a colour-map preset, a label table) is
 * replaced by the file's text, which the handler reads the same way (a
 * binary label table: the text sc_labels_format makes of it); another
 * binary file stays a path, made absolute. */
int sc_state_capture(sc_context *ctx, sc_state *st, sc_pipeline *p);

/* Stages st's handlers and parameters on p (sc_pipeline_select,
 * sc_pipeline_set; applied by sc_pipeline_commit).  The error names the
 * document (name), the field and the fault: "s.json: params.ea.x: ea has
 * no parameter 'x' (valid: ...)". */
int sc_state_apply(sc_context *ctx, const sc_state *st, sc_pipeline *p,
                   const char *name);

/* The document of st, pretty-printed, into *text (caller frees).  dir: the
 * absolute, resolved folder the document will be in: a volume file below
 * it is written relative to it, any other absolute (NULL: st->volume as
 * it is). */
int sc_state_format(sc_context *ctx, const sc_state *st, const char *dir,
                    char **text);

/* Parses a document of len bytes (name: the file in messages).  dir: the
 * document's folder, which a relative volume path is joined to (NULL:
 * left relative).  Errors (SC_EFORMAT unless said), each naming the file
 * and the field: not JSON (with line and column), "format" not
 * "shearcast-session", "version" not 1 (SC_EUNSUPPORTED for a later one),
 * a missing or mistyped member, an unknown member or stage, over
 * SC_STATE_MAX_BYTES (SC_ELIMIT). */
int sc_state_parse(sc_context *ctx, const char *name, const char *text,
                   size_t len, const char *dir, sc_state **out);

/* Reads and parses the document at path (sc_state_parse, dir its folder). */
int sc_state_read(sc_context *ctx, const char *path, sc_state **out);
/* Writes st's document to path atomically (sc_file_write_atomic). */
int sc_state_write(sc_context *ctx, const char *path, const sc_state *st);

/* Writes len bytes to path so that path is either its old self or the new
 * contents whole: a temporary file in the same folder, written, fsync'ed,
 * renamed over path, and the folder fsync'ed.  On failure the temporary
 * file is removed, path is untouched and the message names path. */
int sc_file_write_atomic(sc_context *ctx, const char *path, const void *data,
                         size_t len);

#ifdef __cplusplus
}
#endif
#endif
