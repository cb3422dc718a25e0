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

/* The classifier's transfer function at t = k/(SC_TF_TABLE−1): RGBA into
 * out (4 × SC_TF_TABLE floats), from which every ea table is made. */
static void sample_transfer(const sc_handler *cls, float *out)
{
    enum { CHUNK = 256 };
    float t[CHUNK];
    for (int k0 = 0; k0 < SC_TF_TABLE; k0 += CHUNK) {
        int n = SC_TF_TABLE - k0 < CHUNK ? SC_TF_TABLE - k0 : CHUNK;
        for (int m = 0; m < n; m++)
            t[m] = (float)(k0 + m) / (float)(SC_TF_TABLE - 1);
        cls->cls->transfer(cls, n, t, out + 4 * (size_t)k0);
    }
}

/* Premultiplied (α·r, α·g, α·b, α) of the sampled transfer function for a
 * sample standing for `length`, with the ea integrator's opacity
 * correction. */
static void tabulate(const float *rgba, float length, float *out)
{
    for (int k = 0; k < SC_TF_TABLE; k++) {
        const float *c = rgba + 4 * (size_t)k;
        float *o = out + 4 * (size_t)k;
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

/* Whether the integrator asks for pre-integrated ea (sc_fused_ea); never
 * for a label map, where a segment from one label to another passes no
 * labels in between. */
static int kernel_preintegrated(sc_handler *const h[SC_STAGE_COUNT])
{
    const sc_handler *in = h[SC_INTEGRATE];
    sc_fused_params fp;
    if (in->cls->fused != SC_FUSED_EA || !in->cls->fused_params ||
        (h[SC_CLASSIFY]->cls->flags & SC_HANDLER_CATEGORICAL))
        return 0;
    memset(&fp, 0, sizeof fp);
    in->cls->fused_params(in, &fp);
    return fp.ea.preintegrated != 0;
}

/* τ = −ln(1 − α₁) per unit length; α₁ = 1 is opaque within any segment */
static double extinction(double a1)
{
    const double tau_max = 1e4;
    double tau = !(a1 > 0.0) ? 0.0 : a1 >= 1.0 ? tau_max : -log1p(-a1);
    return tau > tau_max ? tau_max : tau;
}

int sc_pre_table_get(sc_pre_table *pt, const float *tf, double delta)
{
    enum { M = SC_TF_TABLE, N = SC_PRE_TABLE };
    const size_t tf_bytes = sizeof(float) * 4 * M;
    if (pt->table && pt->tf && pt->delta == delta && !memcmp(pt->tf, tf, tf_bytes))
        return 0;            /* the same transfer function and length */
    if (!pt->tf && !(pt->tf = sc_malloc(tf_bytes)))
        return -1;
    if (!pt->table && !(pt->table = sc_malloc(sizeof(float) * 4 * (size_t)N * N)))
        return -1;
    /* τ on the fine points */
    double *tau = sc_malloc(sizeof(double) * M);
    if (!tau)
        return -1;           /* pt->tf unchanged: the old table stays its own */
    memcpy(pt->tf, tf, tf_bytes);
    pt->delta = delta;
    for (int k = 0; k < M; k++)
        tau[k] = extinction(tf[4 * k + 3]);
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) {
            /* t linear from i/(N−1) to j/(N−1) along the segment, composited
             * front to back in max(1, |j − i|) steps at their midpoints */
            int ns = i > j ? i - j : j - i;
            if (ns < 1)
                ns = 1;
            double tf0 = (double)i / (N - 1), tb = (double)j / (N - 1);
            double h = delta / ns, C[3] = {0, 0, 0}, A = 0.0;
            for (int q = 0; q < ns; q++) {
                double tt = tf0 + (tb - tf0) * (q + 0.5) / ns;
                double p = tt * (M - 1);
                int k = (int)p;
                if (k > M - 2) k = M - 2;
                double w = p - k;
                double ta = tau[k] + w * (tau[k + 1] - tau[k]);
                double alpha = ta > 0.0 ? -expm1(-ta * h) : 0.0;
                double g = (1.0 - A) * alpha;
                for (int c = 0; c < 3; c++)
                    C[c] += g * (tf[4 * k + c] + w * (tf[4 * (k + 1) + c] - tf[4 * k + c]));
                A += g;
            }
            if (!(A > 1e-12))
                A = C[0] = C[1] = C[2] = 0.0;   /* a clean zero to skip */
            float *o = pt->table + 4 * ((size_t)i * N + j);
            for (int c = 0; c < 3; c++)
                o[c] = (float)C[c];
            o[3] = (float)A;
        }
    free(tau);
    return 0;
}

void sc_pre_table_free(sc_pre_table *pt)
{
    free(pt->tf);
    free(pt->table);
    memset(pt, 0, sizeof *pt);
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
    kf->gop = fp.phong.gradient_opacity;
    kf->go_lo = fp.phong.gradient_lo;
    kf->go_k = fp.phong.gradient_k;
    /* the shader's 1e-20 on |e|², in the encoded units (SC_GRAD_UNIT /
     * scale per value unit per index) */
    double u = SC_GRAD_UNIT / grad_scale;
    kf->tiny = (float)(1e-20 * u * u);
    kf->go_norm = (float)(fp.phong.gnorm / u);
    for (int k = 0; k < SC_SPEC_TABLE; k++) {
        float nh = (float)k / (float)(SC_SPEC_TABLE - 1);
        float v = k ? fp.phong.specular * powf(nh, fp.phong.shininess) : 0.0f;
        /* no subnormals: they would cost the kernel a microcode assist
         * per sample, for an invisible 1e-30 */
        spec[k] = v < 1e-30f ? 0.0f : v;
    }
    kf->spec = spec;
}

/* The lit kernel's |e|² is Σ gd[q]·g_q², the diagonal of Mᵀ·M: exact when
 * the voxel axes are orthogonal (voxel space; patient space of every
 * acquisition but a sheared one, e.g. a tilted gantry, whose frames the
 * handlers light). */
static int gradient_diagonal(const double M[9])
{
    double d = 0.0, off = 0.0;
    for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
            double v = M[p] * M[q] + M[3 + p] * M[3 + q] + M[6 + p] * M[6 + q];
            if (p == q)
                d = v > d ? v : d;
            else
                off = fabs(v) > off ? fabs(v) : off;
        }
    return off <= 1e-9 * d;
}

int sc_kernel_setup(sc_kernel *k, sc_isa isa, const sc_frame *fr,
                    sc_handler *const h[SC_STAGE_COUNT], int need_grad,
                    float stop, int16_t *const grad[3], double grad_scale,
                    sc_pre_table *pre_cache)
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
            if (!grad || !gradient_diagonal(fr->grad_to_eye))
                return 0;
            mode = SC_KM_EA_LIT;
        } else if (need_grad || h[SC_SHADE]->cls->fused != SC_FUSED_UNLIT) {
            return 0;
        }
        if (pre_cache && mode == SC_KM_EA && kernel_preintegrated(h))
            mode = SC_KM_EA_PRE;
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
    if (mode >= SC_KM_EA) {
        /* the lengths of sc_slice_setup: delta, and half of it at the ends */
        float full = (float)fr->delta, half = (float)(0.5 * fr->delta);
        const int pre = mode == SC_KM_EA_PRE;
        /* the sampled transfer function, then the per-length tables
         * (one sample per slice) and the specular table (lit) */
        k->tables = sc_malloc(sizeof(float) * (12 * SC_TF_TABLE + SC_SPEC_TABLE));
        if (!k->tables)
            return -1;
        float *rgba = k->tables + 8 * SC_TF_TABLE;
        sample_transfer(h[SC_CLASSIFY], rgba);
        if (mode == SC_KM_EA_LIT)
            lit_setup(&k->kf, fr, h[SC_SHADE], grad, grad_scale,
                      k->tables + 12 * SC_TF_TABLE);
        if (pre) {
            /* one segment per pair of slices: the pre-integration table
             * alone (the per-length tables stay unmade, unread) */
            const sc_factor *f = fr->factor;
            if (sc_pre_table_get(pre_cache, rgba, fr->delta))
                return -1;
            k->kf.pre = pre_cache->table;
            for (int q = 0; q < 2; q++) {
                k->kf.shear[q] = f->shear[q];
                k->kf.trans[q] = f->trans[q];
            }
            k->kf.z_first = f->z_first;
            k->kf.z_step = f->z_step;
            k->kf.nz = f->n[2];
            return 1;
        }
        tabulate(rgba, full, k->tables);
        tabulate(rgba, half, k->tables + 4 * SC_TF_TABLE);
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
