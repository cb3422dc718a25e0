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

/* Phong of one sample from its gradient g (encoded units): the light
 * factor ambient + diffuse·max(n·l, 0) and the specular term (shade/phong's
 * order of operations; the vector loop below does the same per lane). */
static inline __attribute__((always_inline)) void
k_phong(const sc_kernel_frame *kf, const float g[3], float *light, float *spec)
{
    const float len2 = kf->gd[0] * (g[0] * g[0]) + kf->gd[1] * (g[1] * g[1]) +
                       kf->gd[2] * (g[2] * g[2]);
    float nl = 1.0f, h = 1.0f;
    if (len2 > kf->tiny) {
        const float inv = -1.0f / sqrtf(len2);
        nl = (g[0] * kf->l[0] + g[1] * kf->l[1] + g[2] * kf->l[2]) * inv;
        h = (g[0] * kf->hv[0] + g[1] * kf->hv[1] + g[2] * kf->hv[2]) * inv;
        if (kf->two_sided) {
            nl = fabsf(nl);
            h = fabsf(h);
        }
    }
    *light = kf->ambient + kf->diffuse * (nl > 0.0f ? nl : 0.0f);
    *spec = h > 0.0f ? k_spec(kf, h) : 0.0f;
}

static inline __attribute__((always_inline)) void
k_body(const sc_kernel_frame *kf, const sc_span *sp, float length, float *acc,
       const int type, const int res, const int mode)
{
    const void *d = kf->data;
    const int64_t nx = kf->n0, ny = kf->n1;
    const float slope = kf->slope, inter = kf->inter;
    const sc_window win = kf->win;
    const float wx = sp->wx, wy = sp->wy;
    const int bilinear = res == SC_KR_BILINEAR;
    float tb[K_CHUNK + 16];   /* room for a last vector past the span */
    const int lit = mode == SC_KM_EA_LIT;
    float lb[K_CHUNK + 16], hb[K_CHUNK + 16];   /* lit: light factor, specular */
    const int16_t *const *gr = kf->grad;
    /* the first voxel of the row (rows: bilinear's two) and of the span */
    int64_t row0, row1, xi;
    if (bilinear) {
        row0 = (sc_clamp_i64(sp->yi, 0, ny - 1) + ny * sp->z) * nx;
        row1 = (sc_clamp_i64(sp->yi + 1, 0, ny - 1) + ny * sp->z) * nx;
        xi = sp->xi;
    } else {
        row0 = row1 = (sc_clamp_i64(sp->yi + (wy >= 0.5f), 0, ny - 1) + ny * sp->z) * nx;
        xi = sp->xi + (wx >= 0.5f);
    }
#if VW > 0
    /* the largest voxel a vector lane may read without clamping */
    const int64_t last = bilinear ? nx - 2 : nx - 1;
#endif
    /* ea: the table for this sample length */
    const float *tab = length < kf->full_length ? kf->table[1] : kf->table[0];
    const float stop = kf->stop;

    for (int m0 = 0; m0 < sp->n; m0 += K_CHUNK) {
        const int cn = sp->n - m0 < K_CHUNK ? sp->n - m0 : K_CHUNK;
        const int64_t xb = xi + m0;   /* voxel of sample m0 */
        int m = 0;
#if VW > 0
        {
            const k_vf vzero = {0}, vone = vzero + 1.0f;
            const k_vf vslope = vzero + slope, vinter = vzero + inter;
            const k_vf vflo = vzero + win.flo, vscale = vzero + win.scale;
            const k_vf vwx = vzero + wx, vwy = vzero + wy;
            /* vectors only where no index needs clamping (a first voxel
             * below 0 comes from rounding at the edge: scalar code) */
            if (xb >= 0) {
                /* the last vector may run past the span (not past the
                 * row): its extra lanes are computed and never used */
                for (; m < cn && xb + m + VW - 1 <= last; m += VW) {
                    k_vf a = k_vload(type, d, row0 + xb + m), v;
                    if (bilinear) {
                        k_vf b = k_vload(type, d, row0 + xb + m + 1);
                        k_vf c = k_vload(type, d, row1 + xb + m);
                        k_vf e = k_vload(type, d, row1 + xb + m + 1);
                        k_vf top = a + vwx * (b - a), bot = c + vwx * (e - c);
                        v = (top + vwy * (bot - top)) * vslope + vinter;
                    } else {
                        v = a * vslope + vinter;
                    }
                    k_vf t;
                    if (win.step) {
                        k_vi ge = v >= vflo;
                        t = (k_vf)((k_vi)vone & ge);
                    } else {
                        k_vf x = (v - vflo) * vscale;
                        k_vi pos = x > vzero;
                        x = (k_vf)((k_vi)x & pos);
                        k_vi lt = x < vone;
                        t = (k_vf)(((k_vi)x & lt) | ((k_vi)vone & ~lt));
                    }
                    memcpy(tb + m, &t, sizeof t);
                    /* lit: no light where no lane is visible */
                    if (lit && !K_ANY((t >= vzero + kf->t_vis[0]) & (t <= vzero + kf->t_vis[1]))) {
                        memcpy(lb + m, &vone, sizeof vone);
                        memcpy(hb + m, &vzero, sizeof vzero);
                    } else if (lit) {
                        /* the gradient resampled as the value is */
                        k_vf g[3];
                        for (int c = 0; c < 3; c++) {
                            const int16_t *gp = gr[c];
                            k_vf ga = k_vload(SC_KT_I16, gp, row0 + xb + m);
                            if (bilinear) {
                                k_vf gb = k_vload(SC_KT_I16, gp, row0 + xb + m + 1);
                                k_vf gc = k_vload(SC_KT_I16, gp, row1 + xb + m);
                                k_vf ge = k_vload(SC_KT_I16, gp, row1 + xb + m + 1);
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
                        k_vf inv = (vzero - 1.0f) / K_SQRT(safe);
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
                        memcpy(lb + m, &light, sizeof light);
                        memcpy(hb + m, &spec, sizeof spec);
                    }
                }
            }
        }
#endif
        for (; m < cn; m++) {
            const int64_t x0 = sc_clamp_i64(xb + m, 0, nx - 1);
            float v;
            if (bilinear) {
                const int64_t x1 = sc_clamp_i64(xb + m + 1, 0, nx - 1);
                const float a = k_voxel(type, d, row0 + x0), b = k_voxel(type, d, row0 + x1);
                const float c = k_voxel(type, d, row1 + x0), e = k_voxel(type, d, row1 + x1);
                const float top = a + wx * (b - a), bot = c + wx * (e - c);
                v = (top + wy * (bot - top)) * slope + inter;
            } else {
                v = k_voxel(type, d, row0 + x0) * slope + inter;
            }
            tb[m] = sc_window_apply(&win, v);
            if (lit) {
                float g[3];
                for (int c = 0; c < 3; c++) {
                    const int16_t *gp = gr[c];
                    g[c] = (float)gp[row0 + x0];
                    if (bilinear) {
                        const int64_t x1 = sc_clamp_i64(xb + m + 1, 0, nx - 1);
                        const float gb = (float)gp[row0 + x1], gc = (float)gp[row1 + x0];
                        const float ge = (float)gp[row1 + x1];
                        const float top = g[c] + wx * (gb - g[c]), bot = gc + wx * (ge - gc);
                        g[c] = top + wy * (bot - top);
                    }
                }
                if (tb[m] >= kf->t_vis[0] && tb[m] <= kf->t_vis[1])
                    k_phong(kf, g, lb + m, hb + m);
                else
                    lb[m] = 1.0f, hb[m] = 0.0f;
            }
        }

        /* integrate the chunk, as the integrate handlers do */
        float *ac = acc + 4 * (size_t)m0;
        for (m = 0; m < cn; m++) {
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
                const float light = lit ? lb[m] : 1.0f, spec = lit ? hb[m] : 0.0f;
#if VW > 0
                /* one pixel's RGBA as a 4-vector: the same operations */
                typedef float v4 __attribute__((vector_size(16)));
                v4 q0, q1, pv;
                memcpy(&q0, q, 16);
                memcpy(&q1, q + 4, 16);
                memcpy(&pv, p, 16);
                v4 c = q0 + w * (q1 - q0);
                if (mode == SC_KM_EA_LIT) {
                    /* colour·light + α·specular; α as it is */
                    const float a = c[3];
                    c = c * light + a * spec;
                    c[3] = a;
                }
                pv += g * c;
                memcpy(p, &pv, 16);
#else
                float c0 = q[0] + w * (q[4] - q[0]), c1 = q[1] + w * (q[5] - q[1]);
                float c2 = q[2] + w * (q[6] - q[2]), c3 = q[3] + w * (q[7] - q[3]);
                if (mode == SC_KM_EA_LIT) {
                    const float s = c3 * spec;
                    c0 = c0 * light + s;
                    c1 = c1 * light + s;
                    c2 = c2 * light + s;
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
