/* Choosing a fused kernel: the instruction set of this CPU, the kernel
 * for what the active handlers' classes declare (sc_handler_class.fused:
 * never a handler's address, so a class that declares nothing runs its
 * callbacks), and the tabulated transfer function for ea. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "engine/kernel.h"
#include "engine/gradient.h"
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
    case SC_FUSED_MIP: return SC_KM_MIP;
    case SC_FUSED_XRAY: return SC_KM_XRAY;
    case SC_FUSED_MINIP: return SC_KM_MINIP;
    case SC_FUSED_AVERAGE: return SC_KM_AVERAGE;
    case SC_FUSED_EA: return SC_KM_EA;
    default: return -1;
    }
}

int sc_kernel_wants_gradients(sc_handler *const h[SC_STAGE_COUNT], int need_grad)
{
    return need_grad && h[SC_INTEGRATE]->cls->fused == SC_FUSED_EA &&
           h[SC_SHADE]->cls->fused == SC_FUSED_PHONG && h[SC_SHADE]->cls->fused_params;
}

/* The lit part of the frame: the shader's lighting, the gradients, the
 * specular table (into spec, SC_SPEC_TABLE floats). */
static void lit_setup(sc_kernel_frame *kf, const sc_frame *fr, const sc_handler *shade,
                      int16_t *const grad[3], double grad_scale, float *spec)
{
    const double *M = fr->grad_to_eye;
    sc_fused_params fp;
    memset(&fp, 0, sizeof fp);
    shade->cls->fused_params(shade, &fp);
    for (int q = 0; q < 3; q++) {
        double d = 0.0, l = 0.0, h = 0.0;
        for (int r = 0; r < 3; r++) {
            d += M[3 * r + q] * M[3 * r + q];
            l += M[3 * r + q] * fp.phong.l[r];
            h += M[3 * r + q] * fp.phong.hv[r];
        }
        kf->grad[q] = grad[q];
        kf->gd[q] = (float)d;
        kf->l[q] = (float)l;
        kf->hv[q] = (float)h;
    }
    kf->ambient = fp.phong.ambient;
    kf->diffuse = fp.phong.diffuse;
    kf->two_sided = fp.phong.two_sided;
    /* the shader's 1e-20 on |e|², in the encoded units (SC_GRAD_UNIT /
     * scale per value unit per index) */
    double u = SC_GRAD_UNIT / grad_scale;
    kf->tiny = (float)(1e-20 * u * u);
    for (int k = 0; k < SC_SPEC_TABLE; k++) {
        float nh = (float)k / (float)(SC_SPEC_TABLE - 1);
        float v = k ? fp.phong.specular * powf(nh, fp.phong.shininess) : 0.0f;
        /* no subnormals: they would cost the kernel a microcode assist
         * per sample, for an invisible 1e-30 */
        spec[k] = v < 1e-30f ? 0.0f : v;
    }
    kf->spec = spec;
}

int sc_kernel_setup(sc_kernel *k, sc_isa isa, const sc_frame *fr,
                    sc_handler *const h[SC_STAGE_COUNT], int need_grad,
                    float stop, int16_t *const grad[3], double grad_scale)
{
    const sc_handler_class *cl = h[SC_CLASSIFY]->cls;
    const int type = kernel_type(fr->vol->type);
    const int res = kernel_resampler(h[SC_RESAMPLE]->cls->fused);
    int mode = kernel_mode(h[SC_INTEGRATE]->cls->fused);
    sc_fused_params fp;

    memset(k, 0, sizeof *k);
    if (type < 0 || res < 0 || mode < 0)
        return 0;
    if (cl->fused != SC_FUSED_WINDOW || !cl->fused_params)
        return 0;
    /* ea composites the classified colours through the classifier's
     * transfer function tabulated, unlit or lit by Phong from the encoded
     * gradients */
    if (mode == SC_KM_EA) {
        if (!cl->transfer)
            return 0;
        if (sc_kernel_wants_gradients(h, need_grad)) {
            if (!grad)
                return 0;
            mode = SC_KM_EA_LIT;
        } else if (need_grad || h[SC_SHADE]->cls->fused != SC_FUSED_UNLIT) {
            return 0;
        }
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
    memset(&fp, 0, sizeof fp);
    cl->fused_params(h[SC_CLASSIFY], &fp);
    k->kf.win.flo = fp.window.lo;
    k->kf.win.scale = fp.window.scale;
    k->kf.win.step = fp.window.step;
    k->kf.stop = stop;
    if (mode == SC_KM_EA || mode == SC_KM_EA_LIT) {
        /* the lengths of sc_slice_setup: delta, and half of it at the ends */
        float full = (float)fr->delta, half = (float)(0.5 * fr->delta);
        k->tables = sc_malloc(sizeof(float) * (8 * SC_TF_TABLE + SC_SPEC_TABLE));
        if (!k->tables)
            return -1;
        if (mode == SC_KM_EA_LIT)
            lit_setup(&k->kf, fr, h[SC_SHADE], grad, grad_scale,
                      k->tables + 8 * SC_TF_TABLE);
        tabulate(h[SC_CLASSIFY], full, k->tables);
        tabulate(h[SC_CLASSIFY], half, k->tables + 4 * SC_TF_TABLE);
        k->kf.full_length = full;
        if (mode == SC_KM_EA_LIT) {
            /* the t whose two table entries are not both transparent */
            int first = SC_TF_TABLE, last = -1;
            for (int i = 0; i < SC_TF_TABLE; i++)
                if (k->tables[4 * i + 3] > 0.0f) {
                    if (first == SC_TF_TABLE)
                        first = i;
                    last = i;
                }
            k->kf.t_vis[0] = last < 0 ? 2.0f : (float)(first - 1) / (float)(SC_TF_TABLE - 1);
            k->kf.t_vis[1] = last < 0 ? -1.0f : (float)(last + 1) / (float)(SC_TF_TABLE - 1);
        }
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
