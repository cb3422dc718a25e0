/* Fused span kernels: resample + classify + integrate of one span in one
 * loop, for the common handler combinations, with one template body
 * (kernel_body.h) instantiated per voxel type, resampler and mode, and per
 * instruction set (scalar, SSE2, AVX2, NEON); the best table for the CPU is
 * chosen at run time.  They compute what the handlers compute: bit for bit
 * for mip, xray, minip and average; ea through a tabulated transfer
 * function (within 1/255 of the handlers, tested). */
#ifndef SC_KERNEL_H
#define SC_KERNEL_H

#include "core/internal.h"

#define SC_TF_TABLE 4096   /* entries of the tabulated ea transfer function */

typedef struct sc_kernel_frame {
    const void *data;       /* permuted layout: (x,y,z) at x + n0·(y + n1·z) */
    int64_t n0, n1;
    float slope, inter;
    sc_window win;          /* the classifier's resolved window */
    float stop;             /* ea: termination threshold (2: off) */
    float full_length;      /* ea: the length table[0] is for */
    const float *table[2];  /* ea: premultiplied (α·r, α·g, α·b, α) over t
                               for the full and the half length */
} sc_kernel_frame;

typedef void (*sc_span_fn)(const sc_kernel_frame *kf, const sc_span *sp,
                           float length, float *acc);

enum { SC_KT_U8, SC_KT_U16, SC_KT_I16, SC_KT_F32, SC_KT_COUNT };
enum { SC_KR_NEAREST, SC_KR_BILINEAR, SC_KR_COUNT };
enum { SC_KM_MIP, SC_KM_XRAY, SC_KM_MINIP, SC_KM_AVERAGE, SC_KM_EA, SC_KM_COUNT };

typedef sc_span_fn sc_kernel_table[SC_KT_COUNT][SC_KR_COUNT][SC_KM_COUNT];

typedef enum sc_isa { SC_ISA_SCALAR = 0, SC_ISA_SSE2, SC_ISA_AVX2, SC_ISA_NEON,
                      SC_ISA_COUNT } sc_isa;

/* Fills the table of one instruction set; returns 0 when this build or CPU
 * has none. */
int sc_kernels_scalar(sc_kernel_table t);
int sc_kernels_sse2(sc_kernel_table t);
int sc_kernels_avx2(sc_kernel_table t);
int sc_kernels_neon(sc_kernel_table t);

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
    float *tables;          /* owned: 2 × SC_TF_TABLE × 4 floats (ea) */
} sc_kernel;

/* Picks the fused kernel for the active handlers and the frame (whose
 * vol must be the permuted layout, x contiguous), tabulating the transfer
 * function for ea.  Returns 1 with k filled, 0 when no kernel applies (the
 * engine then runs the handlers), or -1 on out of memory. */
int sc_kernel_setup(sc_kernel *k, sc_isa isa, const sc_frame *fr,
                    sc_handler *const h[SC_STAGE_COUNT], int need_grad,
                    float stop);
void sc_kernel_release(sc_kernel *k);

#endif
