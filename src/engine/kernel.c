/* Choosing a fused kernel: the instruction set of this CPU, the handler
 * combination, and the tabulated transfer function for ea. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "engine/kernel.h"
#include "core/alloc.h"

extern const sc_handler_class sc_resample_nearest, sc_resample_bilinear;
extern const sc_handler_class sc_classify_window, sc_classify_ramp, sc_classify_lut;
extern const sc_handler_class sc_integrate_mip, sc_integrate_xray,
    sc_integrate_minip, sc_integrate_average, sc_integrate_ea;

static sc_kernel_table tables[SC_ISA_COUNT];
static int available[SC_ISA_COUNT];
static pthread_once_t once = PTHREAD_ONCE_INIT;

static void init_tables(void)
{
    available[SC_ISA_SCALAR] = sc_kernels_scalar(tables[SC_ISA_SCALAR]);
    available[SC_ISA_SSE2] = sc_kernels_sse2(tables[SC_ISA_SSE2]);
    available[SC_ISA_NEON] = sc_kernels_neon(tables[SC_ISA_NEON]);
#if defined(__x86_64__) && defined(__GNUC__)
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2"))
        available[SC_ISA_AVX2] = sc_kernels_avx2(tables[SC_ISA_AVX2]);
#endif
}

const char *sc_isa_name(sc_isa isa)
{
    static const char *const names[SC_ISA_COUNT] = {"scalar", "sse2", "avx2", "neon"};
    return (unsigned)isa < SC_ISA_COUNT ? names[isa] : "invalid";
}

sc_isa sc_isa_best(void)
{
    const char *env = getenv("SC_ISA");
    pthread_once(&once, init_tables);
    if (env)
        for (int i = 0; i < SC_ISA_COUNT; i++)
            if (!strcmp(env, sc_isa_name((sc_isa)i)) && available[i])
                return (sc_isa)i;
    for (int i = SC_ISA_COUNT - 1; i > 0; i--)
        if (available[i] && i != SC_ISA_SSE2)
            return (sc_isa)i;
    return available[SC_ISA_SSE2] ? SC_ISA_SSE2 : SC_ISA_SCALAR;
}

sc_span_fn sc_kernel_get(sc_isa isa, int type, int resample, int mode)
{
    pthread_once(&once, init_tables);
    if ((unsigned)isa >= SC_ISA_COUNT || !available[isa] ||
        (unsigned)type >= SC_KT_COUNT || (unsigned)resample >= SC_KR_COUNT ||
        (unsigned)mode >= SC_KM_COUNT)
        return NULL;
    return tables[isa][type][resample][mode];
}

/* Premultiplied (α·r, α·g, α·b, α) at t = k/(N−1) for a sample standing
 * for `length`, with the ea integrator's opacity correction. */
static void tabulate(const sc_handler *cls, float length, float *out)
{
    enum { CHUNK = 256 };
    float t[CHUNK], rgba[4 * CHUNK];
    for (int k0 = 0; k0 < SC_TF_TABLE; k0 += CHUNK) {
        int n = SC_TF_TABLE - k0 < CHUNK ? SC_TF_TABLE - k0 : CHUNK;
        for (int m = 0; m < n; m++)
            t[m] = (float)(k0 + m) / (float)(SC_TF_TABLE - 1);
        cls->cls->transfer(cls, n, t, rgba);
        for (int m = 0; m < n; m++) {
            const float *c = rgba + 4 * m;
            float *o = out + 4 * (size_t)(k0 + m);
            float a1 = c[3], alpha;
            if (!(a1 > 0.0f))
                alpha = 0.0f;
            else
                alpha = a1 >= 1.0f ? 1.0f : -expm1f(length * log1pf(-a1));
            o[0] = alpha * c[0];
            o[1] = alpha * c[1];
            o[2] = alpha * c[2];
            o[3] = alpha;
        }
    }
}

int sc_kernel_setup(sc_kernel *k, sc_isa isa, const sc_frame *fr,
                    sc_handler *const h[SC_STAGE_COUNT], int need_grad,
                    float stop)
{
    const sc_handler_class *rs = h[SC_RESAMPLE]->cls, *cl = h[SC_CLASSIFY]->cls;
    const sc_handler_class *in = h[SC_INTEGRATE]->cls;
    int type, res, mode;

    memset(k, 0, sizeof *k);
    if (rs == &sc_resample_nearest) res = SC_KR_NEAREST;
    else if (rs == &sc_resample_bilinear) res = SC_KR_BILINEAR;
    else return 0;
    /* the three classifiers keep their sc_window first in their state */
    if (cl != &sc_classify_window && cl != &sc_classify_ramp && cl != &sc_classify_lut)
        return 0;
    if (in == &sc_integrate_mip) mode = SC_KM_MIP;
    else if (in == &sc_integrate_xray) mode = SC_KM_XRAY;
    else if (in == &sc_integrate_minip) mode = SC_KM_MINIP;
    else if (in == &sc_integrate_average) mode = SC_KM_AVERAGE;
    else if (in == &sc_integrate_ea) mode = SC_KM_EA;
    else return 0;
    /* lit colours are per sample: the handlers do that */
    if (mode == SC_KM_EA && (need_grad || h[SC_SHADE]->cls->shade))
        return 0;
    switch (fr->vol->type) {
    case SC_U8: type = SC_KT_U8; break;
    case SC_U16: type = SC_KT_U16; break;
    case SC_I16: type = SC_KT_I16; break;
    case SC_F32: type = SC_KT_F32; break;
    default: return 0;
    }
    if (fr->stride[0] != 1 || fr->stride[1] != fr->n[0] ||
        fr->stride[2] != fr->n[0] * fr->n[1])
        return 0;
    k->span = sc_kernel_get(isa, type, res, mode);
    if (!k->span)
        return 0;
    k->kf.data = fr->vol->data;
    k->kf.n0 = fr->n[0];
    k->kf.n1 = fr->n[1];
    k->kf.slope = (float)fr->vol->slope;
    k->kf.inter = (float)fr->vol->inter;
    k->kf.win = *(const sc_window *)h[SC_CLASSIFY]->priv;
    k->kf.stop = stop;
    if (mode == SC_KM_EA) {
        /* the lengths of sc_slice_setup: delta, and half of it at the ends */
        float full = (float)fr->delta, half = (float)(0.5 * fr->delta);
        k->tables = sc_malloc(sizeof(float) * 8 * SC_TF_TABLE);
        if (!k->tables)
            return -1;
        tabulate(h[SC_CLASSIFY], full, k->tables);
        tabulate(h[SC_CLASSIFY], half, k->tables + 4 * SC_TF_TABLE);
        k->kf.full_length = full;
        k->kf.table[0] = k->tables;
        k->kf.table[1] = k->tables + 4 * SC_TF_TABLE;
    }
    return 1;
}

void sc_kernel_release(sc_kernel *k)
{
    free(k->tables);
    k->tables = NULL;
    k->span = NULL;
}
