/* shearcast — handlers: the paper's run-time objects with
 * init / invoke / terminate and self-describing parameters.
 *
 * One frame runs five stages; each has exactly one active handler:
 *   resample   voxel rows            -> data values (and gradients)
 *   classify   data values           -> t (windowed, [0,1]) and colour +
 *                                       opacity per unit length (RGBA)
 *   shade      gradients + RGBA      -> shaded RGBA
 *   integrate  t / RGBA of one slice -> accumulated into intermediate pixels
 *   warp       intermediate image    -> final image
 * Handlers work on spans of samples, never one sample per call.
 *
 * Each handler is one file whose only external symbol is a const
 * sc_handler_class.  The framework allocates and zeroes the private state
 * (priv_size bytes), applies parameter defaults, calls init, and always
 * calls terminate (which must survive a partial init).
 */
#ifndef SHEARCAST_HANDLER_H
#define SHEARCAST_HANDLER_H

#include <stdint.h>
#include "error.h"
#include "param.h"
#include "volume.h"
#include "view.h"
#include "image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sc_stage {
    SC_RESAMPLE = 0,
    SC_CLASSIFY,
    SC_SHADE,
    SC_INTEGRATE,
    SC_WARP,
    SC_STAGE_COUNT
} sc_stage;

/* "resample", "classify", "shade", "integrate", "warp". */
const char *sc_stage_name(sc_stage s);

/* What the integrators compute, so the reference ray caster can implement
 * the contract's mode independently of the shear-warp code. */
typedef enum sc_mode {
    SC_MODE_OTHER = 0,
    SC_MODE_XRAY,
    SC_MODE_MIP,
    SC_MODE_MINIP,
    SC_MODE_AVERAGE,
    SC_MODE_EA
} sc_mode;

/* Per-frame information handed to begin_frame and to every invoke. */
typedef struct sc_frame {
    const sc_volume *vol;
    const sc_factor *factor;   /* NULL when the engine is not shear-warp */
    /* Element strides (in voxels) of the permuted axes x, y, z and their
     * sizes; for the ray caster the identity permutation. */
    int64_t stride[3];
    int64_t n[3];
    /* Index-space gradient (per unit voxel index along the frame's axes)
     * to eye-space gradient of the data value per object unit. */
    double grad_to_eye[9];
    double delta;              /* object length a full sample stands for */
} sc_frame;

/* Where a warp's images lie: out is the final image's pixels [out_x,
 * out_x + out->width) × [out_y, out_y + out->height); in holds the
 * intermediate pixels [in_x, in_x + in->width) × [in_y, in_y + in->height)
 * of an intermediate image inter_w × inter_h, and must hold every pixel of
 * it that the warp reads for out: for final pixel (x, y) at (u, v) =
 * sc_warp_point, the intermediate pixels (floor(u) + {0, 1}, floor(v) +
 * {0, 1}) that lie inside the intermediate image. */
typedef struct sc_warp_window {
    int out_x, out_y;
    int in_x, in_y;
    int inter_w, inter_h;
} sc_warp_window;

/* The intermediate position (u, v) final pixel (x, y) samples through the
 * warp matrix w (sc_factor.warp): the one expression every warp, every
 * clip and every split of the final image evaluates, so that a part of the
 * image is the same bits as the whole. */
static inline void sc_warp_point(const double w[6], int x, int y, double *u, double *v)
{
    *u = w[0] + w[1] * x + w[2] * y;
    *v = w[3] + w[4] * x + w[5] * y;
}

/* A run of n samples along permuted x in slice z: sample m is at
 * permuted voxel position (xi + m + wx, yi + wy, z).  The weights wx, wy in
 * [0,1) are the fractional part of the slice's offset, the same for every
 * span of the slice (so splitting a row into spans cannot change a sample).
 * Positions lie inside the domain (sc_axis_bounds) up to rounding;
 * resamplers clamp neighbour indices. */
typedef struct sc_span {
    int n;
    int64_t z;
    int64_t xi, yi;        /* voxel index at or below the first sample */
    float wx, wy;          /* bilinear weights of voxel xi+1 and row yi+1 */
} sc_span;

typedef struct sc_handler sc_handler;

/* Fused kernels.  The fast engines (threads, grid, mpi-*) run a span's
 * resample, classify, shade and integrate as one loop when the active
 * handler of every stage declares, in its class's `fused`, that it
 * computes what one stage of the built-in kernels computes.  A class that
 * leaves `fused` at SC_FUSED_NONE (zero: third-party handlers that know
 * nothing of kernels) always runs through its callbacks.  A declaration is
 * a promise, checked by the tests against the callbacks (`--generic`
 * forces those): the kernel's image is the callbacks' image, bit for bit
 * for mip, xray, minip and average, and within one 8-bit level for ea
 * (whose kernel tabulates the classifier's transfer at SC_TF_TABLE
 * points).  A new kernel capability is a new constant here and, where the
 * kernel needs the instance's state, a new member of sc_fused_params. */
typedef enum sc_fused {
    SC_FUSED_NONE = 0,
    /* resample: the slice's voxel times the volume's slope plus inter;
     * nearest: at x + (wx >= 0.5), y + (wy >= 0.5); bilinear: x and x+1,
     * y and y+1 weighted by wx, wy (top row, bottom row, then between);
     * indices clamped to the slice */
    SC_FUSED_NEAREST,
    SC_FUSED_BILINEAR,
    /* classify: t = sc_fused_params.window applied to the value; RGBA (ea
     * only) is transfer(t), so the class must have `transfer` */
    SC_FUSED_WINDOW,
    /* shade: colours as classified (no `shade` call, no gradients) */
    SC_FUSED_UNLIT,
    /* shade: Phong from the gradient as shade/phong computes it, with
     * sc_fused_params.phong: e = grad_to_eye·g (g the bilinear or nearest
     * sample of the per-voxel central differences), n = −e/|e|,
     * nl = n·l, nh = n·hv (|·| when two_sided; both 1 where |e|² <= 1e-20),
     * colour·(ambient + diffuse·max(nl, 0)) + specular·nh^shininess
     * (0 for nh <= 0); the kernels read the gradients encoded per voxel
     * (src/engine/gradient.h) and nh^shininess from a table, so lit images
     * are within a few 8-bit levels of the callbacks', not bit for bit */
    SC_FUSED_PHONG,
    /* integrate, on acc as the built-in handlers lay it out: mip acc[0] =
     * max(acc[0], t); xray acc[0] += t·length; minip acc[0] = min(acc[0],
     * t), acc[1] = 1; average acc[0] += t·length, acc[1] += length; ea
     * front-to-back compositing of premultiplied transfer(t) with opacity
     * 1 − (1 − α)^length, no longer adding once acc[3] reaches the
     * class's `termination` parameter (none: 1, off) */
    SC_FUSED_MIP,
    SC_FUSED_XRAY,
    SC_FUSED_MINIP,
    SC_FUSED_AVERAGE,
    SC_FUSED_EA
} sc_fused;

/* The window of SC_FUSED_WINDOW, resolved for the frame:
 * t = clamp((value − lo)·scale, 0, 1) (NaN -> 0), or value >= lo ? 1 : 0
 * when step. */
typedef struct sc_fused_window {
    float lo, scale;
    int step;
} sc_fused_window;

/* The lighting of SC_FUSED_PHONG for the frame, in eye space (viewer at
 * +z): the light direction l and the half vector hv, unit length. */
typedef struct sc_fused_phong {
    float ambient, diffuse, specular, shininess;
    float l[3], hv[3];
    int two_sided;
    /* gradient opacity (shade/phong): where gradient_opacity, a sample's α
     * becomes 1 − (1 − α)^go with go = clamp((|e|·gnorm − gradient_lo)·
     * gradient_k, 0, 1) (|e| 0 where there is no gradient) */
    int gradient_opacity;
    float gradient_lo, gradient_k, gnorm;
} sc_fused_phong;

/* How SC_FUSED_EA integrates between slices: preintegrated, each pair of
 * consecutive slices is one segment looked up in a table over (front,
 * back) t (kernels that can: the threads engine); else one sample per
 * slice, as the callbacks do. */
typedef struct sc_fused_ea {
    int preintegrated;
} sc_fused_ea;

/* What a declared capability needs from the instance for one frame, filled
 * by the class's fused_params; each capability reads only its member. */
typedef struct sc_fused_params {
    sc_fused_window window;    /* SC_FUSED_WINDOW */
    sc_fused_phong phong;      /* SC_FUSED_PHONG */
    sc_fused_ea ea;            /* SC_FUSED_EA (optional: none, one sample per slice) */
} sc_fused_params;

typedef struct sc_handler_class {
    const char *name;          /* [a-z0-9_-], unique within its stage */
    sc_stage stage;
    const char *help;          /* one sentence */
    size_t priv_size;
    const sc_param *params;    /* may be NULL: no parameters */
    sc_mode mode;              /* integrators: which contract mode */
    unsigned flags;            /* SC_HANDLER_* */

    /* Optional.  Called after the defaults are applied and again after a
     * non-runtime parameter changed (after terminate). */
    int (*init)(sc_handler *h, sc_context *ctx);
    /* Optional.  Called once per frame before any invoke. */
    int (*begin_frame)(sc_handler *h, sc_context *ctx, const sc_frame *f);
    /* Optional.  Frees what init allocated; must survive a partial init. */
    void (*terminate)(sc_handler *h);

    /* resample: data values of the span (n floats) */
    void (*resample)(const sc_handler *h, const sc_frame *f,
                     const sc_span *s, float *value);
    /* resample: central-difference gradients of the data value at the
     * span's samples, 3 floats per sample along the frame's axes. */
    void (*gradient)(const sc_handler *h, const sc_frame *f,
                     const sc_span *s, float *grad);

    /* classify: t[m] = window(value[m]) in [0,1]; when rgba is non-NULL
     * also colour and opacity per unit length (4 floats per sample). */
    void (*classify)(const sc_handler *h, int n, const float *value,
                     float *t, float *rgba);
    /* classify, optional: the transfer function alone — colour and opacity
     * per unit length (4 floats) at window values t.  Engines use it to
     * tabulate the transfer function for fused kernels, and to colour the
     * grey modes: each final grey pixel x (R = G = B, after the warp) of a
     * ray that meets the volume becomes transfer(x).rgb — a MIP through a
     * colour map (the identity for grey colours). */
    void (*transfer)(const sc_handler *h, int n, const float *t, float *rgba);

    /* shade: modifies the colour of rgba from the index-space gradients
     * (mapped to eye space by f->grad_to_eye). */
    void (*shade)(const sc_handler *h, const sc_frame *f, int n,
                  const float *grad, float *rgba);

    /* integrate: accumulate one sample per pixel into acc (4 floats per
     * pixel); length is the object length of ray each sample stands for
     * (the frame's delta, half of it on the first and last slice). */
    float acc_init[4];         /* value of an untouched accumulator pixel */
    void (*integrate)(const sc_handler *h, int n, const float *t,
                      const float *rgba, float length, float *acc);
    /* integrate: accumulator pixels -> RGB (3 floats per pixel). */
    void (*finish)(const sc_handler *h, int64_t n, const float *acc,
                   float *rgb);

    /* warp: samples the intermediate image for every pixel of `out`
     * through f->factor->warp (sc_warp_point); pixels outside the
     * intermediate image read as black.  win NULL: out is the whole final
     * image and in the whole intermediate image; else win says where the
     * two rectangles lie (a band of rows on a thread, a rank's part under
     * MPI), and the pixels are the same bits as the whole image's. */
    void (*warp)(const sc_handler *h, const sc_frame *f, const sc_image *in,
                 sc_image *out, const sc_warp_window *win);

    /* Fused kernels (see sc_fused): the stage's capability this class
     * promises, SC_FUSED_NONE by default. */
    sc_fused fused;
    /* Required by capabilities that need the instance's state
     * (SC_FUSED_WINDOW), else optional: fills *out (zeroed by the caller)
     * for the frame; called after begin_frame, on one thread.  A class
     * that declares such a capability without it runs its callbacks. */
    void (*fused_params)(const sc_handler *h, sc_fused_params *out);
} sc_handler_class;

enum {
    SC_HANDLER_NEEDS_RGBA = 1u << 0,     /* integrate: uses classify's RGBA */
    SC_HANDLER_NEEDS_GRADIENT = 1u << 1, /* shade: uses gradients */
    SC_HANDLER_CATEGORICAL = 1u << 2     /* classify: the values are labels, not
                                            quantities: the engines resample
                                            nearest (and warp nearest in the grey
                                            modes), whatever resample is chosen */
};

/* An instance.  The framework owns it; handlers see priv and stats. */
struct sc_handler {
    const sc_handler_class *cls;
    void *priv;                /* priv_size bytes, owned by the framework */
    int initialised;
    /* runtime counters (the paper's table 2) */
    uint64_t calls;
    uint64_t ns;
};

/* The registry of built-in handlers: NULL-terminated. */
const sc_handler_class *const *sc_handler_classes(void);
/* Looks up a class by stage and name; NULL if none. */
const sc_handler_class *sc_handler_class_find(sc_stage stage,
                                              const char *name);

/* The handler list with every parameter's descriptor, as JSON (the same
 * text the server sends clients).  *out is malloc'ed, owned by caller. */
int sc_handlers_json(sc_context *ctx, char **out);

#ifdef __cplusplus
}
#endif
#endif
