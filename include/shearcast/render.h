/* shearcast — the pipeline of handlers and rendering a frame. */
#ifndef SHEARCAST_RENDER_H
#define SHEARCAST_RENDER_H

#include "handler.h"
#include "image.h"
#include "view.h"
#include "volume.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sc_engine {
    SC_ENGINE_SERIAL = 0,  /* plain shear-warp, one thread: the default */
    SC_ENGINE_RAYCAST,     /* brute-force trilinear 3-D ray caster: the
                              slow, obviously correct reference */
    SC_ENGINE_THREADS,     /* bands of intermediate rows on a thread pool,
                              fused SIMD kernels, empty-space skipping */
    SC_ENGINE_GRID,        /* the paper's worker grid: volume tiles that
                              never move, intermediate strips handed to the
                              8 neighbours on a torus */
    SC_ENGINE_MPI_COLUMNS, /* the worker grid with one MPI rank per tile
                              (mpirun -n N; needs a build with MPI) */
    SC_ENGINE_MPI_BRICKS,  /* sort-last: one volume brick per MPI rank,
                              partial images composited in depth order */
    SC_ENGINE_COUNT
} sc_engine;

/* "serial", "raycast", "threads", "grid", "mpi-columns", "mpi-bricks". */
const char *sc_engine_name(sc_engine e);
const char *sc_engine_help(sc_engine e);
int sc_engine_parse(sc_context *ctx, const char *name, sc_engine *out);

/* A pipeline owns one instance of every registered handler (so switching
 * handlers keeps their parameters) and the active handler of each stage.
 * Parameter changes and handler switches are staged and applied together
 * by sc_pipeline_commit (sc_render commits first). */
typedef struct sc_pipeline sc_pipeline;

int sc_pipeline_create(sc_context *ctx, sc_pipeline **out);
void sc_pipeline_destroy(sc_pipeline **p);

/* Stages the active handler of a stage by name.  SC_EINVAL listing the
 * valid names. */
int sc_pipeline_select(sc_context *ctx, sc_pipeline *p, sc_stage stage,
                       const char *name);
/* Stages a parameter: key is "HANDLER.PARAM" or "STAGE.HANDLER.PARAM";
 * text is parsed and checked now, applied at commit.  Errors name the
 * handler, the parameter and the range, or list the valid names. */
int sc_pipeline_set(sc_context *ctx, sc_pipeline *p, const char *key,
                    const char *text);
/* Parses "KEY=VALUE" and calls sc_pipeline_set. */
int sc_pipeline_set_arg(sc_context *ctx, sc_pipeline *p, const char *arg);
/* Applies staged selections and parameters (re-initialising handlers
 * whose non-runtime parameters changed), all or nothing: every staged
 * change is checked first (a handler is initialised on its staged values,
 * which is where colour maps and files are read), and on a failure
 * nothing is applied, the staged changes are dropped and the pipeline is
 * exactly as before; the error names the handler and the parameter. */
int sc_pipeline_commit(sc_context *ctx, sc_pipeline *p);

/* With on, parameters flagged SC_PARAM_FILE refuse values that name a file
 * (the server: clients must not make it read its files). */
void sc_pipeline_forbid_files(sc_pipeline *p, int on);
/* Drops every staged (uncommitted) selection and parameter. */
void sc_pipeline_discard(sc_pipeline *p);
/* Frees the engines' per-volume state (acceleration copies, thread pool);
 * call before rendering a different volume whose data may reuse the old
 * one's address.  Handlers and their parameters stay. */
void sc_pipeline_drop_cache(sc_pipeline *p);

/* Makes dst's committed state src's: the active handler of every stage
 * and every handler's parameters (src's committed values; its staged
 * changes are not copied, dst's are dropped).  A handler whose
 * non-runtime parameter differs is re-initialised, as by a commit; one
 * whose parameters are equal is left alone, so copying every frame costs
 * a comparison.  dst keeps its own engine caches: the way to render the
 * same picture from another volume (sc_render_coarse) without
 * rebuilding either volume's caches.  Committed like sc_pipeline_commit:
 * a failed re-initialisation leaves dst as it was and returns its error. */
int sc_pipeline_copy(sc_context *ctx, sc_pipeline *dst, const sc_pipeline *src);

/* The render command's shorthands, staged like sc_pipeline_set:
 * the window LO,HI on every classifier that has one (so switching the
 * classifier keeps it; both NaN: auto, the data range), and a transfer function "ramp:T0,T1,AMAX" (selects
 * ramp; AMAX clamped to [0,1]) or anything else as lut.colormap (selects
 * lut). */
int sc_pipeline_set_window(sc_context *ctx, sc_pipeline *p, double lo,
                           double hi);
int sc_pipeline_apply_tf(sc_context *ctx, sc_pipeline *p, const char *spec);

/* The pipeline's own parameters, the region a frame keeps: `region.crop`
 * ("I0,I1,J0,J1,K0,K1", voxel index ranges, inclusive) and `region.clip`
 * ("NX,NY,NZ,D;..." planes in patient mm keeping n·p <= D, up to 6), set
 * like any handler parameter (sc_pipeline_set "region.crop") and walked
 * like a handler class of no stage (its stage is SC_STAGE_COUNT): the
 * server's set/state, sc_pipeline_copy and the listings include it.  Every
 * engine renders only the region (docs/rendering.md, "Crop and clip");
 * its instance is sc_pipeline_handler(p, SC_STAGE_COUNT, "region"). */
const sc_handler_class *sc_pipeline_region_class(void);
/* Checks a value of region parameter param ("crop" or "clip") as
 * sc_pipeline_set does; the message names the fault, without a prefix
 * ("I0 = 5 > I1 = 4: an empty range"). */
int sc_region_parse_check(sc_context *ctx, const char *param, const char *text);

/* The active (committed) handler of a stage. */
sc_handler *sc_pipeline_active(sc_pipeline *p, sc_stage stage);
/* The instance of a handler by stage and name (committed state); NULL if
 * no such handler. */
sc_handler *sc_pipeline_handler(sc_pipeline *p, sc_stage stage,
                                const char *name);

/* Timing of the last frame (the paper's table 2). */
typedef struct sc_frame_stats {
    double frame_ms;       /* whole sc_render call */
    double stage_ms[SC_STAGE_COUNT];   /* time inside the active handlers */
    uint64_t stage_calls[SC_STAGE_COUNT];
    double setup_ms;       /* factorization, buffers, begin_frame */
    double overhead_ms;    /* frame_ms minus everything above */
    uint64_t samples;      /* samples taken (resample outputs) */
    uint64_t comm_bytes;   /* MPI engines: bytes sent between ranks (strips
                              and the reduction to rank 0) */
    double comm_ms;        /* MPI engines: reduction (and tile fetch) time */
    uint64_t skipped;      /* samples not taken in empty bricks (empty-space
                              skipping; the MPI engines: all ranks') */
} sc_frame_stats;

typedef struct sc_render_options {
    sc_engine engine;
    int width, height;     /* final image */
    double zoom;           /* pixels per object unit; <= 0: fit */
    sc_view view;
    int timings;           /* measure per-handler times (costs a clock read
                              per handler call) */
    double ray_step;       /* raycast: step in object units; <= 0: 0.25 of
                              the smallest spacing */
    int threads;           /* threaded engines: workers (0: all cores) */
    int generic;           /* threaded engines: always run the handlers,
                              never a fused kernel (for comparison) */
    sc_space space;        /* patient (0, the default): object space is the
                              file's patient space when it has one; voxel:
                              diag(spacing) always (sc_volume_axes) */
    double lod_scale[3], lod_offset[3];
                           /* set by sc_render_coarse: index i of the volume
                              rendered is index lod_scale·i + lod_offset of
                              the volume the region's crop box counts in;
                              lod_scale[0] 0 (the default): the same volume */
} sc_render_options;

/* Renders one frame.  *out is created (owned by the caller) or, when it is
 * already an image of the right size, reused.  stats may be NULL. */
int sc_render(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
              const sc_render_options *opt, sc_image **out,
              sc_frame_stats *stats);

/* Level of detail: renders the picture sc_render(full, p, opt) gives,
 * from coarse, a copy of full downsampled by sc_volume_downsample (once
 * per level: 2× per axis, about 1/8 of the samples, per level), with the
 * same image size, zoom (fit: full's) and camera; the half-voxel shift of
 * the box filter at odd dims is taken out through the pan.  p is
 * committed and its handlers and parameters copied into pc
 * (sc_pipeline_copy), a pipeline kept for this coarse volume, so that its
 * engine caches (per-axis copies, brick tables) belong to coarse and p's
 * stay full's.  Works with every shear-warp engine and the ray caster. */
int sc_render_coarse(sc_context *ctx, const sc_volume *full, const sc_volume *coarse,
                     sc_pipeline *p, sc_pipeline *pc, const sc_render_options *opt,
                     sc_image **out, sc_frame_stats *stats);

/* ---- engines as classes --------------------------------------------------
 * An engine is one file whose only external symbol is a const
 * sc_engine_class; src/engine/registry.c lists them in sc_engine order.
 * sc_render commits the pipeline, allocates and clears the image, factors
 * the view once (SC_ENGINE_SHEAR_WARP) and calls render with an
 * sc_engine_job.  The CLI, the server's hello, `shearcast handlers` and
 * the tests walk the table. */
enum {
    SC_ENGINE_SHEAR_WARP = 1u << 0,  /* gets the view factored by sc_render */
    SC_ENGINE_THREADED = 1u << 1,    /* uses sc_render_options.threads */
    SC_ENGINE_DISTRIBUTED = 1u << 2, /* collective over MPI_COMM_WORLD
                                        (mpirun): every rank calls sc_render;
                                        the volume comes from load */
    SC_ENGINE_REFERENCE = 1u << 3    /* a plain reference the others equal */
};

/* What sc_render hands an engine: the pipeline committed, out allocated
 * and black, stats zeroed. */
typedef struct sc_engine_job {
    const sc_volume *vol;      /* DISTRIBUTED: what load gave this rank */
    sc_pipeline *p;
    const sc_render_options *opt;
    const sc_factor *f;        /* SHEAR_WARP: the view, factored once for
                                  the whole volume; NULL otherwise */
    sc_image *out;             /* DISTRIBUTED: lands on rank 0 only */
    sc_frame_stats *stats;
    /* The region kept (crop ∩ clip, src/core/region.h) in the whole
     * volume's index space, and for SHEAR_WARP in f's permuted axes; NULL
     * when nothing is cut. */
    const struct sc_region *region, *pregion;
} sc_engine_job;

struct sc_load_options;
typedef struct sc_engine_class {
    const char *name;          /* "--engine NAME" */
    const char *help;          /* one line */
    sc_engine id;              /* its index in the registry */
    unsigned flags;            /* SC_ENGINE_* */
    /* The render options it reads beyond the common ones, as a parameter
     * table over sc_render_options (threads, generic, ray_step); NULL: none.
     * Documentation and listings only: the options are parsed by their
     * owners. */
    const sc_param *params;
    /* DISTRIBUTED: collective; the volume of this rank (rank 0 may hold
     * the whole volume, the others a header; raw files per rank by
     * offset).  NULL: sc_volume_load on one process. */
    int (*load)(sc_context *ctx, const char *path,
                const struct sc_load_options *opts, sc_volume **out);
    /* DISTRIBUTED: collective; the whole volume's header (dims, spacing,
     * voxel-to-patient transform; no data), the same on every rank, for
     * the factorization (under MPI: rank 0's header, broadcast).  It may
     * keep what it learned in its pipeline state for render.  NULL: vol's
     * own. */
    int (*geometry)(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                    sc_volume *header);
    int (*render)(sc_context *ctx, const sc_engine_job *job);
    /* Frees the state the engine keeps in a pipeline across frames (its
     * slot in the pipeline: parts of the volume, threads, reports), from
     * sc_pipeline_drop_cache and sc_pipeline_destroy.  NULL: none. */
    void (*state_free)(void *state);
} sc_engine_class;

/* The class of an engine; NULL when e is not one. */
const sc_engine_class *sc_engine_class_get(sc_engine e);
/* Writes into buf the names of the engines whose flags have every bit of
 * with and no bit of without, as "a, b or c" (truncated to size). */
void sc_engine_list(unsigned with, unsigned without, char *buf, size_t size);
/* Loads the volume an engine renders: its load hook (collective for the
 * MPI engines), else sc_volume_load. */
int sc_engine_volume_load(sc_context *ctx, sc_engine e, const char *path,
                          const struct sc_load_options *opts, sc_volume **out);

/* Monotonic clock in nanoseconds. */
uint64_t sc_now_ns(void);

#ifdef __cplusplus
}
#endif
#endif
