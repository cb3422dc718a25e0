/* The body of one fused span kernel, included once per combination with
 *   KT    the voxel type (uint8_t, uint16_t, int16_t, float)
 *   KTN   its name in identifiers (u8, u16, i16, f32)
 *   KFLOAT 1 for float voxels
 *   KRES  0 nearest, 1 bilinear
 *   KMODE SC_KM_* number (0 mip, 1 xray, 2 minip, 3 average, 4 ea)
 * and, from the instruction-set file, VW: the vector width in floats
 * (0: plain scalar code, the reference).  The vector part does exactly the
 * scalar part's float operations in the same order (no FMA contraction:
 * the library is built with -ffp-contract=off), so every instruction set
 * gives the same bits. */

#define K_CAT_(a, b, c, d) kern_##a##_##b##_##c##_##d
#define K_CAT(a, b, c, d) K_CAT_(a, b, c, d)
#define K_FN K_CAT(KTN, KRES, KMODE, VW)

#ifndef K_CHUNK
#define K_CHUNK 64
/* scalar window: the classifiers' sc_window_apply */
static inline float k_window(const sc_window *w, float v)
{
    if (w->step)
        return v >= w->flo ? 1.0f : 0.0f;
    return sc_clamp01((v - w->flo) * w->scale);
}
#endif

#if VW > 0 && !defined(K_LOAD_ISA)
#define K_GEN_ K_CAT(load, KTN, KRES, KMODE)
typedef float K_CAT(vf, KTN, KRES, KMODE) __attribute__((vector_size(VW * 4)));
/* widen VW voxels to floats: integers through int32 */
static inline K_CAT(vf, KTN, KRES, KMODE) K_GEN_(const KT *ptr)
{
    typedef KT kv_ __attribute__((vector_size(VW * sizeof(KT))));
    kv_ k;
    memcpy(&k, ptr, sizeof k);
#if KFLOAT
    return (K_CAT(vf, KTN, KRES, KMODE))k;
#else
    typedef int32_t vi_ __attribute__((vector_size(VW * 4)));
    return __builtin_convertvector(__builtin_convertvector(k, vi_), K_CAT(vf, KTN, KRES, KMODE));
#endif
}
#define k_load_generic K_GEN_
#endif

static void K_FN(const sc_kernel_frame *kf, const sc_span *sp, float length,
                 float *acc)
{
    const KT *d = (const KT *)kf->data;
    const int64_t nx = kf->n0, ny = kf->n1;
    const float slope = kf->slope, inter = kf->inter;
    const sc_window win = kf->win;
    float tb[K_CHUNK + 16];   /* room for a last vector past the span */
#if KRES == 1
    const int64_t y0 = sc_clamp_i64(sp->yi, 0, ny - 1);
    const int64_t y1 = sc_clamp_i64(sp->yi + 1, 0, ny - 1);
    const KT *r0 = d + (y0 + ny * sp->z) * nx, *r1 = d + (y1 + ny * sp->z) * nx;
    const float wx = sp->wx, wy = sp->wy;
    const int64_t xi = sp->xi;
#else
    const int64_t yy = sc_clamp_i64(sp->yi + (sp->wy >= 0.5f), 0, ny - 1);
    const KT *r0 = d + (yy + ny * sp->z) * nx;
    const int64_t xi = sp->xi + (sp->wx >= 0.5f);
#endif
#if VW > 0
    /* the largest voxel a vector lane may read without clamping */
    const int64_t last = KRES == 1 ? nx - 2 : nx - 1;
#endif
#if KMODE == 4 /* ea */
    const float *tab = length < kf->full_length ? kf->table[1] : kf->table[0];
    const float stop = kf->stop;
#endif

    for (int m0 = 0; m0 < sp->n; m0 += K_CHUNK) {
        const int cn = sp->n - m0 < K_CHUNK ? sp->n - m0 : K_CHUNK;
        const int64_t xb = xi + m0;   /* voxel of sample m0 */
        int m = 0;
#if VW > 0
        {
            typedef float vf __attribute__((vector_size(VW * 4)));
            typedef int32_t vi __attribute__((vector_size(VW * 4)));
            /* integers widen to int32 first (one instruction), then to
             * float; floats are loaded as they are */
#ifdef K_LOAD_ISA
            /* the instruction set's widening load (e.g. vpmovzxbd) */
#define K_LOAD(ptr) ((vf)K_LOAD_ISA(KTN, ptr))
#else
#define K_LOAD(ptr) k_load_generic(ptr)
#endif
            const vf vzero = {0}, vone = vzero + 1.0f;
            const vf vslope = vzero + slope, vinter = vzero + inter;
            const vf vflo = vzero + win.flo, vscale = vzero + win.scale;
#if KRES == 1
            const vf vwx = vzero + wx, vwy = vzero + wy;
#endif
            /* vectors only where no index needs clamping (a first voxel
             * below 0 comes from rounding at the edge: scalar code) */
            if (xb >= 0) {
                /* the last vector may run past the span (not past the
                 * row): its extra lanes are computed and never used */
                for (; m < cn && xb + m + VW - 1 <= last; m += VW) {
                    vf a = K_LOAD(r0 + xb + m);
#if KRES == 1
                    vf b = K_LOAD(r0 + xb + m + 1);
                    vf c = K_LOAD(r1 + xb + m);
                    vf e = K_LOAD(r1 + xb + m + 1);
                    vf top = a + vwx * (b - a), bot = c + vwx * (e - c);
                    vf v = (top + vwy * (bot - top)) * vslope + vinter;
#else
                    vf v = a * vslope + vinter;
#endif
                    vf t;
                    if (win.step) {
                        vi ge = v >= vflo;
                        t = (vf)((vi)vone & ge);
                    } else {
                        vf x = (v - vflo) * vscale;
                        vi pos = x > vzero;
                        x = (vf)((vi)x & pos);
                        vi lt = x < vone;
                        t = (vf)(((vi)x & lt) | ((vi)vone & ~lt));
                    }
                    memcpy(tb + m, &t, sizeof t);
                }
            }
        }
#endif
        for (; m < cn; m++) {
#if KRES == 1
            const int64_t x0 = sc_clamp_i64(xb + m, 0, nx - 1);
            const int64_t x1 = sc_clamp_i64(xb + m + 1, 0, nx - 1);
            const float a = (float)r0[x0], b = (float)r0[x1];
            const float c = (float)r1[x0], e = (float)r1[x1];
            const float top = a + wx * (b - a), bot = c + wx * (e - c);
            const float v = (top + wy * (bot - top)) * slope + inter;
#else
            const int64_t x0 = sc_clamp_i64(xb + m, 0, nx - 1);
            const float v = (float)r0[x0] * slope + inter;
#endif
            tb[m] = k_window(&win, v);
        }

        /* integrate the chunk, as the integrate handlers do */
        float *ac = acc + 4 * (size_t)m0;
        for (m = 0; m < cn; m++) {
            float *p = ac + 4 * m;
            const float t = tb[m];
#if KMODE == 0 /* mip */
            p[0] = t > p[0] ? t : p[0];
#elif KMODE == 1 /* xray */
            p[0] += t * length;
#elif KMODE == 2 /* minip */
            p[0] = t < p[0] ? t : p[0];
            p[1] = 1.0f;
#elif KMODE == 3 /* average */
            p[0] += t * length;
            p[1] += length;
#elif KMODE == 4 /* ea */
            /* branch-free: an opaque pixel (p[3] >= stop) or a
             * transparent sample adds exactly nothing */
            const float fi = t * (float)(SC_TF_TABLE - 1);
            int i = (int)fi;
            i = i > SC_TF_TABLE - 2 ? SC_TF_TABLE - 2 : i;
            const float w = fi - (float)i;
            const float *q = tab + 4 * i;
            const float g = p[3] < stop ? 1.0f - p[3] : 0.0f;
#if VW > 0
            /* one pixel's RGBA as a 4-vector: the same four operations */
            typedef float v4 __attribute__((vector_size(16)));
            v4 q0, q1, pv;
            memcpy(&q0, q, 16);
            memcpy(&q1, q + 4, 16);
            memcpy(&pv, p, 16);
            pv += g * (q0 + w * (q1 - q0));
            memcpy(p, &pv, 16);
#else
            p[0] += g * (q[0] + w * (q[4] - q[0]));
            p[1] += g * (q[1] + w * (q[5] - q[1]));
            p[2] += g * (q[2] + w * (q[6] - q[2]));
            p[3] += g * (q[3] + w * (q[7] - q[3]));
#endif
#endif
        }
    }
}

#undef K_FN
#ifdef K_GEN_
#undef K_GEN_
#undef k_load_generic
#endif
#undef K_LOAD
