/* Choosing a fused kernel: the instruction set of this CPU, the kernel
 * for what the active handlers' classes declare (sc_handler_class.fused:
 * never a handler's address, so a class that declares nothing runs its
 * callbacks), and the tabulated transfer function for ea. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "engine/kernel.h"
#include "core/alloc.h"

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

/* The table index of the volume's type, of what a resampler declares and
 * of what an integrator declares; -1 for none. */
static int kernel_type(sc_dtype t)
{
    switch (t) {
#define K_TYPE_(name, ctype, dtype) case dtype: return SC_KT_##name;
    SC_KERNEL_TYPES(K_TYPE_)
#undef K_TYPE_
    default: return -1;
    }
}

static int kernel_resampler(sc_fused f)
{
    switch (f) {
#define K_RES_(name) case SC_FUSED_##name: return SC_KR_##name;
    SC_KERNEL_RESAMPLERS(K_RES_)
#undef K_RES_
    default: return -1;
    }
}

static int kernel_mode(sc_fused f)
{
    switch (f) {
#define K_MODE_(name) case SC_FUSED_##name: return SC_KM_##name;
    SC_KERNEL_MODES(K_MODE_)
#undef K_MODE_
    default: return -1;
    }
}

int sc_kernel_setup(sc_kernel *k, sc_isa isa, const sc_frame *fr,
                    sc_handler *const h[SC_STAGE_COUNT], int need_grad,
                    float stop)
{
    const sc_handler_class *cl = h[SC_CLASSIFY]->cls;
    const int type = kernel_type(fr->vol->type);
    const int res = kernel_resampler(h[SC_RESAMPLE]->cls->fused);
    const int mode = kernel_mode(h[SC_INTEGRATE]->cls->fused);
    sc_fused_params fp;

    memset(k, 0, sizeof *k);
    if (type < 0 || res < 0 || mode < 0)
        return 0;
    if (cl->fused != SC_FUSED_WINDOW || !cl->fused_params)
        return 0;
    /* ea composites the classified colours, which must be unlit (lit ones
     * are per sample: the handlers do that), through the classifier's
     * transfer function tabulated */
    if (mode == SC_KM_EA &&
        (need_grad || h[SC_SHADE]->cls->fused != SC_FUSED_UNLIT || !cl->transfer))
        return 0;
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
    memset(&fp, 0, sizeof fp);
    cl->fused_params(h[SC_CLASSIFY], &fp);
    k->kf.win.flo = fp.window.lo;
    k->kf.win.scale = fp.window.scale;
    k->kf.win.step = fp.window.step;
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
