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
 * whose non-runtime parameters changed). */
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

/* The render command's shorthands, staged like sc_pipeline_set:
 * the window LO,HI on every classifier that has one (so switching the
 * classifier keeps it; both NaN: auto, the data range), and a transfer function "ramp:T0,T1,AMAX" (selects
 * ramp; AMAX clamped to [0,1]) or anything else as lut.colormap (selects
 * lut). */
int sc_pipeline_set_window(sc_context *ctx, sc_pipeline *p, double lo,
                           double hi);
int sc_pipeline_apply_tf(sc_context *ctx, sc_pipeline *p, const char *spec);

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
} sc_render_options;

/* Renders one frame.  *out is created (owned by the caller) or, when it is
 * already an image of the right size, reused.  stats may be NULL. */
int sc_render(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
              const sc_render_options *opt, sc_image **out,
              sc_frame_stats *stats);

/* Engine entry points (called by sc_render with the pipeline committed and
 * the output image allocated and zeroed). */
int sc_engine_serial(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                     const sc_render_options *opt, sc_image *out,
                     sc_frame_stats *stats);
int sc_engine_raycast(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                      const sc_render_options *opt, sc_image *out,
                      sc_frame_stats *stats);
int sc_engine_threads(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                      const sc_render_options *opt, sc_image *out,
                      sc_frame_stats *stats);
int sc_engine_grid(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                   const sc_render_options *opt, sc_image *out,
                   sc_frame_stats *stats);
/* Collective over MPI_COMM_WORLD (see shearcast/mpi.h): vol is what
 * sc_mpi_volume_load gave this rank; the image lands on rank 0 (the
 * others' out stays black). */
int sc_engine_mpi_columns(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                          const sc_render_options *opt, sc_image *out,
                          sc_frame_stats *stats);
/* The same contract, sort-last (src/engine/mpi_bricks.c).  Load its volume
 * with sc_mpi_bricks_volume_load: as sc_mpi_volume_load, except that raw
 * and uncompressed NIfTI files are read per brick (every rank its own, by
 * file offset). */
int sc_engine_mpi_bricks(sc_context *ctx, const sc_volume *vol, sc_pipeline *p,
                         const sc_render_options *opt, sc_image *out,
                         sc_frame_stats *stats);
struct sc_load_options;
int sc_mpi_bricks_volume_load(sc_context *ctx, const char *path,
                              const struct sc_load_options *opts, sc_volume **out);

/* Monotonic clock in nanoseconds. */
uint64_t sc_now_ns(void);

#ifdef __cplusplus
}
#endif
#endif
