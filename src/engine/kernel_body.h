/* The fused span kernels of one instruction set.  Included once by each
 * instruction-set file (kernel_scalar.c, kernel_sse2.c, kernel_avx2.c,
 * kernel_neon.c) after it defines
 *   VW             the vector width in floats (0: plain scalar code, the
 *                  reference the others are tested against), and, where
 *                  VW > 0, optionally
 *   K_LOAD_<type>  for each SC_KERNEL_TYPES name, the instruction set's
 *                  widening load of VW voxels to VW floats (e.g. vpmovzxbd);
 *                  without them a generic vector conversion is used.
 *   K_ANY(mask)    whether any lane of a k_vi comparison mask is set
 *   K_GATHER(t, i) table t at the lanes' int32 indices i (a k_vf)
 *   K_SQRT(v)      the instruction set's square root of a k_vf (IEEE,
 *                correctly rounded like sqrtf); without it, sqrtf per lane
 *   SC_KERNELS_FN  the name of the table function to define (sc_kernels_sse2)
 * It defines SC_KERNELS_FN(table), which installs one kernel per
 * combination of SC_KERNEL_LIST and returns 1.
 *
 * One body, k_body, computes every combination; its voxel type, resampler
 * and mode are arguments, and each kernel of the list is a function that
 * calls it with constants.  k_body is always inlined, so the compiler
 * folds the branches on them and every kernel is the straight code of its
 * combination.  The vector part does exactly the scalar part's float
 * operations in the same order (no FMA contraction: the library is built
 * with -ffp-contract=off), so every instruction set gives the same bits. */

#define K_CHUNK 64

/* Voxel i of the volume as a float, for a constant type. */
static inline __attribute__((always_inline)) float k_voxel(int type, const void *d,
                                                            int64_t i)
{
    switch (type) {
#define K_VOXEL_(name, ctype, dtype)                                          \
    case SC_KT_##name: return (float)((const ctype *)d)[i];
        SC_KERNEL_TYPES(K_VOXEL_)
#undef K_VOXEL_
    }
    return 0.0f;
}

#if VW > 0
typedef float k_vf __attribute__((vector_size(VW * 4)));
typedef int32_t k_vi __attribute__((vector_size(VW * 4)));

#ifndef K_LOAD_U8
/* Generic widening loads of VW voxels: integers through int32 (one
 * instruction), floats as they are. */
#define K_GENERIC_LOAD_(name, ctype, dtype)                                   \
    static inline k_vf k_load_##name(const ctype *p)                          \
    {                                                                         \
        typedef ctype kv_ __attribute__((vector_size(VW * sizeof(ctype))));   \
        kv_ k;                                                                \
        memcpy(&k, p, sizeof k);                                              \
        if (SC_KT_##name == SC_KT_F32)                                        \
            return __builtin_convertvector(k, k_vf);                          \
        return __builtin_convertvector(__builtin_convertvector(k, k_vi), k_vf); \
    }
SC_KERNEL_TYPES(K_GENERIC_LOAD_)
#undef K_GENERIC_LOAD_
#define K_LOAD_U8(p) k_load_U8(p)
#define K_LOAD_U16(p) k_load_U16(p)
#define K_LOAD_I16(p) k_load_I16(p)
#define K_LOAD_F32(p) k_load_F32(p)
#endif

typedef uint32_t k_vu __attribute__((vector_size(VW * 4)));

#ifndef K_SQRT
static inline k_vf k_sqrt(k_vf v)
{
    for (int i = 0; i < VW; i++)
        v[i] = sqrtf(v[i]);
    return v;
}
#define K_SQRT(v) k_sqrt(v)
#endif

#ifndef K_ANY
/* Whether any lane of a comparison mask is set. */
static inline int k_vany(k_vi mask)
{
    int any = 0;
    for (int i = 0; i < VW; i++)
        any |= mask[i];
    return any != 0;
}
#define K_ANY(mask) k_vany(mask)
#endif

#ifndef K_GATHER
/* table[idx[i]] per lane */
static inline k_vf k_gather(const float *table, k_vi idx)
{
    k_vf r;
    for (int i = 0; i < VW; i++)
        r[i] = table[idx[i]];
    return r;
}
#define K_GATHER(table, idx) k_gather(table, idx)
#endif

/* Voxels i .. i+VW−1 as floats, for a constant type. */
static inline __attribute__((always_inline)) k_vf k_vload(int type, const void *d,
                                                           int64_t i)
{
    switch (type) {
#define K_VLOAD_(name, ctype, dtype)                                          \
    case SC_KT_##name: return (k_vf)K_LOAD_##name((const ctype *)d + i);
        SC_KERNEL_TYPES(K_VLOAD_)
#undef K_VLOAD_
    }
    return (k_vf){0};
}
#endif

/* The specular term at n·h = h > 0 from the table, linearly. */
static inline __attribute__((always_inline)) float k_spec(const sc_kernel_frame *kf, float h)
{
    const float fs = h * (float)(SC_SPEC_TABLE - 1);
    int j = (int)fs;
    j = j > SC_SPEC_TABLE - 2 ? SC_SPEC_TABLE - 2 : j;
    const float ws = fs - (float)j;
    return kf->spec[j] + ws * (kf->spec[j + 1] - kf->spec[j]);
}

/* The gradient opacity at |e| = mag (encoded units; 0: no gradient). */
static inline __attribute__((always_inline)) float k_gop(const sc_kernel_frame *kf, float mag)
{
    float go = (mag * kf->go_norm - kf->go_lo) * kf->go_k;
    go = go > 0.0f ? go : 0.0f;
    return go < 1.0f ? go : 1.0f;
}

/* Phong of one sample from its gradient g (encoded units): the light
 * factor ambient + diffuse·max(n·l, 0), the specular term and the
 * gradient opacity (shade/phong's order of operations; the vector loop
 * below does the same per lane). */
static inline __attribute__((always_inline)) void
k_phong(const sc_kernel_frame *kf, const float g[3], float *light, float *spec, float *gop)
{
    const float len2 = kf->gd[0] * (g[0] * g[0]) + kf->gd[1] * (g[1] * g[1]) +
                       kf->gd[2] * (g[2] * g[2]);
    float nl = 1.0f, h = 1.0f, mag = 0.0f;
    if (len2 > kf->tiny) {
        mag = sqrtf(len2);
        const float inv = -1.0f / mag;
        nl = (g[0] * kf->l[0] + g[1] * kf->l[1] + g[2] * kf->l[2]) * inv;
        h = (g[0] * kf->hv[0] + g[1] * kf->hv[1] + g[2] * kf->hv[2]) * inv;
        if (kf->two_sided) {
            nl = fabsf(nl);
            h = fabsf(h);
        }
    }
    *light = kf->ambient + kf->diffuse * (nl > 0.0f ? nl : 0.0f);
    *spec = h > 0.0f ? k_spec(kf, h) : 0.0f;
    *gop = kf->gop ? k_gop(kf, mag) : 1.0f;
}

#define K_INLINE static inline __attribute__((always_inline))

/* Where one slice's samples of a span read: the row (bilinear: the two
 * rows), the voxel of the first sample and the slice's weights. */
typedef struct k_rows {
    int64_t row0, row1, xi;
    float wx, wy;
} k_rows;

K_INLINE k_rows k_rows_at(int64_t nx, int64_t ny, int64_t z, int64_t yi, int64_t xi,
                          float wx, float wy, int bilinear)
{
    k_rows r = {0, 0, xi, wx, wy};
    if (bilinear) {
        r.row0 = (sc_clamp_i64(yi, 0, ny - 1) + ny * z) * nx;
        r.row1 = (sc_clamp_i64(yi + 1, 0, ny - 1) + ny * z) * nx;
    } else {
        r.row0 = r.row1 = (sc_clamp_i64(yi + (wy >= 0.5f), 0, ny - 1) + ny * z) * nx;
        r.xi = xi + (wx >= 0.5f);
    }
    return r;
}

/* The t of the sample reading voxel x of r (indices clamped). */
K_INLINE float k_sample(const sc_kernel_frame *kf, int type, const k_rows *r, int64_t x,
                        int bilinear)
{
    const void *d = kf->data;
    const int64_t nx = kf->n0, x0 = sc_clamp_i64(x, 0, nx - 1);
    float v;
    if (bilinear) {
        const int64_t x1 = sc_clamp_i64(x + 1, 0, nx - 1);
        const float a = k_voxel(type, d, r->row0 + x0), b = k_voxel(type, d, r->row0 + x1);
        const float c = k_voxel(type, d, r->row1 + x0), e = k_voxel(type, d, r->row1 + x1);
        const float top = a + r->wx * (b - a), bot = c + r->wx * (e - c);
        v = (top + r->wy * (bot - top)) * kf->slope + kf->inter;
    } else {
        v = k_voxel(type, d, r->row0 + x0) * kf->slope + kf->inter;
    }
    return sc_window_apply(&kf->win, v);
}

/* Lit: the light factor, specular term and gradient opacity of the
 * sample reading voxel x of r (indices clamped), 1, 0 and 1 where its t
 * reads only transparent table entries. */
K_INLINE void k_light(const sc_kernel_frame *kf, const k_rows *r, int64_t x, float t,
                      int bilinear, float *light, float *spec, float *gop)
{
    const int64_t nx = kf->n0, x0 = sc_clamp_i64(x, 0, nx - 1);
    const int64_t x1 = sc_clamp_i64(x + 1, 0, nx - 1);
    float g[3];
    if (!(t >= kf->t_vis[0] && t <= kf->t_vis[1])) {
        *light = 1.0f;
        *spec = 0.0f;
        *gop = 1.0f;
        return;
    }
    for (int c = 0; c < 3; c++) {
        const int16_t *gp = kf->grad[c];
        g[c] = (float)gp[r->row0 + x0];
        if (bilinear) {
            const float gb = (float)gp[r->row0 + x1], gc = (float)gp[r->row1 + x0];
            const float ge = (float)gp[r->row1 + x1];
            const float top = g[c] + r->wx * (gb - g[c]), bot = gc + r->wx * (ge - gc);
            g[c] = top + r->wy * (bot - top);
        }
    }
    k_phong(kf, g, light, spec, gop);
}

#if VW > 0
/* k_sample for the VW samples reading voxels x .. x+VW−1 (no clamping). */
K_INLINE k_vf k_vsample(const sc_kernel_frame *kf, int type, const k_rows *r, int64_t x,
                        int bilinear)
{
    const void *d = kf->data;
    const k_vf vzero = {0}, vone = vzero + 1.0f;
    const k_vf vflo = vzero + kf->win.flo, vscale = vzero + kf->win.scale;
    const k_vf vwx = vzero + r->wx, vwy = vzero + r->wy;
    k_vf a = k_vload(type, d, r->row0 + x), v;
    if (bilinear) {
        k_vf b = k_vload(type, d, r->row0 + x + 1);
        k_vf c = k_vload(type, d, r->row1 + x);
        k_vf e = k_vload(type, d, r->row1 + x + 1);
        k_vf top = a + vwx * (b - a), bot = c + vwx * (e - c);
        v = (top + vwy * (bot - top)) * (vzero + kf->slope) + (vzero + kf->inter);
    } else {
        v = a * (vzero + kf->slope) + (vzero + kf->inter);
    }
    if (kf->win.step) {
        k_vi ge = v >= vflo;
        return (k_vf)((k_vi)vone & ge);
    }
    k_vf xx = (v - vflo) * vscale;
    k_vi pos = xx > vzero;
    xx = (k_vf)((k_vi)xx & pos);
    k_vi lt = xx < vone;
    return (k_vf)(((k_vi)xx & lt) | ((k_vi)vone & ~lt));
}

/* k_light for VW samples (no clamping), into light[0..VW), spec[0..VW)
 * and gop[0..VW): the same operations per lane. */
K_INLINE void k_vlight(const sc_kernel_frame *kf, const k_rows *r, int64_t x, k_vf t,
                       int bilinear, float *light_out, float *spec_out, float *gop_out)
{
    const k_vf vzero = {0}, vone = vzero + 1.0f;
    const k_vf vwx = vzero + r->wx, vwy = vzero + r->wy;
    /* no light where no lane is visible */
    if (!K_ANY((t >= vzero + kf->t_vis[0]) & (t <= vzero + kf->t_vis[1]))) {
        memcpy(light_out, &vone, sizeof vone);
        memcpy(spec_out, &vzero, sizeof vzero);
        memcpy(gop_out, &vone, sizeof vone);
        return;
    }
    /* the gradient resampled as the value is */
    k_vf g[3];
    for (int c = 0; c < 3; c++) {
        const int16_t *gp = kf->grad[c];
        k_vf ga = k_vload(SC_KT_I16, gp, r->row0 + x);
        if (bilinear) {
            k_vf gb = k_vload(SC_KT_I16, gp, r->row0 + x + 1);
            k_vf gc = k_vload(SC_KT_I16, gp, r->row1 + x);
            k_vf ge = k_vload(SC_KT_I16, gp, r->row1 + x + 1);
            k_vf top = ga + vwx * (gb - ga), bot = gc + vwx * (ge - gc);
            ga = top + vwy * (bot - top);
        }
        g[c] = ga;
    }
    k_vf len2 = kf->gd[0] * (g[0] * g[0]) + kf->gd[1] * (g[1] * g[1]) +
                kf->gd[2] * (g[2] * g[2]);
    k_vi has = len2 > vzero + kf->tiny;
    /* lanes without a gradient divide 1 by sqrt(1) */
    k_vf safe = (k_vf)(((k_vi)len2 & has) | ((k_vi)vone & ~has));
    k_vf mag = K_SQRT(safe);
    k_vf inv = (vzero - 1.0f) / mag;
    k_vf nl = (g[0] * kf->l[0] + g[1] * kf->l[1] + g[2] * kf->l[2]) * inv;
    k_vf h = (g[0] * kf->hv[0] + g[1] * kf->hv[1] + g[2] * kf->hv[2]) * inv;
    if (kf->two_sided) {
        const k_vi abs_mask = (k_vi){0} + 0x7fffffff;
        nl = (k_vf)((k_vi)nl & abs_mask);
        h = (k_vf)((k_vi)h & abs_mask);
    }
    nl = (k_vf)(((k_vi)nl & has) | ((k_vi)vone & ~has));
    h = (k_vf)(((k_vi)h & has) | ((k_vi)vone & ~has));
    k_vi pos = nl > vzero;
    k_vf light = kf->ambient + kf->diffuse * (k_vf)((k_vi)nl & pos);
    /* the specular table at h, 0 where h <= 0 */
    k_vi hpos = h > vzero;
    k_vf fs = h * (float)(SC_SPEC_TABLE - 1);
    k_vi j = __builtin_convertvector(fs, k_vi);
    j = (k_vi)((j & (j <= SC_SPEC_TABLE - 2)) |
               ((j > SC_SPEC_TABLE - 2) & (SC_SPEC_TABLE - 2)));
    j &= hpos;   /* lanes with h <= 0 (or NaN) read entry 0 */
    k_vf ws = fs - __builtin_convertvector(j, k_vf);
    k_vf s0 = K_GATHER(kf->spec, j), s1 = K_GATHER(kf->spec + 1, j);
    k_vf spec = (k_vf)((k_vi)(s0 + ws * (s1 - s0)) & hpos);
    memcpy(light_out, &light, sizeof light);
    memcpy(spec_out, &spec, sizeof spec);
    if (kf->gop) {
        /* k_gop per lane, |e| 0 where there is no gradient */
        mag = (k_vf)((k_vi)mag & has);
        k_vf go = (mag * kf->go_norm - kf->go_lo) * kf->go_k;
        k_vi gpos = go > vzero;
        go = (k_vf)((k_vi)go & gpos);
        k_vi glt = go < vone;
        go = (k_vf)(((k_vi)go & glt) | ((k_vi)vone & ~glt));
        memcpy(gop_out, &go, sizeof go);
    } else {
        memcpy(gop_out, &vone, sizeof vone);
    }
}
#endif

/* Integrates cn samples of t (pre: fb, the front t; lit: lb, hb, gb, the
 * light, the specular term and the gradient opacity) into the pixels ac,
 * as the integrate handlers do. */
K_INLINE void k_composite(const sc_kernel_frame *kf, int mode, int cn, const float *tb,
                          const float *fb, const float *lb, const float *hb,
                          const float *gb, float length, float *ac)
{
    /* ea: the table for this sample length */
    const float *tab = length < kf->full_length ? kf->table[1] : kf->table[0];
    const float stop = kf->stop;
    for (int m = 0; m < cn; m++) {
        float *p = ac + 4 * m;
        const float t = tb[m];
        switch (mode) {
        case SC_KM_MIP:
            p[0] = t > p[0] ? t : p[0];
            break;
        case SC_KM_XRAY:
            p[0] += t * length;
            break;
        case SC_KM_MINIP:
            p[0] = t < p[0] ? t : p[0];
            p[1] = 1.0f;
            break;
        case SC_KM_AVERAGE:
            p[0] += t * length;
            p[1] += length;
            break;
        case SC_KM_EA_PRE: {
            /* the segment (front, back) from the table, bilinearly */
            enum { N = SC_PRE_TABLE };
            const float ff = fb[m] * (float)(N - 1), bb = t * (float)(N - 1);
            int i = (int)ff, j = (int)bb;
            i = i > N - 2 ? N - 2 : i;
            j = j > N - 2 ? N - 2 : j;
            const float wf = ff - (float)i, wb = bb - (float)j;
            const float *q = kf->pre + 4 * ((size_t)i * N + (size_t)j);
            const float g = p[3] < stop ? 1.0f - p[3] : 0.0f;
#if VW > 0
            typedef float v4 __attribute__((vector_size(16)));
            v4 q00, q01, q10, q11, pv;
            memcpy(&q00, q, 16);
            memcpy(&q01, q + 4, 16);
            memcpy(&q10, q + 4 * N, 16);
            memcpy(&q11, q + 4 * N + 4, 16);
            memcpy(&pv, p, 16);
            v4 c0 = q00 + wb * (q01 - q00), c1 = q10 + wb * (q11 - q10);
            v4 c = c0 + wf * (c1 - c0);
            pv += g * c;
            memcpy(p, &pv, 16);
#else
            for (int k = 0; k < 4; k++) {
                const float c0 = q[k] + wb * (q[4 + k] - q[k]);
                const float c1 = q[4 * N + k] + wb * (q[4 * N + 4 + k] - q[4 * N + k]);
                p[k] += g * (c0 + wf * (c1 - c0));
            }
#endif
            break;
        }
        case SC_KM_EA:
        case SC_KM_EA_LIT: {
            /* branch-free: an opaque pixel (p[3] >= stop) or a
             * transparent sample adds exactly nothing */
            const float fi = t * (float)(SC_TF_TABLE - 1);
            int i = (int)fi;
            i = i > SC_TF_TABLE - 2 ? SC_TF_TABLE - 2 : i;
            const float w = fi - (float)i;
            const float *q = tab + 4 * i;
            const float g = p[3] < stop ? 1.0f - p[3] : 0.0f;
            /* lit: premultiplied colour·light + α·specular */
            const int lit = mode == SC_KM_EA_LIT;
            const float light = lit ? lb[m] : 1.0f, spec = lit ? hb[m] : 0.0f;
            /* gradient opacity: α_L (the table's, for this length) becomes
             * 1 − (1 − α_L)^go, the colour scaled with it; go 0 adds
             * nothing */
            float gs = 1.0f, ga = 0.0f;
            if (lit && kf->gop && gb[m] < 1.0f) {
                const float a = q[3] + w * (q[7] - q[3]);
                if (!(gb[m] > 0.0f) || !(a > 0.0f))
                    continue;
                ga = -expm1f(gb[m] * log1pf(-a));
                gs = ga / a;
            }
#if VW > 0
            /* one pixel's RGBA as a 4-vector: the same operations */
            typedef float v4 __attribute__((vector_size(16)));
            v4 q0, q1, pv;
            memcpy(&q0, q, 16);
            memcpy(&q1, q + 4, 16);
            memcpy(&pv, p, 16);
            v4 c = q0 + w * (q1 - q0);
            if (lit) {
                /* colour·light + α·specular; α as it is */
                const float a = c[3];
                c = c * light + a * spec;
                c[3] = a;
                if (gs != 1.0f) {
                    c = c * gs;
                    c[3] = ga;
                }
            }
            pv += g * c;
            memcpy(p, &pv, 16);
#else
            float c0 = q[0] + w * (q[4] - q[0]), c1 = q[1] + w * (q[5] - q[1]);
            float c2 = q[2] + w * (q[6] - q[2]), c3 = q[3] + w * (q[7] - q[3]);
            if (lit) {
                const float s = c3 * spec;
                c0 = c0 * light + s;
                c1 = c1 * light + s;
                c2 = c2 * light + s;
                if (gs != 1.0f) {
                    c0 *= gs;
                    c1 *= gs;
                    c2 *= gs;
                    c3 = ga;
                }
            }
            p[0] += g * c0;
            p[1] += g * c1;
            p[2] += g * c2;
            p[3] += g * c3;
#endif
            break;
        }
        }
    }
}

/* pre: where the same ray samples the front slice (the slice before in
 * front-to-back order), from the factorization's offsets as
 * sc_slice_setup computes them; 0 when the ray starts on this slice (no
 * segment ends here). */
K_INLINE int k_front(const sc_kernel_frame *kf, const sc_span *sp, int bilinear, k_rows *fr)
{
    const int64_t z = sp->z + kf->z_org;     /* the factorization's slice */
    if (kf->nz > 1 && z == kf->z_first)
        return 0;
    const int64_t step = kf->nz > 1 ? kf->z_step : 0;
    const double ox = kf->shear[0] * (double)z + kf->trans[0];
    const double oy = kf->shear[1] * (double)z + kf->trans[1];
    const double fox = kf->shear[0] * (double)(z - step) + kf->trans[0];
    const double foy = kf->shear[1] * (double)(z - step) + kf->trans[1];
    const double bx = floor(-ox), by = floor(-oy), fbx = floor(-fox), fby = floor(-foy);
    *fr = k_rows_at(kf->n0, kf->n1, sp->z - step, sp->yi - (int64_t)by + (int64_t)fby,
                    sp->xi - (int64_t)bx + (int64_t)fbx, (float)(-fox - fbx),
                    (float)(-foy - fby), bilinear);
    return 1;
}

K_INLINE void k_body(const sc_kernel_frame *kf, const sc_span *sp, float length, float *acc,
                     const int type, const int res, const int mode)
{
    const int bilinear = res == SC_KR_BILINEAR;
    const int lit = mode == SC_KM_EA_LIT, pre = mode == SC_KM_EA_PRE;
    /* room for a last vector past the span; fb: pre's front t; lb, hb:
     * lit's light factor, specular term and gradient opacity */
    float tb[K_CHUNK + 16], fb[K_CHUNK + 16], lb[K_CHUNK + 16], hb[K_CHUNK + 16];
    float gb[K_CHUNK + 16];
    const k_rows r = k_rows_at(kf->n0, kf->n1, sp->z, sp->yi, sp->xi, sp->wx, sp->wy, bilinear);
    k_rows fr = r;
    if (pre && !k_front(kf, sp, bilinear, &fr))
        return;
#if VW > 0
    /* the largest voxel a vector lane may read without clamping */
    const int64_t last = bilinear ? kf->n0 - 2 : kf->n0 - 1;
#endif
    for (int m0 = 0; m0 < sp->n; m0 += K_CHUNK) {
        const int cn = sp->n - m0 < K_CHUNK ? sp->n - m0 : K_CHUNK;
        const int64_t xb = r.xi + m0, fxb = fr.xi + m0;   /* voxels of sample m0 */
        int m = 0;
#if VW > 0
        /* vectors only where no index needs clamping (a first voxel below
         * 0 comes from rounding at the edge: scalar code); the last vector
         * may run past the span (not past the row): its extra lanes are
         * computed and never used */
        if (xb >= 0 && (!pre || fxb >= 0))
            for (; m < cn && xb + m + VW - 1 <= last && (!pre || fxb + m + VW - 1 <= last);
                 m += VW) {
                k_vf t = k_vsample(kf, type, &r, xb + m, bilinear);
                memcpy(tb + m, &t, sizeof t);
                if (pre) {
                    k_vf ft = k_vsample(kf, type, &fr, fxb + m, bilinear);
                    memcpy(fb + m, &ft, sizeof ft);
                }
                if (lit)
                    k_vlight(kf, &r, xb + m, t, bilinear, lb + m, hb + m, gb + m);
            }
#endif
        for (; m < cn; m++) {
            tb[m] = k_sample(kf, type, &r, xb + m, bilinear);
            if (pre)
                fb[m] = k_sample(kf, type, &fr, fxb + m, bilinear);
            if (lit)
                k_light(kf, &r, xb + m, tb[m], bilinear, lb + m, hb + m, gb + m);
        }
        k_composite(kf, mode, cn, tb, fb, lb, hb, gb, length, acc + 4 * (size_t)m0);
    }
}

/* One kernel per combination of the list, and the table of them. */
#define K_NAME_(type, res, mode) kern_##type##_##res##_##mode
#define K_KERNEL_(type, res, mode)                                            \
    static void K_NAME_(type, res, mode)(const sc_kernel_frame *kf,           \
                                         const sc_span *sp, float length,     \
                                         float *acc)                          \
    {                                                                         \
        k_body(kf, sp, length, acc, SC_KT_##type, SC_KR_##res, SC_KM_##mode); \
    }
SC_KERNEL_LIST(K_KERNEL_)
#undef K_KERNEL_

/* The including file names its table function (sc_kernels_scalar, ...). */
int SC_KERNELS_FN(sc_kernel_table t)
{
#define K_ENTRY_(type, res, mode)                                             \
    t[SC_KT_##type][SC_KR_##res][SC_KM_##mode] = K_NAME_(type, res, mode);
    SC_KERNEL_LIST(K_ENTRY_)
#undef K_ENTRY_
    return 1;
}
#undef K_NAME_
