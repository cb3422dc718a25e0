/* Fused span kernels: resample + classify + integrate of one span in one
 * loop, for the handler combinations whose classes declare a capability
 * (sc_handler_class.fused, include/shearcast/handler.h), never chosen by a
 * handler's address.  One template body (kernel_body.h) is instantiated
 * for every combination of SC_KERNEL_LIST below, once per instruction set
 * (kernel_scalar.c, kernel_sse2.c, kernel_avx2.c, kernel_neon.c); the best
 * table for the CPU is chosen at run time.  They compute what the handlers
 * compute: bit for bit for mip, xray, minip and average; ea through a
 * tabulated transfer function (within 1/255 of the handlers, tested). */
#ifndef SC_KERNEL_H
#define SC_KERNEL_H

#include "core/internal.h"

#define SC_TF_TABLE 4096   /* entries of the tabulated ea transfer function */
#define SC_SPEC_TABLE 1024 /* entries of the tabulated specular term */
#define SC_PRE_TABLE 128   /* front and back t of the pre-integration table */

typedef struct sc_kernel_frame {
    const void *data;       /* permuted layout: (x,y,z) at x + n0·(y + n1·z) */
    int64_t n0, n1;
    float slope, inter;
    sc_window win;          /* the classifier's resolved window */
    float stop;             /* ea: termination threshold (2: off) */
    float full_length;      /* ea: the length table[0] is for */
    const float *table[2];  /* ea: premultiplied (α·r, α·g, α·b, α) over t
                               for the full and the half length */
    /* lit (SC_FUSED_PHONG): */
    const int16_t *grad[3]; /* gradient planes in the data's layout */
    float gd[3];            /* |e|² = Σ gd[q]·g_q² (grad_to_eye is a rotation
                               times diag(1/spacing): its Mᵀ·M is diagonal) */
    float l[3], hv[3];      /* Mᵀ·light and Mᵀ·half vector: n·l = g·l/|e| */
    float ambient, diffuse;
    float tiny;             /* |e|² at or below which there is no gradient */
    int two_sided;
    const float *spec;      /* specular·nh^shininess at nh = k/(SC_SPEC_TABLE−1) */
    float t_vis[2];         /* t outside [t_vis[0], t_vis[1]] reads only
                               transparent table entries: no light needed */
    int gop;                /* gradient opacity on (sc_fused_phong) */
    float go_lo, go_k;      /* its ramp: go = clamp((|e|·go_norm − go_lo)·go_k, 0, 1) */
    float go_norm;          /* gnorm per encoded unit of |e| */
    /* pre-integrated (EA_PRE): */
    const float *pre;       /* sc_pre_table.table: segment (i, j) at 4·(N·i + j) */
    double shear[2], trans[2];   /* the factorization's slice offsets */
    int64_t z_first, nz;
    int z_step;
    int64_t z_org;          /* the factorization's slice index of the data's
                               slice 0 (a rank's part that starts further
                               on: mpi-bricks; 0 otherwise): a span's z is
                               the data's, z + z_org the factorization's */
} sc_kernel_frame;

typedef void (*sc_span_fn)(const sc_kernel_frame *kf, const sc_span *sp,
                           float length, float *acc);

/* The kernels' dimensions, each one list (X-macros) that makes the table
 * indices SC_KT_*, SC_KR_*, SC_KM_* and maps what the frame has or a class
 * declares to them:
 *   voxel types  X(name, C type, the volume's sc_dtype)
 *   resamplers   X(name): SC_FUSED_<name> of a resampler
 *   modes        X(name): SC_FUSED_<name> of an integrator; EA_LIT is ea
 *                with SC_FUSED_PHONG shading, EA_PRE unlit ea
 *                pre-integrated (sc_fused_ea); lit ea samples once per
 *                slice (lighting a segment from its back end alone
 *                measured 1-4 dB worse than that) */
#define SC_KERNEL_TYPES(X)                                                    \
    X(U8, uint8_t, SC_U8) X(U16, uint16_t, SC_U16) X(I16, int16_t, SC_I16)    \
    X(F32, float, SC_F32)
#define SC_KERNEL_RESAMPLERS(X) X(NEAREST) X(BILINEAR)
#define SC_KERNEL_MODES(X) X(MIP) X(XRAY) X(MINIP) X(AVERAGE) X(EA) X(EA_LIT) X(EA_PRE)

/* The combinations that have a kernel, X(type, resampler, mode): every
 * instruction-set file expands this one list into its kernel functions and
 * its table; a combination left out has a NULL entry (the handlers run). */
#define SC_KERNEL_LIST(X)                                                     \
    X(U8, NEAREST, MIP) X(U8, NEAREST, XRAY) X(U8, NEAREST, MINIP)            \
    X(U8, NEAREST, AVERAGE) X(U8, NEAREST, EA) X(U8, NEAREST, EA_LIT) X(U8, NEAREST, EA_PRE)                                \
    X(U8, BILINEAR, MIP) X(U8, BILINEAR, XRAY) X(U8, BILINEAR, MINIP)         \
    X(U8, BILINEAR, AVERAGE) X(U8, BILINEAR, EA) X(U8, BILINEAR, EA_LIT) X(U8, BILINEAR, EA_PRE)                              \
    X(U16, NEAREST, MIP) X(U16, NEAREST, XRAY) X(U16, NEAREST, MINIP)         \
    X(U16, NEAREST, AVERAGE) X(U16, NEAREST, EA) X(U16, NEAREST, EA_LIT) X(U16, NEAREST, EA_PRE)                              \
    X(U16, BILINEAR, MIP) X(U16, BILINEAR, XRAY) X(U16, BILINEAR, MINIP)      \
    X(U16, BILINEAR, AVERAGE) X(U16, BILINEAR, EA) X(U16, BILINEAR, EA_LIT) X(U16, BILINEAR, EA_PRE)                            \
    X(I16, NEAREST, MIP) X(I16, NEAREST, XRAY) X(I16, NEAREST, MINIP)         \
    X(I16, NEAREST, AVERAGE) X(I16, NEAREST, EA) X(I16, NEAREST, EA_LIT) X(I16, NEAREST, EA_PRE)                              \
    X(I16, BILINEAR, MIP) X(I16, BILINEAR, XRAY) X(I16, BILINEAR, MINIP)      \
    X(I16, BILINEAR, AVERAGE) X(I16, BILINEAR, EA) X(I16, BILINEAR, EA_LIT) X(I16, BILINEAR, EA_PRE)                            \
    X(F32, NEAREST, MIP) X(F32, NEAREST, XRAY) X(F32, NEAREST, MINIP)         \
    X(F32, NEAREST, AVERAGE) X(F32, NEAREST, EA) X(F32, NEAREST, EA_LIT) X(F32, NEAREST, EA_PRE)                              \
    X(F32, BILINEAR, MIP) X(F32, BILINEAR, XRAY) X(F32, BILINEAR, MINIP)      \
    X(F32, BILINEAR, AVERAGE) X(F32, BILINEAR, EA) X(F32, BILINEAR, EA_LIT) X(F32, BILINEAR, EA_PRE)

#define SC_KT_ENUM_(name, ctype, dtype) SC_KT_##name,
#define SC_KR_ENUM_(name) SC_KR_##name,
#define SC_KM_ENUM_(name) SC_KM_##name,
enum { SC_KERNEL_TYPES(SC_KT_ENUM_) SC_KT_COUNT };
enum { SC_KERNEL_RESAMPLERS(SC_KR_ENUM_) SC_KR_COUNT };
enum { SC_KERNEL_MODES(SC_KM_ENUM_) SC_KM_COUNT };
#undef SC_KT_ENUM_
#undef SC_KR_ENUM_
#undef SC_KM_ENUM_

typedef sc_span_fn sc_kernel_table[SC_KT_COUNT][SC_KR_COUNT][SC_KM_COUNT];

typedef enum sc_isa { SC_ISA_SCALAR = 0, SC_ISA_SSE2, SC_ISA_AVX2, SC_ISA_NEON,
                      SC_ISA_COUNT } sc_isa;

/* Fills the table of one instruction set; returns 0 when this build or CPU
 * has none. */
int sc_kernels_scalar(sc_kernel_table t);
int sc_kernels_sse2(sc_kernel_table t);
int sc_kernels_avx2(sc_kernel_table t);
int sc_kernels_neon(sc_kernel_table t);
/* The table function of an instruction set this architecture lacks. */
#define SC_KERNELS_ABSENT(fn)                                                 \
    int fn(sc_kernel_table t)                                                 \
    {                                                                         \
        (void)t;                                                              \
        return 0;                                                             \
    }

/* "scalar", "sse2", "avx2", "neon". */
const char *sc_isa_name(sc_isa isa);
/* The best instruction set of this CPU, or $SC_ISA when it names one this
 * CPU has. */
sc_isa sc_isa_best(void);
/* The kernel for a combination on an instruction set; NULL if none. */
sc_span_fn sc_kernel_get(sc_isa isa, int type, int resample, int mode);

/* Kernel state owned by an engine for one frame. */
typedef struct sc_kernel {
    sc_span_fn span;
    sc_kernel_frame kf;
    float *tables;          /* owned: 2 × SC_TF_TABLE × 4 floats (ea, the
                               full and half length), the transfer function
                               sampled (SC_TF_TABLE × 4), then SC_SPEC_TABLE
                               floats (lit) */
} sc_kernel;

/* Whether the active handlers are lit ea that a kernel can run, so that
 * the engine should hand sc_kernel_setup the encoded gradients. */
int sc_kernel_wants_gradients(sc_handler *const h[SC_STAGE_COUNT], int need_grad);


/* The pre-integration table (kept by an engine across frames): for front
 * t = i/(N−1) and back t = j/(N−1), N = SC_PRE_TABLE, the premultiplied
 * RGBA of a ray segment of length delta along which t is linear,
 * composited front to back from the classifier's transfer function (in
 * 2·|j − i| steps, at least one): opacity and colour attenuated in order,
 * = the contract's 1 − (1 − α₁)^Δ where front == back.  Rebuilt only when
 * the transfer function (sampled at SC_TF_TABLE points) or delta changed. */
typedef struct sc_pre_table {
    float *tf;              /* the transfer function it was made from */
    double delta;
    float *table;           /* SC_PRE_TABLE² × 4 floats */
} sc_pre_table;

/* Makes pt current for the transfer function tf (RGBA at t =
 * k/(SC_TF_TABLE−1), 4 × SC_TF_TABLE floats) and delta; -1 when out of
 * memory. */
int sc_pre_table_get(sc_pre_table *pt, const float *tf, double delta);
void sc_pre_table_free(sc_pre_table *pt);

/* Picks the fused kernel for the active handlers, by what their classes
 * declare (sc_handler_class.fused, the classifier's window and the
 * shader's lighting through their fused_params), and for the frame (whose
 * vol must be the permuted layout, x contiguous), tabulating the transfer
 * function for ea.  grad: the frame's encoded gradients (gradient.h) with
 * their scale, for lit ea; NULL runs lit ea through the handlers.
 * pre_cache: non-NULL where the engine's spans read the whole layout in
 * the frame's own slice numbering (fr->factor's), so a pre-integrated ea
 * (sc_fused_ea) can resample the front slice, with the engine's table;
 * NULL: ea samples once per slice.  Returns
 * 1 with k filled, 0 when no kernel applies (the engine then runs the
 * handlers), or -1 on out of memory. */
int sc_kernel_setup(sc_kernel *k, sc_isa isa, const sc_frame *fr,
                    sc_handler *const h[SC_STAGE_COUNT], int need_grad,
                    float stop, int16_t *const grad[3], double grad_scale,
                    sc_pre_table *pre_cache);
void sc_kernel_release(sc_kernel *k);

#endif
