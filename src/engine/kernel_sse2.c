/* The SSE2 fused span kernels: kernel_body.h with 4-float vectors and
 * SSE2's widening loads (built with -msse2; x86 only). */
#include <string.h>
#include "engine/kernel.h"

#if defined(__x86_64__) || defined(__i386__)
#include <emmintrin.h>
#define VW 4
/* widening loads of 4 voxels to 4 floats (SSE2 has no pmovzx) */
static inline __m128 load4_u8(const uint8_t *p)
{
    int32_t w;
    memcpy(&w, p, 4);
    __m128i z = _mm_setzero_si128(), x = _mm_cvtsi32_si128(w);
    return _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(x, z), z));
}
static inline __m128 load4_u16(const uint16_t *p)
{
    __m128i x = _mm_loadl_epi64((const __m128i *)(const void *)p);
    return _mm_cvtepi32_ps(_mm_unpacklo_epi16(x, _mm_setzero_si128()));
}
static inline __m128 load4_i16(const int16_t *p)
{
    __m128i x = _mm_loadl_epi64((const __m128i *)(const void *)p);
    return _mm_cvtepi32_ps(_mm_srai_epi32(_mm_unpacklo_epi16(x, x), 16));
}
#define K_LOAD_U8(p) load4_u8(p)
#define K_LOAD_U16(p) load4_u16(p)
#define K_LOAD_I16(p) load4_i16(p)
#define K_LOAD_F32(p) _mm_loadu_ps(p)
#define K_SQRT(v) ((k_vf)_mm_sqrt_ps((__m128)(v)))
#define K_ANY(m) (_mm_movemask_ps((__m128)(m)) != 0)
#define SC_KERNELS_FN sc_kernels_sse2
#include "engine/kernel_body.h"
#else
SC_KERNELS_ABSENT(sc_kernels_sse2)   /* not this architecture */
#endif
