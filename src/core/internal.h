/* Library-internal helpers shared by handlers and engines. */
#ifndef SC_INTERNAL_H
#define SC_INTERNAL_H

#include <math.h>
#include <stdint.h>
#include <shearcast/shearcast.h>

/* A fresh sc_volume.serial (thread-safe, never 0). */
uint64_t sc_volume_new_serial(void);

/* Runs BODY with T typedef'ed to the C type of vol->type: one template
 * body instantiated per voxel type. */
#define SC_FOR_EACH_TYPE(type, T, ...)                                      \
    switch (type) {                                                          \
    case SC_U8: { typedef uint8_t T; __VA_ARGS__ } break;                           \
    case SC_I8: { typedef int8_t T; __VA_ARGS__ } break;                            \
    case SC_U16: { typedef uint16_t T; __VA_ARGS__ } break;                         \
    case SC_I16: { typedef int16_t T; __VA_ARGS__ } break;                          \
    case SC_I32: { typedef int32_t T; __VA_ARGS__ } break;                          \
    case SC_F32: { typedef float T; __VA_ARGS__ } break;                            \
    case SC_F64: { typedef double T; __VA_ARGS__ } break;                           \
    default: break;                                                          \
    }

/* Stored value of element idx, as double. */
static inline double sc_stored(const sc_volume *vol, int64_t idx)
{
    switch (vol->type) {
    case SC_U8: return ((const uint8_t *)vol->data)[idx];
    case SC_I8: return ((const int8_t *)vol->data)[idx];
    case SC_U16: return ((const uint16_t *)vol->data)[idx];
    case SC_I16: return ((const int16_t *)vol->data)[idx];
    case SC_I32: return ((const int32_t *)vol->data)[idx];
    case SC_F32: return ((const float *)vol->data)[idx];
    case SC_F64: return ((const double *)vol->data)[idx];
    default: return 0.0;
    }
}

static inline int64_t sc_clamp_i64(int64_t v, int64_t lo, int64_t hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

static inline float sc_clamp01(float x)
{
    return x > 0.0f ? (x < 1.0f ? x : 1.0f) : 0.0f;   /* NaN -> 0 */
}

/* The window shared by every classifier: parameters lo, hi (NaN = auto:
 * the data range), resolved per frame into t = clamp((v-lo)*scale, 0, 1),
 * or a step at lo when hi == lo. */
typedef struct sc_window {
    double lo, hi;          /* parameters */
    float flo, scale;       /* resolved */
    int step;
} sc_window;

#define SC_WINDOW_PARAMS(T)                                                   \
    {"lo", "window low: the data value mapped to t = 0 (auto: data minimum)", \
     SC_PARAM_FLOAT, offsetof(T, win.lo), {.d = NAN}, -1e30, 1e30,            \
     SC_PARAM_RUNTIME | SC_PARAM_AUTO, NULL, "Window low"},                   \
    {"hi", "window high: the data value mapped to t = 1 (auto: data maximum)",\
     SC_PARAM_FLOAT, offsetof(T, win.hi), {.d = NAN}, -1e30, 1e30,            \
     SC_PARAM_RUNTIME | SC_PARAM_AUTO, NULL, "Window high"}

void sc_window_resolve(sc_window *w, const sc_volume *vol);

/* The resolved window as a fused kernel takes it (SC_FUSED_WINDOW). */
static inline sc_fused_window sc_window_fused(const sc_window *w)
{
    sc_fused_window f = {w->flo, w->scale, w->step};
    return f;
}

static inline float sc_window_apply(const sc_window *w, float v)
{
    if (w->step)
        return v >= w->flo ? 1.0f : 0.0f;
    return sc_clamp01((v - w->flo) * w->scale);
}

/* Whether the ray through intermediate coordinates (u,v) meets the domain
 * box of the factored volume. */
int sc_factor_ray_hits(const sc_factor *f, double u, double v);

/* The slot where engines keep per-pipeline state (thread pool, volume
 * layouts, bricks) across frames; free_fn is called on it when the
 * pipeline is destroyed. */
void **sc_pipeline_cache(sc_pipeline *p, void (*free_fn)(void *));
/* The slot of engine class c in p (NULL until the engine puts its state
 * there); c->state_free frees it from sc_pipeline_drop_cache and
 * sc_pipeline_destroy.  The MPI engines keep their parts of the volume,
 * their threads and their reports here. */
void **sc_pipeline_engine_state(sc_pipeline *p, const sc_engine_class *c);

#endif
